"""``python -m services.perception``: faces, hands and pointing gestures."""

from __future__ import annotations

import argparse
import sys

from common.bus import Bus
from common.service import run_service
from services.perception.node import PerceptionNode


def declare(bus: Bus, args: argparse.Namespace) -> None:
    PerceptionNode(bus, seed=args.seed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.perception",
        description="Skin colour, hand tracking and pointing gestures (seed Fig. 2).",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the recognisers (default 0)")
    return run_service("perception", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
