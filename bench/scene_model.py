"""Scene model: writes and queries per second with 10,000 stored objects.

A store on a real SQLite file (WAL, full sync) in a temporary folder is filled with
10,000 objects of five types, eight colours and fifty owners.  Measured in one run:
committed inserts per second, match queries (type and owner, as the dialog asks) and
XPath queries over the stored documents, each answering from memory; the baseline is
SQLite answering the same type-and-owner question from its index, in the same run.
"""

from __future__ import annotations

import sqlite3
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.report import table
from common.messages import encode
from common.messages.scene import Hsi, Match, SceneObject, SceneObjectBody, Symbolic, Visual
from services.scene_model.core import ModalityConverter, matcher
from services.scene_model.store import SceneStore

OBJECTS = 10_000
TYPES = ("cup", "mug", "ball", "bottle", "box")
COLOURS = ("red", "green", "blue", "yellow", "white", "black", "orange", "purple")


def _objects(rng: np.random.Generator) -> list[SceneObjectBody]:
    out = []
    for n in range(OBJECTS):
        out.append(SceneObjectBody(
            id=f"o-{n}", type=TYPES[n % 5], owner=f"user{int(rng.integers(50))}", created=1.0,
            updated=1.0, symbolic=Symbolic(colour=COLOURS[int(rng.integers(8))]),
            visual=Visual(frame="world", hsi=Hsi(h=float(rng.uniform(0, 360)), s=0.7, i=0.5)),
        ))  # fmt: skip
    return out


def _rate(fn, seconds: float = 1.5) -> float:
    """Calls per second of ``fn`` over about ``seconds``."""
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        fn()
        count += 1
    return count / (time.perf_counter() - start)


def run() -> str:
    rng = np.random.default_rng(3)
    objects = _objects(rng)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.sqlite"
        store = SceneStore(path)
        start = time.perf_counter()
        for body in objects[:1000]:
            store.put(body, 1.0)
        insert_rate = 1000 / (time.perf_counter() - start)
        # The other 9,000 in one transaction, as rows of the same form (the bench is about
        # queries; the committed-write rate is the figure above).
        rows = [
            (b.id, b.type, b.owner, b.symbolic.colour, b.updated,
             encode(SceneObject.from_body(b, stamp=1.0, source="scene_model")))
            for b in objects[1000:]
        ]  # fmt: skip
        with store.db:
            store.db.execute("BEGIN")
            store.db.executemany("INSERT INTO objects VALUES (?, ?, ?, ?, ?, ?)", rows)
        converter = ModalityConverter()
        store.close()
        started = time.perf_counter()
        store = SceneStore(path)
        load = time.perf_counter() - started
        owners = iter(np.tile([f"user{i}" for i in range(50)], 10_000))

        def by_match() -> None:
            test = matcher(Match(type="cup", owner=next(owners)), converter)
            [b for b in store.objects.values() if test(b)]

        def by_colour() -> None:
            test = matcher(Match(type="mug", colour="blue"), converter)
            [b for b in store.objects.values() if test(b)]

        def by_xpath() -> None:
            store.select(f"/scene:SceneObject[@type='cup' and @owner='{next(owners)}']")

        raw = sqlite3.connect(path)

        def by_sql() -> None:
            raw.execute(
                "SELECT document FROM objects WHERE type = ? AND owner = ?", ("cup", next(owners))
            ).fetchall()

        rates = {
            "match: type and owner": _rate(by_match),
            "match: type and colour (word or hue)": _rate(by_colour),
            "XPath over the documents": _rate(by_xpath),
        }
        baseline = _rate(by_sql)
        raw.close()
        store.close()
    rows = [["committed insert (one transaction each)", f"{insert_rate:,.0f} /s", "-", "-"]]
    rows.append(["load 10,000 objects at start", f"{load:.2f} s", "-", "-"])
    for name, rate in rates.items():
        rows.append([name, f"{rate:,.0f} /s", f"{baseline:,.0f} /s", f"{rate / baseline:.2f}×"])
    return table(
        f"Scene model with {OBJECTS:,} objects (SQLite WAL, full sync)",
        ["operation", "ours", "SQLite index lookup", "ours / SQLite"],
        rows,
    )
