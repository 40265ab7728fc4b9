"""Where the OAS looks: pointing rays, the head, candidates, on the simulated world."""

from __future__ import annotations

import numpy as np
import pytest

from common.imaging import View
from common.messages.perception import Gesture
from services.oas import search, vision
from services.scene_model.core import ModalityConverter
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import OBJECT_SIZES, World, object_base

CONVERTER = ModalityConverter()
POINTING = 9.5  # Anna points at the blue cup
EARLY = 2.0  # Anna is still far off: the table is in full view


@pytest.fixture(scope="module")
def world() -> World:
    return World(load_scenario(DEFAULT_SCENARIO))


def view_at(world: World, t: float) -> View:
    camera, tof = dict(world.camera(t)), dict(world.tof(t))
    info, tof_info = camera["camera/info"], tof["tof/info"]
    pose = tof_info.pose.to_matrix()
    points = tof["tof"].points.to_numpy().astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]
    return View(
        image=camera["camera"].pixels.to_numpy(),
        pose=info.pose.to_matrix(),
        intrinsics=(info.fx, info.fy, info.cx, info.cy),
        points=points,
        pan=info.pan,
        tilt=info.tilt,
    )


def centre_of(world: World, object_id: str) -> np.ndarray:
    spec = next(o for o in world.scenario.objects if o.id == object_id)
    return object_base(world.scenario, spec) + np.array([0, 0, OBJECT_SIZES[spec.type][1] / 2])


def truth_pointing(world: World, t: float) -> search.Pointing:
    gesture = dict(world.truth(t))["truth/gesture"]
    assert isinstance(gesture, Gesture) and gesture.kind == "pointing"
    assert gesture.origin is not None and gesture.direction is not None
    return search.Pointing(gesture.origin.to_numpy(), gesture.direction.to_numpy())


def candidates(world: World, view: View, colour: str) -> list[np.ndarray]:
    colours = CONVERTER.to_visual("colour", colour).range
    assert colours is not None
    out = []
    mask = vision.attention_map(view.image, colours)
    for region in vision.regions(mask):
        measured = search.measure(view, region.box, mask)
        if search.plausible(measured, view.pose[:3, 3]):
            assert measured is not None
            out.append(measured.position)
    return out


def test_the_pointing_ray_meets_the_table_at_the_cup(world):
    view = view_at(world, POINTING)
    place = search.pointed_at(truth_pointing(world, POINTING), view.points)
    assert place is not None
    assert np.linalg.norm(place[:2] - centre_of(world, "cup-blue")[:2]) < 0.15


def test_a_ray_into_empty_space_meets_nothing(world):
    view = view_at(world, POINTING)
    up = search.Pointing(np.array([2.0, 0.0, 1.5]), np.array([0.0, 0.0, 1.0]))
    assert search.pointed_at(up, view.points) is None


def test_look_at_centres_the_target_and_the_roi_surrounds_it():
    pan, tilt = search.look_at(np.zeros(3), np.array([1.0, 1.0, 0.0]))
    assert pan == pytest.approx(np.pi / 4) and tilt == pytest.approx(0.0)
    assert search.look_at(np.zeros(3), np.array([1.0, 0.0, -1.0]))[1] == pytest.approx(-np.pi / 4)


def test_roi_around_the_cup_contains_its_image_and_is_none_out_of_view(world):
    view = view_at(world, EARLY)
    cup = centre_of(world, "cup-blue")
    roi = search.roi_around(view, cup, 0.5)
    assert roi is not None
    u, v, _ = view.project(cup)
    assert roi.u <= u < roi.u + roi.width and roi.v <= v < roi.v + roi.height
    behind = np.array([-3.0, 0.0, 1.0])
    assert search.roi_around(view, behind) is None and not view.sees(behind)


def test_the_cloud_gives_the_position_of_the_blue_cup(world):
    view = view_at(world, EARLY)
    [position] = candidates(world, view, "blue")
    spec = next(o for o in world.scenario.objects if o.id == "cup-blue")
    base = object_base(world.scenario, spec)
    # the visible front of the cup: within its radius of the axis, between base and rim
    assert np.hypot(*(position[:2] - base[:2])) < OBJECT_SIZES["cup"][0] + 0.02
    assert base[2] - 0.01 < position[2] < base[2] + OBJECT_SIZES["cup"][1] + 0.01
    assert view.position_of(vision.Box(0, 0, 0, 0)) is None


def test_pictures_on_the_wall_and_trousers_are_no_objects(world):
    # yellow: the mug is out of view; the poster on the wall and the back of the chair
    # are not objects on a table; blue at t=20: Anna's jeans are too large
    assert candidates(world, view_at(world, EARLY), "yellow") == []
    found = candidates(world, view_at(world, 20.0), "blue")
    assert len(found) == 1
    assert np.linalg.norm(found[0][:2] - centre_of(world, "cup-blue")[:2]) < 0.06


def test_choose_by_relation_and_by_pointing(world):
    view = view_at(world, EARLY)
    reds = candidates(world, view, "red")
    assert len(reds) == 2
    left = search.choose(reds, view, relation="left of")
    right = search.choose(reds, view, relation="right of")
    assert len(left) == 1 and len(right) == 1 and left != right
    # the left one as the robot sees it has the larger y (the world's y points left)
    assert reds[left[0]][1] > reds[right[0]][1]
    assert search.choose(reds, view) == [0, 1]
    near_first = reds[0] + np.array([-0.1, -0.05, 0.0])
    assert search.choose(reds, view, target=near_first) == [0]
    assert search.choose(reds, view, target=reds[0] + np.array([0.0, 0.0, 1.0])) == []


def test_what_most_looks_show_persists():
    cup, ghost, far = (
        np.array([2.0, 0.3, 0.8]),
        np.array([3.3, -1.0, 1.4]),
        np.array([2.3, 0.8, 0.8]),
    )
    # the ghost comes for one image, the far cup is missed in one: a majority of three decides
    looks = [[cup, far], [cup + 0.01, ghost], [far, cup - 0.01]]
    assert search.persistent(looks) == [(2, 0), (2, 1)]
    assert search.persistent(looks, least=3) == [(2, 1)]
    assert search.persistent([[cup], [cup + 0.02, far]]) == [(1, 0)]  # two looks: both
    assert search.persistent([]) == [] and search.persistent([[cup, ghost]]) == [(0, 0), (0, 1)]


def test_two_newest_looks_that_agree_settle_three():
    cup, ghost = np.array([2.0, 0.3, 0.8]), np.array([3.3, -1.0, 1.4])
    far = np.array([2.3, 0.8, 0.8])
    assert search.settled([[cup, far], [far + 0.01, cup - 0.02]], total=3)
    assert not search.settled([[cup, far], [cup, ghost]], total=3)  # the oldest look decides
    assert not search.settled([[cup]], total=3)  # one look of three decides nothing
    assert search.settled([[cup], [ghost], [far]], total=3)  # every look is in
    assert search.settled([[], []], total=3)  # nothing in both: the oldest cannot add


def test_a_settled_search_ends_as_the_whole_one_would():
    rng = np.random.default_rng(7)
    places = rng.uniform(-2, 2, size=(5, 3))
    for _ in range(300):
        looks = [
            [p + rng.normal(0, 0.01, 3) for p in places[rng.random(5) < 0.85]] for _ in range(3)
        ]
        if search.settled(looks[1:], total=3):
            whole = [looks[k][i] for k, i in search.persistent(looks)]
            newest = [looks[1:][k][i] for k, i in search.persistent(looks[1:], least=2)]
            assert len(whole) == len(newest)
            assert all(any(np.array_equal(w, n) for n in newest) for w in whole)
