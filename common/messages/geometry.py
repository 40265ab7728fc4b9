"""The geometry types of ``schemas/common.xsd`` that every family shares, and
:func:`check_unique`, the uniqueness check the schemas leave to the models."""

from __future__ import annotations

from collections.abc import Iterable

from common.binding import XmlModel, attr, element


def check_unique(values: Iterable[object], what: str) -> None:
    """Raise ``ValueError`` naming the first value that occurs twice.

    The schemas leave uniqueness to the models: with ``xs:unique``, libxml2 reports an
    invalid key value as "No precomputed value available" instead of the value's own
    error, so every invalid id or name would be refused with an unreadable reason.
    """
    seen: set[object] = set()
    for value in values:
        if value in seen:
            raise ValueError(f"{what} {value!r} occurs twice")
        seen.add(value)


class Vec3(XmlModel):
    """A point or vector, metres (or unitless for a direction), in the document's frame."""

    x: float = attr()
    y: float = attr()
    z: float = attr()


class Quaternion(XmlModel):
    """An orientation as a unit quaternion ``w + xi + yj + zk``."""

    w: float = attr()
    x: float = attr()
    y: float = attr()
    z: float = attr()


class Pose(XmlModel):
    """Position in metres and orientation, in the document's frame."""

    position: Vec3 = element()
    orientation: Quaternion = element()


class Point2(XmlModel):
    """A point in image coordinates, pixels."""

    u: float = attr()
    v: float = attr()


class Box2(XmlModel):
    """An axis-aligned image box, pixels: top-left corner (u, v) and size."""

    u: float = attr()
    v: float = attr()
    width: float = attr()
    height: float = attr()
