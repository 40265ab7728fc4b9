"""Activity recognition: one network per activity over its selected features.

:class:`ActivityRecognizer` holds, for each activity, the features selected for it and
its :class:`~services.activity.network.FeedForwardNetwork` (seed §VIII: n activities, n
networks, so that adding an activity trains one network and leaves the others as they
are).  :func:`score` rates frames by the seed's rule (lines 6905–6925): a network *fires*
when its output exceeds 0.7; a frame is *correct* when only the right network fires,
*ambiguous* when it and another fire, *incorrect* when only others fire, *missed* when
none does.

:class:`ActivityCore` runs the recogniser on the bus's body models, one feature window
per person: every frame an ``ActivityState`` with every network's output, and an
``ActivityEvent`` when an activity begins (its network fired for :attr:`Hold.frames`
frames in a row) or ends (it stopped firing as long), with its gesture intent class
(seed Table I, lines 5131–5160) and its structural and functional groups (lines
5600–5800) from :data:`TAXONOMY`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from common.messages import Message
from common.messages.activity import ActivityEvent, ActivityState, Output
from common.messages.body import BodyModel, Part
from common.messages.truth import WorldObjects
from services.activity.features import FEATURES, BodyFrame, FeatureExtractor, Windows
from services.activity.network import WEIGHTS, FeedForwardNetwork, sigmoid, tanh

Array = NDArray[np.float64]

#: The seed's firing threshold (lines 6905–6915).
THRESHOLD = 0.7
#: Version of the model's array layout (see :meth:`ActivityRecognizer.to_arrays`).
MODEL_FORMAT = 1


@dataclass(frozen=True)
class Taxonomy:
    """Where an activity sits in the seed's classifications.

    Attributes
    ----------
    intent_class : int
        Class of gesture (seed Table I, lines 5131–5160): 1 manipulative or irrelevant,
        2 expressive side effect, 3 symbolic, 4 interactional, 5 deictic.
    structural : str
        The group of body parts that performs it (seed lines 5615–5645).
    functional : str
        What it is for (seed lines 5648–5760): manipulation, navigation or performative
        (the performative activities); commenting, commanding or social (interaction).
    """

    intent_class: int
    structural: str
    functional: str


#: The activities the system knows, mapped to the classes of gesture and the taxonomy.
TAXONOMY: Mapping[str, Taxonomy] = MappingProxyType(
    {
        "balance": Taxonomy(1, "whole_body_activity", "performative"),
        "bow": Taxonomy(4, "upper_body_activity", "social"),
        "call": Taxonomy(4, "arm_activity", "commanding"),
        "clap": Taxonomy(2, "arm_activity", "commenting"),
        "flap": Taxonomy(2, "arm_activity", "performative"),
        "handshake": Taxonomy(4, "arm_activity", "social"),
        "kick": Taxonomy(1, "leg_activity", "performative"),
        "manipulate": Taxonomy(1, "hand_object_activity", "manipulation"),
        "sit": Taxonomy(1, "whole_body_activity", "performative"),
        "walk": Taxonomy(1, "whole_body_activity", "navigation"),
        "wave": Taxonomy(4, "arm_activity", "social"),
        "point": Taxonomy(5, "arm_activity", "commenting"),
    }
)


#: The networks side by side: first-layer weights and biases, second-layer ones.
_Stacked = tuple[Array, Array, Array, Array]


@dataclass(frozen=True)
class Detector:
    """One activity's selected features (column indices into :data:`FEATURES`) and network."""

    features: tuple[int, ...]
    network: FeedForwardNetwork


class ActivityRecognizer:
    """The networks of every activity.

    Parameters
    ----------
    threshold : float
        Output over which a network fires (seed: 0.7).

    Attributes
    ----------
    detectors_ : dict of str to Detector
        In the order the activities were added.
    """

    def __init__(self, threshold: float = THRESHOLD) -> None:
        if not 0 < threshold < 1:
            raise ValueError(f"threshold must be in (0, 1), found {threshold}")
        self.threshold = threshold
        self.detectors_: dict[str, Detector] = {}
        self._stack: (
            tuple[tuple[tuple[str, int], ...], tuple[Array, Array, Array, Array]] | None
        ) = None

    @property
    def activities(self) -> tuple[str, ...]:
        return tuple(self.detectors_)

    def fit_activity(
        self,
        activity: str,
        X: ArrayLike,
        y: ArrayLike,
        *,
        features: Sequence[int] | None = None,
        validation: tuple[ArrayLike, ArrayLike] | None = None,
        random_state: int = 0,
    ) -> ActivityRecognizer:
        """Train (or retrain) the network of one activity; the others stay as they are.

        Parameters
        ----------
        X : array (n, 119)
            Feature vectors of training frames; ``y`` (n,) is 1 on the activity's frames.
        features : sequence of int, optional
            The columns the network reads (default: the 118 intrinsic features).
        validation : (X, y), optional
            Frames for stopping the training before it over-fits.
        """
        if not activity:
            raise ValueError("an activity needs a name")
        columns = tuple(range(118)) if features is None else tuple(int(f) for f in features)
        if not columns or min(columns) < 0 or max(columns) >= len(FEATURES):
            raise ValueError(f"features must be column indices 0…{len(FEATURES) - 1}")
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(FEATURES):
            raise ValueError(f"X must be (n, {len(FEATURES)}), found shape {X.shape}")
        held_out = None
        if validation is not None:
            held_out = (np.asarray(validation[0], dtype=float)[:, columns], validation[1])
        network = FeedForwardNetwork(random_state=random_state, threshold=self.threshold)
        network.fit(X[:, columns], y, validation=held_out)
        self.detectors_[activity] = Detector(columns, network)
        return self

    def outputs(self, X: ArrayLike) -> Array:
        """Every network's output for each frame: (n, activities) in [0, 1]."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != len(FEATURES):
            raise ValueError(f"X must be (n, {len(FEATURES)}), found shape {X.shape}")
        w1, b1, w2, b2 = self._stacked()
        hidden = tanh(X @ w1 + b1).reshape(len(X), *w2.shape)
        return sigmoid(np.einsum("nah,ah->na", hidden, w2) + b2)

    def _stacked(self) -> _Stacked:
        """All networks as one: their first layers side by side over the 119 features,
        each reading its own columns with its standardisation folded in.

        One product for all of them instead of a dozen small ones per network: the
        per-frame cost of the eleven is that of one.
        """
        key = tuple((a, id(d)) for a, d in self.detectors_.items())
        if self._stack is not None and self._stack[0] == key:
            return self._stack[1]
        hidden = max((d.network.hidden for d in self.detectors_.values()), default=1)
        count = len(self.detectors_)
        w1 = np.zeros((len(FEATURES), count * hidden))
        b1 = np.zeros(count * hidden)
        w2 = np.zeros((count, hidden))
        b2 = np.zeros(count)
        for i, detector in enumerate(self.detectors_.values()):
            net = detector.network
            h = net.w1_.shape[1]
            block = slice(i * hidden, i * hidden + h)
            scaled = net.w1_ / net.scale_[:, None]  # w1ᵀ (x − mean) / scale, folded
            np.add.at(w1[:, block], list(detector.features), scaled)
            b1[block] = net.b1_ - (net.mean_ / net.scale_) @ net.w1_
            w2[i, :h] = net.w2_
            b2[i] = net.b2_
        stack = (w1, b1, w2, b2)
        self._stack = (key, stack)
        return stack

    # -- as arrays, for a model file --

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """Every detector as named arrays, with what a reader checks compatibility by."""
        out: dict[str, NDArray[np.generic]] = {
            "format": np.array([MODEL_FORMAT]),
            "threshold": np.array([self.threshold]),
            "activities": np.array(self.activities, dtype=np.str_),
            "feature_names": np.array([f.name for f in FEATURES], dtype=np.str_),
        }
        for activity, detector in self.detectors_.items():
            out[f"{activity}/features"] = np.array(detector.features, dtype=np.int64)
            for name, array in detector.network.to_arrays().items():
                out[f"{activity}/{name}"] = array
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, NDArray[np.generic]]) -> ActivityRecognizer:
        """The recogniser of :meth:`to_arrays`' arrays.

        Raises
        ------
        ValueError
            The arrays are of another format, were trained on other features, or a
            detector is incomplete or inconsistent; the message says which.
        """
        for name in ("format", "threshold", "activities", "feature_names"):
            if name not in arrays:
                raise ValueError(f"not an activity model: no {name!r} array")
        stamp = np.asarray(arrays["format"]).ravel()
        found = int(stamp[0]) if stamp.size == 1 and stamp.dtype.kind in "iu" else None
        if found != MODEL_FORMAT:
            raise ValueError(f"activity model format {found}; this version reads {MODEL_FORMAT}")
        names = [str(n) for n in np.asarray(arrays["feature_names"])]
        ours = [f.name for f in FEATURES]
        if names != ours:
            first = next(
                (i for i, (a, b) in enumerate(zip(names, ours, strict=False)) if a != b),
                min(len(names), len(ours)),
            )
            raise ValueError(
                f"activity model trained on other features ({len(names)} features, first "
                f"difference at number {first + 1}); retrain it (make models)"
            )
        recognizer = cls(float(np.asarray(arrays["threshold"]).ravel()[0]))
        for activity in (str(a) for a in np.asarray(arrays["activities"])):
            keys = [f"{activity}/{name}" for name in ("features", *WEIGHTS)]
            missing = [key for key in keys if key not in arrays]
            if missing:
                raise ValueError(f"activity model: {activity} misses {', '.join(missing)}")
            columns = tuple(int(c) for c in np.asarray(arrays[f"{activity}/features"]))
            if not columns or min(columns) < 0 or max(columns) >= len(FEATURES):
                raise ValueError(f"activity model: {activity} reads unknown feature columns")
            try:
                network = FeedForwardNetwork.from_arrays(
                    {name: np.asarray(arrays[f"{activity}/{name}"]) for name in WEIGHTS}
                )
            except ValueError as error:
                raise ValueError(f"activity model: {activity}: {error}") from None
            if network.w1_.shape[0] != len(columns):
                raise ValueError(
                    f"activity model: {activity} reads {len(columns)} features but its "
                    f"network takes {network.w1_.shape[0]}"
                )
            recognizer.detectors_[activity] = Detector(columns, network)
        return recognizer


@dataclass(frozen=True)
class Scores:
    """How the frames of a test were rated (seed lines 6905–6925), as shares of them.

    ``false_alarms`` is ours: the share of the idle frames on which a network fired
    (None when the test had none); so is ``correct_by_activity``: for each column of the
    outputs (the recogniser's activities, in order), the share of that activity's frames
    rated correct (NaN for one the test has no frame of).
    """

    correct: float
    ambiguous: float
    incorrect: float
    missed: float
    frames: int
    false_alarms: float | None = None
    correct_by_activity: tuple[float, ...] = ()

    def as_percent(self) -> tuple[float, float, float, float]:
        return tuple(100 * v for v in (self.correct, self.ambiguous, self.incorrect, self.missed))  # type: ignore[return-value]


def rate_frames(
    outputs: ArrayLike, truth: ArrayLike, threshold: float = THRESHOLD
) -> NDArray[np.str_]:
    """Each frame's rating: ``correct``, ``ambiguous``, ``incorrect`` or ``missed``.

    Parameters
    ----------
    outputs : array (n, activities)
    truth : array (n,) of int
        The column of each frame's true activity.
    """
    fired = np.asarray(outputs, dtype=float) > threshold
    truth = np.asarray(truth, dtype=int)
    if fired.ndim != 2 or len(truth) != len(fired):
        raise ValueError(f"outputs must be (n, activities) with n = {len(truth)} frames")
    if len(truth) and (truth.min() < 0 or truth.max() >= fired.shape[1]):
        raise ValueError(f"truth must be column indices 0…{fired.shape[1] - 1}")
    right = fired[np.arange(len(truth)), truth]
    others = fired.sum(axis=1) - right
    return np.where(
        right, np.where(others > 0, "ambiguous", "correct"),
        np.where(others > 0, "incorrect", "missed"),
    )  # fmt: skip


def score(outputs: ArrayLike, truth: ArrayLike, threshold: float = THRESHOLD) -> Scores:
    """The shares of frames rated correct, ambiguous, incorrect and missed."""
    rating = rate_frames(outputs, truth, threshold)
    n = max(len(rating), 1)
    correct, ambiguous, incorrect, missed = (
        float(np.sum(rating == r)) / n for r in ("correct", "ambiguous", "incorrect", "missed")
    )
    truth = np.asarray(truth, dtype=int)
    by_activity = tuple(
        float(np.mean(rating[truth == j] == "correct")) if np.any(truth == j) else float("nan")
        for j in range(np.shape(outputs)[1])
    )
    return Scores(correct, ambiguous, incorrect, missed, len(rating), None, by_activity)


# -- online --------------------------------------------------------------------------

#: A hand this far (metres) from an object's surface, or closer, holds it.
HOLDING_DISTANCE = 0.05


def holds_object(model: BodyModel, objects: WorldObjects | None) -> bool:
    """The extrinsic feature "person holds object" (seed lines 6747–6755): a hand (the
    distal end of a lower arm) within :data:`HOLDING_DISTANCE` of an object, in the same
    frame."""
    if objects is None or objects.frame != model.frame or not objects.objects:
        return False
    parts: dict[str, Part] = {p.name: p for p in model.parts}
    hands = []
    for side in ("left", "right"):
        arm = parts[f"lower_arm_{side}"]
        pose = arm.pose.to_matrix()
        hands.append(pose[:3, 3] + arm.length * pose[:3, 2])
    for item in objects.objects:
        base = item.pose.to_matrix()
        centre = base[:3, 3] + 0.5 * item.height * base[:3, 2]
        reach = HOLDING_DISTANCE + max(item.radius, 0.5 * item.height)
        if any(np.linalg.norm(hand - centre) <= reach for hand in hands):
            return True
    return False


@dataclass(frozen=True)
class Hold:
    """How long a network must fire (or stay quiet) before an activity begins (ends).

    Attributes
    ----------
    frames : int
        Frames in a row, at least 1.
    """

    frames: int = 3

    def __post_init__(self) -> None:
        if self.frames < 1:
            raise ValueError(f"hold frames must be at least 1, found {self.frames}")


@dataclass
class _Activity:
    """What the events of one activity of one person depend on."""

    active: bool = False
    run: int = 0  # frames in a row on the other side of the threshold
    firing: list[float] = field(default_factory=list)  # the outputs of a run of firing
    total: float = 0.0  # sum and count of the outputs over threshold while active
    count: int = 0

    @property
    def confidence(self) -> float:
        """Mean output over the frames the activity's network fired while it lasted."""
        return self.total / self.count if self.count else 0.0


@dataclass
class _Person:
    extractor: FeatureExtractor
    activities: dict[str, _Activity]


class ActivityCore:
    """The recogniser on a stream of body models, one feature window per person.

    Parameters
    ----------
    recognizer : ActivityRecognizer
    windows : Windows, optional
    hold : Hold, optional
    """

    def __init__(
        self,
        recognizer: ActivityRecognizer,
        windows: Windows | None = None,
        hold: Hold | None = None,
    ) -> None:
        if not recognizer.activities:
            raise ValueError("the recogniser has no activity")
        self.recognizer = recognizer
        self.windows = windows or Windows()
        self.hold = hold or Hold()
        self._people: dict[int, _Person] = {}

    def update(self, model: BodyModel, holds_object: bool = False) -> list[Message]:
        """The ``ActivityState`` of the model's person and the events this frame makes.

        A lost model (only predicted) ends the person's activities and their window.

        Raises
        ------
        ValueError
            The model misses a part, is not finite or is not later than the person's
            last one; the person's window and activities stay as they were.
        """
        person = self._people.get(model.person)
        if person is None:
            person = _Person(
                FeatureExtractor(self.windows),
                {a: _Activity() for a in self.recognizer.activities},
            )
        if model.lost:
            person.extractor.reset()
            return self._end_all(person, model)
        features = person.extractor.update(BodyFrame.of(model), holds_object)
        self._people[model.person] = person
        outputs = self.recognizer.outputs(features)[0]
        events: list[Message] = []
        for activity, value in zip(self.recognizer.activities, outputs, strict=True):
            event = self._follow(person.activities[activity], activity, float(value), model)
            if event is not None:
                events.append(event)
        fired = outputs > self.recognizer.threshold
        state = ActivityState(
            stamp=model.stamp,
            person=model.person,
            recognised=self.recognizer.activities[int(np.argmax(np.where(fired, outputs, -1)))]
            if fired.any()
            else None,
            outputs=[
                Output(activity=a, value=round(float(v), 4), firing=bool(f))
                for a, v, f in zip(self.recognizer.activities, outputs, fired, strict=True)
            ],
        )
        return [state, *events]

    def forget(self, person: int) -> None:
        """Drop a person's window (they left)."""
        self._people.pop(person, None)

    def _follow(
        self, track: _Activity, activity: str, value: float, model: BodyModel
    ) -> ActivityEvent | None:
        firing = value > self.recognizer.threshold
        track.run = track.run + 1 if firing != track.active else 0
        if firing:
            track.total += value
            track.count += 1
            if not track.active:
                track.firing.append(value)
        elif not track.active:
            track.total, track.count = 0.0, 0
            track.firing.clear()
        if track.run < self.hold.frames:
            return None
        track.active, track.run = firing, 0
        if firing:  # it began: as sure as its first frames over the threshold
            confidence = float(np.mean(track.firing))
            track.firing.clear()
            return self._event(activity, "began", confidence, model)
        confidence = track.confidence
        track.total, track.count = 0.0, 0
        return self._event(activity, "ended", confidence, model)

    def _end_all(self, person: _Person, model: BodyModel) -> list[Message]:
        events: list[Message] = []
        for activity, track in person.activities.items():
            if track.active:
                events.append(self._event(activity, "ended", track.confidence, model))
            person.activities[activity] = _Activity()
        return events

    @staticmethod
    def _event(
        activity: str, phase: Literal["began", "ended"], confidence: float, model: BodyModel
    ) -> ActivityEvent:
        taxonomy = TAXONOMY.get(activity)
        return ActivityEvent(
            stamp=model.stamp,
            person=model.person,
            activity=activity,
            phase=phase,
            confidence=round(min(max(confidence, 0.0), 1.0), 4),
            intent_class=taxonomy.intent_class if taxonomy else None,
            structural=taxonomy.structural if taxonomy else None,
            functional=taxonomy.functional if taxonomy else None,
        )
