"""Perception on the rendered default scenario: Anna waves, points at her blue cup, waits.

The camera's frames at 15 Hz from 6.0 s to 12.5 s (her wave, the pointing the truth
reports from about 8.6 s to 11.6 s, and the start of her idling) go through one
:class:`Perception` with the time-of-flight look of each frame and the known objects, as
the node runs it; the gestures, faces and hands it reports are compared with the truth.
Britta's scenario (two blue cups, she points at one) checks the object named.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from common.imaging import View
from common.messages.perception import Face, FaceEntry, Gesture, Hand, HandEntry
from services.oas import search
from services.perception.core import Perception, Seen
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import Outputs, World, object_base
from tests.unit.test_oas_search import centre_of, view_at

RATE = 15.0
BRITTA = Path("deploy/scenarios/britta-blue-cups.toml")


class Rendered(World):
    """The world with each camera frame rendered once (the look and the truth share it)."""

    def __init__(self, path: Path) -> None:
        super().__init__(load_scenario(path))
        self._camera: dict[float, Outputs] = {}

    def camera(self, t: float) -> Outputs:
        if t not in self._camera:
            self._camera = {t: super().camera(t)}
        return self._camera[t]


@dataclass(frozen=True)
class Frame:
    """One rendered frame: the look, and the truth of the faces, hands and gesture."""

    t: float
    view: View
    faces: list[FaceEntry]
    hands: list[HandEntry]
    gesture: Gesture


def render(world: Rendered, start: float, end: float) -> list[Frame]:
    frames = []
    for k in range(round(start * RATE), round(end * RATE)):
        t = k / RATE
        view = view_at(world, t)
        camera = dict(world.camera(t))
        faces, hands = camera["truth/faces"], camera["truth/hands"]
        truth = dict(world.truth(t))["truth/gesture"]
        assert isinstance(faces, Face) and isinstance(hands, Hand) and isinstance(truth, Gesture)
        frames.append(Frame(t, view, faces.faces, hands.hands, truth))
    return frames


def known_objects(world: World) -> list[tuple[str, np.ndarray]]:
    return [(spec.id, centre_of(world, spec.id)) for spec in world.scenario.objects]


def perceive(
    frames: list[Frame],
    objects: list[tuple[str, np.ndarray]],
    *,
    blind: bool = False,
    seed: int = 0,
) -> list[Seen]:
    perception = Perception(seed=seed)
    return [
        perception.update(f.t, f.view.image, None if blind else f.view, objects) for f in frames
    ]


@pytest.fixture(scope="module")
def world() -> Rendered:
    return Rendered(DEFAULT_SCENARIO)


@pytest.fixture(scope="module")
def frames(world) -> list[Frame]:
    return render(world, 6.0, 12.5)


@pytest.fixture(scope="module")
def seen(world, frames) -> list[Seen]:
    return perceive(frames, known_objects(world))


@pytest.fixture(scope="module")
def blind(world, frames) -> list[Seen]:
    return perceive(frames, known_objects(world), blind=True)


def pointing(frames: list[Frame], seen: list[Seen]) -> list[tuple[Frame, Gesture]]:
    """The frames in which a pointing gesture is reported while the truth says pointing."""
    return [
        (f, s.gesture)
        for f, s in zip(frames, seen, strict=True)
        if s.gesture.kind == "pointing" and f.gesture.kind == "pointing"
    ]


def ray(gesture: Gesture) -> search.Pointing:
    """The gesture's ray in the world, which it must have."""
    assert gesture.origin is not None and gesture.direction is not None
    return search.Pointing(gesture.origin.to_numpy(), gesture.direction.to_numpy())


def test_pointing_is_reported_while_anna_points(frames, seen):
    # from 9.0 s: the truth says pointing as soon as her arm is on its way
    due = [
        s for f, s in zip(frames, seen, strict=True) if f.t >= 9.0 and f.gesture.kind == "pointing"
    ]
    recall = sum(s.gesture.kind == "pointing" for s in due) / len(due)
    assert len(due) >= 30 and recall >= 0.8  # measured 1.0 (40 of 40)


def test_no_pointing_during_the_wave_and_few_false_alarms(frames, seen):
    reported = [(f, s) for f, s in zip(frames, seen, strict=True) if s.gesture.kind == "pointing"]
    assert reported and all(f.t >= 8.5 for f, _ in reported)
    precision = sum(f.gesture.kind == "pointing" for f, _ in reported) / len(reported)
    assert precision >= 0.9  # measured 0.976 (40 of 41): one frame after the truth ends


def test_a_skipped_image_during_the_approach_does_not_lose_the_pointing(world, frames):
    kept = [f for f in frames if round(f.t * RATE) != round(8.4 * RATE)]
    seen = perceive(kept, known_objects(world))
    due = [
        s for f, s in zip(kept, seen, strict=True) if f.t >= 9.0 and f.gesture.kind == "pointing"
    ]
    recall = sum(s.gesture.kind == "pointing" for s in due) / len(due)
    assert len(kept) == len(frames) - 1 and recall >= 0.8  # measured 0.925 (37 of 40)


def test_the_pointing_starts_at_the_hand(frames, seen):
    found = pointing(frames, seen)
    errors = [np.linalg.norm(ray(g).origin - ray(f.gesture).origin) for f, g in found]
    assert errors and max(errors) < 0.08  # measured 0.039 m


def test_the_pointing_direction_is_the_arms(frames, seen):
    # the truth's ray runs from the shoulder through the fingertip, ours from the head
    # through the hand
    found = pointing(frames, seen)
    cosines = [ray(g).direction @ ray(f.gesture).direction for f, g in found]
    angles = np.degrees(np.arccos(np.clip(cosines, -1.0, 1.0)))
    assert len(angles) and max(angles) < 30.0  # measured 21.8°


def test_the_ray_meets_the_table_at_the_blue_cup(world, frames, seen):
    cup = object_base(world.scenario, next(o for o in world.scenario.objects if o.id == "cup-blue"))
    places = []
    for f, g in pointing(frames, seen):
        place = search.pointed_at(ray(g), f.view.points)
        assert place is not None, f"t={f.t:.2f}: the ray meets nothing"
        places.append(np.linalg.norm(place[:2] - cup[:2]))
    assert places and max(places) < 0.2  # measured 0.14 m


def test_the_pointing_names_the_blue_cup(frames, seen):
    found = pointing(frames, seen)
    named = [[t.object for t in g.targets] for _, g in found]
    assert named and all(n == ["cup-blue"] for n in named), named


def test_one_face_on_the_truth_face_and_the_hands_on_the_truth_hands(frames, seen):
    for f, s in zip(frames, seen, strict=True):
        assert len(s.faces) <= 1 and len(s.hands) <= 2
        if f.t < 7.0:
            continue  # the wave: see test_during_the_wave_the_face_entry_is_the_face
        [face], [truth] = s.faces, f.faces
        box, centre = face.box, truth.box
        u, v = centre.u + centre.width / 2, centre.v + centre.height / 2
        assert box.u <= u < box.u + box.width and box.v <= v < box.v + box.height, f.t
        # the nearest surface of the head against its centre: about a head's radius
        assert face.position is not None and truth.position is not None
        off = np.linalg.norm(face.position.to_numpy() - truth.position.to_numpy())
        assert off < 0.1, f"t={f.t:.2f}: {off:.3f} m"  # measured 0.087 m
        for hand in s.hands:
            same = [h for h in f.hands if h.side == hand.side]
            assert same, f"t={f.t:.2f}: no truth {hand.side} hand"
            distance = min(
                np.hypot(hand.centre.u - h.centre.u, hand.centre.v - h.centre.v) for h in same
            )
            # measured 4.1 px
            assert distance < 5.0, f"t={f.t:.2f}: {hand.side} hand {distance:.1f} px off"


def test_during_the_wave_the_face_entry_is_the_face(frames, seen):
    for f, s in zip(frames, seen, strict=True):
        if f.t >= 7.0:
            break
        [face], [truth] = s.faces, f.faces
        u, v = truth.box.u + truth.box.width / 2, truth.box.v + truth.box.height / 2
        assert face.box.u <= u < face.box.u + face.box.width, f.t
        assert face.box.v <= v < face.box.v + face.box.height, f.t


def test_the_image_position_is_the_hand_and_the_direction_opens_to_the_cup(world, frames, seen):
    found = pointing(frames, seen)
    assert found
    for f, g in found:
        assert g.image_position is not None and g.image_direction is not None
        right = next(h for h in f.hands if h.side == "right")
        off_hand = np.hypot(
            g.image_position.u - right.centre.u, g.image_position.v - right.centre.v
        )
        assert off_hand < 5.0, f"t={f.t:.2f}: {off_hand:.1f} px"  # measured 0.3 px
        u, v, _ = f.view.project(centre_of(world, "cup-blue"))
        towards = np.arctan2(v - g.image_position.v, u - g.image_position.u)
        off = np.degrees(abs(np.angle(np.exp(1j * (towards - g.image_direction)))))
        assert off < 15.0, f"t={f.t:.2f}: {off:.1f}°"  # measured 5.3°


def test_without_a_view_the_gesture_is_in_the_image_only(frames, blind):
    found = pointing(frames, blind)
    due = [f for f in frames if f.t >= 9.0 and f.gesture.kind == "pointing"]
    assert len(found) >= 0.8 * len(due)
    for _, g in found:
        assert g.origin is None and g.direction is None
        assert g.image_position is not None and g.image_direction is not None


def test_the_same_seed_reports_the_same_gestures(world, frames, seen):
    again = perceive(frames, known_objects(world))
    assert [s.gesture for s in again] == [s.gesture for s in seen]


def test_britta_points_at_the_blue_cup_she_means():
    world = Rendered(BRITTA)
    frames = render(world, 3.0, 6.0)
    objects = known_objects(world)
    for seed in (0, 1):
        seen = perceive(frames, objects, seed=seed)
        named = [
            [t.object for t in s.gesture.targets] for s in seen if s.gesture.kind == "pointing"
        ]
        # the first frames may still name what the rising arm swept past (the bottle behind)
        right = sum(n == ["cup-blue-1"] for n in named)
        assert named and right >= 0.8 * len(named), f"seed {seed}: {named}"
        assert all(n == ["cup-blue-1"] for n in named[-10:]), f"seed {seed}: {named}"
