"""Image geometry both the perception and the OAS need: boxes, the HSI colour model, and
one look of the cameras (:class:`View`) that places image regions in the world.

Pure functions of arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from common.messages.sensors import CameraInfo, PointCloud
from common.messages.sensors import Image as ImageMessage

Image = NDArray[np.uint8]
Mask = NDArray[np.bool_]
Vector = NDArray[np.float64]


@dataclass(frozen=True)
class Box:
    """An image box, pixels: top-left (u, v), width and height."""

    u: int
    v: int
    width: int
    height: int

    @property
    def centre(self) -> tuple[float, float]:
        return (self.u + self.width / 2, self.v + self.height / 2)

    def clipped(self, width: int, height: int) -> Box:
        """The part of the box inside an image of this size (possibly empty)."""
        u0, v0 = max(self.u, 0), max(self.v, 0)
        u1, v1 = min(self.u + self.width, width), min(self.v + self.height, height)
        return Box(u0, v0, max(u1 - u0, 0), max(v1 - v0, 0))

    def crop(self, image: NDArray[np.generic]) -> NDArray[np.generic]:
        return image[self.v : self.v + self.height, self.u : self.u + self.width]


def hsi(bgr: Image) -> NDArray[np.float32]:
    """HSI of every pixel, ``(..., 3)``: hue in degrees [0, 360), saturation and
    intensity in [0, 1] (intensity the mean of R, G, B; saturation 1 − min / mean).

    In float32 throughout: the OAS and perception convert whole camera images, and float64
    precision buys nothing for 8-bit pixels.
    """
    one = np.float32(1.0)
    rgb = bgr[..., ::-1].astype(np.float32) * np.float32(1 / 255)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    intensity = (r + g + b) * np.float32(1 / 3)
    low = np.minimum(np.minimum(r, g), b)
    with np.errstate(divide="ignore", invalid="ignore"):
        saturation = np.where(intensity > 0, one - low / intensity, np.float32(0.0))
        rg, rb, gb = r - g, r - b, g - b
        numerator = np.float32(0.5) * (rg + rb)
        denominator = np.sqrt(rg * rg + rb * gb)
        cosine = np.clip(numerator / np.where(denominator > 0, denominator, one), -one, one)
        theta = np.degrees(np.arccos(cosine))
    hue = np.where(b > g, np.float32(360.0) - theta, theta) % np.float32(360.0)
    return np.stack([hue, saturation, intensity], axis=-1)


@dataclass(frozen=True)
class View:
    """One look of the OAS.

    Attributes
    ----------
    image : ndarray
        The colour image, uint8 ``(H, W, 3)`` BGR.
    pose : ndarray
        ``(4, 4)`` optical frame of the colour camera → world.
    intrinsics : tuple
        fx, fy, cx, cy in pixels.
    points : ndarray
        Time-of-flight points in the world frame, ``(N, 3)`` metres.
    pan, tilt : float
        The head's angles when the image was taken, radians.
    stamp : float
        When the image was taken (sensor time), seconds.
    """

    image: Image
    pose: Vector
    intrinsics: tuple[float, float, float, float]
    points: NDArray[np.float64]
    pan: float = 0.0
    tilt: float = 0.0
    stamp: float = 0.0

    @property
    def size(self) -> tuple[int, int]:
        """Width and height of the image, pixels."""
        return self.image.shape[1], self.image.shape[0]

    def project(self, point: Vector) -> tuple[float, float, float]:
        """Pixel u, v of a world point and its depth along the optical axis (metres)."""
        to_camera = np.linalg.inv(self.pose)
        local = to_camera[:3, :3] @ np.asarray(point, float) + to_camera[:3, 3]
        fx, fy, cx, cy = self.intrinsics
        z = float(local[2])
        if z <= 1e-6:
            return float("nan"), float("nan"), z
        return fx * local[0] / z + cx, fy * local[1] / z + cy, z

    @cached_property
    def projected(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pixel coordinates ``(N, 2)`` and depths ``(N,)`` of the points (depth 0 for
        those behind the camera)."""
        to_camera = np.linalg.inv(self.pose)
        local = self.points @ to_camera[:3, :3].T + to_camera[:3, 3]
        fx, fy, cx, cy = self.intrinsics
        z = local[:, 2]
        safe = np.where(z > 1e-6, z, 1.0)
        uv = np.stack([fx * local[:, 0] / safe + cx, fy * local[:, 1] / safe + cy], axis=1)
        return uv, np.where(z > 1e-6, z, 0.0)

    def _inside(self, box: Box, mask: NDArray[np.bool_] | None = None) -> NDArray[np.bool_]:
        uv, z = self.projected
        inside = (
            (z > 0.05)
            & (uv[:, 0] >= box.u)
            & (uv[:, 0] < box.u + box.width)
            & (uv[:, 1] >= box.v)
            & (uv[:, 1] < box.v + box.height)
        )
        if mask is not None:  # only the points that land on the region's own pixels
            height, width = mask.shape
            u = np.clip(uv[inside, 0].astype(int), 0, width - 1)
            v = np.clip(uv[inside, 1].astype(int), 0, height - 1)
            inside[inside] = mask[v, u]
        return inside

    def depths_in(self, box: Box) -> NDArray[np.float64]:
        """Depths of the points that fall in ``box`` of the image, metres."""
        return self.projected[1][self._inside(box)]

    def position_of(
        self, box: Box, mask: NDArray[np.bool_] | None = None, share: float = 0.3
    ) -> Vector | None:
        """Where the object ``box`` (and the pixels of ``mask`` in it) shows is, world
        frame, metres.

        The points split into layers of depth (gaps over 5 cm); the nearest layer lies
        on the object, the ones behind on what its silhouette hides, and the median of
        the layer is the position.  With a mask only the points that land on the
        region's own pixels count, and the nearest layer must hold ``share`` of them: the
        time-of-flight camera sits lower than the colour camera, so a person in front of
        a picture casts a few points onto pixels where the colour camera sees the
        picture.  ``None`` when no point falls there.
        """
        inside = self._inside(box, mask)
        if not inside.any():
            return None
        points, depth = self.points[inside], self.projected[1][inside]
        order = np.argsort(depth)
        layer = np.concatenate([[0], np.cumsum(np.diff(depth[order]) > 0.05)])
        counts = np.bincount(layer)
        least = 1 if mask is None else share * len(depth)
        first = int(np.flatnonzero(counts >= least)[0]) if (counts >= least).any() else 0
        return np.asarray(np.median(points[order][layer == first], axis=0), dtype=np.float64)

    def sees(self, point: Vector, margin: float = 0.0) -> bool:
        """The point is in front of the camera and inside the image (less ``margin`` of it)."""
        u, v, z = self.project(point)
        width, height = self.size
        mu, mv = margin * width, margin * height
        return z > 0 and mu <= u < width - mu and mv <= v < height - mv


def view_of(
    image: ImageMessage, camera: CameraInfo, cloud: PointCloud, tof: CameraInfo
) -> View | None:
    """The View of a colour image and a time-of-flight cloud with their calibrations;
    ``None`` when a calibration does not say where its camera is (no pose)."""
    if camera.pose is None or tof.pose is None:
        return None
    pose = tof.pose.to_matrix()
    points = cloud.points.to_numpy().astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]
    return View(
        image=image.pixels.to_numpy(),
        pose=camera.pose.to_matrix(),
        intrinsics=(camera.fx, camera.fy, camera.cx, camera.cy),
        points=points,
        pan=camera.pan or 0.0,
        tilt=camera.tilt or 0.0,
        stamp=image.stamp,
    )
