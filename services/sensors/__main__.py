"""``python -m services.sensors``: the simulated world live, or a recording played back."""

from __future__ import annotations

import argparse
import sys
import threading
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from common.bus import Bus
from common.errors import ConfigError, RecordingError
from common.recording import PlayOptions, Recording
from common.service import run_service
from services.sensors.core import World
from services.sensors.node import PlaybackNode, SensorsNode
from services.sensors.scenario import Scenario, parse_scenario

DEFAULT_SCENARIO = Path("deploy/scenarios/default.toml")


def load_scenario(path: Path, seed: int | None = None) -> Scenario:
    """Read and check a scenario file (``seed`` overrides its own).

    A file may start from another: ``base = "default.toml"`` (relative to the file) takes
    every field of that scenario, and the file's own tables are merged over it; lists
    (objects, people, lighting) replace the base's.
    """
    data = _read_scenario(path, seen=())
    if seed is not None:
        data["seed"] = seed
    return parse_scenario(data, str(path))


def _read_scenario(path: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    if path.resolve() in seen:
        raise ConfigError(f"scenario {path}: its bases include itself")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"cannot read scenario {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"scenario {path} is not valid TOML: {exc}") from None
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError(f"scenario {path}: base must be a file name, found {base!r}")
    return _merged(_read_scenario(path.parent / base, (*seen, path.resolve())), data)


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for name, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(name), dict):
            out[name] = _merged(out[name], value)
        else:
            out[name] = value
    return out


def declare(bus: Bus, args: argparse.Namespace) -> Callable[[threading.Event], None]:
    if args.play is not None:
        try:
            recording = Recording(args.play)
        except OSError as exc:
            raise ConfigError(f"cannot read recording {args.play}: {exc.strerror}") from None
        except RecordingError as exc:
            raise ConfigError(str(exc)) from None
        options = PlayOptions(rate=args.rate, loops=None if args.loop else 1, keys=tuple(args.keys))
        return PlaybackNode(bus, recording, options).run
    scenario = load_scenario(args.scenario, args.seed)
    epoch = time.time() if args.epoch is None else args.epoch
    return SensorsNode(bus, World(scenario, epoch)).run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.sensors",
        description="Publish the simulated world's sensors and ground truth at their rates.",
    )
    parser.add_argument(
        "--scenario", type=Path, default=DEFAULT_SCENARIO, help="scenario file (TOML)"
    )
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument(
        "--epoch", type=float, help="stamp of world time 0, seconds (default: the wall clock)"
    )
    play = parser.add_argument_group("playing a recording instead of the world")
    play.add_argument("--play", type=Path, metavar="FILE", help="an hri recording (MCAP)")
    play.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    play.add_argument("--loop", action="store_true", help="play it again and again")
    play.add_argument(
        "--keys", nargs="+", default=["sensors/**"], metavar="PATTERN",
        help="keys to play, below the robot (default: sensors/**)",
    )  # fmt: skip
    return run_service("sensors", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
