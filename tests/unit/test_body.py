"""The body model: sizes, joints and forward kinematics against poses worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from common.body import (
    AGE_CLASSES,
    FEATURE_POINTS,
    JOINT_BY_NAME,
    JOINTS,
    PARTS,
    Posture,
    body_shape,
    clip_to_limits,
    feature_points,
    forward_kinematics,
    joint_rotation,
    limit_violations,
    rotation_z,
    transform,
)

STATURE = 1.75


def standing(shape, yaw=0.0, xy=(0.0, 0.0), angles=None):
    root = transform(rotation_z(yaw), np.array([*xy, shape.leg_length]))
    return Posture(root, {k: np.asarray(v, dtype=float) for k, v in (angles or {}).items()})


def points(angles=None, yaw=0.0, xy=(0.0, 0.0)):
    shape = body_shape(STATURE)
    return shape, feature_points(shape, forward_kinematics(shape, standing(shape, yaw, xy, angles)))


def test_ten_parts_in_a_tree_rooted_at_the_torso():
    assert len(PARTS) == 10
    children = [j.child for j in JOINTS]
    assert sorted([*children, "torso"]) == sorted(PARTS)
    # every parent comes before its children, so forward kinematics needs one pass
    seen = {"torso"}
    for joint in JOINTS:
        assert joint.parent in seen
        seen.add(joint.child)


def test_standing_person_spans_floor_to_stature():
    _shape, p = points()
    assert p["skull_vertex"][2] == pytest.approx(STATURE)
    assert p["l_sole"][2] == pytest.approx(0.0, abs=1e-12)
    assert p["r_sole"][2] == pytest.approx(0.0, abs=1e-12)
    # hands hang beside the thighs, the right one on the +x side (the person's right)
    assert p["r_hand"][0] > 0 > p["l_hand"][0]
    assert 0.6 < p["r_dactylion"][2] < 0.75
    # the face looks forward (+y)
    assert p["sellion"][1] > 0.05


def test_arm_raised_forward_points_along_y_at_shoulder_height():
    shape, p = points({"shoulder_right": (np.pi / 2, 0, 0)})
    arm = shape.parts["upper_arm_right"].length + shape.parts["lower_arm_right"].length
    expected = p["r_shoulder"] + np.array([0.0, arm, 0.0])
    np.testing.assert_allclose(p["r_dactylion"], expected, atol=1e-12)


def test_equal_abduction_gives_mirror_images():
    _, p = points({"shoulder_right": (0, np.pi / 2, 0), "shoulder_left": (0, np.pi / 2, 0)})
    assert p["r_dactylion"][0] > 0.6
    np.testing.assert_allclose(p["l_dactylion"], p["r_dactylion"] * [-1, 1, 1], atol=1e-12)
    np.testing.assert_allclose(p["l_dactylion"][2], p["l_shoulder"][2], atol=1e-12)


def test_knee_bends_backwards_and_elbow_forwards():
    shape, p = points({"knee_left": (np.pi / 2, 0, 0), "elbow_right": (np.pi / 2, 0, 0)})
    shank = shape.parts["lower_leg_left"].length
    np.testing.assert_allclose(p["l_sole"], p["l_knee"] + [0, -shank, 0], atol=1e-12)
    forearm = shape.parts["lower_arm_right"].length
    np.testing.assert_allclose(p["r_dactylion"], p["r_elbow"] + [0, forearm, 0], atol=1e-12)


def test_nod_moves_the_face_forward_and_down():
    _, straight = points()
    _, nodding = points({"neck": (0.4, 0, 0)})
    assert nodding["sellion"][1] > straight["sellion"][1]
    assert nodding["skull_vertex"][2] < straight["skull_vertex"][2]


def test_root_transform_moves_and_turns_the_whole_body():
    _, here = points({"shoulder_right": (1.0, 0.2, 0.3)})
    _, there = points({"shoulder_right": (1.0, 0.2, 0.3)}, yaw=np.pi / 2, xy=(2.0, 1.0))
    turn = rotation_z(np.pi / 2)
    for name in FEATURE_POINTS:
        np.testing.assert_allclose(there[name], turn @ here[name] + [2.0, 1.0, 0.0], atol=1e-12)


def test_part_frames_are_rigid_transforms():
    shape = body_shape(STATURE)
    angles = {j.name: np.array([0.3, 0.2, -0.1]) for j in JOINTS}
    for pose in forward_kinematics(shape, standing(shape, 0.7, angles=angles)).values():
        rotation = pose[:3, :3]
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
        np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])


def test_joint_kinds_have_one_two_or_four_bands():
    counts = {"universal": 1, "hinge": 2, "elliptic": 4}
    for joint in JOINTS:
        assert len(joint.band_points()) == counts[joint.kind]
    assert JOINT_BY_NAME["neck"].kind == "elliptic"
    assert JOINT_BY_NAME["shoulder_left"].kind == "universal"
    assert JOINT_BY_NAME["knee_right"].kind == "hinge"


def test_hinge_bands_lie_on_the_flexion_axis():
    # flexion turns about local x, so a hinge's band ends stay put when it bends
    knee = JOINT_BY_NAME["knee_left"]
    straight = joint_rotation(knee, np.zeros(3)) @ knee.band_points().T
    bent = joint_rotation(knee, np.array([1.2, 0, 0])) @ knee.band_points().T
    np.testing.assert_allclose(straight, bent, atol=1e-12)


def test_limits_clip_and_report():
    angles = {"knee_left": np.array([-0.5, 0.1, 0.0]), "elbow_right": np.array([1.0, 0, 0])}
    assert limit_violations(angles) == ["knee_left"]
    clipped = clip_to_limits(angles)
    np.testing.assert_array_equal(clipped["knee_left"], [0.0, 0.0, 0.0])
    assert limit_violations(clipped) == []


@pytest.mark.parametrize("age_class", sorted(AGE_CLASSES))
def test_every_age_class_stacks_up_to_its_stature(age_class):
    low, high = AGE_CLASSES[age_class].stature
    stature = (low + high) / 2
    shape = body_shape(stature, age_class)
    p = feature_points(shape, forward_kinematics(shape, standing(shape)))
    assert p["skull_vertex"][2] == pytest.approx(stature)
    assert p["l_sole"][2] == pytest.approx(0.0, abs=1e-12)


def test_infants_have_larger_heads_than_adults():
    infant, adult = body_shape(0.75, "infant"), body_shape(1.75, "adult")
    assert infant.parts["head"].length / infant.stature > 1.4 * (
        adult.parts["head"].length / adult.stature
    )


def test_bad_sizes_are_refused_with_the_range():
    with pytest.raises(ValueError, match=r"stature 2.5 m is outside the adult range"):
        body_shape(2.5)
    with pytest.raises(ValueError, match=r"build 2 is outside \[0.8, 1.25\]"):
        body_shape(1.7, build=2)
    with pytest.raises(ValueError, match="age class 'giant'"):
        body_shape(1.7, "giant")  # type: ignore[arg-type]
