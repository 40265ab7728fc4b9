"""Where the OAS looks and which candidate it takes (seed lines 7620–7745).

The geometry of one search, between the gesture, the cameras and the image operations of
:mod:`services.oas.vision`:

- a :class:`~common.imaging.View` is one look: the colour image, where the camera was,
  and the time-of-flight points in the world frame;
- :func:`pointed_at` follows the pointing ray to the first surface the points show, the
  place the user refers to; :func:`look_at` turns the camera towards it and
  :func:`roi_around` is the region of interest there;
- :func:`measure` gives a candidate its position and physical size from the points, and
  :func:`plausible` keeps the candidates that can be an object on a table;
- :func:`choose` narrows several candidates by the pointing ray and by a relation the
  user gave ("the left one").

Pure functions of arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from common.imaging import Box, View

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class Pointing:
    """A pointing ray in the world frame: the hand and the unit direction it points in."""

    origin: Vector
    direction: Vector


def pointed_at(
    pointing: Pointing,
    points: NDArray[np.float64],
    *,
    spread: float = np.radians(8.0),
    near: float = 0.2,
    far: float = 3.0,
    min_points: int = 4,
) -> Vector | None:
    """The first surface along the pointing ray: where the user refers to.

    The points inside a cone of half-angle ``spread`` around the ray, between ``near``
    (past the hand and arm) and ``far`` metres from the hand, are what the ray meets; the
    median of the nearest of them (within 10 cm of the nearest) is the place.  ``None``
    when fewer than ``min_points`` lie in the cone.
    """
    way = points - pointing.origin
    along = way @ pointing.direction
    ahead = (along > near) & (along < far)
    if not ahead.any():
        return None
    way, along, cand = way[ahead], along[ahead], points[ahead]
    off = np.linalg.norm(way - np.outer(along, pointing.direction), axis=1)
    inside = off <= np.tan(spread) * along
    if int(inside.sum()) < min_points:
        return None
    along, cand = along[inside], cand[inside]
    first = along <= along.min() + 0.10
    return np.asarray(np.median(cand[first], axis=0), dtype=np.float64)


def look_at(camera_position: Vector, target: Vector) -> tuple[float, float]:
    """Pan (left +) and tilt (up +) that put ``target`` on the optical axis, radians."""
    d = np.asarray(target, float) - np.asarray(camera_position, float)
    return float(np.arctan2(d[1], d[0])), float(np.arctan2(d[2], np.hypot(d[0], d[1])))


def roi_around(view: View, target: Vector, size: float = 0.5) -> Box | None:
    """The square region of interest ``size`` metres wide around ``target`` in the image,
    clipped to it; ``None`` when the camera does not see the target."""
    u, v, z = view.project(target)
    if not view.sees(target):
        return None
    half = view.intrinsics[0] * size / z / 2
    box = Box(round(u - half), round(v - half), round(2 * half), round(2 * half))
    return box.clipped(*view.size)


@dataclass(frozen=True)
class Measured:
    """A candidate's place in the world: centre, width and height, and how far what is
    right above it lies behind it (metres; infinite when nothing is measured there)."""

    position: Vector
    width: float
    height: float
    clearance: float


def measure(view: View, box: Box, mask: NDArray[np.bool_] | None = None) -> Measured | None:
    """The world position of what ``box`` shows (on ``mask``'s pixels, when given), its
    size at that depth and its clearance."""
    position = view.position_of(box, mask)
    if position is None:
        return None
    _, _, z = view.project(position)
    fx, fy = view.intrinsics[0], view.intrinsics[1]
    strip = max(box.height // 2, 3)
    above = view.depths_in(Box(box.u, box.v - strip, box.width, strip))
    clearance = float(np.median(above)) - z if len(above) else float("inf")
    return Measured(position, box.width * z / fx, box.height * z / fy, clearance)


def plausible(
    measured: Measured | None,
    camera_position: Vector,
    *,
    size: tuple[float, float] = (0.03, 0.35),
    reach: float = 3.5,
    clearance: float = 0.1,
) -> bool:
    """A candidate that can be an object standing on something: between ``size`` metres
    wide and high, at most ``reach`` metres from the robot, and with at least
    ``clearance`` metres of depth between it and what is right above it (not a picture
    on a wall, not a person's trousers)."""
    if measured is None:
        return False
    small, large = size
    distance = float(np.linalg.norm(measured.position[:2] - np.asarray(camera_position)[:2]))
    return (
        small <= measured.width <= large
        and small <= measured.height <= large
        and distance <= reach
        and measured.clearance >= clearance
    )


def choose(
    positions: list[Vector],
    view: View,
    *,
    relation: str | None = None,
    target: Vector | None = None,
    context: float = 0.3,
) -> list[int]:
    """The candidates that remain after the user's cues, by index into ``positions``.

    A relation "left of" / "right of" alone ("the left one") takes the leftmost or
    rightmost as the robot sees them.  The place a pointing ray meets (``target``, see
    :func:`pointed_at`) keeps the candidates within ``context`` metres of it and takes
    the nearest.  Without a cue every candidate remains.
    """
    indices = list(range(len(positions)))
    if target is not None and indices:
        distance = [float(np.linalg.norm(np.asarray(p) - target)) for p in positions]
        inside = [i for i in indices if distance[i] <= context]
        indices = [min(inside, key=lambda i: distance[i])] if inside else []
    if relation in ("left of", "right of") and len(indices) > 1:
        across = {i: view.project(positions[i])[0] for i in indices}
        pick = min if relation == "left of" else max
        indices = [pick(indices, key=lambda i: across[i])]
    return indices


def persistent(
    looks: list[list[Vector]], within: float = 0.1, least: int | None = None
) -> list[tuple[int, int]]:
    """The places seen in at least ``least`` of the looks (default: a majority), each as
    (look, index) of its newest sighting: what stays is an object, what comes for one image
    (a passing person's parallax) or goes for one (a noisy frame) does not count."""
    need = least if least is not None else len(looks) // 2 + 1
    seen: list[tuple[int, int]] = []  # newest sighting of each place, newest look first
    for look in range(len(looks) - 1, -1, -1):
        for index, p in enumerate(looks[look]):
            if not any(np.linalg.norm(p - looks[k][i]) <= within for k, i in seen):
                seen.append((look, index))
    count = [
        sum(any(np.linalg.norm(looks[k][i] - q) <= within for q in look) for look in looks)
        for k, i in seen
    ]
    return sorted(
        (s for s, c in zip(seen, count, strict=True) if c >= need), key=lambda s: (-s[0], s[1])
    )
