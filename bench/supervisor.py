"""Supervisor: time from SIGKILL of a service to the state showing it restarted and ready."""

from __future__ import annotations

import os
import signal
import statistics
import tempfile
import time
from pathlib import Path

from bench.report import table
from common.messages.system import SystemState
from tests.conftest import System, echo_service, wait_for

ROUNDS = 5


def _entry(bus, name: str):
    try:
        state = bus.query(bus.key("supervisor", "state"), None, SystemState, timeout=2.0)[0]
    except Exception:
        return None
    return next((e for e in state.services if e.name == name), None)


def _kill_and_wait(bus, entry):
    """SIGKILL the service, wait until a new process of it is ready; seconds and its entry."""
    old = entry.pid
    start = time.perf_counter()
    os.kill(old, signal.SIGKILL)
    entry = wait_for(
        lambda: (e := _entry(bus, "victim")) and e.state == "ready" and e.pid != old and e,
        timeout=30,
        every=0.01,
    )
    return time.perf_counter() - start, entry


def _rounds(tmp: Path, kills_per_system: int, systems: int) -> list[list[float]]:
    out = []
    for _ in range(systems):
        system = System(tmp, echo_service("victim"))
        times = []
        try:
            with system.client("bench") as bus:
                entry = wait_for(
                    lambda: (e := _entry(bus, "victim")) and e.state == "ready" and e, timeout=60
                )
                for _ in range(kills_per_system):
                    elapsed, entry = _kill_and_wait(bus, entry)
                    times.append(elapsed)
                    time.sleep(1.0)
        finally:
            system.stop()
        out.append(times)
    return out


def run() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        first = [t[0] for t in _rounds(Path(tmp), 1, ROUNDS)]  # a crash after a quiet time
        loop = _rounds(Path(tmp), ROUNDS, 1)[0]  # crashes one after the other
    rows = [
        ["first crash (fresh supervisor each round)", f"{statistics.median(first):.2f} s",
         f"{max(first):.2f} s", "≤ 2 s"],
        ["crash loop: kills 1 to 5 in a row", ", ".join(f"{t:.2f}" for t in loop) + " s",
         f"{max(loop):.2f} s", "backoff doubles by design"],
    ]  # fmt: skip
    return table(
        f"Supervisor: SIGKILL to restarted and ready ({ROUNDS} rounds, echo test service)",
        ["case", "median (first) or each (loop)", "max", "target"],
        rows,
    )


if __name__ == "__main__":
    print(run())
