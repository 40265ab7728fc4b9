"""Bayesian tracking schemes over the kernel observation model (Zivkovic et al., seed §5).

The motion model is the seed's random walk p(s_t | s_t−1) = N(s_t; s_t−1, Q) with Q
diagonal (§3).  The four schemes follow filterpy's shape (``predict`` then ``update``):

* :class:`KalmanTracker` (§5.1): the Laplace approximation replaces the likelihood by a
  Gaussian at the mode the extended mean-shift finds from the predicted mean, with the
  covariance from the likelihood's curvature there; the Kalman equations 18–22 do the rest;
* :class:`MixtureKalmanTracker` (§5.2): the likelihood as a mixture of such Gaussians at the
  modes found from K starts;
* :class:`BootstrapParticleFilter` (§5.3): particles moved by the random walk and weighted
  by the likelihood;
* :class:`MeanShiftParticleFilter` (§5.3): particles moved by the random walk times the
  mixture of modes, the proposal the seed introduces.

:func:`overlap` is the seed's measure of a track against the truth (eq. 31): the area
both an ellipse and a box cover over the area either covers.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from common.messages.geometry import Box2
from services.perception.kernel import (
    DEFAULT,
    Array,
    Criteria,
    Features,
    SearchResult,
    extended_mean_shift,
    log_likelihoods,
    moments_of,
    observe,
)

#: Standard deviations of the random walk per frame: position (pixels), then scale_x,
#: scale_y and skew (pixels of the Cholesky factor).  Set by hand, the live person
#: tracker's; :func:`random_walk_from` estimates them from tracks (bench/kernel.py does).
MOTION = np.array([4.0, 4.0, 0.6, 0.6, 0.4])
#: Steps of the second differences that measure the likelihood's curvature.
CURVATURE_STEPS = np.array([1.0, 1.0, 0.5, 0.5, 0.5])
#: The particle filters' criteria: a histogram samples at most 500 pixels, half a single
#: search's budget, and a mode search stops once its outline moves less than 0.2 px, four
#: times a single search's tolerance.  The filter weighs hundreds of hypotheses, so each
#: may be measured more coarsely, and the proposal's modes only centre the particles'
#: moves, which spread by their covariance: the tracks are as good (bench/kernel.py) in
#: two thirds of the iterations, where the Kalman filter, which rests on one search, lost
#: ground on colour alone with 500 samples.
PARTICLE_CRITERIA = Criteria(max_samples=500, tolerance=0.2)


@dataclass(frozen=True)
class Laplace:
    """The likelihood as a Gaussian: its mode m(z) and covariance R(z) (seed §5.1)."""

    mode: Array
    covariance: Array
    log_likelihood: float
    iterations: int


def laplace(features: Features, start: Array, criteria: Criteria = DEFAULT) -> Laplace:
    """The mode nearest ``start`` and the inverse of the likelihood's curvature there,
    axis by axis (second differences; a flat or concave-up axis gets a wide variance)."""
    seen = observe(features)
    return laplace_at(seen, extended_mean_shift(seen, start, criteria), criteria)


#: The states around a mode where the curvature is measured: + and − each step.
_AROUND = np.vstack([np.diag(CURVATURE_STEPS), -np.diag(CURVATURE_STEPS)])


def laplace_at(features: Features, found: SearchResult, criteria: Criteria = DEFAULT) -> Laplace:
    """:func:`laplace` at the end of a search already made."""
    s, centre = found.state, found.log_likelihood
    around = log_likelihoods(features, s + _AROUND, criteria)
    up, down = around[: len(s)], around[len(s) :]
    curvature = -(up - 2 * centre + down) / CURVATURE_STEPS**2
    variances = np.where(curvature > 1e-6, 1.0 / np.maximum(curvature, 1e-6), 1e6)
    return Laplace(s, np.diag(variances), centre, found.iterations)


class KalmanTracker:
    """The mean-shift Kalman filter (seed §5.1), filterpy-style.

    Parameters
    ----------
    start : ndarray (5,)
        The first frame's state (from its ground truth or a detection).
    Q : ndarray (5,) or (5, 5), optional
        Motion noise: standard deviations per frame (:data:`MOTION`) or a covariance.
    criteria : Criteria

    Attributes
    ----------
    x : ndarray (5,)
        The state's mean.
    P : ndarray (5, 5)
        Its covariance.
    last_ : Laplace or None
        The last update's approximation of the likelihood.
    """

    def __init__(self, start: Array, Q: Array | None = None, criteria: Criteria = DEFAULT) -> None:
        self.x = np.asarray(start, dtype=float).copy()
        self.Q = _motion(Q)
        self.P = self.Q.copy()
        self.criteria = criteria
        self.last_: Laplace | None = None

    def predict(self) -> None:
        """Eq. 18 with A = I: the mean stays, the covariance grows by Q."""
        self.P = self.P + self.Q

    def update(self, features: Features) -> Array:
        """Eqs. 20–22 with the Laplace approximation searched from the predicted mean."""
        seen = laplace(features, self.x, self.criteria)
        self.x, self.P, _ = _kalman(self.x, self.P, seen)
        self.last_ = seen
        return self.x


def random_walk_from(tracks: Iterable[Array]) -> Array:
    """The random walk's standard deviations per frame estimated from data, as the seed
    estimates its diagonal Q (§3): the root mean square of each state variable's change
    from one frame to the next, over tracks of states (each (frames, 5), in frame order)."""
    steps = []
    for k, track in enumerate(tracks):
        states = np.asarray(track, dtype=float)
        if states.ndim != 2 or states.shape[1] != 5:
            raise ValueError(f"track {k} must be states of 5 values, (frames, 5), got "
                             f"shape {states.shape}")  # fmt: skip
        if not np.all(np.isfinite(states)):
            raise ValueError(f"track {k} has a state that is not finite (NaN or infinite)")
        steps.append(np.diff(states, axis=0))
    changes = np.vstack(steps) if steps else np.empty((0, 5))
    if not len(changes):
        raise ValueError("the random walk needs a track of two frames or more")
    return np.sqrt(np.mean(changes**2, axis=0))


def _motion(Q: Array | None) -> Array:
    """The random walk's covariance: Q itself, or from standard deviations (:data:`MOTION`)."""
    noise = MOTION if Q is None else np.asarray(Q, dtype=float)
    return np.diag(noise**2) if noise.ndim == 1 else noise


def _kalman(mean: Array, P: Array, seen: Laplace) -> tuple[Array, Array, Array]:
    """Eqs. 20–22 with C = I: the updated mean and covariance, and the innovation's
    covariance P + R."""
    S = P + seen.covariance
    gain = P @ np.linalg.inv(S)
    return mean + gain @ (seen.mode - mean), (np.eye(len(mean)) - gain) @ P, S


def overlap(state: Array, box: Box2, shape: tuple[int, int]) -> float:
    """|R_e ∩ R_gt| / |R_e ∪ R_gt| in pixels of an image of ``shape`` (rows, columns),
    the ellipse being the state's 2σ region (a uniform ellipse's outline; eq. 31)."""
    theta, V = moments_of(state)
    reach = 2.0 * np.sqrt(np.diag(V))  # the 2σ ellipse's half box
    # only the pixels of the box around both regions can be in either
    u0 = max(int(min(theta[0] - reach[0], box.u)), 0)
    v0 = max(int(min(theta[1] - reach[1], box.v)), 0)
    u1 = min(int(np.ceil(max(theta[0] + reach[0], box.u + box.width))) + 1, shape[1])
    v1 = min(int(np.ceil(max(theta[1] + reach[1], box.v + box.height))) + 1, shape[0])
    if u1 <= u0 or v1 <= v0:
        return 0.0
    rows, columns = np.mgrid[v0:v1, u0:u1]
    d = np.stack([columns - theta[0], rows - theta[1]], axis=-1)
    inside = np.sum(d @ np.linalg.inv(V) * d, axis=-1) <= 4.0
    truth = np.zeros(inside.shape, bool)
    bu, bv = max(round(box.u), 0), max(round(box.v), 0)
    truth[max(bv - v0, 0) : round(box.v + box.height) - v0,
          max(bu - u0, 0) : round(box.u + box.width) - u0] = True  # fmt: skip
    union = np.count_nonzero(inside | truth)
    return np.count_nonzero(inside & truth) / union if union else 0.0


@dataclass
class Component:
    """One Gaussian of a mixture: its weight, mean and covariance."""

    weight: float
    mean: Array
    covariance: Array


class MixtureKalmanTracker:
    """The mixture Kalman filter (seed §5.2): the likelihood as a mixture of the Laplace
    approximations at the modes found from K starts, each start drawn from the prediction
    with probability α and uniformly over the image otherwise (eq. 23); the K × K(z)
    updated components are cut back to K by sampling them by weight.

    Parameters
    ----------
    start : ndarray (5,)
    modes : int
        K (seed: 5).
    alpha : float
        α of eq. 23 (seed: 0.9).
    Q, criteria : as :class:`KalmanTracker`'s
    seed : int
        Seeds the starts and the sampling of components.

    Attributes
    ----------
    components_ : list of Component
    x : ndarray (5,)
        The mean of the heaviest component: the estimate.
    """

    def __init__(
        self,
        start: Array,
        modes: int = 5,
        alpha: float = 0.9,
        Q: Array | None = None,
        criteria: Criteria = DEFAULT,
        seed: int = 0,
    ) -> None:
        if modes < 1 or not 0 <= alpha <= 1:
            raise ValueError(
                f"modes must be at least 1 and alpha in [0, 1], found {modes}, {alpha}"
            )
        self.Q = _motion(Q)
        self.modes, self.alpha, self.criteria = modes, alpha, criteria
        self.rng = np.random.default_rng(seed)
        self.x = np.asarray(start, dtype=float).copy()
        self.components_ = [Component(1.0, self.x.copy(), self.Q.copy())]

    def predict(self) -> None:
        """Every component's covariance grows by Q (A = I)."""
        for c in self.components_:
            c.covariance = c.covariance + self.Q

    def update(self, features: Features) -> Array:
        """Modes from K starts, the K × K(z) Kalman updates, K of them kept by weight."""
        found = self._modes(features)
        rho = _mode_weights(found)
        updated = []
        for c in self.components_:
            for m, r in zip(found, rho, strict=True):
                mean, covariance, S = _kalman(c.mean, c.covariance, m)
                weight = c.weight * r * _gaussian(m.mode, c.mean, S)  # π_ij
                updated.append(Component(weight, mean, covariance))
        weights = np.array([c.weight for c in updated])
        if not np.any(weights > 0):  # every mode far from every component: trust the modes
            weights = np.repeat(rho, len(self.components_))
        weights /= weights.sum()
        chosen = self.rng.choice(len(updated), size=self.modes, p=weights)
        kept: dict[int, float] = {}
        for i in chosen:
            kept[int(i)] = kept.get(int(i), 0.0) + 1.0 / self.modes
        self.components_ = [
            Component(w, updated[i].mean, updated[i].covariance) for i, w in kept.items()
        ]
        self.x = max(self.components_, key=lambda c: c.weight).mean.copy()
        return self.x

    def _modes(self, features: Features) -> list[Laplace]:
        weights = np.array([c.weight for c in self.components_])
        weights /= weights.sum()

        pick = _picker(self.rng, weights)

        def predicted() -> Array:
            c = self.components_[pick()]
            return _valid(_draw(self.rng, c.mean, np.linalg.cholesky(c.covariance)))

        best = self.components_[int(np.argmax(weights))].mean
        return modes_from(
            features, self.modes, self.alpha, predicted, best, self.rng, self.criteria
        )


def modes_from(
    features: Features,
    count: int,
    alpha: float,
    predicted: Callable[[], Array],
    shape: Array,
    rng: np.random.Generator,
    criteria: Criteria = DEFAULT,
) -> list[Laplace]:
    """The distinct modes of the likelihood found from ``count`` starts drawn as eq. 23:
    from the prediction (``predicted()``) with probability α, else anywhere in the image
    in the shape of the state ``shape``; a search that comes or ends within 2 px of a mode
    found already stops there and counts as that mode (most starts climb the same hill;
    only a new mode's curvature is measured)."""
    seen = observe(features)
    height, width = seen.bins[0].shape[:2]
    found: list[Laplace] = []
    for _ in range(count):
        if rng.random() < alpha:
            start = predicted()
        else:
            start = np.asarray(shape, dtype=float).copy()
            start[:2] = rng.uniform([0, 0], [width, height])
        known = np.array([f.mode for f in found]) if found else None
        end = extended_mean_shift(seen, start, criteria, known=known, join=2.0)
        if end.joined is None:
            found.append(laplace_at(seen, end, criteria))
    return found


def _mode_weights(found: Sequence[Laplace]) -> Array:
    """ρ_j of eq. 24: each mode's share by its likelihood."""
    logs = np.array([m.log_likelihood for m in found])
    rho = np.exp(logs - logs.max())
    return rho / rho.sum()


def _gaussian(x: Array, mean: Array, covariance: Array) -> float:
    return float(np.exp(_log_gaussian(x, mean, covariance)))


def _log_gaussian(x: Array, mean: Array, covariance: Array) -> Array:
    """log N(x; mean, covariance), row by row where x or mean has rows, for one covariance
    or a stack of them (one per leading index of the rows)."""
    return _log_normal(np.asarray(x - mean), np.linalg.cholesky(covariance))


def _log_normal(d: Array, factor: NDArray[np.floating]) -> Array:
    """log N(d; 0, L Lᵀ) of one vector d (k,) or of rows (…, n, k), for the lower Cholesky
    factor L (…, k, k): one solve with the factors of a whole stack, whose diagonals give the
    determinants, instead of an inverse and a determinant per covariance (the proposal's
    mixture has six)."""
    rows = d[None] if d.ndim == 1 else d
    z = np.linalg.solve(factor, np.swapaxes(rows, -1, -2))  # L z = dᵀ, (…, k, n)
    half_log_det = np.log(np.diagonal(factor, axis1=-2, axis2=-1)).sum(axis=-1)
    out = (-0.5 * np.sum(z**2, axis=-2) - half_log_det[..., None]
           - 0.5 * d.shape[-1] * np.log(2 * np.pi))  # fmt: skip
    return out[..., 0] if d.ndim == 1 else out


class BootstrapParticleFilter:
    """The bootstrap particle filter (seed §5.3): particles drawn from the random walk,
    weighted by the likelihood, resampled when their effective number falls below half.

    Parameters
    ----------
    start : ndarray (5,)
    particles : int
        N (the seed's comparison: 200).
    Q : ndarray (5,) or (5, 5), optional
        As :class:`KalmanTracker`'s.
    criteria : Criteria
        Default :data:`PARTICLE_CRITERIA`.
    seed : int
        Seeds the sampling.

    Attributes
    ----------
    particles_ : ndarray (N, 5)
    weights_ : ndarray (N,)
        Normalised importance weights.
    x : ndarray (5,)
        The weighted mean of the particles: the estimate.
    """

    def __init__(
        self,
        start: Array,
        particles: int = 200,
        Q: Array | None = None,
        criteria: Criteria = PARTICLE_CRITERIA,
        seed: int = 0,
    ) -> None:
        if particles < 1:
            raise ValueError(f"particles must be at least 1, found {particles}")
        self.Q = _motion(Q)
        self._walk = np.linalg.cholesky(self.Q)  # Q's factor, for every frame's draws
        self.criteria = criteria
        self.rng = np.random.default_rng(seed)
        self.particles_ = np.tile(np.asarray(start, dtype=float), (particles, 1))
        self.weights_ = np.full(particles, 1.0 / particles)
        self.x = np.asarray(start, dtype=float).copy()

    def predict(self) -> None:
        """Each particle takes a step of the random walk (eq. 29's proposal)."""
        self.particles_ = _valid(_draw(self.rng, self.particles_, self._walk))

    def update(self, features: Features) -> Array:
        """Weights ∝ the likelihood of each particle; the estimate; resampling if needed."""
        logs = log_likelihoods(features, self.particles_, self.criteria)
        weights = self.weights_ * np.exp(logs - logs.max())
        self.weights_ = weights / weights.sum()
        self.x = self.weights_ @ self.particles_
        self._resample()
        return self.x

    def _resample(self) -> None:
        """Systematic resampling once the effective number of particles is below half."""
        if 1.0 / np.sum(self.weights_**2) < len(self.weights_) / 2:
            chosen = systematic(self.weights_, self.rng)
            self.particles_ = self.particles_[chosen]
            self.weights_ = np.full(len(chosen), 1.0 / len(chosen))


class MeanShiftParticleFilter(BootstrapParticleFilter):
    """The particle filter with the mean-shift proposal (seed §5.3): each particle moves by
    the product of its random walk and the likelihood's mixture of Laplace approximations
    (the modes of :class:`MixtureKalmanTracker`), a share ``defensive`` of them by the
    random walk alone so that no region the modes miss gets a zero proposal; the weights
    are w ← w · p(z | s) p(s | s′) / q(s | s′, z) (eq. 28).

    Parameters
    ----------
    start, particles, Q, criteria, seed : as :class:`BootstrapParticleFilter`'s
    modes, alpha : as :class:`MixtureKalmanTracker`'s
    defensive : float
        The random walk's share of the proposal.
    """

    def __init__(
        self,
        start: Array,
        particles: int = 200,
        modes: int = 5,
        alpha: float = 0.9,
        defensive: float = 0.1,
        Q: Array | None = None,
        criteria: Criteria = PARTICLE_CRITERIA,
        seed: int = 0,
    ) -> None:
        super().__init__(start, particles, Q, criteria, seed)
        self.modes, self.alpha, self.defensive = modes, alpha, defensive
        self._walk_inverse = np.linalg.inv(self.Q)
        self._previous = self.particles_.copy()

    def predict(self) -> None:
        """The proposal needs the frame: the move happens in :meth:`update`."""
        self._previous = self.particles_.copy()

    def update(self, features: Features) -> Array:
        seen = observe(features)  # once for the searches and the particles
        found = self._modes(seen)
        before = self._previous
        n, dim = before.shape
        # each mode's product with the random walk from a particle is a Gaussian whose
        # covariance does not depend on the particle; the random walk alone is the last
        Q_inv = self._walk_inverse
        modes = np.array([m.mode for m in found])  # (M, dim)
        R = np.array([m.covariance for m in found])  # (M, dim, dim)
        R_inv = np.linalg.inv(R)
        P = np.linalg.inv(Q_inv + R_inv)
        # P (Q⁻¹ s′ + R⁻¹ m), (M, n, dim)
        means = (before @ Q_inv + (R_inv @ modes[:, :, None])[:, None, :, 0]) @ P
        logs = np.log(_mode_weights(found))[:, None] + _log_gaussian(modes[:, None], before,
                                                                     self.Q + R)  # fmt: skip
        share = np.exp(logs - np.max(logs, axis=0)).T  # (n, modes)
        share = (1 - self.defensive) * share / share.sum(axis=1, keepdims=True)
        mixture = np.hstack([share, np.full((n, 1), self.defensive)])
        covariances = np.concatenate([P, self.Q[None]])
        component_means = np.concatenate([means, before[None]])  # (components, n, dim)
        # each particle draws its component, then its move
        chosen = (self.rng.random((n, 1)) > np.cumsum(mixture, axis=1)).sum(axis=1)
        chosen = np.minimum(chosen, len(covariances) - 1)
        factors = np.linalg.cholesky(covariances)
        noise = self.rng.standard_normal((n, dim))
        moved = component_means[chosen, np.arange(n)] + np.einsum(
            "nij,nj->ni", factors[chosen], noise
        )
        moved = _valid(moved)
        proposal = np.sum(
            mixture.T * np.exp(_log_normal(moved[None] - component_means, factors)), axis=0
        )
        likelihood = log_likelihoods(seen, moved, self.criteria)
        prior = _log_normal(moved - before, self._walk)
        log_weights = (
            np.log(np.maximum(self.weights_, 1e-300)) + likelihood + prior
            - np.log(np.maximum(proposal, 1e-300))
        )  # fmt: skip
        weights = np.exp(log_weights - log_weights.max())  # eq. 28
        self.particles_ = moved
        self.weights_ = weights / weights.sum()
        self.x = self.weights_ @ self.particles_
        self._resample()
        return self.x

    def _modes(self, features: Features) -> list[Laplace]:
        pick = _picker(self.rng, self.weights_)

        def predicted() -> Array:
            return _valid(_draw(self.rng, self._previous[pick()], self._walk))

        return modes_from(
            features, self.modes, self.alpha, predicted, self.x, self.rng, self.criteria
        )


def _draw(rng: np.random.Generator, mean: Array, factor: NDArray[np.floating]) -> Array:
    """A draw from N(mean, L Lᵀ) for the mean, or for each of its rows, by the lower
    Cholesky factor L (NumPy's multivariate_normal factors the covariance anew each call)."""
    noise = rng.standard_normal(np.shape(mean))
    return mean + noise @ factor.T


def _picker(rng: np.random.Generator, weights: Array) -> Callable[[], int]:
    """Draws of an index by ``weights``, each as ``rng.choice(len(weights), p=weights)``
    draws it (the same cumulative sum and one uniform: the same stream), without summing
    and checking the weights anew at each draw."""
    cdf = np.cumsum(weights)
    cdf /= cdf[-1]
    return lambda: int(cdf.searchsorted(rng.random(), side="right"))


def _valid(states: Array, least: float = 1.0) -> Array:
    """A state, or rows of them, whose scales stay positive (a random walk may cross zero)."""
    out = states.copy()
    out[..., 2:4] = np.maximum(out[..., 2:4], least)
    return out


def systematic(weights: Array, rng: np.random.Generator) -> NDArray[np.intp]:
    """Systematic resampling: N evenly spaced draws from the weights' cumulative sum."""
    n = len(weights)
    positions = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(np.cumsum(weights), positions), n - 1)
