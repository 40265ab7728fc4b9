"""The scene model on a real bus: acknowledged writes, queries, events, bad input, a SIGKILL."""

from __future__ import annotations

import os
import signal

import pytest

from common.errors import RemoteError
from common.messages import encode
from common.messages.geometry import Vec3
from common.messages.scene import (
    Convert,
    Converted,
    Hsi,
    Match,
    SceneAck,
    SceneEvent,
    SceneObjectBody,
    SceneObjects,
    SceneQuery,
    SceneWrite,
    Symbolic,
    Visual,
)
from common.messages.system import SystemState
from tests.conftest import spinning, wait_for


def service(db, *extra: str) -> str:
    args = ", ".join(f'"{a}"' for a in ("--db", str(db), *extra))
    return f'[[service]]\nname = "scene_model"\nmodule = "services.scene_model"\nargs = [{args}]\n'


def cup(colour="blue", owner="Britta", kind="cup") -> SceneObjectBody:
    return SceneObjectBody(
        id="new", type=kind, owner=owner, created=0, updated=0, symbolic=Symbolic(colour=colour),
        visual=Visual(frame="world", hsi=Hsi(h=220, s=0.8, i=0.4)),
    )  # fmt: skip


def ask(bus, topic, request, answer):
    return bus.query(bus.key("scene_model", topic), request, answer, timeout=5.0)[0]


def pid_of(bus, name):
    try:
        state = bus.query(bus.key("supervisor", "state"), None, SystemState, timeout=2.0)[0]
    except Exception:
        return None
    entry = next((e for e in state.services if e.name == name), None)
    return entry.pid if entry is not None and entry.state == "ready" else None


@pytest.fixture
def scene(start_system, tmp_path):
    system = start_system(service(tmp_path / "scene.sqlite"))
    bus = system.client()
    wait_for(lambda: "scene_model" in bus.alive(), timeout=30)
    yield system, bus
    bus.close()


def test_write_is_acknowledged_then_found_and_announced(scene):
    _, bus = scene
    events: list = []
    bus.subscribe(bus.key("scene_model", "event", "*"), SceneEvent, events.append, stream=False)
    with spinning(bus):
        ack = ask(
            bus,
            "write",
            SceneWrite(stamp=1, source="t", id="w1", op="insert", object=cup()),
            SceneAck,
        )
        assert (ack.corr, ack.outcome, ack.object_id) == ("w1", "committed", "cup-1")
        found = ask(
            bus,
            "query",
            SceneQuery(stamp=1, source="t", id="q1", match=Match(colour="blue", owner="Britta")),
            SceneObjects,
        )
        assert [o.id for o in found.objects] == ["cup-1"] and found.corr == "q1"
        by_xpath = ask(
            bus,
            "query",
            SceneQuery(stamp=1, source="t", id="q2", xpath="//symbolic[@colour='blue']"),
            SceneObjects,
        )
        assert [o.id for o in by_xpath.objects] == ["cup-1"]
        event = wait_for(lambda: events)[0]
    assert (event.kind, event.object_id, event.object.owner) == ("insert", "cup-1", "Britta")


def test_bad_writes_are_refused_and_the_store_stays_intact(scene):
    _, bus = scene
    ask(bus, "write", SceneWrite(stamp=1, source="t", id="w1", op="insert", object=cup()), SceneAck)
    refused = ask(
        bus,
        "write",
        SceneWrite(
            stamp=1, source="t", id="w2", op="update", object_id="cup-1", object=cup(kind="ball")
        ),
        SceneAck,
    )
    assert refused.outcome == "refused" and "must not change the type" in refused.reason
    missing = ask(
        bus,
        "write",
        SceneWrite(stamp=1, source="t", id="w3", op="remove", object_id="cup-9"),
        SceneAck,
    )
    assert missing.outcome == "not_found"
    malformed = encode(SceneWrite(stamp=1, source="t", id="w4", op="remove", object_id="cup-1"))
    replies = bus.session.get(
        bus.key("scene_model", "write"),
        payload=malformed.replace(b'op="remove"', b'op="drop"'),
        timeout=5.0,
    )
    errors = [r.err for r in replies if r.err is not None]
    assert errors and b"invalid" in errors[0].payload.to_bytes()
    with pytest.raises(RemoteError, match="XPath"):
        ask(
            bus, "query", SceneQuery(stamp=1, source="t", id="q", xpath="//symbolic["), SceneObjects
        )
    still = ask(
        bus, "query", SceneQuery(stamp=1, source="t", id="q", match=Match(type="cup")), SceneObjects
    )
    assert [(o.id, o.type) for o in still.objects] == [("cup-1", "cup")]


def test_a_killed_scene_model_comes_back_with_every_acknowledged_object(scene):
    _, bus = scene
    acked = []
    for i in range(5):
        ack = ask(
            bus,
            "write",
            SceneWrite(stamp=1, source="t", id=f"w{i}", op="insert", object=cup(owner=f"user{i}")),
            SceneAck,
        )
        acked.append(ack.object_id)
    teal = Hsi(h=175, s=0.7, i=0.55)
    learned = ask(
        bus,
        "convert",
        Convert(
            stamp=1,
            source="t",
            id="c",
            predicate="colour",
            symbolic="turquoise",
            hsi=teal,
            want="symbolic",
            learn=True,
        ),
        Converted,
    )
    assert learned.outcome == "learned"
    old = wait_for(lambda: pid_of(bus, "scene_model"))
    os.kill(old, signal.SIGKILL)
    wait_for(lambda: (pid := pid_of(bus, "scene_model")) and pid != old, timeout=30)
    back = ask(
        bus, "query", SceneQuery(stamp=1, source="t", id="q", match=Match(type="cup")), SceneObjects
    )
    assert sorted(o.id for o in back.objects) == sorted(acked)
    name = ask(
        bus,
        "convert",
        Convert(stamp=1, source="t", id="c2", predicate="colour", hsi=teal, want="symbolic"),
        Converted,
    )
    assert (name.outcome, name.symbolic) == ("found", "turquoise")


def test_the_converter_answers_the_three_cases(scene):
    _, bus = scene

    def convert(**kw):
        return ask(
            bus,
            "convert",
            Convert(stamp=1, source="t", id="c", predicate="colour", **kw),
            Converted,
        )

    red = convert(symbolic="red", want="visual")
    assert red.outcome == "found" and (red.range.h_min, red.range.h_max) == (330, 20)
    assert convert(symbolic="transparent", want="visual").outcome == "no_equivalent"
    assert convert(hsi=Hsi(h=175, s=0.7, i=0.55), want="symbolic").outcome == "unknown"


def test_forgetting_drops_old_positions_as_a_process_of_its_own(start_system, tmp_path):
    forget = ("--forget-every", "0.2", "--forget-position-after", "0.5")
    system = start_system(service(tmp_path / "scene.sqlite", *forget))
    bus = system.client()
    wait_for(lambda: "scene_model" in bus.alive(), timeout=30)
    events: list = []
    bus.subscribe(
        bus.key("scene_model", "event", "update"), SceneEvent, events.append, stream=False
    )
    seen = cup().model_copy(
        update={"visual": Visual(frame="world", position=Vec3(x=2, y=0, z=0.8))}
    )
    with spinning(bus):
        ack = ask(
            bus,
            "write",
            SceneWrite(stamp=1, source="t", id="w", op="insert", object=seen),
            SceneAck,
        )
        forgot = wait_for(lambda: [e for e in events if e.object_id == ack.object_id], timeout=10)[
            0
        ]
    assert forgot.object.visual.position is None
    assert forgot.object.symbolic.colour == "blue"  # what the user said stays
    bus.close()
