"""Particle filters that fuse visual cues, for the robot's interaction ranges (Brèthes, Lerasle,
Danès; seed lines 1875–2705, and LAAS's strategy evaluation, lines 3375–3520).

A target is a template box of ``size`` pixels at scale 1; the state x = (u, v, s, u̇, v̇)
is its centre, its scale and the centre's motion over the last frame (the seed's second
order: the values at k and k − 1, §II-B).  :class:`ParticleTracker` is CONDENSATION and
its extensions in one filter, filterpy-style:

* the particles of a frame come from a mixture of three proposals (§II-C.1, LAAS's
  importance functions): the dynamics (DIF, CONDENSATION), an importance function built
  from the frame's detections — skin blobs or faces — as the Gaussian mixture
  π(x | z) = Σ_i N(b_i + x̄_B, Σ_B) (§IV, ICONDENSATION; MIF alone), and the prior p(x0)
  over the image (re-initialisation); each particle is weighted by the likelihood times
  the prediction density over the mixture's density, so that every strategy estimates
  the same posterior (:data:`DIF`, :data:`MIF`, :data:`DMIF`);
* several dynamics with a Markov chain over them make it the mixed-state CONDENSATION
  of §II-C.2: each particle carries a model index l drawn from T[l_prev], moves by its
  model, and the estimate is that of the heaviest model (eq. 4); a second index, the
  posture c with its own chain (§V: the two indices independent, each with its transition
  matrix), selects what the posture-aware cues expect (a template's outline, the open
  fingers of :mod:`services.perception.postures`), and the heaviest posture is reported;
* the likelihood is the product of independent cues (§II-B): the multi-patch colour
  histograms with the Bhattacharyya distance and the model update
  h_ref ← (1 − α) h_ref + α h_E[x] (:class:`ColourCue`, §III-D), the distance from a
  template's outline to the colour edges along its normals (:class:`ShapeCue`, §III-C),
  and the share of moving pixels (:class:`MotionCue`, LAAS's motion cue).

:data:`RANGES` are the three interaction ranges of the LAAS evaluation as configurations:
short range (the head: shape and motion), mean range (the person: shape and colour) and
long range (monitoring: motion and colour).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import cv2
import numpy as np
from numba import njit
from numpy.typing import NDArray

from services.perception.kernel_tracking import systematic

Array = NDArray[np.float64]
Image = NDArray[np.uint8]
Size = tuple[float, float]  # a template's box at scale 1, pixels
Postures = NDArray[np.intp]  # each particle's posture index
Patch = tuple[float, float, float, float]  # (u0, v0, u1, v1) in template units

#: Histogram bins per RGB channel (the seed's independent channel histograms, §III-D).
RGB_BINS = 8


@dataclass(frozen=True)
class Frame:
    """What the cues read of one image, computed once for all particles.

    Attributes
    ----------
    bins : ndarray of int (H, W, 3)
        Each pixel's bin in each of the B, G, R channels.
    edges : ndarray of bool (H, W)
        Where the colour gradient is strong (the largest Sobel magnitude of the channels).
    moving : ndarray of bool (H, W), or None
        Where the image differs from the previous one; None for a first image.
    """

    bins: NDArray[np.intp]
    edges: NDArray[np.bool_]
    moving: NDArray[np.bool_] | None

    @property
    def shape(self) -> tuple[int, int]:
        return self.edges.shape[0], self.edges.shape[1]

    @functools.cached_property
    def moving_integral(self) -> NDArray[np.float64] | None:
        """The integral image of ``moving`` (H + 1, W + 1), made once per frame: a box's
        moving pixels are then four look-ups for every cue and every call."""
        if self.moving is None:
            return None
        return cv2.integral(self.moving.astype(np.uint8)).astype(np.float64)


def frame_of(image: Image, previous: Image | None = None, edge: float = 60.0,
             motion: int = 25) -> Frame:  # fmt: skip
    """The frame of a BGR image (and of the one before it, for the motion): pixels
    whose colour gradient exceeds ``edge`` are edges, and those that changed by more than
    ``motion`` in some channel are moving.  Raises ValueError for anything but an
    H × W × 3 image of at least 8 × 8 pixels, or a previous image of another size."""
    if image.ndim != 3 or image.shape[2] != 3 or min(image.shape[:2]) < 8:
        raise ValueError(f"a particle tracker needs an H × W × 3 image, found {image.shape}")
    if previous is not None and previous.shape != image.shape:
        raise ValueError(f"the previous image is {previous.shape}, this one {image.shape}")
    bins = (image // (256 // RGB_BINS)).astype(np.intp)
    channels = image.astype(np.float32)
    du, dv = cv2.Sobel(channels, cv2.CV_32F, 1, 0), cv2.Sobel(channels, cv2.CV_32F, 0, 1)
    edges = _largest_channel(du * du + dv * dv) > edge**2
    moving = None
    if previous is not None:
        moving = _largest_channel(cv2.absdiff(image, previous)) > motion
    return Frame(bins, edges, moving)


def _largest_channel(values: NDArray[Any]) -> NDArray[Any]:
    """The largest of each pixel's three channels (numpy's max over a last axis of three
    costs ten times as much)."""
    return np.maximum(np.maximum(values[..., 0], values[..., 1]), values[..., 2])


def boxes_of(particles: Array, size: Size) -> Array:
    """Each particle's template box (u0, v0, u1, v1) at its scale."""
    half = np.abs(particles[:, 2:3]) * np.asarray(size) / 2
    return np.hstack([particles[:, :2] - half, particles[:, :2] + half])


class Cue(Protocol):
    """One measurement source: log p(z | x, c) of every particle, with each particle's
    posture c (None: one posture); ``fit`` takes its reference from a first frame,
    ``adapt`` updates it with an estimate."""

    def fit(self, frame: Frame, x: Array, size: Size) -> None: ...

    def log_likelihood(
        self, frame: Frame, particles: Array, size: Size, postures: Postures | None = None
    ) -> Array: ...

    def adapt(self, frame: Frame, x: Array, size: Size) -> None: ...


# -- colour ---------------------------------------------------------------------------


@njit(cache=True)
def _histograms(bins: NDArray[np.intp], boxes: Array, count: int, most: int) -> Array:
    """The normalised histogram of each channel in each box: (boxes, 3, count); a box of
    more than ``most`` pixels is sampled on a grid.  A box outside the image is empty."""
    height, width = bins.shape[0], bins.shape[1]
    out = np.zeros((boxes.shape[0], 3, count))
    for i in range(boxes.shape[0]):
        u0, v0 = max(math.ceil(boxes[i, 0]), 0), max(math.ceil(boxes[i, 1]), 0)
        u1 = min(math.floor(boxes[i, 2]), width - 1)
        v1 = min(math.floor(boxes[i, 3]), height - 1)
        if u1 < u0 or v1 < v0:
            continue
        step = max(1, math.ceil(math.sqrt((u1 - u0 + 1) * (v1 - v0 + 1) / most)))
        n = 0
        for row in range(v0, v1 + 1, step):
            for column in range(u0, u1 + 1, step):
                for c in range(3):
                    out[i, c, bins[row, column, c]] += 1.0
                n += 1
        out[i] /= n
    return out


def patch_histograms(
    frame: Frame, particles: Array, size: Size, patches: Sequence[Patch], most: int
) -> Array:
    """The colour histograms (particles, patches, 3, bins) of each patch of each particle's
    template: a patch (u0, v0, u1, v1) is in template units, (−0.5, −0.5, 0.5, 0.5) being
    the template's box at the particle's scale."""
    scale = np.abs(particles[:, 2:3]) * np.asarray(size)
    centre = particles[:, :2]
    out = []
    for u0, v0, u1, v1 in patches:
        boxes = np.hstack([centre + scale * (u0, v0), centre + scale * (u1, v1)])
        out.append(_histograms(frame.bins, boxes, RGB_BINS, most))
    return np.stack(out, axis=1)


def bhattacharyya_distance(h: Array, reference: Array) -> Array:
    """D² = 1 − Σ_j √(h_j h_j,ref) over the last axis (the bins)."""
    return 1.0 - np.sum(np.sqrt(h * reference), axis=-1)


@dataclass
class ColourCue:
    """The multi-patch colour likelihood (§III-D): p(z | x) ∝ exp(−Σ_c Σ_p D²(h_p,x, h_p,ref)
    / 2σ²) with D² = 1 − Σ_j √(h_j h_j,ref) per channel c and patch p.

    Parameters
    ----------
    patches : sequence of (u0, v0, u1, v1)
        The patches in template units: (−0.5, −0.5, 0.5, 0.5) is the template's box; a
        person's face and clothes are two.
    sigma : float
        σ_C.
    alpha : float
        α of the model update h_ref ← (1 − α) h_ref + α h_E[x] (0: no update).
    steady : float
        The update happens only while the estimate's mean D² is at most this.
    most : int
        The most pixels a patch's histogram visits.

    Attributes
    ----------
    references_ : ndarray (patches, 3, bins)
    """

    patches: Sequence[Patch] = ((-0.5, -0.5, 0.5, 0.5),)
    sigma: float = 0.2
    alpha: float = 0.1
    steady: float = 0.1
    most: int = 300
    references_: Array = field(default_factory=lambda: np.zeros(0))

    def _histograms(self, frame: Frame, particles: Array, size: Size) -> Array:
        return patch_histograms(frame, particles, size, self.patches, self.most)

    def fit(self, frame: Frame, x: Array, size: Size) -> None:
        self.references_ = self._histograms(frame, x[None], size)[0]

    def log_likelihood(
        self, frame: Frame, particles: Array, size: Size, postures: Postures | None = None
    ) -> Array:
        h = self._histograms(frame, particles, size)
        distance = bhattacharyya_distance(h, self.references_)  # D² per patch, channel
        return -np.sum(distance, axis=(1, 2)) / (2 * self.sigma**2)

    def adapt(self, frame: Frame, x: Array, size: Size) -> None:
        """The model update, while the estimate still looks like the model: an occluder
        passing in front would otherwise become the model (the seed updates "during
        slowly changing image observations")."""
        if self.alpha <= 0:
            return
        h = self._histograms(frame, x[None], size)[0]
        if np.mean(bhattacharyya_distance(h, self.references_)) <= self.steady:
            self.references_ = (1 - self.alpha) * self.references_ + self.alpha * h


# -- shape ----------------------------------------------------------------------------


@njit(cache=True)
def _edge_distances(edges: NDArray[np.bool_], points: Array, normals: Array, reach: int) -> Array:
    """For each particle's outline points (particles, m, 2) with their unit normals
    (m, 2): the distance along the normal to the nearest edge pixel within ``reach``,
    else ``reach``."""
    height, width = edges.shape
    n, m = points.shape[0], points.shape[1]
    out = np.full((n, m), float(reach))
    for i in range(n):
        for j in range(m):
            for step in range(reach):
                found = False
                for sign in (1.0, -1.0):
                    u = round(points[i, j, 0] + sign * step * normals[j, 0])
                    v = round(points[i, j, 1] + sign * step * normals[j, 1])
                    if 0 <= u < width and 0 <= v < height and edges[v, u]:
                        found = True
                if found:
                    out[i, j] = step
                    break
    return out


@dataclass(frozen=True)
class Outline:
    """A template's contour in template units, (−0.5, −0.5, 0.5, 0.5) being its box.

    Attributes
    ----------
    points : ndarray (m, 2)
    normals : ndarray (m, 2)
        The outward unit normal at each point, in template units.
    """

    points: Array
    normals: Array


def ellipse_outline(points: int) -> Outline:
    """``points`` evenly spaced on the ellipse inscribed in the template's box (a head)."""
    angles = np.linspace(0, 2 * np.pi, points, endpoint=False)
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return Outline(unit / 2, unit)


@dataclass
class ShapeCue:
    """The contour likelihood (§III-C): the template's outline points are searched along
    their normals for a colour edge; p(z | x, c) ∝ exp(−Σ_j d_j² / 2σ²), a point without an
    edge within ``reach`` pixels counting ``reach``.  The outline is fixed (a head, a hand
    posture): nothing to fit.

    Parameters
    ----------
    points : int
        Points on the default outline, the ellipse inscribed in the template's box.
    outlines : sequence of Outline, optional
        One per posture, each of as many points (their sums compare); a particle uses its
        posture's.  Empty: the ellipse.
    """

    points: int = 20
    reach: int = 8
    sigma: float = 3.0
    outlines: Sequence[Outline] = ()

    def __post_init__(self) -> None:
        counts = {len(o.points) for o in self.outlines}
        if len(counts) > 1:
            raise ValueError(f"every posture's outline needs as many points, found {counts}")
        # made once: the likelihood reads them for every particle of every frame
        self._outlines = tuple(self.outlines) or (ellipse_outline(self.points),)

    def fit(self, frame: Frame, x: Array, size: Size) -> None:
        return None

    def adapt(self, frame: Frame, x: Array, size: Size) -> None:
        return None

    def log_likelihood(
        self, frame: Frame, particles: Array, size: Size, postures: Postures | None = None
    ) -> Array:
        outlines = self._outlines
        which = np.zeros(len(particles), np.intp) if postures is None else postures
        if which.max(initial=0) >= len(outlines):
            raise ValueError(f"posture {which.max()} has no outline (there are {len(outlines)})")
        out = np.empty(len(particles))
        for posture in np.unique(which):
            mine = which == posture
            outline = outlines[posture]
            scale = np.abs(particles[mine, 2:3, None]) * np.asarray(size)
            points = particles[mine, None, :2] + scale * outline.points[None]
            # a normal under the template's scaling by size: the template's over its axes
            normals = outline.normals / np.asarray(size)
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            d = _edge_distances(frame.edges, points, normals, self.reach)
            out[mine] = -np.sum(d**2, axis=1) / (2 * self.sigma**2)
        return out


# -- motion ---------------------------------------------------------------------------


@dataclass
class MotionCue:
    """The motion likelihood: the share of moving pixels in the template's box compared
    with the share on the first frame, p(z | x) ∝ exp(−(share − share_ref)² / 2σ²).  A
    first frame (nothing to compare with) makes every particle as likely."""

    sigma: float = 0.15
    reference_: float = 0.5

    def _shares(self, frame: Frame, particles: Array, size: Size) -> Array:
        integral = frame.moving_integral
        assert integral is not None
        height, width = frame.shape
        boxes = boxes_of(particles, size)
        u0, u1 = (np.clip(np.round(boxes[:, k]), 0, width).astype(int) for k in (0, 2))
        v0, v1 = (np.clip(np.round(boxes[:, k]), 0, height).astype(int) for k in (1, 3))
        area = np.maximum((u1 - u0) * (v1 - v0), 1)
        inside = integral[v1, u1] - integral[v0, u1] - integral[v1, u0] + integral[v0, u0]
        return inside / area

    def fit(self, frame: Frame, x: Array, size: Size) -> None:
        if frame.moving is not None:
            self.reference_ = float(self._shares(frame, x[None], size)[0])

    def adapt(self, frame: Frame, x: Array, size: Size) -> None:
        return None

    def log_likelihood(
        self, frame: Frame, particles: Array, size: Size, postures: Postures | None = None
    ) -> Array:
        if frame.moving is None:
            return np.zeros(len(particles))
        shares = self._shares(frame, particles, size)
        return -((shares - self.reference_) ** 2) / (2 * self.sigma**2)


# -- the filter -----------------------------------------------------------------------


@dataclass(frozen=True)
class Dynamics:
    """One motion model p_l(x_k | x_k−1): the centre moves by the share ``keep`` of its last
    motion on each axis, plus noise; the scale walks.

    Parameters
    ----------
    keep : (float, float)
        The share of the last motion kept on u and v (0: the model does not move along
        that axis; a stationary hand keeps none).
    noise : (float, float, float)
        Standard deviations per frame on u and v (pixels) and on the scale.
    """

    keep: tuple[float, float] = (1.0, 1.0)
    noise: tuple[float, float, float] = (4.0, 4.0, 0.02)


@dataclass(frozen=True)
class Strategy:
    """Shares of the particles drawn from the importance function and from the prior
    p(x0); the rest come from the dynamics."""

    importance: float = 0.0
    prior: float = 0.0


DIF = Strategy()  # CONDENSATION: the dynamics alone
MIF = Strategy(importance=1.0)  # the measurements alone (the dynamics when nothing is detected)
DMIF = Strategy(importance=0.5, prior=0.05)  # ICONDENSATION
STRATEGIES = {"DIF": DIF, "MIF": MIF, "DMIF": DMIF}


@dataclass(frozen=True)
class Detection:
    """A detection that steers the importance function: its image position and the
    offset x̄_B and spread Σ_B (standard deviations) from it to the target's centre."""

    u: float
    v: float
    offset: tuple[float, float] = (0.0, 0.0)
    spread: tuple[float, float] = (4.0, 4.0)


class ParticleTracker:
    """CONDENSATION, ICONDENSATION and mixed-state CONDENSATION (see the module).

    Parameters
    ----------
    start : (u, v, s)
        The target's centre and scale on the first frame.
    size : (width, height)
        The template's box at scale 1, pixels.
    cues : sequence of Cue
        Fitted to the first frame by :meth:`fit`.
    particles : int
    strategy : Strategy
    models : sequence of Dynamics
        One: CONDENSATION; several: the mixed state, with ``transitions``.
    transitions : ndarray (models, models), optional
        T[i, j] = P(l_k = j | l_k−1 = i); rows sum to one.
    posture_transitions : ndarray (postures, postures), optional
        The posture's chain, as ``transitions``; its size is the number of postures the
        posture-aware cues know (none: one posture).  The first frame's posture is
        unknown: the particles start spread evenly over them.
    jumps : float
        The chance per frame that the target reappears anywhere in the image (a person
        who jumps, or comes back): the share of p(x0) in the state's prior.
    seed : int

    Attributes
    ----------
    particles_ : ndarray (N, 5)
    weights_ : ndarray (N,)
    models_ : ndarray of int (N,)
        Each particle's motion model.
    postures_ : ndarray of int (N,)
        Each particle's posture.
    x : ndarray (5,)
        The estimate: the weighted mean of the particles of the heaviest model (eq. 4).
    model_ : int
        The heaviest model l̂.
    posture_ : int
        The heaviest posture ĉ.
    """

    def __init__(
        self,
        start: Sequence[float],
        size: Size,
        cues: Sequence[Cue],
        particles: int = 200,
        strategy: Strategy = DIF,
        models: Sequence[Dynamics] = (Dynamics(),),
        transitions: Array | None = None,
        jumps: float = 0.05,
        seed: int = 0,
        posture_transitions: Array | None = None,
    ) -> None:
        if particles < 1:
            raise ValueError(f"particles must be at least 1, found {particles}")
        if not models:
            raise ValueError("a particle tracker needs at least one motion model")
        T = _chain(transitions, len(models), "transitions")
        postures = 1 if posture_transitions is None else np.shape(posture_transitions)[0]
        self.posture_transitions = _chain(posture_transitions, postures, "posture_transitions")
        if not 0 <= strategy.importance + strategy.prior <= 1:
            raise ValueError(f"the strategy's shares must sum to at most one, found {strategy}")
        self.size = (float(size[0]), float(size[1]))
        self.cues = list(cues)
        self.strategy, self.models, self.transitions = strategy, tuple(models), T
        self.jumps = jumps
        self.rng = np.random.default_rng(seed)
        x0 = np.array([*start, 0.0, 0.0], dtype=float)
        self.particles_ = np.tile(x0, (particles, 1))
        self.weights_ = np.full(particles, 1.0 / particles)
        self.models_ = np.zeros(particles, dtype=np.intp)
        self.postures_ = np.arange(particles, dtype=np.intp) % postures
        self.x, self.model_, self.posture_ = x0, 0, 0

    def fit(self, frame: Frame) -> ParticleTracker:
        """The cues' references from the first frame, at the start."""
        for cue in self.cues:
            cue.fit(frame, self.x, self.size)
        return self

    def predict(self) -> None:
        """The proposal needs the frame's detections: the move happens in :meth:`update`."""

    def update(self, frame: Frame, detections: Sequence[Detection] = ()) -> Array:
        """Resample, draw from the strategy's mixture, weight by the cues, estimate."""
        n = len(self.particles_)
        chosen = systematic(self.weights_, self.rng)
        before = self.particles_[chosen]
        models = self._next(self.transitions, self.models_[chosen])  # eq. 3's first draw
        postures = self.postures_[chosen]
        if len(self.posture_transitions) > 1:  # one posture draws nothing: the same stream
            postures = self._next(self.posture_transitions, postures)
        predicted = self._move(before, models)
        kind = self.rng.choice(3, size=n, p=self._shares(detections))
        moved = predicted.copy()
        if np.any(kind == 1):
            moved[kind == 1] = self._from_detections(detections, before[kind == 1])
        if np.any(kind == 2):
            moved[kind == 2] = self._from_prior(frame, int(np.sum(kind == 2)))
        known = postures if len(self.posture_transitions) > 1 else None
        logs = sum((cue.log_likelihood(frame, moved, self.size, known) for cue in self.cues),
                   np.zeros(n))  # fmt: skip
        # the likelihood times the prior density over the proposal's density (eq. of
        # §II-C.1); the prior lets the target reappear anywhere with the chance ``jumps``,
        # so that a particle a detection puts far from every predecessor keeps its weight.
        # Drawn from the dynamics alone (CONDENSATION), the ratio is about one.
        shares = self._shares(detections)
        if shares[0] < 1.0:
            height, width = frame.shape
            everywhere = 1.0 / (height * width)
            prediction = self._prediction_density(moved[:, :2], before, models)
            prior = (1 - self.jumps) * prediction + self.jumps * everywhere
            proposal = shares[0] * prediction + shares[2] * everywhere
            if shares[1] > 0:
                proposal = proposal + shares[1] * _mixture_density(moved[:, :2], detections)
            logs += np.log(np.maximum(prior, 1e-300)) - np.log(np.maximum(proposal, 1e-300))
        weights = np.exp(logs - logs.max())
        self.particles_, self.models_, self.postures_ = moved, models, postures
        self.weights_ = weights / weights.sum()
        mass = np.bincount(models, weights=self.weights_, minlength=len(self.models))
        self.model_ = int(np.argmax(mass))  # eq. 4
        self.posture_ = int(np.argmax(np.bincount(postures, weights=self.weights_)))
        mine = models == self.model_
        self.x = self.weights_[mine] @ moved[mine] / self.weights_[mine].sum()
        for cue in self.cues:
            cue.adapt(frame, self.x, self.size)
        return self.x

    def _next(self, T: Array, before: NDArray[np.intp]) -> NDArray[np.intp]:
        """Each particle's next index of a Markov chain from its row of ``T``."""
        rows = np.cumsum(T[before], axis=1)
        return np.minimum((self.rng.random((len(before), 1)) > rows).sum(axis=1), len(T) - 1)

    def _shares(self, detections: Sequence[Detection]) -> Array:
        importance = self.strategy.importance if detections else 0.0
        prior = self.strategy.prior
        return np.array([1.0 - importance - prior, importance, prior])

    def _move(self, before: Array, models: NDArray[np.intp]) -> Array:
        keep = np.array([m.keep for m in self.models])[models]
        noise = np.array([m.noise for m in self.models])[models]
        out = before.copy()
        step = keep * before[:, 3:5] + noise[:, :2] * self.rng.standard_normal((len(before), 2))
        out[:, :2] += step
        out[:, 2] = np.maximum(before[:, 2] + noise[:, 2] * self.rng.standard_normal(len(before)),
                               0.2)  # fmt: skip
        out[:, 3:5] = step
        return out

    def _from_detections(self, detections: Sequence[Detection], before: Array) -> Array:
        """Positions from π(x | z) = Σ_i N(b_i + x̄_B, Σ_B), the rest of the state from the
        particle's predecessor (its scale, the motion that brings it there)."""
        which = self.rng.integers(len(detections), size=len(before))
        means = np.array([(d.u + d.offset[0], d.v + d.offset[1]) for d in detections])[which]
        spread = np.array([d.spread for d in detections])[which]
        out = before.copy()
        out[:, :2] = means + spread * self.rng.standard_normal((len(before), 2))
        out[:, 3:5] = out[:, :2] - before[:, :2]
        return out

    def _from_prior(self, frame: Frame, count: int) -> Array:
        """p(x0): anywhere in the image, at the present estimate's scale, still."""
        height, width = frame.shape
        out = np.tile(self.x, (count, 1))
        out[:, :2] = self.rng.uniform((0, 0), (width, height), (count, 2))
        out[:, 3:5] = 0.0
        return out

    def _prediction_density(
        self, positions: Array, before: Array, models: NDArray[np.intp]
    ) -> Array:
        """Σ_j w_j p(x | x_j) over the positions, the particles before the move being
        equally weighted after resampling (each with its drawn model's dynamics)."""
        keep = np.array([m.keep for m in self.models])[models]
        noise = np.array([m.noise for m in self.models])[models][:, :2]
        return _gaussian_mixture(positions, before[:, :2] + keep * before[:, 3:5], noise)


def _chain(T: Array | None, states: int, name: str) -> Array:
    """A Markov chain's transition matrix, checked (None: a chain of one state)."""
    out = np.eye(1) if T is None else np.asarray(T, dtype=float)
    if out.shape != (states, states) or not np.allclose(out.sum(axis=1), 1.0) or np.any(out < 0):
        raise ValueError(
            f"{name} must be a {states} × {states} matrix of chances whose rows sum to one, "
            f"found {out.tolist()}"
        )
    return out


@njit(cache=True)
def _gaussian_mixture(positions: Array, centres: Array, spreads: Array) -> Array:
    """The equal mixture of axis-aligned Gaussians (centres, standard deviations) at each
    position; a component beyond 6σ adds nothing."""
    out = np.zeros(positions.shape[0])
    for i in range(positions.shape[0]):
        total = 0.0
        for j in range(centres.shape[0]):
            du = (positions[i, 0] - centres[j, 0]) / spreads[j, 0]
            dv = (positions[i, 1] - centres[j, 1]) / spreads[j, 1]
            z = du * du + dv * dv
            if z < 36.0:
                total += math.exp(-0.5 * z) / (2.0 * math.pi * spreads[j, 0] * spreads[j, 1])
        out[i] = total / centres.shape[0]
    return out


def _mixture_density(positions: Array, detections: Sequence[Detection]) -> Array:
    """π(x | z) at each position: the equal mixture of the detections' Gaussians."""
    centres = np.array([(d.u + d.offset[0], d.v + d.offset[1]) for d in detections])
    return _gaussian_mixture(positions, centres, np.array([d.spread for d in detections]))


@dataclass(frozen=True)
class Range:
    """An interaction range of the LAAS evaluation: what the target is and which cues
    follow it."""

    target: str
    cues: tuple[str, ...]

    def make_cues(self) -> list[Cue]:
        """Fresh cues of this range (their references are fitted per target)."""
        made: dict[str, Callable[[], Cue]] = {
            "shape": ShapeCue,
            "colour": lambda: ColourCue(patches=PATCHES[self.target]),
            "motion": MotionCue,
        }
        return [made[name]() for name in self.cues]


#: Colour patches per target, in template units: a head is its face with the clothes
#: below it (the seed's Fig. 9: two patches keep the tracker on its person), a person
#: the upper and the lower body.
PATCHES: dict[str, tuple[tuple[float, float, float, float], ...]] = {
    "head": ((-0.5, -0.5, 0.5, 0.5), (-0.8, 0.8, 0.8, 2.0)),
    "person": ((-0.5, -0.5, 0.5, 0.0), (-0.5, 0.0, 0.5, 0.5)),
}

RANGES = {
    "short": Range("head", ("shape", "motion")),
    "mean": Range("head", ("shape", "colour")),
    "long": Range("person", ("motion", "colour")),
}
