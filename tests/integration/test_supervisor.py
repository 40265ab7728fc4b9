"""The supervisor on a real bus: readiness, restarts, giving up, clean shutdown."""

from __future__ import annotations

import os
import signal
import time

import psutil
import pytest

from common.bus import Bus
from common.messages.system import SystemState
from tests.conftest import echo_service, wait_for


def state_of(bus: Bus) -> dict[str, object]:
    replies = bus.query(bus.key("supervisor", "state"), None, SystemState, timeout=2.0)
    state = replies[0]
    assert isinstance(state, SystemState)
    return {entry.name: entry for entry in state.services}


def services_in(bus: Bus, state: str, *names: str) -> bool:
    try:
        entries = state_of(bus)
    except Exception:
        return False
    return all(getattr(entries.get(n), "state", None) == state for n in names)


def test_starts_services_in_order_and_reports_them_ready(start_system):
    system = start_system(echo_service("alpha") + echo_service("beta"))
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "ready", "alpha", "beta"), timeout=30)
        entries = state_of(bus)
        assert entries["supervisor"].state == "ready"
        assert entries["router"].pid == system.proc.pid
        assert entries["alpha"].started <= entries["beta"].started
        assert {"alpha", "beta", "supervisor"} <= bus.alive()
        for name in ("alpha", "beta"):
            assert psutil.Process(entries[name].pid).parent().pid == system.proc.pid


def test_a_service_runs_at_the_niceness_of_its_table(start_system):
    system = start_system(echo_service("alpha") + "nice = 7\n" + echo_service("beta"))
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "ready", "alpha", "beta"), timeout=30)
        entries = state_of(bus)
        base = psutil.Process(system.proc.pid).nice()
        alpha = psutil.Process(entries["alpha"].pid)
        assert "tests.services.echo" in " ".join(alpha.cmdline())  # nice(1) exec'd it
        assert {t.id: psutil.Process(t.id).nice() for t in alpha.threads()} == {
            t.id: base + 7 for t in alpha.threads()
        }
        assert psutil.Process(entries["beta"].pid).nice() == base


def test_a_killed_service_comes_back_and_the_state_says_so(start_system):
    system = start_system(echo_service("alpha"))
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "ready", "alpha"), timeout=30)
        old_pid = state_of(bus)["alpha"].pid
        os.kill(old_pid, signal.SIGKILL)

        def restarted():
            entry = state_of(bus)["alpha"]
            return entry if entry.state == "ready" and entry.pid != old_pid else None

        entry = wait_for(restarted, timeout=20)
        assert entry.restarts == 1
        assert entry.exit_code == -signal.SIGKILL
        assert entry.reason is None
        assert not psutil.pid_exists(old_pid) or psutil.Process(old_pid).status() == "zombie"


def test_a_service_that_keeps_crashing_fails_and_the_others_keep_running(start_system):
    system = start_system(
        echo_service("steady") + echo_service("crashy", "--crash-after", "0.2"),
        restart="max_restarts = 2\nwindow = 60.0\nbackoff_initial = 0.05\n",
    )
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "failed", "crashy"), timeout=60)
        entries = state_of(bus)
        assert entries["crashy"].restarts == 2
        assert "3 crashes" in entries["crashy"].reason
        assert entries["crashy"].pid is None
        assert entries["steady"].state == "ready"
        assert entries["steady"].restarts == 0
        time.sleep(0.5)
        assert state_of(bus)["steady"].state == "ready"


def test_a_service_that_crashes_on_start_does_not_block_the_ones_after_it(start_system):
    system = start_system(
        echo_service("broken", "--crash-on-start") + echo_service("after"),
        restart="max_restarts = 1\nbackoff_initial = 0.05\n",
    )
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "failed", "broken"), timeout=40)
        wait_for(lambda: services_in(bus, "ready", "after"), timeout=30)
        assert state_of(bus)["broken"].exit_code == 3


def test_shutdown_stops_every_process_and_leaves_none_behind(start_system):
    system = start_system(
        echo_service("alpha") + echo_service("stubborn", "--ignore-sigterm"),
        restart="stop_grace = 1.0\n",
    )
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "ready", "alpha", "stubborn"), timeout=30)
    children = psutil.Process(system.proc.pid).children(recursive=True)
    assert len(children) == 2
    assert system.stop() == 0
    _gone, alive = psutil.wait_procs(children, timeout=5)
    assert alive == []
    assert "all services stopped" in system.output()


def test_children_die_with_a_killed_supervisor(start_system):
    system = start_system(echo_service("alpha"))
    with system.client() as bus:
        wait_for(lambda: services_in(bus, "ready", "alpha"), timeout=30)
    children = psutil.Process(system.proc.pid).children(recursive=True)
    os.kill(system.proc.pid, signal.SIGKILL)
    system.proc.wait(5)
    _gone, alive = psutil.wait_procs(children, timeout=10)
    assert alive == []


@pytest.mark.parametrize("problem", ["missing-file", "bad-field"])
def test_a_bad_system_file_is_refused_with_a_reason(tmp_path, problem):
    import subprocess
    import sys

    from tests.conftest import ROOT

    path = tmp_path / "system.toml"
    if problem == "bad-field":
        path.write_text(
            '[restart]\nmax_restarts = -1\n[[service]]\nname = "x"\nmodule = "no.such"\n'
        )
    result = subprocess.run(
        [sys.executable, "-m", "services.supervisor", "--system", str(path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 2
    if problem == "bad-field":
        assert "restart.max_restarts" in result.stderr
        assert "found -1" in result.stderr
        assert "no.such" in result.stderr
    else:
        assert "cannot read" in result.stderr
