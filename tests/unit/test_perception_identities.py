"""The long-time person memory: a person who comes back is known again, another is new."""

from __future__ import annotations

import numpy as np
import pytest

from services.perception.core import _box2
from services.perception.identities import (
    MEASURES,
    NOBODY,
    LongTimeMemory,
    distance,
    looks_of,
)
from services.perception.skin import SkinSegmenter, face_and_hands
from services.sensors.core import World
from services.sensors.datasets import tracking_set
from services.sensors.scenario import parse_scenario

SEGMENTER = SkinSegmenter()


def faces(name: str, count: int = 16) -> list[np.ndarray]:
    """The measures of the face found in ``count`` frames spread over a tracking sequence."""
    case = next(s for s in tracking_set() if s.name == name)
    world = World(parse_scenario(case.scenario, case.name))
    out = []
    for k in np.linspace(0, world.duration * 15 - 1, count).astype(int):
        pixels = dict(world.camera(k / 15))["camera"].pixels.to_numpy()
        skin = SEGMENTER.transform(pixels)
        face, _ = face_and_hands(SEGMENTER.blobs_of(skin))
        looks = None if face is None else looks_of(pixels, skin, _box2(face.box))
        if looks is not None:
            out.append(looks)
    return out


@pytest.fixture(scope="module")
def walkers():
    # the purple walker waving, then walking in a cluttered room; the grey walker waving
    return faces("tracking-occlusion-0"), faces("tracking-clutter-0"), faces("tracking-occlusion-1")


def test_a_person_who_comes_back_is_known_again_and_another_is_new(walkers):
    first, back, other = walkers
    memory = LongTimeMemory()
    said = [memory.observe(1, looks) for looks in first]
    assert said[:9] == [None] * 9 and said[9] == 1  # ten results, then a new person
    assert [k.id for k in memory.known_] == [1]
    memory.forget(1)  # he left: the short-time memory forgot him
    # he comes back as a new short-time person, in another room: known again
    again = [memory.observe(2, looks) for looks in back]
    assert again[9:] == [1] * (len(back) - 9), again
    # someone else is not him
    stranger = [memory.observe(3, looks) for looks in other]
    assert stranger[9] == 2 and set(stranger[9:]) == {2}, stranger
    assert memory.identities_ == {2: 1, 3: 2}


def test_votes_without_a_clear_leader_decide_nothing(walkers):
    first, _, other = walkers
    memory = LongTimeMemory()
    for looks in first[:10]:
        memory.observe(1, looks)
    # five faces like the known person's and five like nobody's: no leader by three
    mixed = [memory.observe(5, looks) for looks in (first[10:15] + other[:5])]
    assert mixed == [None] * 10 and 5 not in memory.identities_
    assert memory.identify(other[0]) == NOBODY and memory.identify(first[12]) == 1


def test_measures_missing_on_one_side_do_not_count():
    a = np.array([0.4, 0.5, 0.7, 0.05, 0.06, 0.08, 1.55, np.nan])
    b = np.array([0.4, 0.5, 0.7, 0.05, 0.06, 0.08, np.nan, 0.14])
    assert distance(a, b) == 0.0
    taller = a.copy()
    taller[6] += 0.08  # two spreads of height on one of seven measures
    assert distance(taller, a) == pytest.approx(2 / np.sqrt(7))


def test_the_memory_survives_its_document_and_refuses_what_is_not_one(walkers):
    first, back, _ = walkers
    memory = LongTimeMemory()
    for looks in first:
        memory.observe(1, looks)
    again = LongTimeMemory.from_dict(memory.to_dict())
    assert [k.id for k in again.known_] == [1]
    assert [again.identify(looks) for looks in back[:5]].count(1) >= 4
    with pytest.raises(ValueError, match="measures must be"):
        LongTimeMemory.from_dict({"measures": ["height"], "known": []})
    with pytest.raises(ValueError, match="has 2 measures"):
        LongTimeMemory.from_dict({"measures": list(MEASURES), "known": [{"id": 1, "mean": [1, 2]}]})
    with pytest.raises(ValueError, match="not a long-time memory"):
        LongTimeMemory.from_dict({"people": []})
