"""Speaker localisation (SPLOC, seed lines 4355–4390): where sounds come from, by two ears.

Each audio chunk of the two microphones is cut to the band of speech (100–4500 Hz, seed
line 4418) and its cross-power spectrum phase (CSP, GCC-PHAT: the cross spectrum of the
channels whitened to its phase) transformed back to a correlation over the lags; each of
its peaks is the run-time difference ∆t = t_r − t_l of one source.  A delay gives a
direction with the seed's geometry: the microphones' spacing, and a mouth at the average
adult's height (1.60 m) at the distance people keep (1.10 m) (seed lines 4378–4384).  Two
microphones cannot tell front from back; the sources are taken in front of the robot.

Whether a source is a *voice* — a face is found in its direction — is for the voice
validation of :mod:`~services.perception.attention` (seed Fig. 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

SPEED_OF_SOUND = 343.0  # m/s at 20 °C
#: Hz: the band of human speech, where SPLOC listens.
SPEECH_BAND = (100.0, 4500.0)


@dataclass(frozen=True)
class Geometry:
    """Where the microphones are and where a mouth is assumed to be.

    Attributes
    ----------
    spacing : float
        Distance between the microphones, metres (left at +y, right at −y).
    height : float
        Height of the microphones, metres.
    mouth_height, distance : float
        The assumed source: a mouth this high, this far (horizontally) from the
        microphones' centre, metres (seed: 1.60 m and 1.10 m).
    """

    spacing: float = 0.3
    height: float = 1.2
    mouth_height: float = 1.6
    distance: float = 1.1

    def __post_init__(self) -> None:
        for name in ("spacing", "height", "mouth_height", "distance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of metres, found {value}")

    def delay(self, azimuth: ArrayLike) -> Array:
        """∆t = t_r − t_l, seconds, of the assumed mouth at ``azimuth`` (positive left)."""
        a = np.asarray(azimuth, dtype=float)
        mouth = np.stack(
            [self.distance * np.cos(a), self.distance * np.sin(a),
             np.full_like(a, self.mouth_height)], axis=-1,
        )  # fmt: skip
        return self.delay_at(mouth)

    def delay_at(self, points: ArrayLike) -> Array:
        """∆t of sources at ``points`` (..., 3), metres in the robot's frame (the
        microphones' centre above its origin)."""
        p = np.asarray(points, dtype=float) - np.array([0.0, 0.0, self.height])
        half = np.array([0.0, self.spacing / 2, 0.0])
        left = np.linalg.norm(p - half, axis=-1)
        right = np.linalg.norm(p + half, axis=-1)
        return (right - left) / SPEED_OF_SOUND

    @property
    def max_delay(self) -> float:
        """The largest |∆t| of any direction, seconds: a source at the side."""
        return self.spacing / SPEED_OF_SOUND

    def azimuth(self, delay: ArrayLike) -> Array:
        """The azimuth in [−π/2, π/2] whose assumed mouth gives ``delay`` (seconds); a delay
        beyond the assumed geometry's range is a source at the side."""
        grid = np.linspace(-np.pi / 2, np.pi / 2, 721)  # ∆t grows with the azimuth
        return np.interp(np.asarray(delay, dtype=float), self.delay(grid), grid)


def gcc_phat(
    left: ArrayLike,
    right: ArrayLike,
    rate: float,
    max_delay: float,
    band: tuple[float, float] = SPEECH_BAND,
    upsample: int = 8,
) -> tuple[Array, Array]:
    """The phase-transform-weighted cross-correlation of two channels over the lags
    |τ| ≤ ``max_delay`` (seconds), at ``upsample`` points per sample.

    A peak at τ > 0 means ``right`` hears the source τ seconds after ``left``.  Only the
    frequencies of ``band`` count; the correlation is divided by their number, so that
    a pure delay of one sound gives a peak of 1 and uncorrelated noise peaks near 0.

    Returns
    -------
    lags : ndarray (m,)
        Seconds.
    correlation : ndarray (m,)
    """
    a = np.asarray(left, dtype=float)
    b = np.asarray(right, dtype=float)
    if a.ndim != 1 or a.shape != b.shape or len(a) < 16:
        raise ValueError(
            f"the channels must be two equal 1-D signals of at least 16 samples, found "
            f"shapes {a.shape} and {b.shape}"
        )
    if not (rate > 0 and max_delay >= 0 and upsample >= 1):
        raise ValueError(f"rate {rate}, max_delay {max_delay}, upsample {upsample}: out of range")
    n = 2 * len(a)  # zero-padded: no circular wrap-around of the lags
    cross = np.fft.rfft(b, n) * np.conj(np.fft.rfft(a, n))
    frequencies = np.fft.rfftfreq(n, 1.0 / rate)
    inside = (frequencies >= band[0]) & (frequencies <= band[1])
    magnitude = np.abs(cross)
    used = inside & (magnitude > 1e-12)
    whitened = np.where(used, cross / np.where(used, magnitude, 1.0), 0.0)
    points = n * upsample
    correlation = np.fft.irfft(whitened, points) * points / max(2 * int(used.sum()), 1)
    reach = min(int(np.ceil(max_delay * rate * upsample)), points // 2 - 1)
    lags = np.arange(-reach, reach + 1)
    return lags / (rate * upsample), correlation[lags]


@dataclass(frozen=True)
class Source:
    """One localised sound source."""

    azimuth: float  # radians, positive to the left
    delay: float  # seconds, t_r − t_l
    strength: float  # the GCC-PHAT peak, 0–1


@dataclass(frozen=True)
class SpeakerLocalizer:
    """Sound sources in chunks of stereo audio.

    Parameters
    ----------
    geometry : Geometry
    threshold : float
        Smallest GCC-PHAT peak taken for a source (noise alone stays under 0.1; one voice
        gives about 0.6, each of two speaking at once 0.2–0.4).
    min_level : float
        Smallest RMS level, full scale 1, of the band-passed chunk that is listened to: a
        quiet room has no sources.
    max_sources : int
        Peaks taken at most, strongest first.
    """

    geometry: Geometry = Geometry()
    threshold: float = 0.2
    min_level: float = 3e-3
    max_sources: int = 3

    def locate(self, samples: ArrayLike, rate: float) -> list[Source]:
        """The sources in one chunk, ``samples`` (frames, 2) left then right, full scale 1.

        Raises
        ------
        ValueError
            The chunk is not two channels of at least 16 finite frames.
        """
        x = np.asarray(samples, dtype=float)
        if x.ndim != 2 or x.shape[1] != 2 or len(x) < 16:
            raise ValueError(f"audio must be (frames ≥ 16, 2 channels), found shape {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError("audio samples are not all finite")
        if _band_level(x, rate) < self.min_level:
            return []
        # a little beyond the spacing: the assumed mouth is not the only place a sound is
        lags, correlation = gcc_phat(x[:, 0], x[:, 1], rate, 1.2 * self.geometry.max_delay)
        peaks = [
            i for i in range(1, len(lags) - 1)
            if correlation[i] >= self.threshold
            and correlation[i] >= correlation[i - 1] and correlation[i] > correlation[i + 1]
        ]  # fmt: skip
        peaks.sort(key=lambda i: -correlation[i])
        return [
            Source(float(self.geometry.azimuth(lags[i])), float(lags[i]), float(correlation[i]))
            for i in peaks[: self.max_sources]
        ]


def _band_level(x: Array, rate: float) -> float:
    """RMS of the chunk's speech band, averaged over the channels (Parseval)."""
    spectrum = np.fft.rfft(x, axis=0)
    frequencies = np.fft.rfftfreq(len(x), 1.0 / rate)
    inside = (frequencies >= SPEECH_BAND[0]) & (frequencies <= SPEECH_BAND[1])
    energy = 2 * np.sum(np.abs(spectrum[inside]) ** 2) / len(x) ** 2
    return float(np.sqrt(energy / x.shape[1]))
