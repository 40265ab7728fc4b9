"""The scene model node: queries, writes and conversions on the bus, events, forgetting.

Queryables below ``scene_model/``: ``query`` (SceneQuery → SceneObjects), ``write``
(SceneWrite → SceneAck, sent only once the change is committed) and ``convert``
(Convert → Converted).  Every change is announced on ``scene_model/event/<kind>``
(SceneEvent; a subscriber filters them with an XPath, e.g. ``hri echo --xpath``), and the
forgetting process runs on its own timer.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

from common.bus import Bus
from common.errors import Rejected
from common.messages import Message
from common.messages.scene import (
    Convert,
    Converted,
    SceneAck,
    SceneEvent,
    SceneObjects,
    SceneQuery,
    SceneWrite,
)
from services.scene_model.core import (
    ForgetPolicy,
    ModalityConverter,
    apply_write,
    matcher,
    obsolete,
)
from services.scene_model.store import SceneStore

log = logging.getLogger(__name__)

#: Most objects one answer carries (the schema's bound).
MAX_ANSWER = 1000


class SceneModelNode:
    """The scene model on a bus; ``clock`` gives the stamps of writes (seconds)."""

    def __init__(
        self,
        bus: Bus,
        store: SceneStore,
        policy: ForgetPolicy,
        forget_every: float,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.bus = bus
        self.store = store
        self.policy = policy
        self.clock = clock
        self.converter = ModalityConverter()
        self.converter.table += store.associations()
        self.events = {
            kind: bus.publisher(bus.own("event", kind), stream=False)
            for kind in ("insert", "update", "remove")
        }
        bus.queryable(bus.own("query"), SceneQuery, self.on_query)
        bus.queryable(bus.own("write"), SceneWrite, self.on_write)
        bus.queryable(bus.own("convert"), Convert, self.on_convert)
        bus.every(forget_every, self.forget)
        log.info(
            "%d objects, %d learned associations", len(store.objects), len(self.converter.table)
        )

    def on_query(self, message: Message | None) -> SceneObjects:
        if not isinstance(message, SceneQuery):
            raise Rejected("unexpected", "scene_model/query answers SceneQuery documents")
        limit = min(message.limit or MAX_ANSWER, MAX_ANSWER)
        if message.xpath is not None:
            found = self.store.select(message.xpath, limit)
        else:
            match = message.match
            if match is None:  # the model requires one of the two
                raise Rejected("invalid", "a SceneQuery has exactly one of xpath and match")
            test = matcher(match, self.converter)
            found = [body for body in self.store.objects.values() if test(body)][:limit]
        return SceneObjects(stamp=self.clock(), corr=message.id, objects=found)

    def on_write(self, message: Message | None) -> SceneAck:
        if not isinstance(message, SceneWrite):
            raise Rejected("unexpected", "scene_model/write answers SceneWrite documents")
        now = self.clock()
        stored = self.store.objects.get(message.object_id or "")
        new_id = (
            self.store.new_id(message.object.type)
            if message.op == "insert" and message.object
            else ""
        )
        result = apply_write(message, stored, new_id, now)
        if result.outcome == "committed" and result.object_id is not None:
            if result.body is None:
                self.store.remove(result.object_id)
            else:
                self.store.put(result.body, now)
            kind = "remove" if result.body is None else message.op
            self.events[kind].put(
                SceneEvent(stamp=now, kind=kind, object_id=result.object_id, object=result.body)
            )
        return SceneAck(
            stamp=now, corr=message.id, outcome=result.outcome, object_id=result.object_id,
            reason=result.reason,
        )  # fmt: skip

    def on_convert(self, message: Message | None) -> Converted:
        if not isinstance(message, Convert):
            raise Rejected("unexpected", "scene_model/convert answers Convert documents")
        answer = self.converter.answer(message, self.clock())
        if answer.outcome == "learned":
            self.store.add_association(self.converter.table[-1])
        return answer

    def forget(self) -> None:
        """The intrinsic process of forgetting (seed lines 8563–8570)."""
        now = self.clock()
        for act in obsolete(self.store.objects.values(), self.policy, now):
            if act.body is None:
                self.store.remove(act.object_id)
                self.events["remove"].put(
                    SceneEvent(stamp=now, kind="remove", object_id=act.object_id)
                )
            else:
                self.store.put(act.body, now)
                self.events["update"].put(
                    SceneEvent(stamp=now, kind="update", object_id=act.object_id, object=act.body)
                )
            log.info(
                "forgot %s of %s", "all" if act.body is None else "the position", act.object_id
            )
