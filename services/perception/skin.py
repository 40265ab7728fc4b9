"""Skin-colour segmentation: the face and the hands in the colour image (seed Fig. 2).

Skin occupies a narrow band of hue and a moderate saturation whatever its brightness
(Sobottka and Pitas' observation in HSV, here in the HSI model the OAS and the scene model
use, :func:`services.oas.vision.hsi`).  :class:`SkinSegmenter` marks the pixels in that
band, opens the map to drop the specks of wood grain and cloth, and returns its blobs;
:func:`face_and_hands` takes the face to be the highest of the large blobs shaped like a
face and the hands the blobs within an arm's reach of it.  The default band covers 94 % of
the skin pixels of the simulated people under the lighting of the scenarios (5–40°,
0.15–0.45).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from common.imaging import Box, hsi

Image = NDArray[np.uint8]
Mask = NDArray[np.bool_]


@dataclass(frozen=True)
class Blob:
    """A connected skin region: its box, pixel count and centroid (u, v), and whether the
    image's edge cuts it."""

    box: Box
    area: int
    centre: tuple[float, float]
    cut: bool = False


@dataclass(frozen=True)
class SkinSegmenter:
    """Skin pixels by hue, saturation and intensity bands, and their blobs.

    Attributes
    ----------
    hue, saturation, intensity : (float, float)
        Bands of the HSI model (degrees; [0, 1]; [0, 1]).
    opening : int
        Side of the square that opens the map, pixels.
    min_area : int
        Least pixels of a blob.
    """

    hue: tuple[float, float] = (5.0, 40.0)
    saturation: tuple[float, float] = (0.15, 0.45)
    intensity: tuple[float, float] = (0.3, 0.9)
    opening: int = 3
    min_area: int = 20

    def transform(self, bgr: Image) -> Mask:
        """The skin map of an image."""
        h, s, i = np.moveaxis(hsi(bgr), -1, 0)
        mask = (
            (h >= self.hue[0])
            & (h <= self.hue[1])
            & (s >= self.saturation[0])
            & (s <= self.saturation[1])
            & (i >= self.intensity[0])
            & (i <= self.intensity[1])
        )
        kernel = np.ones((self.opening, self.opening), np.uint8)
        return cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, kernel).astype(bool)

    def blobs(self, bgr: Image) -> list[Blob]:
        """The skin blobs of an image, largest first."""
        count, _, stats, centroids = cv2.connectedComponentsWithStats(
            self.transform(bgr).astype(np.uint8), connectivity=8
        )
        height, width = bgr.shape[:2]
        out = [
            Blob(
                Box(*(int(x) for x in stats[k][:4])),
                int(stats[k][4]),
                (float(centroids[k][0]), float(centroids[k][1])),
                cut=bool(
                    stats[k][0] == 0
                    or stats[k][1] == 0
                    or stats[k][0] + stats[k][2] == width
                    or stats[k][1] + stats[k][3] == height
                ),
            )
            for k in range(1, count)
            if stats[k][4] >= self.min_area
        ]
        return sorted(out, key=lambda b: -b.area)


#: Height over width of a face's blob (the face and the neck below it stand 1.0–1.8 in
#: the simulated scenarios): a skin-coloured book spine or poster strip is not a face.
FACE_SHAPE = (0.8, 2.5)


def face_and_hands(blobs: list[Blob], reach: float = 6.0) -> tuple[Blob | None, list[Blob]]:
    """The face and up to two hands among the skin blobs.

    The face is the largest blob of a face's shape (:data:`FACE_SHAPE`) that the image's
    edge does not cut (a hand at the bottom edge is as tall as wide), and of those
    within 20 % of its size the highest (a hand waved beside the head can be as high, but
    at the distances of a conversation it is smaller than the face); a hand is
    a smaller blob within ``reach`` face widths of it sideways and not above its top, at
    least a tenth of its size.  Without a face there are no hands: a skin-coloured speck
    on the table has no arm.
    """
    low, high = FACE_SHAPE
    faces = [b for b in blobs if not b.cut and low <= b.box.height / max(b.box.width, 1) <= high]
    if not faces:
        return None, []
    large = [b for b in faces if b.area >= 0.8 * faces[0].area]
    face = min(large, key=lambda b: b.box.v)
    side = reach * max(face.box.width, 1)
    hands = [
        b
        for b in blobs
        if b is not face
        and b.area >= 0.1 * face.area
        and abs(b.centre[0] - face.centre[0]) <= side
        and b.centre[1] >= face.box.v
        and b.centre[1] <= face.box.v + 8 * max(face.box.height, 1)
    ]
    return face, hands[:2]
