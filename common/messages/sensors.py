"""Sensors family (``urn:hri:sensors:1``): what the sensor drivers publish, and camera commands.

``PointCloud`` (time-of-flight camera), ``Image``, ``AudioChunk`` and ``CameraInfo`` are
streams; ``CameraCommand`` points the pan-tilt camera.  The schema restricts each array
to its element types and rank; the models check what the schema cannot: that the array's
sizes agree with ``width``, ``height`` and ``channels``.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import model_validator

from common.arrays import Array
from common.binding import attr, element
from common.messages import Message, Spatial, register
from common.messages.geometry import Pose

NS = "urn:hri:sensors:1"

PixelFormat = Literal["bgr8", "rgb8", "mono8", "depth16"]

#: dtype and trailing shape of the pixels of each pixel format.
PIXEL_LAYOUT: dict[str, tuple[str, tuple[int, ...]]] = {
    "bgr8": ("uint8", (3,)),
    "rgb8": ("uint8", (3,)),
    "mono8": ("uint8", ()),
    "depth16": ("uint16", ()),
}


@register
class PointCloud(Spatial):
    """One frame of the time-of-flight camera.

    Attributes
    ----------
    width, height : int
        Size of the sensor image, pixels (160 × 124 for the simulated camera).
    min_range, max_range : float
        Measuring range, metres; points outside it are dropped.
    points : Array
        float32 ``(N, 3)``, x y z in metres in ``frame``; N ≤ width × height.
    amplitude : Array, optional
        ``(N,)``, reflected signal strength of each point.
    """

    TAG: ClassVar[str] = "PointCloud"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "sensors"
    MAX_BYTES: ClassVar[int] = 2 * 1024 * 1024

    width: int = attr()
    height: int = attr()
    min_range: float = attr()
    max_range: float = attr()
    points: Array = element()
    amplitude: Array | None = element(default=None)

    @model_validator(mode="after")
    def _check_sizes(self) -> PointCloud:
        n = self.points.shape[0]
        if n > self.width * self.height:
            raise ValueError(f"{n} points exceed the {self.width}×{self.height} sensor image")
        if self.amplitude is not None and self.amplitude.shape != (n,):
            raise ValueError(f"amplitude has shape {self.amplitude.shape}; {n} points need ({n},)")
        return self


@register
class Image(Spatial):
    """One camera image, row-major from the top-left pixel.

    Attributes
    ----------
    width, height : int
        Image size, pixels.
    pixel_format : {"bgr8", "rgb8", "mono8", "depth16"}
        Layout of ``pixels``: uint8 ``(height, width, 3)`` for colour, uint8
        ``(height, width)`` for mono8, uint16 ``(height, width)`` millimetres for depth16.
    pixels : Array
    """

    TAG: ClassVar[str] = "Image"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "sensors"
    MAX_BYTES: ClassVar[int] = 2 * 1024 * 1024

    width: int = attr()
    height: int = attr()
    pixel_format: PixelFormat = attr()
    pixels: Array = element()

    @model_validator(mode="after")
    def _check_layout(self) -> Image:
        dtype, channels = PIXEL_LAYOUT[self.pixel_format]
        shape = (self.height, self.width, *channels)
        if self.pixels.dtype != dtype or self.pixels.shape != shape:
            raise ValueError(
                f"{self.pixel_format} pixels must be {dtype} {shape}; "
                f"got {self.pixels.dtype} {self.pixels.shape}"
            )
        return self


@register
class AudioChunk(Message):
    """Consecutive microphone samples; ``stamp`` is the time of the first frame.

    Attributes
    ----------
    sample_rate : int
        Frames per second, Hz (8000 to 96000).
    channels : int
        Number of microphones, 1 to 8.
    samples : Array
        int16 or float32 ``(frames, channels)``.
    """

    TAG: ClassVar[str] = "AudioChunk"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "sensors"
    MAX_BYTES: ClassVar[int] = 512 * 1024

    sample_rate: int = attr()
    channels: int = attr()
    samples: Array = element()

    @model_validator(mode="after")
    def _check_channels(self) -> AudioChunk:
        if self.samples.shape[-1] != self.channels:
            raise ValueError(
                f"samples have {self.samples.shape[-1]} channels; the chunk says {self.channels}"
            )
        return self


@register
class CameraCommand(Message):
    """Where the pan-tilt camera should look.

    Attributes
    ----------
    id : str
        Correlation id of the command.
    pan : float
        Radians in [-π, π], positive to the left.
    tilt : float
        Radians in [-π/2, π/2], positive upwards.
    zoom : float, optional
        Optical zoom factor, ≥ 1 (1 is the widest view).
    speed : float, optional
        Largest angular speed of the move, rad/s; absent: the fastest.
    """

    TAG: ClassVar[str] = "CameraCommand"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "sensors"

    id: str = attr()
    pan: float = attr()
    tilt: float = attr()
    zoom: float | None = attr(default=None)
    speed: float | None = attr(default=None)


@register
class CameraInfo(Spatial):
    """The pinhole calibration of a camera and its current pan and tilt.

    Attributes
    ----------
    width, height : int
        Image size, pixels.
    fx, fy : float
        Focal lengths, pixels.
    cx, cy : float
        Principal point, pixels.
    pan, tilt : float, optional
        Current pan and tilt, radians (as in :class:`CameraCommand`).
    pose : Pose, optional
        The optical frame (x right, y down, z forward) in the world frame, metres.
    """

    TAG: ClassVar[str] = "CameraInfo"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "sensors"

    width: int = attr()
    height: int = attr()
    fx: float = attr()
    fy: float = attr()
    cx: float = attr()
    cy: float = attr()
    pan: float | None = attr(default=None)
    tilt: float | None = attr(default=None)
    pose: Pose | None = element(default=None)

    def ray(self, u: float, v: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The ray through pixel (u, v) in the world frame: origin and unit direction.

        Raises
        ------
        ValueError
            The pixel is not finite, the focal lengths are not positive, or there is no
            pose.
        """
        if not (np.isfinite(u) and np.isfinite(v)) or self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"pixel ({u}, {v}) with fx={self.fx}, fy={self.fy}: no ray")
        if self.pose is None:
            raise ValueError("the CameraInfo has no pose")
        pose = self.pose.to_matrix()
        direction = pose[:3, :3] @ np.array([(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0])
        return pose[:3, 3].copy(), direction / np.linalg.norm(direction)
