"""Activity recognition: the seed's scoring rule, the networks, the recogniser and its model
arrays, the data set's random runs, and the online core on body-model documents."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from common.body import (
    PARTS,
    Posture,
    body_shape,
    forward_kinematics,
    rotation_x,
    rotation_z,
    transform,
)
from common.messages.activity import ActivityEvent, ActivityState
from common.messages.body import BodyModel, Part, Plausibility
from common.messages.geometry import Pose
from services.activity.core import (
    MODEL_FORMAT,
    TAXONOMY,
    ActivityCore,
    ActivityRecognizer,
    Hold,
    rate_frames,
    score,
)
from services.activity.dataset import Labelled, frames, splits
from services.activity.features import FEATURE_BY_NAME, FEATURES, BodyFrame, FeatureExtractor
from services.activity.network import WEIGHTS, FeedForwardNetwork

# -- the scoring rule -------------------------------------------------------------------


def test_each_frame_is_rated_by_which_networks_fire():
    outputs = np.array(
        [
            [0.9, 0.1, 0.2],  # only the right one: correct
            [0.8, 0.75, 0.0],  # the right one and another: ambiguous
            [0.1, 0.95, 0.0],  # only another: incorrect
            [0.3, 0.2, 0.6],  # none: missed
            [0.7, 0.1, 0.1],  # exactly 0.7 does not fire: missed
            [0.1, 0.7, 0.71],  # another over 0.7, the right one at it: incorrect
            [0.2, 0.9, 0.9],  # two others, not the right one: incorrect
        ]
    )
    truth = [0, 0, 0, 0, 0, 0, 1]
    expected = ["correct", "ambiguous", "incorrect", "missed", "missed", "incorrect", "ambiguous"]
    assert list(rate_frames(outputs, truth)) == expected
    # the truth column decides
    assert list(rate_frames(outputs[:1], [1])) == ["incorrect"]
    assert list(rate_frames(outputs[:1], [2])) == ["incorrect"]
    assert list(rate_frames(outputs[3:4], [2])) == ["missed"]


def test_score_gives_the_shares_of_the_four_ratings():
    outputs = np.array(
        [[0.9, 0.1], [0.9, 0.1], [0.8, 0.8], [0.1, 0.9], [0.1, 0.1], [0.1, 0.1], [0.1, 0.72],
         [0.72, 0.1]]
    )  # fmt: skip
    truth = [0, 0, 0, 0, 0, 1, 1, 0]
    scores = score(outputs, truth)
    assert scores.frames == 8
    assert (scores.correct, scores.ambiguous, scores.incorrect, scores.missed) == pytest.approx(
        (4 / 8, 1 / 8, 1 / 8, 2 / 8)
    )
    assert scores.correct + scores.ambiguous + scores.incorrect + scores.missed == pytest.approx(1)
    assert scores.as_percent() == pytest.approx((50.0, 12.5, 12.5, 25.0))
    assert scores.correct_by_activity == pytest.approx((3 / 6, 1 / 2))  # of 6 and 2 frames
    # another threshold: at 0.85 only the 0.9s fire
    strict = score(outputs, truth, threshold=0.85)
    assert (strict.correct, strict.ambiguous, strict.incorrect, strict.missed) == pytest.approx(
        (2 / 8, 0, 1 / 8, 5 / 8)
    )
    assert strict.correct_by_activity == pytest.approx((2 / 6, 0.0))


def test_shares_sum_to_one_on_random_outputs():
    rng = np.random.default_rng(0)
    outputs, truth = rng.random((500, 4)), rng.integers(0, 4, 500)
    scores = score(outputs, truth)
    total = scores.correct + scores.ambiguous + scores.incorrect + scores.missed
    assert total == pytest.approx(1.0)
    assert scores.frames == 500
    rating = rate_frames(outputs, truth)
    assert scores.correct == pytest.approx(np.mean(rating == "correct"))


def test_no_frames_score_nothing():
    scores = score(np.zeros((0, 3)), np.zeros(0, dtype=int))
    assert scores.frames == 0
    assert (scores.correct, scores.ambiguous, scores.incorrect, scores.missed) == (0, 0, 0, 0)
    assert len(scores.correct_by_activity) == 3 and np.isnan(scores.correct_by_activity).all()


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match=r"outputs must be \(n, activities\) with n = 3 frames"):
        rate_frames(np.zeros(3), [0, 0, 0])
    with pytest.raises(ValueError, match=r"with n = 2 frames"):
        score(np.zeros((3, 2)), [0, 1])
    with pytest.raises(ValueError, match=r"truth must be column indices 0…1"):
        rate_frames(np.zeros((2, 2)), [0, 2])
    with pytest.raises(ValueError, match=r"truth must be column indices 0…1"):
        score(np.zeros((2, 2)), [-1, 0])


# -- the network --------------------------------------------------------------------------


def separable(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3)) * np.array([1.0, 2.0, 0.5]) + np.array([0.0, 3.0, -1.0])
    y = (X[:, 0] - 0.5 * (X[:, 1] - 3.0) > 0.3).astype(int)
    return X, y


def test_network_learns_a_separable_data_set():
    X, y = separable(0, 300)
    Xv, yv = separable(1, 200)
    network = FeedForwardNetwork().fit(X, y, validation=(Xv, yv))
    Xt, yt = separable(2, 400)
    output = network.predict_proba(Xt)
    assert output.shape == (400,)
    assert np.all((output >= 0) & (output <= 1))
    assert np.mean((output > 0.5) == yt) > 0.95
    assert np.mean((output > 0.7) == yt) > 0.93  # the seed's firing rule
    assert 1 <= network.n_iter_ <= network.max_iter
    assert np.isfinite(network.validation_loss_)
    plain = FeedForwardNetwork(max_iter=20).fit(X, y)
    assert np.isnan(plain.validation_loss_)
    assert np.mean((plain.predict_proba(Xt) > 0.5) == yt) > 0.95


def test_odd_validation_frames_do_not_stop_the_training_at_a_timid_network():
    X, y = separable(0, 300)
    Xv, yv = separable(1, 200)
    # frames of another manner: deep in the positive side, yet negative; their
    # cross-entropy only grows as the network grows sure of the rest
    rng = np.random.default_rng(4)
    odd = rng.normal([4.0, 3.0, -1.0], 0.3, (30, 3))
    validation = (np.vstack([Xv, odd]), np.concatenate([yv, np.zeros(30)]))
    network = FeedForwardNetwork().fit(X, y, validation=validation)
    Xt, yt = separable(2, 400)
    fired = network.predict_proba(Xt) > 0.7
    assert fired[yt == 1].mean() > 0.9  # stopped by the cross-entropy: 0.69
    assert np.mean(fired == yt) > 0.93
    with pytest.raises(ValueError, match="threshold"):
        FeedForwardNetwork(threshold=1.0)


def test_same_seed_same_network_another_seed_another():
    X, y = separable(0, 200)
    first = FeedForwardNetwork(max_iter=15, random_state=3).fit(X, y)
    again = FeedForwardNetwork(max_iter=15, random_state=3).fit(X, y)
    other = FeedForwardNetwork(max_iter=15, random_state=4).fit(X, y)
    Xt, _ = separable(5, 50)
    np.testing.assert_array_equal(first.predict_proba(Xt), again.predict_proba(Xt))
    assert not np.array_equal(first.w1_, other.w1_)


def test_restarts_keep_the_training_with_the_lowest_validation_loss():
    X, y = separable(0, 300)
    Xv, yv = separable(1, 200)
    alone = [
        FeedForwardNetwork(max_iter=30, random_state=seed).fit(X, y, validation=(Xv, yv))
        for seed in (7, 8, 9)
    ]
    best = FeedForwardNetwork(max_iter=30, random_state=7, n_init=3).fit(X, y, (Xv, yv))
    assert best.validation_loss_ == min(n.validation_loss_ for n in alone)
    kept = min(alone, key=lambda n: n.validation_loss_)
    np.testing.assert_array_equal(best.w1_, kept.w1_)
    # without a validation set there is nothing to choose by: the first training is kept
    first = FeedForwardNetwork(max_iter=30, random_state=7, n_init=3).fit(X, y)
    np.testing.assert_array_equal(
        first.w1_, FeedForwardNetwork(max_iter=30, random_state=7).fit(X, y).w1_
    )
    with pytest.raises(ValueError, match="n_init must be at least 1, found 0"):
        FeedForwardNetwork(n_init=0)


def test_network_shapes_follow_inputs_and_hidden_neurons():
    X, y = separable(0, 100)
    network = FeedForwardNetwork(hidden=4, max_iter=20).fit(X, y)
    arrays = network.to_arrays()
    assert sorted(arrays) == sorted(WEIGHTS)
    shapes = {name: arrays[name].shape for name in WEIGHTS}
    assert shapes == {
        "mean": (3,), "scale": (3,), "w1": (3, 4), "b1": (4,), "w2": (4,), "b2": (1,)
    }  # fmt: skip
    np.testing.assert_allclose(arrays["mean"], X.mean(axis=0))
    np.testing.assert_allclose(arrays["scale"], X.std(axis=0))


def test_a_constant_input_column_is_not_divided_by_zero():
    X, y = separable(0, 100)
    X[:, 2] = 4.0
    network = FeedForwardNetwork(max_iter=20).fit(X, y)
    assert network.scale_[2] == 1.0
    assert np.isfinite(network.predict_proba(X)).all()


def test_to_arrays_from_arrays_round_trip_gives_identical_outputs():
    X, y = separable(0, 200)
    network = FeedForwardNetwork(hidden=6, max_iter=15).fit(X, y)
    copy = FeedForwardNetwork.from_arrays(network.to_arrays())
    assert copy.hidden == 6
    Xt, _ = separable(7, 100)
    np.testing.assert_array_equal(copy.predict_proba(Xt), network.predict_proba(Xt))


def hand_made(
    column_threshold: float, steepness: float = 20.0, k: int = 1, column: int = 0
) -> dict[str, np.ndarray]:
    """A one-neuron network whose output is ≈ 1 when input ``column`` is over
    ``column_threshold`` and ≈ 0 under it: sigmoid(10 tanh(steepness (x − threshold)))."""
    w1 = np.zeros((k, 1))
    w1[column, 0] = steepness
    return {
        "mean": np.zeros(k),
        "scale": np.ones(k),
        "w1": w1,
        "b1": np.array([-steepness * column_threshold]),
        "w2": np.array([10.0]),
        "b2": np.array([0.0]),
    }


def test_from_arrays_gives_the_network_those_weights_compute():
    arrays = {
        "mean": np.array([1.0, -2.0]),
        "scale": np.array([2.0, 0.5]),
        "w1": np.array([[0.3, -1.2, 0.5], [0.8, 0.1, -0.4]]),
        "b1": np.array([0.1, 0.0, -0.2]),
        "w2": np.array([1.5, -0.7, 2.0]),
        "b2": np.array([-0.3]),
    }
    network = FeedForwardNetwork.from_arrays(arrays)
    X = np.array([[0.0, 0.0], [3.0, -1.0], [-2.0, -2.5]])
    z = (X - arrays["mean"]) / arrays["scale"]
    logit = np.tanh(z @ arrays["w1"] + arrays["b1"]) @ arrays["w2"] + arrays["b2"][0]
    np.testing.assert_allclose(network.predict_proba(X), 1 / (1 + np.exp(-logit)), rtol=1e-12)
    switch = FeedForwardNetwork.from_arrays(hand_made(0.75))
    assert switch.predict_proba(np.array([[1.2], [0.2]])) == pytest.approx([1.0, 0.0], abs=1e-4)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("b2"), r"network arrays missing: b2"),
        (lambda a: [a.pop("mean"), a.pop("w1")], r"network arrays missing: mean, w1"),
        (lambda a: a.update(w1=np.zeros(3)), r"w1 must be \(k, hidden\), found shape \(3,\)"),
        (lambda a: a.update(scale=np.ones(3)), r"scale must have shape \(2,\), found \(3,\)"),
        (lambda a: a.update(b1=np.ones((1, 1))), r"b1 must have shape \(1,\), found \(1, 1\)"),
        (lambda a: a.update(b2=np.float64(0.0)), r"b2 must have shape \(1,\), found \(\)"),
        (lambda a: a["w2"].__setitem__(0, np.nan), r"w2 has values that are not finite"),
        (lambda a: a["mean"].__setitem__(1, np.inf), r"mean has values that are not finite"),
    ],
)
def test_from_arrays_refuses_incomplete_or_broken_networks(change, message):
    arrays = hand_made(0.5, k=2)
    change(arrays)
    with pytest.raises(ValueError, match=message):
        FeedForwardNetwork.from_arrays(arrays)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"hidden": 0}, r"hidden must be at least 1, found 0"),
        ({"max_iter": 0}, r"max_iter must be at least 1, found 0"),
        ({"patience": 0}, r"patience must be at least 1, found 0"),
        ({"alpha": -1e-3}, r"alpha must be at least 0, found -0\.001"),
        ({"balance": 1.5}, r"balance must be in \[0, 1\], found 1\.5"),
        ({"balance": -0.1}, r"balance must be in \[0, 1\], found -0\.1"),
    ],
)
def test_bad_network_hyperparameters_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        FeedForwardNetwork(**kwargs)


def test_network_refuses_bad_training_data():
    X, y = separable(0, 20)
    network = FeedForwardNetwork(max_iter=5)
    with pytest.raises(ValueError, match=r"X must be \(n, k\) with n = len\(y\) > 0"):
        network.fit(X, y[:-1])
    with pytest.raises(ValueError, match=r"X must be \(n, k\)"):
        network.fit(X[:0], y[:0])
    with pytest.raises(ValueError, match=r"y must be 0 or 1"):
        network.fit(X, y * 2)
    X[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"X has values that are not finite"):
        network.fit(X, y)


def test_balance_weighs_up_the_rare_activity_frames():
    rng = np.random.default_rng(8)
    X = rng.normal(size=(400, 2))
    y = (X[:, 0] + 0.8 * rng.normal(size=400) > 1.6).astype(int)  # about a tenth, noisy
    plain = FeedForwardNetwork(balance=0.0, max_iter=25).fit(X, y)
    even = FeedForwardNetwork(balance=1.0, max_iter=25).fit(X, y)
    hits = [float(np.mean(n.predict_proba(X[y == 1]) > 0.7)) for n in (plain, even)]
    false_alarms = [float(np.mean(n.predict_proba(X[y == 0]) > 0.7)) for n in (plain, even)]
    assert 0.05 < y.mean() < 0.2
    assert hits[1] > hits[0] + 0.2  # fewer activity frames missed …
    assert false_alarms[1] > false_alarms[0]  # … for more frames where it fires wrongly


# -- the recogniser --------------------------------------------------------------------


def activity_frames(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """119 features of noise; frames of activity a have a bump of 4 in column 5, 40 or 90."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 119))
    activity = rng.integers(0, 3, n)
    for a, column in enumerate((5, 40, 90)):
        X[activity == a, column] += 4.0
    return X, activity


TRAIN = activity_frames(0, 300)
HELD_OUT = activity_frames(1, 150)


@functools.cache
def two_activities() -> ActivityRecognizer:
    """Trained once (early stopping on held-out frames keeps it fast); tests that change
    it change a :func:`copy_of` it."""
    (X, a), (Xv, av) = TRAIN, HELD_OUT
    recognizer = ActivityRecognizer()
    recognizer.fit_activity("wave", X, a == 0, features=[5, 6, 7], validation=(Xv, av == 0))
    recognizer.fit_activity(
        "bow", X, a == 1, features=(40, 41), validation=(Xv, av == 1), random_state=2
    )
    return recognizer


def copy_of(recognizer: ActivityRecognizer) -> ActivityRecognizer:
    return ActivityRecognizer.from_arrays(recognizer.to_arrays())


def test_fit_activity_trains_one_network_per_activity_on_its_columns():
    recognizer = two_activities()
    assert recognizer.activities == ("wave", "bow")
    assert recognizer.detectors_["wave"].features == (5, 6, 7)
    assert recognizer.detectors_["bow"].features == (40, 41)
    assert recognizer.detectors_["wave"].network.w1_.shape == (3, 10)
    Xt, at = activity_frames(2, 300)
    outputs = recognizer.outputs(Xt)
    assert outputs.shape == (300, 2)
    for column, activity in enumerate((0, 1)):
        fired = outputs[:, column] > recognizer.threshold
        assert np.mean(fired == (at == activity)) > 0.9
    assert score(outputs[at < 2], at[at < 2]).correct > 0.8
    assert recognizer.outputs(Xt[0]).shape == (1, 2)  # one frame


def test_the_default_columns_are_the_118_intrinsic_features():
    (X, a), (Xv, av) = TRAIN, HELD_OUT
    recognizer = ActivityRecognizer().fit_activity("kick", X, a == 2, validation=(Xv, av == 2))
    assert recognizer.detectors_["kick"].features == tuple(range(118))
    assert recognizer.detectors_["kick"].network.w1_.shape == (118, 10)


def test_adding_an_activity_trains_one_network_and_leaves_the_others_as_they_are():
    recognizer = copy_of(two_activities())
    Xt, _ = activity_frames(3, 100)
    before = recognizer.outputs(Xt)
    networks = {a: d.network for a, d in recognizer.detectors_.items()}
    (X, a), (Xv, av) = TRAIN, HELD_OUT
    recognizer.fit_activity("clap", X, a == 2, features=[90, 1], validation=(Xv, av == 2))
    assert recognizer.activities == ("wave", "bow", "clap")
    after = recognizer.outputs(Xt)
    assert all(recognizer.detectors_[a].network is n for a, n in networks.items())
    # the same networks; beside a third, a CPU's vector units may round their sums apart
    np.testing.assert_allclose(after[:, :2], before, rtol=1e-12, atol=0)
    # retraining one keeps its place and leaves the others too
    recognizer.fit_activity("wave", X, a == 0, features=[5], validation=(Xv, av == 0))
    assert recognizer.activities == ("wave", "bow", "clap")
    again = recognizer.outputs(Xt)
    np.testing.assert_array_equal(again[:, 1:], after[:, 1:])
    assert not np.array_equal(again[:, 0], after[:, 0])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda r, X, y: r.fit_activity("", X, y), r"an activity needs a name"),
        (lambda r, X, y: r.fit_activity("wave", X, y, features=[]),
         r"features must be column indices 0…118"),
        (lambda r, X, y: r.fit_activity("wave", X, y, features=[3, 119]),
         r"features must be column indices 0…118"),
        (lambda r, X, y: r.fit_activity("wave", X, y, features=[-1]),
         r"features must be column indices 0…118"),
        (lambda r, X, y: r.fit_activity("wave", X[:, :118], y),
         r"X must be \(n, 119\), found shape \(20, 118\)"),
        (lambda r, X, y: r.outputs(X[:, :45]), r"X must be \(n, 119\), found shape \(20, 45\)"),
    ],
)  # fmt: skip
def test_recogniser_refuses_bad_calls(call, message):
    X, a = activity_frames(4, 20)
    recognizer = ActivityRecognizer()
    with pytest.raises(ValueError, match=message):
        call(recognizer, X, a == 0)
    assert recognizer.activities == ()


@pytest.mark.parametrize("threshold", [0.0, 1.0, -0.5, 1.2])
def test_threshold_must_be_inside_zero_one(threshold):
    with pytest.raises(ValueError, match=r"threshold must be in \(0, 1\)"):
        ActivityRecognizer(threshold)


def test_recogniser_arrays_round_trip_gives_identical_outputs(tmp_path):
    recognizer = copy_of(two_activities())
    recognizer.threshold = 0.65
    arrays = recognizer.to_arrays()
    assert int(arrays["format"][0]) == MODEL_FORMAT
    assert list(arrays["activities"]) == ["wave", "bow"]
    assert list(arrays["feature_names"]) == [f.name for f in FEATURES]
    copy = ActivityRecognizer.from_arrays(arrays)
    Xt, _ = activity_frames(5, 50)
    assert copy.activities == ("wave", "bow") and copy.threshold == 0.65
    assert copy.detectors_["bow"].features == (40, 41)
    np.testing.assert_array_equal(copy.outputs(Xt), recognizer.outputs(Xt))
    # through a file of named arrays, no pickle
    np.savez(tmp_path / "model.npz", **arrays)
    with np.load(tmp_path / "model.npz", allow_pickle=False) as archive:
        loaded = ActivityRecognizer.from_arrays({name: archive[name] for name in archive.files})
    np.testing.assert_array_equal(loaded.outputs(Xt), recognizer.outputs(Xt))


def test_an_empty_recogniser_round_trips():
    copy = ActivityRecognizer.from_arrays(ActivityRecognizer(0.8).to_arrays())
    assert copy.activities == () and copy.threshold == 0.8


def broken(change) -> dict[str, np.ndarray]:
    arrays = dict(two_activities().to_arrays())
    change(arrays)
    return arrays


def renamed(arrays: dict, number: int) -> None:
    names = arrays["feature_names"].copy()
    names[number - 1] = "something_else"
    arrays["feature_names"] = names


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("format"), r"not an activity model: no 'format' array"),
        (lambda a: a.pop("feature_names"), r"not an activity model: no 'feature_names' array"),
        (lambda a: a.update(format=np.array([MODEL_FORMAT + 1])),
         rf"activity model format {MODEL_FORMAT + 1}; this version reads {MODEL_FORMAT}"),
        (lambda a: renamed(a, 5),
         r"trained on other features \(119 features, first difference at number 5\); "
         r"retrain it"),
        (lambda a: a.update(feature_names=a["feature_names"][:118]),
         r"\(118 features, first difference at number 119\); retrain it"),
        (lambda a: a.pop("bow/w2"), r"activity model: bow misses bow/w2"),
        (lambda a: [a.pop("wave/features"), a.pop("wave/b1")],
         r"activity model: wave misses wave/features, wave/b1"),
        (lambda a: a.update({"wave/features": np.array([5, 6, 119])}),
         r"activity model: wave reads unknown feature columns"),
        (lambda a: a.update({"wave/features": np.array([5, 6])}),
         r"activity model: wave reads 2 features but its network takes 3"),
        (lambda a: a.update({"bow/b1": np.full(10, np.nan)}),
         r"activity model: bow: b1 has values that are not finite"),
        (lambda a: a.update({"bow/scale": np.ones(3)}),
         r"activity model: bow: scale must have shape \(2,\), found \(3,\)"),
    ],
)  # fmt: skip
def test_from_arrays_refuses_models_it_cannot_use(change, message):
    with pytest.raises(ValueError, match=message):
        ActivityRecognizer.from_arrays(broken(change))


# -- the data set's random runs -----------------------------------------------------------


def sequence(activity: str, subject: str, i: int, n: int = 4) -> Labelled:
    phases = np.array(["initialisation", *["activity"] * (n - 2), "finalisation"])
    features = np.full((n, 119), float(i))
    labels = np.full(n, activity)
    return Labelled(f"{activity}-{subject}-{i}", activity, subject, features, labels, phases)


SEQUENCES = [
    sequence(activity, subject, i)
    for activity in ("wave", "bow")
    for subject in ("anna", "ben")
    for i in range(10)
]


def names(group) -> set[str]:
    return {s.name for s in group}


def test_each_run_splits_every_activity_6_4_10_equally_by_subject():
    runs = splits(SEQUENCES)
    assert len(runs) == 5
    for run in runs:
        for activity in ("wave", "bow"):
            for role, count in (("train", 6), ("validation", 4), ("test", 10)):
                group = [s for s in getattr(run, role) if s.activity == activity]
                assert len(group) == count, (activity, role)
                by_subject = [sum(s.subject == who for s in group) for who in ("anna", "ben")]
                assert by_subject == [count // 2] * 2, (activity, role)
        train, validation, test = names(run.train), names(run.validation), names(run.test)
        assert len(train) + len(validation) + len(test) == 40  # no sequence in two roles
        assert train | validation | test == names(SEQUENCES)


def test_runs_differ_and_the_seed_repeats_them():
    runs = splits(SEQUENCES, runs=3, seed=4)
    assert len({frozenset(names(run.test)) for run in runs}) == 3
    again = splits(SEQUENCES, runs=3, seed=4)
    assert [names(r.train) for r in runs] == [names(r.train) for r in again]
    assert [names(r.test) for r in runs] == [names(r.test) for r in again]
    other = splits(SEQUENCES, runs=3, seed=5)
    assert [names(r.test) for r in runs] != [names(r.test) for r in other]


def test_fewer_test_sequences_may_be_asked_for():
    (run,) = splits(SEQUENCES, runs=1, train=4, validation=2, test=4)
    for activity in ("wave", "bow"):
        assert sum(s.activity == activity for s in run.train) == 4
        assert sum(s.activity == activity for s in run.validation) == 2
        assert sum(s.activity == activity for s in run.test) == 4
    assert not names(run.train) & names(run.test)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"train": 5}, r"train sequences \(5\) must divide equally among the 2 subjects"),
        ({"validation": 3}, r"validation sequences \(3\) must divide equally"),
        ({"test": -2}, r"test sequences \(-2\) must divide equally"),
        ({"train": 0}, r"a split needs training sequences"),
        ({"train": 8}, r"bow by anna: 10 sequences, the split needs 12"),
    ],
)
def test_bad_split_arguments_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        splits(SEQUENCES, **kwargs)


def test_too_few_sequences_of_one_subject_are_refused():
    short = [s for s in SEQUENCES if not (s.activity == "wave" and s.subject == "ben")]
    short += [sequence("wave", "ben", i) for i in range(7)]
    with pytest.raises(ValueError, match=r"wave by ben: 7 sequences, the split needs 10"):
        splits(short)
    with pytest.raises(ValueError, match=r"no sequences to split"):
        splits([])


def test_frames_keeps_the_activity_frames_with_their_activity_column():
    chosen = [sequence("wave", "anna", 1, n=5), sequence("bow", "ben", 2, n=6)]
    X, y = frames(chosen, ("bow", "wave"))
    assert X.shape == (3 + 4, 119)
    np.testing.assert_array_equal(y, [1, 1, 1, 0, 0, 0, 0])
    assert y.dtype == np.int64
    np.testing.assert_array_equal(X[:, 0], [1, 1, 1, 2, 2, 2, 2])


# -- online: the core on body models ----------------------------------------------------

SHAPE = body_shape(1.75)
ELBOW = FEATURE_BY_NAME["right_lower_arm_angle_flexion"].number - 1
PITCH = FEATURE_BY_NAME["torso_angle_pitch"].number - 1


def body_model(
    stamp: float, elbow: float = 0.2, pitch: float = 0.0, person: int = 1, lost: bool = False
) -> BodyModel:
    """The 1.75 m adult with the right elbow bent ``elbow`` rad and bowing ``pitch`` rad."""
    bow = rotation_x(-pitch)  # the spine tips forward
    root = transform(rotation_z(0.3) @ bow, np.array([1.0, 2.0, SHAPE.leg_length]))
    posture = Posture(root, {"elbow_right": np.array([elbow, 0.0, 0.0])})
    poses = forward_kinematics(SHAPE, posture)
    parts = [
        Part(
            name=name,
            confidence=1.0,
            support=0,
            length=SHAPE.parts[name].length,
            radius_top=SHAPE.parts[name].major_top,
            radius_bottom=SHAPE.parts[name].major_bottom,
            pose=Pose.from_matrix(poses[name]),
        )
        for name in PARTS
    ]
    return BodyModel(
        stamp=stamp,
        frame="world",
        person=person,
        iterations=0,
        residual=0.0,
        lost=lost,
        parts=parts,
        plausibility=Plausibility(verdict="plausible", age_class="adult"),
    )


def switches(**columns: tuple[int, float]) -> ActivityRecognizer:
    """A recogniser whose networks each read one feature column and fire over a value."""
    arrays = ActivityRecognizer().to_arrays()
    arrays["activities"] = np.array(list(columns))
    for activity, (column, threshold) in columns.items():
        arrays[f"{activity}/features"] = np.array([column])
        for name, array in hand_made(threshold).items():
            arrays[f"{activity}/{name}"] = array
    return ActivityRecognizer.from_arrays(arrays)


def recogniser() -> ActivityRecognizer:
    return switches(wave=(ELBOW, 0.75), bow=(PITCH, 0.25))


def test_body_model_documents_give_the_features_of_their_poses():
    model = body_model(0.0, elbow=1.1, pitch=0.4)
    vector = FeatureExtractor().update(BodyFrame.of(model))
    assert vector[ELBOW] == pytest.approx(1.1) and vector[PITCH] == pytest.approx(0.4)


def states_and_events(messages):
    states = [m for m in messages if isinstance(m, ActivityState)]
    events = [m for m in messages if isinstance(m, ActivityEvent)]
    assert len(states) == 1 and len(events) == len(messages) - 1
    return states[0], events


def test_an_activity_begins_after_three_firing_frames_and_ends_after_three_quiet_ones():
    core = ActivityCore(recogniser())
    elbows = [0.2] * 4 + [1.2] * 6 + [0.2] * 5
    states, events = [], {}
    for i, elbow in enumerate(elbows):
        state, found = states_and_events(core.update(body_model(i / 10, elbow=elbow)))
        states.append(state)
        if found:
            events[i] = found
    assert [s.recognised for s in states] == [None] * 4 + ["wave"] * 6 + [None] * 5
    assert sorted(events) == [6, 12]
    (began,), (ended,) = events[6], events[12]
    assert (began.activity, began.phase, began.person) == ("wave", "began", 1)
    assert began.stamp == pytest.approx(0.6) and ended.stamp == pytest.approx(1.2)
    assert (ended.activity, ended.phase) == ("wave", "ended")
    assert began.confidence == pytest.approx(1.0, abs=1e-3)
    assert ended.confidence == pytest.approx(1.0, abs=1e-3)
    taxonomy = TAXONOMY["wave"]
    assert (began.intent_class, began.structural, began.functional) == (
        taxonomy.intent_class, taxonomy.structural, taxonomy.functional
    )  # fmt: skip
    assert (began.intent_class, began.structural, began.functional) == (
        4, "arm_activity", "social"
    )  # fmt: skip
    outputs = states[5].outputs
    assert [(o.activity, o.firing) for o in outputs] == [("wave", True), ("bow", False)]
    assert outputs[0].value == pytest.approx(1.0, abs=1e-3)
    assert outputs[1].value == pytest.approx(0.0, abs=1e-3)
    assert all(s.person == 1 for s in states)


def test_a_short_flicker_makes_no_event():
    core = ActivityCore(recogniser(), hold=Hold(frames=3))
    elbows = [0.2, 1.2, 1.2, 0.2, 0.2, 1.2, 0.2]
    messages = [core.update(body_model(i / 10, elbow=e)) for i, e in enumerate(elbows)]
    assert all(len(m) == 1 for m in messages)
    assert [m[0].recognised for m in messages] == [None, "wave", "wave", None, None, "wave", None]


def test_a_hold_of_one_frame_reports_at_once():
    core = ActivityCore(recogniser(), hold=Hold(frames=1))
    _, events = states_and_events(core.update(body_model(0.0, elbow=1.2)))
    assert [(e.activity, e.phase) for e in events] == [("wave", "began")]
    _, events = states_and_events(core.update(body_model(0.1, elbow=0.2)))
    assert [(e.activity, e.phase) for e in events] == [("wave", "ended")]


def test_when_both_fire_the_stronger_is_recognised_and_each_has_its_events():
    core = ActivityCore(switches(wave=(ELBOW, 0.75), bow=(PITCH, 0.25), juggle=(ELBOW, 1.3)))
    found = []
    for i in range(3):
        state, events = states_and_events(core.update(body_model(i / 10, elbow=1.2, pitch=0.3)))
        found += events
    # wave's output is σ(10 tanh(9)), bow's σ(10 tanh(1)) ≈ 0.9995: both fire, wave more
    assert state.recognised == "wave"
    assert [o.firing for o in state.outputs] == [True, True, False]
    assert state.outputs[0].value > state.outputs[1].value > 0.99
    assert sorted((e.activity, e.phase) for e in found) == [("bow", "began"), ("wave", "began")]
    bow = next(e for e in found if e.activity == "bow")
    assert (bow.intent_class, bow.functional) == (4, "social")


def test_an_activity_outside_the_taxonomy_has_no_classes():
    core = ActivityCore(switches(juggle=(ELBOW, 0.75)), hold=Hold(frames=1))
    _, (event,) = states_and_events(core.update(body_model(0.0, elbow=1.2)))
    assert event.activity == "juggle"
    assert (event.intent_class, event.structural, event.functional) == (None, None, None)


def test_people_have_their_own_windows_and_activities():
    core = ActivityCore(recogniser())
    began = []
    for i in range(4):
        for person, elbow, pitch in ((1, 1.2, 0.0), (2, 0.2, 0.5)):
            _, events = states_and_events(
                core.update(body_model(i / 10, elbow=elbow, pitch=pitch, person=person))
            )
            began += [(e.person, e.activity, e.phase) for e in events]
    assert began == [(1, "wave", "began"), (2, "bow", "began")]


def test_a_lost_model_ends_the_activities_and_the_window():
    core = ActivityCore(recogniser())
    for i in range(4):
        core.update(body_model(i / 10, elbow=1.2))
    messages = core.update(body_model(0.4, elbow=1.2, lost=True))
    assert [(m.activity, m.phase) for m in messages] == [("wave", "ended")]
    assert messages[0].confidence == pytest.approx(1.0, abs=1e-3)
    # the window is gone: an earlier stamp starts a new one
    state, events = states_and_events(core.update(body_model(0.05, elbow=1.2)))
    assert state.recognised == "wave" and events == []
    assert core.update(body_model(0.5, lost=True, person=7)) == []  # nobody known


def test_a_bad_model_is_refused_and_changes_nothing():
    elbows = [1.2] * 2 + [1.2] + [0.2] * 3
    clean, faulty = ActivityCore(recogniser()), ActivityCore(recogniser())
    expected, found = [], []
    for i, elbow in enumerate(elbows):
        expected.append(clean.update(body_model(i / 10, elbow=elbow)))
        if i == 2:
            with pytest.raises(ValueError, match=r"not after the last one"):
                faulty.update(body_model(0.1, elbow=elbow))
            incomplete = body_model(i / 10, elbow=elbow)
            incomplete = incomplete.model_copy(update={"parts": incomplete.parts[:-1]})
            with pytest.raises(ValueError, match=r"missing part\(s\) lower_leg_right"):
                faulty.update(incomplete)
        found.append(faulty.update(body_model(i / 10, elbow=elbow)))
    assert [[m.model_dump() for m in ms] for ms in found] == [
        [m.model_dump() for m in ms] for ms in expected
    ]
    assert [e.phase for ms in found for e in ms if isinstance(e, ActivityEvent)] == [
        "began", "ended"
    ]  # fmt: skip


def test_forget_drops_a_persons_window():
    core = ActivityCore(recogniser())
    core.update(body_model(1.0, elbow=1.2))
    core.forget(1)
    core.forget(42)  # unknown: nothing to do
    state, _ = states_and_events(core.update(body_model(0.5, elbow=1.2)))  # earlier is fine
    assert state.recognised == "wave"


def test_core_needs_an_activity_and_hold_a_frame():
    with pytest.raises(ValueError, match=r"the recogniser has no activity"):
        ActivityCore(ActivityRecognizer())
    with pytest.raises(ValueError, match=r"hold frames must be at least 1, found 0"):
        Hold(frames=0)
