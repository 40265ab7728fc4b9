"""Activity recognition: the seed's Table III, learning speed, the MIFS β sweep, costs.

The protocol is the seed's (lines 6700–6960): the activity set of ``make data`` (11
activities × 2 subjects × 10 sequences, ground-truth body), five random runs, each
training on 10 sequences per activity, validating on 4 others and testing on the last 6
(the seed's sizes, lines 6717–6722), every test activity frame rated correct /
ambiguous / incorrect / missed by the 0.7 firing rule.  Beside it, ours: how often a
network fires on the idle frames around each performance (false alarms), trained as
the seed (activity frames alone) and as the service's model is (the idle frames too);
and the same table when the body comes from the pipeline, each sequence rendered as
time-of-flight clouds and camera cues and tracked by the fusion service's tracker, with
each activity's correct share beside the truth's and where the tracked body parts from
the truth (per activity, and the sequences tracked worst).
The plots go to ``bench/activity-learning.png`` and ``bench/activity-beta.png``.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bench.fusion import frames_of
from bench.report import per_call, table, us
from common.body import PARTS
from common.messages import decode
from common.messages.body import BodyModel
from common.recording import Recording
from services.activity.dataset import Labelled, load_set
from services.activity.features import (
    FEATURE_BY_NAME,
    FEATURES,
    BodyFrame,
    FeatureExtractor,
    features_of,
)
from services.activity.models import DEFAULT_MODEL, load
from services.activity.training import SIZES, TABLE_III, Method, Result, evaluate
from services.fusion.core import BodyTracker, body_message
from services.sensors.datasets import Sequence, activity_set
from services.sensors.motions import TABLE_I

HERE = Path(__file__).parent
DATA = Path(os.environ.get("HRI_DATA", "data")) / "activity"
JOBS = os.cpu_count() or 1
#: The tracked bodies of each sequence, kept between runs (rendering and tracking the
#: 220 sequences takes 30-50 minutes on two cores; their features, seconds), each file
#: named by a digest of its sequence and of the code that renders and tracks it.
TRACKED = DATA.parent / "activity-tracked"
ROOT = HERE.parent


def _code_digest(paths: list[Path]) -> str:
    """A digest of what the modules at ``paths`` do: their syntax trees without
    docstrings, so that an edit of a comment, a docstring or the layout keeps the tracked
    bodies, and an edit of the code makes them again."""
    digest = hashlib.sha256()
    for path in sorted(paths):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (
                isinstance(body, list) and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str)
            ):  # fmt: skip
                node.body = body[1:] or [ast.Pass()]  # type: ignore[attr-defined]
        digest.update(ast.dump(tree).encode())
    return digest.hexdigest()


_TRACKING_CODE = _code_digest([
    *ROOT.glob("services/fusion/*.py"), *ROOT.glob("services/sensors/*.py"),
    *ROOT.glob("common/*.py"), *ROOT.glob("common/messages/*.py"), ROOT / "bench/fusion.py",
])  # fmt: skip
#: Training sequences per activity of the learning-speed analysis (seed Fig. 9), with the
#: seed's validation and test sequences (training.SIZES).
LEARNING_SIZES = (2, 4, 6, 8, 10)
BETAS = (0.0, 0.05, 0.1, 0.3, 0.6, 1.0)
BINS = (5, 10, 20)


def _row(label: str, ours: tuple[float, ...], seed: tuple[float, ...] | None) -> list[str]:
    pairs = zip(ours, seed or ours, strict=True)
    cells = [f"{o:.1f}" + (f" ({s:.1f})" if seed else "") for o, s in pairs]
    return [label, *cells]


def _table_iii(sequences: list[Labelled], title: str) -> tuple[str, list[Result]]:
    methods = [m for m, _ in TABLE_III] + [Method("kwak-choi", 5)]
    seed = dict(TABLE_III)
    results = evaluate(sequences, methods, TABLE_I, runs=5, jobs=JOBS)
    (rest,) = evaluate(sequences, [Method("all")], TABLE_I, runs=5, jobs=JOBS, rest=True)
    rows = [_row(r.method.label, r.mean_percent(), seed.get(r.method)) for r in results]
    rows.append(_row("All features, idle frames learnt too", rest.mean_percent(), None))
    for row, result in zip(rows, [*results, rest], strict=True):
        alarms = result.false_alarms_percent()
        row.append("-" if alarms is None else f"{alarms:.1f}")
    return table(
        f"Table III{title}: average recognition rate over five runs, % of test activity "
        "frames (the seed's figure in brackets); false alarms: % of the idle frames with a "
        "network firing (ours)",
        ["Method", "Correct", "Ambiguous", "Incorrect", "Missed", "False alarms"],
        rows,
    ), results


def _tracked(sequence: Sequence) -> tuple[Labelled, int, bool]:
    """A sequence as the pipeline sees it (the features of the fusion tracker's body
    models from rendered clouds and camera cues), how many of its activity frames had
    no tracked body (those are left out: nothing to recognise), and whether it was tracked
    from its first frame without a loss (so that its frame k is the truth's frame k).  The
    tracked bodies are kept in :data:`TRACKED` for the next run, which then only computes
    their features."""
    key = hashlib.sha256((sequence.digest() + _TRACKING_CODE).encode()).hexdigest()[:16]
    path = TRACKED / f"{sequence.name}-{key}.npz"
    if not path.exists():
        bodies = _track_sequence(sequence)
        TRACKED.mkdir(parents=True, exist_ok=True)
        for stale in TRACKED.glob(f"{sequence.name}-*.npz"):  # made by other code
            stale.unlink()
        partial = path.with_suffix(".part.npz")
        np.savez(partial, **bodies)
        partial.replace(path)
    with np.load(path) as kept:
        bodies = dict(kept)
    frames = [
        BodyFrame(float(stamp), dict(zip(PARTS, poses, strict=True)),
                  dict(zip(PARTS, map(float, lengths), strict=True)))
        for stamp, poses, lengths in zip(bodies["stamps"], bodies["poses"], bodies["lengths"],
                                         strict=True)
    ]  # fmt: skip
    cuts = [int(i) for i in np.flatnonzero(bodies["gaps"])]  # the track was lost before
    features = np.concatenate(  # a stream of its own after each loss
        [features_of(frames[a:b]) for a, b in zip([0, *cuts], [*cuts, len(frames)], strict=True)]
    )
    activity, subject = sequence.labels["activity"], sequence.labels["subject"]
    labelled = Labelled(sequence.name, activity, subject, features, bodies["labels"],
                        bodies["phases"])  # fmt: skip
    whole = len(frames) > 0 and frames[0].stamp == 0.0 and not cuts
    return labelled, int(bodies["untracked"]), whole


def _track_sequence(sequence: Sequence) -> dict[str, np.ndarray]:
    """The fusion tracker's body in each frame of the sequence it tracks, as arrays: its
    stamp, the parts' poses and lengths (in :data:`PARTS` order), the frame's labels,
    whether the track was lost before it, and the activity frames left untracked."""
    tracker = BodyTracker()
    stamps, poses, lengths, labels, phases, gaps = [], [], [], [], [], []
    untracked, lost = 0, False
    for frame in frames_of(sequence):
        tracker.predict(frame.observation.stamp)
        estimate = tracker.update(frame.observation)
        if estimate is None or estimate.lost:
            lost = True
            untracked += frame.label.phase == "activity" and frame.label.activity != "idle"
            continue
        body = BodyFrame.of(body_message(estimate))
        stamps.append(body.stamp)
        poses.append([body.poses[p] for p in PARTS])
        lengths.append([body.lengths[p] for p in PARTS])
        labels.append(frame.label.activity)
        phases.append(frame.label.phase)
        gaps.append(lost)
        lost = False
    return {
        "stamps": np.array(stamps), "poses": np.array(poses).reshape(-1, len(PARTS), 4, 4),
        "lengths": np.array(lengths).reshape(-1, len(PARTS)), "labels": np.array(labels),
        "phases": np.array(phases), "gaps": np.array(gaps, dtype=bool),
        "untracked": np.array(untracked),
    }  # fmt: skip


def _table_iii_tracked(truth: list[Labelled], truth_results: list[Result]) -> str:
    chosen = [s for s in activity_set() if s.labels["activity"] in TABLE_I]
    with ProcessPoolExecutor(JOBS) as pool:
        tracked = list(pool.map(_tracked, chosen))
    sequences = [labelled for labelled, _, _ in tracked]
    active = sum(int(s.active.sum()) for s in sequences)
    untracked = sum(n for _, n, _ in tracked)
    text, results = _table_iii(
        sequences,
        f" from the fusion tracker's body ({100 * active / (active + untracked):.1f} % of the "
        "activity frames tracked; the rest left out)",
    )
    whole = [labelled for labelled, _, whole in tracked if whole]
    return "\n".join([
        text, _by_activity(truth_results, results),
        *_tracking_errors(truth, whole, len(tracked) - len(whole)),
    ])  # fmt: skip


def _by_activity(truth: list[Result], tracked: list[Result]) -> str:
    """Where the tracked body costs recognition: each activity's correct share, from the
    truth's features beside the tracked ones', method by method."""
    pairs = [
        (mine.method.label, real.correct_by_activity_percent(), mine.correct_by_activity_percent())
        for real, mine in zip(truth, tracked, strict=True)
    ]
    rows = [
        [activity, *(f"{real[i]:.1f} / {mine[i]:.1f}" for _, real, mine in pairs)]
        for i, activity in enumerate(TABLE_I)
    ]
    return table(
        "Per activity: % of its test frames correct over five runs, from the ground-truth "
        "body / from the fusion tracker's (ours)",
        ["Activity", *(label for label, _, _ in pairs)],
        rows,
    )


def _columns(*names: str) -> list[int]:
    return [FEATURE_BY_NAME[name].number - 1 for name in names]


#: Columns of the flexion features of the limbs whose tracking error is shown, left and right.
_LIMB_FLEXIONS = {
    limbs: _columns(*(f"{side}_{part}_angle_flexion" for side in ("left", "right")))
    for limbs, part in (("knees", "lower_leg"), ("hips", "upper_leg"),
                        ("elbows", "lower_arm"), ("shoulders", "upper_arm"))
}  # fmt: skip
#: Columns of the (x, y, z) position features of the hands and of the feet.
_ENDS = {
    ends: _columns(*(f"{side}_{point}_position_{axis}" for side in ("right", "left")
                     for axis in "xyz"))
    for ends, point in (("hands", "hand"), ("feet", "foot"))
}  # fmt: skip
_FAR_OFF = np.radians(30.0)


#: How many of the sequences tracked worst are shown.
WORST = 10


def _tracking_errors(
    truth: list[Labelled], tracked: list[Labelled], left_out: int = 0
) -> tuple[str, str]:
    """Where the tracked features part from the truth's, over the activity frames: per
    activity, and the sequences tracked worst.

    ``tracked`` are sequences tracked from their first frame without a loss, so that
    frame k of the tracked features is frame k of the truth's (``left_out`` others were
    not); one whose labels still differ from the truth's is left out too."""
    by_name = {s.name: s for s in truth}
    errors: dict[str, list[tuple[str, np.ndarray]]] = {}
    for mine in tracked:
        real = by_name.get(mine.name)
        n = len(mine.labels)
        if real is None or len(real.labels) < n or (real.labels[:n] != mine.labels).any():
            left_out += 1
            continue
        active = mine.active
        error = mine.features[active] - real.features[:n][active]
        errors.setdefault(mine.activity, []).append((mine.name, error))
    rows = []
    for activity in sorted(errors):
        error = np.concatenate([e for _, e in errors[activity]])
        flexions = [np.degrees(np.sqrt(np.mean(error[:, columns] ** 2)))
                    for columns in _LIMB_FLEXIONS.values()]  # fmt: skip
        ends = [f"{v:.1f}" for v in _ends_off(error)]
        rows.append([activity, str(len(error)), *(f"{v:.0f}" for v in flexions), *ends,
                     f"{_far_off(error):.0f}"])  # fmt: skip
    note = (
        f"; sequences left out (a loss, or labels unlike the truth's): {left_out}"
        if left_out
        else ""
    )
    per_activity = table(
        "Tracking against the truth, per activity: RMS error of the joints' flexion (degrees) "
        "and of the hands' and feet's positions (cm) over the activity frames, and the share "
        f"of frames with a knee or an elbow more than 30° off (ours){note}",
        ["Activity", "Frames", *(f"{k.capitalize()}, °" for k in _LIMB_FLEXIONS),
         *(f"{k.capitalize()}, cm" for k in _ENDS), "Limb 30° off, %"],
        rows,
    )  # fmt: skip
    ends = [(name, error, _ends_off(error)) for pairs in errors.values() for name, error in pairs]
    worst = sorted(ends, key=lambda row: -max(row[2]))[:WORST]
    worst_rows = [
        [name, str(len(error)), *(f"{v:.1f}" for v in off), f"{_far_off(error):.0f}"]
        for name, error, off in worst
    ]
    return per_activity, table(
        f"The {WORST} sequences tracked worst: RMS error of the hands' and feet's positions "
        "(cm) over the activity frames, and the share of frames with a knee or an elbow "
        "more than 30° off (ours)",
        ["Sequence", "Frames", *(f"{k.capitalize()}, cm" for k in _ENDS), "Limb 30° off, %"],
        worst_rows,
    )


def _ends_off(error: np.ndarray) -> list[float]:
    """RMS distance (cm) of the hands and of the feet from the truth, of feature errors."""
    out = []
    for columns in _ENDS.values():
        distance = np.linalg.norm(error[:, columns].reshape(len(error), -1, 3), axis=2)
        out.append(100 * float(np.sqrt(np.mean(distance**2))))
    return out


def _far_off(error: np.ndarray) -> float:
    """Share (%) of frames with a knee or an elbow more than 30° off, of feature errors."""
    limbs = _LIMB_FLEXIONS["knees"] + _LIMB_FLEXIONS["elbows"]
    return 100 * float(np.mean(np.abs(error[:, limbs]).max(axis=1) > _FAR_OFF))


def _selected(results: list[Result]) -> str:
    """Features selected in every one of the five runs (the seed's strong features)."""
    rows = []
    for result in results:
        if result.method.selection not in ("mifs", "hcfs") or result.method.k != 5:
            continue
        for activity in TABLE_I:
            runs = [set(chosen[activity]) for chosen in result.selected]
            always = set.intersection(*runs)
            names = ", ".join(FEATURES[c].name for c in sorted(always)) or "none"
            rows.append([result.method.label, activity, names])
    return table(
        "Features selected in all five runs (seed Figs. 10 and 11: the strong features)",
        ["Method", "Activity", "Features"],
        rows,
    )


def _learning(sequences: list[Labelled]) -> str:
    methods = [Method("primitive"), Method("all"), Method("mifs", 5), Method("mifs", 10)]
    curves: dict[str, list[float]] = {m.label: [] for m in methods}
    rows = []
    for size in LEARNING_SIZES:
        results = evaluate(sequences, methods, TABLE_I, runs=5, train_sequences=size, jobs=JOBS)
        for result in results:
            correct = result.mean_percent()
            curves[result.method.label].append(correct[0])
            rows.append([str(size), result.method.label, *(f"{v:.1f}" for v in correct)])
    figure, axes = plt.subplots(figsize=(6, 4))
    for label, values in curves.items():
        axes.plot(LEARNING_SIZES, values, marker="o", label=label)
    axes.set_xlabel("training sequences per activity")
    axes.set_ylabel("correct frames, %")
    axes.set_title("Learning speed (seed Fig. 9)")
    axes.grid(alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(HERE / "activity-learning.png", dpi=100, metadata={"Software": None})
    plt.close(figure)
    return table(
        f"Learning speed: five runs per size, {SIZES.validation} validation and {SIZES.test} "
        "test sequences per activity (plot: bench/activity-learning.png)",
        ["Training sequences", "Method", "Correct", "Ambiguous", "Incorrect", "Missed"],
        rows,
    )


def _mifs_sweep(
    sequences: list[Labelled], methods: list[Method]
) -> list[tuple[float, float, float]]:
    """Per method: correct % (mean and sd of five runs) and the features selected (mean)."""
    out = []
    for result in evaluate(sequences, methods, TABLE_I, runs=5, jobs=JOBS):
        correct = [s.correct * 100 for s in result.scores]
        sizes = [np.mean([len(c) for c in chosen.values()]) for chosen in result.selected]
        out.append((float(np.mean(correct)), float(np.std(correct)), float(np.mean(sizes))))
    return out


def _beta(sequences: list[Labelled]) -> str:
    swept = _mifs_sweep(sequences, [Method("mifs", 10, beta) for beta in BETAS])
    means, spreads, _ = zip(*swept, strict=True)
    figure, axes = plt.subplots(figsize=(6, 4))
    axes.errorbar(BETAS, means, yerr=spreads, marker="o", capsize=3)
    axes.set_xlabel("β")
    axes.set_ylabel("correct frames, %")
    axes.set_title("MIFS (at most 10 features) against β (seed Fig. 3)")
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(HERE / "activity-beta.png", dpi=100, metadata={"Software": None})
    plt.close(figure)
    by_bins = _mifs_sweep(sequences, [Method("mifs", 10, 0.1, bins) for bins in BINS])
    columns = ["Correct, % (mean ± sd of 5 runs)", "Features selected (mean)"]

    def rows(values: tuple[float, ...], swept: list[tuple[float, float, float]]) -> list[list[str]]:
        return [[f"{v:g}", f"{m:.1f} ± {sd:.1f}", f"{n:.1f}"]
                for v, (m, sd, n) in zip(values, swept, strict=True)]  # fmt: skip

    bins = Method("mifs", 10).bins
    return (
        table(
            f"MIFS β sweep: at most 10 features, {bins} histogram bins, selection stops when "
            "none adds information (plot: bench/activity-beta.png)",
            ["β", *columns],
            rows(BETAS, swept),
        )
        + "\n"
        + table(
            "MIFS histogram bins (the seed does not give its count): at most 10 features, β = 0.1",
            ["Bins per feature", *columns],
            rows(BINS, by_bins),
        )
    )


def _costs(results: list[Result]) -> str:
    hcfs = float(np.mean(next(r for r in results if r.method.selection == "hcfs").seconds))
    recognizer, about = load(DEFAULT_MODEL)
    bodies = [
        BodyFrame.of(decode(m.data, BodyModel))
        for m in Recording(DATA / "wave-m-00.mcap")
        if m.key == "sensors/truth/body"
    ]
    span = bodies[-1].stamp - bodies[0].stamp + 1 / 15
    stream = (
        dataclasses.replace(b, stamp=b.stamp + span * lap) for lap in range(10**6) for b in bodies
    )
    extractor = FeatureExtractor()
    for _ in range(30):  # a full window
        extractor.update(next(stream))

    def one_frame() -> None:
        recognizer.outputs(extractor.update(next(stream)))

    features_and_networks = per_call(one_frame, number=200)
    networks = per_call(lambda: recognizer.outputs(np.zeros(len(FEATURES))), number=500)
    n = len(recognizer.activities)
    return table(
        "Costs (one core)",
        ["What", "Seed", "Ours", "Target"],
        [
            ["HCFS selecting 5 features for all 11 activities and training (one run, CPU "
             "time, mean of 5)", "> 24 h", f"{hcfs / 60:.1f} min", "< 10 min"],
            [f"Features and all {n} networks, per frame ({about.get('method', '?')} model)",
             "", us(features_and_networks), "≤ 1 ms"],
            [f"of which the {n} networks", "", us(networks), ""],
        ],
    )  # fmt: skip


def run() -> str:
    sequences = load_set(DATA)
    out = ["## Activity recognition (issue 6)\n", __doc__.split("\n\n")[1] + "\n"]
    text, results = _table_iii(sequences, "")
    out += [text, _selected(results), _costs(results), _table_iii_tracked(sequences, results),
            _learning(sequences), _beta(sequences)]  # fmt: skip
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
