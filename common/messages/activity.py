"""Activity family (``urn:hri:activity:1``): what a person is doing.

``ActivityState`` carries the output of every per-activity network for one person in one
frame; ``ActivityEvent`` says that a recognised activity began or ended.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from common.binding import XmlModel, attr, element
from common.messages import Message, register
from common.messages.geometry import check_unique

NS = "urn:hri:activity:1"


class Output(XmlModel):
    """The network output for one activity.

    Attributes
    ----------
    activity : str
        e.g. ``wave``, ``bow``, ``clap``, ``sit`` (the 11 activities of the seed's Table I).
    value : float
        Network output in [0, 1].
    firing : bool
        True while the output is over its threshold.
    """

    activity: str = attr()
    value: float = attr()
    firing: bool = attr()


@register
class ActivityState(Message):
    """The recogniser's outputs for one person (1 to 32), and what it recognises now."""

    TAG: ClassVar[str] = "ActivityState"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "activity"

    person: int = attr()
    recognised: str | None = attr(default=None)
    outputs: list[Output] = element(tag="output")

    @model_validator(mode="after")
    def _check_activities(self) -> ActivityState:
        check_unique((output.activity for output in self.outputs), "activity")
        return self


@register
class ActivityEvent(Message):
    """An activity of a person began or ended.

    Attributes
    ----------
    intent_class : int, optional
        Class of gesture of the intent: (1) absent or directed to objects, (2) incidentally
        expressive, (3) symbolic, (4) interactional, (5) deictic.
    structural : str, optional
        Structural group, by the body parts that perform it (e.g. ``arm_activity``).
    functional : str, optional
        Functional group, by what it is for (e.g. ``social``, ``commanding``).
    """

    TAG: ClassVar[str] = "ActivityEvent"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "activity"

    person: int = attr()
    activity: str = attr()
    phase: Literal["began", "ended"] = attr()
    confidence: float = attr()
    intent_class: int | None = attr(default=None)
    structural: str | None = attr(default=None)
    functional: str | None = attr(default=None)
