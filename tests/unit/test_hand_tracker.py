"""The hand tracker: a constant-acceleration Kalman filter on the simulated waving hand."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import predict, update

from services.perception.hands import MEASURE, HandTracker, transition
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import World

RATE = 15.0


def right_hand(activity: str, seconds: float = 4.0) -> np.ndarray:
    """The true image centre of Anna's right hand during ``activity``, (frames, 2) pixels."""
    world = World(load_scenario(DEFAULT_SCENARIO))
    start, performance, _ = next(s for s in world.actors[0].steps if s[1].activity == activity)
    track = []
    for t in np.arange(start, start + min(performance.duration, seconds), 1 / RATE):
        hands = dict(world.camera(float(t)))["truth/hands"].hands
        right = next((h for h in hands if h.side == "right"), None)
        if right is not None:
            track.append((right.centre.u, right.centre.v))
    return np.array(track)


def tracking_errors(truth: np.ndarray) -> tuple[float, float]:
    """RMS error of the measurements (3 px noise) and of the filter, after it settled."""
    rng = np.random.default_rng(5)
    noisy = truth + rng.normal(0, 3.0, truth.shape)
    tracker = HandTracker(tuple(noisy[0]))
    estimates = [tracker.position]
    for z in noisy[1:]:
        tracker.predict(1 / RATE)
        tracker.update(tuple(z))
        estimates.append(tracker.position)
        assert np.allclose(tracker.P, tracker.P.T) and np.all(np.linalg.eigvalsh(tracker.P) > 0)

    def rms(points: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum((points - truth)[5:] ** 2, axis=1))))

    return rms(noisy), rms(np.array(estimates))


def test_the_filter_smooths_a_hand_raised_to_point():
    truth = right_hand("point")
    assert np.ptp(truth, axis=0).max() > 20  # the hand does move: this is no still target
    raw, filtered = tracking_errors(truth)
    assert filtered < 0.9 * raw


def test_the_filter_keeps_up_with_a_waving_hand():
    raw, filtered = tracking_errors(right_hand("wave"))
    assert filtered < 1.5 * raw


def test_a_missed_frame_keeps_the_prediction_and_grows_the_uncertainty():
    tracker = HandTracker((100.0, 100.0))
    for k in range(1, 10):
        tracker.predict(1 / RATE)
        tracker.update((100.0 + 10 * k, 100.0))  # 150 px/s to the right
    tracker.predict(1 / RATE)
    before = np.trace(tracker.P)
    predicted = tracker.position
    tracker.update(None)
    assert tracker.position == predicted and tracker.missed == 1
    tracker.predict(1 / RATE)
    assert np.trace(tracker.P) > before
    assert tracker.velocity[0] == pytest.approx(150.0, rel=0.2)


def test_object_and_function_forms_agree():
    tracker = HandTracker((50.0, 60.0), measurement_noise=2.0, jerk=1e4)
    x, P = tracker.x.copy(), tracker.P.copy()
    for z in [(52.0, 61.0), (55.0, 63.5), (59.0, 66.0)]:
        dt = 1 / RATE
        tracker.predict(dt)
        tracker.update(z)
        x, P = predict(x, P, transition(dt), Q_discrete_white_noise(3, dt, 1e4, block_size=2))
        x, P = update(x, P, np.array(z), np.eye(2) * 4.0, MEASURE)
        np.testing.assert_allclose(tracker.x, x)
        np.testing.assert_allclose(tracker.P, P)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="measurement_noise must be positive"):
        HandTracker((0, 0), measurement_noise=0)
    with pytest.raises(ValueError, match="dt must be positive"):
        HandTracker((0, 0)).predict(0.0)
