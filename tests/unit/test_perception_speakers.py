"""Speaker localisation: GCC-PHAT on known delays, the seed's geometry, the simulated voices."""

from __future__ import annotations

import numpy as np
import pytest

from services.perception.speakers import (
    SPEED_OF_SOUND,
    Geometry,
    SpeakerLocalizer,
    gcc_phat,
)
from services.sensors import audio

RATE = 16000
MICROPHONES = audio.microphone_positions(np.array([0.0, 0.0, 1.2]), 0.3)


def delayed(signal: np.ndarray, delay: float) -> np.ndarray:
    """``signal`` delayed by ``delay`` seconds (a fraction of a sample too), circularly."""
    n = len(signal)
    frequencies = np.fft.rfftfreq(n, 1.0 / RATE)
    return np.fft.irfft(np.fft.rfft(signal) * np.exp(-2j * np.pi * frequencies * delay), n)


@pytest.mark.parametrize("samples", [5.0, -3.25, 0.0, 11.6])
def test_gcc_phat_finds_a_known_delay_to_an_eighth_of_a_sample(samples):
    rng = np.random.default_rng(1)
    left = rng.normal(size=4096)
    right = delayed(left, samples / RATE)
    lags, correlation = gcc_phat(left, right, RATE, max_delay=16 / RATE)
    assert abs(lags[np.argmax(correlation)] * RATE - samples) <= 1 / 8
    assert correlation.max() > 0.9  # one sound, purely delayed: a peak of about 1


def test_gcc_phat_of_unrelated_noise_has_no_peak():
    rng = np.random.default_rng(2)
    _, correlation = gcc_phat(rng.normal(size=1600), rng.normal(size=1600), RATE, 1e-3)
    assert correlation.max() < 0.15


def test_gcc_phat_refuses_channels_it_cannot_compare():
    with pytest.raises(ValueError, match=r"two equal 1-D signals .* shapes \(10,\) and \(10,\)"):
        gcc_phat(np.zeros(10), np.zeros(10), RATE, 1e-3)
    with pytest.raises(ValueError, match="shapes"):
        gcc_phat(np.zeros(100), np.zeros(99), RATE, 1e-3)


def test_the_geometry_inverts_its_delays_and_knows_its_range():
    geometry = Geometry()
    azimuths = np.radians([-80, -30, 0, 12, 45, 89])
    np.testing.assert_allclose(geometry.azimuth(geometry.delay(azimuths)), azimuths, atol=1e-3)
    assert geometry.delay(np.radians(30)) > 0  # a source on the left: the right ear hears late
    assert geometry.max_delay == pytest.approx(0.3 / SPEED_OF_SOUND)
    assert geometry.azimuth(2 * geometry.max_delay) == pytest.approx(np.pi / 2)
    with pytest.raises(ValueError, match="spacing must be a positive number of metres, found 0"):
        Geometry(spacing=0.0)


def hear(*voices: audio.Voice, start: float = 1.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return audio.hear(list(voices), MICROPHONES, start, 1600, RATE, 0.003, rng) / 32768


def voice_at(azimuth_deg: float, distance: float = 1.1, height: float = 1.6, pitch=150.0):
    a = np.radians(azimuth_deg)
    mouth = np.array([distance * np.cos(a), distance * np.sin(a), height])
    return audio.Voice(pitch, mouth, ((0.0, 10.0),), phase=pitch / 100)


@pytest.mark.parametrize("azimuth", [-60, -20, 0, 35, 70])
def test_a_voice_where_the_seed_assumes_people_stand_is_found_within_a_degree_and_a_half(
    azimuth,
):
    localizer = SpeakerLocalizer()
    for k in range(5):
        (source,) = localizer.locate(hear(voice_at(azimuth), start=1.0 + 0.1 * k), RATE)
        assert np.degrees(source.azimuth) == pytest.approx(azimuth, abs=1.5)
        assert source.strength > 0.4


def test_a_voice_farther_than_assumed_is_found_within_a_few_degrees():
    localizer = SpeakerLocalizer()
    (source,) = localizer.locate(hear(voice_at(-35, distance=2.5, height=1.5)), RATE)
    assert np.degrees(source.azimuth) == pytest.approx(-35, abs=4.0)


def test_two_people_speaking_at_once_are_both_found_over_a_second():
    localizer = SpeakerLocalizer()
    truth = np.radians([23.0, -29.0])
    voices = (voice_at(23, 2.5, pitch=120.0), voice_at(-29, 2.5, pitch=210.0))
    found = [localizer.locate(hear(*voices, start=1.0 + 0.1 * k), RATE) for k in range(10)]
    # between syllables one of them is quiet: some chunks hear only the other
    assert all(chunk for chunk in found)
    nearest = [int(np.argmin(abs(truth - s.azimuth))) for chunk in found for s in chunk]
    assert set(nearest) == {0, 1}
    assert all(abs(s.azimuth - truth[i]) < np.radians(4) for s, i in
               zip((s for chunk in found for s in chunk), nearest, strict=True))  # fmt: skip


def test_silence_and_noise_have_no_source():
    localizer = SpeakerLocalizer()
    assert localizer.locate(np.zeros((1600, 2)), RATE) == []
    assert localizer.locate(hear(), RATE) == []  # the microphones' noise alone
    loud = np.random.default_rng(4).normal(0, 0.1, (1600, 2))  # loud, but unrelated
    assert localizer.locate(loud, RATE) == []


def test_bad_audio_is_refused_with_the_reason():
    localizer = SpeakerLocalizer()
    with pytest.raises(ValueError, match=r"\(frames ≥ 16, 2 channels\), found shape \(1600, 1\)"):
        localizer.locate(np.zeros((1600, 1)), RATE)
    bad = np.zeros((1600, 2))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="not all finite"):
        localizer.locate(bad, RATE)
