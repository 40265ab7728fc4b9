"""``python -m services.scene_model``: the active memory of objects, on SQLite."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from common.bus import Bus
from common.errors import ConfigError
from common.service import run_service
from services.scene_model.core import ForgetPolicy
from services.scene_model.node import SceneModelNode
from services.scene_model.store import SceneStore


def declare(bus: Bus, args: argparse.Namespace) -> None:
    try:
        policy = ForgetPolicy(args.forget_position_after, args.forget_object_after)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if not args.forget_every > 0:
        raise ConfigError(
            f"--forget-every must be a positive number of seconds, found {args.forget_every}"
        )
    SceneModelNode(bus, SceneStore(args.db), policy, args.forget_every)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.scene_model", description="The scene model (active memory)."
    )
    parser.add_argument(
        "--db",
        type=Path,
        default=Path(".run/scene_model.sqlite"),
        help="the SQLite database (default .run/scene_model.sqlite)",
    )
    parser.add_argument(
        "--forget-position-after",
        type=float,
        default=24 * 3600.0,
        metavar="S",
        help="drop a seen position after S seconds (default a day)",
    )
    parser.add_argument(
        "--forget-object-after",
        type=float,
        default=math.inf,
        metavar="S",
        help="forget an object not updated for S seconds (default never)",
    )
    parser.add_argument(
        "--forget-every",
        type=float,
        default=60.0,
        metavar="S",
        help="run the forgetting process every S seconds (default 60)",
    )
    return run_service("scene_model", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
