"""Perception on a real bus: the speakers of stereo audio chunks, the person memory and the
people tracked in the simulated world's images."""

from __future__ import annotations

import contextlib
import itertools
import json

import numpy as np
import pytest

from common.arrays import Array
from common.messages import encode
from common.messages.error import Error
from common.messages.geometry import Box2
from common.messages.perception import Face, Persons, Speakers, Track2D
from common.messages.sensors import AudioChunk, CameraInfo, Image
from services.perception.kernel_tracking import overlap
from services.sensors import audio
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import World
from tests.conftest import ROOT, WORLD, System, service_table, spinning, wait_for
from tests.integration.test_sensors import Collector

RATE = 16000
IMAGE = (240, 320)  # the simulated camera's rows and columns


@pytest.fixture(scope="module")
def perception(tmp_path_factory):
    system = System(
        tmp_path_factory.mktemp("perception"), service_table("perception", "services.perception")
    )
    probe = system.client("probe")
    wait_for(lambda: "perception" in probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


def _chunk(stamp: float, azimuth_deg: float | None) -> AudioChunk:
    """0.1 s of the two microphones, a person speaking at ``azimuth_deg`` (None: nobody)."""
    microphones = audio.microphone_positions(np.array([0.0, 0.0, 1.2]), 0.3)
    voices = []
    if azimuth_deg is not None:
        a = np.radians(azimuth_deg)
        voices.append(audio.Voice(180.0, np.array([2.0 * np.cos(a), 2.0 * np.sin(a), 1.6]),
                                  ((0.0, 100.0),)))  # fmt: skip
    samples = audio.hear(voices, microphones, stamp, 1600, RATE, 0.003, np.random.default_rng(7))
    return AudioChunk(stamp=stamp, sample_rate=RATE, channels=2, samples=Array.from_numpy(samples))


def test_speakers_come_from_the_audio_and_bad_chunks_give_an_error(perception):
    with perception.client() as bus:
        speakers, errors = Collector(), Collector()
        bus.subscribe(bus.key("perception", "speakers"), Speakers, speakers, stream=False)
        bus.subscribe(bus.key("perception", "error"), Error, errors, stream=False)
        publisher = bus.publisher(bus.key("sensors", "audio"), stream=False)
        # until the route to perception settles, a client's puts go nowhere
        assert publisher.wait_for_subscribers(10)
        with spinning(bus):
            for k, azimuth in enumerate((30.0, 30.0, None, -45.0)):
                publisher.put(_chunk(1.0 + 0.1 * k, azimuth))
            wait_for(lambda: len(speakers.snapshot()) == 4, timeout=10)
            mono = np.zeros((1600, 1), dtype=np.int16)
            publisher.put(AudioChunk(stamp=2.0, sample_rate=RATE, channels=1,
                                     samples=Array.from_numpy(mono)))  # fmt: skip
            wait_for(lambda: errors.snapshot(), timeout=10)
            publisher.put(_chunk(2.1, 10.0))
            wait_for(lambda: len(speakers.snapshot()) == 5, timeout=10)
        assert bus.errors_sent == 0
    (error,) = errors.snapshot()
    assert error.code == "unexpected" and "needs 2 channels, found 1" in error.reason
    found = {s.stamp: s.speakers for s in speakers.snapshot()}
    assert found[1.2] == []  # nobody speaks
    for stamp, azimuth in ((1.0, 30.0), (1.1, 30.0), (1.3, -45.0), (2.1, 10.0)):
        (speaker,) = found[stamp]
        assert np.degrees(speaker.azimuth) == pytest.approx(azimuth, abs=4.0)
        assert speaker.confidence > 0.3
        assert not speaker.voice  # no camera, no face: not validated as a voice


# The seed's Fig. 8: Anna stands in the camera's view and says hello after 8 s; Bert, 55°
# to the left and out of the view (±25°), calls the robot after 12 s.
SCENARIO = f"""base = "{ROOT / "deploy" / "scenarios" / "default.toml"}"
name = "anna-in-view-bert-beside"
duration = 60.0
[[people]]
id = 1
name = "anna"
stature = 1.68
voice = 210.0
start = [2.0, -0.3]
[[people.script]]
activity = "idle"
face = "robot"
duration = 8.0
[[people.script]]
activity = "idle"
face = "robot"
say = "Hello robot, here I am"
duration = 3.0
[[people.script]]
activity = "idle"
face = "robot"
[[people]]
id = 2
name = "bert"
stature = 1.78
voice = 120.0
start = [1.2, 1.7]
[[people.script]]
activity = "idle"
face = "robot"
duration = 12.0
[[people.script]]
activity = "idle"
face = "robot"
say = "Robot, look at me, I am over here by the door, would you come and help me"
duration = 6.0
[[people.script]]
activity = "idle"
face = "robot"
"""


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    folder = tmp_path_factory.mktemp("attention")
    scenario = folder / "attention.toml"
    scenario.write_text(SCENARIO)
    # perception first: the world's clock starts when the sensors do, and the scenario's
    # times assume perception is listening by then (on a loaded machine it takes seconds)
    system = System(
        folder,
        service_table("perception", "services.perception", "--people", str(folder / "people.json"))
        + service_table("sensors", "services.sensors", "--scenario", str(scenario)),
    )
    probe = system.client("probe")
    wait_for(lambda: {"sensors", "perception"} <= probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


@WORLD
def test_a_call_from_out_of_view_turns_the_head_and_the_memory_keeps_the_first_person(world):
    with world.client() as bus:
        speakers, persons, truth = Collector(), Collector(), Collector()
        for key, into in (
            (bus.key("perception", "speakers"), speakers),
            (bus.key("perception", "persons"), persons),
            (bus.key("sensors", "truth", "speakers"), truth),
        ):
            bus.subscribe(key, Persons if into is persons else Speakers, into, stream=False,
                          capacity=4096)  # fmt: skip

        people_file = world.file.parent / "people.json"
        versions: list[str] = []  # each content the file had, in turn

        def bert_has_spoken() -> bool:  # and perception is two seconds past it
            if people_file.exists() and (text := people_file.read_text()) not in versions[-1:]:
                versions.append(text)
            spoke = [d.stamp for d in truth.snapshot() if any(s.person == 2 for s in d.speakers)]
            seen = persons.snapshot()
            return bool(spoke and seen) and seen[-1].stamp > max(spoke) + 2.0

        def memory_holds_both() -> bool:  # a loaded machine may take longer to get there
            return {p.state for p in persons.snapshot()[-1].persons} == {"memorized", "grounded"}

        with spinning(bus):
            wait_for(bert_has_spoken, timeout=90)
            with contextlib.suppress(AssertionError):  # the assertions below say what is not
                wait_for(memory_holds_both, timeout=20)
        assert bus.errors_sent == 0
    speaking = {d.stamp: {s.person for s in d.speakers} for d in truth.snapshot()}
    heard = {1: [], 2: []}
    for document in speakers.snapshot():
        who = speaking.get(document.stamp, set())
        if len(who) == 1 and len(document.speakers) == 1:  # one speaker, one source
            heard[next(iter(who))].append(document.speakers[0])
    anna, bert = heard[1], heard[2]
    assert len(anna) >= 5 and len(bert) >= 5, (len(anna), len(bert))
    # Anna's face is in view: her voice is trusted, and is hers
    assert np.median([np.degrees(s.azimuth) for s in anna]) == pytest.approx(-8.5, abs=4.0)
    trusted = [s for s in anna if s.validation == "trusted"]
    assert anna[-1].validation == "trusted" and len(trusted) >= 0.5 * len(anna)
    assert all(s.voice and s.person is not None for s in trusted)
    # Bert is out of view: the head turns to his voice, and there is his face
    assert np.median([np.degrees(s.azimuth) for s in bert]) == pytest.approx(55.0, abs=10.0)
    assert bert[0].validation == "pending" and not bert[0].voice
    # (on a loaded machine his face may be found after his last chunk was judged: the
    # memory below says whether his voice was trusted)
    # Anna, out of view now, trusted and standing when the head left her, is memorized
    by_state = {p.state: p for p in persons.snapshot()[-1].persons}
    assert set(by_state) == {"memorized", "grounded"}
    anna_kept, bert_seen = by_state["memorized"], by_state["grounded"]
    assert anna_kept.id == trusted[0].person and anna_kept.trusted
    # the long-time memory knows who she is, and keeps it in its file
    assert anna_kept.known is not None
    kept = json.loads(people_file.read_text())["known"]
    assert anna_kept.known in [k["id"] for k in kept]
    # written on each enrolment, and again as the means of the known people moved on
    known = [tuple(k["id"] for k in json.loads(v)["known"]) for v in versions if v]
    assert any(a == b for a, b in itertools.pairwise(known)), known
    assert np.degrees(anna_kept.azimuth) == pytest.approx(-8.5, abs=4.0)
    assert np.hypot(anna_kept.position.x - 2.0, anna_kept.position.y + 0.3) < 0.4
    assert bert_seen.trusted and not bert_seen.moving
    assert np.degrees(bert_seen.azimuth) == pytest.approx(54.8, abs=4.0)


@WORLD
def test_the_people_in_view_are_tracked_as_ellipses_on_their_bodies(world):
    with world.client() as bus:
        tracks, truth = Collector(), Collector()
        bus.subscribe(bus.key("perception", "tracks"), Track2D, tracks, stream=False,
                      capacity=4096)  # fmt: skip
        bus.subscribe(bus.key("sensors", "truth", "tracks"), Track2D, truth, stream=False,
                      capacity=4096)  # fmt: skip

        def paired() -> list[tuple[Track2D, Track2D]]:
            ours = {d.stamp: d for d in tracks.snapshot()}
            return [(ours[d.stamp], d) for d in truth.snapshot() if d.stamp in ours]

        with spinning(bus):
            wait_for(lambda: len(paired()) >= 30, timeout=60)
        assert bus.errors_sent == 0
    pairs = paired()
    on_a_person = []
    for ours, seen in pairs:
        people = [t.box for t in seen.tracks if t.label == "person"]
        if not people:
            continue
        best = max(
            (overlap(np.array([t.ellipse.u, t.ellipse.v, t.ellipse.scale_x, t.ellipse.scale_y,
                               t.ellipse.skew]), box, IMAGE)
             for t in ours.tracks for box in people),
            default=0.0,
        )  # fmt: skip
        on_a_person.append(best > 0.3)
    assert len(on_a_person) >= 20
    assert np.mean(on_a_person) > 0.7, on_a_person
    assert all(t.label == "person" and 0 <= t.confidence <= 1 for d, _ in pairs for t in d.tracks)


def _frame(t: float, stamp: float) -> tuple[Image, CameraInfo, Box2]:
    """Anna facing the robot in the default world at ``t``, stamped ``stamp``: the image,
    its calibration and her face's box."""
    seen = dict(World(load_scenario(DEFAULT_SCENARIO)).camera(t))
    image, info, faces = seen["camera"], seen["camera/info"], seen["truth/faces"]
    assert isinstance(image, Image) and isinstance(info, CameraInfo) and isinstance(faces, Face)
    update = {"stamp": stamp, "source": "tester"}
    (face,) = faces.faces
    return image.model_copy(update=update), info.model_copy(update=update), face.box


def test_bad_images_give_an_error_and_the_people_are_still_tracked(perception):
    image, info, face = _frame(9.5, 50.0)
    good = encode(image)
    bad = {
        "wrong size": good.replace(b'width="320"', b'width="300"', 1),
        "truncated": good[: len(good) // 2],
        "empty": good.replace(b'width="320" height="240"', b'width="0" height="0"', 1),
        "grey": good.replace(b'pixel_format="bgr8"', b'pixel_format="mono8"', 1),
    }
    with perception.client() as bus:
        tracks, errors = Collector(), Collector()
        bus.subscribe(bus.key("perception", "tracks"), Track2D, tracks, stream=False)
        bus.subscribe(bus.key("perception", "error"), Error, errors, stream=False)
        camera = bus.publisher(bus.key("sensors", "camera"), stream=False)
        calibration = bus.publisher(bus.key("sensors", "camera", "info"), stream=False)
        assert camera.wait_for_subscribers(10)

        def show(first: int) -> None:  # good frames: Anna's body is tracked from her face
            for k in range(first, first + 5):
                frame, frame_info = (x.model_copy(update={"stamp": 51.0 + k / 15})
                                     for x in (image, info))  # fmt: skip
                camera.put(frame)
                calibration.put(frame_info)

        with spinning(bus):
            show(0)
            wait_for(lambda: any(d.tracks for d in tracks.snapshot()), timeout=20)
            (before,) = next(d for d in tracks.snapshot() if d.tracks).tracks
            for k, payload in enumerate(bad.values()):
                camera.put_bytes(payload)
                wait_for(lambda k=k: len(errors.snapshot()) == k + 1, timeout=10)
            show(5)  # the node skips frames it is too late for, never the newest
            last = 51.0 + 9 / 15
            wait_for(lambda: any(d.stamp >= last - 1e-6 for d in tracks.snapshot()), timeout=20)
        assert bus.errors_sent == 0
    reasons = [e.reason for e in errors.snapshot()]
    assert all(e.key == bus.key("sensors", "camera") for e in errors.snapshot())
    assert "300" in reasons[0] and "not well-formed" in reasons[1], reasons
    assert "height" in reasons[2] and "mono8" in reasons[3], reasons
    # the bad frames changed nothing: the same track goes on, on her body
    (track,) = next(d for d in tracks.snapshot() if d.stamp >= last - 1e-6).tracks
    assert track.id == before.id
    assert track.label == "person" and track.ellipse.v > face.v + face.height  # her body
