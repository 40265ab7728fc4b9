"""The geometry types of ``schemas/common.xsd`` that every family shares, and
:func:`check_unique`, the uniqueness check the schemas leave to the models."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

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

    @classmethod
    def of(cls, xyz: Any) -> Vec3:
        """From a sequence or array of three numbers."""
        x, y, z = (float(v) for v in xyz)
        return cls(x=x, y=y, z=z)

    def to_numpy(self) -> NDArray[np.float64]:
        return np.array([self.x, self.y, self.z])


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

    @classmethod
    def from_matrix(cls, matrix: NDArray[np.float64]) -> Pose:
        """From a 4×4 homogeneous transform with an orthonormal rotation."""
        r = np.asarray(matrix, dtype=float)[:3, :3]
        # Shepperd's method: divide by the largest of the four components, for precision.
        trace = float(np.trace(r))
        i = int(np.argmax([trace, r[0, 0], r[1, 1], r[2, 2]]))
        vec = np.empty(3)
        if i == 0:
            w = np.sqrt(1.0 + trace) / 2
            vec[:] = (r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
            vec /= 4 * w
        else:
            a, b, c = i - 1, i % 3, (i + 1) % 3
            vec[a] = np.sqrt(1.0 + 2 * r[a, a] - trace) / 2
            vec[b] = (r[b, a] + r[a, b]) / (4 * vec[a])
            vec[c] = (r[c, a] + r[a, c]) / (4 * vec[a])
            w = (r[c, b] - r[b, c]) / (4 * vec[a])
        x, y, z = (float(v) for v in vec)
        w = float(w)
        if w < 0:  # one of the two equal quaternions, with w ≥ 0
            w, x, y, z = -w, -x, -y, -z
        return cls(
            position=Vec3.of(np.asarray(matrix)[:3, 3]), orientation=Quaternion(w=w, x=x, y=y, z=z)
        )

    def to_matrix(self) -> NDArray[np.float64]:
        """The 4×4 homogeneous transform; the quaternion is normalised first."""
        q = self.orientation
        w, x, y, z = np.array([q.w, q.x, q.y, q.z]) / np.linalg.norm([q.w, q.x, q.y, q.z])
        out = np.eye(4)
        out[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        out[:3, 3] = self.position.to_numpy()
        return out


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
