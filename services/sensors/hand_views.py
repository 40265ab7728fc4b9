"""Close-range views of a hand that shows postures and moves: the seed's gesture experiments.

Brèthes et al. (seed lines 2600–2680) track a hand in front of a cluttered background
while its posture (the number of open fingers, their Fig. 5) and its motion (roughly
horizontal, roughly vertical, stationary with the hand's shivering) change, and compare
the mixed-state CONDENSATION's posture and motion model with a ground truth.  The
simulated world's camera sees a hand at 5–15 pixels, where fingers cannot be told (the
seed says as much of its ToF sensor, lines 88–92), so this module renders the close view
the seed's experiments used: a right hand, palm towards the camera and fingers up, on a
sleeve that comes in from the bottom of the image, over a room of coloured blocks.

Every sequence is deterministic in its seed: :func:`gesture_sequence` scripts segments of
a posture and a motion, and each :class:`HandView` carries the truth: the palm's centre
and width (the hand's frame: fingers and thumb are placed in palm widths from it), the
posture, the motion and the hand's skin mask.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import cv2
import numpy as np
from numpy.typing import NDArray

Image = NDArray[np.uint8]
Array = NDArray[np.float64]

FINGERS = ("thumb", "index", "middle", "ring", "little")
#: The postures by their open fingers (the seed's templates "depending on the number of
#: open fingers").
POSTURES: Mapping[str, frozenset[str]] = MappingProxyType(
    {
        "fist": frozenset(),
        "one": frozenset({"index"}),
        "two": frozenset({"index", "middle"}),
        "three": frozenset({"index", "middle", "ring"}),
        "four": frozenset({"index", "middle", "ring", "little"}),
        "five": frozenset(FINGERS),
    }
)
MOTIONS = ("horizontal", "vertical", "stationary")
SIZE = (320, 240)  # width, height: the robot's colour camera

# The hand in palm widths from the palm's centre, image axes (v down).  Fingers: the
# base's u, the open length and the tilt from upright (radians, positive outwards).
_PALM_HALF = (0.5, 0.55)
_FINGER = {"index": (-0.36, 0.80, -0.07), "middle": (-0.12, 0.90, 0.0),
           "ring": (0.12, 0.84, 0.07), "little": (0.36, 0.64, 0.16)}  # fmt: skip
_FINGER_RADIUS = 0.105
_KNUCKLE = 0.1  # how far a folded finger shows above the palm
_THUMB_BASE = (-0.42, 0.2)
_THUMB_OPEN = (-0.95, -0.3)  # its tip when open
_THUMB_FOLDED = (0.0, 0.0)  # across the palm
_THUMB_RADIUS = 0.12
_WRIST = 0.36  # half its width; the sleeve is wider
_SUPERSAMPLE = 4


@dataclass(frozen=True)
class HandView:
    """One frame and its truth.

    Attributes
    ----------
    image : ndarray (240, 320, 3) uint8, BGR
    mask : ndarray (240, 320) bool
        The hand's skin (palm, fingers, thumb and the wrist above the sleeve).
    centre : (float, float)
        The palm's centre, pixels.
    width : float
        The palm's width, pixels.
    posture : str
        A key of :data:`POSTURES`.
    motion : str
        One of :data:`MOTIONS`.
    """

    image: Image
    mask: NDArray[np.bool_]
    centre: tuple[float, float]
    width: float
    posture: str
    motion: str


@dataclass(frozen=True)
class Look:
    """How one sequence's hand and room look: BGR colours and the palm's width."""

    skin: tuple[int, int, int]
    sleeve: tuple[int, int, int]
    width: float
    gain: float  # the room's light


def clutter(rng: np.random.Generator, size: tuple[int, int] = SIZE) -> Image:
    """A cluttered room: a wall of a random tone under blocks, discs and bars of many colours."""
    width, height = size
    image = np.empty((height, width, 3), np.uint8)
    image[:] = rng.integers(60, 200, 3)
    for _ in range(70):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        u, v = int(rng.integers(0, width)), int(rng.integers(0, height))
        a, b = int(rng.integers(4, 45)), int(rng.integers(4, 45))
        kind = rng.integers(3)
        if kind == 0:
            cv2.rectangle(image, (u, v), (u + a, v + b), colour, -1)
        elif kind == 1:
            cv2.ellipse(image, (u, v), (a // 2, b // 2), float(rng.uniform(0, 180)), 0, 360,
                        colour, -1)  # fmt: skip
        else:
            cv2.line(image, (u, v), (u + a, v + b - 22), colour, int(rng.integers(1, 5)))
    return image


def draw_hand(
    size: tuple[int, int], centre: tuple[float, float], width: float, posture: str
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """The hand's coverage (skin) and the sleeve's, each in [0, 1] per pixel (anti-aliased
    by drawing at four times the resolution).

    Raises
    ------
    ValueError
        An unknown posture, or a palm narrower than 8 pixels.
    """
    if posture not in POSTURES:
        raise ValueError(f"unknown posture {posture!r}; known: {', '.join(POSTURES)}")
    if width < 8:
        raise ValueError(f"the palm must be at least 8 pixels wide, found {width}")
    w, h = size[0] * _SUPERSAMPLE, size[1] * _SUPERSAMPLE
    scale = width * _SUPERSAMPLE
    u0, v0 = centre[0] * _SUPERSAMPLE, centre[1] * _SUPERSAMPLE

    def at(x: float, y: float) -> tuple[int, int]:
        return round(u0 + x * scale), round(v0 + y * scale)

    def capsule(layer: Image, a: tuple[float, float], b: tuple[float, float], r: float) -> None:
        cv2.line(layer, at(*a), at(*b), 255, max(1, round(2 * r * scale)))

    skin = np.zeros((h, w), np.uint8)
    sleeve = np.zeros((h, w), np.uint8)
    open_fingers = POSTURES[posture]
    hx, hy = _PALM_HALF
    corner = 0.16
    # the palm: a rectangle with rounded corners
    cv2.rectangle(skin, at(-hx + corner, -hy), at(hx - corner, hy), 255, -1)
    cv2.rectangle(skin, at(-hx, -hy + corner), at(hx, hy - corner), 255, -1)
    for cx, cy in ((-1, -1), (1, -1), (-1, 1), (1, 1)):
        centre_xy = at(cx * (hx - corner), cy * (hy - corner))
        cv2.circle(skin, centre_xy, round(corner * scale), 255, -1)
    # the wrist, then the sleeve down to the image's bottom
    cv2.rectangle(skin, at(-_WRIST, hy - 0.1), at(_WRIST, hy + 0.45), 255, -1)
    bottom = (h - v0) / scale + 1.0
    cv2.rectangle(sleeve, at(-_WRIST - 0.12, hy + 0.4), at(_WRIST + 0.12, bottom), 255, -1)
    for name, (x, length, tilt) in _FINGER.items():
        reach = length if name in open_fingers else _KNUCKLE
        base = (x, -hy + _FINGER_RADIUS)
        tip = (x + reach * np.sin(tilt), -hy + _FINGER_RADIUS - reach * np.cos(tilt))
        capsule(skin, base, tip, _FINGER_RADIUS)
    tip = _THUMB_OPEN if "thumb" in open_fingers else _THUMB_FOLDED
    capsule(skin, _THUMB_BASE, tip, _THUMB_RADIUS)
    sleeve[skin > 0] = 0

    def shrink(layer: Image) -> NDArray[np.float32]:
        return cv2.resize(layer, size, interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0

    return shrink(skin), shrink(sleeve)


def compose(
    room: Image,
    centre: tuple[float, float],
    posture: str,
    look: Look,
    rng: np.random.Generator,
    noise: float = 4.0,
) -> tuple[Image, NDArray[np.bool_]]:
    """The room with the hand in it, shaded and with sensor noise, and the hand's mask."""
    height, width = room.shape[:2]
    skin, sleeve = draw_hand((width, height), centre, look.width, posture)
    rows = np.arange(height, dtype=np.float32)[:, None]
    # light from above: the fingertips a little brighter than the wrist
    shade = 1.1 - 0.2 * np.clip((rows - centre[1]) / (2 * look.width) + 0.5, 0, 1)
    image = room.astype(np.float32) * look.gain
    for layer, colour, shading in ((skin, look.skin, shade), (sleeve, look.sleeve, 1.0)):
        paint = np.asarray(colour, np.float32) * look.gain * np.asarray(shading)[..., None]
        image = image * (1 - layer[..., None]) + paint * layer[..., None]
    image += rng.normal(0.0, noise, image.shape).astype(np.float32)
    return np.clip(image, 0, 255).astype(np.uint8), skin > 0.5


def gesture_sequence(seed: int, frames: int = 200) -> list[HandView]:
    """A hand changing posture and motion every 20–40 frames, over its own room.

    A moving hand goes at 2–4.5 pixels a frame along its axis and turns at the view's
    margins, wavering by about a pixel across it; a stationary one shivers by about a pixel.
    Each segment changes the posture, the motion or both.
    """
    rng = np.random.default_rng(seed)
    room = clutter(rng)
    look = Look(
        skin=(int(rng.integers(70, 130)), int(rng.integers(120, 165)), int(rng.integers(175, 235))),
        sleeve=tuple(int(c) for c in rng.integers(20, 200, 3)),  # type: ignore[arg-type]
        width=float(rng.uniform(30, 40)),
        gain=float(rng.uniform(0.85, 1.15)),
    )
    width, height = SIZE
    low = np.array([0.22 * width, 0.5 * height])
    high = np.array([0.78 * width, 0.72 * height])
    position = rng.uniform(low, high)
    posture, motion = str(rng.choice(list(POSTURES))), str(rng.choice(MOTIONS))
    out: list[HandView] = []
    while len(out) < frames:
        length = int(rng.integers(20, 41))
        axis = {"horizontal": 0, "vertical": 1}.get(motion)
        speed = float(rng.uniform(2.0, 4.5)) * rng.choice([-1.0, 1.0])
        waver = rng.uniform(0, 2 * np.pi, 2)
        for k in range(min(length, frames - len(out))):
            shiver = 0.8 * np.sin(0.9 * k + waver) + rng.normal(0.0, 0.3, 2)
            if axis is not None:
                step = position[axis] + speed
                if not low[axis] <= step <= high[axis]:
                    speed = -speed
                position[axis] += speed
                shiver[axis] = 0.0
            centre = (float(position[0] + shiver[0]), float(position[1] + shiver[1]))
            image, mask = compose(room, centre, posture, look, rng)
            out.append(HandView(image, mask, centre, look.width, posture, motion))
        change = rng.integers(3)  # the posture, the motion, or both
        if change != 1:
            posture = str(rng.choice([p for p in POSTURES if p != posture]))
        if change != 0:
            motion = str(rng.choice([m for m in MOTIONS if m != motion]))
    return out
