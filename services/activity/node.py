"""Activity recognition on the bus: what each tracked person is doing, frame by frame.

In: the body models, from fusion (``fusion/body``) or, when started with ``--bodies
truth``, from the simulated world's ground truth (``sensors/truth/body``: perfect
motion capture, for evaluations); and the objects of the world (``sensors/truth/objects``,
WorldObjects) for the extrinsic feature "person holds object".  Out:
``activity/state`` (ActivityState: every network's output, each frame) and
``activity/event`` (ActivityEvent: an activity began or ended, with its confidence,
gesture intent class and taxonomy).

A body model the recogniser refuses (a part not finite, a stamp not after the person's
last) is reported as an ``Error`` and dropped; the person's window goes on with the next.
"""

from __future__ import annotations

import logging
from typing import Literal

from common.bus import Bus
from common.messages.activity import ActivityEvent
from common.messages.body import BodyModel
from common.messages.truth import WorldObjects
from services.activity.core import ActivityCore, ActivityRecognizer, holds_object

log = logging.getLogger(__name__)

BodySource = Literal["fusion", "truth"]


class ActivityNode:
    """The recogniser on a bus."""

    def __init__(self, bus: Bus, recognizer: ActivityRecognizer, bodies: BodySource = "fusion"):
        self.bus = bus
        self.core = ActivityCore(recognizer)
        self.objects: WorldObjects | None = None
        self.states = bus.publisher(bus.own("state"), stream=True)
        self.events = bus.publisher(bus.own("event"), stream=False)
        self.source = (
            bus.key("fusion", "body") if bodies == "fusion" else bus.key("sensors", "truth", "body")
        )
        bus.subscribe(self.source, BodyModel, self.on_body, stream=True)
        bus.subscribe(
            bus.key("sensors", "truth", "objects"), WorldObjects, self.on_objects, stream=True
        )

    def on_objects(self, objects: WorldObjects) -> None:
        self.objects = objects

    def on_body(self, model: BodyModel) -> None:
        try:
            out = self.core.update(model, holds_object(model, self.objects))
        except ValueError as exc:
            self.bus.report(self.source, "invalid", str(exc))
            return
        for message in out:  # a lost model's update has events only
            if isinstance(message, ActivityEvent):
                log.info("person %d: %s %s", model.person, message.activity, message.phase)
                self.events.put(message)
            else:
                self.states.put(message)
