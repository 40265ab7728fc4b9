"""The dialog core: what the robot answers and whom it asks, driven with made-up time.

Every document the dialog returns is encoded as the node would publish it, so each test
also checks that what the dialog builds validates against its schema.
"""

from __future__ import annotations

from typing import TypeVar

from common.messages import Message, encode
from common.messages.dialog import Reply, Utterance
from common.messages.geometry import Vec3
from common.messages.oas import OasOutcome, OasRequest, OasResult
from common.messages.scene import (
    SceneObjectBody,
    SceneQuery,
    SceneWrite,
    Symbolic,
    Visual,
)
from services.dialog.core import OAS_PATIENCE, Dialog, Outputs

M = TypeVar("M", bound=Message)


def checked(outputs: Outputs) -> Outputs:
    """The outputs, each encoded with the header the node gives it (encode validates)."""
    for _topic, message in outputs:
        encode(message.model_copy(update={"seq": 1, "source": "dialog"}))
    return outputs


def hear(dialog: Dialog, id: str, text: str, now: float, user: str | None = "Thomas") -> Outputs:
    return checked(dialog.hear(Utterance(stamp=now, id=id, user=user, text=text), now))


def only(outputs: Outputs, topic: str, kind: type[M]) -> M:
    """The one document of the outputs, checked to go out on ``topic`` as a ``kind``."""
    assert [t for t, _ in outputs] == [topic]
    message = outputs[0][1]
    assert isinstance(message, kind)
    return message


def oas(dialog: Dialog, corr: str, outcome: OasOutcome, now: float, **fields: object) -> Outputs:
    result = OasResult(stamp=now, corr=corr, outcome=outcome, **fields)
    return checked(dialog.oas(result, now))


def stored(
    id: str = "mug-1",
    type: str = "mug",
    owner: str | None = "Thomas",
    colour: str | None = "blue",
    description: str | None = None,
    position: Vec3 | None = None,
) -> SceneObjectBody:
    visual = Visual(frame="base", position=position) if position is not None else None
    return SceneObjectBody(
        id=id,
        type=type,
        owner=owner,
        created=1.0,
        updated=1.0,
        symbolic=Symbolic(colour=colour, description=description),
        visual=visual,
    )


def shown(dialog: Dialog, text: str = "This is my blue cup", now: float = 0.0) -> OasRequest:
    """Thomas shows an object; the OAS request the dialog sends for it."""
    return only(hear(dialog, "u1", text, now), "command", OasRequest)


# -- a shown object goes to the OAS --


def test_a_shown_object_is_sent_to_the_oas_with_what_was_said():
    request = shown(Dialog())
    assert (request.kind, request.cue) == ("learn", "gesture")
    assert (request.object_type, request.colour, request.owner) == ("cup", "blue", "Thomas")
    assert request.description == "This is my blue cup" and request.episode is None


def test_the_oas_finding_it_is_confirmed_to_the_user():
    dialog = Dialog()
    request = shown(dialog)
    reply = only(oas(dialog, request.id, "found", 2.0, object="cup-1"), "reply", Reply)
    assert (reply.corr, reply.act) == ("u1", "confirm")
    assert reply.text == "OK, this is your blue cup. I will remember it."
    assert dialog.task is None and dialog.stack.exchanges == []


def test_someone_elses_object_is_named_as_theirs():
    dialog = Dialog()
    request = shown(dialog, "That is Britta's red ball")
    assert request.owner == "Britta"
    reply = only(oas(dialog, request.id, "found", 2.0), "reply", Reply)
    assert reply.text == "OK, this is Britta's red ball. I will remember it."


def test_a_final_not_found_is_told_as_such():
    dialog = Dialog()
    request = shown(dialog)
    reply = only(
        oas(dialog, request.id, "not_found", 2.0, reason="I could not find it"), "reply", Reply
    )
    assert (reply.act, reply.text) == ("refuse", "Sorry, I could not find your blue cup.")
    assert dialog.stack.exchanges == []


def test_a_failure_is_told_with_its_reason():
    dialog = Dialog()
    request = shown(dialog)
    out = oas(dialog, request.id, "failed", 2.0, reason="my object attention system is not running")
    reply = only(out, "reply", Reply)
    assert (reply.act, reply.text) == (
        "refuse",
        "Sorry, my object attention system is not running.",
    )
    assert dialog.task is None and dialog.stack.exchanges == []


# -- the seed's Fig. 6 --


def test_the_fig_6_dialog_runs_through_the_core():
    dialog = Dialog()
    # U1: "this" announces a gesture, so the dialog asks the OAS at once (the OAS, not the
    # dialog, looks in the scene model first: seed lines 8661-8668, steps 1-3)
    u1 = shown(dialog, "This is my mug")
    assert (u1.kind, u1.cue, u1.object_type, u1.colour, u1.owner) == (
        "learn",
        "gesture",
        "mug",
        None,
        "Thomas",
    )
    # steps 5-6: the OAS needs the colour, R1 asks it
    out = oas(dialog, u1.id, "need_info", 1.0, reason="What colour is it?", callback=True)
    r1 = only(out, "reply", Reply)
    assert (r1.corr, r1.act, r1.text) == ("u1", "ask", "What colour is it?")
    assert [e.relation for e in dialog.stack.exchanges] == ["default", "support"]
    # U2, step 7: the colour goes to the OAS as a description of the same episode
    u2 = only(hear(dialog, "u2", "It's blue", 2.0), "command", OasRequest)
    assert (u2.kind, u2.episode, u2.colour, u2.object_type, u2.owner) == (
        "describe",
        u1.id,
        "blue",
        "mug",
        "Thomas",
    )
    # steps 8-12: found, R2 confirms
    r2 = only(oas(dialog, u1.id, "found", 3.0, object="mug-1"), "reply", Reply)
    assert (r2.corr, r2.act, r2.text) == (
        "u2",
        "confirm",
        "OK, this is your blue mug. I will remember it.",
    )
    assert dialog.stack.exchanges == []
    # U3: no gesture, so the scene model is asked; the one stored mug is the one meant
    query = only(hear(dialog, "u3", "The mug is my favourite one", 4.0), "query", SceneQuery)
    assert query.match is not None and query.match.type == "mug"
    mug = stored(colour="blue", owner="Thomas")
    write = only(checked(dialog.found(query.id, [mug], 5.0)), "write", SceneWrite)
    assert (write.op, write.object_id) == ("update", "mug-1")
    assert write.object is not None
    assert write.object.symbolic.description == "favourite" and write.object.owner == "Thomas"
    assert write.object.symbolic.colour == "blue"  # what was known is kept
    r3 = only(checked(dialog.wrote(write.id, True, write.object, 6.0)), "reply", Reply)
    assert (r3.corr, r3.act) == ("u3", "confirm")
    assert r3.text == "OK, I will remember your mug: it is your favourite one."
    assert dialog.task is None and dialog.pending == {} and dialog.stack.exchanges == []
    assert [e.relation for e in dialog.stack.history] == ["support", "default", "default"]


# -- words alone: the scene model first --


def test_words_without_a_gesture_go_to_the_oas_when_the_scene_model_knows_none():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    assert query.match is not None and (query.match.type, query.match.owner) == ("mug", None)
    request = only(checked(dialog.found(query.id, [], 1.0)), "command", OasRequest)
    assert (request.kind, request.cue, request.object_type) == ("learn", "none", "mug")
    reply = only(oas(dialog, request.id, "found", 2.0), "reply", Reply)
    assert (reply.corr, reply.act) == ("u1", "confirm")
    assert dialog.stack.exchanges == []


def test_several_stored_objects_that_fit_are_left_to_the_oas():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    two = [stored("mug-1"), stored("mug-2")]
    request = only(checked(dialog.found(query.id, two, 1.0)), "command", OasRequest)
    assert request.kind == "learn" and request.cue == "none"


def test_the_scene_model_not_answering_leaves_the_object_to_the_oas():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    request = only(checked(dialog.found(query.id, None, 1.0)), "command", OasRequest)
    assert request.kind == "learn"


def test_a_stored_entry_that_says_it_all_already_is_confirmed_without_a_write():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    known = stored(owner="Thomas", colour="blue", description="favourite")
    reply = only(checked(dialog.found(query.id, [known], 1.0)), "reply", Reply)
    assert (reply.act, reply.text) == ("confirm", "Yes, I know your blue mug.")
    assert dialog.stack.exchanges == []


def test_a_write_the_scene_model_does_not_commit_is_told():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    write = only(checked(dialog.found(query.id, [stored()], 1.0)), "write", SceneWrite)
    reply = only(checked(dialog.wrote(write.id, False, None, 2.0)), "reply", Reply)
    assert (reply.corr, reply.act) == ("u1", "refuse")
    assert reply.text == "Sorry, I could not remember that."
    assert dialog.stack.exchanges == []


# -- "where is ...?" --


def test_where_names_the_place_of_the_stored_object_in_metres():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "Where is my blue cup?", 0.0), "query", SceneQuery)
    assert query.match is not None
    assert (query.match.type, query.match.colour, query.match.owner) == ("cup", "blue", "Thomas")
    cup = stored("cup-1", "cup", position=Vec3(x=1.2, y=-0.3, z=0.8))
    reply = only(checked(dialog.found(query.id, [cup], 1.0)), "reply", Reply)
    assert (reply.corr, reply.act) == ("u1", "inform")
    assert reply.text == "Your blue cup is 1.2 m in front of me and 0.3 m to the right."


def test_where_counts_several_stored_objects():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "Where is my blue cup?", 0.0), "query", SceneQuery)
    cups = [
        stored("cup-1", "cup", position=Vec3(x=1.0, y=0.5, z=0.8)),
        stored("cup-2", "cup", position=Vec3(x=2.0, y=-0.5, z=0.8)),
    ]
    reply = only(checked(dialog.found(query.id, cups, 1.0)), "reply", Reply)
    assert reply.text.startswith("I know 2 of them: your blue cup is 1.0 m in front of me")
    assert "2.0 m in front of me and 0.5 m to the right" in reply.text


def test_where_with_nothing_stored_asks_to_be_shown():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "Where is my blue cup?", 0.0), "query", SceneQuery)
    reply = only(checked(dialog.found(query.id, [], 1.0)), "reply", Reply)
    assert (reply.act, reply.text) == ("inform", "I do not know your blue cup yet. Show it to me!")


def test_where_without_an_answer_from_the_scene_model_is_refused():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "Where is my blue cup?", 0.0), "query", SceneQuery)
    reply = only(checked(dialog.found(query.id, None, 1.0)), "reply", Reply)
    assert (reply.corr, reply.act) == ("u1", "refuse")
    assert dialog.stack.exchanges == [] and dialog.pending == {}


def test_an_answer_to_no_query_of_ours_is_ignored():
    dialog = Dialog()
    assert dialog.found("dialog-query-99", [stored()], 1.0) == []
    assert dialog.wrote("dialog-write-99", True, stored(), 1.0) == []


# -- the OAS's callbacks --


def test_an_ambiguous_callback_is_resolved_by_the_left_one():
    dialog = Dialog()
    request = shown(dialog, "This is my cup")
    out = oas(dialog, request.id, "ambiguous", 1.0, reason="I see two cups", callback=True)
    ask = only(out, "reply", Reply)
    assert (ask.act, ask.text) == ("ask", "I see two cups. Which one do you mean?")
    describe = only(hear(dialog, "u2", "the left one", 2.0), "command", OasRequest)
    assert (describe.kind, describe.episode, describe.relation) == (
        "describe",
        request.id,
        "left of",
    )
    assert describe.object_type == "cup"
    reply = only(oas(dialog, request.id, "found", 3.0), "reply", Reply)
    assert (reply.corr, reply.text) == ("u2", "OK, this is your cup. I will remember it.")
    assert dialog.stack.exchanges == []


def test_a_first_not_found_callback_asks_for_a_description():
    dialog = Dialog()
    request = shown(dialog)
    out = oas(dialog, request.id, "not_found", 1.0, reason="I cannot see it", callback=True)
    assert only(out, "reply", Reply).text == "I cannot see it. Can you describe it?"


def test_a_correction_answers_the_robots_question():
    dialog = Dialog()
    request = shown(dialog)
    oas(dialog, request.id, "ambiguous", 1.0, reason="I see two cups", callback=True)
    describe = only(hear(dialog, "u2", "no, the red one", 2.0), "command", OasRequest)
    assert (describe.kind, describe.episode, describe.colour) == ("describe", request.id, "red")


# -- cancelling, refusing, giving up --


def test_forget_it_during_a_request_cancels_it():
    dialog = Dialog()
    request = shown(dialog)
    out = hear(dialog, "u2", "forget it", 1.0)
    assert [t for t, _ in out] == ["command", "reply"]
    cancel, reply = out[0][1], out[1][1]
    assert isinstance(cancel, OasRequest) and isinstance(reply, Reply)
    assert (cancel.kind, cancel.episode) == ("cancel", request.id)
    assert (reply.corr, reply.act, reply.text) == ("u2", "inform", "OK, never mind.")
    assert dialog.task is None and dialog.stack.exchanges == []


def test_forget_it_while_the_robot_asks_drops_both_exchanges():
    dialog = Dialog()
    request = shown(dialog)
    oas(dialog, request.id, "need_info", 1.0, reason="What colour is it?", callback=True)
    out = hear(dialog, "u2", "never mind", 2.0)
    assert [t for t, _ in out] == ["command", "reply"]
    assert dialog.task is None and dialog.stack.exchanges == []
    assert dialog.stack.history[-1].relation == "delete"


def test_forget_it_with_nothing_going_on_only_answers():
    reply = only(hear(Dialog(), "u1", "forget it", 0.0), "reply", Reply)
    assert reply.text == "OK, never mind."


def test_a_second_object_while_the_oas_looks_is_refused():
    dialog = Dialog()
    request = shown(dialog)
    refused = only(hear(dialog, "u2", "This is my red ball", 1.0), "reply", Reply)
    assert (refused.corr, refused.act) == ("u2", "refuse")
    assert refused.text == "One moment, I am still looking."
    # the first request goes on and is answered to the first utterance
    reply = only(oas(dialog, request.id, "found", 2.0), "reply", Reply)
    assert (reply.corr, reply.text) == ("u1", "OK, this is your blue cup. I will remember it.")


def test_the_oas_is_given_up_after_its_patience():
    dialog = Dialog()
    request = shown(dialog, now=10.0)
    assert dialog.tick(10.0 + OAS_PATIENCE - 0.1) == []
    out = checked(dialog.tick(10.0 + OAS_PATIENCE))
    assert [t for t, _ in out] == ["command", "reply"]
    cancel, reply = out[0][1], out[1][1]
    assert isinstance(cancel, OasRequest) and isinstance(reply, Reply)
    assert (cancel.kind, cancel.episode) == ("cancel", request.id)
    assert (reply.corr, reply.act) == ("u1", "refuse")
    assert reply.text == "Sorry, I could not look at it in time."
    assert dialog.task is None and dialog.stack.exchanges == []
    assert dialog.tick(10.0 + 2 * OAS_PATIENCE) == []  # given up once


def test_patience_waits_for_the_user_and_restarts_from_the_answer():
    dialog = Dialog()
    request = shown(dialog)
    oas(dialog, request.id, "need_info", 1.0, reason="What colour is it?", callback=True)
    assert dialog.tick(3 * OAS_PATIENCE) == []  # the robot waits for the user, not the OAS
    hear(dialog, "u2", "It's blue", 100.0)
    assert dialog.tick(100.0 + OAS_PATIENCE - 0.1) == []
    assert [t for t, _ in dialog.tick(100.0 + OAS_PATIENCE)] == ["command", "reply"]


def test_a_late_result_for_a_cancelled_request_is_ignored():
    dialog = Dialog()
    request = shown(dialog)
    hear(dialog, "u2", "forget it", 1.0)
    assert oas(dialog, request.id, "found", 2.0) == []
    assert oas(dialog, request.id, "cancelled", 2.0) == []


def test_a_late_result_does_not_answer_the_next_request():
    dialog = Dialog()
    first = shown(dialog)
    dialog.tick(OAS_PATIENCE)
    second = only(hear(dialog, "u2", "This is my red ball", 30.0), "command", OasRequest)
    assert oas(dialog, first.id, "found", 31.0) == []
    assert dialog.task is not None and dialog.task.request == second.id
    reply = only(oas(dialog, second.id, "found", 32.0), "reply", Reply)
    assert (reply.corr, reply.text) == ("u2", "OK, this is your red ball. I will remember it.")


# -- small talk --


def test_a_greeting_is_answered_by_name():
    reply = only(hear(Dialog(), "u1", "Hello", 0.0), "reply", Reply)
    assert (reply.act, reply.text) == ("inform", "Hello, Thomas! Show me your things.")
    reply = only(hear(Dialog(), "u1", "Hello", 0.0, user=None), "reply", Reply)
    assert reply.text == "Hello! Show me your things."


def test_what_is_not_understood_is_said_so():
    reply = only(hear(Dialog(), "u1", "blah blah", 0.0), "reply", Reply)
    assert (reply.act, reply.text) == ("refuse", "Sorry, I did not understand that.")


# -- corrections after the fact --


def test_a_correction_after_a_grounded_task_looks_again_with_the_new_colour():
    dialog = Dialog()
    request = shown(dialog)
    oas(dialog, request.id, "found", 1.0)
    again = only(hear(dialog, "u2", "no, the red one", 2.0), "command", OasRequest)
    assert (again.kind, again.object_type, again.colour, again.owner) == (
        "learn",
        "cup",
        "red",
        "Thomas",
    )


def test_a_correction_after_a_clarification_keeps_what_the_answer_added():
    dialog = Dialog()
    request = shown(dialog, "This is my mug")
    oas(dialog, request.id, "need_info", 1.0, reason="What colour is it?", callback=True)
    hear(dialog, "u2", "It's blue", 2.0)
    confirmed = only(oas(dialog, request.id, "found", 3.0), "reply", Reply)
    assert confirmed.text == "OK, this is your blue mug. I will remember it."
    again = only(hear(dialog, "u3", "No, it is Britta's", 4.0), "command", OasRequest)
    assert (again.object_type, again.owner, again.colour) == ("mug", "Britta", "blue")


# -- the grounding stack ends empty --


def test_a_failure_while_the_robot_asks_leaves_the_stack_empty():
    dialog = Dialog()
    request = shown(dialog, "This is my mug")
    oas(dialog, request.id, "need_info", 1.0, reason="What colour is it?", callback=True)
    # e.g. the supervisor fails the request because the OAS's token went
    out = oas(dialog, request.id, "failed", 2.0, reason="the object attention system stopped")
    assert only(out, "reply", Reply).text == "Sorry, the object attention system stopped."
    assert dialog.task is None
    assert dialog.stack.exchanges == []


def test_a_new_object_while_a_write_is_pending_waits_and_the_ack_answers_the_first():
    dialog = Dialog()
    query = only(hear(dialog, "u1", "The mug is my favourite one", 0.0), "query", SceneQuery)
    write = only(checked(dialog.found(query.id, [stored()], 1.0)), "write", SceneWrite)
    busy = only(hear(dialog, "u2", "This is my blue cup", 2.0), "reply", Reply)
    assert (busy.corr, busy.act) == ("u2", "refuse")
    done = only(checked(dialog.wrote(write.id, True, write.object, 3.0)), "reply", Reply)
    assert (done.corr, done.act) == ("u1", "confirm")
    assert dialog.wrote(write.id, True, write.object, 4.0) == []  # one answer per write


def test_a_new_object_while_the_scene_model_is_asked_leaves_one_open_exchange():
    dialog = Dialog()
    hear(dialog, "u1", "The mug is my favourite one", 0.0)
    hear(dialog, "u2", "This is my blue cup", 1.0)
    # whichever task goes on, only its exchange may wait for grounding
    assert dialog.task is not None
    assert dialog.stack.exchanges == [dialog.task.exchange]
