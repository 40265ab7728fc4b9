"""The OAS state machine: every row of its table, and the seed's scenarios step by step."""

from __future__ import annotations

from pathlib import Path

import pytest

from common.messages.oas import OasRequest, OasResult, OasState
from services.oas.core import (
    MAX_REITERATIONS,
    TRANSITIONS,
    Episode,
    InvalidTrigger,
    Machine,
    State,
    Trigger,
    diagram,
)

REQUEST = OasRequest(stamp=1.0, id="r-1", kind="learn", cue="gesture", object_type="cup",
                     colour="blue", description="This is Britta's blue cup")  # fmt: skip


def episode_for(row) -> Episode:
    """An episode that satisfies the row's guard."""
    name = row.guard.__name__ if row.guard else ""
    episode = Episode(REQUEST, path="attend" if "attend" in name else "detect")
    if "≥" in name:
        setattr(episode, name.split()[0], int(name.split()[-1]))
    return episode


@pytest.mark.parametrize("row", TRANSITIONS, ids=lambda r: f"{r.source}-{r.trigger}-{r.dest}")
def test_each_row_of_the_table_goes_where_it_says(row):
    machine = Machine(
        state=row.source, episode=None if row.source is State.OBJ_ALERT else episode_for(row)
    )
    out = machine.fire(row.trigger, 5.0, request=REQUEST, object="cup-3")
    assert machine.state is row.dest
    states = [m for topic, m in out if topic == "state"]
    assert len(states) == 1 and isinstance(states[0], OasState)
    assert (states[0].state, states[0].trigger, states[0].stamp) == (
        row.dest.value,
        row.trigger.value,
        5.0,
    )
    assert (machine.episode is None) == (row.dest is State.OBJ_ALERT)


def results(out) -> list[OasResult]:
    return [m for topic, m in out if topic == "result"]


def run(machine: Machine, *steps) -> list[OasResult]:
    """Fire ``(trigger, expected state, data)`` steps; check the state after every one."""
    said = []
    for trigger, expected, *data in steps:
        out = machine.fire(trigger, 1.0, request=REQUEST, **(data[0] if data else {}))
        assert machine.state is expected, f"after {trigger}: {machine.state}, not {expected}"
        said += results(out)
    return said


def test_a_known_object_is_detected_stored_and_confirmed():
    said = run(
        Machine(),
        (Trigger.REQUEST, State.IA),
        (Trigger.KNOWN, State.OBJ_DET),
        (Trigger.FOUND, State.OBJ_STOR, {"object": "cup-3"}),
        (Trigger.STORED, State.OBJ_ALERT),
    )
    assert [(r.outcome, r.object, r.corr) for r in said] == [("found", "cup-3", "r-1")]


def test_ambiguity_asks_the_user_at_most_twice_then_attention_takes_over():
    said = run(
        Machine(),
        (Trigger.REQUEST, State.IA),
        (Trigger.KNOWN, State.OBJ_DET),
        (Trigger.AMBIGUOUS, State.UCB),
        (Trigger.DESCRIPTION, State.OBJ_ANA),
        (Trigger.ANALYSED, State.OBJ_DET),
        (Trigger.AMBIGUOUS, State.UCB),
        (Trigger.DESCRIPTION, State.OBJ_ANA),
        (Trigger.ANALYSED, State.OBJ_DET),
        (Trigger.AMBIGUOUS, State.VIS_ATT),
    )
    assert [r.outcome for r in said] == ["ambiguous"] * MAX_REITERATIONS


def test_an_unknown_object_is_found_by_attention_analysed_and_stored():
    said = run(
        Machine(),
        (Trigger.REQUEST, State.IA),
        (Trigger.UNKNOWN, State.VIS_ATT),
        (Trigger.FOUND, State.OBJ_ANA),
        (Trigger.ANALYSED, State.OBJ_STOR),
        (Trigger.STORED, State.OBJ_ALERT, {"object": "cup-4"}),
    )
    assert [(r.outcome, r.object) for r in said] == [("found", "cup-4")]


def test_nothing_found_twice_tells_the_user_and_returns_to_alertness():
    said = run(
        Machine(),
        (Trigger.REQUEST, State.IA),
        (Trigger.UNKNOWN, State.VIS_ATT),
        (Trigger.NOT_FOUND, State.UCB),
        (Trigger.DESCRIPTION, State.VIS_ATT),
        (Trigger.NOT_FOUND, State.OBJ_ALERT),
    )
    assert [r.outcome for r in said] == ["not_found", "not_found"]
    assert said[-1].reason == "I could not find it"


def test_words_that_give_nothing_to_look_for_ask_for_more():
    said = run(
        Machine(),
        (Trigger.REQUEST, State.IA),
        (Trigger.UNKNOWN, State.VIS_ATT),
        (Trigger.INSUFFICIENT, State.UCB),
        (Trigger.DESCRIPTION, State.VIS_ATT),
    )
    assert [r.outcome for r in said] == ["need_info"]


def test_the_user_may_abort_and_a_busy_machine_refuses_a_second_request():
    machine = Machine()
    run(machine, (Trigger.REQUEST, State.IA), (Trigger.KNOWN, State.OBJ_DET))
    with pytest.raises(InvalidTrigger, match="request is not a trigger of state ObjDet"):
        machine.fire(Trigger.REQUEST, 2.0, request=REQUEST)
    said = run(machine, (Trigger.ABORT, State.OBJ_ALERT))
    assert [r.outcome for r in said] == ["cancelled"]
    with pytest.raises(InvalidTrigger, match="found is not a trigger of state ObjAlert"):
        machine.fire(Trigger.FOUND, 3.0)


def test_the_diagram_shows_every_row():
    text = diagram()
    assert text.startswith("stateDiagram-v2")
    for row in TRANSITIONS:
        assert f"{row.source.value} --> {row.dest.value}: {row.trigger.value}" in text


def test_the_readme_shows_the_machine_as_it_is():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert f"```mermaid\n{diagram()}\n```" in readme
