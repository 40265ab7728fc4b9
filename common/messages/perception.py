"""Perception family (``urn:hri:perception:1``): what the 2D perception services see.

``Track2D`` (Zivkovic ellipse trackers), ``Face``, ``Hand``, ``Gesture`` (pointing
rays and the objects they may designate) and ``Speakers`` (sound source directions),
all in the frame the document names (e.g. ``camera``).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from common.binding import XmlModel, attr, element
from common.messages import Spatial, register
from common.messages.geometry import Box2, Point2, Vec3, check_unique

NS = "urn:hri:perception:1"


# -- Track2D -------------------------------------------------------------------


class Ellipse(XmlModel):
    """State s = [θ, scale_x, scale_y, skew] of a Zivkovic ellipse tracker (seed eqs. 2-3).

    Attributes
    ----------
    u, v : float
        The centre θ, pixels.
    scale_x, scale_y, skew : float
        Cholesky factor ``U = [[scale_x, skew], [0, scale_y]]`` of the region's
        second-moment matrix ``V = Uᵀ U``, pixels; the scales are > 0.
    """

    u: float = attr()
    v: float = attr()
    scale_x: float = attr()
    scale_y: float = attr()
    skew: float = attr()


class Track(XmlModel):
    """One tracked image region; ``id`` is stable while the track lives."""

    id: int = attr()
    confidence: float = attr()
    label: str | None = attr(default=None)
    ellipse: Ellipse = element()
    box: Box2 | None = element(default=None)


@register
class Track2D(Spatial):
    """The 2D tracks of one image (0 to 32)."""

    TAG: ClassVar[str] = "Track2D"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    tracks: list[Track] = element(default_factory=list, tag="track")

    @model_validator(mode="after")
    def _check_ids(self) -> Track2D:
        check_unique((item.id for item in self.tracks), "track id")
        return self


# -- Face ----------------------------------------------------------------------

Gaze = Literal["toward", "left", "right", "away", "unknown"]


class FaceEntry(XmlModel):
    """One detected face.

    Attributes
    ----------
    gaze : {"toward", "left", "right", "away", "unknown"}
        Gaze class; ``toward`` is looking at the robot.
    box : Box2
        Image box of the face, pixels.
    position : Vec3, optional
        Centre of the face, metres, in the document's frame.
    """

    id: int = attr()
    confidence: float = attr()
    gaze: Gaze = attr()
    box: Box2 = element()
    position: Vec3 | None = element(default=None)


@register
class Face(Spatial):
    """The faces of one image (0 to 16)."""

    TAG: ClassVar[str] = "Face"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    faces: list[FaceEntry] = element(default_factory=list, tag="face")

    @model_validator(mode="after")
    def _check_ids(self) -> Face:
        check_unique((item.id for item in self.faces), "face id")
        return self


# -- Hand ----------------------------------------------------------------------


class HandEntry(XmlModel):
    """One detected hand.

    Attributes
    ----------
    side : {"left", "right", "unknown"}
        Which of the person's hands.
    posture : str, optional
        Hand shape, e.g. ``open``, ``fist``, ``point``.
    box : Box2, optional
        Image box, pixels.
    centre : Point2
        Centre of the palm, pixels.
    position : Vec3, optional
        Centre of the palm, metres, in the document's frame.
    """

    id: int = attr()
    side: Literal["left", "right", "unknown"] = attr()
    confidence: float = attr()
    posture: str | None = attr(default=None)
    box: Box2 | None = element(default=None)
    centre: Point2 = element()
    position: Vec3 | None = element(default=None)


@register
class Hand(Spatial):
    """The hands of one image (0 to 8)."""

    TAG: ClassVar[str] = "Hand"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    hands: list[HandEntry] = element(default_factory=list, tag="hand")

    @model_validator(mode="after")
    def _check_ids(self) -> Hand:
        check_unique((item.id for item in self.hands), "hand id")
        return self


# -- Gesture -------------------------------------------------------------------


class Target(XmlModel):
    """An object the pointing ray may designate, with its probability."""

    object: str = attr()
    probability: float = attr()


@register
class Gesture(Spatial):
    """The gesture a person makes now.

    Attributes
    ----------
    kind : {"pointing", "waving", "beckoning", "none"}
    person : int
        Track id of the person.
    origin : Vec3, optional
        Start of the pointing ray (the hand), metres.
    direction : Vec3, optional
        Direction of the pointing ray, a unit vector.
    image_position : Point2, optional
        The hand in the colour image, pixels.
    image_direction : float, optional
        The pointing direction in the colour image, radians, ``atan2(dv, du)``.
    targets : list of Target
        Objects the ray may designate (0 to 16).
    """

    TAG: ClassVar[str] = "Gesture"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    kind: Literal["pointing", "waving", "beckoning", "none"] = attr()
    confidence: float = attr()
    person: int = attr()
    origin: Vec3 | None = element(default=None)
    direction: Vec3 | None = element(default=None)
    image_position: Point2 | None = element(default=None)
    targets: list[Target] = element(default_factory=list, tag="target")
    image_direction: float | None = attr(default=None)


# -- Speakers ------------------------------------------------------------------


class Speaker(XmlModel):
    """One sound source.

    Attributes
    ----------
    azimuth : float
        Direction, radians in [-π, π], positive to the left.
    voice : bool
        True when a face was found in that direction: a person speaks.
    person : int, optional
        Track id of the person speaking, when known.
    validation : {"pending", "checking", "trusted", "untrusted"}, optional
        Where the voice validation (seed Fig. 5) stands with the source.
    """

    azimuth: float = attr()
    confidence: float = attr()
    voice: bool = attr()
    person: int | None = attr(default=None)
    validation: Literal["pending", "checking", "trusted", "untrusted"] | None = attr(default=None)


@register
class Speakers(Spatial):
    """The sound sources localised in one audio window (0 to 8)."""

    TAG: ClassVar[str] = "Speakers"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    speakers: list[Speaker] = element(default_factory=list, tag="speaker")


# -- Persons -------------------------------------------------------------------


class PersonEntry(XmlModel):
    """A person the memory knows of (seed Fig. 6).

    Attributes
    ----------
    state : {"grounded", "memorized", "reentered"}
        Seen now; out of view and kept; or back in view and awaiting a face (3 s).
    azimuth : float
        Direction last seen in, radians, positive to the left.
    trusted : bool
        Their voice was validated by their face.
    moving : bool
        Walking rather than standing when last seen.
    last_seen : float
        Stamp of the last face assigned, seconds.
    known : int, optional
        Who the long-time memory says the person is (stable across departures and runs).
    position : Vec3, optional
        Where the face was last seen, metres, when its depth was known.
    """

    id: int = attr()
    state: Literal["grounded", "memorized", "reentered"] = attr()
    azimuth: float = attr()
    trusted: bool = attr()
    moving: bool = attr()
    last_seen: float = attr()
    known: int | None = attr(default=None)
    position: Vec3 | None = element(default=None)


class ForgottenEntry(XmlModel):
    """A person the memory forgot in this frame."""

    id: int = attr()


@register
class Persons(Spatial):
    """The person memory after one camera frame (0 to 32 persons)."""

    TAG: ClassVar[str] = "Persons"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "perception"

    persons: list[PersonEntry] = element(default_factory=list, tag="person")
    forgotten: list[ForgottenEntry] = element(default_factory=list, tag="forgotten")

    @model_validator(mode="after")
    def _check_ids(self) -> Persons:
        check_unique((p.id for p in self.persons), "person id")
        return self
