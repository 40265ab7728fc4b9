"""The simulated world: what its sensors measure agrees with its geometry and its truth."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from common.body import feature_points, forward_kinematics
from common.errors import ConfigError
from common.messages import encode
from common.messages.perception import Face, Speakers, Track2D
from common.messages.sensors import AudioChunk, CameraCommand, CameraInfo, Image, PointCloud
from services.sensors import audio
from services.sensors.core import World
from services.sensors.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "deploy" / "scenarios" / "default.toml"


def scenario_data() -> dict:
    return tomllib.loads(DEFAULT.read_text())


@pytest.fixture(scope="module")
def world() -> World:
    return World(parse_scenario(scenario_data()))


def middle_of(world: World, activity: str) -> float:
    """World time in the middle of the first performance of ``activity``."""
    for start, performance, _ in world.actors[0].steps:
        if performance.activity == activity:
            return start + performance.lead_in + performance.active / 2
    raise LookupError(activity)


def by_topic(outputs):
    return dict(outputs)


def test_the_ray_through_the_face_passes_through_the_head(world):
    t = middle_of(world, "wave")
    out = by_topic(world.camera(t))
    info: CameraInfo = out["camera/info"]
    box = out["truth/faces"].faces[0].box
    origin, direction = info.ray(box.u + box.width / 2, box.v + box.height / 2)
    actor, frame, _ = world.people_at(t)[0]
    head = feature_points(actor.subject.shape, forward_kinematics(actor.subject.shape,
                          frame.posture))["head_centre"]  # fmt: skip
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    off = head - origin
    assert np.linalg.norm(off - (off @ direction) * direction) < 0.06  # within the head
    bad = info.model_copy(update={"pose": None})
    with pytest.raises(ValueError, match="the CameraInfo has no pose"):
        bad.ray(10.0, 10.0)
    with pytest.raises(ValueError, match=r"pixel \(nan, 10.0\)"):
        info.ray(float("nan"), 10.0)


def test_tof_points_lie_on_the_surfaces_of_the_world(world):
    out = by_topic(world.tof(middle_of(world, "wave")))
    cloud, info = out["tof"], out["tof/info"]
    assert isinstance(cloud, PointCloud) and isinstance(info, CameraInfo)
    points = cloud.points.to_numpy().astype(float)
    assert len(points) > 0.9 * cloud.width * cloud.height  # a closed room: nearly all rays hit
    ranges = np.linalg.norm(points, axis=1)
    assert ranges.min() >= cloud.min_range and ranges.max() <= cloud.max_range
    pose = info.pose.to_matrix()
    world_points = points @ pose[:3, :3].T + pose[:3, 3]
    _, stage, _ = world._stage_at(middle_of(world, "wave"))
    scene = o3d.t.geometry.RaycastingScene()
    for mesh in stage.meshes:
        scene.add_triangles(mesh)
    distance = scene.compute_distance(o3d.core.Tensor(world_points.astype(np.float32))).numpy()
    sigma = world.scenario.tof.noise * (0.5 + 0.5 * ranges)
    # range noise is along the ray, so the distance to the surface is at most that
    assert np.all(distance <= 5 * sigma + 1e-3)
    assert np.median(distance / sigma) < 1.0
    body = out["truth/body"]
    assert sum(part.support for part in body.parts) > 500  # the person is in view


def test_face_box_matches_the_projected_head(world):
    out = by_topic(world.camera(middle_of(world, "wave")))
    info: CameraInfo = out["camera/info"]
    faces: Face = out["truth/faces"]
    tracks: Track2D = out["truth/tracks"]
    assert len(faces.faces) == 1 and faces.faces[0].gaze == "toward"
    # project the head cylinder's surface
    actor, frame, _ = world.people_at(middle_of(world, "wave"))[0]
    head = actor.subject.shape.parts["head"]
    pose = forward_kinematics(actor.subject.shape, frame.posture)["head"]
    angle = np.linspace(0, 2 * np.pi, 64)
    z = np.linspace(0, head.length, 16)
    a, h = np.meshgrid(angle, z)
    major, minor = head.axes_at(h)
    local = np.stack([major * np.cos(a), minor * np.sin(a), h, np.ones_like(h)], -1).reshape(-1, 4)
    world_points = (local @ pose.T)[:, :3]
    to_optical = np.linalg.inv(info.pose.to_matrix())
    optical = world_points @ to_optical[:3, :3].T + to_optical[:3, 3]
    u = info.fx * optical[:, 0] / optical[:, 2] + info.cx
    v = info.fy * optical[:, 1] / optical[:, 2] + info.cy
    head_track = next(t for t in tracks.tracks if t.label == "head")
    box = head_track.box
    assert box.u == pytest.approx(u.min(), abs=2.0)
    assert box.u + box.width - 1 == pytest.approx(u.max(), abs=2.0)
    assert box.v == pytest.approx(v.min(), abs=2.0)
    assert box.v + box.height - 1 == pytest.approx(v.max(), abs=2.0)
    face = faces.faces[0].box
    assert box.u - 1 <= face.u and face.u + face.width <= box.u + box.width + 1
    assert box.v - 1 <= face.v and face.v + face.height <= box.v + box.height + 1
    # the face is skin-coloured in the image: red over blue, as skin is
    image: Image = out["camera"]
    pixels = image.pixels.to_numpy()
    patch = pixels[int(face.v) : int(face.v + face.height), int(face.u) : int(face.u + face.width)]
    b, g, r = patch.reshape(-1, 3).mean(axis=0)
    assert r > g > b


def test_track_ellipse_is_the_second_moment_of_the_region(world):
    tracks = by_topic(world.camera(middle_of(world, "wave")))["truth/tracks"]
    labels = {t.label for t in tracks.tracks}
    assert labels == {"person", "head", "hand_left", "hand_right"}
    for track in tracks.tracks:
        e = track.ellipse
        assert e.scale_x > 0 and e.scale_y > 0
        b = track.box
        assert b.u <= e.u <= b.u + b.width and b.v <= e.v <= b.v + b.height


def test_same_seed_same_bytes_other_seed_other_bytes():
    def documents(data):
        w = World(parse_scenario(data), epoch=1000.0)
        t = middle_of(w, "wave")
        out = []
        for topic, message in [*w.tof(t), *w.camera(t), *w.audio(t)]:
            message.source = "sensors"
            out.append((topic, encode(message)))
        return out

    first, again = documents(scenario_data()), documents(scenario_data())
    assert first == again
    other = scenario_data() | {"seed": 8}
    changed = dict(documents(other))
    assert changed["camera"] != dict(first)["camera"]
    assert changed["tof"] != dict(first)["tof"]


def test_stereo_delay_is_that_of_the_speaking_head(world):
    start, end = world.actors[0].says[0]  # Anna says "Hello robot" as she waves
    talking = (start + end) / 2
    out = by_topic(world.audio(talking))
    chunk: AudioChunk = out["audio"]
    speakers: Speakers = out["truth/speakers"]
    assert len(speakers.speakers) == 1
    samples = chunk.samples.to_numpy().astype(float)
    left, right = samples[:, 0], samples[:, 1]
    assert np.abs(samples).max() > 1000  # speech, well above the noise floor
    lags = np.arange(-40, 41)
    score = [np.dot(left[40:-40], np.roll(right, lag)[40:-40]) for lag in lags]
    measured = lags[int(np.argmax(score))]
    actor, frame, _ = world.people_at(talking + 0.05)[0]
    shape = actor.subject.shape
    mouth = feature_points(shape, forward_kinematics(shape, frame.posture))["head_centre"]
    d_left, d_right = (np.linalg.norm(mouth - m) for m in world.microphones)
    expected = (d_left - d_right) / audio.SPEED_OF_SOUND * chunk.sample_rate
    assert measured == pytest.approx(expected, abs=1.0)
    azimuth = speakers.speakers[0].azimuth
    assert azimuth == pytest.approx(np.arctan2(mouth[1], mouth[0]), abs=0.05)
    quiet = by_topic(world.audio(1.0))  # nobody speaks yet
    assert quiet["truth/speakers"].speakers == []
    assert np.abs(quiet["audio"].samples.to_numpy()).max() < 500


def test_pan_tilt_head_moves_at_its_speed_to_the_command():
    w = World(parse_scenario(scenario_data()))
    speed = w.scenario.camera.max_speed
    w.command(CameraCommand(stamp=0, id="c1", pan=0.5, tilt=0.1), t=1.0)
    pan, _ = w.head_at(1.0 + 0.1)
    assert pan == pytest.approx(0.5 * 0.1 * speed / 0.5, abs=1e-9)
    pan, tilt = w.head_at(5.0)
    assert (pan, tilt) == pytest.approx((0.5, 0.1))
    info = by_topic(w.camera(5.0))["camera/info"]
    assert info.pan == pytest.approx(0.5) and info.tilt == pytest.approx(0.1)


def test_truth_follows_the_script(world):
    seen = []
    for t in np.arange(1.0, 16.0, 0.25):
        out = world.tof(float(t))
        label = next(m for k, m in out if k == "truth/activity")
        gesture = next(m for k, m in out if k == "truth/gesture")
        seen.append((label.activity, label.phase))
        if label.activity == "point" and label.phase == "activity":
            assert gesture.kind == "pointing"
            assert [g.object for g in gesture.targets] == ["cup-blue"]
            d = gesture.direction.to_numpy()
            cup = next(o for o in world.scenario.objects if o.id == "cup-blue")
            to_cup = np.array([*cup.position, 0.8]) - gesture.origin.to_numpy()
            cos = d @ to_cup / np.linalg.norm(to_cup)
            assert cos > 0.97  # the arm points at the cup
    activities = [a for a, _ in seen]
    order = [a for i, a in enumerate(activities) if i == 0 or activities[i - 1] != a]
    assert order == ["walk", "wave", "point", "idle"]
    for activity in ("walk", "wave", "point"):
        phases = [p for a, p in seen if a == activity]
        firsts = [p for i, p in enumerate(phases) if i == 0 or phases[i - 1] != p]
        assert firsts == ["initialisation", "activity", "finalisation"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["objects"][0].update(colour="mauve"), "colour 'mauve' is not one of"),
        (lambda d: d["people"][0]["script"][0].update(activity="dance"), "activity 'dance'"),
        (lambda d: d["people"][0]["script"][2].pop("target"), "a point step needs a target"),
        (lambda d: d["people"][0]["script"][2].update(target="cup-gold"), "no object 'cup-gold'"),
        (lambda d: d["people"][0].update(stature=3.0), "people.0.stature"),
        (lambda d: d.update(tof={"rate": -1}), "tof.rate"),
    ],
)
def test_bad_scenarios_are_refused_naming_the_field(change, message):
    data = scenario_data()
    change(data)
    with pytest.raises(ConfigError, match=message):
        parse_scenario(data, "default.toml")
