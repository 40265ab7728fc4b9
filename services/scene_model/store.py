"""The scene model's store: objects as XML documents in SQLite, queried by XPath.

Each object is kept as its ``SceneObject`` document in one row, beside the columns a
match needs (type, owner, colour, updated).  SQLite runs in WAL mode with full
synchronisation, and every write is one transaction: when a write returns, it is on disk
and survives a crash of the process or of the machine.  Queries read from memory: the
store keeps every object and its parsed document, loaded at start, so an XPath query is
evaluated on trees, not by parsing rows.  Learned associations of the modality converter
live in a table of their own.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from lxml import etree

from common.errors import Rejected
from common.messages import decode, encode, prefixes, to_tree
from common.messages.scene import HsiRange, SceneObject, SceneObjectBody
from services.scene_model.core import Association

SCHEMA = """
CREATE TABLE IF NOT EXISTS objects (
    id TEXT PRIMARY KEY,
    type TEXT NOT NULL,
    owner TEXT,
    colour TEXT,
    updated REAL NOT NULL,
    document BLOB NOT NULL
);
CREATE INDEX IF NOT EXISTS objects_type ON objects(type);
CREATE TABLE IF NOT EXISTS associations (
    n INTEGER PRIMARY KEY AUTOINCREMENT,
    predicate TEXT NOT NULL,
    symbolic TEXT NOT NULL,
    h_min REAL, h_max REAL, s_min REAL, s_max REAL, i_min REAL, i_max REAL
);
CREATE TABLE IF NOT EXISTS counters (name TEXT PRIMARY KEY, value INTEGER NOT NULL);
"""


class SceneStore:
    """Objects and learned associations, durable in SQLite.

    Parameters
    ----------
    path : Path
        The database file (created with its folder when missing); ``:memory:`` for none.
    """

    def __init__(self, path: Path | str) -> None:
        if str(path) != ":memory:":
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=FULL")
        self.db.executescript(SCHEMA)
        self.objects: dict[str, SceneObjectBody] = {}
        self._trees: dict[str, etree._Element] = {}
        for (document,) in self.db.execute("SELECT document FROM objects ORDER BY rowid"):
            stored = decode(document, SceneObject)
            if isinstance(stored, SceneObject):
                self._remember(stored)

    def close(self) -> None:
        self.db.close()

    # -- objects --

    def new_id(self, kind: str) -> str:
        """A fresh id ``<type>-<n>``, never given before (the counter is on disk)."""
        with self._transaction():
            row = self.db.execute("SELECT value FROM counters WHERE name = ?", (kind,)).fetchone()
            value = (row[0] if row else 0) + 1
            self.db.execute("INSERT OR REPLACE INTO counters VALUES (?, ?)", (kind, value))
        return f"{kind}-{value}"

    def put(self, body: SceneObjectBody, stamp: float) -> None:
        """Insert or replace an object; returns once it is committed."""
        document = SceneObject.from_body(body, stamp=stamp, source="scene_model")
        data = encode(document)  # validated: what is stored is a valid document
        with self._transaction():
            self.db.execute(
                "INSERT OR REPLACE INTO objects VALUES (?, ?, ?, ?, ?, ?)",
                (body.id, body.type, body.owner, body.symbolic.colour, body.updated, data),
            )
        self._remember(document)

    def remove(self, object_id: str) -> None:
        with self._transaction():
            self.db.execute("DELETE FROM objects WHERE id = ?", (object_id,))
        self.objects.pop(object_id, None)
        self._trees.pop(object_id, None)

    def _remember(self, document: SceneObject) -> None:
        self.objects[document.id] = document.body()
        self._trees[document.id] = to_tree(document)

    def select(self, xpath: str, limit: int | None = None) -> list[SceneObjectBody]:
        """The objects whose document the XPath selects something in (or is true for).

        Raises
        ------
        Rejected
            The XPath does not compile or does not evaluate (code ``invalid``).
        """
        try:
            compiled = etree.XPath(f"boolean({xpath})", namespaces=prefixes())
        except etree.XPathSyntaxError as exc:
            raise Rejected("invalid", f"XPath {xpath!r}: {exc}") from None
        out = []
        for object_id, tree in self._trees.items():
            try:
                selected = compiled(tree)
            except etree.XPathEvalError as exc:
                raise Rejected("invalid", f"XPath {xpath!r}: {exc}") from None
            if selected:
                out.append(self.objects[object_id])
                if limit is not None and len(out) >= limit:
                    break
        return out

    # -- learned associations --

    def associations(self) -> list[Association]:
        rows = self.db.execute(
            "SELECT predicate, symbolic, h_min, h_max, s_min, s_max, i_min, i_max "
            "FROM associations ORDER BY n"
        )
        out = []
        for predicate, symbolic, *values in rows:
            keys = ("h_min", "h_max", "s_min", "s_max", "i_min", "i_max")
            out.append(
                Association(
                    predicate,
                    symbolic,
                    HsiRange(**dict(zip(keys, values, strict=True))),
                    learned=True,
                )
            )
        return out

    def add_association(self, row: Association) -> None:
        r = row.range
        if r is None:
            raise ValueError("only colour ranges are learned")
        with self._transaction():
            self.db.execute(
                "INSERT INTO associations (predicate, symbolic, h_min, h_max, s_min, s_max, "
                "i_min, i_max) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (row.predicate, row.symbolic, r.h_min, r.h_max, r.s_min, r.s_max, r.i_min, r.i_max),
            )

    # -- transactions --

    def _transaction(self) -> _Transaction:
        return _Transaction(self.db)


class _Transaction:
    """``BEGIN IMMEDIATE`` … ``COMMIT``, or ``ROLLBACK`` on any error: all or nothing."""

    def __init__(self, db: sqlite3.Connection) -> None:
        self.db = db

    def __enter__(self) -> None:
        self.db.execute("BEGIN IMMEDIATE")

    def __exit__(self, kind: object, *_: object) -> None:
        self.db.execute("ROLLBACK" if kind is not None else "COMMIT")
