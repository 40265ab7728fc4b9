"""Hand postures and motions by mixed-state CONDENSATION (Brèthes et al. §V), as the seed measured.

The seed's gesture experiments (lines 2640–2680): a hand in front of a cluttered
background changes its posture (open fingers) and its motion (roughly horizontal, roughly
vertical, stationary), and the tracker's heaviest posture and motion model are compared
with a ground truth in every frame.  Here: 8 rendered sequences of 200 frames
(:func:`services.sensors.hand_views.gesture_sequence`, seeds 0–7, six postures, a change
every 20–40 frames), the posture templates learned from 5 other sequences (seeds
100–104), 200 particles, started on the first frame's palm; the first 5 frames are left
out (the posture is unknown at the start).  Three trackers: the palm's colour alone (the
seed's first experiment: motions only), colour and each posture's outline, and both with
the finger patches' colour (the seed's second experiment).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from bench.report import table
from services.perception.condensation import frame_of
from services.perception.postures import PostureTemplates, hand_tracker
from services.sensors.hand_views import MOTIONS, HandView, gesture_sequence

TRAINING = range(100, 105)
TESTS = range(8)
SETTLE = 5  # frames left out at the start
#: a wrong posture this many frames after a change is the filter catching up
LAG = 3
TRACKERS = ("colour", "colour + shape", "colour + shape + fingers")


@dataclass
class Counts:
    """One tracker's tallies over sequences."""

    frames: int = 0
    postures_right: int = 0
    postures_late: int = 0  # wrong within LAG frames of a posture change
    motions: dict[str, list[int]] = field(default_factory=lambda: {m: [0, 0] for m in MOTIONS})
    errors: list[float] = field(default_factory=list)
    seconds: float = 0.0

    def add(self, other: Counts) -> None:
        self.frames += other.frames
        self.postures_right += other.postures_right
        self.postures_late += other.postures_late
        for m in MOTIONS:
            self.motions[m] = [a + b for a, b in zip(self.motions[m], other.motions[m],
                                                     strict=True)]  # fmt: skip
        self.errors += other.errors
        self.seconds += other.seconds


def templates() -> PostureTemplates:
    views = [v for seed in TRAINING for v in gesture_sequence(seed)]
    return PostureTemplates().fit([v.mask for v in views], [(*v.centre, v.width) for v in views],
                                  [v.posture for v in views])  # fmt: skip


def _track(views: list[HandView], learned: PostureTemplates, kind: str, seed: int) -> Counts:
    tracker = hand_tracker(views[0].centre, views[0].width,
                           None if kind == "colour" else learned, seed=seed,
                           fingers=kind.endswith("fingers"))  # fmt: skip
    out, since = Counts(), 0
    for k, view in enumerate(views):
        began = time.perf_counter()
        frame = frame_of(view.image, views[k - 1].image if k else None)
        if k == 0:
            tracker.fit(frame)
        else:
            tracker.predict()
            tracker.update(frame)
        out.seconds += time.perf_counter() - began
        since = 0 if k and view.posture != views[k - 1].posture else since + 1
        if k < SETTLE:
            continue
        out.frames += 1
        out.errors.append(float(np.hypot(*(tracker.x[:2] - view.centre))))
        right = learned.classes_[tracker.posture_] == view.posture
        out.postures_right += right
        out.postures_late += (not right) and since <= LAG
        tally = out.motions[view.motion]
        tally[0] += MOTIONS[tracker.model_] == view.motion
        tally[1] += 1
    return out


def _warm_up(learned: PostureTemplates) -> None:
    """Compile and load every compiled function of a worker before anything is timed."""
    views = gesture_sequence(TESTS[-1] + 1, frames=SETTLE + 2)
    for kind in TRACKERS:
        _track(views, learned, kind, 0)


def _sequence(seed: int, learned: PostureTemplates) -> dict[str, Counts]:
    views = gesture_sequence(seed)
    return {kind: _track(views, learned, kind, seed) for kind in TRACKERS}


def run() -> str:
    out = ["## Hand postures and motions (issue 7)\n", __doc__.split("\n\n")[1] + "\n"]
    learned = templates()
    totals = {kind: Counts() for kind in TRACKERS}
    with ProcessPoolExecutor(2, initializer=_warm_up, initargs=(learned,)) as pool:
        for result in pool.map(_sequence, TESTS, [learned] * len(TESTS)):
            for kind in TRACKERS:
                totals[kind].add(result[kind])
    baseline = totals["colour"].seconds / totals["colour"].frames
    rows = []
    for kind in TRACKERS:
        c = totals[kind]
        wrong = c.frames - c.postures_right
        posture = ("-" if kind == "colour" else
                   f"{100 * c.postures_right / c.frames:.1f} % ({c.postures_late} of {wrong} "
                   f"wrong ≤ {LAG} frames after a change)")  # fmt: skip
        motions = [f"{100 * right / max(n, 1):.1f} %" for right, n in c.motions.values()]
        per_frame = c.seconds / c.frames
        rows.append([kind, posture, *motions, f"{np.mean(c.errors):.1f} px",
                     f"{1e3 * per_frame:.2f} ms ({1 / per_frame:.0f} Hz, "
                     f"{per_frame / baseline:.1f}×)"])  # fmt: skip
    rows.append(["the seed (colour + shape + fingers)", "close to 99 %", "about 75 %",
                 "about 75 %", "65 %", "-", "colour only: about 60 Hz"])  # fmt: skip
    out.append(table(
        f"Frames whose posture and motion model are right, {totals['colour'].frames} frames "
        "of 8 sequences, 200 particles; the cost per 320 × 240 frame (its edges and bins "
        "and the filter, one core each for two sequences at once; × colour alone)",
        ["Tracker", "Posture", *(f"Motion: {m}" for m in MOTIONS), "Palm centre error",
         "Per frame"], rows,
    ))  # fmt: skip
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
