"""Image geometry both the perception and the OAS need: boxes, the HSI colour model, and
one look of the cameras (:class:`View`) that places image regions in the world.

Pure functions of arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple, TypeVar

import cv2
import numpy as np
from numpy.typing import NDArray

from common.messages.sensors import CameraInfo, PointCloud
from common.messages.sensors import Image as ImageMessage

Image = NDArray[np.uint8]
Mask = NDArray[np.bool_]
Vector = NDArray[np.float64]
Pixel = TypeVar("Pixel", bound=np.generic)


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

    def holds(self, u: float, v: float) -> bool:
        """Whether the point (u, v) lies in the box."""
        return self.u <= u < self.u + self.width and self.v <= v < self.v + self.height

    def clipped(self, width: int, height: int) -> Box:
        """The part of the box inside an image of this size (possibly empty)."""
        u0, v0 = max(self.u, 0), max(self.v, 0)
        u1, v1 = min(self.u + self.width, width), min(self.v + self.height, height)
        return Box(u0, v0, max(u1 - u0, 0), max(v1 - v0, 0))

    def crop(self, image: NDArray[Pixel]) -> NDArray[Pixel]:
        return image[self.v : self.v + self.height, self.u : self.u + self.width]


_SQRT3 = np.float32(np.sqrt(3.0))


def hsi(bgr: Image) -> NDArray[np.float32]:
    """HSI of every pixel, ``(..., 3)``: hue in degrees [0, 360), saturation and
    intensity in [0, 1] (intensity the mean of R, G, B; saturation 1 − min / mean).

    The hue is the angle of the colour in the chromaticity plane,
    atan2(√3 (G − B), 2R − G − B): the same angle as the textbook
    θ = arccos(((R − G) + (R − B)) / 2 / √((R − G)² + (R − B)(G − B))), taken as
    360° − θ when B > G, but in one OpenCV pass instead of six numpy ones (a whole camera
    image several times faster), to 0.01°.  Grey has hue 0, black saturation 0.
    In float32 throughout: float64 buys nothing for 8-bit pixels.
    """
    rgb = bgr.astype(np.float32) * np.float32(1 / 255)
    b, g, r = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    intensity = (r + g + b) * np.float32(1 / 3)
    low = np.minimum(np.minimum(r, g), b)
    saturation = (intensity - low) / np.maximum(intensity, np.float32(1e-12))
    x, y = 2 * r - g - b, _SQRT3 * (g - b)
    hue = np.zeros_like(x)
    if x.size:
        hue = cv2.phase(x.reshape(-1, 1), y.reshape(-1, 1), angleInDegrees=True).reshape(x.shape)
        np.subtract(hue, np.float32(360.0), out=hue, where=hue >= 360.0)  # rounding at 2π
    return np.stack([hue, saturation, intensity], axis=-1)


class Grid(NamedTuple):
    """Integer pixels, row-major from column ``u0`` and row ``v0``, ``width`` columns."""

    u0: int
    v0: int
    width: int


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

    @cached_property
    def _by_pixel(self) -> tuple[NDArray[np.intp], NDArray[np.int64], NDArray[np.int64], Grid]:
        """The points in front of the camera sorted by the pixel they fall on, so that a
        box is looked up in time of its rows, not of the whole cloud: their indices, their
        pixels (u, v), their row-major keys on the grid the pixels span, and that grid."""
        uv, z = self.projected
        front = np.flatnonzero(z > 0.05)
        pixels = np.floor(uv[front]).astype(np.int64)
        if not len(front):
            return front, pixels, pixels[:, 0], Grid(0, 0, 1)
        (u0, v0), (u1, _) = pixels.min(axis=0), pixels.max(axis=0)
        grid = Grid(int(u0), int(v0), int(u1 - u0) + 1)
        keys = (pixels[:, 1] - grid.v0) * grid.width + (pixels[:, 0] - grid.u0)
        order = np.argsort(keys)
        return front[order], pixels[order], keys[order], grid

    def _inside(self, box: Box, mask: NDArray[np.bool_] | None = None) -> NDArray[np.intp]:
        """Indices of the points in front of the camera that fall in ``box`` (and on the
        pixels of ``mask``, when given)."""
        index, pixels, keys, grid = self._by_pixel
        first = max(box.u - grid.u0, 0)
        last = min(box.u + box.width - grid.u0, grid.width)
        rows = np.arange(max(box.v - grid.v0, 0), box.v + box.height - grid.v0, dtype=np.int64)
        if first >= last or not len(rows):
            return index[:0]
        # each row of the box is one run of keys: the runs' bounds, then their members
        lo = np.searchsorted(keys, rows * grid.width + first)
        lengths = np.searchsorted(keys, rows * grid.width + last) - lo
        at = np.repeat(lo - np.cumsum(lengths) + lengths, lengths) + np.arange(lengths.sum())
        if mask is None:
            return index[at]
        # only the points that land on the region's own pixels
        height, width = mask.shape
        u = np.clip(pixels[at, 0], 0, width - 1)
        v = np.clip(pixels[at, 1], 0, height - 1)
        return index[at[mask[v, u]]]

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
        if not len(inside):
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
