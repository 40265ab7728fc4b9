"""``python -m bench``: every benchmark, as markdown; ``make bench`` writes it to RESULTS.md.

``python -m bench activity fusion`` runs only those.  The tables come from the runs; the
notes that read them come from ``bench/NOTES.md``.
"""

from __future__ import annotations

import datetime
import sys
from pathlib import Path

from bench import (
    activity,
    attention,
    bus,
    codec,
    condensation,
    dialog,
    fusion,
    gaze,
    hands,
    kernel,
    playback,
    pointing,
    scene_model,
    speakers,
    supervisor,
    world,
)
from bench.report import machine

MODULES = {m.__name__.rsplit(".", 1)[1]: m for m in (
    codec, bus, playback, supervisor, world, scene_model, dialog, pointing, speakers, attention,
    gaze, kernel, condensation, hands, fusion, activity)}  # fmt: skip


def main(names: list[str]) -> None:
    unknown = [n for n in names if n not in MODULES]
    if unknown:
        sys.exit(f"unknown benchmark(s) {', '.join(unknown)}: choose from {', '.join(MODULES)}")
    print("# Benchmark results\n")
    print(f"Measured {datetime.date.today().isoformat()} on {machine()}.")
    print("Reproduce with `make bench`.\n")
    for name in names or MODULES:
        print(MODULES[name].run(), flush=True)
    if not names:
        # What the figures mean is written by whoever read them last: bench/NOTES.md.
        print((Path(__file__).parent / "NOTES.md").read_text())


if __name__ == "__main__":
    main(sys.argv[1:])
