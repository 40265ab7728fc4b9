"""Scene family (``urn:hri:scene:1``): the scene model, the robot's active memory of objects.

``SceneObject`` is one stored object as a document of its own; ``SceneQuery`` asks for
objects (an XPath over the stored documents, or a match on fields) and ``SceneObjects``
answers it; ``SceneEvent`` tells that an object was inserted, updated or removed;
``SceneWrite`` changes the store and ``SceneAck`` says it is committed; ``Convert`` and
``Converted`` ask the modality converter (seed lines 8593–8647).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from common.arrays import Array
from common.binding import XmlModel, attr, element
from common.messages import Answer, Message, register
from common.messages.geometry import Vec3, check_unique

NS = "urn:hri:scene:1"


class Symbolic(XmlModel):
    """What the user told about the object, in words (e.g. ``blue``, "on the table",
    "favourite")."""

    colour: str | None = attr(default=None)
    relation: str | None = attr(default=None)
    shape: str | None = attr(default=None)
    description: str | None = attr(default=None)


class Hsi(XmlModel):
    """Dominant colour: hue ``h`` in degrees [0, 360], saturation and intensity in [0, 1]."""

    h: float = attr()
    s: float = attr()
    i: float = attr()


class Visual(XmlModel):
    """What the robot saw of the object.

    Attributes
    ----------
    frame : str
        Frame of ``position``, e.g. ``base``.
    hsi : Hsi, optional
    position : Vec3, optional
        Centre of the object, metres.
    views : list of Array
        0 to 8 image patches, uint8 ``(H, W, 3)`` (bgr8).
    """

    frame: str = attr()
    hsi: Hsi | None = element(default=None)
    position: Vec3 | None = element(default=None)
    views: list[Array] = element(default_factory=list, tag="view")


class _ObjectFields(XmlModel):
    """The fields of one object, declared once for SceneObjectBody and SceneObject.

    SceneObject needs them on the root beside the header, so it cannot hold a body as a
    child; it inherits them instead.  Neither class derives from the other, so a root
    document (with its header) can never be put where a body is expected.
    """

    id: str = attr()
    type: str = attr()
    owner: str | None = attr(default=None)
    name: str | None = attr(default=None)
    created: float = attr()
    updated: float = attr()
    symbolic: Symbolic = element()
    visual: Visual | None = element(default=None)


class SceneObjectBody(_ObjectFields):
    """One object of the scene model, inside SceneObjects and SceneEvent.

    Attributes
    ----------
    id : str
        Given by the scene model, unique within it.
    type : str
        e.g. ``cup``, ``mug``, ``ball``.
    owner : str, optional
    name : str, optional
        What the user calls it, e.g. "favourite cup".
    created, updated : float
        Stamps, seconds.
    symbolic : Symbolic
    visual : Visual, optional
    """


@register
class SceneObject(Message, _ObjectFields):
    """One object as a document of its own: the body's fields plus the header."""

    TAG: ClassVar[str] = "SceneObject"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"
    MAX_BYTES: ClassVar[int] = 1024 * 1024

    def body(self) -> SceneObjectBody:
        """The object without the header, to put in SceneObjects or a SceneEvent."""
        return SceneObjectBody(**{name: getattr(self, name) for name in _OBJECT_FIELDS})

    @classmethod
    def from_body(
        cls, body: SceneObjectBody, *, stamp: float, seq: int = 0, source: str = ""
    ) -> SceneObject:
        """The object as a document of its own, with the given header."""
        fields = {name: getattr(body, name) for name in _OBJECT_FIELDS}
        return cls(stamp=stamp, seq=seq, source=source, **fields)


_OBJECT_FIELDS = tuple(_ObjectFields.model_fields)


class Match(XmlModel):
    """Objects whose fields equal every attribute given."""

    type: str | None = attr(default=None)
    colour: str | None = attr(default=None)
    owner: str | None = attr(default=None)
    relation: str | None = attr(default=None)


@register
class SceneQuery(Message):
    """Which objects? Exactly one of ``xpath`` and ``match``.

    Attributes
    ----------
    id : str
        Comes back as the ``corr`` of SceneObjects.
    limit : int, optional
        Most objects to return, 1 to 1000.
    xpath : str, optional
        An XPath 1.0 predicate over the stored SceneObject documents.
    match : Match, optional
    """

    TAG: ClassVar[str] = "SceneQuery"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"

    id: str = attr()
    limit: int | None = attr(default=None)
    xpath: str | None = element(default=None)
    match: Match | None = element(default=None)

    @model_validator(mode="after")
    def _one_of(self) -> SceneQuery:
        # The schema's xs:choice: checked here too so a bad query fails where it is built.
        if (self.xpath is None) == (self.match is None):
            raise ValueError("a SceneQuery has exactly one of xpath and match")
        return self


@register
class SceneObjects(Answer):
    """The objects that answer one SceneQuery (0 to 1000, ids unique)."""

    TAG: ClassVar[str] = "SceneObjects"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"
    MAX_BYTES: ClassVar[int] = 4 * 1024 * 1024

    objects: list[SceneObjectBody] = element(default_factory=list, tag="object")

    @model_validator(mode="after")
    def _check_ids(self) -> SceneObjects:
        check_unique((obj.id for obj in self.objects), "object id")
        return self


@register
class SceneEvent(Message):
    """An object was inserted, updated or removed; ``object`` is it after the change."""

    TAG: ClassVar[str] = "SceneEvent"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"
    MAX_BYTES: ClassVar[int] = 1024 * 1024

    kind: Literal["insert", "update", "remove"] = attr()
    object_id: str = attr()
    object: SceneObjectBody | None = element(default=None)


@register
class SceneWrite(Message):
    """A change to the scene model.

    Attributes
    ----------
    id : str
        Comes back as the ``corr`` of the SceneAck.
    op : {"insert", "update", "remove"}
    object_id : str, optional
        The object to update or remove.
    object : SceneObjectBody, optional
        For insert and update.  The scene model gives the id, created and updated stamps
        of an insert; an update keeps the id and created stamp.
    """

    TAG: ClassVar[str] = "SceneWrite"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"
    MAX_BYTES: ClassVar[int] = 1024 * 1024

    id: str = attr()
    op: Literal["insert", "update", "remove"] = attr()
    object_id: str | None = attr(default=None)
    object: SceneObjectBody | None = element(default=None)

    @model_validator(mode="after")
    def _fields_of_op(self) -> SceneWrite:
        if self.op in ("insert", "update") and self.object is None:
            raise ValueError(f"a SceneWrite {self.op} needs an object")
        if self.op in ("update", "remove") and self.object_id is None:
            raise ValueError(f"a SceneWrite {self.op} needs an object_id")
        if self.op == "remove" and self.object is not None:
            raise ValueError("a SceneWrite remove takes no object")
        return self


@register
class SceneAck(Answer):
    """The outcome of a SceneWrite: ``committed`` only once it is on disk."""

    TAG: ClassVar[str] = "SceneAck"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"

    outcome: Literal["committed", "not_found", "refused"] = attr()
    object_id: str | None = attr(default=None)
    reason: str | None = element(default=None)


class HsiRange(XmlModel):
    """Colours with hue from ``h_min`` up to ``h_max`` degrees (round through 360 when
    ``h_min > h_max``: 330..20 is the reds), saturation and intensity in their ranges."""

    h_min: float = attr()
    h_max: float = attr()
    s_min: float = attr()
    s_max: float = attr()
    i_min: float = attr()
    i_max: float = attr()

    def contains(self, hsi: Hsi) -> bool:
        if self.h_min <= self.h_max:
            hue = self.h_min <= hsi.h <= self.h_max
        else:
            hue = hsi.h >= self.h_min or hsi.h <= self.h_max
        return hue and self.s_min <= hsi.s <= self.s_max and self.i_min <= hsi.i <= self.i_max


@register
class Convert(Message):
    """Ask the modality converter, or teach it.

    Attributes
    ----------
    id : str
    predicate : str
        The feature, e.g. ``colour`` or ``relation``.
    symbolic : str, optional
        The feature in words (``blue``, ``under``).
    hsi : Hsi, optional
        The feature as seen (a colour).
    want : {"symbolic", "visual"}
        The form the asking module needs.
    learn : bool, optional
        With both ``symbolic`` and ``hsi``: store that this colour has this name.
    """

    TAG: ClassVar[str] = "Convert"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"

    id: str = attr()
    predicate: str = attr()
    symbolic: str | None = attr(default=None)
    want: Literal["symbolic", "visual"] = attr()
    learn: bool | None = attr(default=None)
    hsi: Hsi | None = element(default=None)

    @model_validator(mode="after")
    def _something_to_convert(self) -> Convert:
        if self.symbolic is None and self.hsi is None:
            raise ValueError("a Convert needs symbolic or hsi")
        if self.learn and (self.symbolic is None or self.hsi is None):
            raise ValueError("learning needs both symbolic and hsi")
        return self


@register
class Converted(Answer):
    """The converter's answer: the seed's three cases, or that it learned.

    Attributes
    ----------
    outcome : {"found", "no_equivalent", "unknown", "learned"}
    symbolic : str, optional
        The feature in words (when words were wanted and found).
    range : HsiRange, optional
        The colours the word covers (when a colour's visual value was wanted).
    rule : str, optional
        The visual form of a relation, e.g. ``O1.z < O2.z``.
    """

    TAG: ClassVar[str] = "Converted"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "scene"

    outcome: Literal["found", "no_equivalent", "unknown", "learned"] = attr()
    predicate: str = attr()
    symbolic: str | None = attr(default=None)
    rule: str | None = attr(default=None)
    range: HsiRange | None = element(default=None)
