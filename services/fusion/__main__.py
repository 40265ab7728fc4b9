"""``python -m services.fusion``: the body model from the ToF cloud and the 2D cues."""

from __future__ import annotations

import argparse
import sys

from common.bus import Bus
from common.service import run_service
from services.fusion.node import FusionNode


def declare(bus: Bus, args: argparse.Namespace) -> None:
    FusionNode(bus, cues=args.cues)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.fusion",
        description="VooDoo: ICP fusion of 3D points and 2D rays into the body model.",
    )
    parser.add_argument(
        "--cues",
        choices=("perception", "truth", "none"),
        default="perception",
        help="where the face and hand cues come from: perception's detections (default), "
        "the simulated world's ground truth (sensors/truth/*: for evaluations), or none "
        "(the point cloud alone)",
    )
    return run_service("fusion", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
