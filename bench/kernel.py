"""Kernel-based person tracking: the seed's Table 1 protocol and its Table 2 costs.

The sequences are the tracking set of the simulated world (``tracking_set``: clutter, an
occluding passer-by, a change of light, sudden motion, two people crossing, a close
head; 8 s each at 15 Hz, the camera still).  Each scheme starts from the first frame's
ground truth of the walker (the ellipse of the person's pixels; its appearance from that
frame) and is scored per frame by the overlap of its ellipse with the truth's box
(eq. 31), as the seed does: the mean, and the share of frames above 0.2, 0.3 and 0.4.
Three conditions: the 8 × 8 hue–saturation histogram alone; with the foreground feature
(the background being the empty room rendered at the same instant, a perfect background
model, and foreground where a pixel differs from it by more than 40 in a channel); and
with a 20-pixel white stripe down the middle of every image as well.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Protocol

import numpy as np

from bench.report import table
from common.messages.geometry import Box2
from common.messages.perception import Track2D
from common.messages.sensors import Image
from services.perception.kernel import (
    HS_BINS,
    Feature,
    hue_saturation_bins,
    target_of,
)
from services.perception.kernel_tracking import (
    BootstrapParticleFilter,
    KalmanTracker,
    MeanShiftParticleFilter,
    MixtureKalmanTracker,
    overlap,
)
from services.sensors.core import World
from services.sensors.datasets import tracking_set
from services.sensors.scenario import parse_scenario

RATE = 15.0
STRIPE = 20
FOREGROUND = 40


class Tracker(Protocol):
    def predict(self) -> None: ...
    def update(self, features: list[Feature]) -> np.ndarray: ...


SCHEMES: dict[str, Callable[[np.ndarray], Tracker]] = {
    "Kalman filter": KalmanTracker,
    "Mixture Kalman filter (5 modes)": lambda s: MixtureKalmanTracker(s, modes=5, seed=1),
    "Bootstrap particle filter (100)": lambda s: BootstrapParticleFilter(s, 100, seed=1),
    "Particle filter with proposal (100)": lambda s: MeanShiftParticleFilter(s, 100, seed=1),
}
CONDITIONS = ("colour", "colour + foreground", "colour + foreground, occluding stripe")
#: The seed's Table 1: per condition and scheme, the mean overlap and the shares > 0.2/0.3/0.4.
SEED = {
    "colour": [(0.33, 66.0, 55.9, 45.0), (0.34, 67.0, 60.1, 46.7),
               (0.31, 61.7, 53.9, 41.5), (0.32, 59.3, 55.6, 42.0)],
    "colour + foreground": [(0.44, 89.1, 74.1, 55.9), (0.48, 91.8, 83.0, 63.6),
                            (0.50, 93.8, 83.9, 66.8), (0.50, 93.7, 84.3, 67.9)],
    "colour + foreground, occluding stripe": [
        (0.35, 69.6, 64.0, 49.3), (0.45, 89.5, 79.9, 60.9),
        (0.40, 80.0, 67.9, 50.0), (0.46, 92.6, 79.9, 61.0)],
}  # fmt: skip
#: The seed's Table 2, relative to its mean-shift Kalman filter (theoretical; empirical, m = 64),
#: rescaled here to its extended-mean-shift Kalman filter (2.5; 2.1).
SEED_COST = [(1.0, 1.0), (12.5 / 2.5, 7.2 / 2.1), (16.7 / 2.5, 8.9 / 2.1), (29.2 / 2.5, 15.5 / 2.1)]


def _frames(
    scenario: dict[str, Any], name: str
) -> list[tuple[np.ndarray, np.ndarray, Box2 | None, Any]]:
    """Each frame's image, the empty room's image at the same instant, and the walker's
    truth: his box and ellipse (None where he is not seen)."""
    world = World(parse_scenario(scenario, name))
    empty = World(parse_scenario(scenario | {"people": []}, name))
    out = []
    for k in range(int(world.duration * RATE)):
        t = k / RATE
        seen, background = dict(world.camera(t)), dict(empty.camera(t))
        image, empty_image, tracks = seen["camera"], background["camera"], seen["truth/tracks"]
        assert isinstance(image, Image) and isinstance(empty_image, Image)
        assert isinstance(tracks, Track2D)
        walker = next((tr for tr in tracks.tracks if tr.id == 10 and tr.label == "person"), None)
        truth = (walker.box, walker.ellipse) if walker else (None, None)
        out.append((image.pixels.to_numpy(), empty_image.pixels.to_numpy(), *truth))
    return out


def _features(image: np.ndarray, background: np.ndarray, condition: str) -> list[np.ndarray]:
    if "stripe" in condition:
        image = image.copy()
        middle = image.shape[1] // 2
        image[:, middle - STRIPE // 2 : middle + STRIPE // 2] = 255
    bins = [hue_saturation_bins(image)]
    if "foreground" in condition:
        difference = np.abs(image.astype(np.int16) - background.astype(np.int16)).max(axis=2)
        bins.append((difference > FOREGROUND).astype(np.intp))
    return bins


def _track(frames: list[Any], scheme: str, condition: str) -> tuple[list[float], float, int]:
    """One scheme in one condition from the walker's first truth: the overlaps of the
    frames he is seen in, the seconds spent and the frames tracked."""
    first = next(i for i, f in enumerate(frames) if f[3] is not None)
    image, background, _, ellipse = frames[first]
    # the truth's ellipse is the seed's state already (eq. 2)
    start = np.array([ellipse.u, ellipse.v, ellipse.scale_x, ellipse.scale_y, ellipse.skew])
    counts = [HS_BINS**2, 2]
    targets = [target_of(b, counts[i], start)
               for i, b in enumerate(_features(image, background, condition))]  # fmt: skip
    tracker = SCHEMES[scheme](start)
    overlaps, spent = [], 0.0
    for image, background, box, _ in frames[first + 1 :]:
        began = time.perf_counter()
        features = [Feature(b, o) for b, o in zip(_features(image, background, condition),
                                                   targets, strict=True)]  # fmt: skip
        tracker.predict()
        state = tracker.update(features)
        spent += time.perf_counter() - began
        if box is not None:
            overlaps.append(overlap(state, box, image.shape[:2]))
    return overlaps, spent, len(frames) - first - 1


def _sequence(name: str) -> dict[tuple[str, str], tuple[list[float], float, int]]:
    """Every scheme in every condition on one sequence, rendered once."""
    case = next(s for s in tracking_set() if s.name == name)
    frames = _frames(case.scenario, case.name)
    return {(scheme, condition): _track(frames, scheme, condition)
            for scheme in SCHEMES for condition in CONDITIONS}  # fmt: skip


def run() -> str:
    out = ["## Kernel-based person tracking (issue 7)\n", __doc__.split("\n\n")[1] + "\n"]
    names = [s.name for s in tracking_set()]
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_sequence, names))
    rows = []
    for condition in CONDITIONS:
        for j, label in enumerate(("average", "overlap > 0.2", "overlap > 0.3", "overlap > 0.4")):
            cells = [condition if j == 0 else "", label]
            for k, scheme in enumerate(SCHEMES):
                overlaps = np.concatenate([r[scheme, condition][0] for r in results])
                ours = (float(np.mean(overlaps)) if j == 0
                        else 100.0 * float(np.mean(overlaps > (0.1 + 0.1 * j))))  # fmt: skip
                seed = SEED[condition][k][j]
                cells.append(
                    f"{ours:.2f} ({seed:.2f})" if j == 0 else f"{ours:.1f} % ({seed:.1f} %)"
                )
            rows.append(cells)
    frames = sum(r[next(iter(SCHEMES)), CONDITIONS[0]][2] for r in results)
    out.append(table(
        f"Table 1: relative overlap with the truth's box, ours (the seed's), {frames} frames "
        f"of {len(names)} sequences",
        ["Histogram, occlusion", "", *SCHEMES], rows,
    ))  # fmt: skip
    per_frame = {
        scheme: sum(r[scheme, CONDITIONS[1]][1] for r in results)
        / sum(r[scheme, CONDITIONS[1]][2] for r in results)
        for scheme in SCHEMES
    }
    base = per_frame["Kalman filter"]
    cost_rows = [
        [scheme, f"{1e3 * t:.1f} ms", f"{1 / t:.0f}", f"{t / base:.1f}×",
         f"{SEED_COST[k][0]:.1f}× / {SEED_COST[k][1]:.1f}×"]
        for k, (scheme, t) in enumerate(per_frame.items())
    ]  # fmt: skip
    out.append(table(
        "Table 2: cost per 320×240 frame, colour + foreground, one core (the seed's relative "
        "cost: theoretical / measured with 64 bins, to its extended mean-shift Kalman filter)",
        ["Scheme", "per frame", "frames per second", "relative to the Kalman filter", "seed"],
        cost_rows,
    ))  # fmt: skip
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
