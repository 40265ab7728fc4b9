"""Playback timing: how closely ``hri play`` at 1× keeps the recorded gaps between messages.

A synthetic recording (a 30 Hz camera of 320×240 BGR images, the simulated
camera's size, and a 100 Hz stream of small ``CameraInfo`` documents) is played
at 1× by :func:`common.recording.play` through a router and a client session on
loopback (``bench/bus.py``'s rig) to a receiver in a process of its own, as
``hri play`` and the services run.  The error of each consecutive pair is
``|Δt played − Δt recorded|``: at the sender (the driver alone) and in the
receiver's Zenoh callback (driver plus transport).  The small stream is also
played alone, to tell the driver's share from the camera frames' transport.
The largest errors are those of the first frames, on a connection still cold.
"""

from __future__ import annotations

import itertools
import multiprocessing
import re
import tempfile
import threading
import time
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np
import zenoh

from bench.bus import Rig
from bench.report import ms, percentile, table
from common.arrays import Array
from common.bus import BusConfig
from common.messages import encode
from common.messages.sensors import CameraInfo, Image
from common.recording import PlayOptions, Recorder, Recording, play

SECONDS = 10.0
CAMERA_HZ = 30.0
SMALL_HZ = 100.0
WIDTH, HEIGHT = 320, 240
TARGET = 1e-3
KEYS = ("sensors/camera", "sensors/camera_info")
_SEQ = re.compile(rb' seq="(\d+)"')

#: When a document was sent or received, and which it was: key below the robot, seq.
Arrival = tuple[float, str, int]


def _identity(key_below: str, data: bytes) -> tuple[str, int]:
    found = _SEQ.search(data, 0, 300)
    return key_below, int(found.group(1)) if found else -1


def _recording(path: Path) -> dict[tuple[str, int], int]:
    """Write the synthetic recording; returns the log time (ns) of each document."""
    rng = np.random.default_rng(0)
    scene = rng.integers(0, 256, (HEIGHT, WIDTH + 64, 3), dtype=np.uint8)
    sends = [(i / CAMERA_HZ, KEYS[0], i) for i in range(int(SECONDS * CAMERA_HZ))]
    sends += [(i / SMALL_HZ, KEYS[1], i) for i in range(int(SECONDS * SMALL_HZ))]
    log_times: dict[tuple[str, int], int] = {}
    with Recorder(path, "bench") as recorder:
        for at, key, i in sorted(sends):
            stamp = 1000.0 + at
            header = {"stamp": stamp, "seq": i + 1, "source": "camera", "frame": "camera"}
            size = {"width": WIDTH, "height": HEIGHT}
            message: Image | CameraInfo
            if key == KEYS[0]:
                pixels = scene[:, i % 64 : i % 64 + WIDTH]  # a panning view
                message = Image(
                    **header, **size, pixel_format="bgr8", pixels=Array.from_numpy(pixels)
                )
            else:
                message = CameraInfo(**header, **size, fx=286.5, fy=286.5, cx=159.5, cy=119.5)
            log_time = round((1.7e9 + at) * 1e9)
            recorder.write(key, encode(message), log_time, round(stamp * 1e9))
            log_times[(key, i + 1)] = log_time
    return log_times


def _receive(endpoint: str, conn: Connection) -> None:
    """In a process of its own: note when each document arrives; send the notes when told."""
    arrivals: list[Arrival] = []

    def on_sample(sample: zenoh.Sample) -> None:
        at = time.perf_counter()
        key, seq = _identity(str(sample.key_expr), sample.payload.to_bytes())
        arrivals.append((at, key.removeprefix("hri/bench/"), seq))

    config = BusConfig(robot="bench", mode="client", connect=(endpoint,)).zenoh_config()
    session = zenoh.open(config)
    session.declare_subscriber("hri/bench/sensors/**", on_sample)
    conn.send("ready")
    conn.recv()
    session.close()
    conn.send(arrivals)


def _errors(arrivals: list[Arrival], log_times: dict[tuple[str, int], int]) -> list[float]:
    return [
        abs((b - a) - (log_times[(kb, sb)] - log_times[(ka, sa)]) / 1e9)
        for (a, ka, sa), (b, kb, sb) in itertools.pairwise(arrivals)
    ]


def _play(path: Path, options: PlayOptions) -> tuple[list[Arrival], list[Arrival]]:
    """Play through a fresh rig to a receiver process; what was sent, and what arrived."""
    rig = Rig()
    rig.thread.start()
    spawn = multiprocessing.get_context("spawn")
    ours, theirs = spawn.Pipe()
    receiver = spawn.Process(target=_receive, args=(rig.endpoint, theirs), daemon=True)
    sent: list[Arrival] = []
    try:
        receiver.start()
        ours.recv()
        publishers = {k: rig.a.publisher(rig.a.key(*k.split("/")), stream=True) for k in KEYS}
        for publisher in publishers.values():
            publisher.wait_for_subscribers(5.0)

        def publish(key: str, data: bytes) -> None:
            sent.append((time.perf_counter(), *_identity(key, data)))
            publishers[key].put_bytes(data)

        play(Recording(path), options, publish, threading.Event())
        time.sleep(0.5)
        ours.send("stop")
        received: list[Arrival] = ours.recv()
        receiver.join(5)
    finally:
        rig.close()
    return sent, received


def run() -> str:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "synthetic.mcap"
        log_times = _recording(path)
        size = path.stat().st_size
        for name, keys in (("CameraInfo alone", KEYS[1:]), ("Image + CameraInfo", KEYS)):
            expected = sum(1 for key, _ in log_times if key in keys)
            sent, received = _play(path, PlayOptions(keys=keys))
            for where, arrivals in (("sender (driver)", sent), ("receiver", received)):
                errors = _errors(arrivals, log_times)
                rows.append(
                    [
                        name,
                        where,
                        f"{len(arrivals)}/{expected}",
                        ms(percentile(errors, 50)),
                        ms(percentile(errors, 99)),
                        ms(max(errors)),
                        f"p99 ≤ {ms(TARGET)}",
                    ]
                )
    return table(
        f"Playback at 1× ({SECONDS:g} s: {CAMERA_HZ:g} Hz {WIDTH}×{HEIGHT} bgr8 Image and "
        f"{SMALL_HZ:g} Hz CameraInfo, {size / 1e6:.0f} MB MCAP; |Δplayed − Δrecorded| per pair)",
        ["stream", "measured at", "documents", "p50", "p99", "max", "target"],
        rows,
    )


if __name__ == "__main__":
    print(run())
