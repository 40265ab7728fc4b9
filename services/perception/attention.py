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

Since the robot hears all around but sees ahead, any sound it has not judged yet that
lies out of view turns its head there for a look (:class:`HeadPolicy`, seed lines
4430–4437): the voice validation then decides.

Both machines are explicit transition tables (:data:`VOICE_TRANSITIONS`,
:data:`MEMORY_TRANSITIONS`) over the events of one camera frame; :class:`PersonAttention`
runs the three together.  Azimuths are world
directions in radians, positive to the left; stamps are seconds.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from common.messages.perception import FaceEntry
from common.messages.sensors import CameraInfo
from services.perception.identities import LongTimeMemory
from services.perception.speakers import Geometry

Vector = NDArray[np.float64]


def wrap(angle: float) -> float:
    """``angle`` in [−π, π)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def angle_between(a: float, b: float) -> float:
    """|a − b| on the circle, radians in [0, π]."""
    return abs(wrap(a - b))


def _nearest(azimuth: float, candidates: Sequence[float], gate: float) -> int | None:
    """Index of the candidate nearest ``azimuth`` within ``gate``, if any."""
    distances = [angle_between(c, azimuth) for c in candidates]
    best = int(np.argmin(distances)) if distances else None
    return best if best is not None and distances[best] <= gate else None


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
    """A face seen in one frame: its direction, its place when the depth is known, and its
    measures for the long-time memory (:func:`~services.perception.identities.looks_of`)."""

    azimuth: float
    position: Vector | None = None
    looks: Vector | None = None


def view_of_camera(camera: CameraInfo) -> View:
    """The horizontal field of view of a camera with a pose, in the world."""
    _, axis = camera.ray(camera.cx, camera.cy)
    return View(float(np.arctan2(axis[1], axis[0])), float(np.arctan(camera.width / 2 / camera.fx)))


def pan_towards(camera: CameraInfo, azimuth: float) -> float:
    """The head's pan that looks towards world ``azimuth``: the view's azimuth less the
    base's heading (``camera.pan`` is the head's pan now)."""
    heading = view_of_camera(camera).azimuth - (camera.pan or 0.0)
    return wrap(azimuth - heading)


#: Width of a face's skin, metres (the simulated people's: 0.13–0.16 m), for its distance
#: when the depth is not known (as the seed's long-time memory uses a known face size).
FACE_WIDTH = 0.15


def percept_of(camera: CameraInfo, face: FaceEntry) -> Percept:
    """A face of ``camera``'s image (its box; its position, if any, in the camera's
    optical frame) as the person memory reads it: direction and place in the world, the
    place from the face's width when no depth came with it."""
    origin, direction = camera.ray(
        face.box.u + face.box.width / 2, face.box.v + face.box.height / 2
    )
    if face.position is not None and camera.pose is not None:
        pose = camera.pose.to_matrix()
        position = pose[:3, :3] @ face.position.to_numpy() + pose[:3, 3]
    else:
        depth = camera.fx * FACE_WIDTH / max(face.box.width, 1.0)  # along the optical axis
        _, axis = camera.ray(camera.cx, camera.cy)
        position = origin + direction * depth / float(direction @ axis)
    return Percept(float(np.arctan2(direction[1], direction[0])), position)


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
    heads : (float, float)
        Metres above the floor a face may be (a child's sitting to a tall adult's
        standing): a skin-coloured patch of the floor or the table is no face.
    window : float
        Seconds the speed is measured over: a face cut by the image's edge shifts its
        centre by a few pixels a frame, a walk goes on.
    """

    gate: float = np.radians(10.0)
    trials: int = 30
    persist: float = 2.0
    reentry: float = 3.0
    margin: float = np.radians(2.0)
    walking: float = 0.6
    distance: float = 1.1
    heads: tuple[float, float] = (0.8, 2.2)
    window: float = 0.5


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
    face: float | None = None  # azimuth of the face last found in its direction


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
    validation on by what a camera frame shows in its direction.  A face placed in the
    room is in a source's direction when a mouth there would sound from where the source
    does: the localiser's azimuths assume a mouth 1.1 m away, and the face's place gives
    the "more precise calculation" of seed lines 4386–4388 (a mouth 3 m away at 70°, 1.5 m
    high, is heard 15° wider).

    Parameters
    ----------
    settings : Settings
    microphones : Geometry
        The localiser's geometry.

    Attributes
    ----------
    sources_ : list of Source
        The sources heard within the last ``persist`` seconds.
    """

    def __init__(
        self, settings: Settings | None = None, microphones: Geometry | None = None
    ) -> None:
        self.settings = settings or Settings()
        self.microphones = microphones or Geometry()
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

    def see(self, view: View, faces: Sequence[Percept]) -> None:
        """Move every source on by one frame with ``faces`` in ``view``."""
        s = self.settings
        heard_from = [self._heard_from(f) for f in faces]
        for source in self.sources_:
            near = _nearest(source.azimuth, heard_from, s.gate)
            if not view.holds(source.azimuth, s.margin):
                look = Look.OUT_OF_VIEW
            elif near is not None:
                look = Look.FACE
                source.face = faces[near].azimuth
            else:
                look = Look.NO_FACE
            step = VOICE_TRANSITIONS[source.state, look]
            source.state = step(source, s) if callable(step) else step

    def trusted(self) -> list[Source]:
        return [src for src in self.sources_ if src.state is Validation.TRUSTED]

    def _heard_from(self, face: Percept) -> float:
        """The azimuth the localiser gives a mouth at the face's place (its own azimuth
        when the place is unknown)."""
        if face.position is None:
            return face.azimuth
        delay = self.microphones.delay_at(face.position)
        return float(self.microphones.azimuth(delay))


class HeadPolicy:
    """Where person attention turns the head: to the newest sound out of view whose
    validation is pending and that is still heard ("a short turn of its head to the
    corresponding direction looking for potential communication partners", seed lines
    4435–4437) — unless a trusted voice is speaking: the robot stays with the person
    talking to it (and so ignores the localiser's faint second peaks while they talk).

    Attributes
    ----------
    target_ : Source or None
        The source the head was last turned to.
    """

    def __init__(self, settings: Settings | None = None, speaking: float = 0.5) -> None:
        self.settings = settings or Settings()
        self.speaking = speaking  # seconds since a source was heard: it still sounds
        self.target_: Source | None = None

    def look(self, stamp: float, sources: Sequence[Source], view: View) -> float | None:
        """The azimuth to turn to at ``stamp``, or None to leave the head as it is
        (nothing new to look at, already turning to it, or listening to a voice)."""
        if any(
            src.state is Validation.TRUSTED and stamp - src.heard <= self.speaking
            for src in sources
        ):
            return None
        unseen = [
            src
            for src in sources
            if src.state is Validation.PENDING
            and stamp - src.heard <= self.speaking
            and not view.holds(src.azimuth, self.settings.margin)
        ]
        if not unseen:
            return None
        newest = max(unseen, key=lambda src: src.heard)
        if newest is self.target_:
            return None
        self.target_ = newest
        return newest.azimuth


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
    known: int | None = None  # who the long-time memory says they are
    speed: float = 0.0  # m/s, over the last ``window`` seconds
    moving: bool = False  # faster than walking pace
    track: deque[tuple[float, Percept]] = field(default_factory=deque, repr=False)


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
                person.track.append((stamp, face))
                self.persons_.append(person)
            else:
                self._move(person, stamp, face)
            detected.add(person.id)
        for person in self.persons_:
            if _nearest(person.azimuth, voices, s.gate) is not None:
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
        """The person's new place, and their speed across the view from where they were
        ``window`` seconds ago: the arc at their distance (the assumed one without a
        place).  Across, not in depth: a distance read off a face's width jumps when the
        image's edge or a hand changes the blob, and walking out of view is across it."""
        s = self.settings
        track = person.track
        track.append((stamp, percept))
        while len(track) > 2 and stamp - track[1][0] >= s.window:
            track.popleft()
        then, before = track[0]
        if stamp - then >= s.window / 2:
            distance = (
                s.distance if percept.position is None else float(np.hypot(*percept.position[:2]))
            )
            step = angle_between(percept.azimuth, before.azimuth) * distance
            person.speed = step / (stamp - then)
            person.moving = person.speed > s.walking
        person.azimuth, person.seen = percept.azimuth, stamp
        if percept.position is not None:
            person.position = percept.position


class PersonAttention:
    """Voice validation, person memory and where to turn the head, frame by frame; the
    long-time memory names each person seen whose face carries its measures.

    Attributes
    ----------
    validator : VoiceValidator
    memory : PersonMemory
    policy : HeadPolicy
    identities : LongTimeMemory
    """

    def __init__(
        self,
        settings: Settings | None = None,
        microphones: Geometry | None = None,
        identities: LongTimeMemory | None = None,
    ) -> None:
        self.settings = settings or Settings()
        self.validator = VoiceValidator(self.settings, microphones)
        self.memory = PersonMemory(self.settings)
        self.policy = HeadPolicy(self.settings)
        self.identities = identities or LongTimeMemory()

    def hear(self, stamp: float, azimuths: Sequence[float]) -> list[Source]:
        """The followed source of each azimuth of one audio chunk."""
        return self.validator.hear(stamp, azimuths)

    def see(
        self, stamp: float, view: View, faces: Sequence[Percept], head_free: bool = True
    ) -> float | None:
        """Both machines on by one frame; the azimuth to turn the head to, if any (never
        while the head is not free: another service is using it).  Faces placed outside
        the heights of heads are left out."""
        low, high = self.settings.heads
        faces = [f for f in faces if f.position is None or low <= f.position[2] <= high]
        self.validator.see(view, faces)
        voices = [src.face for src in self.validator.trusted() if src.face is not None]
        self.memory.update(stamp, view, faces, voices)
        for person in self.memory.persons_:  # the long-time memory: who each one seen is
            looks = person.track[-1][1].looks if person.seen == stamp else None
            if looks is not None:
                person.known = self.identities.observe(person.id, looks) or person.known
        for person in self.memory.forgotten_:
            self.identities.forget(person.id)
        return self.policy.look(stamp, self.validator.sources_, view) if head_free else None

    def person_at(self, azimuth: float) -> Person | None:
        """The known person nearest ``azimuth`` within the gate."""
        persons = self.memory.persons_
        near = _nearest(azimuth, [p.azimuth for p in persons], self.settings.gate)
        return None if near is None else persons[near]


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
