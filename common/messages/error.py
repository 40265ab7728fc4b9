"""The ``Error`` document (``urn:hri:error:1``): what a service says about input it refused."""

from __future__ import annotations

from typing import ClassVar, Literal

from common.binding import attr, element
from common.messages import Message, register

NS = "urn:hri:error:1"

ErrorCode = Literal[
    "malformed",
    "hostile",
    "oversized",
    "invalid",
    "unexpected",
    "unknown",
    "overflow",
    "timeout",
    "refused",
    "internal",
]


@register
class Error(Message):
    """A refused input: on which key, why (``code``, ``reason``), and its first bytes."""

    TAG: ClassVar[str] = "Error"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "error"

    code: ErrorCode = attr()
    key: str = attr()
    corr: str | None = attr(default=None)
    reason: str = element()
    excerpt: str | None = element(default=None)
