"""What every service's ``__main__`` shares: the command line, logging, the run loop.

Every service takes the same bus options (``--zenoh FILE``, ``--mode``,
``--connect``, ``--listen``, ``--robot``) and a ``--config FILE`` of its own;
it declares its inputs and outputs on a :class:`~common.bus.Bus`, declares
its liveliness token once everything is in place, and serves until SIGTERM
or SIGINT.  A service started by the supervisor dies with it.
"""

from __future__ import annotations

import argparse
import ctypes
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

from common.bus import MODES, Bus, BusConfig
from common.errors import ConfigError, HriError

log = logging.getLogger(__name__)

#: Set by the supervisor in its children's environment.
SUPERVISOR_PID_ENV = "HRI_SUPERVISOR_PID"
_PR_SET_PDEATHSIG = 1


def add_bus_arguments(parser: argparse.ArgumentParser) -> None:
    """The bus options every service and the CLI accept."""
    group = parser.add_argument_group("bus")
    group.add_argument("--zenoh", type=Path, metavar="FILE", help="Zenoh JSON5 configuration")
    group.add_argument("--mode", choices=MODES, help="Zenoh mode (default: client)")
    group.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    group.add_argument(
        "--listen", action="append", metavar="ENDPOINT", help="endpoint to listen on (repeatable)"
    )
    group.add_argument("--robot", help="robot id in every key: hri/<robot>/... (default: biron)")
    parser.add_argument(
        "--log-level",
        default=os.environ.get("HRI_LOG_LEVEL", "INFO"),
        choices=("DEBUG", "INFO", "WARNING", "ERROR"),
    )


def bus_config(args: argparse.Namespace) -> BusConfig:
    """The bus configuration from parsed options over the environment."""
    return BusConfig.from_env(
        robot=args.robot,
        mode=args.mode,
        connect=tuple(args.connect) if args.connect else None,
        listen=tuple(args.listen) if args.listen else None,
        config_file=args.zenoh,
    )


def setup_logging(level: str) -> None:
    logging.basicConfig(
        level=level, format="%(asctime)s %(name)s %(levelname)s %(message)s", stream=sys.stderr
    )


def die_with_parent() -> None:
    """Under the supervisor, make the kernel end this process when the supervisor ends.

    The supervisor cannot use ``preexec_fn`` (unsafe with Zenoh's threads), so
    each child asks for it itself, then checks the parent did not die first.
    """
    expected = os.environ.get(SUPERVISOR_PID_ENV)
    if not expected or not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if str(os.getppid()) != expected:
        sys.exit(0)


def stop_on_signals() -> threading.Event:
    """An event set by SIGTERM or SIGINT."""
    stop = threading.Event()

    def handle(_signum: int, _frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, handle)
    signal.signal(signal.SIGINT, handle)
    return stop


def run_service(
    name: str,
    declare: Callable[[Bus, argparse.Namespace], Callable[[threading.Event], None] | None],
    argv: Sequence[str] | None = None,
    *,
    parser: argparse.ArgumentParser | None = None,
) -> int:
    """Parse the command line, open the bus, let ``declare`` set up the node, serve.

    ``declare`` may return the node's own loop (a function of the stop event), for a node
    paced by something else than its inputs, such as a sensor's frame rate; by default the
    bus's loop serves.

    Returns the process exit code: 0 after a clean stop, 2 for a bad
    configuration, 1 for any other error the project raises.
    """
    parser = parser or argparse.ArgumentParser(prog=f"python -m services.{name}")
    add_bus_arguments(parser)
    args = parser.parse_args(argv)
    setup_logging(args.log_level)
    die_with_parent()
    stop = stop_on_signals()
    try:
        bus = Bus(bus_config(args), name)
    except ConfigError as exc:
        log.error("%s: bad configuration: %s", name, exc)
        return 2
    except HriError as exc:
        log.error("%s: %s", name, exc)
        return 1
    try:
        loop = declare(bus, args) or bus.run
        bus.declare_alive()
        log.info("%s ready on %s", name, bus.own())
        loop(stop)
    except ConfigError as exc:
        log.error("%s: bad configuration: %s", name, exc)
        return 2
    except HriError as exc:
        log.error("%s: %s", name, exc)
        return 1
    finally:
        bus.close()
    log.info("%s stopped", name)
    return 0
