"""The scene model's logic: the modality converter, the rules of a write, forgetting.

The scene model is BIRON's active memory (seed lines 8555–8647): objects described
symbolically (what the dialog was told: "blue", "on the table") and visually (what the
OAS saw: a hue, coordinates, views) side by side.  The **modality converter** holds the
seed's lookup table (Table 1) of predicate, symbolic value and visual value or range, and
answers in the form the asking module needs with one of the seed's three outcomes: found,
no equivalent in the other modality ("transparent" has no hue), or not known yet; it
learns a new association when a user names a colour the robot saw.  **Forgetting** is an
intrinsic process: a policy decides which information is obsolete (the position of a cup
seen three months ago) and which objects are forgotten altogether.

Pure: no SQLite, no XML parser, no clock; the store and the node around it do those.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Literal

from common.messages.scene import (
    Convert,
    Converted,
    Hsi,
    HsiRange,
    Match,
    SceneObjectBody,
    SceneWrite,
)

Outcome = Literal["found", "no_equivalent", "unknown", "learned"]


@dataclass(frozen=True)
class Association:
    """One row of the converter's lookup table.

    ``range`` is the colour a word covers; ``rule`` the visual form of a relation; a row
    with neither says the word has no visual equivalent.
    """

    predicate: str
    symbolic: str
    range: HsiRange | None = None
    rule: str | None = None
    learned: bool = False


def hsi_range(h: tuple[float, float], s: tuple[float, float] = (0.0, 1.0),
              i: tuple[float, float] = (0.0, 1.0)) -> HsiRange:  # fmt: skip
    return HsiRange(h_min=h[0], h_max=h[1], s_min=s[0], s_max=s[1], i_min=i[0], i_max=i[1])


# The seed's Table 1 (red = hue 330..20; relation O1 under O2), completed with the other
# colour names the dialog knows.  Saturated colours need saturation; white, grey and black
# are told apart by intensity alone.
DEFAULT_TABLE: tuple[Association, ...] = (
    Association("colour", "red", hsi_range((330, 20), (0.3, 1.0), (0.1, 1.0))),
    Association("colour", "orange", hsi_range((20, 45), (0.4, 1.0), (0.2, 1.0))),
    Association("colour", "yellow", hsi_range((45, 70), (0.4, 1.0), (0.3, 1.0))),
    Association("colour", "green", hsi_range((70, 170), (0.3, 1.0), (0.1, 1.0))),
    Association("colour", "blue", hsi_range((190, 260), (0.3, 1.0), (0.1, 1.0))),
    Association("colour", "purple", hsi_range((260, 330), (0.3, 1.0), (0.1, 1.0))),
    Association("colour", "white", hsi_range((0, 360), (0.0, 0.2), (0.75, 1.0))),
    Association("colour", "grey", hsi_range((0, 360), (0.0, 0.2), (0.3, 0.75))),
    Association("colour", "black", hsi_range((0, 360), (0.0, 1.0), (0.0, 0.15))),
    Association("colour", "transparent"),
    Association("colour", "colourful"),
    Association("relation", "under", rule="O1.z < O2.z"),
    Association("relation", "on", rule="O1.z > O2.z and |O1.xy - O2.xy| < O2.radius"),
    Association("relation", "left of", rule="O1.y > O2.y"),
    Association("relation", "right of", rule="O1.y < O2.y"),
    Association("relation", "next to", rule="|O1 - O2| < 0.3"),
)

#: Half-widths of the range a learned colour covers around the value seen.
LEARNED_SPREAD = (15.0, 0.2, 0.2)


@dataclass(frozen=True)
class Conversion:
    """What the converter answers: one of the seed's cases and the value found."""

    outcome: Outcome
    predicate: str
    symbolic: str | None = None
    range: HsiRange | None = None
    rule: str | None = None


def _hue_distance(a: float, b: float) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def _centre(r: HsiRange) -> tuple[float, float, float]:
    span = r.h_max - r.h_min if r.h_min <= r.h_max else r.h_max + 360.0 - r.h_min
    return ((r.h_min + span / 2) % 360.0, (r.s_min + r.s_max) / 2, (r.i_min + r.i_max) / 2)


@dataclass
class ModalityConverter:
    """The lookup table of predicate, symbolic value and visual value (seed Table 1).

    Attributes
    ----------
    table : list of Association
        Learned rows come after the built-in ones and win over them.
    """

    table: list[Association] = field(default_factory=lambda: list(DEFAULT_TABLE))

    def to_visual(self, predicate: str, symbolic: str) -> Conversion:
        """The visual form of a word: a colour range or a relation's rule."""
        rows = [a for a in self.table if a.predicate == predicate and a.symbolic == symbolic]
        if not rows:
            return Conversion("unknown", predicate, symbolic)
        row = rows[-1]
        if row.range is None and row.rule is None:
            return Conversion("no_equivalent", predicate, symbolic)
        return Conversion("found", predicate, symbolic, row.range, row.rule)

    def to_symbolic(self, predicate: str, hsi: Hsi) -> Conversion:
        """The word for a colour seen: the row whose range holds it, the closest centre first."""
        holding = [
            (a, a.range)
            for a in self.table
            if a.predicate == predicate and a.range is not None and a.range.contains(hsi)
        ]
        if not holding:
            return Conversion("unknown", predicate)  # case 3: ask the user for its name

        def distance(row: tuple[Association, HsiRange]) -> tuple[bool, float]:
            h, s, i = _centre(row[1])  # learned names first, then the closest centre
            return (
                not row[0].learned,
                _hue_distance(h, hsi.h) / 180 + abs(s - hsi.s) + abs(i - hsi.i),
            )

        best, covered = min(holding, key=distance)
        return Conversion("found", predicate, best.symbolic, covered)

    def learn(self, predicate: str, symbolic: str, hsi: Hsi) -> Association:
        """Store that the colour ``hsi`` is called ``symbolic``; returns the new row."""
        dh, ds, di = LEARNED_SPREAD
        row = Association(
            predicate,
            symbolic,
            hsi_range(
                ((hsi.h - dh) % 360.0, (hsi.h + dh) % 360.0),
                (max(hsi.s - ds, 0.0), min(hsi.s + ds, 1.0)),
                (max(hsi.i - di, 0.0), min(hsi.i + di, 1.0)),
            ),
            learned=True,
        )
        self.table.append(row)
        return row

    def answer(self, request: Convert, stamp: float) -> Converted:
        """The Converted document that answers a Convert."""
        if request.learn and request.symbolic is not None and request.hsi is not None:
            row = self.learn(request.predicate, request.symbolic, request.hsi)
            result = Conversion("learned", row.predicate, row.symbolic, row.range)
        elif request.want == "visual" and request.symbolic is not None:
            result = self.to_visual(request.predicate, request.symbolic)
        elif request.want == "symbolic" and request.hsi is not None:
            result = self.to_symbolic(request.predicate, request.hsi)
        elif request.symbolic is not None:  # words wanted, words given: check they are known
            known = self.to_visual(request.predicate, request.symbolic)
            result = Conversion(
                "found" if known.outcome != "unknown" else "unknown",
                request.predicate,
                request.symbolic,
            )
        else:
            result = Conversion("unknown", request.predicate)
        return Converted(
            stamp=stamp, corr=request.id, outcome=result.outcome, predicate=result.predicate,
            symbolic=result.symbolic, range=result.range, rule=result.rule,
        )  # fmt: skip

    def colour_test(self, colour: str) -> Callable[[SceneObjectBody], bool]:
        """A test of whether an object is of the named colour, in words or as seen."""
        found = self.to_visual("colour", colour).range

        def test(body: SceneObjectBody) -> bool:
            if body.symbolic.colour == colour:
                return True
            hsi = body.visual.hsi if body.visual is not None else None
            return hsi is not None and found is not None and found.contains(hsi)

        return test


# -- writes ---------------------------------------------------------------------------


@dataclass(frozen=True)
class WriteResult:
    """What a write does: the outcome, the object after it (None once removed), why not."""

    outcome: Literal["committed", "not_found", "refused"]
    object_id: str | None = None
    body: SceneObjectBody | None = None
    reason: str | None = None


def apply_write(
    write: SceneWrite, stored: SceneObjectBody | None, new_id: str, now: float
) -> WriteResult:
    """The result of ``write`` on the object ``stored`` (None if there is none).

    An insert gets ``new_id`` and the stamps ``now``; an update keeps the id and created
    stamp and may not change the object's type (a cup stays a cup; a new object is an
    insert); update and remove of an unknown id are ``not_found``.
    """
    if write.op != "remove" and write.object is None:
        raise ValueError(f"a SceneWrite {write.op} needs an object")
    if write.op == "insert" and write.object is not None:
        body = write.object.model_copy(update={"id": new_id, "created": now, "updated": now})
        return WriteResult("committed", new_id, body)
    if stored is None:
        return WriteResult("not_found", write.object_id, reason=f"no object {write.object_id}")
    if write.op == "remove" or write.object is None:
        return WriteResult("committed", stored.id, None)
    if write.object.type != stored.type:
        return WriteResult(
            "refused", stored.id,
            reason=f"an update must not change the type of {stored.id} ({stored.type}) "
            f"to {write.object.type}",
        )  # fmt: skip
    body = write.object.model_copy(
        update={"id": stored.id, "created": stored.created, "updated": now}
    )
    return WriteResult("committed", stored.id, body)


def matcher(match: Match, converter: ModalityConverter) -> Callable[[SceneObjectBody], bool]:
    """A test of whether an object fits every field a Match gives (a colour by word or hue).

    The colour's range is looked up once, so the test is cheap to run over every object.
    """
    colour = converter.colour_test(match.colour) if match.colour is not None else None
    owner = match.owner.lower() if match.owner is not None else None

    def test(body: SceneObjectBody) -> bool:
        if match.type is not None and body.type != match.type:
            return False
        if owner is not None and (body.owner or "").lower() != owner:
            return False
        if match.relation is not None and body.symbolic.relation != match.relation:
            return False
        return colour is None or colour(body)

    return test


# -- forgetting -----------------------------------------------------------------------


@dataclass(frozen=True)
class ForgetPolicy:
    """When information becomes obsolete, seconds since the object was last updated.

    Attributes
    ----------
    position_after : float
        A seen position older than this is dropped: the object has probably moved.
    object_after : float
        An object not updated for this long is forgotten; ``inf``: never.
    """

    position_after: float = 24 * 3600.0
    object_after: float = math.inf

    def __post_init__(self) -> None:
        for name in ("position_after", "object_after"):
            value = getattr(self, name)
            if not value > 0:
                raise ValueError(f"{name} must be a positive number of seconds, found {value}")


@dataclass(frozen=True)
class Forget:
    """One act of forgetting: remove the object, or store it without its position."""

    object_id: str
    body: SceneObjectBody | None  # None: remove


def obsolete(objects: Iterable[SceneObjectBody], policy: ForgetPolicy, now: float) -> list[Forget]:
    """What the policy forgets of ``objects`` at time ``now``."""
    out = []
    for body in objects:
        age = now - body.updated
        if age > policy.object_after:
            out.append(Forget(body.id, None))
        elif age > policy.position_after and body.visual is not None and body.visual.position:
            visual = body.visual.model_copy(update={"position": None})
            out.append(Forget(body.id, body.model_copy(update={"visual": visual})))
    return out
