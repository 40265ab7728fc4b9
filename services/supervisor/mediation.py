"""The supervisor between the deliberative and the reactive layer (seed lines 7992–8038).

BIRON's dialog never commands the OAS itself: it asks the execution supervisor, which
knows the system's state and decides whether the command can run now.  Here the dialog
sends an ``OasRequest`` to ``supervisor/command``; the mediation checks

- that the OAS runs (its liveliness token is alive);
- that it is free: a new request waits for no other, while a ``describe`` or ``cancel``
  must continue the request the OAS serves;
- that a person is there to point, when the words announce a gesture and perception runs
  (someone was seen, face or hand, within ``person_memory`` seconds);

and forwards the command to ``oas/request`` or answers the dialog itself with a
``failed`` result that says why.  Every ``OasResult`` of the OAS goes back to the dialog on
``supervisor/result``; the request ends when the OAS is alert again.  Pure: events in,
documents out, by topic (``oas`` for the OAS, ``dialog`` for the dialog).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from common.messages import Message
from common.messages.oas import OasRequest, OasResult, OasState

Outputs = list[tuple[str, Message]]


@dataclass
class Mediation:
    """What the supervisor knows of the OAS and the people, and how it routes commands.

    Attributes
    ----------
    person_memory : float
        Seconds a seen person counts as present.
    alive : set of str
        Services whose tokens are alive.
    running : str or None
        Id of the request the OAS serves.
    oas_state : str
        The state the OAS last reported.
    """

    person_memory: float = 3.0
    alive: set[str] = field(default_factory=set)
    running: str | None = None
    oas_state: str = "ObjAlert"
    person_seen: float | None = None

    def token(self, name: str, alive: bool, now: float) -> Outputs:
        """A liveliness token came or went; an OAS that goes fails its request."""
        if alive:
            self.alive.add(name)
            return []
        self.alive.discard(name)
        if name == "oas" and self.running is not None:
            failed = self._answer(self.running, "the object attention system stopped", now)
            self.running, self.oas_state = None, "ObjAlert"
            return failed
        return []

    def person(self, now: float) -> None:
        """Perception saw someone (a face or a hand) at ``now``."""
        self.person_seen = now

    def command(self, request: OasRequest, now: float) -> Outputs:
        """The dialog's command: forward it to the OAS, or say why it cannot run now."""
        if "oas" not in self.alive:
            return self._answer(request.id, "my object attention system is not running", now)
        if request.kind in ("describe", "cancel"):
            if self.running is None or request.episode not in (None, self.running):
                return self._answer(request.id, f"I am not looking for {request.episode}", now)
            return [("oas", request)]
        if self.running is not None:
            return self._answer(request.id, "I am still busy with the last object", now)
        if request.cue == "gesture" and "perception" in self.alive and not self._person(now):
            return self._answer(request.id, "I cannot see anyone showing me something", now)
        self.running = request.id
        return [("oas", request)]

    def result(self, result: OasResult) -> Outputs:
        """The OAS answered: pass it on to the dialog."""
        return [("dialog", result)]

    def state(self, state: OasState) -> None:
        """The OAS changed state; alert again means its request is over."""
        self.oas_state = state.state
        if state.state == "ObjAlert" and state.request in (None, self.running):
            self.running = None

    def _person(self, now: float) -> bool:
        return self.person_seen is not None and now - self.person_seen <= self.person_memory

    @staticmethod
    def _answer(corr: str, reason: str, now: float) -> Outputs:
        return [("dialog", OasResult(stamp=now, corr=corr, outcome="failed", reason=reason))]
