"""``hri record``, ``hri play``, ``hri bag info``: recordings of the bus (``common.recording``).

These commands check their file argument before they connect, and open the
bus themselves when they need it (``bag info`` does not).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import zenoh

from common.bus import Bus, Publisher, Received, key, resolve
from common.cli import EXIT_FAIL, EXIT_INTERRUPTED, EXIT_OK, CliError, _err, _open, _out, _spin_for
from common.errors import BusError, RecordingError
from common.messages import encode
from common.messages.system import SystemState
from common.recording import (
    PlayOptions,
    Recorder,
    Recording,
    RecordingInfo,
    info,
    play,
    schedule,
)
from common.service import bus_config

#: How long ``hri record`` waits for a supervisor's SystemState (s).
STATE_TIMEOUT = 1.0
#: Keys below the robot that carry commands and their results: reliable, never dropped.
COMMAND_KEYS = ("dialog", "oas", "scene_model", "supervisor/command")


def is_stream(key_below: str) -> bool:
    """Whether a recorded key is played as a stream (best effort) rather than as a command."""
    return not any(key_below == k or key_below.startswith(f"{k}/") for k in COMMAND_KEYS)


def add_parsers(sub: Any) -> None:
    """Add ``record``, ``play`` and ``bag`` to the ``hri`` parser."""
    p = sub.add_parser("record", help="record documents from the bus into an MCAP file")
    p.add_argument("file", help="the recording to create (never overwritten)")
    p.add_argument(
        "keys", nargs="*", metavar="KEY", help="key expressions (default: every key of the robot)"
    )
    p.add_argument("--duration", type=float, help="stop after this long (s)")
    p.add_argument("--count", "-n", type=int, default=0, help="stop after N documents")
    p.set_defaults(standalone=cmd_record)

    p = sub.add_parser("play", help="publish a recording with its recorded timing")
    p.add_argument("file")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    speed.add_argument("--fast", action="store_true", help="as fast as possible")
    speed.add_argument("--step", action="store_true", help="wait for Enter before each document")
    p.add_argument(
        "--loop",
        nargs="?",
        type=int,
        const=0,
        default=1,
        metavar="N",
        help="N times; no N: forever",
    )
    p.add_argument("--start", type=float, default=0.0, help="skip this much of the start (s)")
    p.add_argument("--duration", type=float, help="play this much of the recording (s)")
    p.add_argument(
        "--keys",
        nargs="+",
        default=[],
        metavar="PATTERN",
        help="only keys matching, e.g. sensors/*",
    )
    p.set_defaults(standalone=cmd_play)

    p = sub.add_parser("bag", help="inspect recordings")
    bag = p.add_subparsers(dest="bag_command", required=True, metavar="COMMAND")
    p = bag.add_parser("info", help="keys, types, counts, rates, schemas and damage of a recording")
    p.add_argument("file")
    p.set_defaults(standalone=cmd_info)


# -- record ------------------------------------------------------------------------------


def cmd_record(args: argparse.Namespace, stop: threading.Event) -> int:
    """Record documents as they arrive: log time when handled, publish time their stamp.

    Liveliness tokens are no samples, so they are not recorded; nor are invalid
    documents (counted and reported at the end).
    """
    path = Path(args.file)
    if path.exists():
        raise CliError(f"{path} exists; a recording is never overwritten")
    if not path.parent.is_dir():
        raise CliError(f"cannot write {path}: {path.parent} is not a directory")
    patterns = _record_patterns(bus_config(args).robot, args.keys)
    bus = _open(args)
    try:
        state = _system_state(bus)
        return _record(bus, path, patterns, state, args, stop)
    finally:
        bus.close()


def _record_patterns(robot: str, keys: Sequence[str]) -> list[str]:
    patterns = [resolve(robot, k) for k in keys] or [key(robot, "**")]
    for pattern in patterns:
        if not pattern.startswith(f"hri/{robot}/"):
            raise CliError(f"{pattern} is not a key of robot {robot}")
    for i, a in enumerate(patterns):
        for b in patterns[i + 1 :]:
            if zenoh.KeyExpr(a).intersects(zenoh.KeyExpr(b)):
                raise CliError(f"{a} and {b} overlap: their documents would be recorded twice")
    return patterns


def _system_state(bus: Bus) -> bytes | None:
    where = bus.key("supervisor", "state")
    try:
        replies = bus.query(where, None, SystemState, timeout=STATE_TIMEOUT)
    except BusError as exc:
        _err(f"recording without the system state: {exc}")
        return None
    _err(f"storing the system state from {where}")
    return encode(replies[0])


def _record(
    bus: Bus,
    path: Path,
    patterns: list[str],
    state: bytes | None,
    args: argparse.Namespace,
    stop: threading.Event,
) -> int:
    refused: collections.Counter[str] = collections.Counter()
    began = time.monotonic()
    with Recorder(path, bus.robot, state) as recorder, _ctrl_c_sets(stop) as interrupted:

        def on_sample(received: Received) -> None:
            if received.message is None:
                refused[received.key] += 1
                return
            stamp_ns = round(received.message.stamp * 1e9)
            recorder.write(
                received.key, received.payload, time.time_ns(), stamp_ns, type(received.message)
            )
            if args.count and recorder.counts.total() >= args.count:
                stop.set()

        for pattern in patterns:
            bus.subscribe(pattern, None, on_sample, stream=False, capacity=100_000, raw=True)
        _err(f"recording {', '.join(patterns)} to {path}; Ctrl-C stops")
        _spin_for(bus, stop, args.duration)
    counts = recorder.counts
    _out(f"recorded {counts.total()} documents in {time.monotonic() - began:.1f} s to {path}")
    for key_below in sorted(counts):
        _out(f"  {key_below}  {counts[key_below]}")
    for key_expr, count in sorted(refused.items()):
        _err(f"{count} invalid documents on {key_expr} were not recorded")
    return EXIT_INTERRUPTED if interrupted.is_set() else EXIT_OK


@contextlib.contextmanager
def _ctrl_c_sets(stop: threading.Event) -> Iterator[threading.Event]:
    """Within the block Ctrl-C sets ``stop`` rather than raising, so no write is cut in half.

    Yields an event telling whether Ctrl-C was pressed.
    """
    interrupted = threading.Event()
    if threading.current_thread() is not threading.main_thread():  # no signals there
        yield interrupted
        return

    def on_sigint(_signum: int, _frame: object) -> None:
        interrupted.set()
        stop.set()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield interrupted
    finally:
        signal.signal(signal.SIGINT, previous)


# -- play --------------------------------------------------------------------------------


class _BusPublish:
    """``publish(key, data)`` onto ``hri/<robot>/<key>``, one publisher per key, counting."""

    def __init__(self, bus: Bus) -> None:
        self._bus = bus
        self._publishers: dict[str, Publisher] = {}
        self.sent = 0

    def __call__(self, key_below: str, data: bytes) -> None:
        publisher = self._publishers.get(key_below)
        if publisher is None:
            publisher = self._bus.publisher(
                self._bus.key(*key_below.split("/")), stream=is_stream(key_below)
            )
            self._publishers[key_below] = publisher
        publisher.put_bytes(data)
        self.sent += 1


def cmd_play(args: argparse.Namespace, stop: threading.Event) -> int:
    recording = _recording(args.file)
    below = f"hri/{bus_config(args).robot}/"
    options = PlayOptions(
        rate=None if args.fast or args.step else args.rate,
        start=args.start,
        duration=args.duration,
        keys=tuple(p.removeprefix(below) for p in args.keys),
        loops=args.loop or None,
    )
    bus = _open(args)
    try:
        publish = _BusPublish(bus)
        try:
            if args.step:
                _play_stepped(recording, options, publish, stop)
            else:
                play(recording, options, publish, stop)
        except RecordingError as exc:
            _err(f"played {publish.sent} documents, then stopped: {exc}")
            return EXIT_FAIL
        _err(f"played {publish.sent} documents from {recording.path} onto {bus.key()}")
        return EXIT_OK
    finally:
        bus.close()


def _play_stepped(
    recording: Recording, options: PlayOptions, publish: _BusPublish, stop: threading.Event
) -> None:
    for item in schedule(recording, options):
        prompt = f"{item.key} ({len(item.data):,} bytes) [Enter: send, Ctrl-D: stop] "
        print(prompt, end="", file=sys.stderr, flush=True)
        if stop.is_set() or not sys.stdin.readline():
            print(file=sys.stderr)
            return
        publish(item.key, item.data)


# -- bag info ----------------------------------------------------------------------------


def cmd_info(args: argparse.Namespace, _stop: threading.Event) -> int:
    with _reading(args.file):
        summary = info(args.file)
    _out(format_info(summary))
    if summary.damage is not None:
        _err(str(summary.damage))
        return EXIT_FAIL
    return EXIT_OK


def _time(ns: int | None) -> str:
    if ns is None:
        return "-"
    return datetime.fromtimestamp(ns / 1e9, UTC).isoformat(timespec="milliseconds")


def format_info(summary: RecordingInfo) -> str:
    """The ``hri bag info`` text of a recording."""
    damage = "none"
    if summary.damage is not None:
        damage = f"at byte {summary.damage.offset}: {summary.damage.reason} (the rest is before it)"
    fields = [
        ("file", f"{summary.path} ({summary.size:,} bytes)"),
        ("robot", summary.robot),
        ("created", summary.created),
        ("start", _time(summary.start_ns)),
        ("end", _time(summary.end_ns)),
        ("duration", f"{summary.duration:.3f} s"),
        ("messages", str(summary.message_count)),
        ("system state", "stored" if summary.has_system_state else "not stored"),
        ("damage", damage),
        ("schemas", ", ".join(summary.schemas) or "-"),
        ("attachments", ", ".join(summary.attachments) or "-"),
    ]
    width = max(len(name) for name, _ in fields)
    lines = [f"{name.ljust(width)}  {value}" for name, value in fields]
    rows = [["KEY", "TYPE", "COUNT", "RATE"]]
    for entry in summary.keys:
        rate = f"{entry.rate:.1f} Hz" if entry.rate is not None else "-"
        rows.append([entry.key, entry.type_name, str(entry.count), rate])
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    table = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    return "\n".join([*lines, "", *table])


# -- files -------------------------------------------------------------------------------


@contextlib.contextmanager
def _reading(file: str) -> Iterator[None]:
    """Turn the errors of opening a recording into what the user reads."""
    try:
        yield
    except OSError as exc:
        raise CliError(f"cannot read {file}: {exc.strerror}") from None
    except RecordingError as exc:
        raise CliError(str(exc)) from None


def _recording(file: str) -> Recording:
    with _reading(file):
        return Recording(file)
