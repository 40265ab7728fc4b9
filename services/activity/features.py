"""The features of activity recognition: the seed's Table II, computed online.

The recogniser sees a person as a stream of body models.  From each frame and the frames
before it, :class:`FeatureExtractor` computes the 118 intrinsic features of the seed's
Table II (seed lines 6750–6830) and the extrinsic feature "person holds object" (lines
6747–6755), as one vector per frame, without any segmentation in time (seed §IV).  The
first 45 are the *primitive* set, the raw model data; the others are filtered data
(seed §V): angular and linear velocities, the planarity of a trajectory by PCA,
variances and covariances, periods by frequency analysis, the hands' distance and mean
positions.

Conventions (the seed gives names only):

- Angles, radians.  The torso's are its (pitch forward, roll to the right, heading) in
  the body model's frame, z up; every other part's are the (flexion, abduction, twist)
  of its joint (:func:`common.body.joint_angles`): the head's of the neck, an upper arm's
  of the shoulder, an upper leg's of the hip, a lower arm's of the elbow, a lower leg's of
  the knee.  A degree of freedom the joint does not have (an elbow's abduction, a
  knee's abduction and twist) reads as its fixed value, 0.
- Positions, metres, in the person's own frame: origin at the sacroiliac (the torso's
  origin), z up, y the way the torso faces, x to the person's right.  The head's is its
  centre, a hand's the distal end of the lower arm, a foot's that of the lower leg.
- The body's velocity is the sacroiliac's, in the same axes; every other velocity is the
  rate of change of its angle or position feature (a least-squares slope over the last
  :attr:`Windows.rate` seconds).
- Over the last :attr:`Windows.history` seconds: the planarity of a trajectory is
  ``1 − 3 λ₃ / (λ₁ + λ₂ + λ₃)`` of its PCA (1 in a plane or on a line, 0 for a
  motion as wide in every direction or for barely any); a position's variance is the
  trace of its covariance; the covariance of a left-right pair sums the covariances of their
  coordinates, the left's mirrored (x negated for positions), so that mirror-image
  motions give a positive value and alternating ones a negative value; a period is that
  of the strongest frequency of the signal, in seconds, 0 while the signal barely moves.
  A shoulder's angle is the elevation of the upper arm from the torso's downward axis.
"""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from common.body import JOINT_BY_NAME, PARTS, Matrix, angle_signs, rest_rotation, xyz_angles
from common.messages.body import BodyModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Feature:
    """One feature: its number and row in Table II, and our name for it."""

    number: int
    name: str
    description: str


#: Parts whose angles are features, in Table II's order, with the joint giving them.
ANGLE_PARTS: tuple[tuple[str, str | None], ...] = (
    ("torso", None),
    ("head", "neck"),
    ("upper_arm_left", "shoulder_left"),
    ("upper_arm_right", "shoulder_right"),
    ("upper_leg_left", "hip_left"),
    ("upper_leg_right", "hip_right"),
    ("lower_arm_left", "elbow_left"),
    ("lower_arm_right", "elbow_right"),
    ("lower_leg_left", "knee_left"),
    ("lower_leg_right", "knee_right"),
)
#: Points whose positions are features, in Table II's order: (name, part, end).
POINTS: tuple[tuple[str, str, str], ...] = (
    ("head", "head", "centre"),
    ("right_hand", "lower_arm_right", "distal"),
    ("left_hand", "lower_arm_left", "distal"),
    ("right_foot", "lower_leg_right", "distal"),
    ("left_foot", "lower_leg_left", "distal"),
)
_TORSO_AXES = ("pitch", "roll", "heading")
_JOINT_AXES = ("flexion", "abduction", "twist")
_XYZ = ("x", "y", "z")
#: Signals whose periods are features 102–111, in Table II's order.
PERIODIC = (
    "hand_distance",
    "foot_distance",
    "right_knee_angle",
    "left_knee_angle",
    "right_hip_angle",
    "left_hip_angle",
    "right_elbow_angle",
    "left_elbow_angle",
    "right_shoulder_angle",
    "left_shoulder_angle",
)


def _readable(name: str) -> str:
    return name.replace("_", " ").capitalize()


def _table_ii() -> tuple[Feature, ...]:
    rows: list[tuple[str, list[str]]] = []
    for part, _ in ANGLE_PARTS:
        axes = _TORSO_AXES if part == "torso" else _JOINT_AXES
        side = part.rsplit("_", 1)[-1] if part.endswith(("_left", "_right")) else ""
        label = f"{side} {part.removesuffix('_' + side)}".strip() if side else part
        label = label.replace(" ", "_")
        rows.append((f"{label} angle", [f"{label}_angle_{a}" for a in axes]))
    for point, _, _ in POINTS:
        rows.append((f"{point} position", [f"{point}_position_{a}" for a in _XYZ]))
    for label, names in list(rows[:10]):
        velocity = label.replace("angle", "angular velocity")
        rows.append((velocity, [n.replace("_angle_", "_angular_velocity_") for n in names]))
    rows.append(("body velocity", [f"body_velocity_{a}" for a in _XYZ]))
    for point, _, _ in POINTS[1:]:
        rows.append((f"{point} velocity", [f"{point}_velocity_{a}" for a in _XYZ]))
    for point in ("body", *(p for p, _, _ in POINTS[1:])):
        rows.append((f"{point} position planarity", [f"{point}_position_planarity"]))
    for point in ("right_hand", "left_hand"):
        rows.append((f"{point} position variance", [f"{point}_position_variance"]))
    for pair in ("hand", "foot", "hip", "knee"):
        rows.append((f"{pair} covariance", [f"{pair}_covariance"]))
    for signal in PERIODIC:
        rows.append((f"{signal} period", [f"{signal}_period"]))
    rows.append(("distance between hands", ["hand_distance"]))
    for point in ("right_hand", "left_hand"):
        rows.append((f"mean {point} position", [f"mean_{point}_position_{a}" for a in _XYZ]))
    rows.append(("person holds object", ["holds_object"]))
    out: list[Feature] = []
    for description, names in rows:
        for name in names:
            out.append(Feature(len(out) + 1, name, _readable(description)))
    return tuple(out)


#: Every feature, numbered 1 to 119 as in Table II (119: the extrinsic one).
FEATURES: tuple[Feature, ...] = _table_ii()
FEATURE_BY_NAME: Mapping[str, Feature] = {f.name: f for f in FEATURES}
#: The 118 intrinsic features (Table II).
INTRINSIC: tuple[Feature, ...] = FEATURES[:118]
#: The primitive set: the raw model data, features 1–45.
PRIMITIVE: tuple[Feature, ...] = FEATURES[:45]
#: The extrinsic feature "person holds object", number 119.
HOLDS_OBJECT: Feature = FEATURES[118]


@dataclass(frozen=True)
class BodyFrame:
    """One body model as the features see it.

    Attributes
    ----------
    stamp : float
        Seconds.
    poses : mapping of part name to ndarray (4, 4)
        Each part's frame (origin at its proximal end, z along it) in a frame with z up.
    lengths : mapping of part name to float
        Metres.
    """

    stamp: float
    poses: Mapping[str, Matrix]
    lengths: Mapping[str, float]

    @classmethod
    def of(cls, model: BodyModel) -> BodyFrame:
        """The frame of a BodyModel document."""
        return cls(
            stamp=model.stamp,
            poses={p.name: p.pose.to_matrix() for p in model.parts},
            lengths={p.name: p.length for p in model.parts},
        )


@dataclass(frozen=True)
class Windows:
    """How much of the past the features look at, seconds.

    Attributes
    ----------
    rate : float
        Velocities are slopes over this span.
    history : float
        Planarity, variances, covariances, periods and means are over this span.
    """

    rate: float = 0.34
    history: float = 2.0

    def __post_init__(self) -> None:
        if not 0 < self.rate <= self.history <= 10.0:
            raise ValueError(
                f"windows must satisfy 0 < rate <= history <= 10 s, found rate {self.rate}, "
                f"history {self.history}"
            )


# A signal whose standard deviation stays below this has no period, a trajectory that
# stays this close (RMS) to its mean no planarity (radians or metres).
_STILL = 0.015
# Periods are looked for between this and the history's length, seconds.
_SHORTEST_PERIOD = 0.2
_FFT_LENGTH = 512
_MIRROR = np.array([-1.0, 1.0, 1.0])  # x: across the body


def _heading(rotation: Matrix) -> float:
    """The torso's heading: the angle of its right-pointing x axis about the vertical."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def torso_angles(rotation: Matrix) -> Array:
    """(pitch forward, roll to the right, heading) of the torso, radians.

    ``rotation = Rz(heading) · Ry(roll) · Rx(−pitch)``: a bow tips the spine (z) forward,
    towards the torso's y.
    """
    heading = _heading(rotation)
    roll = float(np.arcsin(np.clip(-rotation[2, 0], -1.0, 1.0)))
    pitch = -float(np.arctan2(rotation[2, 1], rotation[2, 2]))
    return np.array([pitch, roll, heading])


def _rz(angle: float) -> Matrix:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# Columns of a frame's row in the window (see :func:`_row`).
_ANGLES = slice(0, 30)  # (10, 3) in ANGLE_PARTS order, the heading unwrapped over time
_POSITIONS = slice(30, 45)  # (5, 3) in POINTS order, the person's frame
_BODY = slice(45, 48)  # the sacroiliac in the model's frame
_SHOULDERS = slice(48, 50)  # right and left elevation
_ROW = 50


_JOINTS = tuple(JOINT_BY_NAME[joint] for _, joint in ANGLE_PARTS[1:] if joint is not None)
_PARENTS = [PARTS.index(j.parent) for j in _JOINTS]
_CHILDREN = [PARTS.index(j.child) for j in _JOINTS]
_RESTS_T = np.array([rest_rotation(j).T for j in _JOINTS])
_SIGNS = np.array([angle_signs(j) for j in _JOINTS])
# The degrees of freedom a joint does not have (an elbow's abduction, a knee's abduction
# and twist: their limits are one value).  The tracker holds its hinges softly, so the fit
# moves them a little; that is the fit's error, not the person's motion, and the features
# read them at their fixed value.
_FIXED = np.array([j.limits[:, 0] == j.limits[:, 1] for j in _JOINTS])
_FIXED_AT = np.array([j.limits[:, 0] for j in _JOINTS])
_POINT_PARTS = [PARTS.index(part) for _, part, _ in POINTS]
_POINT_ALONG = np.array([0.5 if end == "centre" else 1.0 for _, _, end in POINTS])
_ARMS = [PARTS.index(f"upper_arm_{side}") for side in ("right", "left")]


def _row(frame: BodyFrame, previous: Array | None) -> tuple[Array, Matrix]:
    """Every per-frame quantity the window keeps, and the person's axes (columns)."""
    missing = [p for p in PARTS if p not in frame.poses or p not in frame.lengths]
    if missing:
        raise ValueError(f"body model at {frame.stamp}: missing part(s) {', '.join(missing)}")
    poses = np.array([frame.poses[p] for p in PARTS])  # (10, 4, 4)
    lengths = np.array([frame.lengths[p] for p in PARTS])
    finite = np.isfinite(poses).all(axis=(1, 2)) & np.isfinite(lengths)
    if not finite.all():
        bad = ", ".join(p for p, ok in zip(PARTS, finite, strict=True) if not ok)
        raise ValueError(f"body model at {frame.stamp}: part(s) {bad} not finite")
    rotations = poses[:, :3, :3]
    row = np.empty(_ROW)
    torso = poses[0]
    angles = row[_ANGLES].reshape(len(ANGLE_PARTS), 3)
    angles[0] = torso_angles(torso[:3, :3])
    relative = np.swapaxes(rotations[_PARENTS], 1, 2) @ rotations[_CHILDREN]
    angles[1:] = xyz_angles(_RESTS_T @ relative) * _SIGNS  # common.body.joint_angles
    angles[1:][_FIXED] = _FIXED_AT[_FIXED]
    if previous is not None:  # the heading continues through ±π
        turn = angles[0, 2] - previous[2]
        angles[0, 2] -= 2 * np.pi * np.round(turn / (2 * np.pi))
    axes = _rz(_heading(torso[:3, :3]))
    origin = torso[:3, 3]
    ends = (
        poses[_POINT_PARTS, :3, 2] * (lengths[_POINT_PARTS] * _POINT_ALONG)[:, None]
        + poses[_POINT_PARTS, :3, 3]
    )
    row[_POSITIONS] = ((ends - origin) @ axes).ravel()
    row[_BODY] = origin
    row[_SHOULDERS] = np.arccos(np.clip(poses[_ARMS, :3, 2] @ -torso[:3, 2], -1.0, 1.0))
    return row, axes


def slope(times: Array, values: Array) -> Array:
    """Least-squares rate of change of ``values`` (n, …) over ``times`` (n,); 0 for n < 2."""
    if len(times) < 2:
        return np.zeros(values.shape[1:])
    t = times - times.mean()
    denominator = float(t @ t)
    if denominator <= 0:
        return np.zeros(values.shape[1:])
    centred = values - values.mean(axis=0)
    return np.tensordot(t, centred, axes=(0, 0)) / denominator


def planarity(points: Array) -> Array:
    """``1 − 3 λ₃ / (λ₁ + λ₂ + λ₃)`` of the covariance of each trajectory ``(..., n, 3)``:
    1 in a plane or on a line, 0 for a motion as wide in every direction, or for one whose
    points stay within 1.5 cm (RMS) of their mean: a tracked point that keeps still
    jitters by millimetres in every direction, and that is no trajectory."""
    shape = points.shape[:-2]
    if points.shape[-2] < 3:
        return np.zeros(shape)
    centred = points - points.mean(axis=-2, keepdims=True)
    eigenvalues = np.linalg.eigvalsh(
        np.einsum("...ni,...nj->...ij", centred, centred) / points.shape[-2]
    )
    total = eigenvalues.sum(axis=-1)  # the mean squared distance from the mean
    moving = total > _STILL**2
    safe = np.where(moving, total, 1.0)
    return np.where(moving, np.clip(1.0 - 3.0 * eigenvalues[..., 0] / safe, 0.0, 1.0), 0.0)


def paired_covariance(a: Array, b: Array) -> Array:
    """Sum over coordinates of the covariance of ``a`` and ``b`` (..., n, d), per pair."""
    a = a - a.mean(axis=-2, keepdims=True)
    b = b - b.mean(axis=-2, keepdims=True)
    return np.einsum("...ni,...ni->...", a, b) / a.shape[-2]


@functools.lru_cache(maxsize=64)
def _hann(n: int) -> Array:
    window = np.hanning(n)
    window.flags.writeable = False  # shared by every call
    return window


def periods(times: Array, signals: Array, longest: float) -> Array:
    """Period of each signal's strongest frequency, seconds (0: none), ``signals`` (k, n).

    Each signal is resampled to an even grid (when its stamps are not), detrended,
    Hann-windowed and zero-padded before its FFT; the peak is refined by a parabola
    through its neighbours.  A signal that barely moves, or whose peak lies outside
    [0.2 s, ``longest``], has period 0: the strongest frequency of the band must be a
    peak of the spectrum, not its edge where the spectrum still rises beyond it (a
    signal slower than the history).
    """
    out = np.zeros(len(signals))
    n = len(times)
    if n < 6 or times[-1] - times[0] <= 0:
        return out
    step = (times[-1] - times[0]) / (n - 1)
    grid = times[0] + step * np.arange(n)
    if np.max(np.abs(times - grid)) > 0.01 * step:
        signals = np.array([np.interp(grid, times, s) for s in signals])
    t = grid - grid.mean()
    centred = signals - signals.mean(axis=1, keepdims=True)
    even = centred - np.outer(centred @ t / (t @ t), t)  # the linear trend removed
    moving = np.einsum("ij,ij->i", even, even) > n * _STILL**2  # std > _STILL (mean 0)
    if not np.any(moving):
        return out
    spectrum = np.abs(np.fft.rfft(even[moving] * _hann(n), _FFT_LENGTH, axis=1))
    frequencies = np.fft.rfftfreq(_FFT_LENGTH, step)
    allowed = (frequencies >= 1.0 / longest) & (frequencies <= 1.0 / _SHORTEST_PERIOD)
    allowed[[0, -1]] = False  # a peak needs both neighbours
    peaks = np.argmax(np.where(allowed, spectrum, 0.0), axis=1)
    rows = np.arange(len(peaks))
    left, centre, right = (spectrum[rows, peaks + d] for d in (-1, 0, 1))
    bend = left - 2 * centre + right
    shift = np.where(bend < 0, 0.5 * (left - right) / np.where(bend < 0, bend, -1.0), 0.0)
    frequency = (peaks + shift) * frequencies[1]  # |shift| ≤ ½ at a peak
    peak = (centre > 0) & (centre >= left) & (centre >= right)
    found = allowed[peaks] & peak & (frequency >= 1.0 / longest)
    found &= frequency <= 1.0 / _SHORTEST_PERIOD
    out[moving] = np.where(found, 1.0 / np.where(found, frequency, 1.0), 0.0)
    return out


class FeatureExtractor:
    """The features of one person's body-model stream, frame by frame.

    Parameters
    ----------
    windows : Windows, optional

    Examples
    --------
    >>> extractor = FeatureExtractor()
    >>> vector = extractor.update(BodyFrame.of(model))  # doctest: +SKIP
    >>> vector.shape
    (119,)
    """

    def __init__(self, windows: Windows | None = None) -> None:
        self.windows = windows or Windows()
        self._stamps: deque[float] = deque()
        self._rows: deque[Array] = deque()

    def reset(self) -> None:
        """Forget the past: the next frame starts a new stream."""
        self._stamps.clear()
        self._rows.clear()

    @property
    def last_stamp(self) -> float | None:
        return self._stamps[-1] if self._stamps else None

    def update(self, frame: BodyFrame, holds_object: bool = False) -> Array:
        """The 119 features at ``frame``, numbered as :data:`FEATURES` (index = number − 1).

        Raises
        ------
        ValueError
            The frame misses a part, is not finite, or is not later than the last one;
            the window is then as it was.
        """
        if not np.isfinite(frame.stamp):
            raise ValueError(f"body model stamp {frame.stamp} is not finite")
        last = self.last_stamp
        if last is not None and frame.stamp <= last:
            raise ValueError(
                f"body model stamp {frame.stamp:.6f} is not after the last one ({last:.6f})"
            )
        row, axes = _row(frame, self._rows[-1] if self._rows else None)
        self._stamps.append(frame.stamp)
        self._rows.append(row)
        while frame.stamp - self._stamps[0] > self.windows.history + 1e-9:
            self._stamps.popleft()
            self._rows.popleft()
        return self._vector(np.array(self._stamps), np.array(self._rows), axes, holds_object)

    def _vector(self, times: Array, rows: Array, axes: Matrix, holds_object: bool) -> Array:
        n = len(times)
        recent = times >= times[-1] - self.windows.rate - 1e-9
        rates = slope(times[recent], rows[recent])
        angles = rows[:, _ANGLES].reshape(n, len(ANGLE_PARTS), 3)
        positions = rows[:, _POSITIONS].reshape(n, len(POINTS), 3)
        out = np.empty(len(FEATURES))
        out[0:45] = rows[-1, :45]
        out[45:75] = rates[_ANGLES]
        out[75:78] = axes.T @ rates[_BODY]
        out[78:90] = rates[_POSITIONS][3:]
        trajectories = np.concatenate([rows[None, :, _BODY], positions[:, 1:].transpose(1, 0, 2)])
        out[90:95] = planarity(trajectories)
        mean = positions.mean(axis=0)
        centred = positions - mean
        out[95:97] = np.einsum("nki,nki->k", centred[:, 1:3], centred[:, 1:3]) / n
        # Left hand and foot mirrored; joint angles are mirrored already (common.body):
        # equal angles, mirror postures.
        lefts = np.stack([positions[:, 2] * _MIRROR, positions[:, 4] * _MIRROR,
                          angles[:, 4], angles[:, 8]])  # fmt: skip
        rights = np.stack([positions[:, 1], positions[:, 3], angles[:, 5], angles[:, 9]])
        out[97:101] = paired_covariance(lefts, rights)
        hands = np.linalg.norm(positions[:, 1] - positions[:, 2], axis=1)
        feet = np.linalg.norm(positions[:, 3] - positions[:, 4], axis=1)
        flexions = angles[:, [9, 8, 5, 4, 7, 6], 0].T  # knees, hips, elbows: right first
        signals = np.vstack([hands, feet, flexions, rows[:, _SHOULDERS].T])
        out[101:111] = periods(times, signals, self.windows.history)
        out[111] = hands[-1]
        out[112:115] = mean[1]
        out[115:118] = mean[2]
        out[118] = 1.0 if holds_object else 0.0
        return out


def features_of(frames: Iterable[BodyFrame], windows: Windows | None = None) -> Array:
    """The features (n, 119) of a whole stream, as :meth:`FeatureExtractor.update` gives
    them frame by frame."""
    extractor = FeatureExtractor(windows)
    rows = [extractor.update(frame) for frame in frames]
    return np.array(rows) if rows else np.zeros((0, len(FEATURES)))
