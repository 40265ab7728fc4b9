"""``hri record``, ``hri play`` and ``hri bag info`` on a real bus, as a user runs them."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from common.arrays import Array
from common.bus import Bus, Received
from common.messages import encode
from common.messages.dialog import Utterance
from common.messages.sensors import PointCloud
from common.recording import Recorder, Recording
from tests.conftest import ROOT, System, echo_service, spinning, wait_for

HRI = str(Path(sys.executable).parent / "hri")


@contextlib.contextmanager
def hri_process(system: System, *args: str) -> Iterator[subprocess.Popen]:
    """``hri ...`` running in the background; killed if the test leaves it running."""
    process = subprocess.Popen(
        [HRI, "--connect", system.endpoint, "--robot", system.robot, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    try:
        yield process
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(10)


def hri(system: System | None, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    where = ["--connect", system.endpoint, "--robot", system.robot] if system else []
    return subprocess.run([HRI, *where, *args], capture_output=True, timeout=timeout, cwd=ROOT)


def cloud(stamp: float) -> PointCloud:
    xyz = np.random.default_rng(int(stamp)).uniform(-3, 3, (2000, 3)).astype(np.float32)
    return PointCloud(
        stamp=stamp,
        frame="tof",
        width=160,
        height=124,
        min_range=0.5,
        max_range=7.5,
        points=Array.from_numpy(xyz),
    )


class Listener:
    """Every document arriving below some keys, as (key below the robot, bytes), in order."""

    def __init__(self, bus: Bus, *topics: str) -> None:
        self.got: list[tuple[str, bytes]] = []
        self._lock = threading.Lock()
        below = f"{bus.key()}/"
        for topic in topics:

            def on_sample(received: Received) -> None:
                with self._lock:
                    self.got.append((received.key.removeprefix(below), received.payload))

            bus.subscribe(
                bus.key(*topic.split("/")), None, on_sample, stream=False, capacity=1000, raw=True
            )

    def keys(self) -> list[str]:
        with self._lock:
            return [key for key, _ in self.got]


def test_record_info_and_play_carry_the_same_bytes_in_the_same_order(start_system, tmp_path):
    file = tmp_path / "session.mcap"
    recorded = start_system(
        echo_service("dialog", "--in-topic", "utterance", "--out-topic", "reply")
    )
    with recorded.client() as bus:
        wait_for(lambda: "dialog" in bus.alive(), timeout=30)
        command = ("record", str(file), "dialog/**", "sensors/**", "-n", "9")
        with hri_process(recorded, *command) as recorder, spinning(bus):
            utterances = bus.publisher(bus.key("dialog", "utterance"), stream=False)
            clouds = bus.publisher(bus.key("sensors", "tof"), stream=True)
            # the recorder subscribes to sensors/** last: once it matches, it hears both
            assert clouds.wait_for_subscribers(30)
            heard = Listener(bus, "dialog/**", "sensors/**")
            # Documents 20 ms apart, as in a stream: Zenoh keeps the order of one key, and
            # of different keys only when they are not sent at the same instant.
            for i in range(3):
                utterances.put(Utterance(stamp=100.0 + i, id=f"u{i}", text=f"sentence {i}"))
                wait_for(lambda i=i: heard.keys().count("dialog/reply") == i + 1)
                time.sleep(0.02)
                clouds.put(cloud(100.5 + i))
                wait_for(lambda i=i: heard.keys().count("sensors/tof") == i + 1)
                time.sleep(0.02)
            out, err = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, err
    assert b"storing the system state" in err, err
    lines = out.decode().splitlines()
    assert lines[0].startswith("recorded 9 documents in ")
    assert lines[1:] == ["  dialog/reply  3", "  dialog/utterance  3", "  sensors/tof  3"]
    messages = list(Recording(file))
    for key in ("dialog/utterance", "dialog/reply", "sensors/tof"):
        assert [m.data for m in messages if m.key == key] == [d for k, d in heard.got if k == key]

    summary = hri(None, "bag", "info", str(file))
    assert summary.returncode == 0, summary.stderr
    text = summary.stdout.decode()
    rows = {line.split()[0]: line.split()[1:3] for line in text.splitlines() if "/" in line[:20]}
    assert rows["dialog/utterance"] == ["Utterance", "3"]
    assert rows["dialog/reply"] == ["Reply", "3"]
    assert rows["sensors/tof"] == ["PointCloud", "3"]
    assert "system state  stored" in text
    assert f"robot         {recorded.robot}" in text
    recorded.stop()

    # onto another robot: the keys follow
    played = start_system()
    with played.client() as bus, spinning(bus):
        heard = Listener(bus, "dialog/**", "sensors/**")
        result = hri(played, "play", str(file))
        assert result.returncode == 0, result.stderr
        wait_for(lambda: len(heard.keys()) == len(messages), timeout=10)
        # each key's documents come byte for byte in their order.  Across keys Zenoh
        # keeps no order: a command (reliable) may overtake a point cloud (a stream, 317 KB
        # in fragments) sent tens of milliseconds before it on a loaded machine; the
        # player's schedule (due times are the recorded times) is tested in test_recording
        for key in {m.key for m in messages}:
            assert [d for k, d in heard.got if k == key] == [
                m.data for m in messages if m.key == key
            ]
    assert b"played 9 documents" in result.stderr


def test_a_damaged_recording_plays_its_valid_part_then_exits_1(start_system, tmp_path):
    file = tmp_path / "damaged.mcap"
    with Recorder(file, "elsewhere", chunk_bytes=1) as recorder:  # one message per chunk
        for i in range(6):
            utterance = Utterance(stamp=10.0 + i, source="cli", id=f"u{i}", text="hello")
            recorder.write("dialog/utterance", encode(utterance), (10 + i) * 10**9 // 50, 0)
    messages = list(Recording(file))
    with file.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    fourth = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[3]
    data = bytearray(file.read_bytes())
    data[fourth.chunk_start_offset + fourth.chunk_length - 20] ^= 0xFF
    file.write_bytes(data)

    system = start_system()
    with system.client() as bus, spinning(bus):
        heard = Listener(bus, "dialog/**")
        result = hri(system, "play", str(file))
        assert result.returncode == 1
        wait_for(lambda: len(heard.keys()) == 3, timeout=10)
    assert heard.got == [(m.key, m.data) for m in messages[:3]]
    assert f"at byte {fourth.chunk_start_offset}: corrupt chunk".encode() in result.stderr
    assert b"played 3 documents, then stopped" in result.stderr


def test_ctrl_c_ends_a_recording_with_a_whole_file(start_system, tmp_path):
    file = tmp_path / "interrupted.mcap"
    system = start_system()
    with (
        system.client() as bus,
        spinning(bus),
        hri_process(system, "record", str(file), "sensors/**") as recorder,
    ):
        clouds = bus.publisher(bus.key("sensors", "tof"), stream=True)
        assert clouds.wait_for_subscribers(30)  # the recorder's subscription
        heard = Listener(bus, "sensors/**")
        sent = [clouds.put(cloud(7.0 + i)) for i in range(3)]
        wait_for(lambda: len(heard.keys()) == 3)
        recorder.send_signal(signal.SIGINT)
        out, err = recorder.communicate(timeout=30)
    assert recorder.returncode == 130, err
    recorded = [m.data for m in Recording(file)]  # whole: reading it raises nothing
    assert recorded == sent[: len(recorded)]
    assert f"recorded {len(recorded)} documents".encode() in out
    assert hri(None, "bag", "info", str(file)).returncode == 0


def test_file_arguments_are_checked_with_a_clear_error(tmp_path):
    missing = hri(None, "play", str(tmp_path / "missing.mcap"))
    assert missing.returncode == 1
    assert f"cannot read {tmp_path / 'missing.mcap'}: No such file".encode() in missing.stderr
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    for command in (["play"], ["bag", "info"]):
        result = hri(None, *command, str(text))
        assert result.returncode == 1
        assert f"{text}, at byte 0: not an MCAP file".encode() in result.stderr
    existing = hri(None, "record", str(text))
    assert existing.returncode == 1
    assert b"exists; a recording is never overwritten" in existing.stderr
    new = str(tmp_path / "new.mcap")
    overlapping = hri(None, "--robot", "biron", "record", new, "sensors/**", "sensors/tof")
    assert overlapping.returncode == 1
    assert b"hri/biron/sensors/** and hri/biron/sensors/tof overlap" in overlapping.stderr
    elsewhere = hri(None, "--robot", "biron", "record", new, "hri/other/sensors/tof")
    assert elsewhere.returncode == 1
    assert b"hri/other/sensors/tof is not a key of robot biron" in elsewhere.stderr
