"""The articulated model fusion fits: built from a posture, read back, changed between frames."""

from __future__ import annotations

import numpy as np
import pytest

from common.body import (
    JOINTS,
    Cylinder,
    Posture,
    body_shape,
    forward_kinematics,
    rotation_x,
    rotation_z,
    transform,
)
from services.fusion.icp import Criteria, Cues, Relation, fit
from services.fusion.model import human_model, rescaled, resized

SHAPE = body_shape(1.75)


def random_posture(rng: np.random.Generator) -> Posture:
    """A torso anywhere, every joint at random within its limits (abduction under 80°)."""
    angles = {}
    for joint in JOINTS:
        low, high = joint.limits[:, 0].copy(), joint.limits[:, 1].copy()
        high[1] = min(high[1], np.radians(80))
        low[1] = max(low[1], -np.radians(80))
        angles[joint.name] = rng.uniform(low, high)
    turn = rotation_z(rng.uniform(-np.pi, np.pi)) @ rotation_x(rng.uniform(-0.3, 0.3))
    return Posture(transform(turn, rng.uniform(-2, 2, 3)), angles)


def standing(shape=SHAPE, angles=None) -> Posture:
    angles = {k: np.radians(v) for k, v in (angles or {}).items()}
    return Posture(transform(np.eye(3), np.array([0.0, 0.0, shape.leg_length])), angles)


def at(pose: np.ndarray, local) -> np.ndarray:
    return (pose @ np.array([*local, 1.0]))[:3]


def assert_angles_equal(found: dict, expected: dict, atol=1e-9) -> None:
    assert sorted(found) == sorted(expected)
    for name, value in expected.items():
        np.testing.assert_allclose(found[name], value, atol=atol, err_msg=name)


def test_human_model_has_the_ten_parts_at_their_forward_kinematics():
    posture = random_posture(np.random.default_rng(0))
    model = human_model(SHAPE, posture)
    expected = forward_kinematics(SHAPE, posture)
    assert model.names == list(SHAPE.parts)
    assert dict(model.parts) == dict(SHAPE.parts)
    assert sorted(model.poses) == sorted(expected)
    for name, pose in expected.items():
        np.testing.assert_allclose(model.poses[name], pose, atol=1e-12, err_msg=name)
    assert [link.name for link in model.links] == [j.name for j in JOINTS]
    assert model.adjacent("head", "torso") and model.adjacent("lower_arm_left", "upper_arm_left")
    assert not model.adjacent("head", "upper_arm_left")
    assert {link.name for link in model.links_of("upper_arm_right")} == {
        "shoulder_right",
        "elbow_right",
    }


def band_lengths(model) -> dict[str, float]:
    """The longest band of each link: how far apart its two ends are, metres."""
    out = {}
    for link in model.links:
        parent, child = model.poses[link.parent], model.poses[link.child]
        ends = link.parent_points @ parent[:3, :3].T + parent[:3, 3]
        other_ends = link.child_points @ child[:3, :3].T + child[:3, 3]
        out[link.name] = float(np.linalg.norm(ends - other_ends, axis=1).max())
    return out


def test_bands_close_at_rest_hinges_in_any_flexion_and_a_universal_band_always():
    counts = {"universal": 1, "hinge": 2, "elliptic": 4}
    rest = human_model(SHAPE, standing())
    for link in rest.links:
        assert len(link.parent_points) == len(link.child_points) == counts[link.kind]
    assert max(band_lengths(rest).values()) < 1e-12
    flexed = band_lengths(human_model(SHAPE, standing(angles={j.name: (40, 0, 0) for j in JOINTS})))
    anyhow = band_lengths(human_model(SHAPE, random_posture(np.random.default_rng(1))))
    for joint in JOINTS:
        if joint.kind == "universal":
            assert flexed[joint.name] < 1e-12 and anyhow[joint.name] < 1e-12, joint.name
        elif joint.kind == "hinge":  # the bands lie on the flexion axis
            assert flexed[joint.name] < 1e-12, joint.name
        else:  # the elliptic neck holds every turn, its nod too
            assert flexed[joint.name] > 1e-3 and anyhow[joint.name] > 1e-3, joint.name
    assert anyhow["elbow_left"] > 1e-3  # a twisted hinge stretches its bands


@pytest.mark.parametrize("seed", range(5))
def test_posture_recovers_the_joint_angles_the_model_was_built_from(seed):
    posture = random_posture(np.random.default_rng(seed))
    found = human_model(SHAPE, posture).posture()
    np.testing.assert_allclose(found.root, posture.root, atol=1e-12)
    assert_angles_equal(found.angles, posture.angles)


def test_reshape_to_another_stature_keeps_the_joint_angles_and_changes_the_sizes():
    broad = body_shape(1.75, build=1.1)
    posture = random_posture(np.random.default_rng(2))
    model = human_model(broad, posture)
    smaller = rescaled(broad, 1.60)

    model.reshape(smaller)

    assert smaller.stature == 1.60 and smaller.age_class == "adult"
    girth = smaller.parts["torso"].minor_top / body_shape(1.60).parts["torso"].minor_top
    assert girth == pytest.approx(1.1)  # the build is kept
    assert dict(model.parts) == dict(smaller.parts)
    assert model.parts["upper_leg_left"].length < broad.parts["upper_leg_left"].length
    assert_angles_equal(model.posture().angles, posture.angles)
    for name, pose in forward_kinematics(smaller, posture).items():  # the joints close up
        np.testing.assert_allclose(model.poses[name], pose, atol=1e-12, err_msg=name)
    elbow = at(model.poses["upper_arm_left"], (0, 0, smaller.parts["upper_arm_left"].length))
    np.testing.assert_allclose(elbow, model.poses["lower_arm_left"][:3, 3], atol=1e-12)


def test_resized_changes_one_cylinder_and_nothing_else():
    longer = resized(SHAPE, "upper_arm_left", length=0.40, major_top=0.05)
    arm = longer.parts["upper_arm_left"]
    assert (arm.length, arm.major_top) == (0.40, 0.05)
    assert arm.minor_top == SHAPE.parts["upper_arm_left"].minor_top
    assert SHAPE.parts["upper_arm_left"].length != 0.40  # the original is untouched
    for name in SHAPE.parts:
        if name != "upper_arm_left":
            assert longer.parts[name] == SHAPE.parts[name]
    poses = human_model(longer, standing(longer)).poses
    left = poses["lower_arm_left"][:3, 3] - poses["upper_arm_left"][:3, 3]
    right = poses["lower_arm_right"][:3, 3] - poses["upper_arm_right"][:3, 3]
    assert np.linalg.norm(left) == pytest.approx(0.40)
    assert np.linalg.norm(right) == pytest.approx(SHAPE.parts["upper_arm_right"].length)
    with pytest.raises(ValueError, match="no part 'tail'"):
        resized(SHAPE, "tail", length=1.0)


BAG = Cylinder(0.30, 0.08, 0.05, 0.08, 0.05)


def with_bag():
    """A standing model holding a bag in the left hand."""
    model = human_model(SHAPE, standing())
    hand = SHAPE.parts["lower_arm_left"].length - 0.55 * SHAPE.hand_length
    model.attach("bag", "lower_arm_left", BAG, np.array([0.0, 0.0, hand]))
    return model, hand


def test_attach_hangs_a_part_from_the_hand():
    model, hand = with_bag()
    assert model.names[-1] == "bag" and model.parts["bag"] == BAG
    link = model.links[-1]
    assert (link.name, link.parent, link.child, link.kind) == (
        "lower_arm_left/bag",
        "lower_arm_left",
        "bag",
        "elliptic",
    )
    assert link.spec is None and len(link.child_points) == 4
    expected = model.poses["lower_arm_left"] @ transform(np.eye(3), np.array([0, 0, hand]))
    np.testing.assert_allclose(model.poses["bag"], expected, atol=1e-12)
    assert model.adjacent("bag", "lower_arm_left")
    assert "lower_arm_left/bag" not in model.posture().angles  # not a human joint
    with pytest.raises(ValueError, match="has a part 'bag' already"):
        model.attach("bag", "head", BAG, np.zeros(3))
    with pytest.raises(ValueError, match="cannot attach 'hat' to 'hat_stand': no such part"):
        model.attach("hat", "hat_stand", BAG, np.zeros(3))


def test_an_attached_part_moves_with_the_lower_arm_in_a_fit():
    model, _ = with_bag()
    bent = human_model(
        SHAPE, standing(angles={"shoulder_left": (30, 20, 0), "elbow_left": (60, 0, 0)})
    )
    forearm = SHAPE.parts["lower_arm_left"].length
    marks = [(0, 0, 0), (0, 0, forearm / 2), (0, 0, forearm)]
    pulls = tuple(
        Relation("lower_arm_left", m, at(bent.poses["lower_arm_left"], m), 5.0) for m in marks
    )
    keep = {name: "off" for name in SHAPE.parts if not name.endswith("arm_left")}

    criteria = Criteria(max_iterations=60, min_change=1e-4, granularity=keep)
    result = fit(model, Cues(relations=pulls), criteria)

    def on_forearm(poses):
        return np.linalg.inv(poses["lower_arm_left"]) @ poses["bag"]

    before, after = on_forearm(model.poses), on_forearm(result.poses)
    assert np.linalg.norm(after[:3, 3] - before[:3, 3]) < 0.01
    turned = np.arccos(np.clip((np.trace(before[:3, :3].T @ after[:3, :3]) - 1) / 2, -1, 1))
    assert np.degrees(turned) < 3
    travel = np.linalg.norm(result.poses["bag"][:3, 3] - model.poses["bag"][:3, 3])
    assert travel > 0.2  # it did go along...
    hand = at(result.poses["lower_arm_left"], marks[-1])
    assert np.linalg.norm(hand - at(bent.poses["lower_arm_left"], marks[-1])) < 0.02  # ...freely


def test_remove_takes_out_a_part_with_everything_hanging_from_it():
    model, _ = with_bag()
    model.remove("upper_arm_left")
    gone = {"upper_arm_left", "lower_arm_left", "bag"}
    assert gone.isdisjoint(model.parts) and gone.isdisjoint(model.poses)
    assert len(model.parts) == 8
    for link in model.links:
        assert not gone & {link.parent, link.child}, link.name
    assert sorted(model.posture().angles) == sorted(j.name for j in JOINTS if j.child not in gone)
    # the rest still fits and reshapes without the arm coming back
    fit(model, Cues(points=np.array([[0.0, 0.05, 1.2]])), Criteria(max_iterations=2))
    model.reshape(rescaled(SHAPE, 1.7))
    assert gone.isdisjoint(model.parts) and len(model.links) == 7


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("torso", "cannot remove 'torso': it is the root"),
        ("tail", "cannot remove 'tail': no such part"),
    ],
)
def test_remove_refuses_the_torso_and_unknown_parts(name, why):
    model = human_model(SHAPE, standing())
    with pytest.raises(ValueError, match=why):
        model.remove(name)
    assert len(model.parts) == 10


def test_a_copy_is_independent_of_its_original():
    model = human_model(SHAPE, standing())
    copy = model.copy()
    copy.poses["head"][0, 3] += 1.0
    copy.remove("head")
    assert "head" in model.parts and model.poses["head"][0, 3] == 0.0
    assert "neck" in {link.name for link in model.links}


# -- what the fit leaves open ------------------------------------------------------------


def _bent_knee(model, flexion_deg: float) -> None:
    """Turn the left shin about the knee's flexion axis (the thigh's x) by ``flexion``."""
    thigh, shin = model.poses["upper_leg_left"], model.poses["lower_leg_left"]
    # a knee flexes backwards: about the thigh's -x (common.body: flexion sign -1)
    shin[:3, :3] = thigh[:3, :3] @ rotation_x(-np.radians(flexion_deg))


def test_a_knee_bent_the_wrong_way_is_brought_back_to_straight_and_a_bent_one_is_kept():
    model = human_model(SHAPE, standing())
    _bent_knee(model, -40.0)  # hyperextended by 40°: out of its 0–150° range
    before = at(model.poses["lower_leg_left"], (0, 0, 0))
    assert model.bend_hinges_into_range() == ["knee_left"]
    np.testing.assert_allclose(model.posture().angles["knee_left"][0], 0.0, atol=1e-9)
    np.testing.assert_allclose(at(model.poses["lower_leg_left"], (0, 0, 0)), before)  # at the knee

    _bent_knee(model, 60.0)
    assert model.bend_hinges_into_range() == []
    np.testing.assert_allclose(model.posture().angles["knee_left"][0], np.radians(60), atol=1e-9)


def test_bend_sets_a_hinges_flexion_about_its_joint_and_refuses_a_part_without_one():
    model = human_model(SHAPE, standing(angles={"knee_right": (20, 0, 0)}))
    knee = at(model.poses["lower_leg_right"], (0, 0, 0))
    thigh = model.poses["upper_leg_right"].copy()
    model.bend("lower_leg_right", np.radians(110))
    np.testing.assert_allclose(model.posture().angles["knee_right"][0], np.radians(110))
    np.testing.assert_allclose(at(model.poses["lower_leg_right"], (0, 0, 0)), knee)
    np.testing.assert_array_equal(model.poses["upper_leg_right"], thigh)
    # folded back: a standing person's foot at 110° is behind the knee and above it
    foot = at(model.poses["lower_leg_right"], (0, 0, SHAPE.parts["lower_leg_right"].length))
    forward = model.poses["torso"][:3, 1]
    assert (foot - knee) @ forward < 0 and foot[2] > knee[2]
    for part in ("upper_arm_right", "torso"):  # below a universal joint; below none
        with pytest.raises(ValueError, match=f"{part} hangs from no hinge"):
            model.bend(part, 0.3)


def test_a_straight_arm_twisted_about_itself_is_untwisted_and_a_bent_one_meets_its_elbow():
    model = human_model(SHAPE, standing(angles={"shoulder_left": (20, 10, 0)}))
    ends = {p: at(model.poses[p], (0, 0, model.parts[p].length)) for p in model.parts}
    upper = model.poses["upper_arm_left"]
    upper[:3, :3] = upper[:3, :3] @ rotation_z(np.radians(150))  # the twist nothing measures
    model.settle_twists()
    twist = model.posture().angles["shoulder_left"][2]
    assert abs(twist) < 1e-9
    for part, end in ends.items():  # nothing moved: only a round part turned about itself
        np.testing.assert_allclose(at(model.poses[part], (0, 0, model.parts[part].length)), end)

    bent = human_model(
        SHAPE, standing(angles={"shoulder_left": (30, 20, 0), "elbow_left": (70, 0, 0)})
    )
    forearm = bent.poses["lower_arm_left"]
    bent.poses["upper_arm_left"][:3, :3] = bent.poses["upper_arm_left"][:3, :3] @ rotation_z(
        np.pi
    )  # half a turn off: the elbow would read as bent backwards
    bent.settle_twists()
    angles = bent.posture().angles
    np.testing.assert_allclose(angles["elbow_left"][0], np.radians(70), atol=1e-6)
    np.testing.assert_allclose(angles["shoulder_left"], np.radians([30, 20, 0]), atol=1e-6)
    assert forearm is bent.poses["lower_arm_left"]


def _knee(model) -> tuple[np.ndarray, np.ndarray]:
    """The knee as the thigh's and as the shin's band ends place it (world)."""
    link = next(k for k in model.links if k.name == "knee_left")
    thigh, shin = model.poses[link.parent], model.poses[link.child]
    return (
        thigh[:3, :3] @ link.parent_points.mean(axis=0) + thigh[:3, 3],
        shin[:3, :3] @ link.child_points.mean(axis=0) + shin[:3, 3],
    )


def test_an_unseen_shin_hangs_plumb_from_the_knee_of_a_sitting_thigh():
    model = human_model(SHAPE, standing(angles={"hip_left": (90, 0, 0)}))
    thigh = model.poses["upper_leg_left"].copy()
    assert abs(model.poses["lower_leg_left"][2, 2]) < 0.1  # sticking out level with the thigh
    assert model.hang_unseen({"lower_leg_left"}, share=0.5) == ["lower_leg_left"]
    half = np.degrees(np.arccos(-model.poses["lower_leg_left"][2, 2]))
    assert half == pytest.approx(45.0, abs=1.0)  # half of the way down
    model.hang_unseen({"lower_leg_left"}, share=1.0)
    np.testing.assert_allclose(model.poses["lower_leg_left"][:3, 2], [0, 0, -1], atol=1e-9)
    np.testing.assert_allclose(*_knee(model), atol=1e-9)  # still at the knee
    np.testing.assert_allclose(model.poses["upper_leg_left"], thigh)  # the thigh is seen
    assert model.posture().angles["knee_left"][0] == pytest.approx(np.radians(90), abs=0.02)


def test_a_limb_with_a_seen_part_below_it_does_not_hang():
    model = human_model(SHAPE, standing(angles={"hip_left": (90, 0, 0)}))
    before = {k: v.copy() for k, v in model.poses.items()}
    assert model.hang_unseen({"upper_leg_left"}, share=1.0) == []  # its shin is seen
    for name, pose in model.poses.items():
        np.testing.assert_allclose(pose, before[name], err_msg=name)
    turned = model.hang_unseen({"upper_leg_left", "lower_leg_left"}, share=1.0)
    assert turned == ["upper_leg_left", "lower_leg_left"]  # the parent first, then its child
    np.testing.assert_allclose(model.poses["upper_leg_left"][:3, 2], [0, 0, -1], atol=1e-9)
    np.testing.assert_allclose(*_knee(model), atol=1e-9)
