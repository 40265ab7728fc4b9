"""Cores are pure: importing one brings no Zenoh, no lxml, no I/O library with it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORES = sorted(
    ".".join(p.relative_to(ROOT).with_suffix("").parts)
    for p in (ROOT / "services").glob("*/core.py")
)
FORBIDDEN = ("zenoh", "lxml", "sqlite3", "socket", "subprocess")
#: Numerical libraries a core may use.  Open3D's own import loads socket and subprocess
#: (for its web visualiser), Numba's loads coverage (and with it sqlite3) when coverage is
#: installed; what such a library loads for itself is not the core's I/O, so the probe
#: loads them before it looks.
NUMERICAL = ("numpy", "open3d", "numba")


def test_there_are_cores():
    assert "services.supervisor.core" in CORES


@pytest.mark.parametrize("module", CORES)
def test_core_imports_no_bus_and_no_io(module):
    # Compare with what was loaded before the import: coverage, when it measures
    # the child, brings sqlite3 and socket along by itself.
    probe = (
        "import sys\n"
        f"import {', '.join(NUMERICAL)}\n"
        "before = set(sys.modules)\n"
        f"import {module}\n"
        f"bad = [m for m in {FORBIDDEN!r} if m in sys.modules and m not in before]\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == ""
