"""Body tracking: the VooDoo fit frame after frame, with start, loss and plausibility.

:class:`BodyTracker` follows filterpy's shape: :meth:`~BodyTracker.predict` moves the
model to where its parts' last motion takes it at the next stamp, and
:meth:`~BodyTracker.update` fits it to an :class:`Observation` (the point cloud and the
rays of the face and the hands in the tracker's frame) and returns an :class:`Estimate`.
A person is found in the first cloud (:mod:`services.fusion.initial`); a track whose
torso loses its support, or whose fit leaves a large residual, for several frames in a
row is lost, and the next frame looks for a person afresh.  Points that stay away from
the body (a chair beside the legs: :mod:`services.fusion.scene`) are left out of the fit.
A shin that shows few points (a sitting person's) hangs plumb below its knee unless the
fit or a fit from there finds it better (or, for a standing person's hidden shin, one
folded back, as in a kick's back-swing); an arm that lost its points (a walker's) is
fitted again from hanging.  Each estimate carries the plausibility checker's verdict.

:func:`observation_of` turns the documents (PointCloud, Face, Hand and their
CameraInfo) into an observation, :func:`body_message` an estimate into a BodyModel and
:func:`configured` a TrackerConfig into new :class:`Settings`: the quality parameters
that flow up (seed Fig. 1).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from common.body import PARTS, REPORTED_ANGLES, Matrix, transform
from common.messages.body import BodyModel, Joint, Part, Plausibility
from common.messages.config import TrackerConfig
from common.messages.geometry import Pose
from common.messages.perception import Face, Hand
from common.messages.sensors import CameraInfo, PointCloud
from services.fusion.icp import (
    Criteria,
    Cues,
    Fit,
    Granularity,
    Ray,
    closest_on_ray,
    distance_to_body,
    fit,
)
from services.fusion.initial import Detection, find_person, initial_model
from services.fusion.model import ArticulatedModel, rescaled
from services.fusion.plausibility import Check, Measurements, PlausibilityChecker
from services.fusion.scene import StillScene

Array = NDArray[np.float64]
FeatureKind = Literal["face", "hand"]


@dataclass(frozen=True)
class Weights:
    """Weights of the cues (seed §V: 3D points 1.0, face tracker 30, hand tracker 20)."""

    points: float = 1.0
    face: float = 30.0
    hand: float = 20.0


@dataclass(frozen=True)
class Settings:
    """Everything the tracker is tuned by.

    Attributes
    ----------
    criteria : Criteria
        The fit's settings.
    weights : Weights
    first_iterations : int
        Iterations of the first fit of a new person (from the key pose).
    prediction : float
        Share of a part's last motion carried into the next frame by :meth:`predict`
        (0: start where the last frame ended, as the seed; 1: constant velocity).  At
        0.5 a walker's swinging hand outran the fit's reach (``max_distance``); at 1 a
        clapping child's track was lost.
    lost_residual : float
        A fit whose residual is above this (metres) is a miss.
    lost_confidence : float
        A fit whose torso confidence is below this is a miss.
    lost_frames : int
        Misses in a row after which the track is lost.
    hand_gate : float
        What leaving a hand ray out costs (metres) when hands go to arms: a ray farther
        than this from both hands is not used (:meth:`BodyTracker._rays`).
    floor : float
        Points below this height (metres) are the floor, not the body: beside the feet
        they would pull the lower legs along the floor where the legs show few points.
    density : float
        Points per steradian of the depth sensor (fx · fy): how many points a fully
        visible part would get, for the confidence.
    unseen : float
        A limb whose confidence is below this (a few stray points, no ray) is unseen ...
    hang : float
        ... and turns this share of the way to hanging plumb each frame
        (:meth:`~services.fusion.model.ArticulatedModel.hang_unseen`).
    shin_refit_support : float
        A lower leg that matched fewer 3D points than this is not left where the fit put
        it: it hangs plumb below its knee, and is fitted again from there (it and its
        thigh move, the rest of the body is held); of the fit, the hanging shin and the
        refit, the one that leaves the cloud around the legs nearest the body is kept (the
        fit only with the still scene on).
    shin_folds : tuple of float
        Knee flexions (degrees) a standing person's hidden shin is also tried at, each
        as it is and refitted from there, when the sensor saw through at least
        ``hang_refuted`` of the shin's axis hanging: a kick's back-swing hides the foot
        behind the thigh, folded back beyond what hanging or the fit's step reaches.  A
        shin is hidden when it matched fewer points than ``shin_fold_support``; a person
        stands while the hips are above ``standing`` of the legs' length.  A walker near
        the sensor has the feet below its view: nothing refutes hanging there, and folds
        offered all the same took the shin up behind the knee for ten frames.  Offered to
        half-seen shins too (under 60 points), folds took the chair's points behind a
        person about to sit down, and shins of a clapper whose legs were poorly tracked
        anyway.
    shin_fold_support : float
        See ``shin_folds``.
    standing : float
        See ``shin_folds``.
    hang_refuted : float
        See ``shin_folds``.
    seen_through : float
        What a candidate for a hidden shin pays (metres) in that comparison for each share
        of its axis the sensor saw through (a point measured beyond it on its line of
        sight, :class:`SightLines`): where the thigh hides the shin, that is what tells; a
        half-seen shin's own points judge better (a sitting-down shin's fit lost to it).
    near_cap : float
        How far off (metres) a point counts at most in that comparison and in the arms'
        (below, whose reach it also widens): a point of the wall or the chair counts as
        much against either fit, and a chair point under a shin folded onto it gains that
        fit at most this much.
    arm_refit_support : float
        A lower arm that matched fewer 3D points than this (1: none) has lost them: the arm is
        fitted again from hanging (it alone moves), and the refit is kept when it leaves
        the cloud within the arm's reach of the shoulder nearer the body than the fit.
    still_frames : int
        A voxel around the body that has held points in this many frames, none of them
        nearer than ``still_margin`` to the fitted body since one was, is the still scene's
        (a chair beside the legs), and its points are left out of the fit
        (:class:`~.scene.StillScene`); 0: nothing is left out.  At 5 and 10 the chair's
        parts that a person sitting down uncovers were still counting when the shins took
        them.
    still_margin : float
        See ``still_frames`` (metres).
    still_voxel : float
        The still scene's voxel edge (metres).
    """

    criteria: Criteria = field(default_factory=Criteria)
    weights: Weights = field(default_factory=Weights)
    first_iterations: int = 40
    prediction: float = 0.7
    lost_residual: float = 0.06
    lost_confidence: float = 0.15
    lost_frames: int = 5
    hand_gate: float = 0.5
    floor: float = 0.04
    density: float = 182.0**2
    unseen: float = 0.3
    hang: float = 0.3
    shin_refit_support: float = 130.0
    shin_folds: tuple[float, ...] = (60.0, 110.0)
    shin_fold_support: float = 20.0
    standing: float = 0.8
    hang_refuted: float = 0.5
    seen_through: float = 0.04
    near_cap: float = 0.04
    arm_refit_support: float = 1.0
    still_frames: int = 3
    still_margin: float = 0.04
    still_voxel: float = 0.03


@dataclass(frozen=True)
class Feature:
    """A face or a hand seen in an image, as the ray from the camera through it."""

    kind: FeatureKind
    origin: Array
    direction: Array


@dataclass(frozen=True)
class Observation:
    """One frame's measurements in the tracker's frame (z up from the floor).

    ``viewpoint`` is the depth sensor's position (people are taken to face it when
    found; the confidence counts on its point density).
    """

    stamp: float
    points: Array
    viewpoint: Array
    features: tuple[Feature, ...] = ()


class SightLines:
    """What the depth sensor saw through: the line of sight to each measured point is
    empty up to the point, so a spot with a point measured beyond it is not solid.

    Parameters
    ----------
    points : ndarray (n, 3)
        The frame's points, all of them (the floor's and the wall's behind a limb are the
        ones that tell).
    viewpoint : ndarray (3,)
        The sensor's position.
    width : float
        How near (radians) a point's sight line passes a spot to count for it: 0.5°, a
        pixel and a half of the simulated sensor.
    beyond : float
        How far (metres) beyond a spot a point must be: more than a limb's thickness, so
        that the limb's own far side does not count.
    """

    def __init__(
        self,
        points: Array,
        viewpoint: Array,
        width: float = np.radians(0.5),
        beyond: float = 0.08,
    ) -> None:
        self.viewpoint = np.asarray(viewpoint, dtype=float)
        self.points = points
        self.min_cos = float(np.cos(width))
        self.beyond = beyond

    @functools.cached_property
    def _lines(self) -> tuple[Array, Array]:
        """Each point's range and unit direction from the viewpoint: made on the first
        question, as most frames ask none (no shin hidden)."""
        rays = np.asarray(self.points, dtype=float).reshape(-1, 3) - self.viewpoint
        ranges = np.linalg.norm(rays, axis=1)
        return ranges, rays / np.maximum(ranges, 1e-9)[:, None]

    def share_seen_through(self, spots: Array) -> float:
        """Share of ``spots`` (m, 3) with a point measured beyond them on their sight line."""
        rays = np.asarray(spots, dtype=float).reshape(-1, 3) - self.viewpoint
        ranges = np.linalg.norm(rays, axis=1)
        measured, directions = self._lines
        if not len(ranges) or not len(measured):
            return 0.0
        near = directions @ (rays / np.maximum(ranges, 1e-9)[:, None]).T > self.min_cos
        behind = measured[:, None] > ranges[None, :] + self.beyond
        return float(np.mean(np.any(near & behind, axis=0)))


@dataclass(frozen=True)
class Estimate:
    """The body after one frame's fit.

    Attributes
    ----------
    stamp : float
    person : int
        Track id; a new person (after a loss) gets a new one.
    model : ArticulatedModel
        A copy of the fitted model: parts, poses, links.
    angles : dict of str to ndarray (3,)
    confidence : dict of str to float
        Per part, in [0, 1]: its measured weight over the points a fully seen part gets.
    support : dict of str to float
        3D points that matched each part.
    iterations : int
        The fit's iterations.
    refits : tuple of int
        The iterations of each poorly seen limb's refit this frame, after the fit
        (:meth:`BodyTracker._refit_hidden_limbs`).
    residual : float
    lost : bool
        The track is lost with this frame (too many misses in a row): the next frame
        looks for a person afresh.
    check : Check
        The plausibility checker's verdict.
    """

    stamp: float
    person: int
    model: ArticulatedModel
    angles: dict[str, Array]
    confidence: dict[str, float]
    support: dict[str, float]
    iterations: int
    refits: tuple[int, ...]
    residual: float
    lost: bool
    check: Check


class BodyTracker:
    """Tracks one person's body (seed: VooDoo, §IV).

    Attributes
    ----------
    model_ : ArticulatedModel or None
        The current model; None before a person is found and after a loss.
    person_ : int
        Id of the current (or last) track.
    found_ : Detection or None
        How the current person was found (their measured head and shoulders).
    """

    def __init__(
        self, settings: Settings | None = None, checker: PlausibilityChecker | None = None
    ) -> None:
        self.settings = settings or Settings()
        self.checker = checker or PlausibilityChecker()
        self.model_: ArticulatedModel | None = None
        self.person_ = 0
        self.found_: Detection | None = None
        self._last: tuple[float, dict[str, Matrix]] | None = None
        self._before: tuple[float, dict[str, Matrix]] | None = None
        self._misses = 0
        self._scene: StillScene | None = None

    # -- the track --

    def begin(self, model: ArticulatedModel, found: Detection | None = None) -> None:
        """Track a person from ``model`` (a new track id)."""
        self.model_ = model
        self.found_ = found
        self.person_ += 1
        self._last = self._before = None
        self._misses = 0
        s = self.settings
        self._scene = (  # a new person: what stayed away from the last one may be this one
            StillScene(s.still_voxel, s.still_frames, s.still_margin) if s.still_frames else None
        )

    def predict(self, stamp: float) -> None:
        """Move each part on by ``prediction`` of its motion over the last frame."""
        if self.model_ is None or self._last is None or self._before is None:
            return
        (t1, now), (t0, before) = self._last, self._before
        if t1 <= t0 or stamp <= t1:
            return
        share = self.settings.prediction * (stamp - t1) / (t1 - t0)
        for name, pose in now.items():
            if name in before and name in self.model_.poses:
                self.model_.poses[name] = _extrapolate(before[name], pose, share)

    def update(self, observation: Observation) -> Estimate | None:
        """Fit the observation; None while there is nobody to track."""
        s = self.settings
        first = False
        if self.model_ is None:
            found = find_person(observation.points, observation.viewpoint)
            if found is None:
                return None
            start, _ = initial_model(found, self.checker)
            self.begin(start, found)
            first = True
        model = self.model_
        assert model is not None
        criteria = s.criteria
        if first:
            criteria = dataclasses.replace(criteria, max_iterations=s.first_iterations)
        points = observation.points
        points = points[points[:, 2] > s.floor]
        cues = Cues(
            points=points if self._scene is None else points[~self._scene.mask(points)],
            rays=self._rays(model, observation.features),
            point_weight=s.weights.points,
        )
        sight = SightLines(observation.points, observation.viewpoint)
        result, refits = self._refit_hidden_limbs(
            model, cues, criteria, fit(model, cues, criteria), sight
        )
        model.poses.update(result.poses)
        model.settle_twists()
        confidence = self._confidence(model, result.weight, observation.viewpoint)
        model.hang_unseen({p for p, c in confidence.items() if c < s.unseen}, s.hang)
        miss = (
            not np.isfinite(result.residual)
            or result.residual > s.lost_residual
            or confidence.get("torso", 0.0) < s.lost_confidence
        )
        self._misses = self._misses + 1 if miss else 0
        lost = self._misses >= s.lost_frames
        angles = model.posture().angles
        check = self.checker.check(self.measure(model, angles))
        if model.bend_hinges_into_range():  # the verdict stays that of the fit as it was
            angles = model.posture().angles
        self._count_still(model, points)
        poses = {k: v.copy() for k, v in model.poses.items()}
        self._before, self._last = self._last, (observation.stamp, poses)
        estimate = Estimate(
            stamp=observation.stamp,
            person=self.person_,
            model=model.copy(),
            angles=angles,
            confidence=confidence,
            support=result.support,
            iterations=result.iterations,
            refits=refits,
            residual=result.residual,
            lost=lost,
            check=check,
        )
        if lost:
            self.model_ = None
        return estimate

    def _refit_hidden_limbs(
        self,
        model: ArticulatedModel,
        cues: Cues,
        criteria: Criteria,
        result: Fit,
        sight: SightLines,
    ) -> tuple[Fit, tuple[int, ...]]:
        """``result`` with each poorly seen limb fitted again from hanging plumb, that limb
        alone moving and the rest of the body held; and the iterations of each refit.

        Shins: a sitting person's shins, below the knees and half hidden by the thighs, show
        few points; the fit alone folded a shin up under the thigh (the knee at its 150 deg
        limit, the person's at 90) and, carried on frame after frame, it never came back:
        the points of the true shin lay outside every part's box.  Hanging is where such a
        shin most likely is (as for an unseen limb, ``hang``), and from there a fit finds a
        shin that is seen after all.  Of the hanging shin, its refit and the fit as it was,
        the one that leaves the points below the hips (the torso's base + 10 cm) nearer the
        body is kept: a balancing person's lifted shin, as poorly seen, is truly where the
        fit put it.  The fit is a candidate only while the still scene is left out of the
        points: a shin folded under the seat covers the chair's points (and the thigh's)
        better than the true one does (tried: the sitting knees stayed folded), and a
        shin's own support cannot tell either.  A hidden shin (``shin_fold_support``)
        leaves few points to judge its candidates, so the sensor's sight lines join the
        comparison: a candidate shin in front of points measured behind it is not there.
        In a kick's back-swing the thigh hides the shin folded back behind the knee,
        which neither hanging nor the fit reaches, so a hidden shin is also tried folded
        (``shin_folds``), but only where the sensor saw through it hanging (feet below the
        sensor's view refute nothing) and only while the person stands (a shin folded
        under the seat is what the rule was made to refuse).

        Arms: a lower arm that matched no point has lost them.  A walker's arm that the
        prediction carried past the turn of its swing lay beyond ``max_distance`` of its
        points, the torso took those of the upper arm, and the hand ray held the hand on the
        ray at any depth (60 cm behind the body).  From hanging, a fit finds the arm again;
        it is kept when it leaves the points within the arm's reach of the shoulder nearer
        the body than the fit does (an arm truly hidden behind the body gains nothing).
        """
        s = self.settings
        best, refits = result, []
        points = cues.points
        # the refits hold the torso: the points below the hips are those of the first fit
        hips = result.poses["torso"][2, 3]
        legs = points[points[:, 2] < hips + 0.1]
        for shin in ("lower_leg_left", "lower_leg_right"):
            if shin not in model.parts or best.support.get(shin, 0.0) >= s.shin_refit_support:
                continue
            if not len(legs):
                break
            thigh = shin.replace("lower", "upper")
            limb = {thigh, shin}
            length = model.parts[thigh].length + model.parts[shin].length
            hanging = _posed(model, best)
            hanging.hang_unseen({shin}, 1.0)
            starts = [hanging]
            standing = hips > s.standing * length
            hidden = best.support.get(shin, 0.0) < s.shin_fold_support
            folds = s.shin_folds if standing and hidden else ()
            seen = sight.share_seen_through  # asked of a hidden shin only: most frames ask none
            if folds and seen(_axis(model, hanging.poses, shin)) < s.hang_refuted:
                folds = ()  # nothing refutes it hanging (a shin below the sensor's view)
            for flexion in folds:
                folded = _posed(model, best)
                folded.bend(shin, np.radians(flexion))
                starts.append(folded)
            candidates = []
            for start in starts:
                refit = self._refit(start, cues, criteria, limb)
                refits.append(refit.iterations)
                candidates += [_with_parts_of(best, refit, limb), _as_fit(best, start)]
            if self._scene is not None:  # the chair's points are out
                candidates.append(best)
            cost = [self._off_body(model, c, legs) for c in candidates]
            if hidden:  # few points judge its candidates: the sight lines join them
                cost = [
                    off + s.seen_through * seen(_axis(model, c.poses, shin))
                    for off, c in zip(cost, candidates, strict=True)
                ]
            best = candidates[int(np.argmin(cost))]
        for forearm in ("lower_arm_left", "lower_arm_right"):
            if forearm not in model.parts or best.support.get(forearm, 0.0) >= s.arm_refit_support:
                continue
            upper = forearm.replace("lower", "upper")
            arm = {upper, forearm}
            start = _posed(model, best)
            start.hang_unseen(arm, 1.0)
            refit = self._refit(start, cues, criteria, arm)
            refits.append(refit.iterations)
            shoulder = best.poses[upper][:3, 3]  # a limb runs along its z axis from its joint
            reach = model.parts[upper].length + model.parts[forearm].length + s.near_cap
            around = points[np.linalg.norm(points - shoulder, axis=1) < reach]
            if len(around) and (
                self._off_body(model, refit, around) < self._off_body(model, best, around)
            ):
                best = _with_parts_of(best, refit, arm)
        return best, tuple(refits)

    @staticmethod
    def _refit(start: ArticulatedModel, cues: Cues, criteria: Criteria, moving: set[str]) -> Fit:
        """The fit from ``start`` of the parts ``moving`` alone: a refit of the whole body
        would move the other limbs too, by points that cannot judge them."""
        still: dict[str, Granularity] = {n: "off" for n in start.parts if n not in moving}
        only = dataclasses.replace(criteria, granularity={**criteria.granularity, **still})
        return fit(start, cues, only)

    def _count_still(self, model: ArticulatedModel, points: Array) -> None:
        """Count the frame's points, those left out included, into the still scene."""
        if self._scene is None:
            return
        c = self.settings.criteria
        box = _around(model, c.body_margin + c.limb_margin + c.max_distance)  # the fit's reach
        margin = self._scene.margin
        self._scene.update(
            points, box, lambda near: distance_to_body(model, model.poses, near, margin)
        )

    def _off_body(self, model: ArticulatedModel, fitted: Fit, points: Array) -> float:
        """Mean distance of ``points`` from the fitted body, each capped at ``near_cap``."""
        return float(distance_to_body(model, fitted.poses, points, self.settings.near_cap).mean())

    # -- what the fit reads and reports --

    def _rays(self, model: ArticulatedModel, features: Sequence[Feature]) -> tuple[Ray, ...]:
        """The face ray to the head, each hand ray to a lower arm's hand.

        Hands go to arms one to one, by the assignment of least total cost: a pair costs
        how far the ray passes from the arm's hand, and twice as far as it passes on the
        other side of the body's midplane from the arm's shoulder; a ray left out costs the
        gate (someone else's hand, a false detection: a ray farther than the gate from both
        hands is always left out).  The best pair first would hand two hands that met in
        front of the body (a clap, a far person's thin arms drawn into the torso's points)
        each other's rays as soon as one model hand passed nearer the other's ray, and the
        swap would hold from then on; the least total keeps the hands' order across the
        rays, as hands that meet do not pass through each other.
        """
        w = self.settings.weights
        shape = model.shape
        rays: list[Ray] = []
        head = np.array([0.0, 0.0, 0.6 * shape.parts["head"].length])
        hand_at: dict[str, Array] = {
            part: np.array([0.0, 0.0, model.parts[part].length - 0.55 * shape.hand_length])
            for part in ("lower_arm_left", "lower_arm_right")
            if part in model.parts
        }
        faces = [f for f in features if f.kind == "face"]
        if faces and "head" in model.parts:
            centre = _world(model, "head", head)
            nearest = min(faces, key=lambda f: _off_ray(f, centre))
            rays.append(Ray("head", head, nearest.origin, nearest.direction, w.face))
        torso = model.poses["torso"]

        def across(point: Array) -> float:  # signed distance from the midplane
            return float((point - torso[:3, 3]) @ torso[:3, 0])

        # each arm's hand in the world, and the side of the midplane its shoulder is on
        arm_ends = {
            part: (
                _world(model, part, hand_at[part]),
                np.sign(across(_world(model, part.replace("lower", "upper"), np.zeros(3)))),
            )
            for part in hand_at
        }

        def cost(feature: Feature, part: str) -> float:
            hand, side = arm_ends[part]
            seen = closest_on_ray(feature.origin, feature.direction, hand)
            wrong_side = max(-side * across(seen), 0.0)
            return float(np.linalg.norm(seen - hand)) + 2 * wrong_side

        hands = [f for f in features if f.kind == "hand"]
        arms = list(hand_at)
        if not hands or not arms:
            return tuple(rays)
        # one column per arm, then one per ray for leaving a ray out
        costs = np.full((len(hands), len(arms) + len(hands)), self.settings.hand_gate)
        costs[:, : len(arms)] = [[cost(f, part) for part in arms] for f in hands]
        for k, column in zip(*linear_sum_assignment(costs), strict=True):
            if column < len(arms):
                f = hands[k]
                rays.append(Ray(arms[column], hand_at[arms[column]], f.origin, f.direction, w.hand))
        return tuple(rays)

    def _confidence(
        self, model: ArticulatedModel, weight: Mapping[str, float], viewpoint: Array
    ) -> dict[str, float]:
        """Each part's measured weight over the points a fully seen part would get."""
        out = {}
        for name, cylinder in model.parts.items():
            centre = _world(model, name, np.array([0.0, 0.0, cylinder.length / 2]))
            distance = max(float(np.linalg.norm(centre - viewpoint)), 0.3)
            width = cylinder.major_top + cylinder.major_bottom  # mean diameter, seen side-on
            expected = cylinder.length * width * self.settings.density / distance**2
            out[name] = float(min(weight.get(name, 0.0) / max(expected, 1.0), 1.0))
        return out

    def measure(
        self, model: ArticulatedModel, angles: Mapping[str, Array] | None = None
    ) -> Measurements:
        """What the plausibility checker reads: the fit's limb lengths and joint angles.

        A limb's length runs between its joints as fitted (each joint where the bands'
        two ends meet, half way); the stature is the model's, the head and shoulders as
        measured when the person was found (or the model's).  ``angles``: the model's
        joint angles when already worked out.
        """
        shape = model.shape
        centre = {}
        for link in model.human_links():
            on_parent = _world(model, link.parent, link.parent_points.mean(axis=0))
            on_child = _world(model, link.child, link.child_points.mean(axis=0))
            centre[link.name] = (on_parent + on_child) / 2
        segments = {}
        for side in ("left", "right"):
            pairs = {
                f"upper_arm_{side}": (f"shoulder_{side}", f"elbow_{side}"),
                f"upper_leg_{side}": (f"hip_{side}", f"knee_{side}"),
            }
            for segment, (a, b) in pairs.items():
                if a in centre and b in centre:
                    segments[segment] = float(np.linalg.norm(centre[a] - centre[b]))
        if all(j in centre for j in ("hip_left", "hip_right", "neck")):
            hips = (centre["hip_left"] + centre["hip_right"]) / 2
            segments["torso"] = float(np.linalg.norm(centre["neck"] - hips))
        found = self.found_
        return Measurements(
            stature=shape.stature,
            head=found.head if found else shape.parts["head"].length,
            shoulder_width=found.shoulder_width if found else shape.shoulder_width,
            segments=segments,
            angles=model.posture().angles if angles is None else angles,
        )

    # -- the model from above (TrackerConfig) --

    def resize(self, stature: float) -> None:
        """Scale the current model to a person of ``stature`` metres (seed §IV).

        Raises ValueError when nobody is tracked or the stature is outside the person's
        age class.
        """
        if self.model_ is None:
            raise ValueError(f"stature {stature} m: no person is tracked to give it to")
        self.model_.reshape(rescaled(self.model_.shape, stature))


def _world(model: ArticulatedModel, part: str, local: Array) -> Array:
    pose = model.poses[part]
    return pose[:3, :3] @ local + pose[:3, 3]


def _around(model: ArticulatedModel, margin: float) -> tuple[Array, Array]:
    """Lower and upper corner of the box around every part grown by ``margin``."""
    ends = [
        pose[:3, 3] + end * pose[:3, 2]  # a part runs along its z axis from its joint
        for name, pose in model.poses.items()
        for end in (0.0, model.parts[name].length)
    ]
    grow = margin + max(max(c.major_top, c.major_bottom) for c in model.parts.values())
    return np.min(ends, axis=0) - grow, np.max(ends, axis=0) + grow


def _off_ray(feature: Feature, point: Array) -> float:
    """Distance of ``point`` from the feature's ray."""
    on_ray = closest_on_ray(feature.origin, feature.direction, point)
    return float(np.linalg.norm(point - on_ray))


def _extrapolate(before: Matrix, now: Matrix, share: float) -> Matrix:
    """``now`` moved on by ``share`` of the motion from ``before`` (angle and translation)."""
    step = now @ np.linalg.inv(before)
    vector, _ = cv2.Rodrigues(step[:3, :3])
    rotation, _ = cv2.Rodrigues(vector * share)
    # the part's origin carries on along its own path, its frame turns on by the share
    moved = transform(rotation @ now[:3, :3], now[:3, 3] + share * (now[:3, 3] - before[:3, 3]))
    return moved


# -- documents ----------------------------------------------------------------------------


def _posed(model: ArticulatedModel, best: Fit) -> ArticulatedModel:
    """A copy of ``model`` in ``best``'s poses (a start to change and refit from)."""
    posed = model.copy()
    posed.poses.update({name: pose.copy() for name, pose in best.poses.items()})
    return posed


def _as_fit(best: Fit, start: ArticulatedModel) -> Fit:
    """``best`` with ``start``'s poses (a start taken as it is)."""
    return dataclasses.replace(best, poses=dict(start.poses))


def _axis(model: ArticulatedModel, poses: Mapping[str, Matrix], part: str, n: int = 8) -> Array:
    """``n`` points evenly along ``part``'s axis (a part runs along its z axis from its joint)."""
    pose = poses[part]
    steps = (np.arange(n) + 0.5) / n * model.parts[part].length
    return pose[:3, 3] + steps[:, None] * pose[:3, 2]


def _with_parts_of(best: Fit, refit: Fit, parts: set[str]) -> Fit:
    """``refit``'s poses, with its support and weight for ``parts``: the parts it held
    still have no measures in it, and theirs stay ``best``'s."""
    support, weight = dict(best.support), dict(best.weight)
    for name in parts:
        support[name], weight[name] = refit.support[name], refit.weight[name]
    return dataclasses.replace(best, poses=refit.poses, support=support, weight=weight)


def observation_of(
    cloud: PointCloud,
    tof: CameraInfo,
    faces: Face | None = None,
    hands: Hand | None = None,
    camera: CameraInfo | None = None,
) -> Observation:
    """The observation of a cloud (and the face and hand features of the same instant).

    The cloud's points (the sensor's optical frame) go to the tracker's frame by the
    pose in its CameraInfo; each face and hand becomes the ray from the camera through
    its pixel.  Raises ValueError naming what is wrong: an empty cloud, points that are
    not finite, a calibration that does not fit.
    """
    points = cloud.points.to_numpy()
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"point cloud: expected (n, 3) points, got shape {points.shape}")
    if len(points) == 0:
        raise ValueError("point cloud: no points")
    if not np.all(np.isfinite(points)):
        raise ValueError("point cloud: points that are not finite (NaN or inf)")
    if tof.pose is None:
        raise ValueError("point cloud: its CameraInfo has no pose (where is the sensor?)")
    pose = tof.pose.to_matrix()
    world = points.astype(float) @ pose[:3, :3].T + pose[:3, 3]
    features: list[Feature] = []
    if camera is not None:
        features += [
            _feature("face", camera, f.box.u + f.box.width / 2, f.box.v + f.box.height / 2)
            for f in (faces.faces if faces else [])
        ]
        features += [
            _feature("hand", camera, h.centre.u, h.centre.v) for h in (hands.hands if hands else [])
        ]
    return Observation(cloud.stamp, world, pose[:3, 3].copy(), tuple(features))


def _feature(kind: FeatureKind, camera: CameraInfo, u: float, v: float) -> Feature:
    try:
        return Feature(kind, *camera.ray(u, v))
    except ValueError as error:
        raise ValueError(f"{kind}: {error}") from None


def body_message(estimate: Estimate, frame: str = "world") -> BodyModel:
    """The BodyModel document of an estimate (the ten human parts)."""
    model = estimate.model
    parts = []
    for name, cylinder in model.parts.items():
        if name not in PARTS:
            continue  # an attached object: not a part of the document
        parts.append(
            Part(
                name=name,
                confidence=round(estimate.confidence.get(name, 0.0), 4),
                support=round(estimate.support.get(name, 0.0)),
                length=cylinder.length,
                radius_top=cylinder.major_top,
                radius_bottom=cylinder.major_bottom,
                minor_top=cylinder.minor_top,
                minor_bottom=cylinder.minor_bottom,
                pose=Pose.from_matrix(model.poses[name]),
            )
        )
    joints = [
        Joint(
            name=link.name,
            kind=link.kind,
            angles=tuple(
                float(a) for a in estimate.angles[link.name][: REPORTED_ANGLES[link.kind]]
            ),
        )
        for link in model.human_links()
    ]
    check = estimate.check
    return BodyModel(
        stamp=estimate.stamp,
        frame=frame,
        person=estimate.person,
        iterations=estimate.iterations,
        residual=float(estimate.residual) if np.isfinite(estimate.residual) else 0.0,
        lost=estimate.lost,
        height=model.shape.stature,
        parts=parts,
        joints=joints,
        plausibility=Plausibility(
            verdict=check.verdict,
            age_class=check.age_class or "unknown",
            failed_rule=check.failed_rule,
        ),
    )


def configured(settings: Settings, config: TrackerConfig) -> Settings:
    """``settings`` with what ``config`` sets; what it leaves out stays."""
    c = settings.criteria
    granularity = dict(c.granularity)
    part_weight = dict(c.part_weight)
    for part in config.parts:
        granularity[part.name] = part.granularity
        if part.weight is not None:
            part_weight[part.name] = part.weight
    criteria = dataclasses.replace(
        c,
        max_iterations=config.max_iterations or c.max_iterations,
        min_change=c.min_change if config.min_change is None else config.min_change,
        artificial_ratio=c.artificial_ratio
        if config.artificial_ratio is None
        else config.artificial_ratio,
        granularity=granularity,
        part_weight=part_weight,
    )
    w = settings.weights
    weights = Weights(
        points=w.points if config.weight_3d is None else config.weight_3d,
        face=w.face if config.weight_face is None else config.weight_face,
        hand=w.hand if config.weight_hand is None else config.weight_hand,
    )
    return dataclasses.replace(settings, criteria=criteria, weights=weights)
