"""``hri activity train`` and ``hri activity eval``: the recogniser's training and Table III.

``train`` learns the network of every activity of the data set (Table I's and pointing)
from the whole set (per activity, four sequences held out for validation), on the
activity frames and, as every network's negatives, the idle ones, by one method; it
writes the model file the service loads.  ``eval`` runs the seed's protocol (Table I's
activities; five random runs, each with 10 sequences per activity to train, 4 to
validate and 6 to test; the activity frames alone) for each method asked for and prints
the frame ratings beside the seed's Table III.
"""

from __future__ import annotations

import argparse
import os
import threading
from pathlib import Path
from typing import Any

from tqdm import tqdm

DATA = Path(os.environ.get("HRI_DATA", "data")) / "activity"


def add_parsers(sub: Any) -> None:
    """The ``activity`` command and its subcommands, on the ``hri`` parser's ``sub``."""
    from services.activity.models import DEFAULT_MODEL

    activity = sub.add_parser("activity", help="train and evaluate the activity recogniser")
    commands = activity.add_subparsers(dest="activity_command", required=True, metavar="ACTION")

    p = commands.add_parser("train", help="train the recogniser and write its model file")
    p.add_argument("--data", type=Path, default=DATA, help=f"the activity set (default {DATA})")
    p.add_argument(
        "--method",
        default="all",
        help="features per activity: primitive, all (default), mifsK, kwak-choiK or hcfsK",
    )
    p.add_argument("--out", type=Path, default=DEFAULT_MODEL, help="model file to write")
    p.add_argument("--seed", type=int, default=0, help="seeds the networks' initial weights")
    p.add_argument(
        "--rest",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="learn from the idle frames too, as negatives of every network (default; "
        "--no-rest: the activity frames alone, as the seed)",
    )
    p.set_defaults(standalone=_train)

    p = commands.add_parser("eval", help="the seed's Table III on the activity set")
    p.add_argument("--data", type=Path, default=DATA, help=f"the activity set (default {DATA})")
    p.add_argument(
        "--methods",
        default="primitive,all,mifs5,mifs10,hcfs5",
        help="comma-separated (default: the rows of Table III)",
    )
    p.add_argument("--runs", type=int, default=5, help="random splits (default 5)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="processes")
    p.add_argument(
        "--rest",
        action="store_true",
        help="train on the idle frames too (the seed's protocol, the default, does not)",
    )
    p.set_defaults(standalone=_eval)


class _Bars:
    """One tqdm bar per task name, as ``progress(task, done, total)`` reports them."""

    def __init__(self) -> None:
        self.bars: dict[str, tqdm[Any]] = {}

    def __call__(self, task: str, done: int, total: int) -> None:
        bar = self.bars.get(task)
        if bar is None or bar.total != total:
            if bar is not None:
                bar.close()
            bar = self.bars[task] = tqdm(total=total, desc=task, leave=False, unit="", disable=None)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()
            del self.bars[task]


def _sequences(data: Path) -> list[Any]:
    from common.cli import CliError
    from services.activity.dataset import DatasetError, load_set

    bars = _Bars()
    try:
        return load_set(data, progress=lambda done, total: bars("features", done, total))
    except DatasetError as error:
        raise CliError(str(error)) from None


def _method(text: str) -> Any:
    from common.cli import CliError
    from services.activity.training import Method

    try:
        return Method.parse(text)
    except ValueError as error:
        raise CliError(str(error)) from None


def _train(args: argparse.Namespace, stop: threading.Event) -> int:
    from common.cli import EXIT_OK, CliError, _out
    from services.activity import models
    from services.activity.dataset import splits
    from services.activity.features import FEATURES
    from services.activity.training import test, train
    from services.sensors.motions import ACTIVITIES

    method = _method(args.method)
    sequences = _sequences(args.data)
    performed = {s.activity for s in sequences}
    activities = [a for a in ACTIVITIES if a in performed and a != "idle"]
    try:
        (split,) = splits(sequences, runs=1, train=16, validation=4, test=0, seed=args.seed)
    except ValueError as error:
        raise CliError(f"{args.data}: {error}") from None
    recognizer, chosen = train(
        method, split, activities, _Bars(), random_state=args.seed, rest=args.rest
    )
    about = {
        "method": method.label,
        "data": str(args.data),
        "sequences": len(sequences),
        "seed": args.seed,
        "rest": args.rest,
        "features": {a: [FEATURES[c].name for c in cols] for a, cols in chosen.items()},
    }
    models.save(args.out, recognizer, about)
    seen = test(recognizer, split.train + split.validation)
    _out(f"wrote {args.out}: {len(recognizer.activities)} networks, {method.label}")
    _out(
        "on its own training frames: correct {:.1f} %, ambiguous {:.1f} %, incorrect {:.1f} %, "
        "missed {:.1f} %".format(*seen.as_percent())
        + ("" if seen.false_alarms is None else f"; fired on {100 * seen.false_alarms:.1f} % "
           "of the idle frames")
    )  # fmt: skip
    if method.selection not in ("primitive", "all"):
        for activity, names in about["features"].items():
            _out(f"  {activity}: {', '.join(names)}")
    return EXIT_OK


def _eval(args: argparse.Namespace, stop: threading.Event) -> int:
    from common.cli import EXIT_OK, CliError, _out
    from services.activity.training import TABLE_III, evaluate
    from services.sensors.motions import TABLE_I

    methods = [_method(m) for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise CliError("--methods names no method")
    if args.runs < 1 or args.jobs < 1:
        raise CliError(f"--runs and --jobs must be at least 1, found {args.runs}, {args.jobs}")
    sequences = _sequences(args.data)
    try:
        results = evaluate(
            sequences, methods, TABLE_I, runs=args.runs, jobs=args.jobs, progress=_Bars(),
            rest=args.rest,
        )  # fmt: skip
    except ValueError as error:
        raise CliError(f"{args.data}: {error}") from None
    _out(table_iii(results, {m: figures for m, figures in TABLE_III}, args.runs))
    return EXIT_OK


def table_iii(results: list[Any], seed: dict[Any, tuple[float, ...]], runs: int) -> str:
    """Our rows beside the seed's, as markdown, with how often a network fired on the
    idle frames (ours: the seed's data had none)."""
    from services.activity.training import SIZES

    lines = [
        f"Average recognition rate over {runs} run(s) of {SIZES.train} training, "
        f"{SIZES.validation} validation and {SIZES.test} test sequences per activity, % of "
        "test activity frames (seed's Table III in brackets); false alarms: % of the idle "
        "frames with a network firing",
        "",
        "| Method | Correct | Ambiguous | Incorrect | Missed | False alarms |",
        "|---|---|---|---|---|---|",
    ]
    for result in results:
        ours = result.mean_percent()
        theirs = seed.get(result.method)
        cells = [
            f"{o:.1f}" + (f" ({t:.1f})" if theirs else "")
            for o, t in zip(ours, theirs or ours, strict=True)
        ]
        alarms = result.false_alarms_percent()
        cells.append("-" if alarms is None else f"{alarms:.1f}")
        lines.append(f"| {result.method.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
