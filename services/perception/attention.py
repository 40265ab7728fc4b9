"""Person attention: voice validation (seed Fig. 5) and the short-time person memory (Fig. 6).

BIRON's person tracking (seed lines 4395–4470) works without wide-range sensors: the
camera sees a slice of the room, the microphones hear all of it.

* **Voice validation.**  A sound source is not trusted for being heard: it is trusted when
  a face is found in its direction.  A source out of the camera's view waits until it comes
  into sight; a source in view must show a face within a number of detections (on average
  two seconds in the seed) or it is marked not trustworthy, for as long as it persists.
* **Person memory.**  A person is an anchor, *grounded* while faces are assigned to it.
  When it stops being grounded, where it was decides: a trusted person who stood still
  when the view left them is *memorized* (the robot may return to them); one who walked
  off, or was never trusted, is forgotten.  A memorized person whose place comes back into
  view is *reentered* and must be detected again within 3 s (the camera needs about a
  second to adjust focus and gain), else it is forgotten: they left while the robot
  looked elsewhere.  A grounded person not detected although in view gets the same 3 s.

Both machines are explicit transition tables (:data:`VOICE_TRANSITIONS`,
:data:`MEMORY_TRANSITIONS`) over the events of one camera frame.  Azimuths are world
directions in radians, positive to the left; stamps are seconds.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


def angle_between(a: float, b: float) -> float:
    """|a − b| on the circle, radians in [0, π]."""
    return float(abs((a - b + np.pi) % (2 * np.pi) - np.pi))


@dataclass(frozen=True)
class View:
    """The camera's horizontal field of view: where it looks and how wide it sees."""

    azimuth: float
    half_width: float

    def holds(self, azimuth: float, margin: float = 0.0) -> bool:
        """True when ``azimuth`` lies at least ``margin`` inside the view's edges."""
        return angle_between(azimuth, self.azimuth) <= self.half_width - margin


@dataclass(frozen=True)
class Percept:
    """A face seen in one frame: its direction and, when the depth is known, its place."""

    azimuth: float
    position: Vector | None = None


@dataclass(frozen=True)
class Settings:
    """The thresholds of both machines.

    Parameters
    ----------
    gate : float
        Radians a face may lie from a source or a person and still be theirs: "regions
        close to the memorized position" cope with slight movements (seed §VI).
    trials : int
        Frames in view without a face before a source is not trusted (seed: "an
        adjustable number of trials", about 2 s: 30 frames at the camera's 15 Hz).
    persist : float
        Seconds of silence after which a source is gone (a new sound there starts anew).
    reentry : float
        Seconds a person in view may go undetected before being forgotten (seed: 3 s).
    margin : float
        Radians inside the view's edge a place must lie to count as in view: a face at
        the very edge is cut off.
    walking : float
        Speed, m/s (or its angular equivalent at ``distance``), above which a person is
        moving rather than standing.
    distance : float
        Metres assumed between robot and person when a face has no depth (seed: 1.1 m).
    smoothing : float
        Weight of the newest displacement in the speed estimate.
    """

    gate: float = np.radians(10.0)
    trials: int = 30
    persist: float = 2.0
    reentry: float = 3.0
    margin: float = np.radians(2.0)
    walking: float = 0.3
    distance: float = 1.1
    smoothing: float = 0.5


# -- voice validation (Fig. 5) --------------------------------------------------------------


class Validation(StrEnum):
    PENDING = "pending"  # heard, its direction not yet in view
    CHECKING = "checking"  # in view, looking for a face
    TRUSTED = "trusted"
    UNTRUSTED = "untrusted"


class Look(StrEnum):
    """What one frame shows in a source's direction."""

    FACE = "face"
    NO_FACE = "no face"
    OUT_OF_VIEW = "out of view"


@dataclass
class Source:
    """A sound source followed over time."""

    id: int
    azimuth: float
    heard: float  # stamp of the last chunk it was heard in
    state: Validation = Validation.PENDING
    trials: int = 0  # frames in view without a face


def _trial(source: Source, settings: Settings) -> Validation:
    source.trials += 1
    return Validation.UNTRUSTED if source.trials >= settings.trials else Validation.CHECKING


VoiceRule = Callable[[Source, Settings], Validation]

#: (state, what the frame shows) → the next state, or the rule that decides it.  Trusted
#: and untrusted hold for as long as the source persists.
VOICE_TRANSITIONS: dict[tuple[Validation, Look], Validation | VoiceRule] = {
    (Validation.PENDING, Look.FACE): Validation.TRUSTED,
    (Validation.PENDING, Look.NO_FACE): _trial,
    (Validation.PENDING, Look.OUT_OF_VIEW): Validation.PENDING,
    (Validation.CHECKING, Look.FACE): Validation.TRUSTED,
    (Validation.CHECKING, Look.NO_FACE): _trial,
    (Validation.CHECKING, Look.OUT_OF_VIEW): Validation.PENDING,  # the head turned away
    **{(s, look): s for s in (Validation.TRUSTED, Validation.UNTRUSTED) for look in Look},
}


class VoiceValidator:
    """Fig. 5: which sound sources are people speaking.

    :meth:`hear` follows the sources of each audio chunk; :meth:`see` moves each source's
    validation on by what a camera frame shows in its direction.

    Attributes
    ----------
    sources_ : list of Source
        The sources heard within the last ``persist`` seconds.
    """

    def __init__(self, settings: Settings | None = None) -> None:
        self.settings = settings or Settings()
        self.sources_: list[Source] = []
        self._ids = itertools.count(1)

    def hear(self, stamp: float, azimuths: Sequence[float]) -> list[Source]:
        """The sources of one chunk, each matched to the one followed in its direction."""
        s = self.settings
        self.sources_ = [src for src in self.sources_ if stamp - src.heard <= s.persist]
        out = []
        for i, source in _assign(azimuths, self.sources_, s.gate):
            azimuth = azimuths[i]
            if source is None:
                source = Source(next(self._ids), azimuth, stamp)
                self.sources_.append(source)
            source.azimuth, source.heard = azimuth, stamp
            out.append(source)
        return out

    def see(self, view: View, faces: Sequence[float]) -> None:
        """Move every source on by one frame with ``faces`` (their azimuths) in ``view``."""
        s = self.settings
        for source in self.sources_:
            if not view.holds(source.azimuth, s.margin):
                look = Look.OUT_OF_VIEW
            elif any(angle_between(f, source.azimuth) <= s.gate for f in faces):
                look = Look.FACE
            else:
                look = Look.NO_FACE
            step = VOICE_TRANSITIONS[source.state, look]
            source.state = step(source, s) if callable(step) else step

    def trusted(self) -> list[Source]:
        return [src for src in self.sources_ if src.state is Validation.TRUSTED]


# -- person memory (Fig. 6) -----------------------------------------------------------------


class Anchor(StrEnum):
    GROUNDED = "grounded"  # faces are assigned to it
    MEMORIZED = "memorized"  # out of view, kept to return to
    REENTERED = "reentered"  # its place is in view: detected in time or forgotten
    FORGOTTEN = "forgotten"


class Sight(StrEnum):
    """What one frame tells of a person."""

    DETECTED = "detected"
    OUT_OF_VIEW = "out of view"
    IN_VIEW = "in view"  # their place is in view, no face assigned


@dataclass
class Person:
    """An anchor: a person the robot knows of."""

    id: int
    azimuth: float
    position: Vector | None
    seen: float  # stamp of the last face assigned
    since: float  # stamp the current state began
    state: Anchor = Anchor.GROUNDED
    trusted: bool = False  # their voice was validated by their face
    speed: float = 0.0  # m/s, smoothed
    moving: bool = False  # faster than walking pace


def _keep_if_trusted_and_standing(person: Person, now: float, s: Settings) -> Anchor:
    return Anchor.MEMORIZED if person.trusted and not person.moving else Anchor.FORGOTTEN


def _wait_for_reentry(person: Person, now: float, s: Settings) -> Anchor:
    return Anchor.REENTERED if now - person.since < s.reentry else Anchor.FORGOTTEN


MemoryRule = Callable[[Person, float, Settings], Anchor]

#: (state, what the frame tells) → the next state, or the rule that decides it (Fig. 6).
MEMORY_TRANSITIONS: dict[tuple[Anchor, Sight], Anchor | MemoryRule] = {
    **{(a, Sight.DETECTED): Anchor.GROUNDED for a in Anchor if a is not Anchor.FORGOTTEN},
    (Anchor.GROUNDED, Sight.OUT_OF_VIEW): _keep_if_trusted_and_standing,
    (Anchor.GROUNDED, Sight.IN_VIEW): Anchor.REENTERED,
    (Anchor.MEMORIZED, Sight.OUT_OF_VIEW): Anchor.MEMORIZED,
    (Anchor.MEMORIZED, Sight.IN_VIEW): Anchor.REENTERED,
    (Anchor.REENTERED, Sight.IN_VIEW): _wait_for_reentry,
    (Anchor.REENTERED, Sight.OUT_OF_VIEW): _keep_if_trusted_and_standing,
}


class PersonMemory:
    """Fig. 6: the people the robot knows of, seen or not.

    :meth:`update` takes one camera frame: its view, the faces it shows and the trusted
    sound sources.  Faces go to the nearest person within the gate (a new person
    otherwise); every person then moves on by :data:`MEMORY_TRANSITIONS`.

    Attributes
    ----------
    persons_ : list of Person
        The grounded, memorized and reentered persons.
    forgotten_ : list of Person
        Those forgotten in the last update.
    """

    def __init__(self, settings: Settings | None = None) -> None:
        self.settings = settings or Settings()
        self.persons_: list[Person] = []
        self.forgotten_: list[Person] = []
        self._ids = itertools.count(1)

    def update(
        self,
        stamp: float,
        view: View,
        faces: Sequence[Percept],
        voices: Sequence[float] = (),
    ) -> list[Person]:
        """The persons after a frame at ``stamp``; ``voices``: azimuths of trusted sources."""
        s = self.settings
        detected: set[int] = set()
        for i, person in _assign([f.azimuth for f in faces], self.persons_, s.gate):
            face = faces[i]
            if person is None:
                person = Person(next(self._ids), face.azimuth, face.position, stamp, stamp)
                self.persons_.append(person)
            else:
                self._move(person, stamp, face)
            detected.add(person.id)
        for person in self.persons_:
            if any(angle_between(v, person.azimuth) <= s.gate for v in voices):
                person.trusted = True
            if person.id in detected:
                sight = Sight.DETECTED
            elif view.holds(person.azimuth, s.margin):
                sight = Sight.IN_VIEW
            else:
                sight = Sight.OUT_OF_VIEW
            step = MEMORY_TRANSITIONS[person.state, sight]
            state = step(person, stamp, s) if callable(step) else step
            if state is not person.state:
                person.state, person.since = state, stamp
        self.forgotten_ = [p for p in self.persons_ if p.state is Anchor.FORGOTTEN]
        self.persons_ = [p for p in self.persons_ if p.state is not Anchor.FORGOTTEN]
        return self.persons_

    def _move(self, person: Person, stamp: float, percept: Percept) -> None:
        """The person's new place and smoothed speed (Euclidean when both places have
        depth, else the arc at the assumed distance)."""
        s = self.settings
        dt = stamp - person.seen
        if dt > 0:
            if percept.position is not None and person.position is not None:
                step = float(np.linalg.norm(percept.position - person.position))
            else:
                step = angle_between(percept.azimuth, person.azimuth) * s.distance
            person.speed += s.smoothing * (step / dt - person.speed)
            person.moving = person.speed > s.walking
        person.azimuth, person.seen = percept.azimuth, stamp
        if percept.position is not None:
            person.position = percept.position


Known = TypeVar("Known", Source, Person)


def _assign(
    azimuths: Sequence[float], known: Sequence[Known], gate: float
) -> list[tuple[int, Known | None]]:
    """Each azimuth's index with the known source or person nearest it within ``gate``
    (each taken once, nearest pairs first), or None."""
    pairs = sorted(
        (angle_between(a, k.azimuth), i, j)
        for i, a in enumerate(azimuths)
        for j, k in enumerate(known)
    )
    taken: dict[int, Known] = {}
    used: set[int] = set()
    for distance, i, j in pairs:
        if distance <= gate and i not in taken and j not in used:
            taken[i] = known[j]
            used.add(j)
    return [(i, taken.get(i)) for i in range(len(azimuths))]
