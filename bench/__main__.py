"""``python -m bench``: every benchmark, as markdown; ``make bench`` writes it to RESULTS.md."""

from __future__ import annotations

import datetime

from bench import bus, codec, playback, supervisor
from bench.report import machine


def main() -> None:
    print("# Benchmark results\n")
    print(f"Measured {datetime.date.today().isoformat()} on {machine()}.")
    print("Reproduce with `make bench`.\n")
    for module in (codec, bus, playback, supervisor):
        print(module.run())


if __name__ == "__main__":
    main()
