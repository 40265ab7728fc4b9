"""Speaker localisation: the direction error of SPLOC and its cost per audio chunk.

Voices of the simulated world (``services.sensors.audio``: harmonics, formants, a
syllable rhythm, the exact delay to each microphone, the microphones' noise) speak from
azimuths −75° to 75° at 1.1 m (where the seed assumes people stand), 2 m and 3 m, with
mouths 1.5–1.7 m high; every 0.1 s chunk of 2 s is localised and its strongest source
compared with the true azimuth.  Then two people speak at once, 50° apart.
"""

from __future__ import annotations

import numpy as np

from bench.report import per_call, table, us
from services.perception.speakers import SpeakerLocalizer
from services.sensors import audio

RATE = 16000
CHUNK = 1600
MICROPHONES = audio.microphone_positions(np.array([0.0, 0.0, 1.2]), 0.3)
AZIMUTHS = np.arange(-75, 76, 15)
DISTANCES = (1.1, 2.0, 3.0)
HEIGHTS = (1.5, 1.6, 1.7)


def _voice(azimuth_deg: float, distance: float, height: float, pitch: float) -> audio.Voice:
    a = np.radians(azimuth_deg)
    mouth = np.array([distance * np.cos(a), distance * np.sin(a), height])
    return audio.Voice(pitch, mouth, ((0.0, 100.0),), phase=pitch / 100)


def _chunks(voices: list[audio.Voice], seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [
        audio.hear(voices, MICROPHONES, 1.0 + k * CHUNK / RATE, CHUNK, RATE, 0.003, rng) / 32768
        for k in range(20)
    ]


def _errors() -> list[list[str]]:
    localizer = SpeakerLocalizer()
    rows = []
    for distance in DISTANCES:
        errors, found, total = [], 0, 0
        for i, azimuth in enumerate(AZIMUTHS):
            voice = _voice(azimuth, distance, HEIGHTS[i % 3], 110.0 + 10 * i)
            for chunk in _chunks([voice], seed=i):
                sources = localizer.locate(chunk, RATE)
                total += 1
                if sources:
                    found += 1
                    errors.append(abs(np.degrees(sources[0].azimuth) - azimuth))
        rows.append([f"{distance:.1f} m", f"{found}/{total}", f"{np.mean(errors):.1f}°",
                     f"{np.percentile(errors, 95):.1f}°", f"{np.max(errors):.1f}°"])  # fmt: skip
    return rows


def _two_people() -> list[str]:
    localizer = SpeakerLocalizer()
    truth = np.radians([20.0, -30.0])
    voices = [_voice(20, 2.0, 1.6, 120.0), _voice(-30, 2.0, 1.65, 210.0)]
    chunks = _chunks(voices, seed=99)
    both = 0
    errors = []
    for chunk in chunks:
        sources = localizer.locate(chunk, RATE)
        nearest = {int(np.argmin(abs(truth - s.azimuth))) for s in sources}
        both += nearest == {0, 1}
        errors += [float(np.degrees(min(abs(truth - s.azimuth)))) for s in sources]
    return [f"{both}/{len(chunks)}", f"{np.mean(errors):.1f}°"]


def _cost() -> list[list[str]]:
    localizer = SpeakerLocalizer()
    chunk = _chunks([_voice(30, 1.5, 1.6, 150.0)], seed=5)[0]
    ours = per_call(lambda: localizer.locate(chunk, RATE), number=200)
    # baseline: the plain cross-correlation of the same two channels, every lag
    plain = per_call(lambda: np.correlate(chunk[:, 0], chunk[:, 1], mode="full"), number=200)
    return [
        ["cross-correlation, every lag (np.correlate), baseline", us(plain), "1.0×",
         f"{1 / plain:,.0f}", "-"],
        ["SPLOC: band, GCC-PHAT at 1/8 sample, peaks, directions", us(ours),
         f"{ours / plain:.1f}×", f"{1 / ours:,.0f}", "seed: about 8 Hz (Pentium 4 2.4 GHz)"],
    ]  # fmt: skip


def run() -> str:
    out = ["## Speaker localisation (issue 7)\n", __doc__.split("\n\n")[1] + "\n"]
    out.append(
        table(
            "Speaker localisation: one person, 11 azimuths × 20 chunks of 0.1 s per distance",
            ["distance", "chunks with a source", "mean error", "p95", "max"],
            _errors(),
        )
    )
    out.append(
        table(
            "Two people speaking at once (20° and −30°, 2 m): 20 chunks of 0.1 s",
            ["chunks with both found", "mean error of the sources found"],
            [_two_people()],
        )
    )
    out.append(
        table(
            "Speaker localisation cost per 0.1 s stereo chunk at 16 kHz (one core)",
            ["", "per chunk", "time ratio", "chunks per second", "seed"],
            _cost(),
        )
    )
    return "\n".join(out)
