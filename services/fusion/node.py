"""Fusion on the bus: the body model of the person in front of the robot, every ToF frame.

In: ``sensors/tof`` (PointCloud) with ``sensors/tof/info``; the 2D cues, faces and hands
with the colour camera's ``sensors/camera/info``, from perception (``perception/faces``,
``perception/hands``) or, when started with ``--cues truth``, from the simulated world's
ground truth (``sensors/truth/faces``, ``sensors/truth/hands``: a perfect skin detector, for
evaluations); and ``fusion/config`` (TrackerConfig for ``fusion``: the quality
parameters from above).  Out: ``fusion/body`` (BodyModel), stamped with the cloud's stamp,
and ``fusion/config/ack`` (ConfigAck) for each TrackerConfig with an id.

A cloud is fitted with the cues of its own instant: when the faces and hands of its stamp
have arrived, or, if they are late or missing, when the next cloud comes (with the
newest cues up to its stamp).  So the pairing, and with it every result, is the same live
and when a recording is played back.
"""

from __future__ import annotations

import logging
from collections import deque
from typing import Literal, TypeVar

from common.bus import Bus
from common.messages import Spatial
from common.messages.config import ConfigAck, TrackerConfig
from common.messages.perception import Face, Hand
from common.messages.sensors import CameraInfo, PointCloud
from services.fusion import kernels
from services.fusion.core import BodyTracker, Settings, body_message, configured, observation_of

log = logging.getLogger(__name__)

CueSource = Literal["perception", "truth", "none"]
D = TypeVar("D", bound=Spatial)

#: Cues this far (seconds) from a cloud's stamp still belong to its instant.
SAME_INSTANT = 0.02
#: Documents of each cue stream kept for pairing.
KEPT = 8


class FusionNode:
    """The body tracker on a bus."""

    def __init__(
        self, bus: Bus, cues: CueSource = "perception", settings: Settings | None = None
    ) -> None:
        kernels.warm_up()
        self.bus = bus
        self.cues = cues
        self.tracker = BodyTracker(settings)
        self.tof: CameraInfo | None = None
        self.cameras: deque[CameraInfo] = deque(maxlen=KEPT)
        self.faces: deque[Face] = deque(maxlen=KEPT)
        self.hands: deque[Hand] = deque(maxlen=KEPT)
        self.waiting: PointCloud | None = None
        self.out = bus.publisher(bus.own("body"), stream=True)
        self.acks = bus.publisher(bus.own("config", "ack"), stream=False)
        bus.subscribe(bus.key("sensors", "tof"), PointCloud, self.on_cloud, stream=True)
        bus.subscribe(bus.key("sensors", "tof", "info"), CameraInfo, self.on_tof, stream=True)
        bus.subscribe(bus.own("config"), TrackerConfig, self.on_config, stream=False)
        if cues != "none":
            origin = ("perception",) if cues == "perception" else ("sensors", "truth")
            bus.subscribe(
                bus.key("sensors", "camera", "info"), CameraInfo, self.cameras.append, stream=True
            )
            bus.subscribe(bus.key(*origin, "faces"), Face, self.on_faces, stream=True)
            bus.subscribe(bus.key(*origin, "hands"), Hand, self.on_hands, stream=True)

    # -- input --

    def on_tof(self, info: CameraInfo) -> None:
        self.tof = info

    def on_config(self, config: TrackerConfig) -> None:
        """New settings from above; with an id, answered by a ConfigAck.

        A config for another service, or one that cannot be applied (a stature outside
        the person's age class, a stature while nobody is tracked), changes nothing and
        is refused with the reason.
        """
        try:
            if config.target != "fusion":
                raise ValueError(f"TrackerConfig for {config.target!r}: this is fusion")
            settings = configured(self.tracker.settings, config)
            if config.stature is not None:
                self.tracker.resize(config.stature)
        except ValueError as exc:
            self.bus.report(self.bus.own("config"), "refused", str(exc), corr=config.id)
            self._acknowledge(config, str(exc))
            return
        self.tracker.settings = settings
        log.info("tracker settings from %s: %s", config.source or "?", settings)
        self._acknowledge(config, None)

    def _acknowledge(self, config: TrackerConfig, refused: str | None) -> None:
        if config.id is not None:
            ack = ConfigAck(stamp=config.stamp, corr=config.id, applied=refused is None,
                            reason=refused)  # fmt: skip
            self.acks.put(ack)

    def on_faces(self, faces: Face) -> None:
        self.faces.append(faces)
        self._cue_arrived()

    def on_hands(self, hands: Hand) -> None:
        self.hands.append(hands)
        self._cue_arrived()

    def _cue_arrived(self) -> None:
        cloud = self.waiting
        if cloud is not None and self._cues_of(cloud.stamp, complete=True) is not None:
            self.waiting = None
            self.fit(cloud)

    def on_cloud(self, cloud: PointCloud) -> None:
        if self.waiting is not None:  # its cues never came: fit it with what there is
            late, self.waiting = self.waiting, None
            self.fit(late)
        if self.cues == "none" or self._cues_of(cloud.stamp, complete=True) is not None:
            self.fit(cloud)
        else:
            self.waiting = cloud

    # -- the fit --

    def _cues_of(
        self, stamp: float, complete: bool
    ) -> tuple[Face | None, Hand | None, CameraInfo | None] | None:
        """The faces, hands and camera calibration of the instant ``stamp``.

        ``complete``: both cue documents of that very instant, or None; otherwise the
        newest of each up to it.
        """

        def at(documents: deque[D]) -> D | None:
            same = [d for d in documents if abs(d.stamp - stamp) <= SAME_INSTANT]
            if same or complete:
                return same[-1] if same else None
            before = [d for d in documents if d.stamp <= stamp + SAME_INSTANT]
            return before[-1] if before else None

        face, hand, camera = at(self.faces), at(self.hands), at(self.cameras)
        if complete and (face is None or hand is None):
            return None
        return face, hand, camera

    def fit(self, cloud: PointCloud) -> None:
        if self.tof is None:
            log.debug("cloud at %.3f before its calibration: skipped", cloud.stamp)
            return
        face = hand = camera = None
        if self.cues != "none":
            cues = self._cues_of(cloud.stamp, complete=False)
            assert cues is not None  # not complete: the newest of each, or None each
            face, hand, camera = cues
        try:
            observation = observation_of(cloud, self.tof, face, hand, camera)
        except ValueError as exc:
            self.bus.report(self.bus.key("sensors", "tof"), "invalid", str(exc))
            return
        self.tracker.predict(observation.stamp)
        estimate = self.tracker.update(observation)
        if estimate is not None:
            self.out.put(body_message(estimate))
