"""Frontal faces by Viola and Jones' boosted cascade of Haar-like features.

The detector of both seed systems: Brèthes et al.'s intermittent face cue (lines 2297–2318)
and BIRON's face detection (lines 4321–4332).  Each window of the image, at every scale, goes
through a cascade of boosted classifiers of Haar-like features (the relative darkness of the
eyes against the cheeks and the nose bridge); the early stages reject most of the background
at little cost.  The cascade is OpenCV's trained frontal one (``haarcascade_frontalface_
default``, from the contrib build: the main build of OpenCV 5 has no cascade classifier).

The cascade's smallest window is 24 × 24 pixels, a face of about 20: at 320 × 240 the
simulated people have faces of 10–20 px from two metres on, so faces narrower than
:attr:`FaceDetector.small` are searched in the image enlarged twice, wider ones in the image
itself (a quarter of the windows).  The frontal cascade finds faces turned less than about
20° from the camera; BIRON's pyramids for faces turned 20–80° have no OpenCV counterpart
(its profile cascade finds none of the simulated turned faces), so the gaze classes come
from the skin (:func:`services.perception.skin.gaze_of`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from cv2.data import haarcascades
from cv2.typing import MatLike
from numpy.typing import NDArray

from common.imaging import Box

Image = NDArray[np.uint8]


@dataclass(frozen=True)
class FaceDetector:
    """Frontal faces in colour images (``detect``).

    Parameters
    ----------
    cascade : str
        File name of a trained cascade among OpenCV's (``haarcascades``).
    scale_factor : float
        Ratio of one search scale to the next.
    min_neighbors : int
        Overlapping windows a face needs (fewer are taken for background).
    small : int
        Width (pixels) under which a face is searched in the image enlarged twice.
    """

    cascade: str = "haarcascade_frontalface_default.xml"
    scale_factor: float = 1.2
    min_neighbors: int = 3
    small: int = 40
    _classifier: cv2.CascadeClassifier = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not 1.0 < self.scale_factor <= 2.0:
            raise ValueError(f"scale_factor must be in (1, 2], got {self.scale_factor}")
        if self.min_neighbors < 0 or self.small < 24:
            raise ValueError(
                f"min_neighbors must be ≥ 0 and small ≥ 24 (the cascade's window), got "
                f"{self.min_neighbors} and {self.small}"
            )
        classifier = cv2.CascadeClassifier(haarcascades + self.cascade)
        if classifier.empty():
            raise ValueError(f"no trained cascade {self.cascade!r} in OpenCV's {haarcascades}")
        object.__setattr__(self, "_classifier", classifier)

    def detect(self, bgr: Image, near: Sequence[Box] | None = None) -> list[Box]:
        """The frontal faces of a colour image (height × width × 3, uint8), largest first;
        with ``near``, only those around these boxes (faces of the frame before): each box
        grown by half its size on every side, faces of 0.8–1.25 times its width."""
        if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
            raise ValueError(f"a face detector takes an H × W × 3 uint8 image, got "
                             f"{bgr.shape} {bgr.dtype}")  # fmt: skip
        grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        if near is None:
            return self._faces(grey, 0, max(grey.shape))
        height, width = grey.shape
        found: list[Box] = []
        for box in near:
            region = Box(box.u - box.width // 2, box.v - box.height // 2, 2 * box.width,
                         2 * box.height).clipped(width, height)  # fmt: skip
            if min(region.width, region.height) < 0.8 * box.width:
                continue  # the face has left the image
            sizes = (int(0.8 * box.width), int(np.ceil(1.25 * box.width)))
            for face in self._faces(region.crop(grey), *sizes):
                moved = Box(face.u + region.u, face.v + region.v, face.width, face.height)
                if not any(other.holds(*moved.centre) for other in found):
                    found.append(moved)
        return sorted(found, key=lambda b: -b.width)

    def _faces(self, grey: MatLike, smallest: int, largest: int) -> list[Box]:
        """Faces of ``smallest``–``largest`` pixels: those under :attr:`small` in the image
        enlarged twice."""
        out = []
        if largest >= self.small:
            out += self._search(grey, max(smallest, self.small), largest)
        if smallest < self.small:
            enlarged = cv2.resize(grey, None, fx=2.0, fy=2.0, interpolation=cv2.INTER_LINEAR)
            out += [
                Box(b.u // 2, b.v // 2, b.width // 2, b.height // 2)
                for b in self._search(enlarged, 2 * smallest, min(2 * largest, 2 * self.small - 1))
            ]
        return sorted(out, key=lambda b: -b.width)

    def _search(self, grey: MatLike, smallest: int, largest: int) -> list[Box]:
        found = self._classifier.detectMultiScale(grey, self.scale_factor, self.min_neighbors,
                                                  minSize=(smallest, smallest),
                                                  maxSize=(largest, largest))  # fmt: skip
        return [Box(*(int(x) for x in box)) for box in found]
