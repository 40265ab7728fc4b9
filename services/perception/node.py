"""Perception on the bus: faces, hands, people and pointing gestures from the cameras.

Each colour image (``sensors/camera``, with ``sensors/camera/info``) goes through
:class:`~services.perception.core.Perception` with the newest time-of-flight cloud
(``sensors/tof`` and its info) for the 3D positions.  Out go ``perception/faces`` (Face),
``perception/hands`` (Hand), ``perception/gesture`` (Gesture) and ``perception/tracks``
(Track2D: each person in view as a kernel-tracked ellipse started from his face,
:mod:`~services.perception.person_tracking`), stamped with the image's stamp.  The
known objects of the context area come from the scene model: asked once at the start,
then kept current by its events.

Each chunk of stereo audio (``sensors/audio``) goes through the speaker localisation
(:mod:`~services.perception.speakers`); its sources go out on ``perception/speakers``
(Speakers) with where their voice validation stands.  Each image's faces, placed in the
world by the camera's pose, move the voice validation and the person memory on
(:mod:`~services.perception.attention`); the memory goes out on ``perception/persons``
(Persons), each person with who the long-time memory says he is
(:mod:`~services.perception.identities`; kept in the file given, ``--people``).  While
the OAS is idle (``oas/state`` ObjAlert), a sound not yet judged out of
view turns the head there (``sensors/camera/command``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np

from common.bus import Bus
from common.errors import BusError
from common.imaging import view_of
from common.messages.geometry import Vec3
from common.messages.oas import OasState
from common.messages.perception import (
    Ellipse,
    Face,
    FaceEntry,
    ForgottenEntry,
    Hand,
    PersonEntry,
    Persons,
    Speaker,
    Speakers,
    Track,
    Track2D,
)
from common.messages.scene import Match, SceneEvent, SceneObjectBody, SceneObjects, SceneQuery
from common.messages.sensors import AudioChunk, CameraCommand, CameraInfo, Image, PointCloud
from services.perception import kernel
from services.perception.attention import (
    PersonAttention,
    Settings,
    Validation,
    pan_towards,
    percept_of,
    view_of_camera,
)
from services.perception.core import Perception
from services.perception.identities import LongTimeMemory, looks_of
from services.perception.person_tracking import PersonTracker
from services.perception.speakers import Geometry, SpeakerLocalizer

log = logging.getLogger(__name__)

#: Seconds between writes of the long-time memory while its means change (a new person
#: is written at once): a crash loses at most this much of what was learnt of the known.
KEEP_PERIOD = 5.0


class PerceptionNode:
    """Perception on a bus."""

    def __init__(
        self,
        bus: Bus,
        seed: int = 0,
        microphones: Geometry | None = None,
        attention: Settings | None = None,
        people: Path | None = None,
    ) -> None:
        kernel.warm_up()  # before the service says it is ready: its first frames are on time
        self.bus = bus
        self.perception = Perception(seed=seed)
        self.camera: CameraInfo | None = None
        #: The newest image, until the calibration of its stamp comes (just after it).
        self.image: Image | None = None
        self.cloud: PointCloud | None = None
        self.tof: CameraInfo | None = None
        self.objects: dict[str, np.ndarray] = {}
        self.out = {
            topic: bus.publisher(bus.own(topic), stream=True)
            for topic in ("faces", "hands", "gesture", "tracks")
        }
        self.people = PersonTracker()
        bus.subscribe(bus.key("sensors", "camera"), Image, self.on_image, stream=True)
        bus.subscribe(bus.key("sensors", "camera", "info"), CameraInfo, self.on_camera, stream=True)
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, self.on_cloud, stream=True)
        bus.subscribe(bus.key("sensors", "tof", "info"), CameraInfo, self.on_tof, stream=True)
        bus.subscribe(bus.key("scene_model", "event", "*"), SceneEvent, self.on_scene, stream=False)
        self.localizer = SpeakerLocalizer(microphones or Geometry())
        self.speakers = bus.publisher(bus.own("speakers"), stream=True)
        self.people_file = people
        self.attention = PersonAttention(
            attention, self.localizer.geometry, self._load_people(people)
        )
        self._kept = self._memory_text()
        bus.every(KEEP_PERIOD, self._keep_people)
        self.persons = bus.publisher(bus.own("persons"), stream=True)
        self.head = bus.publisher(bus.key("sensors", "camera", "command"), stream=False)
        #: Whether the head is ours to turn: not while the OAS attends to an object.
        self.head_free = True
        bus.subscribe(bus.key("oas", "state"), OasState, self.on_oas, stream=False)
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

    def on_oas(self, state: OasState) -> None:
        self.head_free = state.state == "ObjAlert"

    def on_camera(self, info: CameraInfo) -> None:
        self.camera = info
        if self.image is not None and self.image.stamp == info.stamp:
            self._see(self.image, info)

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
        # an image goes with the calibration of its own stamp: the head may be turning
        held, self.image = self.image, image
        if held is not None:  # its calibration never came: it goes with the newest
            self._see(held, self.camera)
        if self.camera is not None and self.camera.stamp == image.stamp:
            self._see(image, self.camera)

    def _see(self, image: Image, camera: CameraInfo | None) -> None:
        if self.image is image:
            self.image = None
        tof, cloud = self.tof, self.cloud
        view = view_of(image, camera, cloud, tof) if camera and tof and cloud else None
        pixels = view.image if view is not None else image.pixels.to_numpy()
        seen = self.perception.update(image.stamp, pixels, view, list(self.objects.items()))
        self.out["faces"].put(Face(stamp=image.stamp, frame="camera", faces=seen.faces))
        self.out["hands"].put(Hand(stamp=image.stamp, frame="camera", hands=seen.hands))
        self.out["gesture"].put(seen.gesture)
        self._track(image.stamp, pixels, seen.faces)
        if camera is not None and camera.pose is not None:
            self._attend(image.stamp, camera, seen.faces, pixels, seen.skin)

    def _track(self, stamp: float, pixels: np.ndarray, faces: list[FaceEntry]) -> None:
        """The people in view as kernel-tracked ellipses."""
        try:
            tracks = self.people.update(pixels, [face.box for face in faces])
        except ValueError as exc:
            self.bus.report(self.bus.key("sensors", "camera"), "invalid", str(exc))
            return
        height, width = pixels.shape[:2]
        out = []
        for track in tracks:
            u, v, scale_x, scale_y, skew = (float(x) for x in np.round(track.state, 3))
            out.append(
                Track(
                    id=track.id,
                    confidence=round(min(max(track.confidence, 0.0), 1.0), 4),
                    label="person",
                    ellipse=Ellipse(u=u, v=v, scale_x=scale_x, scale_y=scale_y, skew=skew),
                    box=track.box(width, height),
                )
            )
        self.out["tracks"].put(Track2D(stamp=stamp, frame="camera", tracks=out))

    def _attend(
        self,
        stamp: float,
        camera: CameraInfo,
        faces: list[FaceEntry],
        pixels: np.ndarray,
        skin: np.ndarray,
    ) -> None:
        """Person attention by the faces of one frame, in the world; each face with its
        measures for the long-time memory (its width and height when its depth is known)."""
        view = view_of_camera(camera)
        percepts = []
        for face in faces:
            percept = percept_of(camera, face)
            depth = face.position.z if face.position is not None else None
            width = None if depth is None else face.box.width * depth / camera.fx
            height = None if percept.position is None else float(percept.position[2])
            looks = looks_of(pixels, skin, face.box, height, width)
            percepts.append(replace(percept, looks=looks))
        known = len(self.attention.identities.known_)
        target = self.attention.see(stamp, view, percepts, head_free=self.head_free)
        if target is not None and camera.pan is not None:  # a camera on a pan-tilt head
            pan, tilt = pan_towards(camera, target), camera.tilt or 0.0
            self.head.put(CameraCommand(stamp=stamp, id=self.bus.request_id(), pan=pan, tilt=tilt))
            log.info("turning the head to a sound at %.0f°", np.degrees(target))
        memory = self.attention.memory
        entries = [
            PersonEntry(
                id=p.id,
                state=p.state.value,
                azimuth=round(p.azimuth, 4),
                trusted=p.trusted,
                moving=p.moving,
                last_seen=p.seen,
                known=p.known,
                position=None if p.position is None else Vec3.of(p.position.round(3)),
            )
            for p in memory.persons_
        ]
        if len(self.attention.identities.known_) > known:
            self._keep_people()
        forgotten = [ForgottenEntry(id=p.id) for p in memory.forgotten_]
        self.persons.put(Persons(stamp=stamp, frame="world", persons=entries, forgotten=forgotten))

    def _load_people(self, path: Path | None) -> LongTimeMemory:
        """The long-time memory kept in ``path``; an empty one if there is none yet.  A
        file that is not one is left as it is (and not written): the memory starts empty."""
        if path is None or not path.exists():
            return LongTimeMemory()
        try:
            return LongTimeMemory.from_dict(json.loads(path.read_text()))
        except (OSError, ValueError) as exc:
            log.error("%s is no long-time memory (%s): starting with nobody known, "
                      "and leaving the file as it is", path, exc)  # fmt: skip
            self.people_file = None
            return LongTimeMemory()

    def _memory_text(self) -> str:
        return json.dumps(self.attention.identities.to_dict(), indent=1)

    def _keep_people(self) -> None:
        """Write the long-time memory to its file when it changed (whole, by a rename:
        never half)."""
        text = self._memory_text()
        if self.people_file is None or text == self._kept:
            return
        part = self.people_file.with_suffix(".part")
        try:
            self.people_file.parent.mkdir(parents=True, exist_ok=True)
            part.write_text(text)
            part.replace(self.people_file)
            self._kept = text
        except OSError as exc:
            log.error("could not keep the long-time memory in %s: %s", self.people_file, exc)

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
        followed = self.attention.hear(chunk.stamp, [s.azimuth for s in sources])
        speakers = []
        for source, validation in zip(sources, followed, strict=True):
            # the person whose face validated it (the source's own azimuth assumes a
            # mouth 1.1 m away), else whoever is in its direction
            at = source.azimuth if validation.face is None else validation.face
            person = self.attention.person_at(at)
            speakers.append(
                Speaker(
                    azimuth=round(source.azimuth, 4),
                    confidence=round(source.strength, 4),
                    voice=validation.state is Validation.TRUSTED,
                    person=None if person is None else person.id,
                    validation=validation.state.value,
                )
            )
        self.speakers.put(Speakers(stamp=chunk.stamp, frame="world", speakers=speakers))
