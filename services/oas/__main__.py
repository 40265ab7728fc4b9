"""``python -m services.oas``: the Object Attention System."""

from __future__ import annotations

import argparse
import sys

from common.bus import Bus
from common.service import run_service
from services.oas.node import OasNode, Settings


def declare(bus: Bus, args: argparse.Namespace) -> None:
    OasNode(bus, Settings(gesture_wait=args.gesture_wait))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.oas", description="The Object Attention System (seed Fig. 5)."
    )
    parser.add_argument(
        "--gesture-wait",
        type=float,
        default=Settings.gesture_wait,
        metavar="S",
        help="sensor seconds to wait for an announced pointing gesture "
        f"(default {Settings.gesture_wait:g})",
    )
    return run_service("oas", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
