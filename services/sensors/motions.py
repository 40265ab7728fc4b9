"""Joint-angle trajectories of the activities a simulated person performs.

The 11 activities of the seed's Table I (balance on the left leg, bow, call, clap, flap,
handshake, kick, manipulate, sit, walk towards the camera, wave), plus pointing at an
object and standing idle.  Each activity is a cycle of key postures, interpolated with
half-cosine ease, repeated a few times between a blend in from the idle posture
(labelled *initialisation*) and a blend back to it (*finalisation*), as the seed's
sequences are segmented (lines 6700–6712); a cycle that starts from the idle posture
(bow, kick, sit) is labelled *activity* only once it is clearly under way and until it
clearly ends (:attr:`ActivitySpec.clear`).  A subject scales speed and amplitude, lets
the other arm join in a little (handedness variation) and adds smooth joint noise; each
sequence draws its own repetition count, tempo and posture offsets from a seeded
generator, so that 20 sequences of one activity by two subjects differ as real
repetitions do.

Angles are (flexion, abduction, twist) of the joints of :mod:`common.body`, radians.  A
key posture may also give ``torso`` = (pitch forward, roll to the right, yaw); the hips
are then turned back by the pitch, so a key's hip flexion is the thigh's angle from
the vertical.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from common.body import (
    JOINT_BY_NAME,
    JOINTS,
    BodyShape,
    Posture,
    clip_to_limits,
    forward_kinematics,
    rotation_x,
    rotation_y,
    rotation_z,
    transform,
)
from common.messages.truth import SegmentPhase

Vector = NDArray[np.float64]
KeyPosture = Mapping[str, tuple[float, float, float]]

#: The activities of the seed's Table I, in its order.
TABLE_I: tuple[str, ...] = (
    "balance",
    "bow",
    "call",
    "clap",
    "flap",
    "handshake",
    "kick",
    "manipulate",
    "sit",
    "walk",
    "wave",
)
ACTIVITIES: tuple[str, ...] = (*TABLE_I, "point", "idle")

IDLE: KeyPosture = MappingProxyType(
    {
        "shoulder_left": (0.05, 0.1, 0.0),
        "shoulder_right": (0.05, 0.1, 0.0),
        "elbow_left": (0.15, 0.0, 0.0),
        "elbow_right": (0.15, 0.0, 0.0),
    }
)


@dataclass(frozen=True)
class ActivitySpec:
    """One activity: key postures over a cycle and how the cycle repeats.

    Attributes
    ----------
    keys : sequence of (float, KeyPosture)
        Cycle phase in [0, 1) and the posture there; joints a key leaves out keep the idle
        posture.  The cycle wraps around from the last key to the first.
    period : float
        Seconds per cycle at speed 1.
    cycles : (int, int)
        Fewest and most repetitions a sequence draws.
    once : bool
        The cycle runs once from the first key to the last and holds it (sit).
    stride : float
        Distance travelled per cycle, as a fraction of stature (walk).
    one_armed : bool
        Performed with the right arm; the left joins in by the subject's handedness.
    """

    keys: Sequence[tuple[float, KeyPosture]]
    period: float
    cycles: tuple[int, int] = (2, 4)
    once: bool = False
    stride: float = 0.0
    one_armed: bool = False

    @property
    def clear(self) -> tuple[float, float]:
        """Cycle phases from which, in the first cycle, and until which, in the last, the
        activity is clearly performed (seed lines 6700–6712).

        A cycle that starts from the idle posture (bow, kick, sit) looks like nothing in
        particular until it is a third of the time (a quarter of the eased way) to its
        next key, and again from as far before its return.
        """
        if len(self.keys) < 2 or self.keys[0][1]:
            return 0.0, 1.0
        start = self.keys[1][0] / 3
        return start, 1.0 if self.once else 1.0 - (1.0 - self.keys[-1][0]) / 3


def _mirror(posture: KeyPosture) -> dict[str, tuple[float, float, float]]:
    """The posture with left and right swapped."""
    swap = {"left": "right", "right": "left"}
    out = {}
    for name, value in posture.items():
        base, _, side = name.partition("_")
        out[f"{base}_{swap[side]}" if side in swap else name] = value
    return out


def _both(joint: str, value: tuple[float, float, float]) -> dict[str, tuple[float, float, float]]:
    return {f"{joint}_left": value, f"{joint}_right": value}


_STEP_A = {
    "hip_left": (0.35, 0.0, 0.0),
    "knee_left": (0.05, 0.0, 0.0),
    "hip_right": (-0.25, 0.0, 0.0),
    "knee_right": (0.3, 0.0, 0.0),
    "shoulder_left": (-0.25, 0.08, 0.0),
    "shoulder_right": (0.3, 0.08, 0.0),
    "elbow_left": (0.15, 0.0, 0.0),
    "elbow_right": (0.45, 0.0, 0.0),
}
_STEP_B = {
    "hip_left": (0.05, 0.0, 0.0),
    "knee_left": (0.2, 0.0, 0.0),
    "hip_right": (0.2, 0.0, 0.0),
    "knee_right": (1.0, 0.0, 0.0),
    "shoulder_left": (0.0, 0.08, 0.0),
    "shoulder_right": (0.0, 0.08, 0.0),
}

SPECS: Mapping[str, ActivitySpec] = MappingProxyType(
    {
        "balance": ActivitySpec(
            keys=[
                (0.0, {"hip_right": (0.45, 0.1, 0.0), "knee_right": (1.3, 0, 0),
                       **_both("shoulder", (0.1, 1.0, 0.0)), "torso": (0.0, -0.05, 0.0)}),
                (0.5, {"hip_right": (0.5, 0.15, 0.0), "knee_right": (1.35, 0, 0),
                       **_both("shoulder", (0.1, 1.2, 0.0)), "torso": (0.0, -0.08, 0.0)}),
            ],
            period=1.6, cycles=(2, 3),
        ),
        "bow": ActivitySpec(
            keys=[
                (0.0, {}),
                (0.4, {"torso": (0.75, 0, 0), "neck": (0.25, 0, 0),
                       **_both("shoulder", (0.6, 0.05, 0.0))}),
                (0.6, {"torso": (0.75, 0, 0), "neck": (0.25, 0, 0),
                       **_both("shoulder", (0.6, 0.05, 0.0))}),
            ],
            period=2.4, cycles=(1, 2),
        ),
        "call": ActivitySpec(
            keys=[
                (0.0, {"shoulder_right": (0.9, 0.15, 0.0), "elbow_right": (0.5, 0, 0)}),
                (0.5, {"shoulder_right": (0.8, 0.15, 0.0), "elbow_right": (1.75, 0, 0)}),
            ],
            period=0.8, cycles=(3, 5), one_armed=True,
        ),
        "clap": ActivitySpec(
            keys=[
                # palms apart, 0.5 m, then together in front of the chest
                (0.0, {**_both("shoulder", (0.17, 0.11, 0.13)), **_both("elbow", (1.87, 0, 0))}),
                (0.5, {**_both("shoulder", (0.21, -0.27, -0.23)), **_both("elbow", (1.6, 0, 0))}),
            ],
            period=0.55, cycles=(4, 7),
        ),
        "flap": ActivitySpec(
            keys=[
                (0.0, {**_both("shoulder", (0.0, 0.25, 0.0)), **_both("elbow", (0.1, 0, 0))}),
                (0.5, {**_both("shoulder", (0.0, 1.5, 0.0)), **_both("elbow", (0.1, 0, 0))}),
            ],
            period=0.8, cycles=(3, 5),
        ),
        "handshake": ActivitySpec(
            keys=[
                (0.0, {"shoulder_right": (0.65, 0.1, 0.0), "elbow_right": (0.85, 0, 0)}),
                (0.5, {"shoulder_right": (0.5, 0.1, 0.0), "elbow_right": (0.6, 0, 0)}),
            ],
            period=0.45, cycles=(4, 7), one_armed=True,
        ),
        "kick": ActivitySpec(
            keys=[
                (0.0, {}),
                (0.3, {"hip_right": (-0.35, 0, 0), "knee_right": (1.1, 0, 0),
                       **_both("shoulder", (0.05, 0.35, 0.0))}),
                (0.55, {"hip_right": (1.1, 0, 0), "knee_right": (0.1, 0, 0),
                        **_both("shoulder", (0.05, 0.35, 0.0))}),
            ],
            period=1.4, cycles=(1, 2),
        ),
        "manipulate": ActivitySpec(
            keys=[
                (0.0, {**_both("shoulder", (0.55, 0.05, 0.2)), **_both("elbow", (1.35, 0, 0)),
                       "torso": (0.15, 0, 0), "neck": (0.35, 0, 0)}),
                (0.5, {"shoulder_left": (0.65, 0.2, 0.0), "shoulder_right": (0.45, -0.05, 0.35),
                       **_both("elbow", (1.2, 0, 0)), "torso": (0.15, 0, 0), "neck": (0.35, 0, 0)}),
            ],
            period=1.3, cycles=(2, 4),
        ),
        "sit": ActivitySpec(
            keys=[
                (0.0, {}),
                (1.0, {"torso": (0.25, 0, 0), **_both("hip", (1.5, 0.1, 0.0)),
                       **_both("knee", (1.55, 0, 0)), **_both("shoulder", (0.3, 0.1, 0.0)),
                       **_both("elbow", (0.7, 0, 0))}),
            ],
            period=1.8, cycles=(1, 1), once=True,
        ),
        "walk": ActivitySpec(
            keys=[(0.0, _STEP_A), (0.25, _STEP_B), (0.5, _mirror(_STEP_A)),
                  (0.75, _mirror(_STEP_B))],
            period=1.15, cycles=(2, 4), stride=0.75,
        ),
        "wave": ActivitySpec(
            keys=[
                (0.0, {"shoulder_right": (1.2, 0.6, -0.4), "elbow_right": (1.6, 0, 0)}),
                (0.5, {"shoulder_right": (1.2, 0.6, 0.4), "elbow_right": (1.5, 0, 0)}),
            ],
            period=0.55, cycles=(3, 6), one_armed=True,
        ),
        # Pointing and idling hold one posture; pointing's arm is aimed at run time.
        "point": ActivitySpec(keys=[(0.0, {})], period=1.0, cycles=(1, 1)),
        "idle": ActivitySpec(keys=[(0.0, {})], period=1.0, cycles=(1, 1)),
    }
)  # fmt: skip


@dataclass(frozen=True)
class Subject:
    """Who performs: body and manner.

    Attributes
    ----------
    name : str
    shape : BodyShape
    speed : float
        Tempo factor in [0.6, 1.6]; 1 is the spec's period.
    amplitude : float
        Excursion factor in [0.6, 1.4] of every key posture from idle.
    handedness : float
        In [0, 0.5]: how far the left arm joins in a right-armed activity.
    noise : float
        Standard deviation of the smooth joint noise, radians, in [0, 0.2].
    """

    name: str
    shape: BodyShape
    speed: float = 1.0
    amplitude: float = 1.0
    handedness: float = 0.1
    noise: float = 0.03

    def __post_init__(self) -> None:
        for name, value, low, high in (
            ("speed", self.speed, 0.6, 1.6),
            ("amplitude", self.amplitude, 0.6, 1.4),
            ("handedness", self.handedness, 0.0, 0.5),
            ("noise", self.noise, 0.0, 0.2),
        ):
            if not low <= value <= high:
                raise ValueError(f"subject {self.name}: {name} {value} is outside [{low}, {high}]")


@dataclass(frozen=True)
class Frame:
    """A person at one instant: the posture and what the ground truth says of it."""

    posture: Posture
    activity: str
    phase: SegmentPhase


def _ease(u: float) -> float:
    return 0.5 - 0.5 * np.cos(np.pi * min(max(u, 0.0), 1.0))


def _vector(posture: KeyPosture, name: str) -> Vector:
    return np.asarray(posture.get(name, IDLE.get(name, (0.0, 0.0, 0.0))), dtype=float)


_CHANNELS = ("torso", *(j.name for j in JOINTS))


def _as_arrays(posture: KeyPosture) -> dict[str, Vector]:
    return {name: _vector(posture, name) for name in _CHANNELS}


@dataclass
class _Noise:
    """Smooth joint noise: three sinusoids of random frequency and phase per angle."""

    freqs: Vector  # (channels, 3, 3) Hz
    phases: Vector
    sigma: float

    @classmethod
    def draw(cls, rng: np.random.Generator, sigma: float) -> _Noise:
        shape = (len(_CHANNELS), 3, 3)
        return cls(rng.uniform(0.15, 1.2, shape), rng.uniform(0, 2 * np.pi, shape), sigma)

    def at(self, t: float) -> dict[str, Vector]:
        # three unit sinusoids have variance 3/2: scale to sigma
        waves = np.sin(2 * np.pi * self.freqs * t + self.phases).sum(axis=2)
        waves *= self.sigma / np.sqrt(1.5)
        out = {name: waves[i] for i, name in enumerate(_CHANNELS)}
        out["torso"] = out["torso"] * 0.3  # the trunk sways less than the limbs
        return out


def heading_to(origin: Vector, target: Vector) -> float:
    """Yaw that turns the torso's forward axis (+y) from ``origin`` towards ``target``."""
    d = np.asarray(target, dtype=float)[:2] - np.asarray(origin, dtype=float)[:2]
    return float(np.arctan2(-d[0], d[1]))


@dataclass
class Performance:
    """One activity performed once by one subject: a sequence with its segments.

    Build with :meth:`draw`; query with :meth:`at` (seconds from the start of the
    sequence).  Position and heading are in the world frame; ``target`` is the world
    point a pointing arm aims at; ``destination`` where a walk goes (the walk then takes the
    whole cycles nearest the way's length in strides, each stride fitted to end there).
    """

    activity: str
    subject: Subject
    start: Vector
    heading: float
    cycles: int
    period: float
    amplitude: float
    lead_in: float
    lead_out: float
    offsets: dict[str, Vector]
    noise: _Noise
    target: Vector | None = None
    hold: float = 0.0
    destination: Vector | None = None
    turn_from: float | None = None
    spec: ActivitySpec = field(init=False)

    def __post_init__(self) -> None:
        if self.activity not in SPECS:
            raise ValueError(f"unknown activity {self.activity!r}; known: {', '.join(ACTIVITIES)}")
        self.spec = SPECS[self.activity]

    @classmethod
    def draw(
        cls,
        activity: str,
        subject: Subject,
        rng: np.random.Generator,
        *,
        start: ArrayLike = (0.0, 0.0),
        heading: float = 0.0,
        target: ArrayLike | None = None,
        destination: ArrayLike | None = None,
        hold: float = 2.0,
        cycles: int | None = None,
        turn_from: float | None = None,
    ) -> Performance:
        """A performance with this sequence's own variation drawn from ``rng``.

        ``turn_from`` is the heading the person has before: they turn during the lead-in.
        """
        if activity not in SPECS:
            raise ValueError(f"unknown activity {activity!r}; known: {', '.join(ACTIVITIES)}")
        if activity == "point" and target is None:
            raise ValueError("pointing needs a target")
        spec = SPECS[activity]
        tempo = subject.speed * rng.uniform(0.92, 1.08)
        period = spec.period / tempo
        origin = np.asarray(start, dtype=float)[:2].copy()
        if destination is not None:
            way = np.asarray(destination, dtype=float)[:2] - origin
            stride = spec.stride * subject.shape.stature * subject.amplitude
            if stride <= 0:
                raise ValueError(f"{activity} does not travel; it cannot have a destination")
            cycles = max(1, round(float(np.linalg.norm(way)) / stride))
            heading = float(np.arctan2(-way[0], way[1]))
        elif cycles is None:
            low, high = spec.cycles
            cycles = int(rng.integers(low, high + 1))
        active = [name for name in _CHANNELS if any(name in key for _, key in spec.keys)]
        offsets = {name: rng.normal(0.0, 0.05, 3) for name in active}
        return cls(
            activity=activity,
            subject=subject,
            start=origin,
            heading=heading,
            cycles=cycles,
            period=period,
            amplitude=subject.amplitude * rng.uniform(0.92, 1.08),
            lead_in=rng.uniform(0.5, 0.9) / tempo,
            lead_out=rng.uniform(0.5, 0.9) / tempo,
            offsets=offsets,
            noise=_Noise.draw(rng, subject.noise),
            target=None if target is None else np.asarray(target, dtype=float),
            hold=hold if activity in ("point", "idle") else 0.0,
            destination=None if destination is None else np.asarray(destination, dtype=float),
            turn_from=turn_from,
        )

    # -- timing --

    @property
    def active(self) -> float:
        """Seconds of the activity segment."""
        return self.hold if self.activity in ("point", "idle") else self.cycles * self.period

    @property
    def duration(self) -> float:
        return self.lead_in + self.active + self.lead_out

    def phase_at(self, t: float) -> SegmentPhase:
        start, end = self.spec.clear if self.activity not in ("point", "idle") else (0.0, 1.0)
        if t < self.lead_in + start * self.period:
            return "initialisation"
        if t < self.lead_in + self.active - (1.0 - end) * self.period:
            return "activity"
        return "finalisation"

    # -- postures --

    def _cycle(self, u: float) -> dict[str, Vector]:
        """The posture at cycle phase ``u`` (seconds into the activity / period)."""
        keys = list(self.spec.keys)
        if self.spec.once:
            u = min(max(u, 0.0), 1.0)
        else:
            u %= 1.0
            keys.append((1.0, keys[0][1]))  # the cycle wraps around
        if u >= keys[-1][0]:
            return _as_arrays(keys[-1][1])
        i = max(j for j, (phase, _) in enumerate(keys) if phase <= u)
        (p0, a), (p1, b) = keys[i], keys[i + 1]
        w = _ease((u - p0) / (p1 - p0))
        start, end = _as_arrays(a), _as_arrays(b)
        return {name: (1 - w) * start[name] + w * end[name] for name in _CHANNELS}

    def _aim(self, torso: Vector) -> dict[str, Vector]:
        """Right shoulder angles that point the straight arm at the target."""
        if self.target is None:
            return {}
        shape = self.subject.shape
        shoulder = torso @ np.array([shape.shoulder_offset, 0, 0, 1.0])
        shoulder[2] += shape.parts["torso"].length - shape.shoulder_drop
        d = np.linalg.solve(torso[:3, :3], self.target - shoulder[:3])
        d /= np.linalg.norm(d)
        # The hanging arm's axis is (sin a, sin f cos a, -cos f cos a) for flexion f and
        # abduction a (common.body.joint_rotation); solve for the direction d.
        abduct = float(np.arcsin(np.clip(d[0], -1, 1)))
        flex = float(np.arctan2(d[1], -d[2]))
        return {"shoulder_right": np.array([flex, abduct, 0.0]), "elbow_right": np.zeros(3)}

    def at(self, t: float) -> Frame:
        """The person ``t`` seconds after the start of the sequence."""
        t = min(max(t, 0.0), self.duration)
        idle = _as_arrays(IDLE)
        into = t - self.lead_in
        if t < self.lead_in:
            blend, u = _ease(t / self.lead_in), 0.0
        elif into <= self.active:
            blend, u = 1.0, into / self.period
        else:  # a one-shot activity (sit) holds its end posture while it is halted
            u = self.active / self.period
            blend = 1.0 if self.spec.once else 1.0 - _ease((into - self.active) / self.lead_out)
        cycle = self._cycle(u)
        pose = {
            name: idle[name]
            + blend * (self.amplitude * (cycle[name] - idle[name]) + self.offsets.get(name, 0.0))
            for name in _CHANNELS
        }
        if self.spec.one_armed:
            for joint in ("shoulder", "elbow"):
                right, left = f"{joint}_right", f"{joint}_left"
                pose[left] = pose[left] + self.subject.handedness * (pose[right] - idle[right])
        noise = self.noise.at(t)
        pose = {name: pose[name] + noise[name] for name in _CHANNELS}

        # Travel: a walk moves the pelvis along its heading at stride per cycle; one with a
        # destination fits its stride to the way, so that it ends there, where the next
        # step of a script starts (whole strides would leave up to half a stride to jump)
        position = self.start.copy()
        if self.spec.stride:
            travelled = (
                float(np.linalg.norm(self.destination[:2] - self.start)) / self.cycles
                if self.destination is not None
                else self.spec.stride * self.subject.shape.stature * self.subject.amplitude
            )
            done = min(max(into, 0.0), self.active) / self.period * travelled
            position = position + done * np.array([-np.sin(self.heading), np.cos(self.heading)])
        pitch, roll, yaw = pose.pop("torso")
        for side in ("left", "right"):
            pose[f"hip_{side}"] = pose[f"hip_{side}"] + np.array([pitch, 0.0, 0.0])
        heading = self.heading
        if self.turn_from is not None and t < self.lead_in:
            turn = (self.heading - self.turn_from + np.pi) % (2 * np.pi) - np.pi
            heading = self.turn_from + _ease(t / self.lead_in) * turn
        rotation = rotation_z(heading + yaw) @ rotation_x(-pitch) @ rotation_y(roll)
        root = self._on_ground(transform(rotation, np.array([*position, 0.0])), pose)
        if self.activity == "point":
            for name, value in self._aim(root).items():
                pose[name] = (1 - blend) * pose[name] + blend * value
        angles = clip_to_limits({name: pose[name] for name in JOINT_BY_NAME})
        return Frame(Posture(root, angles), self.activity, self.phase_at(t))

    def _on_ground(self, root: Vector, pose: dict[str, Vector]) -> Vector:
        """The root raised until the lower sole touches the floor (z = 0)."""
        shape = self.subject.shape
        angles = clip_to_limits({name: pose[name] for name in JOINT_BY_NAME})
        poses = forward_kinematics(shape, Posture(root, angles))
        sole = np.array([0.0, 0.0, shape.parts["lower_leg_left"].length, 1.0])
        lowest = min((poses[f"lower_leg_{side}"] @ sole)[2] for side in ("left", "right"))
        lifted = root.copy()
        lifted[2, 3] -= lowest
        return lifted
