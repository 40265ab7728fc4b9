"""``python -m tests.services.echo``: see the package docstring."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

from common.bus import Bus
from common.messages import Message
from common.messages.dialog import Reply, Utterance
from common.service import run_service


def declare(bus: Bus, args: argparse.Namespace) -> None:
    if args.crash_on_start:
        sys.exit(3)
    if args.ignore_sigterm:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    out = bus.publisher(bus.own(args.out_topic), stream=False)

    def answer(message: Message | None) -> Reply:
        if not isinstance(message, Utterance):
            raise TypeError("echo answers utterances only")
        return Reply(stamp=message.stamp, corr=message.id, act="inform", text=message.text)

    def on_utterance(message: Message) -> None:
        out.put(answer(message))

    bus.subscribe(bus.own(args.in_topic), Utterance, on_utterance, stream=False)
    bus.queryable(bus.own("ask"), Utterance, answer)
    if args.crash_after is not None:
        deadline = time.monotonic() + args.crash_after

        def maybe_crash() -> None:
            if time.monotonic() >= deadline:
                os._exit(3)

        bus.every(0.05, maybe_crash)


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.services.echo")
    parser.add_argument("--name", default="echo")
    parser.add_argument("--in-topic", default="in")
    parser.add_argument("--out-topic", default="out")
    parser.add_argument("--crash-on-start", action="store_true")
    parser.add_argument("--crash-after", type=float)
    parser.add_argument("--ignore-sigterm", action="store_true")
    known, _ = parser.parse_known_args()
    return run_service(known.name, declare, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
