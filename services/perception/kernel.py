"""Kernel-based tracking's observation model and its search (Zivkovic et al., seed lines 559–1010).

An object is an ellipse: its first and second moments θ and V (eq. 1), as the state
s = [θᵀ, scale_x, scale_y, skew] read off the Cholesky factor of V (eqs. 2–3).  Its looks
are a histogram of the pixels' bins under a Gaussian kernel on the ellipse, cut at 2.5σ
along each principal axis, with the prefactor |V|^(γ/2), γ ≈ 0.1, for the pixels left out
(eq. 4); the bins here
are the seed's 8 × 8 hue–saturation ones (§6.1), and a foreground mask adds its own
two-bin histogram (§2.4).  The log-likelihood of a state is the Bhattacharyya similarity
of its histograms to the target's (eq. 6), summed over the features (§2.4).

:func:`extended_mean_shift` climbs that likelihood from a start, moving the position and
the shape at once (eqs. 14–17): every pixel is weighted by how much its bin is wanted
(eq. 12), and the new ellipse is the weighted mean and (widened by β = 1/(1 − γ))
covariance of the pixels under the kernel.  It follows Open3D's registration functions:
criteria in, a result out.

The loops over a region's pixels are compiled (Numba), the whole search with them: a
frame's few hundred histograms cost in arithmetic, not in calls.  A region of more
pixels than ``Criteria.max_samples`` is sampled on a regular grid, each sample standing
for the pixels of its cell, so that the cost per histogram stays bounded as a person
comes near.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]
Bins = NDArray[np.intp]

#: Hue and saturation bins per axis (seed §6.1: an 8 × 8 histogram).
HS_BINS = 8


def hue_saturation_bins(bgr: NDArray[np.uint8], bins: int = HS_BINS) -> Bins:
    """Each pixel's bin of the ``bins × bins`` hue–saturation histogram."""
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    hue = hsv[..., 0].astype(np.intp) * bins // 180  # OpenCV's hue is 0–179
    saturation = hsv[..., 1].astype(np.intp) * bins // 256
    return hue * bins + saturation


def state_of(theta: Array, V: Array) -> Array:
    """s = [θᵀ, scale_x, scale_y, skew] with V = Uᵀ U, U = [[scale_x, skew], [0, scale_y]]
    (eqs. 2–3).  Raises ValueError when V is not positive definite."""
    try:
        lower = np.linalg.cholesky(np.asarray(V, dtype=float))
    except np.linalg.LinAlgError as exc:
        raise ValueError(
            f"second moments {np.asarray(V).tolist()} are not positive definite"
        ) from exc
    # U = Lᵀ: scale_x = L00, skew = L10, scale_y = L11
    return np.array([theta[0], theta[1], lower[0, 0], lower[1, 1], lower[1, 0]])


def moments_of(s: Array) -> tuple[Array, Array]:
    """θ and V of a state (the inverse of :func:`state_of`)."""
    upper = np.array([[s[2], s[4]], [0.0, s[3]]])
    return np.array([s[0], s[1]]), upper.T @ upper


@dataclass(frozen=True)
class Feature:
    """One image modality: each pixel's bin and the target's histogram over the bins.

    Attributes
    ----------
    bins : ndarray of int (H, W)
        b(I(x)) of every pixel, in [0, count).
    target : ndarray (count,)
        o: the target's histogram (eq. 4 on the first frame), summing to one.
    sigma : float
        σ of the Bhattacharyya model (eq. 6): how sharply the likelihood peaks.
    """

    bins: Bins
    target: Array
    sigma: float = 0.1

    @property
    def count(self) -> int:
        return len(self.target)


@dataclass(frozen=True)
class Criteria:
    """When the search stops, and the kernel it uses.

    Parameters
    ----------
    max_iterations : int
    tolerance : float
        Pixels: the search stops when no point of the ellipse's 1σ outline moves further
        (the seed's "no new pixels included"; the shape creeps a fraction of a pixel an
        iteration, so a coarser stop leaves it shrunk behind a moving object).
    gamma : float
        γ of eq. 4 (0.1 for the 2.5σ cut, seed §2.2).
    cut : float
        Mahalanobis radius beyond which pixels are left out.
    line_search : bool
        Halve a step that lowers the likelihood (seed §4.3, step 3).
    min_size : float
        Pixels: the least standard deviation along either axis.
    max_samples : int
        The most pixels a histogram visits; a larger region is sampled on a grid.
    """

    max_iterations: int = 60
    tolerance: float = 0.05
    gamma: float = 0.1
    cut: float = 2.5
    line_search: bool = False
    min_size: float = 1.5
    max_samples: int = 1000


DEFAULT = Criteria()


@dataclass(frozen=True)
class SearchResult:
    """Where a search ended: the state, its log-likelihood, and how it got there.

    ``joined`` is the row of the search's ``known`` modes it came near and stopped at
    (None: it found its own way).
    """

    state: Array
    log_likelihood: float
    iterations: int
    converged: bool
    joined: int | None = None

    @property
    def theta(self) -> Array:
        return moments_of(self.state)[0]

    @property
    def V(self) -> Array:
        return moments_of(self.state)[1]


# The compiled part.  A state is passed as its five numbers, the features as the three
# parts of their Observation.


@njit(cache=True)
def _moments(s: Array) -> tuple[float, float, float, float, float]:
    """θ and V = Uᵀ U of a state as (u, v, V00, V01, V11) (eq. 3)."""
    return s[0], s[1], s[2] * s[2], s[2] * s[4], s[4] * s[4] + s[3] * s[3]


@njit(cache=True)
def _principal(v00: float, v01: float, v11: float) -> tuple[float, float, float, float]:
    """The principal axes of a 2 × 2 covariance: cos φ, sin φ of the first axis and the
    variances along the first and the second."""
    phi = 0.5 * math.atan2(2.0 * v01, v00 - v11)
    c, s = math.cos(phi), math.sin(phi)
    first = v00 * c * c + 2.0 * v01 * c * s + v11 * s * s
    second = v00 * s * s - 2.0 * v01 * c * s + v11 * c * c
    return c, s, first, second


@njit(cache=True)
def _span(start: float, step: float, cut: float, last: int) -> tuple[int, int]:
    """The k in [0, last] with |start + k·step| ≤ cut (first, last; empty if first > last)."""
    if step == 0.0:
        return (0, last) if abs(start) <= cut else (1, 0)
    low, high = (-cut - start) / step, (cut - start) / step
    if step < 0.0:
        low, high = high, low
    return max(math.ceil(low), 0), min(math.floor(high), last)


@njit(cache=True)
def _window(
    bins: tuple[Bins, ...], s: Array, cut: float, max_samples: int, histogram: Array, keep: bool
) -> tuple[NDArray[np.intp], NDArray[np.intp], Array, NDArray[np.intp], float]:
    """Visits the samples of the region of ``s``: the pixels within ``cut`` σ of θ along
    each principal axis of V, on a grid fixed to the image with a step that keeps them at
    most about ``max_samples``, each weighted by the kernel N(x; θ, V) (eq. 4) times the
    pixels it stands for.  Adds each sample's weight to its bin of every feature in
    ``histogram`` (features × bins) as it goes.  With ``keep`` it also returns the samples,
    which a search's shift reads again: their rows, columns, weights and bins in every
    feature (features × samples); without, empty arrays (a likelihood needs the histogram
    alone).  Returns them and |V|^(1/2)."""
    height, width = bins[0].shape
    u, v, v00, v01, v11 = _moments(s)
    c, sn, first_variance, second_variance = _principal(v00, v01, v11)
    a, b = math.sqrt(max(first_variance, 1e-12)), math.sqrt(max(second_variance, 1e-12))
    step = max(1, math.ceil(math.sqrt((2.0 * cut) ** 2 * a * b / max_samples)))
    extent_u = cut * (abs(c) * a + abs(sn) * b)
    extent_v = cut * (abs(sn) * a + abs(c) * b)
    u0 = max(math.ceil((u - extent_u) / step) * step, 0)
    v0 = max(math.ceil((v - extent_v) / step) * step, 0)
    u1 = min(math.floor(u + extent_u), width - 1)
    v1 = min(math.floor(v + extent_v), height - 1)
    columns_per_row = max((u1 - u0) // step + 1, 0)
    size = max((v1 - v0) // step + 1, 0) * columns_per_row if keep else 0
    rows, columns = np.empty(size, np.intp), np.empty(size, np.intp)
    kernel = np.empty(size)
    values = np.empty((len(bins), size), np.intp)
    norm = step * step / (2.0 * math.pi * a * b)
    # the whitened coordinates p, q of a pixel change by dp, dq from column to column, so
    # the kernel does too, by a factor that itself changes by a constant factor
    dp, dq = c * step / a, -sn * step / b
    decay = math.exp(-(dp * dp + dq * dq))
    n = 0
    for row in range(v0, v1 + 1, step):
        p0 = (c * (u0 - u) + sn * (row - v)) / a
        q0 = (-sn * (u0 - u) + c * (row - v)) / b
        first_p, last_p = _span(p0, dp, cut, columns_per_row - 1)
        first_q, last_q = _span(q0, dq, cut, columns_per_row - 1)
        first, last = max(first_p, first_q), min(last_p, last_q)
        if first > last:
            continue
        p, q = p0 + first * dp, q0 + first * dq
        weight = norm * math.exp(-0.5 * (p * p + q * q))
        ratio = math.exp(-(p * dp + q * dq) - 0.5 * (dp * dp + dq * dq))
        for k in range(first, last + 1):
            column = u0 + k * step
            for f in range(len(bins)):
                value = bins[f][row, column]
                histogram[f, value] += weight
                if keep:
                    values[f, n] = value
            if keep:
                rows[n], columns[n], kernel[n] = row, column, weight
                n += 1
            weight *= ratio
            ratio *= decay
    return rows[:n], columns[:n], kernel[:n], values[:, :n], a * b


@njit(cache=True)
def _measure(
    bins: tuple[Bins, ...], count: int, s: Array, cut: float, gamma: float, max_samples: int,
    keep: bool,
) -> tuple[Array, NDArray[np.intp], NDArray[np.intp], Array, NDArray[np.intp]]:  # fmt: skip
    """r(I, s) of eq. 4 for every feature (row f is feature f's kernel histogram) and, with
    ``keep``, the samples it was made of (see :func:`_window`)."""
    histogram = np.zeros((len(bins), count))
    rows, columns, kernel, values, root = _window(bins, s, cut, max_samples, histogram, keep)
    return histogram * root**gamma, rows, columns, kernel, values  # |V|^(γ/2)


@njit(cache=True)
def _similarity(r: Array, targets: Array, inverse_variance: Array) -> float:
    """log L: Σ over the features of Σ_m √(r_m o_m) / σ² (eqs. 5–6)."""
    total = 0.0
    for f in range(r.shape[0]):
        part = 0.0
        for m in range(r.shape[1]):
            part += math.sqrt(r[f, m] * targets[f, m])
        total += part * inverse_variance[f]
    return total


@njit(cache=True)
def _shift(
    rows: NDArray[np.intp], columns: NDArray[np.intp], kernel: Array, values: NDArray[np.intp],
    r: Array, targets: Array, inverse_variance: Array, s: Array,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """One step of eqs. 12–17 before β over the samples of ``s``: Σ q_i, then
    θ = Σ q_i x_i and Σ q_i (x_i − θ_k)(x_i − θ_k)ᵀ (normalised by Σ q_i)."""
    weight = np.zeros(r.shape)  # eq. 12 per feature and bin: √(o_m / r_m) / σ²
    for f in range(r.shape[0]):
        for m in range(r.shape[1]):
            if r[f, m] > 0.0:
                weight[f, m] = math.sqrt(targets[f, m] / r[f, m]) * inverse_variance[f]
    q = np.zeros(len(kernel))  # eq. 14's q_i, unnormalised
    for f in range(values.shape[0]):
        for i in range(len(kernel)):
            q[i] += weight[f, values[f, i]]
    u, v = s[0], s[1]
    total = su = sv = suu = suv = svv = 0.0
    for i in range(len(kernel)):
        w = q[i] * kernel[i]
        du, dv = columns[i] - u, rows[i] - v
        total += w
        su += w * du
        sv += w * dv
        suu += w * du * du
        suv += w * du * dv
        svv += w * dv * dv
    if total <= 0.0:
        return 0.0, u, v, 0.0, 0.0, 0.0
    return total, u + su / total, v + sv / total, suu / total, suv / total, svv / total


@njit(cache=True)
def _state(u: float, v: float, v00: float, v01: float, v11: float, least: float) -> Array:
    """The state of θ and V (eq. 2), each principal standard deviation at least ``least``."""
    c, s, first, second = _principal(v00, v01, v11)
    first, second = max(first, least * least), max(second, least * least)
    v00 = first * c * c + second * s * s
    v01 = (first - second) * c * s
    v11 = first * s * s + second * c * c
    scale_x = math.sqrt(v00)
    skew = v01 / scale_x
    return np.array([u, v, scale_x, math.sqrt(max(v11 - skew * skew, 1e-12)), skew])


@njit(cache=True)
def _outline_shift(a: Array, b: Array) -> float:
    """The largest move of a point of the 1σ outline (8 points around the ellipse)."""
    largest = 0.0
    for k in range(8):
        angle = 2.0 * math.pi * k / 8
        c, s = math.cos(angle), math.sin(angle)
        # a point of the outline: θ + L (cos, sin) with L = Uᵀ = [[scale_x, 0], [skew, scale_y]]
        du = (b[0] + b[2] * c) - (a[0] + a[2] * c)
        dv = (b[1] + b[4] * c + b[3] * s) - (a[1] + a[4] * c + a[3] * s)
        largest = max(largest, math.hypot(du, dv))
    return largest


@njit(cache=True)
def _search(
    bins: tuple[Bins, ...], targets: Array, inverse_variance: Array, start: Array,
    max_iterations: int, tolerance: float, gamma: float, cut: float, line_search: bool,
    min_size: float, max_samples: int, known: Array, join: float,
) -> tuple[Array, float, int, bool, int]:  # fmt: skip
    """The extended mean-shift from ``start``: the state, its log-likelihood, the
    iterations, whether it converged, and the row of ``known`` it joined (−1: none; see
    :func:`extended_mean_shift`)."""
    count = targets.shape[1]
    beta = 1.0 / (1.0 - gamma)
    s = start.copy()
    # each state's samples and histogram, made once: its likelihood and its shift read them
    r, rows, columns, kernel, values = _measure(bins, count, s, cut, gamma, max_samples, True)
    current = _similarity(r, targets, inverse_variance)
    for iteration in range(1, max_iterations + 1):
        total, u, v, c00, c01, c11 = _shift(
            rows, columns, kernel, values, r, targets, inverse_variance, s
        )
        if total <= 0.0:
            return s, current, iteration - 1, False, -1
        step = _state(u, v, beta * c00, beta * c01, beta * c11, min_size)  # eqs. 16–17
        new_r, rows, columns, kernel, values = _measure(
            bins, count, step, cut, gamma, max_samples, True
        )
        new = _similarity(new_r, targets, inverse_variance)
        halvings = 0
        while line_search and new < current and halvings < 5:
            step = (s + step) / 2.0  # halfway back along the step
            new_r, rows, columns, kernel, values = _measure(
                bins, count, step, cut, gamma, max_samples, True
            )
            new = _similarity(new_r, targets, inverse_variance)
            halvings += 1
        moved = _outline_shift(s, step)
        s, r, current = step, new_r, new
        for j in range(known.shape[0]):
            if np.sqrt(np.sum((s - known[j]) ** 2)) < join:
                return s, current, iteration, True, j
        if moved <= tolerance:
            return s, current, iteration, True, -1
    return s, current, max_iterations, False, -1


@njit(cache=True)
def _similarities(
    bins: tuple[Bins, ...], targets: Array, inverse_variance: Array, states: Array,
    cut: float, gamma: float, max_samples: int,
) -> Array:  # fmt: skip
    out = np.empty(states.shape[0])
    for i in range(states.shape[0]):
        r = _measure(bins, targets.shape[1], states[i], cut, gamma, max_samples, False)[0]
        out[i] = _similarity(r, targets, inverse_variance)
    return out


@dataclass(frozen=True)
class Observation:
    """A frame's features as the compiled functions read them: the bin images, the targets
    as the rows of one zero-padded matrix, and 1/σ² of each.  :func:`observe` makes it;
    a tracker that searches and weighs several times a frame makes it once."""

    bins: tuple[Bins, ...]
    targets: Array
    inverse_variance: Array


#: What the searches and the likelihoods take: the features, or their observation.
Features = Sequence[Feature] | Observation


def observe(features: Features) -> Observation:
    """The features' observation (an observation is its own).  Raises ValueError for no
    feature or features of images of different sizes."""
    if isinstance(features, Observation):
        return features
    if not features:
        raise ValueError("no feature to compare with")
    shape = features[0].bins.shape
    if any(f.bins.shape != shape for f in features):
        raise ValueError(f"the features' images differ in size: {[f.bins.shape for f in features]}")
    bins = tuple(np.ascontiguousarray(f.bins, dtype=np.intp) for f in features)
    targets = np.zeros((len(features), max(f.count for f in features)))
    for row, f in zip(targets, features, strict=True):
        row[: f.count] = f.target
    return Observation(bins, targets, np.array([1.0 / f.sigma**2 for f in features]))


def histogram(bins: Bins, count: int, s: Array, criteria: Criteria = DEFAULT) -> Array:
    """r(I, s) of eq. 4: the kernel-weighted count of each bin in the ellipse of ``s``."""
    image = (np.ascontiguousarray(bins, dtype=np.intp),)
    state = np.asarray(s, dtype=float)
    return _measure(image, count, state, criteria.cut, criteria.gamma, criteria.max_samples,
                    False)[0][0]  # fmt: skip


def log_likelihood(features: Features, s: Array, criteria: Criteria = DEFAULT) -> float:
    """log L(s): the Bhattacharyya terms Σ √r_m √o_m / σ² of every feature (eqs. 5–6)."""
    return float(log_likelihoods(features, np.asarray(s, dtype=float)[None], criteria)[0])


def log_likelihoods(features: Features, states: Array, criteria: Criteria = DEFAULT) -> Array:
    """:func:`log_likelihood` of each row of ``states`` (n, 5)."""
    seen = observe(features)
    return _similarities(
        seen.bins, seen.targets, seen.inverse_variance, np.ascontiguousarray(states, dtype=float),
        criteria.cut, criteria.gamma, criteria.max_samples,
    )  # fmt: skip


def extended_mean_shift(
    features: Features,
    start: Array,
    criteria: Criteria = DEFAULT,
    known: Array | None = None,
    join: float = 1.0,
) -> SearchResult:
    """The mode of the likelihood nearest ``start``: position and shape (seed §4.3).

    Each iteration weights the pixels of the current ellipse by ω_i = Σ √(o_m / r_m) over
    the features' bins (eq. 12), normalises ω_i N(x_i) into q_i (eq. 14), and moves to
    θ = Σ q_i x_i (eq. 16) and V = β Σ q_i (x_i − θ_k)(x_i − θ_k)ᵀ (eq. 17).  It stops
    when no point of the 1σ outline moves more than ``criteria.tolerance``, or when it
    comes (or ends) within ``join`` (state units, pixels) of a row of ``known`` (modes
    found already, n × 5): a search of several starts need not climb a hill twice.  Raises
    ValueError when the start is not an ellipse.
    """
    s = np.asarray(start, dtype=float)
    # V = UᵀU (eq. 3) is positive definite exactly when U's diagonal has no zero
    if s.shape != (5,) or not np.all(np.isfinite(s)) or s[2] * s[3] == 0:
        raise ValueError(f"the start {s.tolist()} is no ellipse: five finite numbers, "
                         "its scales not zero")  # fmt: skip
    seen = observe(features)
    modes = np.zeros((0, 5)) if known is None else np.asarray(known, dtype=float).reshape(-1, 5)
    state, value, iterations, converged, joined = _search(
        seen.bins, seen.targets, seen.inverse_variance, s.copy(), criteria.max_iterations,
        criteria.tolerance, criteria.gamma, criteria.cut, criteria.line_search,
        criteria.min_size, criteria.max_samples, np.ascontiguousarray(modes), float(join),
    )  # fmt: skip
    return SearchResult(
        state, float(value), int(iterations), bool(converged), None if joined < 0 else joined
    )


def target_of(bins: Bins, count: int, s: Array, criteria: Criteria = DEFAULT) -> Array:
    """The target histogram o of the ellipse ``s`` on a first frame, summing to one."""
    r = histogram(bins, count, s, criteria)
    total = r.sum()
    if total <= 0:
        raise ValueError(f"the ellipse {np.round(s, 2).tolist()} holds no pixel of the image")
    return r / total


def warm_up() -> None:
    """Compile the search and the likelihood now (or load them from the cache), for one
    feature and for two (colour, and colour with the foreground).

    The first compilation takes seconds; a service calls this before it says it is
    ready, so that its first frame is not late by that much.
    """
    bins = np.zeros((8, 8), np.intp)
    start = state_of(np.array([4.0, 4.0]), np.eye(2) * 4.0)
    for count in (1, 2):
        features = [Feature(bins, np.array([1.0, 0.0]))] * count
        extended_mean_shift(features, start, Criteria(max_iterations=1))
        log_likelihoods(features, start[None])
    histogram(bins, 2, start)
