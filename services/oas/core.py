"""The finite state machine of the Object Attention System (seed Fig. 5, lines 8303–8555).

States: Object Alertness (``ObjAlert``, idle), Input Analysis (``IA``), Object Detection
(``ObjDet``, a known object type searched by NCC), User Callback (``UCB``), Object
Analysis (``ObjAna``), Visual Attention (``VisAtt``, attention maps for unknown objects)
and Object Store (``ObjStor``).  The transitions are data: :data:`TRANSITIONS`, rows of
trigger, source, destination, guard and action, from which :func:`diagram` prints the
machine.  Actions do no I/O; they return the documents to send, by topic: the answers and
user callbacks to the dialog (``result``, through the supervisor) and every state change
(``state``).  What a state does on entry (query the scene model, turn the camera, run the
detector or the attention maps, write the object) is the node's, which fires the outcome
back as the next trigger.

The two loops the seed bounds: detection that keeps finding several candidates asks the
user, analyses again and searches again "at most two times", then falls back to visual
attention; visual attention that finds no region asks for more and searches a second
time, and after a second failure tells the dialog the object was not found.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

from common.errors import HriError
from common.messages import Message
from common.messages.geometry import Vec3
from common.messages.oas import OasOutcome, OasRequest, OasResult, OasState, OasStateName

#: The most user callbacks around one search (the seed's "at most two times").
MAX_REITERATIONS = 2
#: Visual-attention searches before the OAS gives up.
MAX_SEARCHES = 2

Outputs = list[tuple[str, Message]]


class State(StrEnum):
    OBJ_ALERT = "ObjAlert"
    IA = "IA"
    OBJ_DET = "ObjDet"
    UCB = "UCB"
    OBJ_ANA = "ObjAna"
    VIS_ATT = "VisAtt"
    OBJ_STOR = "ObjStor"


class Trigger(StrEnum):
    REQUEST = "request"  # the dialog's object description arrives (ObjDesc)
    KNOWN = "known"  # the scene model has objects of the type (ObjList)
    UNKNOWN = "unknown"  # it has none (None)
    FOUND = "found"  # one object (detection) or one region (attention) (ObjData)
    AMBIGUOUS = "ambiguous"  # several
    NOT_FOUND = "not_found"  # none
    INSUFFICIENT = "insufficient"  # the words give attention nothing to look for
    DESCRIPTION = "description"  # the user told more (through the dialog)
    ANALYSED = "analysed"  # a new region of interest, or the object's position
    STORED = "stored"  # the scene model committed the object
    ABORT = "abort"  # the user gives up, or the request is cancelled


class InvalidTrigger(HriError):
    """A trigger that no transition of the current state accepts."""


@dataclass
class Episode:
    """What the machine knows of the request it serves."""

    request: OasRequest
    path: str = "detect"  # "detect" (known type) or "attend" (unknown object)
    reiterations: int = 0
    searches: int = 0
    found: str | None = None  # id of the object in the scene model


@dataclass(frozen=True)
class Transition:
    """One row of the table: ``trigger`` in ``source`` goes to ``dest`` if ``guard`` holds."""

    trigger: Trigger
    source: State
    dest: State
    guard: Callable[[Episode], bool] | None
    action: Callable[[Machine, Episode, dict[str, object]], Outputs]
    label: str = ""


# -- actions: they return what to send ------------------------------------------------


def _result(
    machine: Machine,
    episode: Episode,
    outcome: OasOutcome,
    reason: str | None = None,
    *,
    callback: bool | None = None,
    position: object = None,
) -> Outputs:
    result = OasResult(stamp=machine.now, corr=episode.request.id, outcome=outcome,
                       object=episode.found, reason=reason, callback=callback,
                       position=position if isinstance(position, Vec3) else None)  # fmt: skip
    return [("result", result)]


def _nothing(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    return []


def _ask_ambiguous(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    episode.reiterations += 1
    reason = str(data.get("reason", "several objects fit"))
    return _result(machine, episode, "ambiguous", reason, callback=True)


def _to_attention(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    episode.path = "attend"
    return []


def _ask_more(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    reason = str(data.get("reason", "tell me more about it"))
    return _result(machine, episode, "need_info", reason, callback=True)


def _search_failed(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    episode.searches += 1
    reason = "I cannot see it; can you describe it?"
    return _result(machine, episode, "not_found", reason, callback=True)


def _give_up(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    episode.searches += 1
    return _result(machine, episode, "not_found", "I could not find it")


def _note(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    """The object detected; it is confirmed once the scene model has stored it."""
    if "object" in data:
        episode.found = str(data["object"])
    return []


def _confirm(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    _note(machine, episode, data)
    return _result(machine, episode, "found", position=data.get("position"))


def _cancelled(machine: Machine, episode: Episode, data: dict[str, object]) -> Outputs:
    return _result(machine, episode, "cancelled")


def _count(counter: str, limit: int, *, reached: bool) -> Callable[[Episode], bool]:
    """The guard ``counter ≥ limit`` (``reached``) or ``counter < limit``, named so."""

    def guard(episode: Episode) -> bool:
        return (int(getattr(episode, counter)) >= limit) == reached

    guard.__name__ = f"{counter} {'≥' if reached else '<'} {limit}"
    return guard


def _on_path(path: str) -> Callable[[Episode], bool]:
    def guard(episode: Episode) -> bool:
        return episode.path == path

    guard.__name__ = f"path = {path}"
    return guard


S, T = State, Trigger
_retry = _count("reiterations", MAX_REITERATIONS, reached=False)
_tried = _count("reiterations", MAX_REITERATIONS, reached=True)
_first = _count("searches", MAX_SEARCHES - 1, reached=False)
_last = _count("searches", MAX_SEARCHES - 1, reached=True)

#: The machine of the seed's Fig. 5, one row per arrow (ABORT rows per state at the end).
TRANSITIONS: tuple[Transition, ...] = (
    Transition(T.REQUEST, S.OBJ_ALERT, S.IA, None, _nothing, "ObjDesc"),
    Transition(T.KNOWN, S.IA, S.OBJ_DET, None, _nothing, "ObjList"),
    Transition(T.UNKNOWN, S.IA, S.VIS_ATT, None, _to_attention, "None"),
    Transition(T.FOUND, S.OBJ_DET, S.OBJ_STOR, None, _note, "ObjData"),
    Transition(T.AMBIGUOUS, S.OBJ_DET, S.UCB, _retry, _ask_ambiguous, "AmbigObj"),
    Transition(T.AMBIGUOUS, S.OBJ_DET, S.VIS_ATT, _tried, _to_attention, "AmbigObj"),
    Transition(T.NOT_FOUND, S.OBJ_DET, S.VIS_ATT, None, _to_attention, "UnknownObj"),
    Transition(T.DESCRIPTION, S.UCB, S.OBJ_ANA, _on_path("detect"), _nothing, "ObjDesc"),
    Transition(T.DESCRIPTION, S.UCB, S.VIS_ATT, _on_path("attend"), _nothing, "ObjDesc"),
    Transition(T.ANALYSED, S.OBJ_ANA, S.OBJ_DET, _on_path("detect"), _nothing, "SelObj"),
    Transition(T.FOUND, S.VIS_ATT, S.OBJ_ANA, None, _nothing, "AreaFnd"),
    Transition(T.ANALYSED, S.OBJ_ANA, S.OBJ_STOR, _on_path("attend"), _nothing, "ObjData"),
    Transition(T.AMBIGUOUS, S.VIS_ATT, S.UCB, None, _ask_ambiguous, "AmbigObj"),
    Transition(T.INSUFFICIENT, S.VIS_ATT, S.UCB, None, _ask_more, "ObjNotExtr"),
    Transition(T.NOT_FOUND, S.VIS_ATT, S.UCB, _first, _search_failed, "None"),
    Transition(T.NOT_FOUND, S.VIS_ATT, S.OBJ_ALERT, _last, _give_up, "None"),
    Transition(T.STORED, S.OBJ_STOR, S.OBJ_ALERT, None, _confirm, "Stored"),
    *(
        Transition(T.ABORT, state, S.OBJ_ALERT, None, _cancelled, "Abort")
        for state in State
        if state is not S.OBJ_ALERT
    ),
)


@dataclass
class Machine:
    """The OAS state machine: :meth:`fire` a trigger, send what it returns.

    Attributes
    ----------
    state : State
    episode : Episode or None
        The request being served (None while alert).
    now : float
        Stamp of the trigger being handled, seconds (set by :meth:`fire`).
    """

    state: State = State.OBJ_ALERT
    episode: Episode | None = None
    now: float = 0.0
    table: tuple[Transition, ...] = field(default=TRANSITIONS, repr=False)

    def _rows(self, trigger: Trigger) -> list[Transition]:
        return [t for t in self.table if t.trigger is trigger and t.source is self.state]

    def fire(self, trigger: Trigger, now: float, **data: object) -> Outputs:
        """Take the transition ``trigger`` allows now; returns the documents to send.

        ``data`` carries what the trigger brings: ``request`` (an OasRequest) for
        REQUEST, ``object`` (an id) for FOUND and STORED, ``position`` (a Vec3) for
        STORED, ``reason`` for callbacks.

        Raises
        ------
        InvalidTrigger
            No row of the current state takes the trigger (or every guard fails).
        """
        self.now = now
        if trigger is Trigger.REQUEST:
            request = data.get("request")
            if not isinstance(request, OasRequest):
                raise InvalidTrigger("a request trigger needs the OasRequest")
            if self.state is State.OBJ_ALERT:
                self.episode = Episode(request)
        episode = self.episode
        rows = self._rows(trigger)
        chosen = next((t for t in rows if episode and (t.guard is None or t.guard(episode))), None)
        if chosen is None or episode is None:
            raise InvalidTrigger(f"{trigger} is not a trigger of state {self.state}")
        out = chosen.action(self, episode, data)
        self.state = chosen.dest
        state: OasStateName = self.state.value
        out.append(("state", OasState(stamp=now, state=state, request=episode.request.id,
                                      trigger=trigger.value)))  # fmt: skip
        if self.state is State.OBJ_ALERT:
            self.episode = None
        return out


def diagram(table: tuple[Transition, ...] = TRANSITIONS) -> str:
    """The machine as a Mermaid state diagram (GitHub renders it in the README)."""
    lines = ["stateDiagram-v2", f"    [*] --> {State.OBJ_ALERT.value}"]
    for t in table:
        guard = f" [{t.guard.__name__}]" if t.guard else ""
        label = f" ({t.label})" if t.label else ""
        lines.append(f"    {t.source.value} --> {t.dest.value}: {t.trigger.value}{guard}{label}")
    return "\n".join(lines)
