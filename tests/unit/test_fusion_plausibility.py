"""The plausibility checker on bodies of every age, and finding a person in a depth cloud."""

from __future__ import annotations

import numpy as np
import pytest

from common.body import (
    AGE_CLASSES,
    JOINTS,
    BodyShape,
    Posture,
    body_shape,
    feature_points,
    rotation_z,
    transform,
)
from services.fusion.initial import find_person, initial_model
from services.fusion.model import ArticulatedModel, human_model
from services.fusion.plausibility import SEGMENTS, Check, Measurements, PlausibilityChecker

CHECKER = PlausibilityChecker()


def measured(shape: BodyShape, angles=None, **changes) -> Measurements:
    """What a perfect tracker reads off ``shape``; ``changes`` overrides single values."""
    values = {
        "stature": shape.stature,
        "head": shape.parts["head"].length,
        "shoulder_width": shape.shoulder_width,
        "segments": {name: shape.parts[name].length for name in SEGMENTS},
        "angles": angles or {},
    }
    return Measurements(**(values | changes))


def angles_within_limits(rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {j.name: rng.uniform(j.limits[:, 0], j.limits[:, 1]) for j in JOINTS}


def statures(age_class: str) -> list[float]:
    return list(np.linspace(*AGE_CLASSES[age_class].stature, 4))  # both ends included


# -- plausible bodies ---------------------------------------------------------------------


@pytest.mark.parametrize("build", [0.9, 1.0, 1.15])
@pytest.mark.parametrize("age_class", list(AGE_CLASSES))
def test_bodies_of_every_age_class_are_plausible_and_of_their_class(age_class, build):
    rng = np.random.default_rng(0)
    for stature in statures(age_class):
        body = measured(body_shape(stature, age_class, build), angles_within_limits(rng))
        check = CHECKER.check(body)
        assert check == Check("plausible", age_class), stature


@pytest.mark.parametrize("stature", [1.50, 1.60, 1.75])
def test_where_statures_overlap_the_head_ratio_tells_youngster_from_adult(stature):
    # 1.50–1.75 m is both a youngster's and an adult's stature; the head is 18 % or 17 %.
    for age_class in ("youngster", "adult"):
        assert CHECKER.check(measured(body_shape(stature, age_class))).age_class == age_class


# -- implausible bodies -------------------------------------------------------------------


@pytest.mark.parametrize("age_class", list(AGE_CLASSES))
def test_a_head_twice_too_big_is_implausible(age_class):
    shape = body_shape(np.mean(AGE_CLASSES[age_class].stature), age_class)
    check = CHECKER.check(measured(shape, head=2 * shape.parts["head"].length))
    assert check == Check("implausible", None, "head/body ratio")


@pytest.mark.parametrize("age_class", list(AGE_CLASSES))
def test_an_upper_arm_sixty_percent_too_long_is_implausible(age_class):
    shape = body_shape(np.mean(AGE_CLASSES[age_class].stature), age_class)
    segments = {name: shape.parts[name].length for name in SEGMENTS}
    segments["upper_arm_left"] *= 1.6
    check = CHECKER.check(measured(shape, segments=segments))
    assert check == Check("implausible", age_class, "length of upper_arm_left")


def test_an_elbow_bent_backwards_beyond_its_limit_is_implausible():
    shape = body_shape(1.75)
    backwards = np.radians([-40.0, 0.0, 0.0])  # the elbow's flexion starts at 0
    check = CHECKER.check(measured(shape, {"elbow_left": backwards}))
    assert check == Check("implausible", "adult", "angle of elbow_left")
    # within the checker's slack (a fit is noisy) it passes
    slightly = np.radians([-10.0, 0.0, 0.0])
    assert CHECKER.check(measured(shape, {"elbow_left": slightly})).verdict == "plausible"


@pytest.mark.parametrize(
    ("changes", "rule"),
    [
        ({"stature": 0.0}, "stature"),
        ({"stature": float("nan")}, "stature"),
        ({"shoulder_width": 1.5 * 0.259 * 1.75}, "shoulder/body ratio"),
    ],
)
def test_no_stature_or_too_broad_shoulders_are_implausible(changes, rule):
    check = CHECKER.check(measured(body_shape(1.75), **changes))
    assert check == Check("implausible", None, rule)


def test_rules_go_ratios_then_lengths_then_angles():
    shape = body_shape(1.75)
    segments = {name: shape.parts[name].length for name in SEGMENTS}
    segments["lower_leg_right"] *= 0.5
    bad_elbow = {"elbow_right": np.radians([170.0, 0.0, 0.0])}
    assert CHECKER.check(measured(shape, bad_elbow)).failed_rule == "angle of elbow_right"
    both = measured(shape, bad_elbow, segments=segments)
    assert CHECKER.check(both).failed_rule == "length of lower_leg_right"
    all_three = measured(shape, bad_elbow, segments=segments, head=0.6)
    assert CHECKER.check(all_three).failed_rule == "head/body ratio"


# -- finding a person ---------------------------------------------------------------------

VIEWPOINT = np.array([0.05, 0.0, 1.05])
PIXEL = 0.004  # radians: a time-of-flight camera's pixel (1 cm at 2.5 m)
WALL = 3.5  # metres from the camera


def standing_person(shape: BodyShape) -> ArticulatedModel:
    """Standing 2.5 m in front of the camera, facing it (the torso's y towards -y)."""
    root = transform(rotation_z(np.pi), np.array([0.05, 2.5, shape.leg_length]))
    return human_model(shape, Posture(root, {}))


def body_surface(model: ArticulatedModel, step: float = 0.004) -> np.ndarray:
    """Every part's side and ends sampled every ``step``, world frame."""
    clouds = []
    for name, c in model.parts.items():
        heights = np.arange(0.0, c.length + step / 2, step)
        rings = []
        for z, a, b in zip(heights, *c.axes_at(heights), strict=True):
            t = np.linspace(0, 2 * np.pi, max(int(2 * np.pi * max(a, b) / step), 8), endpoint=False)
            rings.append(np.stack([a * np.cos(t), b * np.sin(t), np.full(len(t), z)], axis=1))
        for z, a, b in (
            (0.0, c.major_top, c.minor_top),
            (c.length, c.major_bottom, c.minor_bottom),
        ):
            grid = np.arange(-a, a, step) + step / 2
            x, y = (g.ravel() for g in np.meshgrid(grid, grid))
            disc = (x / a) ** 2 + (y / b) ** 2 <= 1
            rings.append(np.stack([x[disc], y[disc], np.full(disc.sum(), z)], axis=1))
        pose = model.poses[name]
        clouds.append(np.concatenate(rings) @ pose[:3, :3].T + pose[:3, 3])
    return np.concatenate(clouds)


def room(step: float = 0.02) -> np.ndarray:
    """A floor from the camera to a back wall 2.6 m high, 4 m wide."""
    x = np.arange(-2.0, 2.0, step)
    fx, fy = (g.ravel() for g in np.meshgrid(x, np.arange(0.3, WALL, step)))
    wx, wz = (g.ravel() for g in np.meshgrid(x, np.arange(0.0, 2.6, step)))
    floor = np.stack([fx, fy, np.zeros_like(fx)], axis=1)
    wall = np.stack([wx, np.full_like(wx, WALL), wz], axis=1)
    return np.concatenate([floor, wall])


def seen(points: np.ndarray) -> np.ndarray:
    """What the camera at VIEWPOINT sees of ``points``: the nearest one in each pixel."""
    ray = points - VIEWPOINT
    distance = np.linalg.norm(ray, axis=1)
    pixel = np.stack(
        [np.arctan2(ray[:, 0], ray[:, 1]) // PIXEL, np.arcsin(ray[:, 2] / distance) // PIXEL], 1
    )
    order = np.lexsort((distance, pixel[:, 1], pixel[:, 0]))
    pixel = pixel[order]
    first = np.r_[True, np.any(pixel[1:] != pixel[:-1], axis=1)]
    return points[order[first]]


@pytest.mark.parametrize(
    ("age_class", "stature"),
    [
        ("adult", 1.75),
        ("adult", 1.90),
        ("youngster", 1.45),
        ("child", 1.20),
        ("infant", 0.80),
    ],
)
def test_a_standing_person_is_found_with_stature_and_age_class(age_class, stature):
    shape = body_shape(stature, age_class)
    cloud = seen(np.concatenate([body_surface(standing_person(shape)), room()]))

    found = find_person(cloud, VIEWPOINT)

    assert found is not None
    assert found.stature == pytest.approx(stature, abs=0.03)
    np.testing.assert_allclose(found.crown[:2], [0.05, 2.5], atol=0.1)
    model, age = initial_model(found)
    assert age == age_class
    assert model.shape.stature == pytest.approx(stature, abs=0.03)
    crown = feature_points(model.shape, model.poses)["skull_vertex"]
    assert crown[2] == pytest.approx(found.stature, abs=1e-9)
    facing = model.poses["torso"][:3, 1]  # the torso's forward axis
    assert facing @ np.array([0.0, -1.0, 0.0]) > 0.99  # towards the camera
    # the crown's points are the head's near side: the body's axis is behind them
    ahead = (model.poses["torso"][:3, 3] - found.crown) @ facing
    assert ahead == pytest.approx(-model.parts["head"].minor_bottom)


def test_an_empty_room_has_no_person():
    assert find_person(seen(room()), VIEWPOINT) is None
    assert find_person(np.zeros((0, 3)), VIEWPOINT) is None
