"""System family (``urn:hri:system:1``): the supervisor's view of its services."""

from __future__ import annotations

from typing import ClassVar, Literal

from common.binding import XmlModel, attr, element
from common.messages import Message, register

NS = "urn:hri:system:1"

ServiceStateName = Literal[
    "pending", "starting", "ready", "backoff", "failed", "stopping", "stopped"
]


class ServiceFields(XmlModel):
    """One supervised service: its state, process and restart history."""

    name: str = attr()
    state: ServiceStateName = attr()
    pid: int | None = attr(default=None)
    restarts: int = attr(default=0)
    started: float | None = attr(default=None)
    since: float = attr()
    exit_code: int | None = attr(default=None)
    reason: str | None = attr(default=None)


class ServiceEntry(ServiceFields):
    """A ``service`` element of ``SystemState``."""


@register
class ServiceStatus(Message, ServiceFields):
    """One service's entry as a document of its own, published when it changes."""

    TAG: ClassVar[str] = "ServiceStatus"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "system"


@register
class SystemState(Message):
    """Every service the supervisor runs, published on each change and on request."""

    TAG: ClassVar[str] = "SystemState"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "system"
    MAX_BYTES: ClassVar[int] = 256 * 1024

    robot: str = attr()
    host: str = attr()
    phase: Literal["starting", "running", "stopping"] = attr()
    router: str | None = attr(default=None)
    services: list[ServiceEntry] = element(tag="service", default_factory=list)
