"""``python -m bench``: every benchmark, as markdown; ``make bench`` writes it to RESULTS.md.

The tables come from the runs; the notes that read them come from ``bench/NOTES.md``.
"""

from __future__ import annotations

import datetime
from pathlib import Path

from bench import (
    activity,
    bus,
    codec,
    dialog,
    fusion,
    playback,
    pointing,
    scene_model,
    supervisor,
    world,
)
from bench.report import machine


def main() -> None:
    print("# Benchmark results\n")
    print(f"Measured {datetime.date.today().isoformat()} on {machine()}.")
    print("Reproduce with `make bench`.\n")
    modules = (codec, bus, playback, supervisor, world, scene_model, dialog, pointing, fusion,
               activity)  # fmt: skip
    for module in modules:
        print(module.run())
    # What the figures mean is written by whoever read them last: bench/NOTES.md.
    print((Path(__file__).parent / "NOTES.md").read_text())


if __name__ == "__main__":
    main()
