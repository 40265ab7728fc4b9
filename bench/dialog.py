"""Utterance to reply: the whole object pipeline on a real bus, as a user waits for it.

The system runs as ``make up`` runs it (sensors on the ``oas-no-gesture`` world at the
deployed niceness, scene model, perception, OAS, dialog, the supervisor between dialog and
OAS).  Measured
in one run:

- "The blue cup is mine": dialog → scene model (nothing known) → supervisor → OAS (input
  analysis, visual attention over the newest images, object analysis, store in the scene
  model) → supervisor → dialog → reply; no user callback.  After each reply the cup is
  removed from the scene model, so that every round goes through the OAS again;
- the baseline: "Where is my blue cup?" with the cup known, dialog and scene model only.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from bench.report import percentile, table
from common.messages.dialog import Reply, Utterance
from common.messages.scene import Match, SceneAck, SceneObjects, SceneQuery, SceneWrite
from services.supervisor.config import load_system
from tests.conftest import ROOT, System, service_table, wait_for

ROUNDS = 40
SERVICES = ("sensors", "scene_model", "perception", "oas", "dialog")


def _system(tmp: Path) -> System:
    scenario = ROOT / "deploy" / "scenarios" / "oas-no-gesture.toml"
    args = {"sensors": ("--scenario", str(scenario)), "scene_model": ("--db", str(tmp / "s.db"))}
    deployed = {s.name: s for s in load_system(ROOT / "deploy" / "system.toml").service}
    tables = [
        service_table(n, f"services.{n}", *args.get(n, ()), nice=deployed[n].nice) for n in SERVICES
    ]
    return System(tmp, "\n".join(tables))


def run() -> str:
    with tempfile.TemporaryDirectory() as folder:
        system = _system(Path(folder))
        bus = system.client("bench")
        try:
            wait_for(lambda: set(SERVICES) <= bus.alive(), timeout=60)
            replies: list[Reply] = []
            bus.subscribe(bus.key("dialog", "reply"), Reply, replies.append, stream=False)
            mouth = bus.publisher(bus.key("dialog", "utterance"), stream=False)
            mouth.wait_for_subscribers(10.0)
            time.sleep(2.0)  # Anna has walked in; the OAS has images to look at

            def say(text: str) -> tuple[float, Reply]:
                utterance = Utterance(stamp=time.time(), id=bus.request_id(), user="Anna",
                                      text=text)  # fmt: skip
                start = time.perf_counter()
                mouth.put(utterance)

                def answered() -> Reply | None:
                    bus.spin_once(0.001)
                    return next((r for r in replies if r.corr == utterance.id), None)

                reply = wait_for(answered, timeout=30, every=0.0)
                return time.perf_counter() - start, reply

            def forget_cup() -> None:
                query = SceneQuery(stamp=time.time(), id=bus.request_id(), match=Match(type="cup"))
                [found] = bus.query(bus.key("scene_model", "query"), query, SceneObjects, timeout=5)
                assert isinstance(found, SceneObjects)
                for body in found.objects:
                    bus.query(bus.key("scene_model", "write"),
                              SceneWrite(stamp=time.time(), id=bus.request_id(), op="remove",
                                         object_id=body.id), SceneAck, timeout=5)  # fmt: skip

            learn, where, acts = [], [], set()
            for _ in range(ROUNDS):
                seconds, reply = say("The blue cup is mine")
                learn.append(seconds)
                acts.add(reply.act)
                seconds, reply = say("Where is my blue cup?")
                where.append(seconds)
                forget_cup()
                time.sleep(0.1)
        finally:
            bus.close()
            system.stop()
    rows = [
        ["dialog + scene model (where is ...?), baseline", str(len(where)),
         f"{percentile(where, 50) * 1e3:.1f} ms", f"{percentile(where, 99) * 1e3:.1f} ms", "1.0×",
         "-"],
        ["dialog → supervisor → OAS → scene model (learn, no callback)", str(len(learn)),
         f"{percentile(learn, 50) * 1e3:.1f} ms", f"{percentile(learn, 99) * 1e3:.1f} ms",
         f"{percentile(learn, 50) / percentile(where, 50):.1f}×", "p99 ≤ 100 ms"],
    ]  # fmt: skip
    title = (f"Utterance → reply ({ROUNDS} rounds, 320×240 camera at 15 Hz, "
             f"replies: {', '.join(sorted(acts))})")  # fmt: skip
    return table(title, ["path", "n", "p50", "p99", "p50 ratio", "target"], rows)
