"""The articulated ICP: closest points, rigid fits, joints, convergence, overlap and cues."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from scipy.spatial import cKDTree

from common.body import Cylinder, Posture, body_shape, rotation_x, rotation_z, transform
from services.fusion.icp import (
    Criteria,
    Cues,
    Ray,
    Relation,
    closest_on_cylinder,
    distance_to_body,
    fit,
    rigid_fit,
)
from services.fusion.model import ArticulatedModel, human_model

STEP = 0.001  # metres: spacing of the brute-force surface samples
SHAPE = body_shape(1.75)


# -- helpers ------------------------------------------------------------------------------


def dense_surface(c: Cylinder, step: float = STEP) -> np.ndarray:
    """The cylinder's whole surface sampled every ``step``: side rings and filled end discs."""
    heights = np.linspace(0.0, c.length, int(np.ceil(c.length / step)) + 1)
    rings = []
    for z, a, b in zip(heights, *c.axes_at(heights), strict=True):
        t = np.linspace(0, 2 * np.pi, int(np.ceil(2 * np.pi * max(a, b) / step)), endpoint=False)
        rings.append(np.stack([a * np.cos(t), b * np.sin(t), np.full(len(t), z)], axis=1))
    return np.concatenate([*rings, *end_discs(c, step)])


def end_discs(c: Cylinder, step: float) -> list[np.ndarray]:
    discs = []
    for z, a, b in ((0.0, c.major_top, c.minor_top), (c.length, c.major_bottom, c.minor_bottom)):
        grid = np.arange(-a, a + step, step)
        x, y = (g.ravel() for g in np.meshgrid(grid, grid))
        inside = (x / a) ** 2 + (y / b) ** 2 <= 1
        discs.append(np.stack([x[inside], y[inside], np.full(inside.sum(), z)], axis=1))
    return discs


@lru_cache(maxsize=8)
def surface_tree(c: Cylinder) -> cKDTree:
    return cKDTree(dense_surface(c))


def points_near(c: Cylinder, surface: cKDTree, rng: np.random.Generator, n: int, reach=0.15):
    """``n`` random points within ``reach`` of the surface, and their brute-force distance."""
    r = max(c.major_top, c.minor_top, c.major_bottom, c.minor_bottom) + reach
    found: list[np.ndarray] = []
    while sum(map(len, found)) < n:
        p = rng.uniform([-r, -r, -reach], [r, r, c.length + reach], (4 * n, 3))
        found.append(p[surface.query(p)[0] <= reach])
    points = np.concatenate(found)[:n]
    return points, surface.query(points)[0]


def closest(c: Cylinder, points: np.ndarray):
    return closest_on_cylinder(
        points, c.length, c.major_top, c.minor_top, c.major_bottom, c.minor_bottom
    )


def inside(c: Cylinder, points: np.ndarray) -> np.ndarray:
    a, b = c.axes_at(points[:, 2])
    within = (points[:, 0] / a) ** 2 + (points[:, 1] / b) ** 2 < 1
    return within & (points[:, 2] > 0) & (points[:, 2] < c.length)


def standing(angles=None, xy=(0.0, 0.0), shape=SHAPE) -> ArticulatedModel:
    root = transform(np.eye(3), np.array([*xy, shape.leg_length]))
    angles = {k: np.radians(v) for k, v in (angles or {}).items()}
    return human_model(shape, Posture(root, angles))


def world(model: ArticulatedModel, part: str, local) -> np.ndarray:
    return (model.poses[part] @ np.array([*local, 1.0]))[:3]


def surface_cloud(model: ArticulatedModel, step: float = 0.015) -> np.ndarray:
    """Every part's surface (side and ends) sampled every ``step``, in the world frame."""
    clouds = []
    for name, c in model.parts.items():
        heights = np.linspace(0.0, c.length, max(int(c.length / step), 2))
        rings = []
        for z, a, b in zip(heights, *c.axes_at(heights), strict=True):
            t = np.linspace(0, 2 * np.pi, max(int(2 * np.pi * max(a, b) / step), 6), endpoint=False)
            rings.append(np.stack([a * np.cos(t), b * np.sin(t), np.full(len(t), z)], axis=1))
        local = np.concatenate([*rings, *end_discs(c, step)])
        pose = model.poses[name]
        clouds.append(local @ pose[:3, :3].T + pose[:3, 3])
    return np.concatenate(clouds)


def moved(model: ArticulatedModel, motion: np.ndarray) -> ArticulatedModel:
    """The model with every part moved by ``motion`` about the torso origin."""
    out = model.copy()
    centre = transform(np.eye(3), model.poses["torso"][:3, 3])
    for name in out.poses:
        out.poses[name] = centre @ motion @ np.linalg.inv(centre) @ model.poses[name]
    return out


def end_errors(poses: dict, truth: ArticulatedModel) -> dict[str, float]:
    """How far each part's two ends are from where they are in ``truth``, the larger."""
    out = {}
    for name, c in truth.parts.items():
        ends = np.array([[0, 0, 0, 1], [0, 0, c.length, 1]], dtype=float).T
        out[name] = float(
            np.max(np.linalg.norm((poses[name] @ ends - truth.poses[name] @ ends)[:3], axis=0))
        )
    return out


def applied(model: ArticulatedModel, poses: dict) -> ArticulatedModel:
    out = model.copy()
    out.poses.update(poses)
    return out


# The body's posture in the convergence tests: parts apart, so that each has a shape.
POSED = {
    "shoulder_left": (20, 25, 0),
    "elbow_left": (40, 0, 0),
    "shoulder_right": (-10, 15, 0),
    "hip_right": (15, 5, 0),
    "knee_right": (20, 0, 0),
}


# -- closest points -----------------------------------------------------------------------

CIRCULAR = {
    "straight": Cylinder(0.3, 0.05, 0.05, 0.05, 0.05),
    "tapered thigh": SHAPE.parts["upper_leg_left"],
    "flared cone": Cylinder(0.25, 0.04, 0.04, 0.09, 0.09),
}


@pytest.mark.parametrize("name", sorted(CIRCULAR))
def test_closest_point_on_a_round_cylinder_is_the_brute_force_nearest(name):
    c = CIRCULAR[name]
    surface = surface_tree(c)
    points, brute = points_near(c, surface, np.random.default_rng(1), 300)
    on_axis = np.stack([np.zeros(7), np.zeros(7), np.linspace(-0.1, c.length + 0.1, 7)], 1)
    points, brute = (
        np.concatenate([points, on_axis]),
        np.concatenate([brute, surface.query(on_axis)[0]]),
    )
    beyond = (points[:, 2] < 0) | (points[:, 2] > c.length)
    rim = beyond & (np.hypot(points[:, 0], points[:, 1]) > c.axes_at(points[:, 2])[0])
    assert inside(c, points).sum() >= 10 and beyond.sum() >= 50 and rim.sum() >= 30

    found, distance = closest(c, points)

    np.testing.assert_allclose(distance, brute, atol=STEP)
    assert surface.query(found)[0].max() <= STEP  # on the surface
    np.testing.assert_allclose(np.linalg.norm(points - found, axis=1), distance, atol=1e-12)


ELLIPTIC = {
    "adult torso": body_shape(1.75, build=1.15).parts["torso"],
    "infant torso": body_shape(0.9, "infant", build=1.25).parts["torso"],
    "flat 1.6 section": Cylinder(0.5, 0.16, 0.1, 0.16, 0.1),
}


@pytest.mark.parametrize("name", sorted(ELLIPTIC))
def test_closest_point_on_an_elliptic_cylinder_is_on_it_and_near_the_nearest(name):
    c = ELLIPTIC[name]
    surface = surface_tree(c)
    points, brute = points_near(c, surface, np.random.default_rng(2), 600)
    found, distance = closest(c, points)

    assert surface.query(found)[0].max() <= STEP  # on the surface
    assert np.all(distance >= brute - STEP)  # never nearer than the nearest
    # Outside, and inside down to a third of the minor semi-axis, the section's radius in the
    # point's direction is close to the nearest point (the docstring: "near the surface").
    shallow = ~inside(c, points) | (brute < min(c.minor_top, c.minor_bottom) / 3)
    assert shallow.sum() > 500
    assert np.all(distance[shallow] <= 1.1 * brute[shallow] + 0.002)


def test_deep_inside_an_elliptic_torso_the_distance_is_an_upper_bound():
    # Near the axis of an elliptic section the nearest surface lies across the minor axis,
    # but the answer stays in the point's direction: up to ~40 % too far, never nearer.
    c = ELLIPTIC["adult torso"]
    surface = surface_tree(c)
    points = np.random.default_rng(3).uniform(
        [-c.major_bottom, -c.minor_top, 0], [c.major_bottom, c.minor_top, c.length], (600, 3)
    )
    brute = surface.query(points)[0]
    deep = inside(c, points) & (brute >= c.minor_top / 3)
    assert deep.sum() > 100
    _, distance = closest(c, points[deep])
    assert np.all(distance >= brute[deep] - STEP)
    assert np.all(distance <= 1.5 * brute[deep])


# -- rigid fits ---------------------------------------------------------------------------


def random_motion(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    rotation = q * np.sign(np.diag(r))
    if np.linalg.det(rotation) < 0:
        rotation[:, 0] *= -1
    return transform(rotation, rng.uniform(-1, 1, 3))


def apply(motion: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ motion[:3, :3].T + motion[:3, 3]


def test_distance_to_body_is_zero_on_the_surface_and_a_points_height_over_the_head_or_the_cap():
    model = standing()
    on = surface_cloud(model, step=0.03)
    assert np.max(distance_to_body(model, model.poses, on)) < 2e-3
    top = world(model, "head", (0.0, 0.0, model.parts["head"].length))
    above = (top + np.array([0.0, 0.0, 0.25]))[None]
    assert distance_to_body(model, model.poses, above) == pytest.approx([0.25], abs=1e-6)
    # capped: the far point counts as the cap, the near ones as they are
    capped = distance_to_body(model, model.poses, np.concatenate([on, above]), cap=0.1)
    assert capped[-1] == 0.1
    assert np.array_equal(capped[:-1], distance_to_body(model, model.poses, on))


@pytest.mark.parametrize("seed", range(3))
def test_rigid_fit_recovers_a_known_rotation_and_translation(seed):
    rng = np.random.default_rng(seed)
    truth, model = random_motion(rng), rng.normal(size=(30, 3))
    found = rigid_fit(model, apply(truth, model), rng.uniform(0.5, 2.0, 30))
    np.testing.assert_allclose(found, truth, atol=1e-9)


def test_rigid_fit_of_a_flat_point_set_is_a_rotation_not_a_mirror():
    rng = np.random.default_rng(4)
    truth = random_motion(rng)
    model = np.column_stack([rng.normal(size=(20, 2)), np.zeros(20)])  # all in z = 0
    found = rigid_fit(model, apply(truth, model), np.ones(20))
    assert np.linalg.det(found[:3, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(found, truth, atol=1e-9)


def test_rigid_fit_ignores_points_of_weight_zero_even_far_outliers():
    rng = np.random.default_rng(5)
    truth, model = random_motion(rng), rng.normal(size=(25, 3))
    data = apply(truth, model)
    data[:5] += rng.normal(scale=3.0, size=(5, 3))  # outliers...
    weights = np.r_[np.zeros(5), rng.uniform(0.5, 2.0, 20)]  # ...that do not count
    np.testing.assert_allclose(rigid_fit(model, data, weights), truth, atol=1e-9)


# -- joints keep their degrees of freedom -------------------------------------------------


def only(*parts: str) -> dict[str, str]:
    """Granularity switching off every part but ``parts``."""
    return {name: "off" for name in SHAPE.parts if name not in parts}


def test_an_elbow_bends_about_its_hinge_axis_while_the_shoulder_turns_freely():
    model = standing()
    bent = standing({"shoulder_left": (30, 40, 20), "elbow_left": (70, 0, 0)})
    forearm = SHAPE.parts["lower_arm_left"].length
    marks = [(0, 0, z) for z in (0.0, forearm / 2, forearm)]
    pulls = [Relation("lower_arm_left", m, world(bent, "lower_arm_left", m), 5.0) for m in marks]
    cues = Cues(relations=tuple(pulls))

    arm_only = only("upper_arm_left", "lower_arm_left")  # the torso holds still
    result = fit(model, cues, Criteria(max_iterations=60, min_change=1e-4, granularity=arm_only))
    angles = {k: np.degrees(v) for k, v in applied(model, result.poses).posture().angles.items()}

    assert abs(angles["elbow_left"][1]) < 1.0  # a hinge does not abduct...
    assert angles["elbow_left"][0] == pytest.approx(70, abs=2)  # ...it flexes
    np.testing.assert_allclose(angles["shoulder_left"], [30, 40, 20], atol=2)  # all three
    hand = world(applied(model, result.poses), "lower_arm_left", marks[-1])
    assert np.linalg.norm(hand - world(bent, "lower_arm_left", marks[-1])) < 0.01


def test_an_elliptic_neck_resists_a_twist_that_a_universal_shoulder_follows():
    model, turn = standing(), np.radians(40)

    def twisting(part: str) -> tuple[Relation, ...]:
        half = SHAPE.parts[part].length / 2
        marks = [(0.05, 0, half), (-0.05, 0, half), (0, 0.05, half), (0, -0.05, half), (0, 0, half)]
        return tuple(
            Relation(part, m, world(model, part, rotation_z(turn) @ np.array(m)), 5.0)
            for m in marks
        )

    cues = Cues(relations=twisting("head") + twisting("upper_arm_left"))
    criteria = Criteria(max_iterations=60, min_change=1e-4, granularity={"torso": "off"})
    result = fit(model, cues, criteria)
    angles = applied(model, result.poses).posture().angles

    shoulder_twist, neck_twist = abs(angles["shoulder_left"][2]), abs(angles["neck"][2])
    assert shoulder_twist == pytest.approx(turn, abs=np.radians(3))  # one band: free to turn
    assert neck_twist < shoulder_twist - np.radians(5)  # four bands hold it back


# -- convergence --------------------------------------------------------------------------


def test_a_fit_from_a_perturbed_start_converges_onto_the_models_own_surface():
    truth = standing(POSED, xy=(0.2, 2.5))
    points = surface_cloud(truth)
    turn = rotation_z(np.radians(5)) @ rotation_x(np.radians(3))
    start = moved(truth, transform(turn, np.array([0.04, -0.03, 0.02])))  # 5 cm, 6°
    before = {k: v.copy() for k, v in start.poses.items()}
    assert min(end_errors(start.poses, truth).values()) > 0.03

    criteria = Criteria(max_iterations=100, min_change=0.0005)
    result = fit(start, Cues(points=points), criteria)

    errors = end_errors(result.poses, truth)
    assert max(errors.values()) < 0.015, errors
    assert 1 <= result.iterations < criteria.max_iterations  # stopped by min_change
    assert result.change < criteria.min_change
    assert result.residual < 0.003
    assert all(result.support[name] > 0 for name in truth.parts)
    for name, pose in start.poses.items():  # the start model is not changed
        np.testing.assert_array_equal(pose, before[name])


UNTHINNED = Criteria(max_iterations=1, sampling=1, max_points=10**6)  # one look, every point


def test_without_thinning_support_counts_every_point_of_the_cloud_once():
    truth = standing(POSED)
    points = surface_cloud(truth)
    result = fit(truth, Cues(points=points), UNTHINNED)
    assert sum(result.support.values()) == len(points)
    assert all(result.support[name] > 0 for name in truth.parts)


def test_support_with_thinning_estimates_the_points_each_part_matched():
    truth = standing(POSED)
    points = surface_cloud(truth)
    exact = fit(truth, Cues(points=points), UNTHINNED)
    thinned = fit(truth, Cues(points=points), Criteria(max_iterations=1))
    assert sum(thinned.support.values()) == pytest.approx(len(points), rel=0.2)
    for name in truth.parts:
        assert thinned.support[name] <= 1.5 * exact.support[name], name


# -- overlapping boxes --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("policy", "parts"),
    [
        ("shared", {"lower_arm_left", "upper_arm_left", "torso"}),
        ("exclusive", {"lower_arm_left"}),
        ("adjacent", {"lower_arm_left", "upper_arm_left"}),
    ],
)
def test_overlap_policy_decides_which_parts_a_point_in_several_boxes_goes_to(policy, parts):
    # Just outside the left forearm, 3 cm below the elbow: in the boxes of the forearm
    # (nearest), the upper arm (joined to it) and the torso (not joined to the forearm).
    model = standing()
    forearm = SHAPE.parts["lower_arm_left"]
    point = world(model, "lower_arm_left", (-(forearm.major_top + 0.003), 0, 0.03))
    result = fit(model, Cues(points=point[None]), Criteria(max_iterations=1, overlap=policy))
    assert {name for name, n in result.support.items() if n > 0} == parts
    assert all(result.support[name] == 1 for name in parts)


def test_a_point_inside_a_part_is_its_own_even_nearer_to_a_neighbours_surface():
    # A slim person's side, inside a torso modelled too broad: 1 cm from the surface of
    # the left upper arm hanging against it, 5 cm from the torso's own surface.
    model = standing()
    torso, arm = SHAPE.parts["torso"], SHAPE.parts["upper_arm_left"]
    on_arm = world(model, "upper_arm_left", (arm.major_top + 0.01, 0, 0.4 * arm.length))
    local = np.linalg.inv(model.poses["torso"]) @ np.array([*on_arm, 1.0])
    x, y, z = local[:3]
    f = z / torso.length
    a = torso.major_top + f * (torso.major_bottom - torso.major_top)
    b = torso.minor_top + f * (torso.minor_bottom - torso.minor_top)
    assert (x / a) ** 2 + (y / b) ** 2 < 1.0  # the point is inside the torso ...
    result = fit(model, Cues(points=on_arm[None]), Criteria(max_iterations=1))
    assert result.support["torso"] == 1 and result.support["upper_arm_left"] == 0  # ... its own


# -- bad input ----------------------------------------------------------------------------

NAN_POINTS = [[0.0, 0.0, 1.0], [0.0, np.nan, 1.0]]


def refused(make, message: str, label: str):
    return pytest.param(make, message, id=label)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        refused(lambda: Cues(points=NAN_POINTS), r"^points: 1 of 2 points are not finite", "NaN"),
        refused(
            lambda: Cues(points=np.zeros((4, 2))),
            r"^points: expected an \(n, 3\) array of points, got shape \(4, 2\)",
            "(n, 2) points",
        ),
        refused(
            lambda: Cues(body_points=[[np.inf, 0, 0]]),
            r"^body points: 1 of 1 points are not finite",
            "infinite body point",
        ),
        refused(
            lambda: Cues(part_points={"head": np.zeros(3)}),
            r"^points of head: expected an \(n, 3\) array",
            "flat part points",
        ),
        refused(
            lambda: Cues(point_weight=-1.0),
            r"^point weight: a weight must be finite and not negative, got -1",
            "negative point weight",
        ),
        refused(
            lambda: Ray("head", (0, 0, 0), (0, 0, 1), (0, 0, 0)),
            r"^ray to head: the direction is zero",
            "zero direction",
        ),
        refused(
            lambda: Ray("head", (0, 0, 0), (0, 0, 1), (0, 1, 0), weight=-2.0),
            r"^ray to head: a weight must be finite and not negative, got -2",
            "negative ray weight",
        ),
        refused(
            lambda: Ray("head", (0, 0, 0), (0, np.nan, 1), (0, 1, 0)),
            r"^ray to head: origin: expected three finite numbers",
            "NaN ray origin",
        ),
        refused(
            lambda: Relation("torso", (0, 0, 0), (1, 2, 3), weight=-0.5),
            r"^relation on torso: a weight must be finite and not negative, got -0.5",
            "negative relation weight",
        ),
        refused(
            lambda: Relation("torso", (0, 0), (1, 2, 3)),
            r"^relation on torso: local: expected three finite numbers",
            "2D relation point",
        ),
        refused(
            lambda: Criteria(max_iterations=0),
            r"^max_iterations must be in \[1, 1000\], got 0",
            "no iterations",
        ),
        refused(
            lambda: Criteria(overlap="greedy"),  # type: ignore[arg-type]
            r"^overlap must be shared, exclusive or adjacent, got 'greedy'",
            "unknown overlap",
        ),
        refused(
            lambda: Criteria(max_distance=-0.1),
            r"^max_distance must not be negative",
            "negative gate",
        ),
        refused(
            lambda: Criteria(artificial_ratio=1.5),
            r"^artificial_ratio must be in \[0, 1\], got 1.5",
            "ratio above one",
        ),
    ],
)
def test_bad_input_is_refused_with_the_problem_named(make, message):
    with pytest.raises(ValueError, match=message):
        make()


# -- granularity --------------------------------------------------------------------------


def test_a_part_switched_off_is_not_fitted_and_keeps_its_place_on_its_parent():
    truth = standing(POSED)
    start = moved(truth, transform(np.eye(3), np.array([0.03, 0.0, 0.0])))
    away = Relation("head", (0, 0, 0.2), world(start, "head", (0, 0.3, 0.2)), 50.0)  # ignored
    cues = Cues(points=surface_cloud(truth), relations=(away,))

    result = fit(start, cues, Criteria(max_iterations=30, granularity={"head": "off"}))

    on_torso = np.linalg.inv(start.poses["torso"]) @ start.poses["head"]
    np.testing.assert_allclose(
        np.linalg.inv(result.poses["torso"]) @ result.poses["head"], on_torso, atol=1e-12
    )
    assert result.support["head"] == 0 and result.weight["head"] == 0
    torso_moved = result.poses["torso"][:3, 3] - start.poses["torso"][:3, 3]
    assert torso_moved[0] < -0.005  # the torso was fitted: it went back towards the cloud


def test_a_part_switched_off_does_not_hold_its_parent_back():
    truth = standing(POSED)
    start = moved(truth, transform(np.eye(3), np.array([0.03, 0.0, 0.0])))
    criteria = Criteria(max_iterations=100, min_change=0.0005, granularity={"head": "off"})
    result = fit(start, Cues(points=surface_cloud(truth)), criteria)
    assert end_errors(result.poses, truth)["torso"] < 0.005


# -- rays ---------------------------------------------------------------------------------


def test_a_ray_starts_at_the_camera_and_is_normalised():
    ray = Ray("head", (0, 0, 0), (1.0, 0.0, 0.0), (0.0, 3.0, 0.0))
    np.testing.assert_allclose(ray.direction, [0, 1, 0])
    np.testing.assert_allclose(ray.closest(np.array([2.0, 5.0, 1.0])), [1, 5, 0])
    np.testing.assert_allclose(ray.closest(np.array([2.0, -5.0, 1.0])), [1, 0, 0])  # behind


def test_a_ray_alone_pulls_the_heads_reference_point_onto_it():
    model = standing(xy=(0.0, 2.5))
    centre = (0.0, 0.0, 0.6 * SHAPE.parts["head"].length)
    camera = np.array([0.0, 0.0, 1.2])
    aim = world(model, "head", centre) + np.array([0.04, 0.0, 0.0])  # 4 cm beside it
    ray = Ray("head", centre, camera, aim - camera)

    def off_ray(m: ArticulatedModel) -> float:
        at = world(m, "head", centre)
        return float(np.linalg.norm(at - ray.closest(at)))

    assert off_ray(model) == pytest.approx(0.04, abs=1e-3)
    result = fit(model, Cues(rays=(ray,)))
    assert off_ray(applied(model, result.poses)) < 0.003
    assert result.weight["head"] == pytest.approx(ray.weight)
    assert result.support["head"] == 0  # no 3D points
