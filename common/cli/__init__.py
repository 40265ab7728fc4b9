"""``hri``: the command line of the system, in the manner of ``ros2 topic``.

Exit codes: 0 success; 1 the command could not do its job (no router, no
supervisor, no reply, a refused document); 2 bad usage; 130 interrupted.
Keys may be given in full (``hri/biron/dialog/reply``) or below the robot
(``dialog/reply``).
"""

from __future__ import annotations

import argparse
import itertools
import logging
import statistics
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from lxml import etree

from common.bus import Bus, Received, resolve
from common.errors import BusError, BusTimeout, ConfigError, HriError, Rejected, RemoteError
from common.messages import decode, prefixes
from common.messages.dialog import Reply, Utterance
from common.messages.system import SystemState
from common.service import add_bus_arguments, bus_config
from common.xml import parse, pretty

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class CliError(HriError):
    """A command failed; the message is what the user reads."""


def _out(text: str = "") -> None:
    print(text, flush=True)


def _err(text: str) -> None:
    print(f"hri: {text}", file=sys.stderr, flush=True)


def _open(args: argparse.Namespace) -> Bus:
    """Connect; with ``--wait`` (status), keep trying while the router comes up."""
    config = bus_config(args)
    deadline = time.monotonic() + getattr(args, "wait", 0.0)
    while True:
        try:
            return Bus(config, "cli")
        except BusError as exc:
            if time.monotonic() >= deadline:
                raise CliError(
                    f"{exc}\nhri: is the system running? Start it with 'make up'."
                ) from None
            time.sleep(0.2)


# -- status ----------------------------------------------------------------------


def _duration(seconds: float) -> str:
    seconds = max(seconds, 0.0)
    if seconds < 60:
        return f"{seconds:.1f}s"
    minutes, secs = divmod(int(seconds), 60)
    if minutes < 60:
        return f"{minutes}m{secs:02d}s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m"


def format_state(states: list[SystemState]) -> str:
    """The ``hri status`` table of one or more supervisors' states."""
    header = ["SERVICE", "STATE", "PID", "RESTARTS", "UPTIME", "NOTE"]
    several = len(states) > 1
    if several:
        header.insert(0, "HOST")
    rows = [header]
    for state in sorted(states, key=lambda s: s.host):
        for entry in state.services:
            note = entry.reason or ""
            if entry.name == "router" and state.router:
                note = f"listening on {state.router}"
            row = [
                entry.name,
                entry.state,
                str(entry.pid) if entry.pid else "-",
                str(entry.restarts),
                _duration(state.stamp - entry.started) if entry.started else "-",
                note,
            ]
            rows.append([state.host, *row] if several else row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    title = ", ".join(f"{s.robot}@{s.host} ({s.phase})" for s in states)
    return f"system {title}\n" + "\n".join(lines)


def cmd_status(args: argparse.Namespace, bus: Bus, _stop: threading.Event) -> int:
    deadline = time.monotonic() + args.wait
    while True:
        try:
            replies = bus.query(
                bus.key("supervisor", "state"), None, SystemState, timeout=args.timeout
            )
            break
        except BusTimeout:
            if time.monotonic() >= deadline:
                raise CliError(
                    f"no supervisor answers on {bus.key('supervisor', 'state')}; "
                    "start the system with 'make up'"
                ) from None
            time.sleep(0.2)
    _out(format_state([r for r in replies if isinstance(r, SystemState)]))
    return EXIT_OK


# -- list, echo, hz ----------------------------------------------------------------


def _type_of(received: Received) -> str:
    if received.message is not None:
        return received.message.type_name()
    return f"refused ({received.error.code if received.error else '?'})"


def cmd_list(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    seen: dict[str, list[float | str | int]] = {}  # key -> [first, last, count, type]

    def on_sample(received: Received) -> None:
        now = time.monotonic()
        entry = seen.setdefault(received.key, [now, now, 0, _type_of(received)])
        entry[1] = now
        entry[2] = int(entry[2]) + 1

    bus.subscribe(bus.key("**"), None, on_sample, stream=False, capacity=100_000, raw=True)
    _spin_for(bus, stop, args.duration)
    if not seen:
        _err(f"no messages on {bus.key('**')} within {args.duration:g} s")
        return EXIT_OK
    rows = [["KEY", "TYPE", "COUNT", "RATE"]]
    for name in sorted(seen):
        first, last, count, kind = seen[name]
        span = float(last) - float(first)
        rate = f"{(int(count) - 1) / span:.1f} Hz" if int(count) > 1 and span > 0 else "-"
        rows.append([name, str(kind), str(count), rate])
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for row in rows:
        _out("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
    return EXIT_OK


def _xpath_output(root: etree._Element, xpath: etree.XPath) -> list[str]:
    result = xpath(root)
    if isinstance(result, bool):
        return [pretty(root)] if result else []
    if isinstance(result, float | str):
        return [str(result)]
    out = []
    for item in result:
        if isinstance(item, etree._Element):
            out.append(pretty(item))
        else:
            out.append(str(item))
    return out


def cmd_echo(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    xpath = None
    if args.xpath:
        try:
            xpath = etree.XPath(args.xpath, namespaces=prefixes())
        except etree.XPathSyntaxError as exc:
            raise CliError(f"--xpath {args.xpath!r}: {exc}") from None
    shown = 0

    def on_sample(received: Received) -> None:
        nonlocal shown
        if received.error is not None:
            _err(f"{received.key}: refused ({received.error.code}): {received.error.reason}")
            return
        root = parse(received.payload)
        lines = _xpath_output(root, xpath) if xpath is not None else [pretty(root)]
        if not lines:
            return
        if args.keys:
            _out(f"# {received.key}")
        for line in lines:
            _out(line.rstrip())
        _out("---")
        shown += 1
        if args.count and shown >= args.count:
            stop.set()

    bus.subscribe(resolve(bus.robot, args.key), None, on_sample, stream=False, raw=True)
    _spin_for(bus, stop, args.timeout)
    if args.count and shown < args.count and not stop.is_set():
        raise CliError(f"{shown} of {args.count} messages on {args.key} within {args.timeout:g} s")
    return EXIT_OK


def cmd_hz(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    arrivals: list[float] = []
    reports = 0

    def on_sample(_received: Received) -> None:
        arrivals.append(time.monotonic())
        del arrivals[: -args.window - 1]

    def report() -> None:
        nonlocal reports
        if len(arrivals) < 2:
            _out(f"no new messages on {args.key}")
            return
        gaps = [b - a for a, b in itertools.pairwise(arrivals)]
        mean = statistics.fmean(gaps)
        std = statistics.pstdev(gaps)
        _out(
            f"average rate: {1 / mean:.3f}\n"
            f"\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s std dev: {std:.5f}s window: {len(gaps)}"
        )
        reports += 1
        if args.count and reports >= args.count:
            stop.set()

    bus.subscribe(resolve(bus.robot, args.key), None, on_sample, stream=False, raw=True)
    bus.every(1.0, report)
    _spin_for(bus, stop, args.duration)
    return EXIT_OK


def _spin_for(bus: Bus, stop: threading.Event, seconds: float | None) -> None:
    deadline = None if seconds is None else time.monotonic() + seconds
    while not stop.is_set():
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            return
        bus.spin_once(0.1 if left is None else min(0.1, left))


# -- pub, say ------------------------------------------------------------------------


def _read_document(path: str) -> bytes:
    if path == "-":
        return sys.stdin.buffer.read()
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror}") from None


def cmd_pub(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    payload = _read_document(args.file)
    try:
        message = decode(payload)
    except Rejected as exc:
        raise CliError(f"{args.file}: refused, not sent: {exc}") from None
    key_expr = resolve(bus.robot, args.key)
    publisher = bus.publisher(key_expr, stream=args.stream)
    if not publisher.wait_for_subscribers(1.0):
        _err(f"warning: nobody subscribes to {key_expr} yet")
    sent = 0
    while not stop.is_set():
        publisher.put_bytes(payload)
        sent += 1
        if args.rate is None or (args.count and sent >= args.count):
            break
        stop.wait(1.0 / args.rate)
    _err(f"sent {sent} {message.type_name()} to {key_expr}")
    return EXIT_OK


def cmd_say(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    if "dialog" not in bus.alive():
        raise CliError(
            f"no dialog service is running (no liveliness token on {bus.key('alive', 'dialog')}); "
            "start the system with 'make up'"
        )
    utterance = Utterance(stamp=time.time(), id=bus.request_id(), user=args.user, text=args.text)
    answers: list[Reply] = []

    def on_reply(reply: Reply) -> None:
        if reply.corr == utterance.id:
            answers.append(reply)
            stop.set()

    bus.subscribe(bus.key("dialog", "reply"), Reply, on_reply, stream=False)
    publisher = bus.publisher(bus.key("dialog", "utterance"), stream=False)
    publisher.wait_for_subscribers(1.0)
    publisher.put(utterance)
    _spin_for(bus, stop, args.timeout)
    if not answers:
        raise CliError(f"no reply from the dialog service within {args.timeout:g} s")
    for reply in answers:
        _out(reply.text)
    return EXIT_OK


# -- main ----------------------------------------------------------------------------


Command = Callable[[argparse.Namespace, Bus, threading.Event], int]
#: A command that checks its arguments, then opens the bus itself if it needs one.
Standalone = Callable[[argparse.Namespace, threading.Event], int]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hri", description="Inspect and talk to the HRI system on the bus."
    )
    add_bus_arguments(parser)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("status", help="the supervisor's table of services")
    p.add_argument("--wait", type=float, default=0.0, help="retry this long for a supervisor (s)")
    p.add_argument("--timeout", type=float, default=2.0, help="reply timeout (s)")
    p.set_defaults(run=cmd_status)

    p = sub.add_parser("list", help="keys seen on the bus, with message type and rate")
    p.add_argument("--duration", type=float, default=2.0, help="how long to listen (s)")
    p.set_defaults(run=cmd_list)

    p = sub.add_parser("echo", help="print the documents arriving on a key")
    p.add_argument("key", help="key expression, e.g. dialog/reply or 'hri/biron/**'")
    p.add_argument("--xpath", help="print only what this XPath selects (prefixes: family names)")
    p.add_argument("--count", "-n", type=int, default=0, help="stop after N documents")
    p.add_argument("--timeout", type=float, default=None, help="stop after this long (s)")
    p.add_argument("--keys", action="store_true", help="print each document's key")
    p.set_defaults(run=cmd_echo)

    p = sub.add_parser("hz", help="rate of the documents arriving on a key")
    p.add_argument("key")
    p.add_argument("--window", type=int, default=100, help="intervals to average over")
    p.add_argument("--count", "-n", type=int, default=0, help="stop after N reports")
    p.add_argument("--duration", type=float, default=None, help="stop after this long (s)")
    p.set_defaults(run=cmd_hz)

    p = sub.add_parser("pub", help="validate a document and publish it")
    p.add_argument("key")
    p.add_argument("file", help="XML file, or - for standard input")
    p.add_argument("--rate", type=float, help="repeat at this rate (Hz)")
    p.add_argument("--count", "-n", type=int, default=0, help="with --rate: stop after N")
    p.add_argument("--stream", action="store_true", help="best-effort, as a sensor stream")
    p.set_defaults(run=cmd_pub)

    p = sub.add_parser("say", help="say something to the robot and print its answer")
    p.add_argument("text")
    p.add_argument("--user", help="who speaks (a name)")
    p.add_argument("--timeout", type=float, default=10.0, help="wait this long for a reply (s)")
    p.set_defaults(run=cmd_say)

    from common.cli import bag, snapshot  # after CliError and friends exist: they use them

    snapshot.add_parser(sub)
    bag.add_parsers(sub)
    # The application's own commands; each imports its service's code only when it runs.
    from services.activity import cli as activity

    activity.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level if args.log_level != "INFO" else "WARNING")
    for name in ("rate", "duration", "timeout", "wait"):
        value = getattr(args, name, None)
        if value is not None and value < 0:
            parser.error(f"--{name} must not be negative, found {value}")
    stop = threading.Event()
    run: Standalone = getattr(args, "standalone", None) or _with_bus(args.run)
    try:
        return run(args, stop)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except ConfigError as exc:
        _err(str(exc))
        return EXIT_USAGE
    except (CliError, BusError, RemoteError, Rejected) as exc:
        _err(str(exc))
        return EXIT_FAIL


def _with_bus(command: Command) -> Standalone:
    """``command`` on a bus opened for it and closed after it."""

    def run(args: argparse.Namespace, stop: threading.Event) -> int:
        bus = _open(args)
        try:
            return command(args, bus, stop)
        finally:
            bus.close()

    return run
