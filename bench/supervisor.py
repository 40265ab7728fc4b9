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


def run() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        system = System(Path(tmp), echo_service("victim"))
        times = []
        try:
            with system.client("bench") as bus:
                entry = wait_for(
                    lambda: (e := _entry(bus, "victim")) and e.state == "ready" and e, timeout=60
                )
                for _ in range(ROUNDS):
                    old = entry.pid
                    start = time.perf_counter()
                    os.kill(old, signal.SIGKILL)
                    entry = wait_for(
                        lambda o=old: (
                            (e := _entry(bus, "victim")) and e.state == "ready" and e.pid != o and e
                        ),
                        timeout=30,
                        every=0.01,
                    )
                    times.append(time.perf_counter() - start)
                    time.sleep(1.0)
        finally:
            system.stop()
    return table(
        f"Supervisor: SIGKILL to restarted and ready ({ROUNDS} rounds, echo test service)",
        ["median", "max", "target"],
        [[f"{statistics.median(times):.2f} s", f"{max(times):.2f} s", "≤ 2 s"]],
    )


if __name__ == "__main__":
    print(run())
