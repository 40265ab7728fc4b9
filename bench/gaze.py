"""Gaze classes of the faces: ours against the simulated world's truth.

The faces perception finds (:func:`services.perception.skin.face_and_hands`) in every 4th
frame of the tracking set's clutter, sudden-motion, two-people and close-head sequences,
each matched to the truth's face within 15 pixels, classed by
:func:`services.perception.skin.gaze_of`; the truth's classes are by the angle between
the face's direction and the way to the camera (under 20°: toward; over 75°: away).
The same frames go through the Viola–Jones detector (:mod:`services.perception.faces`):
a truth's face is found when a detected box holds its centre; a box that holds none is
a false detection.  Its cost per frame: the whole image, and around each face it found (as
the live perception searches between its whole-image searches).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from bench.report import ms, table
from common.messages.perception import Face
from common.messages.sensors import Image
from services.perception.faces import FaceDetector
from services.perception.skin import SkinSegmenter, face_and_hands, gaze_of
from services.sensors.core import World
from services.sensors.datasets import tracking_set
from services.sensors.scenario import parse_scenario

CONDITIONS = ("clutter", "sudden-motion", "two-people", "close-head")
CLASSES = ("toward", "left", "right", "away")


@dataclass
class Counts:
    """(truth, ours) for every face the skin finds; (truth, found) for every truth's face
    and the detector; the detector's boxes that hold no truth's face."""

    confusion: Counter[tuple[str, str]] = field(default_factory=Counter)
    detected: Counter[tuple[str, bool]] = field(default_factory=Counter)
    false: int = 0
    whole: list[float] = field(default_factory=list)  # seconds, whole images
    near: list[float] = field(default_factory=list)  # seconds, around one face


def tally() -> Counts:
    segmenter, detector = SkinSegmenter(), FaceDetector()
    out = Counts()
    for case in tracking_set():
        if case.labels["condition"] not in CONDITIONS:
            continue
        world = World(parse_scenario(case.scenario, case.name))
        for k in range(0, int(world.duration * 15), 4):
            seen = dict(world.camera(k / 15))
            image, faces = seen["camera"], seen["truth/faces"]
            assert isinstance(image, Image) and isinstance(faces, Face)
            pixels, truth = image.pixels.to_numpy(), faces.faces
            began = time.perf_counter()
            boxes = detector.detect(pixels)
            out.whole.append(time.perf_counter() - began)
            for box in boxes:
                began = time.perf_counter()
                detector.detect(pixels, near=[box])
                out.near.append(time.perf_counter() - began)
            centres = [(f.box.u + f.box.width / 2, f.box.v + f.box.height / 2) for f in truth]
            held = [[b for b in boxes if b.holds(*c)] for c in centres]
            for f, by in zip(truth, held, strict=True):
                out.detected[f.gaze, bool(by)] += 1
            out.false += sum(all(b not in by for by in held) for b in boxes)
            skin = segmenter.transform(pixels)
            face, _ = face_and_hands(segmenter.blobs_of(skin))
            if face is None or not truth:
                continue
            nearest = min(truth, key=lambda f: abs(f.box.u + f.box.width / 2 - face.centre[0]))
            if abs(nearest.box.u + nearest.box.width / 2 - face.centre[0]) <= 15:
                out.confusion[nearest.gaze, gaze_of(skin, face)] += 1
    return out


def run() -> str:
    found = tally()
    counts = found.confusion
    total = sum(counts.values())
    agree = sum(n for (truth, ours), n in counts.items() if truth == ours)
    rows = [
        [truth, *(str(counts[truth, ours]) for ours in CLASSES),
         f"{100 * counts[truth, truth] / max(sum(counts[truth, o] for o in CLASSES), 1):.0f} %"]
        for truth in CLASSES
    ]  # fmt: skip
    return "\n".join([
        "## Gaze classes (issue 7)\n", __doc__.split("\n\n")[1] + "\n",
        table(f"Truth (rows) against ours (columns), {total} faces: {100 * agree / total:.0f} % "
              "agree (the seed gives no per-face rate)",
              ["truth", *CLASSES, "ours right"], rows),
        table(f"Viola–Jones frontal faces: the truth's faces found, by class; "
              f"{found.false} false detections",
              ["truth", "faces", "found", "share"],
              [[truth, str(n := found.detected[truth, True] + found.detected[truth, False]),
                str(found.detected[truth, True]),
                f"{100 * found.detected[truth, True] / max(n, 1):.0f} %"] for truth in CLASSES]),
        table("Viola–Jones cost per 320 × 240 frame (OpenCV's own threads, 2 cores)",
              ["search", "searches", "mean"],
              [["the whole image", str(len(found.whole)), ms(float(np.mean(found.whole)))],
               ["around one face", str(len(found.near)), ms(float(np.mean(found.near)))]]),
    ])  # fmt: skip


if __name__ == "__main__":
    print(run())
