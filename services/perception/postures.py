"""Hand postures and motions by mixed-state CONDENSATION (Brèthes et al. §V, seed lines
2355–2380 and 2600–2680).

The hand's state is its palm's centre and scale, plus two discrete indices, each with its
own Markov chain: the posture (its open fingers, the seed's Fig. 5) and the motion model
(roughly horizontal, roughly vertical, stationary).  Two cues depend on the posture:

* the outline of the posture's silhouette against the colour edges
  (:class:`~services.perception.condensation.ShapeCue` with one
  :class:`~services.perception.condensation.Outline` per posture), the seed's coarse 2D
  rigid models "learned beforehand": :class:`PostureTemplates` learns them from labelled
  views, the mean silhouette of each posture in the palm's frame;
* local colour patches where a finger would be (:class:`FingerCue`): "the smaller the
  color discrepancy between a given ROI and the reference model [the palm in the previous
  frame], the higher the probability that an open finger is located inside this ROI".

:func:`hand_tracker` puts them together with the palm's colour histogram into the
:class:`~services.perception.condensation.ParticleTracker`.  The template is the palm: its
box at scale 1 is the palm's width square, and every place on the hand is in palm widths
from the palm's centre (image axes, v down).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from services.perception.condensation import (
    DIF,
    ColourCue,
    Cue,
    Dynamics,
    Frame,
    Outline,
    ParticleTracker,
    Patch,
    Postures,
    ShapeCue,
    Size,
    bhattacharyya_distance,
    patch_histograms,
)

Array = NDArray[np.float64]

#: Where each finger lies when open, in palm widths from the palm's centre: the thumb out
#: at the side, the four fingers above the knuckles (a folded finger shows no higher).
FINGER_PATCHES: tuple[Patch, ...] = (
    (-0.92, -0.32, -0.62, -0.02),  # thumb
    (-0.48, -1.2, -0.3, -0.8),  # index
    (-0.2, -1.3, -0.04, -0.85),  # middle
    (0.06, -1.25, 0.22, -0.85),  # ring
    (0.33, -1.05, 0.5, -0.8),  # little
)
#: The palm, for the reference colour (its upper part: the folded thumb lies lower).
PALM: Patch = (-0.4, -0.45, 0.4, 0.1)
#: The motion models of the seed's gesture experiments.  A moving hand keeps its last
#: motion along its axis and turns at the end of a stroke (the noise lets it), wavering
#: across it; a stationary one shivers.
HAND_MOTIONS: dict[str, Dynamics] = {
    "horizontal": Dynamics(keep=(1.0, 0.0), noise=(3.0, 0.8, 0.01)),
    "vertical": Dynamics(keep=(0.0, 1.0), noise=(0.8, 3.0, 0.01)),
    "stationary": Dynamics(keep=(0.0, 0.0), noise=(0.8, 0.8, 0.01)),
}


def chain(states: int, stay: float) -> Array:
    """A Markov chain that keeps its state with the chance ``stay`` and otherwise moves to
    any other state alike."""
    if states < 1 or not 0 < stay <= 1:
        raise ValueError(f"a chain needs ≥ 1 states and 0 < stay ≤ 1, found {states}, {stay}")
    if states == 1:
        return np.ones((1, 1))
    T = np.full((states, states), (1 - stay) / (states - 1))
    np.fill_diagonal(T, stay)
    return T


class PostureTemplates:
    """Each posture's mean silhouette in the palm's frame, its outline and where its fingers
    are, learned from labelled views.

    Parameters
    ----------
    points : int
        Outline points per posture (the seed's points "uniformly distributed along the
        spline").
    extent : (u0, v0, u1, v1)
        The window the silhouettes are averaged in, palm widths; the wrist leaves it at
        the bottom, where the outline is cut (that border is no contour of the hand).
    resolution : float
        The averaging grid's cell, palm widths.
    patches : sequence of Patch
        The finger patches whose share of silhouette is learned.

    Attributes
    ----------
    classes_ : tuple of str
        The postures, sorted.
    outlines_ : list of Outline
        One per class, ``points`` each.
    occupancy_ : ndarray (classes, patches)
        The share of each finger patch the class's mean silhouette covers.
    silhouettes_ : ndarray (classes, rows, columns)
        The mean silhouettes, in [0, 1].
    """

    def __init__(
        self,
        points: int = 48,
        extent: Patch = (-1.4, -1.8, 1.2, 1.0),
        resolution: float = 0.04,
        patches: Sequence[Patch] = FINGER_PATCHES,
    ) -> None:
        if points < 8:
            raise ValueError(f"points must be at least 8, found {points}")
        if not (extent[0] < -0.5 and extent[2] > 0.5 and extent[1] < -0.5 and extent[3] > 0.5):
            raise ValueError(f"extent must hold the palm (−0.5, −0.5, 0.5, 0.5), found {extent}")
        if not 0 < resolution <= 0.1:
            raise ValueError(f"resolution must be in (0, 0.1] palm widths, found {resolution}")
        self.points = points
        self.extent = extent
        self.resolution = resolution
        self.patches = tuple(patches)

    def _grid(self) -> tuple[int, int]:
        u0, v0, u1, v1 = self.extent
        return round((u1 - u0) / self.resolution), round((v1 - v0) / self.resolution)

    def normalise(self, mask: ArrayLike, centre: Sequence[float], width: float) -> Array:
        """A view's mask (H, W) resampled into the palm's frame: (rows, columns) in [0, 1]."""
        image = np.asarray(mask, dtype=np.float32)
        if image.ndim != 2:
            raise ValueError(f"a mask must be H × W, found shape {image.shape}")
        if not width > 0:
            raise ValueError(f"the palm's width must be positive, found {width}")
        columns, rows = self._grid()
        u0, v0 = self.extent[0], self.extent[1]
        cell = self.resolution * width
        # grid (i, j) → image (u, v): u = centre_u + (u0 + (j + ½) r) w
        half = self.resolution / 2
        to_image = np.array([[cell, 0.0, centre[0] + (u0 + half) * width],
                             [0.0, cell, centre[1] + (v0 + half) * width]])  # fmt: skip
        flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
        return cv2.warpAffine(image, to_image, (columns, rows), flags=flags).astype(np.float64)

    def fit(
        self,
        masks: Sequence[ArrayLike],
        frames: Sequence[tuple[float, float, float]],
        labels: Sequence[str],
    ) -> PostureTemplates:
        """Learn from views: each view's skin mask (H, W), its palm (u, v, width) in pixels,
        and its posture.

        Raises
        ------
        ValueError
            The three are not as long, there are no views, or a class's mean silhouette
            has no contour.
        """
        if not len(masks) == len(frames) == len(labels) or not masks:
            raise ValueError(
                f"fit needs as many masks, frames and labels, at least one, found "
                f"{len(masks)}, {len(frames)}, {len(labels)}"
            )
        self.classes_ = tuple(sorted(set(labels)))
        sums = {c: np.zeros(self._grid()[::-1]) for c in self.classes_}
        counts = dict.fromkeys(self.classes_, 0)
        for mask, (u, v, width), label in zip(masks, frames, labels, strict=True):
            sums[label] += self.normalise(mask, (u, v), width)
            counts[label] += 1
        self.silhouettes_ = np.array([sums[c] / counts[c] for c in self.classes_])
        self.outlines_ = [self._outline(s, c) for s, c in zip(self.silhouettes_, self.classes_,
                                                              strict=True)]  # fmt: skip
        self.occupancy_ = np.array([[self._cover(s, p) for p in self.patches]
                                    for s in self.silhouettes_])  # fmt: skip
        return self

    def _to_template(self, ij: Array) -> Array:
        """Grid (column, row) positions → template units."""
        u0, v0 = self.extent[0], self.extent[1]
        return np.column_stack([u0 + (ij[:, 0] + 0.5) * self.resolution,
                                v0 + (ij[:, 1] + 0.5) * self.resolution])  # fmt: skip

    def _cover(self, silhouette: Array, patch: Patch) -> float:
        u0, v0 = self.extent[0], self.extent[1]
        j0, i0, j1, i1 = (round((c - origin) / self.resolution)
                          for c, origin in zip(patch, (u0, v0, u0, v0), strict=True))  # fmt: skip
        return float(silhouette[i0:i1, j0:j1].mean())

    def _outline(self, silhouette: Array, name: str) -> Outline:
        """``points`` points evenly spaced along the mean silhouette's outer contour, the
        stretch along the window's border (the cut wrist) left out, with outward normals."""
        inside = (silhouette > 0.5).astype(np.uint8)
        contours, _ = cv2.findContours(inside, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            raise ValueError(f"the mean silhouette of {name!r} has no contour")
        contour = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64)  # (n, 2) j, i
        rows, columns = inside.shape
        on_border = ((contour[:, 0] <= 0) | (contour[:, 0] >= columns - 1)
                     | (contour[:, 1] <= 0) | (contour[:, 1] >= rows - 1))  # fmt: skip
        # the tangent from the closed contour's neighbours, before the border is cut out
        tangent = np.roll(contour, -2, axis=0) - np.roll(contour, 2, axis=0)
        normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
        # outward: the side of the contour where the silhouette is not
        probe = np.round(contour + 3 * normal).astype(int)
        probe[:, 0] = np.clip(probe[:, 0], 0, columns - 1)
        probe[:, 1] = np.clip(probe[:, 1], 0, rows - 1)
        normal[inside[probe[:, 1], probe[:, 0]] == 1] *= -1
        if on_border.any():  # start the walk just after the cut, so the kept stretch is one
            start = int(np.flatnonzero(on_border)[-1]) + 1
            contour, normal = np.roll(contour, -start, axis=0), np.roll(normal, -start, axis=0)
            keep = ~np.roll(on_border, -start)
            contour, normal = contour[keep], normal[keep]
        step = np.linalg.norm(np.diff(contour, axis=0), axis=1)
        along = np.concatenate([[0.0], np.cumsum(step)])
        picks = np.searchsorted(along, np.linspace(0, along[-1], self.points, endpoint=False))
        return Outline(self._to_template(contour[picks]), normal[picks])


@dataclass
class FingerCue:
    """The finger patches' colour against the palm's (§V): each patch's Bhattacharyya
    distance D² to the palm's histogram, averaged over the channels, makes
    f = exp(−D² / 2σ²) the chance that a finger is there, and
    log p(z | x, c) = Σ_r o_c,r log f_r + (1 − o_c,r) log(1 − f_r) with the share o_c,r
    of patch r that posture c's silhouette covers (:attr:`PostureTemplates.occupancy_`).

    Parameters
    ----------
    occupancy : ndarray (postures, patches)
    patches : sequence of Patch
    palm : Patch
        Where the reference colour comes from.
    sigma : float
        σ of f.  On skin a patch's D² to the palm is about 0.2–0.3 (the same colour, other
        bins filled by the shading), off it 0.65–0.8: σ = 0.6 makes f about 0.7 where a
        finger is and 0.4 where none is, so both a missing and an unexpected finger cost.
    most : int
        The most pixels a patch's histogram visits.

    Attributes
    ----------
    reference_ : ndarray (3, bins)
        The palm's histogram at the last estimate.
    """

    occupancy: Array
    patches: Sequence[Patch] = FINGER_PATCHES
    palm: Patch = PALM
    sigma: float = 0.6
    most: int = 80
    reference_: Array = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        occupancy = np.asarray(self.occupancy, dtype=float)
        if occupancy.ndim != 2 or occupancy.shape[1] != len(self.patches):
            raise ValueError(
                f"occupancy must be (postures, {len(self.patches)} patches), found "
                f"{occupancy.shape}"
            )
        if np.any((occupancy < 0) | (occupancy > 1)):
            raise ValueError("occupancy must be shares in [0, 1]")
        self.occupancy = occupancy

    def _palm(self, frame: Frame, x: Array, size: Size) -> Array:
        return patch_histograms(frame, x[None], size, (self.palm,), self.most)[0, 0]

    def fit(self, frame: Frame, x: Array, size: Size) -> None:
        self.reference_ = self._palm(frame, x, size)

    def adapt(self, frame: Frame, x: Array, size: Size) -> None:
        self.reference_ = self._palm(frame, x, size)

    def log_likelihood(
        self, frame: Frame, particles: Array, size: Size, postures: Postures | None = None
    ) -> Array:
        h = patch_histograms(frame, particles, size, self.patches, self.most)
        distance = bhattacharyya_distance(h, self.reference_).mean(axis=-1)  # (N, patches)
        finger = np.clip(np.exp(-distance / (2 * self.sigma**2)), 1e-3, 1 - 1e-3)
        which = np.zeros(len(particles), np.intp) if postures is None else postures
        if which.max(initial=0) >= len(self.occupancy):
            raise ValueError(
                f"posture {which.max()} has no occupancy (there are {len(self.occupancy)})"
            )
        o = self.occupancy[which]
        return np.sum(o * np.log(finger) + (1 - o) * np.log(1 - finger), axis=1)


def hand_tracker(
    start: Sequence[float],
    width: float,
    templates: PostureTemplates | None,
    particles: int = 200,
    stay: float = 0.9,
    seed: int = 0,
    fingers: bool = True,
) -> ParticleTracker:
    """The mixed-state CONDENSATION of the seed's gesture experiments: the palm at
    ``start`` (u, v) of ``width`` pixels, its colour and, with ``templates``, each
    posture's outline and (unless not ``fingers``) its fingers' colour; the motion models
    of :data:`HAND_MOTIONS`.  Both chains keep their state with the chance ``stay``.
    Without templates it is the seed's first experiment: colour alone, motions only."""
    cues: list[Cue] = [ColourCue(patches=(PALM,))]
    posture_chain = None
    if templates is not None:
        cues.append(ShapeCue(outlines=templates.outlines_))
        if fingers:
            cues.append(FingerCue(templates.occupancy_))
        posture_chain = chain(len(templates.classes_), stay)
    return ParticleTracker(
        (start[0], start[1], 1.0), (width, width), cues, particles, DIF,
        models=list(HAND_MOTIONS.values()), transitions=chain(len(HAND_MOTIONS), stay),
        seed=seed, posture_transitions=posture_chain,
    )  # fmt: skip
