"""Feature selection: MIFS, Kwak–Choi and HCFS on data whose informative features are known."""

from __future__ import annotations

import numpy as np
import pytest

from services.activity.network import FeedForwardNetwork
from services.activity.selection import (
    HCFS,
    MIFS,
    balanced_log_loss,
    discretise,
    entropy,
    mutual_information,
)

# -- a data set with known informative, redundant and useless features -------------------


def twins(seed: int = 0, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Feature 0 tells most about the class c, feature 1 is its twin (a copy with a trace
    of noise), feature 2 another, independent view of c (a fifth of it flipped),
    features 3–9 noise."""
    rng = np.random.default_rng(seed)
    c = rng.integers(0, 2, n)
    informative = c + rng.normal(0, 0.5, n)
    twin = informative + rng.normal(0, 0.01, n)
    other = np.where(rng.random(n) < 0.2, 1 - c, c) + rng.normal(0, 0.3, n)
    return np.column_stack([informative, twin, other, rng.normal(size=(n, 7))]), c


X, C = twins()


def test_mifs_takes_the_most_informative_feature_then_the_other_view_not_the_twin():
    mifs = MIFS(k=2, beta=1.0).fit(X, C)
    assert len(mifs.selected_) == 2
    assert mifs.selected_[0] in (0, 1)
    assert mifs.selected_[1] == 2
    # relevance: the informative pair, then the other view, then the noise
    relevance = mifs.relevance_
    assert relevance.shape == (10,)
    assert min(relevance[0], relevance[1]) > relevance[2] > 3 * relevance[3:].max()
    assert mifs.scores_[0] == pytest.approx(relevance[mifs.selected_[0]])
    assert 0 < mifs.scores_[1] < relevance[2]  # it shares a little with the first
    assert mifs.n_features_in_ == 10


def test_without_the_redundancy_penalty_the_twin_comes_second():
    mifs = MIFS(k=2, beta=0.0).fit(X, C)
    assert sorted(mifs.selected_) == [0, 1]
    np.testing.assert_allclose(mifs.scores_, mifs.relevance_[mifs.selected_])


def test_kwak_choi_also_avoids_the_twin():
    mifs = MIFS(k=2, beta=1.0, variant="kwak-choi").fit(X, C)
    assert mifs.selected_[0] in (0, 1)
    assert mifs.selected_[1] == 2
    # its penalty is weighted by I(C; s)/H(s) < 1, so the other view keeps more of its score
    battiti = MIFS(k=2, beta=1.0).fit(X, C)
    assert battiti.scores_[1] < mifs.scores_[1] <= mifs.relevance_[2]


def test_selection_stops_when_no_feature_adds_information():
    assert list(MIFS(k=5, beta=1.0).fit(X, C).selected_) == list(
        MIFS(k=2, beta=1.0).fit(X, C).selected_
    )  # the twin and the noise cost more than they tell
    mifs = MIFS(k=5, beta=20.0).fit(X, C)
    assert len(mifs.selected_) == 1 and len(mifs.scores_) == 1
    assert mifs.selected_[0] in (0, 1)
    # the first feature is taken even from noise alone
    rng = np.random.default_rng(5)
    noise = MIFS(k=3, beta=1.0).fit(rng.normal(size=(500, 4)), rng.integers(0, 2, 500))
    assert len(noise.selected_) == 1


def test_k_bounds_the_selection_and_a_larger_k_than_features_is_fine():
    assert len(MIFS(k=1, beta=0.0).fit(X, C).selected_) == 1
    mifs = MIFS(k=50, beta=0.0).fit(X, C)  # β = 0: by relevance, every feature in the end
    assert sorted(mifs.selected_) == list(range(10))
    np.testing.assert_array_equal(mifs.selected_, np.argsort(-mifs.relevance_, kind="stable"))


def test_transform_keeps_the_selected_columns_and_get_support_agrees():
    mifs = MIFS(k=2, beta=1.0).fit(X, C)
    mask = mifs.get_support()
    assert mask.dtype == bool and mask.shape == (10,)
    assert sorted(np.flatnonzero(mask)) == sorted(mifs.selected_)
    assert sorted(mifs.get_support(indices=True)) == sorted(mifs.selected_)
    kept = mifs.transform(X)
    np.testing.assert_array_equal(kept, X[:, np.sort(mifs.selected_)])


def test_class_labels_may_be_strings():
    labels = np.where(C == 1, "wave", "other")
    assert list(MIFS(k=2, beta=1.0).fit(X, labels).selected_) == list(
        MIFS(k=2, beta=1.0).fit(X, C).selected_
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"k": 0}, r"k must be a positive number of features, found 0"),
        ({"k": 2.5}, r"k must be a positive number of features, found 2\.5"),
        ({"beta": -0.1}, r"beta must be at least 0, found -0\.1"),
        ({"beta": float("nan")}, r"beta must be at least 0, found nan"),
        ({"variant": "battity"}, r"variant must be 'battiti' or 'kwak-choi', found 'battity'"),
        ({"bins": 1}, r"bins must be at least 2, found 1"),
    ],
)
def test_bad_mifs_hyperparameters_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        MIFS(**kwargs).fit(X[:100], C[:100])


def test_mifs_refuses_mismatched_or_flat_data():
    with pytest.raises(ValueError, match=r"X has 100 samples, y 99"):
        MIFS().fit(X[:100], C[:99])
    with pytest.raises(ValueError, match=r"X must be 2-dimensional .* found shape \(100,\)"):
        MIFS().fit(X[:100, 0], C[:100])


# -- information by hand -----------------------------------------------------------------


def codes(*values: int) -> np.ndarray:
    return np.array(values, dtype=np.int64)


def test_entropy_of_small_discrete_variables():
    assert entropy(codes(0, 1, 0, 1)) == pytest.approx(1.0)
    assert entropy(codes(0, 1, 2, 3)) == pytest.approx(2.0)
    assert entropy(codes(2, 2, 2)) == pytest.approx(0.0)
    # p = (1/2, 1/4, 1/4): 1/2·1 + 2·1/4·2 = 1.5 bits
    assert entropy(codes(0, 0, 1, 2)) == pytest.approx(1.5)
    assert entropy(codes(0, 0, 0, 3)) == pytest.approx(-(0.75 * np.log2(0.75) + 0.25 * -2))


def test_mutual_information_of_small_discrete_variables():
    a = codes(0, 1, 0, 1)
    assert mutual_information(a, a) == pytest.approx(entropy(a)) and entropy(a) == 1.0
    assert mutual_information(codes(0, 0, 1, 1), codes(0, 1, 0, 1)) == pytest.approx(0.0)
    # B a function of A: I(A; B) = H(B)
    assert mutual_information(codes(0, 1, 2, 3), codes(0, 0, 1, 1)) == pytest.approx(1.0)
    assert mutual_information(codes(0, 1, 2, 3), codes(0, 1, 2, 3)) == pytest.approx(2.0)
    # a noisy copy: the joint (0,0) ×3, (0,1), (1,0), (1,1) ×3 — I = 1 − H(1/4)
    x, y = codes(0, 0, 0, 0, 1, 1, 1, 1), codes(0, 0, 0, 1, 0, 1, 1, 1)
    h = -(0.25 * np.log2(0.25) + 0.75 * np.log2(0.75))
    assert mutual_information(x, y) == pytest.approx(1 - h)
    assert mutual_information(y, x) == pytest.approx(1 - h)
    assert mutual_information(codes(3, 3, 3), codes(0, 1, 2)) == pytest.approx(0.0)


def test_mutual_information_refuses_different_lengths():
    with pytest.raises(ValueError, match=r"the variables have 3 and 4 samples"):
        mutual_information(codes(0, 1, 0), codes(0, 1, 0, 1))


def test_discretise_cuts_each_column_into_bins_of_equal_counts():
    rng = np.random.default_rng(4)
    column = rng.permutation(100).astype(float)
    X = np.column_stack([column, np.exp(column / 10), np.full(100, 3.0)])
    found = discretise(X, bins=10)
    assert found.dtype == np.int64 and found.shape == (100, 3)
    np.testing.assert_array_equal(np.bincount(found[:, 0]), np.full(10, 10))
    np.testing.assert_array_equal(found[:, 1], found[:, 0])  # the order is what counts
    np.testing.assert_array_equal(found[:, 0], column.astype(int) // 10)
    assert len(np.unique(found[:, 2])) == 1  # a constant column has one code
    np.testing.assert_array_equal(np.bincount(discretise(X, bins=4)[:, 0]), np.full(4, 25))
    assert discretise(X, bins=10).max() <= 9


def test_a_rare_binary_feature_keeps_its_information():
    rng = np.random.default_rng(6)
    c = (rng.random(1000) < 0.08).astype(int)  # e.g. "holds object" on 8 % of the frames
    data = np.column_stack([c.astype(float), rng.normal(size=1000)])
    assert len(np.unique(discretise(data)[:, 0])) == 2
    mifs = MIFS(k=1).fit(data, c)
    assert mifs.relevance_[0] == pytest.approx(entropy(c))  # the feature is the class
    assert list(mifs.selected_) == [0]
    np.testing.assert_array_equal(discretise(np.full((5, 1), 3.0)), 0)


def test_discretise_refuses_bad_input():
    with pytest.raises(ValueError, match=r"found shape \(4,\)"):
        discretise(np.arange(4.0))
    with pytest.raises(ValueError, match=r"bins must be at least 2, found 1"):
        discretise(np.ones((4, 2)), bins=1)


# -- HCFS ---------------------------------------------------------------------------------


class MeanThreshold:
    """A tiny deterministic classifier: the mean of the standardised columns, each turned
    the way it goes with the class, through a logistic around the midpoint of the classes."""

    def fit(self, X, y, validation=None):
        X, y = np.asarray(X, dtype=float), np.asarray(y).astype(bool)
        self.mean, self.scale = X.mean(axis=0), X.std(axis=0)
        Z = (X - self.mean) / self.scale
        self.sign = np.sign(Z[y].mean(axis=0) - Z[~y].mean(axis=0))
        s = (Z * self.sign).mean(axis=1)
        self.cut = (s[y].mean() + s[~y].mean()) / 2
        self.spread = s.std()
        return self

    def predict_proba(self, X):
        s = ((np.asarray(X, dtype=float) - self.mean) / self.scale * self.sign).mean(axis=1)
        return 1 / (1 + np.exp(-4 * (s - self.cut) / self.spread))


def views(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Six features: 2 the best view of the class, 4 a weaker one (reversed), others noise."""
    c = rng.integers(0, 2, n)
    X = rng.normal(size=(n, 6))
    X[:, 2] = c + rng.normal(0, 0.5, n)
    X[:, 4] = -c + rng.normal(0, 0.7, n)
    return X, c


def test_hcfs_picks_the_informative_features_first_and_stops_when_nothing_helps():
    rng = np.random.default_rng(0)
    (train_x, train_y), validation = views(rng, 300), views(rng, 300)
    calls = []
    hcfs = HCFS(MeanThreshold, k=4).fit(
        train_x, train_y, validation=validation, progress=lambda *a: calls.append(a)
    )
    assert list(hcfs.selected_) == [2, 4]
    assert hcfs.losses_[0] > hcfs.losses_[1] > 0.0
    assert hcfs.n_features_in_ == 6
    # every candidate is reported; the third round ran but added nothing
    total = 6 + 5 + 4 + 3
    assert calls == [(i, total) for i in range(1, 6 + 5 + 4 + 1)]
    np.testing.assert_array_equal(hcfs.transform(train_x), train_x[:, [2, 4]])
    np.testing.assert_array_equal(np.flatnonzero(hcfs.get_support()), [2, 4])


def test_hcfs_stops_at_k_and_after_a_perfect_feature():
    rng = np.random.default_rng(1)
    X, y = views(rng, 200)
    assert list(HCFS(MeanThreshold, k=1).fit(X, y).selected_) == [2]  # on the training data
    X[:, 0] = np.where(y == 1, 2.0, -2.0) + rng.uniform(-0.5, 0.5, 200)  # separates alone
    perfect = HCFS(MeanThreshold, k=3).fit(X, y)
    assert list(perfect.selected_) == [0]


def test_hcfs_goes_on_past_a_feature_that_rates_every_frame_right():
    """Two views of the class that each separate it alone: a second one still brings the
    outputs further from the threshold, which a count of frames over it would not see."""
    rng = np.random.default_rng(3)

    def twins(n):
        c = rng.integers(0, 2, n)
        X = rng.normal(size=(n, 4))
        X[:, 1] = 2 * c - 1 + rng.uniform(-0.6, 0.6, n)
        X[:, 3] = 2 * c - 1 + rng.uniform(-0.6, 0.6, n)
        return X, c

    (X, y), validation = twins(300), twins(300)
    alone = MeanThreshold().fit(X[:, [1]], y).predict_proba(validation[0][:, [1]])
    assert np.array_equal(alone > 0.7, validation[1] == 1)  # one rates every frame right
    hcfs = HCFS(MeanThreshold, k=3).fit(X, y, validation=validation)
    assert sorted(hcfs.selected_) == [1, 3]
    assert hcfs.losses_[1] < hcfs.losses_[0]


def test_hcfs_around_the_network_finds_the_informative_features():
    rng = np.random.default_rng(0)
    (train_x, train_y), validation = views(rng, 300), views(rng, 300)
    hcfs = HCFS(lambda: FeedForwardNetwork(hidden=4, max_iter=10), k=2).fit(
        train_x, train_y, validation=validation
    )
    assert list(hcfs.selected_) == [2, 4]


def test_hcfs_refuses_bad_k_and_validation_of_other_features():
    rng = np.random.default_rng(2)
    X, y = views(rng, 50)
    with pytest.raises(ValueError, match=r"k must be a positive number of features, found 0"):
        HCFS(MeanThreshold, k=0).fit(X, y)
    with pytest.raises(ValueError, match=r"validation has 5 features, the training data 6"):
        HCFS(MeanThreshold, k=2).fit(X, y, validation=(X[:, :5], y))


def test_non_finite_features_or_outputs_are_refused_by_name():
    rng = np.random.default_rng(3)
    X, y = views(rng, 50)
    holed = X.copy()
    holed[[3, 7], 1] = np.nan
    with pytest.raises(ValueError, match=r"^X: 2 of 50 samples hold a value that is not finite"):
        HCFS(MeanThreshold, k=2).fit(holed, y)
    with pytest.raises(ValueError, match=r"^validation X: 2 of 50 samples"):
        HCFS(MeanThreshold, k=2).fit(X, y, validation=(holed, y))
    with pytest.raises(ValueError, match=r"^X: 2 of 50 samples"):
        MIFS(k=2).fit(holed, y)

    class Diverged(MeanThreshold):
        def predict_proba(self, X):
            return np.full(len(X), np.nan)

    with pytest.raises(ValueError, match=r"no candidate of 1 features gave a finite"):
        HCFS(Diverged, k=2).fit(X, y)


def test_balanced_log_loss_of_hand_made_outputs():
    y = [1, 1, 0, 0, 0, 0]
    output = [0.5, 0.25, 0.5, 0.5, 0.5, 0.5]
    # positives: (ln 2 + ln 4) / 2; negatives: ln 2 each, their mean counting as much
    assert balanced_log_loss(y, output) == pytest.approx((1.5 * np.log(2) + np.log(2)) / 2)
    assert balanced_log_loss([1, 0], [1.0, 0.0]) == pytest.approx(0.0, abs=1e-5)
    assert balanced_log_loss([1, 0], [0.0, 1.0]) == pytest.approx(-np.log(1e-6))  # clipped
    assert balanced_log_loss([1, 1], [0.5, 0.5]) == pytest.approx(np.log(2))  # positives only
    assert balanced_log_loss([0, 0, 0], [0.5, 0.5, 0.5]) == pytest.approx(np.log(2))
    assert balanced_log_loss([], []) == 0.0
