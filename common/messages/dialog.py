"""Dialog family (``urn:hri:dialog:1``): ``Utterance`` from a user, ``Reply`` from the robot."""

from __future__ import annotations

from typing import ClassVar, Literal

from common.binding import attr, element
from common.messages import Answer, Message, register

NS = "urn:hri:dialog:1"


@register
class Utterance(Message):
    """What a user said, as text; ``id`` comes back as the ``corr`` of the Reply."""

    TAG: ClassVar[str] = "Utterance"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "dialog"

    id: str = attr()
    user: str | None = attr(default=None)
    text: str = element()


@register
class Reply(Answer):
    """What the robot answers to one utterance, as it would say it."""

    TAG: ClassVar[str] = "Reply"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "dialog"

    act: Literal["inform", "ask", "confirm", "refuse"] = attr()
    text: str = element()
