"""``python -m services.supervisor``: run the router and every service of a system file."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from common.errors import ConfigError, HriError
from common.service import add_bus_arguments, bus_config, setup_logging, stop_on_signals
from services.supervisor.config import load_system
from services.supervisor.node import SupervisorNode

log = logging.getLogger("services.supervisor")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.supervisor",
        description="Run the Zenoh router and supervise the services of a system file.",
    )
    parser.add_argument(
        "--system", type=Path, default=Path("deploy/system.toml"), help="system description"
    )
    parser.add_argument("--pid-file", type=Path, help="write the supervisor's pid here")
    add_bus_arguments(parser)
    args = parser.parse_args(argv)
    setup_logging(args.log_level)
    try:
        system = load_system(args.system)
        # The system file gives robot and listen endpoints; flags and HRI_* override it.
        args.robot = args.robot or os.environ.get("HRI_ROBOT") or system.supervisor.robot
        if not args.listen and not os.environ.get("HRI_ZENOH_LISTEN") and not args.zenoh:
            args.listen = list(system.supervisor.listen)
        config = bus_config(args)
    except ConfigError as exc:
        log.error("%s", exc)
        return 2
    stop = stop_on_signals()
    try:
        node = SupervisorNode(system, config)
    except HriError as exc:
        log.error("cannot start the router: %s", exc)
        return 1
    if args.pid_file:
        args.pid_file.parent.mkdir(parents=True, exist_ok=True)
        args.pid_file.write_text(f"{os.getpid()}\n")
    try:
        node.run(stop)
    finally:
        node.close()
        if args.pid_file:
            args.pid_file.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
