"""``python -m services.activity``: the activities of the people the body tracker sees."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from common.bus import Bus
from common.service import run_service
from services.activity import models
from services.activity.node import ActivityNode


def declare(bus: Bus, args: argparse.Namespace) -> None:
    recognizer, _ = models.load(args.model)
    ActivityNode(bus, recognizer, bodies=args.bodies)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.activity",
        description="Activity recognition: one network per activity over features of the "
        "body model's motion.",
    )
    parser.add_argument(
        "--model",
        type=Path,
        default=models.DEFAULT_MODEL,
        help="trained recogniser (default: deploy/models/activity.npz, built by 'make models')",
    )
    parser.add_argument(
        "--bodies",
        choices=("fusion", "truth"),
        default="fusion",
        help="where the body models come from: the fusion service's tracking (default) or "
        "the simulated world's ground truth (sensors/truth/body: for evaluations)",
    )
    return run_service("activity", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
