"""Truth family (``urn:hri:truth:1``): the ground truth of the simulated world.

``ActivityLabel`` says what a person does in a frame and in which segment of the
sequence (seed lines 6700–6712: initialisation, activity, finalisation);
``WorldObjects`` says where the objects are.  The other truths reuse the documents of the
services they grade (``BodyModel``, ``Track2D``, ``Face``, ``Hand``, ``Gesture``,
``Speakers``), so that a grader compares like with like.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from common.binding import XmlModel, attr, element
from common.messages import Message, Spatial, register
from common.messages.geometry import Pose, check_unique

NS = "urn:hri:truth:1"

SegmentPhase = Literal["initialisation", "activity", "finalisation"]


@register
class ActivityLabel(Message):
    """What one person does in this frame.

    Attributes
    ----------
    person : int
        Id of the person in the world.
    activity : str
        One of the 11 activities of the seed's Table I, ``point`` or ``idle``.
    phase : {"initialisation", "activity", "finalisation"}
    subject, sequence : str, optional
        Who performs it and which sequence of the data set the frame belongs to.
    """

    TAG: ClassVar[str] = "ActivityLabel"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "truth"

    person: int = attr()
    activity: str = attr()
    phase: SegmentPhase = attr()
    subject: str | None = attr(default=None)
    sequence: str | None = attr(default=None)


class WorldObject(XmlModel):
    """One object, a solid of revolution standing on its base.

    Attributes
    ----------
    id, type, colour : str
        e.g. ``cup-blue``, ``cup``, ``blue``.
    radius, height : float
        Largest radius and height, metres.
    owner : str, optional
    pose : Pose
        Centre of the base, in the document's frame.
    """

    id: str = attr()
    type: str = attr()
    colour: str = attr()
    radius: float = attr()
    height: float = attr()
    owner: str | None = attr(default=None)
    pose: Pose = element()


@register
class WorldObjects(Spatial):
    """Every object of the world (0 to 64)."""

    TAG: ClassVar[str] = "WorldObjects"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "truth"

    objects: list[WorldObject] = element(default_factory=list, tag="object")

    @model_validator(mode="after")
    def _check_ids(self) -> WorldObjects:
        check_unique((item.id for item in self.objects), "object id")
        return self
