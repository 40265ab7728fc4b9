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
from scipy import ndimage

from common.imaging import Box, hsi
from common.messages.perception import Gaze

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
        return self.blobs_of(self.transform(bgr))

    def blobs_of(self, skin: Mask) -> list[Blob]:
        """The blobs of a skin map (:meth:`transform`), largest first."""
        count, _, stats, centroids = cv2.connectedComponentsWithStats(
            skin.astype(np.uint8), connectivity=8
        )
        height, width = skin.shape[:2]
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


def face_shaped(blob: Blob) -> bool:
    """Whether a blob can be a face: of a face's shape (:data:`FACE_SHAPE`) and not cut by
    the image's edge."""
    low, high = FACE_SHAPE
    return not blob.cut and low <= blob.box.height / max(blob.box.width, 1) <= high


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
    faces = [b for b in blobs if face_shaped(b)]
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


#: The features' offset from the head's axis (in half widths) beyond which a face is
#: turned: 98 % of the simulated faces turned less than 20° keep within it (bench/gaze.py).
GAZE_TURN = 0.25


def gaze_offset(skin: Mask, face: Blob) -> float | None:
    """Where the face's features (eyes, brows, mouth: the holes in its skin) lie across it,
    measured from the axis of the head (the middle of the neck, the blob's lowest fifth,
    which does not move as the head turns) in half widths of the blob; None when it shows
    no features."""
    b = face.box
    region = skin[b.v : b.v + b.height, b.u : b.u + b.width]
    holes = ndimage.binary_fill_holes(region) & ~region
    neck = region[-max(b.height // 5, 1) :]
    if np.count_nonzero(holes) < 2 or not neck.any():
        return None
    columns = np.arange(b.width)
    axis = float(np.average(columns, weights=neck.sum(axis=0)))
    features = float(np.average(columns, weights=holes.sum(axis=0)))
    return (features - axis) / max(b.width / 2, 1.0)


def gaze_of(skin: Mask, face: Blob, turned: float = GAZE_TURN) -> Gaze:
    """The face's horizontal gaze class (BIRON's face detector tells faces turned 0–80°
    apart, seed lines 4335–4340): facing the camera its features sit in the middle of
    its skin; turned, they move towards the side it turns to (the near cheek widens, the
    far one goes behind the head); ``left`` and ``right`` are the person's own, so a
    face turned to its left shows its features to the image's right.  Skin without
    features is a head seen from the side or behind: ``away``."""
    offset = gaze_offset(skin, face)
    if offset is None:
        return "away"
    if abs(offset) <= turned:
        return "toward"
    return "left" if offset > 0 else "right"
