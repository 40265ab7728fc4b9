"""OAS family (``urn:hri:oas:1``): requests to the object attention system and its answers.

``OasRequest`` asks it to attend to, learn or detect an object (or to cancel),
``OasResult`` answers one request, and ``OasState`` reports each transition of its
finite state machine (seed, Fig. 5).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from common.arrays import Array
from common.binding import attr, element
from common.messages import Answer, Message, register
from common.messages.geometry import Vec3

NS = "urn:hri:oas:1"

#: The states of the OAS finite state machine: Object Alertness (idle), Input Analysis,
#: Object Detection, User Callback, Object Analysis, Visual Attention, Object Store.
OasStateName = Literal["ObjAlert", "IA", "ObjDet", "UCB", "ObjAna", "VisAtt", "ObjStor"]
#: How a request ended, or what a user callback asks: ``ambiguous`` (which one?),
#: ``need_info`` (tell me more) and ``not_found`` (before the second search) are callbacks.
OasOutcome = Literal["found", "not_found", "ambiguous", "need_info", "cancelled", "failed"]


@register
class OasRequest(Message):
    """What the OAS should do; ``id`` comes back as the ``corr`` of the OasResult.

    Attributes
    ----------
    kind : {"attend", "learn", "detect", "describe", "cancel"}
        ``describe`` and ``cancel`` continue the request ``episode``: what the user told
        more (an answer to a callback), or that they give up.
    cue : {"gesture", "none"}, optional
        ``gesture`` when the words ("this", "that") announce a pointing gesture.
    object_type, colour : str, optional
        What the user said of the object, e.g. ``cup``, ``blue``.
    owner : str, optional
        Whose the object is, e.g. ``Britta``.
    relation : str, optional
        ``left of`` or ``right of``: which of several candidates ("the left one").
    episode : str, optional
        The id of the request a ``describe`` or ``cancel`` continues.
    description : str, optional
        The user's words, e.g. "this is my blue cup".
    """

    TAG: ClassVar[str] = "OasRequest"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "oas"

    id: str = attr()
    kind: Literal["attend", "learn", "detect", "describe", "cancel"] = attr()
    cue: Literal["gesture", "none"] | None = attr(default=None)
    object_type: str | None = attr(default=None)
    colour: str | None = attr(default=None)
    owner: str | None = attr(default=None)
    relation: str | None = attr(default=None)
    episode: str | None = attr(default=None)
    description: str | None = element(default=None)


@register
class OasResult(Answer):
    """The answer to one OasRequest.

    Attributes
    ----------
    outcome : {"found", "not_found", "ambiguous", "need_info", "cancelled", "failed"}
    object : str, optional
        Id of the object in the scene model.
    confidence : float, optional
        In [0, 1].
    position : Vec3, optional
        Centre of the object, metres, in the robot frame ``base``.
    view : Array, optional
        The object's image patch, uint8 ``(H, W, 3)`` (bgr8).
    reason : str, optional
        Why it was not found, or what is ambiguous.
    callback : bool, optional
        True when the OAS waits in its User Callback state for the user's answer.
    """

    TAG: ClassVar[str] = "OasResult"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "oas"
    MAX_BYTES: ClassVar[int] = 1024 * 1024

    outcome: OasOutcome = attr()
    object: str | None = attr(default=None)
    confidence: float | None = attr(default=None)
    callback: bool | None = attr(default=None)
    position: Vec3 | None = element(default=None)
    view: Array | None = element(default=None)
    reason: str | None = element(default=None)


@register
class OasState(Message):
    """The state the OAS state machine entered, the request it serves and the trigger."""

    TAG: ClassVar[str] = "OasState"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "oas"

    state: OasStateName = attr()
    request: str | None = attr(default=None)
    trigger: str | None = attr(default=None)
