"""Condensation-based trajectory recognition of pointing gestures (seed lines 7420–7550).

Black and Jepson's CTR: a set of samples, each a hypothesis s = (model μ, phase φ,
amplitude α, rate ρ) that the hand's recent trajectory is model μ at phase φ, scaled by α
in amplitude and by ρ in time.  Each frame the samples move on (φ += ρ, with noise), are
weighted by how well the last ``window`` measurements fit the scaled model, and are
resampled.  A model is recognised when its end probability — the weight of its samples
past 90 % of its length — reaches ``threshold``.

As the seed says, a trajectory is the hand's speed Δr and its change of direction Δφ
per frame rather than its x and y velocities, so that a model does not depend on the
direction the gesture takes.

Pointing at known objects (seed eq. 1): a sample of a model with a context area (a circle
segment of radius c_r between the angles c_α and c_β around the pointing direction) binds
one of the objects inside it, at random when there are several, and keeps it; its weight
is multiplied by P_symb, how well its object fits the context area: 1.0 on the pointing
direction, falling to 0.6 at the area's edge, and 0.6 for no object (or one the area has
left).  With several objects in the area the one the hand points at most nearly wins;
a model none of whose samples holds an object is not weighed at all (the seed's case of a
previously unknown object).  On recognition
the object whose samples carry more than T_O = 30 % of the end probability is the one
pointed at.

The pointing direction in the image, where the context area opens, is the line from the
face through the hand.  The seed takes the direction of the approaching hand; in our
pointing gestures the arm is raised from the side, so the hand's motion runs across the
ray, while the eye–hand line is what pointing studies find people aim along.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


def _bell(frames: int) -> Vector:
    """A speed profile that starts and ends at rest: sin² over ``frames``."""
    return np.sin(np.linspace(0.0, np.pi, frames + 2)[1:-1]) ** 2


@dataclass(frozen=True)
class TrajectoryModel:
    """One gesture as a trajectory of speed and change of direction per frame.

    Attributes
    ----------
    name : str
    speed : ndarray
        Δr per frame at amplitude 1, pixels.
    turn : ndarray
        Δφ per frame, radians (compared only where the model moves).
    context : (float, float, float) or None
        c_r (pixels), c_α and c_β (radians) of the context area, for a gesture that
        refers to an object.
    """

    name: str
    speed: Vector
    turn: Vector
    context: tuple[float, float, float] | None = None

    @property
    def length(self) -> int:
        return len(self.speed)


#: The hand raised towards the target (a bell of speed, turning slightly as the arm
#: swings up) and held there: about half a second of approach and a third of a second
#: of hold at 15 frames per second, stretched or shortened by each sample's rate.
POINTING = TrajectoryModel(
    "pointing",
    speed=np.concatenate([_bell(8), np.zeros(5)]),
    turn=np.concatenate([np.full(8, 0.1), np.zeros(5)]),
    context=(140.0, np.radians(-30.0), np.radians(30.0)),
)
#: A hand swung to and fro, turning back every quarter second (waving).
WAVING = TrajectoryModel("waving", speed=np.ones(16), turn=np.tile([0.0, 0.0, 0.0, np.pi], 4))
#: A hand carried along without stopping (walking, reaching, putting down).
MOVING = TrajectoryModel("moving", speed=np.ones(16), turn=np.zeros(16))
#: A hand at rest.  With it the moving models need no amplitudes near zero, which would
#: explain a pointing hand's hold as well as the pointing model does.
RESTING = TrajectoryModel("resting", speed=np.zeros(16), turn=np.zeros(16))
MODELS = (POINTING, WAVING, MOVING, RESTING)


@dataclass(frozen=True)
class Recognition:
    """A recognised gesture: its model, end probability and the object pointed at."""

    model: str
    probability: float
    object: str | None = None
    object_probability: float = 0.0


class TrajectoryRecognizer:
    """CTR over the trajectory of one hand; :meth:`update` once per frame.

    Parameters
    ----------
    models : tuple of TrajectoryModel
    samples : int
        Size of the sample set.
    window : int
        Frames of trajectory each sample is compared with.
    threshold : float
        End probability at which a model is recognised.
    p_symb : (float, float)
        Context factor with and without a bound object (seed: 1.0 and 0.6).
    t_o : float
        Share of the end probability an object needs (seed: T_O = 30 %).
    seed : int
        Seed of the sample set's random generator.
    """

    def __init__(
        self,
        models: tuple[TrajectoryModel, ...] = MODELS,
        samples: int = 2000,
        window: int = 10,
        threshold: float = 0.35,
        p_symb: tuple[float, float] = (1.0, 0.6),
        t_o: float = 0.3,
        sigma: tuple[float, float] = (1.5, 0.8),
        seed: int = 0,
    ) -> None:
        self.models = models
        self.n = samples
        self.window = window
        self.threshold = threshold
        self.p_symb = p_symb
        self.t_o = t_o
        self.sigma = sigma
        self.rng = np.random.default_rng(seed)
        self.history: deque[tuple[float, float, float]] = deque(maxlen=window)
        self.model = np.zeros(samples, int)
        self.phase = np.zeros(samples)
        self.amplitude = np.ones(samples)
        self.rate = np.ones(samples)
        self.bound = np.full(samples, -1)
        self.weights = np.full(samples, 1.0 / samples)
        self.objects_: list[str] = []  # ids of the objects samples were bound to
        self._seed_samples(np.arange(samples))

    def _seed_samples(self, which: NDArray[np.int64]) -> None:
        """Fresh hypotheses: a random model near its start, random scales."""
        k = len(which)
        self.model[which] = self.rng.integers(0, len(self.models), k)
        self.phase[which] = self.rng.uniform(0.0, 3.0, k)
        self.amplitude[which] = np.exp(self.rng.uniform(np.log(1.5), np.log(12.0), k))
        self.rate[which] = self.rng.uniform(0.6, 1.6, k)
        self.bound[which] = -1

    def update(
        self,
        speed: float,
        turn: float,
        hand: tuple[float, float] | None = None,
        direction: float | None = None,
        objects: list[tuple[str, tuple[float, float]]] | None = None,
        frames: float = 1.0,
    ) -> Recognition | None:
        """One measurement: the hand's speed (pixels per model frame) and change of
        direction (radians) over the last ``frames`` model frames (more than one when
        the camera skipped images).

        ``hand``, ``direction`` (image angle, radians) and ``objects`` (id and image
        position of the known objects) feed the context area.  Returns the gesture when
        one is recognised by this measurement.
        """
        self.history.append((speed, turn, frames))
        # predict: move on at each sample's rate, scales drift
        self.phase += self.rate * frames + self.rng.normal(0.0, 0.1, self.n)
        self.amplitude = np.clip(
            self.amplitude * np.exp(self.rng.normal(0.0, 0.05, self.n)), 1.5, 12.0
        )
        self.rate = np.clip(self.rate + self.rng.normal(0.0, 0.03, self.n), 0.5, 2.0)
        lengths = np.array([m.length for m in self.models])[self.model]
        # a sample that ran past its model's end is at the end for this measurement (a
        # skipped image moves it two frames at once); it starts afresh after resampling
        self.phase = np.minimum(self.phase, lengths - 1e-6)
        likelihood = self._likelihood(lengths)
        fits = self._bind(hand, direction, objects or [])
        # P_symb favours the samples that hold an object over those of the same model that
        # hold none; a model none of whose samples holds one (no known object in reach:
        # the seed's case of an unknown object) is left as it is
        bound_models = np.unique(self.model[self.bound >= 0])
        fit = np.append(fits, self.p_symb[1])  # the last entry for the unbound (index -1)
        factor = fit[self.bound]
        weights = likelihood * np.where(np.isin(self.model, bound_models), factor, 1.0)
        total = float(weights.sum())
        self.weights = weights / total if total > 0 else np.full(self.n, 1.0 / self.n)
        ends = self.phase >= 0.9 * lengths
        recognised = self._recognised(ends)
        self._resample(frames)
        return recognised

    def _likelihood(self, lengths: Vector) -> Vector:
        """p(z | s): the last measurements against each sample's scaled model."""
        history = list(self.history)  # oldest first
        error = np.zeros(self.n)
        back = 0.0  # model frames between the newest measurement and this one
        for z_speed, z_turn, frames in reversed(history):
            at = self.phase - self.rate * back
            back += frames
            for index, model in enumerate(self.models):
                mine = self.model == index
                where = np.clip(at[mine], 0.0, model.length - 1)
                m_speed = np.interp(where, np.arange(model.length), model.speed)
                m_turn = np.interp(where, np.arange(model.length), model.turn)
                e_speed = (z_speed - self.amplitude[mine] * m_speed) / self.sigma[0]
                d_turn = np.angle(np.exp(1j * (z_turn - m_turn)))
                # a direction means something only where the hand moves
                moving = (m_speed > 0.2) & (z_speed > 1.0)
                e_turn = np.where(moving, d_turn / self.sigma[1], 0.0)
                error[mine] += e_speed**2 + e_turn**2
        return np.exp(-error / (2.0 * max(len(history), 1)))

    def _bind(
        self,
        hand: tuple[float, float] | None,
        direction: float | None,
        objects: list[tuple[str, tuple[float, float]]],
    ) -> NDArray[np.float64]:
        """Bind the samples of context models to an object in their context area; returns
        how well each known object fits the area now, by index into ``objects_``: P_symb
        falls from ``p_symb[0]`` on the pointing direction to ``p_symb[1]`` at the area's
        edge and outside it (the seed's "how good the bound object fits the expected
        spatial context")."""
        if hand is None or direction is None or not objects:
            return np.full(len(self.objects_), self.p_symb[1])
        fits: dict[str, float] = {}
        for index, model in enumerate(self.models):
            if model.context is None:
                continue
            radius, start, end = model.context
            inside = []
            for object_id, (u, v) in objects:
                du, dv = u - hand[0], v - hand[1]
                angle = float(np.angle(np.exp(1j * (np.arctan2(dv, du) - direction))))
                if np.hypot(du, dv) <= radius and start <= angle <= end:
                    inside.append(object_id)
                    edge = end if angle >= 0 else -start
                    share = abs(angle) / edge if edge > 0 else 0.0
                    fit = self.p_symb[0] - share * (self.p_symb[0] - self.p_symb[1])
                    fits[object_id] = max(fits.get(object_id, 0.0), fit)
            # only once the gesture is half done does the direction say where it goes
            free = np.flatnonzero(
                (self.model == index) & (self.bound < 0) & (self.phase >= model.length / 2)
            )
            if not inside or not len(free):
                continue
            for object_id in inside:
                if object_id not in self.objects_:
                    self.objects_.append(object_id)
            picks = self.rng.integers(0, len(inside), len(free))
            self.bound[free] = [self.objects_.index(inside[p]) for p in picks]
        for object_id in fits:
            if object_id not in self.objects_:
                self.objects_.append(object_id)
        return np.array([fits.get(o, self.p_symb[1]) for o in self.objects_])

    def _recognised(self, ends: NDArray[np.bool_]) -> Recognition | None:
        best: Recognition | None = None
        for index, model in enumerate(self.models):
            mine = ends & (self.model == index)
            p_end = float(self.weights[mine].sum())
            if p_end < self.threshold or (best and p_end <= best.probability):
                continue
            found, share = None, 0.0
            if model.context is not None and self.objects_:
                sums = np.bincount(
                    self.bound[mine & (self.bound >= 0)],
                    weights=self.weights[mine & (self.bound >= 0)],
                    minlength=len(self.objects_),
                )
                top = int(np.argmax(sums))
                if sums[top] > self.t_o * p_end:
                    found, share = self.objects_[top], float(sums[top] / p_end)
            best = Recognition(model.name, p_end, found, share)
        return best

    def _resample(self, frames: float) -> None:
        """Systematic resampling; a tenth of the set starts afresh each model frame."""
        positions = (self.rng.random() + np.arange(self.n)) / self.n
        picked = np.minimum(np.searchsorted(np.cumsum(self.weights), positions), self.n - 1)
        for name in ("model", "phase", "amplitude", "rate", "bound"):
            setattr(self, name, getattr(self, name)[picked].copy())
        lengths = np.array([m.length for m in self.models])[self.model]
        ended = np.flatnonzero(self.phase >= lengths - 1e-3)
        fresh = self.rng.choice(self.n, min(round(self.n * 0.1 * frames), self.n), replace=False)
        self._seed_samples(np.union1d(ended, fresh))
        self.weights = np.full(self.n, 1.0 / self.n)
