"""Viola–Jones faces in the simulated world's images: the frontal faces are found where the
truth has them, the empty room and turned heads give none, bad input is refused by name."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from services.perception.faces import FaceDetector
from services.sensors.__main__ import load_scenario
from services.sensors.core import World

SCENARIOS = Path("deploy/scenarios")
DETECTOR = FaceDetector()
#: Frames in which the person faces the camera from 1.5–2 m (light and medium skin).
FRONTAL = [("britta-blue-cups", 1.0), ("britta-blue-cups", 9.5), ("oas-out-of-view", 2.0),
           ("default", 14.0)]  # fmt: skip


@cache
def world(name: str, empty: bool = False) -> World:
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    return World(scenario.model_copy(update={"people": []}) if empty else scenario)


def seen(name: str, t: float, empty: bool = False) -> tuple[np.ndarray, list]:
    out = dict(world(name, empty).camera(t))
    return out["camera"].pixels.to_numpy(), out["truth/faces"].faces


@pytest.mark.parametrize(("name", "t"), FRONTAL)
def test_a_face_turned_to_the_camera_is_found_where_it_is_and_nothing_else(name, t):
    image, [truth] = seen(name, t)
    assert truth.gaze == "toward"
    [face] = DETECTOR.detect(image)
    u, v = truth.box.u + truth.box.width / 2, truth.box.v + truth.box.height / 2
    assert face.u <= u <= face.u + face.width and face.v <= v <= face.v + face.height
    # the cascade's box spans brows to chin: about the face's skin width and a half
    assert 1.2 * truth.box.width <= face.width <= 2.0 * truth.box.width


def test_faces_of_20_pixels_need_the_enlarged_search():
    # the same frames, searched in the image itself only (every face counts as large)
    image, _ = seen("britta-blue-cups", 1.0)
    assert len(DETECTOR.detect(image)) == 1
    assert FaceDetector(small=24).detect(image) == []


@pytest.mark.parametrize(("name", "t"), [("britta-blue-cups", 1.0), ("default", 9.5)])
def test_the_empty_room_has_no_face(name, t):
    image, truth = seen(name, t, empty=True)
    assert truth == [] and DETECTOR.detect(image) == []


def test_a_head_turned_from_the_camera_is_no_frontal_face():
    image, [truth] = seen("britta-blue-cups", 4.0)
    assert truth.gaze == "right"
    assert DETECTOR.detect(image) == []


def test_faces_come_largest_first_with_a_second_person_nearer():
    image, _ = seen("britta-blue-cups", 1.0)
    near = np.array(image)
    # the same face again, twice the size, pasted to the left: two faces, the large first
    [face] = DETECTOR.detect(image)
    crop = image[face.v - 4 : face.v + face.height + 4, face.u - 4 : face.u + face.width + 4]
    big = np.repeat(np.repeat(crop, 2, axis=0), 2, axis=1)
    near[20 : 20 + big.shape[0], 10 : 10 + big.shape[1]] = big
    found = DETECTOR.detect(near)
    assert len(found) == 2 and found[0].width > 1.5 * found[1].width
    assert found[0].u < 10 + big.shape[1] and found[1] == face


@pytest.mark.parametrize(
    ("image", "says"),
    [
        (np.zeros((240, 320), np.uint8), "(240, 320)"),
        (np.zeros((240, 320, 3), np.float32), "float32"),
        (np.zeros((240, 320, 4), np.uint8), "(240, 320, 4)"),
    ],
)
def test_an_image_that_is_not_bgr8_is_refused_by_its_shape_and_type(image, says):
    with pytest.raises(ValueError, match=r"H × W × 3 uint8") as error:
        DETECTOR.detect(image)
    assert says in str(error.value)


@pytest.mark.parametrize(
    ("settings", "says"),
    [
        ({"cascade": "haarcascade_no_such_face.xml"}, "haarcascade_no_such_face.xml"),
        ({"scale_factor": 1.0}, "scale_factor"),
        ({"small": 12}, "small"),
        ({"min_neighbors": -1}, "min_neighbors"),
    ],
)
def test_bad_settings_are_refused_by_name(settings, says):
    with pytest.raises(ValueError, match=says):
        FaceDetector(**settings)
