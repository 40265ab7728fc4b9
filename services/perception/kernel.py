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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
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
    """

    max_iterations: int = 60
    tolerance: float = 0.05
    gamma: float = 0.1
    cut: float = 2.5
    line_search: bool = False
    min_size: float = 1.5


DEFAULT = Criteria()


@dataclass(frozen=True)
class SearchResult:
    """Where a search ended: the state, its log-likelihood, and how it got there."""

    state: Array
    log_likelihood: float
    iterations: int
    converged: bool

    @property
    def theta(self) -> Array:
        return moments_of(self.state)[0]

    @property
    def V(self) -> Array:
        return moments_of(self.state)[1]


@dataclass(frozen=True)
class _Window:
    """The pixels of an ellipse's 2.5σ region and their kernel weights N(x; θ, V)."""

    x: Array  # (n, 2) pixel coordinates (u, v)
    rows: NDArray[np.intp]
    columns: NDArray[np.intp]
    kernel: Array  # (n,)
    scale: float  # |V|^(γ/2)


def _window(shape: tuple[int, ...], theta: Array, V: Array, criteria: Criteria) -> _Window:
    """The pixels within ``cut`` standard deviations of θ along each of V's principal axes:
    with that cut the kernel's covariance is shrunk as a one-dimensional Gaussian's cut
    at 2.5σ (by 0.91), which the prefactor's γ ≈ 0.1 makes up for (eq. 17's fixed point)."""
    height, width = shape[:2]
    values, axes = np.linalg.eigh(V)
    extent = criteria.cut * np.abs(axes) @ np.sqrt(values)  # half the box around the region
    u0, u1 = (
        int(max(np.floor(theta[0] - extent[0]), 0)),
        int(min(np.ceil(theta[0] + extent[0]), width - 1)),
    )
    v0, v1 = (
        int(max(np.floor(theta[1] - extent[1]), 0)),
        int(min(np.ceil(theta[1] + extent[1]), height - 1)),
    )
    if u1 < u0 or v1 < v0:
        empty = np.zeros(0)
        return _Window(np.zeros((0, 2)), empty.astype(np.intp), empty.astype(np.intp), empty, 1.0)
    rows, columns = np.mgrid[v0 : v1 + 1, u0 : u1 + 1]
    x = np.stack([columns.ravel(), rows.ravel()], axis=1).astype(float)
    whitened = ((x - theta) @ axes) / np.sqrt(values)
    inside = np.all(np.abs(whitened) <= criteria.cut, axis=1)
    determinant = float(np.prod(values))
    mahalanobis = np.sum(whitened[inside] ** 2, axis=1)
    kernel = np.exp(-0.5 * mahalanobis) / (2 * np.pi * np.sqrt(determinant))
    return _Window(
        x[inside], rows.ravel()[inside], columns.ravel()[inside], kernel,
        determinant ** (criteria.gamma / 2),
    )  # fmt: skip


def histogram(bins: Bins, count: int, s: Array, criteria: Criteria = DEFAULT) -> Array:
    """r(I, s) of eq. 4: the kernel-weighted count of each bin in the ellipse of ``s``."""
    theta, V = moments_of(s)
    window = _window(bins.shape, theta, V, criteria)
    return _looks(bins, count, window)[1]


def _looks(bins: Bins, count: int, window: _Window) -> tuple[Bins, Array]:
    """The bin of each pixel of the window, and the window's histogram (eq. 4)."""
    values = bins[window.rows, window.columns]
    counts = np.bincount(values, weights=window.kernel, minlength=count).astype(np.float64)
    return values, window.scale * counts


def log_likelihood(features: Sequence[Feature], s: Array, criteria: Criteria = DEFAULT) -> float:
    """log L(s): the Bhattacharyya terms Σ √r_m √o_m / σ² of every feature (eqs. 5–6)."""
    theta, V = moments_of(s)
    window = _window(features[0].bins.shape, theta, V, criteria)
    return _log_likelihood(features, _all_looks(features, window))


def _all_looks(features: Sequence[Feature], window: _Window) -> list[tuple[Bins, Array]]:
    return [_looks(f.bins, f.count, window) for f in features]


def _log_likelihood(features: Sequence[Feature], looks: Sequence[tuple[Bins, Array]]) -> float:
    return sum(
        float(np.sum(np.sqrt(r * f.target))) / f.sigma**2
        for f, (_, r) in zip(features, looks, strict=True)
    )


def extended_mean_shift(
    features: Sequence[Feature], start: Array, criteria: Criteria = DEFAULT
) -> SearchResult:
    """The mode of the likelihood nearest ``start``: position and shape (seed §4.3).

    Each iteration weights the pixels of the current ellipse by ω_i = Σ √(o_m / r_m) over
    the features' bins (eq. 12), normalises ω_i N(x_i) into q_i (eq. 14), and moves to
    θ = Σ q_i x_i (eq. 16) and V = β Σ q_i (x_i − θ_k)(x_i − θ_k)ᵀ (eq. 17).  Raises
    ValueError when the start is not an ellipse.
    """
    s = np.asarray(start, dtype=float)
    theta, V = moments_of(s)
    state_of(theta, V)  # checks V
    beta = 1.0 / (1.0 - criteria.gamma)
    shape = features[0].bins.shape
    window = _window(shape, theta, V, criteria)
    looks = _all_looks(features, window)  # each window's histograms, made once
    current = _log_likelihood(features, looks)
    for iteration in range(1, criteria.max_iterations + 1):
        if len(window.kernel) == 0:
            return SearchResult(s, current, iteration - 1, False)
        weight = np.zeros(len(window.kernel))
        for f, (values, r) in zip(features, looks, strict=True):  # eq. 12, over the features
            ratio = np.divide(f.target, r, out=np.zeros_like(r), where=r > 0)
            weight += np.sqrt(ratio)[values] / f.sigma**2
        q = weight * window.kernel
        if q.sum() <= 0:
            return SearchResult(s, current, iteration - 1, False)
        q /= q.sum()  # eq. 14
        new_theta = q @ window.x  # eq. 16
        d = window.x - theta
        new_V = beta * (d * q[:, None]).T @ d  # eq. 17
        new_V = _bounded(new_V, criteria.min_size)
        step = state_of(new_theta, new_V)
        new_window = _window(shape, new_theta, new_V, criteria)
        new_looks = _all_looks(features, new_window)
        new = _log_likelihood(features, new_looks)
        halvings = 0
        while criteria.line_search and new < current and halvings < 5:
            step = (s + step) / 2  # halfway back along the step
            new_theta, new_V = moments_of(step)
            new_window = _window(shape, new_theta, new_V, criteria)
            new_looks = _all_looks(features, new_window)
            new = _log_likelihood(features, new_looks)
            halvings += 1
        moved = _outline_shift(theta, V, new_theta, new_V)
        s, theta, V, current = step, new_theta, new_V, new
        window, looks = new_window, new_looks
        if moved <= criteria.tolerance:
            return SearchResult(s, current, iteration, True)
    return SearchResult(s, current, criteria.max_iterations, False)


def _bounded(V: Array, least: float) -> Array:
    """V with each principal standard deviation at least ``least`` pixels."""
    values, vectors = np.linalg.eigh((V + V.T) / 2)
    return (vectors * np.maximum(values, least**2)) @ vectors.T


def _outline_shift(theta0: Array, V0: Array, theta1: Array, V1: Array) -> float:
    """The largest move of a point of the 1σ outline (8 points around the ellipse)."""
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles)])
    a = theta0[:, None] + np.linalg.cholesky(V0) @ circle
    b = theta1[:, None] + np.linalg.cholesky(V1) @ circle
    return float(np.max(np.linalg.norm(a - b, axis=0)))


def target_of(bins: Bins, count: int, s: Array, criteria: Criteria = DEFAULT) -> Array:
    """The target histogram o of the ellipse ``s`` on a first frame, summing to one."""
    r = histogram(bins, count, s, criteria)
    total = r.sum()
    if total <= 0:
        raise ValueError(f"the ellipse {np.round(s, 2).tolist()} holds no pixel of the image")
    return r / total
