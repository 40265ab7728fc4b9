"""Config family (``urn:hri:config:1``): quality parameters that flow up to a running service.

``TrackerConfig`` retunes the body tracker; absent attributes and parts keep their value.
``ConfigAck`` answers a TrackerConfig that carries an id.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from common.binding import XmlModel, attr, element
from common.messages import Answer, Message, register
from common.messages.body import PartName
from common.messages.geometry import check_unique

NS = "urn:hri:config:1"


class PartConfig(XmlModel):
    """How one body part is fitted: ``off``, ``coarse`` or ``fine``, and its weight."""

    name: PartName = attr()
    granularity: Literal["off", "coarse", "fine"] = attr()
    weight: float | None = attr(default=None)


@register
class TrackerConfig(Message):
    """New settings for the body tracker named by ``target``.

    Attributes
    ----------
    target : str
        The service the settings are for.
    id : str, optional
        When given, the service acknowledges with this id.
    max_iterations : int, optional
        Most fit iterations per frame, 1 to 1000.
    min_change : float, optional
        The fit stops when an iteration moves the model less than this, metres.
    weight_3d, weight_face, weight_hand : float, optional
        Weights of the point cloud, the face and the hands in the fit.
    stature : float, optional
        The tracked person's height, 0.5 to 2.05 metres: the body model is scaled to it.
    artificial_ratio : float, optional
        Ratio of artificial (joint) correspondences to measured points, in [0, 1]
        (about 0.4 to 0.7 works).
    parts : list of PartConfig
        0 to 10, one per part at most.
    """

    TAG: ClassVar[str] = "TrackerConfig"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "config"

    target: str = attr()
    id: str | None = attr(default=None)
    max_iterations: int | None = attr(default=None)
    min_change: float | None = attr(default=None)
    weight_3d: float | None = attr(default=None)
    weight_face: float | None = attr(default=None)
    weight_hand: float | None = attr(default=None)
    stature: float | None = attr(default=None)
    artificial_ratio: float | None = attr(default=None)
    parts: list[PartConfig] = element(default_factory=list, tag="part")

    @model_validator(mode="after")
    def _check_parts(self) -> TrackerConfig:
        check_unique((part.name for part in self.parts), "part name")
        return self


@register
class ConfigAck(Answer):
    """What became of the TrackerConfig ``corr``: ``applied``, or refused with a reason."""

    TAG: ClassVar[str] = "ConfigAck"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "config"

    applied: bool = attr()
    reason: str | None = element(default=None)
