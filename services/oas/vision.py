"""What the OAS sees with: colour attention maps, template search, segmentation.

The image operations of the Object Attention System (seed lines 7553–7795, 8400–8555):

- :func:`attention_map` marks the pixels of a colour range (a word converted by the
  modality converter, e.g. red = hue 330..20) and :func:`regions` cuts the map into
  regions of interest, largest first (the seed's "attention maps" for unknown objects);
- :func:`find_template` searches stored views of a known object by normalised
  cross-correlation (the seed's NCC recogniser, in a region of interest);
- :func:`segment` separates a many-coloured object from its background with GrabCut;

Pure functions of arrays: numpy and OpenCV, no bus.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from common.imaging import Box, Image, Mask, hsi
from common.messages.scene import Hsi, HsiRange


@dataclass(frozen=True)
class Region:
    """A connected region of an attention map; ``pixels`` are its own, ``box``-sized."""

    box: Box
    area: int
    centroid: tuple[float, float]
    pixels: Mask


def attention_map(bgr: Image, colours: HsiRange, roi: Box | None = None) -> Mask:
    """Pixels whose colour is in the range (inside ``roi`` when given), small specks removed."""
    values = hsi(bgr)
    h, s, i = values[..., 0], values[..., 1], values[..., 2]
    if colours.h_min <= colours.h_max:
        hue = (h >= colours.h_min) & (h <= colours.h_max)
    else:
        hue = (h >= colours.h_min) | (h <= colours.h_max)
    mask = (
        hue
        & (s >= colours.s_min)
        & (s <= colours.s_max)
        & (i >= colours.i_min)
        & (i <= colours.i_max)
    )
    if roi is not None:
        inside = np.zeros_like(mask)
        box = roi.clipped(mask.shape[1], mask.shape[0])
        inside[box.v : box.v + box.height, box.u : box.u + box.width] = True
        mask &= inside
    opened = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
    return opened.astype(bool)


def regions(mask: Mask, min_area: int = 12) -> list[Region]:
    """The connected regions of a map of at least ``min_area`` pixels, largest first."""
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(
        mask.astype(np.uint8), connectivity=8
    )
    out = []
    for k in range(1, count):
        u, v, w, h, area = (int(x) for x in stats[k])
        if area >= min_area:
            box = Box(u, v, w, h)
            centroid = (float(centroids[k][0]), float(centroids[k][1]))
            out.append(Region(box, area, centroid, box.crop(labels) == k))
    return sorted(out, key=lambda r: -r.area)


def dominant_hsi(bgr: Image, mask: Mask) -> Hsi:
    """The median colour of the masked pixels."""
    values = hsi(bgr[mask])  # the masked pixels only
    if len(values) == 0:
        raise ValueError("the mask selects no pixel")
    # the circular median of hue: rotate so the hues do not wrap around 0
    mean_angle = np.degrees(
        np.arctan2(np.sin(np.radians(values[:, 0])).mean(), np.cos(np.radians(values[:, 0])).mean())
    )
    hue = (np.median((values[:, 0] - mean_angle + 180.0) % 360.0) + mean_angle - 180.0) % 360.0
    return Hsi(h=float(hue), s=float(np.median(values[:, 1])), i=float(np.median(values[:, 2])))


@dataclass(frozen=True)
class Match:
    """Where a template was found, and how well (normalised cross-correlation in [-1, 1])."""

    box: Box
    score: float


def find_template(
    bgr: Image, template: Image, roi: Box | None = None, threshold: float = 0.8, most: int = 5
) -> list[Match]:
    """Places in ``roi`` where ``template`` matches with a score over ``threshold``, best first.

    Normalised cross-correlation (zero-mean, ``TM_CCOEFF_NORMED``), so the match survives
    a change of brightness; overlapping matches are suppressed, the best kept.
    """
    area = (roi or Box(0, 0, bgr.shape[1], bgr.shape[0])).clipped(bgr.shape[1], bgr.shape[0])
    th, tw = template.shape[:2]
    if area.width < tw or area.height < th:
        return []
    search = np.ascontiguousarray(area.crop(bgr))
    scores = cv2.matchTemplate(search, template, cv2.TM_CCOEFF_NORMED)
    out: list[Match] = []
    scores = scores.copy()
    while len(out) < most:
        _, best, _, (x, y) = cv2.minMaxLoc(scores)
        if best < threshold:
            break
        out.append(Match(Box(area.u + x, area.v + y, tw, th), float(best)))
        # suppress the neighbourhood of the peak: one object, one match
        scores[max(y - th // 2, 0) : y + th // 2 + 1, max(x - tw // 2, 0) : x + tw // 2 + 1] = -1.0
    return out


def segment(bgr: Image, box: Box, iterations: int = 4, seed: int = 0) -> Mask:
    """The object inside ``box`` separated from its background by GrabCut.

    GrabCut learns the background from the pixels around the box: a margin of the box's
    own size on each side is enough, and the cut runs on that part of the image only.
    """
    height, width = bgr.shape[:2]
    area = Box(box.u - box.width, box.v - box.height, 3 * box.width, 3 * box.height)
    area = area.clipped(width, height)
    cv2.setRNGSeed(seed)  # GrabCut's Gaussian mixtures start from random samples
    part = np.zeros((area.height, area.width), np.uint8)
    background = np.zeros((1, 65), np.float64)
    foreground = np.zeros((1, 65), np.float64)
    rect = (box.u - area.u, box.v - area.v, box.width, box.height)
    cv2.grabCut(
        np.ascontiguousarray(area.crop(bgr)),
        part,
        rect,
        background,
        foreground,
        iterations,
        cv2.GC_INIT_WITH_RECT,
    )
    mask = np.zeros((height, width), bool)
    mask[area.v : area.v + area.height, area.u : area.u + area.width] = (part == cv2.GC_FGD) | (
        part == cv2.GC_PR_FGD
    )
    return mask
