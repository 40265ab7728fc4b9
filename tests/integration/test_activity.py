"""Activity recognition on a real bus: a recording of a person who waves, then bows.

The recording is rendered for this test from a seed the activity data set does not
use, so the committed model (``deploy/models/activity.npz``) has never seen it; it is
played with ``hri play`` to the activity service, which reads the ground-truth body
(``--bodies truth``).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from common.messages import decode, encode
from common.messages.activity import ActivityEvent, ActivityState
from common.messages.body import BodyModel
from common.messages.error import Error
from common.messages.truth import ActivityLabel
from common.recording import Recording
from services.sensors.datasets import MALE, Sequence, _room, render
from tests.conftest import ROOT, System, service_table, spinning, wait_for
from tests.integration.test_sensors import Collector

HRI = str(Path(sys.executable).parent / "hri")


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    person = {
        "id": 1,
        **MALE,
        "start": [2.5, -0.1],
        "script": [{"activity": "idle", "duration": 1.5}, {"activity": "wave"},
                   {"activity": "bow"}],
    }  # fmt: skip
    path = tmp_path_factory.mktemp("activity") / "wave-then-bow.mcap"
    render(
        Sequence("wave-then-bow", _room(5555, "wave-then-bow", people=[person]), ("truth",)), path
    )
    return path


@pytest.fixture(scope="module")
def activity(tmp_path_factory):
    system = System(
        tmp_path_factory.mktemp("activity-system"),
        service_table("activity", "services.activity", "--bodies", "truth"),
    )
    probe = system.client("probe")
    wait_for(lambda: "activity" in probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


def _labels(path: Path) -> dict[float, ActivityLabel]:
    out = {}
    for message in Recording(path):
        if message.key == "sensors/truth/activity":
            label = decode(message.data, ActivityLabel)
            out[label.stamp] = label
    return out


def test_the_activities_of_a_recording_are_recognised(activity, recording):
    labels = _labels(recording)
    with activity.client() as bus:
        states, events = Collector(), Collector()
        bus.subscribe(bus.key("activity", "state"), ActivityState, states, stream=False,
                      capacity=1024)  # fmt: skip
        bus.subscribe(bus.key("activity", "event"), ActivityEvent, events, stream=False)
        with spinning(bus):
            played = subprocess.run(
                [HRI, "--connect", activity.endpoint, "--robot", activity.robot, "play",
                 str(recording), "--keys", "sensors/truth/body"],
                capture_output=True, timeout=120, cwd=ROOT,
            )  # fmt: skip
            assert played.returncode == 0, played.stderr
            wait_for(lambda: len(states.snapshot()) >= len(labels) - 2, timeout=10)
        assert bus.errors_sent == 0
    rated = [(labels[s.stamp], s) for s in states.snapshot() if s.stamp in labels]
    for truth in ("wave", "bow"):
        frames = [s for label, s in rated if label.activity == truth and label.phase == "activity"]
        right = [s for s in frames if s.recognised == truth]
        assert len(frames) >= 15
        assert len(right) >= 0.8 * len(frames), (truth, [s.recognised for s in frames])
    assert all(len(s.outputs) == 12 for _, s in rated)  # Table I's and pointing
    began = {e.activity: e for e in events.snapshot() if e.phase == "began"}
    assert {"wave", "bow"} <= set(began), [(e.activity, e.phase) for e in events.snapshot()]
    assert began["wave"].stamp < began["bow"].stamp
    assert (began["wave"].intent_class, began["wave"].structural, began["wave"].functional) == (
        4, "arm_activity", "social",
    )  # fmt: skip
    assert began["bow"].structural == "upper_body_activity"
    assert all(0.7 < e.confidence <= 1.0 for e in began.values())
    ended = [e for e in events.snapshot() if e.phase == "ended" and e.activity == "wave"]
    assert ended and began["wave"].stamp < ended[0].stamp < began["bow"].stamp


def test_bad_body_models_give_an_error_and_the_service_goes_on(activity, recording):
    good = next(
        decode(m.data, BodyModel) for m in Recording(recording) if m.key == "sensors/truth/body"
    )
    good.person = 7  # a person of its own: this test does not disturb the other's window
    key = "sensors/truth/body"
    with activity.client() as bus:
        states, errors = Collector(), Collector()
        bus.subscribe(bus.key("activity", "state"), ActivityState, states, stream=False)
        bus.subscribe(bus.key("activity", "error"), Error, errors, stream=False)
        publisher = bus.publisher(bus.key(*key.split("/")), stream=False)
        assert publisher.wait_for_subscribers(10)  # the route to activity has settled
        with spinning(bus):
            publisher.put(good)
            wait_for(lambda: [s for s in states.snapshot() if s.person == 7], timeout=10)
            earlier = good.model_copy(update={"stamp": good.stamp - 1.0})
            publisher.put(earlier)
            wait_for(lambda: errors.snapshot(), timeout=10)
            (error,) = errors.snapshot()
            assert error.code == "invalid"
            assert "not after the last one" in error.reason
            data = encode(good)
            nan = re.sub(rb'x="[^"]*"', b'x="NaN"', data, count=1)
            nine = re.sub(rb"<part .*?</part>", b"", data, count=1, flags=re.S)
            for count, bad in enumerate((nan, nine), start=2):
                publisher.put_bytes(bad)  # one at a time: a stream keeps only the newest
                wait_for(lambda n=count: len(errors.snapshot()) == n, timeout=10)
            later = good.model_copy(update={"stamp": good.stamp + 1.0})
            publisher.put(later)
            wait_for(lambda: [s for s in states.snapshot() if s.stamp == later.stamp], timeout=10)
    reasons = [e.reason for e in errors.snapshot()[1:]]
    assert any("NaN" in r for r in reasons), reasons
    assert any("part" in r for r in reasons), reasons
    assert all(np.isfinite(o.value) for s in states.snapshot() for o in s.outputs)


def test_a_lost_body_ends_its_activity_on_the_event_key(activity, recording):
    labels = _labels(recording)
    waving = [
        decode(m.data, BodyModel).model_copy(update={"person": 9})
        for m in Recording(recording)
        if m.key == "sensors/truth/body" and labels[m.publish_time_ns / 1e9].activity == "wave"
    ]
    with activity.client() as bus:
        states, events = Collector(), Collector()
        bus.subscribe(bus.key("activity", "state"), ActivityState, states, stream=False,
                      capacity=1024)  # fmt: skip
        bus.subscribe(bus.key("activity", "event"), ActivityEvent, events, stream=False)
        publisher = bus.publisher(bus.key("sensors", "truth", "body"), stream=False)
        mine = lambda: [e for e in events.snapshot() if e.person == 9]  # noqa: E731
        assert publisher.wait_for_subscribers(10)  # the route to activity has settled
        with spinning(bus):
            for model in waving:  # one at a time: a stream keeps only the newest
                publisher.put(model)
                wait_for(lambda m=model: [s for s in states.snapshot() if s.stamp == m.stamp],
                         timeout=10)  # fmt: skip
                if any(e.activity == "wave" for e in mine()):
                    break
            phases = {e.activity: e.phase for e in mine()}
            active = {a for a, phase in phases.items() if phase == "began"}
            assert "wave" in active, mine()
            lost = model.model_copy(update={"stamp": model.stamp + 0.1, "lost": True})
            publisher.put(lost)
            ended = lambda: [e for e in mine() if e.stamp == lost.stamp]  # noqa: E731
            wait_for(lambda: len(ended()) == len(active), timeout=10)
        assert bus.errors_sent == 0  # every document on activity/state was an ActivityState
    assert {e.activity for e in ended()} == active
    assert all(e.phase == "ended" for e in ended())
    assert not [s for s in states.snapshot() if s.stamp == lost.stamp]
