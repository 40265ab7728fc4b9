"""The dialog on the bus: utterances in, replies out, the rest through the supervisor.

``dialog/utterance`` (Utterance, from ``hri say`` or a speech recogniser) goes to the
:class:`~services.dialog.core.Dialog`; its replies go out on ``dialog/reply`` with the
utterance's id as ``corr``.  Commands for the OAS go to ``supervisor/command`` and its
answers come back on ``supervisor/result``; the scene model is asked directly
(``scene_model/query`` and ``scene_model/write``), as the seed's dialog does.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

from common.bus import Bus
from common.errors import BusError
from common.messages.dialog import Utterance
from common.messages.oas import OasResult
from common.messages.scene import SceneAck, SceneObjectBody, SceneObjects, SceneQuery, SceneWrite
from services.dialog.core import Dialog, Outputs

log = logging.getLogger(__name__)

#: Seconds to wait for the scene model.
SCENE_TIMEOUT = 2.0


class DialogNode:
    """The dialog on a bus; ``clock`` gives the time for its patience (seconds)."""

    def __init__(self, bus: Bus, clock: Callable[[], float] = time.time) -> None:
        self.bus = bus
        self.clock = clock
        self.dialog = Dialog()
        self.replies = bus.publisher(bus.own("reply"), stream=False)
        self.commands = bus.publisher(bus.key("supervisor", "command"), stream=False)
        bus.subscribe(bus.own("utterance"), Utterance, self.on_utterance, stream=False)
        bus.subscribe(bus.key("supervisor", "result"), OasResult, self.on_result, stream=False)
        bus.every(0.5, lambda: self.send(self.dialog.tick(self.clock())))

    def on_utterance(self, utterance: Utterance) -> None:
        log.info("%s: %r", utterance.user or "someone", utterance.text)
        self.send(self.dialog.hear(utterance, self.clock()))

    def on_result(self, result: OasResult) -> None:
        self.send(self.dialog.oas(result, self.clock()))

    def send(self, outputs: Outputs) -> None:
        """Send what the dialog returns; scene requests are asked now, their answers fed back."""
        while outputs:
            topic, message = outputs.pop(0)
            if topic == "reply":
                log.info("robot: %r", getattr(message, "text", ""))
                self.replies.put(message)
            elif topic == "command":
                self.commands.put(message)
            elif isinstance(message, SceneQuery):
                outputs += self.dialog.found(message.id, self._objects(message), self.clock())
            elif isinstance(message, SceneWrite):
                ack = self._write(message)
                committed = ack is not None and ack.outcome == "committed"
                outputs += self.dialog.wrote(message.id, committed, message.object, self.clock())

    def _objects(self, query: SceneQuery) -> list[SceneObjectBody] | None:
        try:
            answer = self.bus.query(
                self.bus.key("scene_model", "query"), query, SceneObjects, timeout=SCENE_TIMEOUT
            )[0]
        except BusError as exc:
            log.warning("scene model query failed: %s", exc)
            return None
        assert isinstance(answer, SceneObjects)
        return list(answer.objects)

    def _write(self, write: SceneWrite) -> SceneAck | None:
        try:
            ack = self.bus.query(
                self.bus.key("scene_model", "write"), write, SceneAck, timeout=SCENE_TIMEOUT
            )[0]
        except BusError as exc:
            log.warning("scene model write failed: %s", exc)
            return None
        assert isinstance(ack, SceneAck)
        return ack
