"""The ``hri`` command against a running system, as a user types it."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import pytest

from tests.conftest import ROOT, System, echo_service, free_port, wait_for

HRI = str(Path(sys.executable).parent / "hri")
EXAMPLES = ROOT / "schemas" / "examples"


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    # a stand-in "dialog" (the echo test service) answers utterances on dialog/reply
    system = System(
        tmp_path_factory.mktemp("cli"),
        echo_service("dialog", "--in-topic", "utterance", "--out-topic", "reply"),
    )
    with system.client("probe") as bus:
        wait_for(lambda: "dialog" in bus.alive(), timeout=30)
    yield system
    system.stop()


def hri(system: System | None, *args: str, timeout: float = 30, stdin: bytes | None = None):
    where = ["--connect", system.endpoint, "--robot", system.robot] if system else []
    return subprocess.run(
        [HRI, *where, *args], capture_output=True, timeout=timeout, input=stdin, cwd=ROOT
    )


def test_status_shows_supervisor_router_and_services(system):
    result = hri(system, "status")
    assert result.returncode == 0, result.stderr
    out = result.stdout.decode()
    lines = out.splitlines()
    assert lines[1].split()[:5] == ["SERVICE", "STATE", "PID", "RESTARTS", "UPTIME"]
    rows = {line.split()[0]: line.split() for line in lines[2:]}
    assert rows["supervisor"][1] == "ready"
    assert rows["router"][1] == "ready"
    assert f"listening on {system.endpoint}" in out
    assert rows["dialog"][1] == "ready"
    assert rows["dialog"][2] != "-"


def test_say_prints_the_reply(system):
    result = hri(system, "say", "This is my blue cup", "--user", "Anna")
    assert result.returncode == 0, result.stderr
    assert result.stdout.decode().strip() == "This is my blue cup"


def test_pub_validates_then_sends_and_echo_prints_it(system):
    received: list[subprocess.CompletedProcess] = []
    echo = threading.Thread(
        target=lambda: received.append(
            hri(
                system,
                "echo",
                "dialog/reply",
                "--count",
                "1",
                "--timeout",
                "20",
                "--xpath",
                "//text",
            )
        )
    )
    echo.start()
    with system.client("watcher") as bus:
        wait_for(lambda: _subscribed(bus, "dialog/reply"), timeout=20)
    result = hri(
        system, "pub", "dialog/utterance", str(EXAMPLES / "valid" / "dialog" / "utterance.xml")
    )
    assert result.returncode == 0, result.stderr
    assert b"sent 1 Utterance" in result.stderr
    echo.join(30)
    assert received[0].returncode == 0, received[0].stderr
    assert received[0].stdout.decode().splitlines()[0] == "<text>This is my blue cup</text>"


def _subscribed(bus, name: str) -> bool:
    # the echo subscriber is declared once a publisher on its key sees a match
    pub = bus.publisher(bus.key(*name.split("/")), stream=False)
    return pub.wait_for_subscribers(0.2)


def test_pub_refuses_an_invalid_document_and_sends_nothing(system):
    bad = EXAMPLES / "invalid" / "dialog" / "missing-id.xml"
    result = hri(system, "pub", "dialog/utterance", str(bad))
    assert result.returncode == 1
    assert b"refused, not sent" in result.stderr
    assert b"'id' is required" in result.stderr


def test_pub_reads_standard_input(system):
    data = (EXAMPLES / "valid" / "dialog" / "utterance.xml").read_bytes()
    result = hri(system, "pub", "dialog/utterance", "-", stdin=data)
    assert result.returncode == 0, result.stderr


def test_hz_and_list_see_the_state_stream(system):
    hz = hri(system, "hz", "supervisor/state", "--count", "2")
    assert hz.returncode == 0, hz.stderr
    assert b"average rate:" in hz.stdout
    listed = hri(system, "list", "--duration", "1.5")
    assert listed.returncode == 0, listed.stderr
    line = next(row for row in listed.stdout.decode().splitlines() if "SystemState" in row)
    assert f"hri/{system.robot}/supervisor/state" in line
    assert "SystemState" in line


def test_echo_with_a_bad_xpath_is_a_clear_error(system):
    result = hri(system, "echo", "dialog/reply", "--xpath", "//[", "--timeout", "1")
    assert result.returncode == 1
    assert b"--xpath" in result.stderr


def test_say_without_a_dialog_service_says_so(tmp_path):
    bare = System(tmp_path, "")
    try:
        wait_for(lambda: hri(bare, "status").returncode == 0, timeout=30)
        result = hri(bare, "say", "hello")
        assert result.returncode == 1
        assert b"no dialog service is running" in result.stderr
    finally:
        bare.stop()


def test_no_router_is_a_clear_error():
    result = subprocess.run(
        [HRI, "--connect", f"tcp/127.0.0.1:{free_port()}", "status"],
        capture_output=True,
        timeout=30,
    )
    assert result.returncode == 1
    assert b"is the system running?" in result.stderr


def test_usage_errors_exit_2():
    result = subprocess.run([HRI, "hz"], capture_output=True, timeout=30)
    assert result.returncode == 2
    result = subprocess.run(
        [HRI, "--connect", "nonsense", "status"], capture_output=True, timeout=30
    )
    assert result.returncode == 2
    assert b"not a Zenoh endpoint" in result.stderr
