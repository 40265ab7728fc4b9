"""Skin-colour segmentation on the simulated world: the blobs are the face and the hands, and
the face's gaze class is the truth's."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from common.imaging import Box
from services.perception.skin import Blob, SkinSegmenter, face_and_hands, gaze_of
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import World
from services.sensors.datasets import tracking_set
from services.sensors.scenario import parse_scenario

BRITTA = Path("deploy/scenarios/britta-blue-cups.toml")
#: Anna coming in, nearer, pointing, idle; Britta idle and pointing.
SCENES = [(DEFAULT_SCENARIO, t) for t in (2.0, 4.0, 9.5, 14.0)] + [(BRITTA, t) for t in (1.0, 4.5)]
#: Frames of Anna's wave in which her raised hand is as high as her face and about as large.
WAVE = [5.3333, 6.0, 6.5333]
SEGMENTER = SkinSegmenter()


@cache
def world(path: Path) -> World:
    return World(load_scenario(path))


@cache
def camera(path: Path, t: float) -> dict[str, Any]:
    return dict(world(path).camera(t))


def image(path: Path, t: float) -> np.ndarray:
    return camera(path, t)["camera"].pixels.to_numpy()


def inside(box: Box, u: float, v: float) -> bool:
    return box.u <= u < box.u + box.width and box.v <= v < box.v + box.height


def truth_face_centre(path: Path, t: float) -> tuple[float, float]:
    [face] = camera(path, t)["truth/faces"].faces
    return face.box.u + face.box.width / 2, face.box.v + face.box.height / 2


def truth_hand_centres(path: Path, t: float) -> list[tuple[float, float]]:
    return [(h.centre.u, h.centre.v) for h in camera(path, t)["truth/hands"].hands]


def covered(blobs: list[Blob], u: float, v: float) -> bool:
    return any(inside(b.box, u, v) for b in blobs)


@pytest.mark.parametrize(("path", "t"), SCENES + [(DEFAULT_SCENARIO, t) for t in WAVE])
def test_the_skin_blobs_cover_the_face_and_the_hands(path, t):
    blobs = SEGMENTER.blobs(image(path, t))
    hands = truth_hand_centres(path, t)
    assert len(hands) == 2
    for u, v in [truth_face_centre(path, t), *hands]:
        assert covered(blobs, u, v), f"({u:.0f}, {v:.0f}) in no blob: {[b.box for b in blobs]}"


@pytest.mark.parametrize(("path", "t"), SCENES)
def test_the_face_is_the_face_and_the_hands_are_the_hands(path, t):
    face, hands = face_and_hands(SEGMENTER.blobs(image(path, t)))
    assert face is not None and inside(face.box, *truth_face_centre(path, t))
    # both hands found, and nothing else: no speck of wood or cloth is taken for a hand
    assert len(hands) == 2
    assert all(covered(hands, u, v) for u, v in truth_hand_centres(path, t))
    assert all(any(inside(h.box, u, v) for u, v in truth_hand_centres(path, t)) for h in hands)


@pytest.mark.parametrize("t", WAVE)
def test_during_the_wave_the_face_is_the_face(t):
    face, _ = face_and_hands(SEGMENTER.blobs(image(DEFAULT_SCENARIO, t)))
    assert face is not None and inside(face.box, *truth_face_centre(DEFAULT_SCENARIO, t))


def test_skin_out_of_reach_of_the_face_is_no_hand():
    path, t = DEFAULT_SCENARIO, 14.0
    pixels = image(path, t).copy()
    face, hands = face_and_hands(SEGMENTER.blobs(pixels))
    assert face is not None
    # a patch of the face's own colour at the height of the hands, far to the side
    mask = SEGMENTER.transform(pixels)
    box = face.box
    skin = pixels[box.v : box.v + box.height, box.u : box.u + box.width][
        mask[box.v : box.v + box.height, box.u : box.u + box.width]
    ]
    pixels[180:200, 5:20] = np.median(skin, axis=0).astype(np.uint8)
    blobs = SEGMENTER.blobs(pixels)
    patch = [b for b in blobs if inside(b.box, 12, 190)]
    assert patch, "the patch is no skin blob"
    face_after, hands_after = face_and_hands(blobs)
    assert face_after == face and hands_after == hands


@pytest.mark.parametrize(
    "bgr", [(128, 128, 128), (200, 60, 20), (0, 0, 0), (255, 255, 255)], ids=str
)
def test_an_image_without_skin_has_no_blobs_and_no_face(bgr):
    uniform = np.full((240, 320, 3), bgr, np.uint8)
    assert not SEGMENTER.transform(uniform).any()
    assert SEGMENTER.blobs(uniform) == []
    assert face_and_hands(SEGMENTER.blobs(uniform)) == (None, [])


def test_no_blobs_no_face_and_no_hands():
    assert face_and_hands([]) == (None, [])


def test_blobs_come_largest_first_and_none_below_the_least_area():
    blobs = SEGMENTER.blobs(image(DEFAULT_SCENARIO, 14.0))
    areas = [b.area for b in blobs]
    assert areas == sorted(areas, reverse=True)
    assert min(areas) >= SEGMENTER.min_area


@pytest.mark.parametrize(
    ("rows", "columns", "why"),
    [
        (slice(100, 110), slice(40, 110), "a strip of the wall's posters: four times as wide"),
        (slice(40, 130), slice(40, 48), "a book spine: eleven times as tall"),
        (slice(200, 240), slice(40, 70), "cut by the image's bottom edge: a hand held low"),
    ],
)
def test_a_skin_blob_shaped_or_placed_unlike_a_face_is_no_face(rows, columns, why):
    pixels = image(DEFAULT_SCENARIO, 14.0).copy()
    face, _ = face_and_hands(SEGMENTER.blobs(pixels))
    assert face is not None
    mask = SEGMENTER.transform(pixels)
    box = face.box
    skin = pixels[box.v : box.v + box.height, box.u : box.u + box.width][
        mask[box.v : box.v + box.height, box.u : box.u + box.width]
    ]
    pixels[rows, columns] = np.median(skin, axis=0).astype(np.uint8)  # larger than the face
    blobs = SEGMENTER.blobs(pixels)
    (patch,) = [b for b in blobs if inside(b.box, columns.start + 1, rows.start + 1)]
    assert patch.area > face.area, why
    assert face_and_hands(blobs)[0] == face, why


def test_the_gaze_class_of_the_face_agrees_with_the_truth():
    # Anna facing the robot; a walker crossing the view (his head from the side) and
    # waving to the robot halfway; two people crossing each other
    seen = [camera(DEFAULT_SCENARIO, t) for t in (2.0, 9.5, 14.0)]
    for name in ("tracking-clutter-0", "tracking-two-people-0"):
        case = next(s for s in tracking_set() if s.name == name)
        crossing = World(parse_scenario(case.scenario, case.name))
        seen += [dict(crossing.camera(k / 15)) for k in range(0, 240, 6)]
    agree, classes = [], set()
    for frame in seen:
        pixels, truth = frame["camera"].pixels.to_numpy(), frame["truth/faces"].faces
        skin = SEGMENTER.transform(pixels)
        face, _ = face_and_hands(SEGMENTER.blobs_of(skin))
        if face is None or len(truth) != 1:
            continue
        classes.add(truth[0].gaze)
        agree.append(gaze_of(skin, face) == truth[0].gaze)
    assert {"toward", "away"} <= classes and len(agree) >= 20
    assert np.mean(agree) > 0.8, agree
