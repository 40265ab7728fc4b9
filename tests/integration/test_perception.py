"""Perception on a real bus: the speakers of stereo audio chunks."""

from __future__ import annotations

import numpy as np
import pytest

from common.arrays import Array
from common.messages.error import Error
from common.messages.perception import Speakers
from common.messages.sensors import AudioChunk
from services.sensors import audio
from tests.conftest import System, service_table, spinning, wait_for
from tests.integration.test_sensors import Collector

RATE = 16000


@pytest.fixture(scope="module")
def perception(tmp_path_factory):
    system = System(
        tmp_path_factory.mktemp("perception"), service_table("perception", "services.perception")
    )
    probe = system.client("probe")
    wait_for(lambda: "perception" in probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


def _chunk(stamp: float, azimuth_deg: float | None) -> AudioChunk:
    """0.1 s of the two microphones, a person speaking at ``azimuth_deg`` (None: nobody)."""
    microphones = audio.microphone_positions(np.array([0.0, 0.0, 1.2]), 0.3)
    voices = []
    if azimuth_deg is not None:
        a = np.radians(azimuth_deg)
        voices.append(audio.Voice(180.0, np.array([2.0 * np.cos(a), 2.0 * np.sin(a), 1.6]),
                                  ((0.0, 100.0),)))  # fmt: skip
    samples = audio.hear(voices, microphones, stamp, 1600, RATE, 0.003, np.random.default_rng(7))
    return AudioChunk(stamp=stamp, sample_rate=RATE, channels=2, samples=Array.from_numpy(samples))


def test_speakers_come_from_the_audio_and_bad_chunks_give_an_error(perception):
    with perception.client() as bus:
        speakers, errors = Collector(), Collector()
        bus.subscribe(bus.key("perception", "speakers"), Speakers, speakers, stream=False)
        bus.subscribe(bus.key("perception", "error"), Error, errors, stream=False)
        publisher = bus.publisher(bus.key("sensors", "audio"), stream=False)
        with spinning(bus):
            for k, azimuth in enumerate((30.0, 30.0, None, -45.0)):
                publisher.put(_chunk(1.0 + 0.1 * k, azimuth))
            wait_for(lambda: len(speakers.snapshot()) == 4, timeout=10)
            mono = np.zeros((1600, 1), dtype=np.int16)
            publisher.put(AudioChunk(stamp=2.0, sample_rate=RATE, channels=1,
                                     samples=Array.from_numpy(mono)))  # fmt: skip
            wait_for(lambda: errors.snapshot(), timeout=10)
            publisher.put(_chunk(2.1, 10.0))
            wait_for(lambda: len(speakers.snapshot()) == 5, timeout=10)
        assert bus.errors_sent == 0
    (error,) = errors.snapshot()
    assert error.code == "unexpected" and "needs 2 channels, found 1" in error.reason
    found = {s.stamp: s.speakers for s in speakers.snapshot()}
    assert found[1.2] == []  # nobody speaks
    for stamp, azimuth in ((1.0, 30.0), (1.1, 30.0), (1.3, -45.0), (2.1, 10.0)):
        (speaker,) = found[stamp]
        assert np.degrees(speaker.azimuth) == pytest.approx(azimuth, abs=4.0)
        assert speaker.confidence > 0.3
        assert not speaker.voice  # no camera, no face: not validated as a voice
