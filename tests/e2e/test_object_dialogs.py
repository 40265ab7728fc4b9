"""The object dialogs of issue 4, end to end: the simulated world, the scene model, the OAS,
the supervisor between them and the dialog, each its own process on a real bus.

A test talks as a user would (Utterance on ``dialog/utterance``, the Reply by its corr)
and checks what the robot answers, which states the OAS went through, and what the scene
model stored, against where the simulated objects are.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from common.bus import Bus
from common.messages.dialog import Reply, Utterance
from common.messages.error import Error
from common.messages.oas import OasRequest, OasState
from common.messages.perception import Gesture
from common.messages.scene import Match, SceneObjectBody, SceneObjects, SceneQuery
from common.messages.sensors import CameraInfo
from common.messages.system import SystemState
from services.sensors.__main__ import load_scenario
from services.sensors.core import object_base
from tests.conftest import ROOT, WORLD, System, service_table, wait_for

SCENARIOS = ROOT / "deploy" / "scenarios"

pytestmark = WORLD
SERVICES = ("sensors", "scene_model", "perception", "oas", "dialog")


def services(scenario: str, db: Path) -> str:
    """The object system of ``make up`` on a scenario, its memory in ``db``."""
    args = {
        "sensors": ("--scenario", str(SCENARIOS / f"{scenario}.toml")),
        "scene_model": ("--db", str(db)),
        "oas": ("--gesture-wait", "1.0"),
    }
    return "\n".join(service_table(n, f"services.{n}", *args.get(n, ())) for n in SERVICES)


class User:
    """Someone talking to the robot: says things, hears the answers, sees the OAS work."""

    def __init__(self, bus: Bus, name: str) -> None:
        self.bus, self.name = bus, name
        self.replies: list[Reply] = []
        self.states: list[OasState] = []
        bus.subscribe(bus.key("dialog", "reply"), Reply, self.replies.append, stream=False)
        bus.subscribe(bus.key("oas", "state"), OasState, self.states.append, stream=False)
        self.mouth = bus.publisher(bus.key("dialog", "utterance"), stream=False)
        self.mouth.wait_for_subscribers(10.0)

    def say(self, text: str, timeout: float = 30.0) -> Reply:
        utterance = Utterance(stamp=time.time(), id=self.bus.request_id(), user=self.name,
                              text=text)  # fmt: skip
        self.mouth.put(utterance)

        def answered() -> Reply | None:
            self.bus.spin_once(0.05)
            return next((r for r in self.replies if r.corr == utterance.id), None)

        return wait_for(answered, timeout=timeout, every=0.0)

    def visited(self) -> list[str]:
        """The OAS states so far, in order, once it is alert again (its state documents
        travel on their own key and may arrive just after the reply)."""

        def alert() -> list[str] | None:
            while self.bus.spin_once(0.01):
                pass
            states = [s.state for s in self.states]
            return states if states and states[-1] == "ObjAlert" else None

        return wait_for(alert, timeout=10, every=0.0)

    def stored(self, **match: str) -> list[SceneObjectBody]:
        answer = self.bus.query(self.bus.key("scene_model", "query"),
                                SceneQuery(stamp=time.time(), id=self.bus.request_id(),
                                           match=Match(**match)),
                                SceneObjects, timeout=5.0)[0]  # fmt: skip
        assert isinstance(answer, SceneObjects)
        return list(answer.objects)


@pytest.fixture
def start(start_system, tmp_path: Path) -> Iterator[Callable[[str, str], tuple[System, User]]]:
    """Start the object system on a scenario; gives it and a user of the given name."""
    buses: list[Bus] = []

    def run(scenario: str, user: str) -> tuple[System, User]:
        system = start_system(services(scenario, tmp_path / "scene.sqlite"))
        bus = system.client()
        buses.append(bus)
        wait_for(lambda: set(SERVICES) <= bus.alive(), timeout=60)
        return system, User(bus, user)

    yield run
    for bus in buses:
        bus.close()


def where(scenario: str, object_id: str) -> np.ndarray:
    world = load_scenario(SCENARIOS / f"{scenario}.toml")
    spec = next(o for o in world.objects if o.id == object_id)
    return object_base(world, spec)


def near(body: SceneObjectBody, scenario: str, object_id: str, within: float = 0.08) -> bool:
    assert body.visual is not None and body.visual.position is not None
    return bool(np.linalg.norm(body.visual.position.to_numpy()[:2] - where(scenario, object_id)[:2])
                < within)  # fmt: skip


def test_fig6_mug_colour_asked_found_stored_then_updated(start):
    _, thomas = start("fig6-mug", "Thomas")
    asked = thomas.say("This is my mug")
    assert (asked.act, asked.text) == ("ask", "What colour is it?")
    found = thomas.say("It's blue")
    assert (found.act, found.text) == ("confirm", "OK, this is your blue mug. I will remember it.")
    assert thomas.visited()[:3] == ["IA", "VisAtt", "UCB"]
    [mug] = thomas.stored(type="mug")
    assert (mug.owner, mug.symbolic.colour) == ("Thomas", "blue")
    assert near(mug, "fig6-mug", "mug-blue")
    assert mug.visual is not None and mug.visual.hsi is not None and mug.visual.views
    assert 190 <= mug.visual.hsi.h <= 260  # the colour seen is blue
    before = len(thomas.states)
    updated = thomas.say("The mug is my favourite one")
    assert updated.act == "confirm" and "favourite" in updated.text
    [same] = thomas.stored(type="mug")
    assert same.id == mug.id and same.symbolic.description == "favourite"
    assert same.updated > mug.updated and len(thomas.states) == before  # no OAS involved


def test_ambiguity_without_gesture_asks_and_the_left_one_resolves_it(start):
    _, anna = start("oas-no-gesture", "Anna")
    asked = anna.say("The red cup is mine")
    assert asked.act == "ask" and "Which one do you mean?" in asked.text
    done = anna.say("the left one")
    assert done.act == "confirm" and "red cup" in done.text
    [cup] = anna.stored(type="cup", colour="red")
    # the left one as the robot sees it has the larger y (the world's y points left)
    left = max(("cup-red-1", "cup-red-2"), key=lambda i: where("oas-no-gesture", i)[1])
    assert cup.visual is not None and cup.visual.position is not None
    found = cup.visual.position.to_numpy()[:2]
    assert near(cup, "oas-no-gesture", left) and cup.owner == "Anna", (
        found,
        {i: where("oas-no-gesture", i)[:2] for i in ("cup-red-1", "cup-red-2")},
    )


def test_nothing_matches_two_searches_then_not_found(start):
    _, anna = start("oas-no-gesture", "Anna")
    first = anna.say("My purple ball is over there")
    assert first.act == "ask" and "describe" in first.text
    last = anna.say("It's purple")
    assert (last.act, last.text) == ("refuse", "Sorry, I could not find your purple ball.")
    states = anna.visited()
    assert states.count("VisAtt") == 2 and states[-1] == "ObjAlert"
    assert anna.stored(type="ball") == []


def test_known_object_answered_from_memory_and_found_again_by_ncc(start):
    _, anna = start("oas-no-gesture", "Anna")
    assert anna.say("My blue cup is here").act == "confirm"
    where_is = anna.say("Where is my blue cup?")
    assert where_is.act == "inform" and "2.0 m in front of me" in where_is.text
    states_before = len(anna.visited())
    again = anna.say("this is my cup")
    assert again.act == "confirm"
    assert anna.visited()[states_before:][:2] == ["IA", "ObjDet"]  # known: detected by NCC
    [cup] = anna.stored(type="cup", owner="Anna")
    assert near(cup, "oas-no-gesture", "cup-blue")


def test_acknowledged_objects_survive_a_sigkill_of_the_scene_model(start):
    _, anna = start("oas-no-gesture", "Anna")
    assert anna.say("My blue cup is here").act == "confirm"
    state = anna.bus.query(anna.bus.key("supervisor", "state"), None, SystemState, timeout=5)[0]
    assert isinstance(state, SystemState)
    pid = next(e.pid for e in state.services if e.name == "scene_model")
    assert pid is not None
    os.kill(pid, signal.SIGKILL)
    wait_for(lambda: "scene_model" not in anna.bus.alive(0.3), timeout=10)
    wait_for(lambda: "scene_model" in anna.bus.alive(), timeout=30)
    answer = anna.say("Where is my blue cup?")
    assert answer.act == "inform" and "Your blue cup is" in answer.text


def test_brittas_blue_cup_two_regions_the_gesture_picks_one(start):
    _, britta = start("britta-blue-cups", "Britta")
    gestures: list[Gesture] = []
    britta.bus.subscribe(britta.bus.key("perception", "gesture"), Gesture, gestures.append,
                         stream=True)  # fmt: skip

    def pointing() -> bool:
        britta.bus.spin_once(0.05)
        return any(g.kind == "pointing" for g in gestures)

    wait_for(pointing, timeout=45, every=0.0)  # she points three times from 2 s on
    heads: list[CameraInfo] = []
    britta.bus.subscribe(britta.bus.key("sensors", "camera", "info"), CameraInfo, heads.append,
                         stream=True)  # fmt: skip
    reply = britta.say("This is Britta's blue cup")
    assert (reply.act, reply.text) == ("confirm", "OK, this is your blue cup. I will remember it.")
    [cup] = britta.stored(type="cup")
    assert near(cup, "britta-blue-cups", "cup-blue-1", within=0.1)
    assert (cup.owner, cup.symbolic.colour) == ("Britta", "blue")
    assert cup.visual is not None and cup.visual.views and cup.visual.hsi is not None
    assert any(h.tilt is not None and h.tilt < -0.2 for h in heads)  # it looked down there
    wait_for(lambda: (britta.bus.spin_once(0.05), heads[-1].tilt > -0.1)[1], timeout=5, every=0.0)

    # and back at her; she points at it again a few seconds later: now it is known and
    # found by its view
    def lowered() -> bool:  # the newest gesture says she no longer points
        britta.bus.spin_once(0.05)
        return bool(gestures) and gestures[-1].kind == "none"

    wait_for(lowered, timeout=15, every=0.0)
    gestures.clear()
    wait_for(pointing, timeout=25, every=0.0)  # the next bout, or the one after it
    before = len(britta.visited())
    again = britta.say("This is my cup")
    assert again.act == "confirm"
    assert britta.visited()[before:][:3] == ["IA", "ObjDet", "ObjStor"]  # NCC, not colour
    [same] = britta.stored(type="cup")
    assert same.id == cup.id and near(same, "britta-blue-cups", "cup-blue-1", within=0.1)


def test_make_up_default_world_grounds_the_blue_cup(start):
    _, thomas = start("default", "Thomas")
    reply = thomas.say("This is my blue cup")
    assert (reply.act, reply.text) == ("confirm", "OK, this is your blue cup. I will remember it.")
    [cup] = thomas.stored(type="cup")
    assert near(cup, "default", "cup-blue") and cup.owner == "Thomas"


def test_bad_requests_are_refused_with_an_error_and_the_system_goes_on(start):
    _, anna = start("oas-no-gesture", "Anna")
    errors: list[Error] = []
    anna.bus.subscribe(anna.bus.key("oas", "error"), Error, errors.append, stream=False)
    stray = anna.bus.publisher(anna.bus.key("oas", "request"), stream=False)
    stray.wait_for_subscribers(5.0)
    stray.put(OasRequest(stamp=time.time(), id="stray-1", kind="describe", episode="nobody",
                         colour="red"))  # fmt: skip
    stray.put_bytes(b"<oas:OasRequest xmlns:oas='urn:hri:oas:1'><!ENTITY x 'y'></oas:OasRequest>")

    def two() -> bool:
        anna.bus.spin_once(0.05)
        return len(errors) >= 2

    wait_for(two, timeout=10, every=0.0)
    assert errors[0].corr == "stray-1" and "no request nobody" in errors[0].reason
    assert errors[1].code != "internal"
    refused = anna.say("forget it")  # nothing running: the dialog just says so
    assert refused.act == "inform"
    assert anna.say("The blue cup is mine").act == "confirm"  # the OAS still works
