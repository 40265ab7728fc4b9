"""The supervisor on the bus: the router, the child processes, and ``SystemState``.

The supervisor's own session is the Zenoh router every local service
connects to.  It spawns each service of ``system.toml`` as a child process in
its own process group (so a Ctrl-C reaches only the supervisor, which then
stops the children in order), watches the processes and the liveliness
tokens, feeds what it sees to :class:`~services.supervisor.core.Supervision`
and carries out the actions it returns.  ``SystemState`` is published on
``hri/<robot>/supervisor/state`` on every change (and periodically), each
changed ``ServiceStatus`` on ``hri/<robot>/supervisor/service/<name>``, and
the current state answers queries on ``hri/<robot>/supervisor/state``.

It also mediates between the deliberative and the reactive layer
(:mod:`~services.supervisor.mediation`): the dialog's commands arrive on
``supervisor/command`` and go on to ``oas/request`` when the system can serve
them; the OAS's results come back to the dialog on ``supervisor/result``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from common.bus import Bus, BusConfig, Publisher
from common.messages import Message
from common.messages.oas import OasRequest, OasResult, OasState
from common.messages.perception import Face, Hand
from common.messages.system import ServiceEntry, ServiceStatus, SystemState
from common.service import SUPERVISOR_PID_ENV
from services.supervisor.config import ServiceSpec, SystemConfig, loopback_of
from services.supervisor.core import Action, Changed, Kill, Record, Spawn, Supervision, Terminate
from services.supervisor.mediation import Mediation, Outputs

log = logging.getLogger(__name__)

NAME = "supervisor"
POLL = 0.05  # seconds between checks of the child processes


class SupervisorNode:
    """Runs a system: router session, children, state publication.

    Parameters
    ----------
    system : SystemConfig
        The services and policy (``deploy/system.toml``).
    bus_config : BusConfig
        Bus settings; the mode is forced to ``router``.
    cwd : Path, optional
        Working directory of the children (default: the current one).
    """

    def __init__(
        self, system: SystemConfig, bus_config: BusConfig, cwd: Path | None = None
    ) -> None:
        self.system = system
        self.specs = {spec.name: spec for spec in system.service}
        self.cwd = cwd or Path.cwd()
        self.supervision = Supervision([s.name for s in system.service], system.restart.policy())
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self.started = time.time()
        self.host = socket.gethostname()
        self.bus = Bus(bus_config.with_mode("router"), NAME)
        self.listen = self.bus.config.effective_listen
        self.state_out = self.bus.publisher(self.bus.own("state"), stream=False)
        self.bus.queryable(self.bus.own("state"), None, self._answer_state)
        self.bus.watch_alive(self._on_token)
        self.bus.every(system.supervisor.state_period, self._publish_state)
        self._status_out: dict[str, Publisher] = {}
        self._mediate()
        self.bus.declare_alive()

    # -- running --

    def run(self, stop: threading.Event) -> None:
        """Supervise until ``stop`` is set, then stop every child and return."""
        log.info("router listening on %s", " ".join(self.listen))
        self._apply(self.supervision.start(time.time()))
        stopping = False
        while True:
            if stop.is_set() and not stopping:
                stopping = True
                log.info("stopping %d services", len(self.processes))
                self._apply(self.supervision.stop(time.time()))
            if stopping and self.supervision.done:
                break
            self._reap()
            self._apply(self.supervision.tick(time.time()))
            while self.bus.spin_once(0.0):
                pass
            self.bus.spin_once(POLL)
        self._publish_state()
        log.info("all services stopped")

    def close(self) -> None:
        self.bus.close()

    # -- events from processes and tokens --

    def _reap(self) -> None:
        for name, proc in list(self.processes.items()):
            code = proc.poll()
            if code is None:
                continue
            del self.processes[name]
            log.warning("%s (pid %d) exited with code %s", name, proc.pid, code)
            self._apply(self.supervision.exited(name, code, time.time()))

    def _on_token(self, name: str, alive: bool) -> None:
        self._send(self.mediation.token(name, alive, time.time()))
        self._apply(self.supervision.token(name, alive, time.time()))

    # -- mediation between dialog and the OAS --

    def _mediate(self) -> None:
        self.mediation = Mediation()
        self._routes = {
            "oas": self.bus.publisher(self.bus.key("oas", "request"), stream=False),
            "dialog": self.bus.publisher(self.bus.own("result"), stream=False),
        }
        self.bus.subscribe(self.bus.own("command"), OasRequest, self._on_command, stream=False)
        self.bus.subscribe(self.bus.key("oas", "result"), OasResult, self._on_result, stream=False)
        self.bus.subscribe(
            self.bus.key("oas", "state"), OasState, self.mediation.state, stream=False
        )
        for topic, kind in (("faces", Face), ("hands", Hand)):
            self.bus.subscribe(self.bus.key("perception", topic), kind, self._on_seen, stream=True)

    def _on_command(self, request: OasRequest) -> None:
        self._send(self.mediation.command(request, time.time()))

    def _on_result(self, result: OasResult) -> None:
        self._send(self.mediation.result(result))

    def _on_seen(self, seen: Face | Hand) -> None:
        if seen.faces if isinstance(seen, Face) else seen.hands:
            self.mediation.person(time.time())

    def _send(self, outputs: Outputs) -> None:
        for route, message in outputs:
            self._routes[route].put(message)

    # -- actions --

    def _apply(self, actions: list[Action]) -> None:
        changed: list[str] = []
        for action in actions:
            if isinstance(action, Spawn):
                self._spawn(self.specs[action.name])
            elif isinstance(action, Terminate):
                self._signal(action.name, signal.SIGTERM)
            elif isinstance(action, Kill):
                self._signal(action.name, signal.SIGKILL)
            elif isinstance(action, Changed) and action.name not in changed:
                changed.append(action.name)
        if changed:
            for name in changed:
                self._publish_status(self.supervision.records[name])
            self._publish_state()

    def _spawn(self, spec: ServiceSpec) -> None:
        env = dict(os.environ)
        env.update(spec.env)
        env.update(
            {
                SUPERVISOR_PID_ENV: str(os.getpid()),
                "HRI_ROBOT": self.bus.robot,
                "HRI_ZENOH_MODE": "client",
                "HRI_ZENOH_CONNECT": ",".join(loopback_of(e) for e in self.listen),
                "HRI_ZENOH_CONFIG": "",
                "HRI_ZENOH_LISTEN": "",
            }
        )
        command = [sys.executable, "-m", spec.module, *spec.args]
        if spec.nice:  # nice(1) execs the service: the same pid, every thread at the priority
            command = ["nice", "-n", str(spec.nice), *command]
        try:
            proc = subprocess.Popen(command, cwd=self.cwd, env=env, process_group=0)
        except OSError as exc:
            log.error("cannot start %s: %s", spec.name, exc)
            self._apply(self.supervision.exited(spec.name, None, time.time()))
            return
        self.processes[spec.name] = proc
        log.info("started %s (pid %d): %s", spec.name, proc.pid, " ".join(command))
        self._apply(self.supervision.spawned(spec.name, proc.pid, time.time()))

    def _signal(self, name: str, signum: signal.Signals) -> None:
        proc = self.processes.get(name)
        if proc is None or proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signum)  # the whole group: no grandchild left behind

    # -- state --

    def state(self) -> SystemState:
        """The current ``SystemState`` document."""
        now = time.time()
        own = [
            ServiceEntry(
                name=name,
                state="ready",
                pid=os.getpid(),
                restarts=0,
                started=self.started,
                since=self.started,
            )
            for name in (NAME, "router")
        ]
        return SystemState(
            stamp=now,
            robot=self.bus.robot,
            host=self.host,
            phase=self.supervision.phase,
            router=" ".join(self.listen),
            services=own + [_entry(r) for r in self.supervision.records.values()],
        )

    def _publish_state(self) -> None:
        self.state_out.put(self.state())

    def _publish_status(self, record: Record) -> None:
        out = self._status_out.get(record.name)
        if out is None:
            out = self.bus.publisher(self.bus.own("service", record.name), stream=False)
            self._status_out[record.name] = out
        entry = _entry(record)
        out.put(ServiceStatus(stamp=time.time(), **entry.model_dump()))

    def _answer_state(self, _request: Message | None) -> SystemState:
        return self.state()


def _entry(record: Record) -> ServiceEntry:
    return ServiceEntry(
        name=record.name,
        state=record.state.value,
        pid=record.pid,
        restarts=record.restarts,
        started=record.started,
        since=record.since,
        exit_code=record.exit_code,
        reason=record.reason,
    )
