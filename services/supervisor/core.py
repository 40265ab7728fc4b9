"""The execution supervisor's health policy: a pure function of events and time.

BIRON's execution supervisor (seed lines 7265-7372, 7992-8038) starts and
coordinates the modules of all three layers.  Here its process handling is
split in two: this core decides, the node acts.  The core is told what
happened (a process started, a liveliness token came or went, a process
exited, time passed, a stop was asked for) and answers with actions (spawn,
terminate, kill, and which services changed).  It never touches a process,
the bus or the clock.

Policy:

- services start one after another in the order given; the next one starts
  when the previous is ready (its token is alive) or has failed;
- a service that is not ready within ``ready_timeout`` is killed, and its
  exit counts as a crash; a ready service that loses its token gets the same
  time to come back;
- a crash is followed by a restart after a backoff that doubles from
  ``backoff_initial`` up to ``backoff_max``; more than ``max_restarts``
  crashes within ``window`` seconds and the service is failed for good, while
  the others keep running;
- stopping sends SIGTERM to every live process (last started first), then
  SIGKILL to those still alive after ``stop_grace``.
"""

from __future__ import annotations

import collections
import signal
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum


class State(StrEnum):
    """Life cycle of a supervised service (the ``state`` of ``ServiceStatus``)."""

    PENDING = "pending"
    STARTING = "starting"
    READY = "ready"
    BACKOFF = "backoff"
    FAILED = "failed"
    STOPPING = "stopping"
    STOPPED = "stopped"


@dataclass(frozen=True)
class RestartPolicy:
    """Limits of the supervision; every field is validated on construction."""

    max_restarts: int = 5
    window: float = 30.0
    backoff_initial: float = 0.1
    backoff_factor: float = 2.0
    backoff_max: float = 5.0
    ready_timeout: float = 20.0
    stop_grace: float = 3.0

    def __post_init__(self) -> None:
        checks = {
            "max_restarts": (self.max_restarts, 0, 1000),
            "window": (self.window, 0.1, 86400.0),
            "backoff_initial": (self.backoff_initial, 0.0, 600.0),
            "backoff_factor": (self.backoff_factor, 1.0, 10.0),
            "backoff_max": (self.backoff_max, 0.0, 3600.0),
            "ready_timeout": (self.ready_timeout, 0.1, 3600.0),
            "stop_grace": (self.stop_grace, 0.0, 600.0),
        }
        for name, (value, low, high) in checks.items():
            if not low <= value <= high:
                raise ValueError(f"{name} must be in [{low}, {high}], found {value}")

    def backoff(self, crashes: int) -> float:
        """Delay before the restart that follows the ``crashes``-th recent crash."""
        return min(
            self.backoff_initial * self.backoff_factor ** max(crashes - 1, 0), self.backoff_max
        )


@dataclass(frozen=True)
class Spawn:
    """Start the service's process."""

    name: str


@dataclass(frozen=True)
class Terminate:
    """Ask the service's process to stop (SIGTERM)."""

    name: str


@dataclass(frozen=True)
class Kill:
    """End the service's process now (SIGKILL)."""

    name: str


@dataclass(frozen=True)
class Changed:
    """The service's record changed: publish it."""

    name: str


Action = Spawn | Terminate | Kill | Changed


@dataclass
class Record:
    """What the supervisor knows of one service."""

    name: str
    state: State = State.PENDING
    since: float = 0.0
    pid: int | None = None
    started: float | None = None
    restarts: int = 0
    exit_code: int | None = None
    reason: str | None = None
    crashes: collections.deque[float] = field(default_factory=collections.deque)
    due: float | None = None  # backoff end, ready deadline, or kill deadline
    alive: bool = False  # its liveliness token is present
    killed: bool = False  # we sent SIGKILL to the current process

    @property
    def has_process(self) -> bool:
        return self.state in (State.STARTING, State.READY, State.STOPPING)


class Supervision:
    """The supervisor's decisions for an ordered list of services.

    Parameters
    ----------
    names : sequence of str
        Services in start order.
    policy : RestartPolicy
        Restart limits, timeouts and backoff.
    """

    def __init__(self, names: Sequence[str], policy: RestartPolicy) -> None:
        if len(set(names)) != len(names):
            raise ValueError(f"service names must be unique, found {list(names)}")
        self.policy = policy
        self.records = {name: Record(name) for name in names}
        self.order = list(names)
        self.stopping = False
        self._next = 0  # index of the next service of the ordered start

    # -- queries --

    @property
    def phase(self) -> str:
        """``starting`` until every service has had its turn, then ``running``; or ``stopping``."""
        if self.stopping:
            return "stopping"
        return "running" if self._next >= len(self.order) else "starting"

    @property
    def done(self) -> bool:
        """After :meth:`stop`: no process is left."""
        return self.stopping and not any(r.has_process for r in self.records.values())

    # -- events --

    def start(self, now: float) -> list[Action]:
        """Begin the ordered start."""
        for record in self.records.values():
            record.since = now
        return self._advance(now)

    def spawned(self, name: str, pid: int, now: float) -> list[Action]:
        """The node started the service's process."""
        record = self.records[name]
        record.pid = pid
        record.started = now
        record.killed = False
        return [Changed(name)]

    def token(self, name: str, alive: bool, now: float) -> list[Action]:
        """The service's liveliness token appeared or vanished."""
        record = self.records.get(name)
        if record is None:
            return []
        record.alive = alive
        if alive and record.state is State.STARTING and record.pid is not None:
            self._enter(record, State.READY, now, reason=None)
            record.due = None
            return [Changed(name), *self._advance(now)]
        if not alive and record.state is State.READY:
            self._enter(record, State.STARTING, now, reason="liveliness token lost")
            record.due = now + self.policy.ready_timeout
            return [Changed(name)]
        return []

    def exited(self, name: str, code: int | None, now: float) -> list[Action]:
        """The service's process ended with ``code`` (negative: killed by that signal)."""
        record = self.records[name]
        record.pid = None
        record.started = None
        record.exit_code = code
        record.alive = False
        if record.state is State.STOPPING or self.stopping:
            self._enter(record, State.STOPPED, now, reason=None)
            record.due = None
            return [Changed(name)]
        record.crashes.append(now)
        while record.crashes and record.crashes[0] < now - self.policy.window:
            record.crashes.popleft()
        how = _how_it_ended(code, killed_by_us=record.killed)
        if len(record.crashes) > self.policy.max_restarts:
            self._enter(
                record,
                State.FAILED,
                now,
                reason=f"{how}; {len(record.crashes)} crashes within {self.policy.window:g} s",
            )
            record.due = None
            return [Changed(name), *self._advance(now)]
        delay = self.policy.backoff(len(record.crashes))
        self._enter(record, State.BACKOFF, now, reason=f"{how}; restart in {delay:.2f} s")
        record.due = now + delay
        return [Changed(name)]

    def tick(self, now: float) -> list[Action]:
        """Time passed: act on deadlines (restarts, ready timeouts, stop grace)."""
        actions: list[Action] = []
        for record in self.records.values():
            if record.due is None or now < record.due:
                continue
            record.due = None
            if record.state is State.BACKOFF:
                record.restarts += 1
                actions += self._spawn(record, now)
            elif record.state is State.STARTING and record.pid is not None:
                record.reason = f"not ready within {self.policy.ready_timeout:g} s"
                record.killed = True
                actions += [Kill(record.name), Changed(record.name)]
            elif record.state is State.STOPPING and record.pid is not None:
                record.reason = f"still running {self.policy.stop_grace:g} s after SIGTERM"
                record.killed = True
                actions += [Kill(record.name), Changed(record.name)]
        return actions

    def stop(self, now: float) -> list[Action]:
        """Stop everything: SIGTERM now (last started first), SIGKILL after the grace period."""
        if self.stopping:
            return []
        self.stopping = True
        actions: list[Action] = []
        for name in reversed(self.order):
            record = self.records[name]
            if record.has_process and record.pid is not None:
                self._enter(record, State.STOPPING, now, reason=None)
                record.due = now + self.policy.stop_grace
                actions += [Terminate(name), Changed(name)]
            elif record.state in (State.PENDING, State.BACKOFF, State.STARTING):
                self._enter(record, State.STOPPED, now, reason=None)
                record.due = None
                actions.append(Changed(name))
        return actions

    # -- internals --

    def _enter(self, record: Record, state: State, now: float, *, reason: str | None) -> None:
        record.state = state
        record.since = now
        record.reason = reason

    def _spawn(self, record: Record, now: float) -> list[Action]:
        self._enter(record, State.STARTING, now, reason=record.reason)
        record.due = now + self.policy.ready_timeout
        return [Spawn(record.name), Changed(record.name)]

    def _advance(self, now: float) -> list[Action]:
        """Start the next service of the ordered start once the previous one is settled."""
        if self.stopping or self._next >= len(self.order):
            return []
        if self._next > 0:
            previous = self.records[self.order[self._next - 1]]
            if previous.state not in (State.READY, State.FAILED):
                return []
        record = self.records[self.order[self._next]]
        self._next += 1
        return self._spawn(record, now)


def _how_it_ended(code: int | None, *, killed_by_us: bool) -> str:
    if killed_by_us:
        return "killed by the supervisor"
    if code is None:
        return "could not be started"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with code {code}"
