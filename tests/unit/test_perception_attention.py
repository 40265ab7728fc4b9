"""Voice validation (seed Fig. 5) and the short-time person memory (Fig. 6) on scripted percepts.

The camera sees ±25° around where it looks; frames come at 15 Hz.
"""

from __future__ import annotations

import numpy as np
import pytest

from common.messages.geometry import Box2, Vec3
from common.messages.perception import FaceEntry
from common.messages.sensors import CameraCommand
from services.perception.attention import (
    MEMORY_TRANSITIONS,
    VOICE_TRANSITIONS,
    Anchor,
    Look,
    Percept,
    PersonAttention,
    PersonMemory,
    Settings,
    Sight,
    Validation,
    View,
    VoiceValidator,
    angle_between,
    pan_towards,
    percept_of,
    view_of_camera,
)
from services.perception.speakers import Geometry
from services.sensors.__main__ import load_scenario
from services.sensors.core import World
from tests.conftest import ROOT

DT = 1 / 15
HALF = np.radians(25.0)


def view(towards_deg: float) -> View:
    return View(np.radians(towards_deg), HALF)


def face(azimuth_deg: float, position: tuple[float, float, float] | None = None) -> Percept:
    return Percept(np.radians(azimuth_deg), None if position is None else np.array(position))


def test_both_tables_say_what_happens_in_every_state_on_every_event():
    assert set(VOICE_TRANSITIONS) == {(s, look) for s in Validation for look in Look}
    living = [a for a in Anchor if a is not Anchor.FORGOTTEN]
    assert set(MEMORY_TRANSITIONS) == {(a, sight) for a in living for sight in Sight}


def test_angles_wrap_around_behind_the_robot():
    assert angle_between(np.radians(179), np.radians(-179)) == pytest.approx(np.radians(2))
    assert view(170).holds(np.radians(-170))
    assert not view(0).holds(np.radians(24.0), margin=np.radians(2.0))


# -- voice validation --


def test_a_sound_with_a_face_in_its_direction_is_trusted_at_once():
    validator = VoiceValidator()
    (source,) = validator.hear(0.0, [np.radians(10.0)])
    assert source.state is Validation.PENDING
    validator.see(view(0), [face(12.0)])
    assert source.state is Validation.TRUSTED
    assert validator.trusted() == [source]


def test_a_sound_out_of_view_waits_until_it_comes_into_sight():
    validator = VoiceValidator()
    (source,) = validator.hear(0.0, [np.radians(70.0)])
    for _ in range(100):  # far more frames than the trials: out of view, nothing is decided
        validator.see(view(0), [])
    assert source.state is Validation.PENDING
    validator.see(view(60), [face(69.0)])  # the head turned to it: a face
    assert source.state is Validation.TRUSTED


def test_a_sound_without_a_face_within_the_trials_is_not_trusted_while_it_persists():
    settings = Settings(trials=30)
    validator = VoiceValidator(settings)
    (radio,) = validator.hear(0.0, [np.radians(-15.0)])
    for k in range(29):
        validator.see(view(0), [])
        assert radio.state is Validation.CHECKING, k
    validator.see(view(0), [])
    assert radio.state is Validation.UNTRUSTED
    validator.see(view(0), [face(-15.0)])  # someone walks in front of the radio
    assert radio.state is Validation.UNTRUSTED
    (same,) = validator.hear(1.5, [np.radians(-14.0)])  # it still plays
    assert same is radio
    (anew,) = validator.hear(1.5 + settings.persist + 0.1, [np.radians(-15.0)])  # after a silence
    assert anew is not radio and anew.state is Validation.PENDING


def test_a_face_far_off_to_the_side_validates_the_voice_its_mouth_would_give():
    # a mouth 3 m away at 70°, 1.5 m high: the localiser, assuming 1.1 m and 1.6 m, hears
    # it about 15° wider
    microphones = Geometry()
    place = np.array([3.0 * np.cos(np.radians(70)), 3.0 * np.sin(np.radians(70)), 1.5])
    heard = float(microphones.azimuth(microphones.delay_at(place)))
    assert np.degrees(heard) - 70.0 > 12.0
    validator = VoiceValidator(Settings(), microphones)
    (source,) = validator.hear(0.0, [heard])
    validator.see(view(70), [Percept(np.radians(70.0))])  # no place: compared as it is
    assert source.state is Validation.CHECKING
    validator.see(view(70), [Percept(np.radians(70.0), place)])
    assert source.state is Validation.TRUSTED
    assert source.face == pytest.approx(np.radians(70.0))


def test_sources_are_followed_apart_by_direction():
    validator = VoiceValidator()
    left, right = validator.hear(0.0, [np.radians(20.0), np.radians(-20.0)])
    assert left.id != right.id
    again = validator.hear(0.1, [np.radians(-18.0), np.radians(21.0)])
    assert [s.id for s in again] == [right.id, left.id]
    validator.see(view(0), [face(19.0)])
    assert (left.state, right.state) == (Validation.TRUSTED, Validation.CHECKING)


# -- person memory --


def frames(memory: PersonMemory, start: float, seconds: float, towards: float, faces=()):
    """Run the memory for ``seconds`` of frames looking ``towards`` with the same faces."""
    t = start
    while t < start + seconds - 1e-9:
        memory.update(t, view(towards), list(faces))
        t += DT
    return t


def test_a_face_grounds_a_person_who_keeps_their_id_as_they_move_a_little():
    memory = PersonMemory()
    (anna,) = memory.update(0.0, view(0), [face(5.0)])
    assert (anna.id, anna.state, anna.trusted) == (1, Anchor.GROUNDED, False)
    for k in range(10):
        (same,) = memory.update(DT * (k + 1), view(0), [face(5.0 + 0.5 * k)])
        assert same is anna
    assert anna.azimuth == pytest.approx(np.radians(9.5))
    assert not anna.moving  # half a degree a frame at 1.1 m is 0.14 m/s


def test_a_trusted_person_standing_is_memorized_out_of_view_and_found_on_return():
    memory = PersonMemory()
    t = frames(memory, 0.0, 1.0, 0, [face(5.0, (1.5, 0.13, 1.6))])
    memory.update(t, view(0), [face(5.0, (1.5, 0.13, 1.6))], voices=[np.radians(6.0)])
    (anna,) = memory.persons_
    assert anna.trusted and not anna.moving
    t = frames(memory, t + DT, 5.0, 90)  # the robot looks at an object for 5 s
    assert memory.persons_ == [anna] and anna.state is Anchor.MEMORIZED
    memory.update(t, view(0), [])  # back: her place is in view, no face yet
    assert anna.state is Anchor.REENTERED
    t = frames(memory, t + DT, 1.0, 0)  # the camera adjusts for a second
    memory.update(t, view(0), [face(4.0, (1.5, 0.1, 1.6))])
    assert memory.persons_ == [anna] and anna.state is Anchor.GROUNDED


def test_a_memorized_person_not_detected_within_3_s_of_reentry_is_forgotten():
    memory = PersonMemory(Settings(reentry=3.0))
    memory.update(0.0, view(0), [face(0.0)], voices=[0.0])
    (bert,) = memory.persons_
    frames(memory, DT, 2.0, -80)
    assert bert.state is Anchor.MEMORIZED
    t = frames(memory, 2.0, 2.9, 0)  # back, and nobody there
    assert bert.state is Anchor.REENTERED
    frames(memory, t, 0.2, 0)
    assert memory.persons_ == [] and bert.state is Anchor.FORGOTTEN
    memory.update(10.0, view(0), [face(0.0)])  # whoever comes next is somebody new
    assert memory.persons_[0].id == 2


def test_out_of_view_an_untrusted_person_is_forgotten():
    memory = PersonMemory()
    (carl,) = memory.update(0.0, view(0), [face(-10.0)])
    memory.update(DT, view(60), [])
    assert memory.persons_ == [] and memory.forgotten_ == [carl]


def test_out_of_view_a_trusted_person_walking_away_is_forgotten():
    memory = PersonMemory()
    memory.update(0.0, view(0), [face(20.0, (2.0, 0.7, 1.6))], voices=[np.radians(20.0)])
    for k in range(1, 6):  # 1.2 m/s to the left, out of the view
        place = (2.0 - 0.01 * k, 0.7 + 0.08 * k, 1.6)
        memory.update(k * DT, view(0), [face(np.degrees(np.arctan2(place[1], place[0])), place)])
    (dora,) = memory.persons_
    assert dora.trusted and dora.moving
    memory.update(6 * DT, view(0), [])  # at 26° she is out of view
    assert memory.persons_ == [] and memory.forgotten_ == [dora]


def test_a_person_in_view_may_go_undetected_for_3_s():
    memory = PersonMemory(Settings(reentry=3.0))
    (emil,) = memory.update(0.0, view(0), [face(0.0)])
    t = frames(memory, DT, 2.5, 0)  # the face detector misses him for 2.5 s
    assert emil.state is Anchor.REENTERED
    memory.update(t, view(0), [face(1.0)])
    assert memory.persons_ == [emil] and emil.state is Anchor.GROUNDED
    frames(memory, t + DT, 3.1, 0)
    assert memory.persons_ == [] and emil.state is Anchor.FORGOTTEN


def test_two_faces_are_two_persons_and_each_face_goes_to_the_nearest():
    memory = PersonMemory()
    first, second = memory.update(0.0, view(0), [face(-8.0), face(8.0)])
    assert (first.id, second.id) == (1, 2)
    memory.update(DT, view(0), [face(7.0), face(-9.0)])
    assert np.degrees(first.azimuth) == pytest.approx(-9.0)
    assert np.degrees(second.azimuth) == pytest.approx(7.0)
    memory.update(2 * DT, view(0), [face(-8.0)], voices=[np.radians(-8.0)])
    assert first.trusted and not second.trusted


# -- the three together, and the camera --


def test_a_call_out_of_view_turns_the_head_once_unless_a_partner_is_talking():
    attention = PersonAttention()
    anna = np.radians(-8.0)
    attention.hear(0.0, [anna])
    assert attention.see(0.0, view(0), [Percept(anna)]) is None  # her face: trusted, in view
    assert attention.person_at(anna).trusted
    bert = np.radians(55.0)
    attention.hear(0.1, [anna, bert])  # Bert calls while Anna talks: the robot stays
    assert attention.see(0.1, view(0), [Percept(anna)]) is None
    attention.hear(1.0, [bert])  # Anna has stopped
    assert attention.see(1.0, view(0), [Percept(anna)], head_free=False) is None  # the OAS
    assert attention.see(1.0, view(0), [Percept(anna)]) == pytest.approx(bert)
    attention.hear(1.1, [bert])
    assert attention.see(1.1, view(20), []) is None  # turning there already
    attention.see(1.2, view(50), [Percept(np.radians(54.0))])
    (source,) = [s for s in attention.validator.sources_ if s.azimuth == bert]
    assert source.state is Validation.TRUSTED
    by_id = {p.id: p for p in attention.memory.persons_}
    assert by_id[1].state is Anchor.MEMORIZED and by_id[2].state is Anchor.GROUNDED
    assert attention.person_at(bert).id == 2 and attention.person_at(np.radians(120)) is None


def test_a_stale_sound_does_not_turn_the_head():
    attention = PersonAttention()
    attention.hear(0.0, [np.radians(70.0)])
    assert attention.see(1.0, view(0), []) is None  # heard a second ago: gone quiet


@pytest.fixture(scope="module")
def world():
    return World(load_scenario(ROOT / "deploy" / "scenarios" / "default.toml"))


def test_the_camera_says_where_it_looks_and_how_to_turn_it(world):
    info = dict(world.camera(0.0))["camera/info"]
    ahead = view_of_camera(info)
    assert ahead.azimuth == pytest.approx(0.0, abs=1e-6)
    assert np.degrees(ahead.half_width) == pytest.approx(25.0, abs=0.1)  # 50° wide
    world.command(CameraCommand(stamp=0.0, id="c1", pan=0.6, tilt=info.tilt), 0.0)
    turned = dict(world.camera(1.0))["camera/info"]
    assert view_of_camera(turned).azimuth == pytest.approx(0.6, abs=1e-6)
    assert pan_towards(turned, -0.2) == pytest.approx(-0.2, abs=1e-6)
    centre = FaceEntry(
        id=1, confidence=1.0, gaze="toward",
        box=Box2(u=turned.cx - 10, v=turned.cy - 12, width=20, height=24),
        position=Vec3(x=0.0, y=0.0, z=2.0),  # 2 m along the optical axis
    )  # fmt: skip
    percept = percept_of(turned, centre)
    assert percept.azimuth == pytest.approx(0.6, abs=1e-3)
    camera = turned.pose.to_matrix()[:3, 3]
    assert np.linalg.norm(percept.position - camera) == pytest.approx(2.0)
    assert np.arctan2(*(percept.position - camera)[1::-1]) == pytest.approx(0.6, abs=1e-3)


def test_a_face_at_the_height_of_the_floor_is_no_person():
    attention = PersonAttention()
    attention.see(0.0, view(0), [face(5.0, (2.0, 0.17, 0.24)), face(-5.0, (2.0, -0.17, 1.6))])
    (person,) = attention.memory.persons_
    assert np.degrees(person.azimuth) == pytest.approx(-5.0)
