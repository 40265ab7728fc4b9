"""The sensors service on a real bus: streams at their rates, camera commands, bad input."""

from __future__ import annotations

import itertools
import subprocess
import sys
import threading

import cv2
import numpy as np
import open3d as o3d
import pytest

from common.cli import main
from common.messages import encode
from common.messages.error import Error
from common.messages.sensors import CameraCommand, CameraInfo, Image, PointCloud
from common.messages.truth import ActivityLabel
from common.recording import Recording
from tests.conftest import ROOT, System, spinning, wait_for

SENSORS = '[[service]]\nname = "sensors"\nmodule = "services.sensors"\n'


@pytest.fixture(scope="module")
def sensors(tmp_path_factory):
    system = System(tmp_path_factory.mktemp("sensors"), SENSORS)
    probe = system.client("probe")
    wait_for(lambda: "sensors" in probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


class Collector:
    def __init__(self) -> None:
        self.items: list = []
        self.lock = threading.Lock()

    def __call__(self, message) -> None:
        with self.lock:
            self.items.append(message)

    def snapshot(self) -> list:
        with self.lock:
            return list(self.items)


def test_streams_arrive_at_their_rates_with_regular_stamps(sensors):
    with sensors.client() as bus:
        tof, camera, labels = Collector(), Collector(), Collector()
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, tof, stream=False, capacity=64)
        bus.subscribe(bus.key("sensors", "camera"), Image, camera, stream=False, capacity=64)
        bus.subscribe(bus.key("sensors", "truth", "activity"), ActivityLabel, labels, stream=False)
        with spinning(bus):
            wait_for(lambda: len(tof.snapshot()) >= 20 and len(camera.snapshot()) >= 8, 30)
        clouds = tof.snapshot()
        assert bus.errors_sent == 0
    stamps = np.array([c.stamp for c in clouds])
    steps = np.diff(stamps) * 15.0
    # every stamp is on the sensor's 15 Hz grid; a skipped frame leaves a whole gap
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-4)  # float64 stamps near 1.8e9 s
    assert np.all(np.round(steps) >= 1)
    assert clouds[0].width == 160 and clouds[0].height == 124
    assert camera.snapshot()[0].width == 320
    assert {label.person for label in labels.snapshot()} == {1}


def test_camera_obeys_pan_tilt_commands(sensors):
    with sensors.client() as bus:
        infos = Collector()
        bus.subscribe(bus.key("sensors", "camera", "info"), CameraInfo, infos, stream=True)
        command = bus.publisher(bus.key("sensors", "camera", "command"), stream=False)
        with spinning(bus):
            wait_for(lambda: infos.snapshot(), 20)
            command.wait_for_subscribers(5)
            command.put(CameraCommand(stamp=0.0, id="look-left", pan=0.4, tilt=0.1))
            done = wait_for(
                lambda: [i for i in infos.snapshot() if abs((i.pan or 0) - 0.4) < 1e-9], 20
            )
        assert done[-1].tilt == pytest.approx(0.1)


def test_a_bad_command_is_refused_and_the_streams_go_on(sensors):
    with sensors.client() as bus:
        errors, clouds = Collector(), Collector()
        bus.subscribe(bus.key("sensors", "error"), Error, errors, stream=False)
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, clouds, stream=True)
        raw = bus.publisher(bus.key("sensors", "camera", "command"), stream=False)
        command = CameraCommand(stamp=0.0, source="tester", id="c", pan=0.1, tilt=0.0)
        document = encode(command).replace(b'tilt="0.0"', b'tilt="9.0"')
        with spinning(bus):
            raw.wait_for_subscribers(5)
            raw.put_bytes(document)
            error = wait_for(lambda: errors.snapshot(), 20)[0]
            seen = len(clouds.snapshot())
            wait_for(lambda: len(clouds.snapshot()) > seen + 3, 20)
    assert error.code == "invalid"
    assert "camera/command" in error.key


def test_a_bad_scenario_stops_the_service_naming_the_field(sensors, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        (ROOT / "deploy" / "scenarios" / "default.toml").read_text().replace('"blue"', '"mauve"')
    )
    result = subprocess.run(
        [sys.executable, "-m", "services.sensors", "--scenario", str(bad),
         "--connect", sensors.endpoint, "--robot", sensors.robot],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 2
    assert "objects.0" in result.stderr and "mauve" in result.stderr


def test_snapshot_writes_the_image_with_its_truth_and_the_cloud(sensors, tmp_path, capsys):
    bus_args = ["--robot", sensors.robot, "--connect", sensors.endpoint]
    picture = tmp_path / "camera.png"
    assert main([*bus_args, "snapshot", "sensors/camera", str(picture)]) == 0
    assert "faces, hands, tracks" in capsys.readouterr().out
    image = cv2.imread(str(picture))
    assert image.shape == (480, 640, 3)  # enlarged twice for the drawing
    cloud_file = tmp_path / "tof.ply"
    assert main([*bus_args, "snapshot", "sensors/tof", str(cloud_file)]) == 0
    cloud = o3d.io.read_point_cloud(str(cloud_file))
    assert len(cloud.points) > 0.9 * 160 * 124
    assert main([*bus_args, "snapshot", "sensors/tof", str(tmp_path / "tof.png")]) == 1
    assert "write a .ply file" in capsys.readouterr().err


def test_a_recording_played_by_the_sensors_service_arrives_byte_for_byte(start_system):
    # The small sample (body and activity truth): the big one's 4 MB a loop can make a
    # loaded test machine drop frames of the best-effort streams, as it would live.
    sample = ROOT / "recordings" / "sample-activity-wave.mcap"
    recorded = [(m.key, m.data) for m in Recording(sample)]
    # it plays from its start, before this test can listen: loop
    system = start_system(SENSORS + f'args = ["--play", "{sample}", "--loop", "--rate", "4"]\n')
    with system.client() as bus:
        got = Collector()
        bus.subscribe(bus.key("sensors", "**"), None, got, stream=False, capacity=5000, raw=True)

        def every_document_came() -> bool:  # at least three loops, and each document once
            came = {(r.key.split("/", 2)[2], r.payload) for r in got.snapshot()}
            return len(got.snapshot()) >= 3 * len(recorded) and all(m in came for m in recorded)

        with spinning(bus):
            wait_for(every_document_came, 90)
    received = [(r.key.split("/", 2)[2], r.payload) for r in got.snapshot()]
    assert {k for k, _ in received} == {k for k, _ in recorded}
    for key in {k for k, _ in recorded}:
        want = [d for k, d in recorded if k == key]
        positions = [want.index(d) for k, d in received if k == key]  # ValueError: not recorded
        # Each loop plays the key's documents in their order; best effort may lose one on a
        # loaded machine, but over the loops every document arrives.
        assert set(positions) == set(range(len(want))), f"{key}: documents never arrived"
        loops = 1 + sum(b < a for a, b in itertools.pairwise(positions))
        assert loops <= len(positions) / len(want) + 2, f"{key}: out of order"
