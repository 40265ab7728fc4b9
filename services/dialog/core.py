"""BIRON's dialog: what the robot does with what it is told (seed lines 8039–8300, Fig. 3, Fig. 6).

Every utterance is understood (:mod:`~services.dialog.understanding`) and becomes the
user's interaction unit on the grounding stack (:mod:`~services.dialog.grounding`).
Reference resolution follows the seed's Fig. 3:

- a gesture cue ("this", "that") asks the OAS, through the supervisor, to attend to what
  the user shows;
- without one the scene model is asked first: one stored object that fits is the one
  meant (its entry is updated with what the user adds, "my favourite one"); when none or
  several fit, the OAS searches for it.

The OAS's user callbacks (which one? what colour? I cannot see it) become the robot's
clarification questions, support exchanges on the stack; the user's answer grounds the
question and the request continues with what it brought.  Corrections ("no, the red one")
and cancellation ("forget it") relate to the exchange below as correct and delete.

Pure: the dialog is told what happens (:meth:`Dialog.hear`, :meth:`Dialog.found`,
:meth:`Dialog.wrote`, :meth:`Dialog.oas`, :meth:`Dialog.tick`) and returns the documents to
send by topic: ``reply`` (a Reply to the user), ``command`` (an OasRequest for the
supervisor), ``query`` (a SceneQuery) and ``write`` (a SceneWrite), whose answers come back
by their correlation ids.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Literal

from common.messages import Message
from common.messages.dialog import Reply, Utterance
from common.messages.oas import OasRequest, OasResult
from common.messages.scene import Match, SceneObjectBody, SceneQuery, SceneWrite, Symbolic
from services.dialog.grounding import Exchange, GroundingStack, InteractionUnit, Relation
from services.dialog.understanding import Meaning, understand

Outputs = list[tuple[str, Message]]
ReplyAct = Literal["inform", "ask", "confirm", "refuse"]

#: Seconds the dialog waits for the OAS before it tells the user and cancels.
OAS_PATIENCE = 20.0


@dataclass
class Task:
    """One object the user talks about, from the first words to its grounding.

    Attributes
    ----------
    meaning : Meaning
        What the user said of the object so far, answers and corrections merged in.
    user : str or None
    exchange : Exchange
        The user's presentation on the stack.
    waiting : Utterance
        The newest utterance the robot has not answered yet.
    request : str or None
        Id of the OAS request serving it.
    sent : set of str
        Ids of every command sent for it (the request and its descriptions): a refusal
        of any of them ends the task.
    query, write : str or None
        Id of the scene query or write asked for it and not answered yet.
    since : float
        When the OAS was asked, for the patience.
    asked : bool
        The robot asked a question the OAS waits for the answer to.
    """

    meaning: Meaning
    user: str | None
    exchange: Exchange
    waiting: Utterance
    request: str | None = None
    sent: set[str] = field(default_factory=set)
    query: str | None = None
    write: str | None = None
    since: float = 0.0
    asked: bool = False


@dataclass
class Dialog:
    """The dialog of one robot with its users."""

    robot: str = "BIRON"
    stack: GroundingStack = field(default_factory=GroundingStack)
    task: Task | None = None
    last: Meaning | None = None  # what the last grounded task was about, for corrections
    pending: dict[str, tuple[str, Utterance, Meaning]] = field(default_factory=dict)
    _ids: itertools.count[int] = field(default_factory=itertools.count, repr=False)

    def _id(self, what: str) -> str:
        return f"dialog-{what}-{next(self._ids)}"

    # -- what the user says --

    def hear(self, utterance: Utterance, now: float) -> Outputs:
        """The user said something; returns what to send."""
        meaning = understand(utterance.text, utterance.user)
        unit = InteractionUnit("user", verbal=meaning)
        task = self.task
        if meaning.act == "cancel":
            return self._cancel(utterance, unit, now)
        if meaning.act == "greet":
            name = f", {utterance.user}" if utterance.user else ""
            return [self._say(utterance, "inform", f"Hello{name}! Show me your things.", now)]
        if task is not None and task.asked and meaning.act in ("answer", "correct", "inform"):
            return self._answered(task, utterance, meaning, unit, now)
        if task is not None and (task.request or task.query or task.write):
            return [self._say(utterance, "refuse", "One moment, I am still looking.", now)]
        if meaning.act == "query":
            return self._ask_scene(utterance, meaning, "where", now)
        if meaning.act == "correct" and self.last is not None:
            merged = replace(_merge(self.last, meaning), act="inform")
            return self._begin(utterance, merged, unit, "correct", now)
        if meaning.act in ("inform", "answer", "correct") and _about_object(meaning):
            return self._begin(utterance, meaning, unit, "default", now)
        if meaning.act in ("confirm", "deny"):
            return [self._say(utterance, "inform", "OK.", now)]
        return [self._say(utterance, "refuse", "Sorry, I did not understand that.", now)]

    def _begin(
        self,
        utterance: Utterance,
        meaning: Meaning,
        unit: InteractionUnit,
        relation: Relation,
        now: float,
    ) -> Outputs:
        """A new task: a gesture goes to the OAS, words alone to the scene model first."""
        if relation == "correct" and self.stack.top is None:
            relation = "default"  # the corrected exchange is grounded already: start anew
        exchange = self.stack.present(unit, relation)
        self.task = Task(meaning, utterance.user, exchange, utterance)
        if meaning.gesture:
            return self._to_oas(self.task, now)
        return self._ask_scene(utterance, meaning, "resolve", now)

    def _answered(
        self, task: Task, utterance: Utterance, meaning: Meaning, unit: InteractionUnit, now: float
    ) -> Outputs:
        """The user answered the robot's question: ground it, go on with what it brought."""
        self.stack.accept(unit)
        task.meaning = _merge(task.meaning, meaning)
        task.waiting = utterance
        task.asked = False
        task.since = now
        m = task.meaning
        describe_id = self._id("oas")
        task.sent.add(describe_id)
        describe = OasRequest(
            stamp=now,
            id=describe_id,
            kind="describe",
            episode=task.request,
            object_type=m.object_type,
            colour=m.colour,
            owner=m.owner,
            relation=m.relation,
            description=utterance.text,
        )
        return [("command", describe)]

    def _cancel(self, utterance: Utterance, unit: InteractionUnit, now: float) -> Outputs:
        out: Outputs = []
        task, self.task = self.task, None
        if self.stack.top is not None:
            self.stack.present(unit, "delete")
            self.stack.accept(InteractionUnit("robot", verbal="OK"))
        if task is not None and task.request is not None:
            out.append(
                (
                    "command",
                    OasRequest(stamp=now, id=self._id("oas"), kind="cancel", episode=task.request),
                )
            )
        return [*out, self._say(utterance, "inform", "OK, never mind.", now)]

    # -- the scene model --

    def _ask_scene(
        self, utterance: Utterance, meaning: Meaning, purpose: str, now: float
    ) -> Outputs:
        query_id = self._id("query")
        self.pending[query_id] = (purpose, utterance, meaning)
        if self.task is not None and purpose == "resolve":
            self.task.query = query_id
        match = Match(
            type=meaning.object_type,
            colour=meaning.colour,
            owner=meaning.owner if purpose == "where" else None,
        )
        return [("query", SceneQuery(stamp=now, id=query_id, match=match))]

    def found(self, corr: str, objects: list[SceneObjectBody] | None, now: float) -> Outputs:
        """The scene model answered query ``corr`` (``None``: it did not answer)."""
        purpose, utterance, meaning = self.pending.pop(corr, ("", None, None))
        if utterance is None or meaning is None:
            return []
        if purpose == "where":
            return [self._say(utterance, *_where(meaning, objects, utterance.user), now)]
        task = self.task
        if task is None or task.query != corr:
            return []
        task.query = None
        if objects is not None and len(objects) == 1:  # known: the scene model resolves it
            return self._update(task, objects[0], now)
        return self._to_oas(task, now)

    def _update(self, task: Task, stored: SceneObjectBody, now: float) -> Outputs:
        """Add what the user told to the stored entry, or confirm it is known."""
        m = task.meaning
        symbolic = stored.symbolic
        new = stored.model_copy(
            update={
                "owner": m.owner or stored.owner,
                "symbolic": Symbolic(
                    colour=m.colour or symbolic.colour,
                    relation=symbolic.relation,
                    shape=symbolic.shape,
                    description=m.description or symbolic.description,
                ),
            }
        )
        if new == stored:
            what = _phrase(stored.owner, stored.symbolic.colour, stored.type, task.user)
            return self._close(task, "confirm", f"Yes, I know {what}.", now)
        write_id = self._id("write")
        task.write = write_id
        self.pending[write_id] = ("update", task.waiting, m)
        return [
            (
                "write",
                SceneWrite(stamp=now, id=write_id, op="update", object_id=stored.id, object=new),
            )
        ]

    def wrote(
        self, corr: str, committed: bool, body: SceneObjectBody | None, now: float
    ) -> Outputs:
        """The scene model acknowledged write ``corr`` (``committed`` or not)."""
        _purpose, _utterance, meaning = self.pending.pop(corr, ("", None, None))
        task = self.task
        if task is None or meaning is None or task.write != corr:
            return []
        task.write = None
        if not committed:
            return self._close(task, "refuse", "Sorry, I could not remember that.", now)
        what = _phrase(
            meaning.owner,
            meaning.colour,
            meaning.object_type or (body.type if body else None),
            task.user,
        )
        text = f"OK, I will remember {what}"
        if meaning.description:
            text += f": it is {_possessive(meaning.owner, task.user)} {meaning.description} one"
        return self._close(task, "confirm", text + ".", now)

    # -- the OAS, through the supervisor --

    def _to_oas(self, task: Task, now: float) -> Outputs:
        m = task.meaning
        task.request = self._id("oas")
        task.sent.add(task.request)
        task.since = now
        request = OasRequest(
            stamp=now,
            id=task.request,
            kind="learn",
            cue="gesture" if m.gesture else "none",
            object_type=m.object_type,
            colour=m.colour,
            owner=m.owner,
            relation=m.relation,
            description=task.waiting.text,
        )
        return [("command", request)]

    def oas(self, result: OasResult, now: float) -> Outputs:
        """The OAS (through the supervisor) answered or called back."""
        task = self.task
        if task is None or result.corr not in task.sent:
            return []  # an answer to a request given up (cancelled, timed out)
        m = task.meaning
        what = _phrase(m.owner, m.colour, m.object_type, task.user)
        if result.callback:
            task.asked = True
            question = _question(result, m)
            self.stack.present(
                InteractionUnit("robot", verbal=question, domain={"oas": result.outcome}), "support"
            )
            return [self._say(task.waiting, "ask", question, now)]
        if result.outcome == "found":
            return self._close(task, "confirm", f"OK, this is {what}. I will remember it.", now)
        if result.outcome == "not_found":
            return self._close(task, "refuse", f"Sorry, I could not find {what}.", now)
        if result.outcome == "cancelled":  # the dialog's own cancels end the task first
            return self._close(task, "refuse", "I stopped looking for it.", now)
        reason = (result.reason or "something went wrong").rstrip(".")
        return self._close(task, "refuse", f"Sorry, {reason}.", now)

    def tick(self, now: float) -> Outputs:
        """Time passed: a request the OAS does not answer is given up."""
        task = self.task
        if task is None or task.request is None or task.asked:
            return []
        if now - task.since < OAS_PATIENCE:
            return []
        cancel = OasRequest(stamp=now, id=self._id("oas"), kind="cancel", episode=task.request)
        text = "Sorry, I could not look at it in time."
        return [("command", cancel), *self._close(task, "refuse", text, now)]

    # -- answers --

    @staticmethod
    def _say(utterance: Utterance, act: ReplyAct, text: str, now: float) -> tuple[str, Reply]:
        return "reply", Reply(stamp=now, corr=utterance.id, act=act, text=text)

    def _close(self, task: Task, act: ReplyAct, text: str, now: float) -> Outputs:
        """Answer the task's last utterance and ground its exchange, or drop it with the
        robot's open question when the task ends before the user answered."""
        self.task = None
        self.last = task.meaning
        if self.stack.top is task.exchange:
            self.stack.accept(InteractionUnit("robot", verbal=text))
        elif task.exchange in self.stack.exchanges:
            self.stack.abandon(task.exchange)
        return [self._say(task.waiting, act, text, now)]


def _where(
    meaning: Meaning, objects: list[SceneObjectBody] | None, user: str | None
) -> tuple[ReplyAct, str]:
    """The answer to "where is ...?" from what the scene model found."""
    what = _phrase(meaning.owner, meaning.colour, meaning.object_type, user)
    if objects is None:
        return "refuse", "Sorry, I cannot remember anything right now."
    if not objects:
        return "inform", f"I do not know {what} yet. Show it to me!"
    if len(objects) > 1:
        places = "; ".join(_place(o, user) for o in objects[:4])
        return "inform", f"I know {len(objects)} of them: {places}."
    return "inform", _place(objects[0], user, capital=True) + "."


def _about_object(m: Meaning) -> bool:
    return any((m.object_type, m.colour, m.owner, m.description, m.gesture))


def _merge(before: Meaning, after: Meaning) -> Meaning:
    """What the user said before, with what they said now taking precedence."""
    keep = {
        name: getattr(after, name) or getattr(before, name)
        for name in ("object_type", "colour", "owner", "description", "relation", "landmark")
    }
    return replace(before, **keep)


def _possessive(owner: str | None, user: str | None) -> str:
    if owner is None:
        return "the"
    if owner == user:
        return "your"
    if owner == "robot":
        return "my"
    return f"{owner}'s"


def _phrase(owner: str | None, colour: str | None, kind: str | None, user: str | None) -> str:
    """``your blue cup``, ``Britta's mug``, ``the red thing``."""
    return " ".join(w for w in (_possessive(owner, user), colour, kind or "object") if w)


def _place(o: SceneObjectBody, user: str | None, capital: bool = False) -> str:
    what = _phrase(o.owner, o.symbolic.colour, o.type, user)
    if capital:
        what = what[:1].upper() + what[1:]
    where = o.symbolic.relation
    position = o.visual.position if o.visual else None
    if position is not None:
        ahead, left = position.x, position.y
        side = f"{abs(left):.1f} m to the {'left' if left >= 0 else 'right'}"
        at = f"{ahead:.1f} m in front of me and {side}"
        where = f"{where}, {at}" if where else at
    return f"{what} is {where}" if where else f"{what} is somewhere I cannot tell"


def _question(result: OasResult, m: Meaning) -> str:
    """The robot's clarification question for a user callback of the OAS."""
    reason = (result.reason or "").rstrip(".?")
    if result.outcome == "ambiguous":
        return f"{reason}. Which one do you mean?" if reason else "Which one do you mean?"
    if result.outcome == "need_info":
        return reason + "?" if reason else "Can you tell me more about it?"
    return "I cannot see it. Can you describe it?"
