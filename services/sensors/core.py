"""The simulated world: people acting their scripts in a room, seen by the robot's sensors.

:class:`World` is built from a :class:`~services.sensors.scenario.Scenario` and answers,
for any world time ``t`` (seconds from the start), what each sensor measures and what
the ground truth is, as documents ready to publish.  It keeps no clock: the node asks
for frames at the sensors' rates, a data-set generator as fast as it likes, and both get
the same documents for the same times.  Every random draw comes from generators seeded
by the scenario's seed and the frame's index, so a world renders the same bytes however
often, and in whatever order, it is asked.

Frames: ``world`` (the robot at the origin, looking along +x, z up), ``tof`` and
``camera`` (optical frames: x right, y down, z forward).  Topics, below the service:
``tof``, ``tof/info``, ``camera``, ``camera/info``, ``audio`` and ``truth/<what>``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from common.arrays import Array
from common.body import (
    JOINTS,
    PARTS,
    REPORTED_ANGLES,
    BodyShape,
    Cylinder,
    body_shape,
    feature_points,
    forward_kinematics,
    rotation_z,
)
from common.messages import Message
from common.messages.body import BodyModel, Joint, Part, Plausibility
from common.messages.geometry import Box2, Point2, Pose, Vec3
from common.messages.perception import (
    Ellipse,
    Face,
    FaceEntry,
    Gaze,
    Gesture,
    Hand,
    HandEntry,
    Speaker,
    Speakers,
    Target,
    Track,
    Track2D,
)
from common.messages.sensors import AudioChunk, CameraCommand, CameraInfo, Image, PointCloud
from common.messages.truth import ActivityLabel, WorldObject, WorldObjects
from services.sensors import audio, render
from services.sensors.motions import Frame, Performance, Subject, heading_to
from services.sensors.scenario import COLOURS, ObjectSpec, PersonSpec, Scenario, Step

Vector = NDArray[np.float64]
Outputs = list[tuple[str, Message]]
People = list[tuple["Actor", Frame, "Step | None"]]
#: A stream of the world: name, period (seconds), what a frame at time t renders.
Stream = tuple[str, float, Callable[[float], Outputs]]

#: The gesture truth of the activities that are gestures.
GESTURE_OF = {"point": "pointing", "wave": "waving", "call": "beckoning"}

#: Streams of the world and their random-number stream ids (for per-frame generators).
_TOF, _CAMERA, _AUDIO = 1, 2, 3

#: Fewest visible pixels for a region to be in the image truth.
MIN_PIXELS = 12


# -- objects ----------------------------------------------------------------------------

#: Radius and height of each object type, metres.
OBJECT_SIZES = {
    "cup": (0.04, 0.10),
    "mug": (0.045, 0.095),
    "ball": (0.06, 0.12),
    "bottle": (0.035, 0.25),
    "box": (0.06, 0.08),
}


def _object_mesh(spec: ObjectSpec, base: Vector) -> tuple[Vector, NDArray[np.int32]]:
    radius, height = OBJECT_SIZES[spec.type]
    if spec.type == "ball":
        mesh = o3d.geometry.TriangleMesh.create_sphere(radius, 16)
        vertices, triangles = render.legacy_to_arrays(mesh)
        return vertices + base + [0, 0, radius], triangles
    if spec.type == "box":
        return render.box(np.array([2 * radius, 2 * radius, height]), base - [radius, radius, 0])
    top = 0.75 if spec.type == "cup" else 1.0  # cups narrow towards the base
    body = Cylinder(height, radius * top, radius * top, radius, radius)
    vertices, triangles = render.frustum_mesh(body, 20)
    if spec.type == "mug":  # a handle on the far side from the robot
        handle = o3d.geometry.TriangleMesh.create_torus(0.03, 0.008, 12, 6)
        hv, ht = render.legacy_to_arrays(handle)
        hv = hv @ np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]]).T + [radius + 0.015, 0, height / 2]
        vertices, triangles = np.vstack([vertices, hv]), np.vstack([triangles, ht + len(vertices)])
    return vertices + base, triangles


# -- the stage --------------------------------------------------------------------------


def _clutter_texture(
    rng: np.random.Generator, size: tuple[float, float], count: int, base: tuple[float, ...]
) -> NDArray[np.float32]:
    """A wall, ``size`` (width, height) metres at 100 texels/m, with posters and shelves."""
    width, height = (int(s * 100) for s in size)
    tex = np.empty((height, width, 3), np.float32)
    tex[:] = base
    for _ in range(count):
        w, h = rng.integers(15, 90, 2)
        x, y = rng.integers(0, max(width - w, 1)), rng.integers(0, max(height - h, 1))
        tex[y : y + h, x : x + w] = rng.uniform(0.05, 0.95, 3)
        if rng.random() < 0.4:  # stripes: book spines, a shelf's content
            stripes = rng.uniform(0.05, 0.95, (w, 3)).astype(np.float32)
            tex[y : y + h, x : x + w] = stripes[np.arange(w) // 4 * 4 % w][None, :, :]
    # texture rows run downwards from the top of the wall
    return tex


def _wood(rng: np.random.Generator, size: tuple[float, float], tone: Vector) -> NDArray[np.float32]:
    width, height = (int(s * 100) for s in size)
    grain = 0.85 + 0.15 * np.sin(np.arange(width)[None, :] / 3.0 + rng.uniform(0, 6, (height, 1)))
    planks = 0.9 + 0.1 * rng.random((height // 15 + 1, 1)).repeat(15, 0)[:height]
    return (tone[None, None, :] * (grain * planks)[..., None]).astype(np.float32)


def build_stage(scenario: Scenario) -> render.Stage:
    """The static meshes: room, furniture and objects."""
    rng = np.random.default_rng([scenario.seed, 0])
    room = scenario.room
    (x0, x1), (y0, y1), top = room.x, room.y, room.height
    stage = render.Stage()
    wall = (0.78, 0.76, 0.70)
    per_wall = max(room.clutter // 4, 0)
    floor_tex = _wood(rng, (x1 - x0, y1 - y0), np.array([0.45, 0.32, 0.2]))
    v, f = render.box(np.array([x1 - x0, y1 - y0, 0.02]), np.array([x0, y0, -0.02]))
    stage.add(
        v,
        f,
        render.Surface(
            "room",
            (0.4, 0.3, 0.2),
            floor_tex,
            (np.array([x0, y0, 0.0]), np.array([0, 1.0, 0]), np.array([1.0, 0, 0])),
        ),
    )
    v, f = render.box(np.array([x1 - x0, y1 - y0, 0.02]), np.array([x0, y0, top]))
    stage.add(v, f, render.Surface("room", (0.9, 0.9, 0.9)))
    # Walls: far (x = x1), near (x = x0), left (y = y1), right (y = y0); each textured.
    walls = [
        ((0.02, y1 - y0, top), (x1, y0, 0), (x1, y1, top), (0, -1.0, 0)),
        ((0.02, y1 - y0, top), (x0 - 0.02, y0, 0), (x0, y0, top), (0, 1.0, 0)),
        ((x1 - x0, 0.02, top), (x0, y1, 0), (x0, y1, top), (1.0, 0, 0)),
        ((x1 - x0, 0.02, top), (x0, y0 - 0.02, 0), (x1, y0, top), (-1.0, 0, 0)),
    ]
    for size, corner, tex_origin, u_axis in walls:
        along = max(size[0], size[1])
        texture = _clutter_texture(rng, (along, top), per_wall, wall)
        frame = (np.array(tex_origin), np.array(u_axis), np.array([0, 0, -1.0]))
        v, f = render.box(np.array(size), np.array(corner))
        stage.add(v, f, render.Surface("room", wall, texture, frame))
    if scenario.table is not None:
        t = scenario.table
        cx, cy = t.centre
        sx, sy = t.size
        tone = np.array([0.55, 0.38, 0.22])
        top_tex = _wood(rng, (sy, sx), tone)
        v, f = render.box(
            np.array([sx, sy, 0.03]), np.array([cx - sx / 2, cy - sy / 2, t.height - 0.03])
        )
        stage.add(
            v,
            f,
            render.Surface(
                "table",
                tuple(tone),
                top_tex,
                (
                    np.array([cx - sx / 2, cy - sy / 2, 0]),
                    np.array([0, 1.0, 0]),
                    np.array([1.0, 0, 0]),
                ),
            ),
        )
        for dx in (-1, 1):
            for dy in (-1, 1):
                leg = np.array(
                    [cx + dx * (sx / 2 - 0.06) - 0.025, cy + dy * (sy / 2 - 0.06) - 0.025, 0]
                )
                v, f = render.box(np.array([0.05, 0.05, t.height - 0.03]), leg)
                stage.add(v, f, render.Surface("table", (0.3, 0.2, 0.12)))
    for chair in scenario.chairs:
        _add_chair(stage, chair.centre, np.radians(chair.heading), chair.seat)
    for spec in scenario.objects:
        v, f = _object_mesh(spec, object_base(scenario, spec))
        stage.add(v, f, render.Surface("object", COLOURS[spec.colour], object_id=spec.id))
    return stage


def _add_chair(
    stage: render.Stage, centre: tuple[float, float], heading: float, seat: float
) -> None:
    turn = rotation_z(heading)
    parts = [
        ((0.42, 0.42, 0.04), (-0.21, -0.21, seat - 0.04)),
        ((0.42, 0.04, 0.45), (-0.21, -0.25, seat)),
    ]
    parts += [
        ((0.04, 0.04, seat - 0.04), (dx * 0.17 - 0.02, dy * 0.17 - 0.02, 0))
        for dx in (-1, 1)
        for dy in (-1, 1)
    ]
    for size, corner in parts:
        v, f = render.box(np.array(size), np.array(corner))
        stage.add(v @ turn.T + [*centre, 0], f, render.Surface("chair", (0.25, 0.25, 0.28)))


def object_base(scenario: Scenario, spec: ObjectSpec) -> Vector:
    """World position of the centre of an object's base."""
    z = scenario.table.height if spec.on == "table" and scenario.table is not None else 0.0
    return np.array([*spec.position, z])


# -- people -----------------------------------------------------------------------------


@dataclass
class Actor:
    """One person of the scenario and the performances of their script, timed."""

    spec: PersonSpec
    subject: Subject
    steps: list[tuple[float, Performance, Step | None]]  # start, performance, script step
    says: list[tuple[float, float]]
    looks: dict[str, tuple[float, float, float]]

    def at(self, t: float) -> tuple[Frame, Step | None] | None:
        """The person at world time ``t`` and their script step, ``None`` before they enter."""
        if t < self.spec.enter:
            return None
        for start, performance, step in reversed(self.steps):
            if t >= start:
                return performance.at(t - start), step
        return None

    @property
    def end(self) -> float:
        """When the script ends (the person then stands idle)."""
        start, _, _ = self.steps[-1]
        return start


def _cast(scenario: Scenario, spec: PersonSpec) -> Actor:
    """Time the script of one person: each step starts where and when the last ended."""
    rng = np.random.default_rng([scenario.seed, 100 + spec.id])
    shape = body_shape(spec.stature, spec.age_class, spec.build)
    subject = Subject(spec.name, shape, spec.speed, spec.amplitude, spec.handedness, spec.noise)
    targets = {  # the top centre of each object
        o.id: object_base(scenario, o) + np.array([0, 0, OBJECT_SIZES[o.type][1]])
        for o in scenario.objects
    }
    position = np.array(spec.start, dtype=float)
    heading = (
        heading_to(position, np.zeros(2)) if spec.heading == "robot" else np.radians(spec.heading)
    )
    t = spec.enter
    steps: list[tuple[float, Performance, Step | None]] = []
    says = []
    for step in spec.script:
        facing = heading
        if step.face == "robot":
            facing = heading_to(position, np.zeros(2))
        elif step.face is not None:
            facing = heading_to(position, targets[step.face])
        elif step.target is not None:
            facing = heading_to(position, targets[step.target])
        performance = Performance.draw(
            step.activity,
            subject,
            rng,
            start=position,
            heading=facing,
            target=targets.get(step.target) if step.target else None,
            destination=step.to,
            hold=step.duration,
            cycles=step.cycles,
            turn_from=heading,
        )
        steps.append((t, performance, step))
        if step.say:
            says.append(
                (t + performance.lead_in, t + performance.lead_in + _speech_length(step.say))
            )
        t += performance.duration
        if step.to is not None:
            position = np.array(step.to, dtype=float)
        heading = performance.heading
    # after the script the person stands idle where they are
    rest = Performance.draw(
        "idle", subject, rng, start=position, heading=heading, hold=1e6, turn_from=heading
    )
    steps.append((t, rest, None))
    looks = {name: COLOURS[getattr(spec, name)] for name in ("skin", "hair", "shirt", "trousers")}
    return Actor(spec, subject, steps, says, looks)


def _speech_length(text: str) -> float:
    """Seconds to say ``text``: about 14 characters a second."""
    return max(0.4, len(text) / 14.0)


# -- the world --------------------------------------------------------------------------


class World:
    """The world of one scenario; every method is a pure function of the time asked for.

    Parameters
    ----------
    scenario : Scenario
    epoch : float
        Stamp of world time 0, seconds (the node passes the wall clock at start; data
        sets a fixed value, so that their bytes do not depend on when they were made).
    """

    def __init__(self, scenario: Scenario, epoch: float = 0.0) -> None:
        self.scenario = scenario
        self.epoch = epoch
        self.stage = build_stage(scenario)
        self._staged: tuple[float, tuple[People, render.Stage, list[dict[str, Vector]]]] | None = (
            None
        )
        self.actors = [_cast(scenario, spec) for spec in scenario.people]
        cam = scenario.camera
        self.pan, self.tilt = cam.pan, cam.tilt
        self._move: tuple[float, float, float, float, float] | None = (
            None  # t0, pan0, tilt0, pan1, tilt1
        )
        self._speed = cam.max_speed
        centre = np.array([0.0, 0.0, scenario.audio.height])
        self.microphones = audio.microphone_positions(centre, scenario.audio.spacing)
        self.tof_camera = render.Pinhole.looking(
            scenario.tof.width,
            scenario.tof.height,
            scenario.tof.hfov,
            np.array(scenario.tof.position),
            0.0,
            0.0,
        )

    # -- time --

    @property
    def duration(self) -> float:
        """Seconds the scenario lasts: as given, or until every script has ended."""
        if self.scenario.duration is not None:
            return self.scenario.duration
        return max((actor.end for actor in self.actors), default=10.0)

    def world_time(self, t: float) -> float:
        """``t`` wrapped into the scenario when it loops."""
        return t % self.duration if self.scenario.loop else t

    def stamp(self, t: float) -> float:
        return self.epoch + t

    def streams(self) -> list[Stream]:
        """The world's streams: name, period (seconds) and what a frame at ``t`` renders.

        Frames of a stream fall on its grid ``k * period``; the live node and the data-set
        generator walk the same grids, so both render the same frames.
        """
        s = self.scenario
        return [
            ("tof", 1.0 / s.tof.rate, self.tof),
            ("camera", 1.0 / s.camera.rate, self.camera),
            ("audio", s.audio.chunk, self.audio),
            ("objects", 1.0, self.objects),
        ]

    def frames(
        self, end: float, streams: Sequence[Stream] | None = None, start: float = 0.0
    ) -> Iterator[tuple[float, Outputs]]:
        """Every frame of ``streams`` (default: :meth:`streams`) due in [start, end), in order."""
        chosen = list(self.streams() if streams is None else streams)
        index = [math.ceil(start / period - 1e-9) for _, period, _ in chosen]
        while True:
            due = [k * period for k, (_, period, _) in zip(index, chosen, strict=True)]
            i = int(np.argmin(due)) if due else 0
            if not due or due[i] >= end:
                return
            index[i] += 1
            yield due[i], chosen[i][2](due[i])

    def _rng(self, stream: int, t: float) -> np.random.Generator:
        return np.random.default_rng([self.scenario.seed, stream, round(t * 1e6)])

    # -- the pan-tilt head --

    def command(self, command: CameraCommand, t: float) -> None:
        """Start moving the head towards the command's pan and tilt at time ``t``."""
        pan0, tilt0 = self.head_at(t)
        pan1 = float(np.clip(command.pan, -np.pi, np.pi))
        tilt1 = float(np.clip(command.tilt, -1.5, 1.5))
        self._speed = min(
            command.speed or self.scenario.camera.max_speed, self.scenario.camera.max_speed
        )
        self._move = (t, pan0, tilt0, pan1, tilt1)

    def head_at(self, t: float) -> tuple[float, float]:
        """Pan and tilt at time ``t``: moving at the head's speed towards the last command."""
        if self._move is None:
            return self.pan, self.tilt
        t0, pan0, tilt0, pan1, tilt1 = self._move
        distance = max(abs(pan1 - pan0), abs(tilt1 - tilt0))
        f = 1.0 if distance == 0 else min(max((t - t0) * self._speed / distance, 0.0), 1.0)
        return pan0 + f * (pan1 - pan0), tilt0 + f * (tilt1 - tilt0)

    def colour_camera(self, t: float) -> render.Pinhole:
        cam = self.scenario.camera
        pan, tilt = self.head_at(t)
        return render.Pinhole.looking(
            cam.width, cam.height, cam.hfov, np.array(cam.position), pan, tilt
        )

    # -- people --

    def people_at(self, t: float) -> list[tuple[Actor, Frame, Step | None]]:
        """The people in the room at ``t``, each with their frame and script step."""
        wt = self.world_time(t)
        out = []
        for actor in self.actors:
            found = actor.at(wt)
            if found is not None:
                out.append((actor, *found))
        return out

    def _stage_at(self, t: float) -> tuple[People, render.Stage, list[dict[str, Vector]]]:
        """The people at ``t`` placed on the stage; the cameras of one instant share it."""
        if self._staged is not None and self._staged[0] == t:
            return self._staged[1]
        people = self.people_at(t)
        stage = self.stage.extended()
        all_poses = []
        for actor, frame, _ in people:
            poses = forward_kinematics(actor.subject.shape, frame.posture)
            stage.add_body(actor.spec.id, actor.subject.shape, poses, actor.looks)
            all_poses.append(poses)
        self._staged = (t, (people, stage, all_poses))
        return people, stage, all_poses

    def _light(self, t: float) -> float:
        times, values = zip(*self.scenario.lighting, strict=True)
        return float(np.interp(self.world_time(t), times, values))

    # -- sensors --

    def tof(self, t: float) -> Outputs:
        """The point cloud at ``t``, its calibration and the body and activity truth."""
        spec = self.scenario.tof
        _, stage, _ = self._stage_at(t)
        depth = render.cast_depth(
            stage, self.tof_camera, spec.min_range, spec.max_range, spec.noise, self._rng(_TOF, t)
        )
        stamp = self.stamp(t)
        cloud = PointCloud(
            stamp=stamp,
            frame="tof",
            width=spec.width,
            height=spec.height,
            min_range=spec.min_range,
            max_range=spec.max_range,
            points=Array.from_numpy(depth.points),
            amplitude=Array.from_numpy(depth.amplitude),
        )
        out: Outputs = [("tof", cloud), ("tof/info", _info(self.tof_camera, "tof", stamp))]
        return out + self.truth(t, _support(stage, depth.geometry))

    def truth(self, t: float, support: dict[tuple[int, str], int] | None = None) -> Outputs:
        """The body, activity and gesture truth of every person at ``t``.

        ``support`` counts the time-of-flight points on each (person, part); without a
        rendered cloud every part's support is 0.
        """
        people, _, all_poses = self._stage_at(t)
        stamp = self.stamp(t)
        out: Outputs = []
        for (actor, frame, step), poses in zip(people, all_poses, strict=True):
            label = ActivityLabel(
                stamp=stamp, person=actor.spec.id, activity=frame.activity, phase=frame.phase,
                subject=actor.spec.name, sequence=self.scenario.name,
            )  # fmt: skip
            out += [
                ("truth/body", _body_truth(actor, frame, poses, support or {}, stamp)),
                ("truth/activity", label),
                ("truth/gesture", _gesture(actor, frame, step, poses, stamp)),
            ]
        return out

    def camera(self, t: float) -> Outputs:
        """The colour image at ``t``, its calibration and the image truth."""
        spec = self.scenario.camera
        people, stage, all_poses = self._stage_at(t)
        camera = self.colour_camera(t)
        light = np.array([2.0, 0.0, self.scenario.room.height - 0.1])
        frame = render.shade_colour(
            stage, camera, light, self._light(t), spec.noise, self._rng(_CAMERA, t)
        )
        stamp = self.stamp(t)
        pan, tilt = self.head_at(t)
        image = Image(
            stamp=stamp,
            frame="camera",
            width=spec.width,
            height=spec.height,
            pixel_format="bgr8",
            pixels=Array.from_numpy(frame.bgr),
        )
        tracks, faces, hands = _image_truth(stage, frame, camera, people, all_poses)
        return [
            ("camera", image),
            ("camera/info", _info(camera, "camera", stamp, pan, tilt)),
            ("truth/tracks", Track2D(stamp=stamp, frame="camera", tracks=tracks)),
            ("truth/faces", Face(stamp=stamp, frame="camera", faces=faces)),
            ("truth/hands", Hand(stamp=stamp, frame="camera", hands=hands)),
        ]

    def audio(self, t: float) -> Outputs:
        """One chunk of stereo audio starting at ``t`` and who speaks in it."""
        spec = self.scenario.audio
        frames = round(spec.chunk * spec.rate)
        voices = []
        speakers = []
        centre = self.microphones.mean(axis=0)
        for actor, frame, _ in self.people_at(t + spec.chunk / 2):
            poses = forward_kinematics(actor.subject.shape, frame.posture)
            mouth = feature_points(actor.subject.shape, poses)["head_centre"]
            voice = audio.Voice(
                actor.spec.voice, mouth, tuple(actor.says), phase=actor.spec.id * 1.3
            )
            voices.append(voice)
            wt = self.world_time(t + spec.chunk / 2)
            if voice.gate(np.array([wt]))[0] > 0:
                speakers.append(
                    Speaker(
                        azimuth=audio.azimuth(mouth, centre),
                        confidence=1.0,
                        voice=True,
                        person=actor.spec.id,
                    )
                )
        samples = audio.hear(
            voices,
            self.microphones,
            self.world_time(t),
            frames,
            spec.rate,
            spec.noise,
            self._rng(_AUDIO, t),
        )
        stamp = self.stamp(t)
        return [
            (
                "audio",
                AudioChunk(
                    stamp=stamp,
                    sample_rate=spec.rate,
                    channels=2,
                    samples=Array.from_numpy(samples),
                ),
            ),
            ("truth/speakers", Speakers(stamp=stamp, frame="world", speakers=speakers)),
        ]

    def objects(self, t: float) -> Outputs:
        """Where the objects are (they stay put in this world)."""
        objects = [
            WorldObject(
                id=o.id,
                type=o.type,
                colour=o.colour,
                radius=OBJECT_SIZES[o.type][0],
                height=OBJECT_SIZES[o.type][1],
                owner=o.owner,
                pose=Pose.from_matrix(_translation(object_base(self.scenario, o))),
            )
            for o in self.scenario.objects
        ]
        return [
            ("truth/objects", WorldObjects(stamp=self.stamp(t), frame="world", objects=objects))
        ]


# -- truth helpers ----------------------------------------------------------------------


def _translation(xyz: Vector) -> Vector:
    out = np.eye(4)
    out[:3, 3] = xyz
    return out


def _info(
    camera: render.Pinhole,
    frame: str,
    stamp: float,
    pan: float | None = None,
    tilt: float | None = None,
) -> CameraInfo:
    return CameraInfo(
        stamp=stamp,
        frame=frame,
        width=camera.width,
        height=camera.height,
        fx=camera.fx,
        fy=camera.fy,
        cx=camera.cx,
        cy=camera.cy,
        pan=pan,
        tilt=tilt,
        pose=Pose.from_matrix(camera.pose),
    )


def _gesture(
    actor: Actor, frame: Frame, step: Step | None, poses: dict[str, Vector], stamp: float
) -> Gesture:
    """The gesture truth: pointing (with its target), waving, beckoning or none."""
    kind = GESTURE_OF.get(frame.activity) if frame.phase == "activity" else None
    if kind is None:
        return Gesture(
            stamp=stamp, frame="world", kind="none", confidence=1.0, person=actor.spec.id
        )
    points = feature_points(actor.subject.shape, poses)
    direction, targets = None, []
    if kind == "pointing":
        ray = points["r_dactylion"] - points["r_shoulder"]
        direction = Vec3.of(ray / np.linalg.norm(ray))
        if step is not None and step.target is not None:
            targets = [Target(object=step.target, probability=1.0)]
    return Gesture(
        stamp=stamp,
        frame="world",
        kind=kind,
        confidence=1.0,
        person=actor.spec.id,
        origin=Vec3.of(points["r_hand"]),
        direction=direction,
        targets=targets,
    )


def _support(stage: render.Stage, geometry: NDArray[np.int64]) -> dict[tuple[int, str], int]:
    """Time-of-flight points on each body part, by (person, part)."""
    out: dict[tuple[int, str], int] = {}
    ids, counts = np.unique(geometry, return_counts=True)
    for index, count in zip(ids, counts, strict=True):
        surface = stage.surfaces[index]
        if surface.kind == "body" and surface.person is not None and surface.part is not None:
            out[(surface.person, surface.part)] = int(count)
    return out


def _body_truth(
    actor: Actor,
    frame: Frame,
    poses: dict[str, Vector],
    support: dict[tuple[int, str], int],
    stamp: float,
) -> BodyModel:
    shape: BodyShape = actor.subject.shape
    parts = []
    for name in PARTS:
        c = shape.parts[name]
        parts.append(
            Part(
                name=name,
                confidence=1.0,
                support=support.get((actor.spec.id, name), 0),
                length=c.length,
                radius_top=c.major_top,
                radius_bottom=c.major_bottom,
                minor_top=c.minor_top,
                minor_bottom=c.minor_bottom,
                pose=Pose.from_matrix(poses[name]),
            )
        )
    joints = [
        Joint(
            name=j.name,
            kind=j.kind,
            angles=tuple(
                float(a) for a in frame.posture.angles_of(j.name)[: REPORTED_ANGLES[j.kind]]
            ),
        )
        for j in JOINTS
    ]
    return BodyModel(
        stamp=stamp,
        frame="world",
        person=actor.spec.id,
        iterations=0,
        residual=0.0,
        lost=False,
        height=shape.stature,
        parts=parts,
        joints=joints,
        plausibility=Plausibility(verdict="plausible", age_class=shape.age_class),
    )


def ellipse_of(mask: NDArray[np.bool_]) -> tuple[Ellipse, Box2] | None:
    """Zivkovic's region ellipse of a pixel mask (seed eqs. 1–3) and its bounding box.

    θ is the mean pixel and V the covariance of the pixels; the ellipse carries the upper
    Cholesky factor U of V = UᵀU.
    """
    v, u = np.nonzero(mask)
    if len(u) < MIN_PIXELS:
        return None
    xy = np.stack([u, v], 1).astype(float)
    centre = xy.mean(axis=0)
    cov = np.cov(xy.T, bias=True) + np.eye(2) * (1 / 12)  # a pixel's own extent
    lower = np.linalg.cholesky(cov)  # V = L Lᵀ, so U = Lᵀ
    upper = lower.T
    box = Box2(
        u=float(u.min()),
        v=float(v.min()),
        width=float(u.max() - u.min() + 1),
        height=float(v.max() - v.min() + 1),
    )
    ellipse = Ellipse(
        u=float(centre[0]),
        v=float(centre[1]),
        scale_x=float(upper[0, 0]),
        scale_y=float(upper[1, 1]),
        skew=float(upper[0, 1]),
    )
    return ellipse, box


def _gaze(head_pose: Vector, camera: render.Pinhole) -> Gaze:
    """Gaze class from the angle between the face direction and the way to the camera."""
    forward = head_pose[:2, 1] / max(float(np.linalg.norm(head_pose[:2, 1])), 1e-9)
    to_camera = camera.pose[:2, 3] - head_pose[:2, 3]
    to_camera /= max(float(np.linalg.norm(to_camera)), 1e-9)
    angle = float(np.degrees(np.arccos(np.clip(forward @ to_camera, -1.0, 1.0))))
    if angle < 20:
        return "toward"
    if angle > 75:
        return "away"
    side = to_camera[0] * forward[1] - to_camera[1] * forward[0]
    return "left" if side > 0 else "right"


def _image_truth(
    stage: render.Stage,
    frame: render.ColourFrame,
    camera: render.Pinhole,
    people: People,
    all_poses: list[dict[str, Vector]],
) -> tuple[list[Track], list[FaceEntry], list[HandEntry]]:
    """Tracks (person, head, hands), faces and hands as the image shows them."""
    owner = np.array([s.person if s.kind == "body" else -1 for s in stage.surfaces] + [-1])
    part = np.array([s.part or "" for s in stage.surfaces] + [""])
    who = owner[frame.geometry]
    what = part[frame.geometry]
    world_to_optical = np.linalg.inv(camera.pose)
    tracks, faces, hands = [], [], []
    for (actor, act, _), poses in zip(people, all_poses, strict=True):
        pid = actor.spec.id
        mine = who == pid
        points = feature_points(actor.subject.shape, poses)
        regions = {
            "person": mine,
            "head": mine & (what == "head"),
            "hand_left": mine & frame.skin & (what == "lower_arm_left"),
            "hand_right": mine & frame.skin & (what == "lower_arm_right"),
        }
        for k, (label, mask) in enumerate(regions.items()):
            found = ellipse_of(mask)
            if found is not None:
                ellipse, box = found
                tracks.append(
                    Track(id=pid * 10 + k, confidence=1.0, label=label, ellipse=ellipse, box=box)
                )
        face = ellipse_of(mine & frame.face)
        if face is not None:
            centre = points["head_centre"] @ world_to_optical[:3, :3].T + world_to_optical[:3, 3]
            faces.append(
                FaceEntry(
                    id=pid,
                    confidence=1.0,
                    gaze=_gaze(poses["head"], camera),
                    box=face[1],
                    position=Vec3.of(centre),
                )
            )
        for k, side in ((2, "left"), (3, "right")):
            found = ellipse_of(regions[f"hand_{side}"])
            if found is None:
                continue
            ellipse, box = found
            palm = points[f"{side[0]}_hand"] @ world_to_optical[:3, :3].T + world_to_optical[:3, 3]
            posture = "point" if act.activity == "point" and side == "right" else "open"
            hands.append(
                HandEntry(
                    id=pid * 10 + k,
                    side=side,
                    confidence=1.0,
                    posture=posture,
                    box=box,
                    centre=Point2(u=ellipse.u, v=ellipse.v),
                    position=Vec3.of(palm),
                )
            )
    return tracks, faces, hands
