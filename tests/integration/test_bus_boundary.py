"""What a service does with input from outside: refuse it, say why, keep serving."""

from __future__ import annotations

import time

import pytest

from common.bus import Bus
from common.errors import BusTimeout, RemoteError
from common.messages import decode, encode
from common.messages.dialog import Reply, Utterance
from common.messages.error import Error
from tests.conftest import ROOT, echo_service, spinning, wait_for

VALID = Utterance(stamp=1.0, source="tester", id="u-1", text="This is my blue cup")

INVALID = ROOT / "schemas" / "examples" / "invalid" / "dialog"
BAD_INPUTS = {
    "malformed": (b"<dialog:Utterance xmlns:dialog='urn:hri:dialog:1'><text>", "malformed"),
    "schema-invalid": (encode(VALID).replace(b' id="u-1"', b""), "invalid"),
    "oversized": (encode(VALID).replace(b"blue cup", b"x" * 70_000), "oversized"),
    "billion-laughs": ((INVALID / "billion-laughs.xml").read_bytes(), "hostile"),
    "external-entity": ((INVALID / "external-entity.xml").read_bytes(), "hostile"),
    "xinclude": ((INVALID / "xinclude.xml").read_bytes(), "hostile"),
    "processing-instruction": ((INVALID / "processing-instruction.xml").read_bytes(), "hostile"),
    "wrong-type": (
        encode(Reply(stamp=1, source="x", corr="c", act="inform", text="hi")),
        "unexpected",
    ),
}


def collect(bus: Bus, key: str, kind) -> list:
    """Subscribe ``key`` and return the list its documents are appended to."""
    items: list = []
    bus.subscribe(key, kind, items.append, stream=False)
    return items


@pytest.fixture(scope="module")
def echo_system(tmp_path_factory):
    from tests.conftest import System

    system = System(tmp_path_factory.mktemp("boundary"), echo_service("echo"))
    probe = system.client("probe")
    wait_for(lambda: "echo" in probe.alive(), timeout=30)
    yield system, probe
    probe.close()
    system.stop()


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_refused_input_gives_an_error_document_and_the_service_goes_on(echo_system, case):
    system, _ = echo_system
    payload, code = BAD_INPUTS[case]
    with system.client("sender") as bus:
        errors = collect(bus, bus.key("echo", "error"), Error)
        replies = collect(bus, bus.key("echo", "out"), Reply)
        inbox = bus.publisher(bus.key("echo", "in"), stream=False)
        assert inbox.wait_for_subscribers(5)
        with spinning(bus):
            inbox.put_bytes(payload)
            wait_for(lambda: errors, timeout=10)
            # ... and a valid utterance right after is still answered
            inbox.put(Utterance(stamp=2.0, id=f"after-{case}", text="still there?"))
            wait_for(lambda: any(r.corr == f"after-{case}" for r in replies), timeout=10)
            time.sleep(0.2)
        assert len(errors) == 1
        error = errors[0]
        assert error.code == code
        assert error.key == bus.key("echo", "in")
        assert error.source == "echo"
        assert error.reason
    assert "echo" in echo_system[1].alive()


def test_error_excerpt_is_printable_even_for_binary_garbage(echo_system):
    system, _ = echo_system
    with system.client("garbage") as bus:
        errors = collect(bus, bus.key("echo", "error"), Error)
        inbox = bus.publisher(bus.key("echo", "in"), stream=False)
        assert inbox.wait_for_subscribers(5)
        with spinning(bus):
            inbox.put_bytes(bytes(range(256)))
            wait_for(lambda: errors, timeout=10)
        assert errors[0].code == "malformed"
        assert "\x00" not in errors[0].excerpt


def test_request_reply_and_its_refusals(echo_system):
    _system, probe = echo_system
    answers = probe.query(probe.key("echo", "ask"), VALID, Reply, timeout=5)
    assert [a.text for a in answers] == ["This is my blue cup"]
    assert answers[0].corr == VALID.id
    bad = Reply(stamp=1, source="x", corr="c", act="inform", text="not a question")
    with pytest.raises(RemoteError, match="unexpected"):
        probe.query(probe.key("echo", "ask"), bad, Reply, timeout=5)
    with pytest.raises(BusTimeout, match="no service answers"):
        probe.query(probe.key("nobody", "ask"), VALID, Reply, timeout=2)


def test_documents_keep_their_header_across_the_bus(echo_system):
    system, _ = echo_system
    with system.client("header") as bus:
        replies = collect(bus, bus.key("echo", "out"), Reply)
        inbox = bus.publisher(bus.key("echo", "in"), stream=False)
        assert inbox.wait_for_subscribers(5)
        with spinning(bus):
            for i in range(3):
                inbox.put(Utterance(stamp=10.0 + i, id=f"h-{i}", text=f"number {i}"))
            wait_for(lambda: len([r for r in replies if r.corr.startswith("h-")]) == 3)
        mine = [r for r in replies if r.corr.startswith("h-")]
        assert [r.stamp for r in mine] == [10.0, 11.0, 12.0]
        assert [r.seq for r in mine] == sorted(r.seq for r in mine)
        assert all(decode(encode(r)) == r for r in mine)
