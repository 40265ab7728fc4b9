"""Training and evaluation of the recogniser, as the seed's experiments ran them.

A :class:`Method` says which features each activity's network reads: the primitive
set, all 118, or those MIFS, its Kwak–Choi variant or HCFS select per activity
(seed §IX, lines 6620–6960).  :func:`train` builds a recogniser by one method on a
split's training and validation sequences; :func:`evaluate` scores methods over the
seed's five random runs, frame by frame on the test sequences' activity frames, for
Table III (lines 6930–6940).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from services.activity.core import ActivityRecognizer, Scores, score
from services.activity.dataset import Labelled, Split, frames, splits
from services.activity.features import INTRINSIC, PRIMITIVE
from services.activity.network import FeedForwardNetwork
from services.activity.selection import BINS, HCFS, MIFS

Array = NDArray[np.float64]
Selection = Literal["primitive", "all", "mifs", "kwak-choi", "hcfs"]
#: ``progress(task, done, total)``: how far a long step has got.
Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class Method:
    """How each activity's features are chosen.

    Attributes
    ----------
    selection : {"primitive", "all", "mifs", "kwak-choi", "hcfs"}
    k : int, optional
        Features a selector picks at most.
    beta : float
        MIFS's β (seed: 0.1).
    bins : int
        MIFS's histogram bins per feature.
    """

    selection: Selection
    k: int | None = None
    beta: float = 0.1
    bins: int = BINS

    def __post_init__(self) -> None:
        if self.selection not in ("primitive", "all", "mifs", "kwak-choi", "hcfs"):
            raise ValueError(
                f"selection must be primitive, all, mifs, kwak-choi or hcfs, found "
                f"{self.selection!r}"
            )
        selects = self.selection in ("mifs", "kwak-choi", "hcfs")
        if selects and (self.k is None or self.k < 1):
            raise ValueError(f"{self.selection} needs k ≥ 1 features, found {self.k}")
        if not selects and self.k is not None:
            raise ValueError(f"{self.selection} selects nothing; it takes no k")

    @property
    def label(self) -> str:
        names = {"primitive": "Primitive", "all": "All features", "mifs": "MIFS",
                 "kwak-choi": "Kwak-Choi", "hcfs": "HCFS"}  # fmt: skip
        return names[self.selection] + (f" {self.k} features" if self.k else "")

    @classmethod
    def parse(cls, text: str) -> Method:
        """``primitive``, ``all``, or a selector and k: ``mifs5``, ``kwak-choi10``, ``hcfs5``."""
        text = text.strip().lower()
        if text in ("primitive", "all"):
            return cls(text)  # type: ignore[arg-type]
        for selection in ("kwak-choi", "mifs", "hcfs"):
            if text.startswith(selection) and text[len(selection) :].isdigit():
                return cls(selection, int(text[len(selection) :]))
        raise ValueError(
            f"unknown method {text!r}: primitive, all, or mifsK, kwak-choiK, hcfsK (e.g. mifs5)"
        )


#: The rows of the seed's Table III, with its figures (correct, ambiguous, incorrect,
#: missed, %).
TABLE_III: tuple[tuple[Method, tuple[float, float, float, float]], ...] = (
    (Method("primitive"), (84.0, 0.8, 0.9, 14.4)),
    (Method("all"), (98.3, 0.6, 0.0, 1.1)),
    (Method("mifs", 5), (92.3, 2.1, 0.1, 5.5)),
    (Method("mifs", 10), (95.7, 1.6, 0.0, 2.7)),
    (Method("hcfs", 5), (95.2, 0.9, 0.8, 3.1)),
)


@dataclass(frozen=True)
class Sizes:
    """Sequences per activity in each role of a run."""

    train: int
    validation: int
    test: int


#: The seed's (lines 6717–6722): "a validation set of 4 sequences and a test set of 6
#: sequences", leaving "at most 10" of the 20 to train on.
SIZES = Sizes(train=10, validation=4, test=6)

#: The networks HCFS trains to score a candidate set: fewer iterations than the final
#: network's, as the comparison between candidates needs no more.
_HCFS_NETWORK = {"max_iter": 60, "patience": 10}


def select_features(
    method: Method,
    X: Array,
    y: NDArray[np.bool_],
    validation: tuple[Array, NDArray[np.bool_]],
    progress: Callable[[int, int], None] | None = None,
    random_state: int = 0,
) -> tuple[int, ...]:
    """The feature columns one activity's network reads by ``method``, chosen on the
    training frames ``X`` (n, 119) with ``y`` true on the activity's."""
    if method.selection == "primitive":
        return tuple(range(len(PRIMITIVE)))
    intrinsic = X[:, : len(INTRINSIC)]
    if method.selection == "all":
        return tuple(range(len(INTRINSIC)))
    k = method.k or 1  # Method checks that a selector has its k
    if method.selection == "hcfs":
        hcfs = HCFS(lambda: FeedForwardNetwork(random_state=random_state, **_HCFS_NETWORK), k=k)
        Xv, yv = validation
        hcfs.fit(intrinsic, y, validation=(Xv[:, : len(INTRINSIC)], yv), progress=progress)
        return tuple(int(i) for i in hcfs.selected_)
    variant: Literal["battiti", "kwak-choi"] = (
        "kwak-choi" if method.selection == "kwak-choi" else "battiti"
    )
    mifs = MIFS(k=k, beta=method.beta, variant=variant, bins=method.bins)
    return tuple(int(i) for i in mifs.fit(intrinsic, y).selected_)


def train(
    method: Method,
    split: Split,
    activities: Sequence[str],
    progress: Progress | None = None,
    random_state: int = 0,
    rest: bool = False,
) -> tuple[ActivityRecognizer, dict[str, tuple[int, ...]]]:
    """A recogniser of ``activities`` trained by ``method`` on the split's training and
    validation sequences, and the features each activity's network reads.

    The seed trains on the activity frames alone; with ``rest`` the idle frames are every
    network's negatives too, as a recogniser that runs all day needs.
    """
    with threadpool_limits(1):  # see _train
        return _train(method, split, tuple(activities), progress, random_state, rest)


def _train(
    method: Method,
    split: Split,
    activities: tuple[str, ...],
    progress: Progress | None,
    random_state: int,
    rest: bool,
) -> tuple[ActivityRecognizer, dict[str, tuple[int, ...]]]:
    """:func:`train` on one BLAS thread: the networks' matrices are small, so more threads
    only contend (on 2 cores a fit took 3× as long and 4.6× the CPU), and one thread gives
    the same bits on every machine."""
    X, y = frames(split.train, activities, rest)
    Xv, yv = frames(split.validation, activities, rest)
    recognizer = ActivityRecognizer()
    chosen: dict[str, tuple[int, ...]] = {}
    for i, activity in enumerate(activities):

        def report(done: int, total: int, name: str = activity) -> None:
            if progress is not None:
                progress(f"HCFS {name}", done, total)

        columns = select_features(
            method, X, y == i, (Xv, yv == i), report, random_state=random_state
        )
        recognizer.fit_activity(
            activity, X, y == i, features=columns, validation=(Xv, yv == i),
            random_state=random_state,
        )  # fmt: skip
        chosen[activity] = columns
        if progress is not None:
            progress(f"train {method.label}", i + 1, len(activities))
    return recognizer, chosen


def test(recognizer: ActivityRecognizer, sequences: Sequence[Labelled]) -> Scores:
    """The frame ratings of the recogniser on the sequences' activity frames, and how
    often it fired on their idle frames."""
    X, y = frames(sequences, recognizer.activities, rest=True)
    outputs = recognizer.outputs(X)
    idle = y < 0
    scores = score(outputs[~idle], y[~idle], recognizer.threshold)
    if not idle.any():
        return scores
    fired = (outputs[idle] > recognizer.threshold).any(axis=1)
    return replace(scores, false_alarms=float(fired.mean()))


@dataclass(frozen=True)
class Result:
    """One method over several runs."""

    method: Method
    scores: tuple[Scores, ...]
    selected: tuple[dict[str, tuple[int, ...]], ...]
    #: CPU seconds each run's selection and training took (one core each).
    seconds: tuple[float, ...]

    def mean_percent(self) -> tuple[float, float, float, float]:
        """Correct, ambiguous, incorrect and missed, %, averaged over the runs."""
        table = np.array([s.as_percent() for s in self.scores])
        return tuple(float(v) for v in table.mean(axis=0))  # type: ignore[return-value]

    def correct_by_activity_percent(self) -> tuple[float, ...]:
        """Per activity (the recogniser's order), the share of its test frames rated
        correct, %, averaged over the runs that tested it."""
        table = np.array([s.correct_by_activity for s in self.scores], dtype=float)
        runs = np.sum(~np.isnan(table), axis=0)  # NaN where no run tested the activity
        means = np.where(runs > 0, np.nansum(table, axis=0) / np.maximum(runs, 1), np.nan)
        return tuple(float(v) for v in 100 * means)

    def false_alarms_percent(self) -> float | None:
        """Idle frames on which a network fired, %, averaged over the runs (None without
        idle frames)."""
        shares = [s.false_alarms for s in self.scores if s.false_alarms is not None]
        return 100 * float(np.mean(shares)) if shares else None


_Outcome = tuple[Scores, dict[str, tuple[int, ...]], float]


def _train_and_test(
    job: tuple[Method, Split, tuple[str, ...], int, bool], progress: Progress | None = None
) -> _Outcome:
    method, split, activities, run, rest = job
    began = time.process_time()
    recognizer, chosen = train(method, split, activities, progress, random_state=run, rest=rest)
    return test(recognizer, split.test), chosen, time.process_time() - began


def evaluate(
    sequences: Sequence[Labelled],
    methods: Sequence[Method],
    activities: Sequence[str],
    runs: int = 5,
    train_sequences: int = SIZES.train,
    validation_sequences: int = SIZES.validation,
    test_sequences: int = SIZES.test,
    seed: int = 0,
    jobs: int = 1,
    progress: Progress | None = None,
    rest: bool = False,
) -> list[Result]:
    """Every method trained (with ``rest``: on the idle frames too, see :func:`train`) and
    tested on the same ``runs`` random splits of the sequences of ``activities``, in
    ``jobs`` processes (``progress`` then hears of each finished run only).

    The sizes per activity are the seed's (:data:`SIZES`).
    """
    drawn = splits(
        [s for s in sequences if s.activity in activities], runs, train=train_sequences,
        validation=validation_sequences, test=test_sequences, seed=seed,
    )  # fmt: skip
    work = [
        (m, split, tuple(activities), run, rest) for m in methods for run, split in enumerate(drawn)
    ]
    done: list[_Outcome] = []
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for outcome in pool.map(_train_and_test, work):
                done.append(outcome)
                if progress is not None:
                    progress("runs", len(done), len(work))
    else:
        for job in work:
            done.append(_train_and_test(job, progress))
            if progress is not None:
                progress(job[0].label, job[3] + 1, len(drawn))
    out = []
    for i, method in enumerate(methods):
        mine = done[i * len(drawn) : (i + 1) * len(drawn)]
        out.append(
            Result(
                method,
                tuple(s for s, _, _ in mine),
                tuple(c for _, c, _ in mine),
                tuple(t for _, _, t in mine),
            )
        )
    return out
