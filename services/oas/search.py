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
from common.messages.scene import HsiRange
from services.oas import vision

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
    return sorted(
        (s for s, count in _sightings(looks, within) if count >= need),
        key=lambda s: (-s[0], s[1]),
    )


def settled(
    looks: list[list[Vector]], total: int, within: float = 0.1, least: int | None = None
) -> bool:
    """Whether the newest ``looks`` of ``total`` already decide :func:`persistent`: every
    place they show is seen often enough, or can no longer be, whatever the older looks
    show, and a place only those show cannot be seen often enough.  Then the older looks
    need no search (with three looks, when the two newest agree)."""
    need = least if least is not None else total // 2 + 1
    remaining = total - len(looks)
    return remaining < need and all(
        count >= need or count + remaining < need for _, count in _sightings(looks, within)
    )


def _sightings(looks: list[list[Vector]], within: float) -> list[tuple[tuple[int, int], int]]:
    """Each place of the looks as (look, index) of its newest sighting, and in how many
    looks it is seen (within ``within`` metres)."""
    seen: list[tuple[int, int]] = []  # newest sighting of each place, newest look first
    for look in range(len(looks) - 1, -1, -1):
        for index, p in enumerate(looks[look]):
            if not any(np.linalg.norm(p - looks[k][i]) <= within for k, i in seen):
                seen.append((look, index))

    def count(k: int, i: int) -> int:
        return sum(any(np.linalg.norm(looks[k][i] - q) <= within for q in look) for look in looks)

    return [((k, i), count(k, i)) for k, i in seen]


def warm_up() -> None:
    """Run each step of a search once, on a small made-up look: a blue box standing
    before a wall.

    numpy and OpenCV set up much of what a search uses on its first call; the first
    request took twice as long as the next ones.  The node calls this before it says it
    is ready, so that the first user waits no longer than the others.
    """
    width, height, f = 64, 48, 60.0
    image = np.full((height, width, 3), 128, np.uint8)
    image[20:32, 28:38] = (200, 60, 40)  # BGR: blue
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    depth = np.where((u > 28) & (u < 38) & (v > 20) & (v < 32), 1.2, 2.0)
    points = np.stack([(u - 32) * depth / f, (v - 24) * depth / f, depth], axis=-1)
    view = View(image, np.eye(4), (f, f, 32.0, 24.0), points.reshape(-1, 3))
    mask = vision.attention_map(image, HsiRange(h_min=200, h_max=260, s_min=0.3, s_max=1,
                                                i_min=0.1, i_max=1))  # fmt: skip
    looks = []
    for region in vision.regions(mask):
        measured = measure(view, region.box, mask)
        plausible(measured, np.zeros(3))
        vision.dominant_hsi(region.box.crop(image), region.pixels)
        looks.append([measured.position] if measured is not None else [])
    box = Box(26, 18, 14, 16)
    vision.find_template(image, box.crop(image), roi=Box(0, 0, width, height))
    vision.segment(image, box)
    place = pointed_at(Pointing(np.zeros(3), np.array([0.0, 0.0, 1.0])), view.points)
    settled(looks, 2)
    persistent(looks)
    choose([p for look in looks for p in look], view, relation="left of", target=place)
