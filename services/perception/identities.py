"""BIRON's long-time person memory (seed lines 4500–4520): who a face is, and what is known of
that person.

The short-time memory (:mod:`.attention`) knows a person while he stays near the robot;
this one realises that a person who left, and was forgotten, has come back, and keeps
what was measured of him, each measure the mean of his last 30 (the seed's "mean of
thirty measurements"): the colours of his skin and hair, the height of his face and its
width.  BIRON identifies faces by Eigenfaces; the simulated faces are drawn alike but for
their colours and sizes (the face crops of two people differ no more than one person's
from frame to frame), so a face is described here by those measures (:func:`looks_of`)
and is the known person nearest it within ``Settings.gate``, each measure counted over
its own spread.  To avoid misclassification, ten results of a short-time person are
accumulated and the leading one is taken only when it leads the second by
``Settings.margin`` (the seed's rule); a short-time person whose faces match nobody is
a new person.  :meth:`LongTimeMemory.to_dict` is the document the node keeps in a file.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from common.messages.geometry import Box2

Array = NDArray[np.float64]

#: The measures of a face, and the spread within which two measures are alike: the
#: mean B, G, R of its skin and of the hair above it (0–1), the height of its centre
#: and its width (metres).
MEASURES = ("skin_b", "skin_g", "skin_r", "hair_b", "hair_g", "hair_r", "height", "width")
SPREAD = np.array([0.04, 0.04, 0.04, 0.06, 0.06, 0.06, 0.04, 0.012])
#: Nobody known: the result for a face like no known person's.
NOBODY = -1


def looks_of(
    image: NDArray[np.uint8],
    skin: NDArray[np.bool_],
    box: Box2,
    height: float | None = None,
    width: float | None = None,
) -> Array | None:
    """The measures of a face (:data:`MEASURES`): its skin's colour in its box, its hair's
    in the strip of a fifth of its height above it, and its height and width when
    measured (NaN otherwise); None when the box holds no skin."""
    rows, columns = image.shape[:2]
    u0, u1 = max(int(box.u), 0), min(int(np.ceil(box.u + box.width)), columns)
    v0, v1 = max(int(box.v), 0), min(int(np.ceil(box.v + box.height)), rows)
    face = image[v0:v1, u0:u1][skin[v0:v1, u0:u1]]
    if len(face) == 0:
        return None
    top = max(v0 - max(int(0.2 * box.height), 1), 0)
    # the hair strip: what is above the face and not skin (a forehead reaches into it)
    strip, strip_skin = image[top:v0, u0:u1], skin[top:v0, u0:u1]
    hair = strip[~strip_skin] if strip.size else np.zeros((0, 3), np.uint8)
    hair_colour = hair.mean(axis=0) / 255 if len(hair) else np.full(3, np.nan)
    return np.concatenate([
        face.mean(axis=0) / 255, hair_colour,
        [np.nan if height is None else height, np.nan if width is None else width],
    ])  # fmt: skip


def distance(looks: Array, mean: Array) -> float:
    """How unlike two faces' measures are: the root mean square of their differences,
    each over its spread, on the measures both have."""
    d = (looks - mean) / SPREAD
    d = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(d**2))) if len(d) else np.inf


@dataclass(frozen=True)
class Settings:
    """When a face is a known person's, and when the votes decide.

    Parameters
    ----------
    votes : int
        Results accumulated per short-time person (the seed: ten).
    margin : int
        The votes by which the leading result must lead the second.
    gate : float
        The most :func:`distance` at which a face is a known person's.
    kept : int
        Measurements kept per known person (the seed: thirty).
    """

    votes: int = 10
    margin: int = 3
    gate: float = 1.2
    kept: int = 30


@dataclass
class Known:
    """A person of the long-time memory: his last ``kept`` measures."""

    id: int
    looks: deque[Array]

    @property
    def mean(self) -> Array:
        """The mean of each measure over the measurements that have it."""
        stacked = np.array(self.looks)
        out = np.full(stacked.shape[1], np.nan)
        have = np.isfinite(stacked).any(axis=0)
        out[have] = np.nanmean(stacked[:, have], axis=0)
        return out


@dataclass
class LongTimeMemory:
    """Who each short-time person is (see the module).

    Attributes
    ----------
    known_ : list of Known
    identities_ : dict of int to int
        The short-time persons identified: their ids to known ids.
    """

    settings: Settings = field(default_factory=Settings)
    known_: list[Known] = field(default_factory=list)
    identities_: dict[int, int] = field(default_factory=dict)
    _votes: dict[int, deque[tuple[int, Array]]] = field(default_factory=dict)

    def identify(self, looks: Array) -> int:
        """The known person nearest a face's measures within the gate, or NOBODY."""
        if not self.known_:
            return NOBODY
        distances = [distance(looks, k.mean) for k in self.known_]
        nearest = int(np.argmin(distances))
        return self.known_[nearest].id if distances[nearest] <= self.settings.gate else NOBODY

    def observe(self, person: int, looks: Array) -> int | None:
        """One face of short-time person ``person``: his known id once his votes have
        decided (a new one if they match nobody), else None."""
        identity = self.identities_.get(person)
        if identity is None:
            identity = self._vote(person, looks)
        else:
            self._known(identity).looks.append(looks)
        return identity

    def forget(self, person: int) -> None:
        """A short-time person is forgotten; who he was stays known."""
        self.identities_.pop(person, None)
        self._votes.pop(person, None)

    def _vote(self, person: int, looks: Array) -> int | None:
        s = self.settings
        votes = self._votes.setdefault(person, deque(maxlen=s.votes))
        votes.append((self.identify(looks), looks))
        if len(votes) < s.votes:
            return None
        ranked = Counter(v for v, _ in votes).most_common(2)
        leader, count = ranked[0]
        second = ranked[1][1] if len(ranked) > 1 else 0
        if count - second < s.margin:
            return None
        measured = [m for _, m in votes]
        if leader == NOBODY:
            leader = max((k.id for k in self.known_), default=0) + 1
            self.known_.append(Known(leader, deque(measured, maxlen=s.kept)))
        else:
            self._known(leader).looks.extend(measured)
        self.identities_[person] = leader
        del self._votes[person]
        return leader

    def _known(self, identity: int) -> Known:
        return next(k for k in self.known_ if k.id == identity)

    def to_dict(self) -> dict[str, Any]:
        """Who is known, and the mean of each of his measures (None where never measured)."""
        return {
            "measures": list(MEASURES),
            "known": [
                {"id": k.id, "mean": [None if np.isnan(x) else round(float(x), 4) for x in k.mean]}
                for k in self.known_
            ],
        }

    @classmethod
    def from_dict(cls, data: Any, settings: Settings | None = None) -> LongTimeMemory:
        """A memory from :meth:`to_dict`'s document, each known person with his means as
        one measurement.  Raises ValueError, naming what is wrong, for anything else."""
        memory = cls(settings or Settings())
        try:
            if list(data["measures"]) != list(MEASURES):
                raise ValueError(f"measures must be {list(MEASURES)}, found {data['measures']}")
            for entry in data["known"]:
                mean = np.array([np.nan if x is None else float(x) for x in entry["mean"]])
                if mean.shape != (len(MEASURES),):
                    raise ValueError(f"person {entry['id']} has {len(mean)} measures")
                memory.known_.append(Known(int(entry["id"]),
                                           deque([mean], maxlen=memory.settings.kept)))  # fmt: skip
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a long-time memory: missing or wrong {exc}") from exc
        return memory
