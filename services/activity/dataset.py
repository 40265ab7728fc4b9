"""The activity data set as the recogniser learns from it: features and labels per frame.

``make data SETS=activity`` renders the seed's protocol (11 activities × 2 subjects ×
10 sequences, lines 6670–6700; and as many of pointing, each performance between spells
of idling) into ``data/activity/``: an ``index.json`` and one recording per sequence
with the body truth (``sensors/truth/body``) and the frame labels
(``sensors/truth/activity``).  :func:`load_set` reads it back as :class:`Labelled`
sequences, each frame's features computed as the running service computes them, and
:func:`splits` draws the seed's five random runs (lines 6714–6735): per activity and
subject, half the sequences to test, the rest to train with some held out to validate.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from common.errors import RecordingError
from common.messages import decode
from common.messages.body import BodyModel
from common.messages.truth import ActivityLabel
from common.recording import Recording
from services.activity.features import BodyFrame, FeatureExtractor, Windows

Array = NDArray[np.float64]


class DatasetError(Exception):
    """The data set is missing, incomplete or not what it should be."""


@dataclass(frozen=True)
class Labelled:
    """One sequence: each frame's features, activity and segment.

    Attributes
    ----------
    name, activity, subject : str
        ``activity`` is the one the sequence performs (``idle`` if it only stands).
    features : ndarray (n, 119)
    labels : ndarray (n,) of str
        Each frame's activity: the sequence's, or ``idle`` while the person stands before
        and after it.
    phases : ndarray (n,) of str
        ``initialisation``, ``activity`` or ``finalisation``.
    """

    name: str
    activity: str
    subject: str
    features: Array
    labels: NDArray[np.str_]
    phases: NDArray[np.str_]

    @property
    def active(self) -> NDArray[np.bool_]:
        """The frames where the activity is clearly performed (the seed trains and tests on
        these only)."""
        return (self.phases == "activity") & (self.labels == self.activity)

    @property
    def resting(self) -> NDArray[np.bool_]:
        """The frames where the person stands idle: no network should fire."""
        return self.labels == "idle"


def load_sequence(path: Path, windows: Windows | None = None) -> Labelled:
    """One recorded sequence's features and labels.

    Raises
    ------
    DatasetError
        The file cannot be read, or has no labelled body frames.
    """
    bodies: dict[int, BodyModel] = {}
    labels: dict[int, ActivityLabel] = {}
    try:
        for message in Recording(path):
            if message.key == "sensors/truth/body":
                body = decode(message.data, BodyModel)
                bodies[message.publish_time_ns] = body  # type: ignore[assignment]
            elif message.key == "sensors/truth/activity":
                label = decode(message.data, ActivityLabel)
                labels[message.publish_time_ns] = label  # type: ignore[assignment]
    except (OSError, RecordingError) as error:
        raise DatasetError(f"{path}: {error}") from None
    stamps = sorted(set(bodies) & set(labels))
    if not stamps:
        raise DatasetError(f"{path}: no body truth with activity labels")
    extractor = FeatureExtractor(windows)
    features = np.array([extractor.update(BodyFrame.of(bodies[s])) for s in stamps])
    first = labels[stamps[0]]
    performed = [labels[s].activity for s in stamps if labels[s].activity != "idle"]
    return Labelled(
        name=first.sequence or path.stem,
        activity=performed[0] if performed else "idle",
        subject=first.subject or "",
        features=features,
        labels=np.array([labels[s].activity for s in stamps]),
        phases=np.array([labels[s].phase for s in stamps]),
    )


def load_set(
    directory: Path,
    windows: Windows | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Labelled]:
    """Every sequence of a rendered activity set, in the index's order.

    Raises
    ------
    DatasetError
        There is no index (the set was not made: ``make data SETS=activity``), or a
        sequence it names is missing or unreadable.
    """
    index_path = directory / "index.json"
    if not index_path.exists():
        raise DatasetError(
            f"{index_path} not found: make the activity data set first (make data SETS=activity)"
        )
    try:
        entries = json.loads(index_path.read_text())["sequences"]
    except (ValueError, KeyError) as error:
        raise DatasetError(f"{index_path}: not a data set index ({error})") from None
    out = []
    for i, entry in enumerate(entries):
        path = directory / entry["file"]
        if not path.exists():
            raise DatasetError(f"{path} is missing: make the data set again (make data)")
        out.append(load_sequence(path, windows))
        if progress is not None:
            progress(i + 1, len(entries))
    return out


@dataclass(frozen=True)
class Split:
    """One run's sequences, by role."""

    train: tuple[Labelled, ...]
    validation: tuple[Labelled, ...]
    test: tuple[Labelled, ...]


def splits(
    sequences: Iterable[Labelled],
    runs: int = 5,
    train: int = 6,
    validation: int = 4,
    test: int | None = None,
    seed: int = 0,
) -> list[Split]:
    """The seed's random runs: per activity, ``train`` + ``validation`` sequences to learn
    from and ``test`` others (default: as many) to test, equally from each subject.

    Raises
    ------
    ValueError
        The counts do not divide equally among the subjects, or an activity has too few
        sequences of a subject for them.
    """
    test = train + validation if test is None else test
    by_group: dict[tuple[str, str], list[Labelled]] = {}
    for sequence in sequences:
        by_group.setdefault((sequence.activity, sequence.subject), []).append(sequence)
    if not by_group:
        raise ValueError("no sequences to split")
    subjects = sorted({subject for _, subject in by_group})
    counts = {"train": train, "validation": validation, "test": test}
    for role, count in counts.items():
        if count < 0 or count % len(subjects):
            raise ValueError(
                f"{role} sequences ({count}) must divide equally among the {len(subjects)} subjects"
            )
    if train == 0:
        raise ValueError("a split needs training sequences")
    share = {role: count // len(subjects) for role, count in counts.items()}
    needed = sum(share.values())
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(runs):
        roles: dict[str, list[Labelled]] = {"train": [], "validation": [], "test": []}
        for key in sorted(by_group):
            group = by_group[key]
            if len(group) < needed:
                raise ValueError(
                    f"{key[0]} by {key[1]}: {len(group)} sequences, the split needs {needed}"
                )
            order = list(rng.permutation(len(group)))
            for role in ("validation", "train", "test"):
                roles[role] += [group[i] for i in order[: share[role]]]
                order = order[share[role] :]
        out.append(Split(tuple(roles["train"]), tuple(roles["validation"]), tuple(roles["test"])))
    return out


def frames(
    sequences: Iterable[Labelled], activities: tuple[str, ...], rest: bool = False
) -> tuple[Array, NDArray[np.int64]]:
    """The activity frames of the sequences: features (n, 119) and the column of each
    frame's activity in ``activities``; with ``rest``, also the idle frames, as -1 (no
    activity)."""
    X, y = [], []
    sequences = list(sequences)
    if not sequences:
        raise ValueError("no sequences to take frames from")
    for sequence in sequences:
        X.append(sequence.features[sequence.active])
        y.append(np.full(int(sequence.active.sum()), activities.index(sequence.activity)))
        if rest:
            X.append(sequence.features[sequence.resting])
            y.append(np.full(int(sequence.resting.sum()), -1))
    return np.concatenate(X), np.concatenate(y).astype(np.int64)
