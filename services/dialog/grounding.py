"""The grounding model of BIRON's dialog (seed lines 8039–8200, after Clark's common ground).

A contribution is an *interaction unit* with a domain layer (what the robot's control
system or knowledge base is asked or reports) and a conversation layer (what is said, and
the non-verbal part such as a gesture).  Two units make an *exchange*: a presentation and
its acceptance, as in an adjacency pair (a question and its answer).  Exchanges live on a
stack; a presentation opens an exchange on top, related to the one below it as

- ``default``: a new task; grounding it does not touch the one before;
- ``support``: a clarification (the robot asks "What colour is it?"); once grounded, the
  exchange below is tried again with what it brought;
- ``correct``: a correction of the one below ("no, the red one"); likewise;
- ``delete``: it drops the exchanges below that are not grounded ("forget it").

An acceptance completes the top exchange, which is popped.  Pure data and rules; what to
say and whom to ask is the dialog core's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from common.errors import HriError

Relation = Literal["default", "support", "correct", "delete"]
Party = Literal["user", "robot"]


class GroundingError(HriError):
    """An acceptance with nothing to accept, or an exchange the stack does not hold."""


@dataclass
class InteractionUnit:
    """One contribution: who made it, its domain layer and its conversation layer.

    Attributes
    ----------
    party : {"user", "robot"}
    domain : dict
        What is asked of or reported by the control system and knowledge base (empty for
        the user's units: the seed makes no assumption about the user's mind).
    verbal : Any
        What was said (for the user a :class:`~services.dialog.understanding.Meaning`,
        for the robot the text of its reply).
    non_verbal : Any
        What went with it: a gesture, or the robot's facial expression.
    """

    party: Party
    verbal: Any = None
    non_verbal: Any = None
    domain: dict[str, Any] = field(default_factory=dict)


@dataclass
class Exchange:
    """A presentation and, once grounded, its acceptance."""

    relation: Relation
    presentation: InteractionUnit
    acceptance: InteractionUnit | None = None

    @property
    def grounded(self) -> bool:
        return self.acceptance is not None

    @property
    def initiator(self) -> Party:
        return self.presentation.party


@dataclass
class Grounded:
    """What accepting the top exchange led to.

    Attributes
    ----------
    exchange : Exchange
        The exchange just grounded (and popped).
    retry : Exchange or None
        The exchange below, to ground again with the new information (after a support or
        a correct exchange), now on top of the stack.
    dropped : list of Exchange
        The ungrounded exchanges a delete exchange removed.
    """

    exchange: Exchange
    retry: Exchange | None = None
    dropped: list[Exchange] = field(default_factory=list)


@dataclass
class GroundingStack:
    """The exchanges of a dialog that are not grounded yet, the newest on top."""

    exchanges: list[Exchange] = field(default_factory=list)
    history: list[Exchange] = field(default_factory=list)

    @property
    def top(self) -> Exchange | None:
        return self.exchanges[-1] if self.exchanges else None

    def present(self, unit: InteractionUnit, relation: Relation = "default") -> Exchange:
        """Open an exchange with ``unit`` as its presentation, related to the one below."""
        if relation != "default" and self.top is None:
            raise GroundingError(f"a {relation} exchange needs an exchange to relate to")
        exchange = Exchange(relation, unit)
        self.exchanges.append(exchange)
        return exchange

    def accept(self, unit: InteractionUnit) -> Grounded:
        """Complete the top exchange with ``unit`` and apply its relation."""
        top = self.top
        if top is None:
            raise GroundingError("there is no exchange to accept")
        if unit.party == top.initiator:
            raise GroundingError(f"the {unit.party} cannot accept their own presentation")
        top.acceptance = unit
        self.exchanges.pop()
        self.history.append(top)
        if top.relation == "delete":
            dropped, self.exchanges = self.exchanges, []
            return Grounded(top, dropped=dropped)
        if top.relation in ("support", "correct"):
            return Grounded(top, retry=self.top)
        return Grounded(top)

    def abandon(self, exchange: Exchange) -> list[Exchange]:
        """Drop ``exchange`` and every exchange above it without grounding them (a task
        that ended while the robot's question was still open); returns them."""
        if exchange not in self.exchanges:
            raise GroundingError("the stack does not hold that exchange")
        at = self.exchanges.index(exchange)
        dropped, self.exchanges = self.exchanges[at:], self.exchanges[:at]
        return dropped
