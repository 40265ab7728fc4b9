"""Motions: every activity is labelled, stays in the joint limits, and varies as repetitions do."""

from __future__ import annotations

import numpy as np
import pytest

from common.body import body_shape, feature_points, forward_kinematics, limit_violations
from services.sensors.core import World
from services.sensors.motions import ACTIVITIES, TABLE_I, Performance, Subject
from services.sensors.scenario import parse_scenario

RATE = 15.0
SUBJECTS = (
    Subject("male", body_shape(1.80), speed=0.95, amplitude=1.05, handedness=0.05),
    Subject("female", body_shape(1.65, build=0.9), speed=1.1, amplitude=0.95, handedness=0.2),
)


def perform(activity: str, subject: Subject, seed: int) -> Performance:
    target = (1.0, 1.5, 0.75) if activity == "point" else None
    return Performance.draw(activity, subject, np.random.default_rng(seed), target=target)


def trajectory(performance: Performance, rate: float = RATE) -> tuple[np.ndarray, list[str]]:
    """Feature points (frames, points × 3) at ``rate``, and each frame's phase."""
    shape = performance.subject.shape
    rows, phases = [], []
    for t in np.arange(0.0, performance.duration, 1 / rate):
        frame = performance.at(float(t))
        points = feature_points(shape, forward_kinematics(shape, frame.posture))
        rows.append(np.concatenate(list(points.values())))
        phases.append(frame.phase)
        assert limit_violations(frame.posture.angles) == []
    return np.array(rows), phases


def test_table_one_has_eleven_activities():
    assert len(TABLE_I) == 11
    assert set(ACTIVITIES) == {*TABLE_I, "point", "idle"}


@pytest.mark.parametrize("activity", ACTIVITIES)
def test_sequence_is_initialisation_then_activity_then_finalisation(activity):
    points, phases = trajectory(perform(activity, SUBJECTS[0], seed=1))
    runs = [p for i, p in enumerate(phases) if i == 0 or phases[i - 1] != p]
    assert runs == ["initialisation", "activity", "finalisation"]
    assert phases.count("activity") >= 0.3 * len(phases)
    assert np.isfinite(points).all()


@pytest.mark.parametrize("activity", TABLE_I)
def test_twenty_sequences_by_two_subjects_differ_but_repeat_with_the_seed(activity):
    sequences = [
        trajectory(perform(activity, subject, seed), rate=4.0)[0]
        for subject in SUBJECTS
        for seed in range(10)
    ]
    for i, a in enumerate(sequences):
        for b in sequences[i + 1 :]:
            n = min(len(a), len(b))
            assert not np.allclose(a[:n], b[:n], atol=1e-3)
    again = trajectory(perform(activity, SUBJECTS[0], seed=3), rate=4.0)[0]
    np.testing.assert_array_equal(again, sequences[3])


def points_of(performance: Performance, t: float) -> dict[str, np.ndarray]:
    shape = performance.subject.shape
    return feature_points(shape, forward_kinematics(shape, performance.at(t).posture))


def mid_activity(performance: Performance) -> float:
    return performance.lead_in + performance.active / 2


def test_characteristic_poses():
    subject = SUBJECTS[0]

    def peak(activity, measure):
        p = perform(activity, subject, seed=2)
        ts = np.arange(p.lead_in, p.lead_in + p.active, 1 / RATE)
        return max(measure(points_of(p, float(t))) for t in ts)

    def low(activity, measure):
        p = perform(activity, subject, seed=2)
        ts = np.arange(p.lead_in, p.lead_in + p.active, 1 / RATE)
        return min(measure(points_of(p, float(t))) for t in ts)

    # waving: the right hand rises above the head's centre
    assert peak("wave", lambda q: q["r_hand"][2] - q["head_centre"][2]) > 0.0
    # clapping: the palms meet
    assert low("clap", lambda q: np.linalg.norm(q["r_hand"] - q["l_hand"])) < 0.08
    # balancing on the left leg: the right foot leaves the floor, the left stays
    assert peak("balance", lambda q: q["r_sole"][2]) > 0.15
    assert peak("balance", lambda q: q["l_sole"][2]) < 0.02
    # kicking: the right foot swings forward
    assert peak("kick", lambda q: q["r_sole"][1] - q["sacroiliac"][1]) > 0.4
    # bowing: the head drops
    assert low("bow", lambda q: q["skull_vertex"][2]) < subject.shape.stature - 0.3
    # flapping: both hands up to shoulder height
    assert peak("flap", lambda q: min(q["r_hand"][2], q["l_hand"][2]) - q["r_shoulder"][2]) > -0.1
    # sitting: the pelvis ends at seat height
    sit = perform("sit", subject, seed=2)
    assert points_of(sit, sit.duration)["sacroiliac"][2] < 0.6


def test_walk_goes_to_its_destination():
    p = Performance.draw(
        "walk", SUBJECTS[1], np.random.default_rng(0), start=(4.0, -1.0), destination=(2.0, 0.0)
    )
    start = points_of(p, 0.0)["sacroiliac"][:2]
    end = points_of(p, p.duration)["sacroiliac"][:2]
    assert np.linalg.norm(start - [4.0, -1.0]) < 0.05
    # where it was sent (the pelvis sways a few centimetres about its path)
    assert np.linalg.norm(end - [2.0, 0.0]) < 0.05


def test_a_person_walks_without_jumping_from_one_step_to_the_next():
    # 1.6 m is 1.2 of his strides: in whole strides he stopped 0.3 m short and jumped the rest
    world = World(parse_scenario({"name": "walks", "seed": 3, "duration": 8.0, "people": [{
        "id": 1, "name": "walker", "stature": 1.75, "start": [2.8, -0.8], "script": [
            {"activity": "walk", "to": [2.8, 0.8]}, {"activity": "walk", "to": [2.8, -0.8]}],
    }]}, "walks"))  # fmt: skip
    pelvis = np.array([frame.posture.root[:2, 3] for k in range(int(8.0 * RATE))
                       for _, frame, _ in world.people_at(k / RATE)])  # fmt: skip
    steps = np.linalg.norm(np.diff(pelvis, axis=0), axis=1)
    assert steps.max() < 0.15  # 2.2 m/s at 15 Hz; the walk's own pace is under 1.5 m/s
    assert np.linalg.norm(pelvis[-1] - [2.8, -0.8]) < 0.05


def test_pointing_arm_aims_at_the_target():
    target = np.array([1.0, 1.5, 0.75])
    p = perform("point", SUBJECTS[0], seed=4)
    q = points_of(p, mid_activity(p))
    arm = q["r_dactylion"] - q["r_shoulder"]
    to_target = target - q["r_shoulder"]
    cos = arm @ to_target / np.linalg.norm(arm) / np.linalg.norm(to_target)
    assert cos > 0.98


def test_bad_subjects_and_activities_are_refused():
    with pytest.raises(ValueError, match=r"speed 3 is outside \[0.6, 1.6\]"):
        Subject("x", body_shape(1.7), speed=3)
    with pytest.raises(ValueError, match="unknown activity 'dance'"):
        Performance.draw("dance", SUBJECTS[0], np.random.default_rng(0))
    with pytest.raises(ValueError, match="pointing needs a target"):
        Performance.draw("point", SUBJECTS[0], np.random.default_rng(0))
