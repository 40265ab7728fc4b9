"""The sensors node: the simulated world published at the sensors' rates, or a recording.

Each stream (time-of-flight camera, colour camera, audio, object truth) runs on its own
grid of sensor times, ``k / rate`` seconds after the start, and a frame is published when
the clock reaches its time, stamped with it: the stamps are as regular as a hardware
trigger's, whatever the load.  A frame the node is too late for is skipped, counted and
logged, never published late with a wrong stamp.  Camera commands (pan and tilt) arrive
on ``sensors/camera/command`` and move the head from the current sensor time on.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from common.bus import Bus, Publisher
from common.errors import RecordingError
from common.messages import Message
from common.messages.sensors import CameraCommand
from common.recording import PlayOptions, Recording, play
from services.sensors.core import Outputs, World

log = logging.getLogger(__name__)


@dataclass
class FrameGrid:
    """One stream's grid of frame times ``index * period``, and what it renders at each."""

    name: str
    period: float
    render: Callable[[float], Outputs]
    index: int = 0
    skipped: int = 0

    @property
    def due(self) -> float:
        return self.index * self.period

    def catch_up(self, now: float) -> None:
        """Move to the next frame after ``now``, counting the frames passed over."""
        following = math.floor(now / self.period) + 1
        self.skipped += max(following - self.index - 1, 0)
        self.index = max(following, self.index + 1)


class SensorsNode:
    """Publishes a :class:`World` live; ``clock`` is monotonic seconds."""

    def __init__(self, bus: Bus, world: World, clock: Callable[[], float] = time.monotonic) -> None:
        self.bus = bus
        self.world = world
        self.clock = clock
        self.streams = [FrameGrid(*stream) for stream in world.streams()]
        self.publishers: dict[str, Publisher] = {}
        self.start = clock()
        bus.subscribe(bus.own("camera", "command"), CameraCommand, self.on_command, stream=False)

    def now(self) -> float:
        """Sensor time: seconds since the node started."""
        return self.clock() - self.start

    def on_command(self, message: Message) -> None:
        if isinstance(message, CameraCommand):
            self.world.command(message, self.now())

    def publish(self, outputs: Outputs) -> None:
        for topic, message in outputs:
            publisher = self.publishers.get(topic)
            if publisher is None:
                publisher = self.publishers[topic] = self.bus.publisher(
                    self.bus.own(*topic.split("/")), stream=True
                )
            publisher.put(message)

    def step(self) -> float:
        """Publish every frame that is due; return the seconds until the next one."""
        stream = min(self.streams, key=lambda s: s.due)
        now = self.now()
        if stream.due > now:
            return stream.due - now
        self.publish(stream.render(stream.due))
        before = stream.skipped
        stream.catch_up(self.now())
        if stream.skipped > before:
            log.warning(
                "%s: %d frame(s) skipped, rendering is slower than the rate (%d in all)",
                stream.name, stream.skipped - before, stream.skipped,
            )  # fmt: skip
        return 0.0

    def run(self, stop: threading.Event) -> None:
        while not stop.is_set():
            wait = self.step()
            if wait > 0:
                self.bus.spin_once(min(wait, 0.1))


class PlaybackNode:
    """Publishes the documents of a recording instead of the world, as they were recorded.

    The bytes go out unchanged (stamps, sequence numbers and all), so what the services
    downstream compute equals what they computed live.  When the recording ends (or
    breaks: its valid part is played and the damage logged) the node stays up, idle, so
    that the supervisor does not take the end for a crash.
    """

    def __init__(self, bus: Bus, recording: Recording, options: PlayOptions) -> None:
        self.bus = bus
        self.recording = recording
        self.options = options
        self.publishers: dict[str, Publisher | None] = {}  # None: a key we cannot publish
        self.sent = 0

    def publish(self, key: str, data: bytes) -> None:
        if key not in self.publishers:
            try:
                full = self.bus.key(*key.split("/"))
            except ValueError as exc:  # the recording is input from outside: skip, go on
                log.warning("%s: skipping the documents on %r: %s", self.recording.path, key, exc)
                self.publishers[key] = None
                return
            self.publishers[key] = self.bus.publisher(full, stream=True)
        publisher = self.publishers[key]
        if publisher is None:
            return
        publisher.put_bytes(data)
        self.sent += 1

    def run(self, stop: threading.Event) -> None:
        try:
            play(self.recording, self.options, self.publish, stop)
        except RecordingError as exc:
            log.error("%s (the %d documents before it were played)", exc, self.sent)
        if not stop.is_set():
            log.info("%s played: %d documents; idle until stopped", self.recording.path, self.sent)
        while not stop.is_set():
            self.bus.spin_once(0.5)
