"""Perception on the bus: faces, hands and pointing gestures from the cameras.

Each colour image (``sensors/camera``, with ``sensors/camera/info``) goes through
:class:`~services.perception.core.Perception` with the newest time-of-flight cloud
(``sensors/tof`` and its info) for the 3D positions.  Out go ``perception/faces`` (Face),
``perception/hands`` (Hand) and ``perception/gesture`` (Gesture), stamped with the
image's stamp.  The known objects of the context area come from the scene model: asked
once at the start, then kept current by its events.

Each chunk of stereo audio (``sensors/audio``) goes through the speaker localisation
(:mod:`~services.perception.speakers`); its sources go out on ``perception/speakers``
(Speakers), each a voice when one of the faces of the last half second lies in its
direction.
"""

from __future__ import annotations

import logging
from collections import deque

import numpy as np

from common.bus import Bus
from common.errors import BusError
from common.imaging import view_of
from common.messages.perception import Face, Hand, Speaker, Speakers
from common.messages.scene import Match, SceneEvent, SceneObjectBody, SceneObjects, SceneQuery
from common.messages.sensors import AudioChunk, CameraInfo, Image, PointCloud
from services.perception.core import Perception
from services.perception.speakers import Geometry, SpeakerLocalizer, validate

log = logging.getLogger(__name__)

#: Seconds a face counts for the voice validation.
FACE_MEMORY = 0.5


class PerceptionNode:
    """Perception on a bus."""

    def __init__(self, bus: Bus, seed: int = 0, microphones: Geometry | None = None) -> None:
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
        #: (stamp, azimuth) of the faces seen lately, for the voice validation.
        self.faces: deque[tuple[float, float]] = deque(maxlen=64)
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
        if camera is not None and camera.pose is not None:
            for face in seen.faces:
                _, direction = camera.ray(face.box.u + face.box.width / 2,
                                          face.box.v + face.box.height / 2)  # fmt: skip
                self.faces.append((image.stamp, float(np.arctan2(direction[1], direction[0]))))
        self.out["faces"].put(Face(stamp=image.stamp, frame="camera", faces=seen.faces))
        self.out["hands"].put(Hand(stamp=image.stamp, frame="camera", hands=seen.hands))
        self.out["gesture"].put(seen.gesture)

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
        while self.faces and self.faces[0][0] < chunk.stamp - FACE_MEMORY:
            self.faces.popleft()
        checked = validate(sources, [azimuth for _, azimuth in self.faces])
        speakers = [
            Speaker(azimuth=round(s.azimuth, 4), confidence=round(s.strength, 4), voice=voice)
            for s, voice in checked
        ]
        self.speakers.put(Speakers(stamp=chunk.stamp, frame="world", speakers=speakers))
