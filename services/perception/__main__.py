"""``python -m services.perception``: faces, hands, pointing gestures and speakers."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common.bus import Bus
from common.service import run_service
from services.perception.node import PerceptionNode
from services.perception.speakers import Geometry


def declare(bus: Bus, args: argparse.Namespace) -> None:
    microphones = Geometry(spacing=args.mic_spacing, height=args.mic_height)
    PerceptionNode(bus, seed=args.seed, microphones=microphones, people=args.people)


def _metres(text: str) -> float:
    value = float(text)
    if not (0 < value < 10):
        raise argparse.ArgumentTypeError(f"{text}: a length in metres between 0 and 10")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.perception",
        description="Skin colour, hand tracking and pointing gestures (seed Fig. 2); "
        "speaker localisation.",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the recognisers (default 0)")
    parser.add_argument(
        "--mic-spacing", type=_metres, default=0.3, help="metres between the microphones (0.3)"
    )
    parser.add_argument(
        "--mic-height", type=_metres, default=1.2, help="metres, the microphones' height (1.2)"
    )
    parser.add_argument(
        "--people",
        type=Path,
        default=None,
        help="the file of the long-time person memory: who is known, and their measures "
        "(default: none, nobody is kept across runs)",
    )
    return run_service("perception", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
