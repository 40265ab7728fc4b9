"""Particle filters with fused cues (Brèthes et al.), evaluated as LAAS evaluated its strategies.

The protocol of the seed's strategy evaluation (lines 3375–3520) on the tracking set of
the simulated world (the sequences of bench/kernel.py): for each interaction range
(short: the head by shape and motion; mean: the head by shape and colour; long: the
person by motion and colour) and each importance strategy (DIF: the dynamics,
CONDENSATION; MIF: the detections; DMIF: both and the prior, ICONDENSATION), 200
particles follow every person from the frame he appears in until he leaves the view,
started from that frame's truth.  The detections that steer MIF and DMIF are the seed's
two intermittent cues: the frame's Viola–Jones faces (:mod:`services.perception.faces`)
and its skin blobs shaped like faces (:mod:`services.perception.skin`) that no detected
face holds, each with the offset from the face to the head's centre or to the body's.
Per scenario:
the mean error of the estimated centre in pixels over the frames on target, and the
failure ratio, the share of frames whose estimate lies outside the truth's box.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bench.kernel import Truth, appearances, render
from bench.report import table
from common.imaging import Box
from services.perception.condensation import (
    RANGES,
    STRATEGIES,
    Detection,
    ParticleTracker,
    frame_of,
)
from services.perception.faces import FaceDetector
from services.perception.person_tracking import Settings as PersonSettings
from services.perception.skin import Blob, SkinSegmenter, face_shaped
from services.sensors.datasets import tracking_set

PARTICLES = 200
#: The centre of what a range follows from a face blob's centre, in face heights: a
#: head's is above it (the hair), a person's below (as perception's person tracks).
OFFSET = {"head": -0.2, "person": PersonSettings().below}
#: The same from a detected face's centre, in its box's sides (the medians of 190 faces
#: of the tracking set: the box spans brows to chin, the head's centre is its own).
FACE_OFFSET = {"head": 0.0, "person": 2.4}


@dataclass
class Runs:
    """One sequence's results per (range, strategy): the errors of the frames on target,
    the frames lost, the frames tracked and the seconds spent."""

    errors: dict[tuple[str, str], list[float]] = field(default_factory=dict)
    lost: dict[tuple[str, str], int] = field(default_factory=dict)
    frames: dict[tuple[str, str], int] = field(default_factory=dict)
    seconds: dict[tuple[str, str], float] = field(default_factory=dict)


def detections(faces: list[Box], blobs: list[Blob], target: str) -> list[Detection]:
    """A frame's faces, and its face-shaped skin blobs outside them, as the importance
    function's components."""
    out = [Detection(*box.centre, offset=(0.0, FACE_OFFSET[target] * box.height),
                     spread=(0.15 * box.height, 0.25 * box.height)) for box in faces]  # fmt: skip
    for blob in filter(face_shaped, blobs):
        u, v = blob.centre
        if any(box.holds(u, v) for box in faces):
            continue
        height = blob.box.height
        out.append(Detection(u, v, offset=(0.0, OFFSET[target] * height),
                             spread=(0.15 * height, 0.25 * height)))  # fmt: skip
    return out


def _target(truth: Truth, person: int, target: str) -> tuple[float, float, float, float] | None:
    """The box (u0, v0, u1, v1) of the person's head or body in a frame's truth."""
    track = truth.get(person + (1 if target == "head" else 0))
    if track is None or track.box is None:
        return None
    b = track.box
    return b.u, b.v, b.u + b.width, b.v + b.height


def _sequence(name: str) -> Runs:
    case = next(s for s in tracking_set() if s.name == name)
    rendered = render(case.scenario, case.name, background=False)
    images = [image for image, _, _ in rendered]
    frames = [frame_of(image, images[k - 1] if k else None) for k, image in enumerate(images)]
    segmenter, detector = SkinSegmenter(), FaceDetector()
    cues = [(detector.detect(image), segmenter.blobs(image)) for image in images]
    found = {
        target: [detections(faces, blobs, target) for faces, blobs in cues]
        for target in ("head", "person")
    }
    out = Runs()
    for range_name, interaction in RANGES.items():
        for strategy_name, strategy in STRATEGIES.items():
            key = (range_name, strategy_name)
            out.errors[key], out.lost[key], out.frames[key], out.seconds[key] = [], 0, 0, 0.0
            for person, first, last in appearances(rendered):
                box = _target(rendered[first][2], person, interaction.target)
                if box is None:
                    continue
                size = (box[2] - box[0], box[3] - box[1])
                start = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2, 1.0)
                tracker = ParticleTracker(start, size, interaction.make_cues(), PARTICLES,
                                          strategy, seed=first).fit(frames[first])  # fmt: skip
                for k in range(first + 1, last + 1):
                    began = time.perf_counter()
                    tracker.predict()
                    x = tracker.update(frames[k], found[interaction.target][k])
                    out.seconds[key] += time.perf_counter() - began
                    truth = _target(rendered[k][2], person, interaction.target)
                    if truth is None:
                        continue
                    out.frames[key] += 1
                    u0, v0, u1, v1 = truth
                    if u0 <= x[0] <= u1 and v0 <= x[1] <= v1:
                        out.errors[key].append(float(np.hypot(x[0] - (u0 + u1) / 2,
                                                              x[1] - (v0 + v1) / 2)))  # fmt: skip
                    else:
                        out.lost[key] += 1
    return out


def run() -> str:
    out = ["## Particle filters with fused cues (issue 7)\n", __doc__.split("\n\n")[1] + "\n"]
    cases = tracking_set()
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = dict(zip([c.name for c in cases], pool.map(_sequence, [c.name for c in cases]),
                           strict=True))  # fmt: skip
    conditions = sorted({c.labels["condition"] for c in cases}, key=[
        c.labels["condition"] for c in cases].index)  # fmt: skip
    rows = []
    for range_name in RANGES:
        for strategy_name in STRATEGIES:
            key = (range_name, strategy_name)
            cells: list[Any] = [range_name if strategy_name == "DIF" else "", strategy_name]
            for condition in conditions:
                runs = [results[c.name] for c in cases if c.labels["condition"] == condition]
                errors = [e for r in runs for e in r.errors[key]]
                frames = sum(r.frames[key] for r in runs)
                lost = sum(r.lost[key] for r in runs)
                error = f"{np.mean(errors):.1f}" if errors else "-"
                cells.append(f"{error} px / {100 * lost / max(frames, 1):.0f} %")
            seconds = sum(r.seconds[key] for r in results.values())
            tracked = sum(r.frames[key] for r in results.values())
            cells.append(f"{1e3 * seconds / max(tracked, 1):.1f} ms")
            rows.append(cells)
    out.append(table(
        f"Mean error / failure ratio per scenario, {PARTICLES} particles (the seed gives "
        "plots only; its rates: 50 fps with 200 particles on 20 × 20 pixel regions)",
        ["Range", "Strategy", *conditions, "per frame"], rows,
    ))  # fmt: skip
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
