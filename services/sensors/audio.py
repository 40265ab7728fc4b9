"""Stereo audio of people speaking, as two microphones on the robot hear it.

A speaking person is a voiced source at the centre of the head: harmonics of a pitch that
wanders a little, shaped by two formants and a syllable rhythm of about 4 Hz.  Each
microphone hears the source delayed by its distance over the speed of sound and
attenuated by the distance, so the inter-aural delay is exactly the one speaker
localisation (seed lines 4301–4390) estimates.  The source is a closed-form function of
absolute time, so chunks join without seams and delays are exact to the sample fraction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

SPEED_OF_SOUND = 343.0  # m/s at 20 °C
_RAMP = 0.03  # s, fade of a speech interval's ends


@dataclass(frozen=True)
class Voice:
    """A speaking person: pitch, where the mouth is, and when they speak.

    Attributes
    ----------
    pitch : float
        Mean fundamental frequency, Hz.
    position : ndarray (3,)
        Source position, world frame, metres (constant over one chunk).
    intervals : list of (float, float)
        Start and end of speech, seconds of world time.
    phase : float
        Phase offset of the person's harmonics, radians.
    """

    pitch: float
    position: Array
    intervals: tuple[tuple[float, float], ...]
    phase: float = 0.0

    def gate(self, t: Array) -> Array:
        """1 while speaking, 0 otherwise, with short fades."""
        out = np.zeros_like(t)
        for start, end in self.intervals:
            rise = np.clip((t - start) / _RAMP, 0, 1)
            fall = np.clip((end - t) / _RAMP, 0, 1)
            out = np.maximum(out, np.minimum(rise, fall))
        return out

    def signal(self, t: Array) -> Array:
        """The source waveform at times ``t`` (seconds), peak about 0.5."""
        gate = self.gate(t)
        if not gate.any():
            return np.zeros_like(t)
        # pitch f0 (1 + 0.08 sin 2π 3t): integrate for the phase
        phase = 2 * np.pi * self.pitch * (t - 0.08 / (2 * np.pi * 3) * np.cos(2 * np.pi * 3 * t))
        out = np.zeros_like(t)
        for k in range(1, int(3400 / self.pitch) + 1):
            f = k * self.pitch
            weight = np.exp(-(((f - 500) / 250) ** 2)) + 0.6 * np.exp(-(((f - 1500) / 400) ** 2))
            out += (weight + 0.05) / k**0.5 * np.sin(k * phase + self.phase * k)
        syllables = 0.55 + 0.45 * np.sin(2 * np.pi * 4.1 * t + self.phase) ** 2
        return 0.25 * gate * syllables * out


def microphone_positions(centre: Array, spacing: float) -> Array:
    """Left and right microphone positions, ``(2, 3)``: on the robot's y axis."""
    offset = np.array([0.0, spacing / 2, 0.0])
    return np.stack([centre + offset, centre - offset])


def hear(
    voices: list[Voice],
    microphones: Array,
    start: float,
    frames: int,
    rate: int,
    noise: float,
    rng: np.random.Generator,
) -> NDArray[np.int16]:
    """``frames`` samples from ``start`` (seconds) at each microphone, int16 ``(frames, 2)``."""
    t = start + np.arange(frames) / rate
    out = rng.normal(0.0, noise, (frames, len(microphones)))
    for voice in voices:
        for m, mic in enumerate(microphones):
            distance = float(np.linalg.norm(voice.position - mic))
            out[:, m] += voice.signal(t - distance / SPEED_OF_SOUND) / max(distance, 0.3)
    return np.clip(np.rint(out * 32767), -32768, 32767).astype(np.int16)


def azimuth(position: Array, centre: Array) -> float:
    """Direction of a source from the microphone pair, radians, positive to the left."""
    d = position - centre
    return float(np.arctan2(d[1], d[0]))
