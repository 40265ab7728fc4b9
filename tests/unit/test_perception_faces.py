"""Viola–Jones faces in the simulated world's images: the frontal faces are found where the
truth has them, the empty room and turned heads give none, bad input is refused by name."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from common.imaging import Box
from services.perception.core import Perception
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


def test_a_search_near_a_face_finds_it_as_the_whole_search_does_and_nothing_elsewhere():
    image, _ = seen("britta-blue-cups", 1.0)
    [face] = DETECTOR.detect(image)
    moved = Box(face.u + 5, face.v - 3, face.width - 4, face.height - 4)  # last frame's
    [again] = DETECTOR.detect(image, near=[moved])
    # the same face; its windows lie on the region's grid, not the image's
    assert np.hypot(*np.subtract(again.centre, face.centre)) <= 2.0
    assert again.width == pytest.approx(face.width, rel=0.1)
    elsewhere = Box(20, 150, face.width, face.height)
    assert DETECTOR.detect(image, near=[elsewhere]) == []
    assert DETECTOR.detect(image, near=[moved, moved]) == [again]  # found once
    assert DETECTOR.detect(image, near=[Box(0, 0, 6, 6)]) == []  # under the cascade's window
    assert DETECTOR.detect(image, near=[]) == []


def test_perception_adds_the_frontal_face_of_dark_skin_the_skin_band_misses():
    scenario = load_scenario(SCENARIOS / "oas-out-of-view.toml")
    dark = scenario.model_copy(
        update={"people": [p.model_copy(update={"skin": "skin_dark"}) for p in scenario.people]}
    )
    out = dict(World(dark).camera(14.0))
    image, [truth] = out["camera"].pixels.to_numpy(), out["truth/faces"].faces
    found = Perception().update(14.0, image).faces
    centre = (truth.box.u + truth.box.width / 2, truth.box.v + truth.box.height / 2)
    assert [f.gaze for f in found if Box(**f.box.model_dump()).holds(*centre)] == ["toward"]


def test_a_second_frontal_face_is_reported_beside_the_skins_and_followed_between_searches():
    image, [truth] = seen("britta-blue-cups", 1.0)
    [face] = DETECTOR.detect(image)
    crop = image[face.v - 4 : face.v + face.height + 4, face.u - 4 : face.u + face.width + 4]
    two = np.array(image)
    two[30 : 30 + crop.shape[0], 40 : 40 + crop.shape[1]] = crop  # a second person, further up
    perception = Perception()
    for k in range(3):  # a whole search, then two searches near the faces found
        faces = perception.update(k / 15, two).faces
        boxes = [Box(**f.box.model_dump()) for f in faces]
        assert len(faces) == 2, k
        assert any(b.holds(40 + crop.shape[1] / 2, 30 + crop.shape[0] / 2) for b in boxes), k
        assert any(b.holds(truth.box.u + truth.box.width / 2,
                           truth.box.v + truth.box.height / 2) for b in boxes), k  # fmt: skip
