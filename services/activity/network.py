"""The per-activity classifier: a small feed-forward network (seed §VIII, lines 6560–6610).

Three layers: the k selected features in, 10 hidden neurons, one output, the network's
estimate that the frame shows its activity.  Inputs are standardised with the training
data's mean and spread; the hidden layer is tanh, the output logistic; training
minimises the cross-entropy, the activity's frames weighted up, with a small L2
penalty by L-BFGS, and keeps the weights of the iteration that rates the validation
frames best, against over-fitting (seed lines 6714–6720).  "Best" counts the frames
on the wrong side of the firing threshold, as the seed's scoring does, not their
cross-entropy: a few validation frames unlike every training frame (another subject's
manner) have a cross-entropy that grows as the network grows sure, and stopping by it
kept networks stopped after a few iterations that missed many of their own training
frames.  Its prediction is a few small matrix products, so eleven networks cost
microseconds a frame.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import OptimizeResult, minimize

Array = NDArray[np.float64]

#: The arrays a trained network is, by name (see :meth:`FeedForwardNetwork.to_arrays`).
WEIGHTS = ("mean", "scale", "w1", "b1", "w2", "b2")
#: The cross-entropy's share of the validation loss: it only breaks ties between
#: iterations that rate the validation frames alike.
_TIE_BREAK = 1e-3


# Both through exp(−|x|), which cannot overflow: NumPy's float64 tanh is four times
# slower than its exp, and training spends its time here.
def tanh(x: Array) -> Array:
    e = np.exp(-2.0 * np.abs(x))
    return np.copysign((1.0 - e) / (1.0 + e), x)


def sigmoid(z: Array) -> Array:
    e = np.exp(-np.abs(z))
    return np.where(z >= 0, 1.0, e) / (1.0 + e)


class FeedForwardNetwork:
    """k inputs, ``hidden`` tanh neurons, one logistic output.

    Parameters
    ----------
    hidden : int
        Neurons of the hidden layer (seed: 10).
    alpha : float
        L2 penalty on the weights, per training frame.
    balance : float
        In [0, 1]: a positive frame weighs ``(negatives / positives) ** balance`` times a
        negative one.  0 is the plain cross-entropy, 1 gives both classes the same total
        weight; between them (0.5) fewer frames are missed than with 0 and fewer are
        ambiguous than with 1, an activity's frames being a tenth of all.
    max_iter : int
        Most L-BFGS iterations.
    patience : int
        Iterations without a better validation loss before training stops.
    random_state : int
        Seeds the initial weights.
    n_init : int
        Trainings from different initial weights (seeds ``random_state`` onwards); the
        one with the lowest validation loss is kept (the first, without validation).
    threshold : float
        Output over which the network fires (the seed's 0.7), for the validation loss.

    Attributes
    ----------
    mean_, scale_ : ndarray (k,)
        Input standardisation.
    w1_ : ndarray (k, hidden), b1_ : ndarray (hidden,)
    w2_ : ndarray (hidden,), b2_ : float
    n_iter_ : int
        Iterations of the kept weights.
    validation_loss_ : float
        Of the kept weights (nan without validation): the weighted share of validation
        frames on the wrong side of ``threshold``, plus a thousandth of their weighted
        cross-entropy, which breaks ties.
    """

    def __init__(
        self,
        hidden: int = 10,
        alpha: float = 1e-4,
        balance: float = 0.5,
        max_iter: int = 400,
        patience: int = 25,
        random_state: int = 0,
        n_init: int = 1,
        threshold: float = 0.7,
    ) -> None:
        for name, value, low in (("hidden", hidden, 1), ("max_iter", max_iter, 1),
                                 ("patience", patience, 1), ("n_init", n_init, 1)):  # fmt: skip
            if value < low:
                raise ValueError(f"{name} must be at least {low}, found {value}")
        if alpha < 0:
            raise ValueError(f"alpha must be at least 0, found {alpha}")
        if not 0 <= balance <= 1:
            raise ValueError(f"balance must be in [0, 1], found {balance}")
        if not 0 < threshold < 1:
            raise ValueError(f"threshold must be in (0, 1), found {threshold}")
        self.hidden = hidden
        self.alpha = alpha
        self.balance = balance
        self.max_iter = max_iter
        self.patience = patience
        self.random_state = random_state
        self.n_init = n_init
        self.threshold = threshold

    # -- parameters as one vector, for the optimiser --

    def _unpack(self, theta: Array, k: int) -> tuple[Array, Array, Array, float]:
        h = self.hidden
        w1 = theta[: k * h].reshape(k, h)
        b1 = theta[k * h : k * h + h]
        w2 = theta[k * h + h : k * h + 2 * h]
        return w1, b1, w2, float(theta[-1])

    def _loss(self, theta: Array, Z: Array, y: Array, weight: Array) -> tuple[float, Array]:
        w1, b1, w2, b2 = self._unpack(theta, Z.shape[1])
        hidden = tanh(Z @ w1 + b1)
        logit = hidden @ w2 + b2
        # log(1 + e^z) − y z, stably: the cross-entropy of a logistic output
        loss = np.logaddexp(0.0, logit) - y * logit
        total = float(weight @ loss) + 0.5 * self.alpha * float(w1.ravel() @ w1.ravel() + w2 @ w2)
        delta = weight * (sigmoid(logit) - y)  # ∂loss/∂logit
        back = np.outer(delta, w2) * (1.0 - hidden**2)
        gradient = np.concatenate(
            [
                (Z.T @ back + self.alpha * w1).ravel(),
                back.sum(axis=0),
                hidden.T @ delta + self.alpha * w2,
                [delta.sum()],
            ]
        )
        return total, gradient

    def fit(
        self, X: ArrayLike, y: ArrayLike, validation: tuple[ArrayLike, ArrayLike] | None = None
    ) -> FeedForwardNetwork:
        """Train on frames ``X`` (n, k) with targets ``y`` (n,) in {0, 1}.

        Positive and negative frames weigh the same in total.  With ``validation``,
        the weights kept are those of the iteration with the lowest validation loss.
        """
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        if X.ndim != 2 or len(X) != len(y) or len(X) == 0:
            raise ValueError(f"X must be (n, k) with n = len(y) > 0, found {X.shape}, {y.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X has values that are not finite")
        if not np.all((y == 0) | (y == 1)):
            raise ValueError("y must be 0 or 1")
        self.mean_ = X.mean(axis=0)
        self.scale_ = np.where(X.std(axis=0) > 1e-9, X.std(axis=0), 1.0)
        Z = (X - self.mean_) / self.scale_
        weight = self._balanced(y)
        k = X.shape[1]
        held_out = None
        if validation is not None:
            Xv = np.asarray(validation[0], dtype=float)
            yv = np.asarray(validation[1], dtype=float)
            held_out = ((Xv - self.mean_) / self.scale_, yv, self._balanced(yv))
        best: tuple[float, Array, int] | None = None
        for seed in range(self.random_state, self.random_state + self.n_init):
            run = self._train(Z, y, weight, held_out, seed)
            if best is None or run[0] < best[0]:  # nan (no validation) keeps the first
                best = run
        assert best is not None
        loss, theta, iterations = best
        self._set(theta, k)
        self.n_iter_ = iterations
        self.validation_loss_ = loss
        return self

    def _train(
        self,
        Z: Array,
        y: Array,
        weight: Array,
        held_out: tuple[Array, Array, Array] | None,
        seed: int,
    ) -> tuple[float, Array, int]:
        """One training from the initial weights of ``seed``: the validation loss, the
        weights and the iterations of the kept weights."""
        k, h = Z.shape[1], self.hidden
        rng = np.random.default_rng(seed)
        bound = np.sqrt(6.0 / (k + h))  # Glorot's uniform bounds
        theta0 = np.concatenate(
            [rng.uniform(-bound, bound, k * h), np.zeros(h), rng.uniform(-bound, bound, h), [0.0]]
        )
        best_loss, best_theta, best_iteration = np.inf, theta0, 0
        iteration = 0

        def watch(intermediate_result: OptimizeResult) -> None:
            nonlocal iteration, best_loss, best_theta, best_iteration
            iteration += 1
            if held_out is None:
                return
            Zv, yv, weight_v = held_out
            self._set(intermediate_result.x, k)
            loss = self._validation_loss(Zv, yv, weight_v)
            if loss < best_loss:
                best_loss, best_theta = loss, intermediate_result.x.copy()
                best_iteration = iteration
            elif iteration - best_iteration >= self.patience:
                raise StopIteration

        result = minimize(
            self._loss, theta0, args=(Z, y, weight), jac=True, method="L-BFGS-B",
            callback=watch, options={"maxiter": self.max_iter},
        )  # fmt: skip
        if held_out is None:
            return np.nan, result.x, iteration
        return float(best_loss), np.asarray(best_theta), best_iteration

    def _balanced(self, y: Array) -> Array:
        """Per-frame weights summing to 1, a positive's ``(negatives / positives) **
        balance`` times a negative's."""
        positives = float(y.sum())
        negatives = len(y) - positives
        if positives == 0 or negatives == 0:
            return np.full(len(y), 1.0 / len(y))
        weight = np.where(y == 1, (negatives / positives) ** self.balance, 1.0)
        return weight / weight.sum()

    def _set(self, theta: Array, k: int) -> None:
        w1, b1, w2, b2 = self._unpack(theta, k)
        self.w1_, self.b1_, self.w2_, self.b2_ = w1.copy(), b1.copy(), w2.copy(), b2

    def _logit(self, Z: Array) -> Array:
        """The output before the logistic, for standardised inputs ``Z``."""
        return tanh(Z @ self.w1_ + self.b1_) @ self.w2_ + self.b2_

    def _validation_loss(self, Z: Array, y: Array, weight: Array) -> float:
        logit = self._logit(Z)
        wrong = (sigmoid(logit) > self.threshold) != (y == 1)
        cross_entropy = np.logaddexp(0.0, logit) - y * logit
        return float(weight @ wrong) + _TIE_BREAK * float(weight @ cross_entropy)

    def predict_proba(self, X: ArrayLike) -> Array:
        """The output for each frame of ``X`` (n, k), in [0, 1]."""
        Z = (np.asarray(X, dtype=float) - self.mean_) / self.scale_
        return sigmoid(self._logit(Z))

    # -- as arrays, for a model file --

    def to_arrays(self) -> dict[str, Array]:
        return {
            "mean": self.mean_, "scale": self.scale_, "w1": self.w1_, "b1": self.b1_,
            "w2": self.w2_, "b2": np.array([self.b2_]),
        }  # fmt: skip

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Array]) -> FeedForwardNetwork:
        """A trained network from :meth:`to_arrays`' arrays.

        Raises
        ------
        ValueError
            An array is missing, of the wrong shape, or not finite.
        """
        missing = [name for name in WEIGHTS if name not in arrays]
        if missing:
            raise ValueError(f"network arrays missing: {', '.join(missing)}")
        w1 = np.asarray(arrays["w1"], dtype=float)
        if w1.ndim != 2:
            raise ValueError(f"w1 must be (k, hidden), found shape {w1.shape}")
        k, h = w1.shape
        expected = {"mean": (k,), "scale": (k,), "b1": (h,), "w2": (h,), "b2": (1,)}
        for name, shape in expected.items():
            found = np.shape(arrays[name])
            if found != shape:
                raise ValueError(f"{name} must have shape {shape}, found {found}")
        for name in WEIGHTS:
            if not np.all(np.isfinite(arrays[name])):
                raise ValueError(f"{name} has values that are not finite")
        network = cls(hidden=h)
        network.mean_ = np.asarray(arrays["mean"], dtype=float)
        network.scale_ = np.asarray(arrays["scale"], dtype=float)
        network.w1_, network.b1_ = w1, np.asarray(arrays["b1"], dtype=float)
        network.w2_ = np.asarray(arrays["w2"], dtype=float)
        network.b2_ = float(np.asarray(arrays["b2"])[0])
        return network
