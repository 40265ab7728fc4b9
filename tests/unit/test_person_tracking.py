"""People followed as kernel-tracked ellipses started from their faces, on rendered frames."""

from __future__ import annotations

import numpy as np
import pytest

from common.messages.geometry import Box2
from common.messages.perception import Track2D
from common.messages.sensors import Image
from services.perception.kernel_tracking import overlap
from services.perception.person_tracking import PersonTracker
from services.sensors.core import World
from services.sensors.datasets import tracking_set
from services.sensors.scenario import parse_scenario

RATE = 15.0


def rendered(name: str, seconds: float) -> list[tuple[np.ndarray, dict[str, Box2]]]:
    """The frames of a tracking-set sequence with the truth: each person's and head's box
    by the track's id ("10", "11" for the first person's body and head)."""
    case = next(s for s in tracking_set() if s.name == name)
    world = World(parse_scenario(case.scenario, case.name))
    out = []
    for k in range(int(seconds * RATE)):
        seen = dict(world.camera(k / RATE))
        image, truth = seen["camera"], seen["truth/tracks"]
        assert isinstance(image, Image) and isinstance(truth, Track2D)
        boxes = {f"{t.id}": t.box for t in truth.tracks if t.label in ("person", "head")}
        out.append((image.pixels.to_numpy(), boxes))
    return out


@pytest.fixture(scope="module")
def two_people():
    return rendered("tracking-two-people-0", 1.4)  # they walk towards each other


def test_two_people_are_followed_from_their_faces_under_stable_ids(two_people):
    tracker = PersonTracker()
    followed: dict[int, list[float]] = {}
    for image, boxes in two_people:
        faces = [boxes[head] for head in ("11", "21") if head in boxes]
        tracks = tracker.update(image, faces)
        for track in tracks:
            # the person whose box the track overlaps most
            best = max(
                (overlap(track.state, boxes[p], image.shape[:2]), p)
                for p in ("10", "20")
                if p in boxes
            )
            followed.setdefault(track.id, []).append(best[0])
    # one track per person, from the first frame to the last, each on its person
    long_lived = {i: o for i, o in followed.items() if len(o) >= len(two_people) - 1}
    assert len(long_lived) == 2, {i: len(o) for i, o in followed.items()}
    for overlaps in long_lived.values():
        assert np.mean(np.array(overlaps) > 0.3) > 0.8, np.round(overlaps, 2)
    assert all(0.0 <= t.confidence <= 1.0 for t in tracker.tracks_)


def test_a_track_ends_when_its_person_is_gone_and_bad_images_are_refused(two_people):
    image, boxes = two_people[0]
    tracker = PersonTracker()
    (track,) = tracker.update(image, [boxes["11"]])
    box = track.box(image.shape[1], image.shape[0])
    head = boxes["11"]
    assert box.u < head.u and box.v < head.v + head.height / 2 < box.v + box.height
    # the room alone, the person painted out: nothing has his looks any more
    empty = np.full_like(image, 128)
    assert tracker.update(empty, []) == []
    for bad in (np.zeros((240, 320), np.uint8), np.zeros((4, 4, 3), np.uint8)):
        with pytest.raises(ValueError, match="H × W × 3 image"):
            tracker.update(bad, [])
