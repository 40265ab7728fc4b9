"""The features of Table II against values worked out by hand on synthetic bodies."""

from __future__ import annotations

import numpy as np
import pytest

from common.body import (
    JOINTS,
    PARTS,
    Posture,
    body_shape,
    forward_kinematics,
    rotation_x,
    rotation_y,
    rotation_z,
    transform,
)
from services.activity.features import (
    FEATURE_BY_NAME,
    FEATURES,
    HOLDS_OBJECT,
    INTRINSIC,
    PRIMITIVE,
    BodyFrame,
    FeatureExtractor,
    Windows,
    features_of,
    paired_covariance,
    periods,
    planarity,
    slope,
    torso_angles,
)

SHAPE = body_shape(1.75)
LENGTHS = {name: SHAPE.parts[name].length for name in PARTS}
UPPER_ARM = SHAPE.parts["upper_arm_right"].length
LOWER_ARM = SHAPE.parts["lower_arm_right"].length
SHOULDER_Z = SHAPE.parts["torso"].length - SHAPE.shoulder_drop  # above the sacroiliac


def standing_root(heading: float = 0.0, xy=(0.0, 0.0), tilt=None) -> np.ndarray:
    rotation = rotation_z(heading) if tilt is None else rotation_z(heading) @ tilt
    return transform(rotation, np.array([*xy, SHAPE.leg_length]))


def frame(stamp: float, angles=None, root=None) -> BodyFrame:
    """A body frame of the 1.75 m adult: joint angles (radians) by joint name."""
    posture = Posture(
        standing_root() if root is None else root,
        {k: np.asarray(v, dtype=float) for k, v in (angles or {}).items()},
    )
    return BodyFrame(stamp, forward_kinematics(SHAPE, posture), dict(LENGTHS))


def f(vector: np.ndarray, number: int) -> float:
    """Feature ``number`` (1-based, as in Table II)."""
    return float(vector[number - 1])


def at(vector: np.ndarray, *numbers: int) -> np.ndarray:
    return np.array([vector[n - 1] for n in numbers])


def number(name: str) -> int:
    return FEATURE_BY_NAME[name].number


STEP = 1 / 16  # 16 Hz: exact binary stamps, so window edges are not a matter of rounding


# -- numbering -------------------------------------------------------------------------


def test_table_ii_has_119_features_numbered_in_order_with_unique_names():
    assert len(FEATURES) == 119
    assert [feature.number for feature in FEATURES] == list(range(1, 120))
    assert len({feature.name for feature in FEATURES}) == 119
    assert FEATURES[:45] == PRIMITIVE and len(PRIMITIVE) == 45
    assert FEATURES[:118] == INTRINSIC and len(INTRINSIC) == 118
    assert HOLDS_OBJECT is FEATURES[118] and HOLDS_OBJECT.number == 119
    assert HOLDS_OBJECT.name == "holds_object"
    assert all(FEATURE_BY_NAME[feature.name] is feature for feature in FEATURES)


@pytest.mark.parametrize(
    ("numbers", "names", "description"),
    [
        ((1, 2, 3), ("torso_angle_pitch", "torso_angle_roll", "torso_angle_heading"),
         "Torso angle"),
        ((4,), ("head_angle_flexion",), "Head angle"),
        ((22,), ("right_lower_arm_angle_flexion",), "Right lower arm angle"),
        ((31, 32, 33), ("head_position_x", "head_position_y", "head_position_z"),
         "Head position"),
        ((34,), ("right_hand_position_x",), "Right hand position"),
        ((46,), ("torso_angular_velocity_pitch",), "Torso angular velocity"),
        ((76, 77, 78), ("body_velocity_x", "body_velocity_y", "body_velocity_z"),
         "Body velocity"),
        ((79,), ("right_hand_velocity_x",), "Right hand velocity"),
        ((91,), ("body_position_planarity",), "Body position planarity"),
        ((95,), ("left_foot_position_planarity",), "Left foot position planarity"),
        ((96, 97), ("right_hand_position_variance", "left_hand_position_variance"), None),
        ((98, 101), ("hand_covariance", "knee_covariance"), None),
        ((102,), ("hand_distance_period",), "Hand distance period"),
        ((111,), ("left_shoulder_angle_period",), "Left shoulder angle period"),
        ((112,), ("hand_distance",), "Distance between hands"),
        ((113, 114, 115),
         ("mean_right_hand_position_x", "mean_right_hand_position_y",
          "mean_right_hand_position_z"),
         "Mean right hand position"),
        ((116,), ("mean_left_hand_position_x",), "Mean left hand position"),
        ((119,), ("holds_object",), "Person holds object"),
    ],
)  # fmt: skip
def test_table_ii_rows(numbers, names, description):
    for n, name in zip(numbers, names, strict=True):
        assert FEATURES[n - 1].name == name
        assert number(name) == n
        if description is not None:
            assert FEATURES[n - 1].description == description


# -- angles ----------------------------------------------------------------------------


def test_joint_angles_of_a_known_posture_are_the_features_of_their_parts():
    vector = FeatureExtractor().update(
        frame(
            0.0,
            {
                "elbow_right": (1.0, 0.0, 0.0),
                "shoulder_left": (0.5, 0.0, 0.0),
                "neck": (0.3, 0.0, 0.0),
                "knee_left": (0.7, 0.0, 0.0),
                "hip_right": (0.4, 0.1, -0.2),
                "shoulder_right": (0.2, 0.6, 0.3),
            },
        )
    )
    assert f(vector, 22) == pytest.approx(1.0)  # right lower arm: the elbow's flexion
    assert f(vector, 7) == pytest.approx(0.5)  # left upper arm: the shoulder's flexion
    assert f(vector, 4) == pytest.approx(0.3)  # head: the neck's flexion
    assert f(vector, 25) == pytest.approx(0.7)  # left lower leg: the knee's flexion
    np.testing.assert_allclose(at(vector, 16, 17, 18), [0.4, 0.1, -0.2], atol=1e-12)
    np.testing.assert_allclose(at(vector, 10, 11, 12), [0.2, 0.6, 0.3], atol=1e-12)
    assigned = {4, 7, 10, 11, 12, 16, 17, 18, 22, 25}
    others = [n for n in range(1, 31) if n not in assigned]
    np.testing.assert_allclose(at(vector, *others), 0.0, atol=1e-12)


def test_a_joints_fixed_degrees_of_freedom_read_at_their_fixed_value():
    # The tracker's soft hinges let an elbow abduct and a knee abduct and twist a little;
    # the joints have no such freedom, so those features stay 0 and still, while the
    # free angles (an elbow's flexion and twist, a knee's flexion) are read as they are.
    times = np.arange(12) * STEP
    frames = [
        frame(t, {"elbow_right": (1.0, 0.06 * np.sin(9 * t), 0.3),
                  "knee_left": (0.7, 0.05 * np.cos(7 * t), -0.07 * np.sin(5 * t))})
        for t in times
    ]  # fmt: skip
    vectors = features_of(frames)
    fixed = [
        number(f"right_lower_arm_{k}") for k in ("angle_abduction", "angular_velocity_abduction")
    ]
    fixed += [number(f"left_lower_leg_{k}_{a}") for k in ("angle", "angular_velocity")
              for a in ("abduction", "twist")]  # fmt: skip
    np.testing.assert_array_equal(vectors[:, [n - 1 for n in fixed]], 0.0)
    np.testing.assert_allclose(vectors[:, number("right_lower_arm_angle_flexion") - 1], 1.0)
    np.testing.assert_allclose(vectors[:, number("right_lower_arm_angle_twist") - 1], 0.3)
    np.testing.assert_allclose(vectors[:, number("left_lower_leg_angle_flexion") - 1], 0.7)


@pytest.mark.parametrize(
    ("pitch", "roll", "heading"), [(0.4, 0.0, 0.0), (0.0, 0.2, 0.0), (0.3, -0.15, 2.5)]
)
def test_torso_angles_invert_heading_roll_and_pitch(pitch, roll, heading):
    rotation = rotation_z(heading) @ rotation_y(roll) @ rotation_x(-pitch)
    np.testing.assert_allclose(torso_angles(rotation), [pitch, roll, heading], atol=1e-12)
    vector = FeatureExtractor().update(
        frame(0.0, root=transform(rotation, np.array([0.0, 0.0, SHAPE.leg_length])))
    )
    np.testing.assert_allclose(at(vector, 1, 2, 3), [pitch, roll, heading], atol=1e-12)


def test_a_bow_tips_the_torso_forward_and_the_head_in_front_of_the_hips():
    bow = rotation_x(-0.4)  # the spine (z) turns towards the torso's y
    vector = FeatureExtractor().update(frame(0.0, root=standing_root(tilt=bow)))
    assert f(vector, 1) == pytest.approx(0.4)
    centre = SHAPE.parts["torso"].length + 0.5 * SHAPE.parts["head"].length
    np.testing.assert_allclose(
        at(vector, 31, 32, 33), [0.0, centre * np.sin(0.4), centre * np.cos(0.4)], atol=1e-12
    )


# -- positions ---------------------------------------------------------------------------


def test_positions_of_a_simple_pose_worked_out_by_hand():
    vector = FeatureExtractor().update(frame(0.0, {"elbow_right": (1.0, 0.0, 0.0)}))
    x = SHAPE.shoulder_offset
    # the right forearm points forward and down from the elbow
    right = [x, LOWER_ARM * np.sin(1.0), SHOULDER_Z - UPPER_ARM - LOWER_ARM * np.cos(1.0)]
    left = [-x, 0.0, SHOULDER_Z - UPPER_ARM - LOWER_ARM]
    np.testing.assert_allclose(at(vector, 34, 35, 36), right, atol=1e-12)
    np.testing.assert_allclose(at(vector, 37, 38, 39), left, atol=1e-12)
    leg = SHAPE.leg_length
    np.testing.assert_allclose(at(vector, 40, 41, 42), [SHAPE.hip_offset, 0, -leg], atol=1e-12)
    np.testing.assert_allclose(at(vector, 43, 44, 45), [-SHAPE.hip_offset, 0, -leg], atol=1e-12)
    head = SHAPE.parts["torso"].length + 0.5 * SHAPE.parts["head"].length
    np.testing.assert_allclose(at(vector, 31, 32, 33), [0.0, 0.0, head], atol=1e-12)
    assert f(vector, 112) == pytest.approx(np.linalg.norm(np.subtract(right, left)))


def waving(t: float) -> dict[str, tuple[float, float, float]]:
    """Arms and legs moving at different rates: a posture that changes in every feature."""
    return {
        "shoulder_right": (0.8 + 0.4 * np.sin(2 * np.pi * t / 0.6), 0.3, 0.1),
        "elbow_right": (0.9 + 0.3 * np.sin(2 * np.pi * t / 0.9), 0.0, 0.0),
        "shoulder_left": (0.3 + 0.2 * np.cos(2 * np.pi * t / 0.7), 0.2 * t, 0.0),
        "neck": (0.2 * t, 0.1, -0.1),
        "hip_right": (0.3 * np.sin(2 * np.pi * t / 1.1), 0.05, 0.0),
        "knee_left": (0.4 + 0.2 * t, 0.0, 0.0),
    }


def test_features_do_not_depend_on_where_the_person_stands_or_faces():
    times = np.arange(40) * STEP
    here = features_of(frame(t, waving(t)) for t in times)
    turned = standing_root(heading=2.0, xy=(3.0, -1.5))
    there = features_of(frame(t, waving(t), root=turned) for t in times)
    np.testing.assert_allclose(there[:, 2], here[:, 2] + 2.0, atol=1e-12)  # the heading
    others = [i for i in range(119) if i != 2]
    np.testing.assert_allclose(there[:, others], here[:, others], atol=1e-9)


# -- velocities ----------------------------------------------------------------------------


def test_walking_forward_is_body_velocity_along_y_in_the_persons_frame():
    heading, speed = 0.7, 1.2
    facing = np.array([-np.sin(heading), np.cos(heading)])  # the torso's y in the world
    frames = [
        frame(t, root=standing_root(heading, xy=(1.0, 2.0) + speed * t * facing))
        for t in np.arange(12) * STEP
    ]
    vector = features_of(frames)[-1]
    np.testing.assert_allclose(at(vector, 76, 77, 78), [0.0, speed, 0.0], atol=1e-9)
    assert f(vector, 91) == pytest.approx(1.0)  # a straight line is planar
    # hands and feet keep their places on the body: no velocity of their own
    np.testing.assert_allclose(vector[78:90], 0.0, atol=1e-9)


def test_side_step_is_body_velocity_along_x():
    heading = -1.1
    right = np.array([np.cos(heading), np.sin(heading)])  # the torso's x in the world
    frames = [frame(t, root=standing_root(heading, xy=0.5 * t * right)) for t in np.arange(8) / 10]
    np.testing.assert_allclose(at(features_of(frames)[-1], 76, 77, 78), [0.5, 0, 0], atol=1e-9)


def test_a_joint_angle_ramping_linearly_has_its_rate_as_angular_velocity():
    rate = 0.8
    frames = [frame(t, {"elbow_right": (0.2 + rate * t, 0, 0)}) for t in np.arange(10) * STEP]
    vectors = features_of(frames)
    assert f(vectors[0], 67) == 0.0  # one frame has no rate yet
    name = "right_lower_arm_angular_velocity_flexion"
    assert number(name) == 67
    np.testing.assert_allclose(vectors[1:, 66], rate, atol=1e-9)
    others = [i for i in range(45, 75) if i != 66]
    np.testing.assert_allclose(vectors[:, others], 0.0, atol=1e-9)


def test_velocities_look_at_the_last_rate_seconds_only():
    windows = Windows(rate=0.25, history=2.0)
    times = np.arange(25) * STEP  # the elbow moves for 1 s, then holds still
    frames = [frame(t, {"elbow_right": (0.2 + 0.5 * min(t, 1.0), 0, 0)}) for t in times]
    vectors = features_of(frames, windows)
    assert f(vectors[15], 67) == pytest.approx(0.5)  # t = 0.9375: still moving
    assert f(vectors[-1], 67) == pytest.approx(0.0, abs=1e-12)  # t = 1.5: still for 0.5 s


def test_a_hand_moving_forward_has_its_velocity_in_the_persons_frame():
    # the whole right arm turns forward; the hand moves along y and up
    frames = [
        frame(t, {"shoulder_right": (0.5 * t, 0, 0)}, root=standing_root(heading=1.3))
        for t in np.arange(3) * STEP
    ]
    vectors = features_of(frames)
    positions = vectors[:, 33:36]
    expected = (positions[-1] - positions[0]) / (2 * STEP)  # the slope of three even steps
    np.testing.assert_allclose(at(vectors[-1], 79, 80, 81), expected, atol=1e-12)
    assert f(vectors[-1], 80) > 0  # forward
    np.testing.assert_allclose(vectors[-1][81:90], 0.0, atol=1e-12)  # the others keep still


def test_the_heading_continues_through_pi_and_its_rate_is_the_turn():
    turn = 1.5  # rad/s, from 3.0 rad: crosses π after about 0.1 s
    frames = [frame(t, root=standing_root(3.0 + turn * t)) for t in np.arange(10) * STEP]
    vectors = features_of(frames)
    np.testing.assert_allclose(vectors[:, 2], 3.0 + turn * np.arange(10) * STEP, atol=1e-12)
    assert vectors[-1, 2] > np.pi
    np.testing.assert_allclose(vectors[1:, 47], turn, atol=1e-9)  # feature 48


def test_slope_is_least_squares_and_zero_without_two_stamps():
    times = np.array([0.0, 0.1, 0.3, 0.35])
    values = np.stack([2.0 * times + 1.0, -times], axis=1)
    np.testing.assert_allclose(slope(times, values), [2.0, -1.0])
    noisy = values[:, 0] + np.array([0.01, -0.02, 0.015, 0.0])
    assert slope(times, noisy) == pytest.approx(np.polyfit(times, noisy, 1)[0])
    np.testing.assert_array_equal(slope(times[:1], values[:1]), [0.0, 0.0])
    np.testing.assert_array_equal(slope(np.zeros(3), np.ones((3, 2))), [0.0, 0.0])


# -- periods ----------------------------------------------------------------------------


def test_periods_of_pure_sines_within_a_few_percent():
    times = np.arange(31) / 15  # 15 Hz over 2 s
    truth = np.array([0.3, 0.55, 0.8])
    signals = np.array([np.sin(2 * np.pi * times / p + 0.4) for p in truth])
    np.testing.assert_allclose(periods(times, 0.5 * signals, 2.0), truth, rtol=0.03)


def test_periods_of_unevenly_stamped_sines():
    rng = np.random.default_rng(3)
    times = np.sort(np.arange(31) / 15 + rng.uniform(-0.01, 0.01, 31))
    truth = np.array([0.3, 0.55, 0.8])
    signals = np.array([np.sin(2 * np.pi * times / p) for p in truth])
    np.testing.assert_allclose(periods(times, signals, 2.0), truth, rtol=0.03)


def test_still_or_barely_moving_or_short_signals_have_no_period():
    times = np.arange(31) / 15
    signals = np.array(
        [
            np.full(31, 0.7),  # constant
            0.3 * times,  # a trend, no oscillation
            0.005 * np.sin(2 * np.pi * times / 0.5),  # tremor under the threshold
            np.sin(2 * np.pi * times / 0.5),  # the one that has a period
        ]
    )
    found = periods(times, signals, 2.0)
    np.testing.assert_array_equal(found[:3], 0.0)
    assert found[3] == pytest.approx(0.5, rel=0.03)
    short = periods(times[:5], signals[:, :5], 2.0)  # five samples are too few
    np.testing.assert_array_equal(short, 0.0)


def test_a_signal_slower_than_the_history_has_no_period_and_none_is_out_of_range():
    times = np.arange(31) / 15
    # Strongest below the band of 0.2-2 s: a parabola through the band's edge put their
    # peaks near 0 Hz, giving periods of seconds to hours.
    slow = [np.sin(2 * np.pi * times / p) for p in (3.0, 4.0, 6.0)] + [(times - 1.0) ** 2]
    np.testing.assert_array_equal(periods(times, np.array(slow), 2.0), 0.0)
    walks = np.random.default_rng(7).normal(size=(300, 31)).cumsum(axis=1) * 0.05
    found = periods(times, walks, 2.0)
    assert np.all((found == 0) | ((found >= 0.2) & (found <= 2.0)))
    assert np.mean(found > 0) > 0.2  # a random walk often has a period in the band


def test_the_period_of_a_knee_and_a_shoulder_at_their_feature_numbers():
    times = np.arange(33) / 16  # 2 s of history at 16 Hz
    frames = [
        frame(
            t,
            {
                "knee_right": (0.6 + 0.4 * np.sin(2 * np.pi * t / 0.8), 0, 0),
                "shoulder_left": (0.8 + 0.3 * np.sin(2 * np.pi * t / 0.55), 0, 0),
            },
        )
        for t in times
    ]
    vector = features_of(frames)[-1]
    assert number("right_knee_angle_period") == 104
    assert f(vector, 104) == pytest.approx(0.8, rel=0.03)
    assert number("left_shoulder_angle_period") == 111
    assert f(vector, 111) == pytest.approx(0.55, rel=0.03)
    # the left arm swings, so the distance between the hands has the same period
    assert f(vector, 102) == pytest.approx(0.55, rel=0.03)
    assert f(vector, 103) == pytest.approx(0.8, rel=0.03)  # the right foot moves with the knee
    still = [105, 106, 107, 108, 109, 110]  # left knee, hips, elbows, right shoulder
    np.testing.assert_array_equal(at(vector, *still), 0.0)


# -- planarity ----------------------------------------------------------------------------


def test_planarity_of_a_plane_and_a_line_is_one_and_of_a_cloud_near_zero():
    rng = np.random.default_rng(0)
    u, v = rng.normal(size=(2, 200, 1))
    normal_basis = np.array([[1.0, 2.0, 0.5], [-0.3, 0.4, 1.0]])
    plane = u * normal_basis[0] + v * normal_basis[1] + np.array([1.0, -2.0, 3.0])
    line = u * np.array([0.2, -1.0, 0.7]) + 5.0
    cloud = rng.normal(size=(5000, 3))
    assert planarity(plane) == pytest.approx(1.0)
    assert planarity(line) == pytest.approx(1.0)
    assert planarity(cloud) == pytest.approx(0.0, abs=0.1)


def test_planarity_by_hand_and_in_batches():
    rng = np.random.default_rng(1)
    # a flat box: spreads 3, 2 and 1 along three axes
    box = rng.normal(size=(400, 3)) * np.array([3.0, 2.0, 1.0])
    eigenvalues = np.linalg.eigvalsh(np.cov(box.T, bias=True))
    expected = 1 - 3 * eigenvalues[0] / eigenvalues.sum()
    assert planarity(box) == pytest.approx(expected)
    batch = np.stack([box, box[:, [2, 0, 1]] + 7.0, np.zeros((400, 3))])
    found = planarity(batch)
    assert found.shape == (3,)
    np.testing.assert_allclose(found, [expected, expected, 0.0])  # no motion: 0
    assert planarity(np.zeros((2, 4, 2, 3))).shape == (2, 4)  # under three points: 0
    np.testing.assert_array_equal(planarity(np.ones((2, 4, 2, 3))), 0.0)


def test_a_point_that_barely_moves_has_no_planarity():
    # A tracked sacroiliac of a person standing still jitters by millimetres in every
    # direction; that is no trajectory, and its planarity is 0 as that of a still point.
    rng = np.random.default_rng(2)
    jitter = rng.normal(size=(30, 3)) * 0.004
    assert planarity(jitter) == 0.0
    moving = jitter * 25.0  # the same shape, 10 cm wide: its PCA's value
    eigenvalues = np.linalg.eigvalsh(np.cov(moving.T, bias=True))
    assert planarity(moving) == pytest.approx(1 - 3 * eigenvalues[0] / eigenvalues.sum())
    assert 0.0 < planarity(moving) < 1.0


def test_a_hand_circling_in_a_plane_has_planarity_one():
    # the right arm swings forward and back: the hand moves in the person's y-z plane
    times = np.arange(20) * STEP
    frames = [frame(t, {"shoulder_right": (0.8 + 0.5 * np.sin(4 * t), 0, 0)}) for t in times]
    vector = features_of(frames)[-1]
    assert f(vector, 92) == pytest.approx(1.0)
    assert f(vector, 93) == 0.0  # the left hand keeps still


# -- variances, covariances, distances, means -------------------------------------------


def swinging(times: np.ndarray, mirror: bool) -> list[BodyFrame]:
    out = []
    for t in times:
        swing = 0.3 * np.sin(2 * np.pi * t / 0.9)
        out.append(
            frame(
                t,
                {
                    "shoulder_right": (0.5 + swing, 0.1, 0.0),
                    "shoulder_left": (0.5 + (swing if mirror else -swing), 0.1, 0.0),
                    "hip_right": (0.2 + swing, 0.0, 0.0),
                    "hip_left": (0.2 + (swing if mirror else -swing), 0.0, 0.0),
                    "knee_right": (0.3 + swing, 0.0, 0.0),
                    "knee_left": (0.3 - swing, 0.0, 0.0),
                    "elbow_left": (0.4 + 0.2 * np.cos(3 * t), 0.0, 0.0),
                },
            )
        )
    return out


def covariance(a: np.ndarray, b: np.ndarray) -> float:
    """Σ over coordinates of cov(a_i, b_i), the population covariance, by numpy."""
    return float(sum(np.cov(a[:, i], b[:, i], bias=True)[0, 1] for i in range(a.shape[1])))


@pytest.mark.parametrize("mirror", [True, False])
def test_variances_covariances_distance_and_means_against_numpy(mirror):
    times = np.arange(24) * STEP  # 1.4 s: the whole stream is in the window
    vectors = features_of(swinging(times, mirror))
    last = vectors[-1]
    right, left = vectors[:, 33:36], vectors[:, 36:39]
    right_foot, left_foot = vectors[:, 39:42], vectors[:, 42:45]
    flip = np.array([-1.0, 1.0, 1.0])
    assert f(last, 96) == pytest.approx(np.var(right, axis=0).sum())
    assert f(last, 97) == pytest.approx(np.var(left, axis=0).sum())
    assert f(last, 98) == pytest.approx(covariance(left * flip, right))
    assert f(last, 99) == pytest.approx(covariance(left_foot * flip, right_foot))
    assert f(last, 100) == pytest.approx(covariance(vectors[:, 12:15], vectors[:, 15:18]))
    assert f(last, 101) == pytest.approx(covariance(vectors[:, 24:27], vectors[:, 27:30]))
    assert f(last, 112) == pytest.approx(np.linalg.norm(right[-1] - left[-1]))
    np.testing.assert_allclose(at(last, 113, 114, 115), right.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(at(last, 116, 117, 118), left.mean(axis=0), atol=1e-12)
    # mirror-image motions covary positively, alternating ones negatively
    sign = 1 if mirror else -1
    assert sign * f(last, 98) > 1e-4
    assert sign * f(last, 99) > 1e-4
    assert sign * f(last, 100) > 1e-4
    assert f(last, 101) < -1e-4  # the knees alternate in both


def test_paired_covariance_sums_the_coordinates_covariances():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(50, 3))
    b = 0.5 * a + rng.normal(size=(50, 3))
    assert paired_covariance(a, b) == pytest.approx(covariance(a, b))
    assert paired_covariance(a, -a) == pytest.approx(-np.var(a, axis=0).sum())
    assert paired_covariance(a, np.ones((50, 3))) == pytest.approx(0.0)


def test_window_statistics_forget_frames_older_than_the_history():
    windows = Windows(rate=0.25, history=1.0)
    times = np.arange(40) * STEP  # 2.4 s
    vectors = features_of(swinging(times, mirror=True), windows)
    kept = times >= times[-1] - 1.0  # 17 frames
    assert kept.sum() == 17
    right = vectors[kept, 33:36]
    np.testing.assert_allclose(vectors[-1, 112:115], right.mean(axis=0), atol=1e-12)
    assert f(vectors[-1], 96) == pytest.approx(np.var(right, axis=0).sum())
    assert f(vectors[-1], 96) != pytest.approx(np.var(vectors[:, 33:36], axis=0).sum())


def test_holding_an_object_sets_feature_119_only():
    extractor = FeatureExtractor()
    without = extractor.update(frame(0.0))
    holding = extractor.update(frame(STEP), holds_object=True)
    assert f(without, 119) == 0.0 and f(holding, 119) == 1.0
    np.testing.assert_array_equal(holding[:118], without[:118])  # a still body
    assert f(extractor.update(frame(2 * STEP)), 119) == 0.0


# -- bad input --------------------------------------------------------------------------


def check_unchanged_after(extractor: FeatureExtractor, good: list[BodyFrame]) -> None:
    """The extractor goes on as one that never saw the bad frame."""
    clean = FeatureExtractor()
    for body in good[:-1]:
        clean.update(body)
    np.testing.assert_array_equal(extractor.update(good[-1]), clean.update(good[-1]))


def fed(frames: list[BodyFrame]) -> FeatureExtractor:
    extractor = FeatureExtractor()
    for body in frames:
        extractor.update(body)
    return extractor


GOOD = [frame(t, waving(t)) for t in np.arange(6) * STEP]


def test_a_missing_part_is_refused_and_the_window_kept():
    extractor = fed(GOOD[:5])
    body = GOOD[5]
    poses = {k: v for k, v in body.poses.items() if k != "head"}
    with pytest.raises(ValueError, match=r"body model at 0\.3125: missing part\(s\) head"):
        extractor.update(BodyFrame(body.stamp, poses, body.lengths))
    lengths = {k: v for k, v in body.lengths.items() if k != "lower_leg_left"}
    with pytest.raises(ValueError, match=r"missing part\(s\) lower_leg_left"):
        extractor.update(BodyFrame(body.stamp, body.poses, lengths))
    assert extractor.last_stamp == GOOD[4].stamp
    check_unchanged_after(extractor, GOOD)


def test_a_pose_or_length_not_finite_is_refused_and_the_window_kept():
    extractor = fed(GOOD[:5])
    body = GOOD[5]
    poses = dict(body.poses)
    poses["lower_arm_left"] = poses["lower_arm_left"].copy()
    poses["lower_arm_left"][1, 3] = np.nan
    with pytest.raises(ValueError, match=r"part\(s\) lower_arm_left not finite"):
        extractor.update(BodyFrame(body.stamp, poses, body.lengths))
    with pytest.raises(ValueError, match=r"part\(s\) torso not finite"):
        extractor.update(BodyFrame(body.stamp, body.poses, {**body.lengths, "torso": np.inf}))
    check_unchanged_after(extractor, GOOD)


def test_a_stamp_not_after_the_last_one_is_refused_and_the_window_kept():
    extractor = fed(GOOD[:5])
    late = GOOD[5]
    with pytest.raises(
        ValueError, match=r"stamp 0\.250000 is not after the last one \(0\.250000\)"
    ):
        extractor.update(BodyFrame(GOOD[4].stamp, late.poses, late.lengths))
    with pytest.raises(ValueError, match="not after the last one"):
        extractor.update(BodyFrame(0.1, late.poses, late.lengths))
    with pytest.raises(ValueError, match="stamp nan is not finite"):
        extractor.update(BodyFrame(float("nan"), late.poses, late.lengths))
    check_unchanged_after(extractor, GOOD)


def test_reset_starts_a_new_stream():
    extractor = fed(GOOD)
    extractor.reset()
    assert extractor.last_stamp is None
    again = extractor.update(GOOD[0])  # an earlier stamp is fine after a reset
    np.testing.assert_array_equal(again, FeatureExtractor().update(GOOD[0]))


@pytest.mark.parametrize(
    ("rate", "history"), [(0.0, 2.0), (-0.1, 2.0), (3.0, 2.0), (0.3, 10.5), (np.nan, 2.0)]
)
def test_bad_windows_are_refused(rate, history):
    with pytest.raises(ValueError, match=r"windows must satisfy 0 < rate <= history <= 10 s"):
        Windows(rate=rate, history=history)


def test_features_of_is_update_frame_by_frame():
    times = np.arange(50) * STEP
    frames = [frame(t, waving(t), root=standing_root(0.1 * t, xy=(0.3 * t, 0))) for t in times]
    windows = Windows(rate=0.3, history=1.5)
    extractor = FeatureExtractor(windows)
    one_by_one = np.array([extractor.update(body) for body in frames])
    whole = features_of(frames, windows)
    assert whole.shape == (50, 119)
    np.testing.assert_array_equal(whole, one_by_one)
    assert np.isfinite(whole).all()
    assert features_of([]).shape == (0, 119)


def test_each_joint_bent_alone_moves_only_its_parts_flexion():
    for joint in JOINTS:
        vector = FeatureExtractor().update(frame(0.0, {joint.name: (0.3, 0.0, 0.0)}))
        part = joint.child
        if part == "head":
            expected = "head_angle_flexion"
        else:
            side = part.rsplit("_", 1)[-1]
            expected = f"{side}_{part.removesuffix('_' + side)}_angle_flexion"
        assert f(vector, number(expected)) == pytest.approx(0.3), joint.name
        moved = [FEATURES[i].name for i in range(30) if abs(vector[i]) > 1e-9]
        assert moved == [expected], joint.name
