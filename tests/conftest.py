"""Shared fixtures: a real supervisor (router included) on a free loopback port, and bus clients.

Every system a test starts gets its own port and its own robot id, so tests
can run in parallel without hearing each other.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from common.bus import Bus, BusConfig

ROOT = Path(__file__).resolve().parents[1]
_counter = itertools.count()


#: Tests that run the simulated world at length (a live system, or many frames): `make test`
#: runs them after the others, one at a time, with the machine to themselves; beside another
#: test their services starve of the CPU, and a camera at half rate misses gestures.
WORLD = pytest.mark.world


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(predicate: Callable[[], Any], timeout: float = 15.0, every: float = 0.05) -> Any:
    """Poll ``predicate`` until it returns something truthy; fail the test after ``timeout``."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not met within {timeout} s: {predicate}")
        time.sleep(every)


@contextlib.contextmanager
def spinning(bus: Bus) -> Iterator[None]:
    """Run ``bus``'s loop in a thread for the duration of the block."""
    stop = threading.Event()
    thread = threading.Thread(target=bus.run, args=(stop,), daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(5)


def service_table(name: str, module: str, *args: str, nice: int = 0) -> str:
    """A ``[[service]]`` table of a system file."""
    quoted = ", ".join(f'"{a}"' for a in args)
    table = f'[[service]]\nname = "{name}"\nmodule = "{module}"\nargs = [{quoted}]\n'
    return table + (f"nice = {nice}\n" if nice else "")


def echo_service(name: str, *extra: str) -> str:
    """A ``[[service]]`` table running the test echo service."""
    return service_table(name, "tests.services.echo", "--name", name, *extra)


class System:
    """A supervisor process with its router and children, for one test."""

    def __init__(self, tmp: Path, services: str, restart: str = "") -> None:
        self.port = free_port()
        self.robot = f"t{os.getpid()}x{next(_counter)}{uuid.uuid4().hex[:4]}"
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.file = tmp / f"system-{self.robot}.toml"
        self.file.write_text(
            f'[supervisor]\nrobot = "{self.robot}"\nlisten = ["{self.endpoint}"]\n'
            f"state_period = 0.5\n[restart]\n{restart}\n{services}"
        )
        env = {k: v for k, v in os.environ.items() if not k.startswith("HRI_")}
        self.log = tmp / f"supervisor-{self.robot}.log"
        self._log = self.log.open("wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "services.supervisor", "--system", str(self.file)],
            cwd=ROOT,
            env=env,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            process_group=0,
        )

    def config(self) -> BusConfig:
        return BusConfig(robot=self.robot, mode="client", connect=(self.endpoint,))

    def client(self, name: str = "tester") -> Bus:
        return wait_for(lambda: _try_bus(self.config(), name), timeout=15)

    def stop(self, timeout: float = 20.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout)
        finally:
            self._log.close()

    def output(self) -> str:
        return self.log.read_text(errors="replace")


def _try_bus(config: BusConfig, name: str) -> Bus | None:
    try:
        return Bus(config, name)
    except Exception:
        return None


@pytest.fixture
def start_system(tmp_path: Path) -> Iterator[Callable[..., System]]:
    systems: list[System] = []

    def start(services: str = "", restart: str = "") -> System:
        system = System(tmp_path, services, restart)
        systems.append(system)
        return system

    yield start
    for system in systems:
        if system.proc.poll() is None:
            system.stop()
        if system.proc.poll() is None:
            os.killpg(system.proc.pid, signal.SIGKILL)
