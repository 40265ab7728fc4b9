"""The OAS's image operations on the simulated world, checked against where the objects are."""

from __future__ import annotations

import numpy as np
import pytest

from common.messages.scene import Hsi
from common.messages.sensors import CameraCommand
from services.oas import vision
from services.scene_model.core import ModalityConverter
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import OBJECT_SIZES, World, object_base

CONVERTER = ModalityConverter()
T = 2.0  # Anna is still far off: the table is in full view


@pytest.fixture(scope="module")
def world() -> World:
    return World(load_scenario(DEFAULT_SCENARIO))


def frame(world: World, t: float = T) -> np.ndarray:
    return dict(world.camera(t))["camera"].pixels.to_numpy()


def centre_in_image(world: World, object_id: str, t: float = T) -> np.ndarray:
    spec = next(o for o in world.scenario.objects if o.id == object_id)
    middle = object_base(world.scenario, spec) + np.array([0, 0, OBJECT_SIZES[spec.type][1] / 2])
    uv, _ = world.colour_camera(t).project(middle[None, :])
    return uv[0]


def table_roi(world: World) -> vision.Box:
    return vision.Box(0, 150, 320, 90)  # the lower part of the image, where the table is


def colour_range(word: str):
    found = CONVERTER.to_visual("colour", word).range
    assert found is not None
    return found


def test_hsi_of_pure_colours():
    bgr = np.array([[[0, 0, 255], [0, 255, 0], [255, 0, 0], [128, 128, 128]]], np.uint8)
    values = vision.hsi(bgr)[0]
    np.testing.assert_allclose(values[:3, 0], [0.0, 120.0, 240.0], atol=0.01)  # OpenCV's atan2
    np.testing.assert_allclose(values[:3, 1], 1.0)
    assert values[3, 1] == pytest.approx(0.0, abs=1e-6)
    assert values[3, 2] == pytest.approx(128 / 255, abs=1e-6)


def test_hsi_hue_is_the_textbook_arccos_hue():
    rng = np.random.default_rng(3)
    bgr = rng.integers(0, 256, size=(64, 64, 3), dtype=np.uint8)
    b, g, r = (bgr[..., k].astype(np.float64) for k in range(3))
    theta = np.degrees(
        np.arccos(((r - g) + (r - b)) / 2 / np.sqrt((r - g) ** 2 + (r - b) * (g - b)))
    )
    textbook = np.where(b > g, 360.0 - theta, theta)
    values = vision.hsi(bgr)
    apart = np.abs((values[..., 0] - textbook + 180.0) % 360.0 - 180.0)
    assert apart.max() < 0.01
    low = np.minimum(np.minimum(r, g), b)
    np.testing.assert_allclose(values[..., 1], 1 - 3 * low / (r + g + b), atol=1e-6)


def test_blue_attention_finds_the_blue_cup_and_names_its_colour(world):
    image = frame(world)
    found = vision.regions(vision.attention_map(image, colour_range("blue"), table_roi(world)))
    target = centre_in_image(world, "cup-blue")
    near = [r for r in found if np.hypot(*(np.array(r.centroid) - target)) < 5]
    assert near, f"no blue region at {target}: {[r.centroid for r in found]}"
    mask = np.zeros(image.shape[:2], bool)
    box = near[0].box
    mask[box.v : box.v + box.height, box.u : box.u + box.width] = True
    seen = vision.dominant_hsi(image, mask & vision.attention_map(image, colour_range("blue")))
    assert CONVERTER.to_symbolic("colour", seen).symbolic == "blue"


def test_red_attention_finds_both_red_cups_as_two_regions(world):
    image = frame(world)
    found = vision.regions(vision.attention_map(image, colour_range("red"), table_roi(world)))
    targets = [centre_in_image(world, i) for i in ("cup-red-1", "cup-red-2")]
    for target in targets:
        assert any(np.hypot(*(np.array(r.centroid) - target)) < 5 for r in found), target
    on_cups = [r for r in found if min(np.hypot(*(np.array(r.centroid) - t)) for t in targets) < 5]
    assert len(on_cups) == 2  # the ambiguity case: two regions, one per cup


def test_a_stored_view_is_found_again_by_ncc_after_the_head_turned():
    world = World(load_scenario(DEFAULT_SCENARIO))
    before = frame(world)
    region = next(
        r
        for r in vision.regions(
            vision.attention_map(before, colour_range("blue"), table_roi(world))
        )
        if np.hypot(*(np.array(r.centroid) - centre_in_image(world, "cup-blue"))) < 5
    )
    pad = vision.Box(
        region.box.u - 3, region.box.v - 3, region.box.width + 6, region.box.height + 6
    )
    template = np.ascontiguousarray(pad.crop(before))
    world.command(CameraCommand(stamp=0, id="turn", pan=0.12, tilt=-0.02), t=T)
    later = T + 1.0
    after = frame(world, later)
    matches = vision.find_template(after, template, threshold=0.7)
    assert matches, "the stored view was not found"
    u, v = matches[0].box.centre
    expected = centre_in_image(world, "cup-blue", later)
    assert np.hypot(u - expected[0], v - expected[1]) < 4
    assert matches[0].score > 0.7


def test_grabcut_separates_a_cup_from_the_table(world):
    image = frame(world)
    target = centre_in_image(world, "cup-red-1")
    box = vision.Box(int(target[0]) - 14, int(target[1]) - 16, 28, 32)
    cup = vision.segment(image, box)
    red = vision.attention_map(image, colour_range("red"))
    inside = np.zeros_like(red)
    inside[box.v : box.v + box.height, box.u : box.u + box.width] = True
    red_here = red & inside
    assert (cup & red_here).sum() >= 0.8 * red_here.sum()  # the cup is kept
    assert cup.sum() <= 2.0 * red_here.sum()  # and not much of the table with it


def test_dominant_hue_averages_round_zero():
    reds = np.array([[[10, 10, 250], [30, 0, 240]]], np.uint8)  # hues just below 360, near 0
    seen = vision.dominant_hsi(reds, np.ones((1, 2), bool))
    assert seen.h < 10 or seen.h > 350
    assert CONVERTER.to_symbolic("colour", Hsi(h=seen.h, s=seen.s, i=0.5)).symbolic == "red"
