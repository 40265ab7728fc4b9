"""Perception on the bus: faces, hands and pointing gestures from the cameras.

Each colour image (``sensors/camera``, with ``sensors/camera/info``) goes through
:class:`~services.perception.core.Perception` with the newest time-of-flight cloud
(``sensors/tof`` and its info) for the 3D positions.  Out go ``perception/faces`` (Face),
``perception/hands`` (Hand) and ``perception/gesture`` (Gesture), stamped with the
image's stamp.  The known objects of the context area come from the scene model: asked
once at the start, then kept current by its events.

Each chunk of stereo audio (``sensors/audio``) goes through the speaker localisation
(:mod:`~services.perception.speakers`); its sources go out on ``perception/speakers``
(Speakers) with where their voice validation stands.  Each image's faces, placed in the
world by the camera's pose, move the voice validation and the person memory on
(:mod:`~services.perception.attention`); the memory goes out on ``perception/persons``
(Persons).
"""

from __future__ import annotations

import logging

import numpy as np

from common.bus import Bus
from common.errors import BusError
from common.imaging import view_of
from common.messages.geometry import Vec3
from common.messages.perception import (
    Face,
    FaceEntry,
    ForgottenEntry,
    Hand,
    PersonEntry,
    Persons,
    Speaker,
    Speakers,
)
from common.messages.scene import Match, SceneEvent, SceneObjectBody, SceneObjects, SceneQuery
from common.messages.sensors import AudioChunk, CameraInfo, Image, PointCloud
from services.perception.attention import (
    Percept,
    PersonMemory,
    Settings,
    Validation,
    View,
    VoiceValidator,
    angle_between,
)
from services.perception.core import Perception
from services.perception.speakers import Geometry, SpeakerLocalizer

log = logging.getLogger(__name__)


class PerceptionNode:
    """Perception on a bus."""

    def __init__(
        self,
        bus: Bus,
        seed: int = 0,
        microphones: Geometry | None = None,
        attention: Settings | None = None,
    ) -> None:
        self.bus = bus
        self.perception = Perception(seed=seed)
        self.camera: CameraInfo | None = None
        self.cloud: PointCloud | None = None
        self.tof: CameraInfo | None = None
        self.objects: dict[str, np.ndarray] = {}
        self.out = {
            topic: bus.publisher(bus.own(topic), stream=True)
            for topic in ("faces", "hands", "gesture")
        }
        bus.subscribe(bus.key("sensors", "camera"), Image, self.on_image, stream=True)
        bus.subscribe(bus.key("sensors", "camera", "info"), CameraInfo, self.on_camera, stream=True)
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, self.on_cloud, stream=True)
        bus.subscribe(bus.key("sensors", "tof", "info"), CameraInfo, self.on_tof, stream=True)
        bus.subscribe(bus.key("scene_model", "event", "*"), SceneEvent, self.on_scene, stream=False)
        self.localizer = SpeakerLocalizer(microphones or Geometry())
        self.speakers = bus.publisher(bus.own("speakers"), stream=True)
        self.validator = VoiceValidator(attention)
        self.memory = PersonMemory(attention)
        self.persons = bus.publisher(bus.own("persons"), stream=True)
        bus.subscribe(bus.key("sensors", "audio"), AudioChunk, self.on_audio, stream=False)
        self._ask_scene()

    def _ask_scene(self) -> None:
        query = SceneQuery(stamp=0.0, id=self.bus.request_id(), match=Match())
        try:
            answer = self.bus.query(
                self.bus.key("scene_model", "query"), query, SceneObjects, timeout=1.0
            )[0]
        except BusError as exc:
            log.info("no known objects yet (%s); the scene model's events will tell", exc)
            return
        assert isinstance(answer, SceneObjects)
        for body in answer.objects:
            self._know(body)

    def _know(self, body: SceneObjectBody) -> None:
        position = body.visual.position if body.visual else None
        if position is None:
            self.objects.pop(body.id, None)
        else:
            self.objects[body.id] = position.to_numpy()

    def on_scene(self, event: SceneEvent) -> None:
        if event.kind == "remove" or event.object is None:
            self.objects.pop(event.object_id, None)
        else:
            self._know(event.object)

    def on_camera(self, info: CameraInfo) -> None:
        self.camera = info

    def on_cloud(self, cloud: PointCloud) -> None:
        self.cloud = cloud

    def on_tof(self, info: CameraInfo) -> None:
        self.tof = info

    def on_image(self, image: Image) -> None:
        if image.pixel_format != "bgr8":
            self.bus.report(
                self.bus.key("sensors", "camera"),
                "unexpected",
                f"perception reads bgr8 images, found {image.pixel_format}",
            )
            return
        camera, tof, cloud = self.camera, self.tof, self.cloud
        view = view_of(image, camera, cloud, tof) if camera and tof and cloud else None
        pixels = view.image if view is not None else image.pixels.to_numpy()
        seen = self.perception.update(image.stamp, pixels, view, list(self.objects.items()))
        self.out["faces"].put(Face(stamp=image.stamp, frame="camera", faces=seen.faces))
        self.out["hands"].put(Hand(stamp=image.stamp, frame="camera", hands=seen.hands))
        self.out["gesture"].put(seen.gesture)
        if camera is not None and camera.pose is not None:
            self._attend(image.stamp, camera, camera.pose.to_matrix(), seen.faces)

    def _attend(
        self, stamp: float, camera: CameraInfo, pose: np.ndarray, faces: list[FaceEntry]
    ) -> None:
        """Voice validation and person memory by the faces of one frame, in the world."""
        view = _view(camera)
        percepts = [_percept(camera, pose, face) for face in faces]
        self.validator.see(view, [p.azimuth for p in percepts])
        voices = [source.azimuth for source in self.validator.trusted()]
        persons = self.memory.update(stamp, view, percepts, voices)
        entries = [
            PersonEntry(
                id=p.id,
                state=p.state.value,
                azimuth=round(p.azimuth, 4),
                trusted=p.trusted,
                moving=p.moving,
                last_seen=p.seen,
                position=None if p.position is None else Vec3.of(p.position.round(3)),
            )
            for p in persons
        ]
        forgotten = [ForgottenEntry(id=p.id) for p in self.memory.forgotten_]
        self.persons.put(Persons(stamp=stamp, frame="world", persons=entries, forgotten=forgotten))

    def on_audio(self, chunk: AudioChunk) -> None:
        samples = chunk.samples.to_numpy()
        if chunk.channels != 2:
            self.bus.report(
                self.bus.key("sensors", "audio"),
                "unexpected",
                f"speaker localisation needs 2 channels, found {chunk.channels}",
            )
            return
        scale = 32768.0 if samples.dtype == np.int16 else 1.0
        try:
            sources = self.localizer.locate(samples / scale, chunk.sample_rate)
        except ValueError as exc:
            self.bus.report(self.bus.key("sensors", "audio"), "invalid", str(exc))
            return
        followed = self.validator.hear(chunk.stamp, [s.azimuth for s in sources])
        gate = self.validator.settings.gate
        speakers = []
        for source, validation in zip(sources, followed, strict=True):
            person = next(
                (p.id for p in self.memory.persons_
                 if angle_between(p.azimuth, source.azimuth) <= gate), None,
            )  # fmt: skip
            speakers.append(
                Speaker(
                    azimuth=round(source.azimuth, 4),
                    confidence=round(source.strength, 4),
                    voice=validation.state is Validation.TRUSTED,
                    person=person,
                    validation=validation.state.value,
                )
            )
        self.speakers.put(Speakers(stamp=chunk.stamp, frame="world", speakers=speakers))


def _view(camera: CameraInfo) -> View:
    """The horizontal field of view of a calibrated camera, in the world."""
    _, axis = camera.ray(camera.cx, camera.cy)
    return View(float(np.arctan2(axis[1], axis[0])), float(np.arctan(camera.width / 2 / camera.fx)))


def _percept(camera: CameraInfo, pose: np.ndarray, face: FaceEntry) -> Percept:
    """A face as the person memory reads it: its direction and, with depth, its place."""
    _, direction = camera.ray(face.box.u + face.box.width / 2, face.box.v + face.box.height / 2)
    position = None
    if face.position is not None:
        position = pose[:3, :3] @ face.position.to_numpy() + pose[:3, 3]
    return Percept(float(np.arctan2(direction[1], direction[0])), position)
