"""Pointing gestures: recognition and direction on the simulated pointing sequences.

Perception (skin colour, Kalman hand tracks, condensation trajectory recognition) runs
over every camera frame (15 Hz) of the scenarios in which people point, with the
time-of-flight cloud for 3D, and the scenario's objects as the known objects of the
context area.  Against the ground truth, per frame:

- precision and recall of "pointing" (the truth says pointing while the arm is held
  out at the target, after it was raised);
- the angle between the reported 3D pointing ray (head through hand) and the truth ray
  (shoulder through fingertip), and how far from the target object the reported ray's
  first surface lies;
- the share of recognised frames whose context-area object is the target.

The seed reports no figures for this module (its results are the OAS's example).
"""

from __future__ import annotations

import time

import numpy as np

from bench.report import table
from common.imaging import view_of
from services.oas import search
from services.perception.core import Perception
from services.sensors.__main__ import load_scenario
from services.sensors.core import OBJECT_SIZES, World, object_base
from tests.conftest import ROOT

#: Scenario, start and end of the part that is rendered (seconds).
RUNS = (("default", 1.0, 40.0), ("britta-blue-cups", 0.5, 25.0), ("oas-ambiguous", 0.0, 8.0))


def _centre(world: World, object_id: str) -> np.ndarray:
    spec = next(o for o in world.scenario.objects if o.id == object_id)
    return object_base(world.scenario, spec) + np.array([0, 0, OBJECT_SIZES[spec.type][1] / 2])


def _run(name: str, start: float, end: float) -> dict[str, float]:
    world = World(load_scenario(ROOT / "deploy" / "scenarios" / f"{name}.toml"))
    perception = Perception()
    objects = [(o.id, _centre(world, o.id)) for o in world.scenario.objects]
    tp = fp = fn = 0
    angles, places, right_object, with_object = [], [], 0, 0
    cost = []
    for t in np.arange(start, end, 1 / 15):
        camera, tof = dict(world.camera(float(t))), dict(world.tof(float(t)))
        truth = tof["truth/gesture"]
        view = view_of(camera["camera"], camera["camera/info"], tof["tof"], tof["tof/info"])
        assert view is not None
        began = time.perf_counter()
        seen = perception.update(float(t), view.image, view, objects).gesture
        cost.append(time.perf_counter() - began)
        pointing, truly = seen.kind == "pointing", truth.kind == "pointing"
        tp += pointing and truly
        fp += pointing and not truly
        fn += truly and not pointing
        if not (pointing and truly):
            continue
        target = truth.targets[0].object if truth.targets else None
        if seen.targets:
            with_object += 1
            right_object += seen.targets[0].object == target
        if seen.origin and seen.direction and truth.direction:
            ray = search.Pointing(seen.origin.to_numpy(), seen.direction.to_numpy())
            cos = float(np.clip(ray.direction @ truth.direction.to_numpy(), -1, 1))
            angles.append(np.degrees(np.arccos(cos)))
            place = search.pointed_at(ray, view.points)
            if place is not None and target is not None:
                places.append(float(np.linalg.norm(place[:2] - _centre(world, target)[:2])))
    return {
        "frames": len(cost), "tp": tp, "fp": fp, "fn": fn,
        "angle": float(np.mean(angles)) if angles else float("nan"),
        "place": float(np.mean(places)) if places else float("nan"),
        "object": right_object / with_object if with_object else float("nan"),
        "ms": float(np.mean(cost)) * 1e3,
    }  # fmt: skip


def run() -> str:
    rows = []
    for name, start, end in RUNS:
        r = _run(name, start, end)
        precision = r["tp"] / (r["tp"] + r["fp"]) if r["tp"] + r["fp"] else float("nan")
        recall = r["tp"] / (r["tp"] + r["fn"]) if r["tp"] + r["fn"] else float("nan")
        rows.append([
            name, f"{int(r['frames'])}", f"{precision:.2f}", f"{recall:.2f}",
            f"{r['angle']:.1f}°", f"{r['place'] * 100:.0f} cm", f"{r['object']:.2f}",
            f"{r['ms']:.1f} ms",
        ])  # fmt: skip
    return table(
        "Pointing gestures (15 Hz, per frame; ray error against the shoulder–fingertip truth)",
        ["scenario", "frames", "precision", "recall", "mean ray angle error",
         "ray's surface to target", "right object", "perception per frame"],
        rows,
    )  # fmt: skip
