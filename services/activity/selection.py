"""Feature selection per activity: MIFS, its Kwak–Choi variant, and HCFS.

Given many features, most irrelevant to any one activity, each activity's network is
fed the few that tell the most about it (seed §VI–VII, lines 6232–6520).

- :class:`MIFS`, Battiti's mutual-information feature selector: greedily add the feature
  maximising ``R(f) = I(C; f) − β Σ_s I(f; s)`` over the features ``s`` already selected
  (seed eq. 6), β = 0.1 as the seed chose (lines 6845–6880); with
  ``variant="kwak-choi"``, ``R₂(f) = I(C; f) − β Σ_s I(C; s)/H(s) · I(f; s)`` (seed
  eq. 11).  Selection stops at ``k`` features or when no feature adds information
  (``R ≤ 0``), which is why a large β selects few.
- :class:`HCFS`, the hill-climbing feature selector: a wrapper that greedily adds the
  feature with which a classifier does best on validation data (seed §VII-A), stopping at
  ``k`` or when no feature improves it.  The seed leaves "best" to its TEST; ours is the
  lowest balanced log-loss (:func:`balanced_log_loss`).  A count of frames over the firing
  threshold, tried first, is flat: once one feature rates every validation frame right
  no candidate can beat it, so the selection stopped at one or two features that held on
  4 validation sequences and not on the test's (a sit recognised on 51 % of its frames);
  the loss still ranks how far inside the threshold the outputs lie.

Mutual information and entropy are estimated from histograms (seed eq. 5): every feature
is cut into ``bins`` bins of equal counts, the class is its own value.  The seed does not
give its bin count; :data:`BINS` is ours.  Finer bins make the redundancy ``I(f; s)`` of
two related features large (up to log₂ bins: 3.3 bits at 10) beside a feature's
relevance to one activity (at most H(C), under 0.5 bits for one activity among 11), so
that with β = 0.1 MIFS stops after 7 features on average at 10 bins and 5 at 20 instead
of the 10 asked for (``bench/activity.py`` measures it).

Both selectors follow scikit-learn (:class:`~sklearn.feature_selection.SelectorMixin`):
``fit(X, y)`` returns the selector, ``transform`` keeps the selected columns, and the
learned ``selected_`` lists them in the order they were chosen.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.feature_selection import SelectorMixin

Array = NDArray[np.float64]
Codes = NDArray[np.int64]

#: Histogram bins per feature of the mutual-information estimates.
BINS = 5


def _samples(X: ArrayLike, what: str = "X") -> Array:
    """``X`` as a finite (samples, features) array; a ValueError naming ``what`` if not."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"{what} must be 2-dimensional (samples, features), found shape {X.shape}")
    bad = int(np.count_nonzero(~np.isfinite(X).all(axis=1)))
    if bad:
        raise ValueError(f"{what}: {bad} of {len(X)} samples hold a value that is not finite")
    return X


def discretise(X: ArrayLike, bins: int = BINS) -> Codes:
    """Each column of ``X`` (n, d) cut into at most ``bins`` bins of equal counts, as
    codes 0…bins−1; a column of at most ``bins`` distinct values (a binary feature, a
    constant) keeps one code per value."""
    X = _samples(X)
    if bins < 2:
        raise ValueError(f"bins must be at least 2, found {bins}")
    codes = np.empty(X.shape, dtype=np.int64)
    quantiles = np.linspace(0, 1, bins + 1)[1:-1]
    for j in range(X.shape[1]):
        values, inverse = np.unique(X[:, j], return_inverse=True)
        if len(values) <= bins:  # a discrete feature: each value its own bin
            codes[:, j] = inverse
            continue
        edges = np.unique(np.quantile(X[:, j], quantiles))
        codes[:, j] = np.searchsorted(edges, X[:, j], side="right")
    return codes


def entropy(a: Codes) -> float:
    """H(A) in bits of a discrete variable given by its codes."""
    p = np.bincount(a) / len(a)
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


def mutual_information(a: Codes, b: Codes) -> float:
    """I(A; B) in bits from the joint histogram of two discrete variables (seed eq. 5)."""
    if len(a) != len(b):
        raise ValueError(f"the variables have {len(a)} and {len(b)} samples")
    width = int(b.max()) + 1
    cells = (int(a.max()) + 1) * width
    joint = np.bincount(a * width + b, minlength=cells).reshape(-1, width) / len(a)
    pa, pb = joint.sum(axis=1), joint.sum(axis=0)
    nonzero = joint > 0
    ratio = joint[nonzero] / np.outer(pa, pb)[nonzero]
    return float(max(0.0, (joint[nonzero] * np.log2(ratio)).sum()))


def _class_codes(y: ArrayLike) -> Codes:
    _, codes = np.unique(np.asarray(y), return_inverse=True)
    return codes.astype(np.int64)


def _check_k(k: int) -> None:
    if not isinstance(k, int | np.integer) or k < 1:
        raise ValueError(f"k must be a positive number of features, found {k!r}")


class MIFS(SelectorMixin, BaseEstimator):
    """Mutual information feature selector (Battiti), or Kwak and Choi's variant.

    Parameters
    ----------
    k : int
        Most features to select.
    beta : float
        Weight of the information a feature shares with those selected, ≥ 0 (seed: 0.1).
    variant : {"battiti", "kwak-choi"}
        Seed eq. 6 or eq. 11.
    bins : int
        Histogram bins per feature.

    Attributes
    ----------
    selected_ : ndarray of int
        Column indices, in the order they were selected.
    scores_ : ndarray
        ``R`` of each selected feature when it was chosen, bits.
    relevance_ : ndarray (d,)
        ``I(C; f)`` of every feature, bits.
    n_features_in_ : int
    """

    def __init__(
        self,
        k: int = 5,
        beta: float = 0.1,
        variant: Literal["battiti", "kwak-choi"] = "battiti",
        bins: int = BINS,
    ) -> None:
        self.k = k
        self.beta = beta
        self.variant = variant
        self.bins = bins

    def fit(self, X: ArrayLike, y: ArrayLike) -> MIFS:
        _check_k(self.k)
        if not self.beta >= 0:
            raise ValueError(f"beta must be at least 0, found {self.beta}")
        if self.variant not in ("battiti", "kwak-choi"):
            raise ValueError(f"variant must be 'battiti' or 'kwak-choi', found {self.variant!r}")
        codes = discretise(X, self.bins)
        c = _class_codes(y)
        if len(c) != len(codes):
            raise ValueError(f"X has {len(codes)} samples, y {len(c)}")
        d = codes.shape[1]
        self.n_features_in_ = d
        self.relevance_ = np.array([mutual_information(c, codes[:, j]) for j in range(d)])
        penalty = np.zeros(d)  # Σ_s (weight of s) · I(f; s)
        selected: list[int] = []
        scores: list[float] = []
        while len(selected) < min(self.k, d):
            score = self.relevance_ - self.beta * penalty
            score[selected] = -np.inf
            best = int(np.argmax(score))
            if selected and score[best] <= 0:  # no feature adds information
                break
            selected.append(best)
            scores.append(float(score[best]))
            weight = 1.0
            if self.variant == "kwak-choi":  # I(C; s) / H(s), seed eq. 11
                h = entropy(codes[:, best])
                weight = self.relevance_[best] / h if h > 0 else 0.0
            penalty += weight * np.array(
                [mutual_information(codes[:, best], codes[:, j]) for j in range(d)]
            )
        self.selected_ = np.array(selected, dtype=int)
        self.scores_ = np.array(scores)
        return self

    def _get_support_mask(self) -> NDArray[np.bool_]:
        mask = np.zeros(self.n_features_in_, dtype=bool)
        mask[self.selected_] = True
        return mask


class Classifier(Protocol):
    def fit(self, X: Any, y: Any, validation: Any = ...) -> Any: ...

    def predict_proba(self, X: Any) -> Array: ...


#: Outputs are clipped this far from 0 and 1 before their logarithm: one confident
#: mistake then costs ``−log 1e−6 ≈ 14`` rather than infinity.
_CLIP = 1e-6


def balanced_log_loss(y: ArrayLike, output: ArrayLike) -> float:
    """Mean of the cross-entropy on the positives and on the negatives (each class counts
    alike, however few frames it has), the outputs being the probability of the positive
    class; 0.0 without frames."""
    y = np.asarray(y).astype(bool)
    p = np.clip(np.asarray(output, dtype=float), _CLIP, 1.0 - _CLIP)
    losses = [-np.log(p[y]).mean() if y.any() else None,
              -np.log(1.0 - p[~y]).mean() if (~y).any() else None]  # fmt: skip
    known = [float(v) for v in losses if v is not None]
    return float(np.mean(known)) if known else 0.0


class HCFS(SelectorMixin, BaseEstimator):
    """Hill-climbing feature selector: greedy forward selection wrapped around a classifier,
    each candidate set scored by the classifier's balanced log-loss on the validation data.

    Parameters
    ----------
    estimator : callable
        Makes a fresh binary classifier with ``fit(X, y, validation=(Xv, yv))`` and
        ``predict_proba(X)`` (the probability of the positive class, (n,)).
    k : int
        Most features to select.

    Attributes
    ----------
    selected_ : ndarray of int
        Column indices, in the order they were selected.
    losses_ : ndarray
        Validation balanced log-loss (:func:`balanced_log_loss`) after each addition.
    n_features_in_ : int
    """

    def __init__(self, estimator: Callable[[], Classifier], k: int = 5) -> None:
        self.estimator = estimator
        self.k = k

    def fit(
        self,
        X: ArrayLike,
        y: ArrayLike,
        validation: tuple[ArrayLike, ArrayLike] | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> HCFS:
        """Select on ``(X, y)``, scoring each candidate set on ``validation`` (default: the
        training data itself); ``progress(done, total)`` is called after each candidate."""
        _check_k(self.k)
        X = _samples(X)
        y = np.asarray(y, dtype=float)
        if validation is None:
            Xv, yv = X, y
        else:
            Xv, yv = _samples(validation[0], "validation X"), np.asarray(validation[1], dtype=float)
        if Xv.shape[1] != X.shape[1]:
            raise ValueError(
                f"validation has {Xv.shape[1]} features, the training data {X.shape[1]}"
            )
        d = X.shape[1]
        self.n_features_in_ = d
        selected: list[int] = []
        losses: list[float] = []
        total = sum(d - i for i in range(min(self.k, d)))
        done = 0
        while len(selected) < min(self.k, d):
            best, best_candidate = np.inf, -1
            for j in range(d):
                if j in selected:
                    continue
                columns = [*selected, j]
                model = self.estimator()
                model.fit(X[:, columns], y, validation=(Xv[:, columns], yv))
                loss = balanced_log_loss(yv, model.predict_proba(Xv[:, columns]))
                if loss < best:
                    best, best_candidate = loss, j
                done += 1
                if progress is not None:
                    progress(done, total)
            if best_candidate < 0:  # every loss was NaN
                raise ValueError(
                    f"no candidate of {len(selected) + 1} features gave a finite validation "
                    "loss: the estimator's outputs are not finite"
                )
            if losses and best >= losses[-1]:  # adding a feature no longer helps
                break
            selected.append(best_candidate)
            losses.append(best)
        self.selected_ = np.array(selected, dtype=int)
        self.losses_ = np.array(losses)
        return self

    def _get_support_mask(self) -> NDArray[np.bool_]:
        mask = np.zeros(self.n_features_in_, dtype=bool)
        mask[self.selected_] = True
        return mask
