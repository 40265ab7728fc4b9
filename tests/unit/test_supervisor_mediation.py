"""The supervisor's mediation between the dialog and the OAS, driven with made-up time.

Every document it returns is encoded with the supervisor's header, so each test also
checks that what it builds validates against its schema.
"""

from __future__ import annotations

from common.messages import encode
from common.messages.dialog import Reply, Utterance
from common.messages.oas import OasRequest, OasResult, OasState, OasStateName
from services.dialog.core import Dialog
from services.supervisor.mediation import Mediation, Outputs

LEARN = OasRequest(stamp=1.0, id="r-1", kind="learn", cue="gesture", object_type="cup")
WORDS = OasRequest(stamp=1.0, id="r-1", kind="learn", cue="none", object_type="mug")
OTHER = OasRequest(stamp=2.0, id="r-2", kind="learn", cue="none", object_type="ball")


def checked(outputs: Outputs) -> Outputs:
    """The outputs, each encoded with the header the node gives it (encode validates)."""
    for _topic, message in outputs:
        encode(message.model_copy(update={"seq": 1, "source": "supervisor"}))
    return outputs


def running(*alive: str) -> Mediation:
    """A mediation that has seen the tokens of ``alive``."""
    mediation = Mediation(person_memory=3.0)
    for name in alive:
        assert mediation.token(name, True, 0.0) == []
    return mediation


def refusal(outputs: Outputs) -> OasResult:
    """The one failed result the outputs send back to the dialog."""
    assert [t for t, _ in outputs] == ["dialog"]
    result = outputs[0][1]
    assert isinstance(result, OasResult)
    assert result.outcome == "failed" and result.reason
    return result


def state(name: OasStateName, request: str | None) -> OasState:
    return OasState(stamp=5.0, state=name, request=request)


def continuing(kind: str, episode: str | None, id: str = "r-9") -> OasRequest:
    if kind == "describe":
        return OasRequest(stamp=3.0, id=id, kind="describe", episode=episode, colour="blue")
    return OasRequest(stamp=3.0, id=id, kind="cancel", episode=episode)


# -- a new request --


def test_a_request_is_forwarded_when_the_oas_runs():
    mediation = running("oas")
    assert checked(mediation.command(WORDS, 1.0)) == [("oas", WORDS)]
    assert mediation.running == "r-1"


def test_a_request_is_refused_when_the_oas_does_not_run():
    mediation = running("perception")
    result = refusal(checked(mediation.command(WORDS, 1.0)))
    assert (result.corr, result.reason) == ("r-1", "my object attention system is not running")
    assert mediation.running is None


def test_a_request_is_refused_once_the_oas_token_went():
    mediation = running("oas")
    mediation.token("oas", False, 0.0)
    assert refusal(checked(mediation.command(WORDS, 1.0))).corr == "r-1"


def test_a_request_is_refused_while_another_runs():
    mediation = running("oas")
    mediation.command(WORDS, 1.0)
    result = refusal(checked(mediation.command(OTHER, 2.0)))
    assert (result.corr, result.reason) == ("r-2", "I am still busy with the last object")
    assert mediation.running == "r-1"


# -- a gesture needs someone to point --


def test_a_gesture_is_refused_when_perception_runs_but_sees_nobody():
    mediation = running("oas", "perception")
    result = refusal(checked(mediation.command(LEARN, 1.0)))
    assert (result.corr, result.reason) == ("r-1", "I cannot see anyone showing me something")
    assert mediation.running is None


def test_a_gesture_is_forwarded_up_to_person_memory_after_someone_was_seen():
    mediation = running("oas", "perception")
    mediation.person(10.0)
    assert mediation.command(LEARN, 13.0) == [("oas", LEARN)]


def test_a_gesture_is_refused_just_after_person_memory():
    mediation = running("oas", "perception")
    mediation.person(10.0)
    assert refusal(checked(mediation.command(LEARN, 13.01))).corr == "r-1"


def test_a_gesture_is_forwarded_when_perception_does_not_run():
    mediation = running("oas")
    assert mediation.command(LEARN, 1.0) == [("oas", LEARN)]


def test_words_alone_need_nobody_seen():
    mediation = running("oas", "perception")
    assert mediation.command(WORDS, 1.0) == [("oas", WORDS)]


# -- describe and cancel continue the running request --


def test_describe_and_cancel_of_the_running_request_are_forwarded():
    for kind in ("describe", "cancel"):
        mediation = running("oas")
        mediation.command(WORDS, 1.0)
        request = continuing(kind, "r-1")
        assert checked(mediation.command(request, 3.0)) == [("oas", request)]
        assert mediation.running == "r-1"  # it still runs until the OAS is alert


def test_describe_and_cancel_of_another_request_are_refused():
    for kind in ("describe", "cancel"):
        mediation = running("oas")
        mediation.command(WORDS, 1.0)
        result = refusal(checked(mediation.command(continuing(kind, "r-0"), 3.0)))
        assert result.corr == "r-9" and "r-0" in (result.reason or "")
        assert mediation.running == "r-1"


def test_describe_and_cancel_with_nothing_running_are_refused():
    for kind in ("describe", "cancel"):
        mediation = running("oas")
        assert refusal(checked(mediation.command(continuing(kind, "r-1"), 3.0))).corr == "r-9"


# -- the end of a request --


def test_the_request_ends_when_the_oas_is_alert_for_it():
    mediation = running("oas")
    mediation.command(WORDS, 1.0)
    for name in ("IA", "VisAtt", "UCB", "ObjStor"):
        mediation.state(state(name, "r-1"))
        assert mediation.running == "r-1"
    mediation.state(state("ObjAlert", "r-1"))
    assert (mediation.running, mediation.oas_state) == (None, "ObjAlert")
    assert mediation.command(OTHER, 6.0) == [("oas", OTHER)]


def test_the_oas_alert_for_an_older_request_does_not_end_the_running_one():
    mediation = running("oas")
    mediation.command(WORDS, 1.0)
    mediation.state(state("ObjAlert", "r-0"))
    assert mediation.running == "r-1"


def test_losing_the_oas_token_fails_the_running_request():
    mediation = running("oas", "perception")
    mediation.command(WORDS, 1.0)
    mediation.state(state("VisAtt", "r-1"))
    result = refusal(checked(mediation.token("oas", False, 0.0)))
    assert (result.corr, result.reason) == ("r-1", "the object attention system stopped")
    assert (mediation.running, mediation.oas_state) == (None, "ObjAlert")


def test_losing_a_token_with_nothing_running_says_nothing():
    mediation = running("oas", "perception")
    assert mediation.token("perception", False, 0.0) == []
    assert mediation.token("oas", False, 0.0) == []
    assert mediation.alive == set()


def test_losing_the_perception_token_does_not_touch_the_running_request():
    mediation = running("oas", "perception")
    mediation.command(WORDS, 1.0)
    assert mediation.token("perception", False, 0.0) == []
    assert mediation.running == "r-1"


# -- results go to the dialog --


def test_results_are_passed_on_to_the_dialog():
    mediation = running("oas")
    mediation.command(LEARN, 1.0)
    for result in (
        OasResult(stamp=4.0, corr="r-1", outcome="ambiguous", reason="two cups", callback=True),
        OasResult(stamp=5.0, corr="r-1", outcome="found", object="cup-1", confidence=0.9),
    ):
        assert checked(mediation.result(result)) == [("dialog", result)]


def test_a_refusal_reaches_the_user_as_the_robots_apology():
    dialog, mediation = Dialog(), running()
    utterance = Utterance(stamp=0.0, id="u1", user="Thomas", text="This is my blue cup")
    [(topic, request)] = dialog.hear(utterance, 0.0)
    assert topic == "command" and isinstance(request, OasRequest)
    [(to, result)] = mediation.command(request, 0.0)
    assert to == "dialog" and isinstance(result, OasResult)
    [(_, reply)] = dialog.oas(result, 0.1)
    assert isinstance(reply, Reply) and reply.corr == "u1"
    assert reply.text == "Sorry, my object attention system is not running."
