"""VooDoo: an ICP over the articulated model that fuses 3D points and 2D rays (seed §IV-B).

:func:`fit` is shaped like Open3D's ``registration_icp``: the model, the cues and the
:class:`Criteria` go in, a :class:`Fit` comes out.  One iteration runs the seed's steps:

1. keep the free 3D points inside the model's bounding box, enlarged (``body_margin``),
   and join the points already known to be on the body;
2. give each point to the parts whose enlarged boxes (``limb_margin``) hold it, a point
   in several boxes by the ``overlap`` policy (shared, exclusive, or shared only between
   adjacent parts), and join the points already known to be on one part;
3. downsample each part's points by ``sampling``, keeping between ``min_points`` and
   ``max_points``;
4. pair each point with its closest point on the part's degenerate cylinder, dropping
   pairs farther apart than ``max_distance``, and join the 3D point-to-point relations;
5. pair each ray (a 2D feature and the camera centre) with the part's reference point:
   the ray's closest point to it;
6. add the joints' elastic bands as artificial pairs, their weight scaled so that it
   stays ``artificial_ratio`` times the part's measured weight (seed §V-B, r in 0.4–0.7);
7. fit each part rigidly to its weighted pairs (least squares, SVD).

The iteration stops when no part moved more than ``min_change`` or after
``max_iterations``.  Steps 1 and 3 cut the cloud once per frame, before the iterations
(the points the model can reach, each part's thinned share of them); steps 1, 2 and 4–7
run every iteration on what is left.  The loops over point pairs are compiled
(:mod:`services.fusion.kernels`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from common.body import Cylinder, Matrix
from services.fusion import kernels
from services.fusion.model import ArticulatedModel

Array = NDArray[np.float64]
Overlap = Literal["shared", "exclusive", "adjacent"]
Granularity = Literal["off", "coarse", "fine"]


# -- inputs -------------------------------------------------------------------------------


def _points(value: object, what: str) -> Array:
    points = np.asarray(value, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{what}: expected an (n, 3) array of points, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(points), axis=1)))
        raise ValueError(f"{what}: {bad} of {len(points)} points are not finite (NaN or inf)")
    return points


def _vector(value: object, what: str) -> Array:
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{what}: expected three finite numbers, got {value!r}")
    return vector


def _weight(value: float, what: str) -> float:
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{what}: a weight must be finite and not negative, got {value}")
    return float(value)


@dataclass(frozen=True)
class Relation:
    """A 3D point-to-point relation: ``local`` on ``part`` belongs at ``target`` (a marker)."""

    part: str
    local: Array
    target: Array
    weight: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "local", _vector(self.local, f"relation on {self.part}: local"))
        object.__setattr__(self, "target", _vector(self.target, f"relation on {self.part}: target"))
        _weight(self.weight, f"relation on {self.part}")


@dataclass(frozen=True)
class Ray:
    """A 2D point-to-line relation: ``local`` on ``part`` lies on the ray (seed §IV-B.5).

    ``origin`` is the camera centre, ``direction`` the way through the feature's pixel
    (normalised here; a zero or non-finite direction is refused).
    """

    part: str
    local: Array
    origin: Array
    direction: Array
    weight: float = 20.0

    def __post_init__(self) -> None:
        what = f"ray to {self.part}"
        object.__setattr__(self, "local", _vector(self.local, f"{what}: local"))
        object.__setattr__(self, "origin", _vector(self.origin, f"{what}: origin"))
        direction = _vector(self.direction, f"{what}: direction")
        norm = float(np.linalg.norm(direction))
        if norm < 1e-9:
            raise ValueError(f"{what}: the direction is zero")
        object.__setattr__(self, "direction", direction / norm)
        _weight(self.weight, what)

    def closest(self, point: Array) -> Array:
        """The point of the ray (in front of the camera) nearest to ``point``."""
        return closest_on_ray(self.origin, self.direction, point)


def closest_on_ray(origin: Array, direction: Array, point: Array) -> Array:
    """The point of the ray from ``origin`` along the unit ``direction`` nearest ``point``."""
    along = max(float((point - origin) @ direction), 0.0)
    return origin + along * direction


@dataclass(frozen=True)
class Cues:
    """Everything measured in one frame, in the tracker's frame (seed §IV-A).

    Attributes
    ----------
    points : ndarray (n, 3)
        Free 3D points (the time-of-flight cloud): the fit decides which are the body's.
    body_points : ndarray (m, 3)
        3D points known to be on the body (step 1 keeps them all).
    part_points : mapping of str to ndarray (k, 3)
        3D points known to be on one part (step 2 keeps them all).
    relations : tuple of Relation
    rays : tuple of Ray
    point_weight : float
        Weight of a measured 3D point (the seed: 1.0).
    """

    points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    body_points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    part_points: Mapping[str, Array] = field(default_factory=dict)
    relations: tuple[Relation, ...] = ()
    rays: tuple[Ray, ...] = ()
    point_weight: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _points(self.points, "points"))
        object.__setattr__(self, "body_points", _points(self.body_points, "body points"))
        object.__setattr__(
            self,
            "part_points",
            {k: _points(v, f"points of {k}") for k, v in self.part_points.items()},
        )
        _weight(self.point_weight, "point weight")


@dataclass(frozen=True)
class Criteria:
    """The settings of one fit (the seed's configuration values, §IV-B).

    Attributes
    ----------
    max_iterations : int
        Iterations at most, 1 to 1000.
    min_change : float
        The fit stops when no part's end moved more than this in an iteration, metres.
    body_margin, limb_margin : float
        Enlargement of the whole body's box (step 1) and of each part's box (step 2),
        metres.
    overlap : {"shared", "exclusive", "adjacent"}
        Who gets a point in several parts' boxes (step 2).
    sampling, min_points, max_points : int
        Step 3: each part keeps every ``sampling``-th of its points, at least
        ``min_points`` and at most ``max_points`` of them.
    max_distance : float
        Pairs farther apart than this are dropped (step 4), metres.
    artificial_ratio : float
        Weight of a part's elastic bands over its measured weight (step 6, seed: r in
        0.4–0.7); ``min_artificial`` is the bands' weight on a part with no measurements.
    inertia : float
        A part's pull to where it is, as a share of its measured weight: it keeps what no
        pair measures (a round part's turn about its axis) from drifting.
    granularity : mapping of part name to {"off", "coarse", "fine"}
        ``off``: not fitted, the part rides on its parent; ``coarse``: a quarter of the
        points; ``fine``: the default.
    part_weight : mapping of part name to float
        Multiplies the weight of a part's measured points.
    """

    max_iterations: int = 10
    min_change: float = 0.002
    body_margin: float = 0.25
    limb_margin: float = 0.10
    overlap: Overlap = "exclusive"
    sampling: int = 2
    min_points: int = 12
    max_points: int = 100
    max_distance: float = 0.08
    artificial_ratio: float = 0.5
    min_artificial: float = 8.0
    inertia: float = 0.05
    granularity: Mapping[str, Granularity] = field(default_factory=dict)
    part_weight: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 1 <= self.max_iterations <= 1000:
            raise ValueError(f"max_iterations must be in [1, 1000], got {self.max_iterations}")
        if self.overlap not in ("shared", "exclusive", "adjacent"):
            raise ValueError(f"overlap must be shared, exclusive or adjacent, got {self.overlap!r}")
        if self.sampling < 1 or self.min_points < 0 or self.max_points < max(self.min_points, 1):
            raise ValueError("sampling must be ≥ 1 and 0 ≤ min_points ≤ max_points")
        for name in ("min_change", "body_margin", "limb_margin", "max_distance", "min_artificial"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must not be negative")
        if not 0 <= self.artificial_ratio <= 1:
            raise ValueError(f"artificial_ratio must be in [0, 1], got {self.artificial_ratio}")


@dataclass(frozen=True)
class Fit:
    """What :func:`fit` found.

    Attributes
    ----------
    poses : dict of str to ndarray (4, 4)
        Every part's new pose in the tracker's frame.
    iterations : int
    residual : float
        RMS distance of the measured 3D pairs after the last iteration, metres.
    change : float
        How far the last iteration moved any part, metres.
    support : dict of str to float
        Measured 3D points that matched each part (before thinning).
    weight : dict of str to float
        Each part's measured weight: its points' and its rays' and relations'.
    """

    poses: dict[str, Matrix]
    iterations: int
    residual: float
    change: float
    support: dict[str, float]
    weight: dict[str, float]


# -- geometry -----------------------------------------------------------------------------


def closest_on_cylinder(
    local: Array,
    length: Array | float,
    a0: Array | float,
    b0: Array | float,
    a1: Array | float,
    b1: Array | float,
) -> tuple[Array, Array]:
    """Closest points on degenerate cylinders to ``local`` points in their frames (seed Fig. 3).

    The cylinder runs along z from an ellipse with semi-axes (a0, b0) at z = 0 to one of
    (a1, b1) at z = length.  In the half-plane through the axis and the point, its outline
    is three segments: the two end discs and the side; the closest point of the three is
    the answer (the rim case Xb of the seed's figure falls out of it).  The section's
    radius in the point's direction stands for the ellipse: exact for circular sections,
    within a few millimetres near the surface for the body's elliptic ones.

    Parameters broadcast against the points' first axis.  Returns the closest points
    ``(n, 3)`` and their distances ``(n,)``.
    """
    n = len(local)
    return kernels.closest_on_cylinders(
        np.ascontiguousarray(local, dtype=float),
        *(
            np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            for v in (length, a0, b0, a1, b1)
        ),
    )


def distance_to_body(
    model: ArticulatedModel, poses: Mapping[str, Matrix], points: Array, cap: float = np.inf
) -> Array:
    """Each point's distance (metres) to the surface of the nearest of the model's parts,
    the parts at ``poses``, or ``cap`` where that is nearer.

    A part's surface is worked out only for the points in its box grown by ``cap``: the
    others are farther from it than ``cap`` (the scene's walls and furniture, most of a
    cloud, cost nothing).
    """
    nearest = np.full(len(points), float(cap))
    for name, c in model.parts.items():
        pose = poses[name]
        local = (points - pose[:3, 3]) @ pose[:3, :3]
        reach = (max(c.major_top, c.major_bottom) + cap, max(c.minor_top, c.minor_bottom) + cap)
        near = (
            (np.abs(local[:, 0]) <= reach[0])
            & (np.abs(local[:, 1]) <= reach[1])
            & (local[:, 2] >= -cap)
            & (local[:, 2] <= c.length + cap)
        )
        sizes = (c.length, c.major_top, c.minor_top, c.major_bottom, c.minor_bottom)
        _, distance = closest_on_cylinder(local[near], *sizes)
        nearest[near] = np.minimum(nearest[near], distance)
    return nearest


def rigid_fit(model: Array, data: Array, weights: Array) -> Matrix:
    """The rigid transform T minimising Σ w ‖T·model − data‖² (seed eqs. 1–7, by SVD)."""
    return _rigid_fits(
        np.zeros(len(model), dtype=np.int64), model, data, np.asarray(weights, float), 1
    )[0]


def _rigid_fits(part: NDArray[np.int64], x: Array, d: Array, w: Array, count: int) -> NDArray:
    """One weighted rigid fit per part index in [0, count): (count, 4, 4)."""
    sums = kernels.weighted_sums(part, x, d, w, count)
    total = sums[:, 0]
    safe = np.where(total > 0, total, 1.0)[:, None]
    mean_x, mean_d = sums[:, 1:4] / safe, sums[:, 4:7] / safe
    h = sums[:, 7:].reshape(count, 3, 3) - total[:, None, None] * (
        mean_x[:, :, None] * mean_d[:, None, :]
    )
    u, _, vt = np.linalg.svd(h)
    v = np.transpose(vt, (0, 2, 1))
    flip = np.sign(np.linalg.det(v @ np.transpose(u, (0, 2, 1))))
    u[:, :, 2] *= flip[:, None]
    rotation = v @ np.transpose(u, (0, 2, 1))
    out = np.tile(np.eye(4), (count, 1, 1))
    moved = total > 0
    out[moved, :3, :3] = rotation[moved]
    out[moved, :3, 3] = mean_d[moved] - np.einsum("pij,pj->pi", rotation[moved], mean_x[moved])
    return out


# -- the fit ------------------------------------------------------------------------------


def _transform(poses: NDArray, points: Array) -> Array:
    """``points`` (P, k, 3) or (k, 3) in every part's frame, to the tracker's frame: (P, k, 3)."""
    return points @ np.transpose(poses[:, :3, :3], (0, 2, 1)) + poses[:, None, :3, 3]


class _Geometry:
    """The model as arrays, for one fit: sizes, settings, adjacency and bands per part."""

    def __init__(self, model: ArticulatedModel, criteria: Criteria) -> None:
        self.names = model.names
        self.index = {name: i for i, name in enumerate(self.names)}
        count = len(self.names)
        cylinders: list[Cylinder] = [model.parts[n] for n in self.names]
        self.length = np.array([c.length for c in cylinders])
        self.a0 = np.array([c.major_top for c in cylinders])
        self.b0 = np.array([c.minor_top for c in cylinders])
        self.a1 = np.array([c.major_bottom for c in cylinders])
        self.b1 = np.array([c.minor_bottom for c in cylinders])
        self.half_x = np.maximum(self.a0, self.a1)
        self.half_y = np.maximum(self.b0, self.b1)
        self.sizes = np.stack(
            [self.length, self.a0, self.b0, self.a1, self.b1, self.half_x, self.half_y], axis=1
        )
        granularity = [criteria.granularity.get(n, "fine") for n in self.names]
        self.fitted = np.array([g != "off" for g in granularity])
        coarse = max(criteria.max_points // 4, 1)
        self.max_points = np.array(
            [coarse if g == "coarse" else criteria.max_points for g in granularity]
        )
        self.part_weight = np.array([criteria.part_weight.get(n, 1.0) for n in self.names])
        self.adjacency = np.eye(count, dtype=bool)
        # (parent, child) of the parts not fitted, parents first: they ride on their parent
        self.carried = [
            (self.index[link.parent], self.index[link.child])
            for link in model.links
            if not self.fitted[self.index[link.child]]
        ]
        # The bands, both ways: band k pulls ``mine[k]`` on part ``part[k]`` to ``other[k]``.
        part, other_part, mine, other, share = [], [], [], [], np.zeros(count)
        for link in model.links:
            p, c = self.index[link.parent], self.index[link.child]
            self.adjacency[p, c] = self.adjacency[c, p] = True
            share[[p, c]] += link.weight
            n = len(link.parent_points)
            for a, b, pa, pb in ((p, c, link.parent_points, link.child_points),
                                 (c, p, link.child_points, link.parent_points)):  # fmt: skip
                part.append(np.full(n, a))
                other_part.append(np.full(n, b))
                mine.append(pa)
                other.append(pb)
        self.band_part = np.concatenate(part) if part else np.zeros(0, np.int64)
        self.band_other = np.concatenate(other_part) if part else np.zeros(0, np.int64)
        self.band_mine = np.concatenate(mine) if part else np.zeros((0, 3))
        self.band_theirs = np.concatenate(other) if part else np.zeros((0, 3))
        link_weight = [np.full(2 * len(k.parent_points), k.weight / len(k.parent_points))
                       for k in model.links]  # fmt: skip
        weights = np.concatenate(link_weight) if link_weight else np.zeros(0)
        # a band's share of its part's artificial weight (seed §V-B: W per joint)
        self.band_share = weights / np.where(share > 0, share, 1.0)[self.band_part]
        # each part's two ends and a point on its side: its motion, and inertia
        zeros = np.zeros(count)
        self.anchors = np.stack(
            [
                np.stack([zeros, zeros, zeros], 1),
                np.stack([zeros, zeros, self.length], 1),
                np.stack([self.half_x, zeros, self.length / 2], 1),
            ],
            axis=1,
        )  # (P, 3, 3)

    def body_box(self, poses: NDArray, margin: float) -> tuple[Array, Array]:
        """Lower and upper corner of the axis-aligned box around every fitted part's box
        grown by ``margin`` (seed §IV-B.1: the body's bounding box)."""
        half = np.stack([self.half_x + margin, self.half_y + margin, self.length / 2 + margin], 1)
        centre = np.zeros((len(half), 3))
        centre[:, 2] = self.length / 2
        world = np.einsum("pij,pj->pi", poses[:, :3, :3], centre) + poses[:, :3, 3]
        reach = np.einsum("pij,pj->pi", np.abs(poses[:, :3, :3]), half)  # an OBB's AABB
        fitted = self.fitted
        if not fitted.any():
            return np.full(3, np.inf), np.full(3, -np.inf)
        return (world - reach)[fitted].min(axis=0), (world + reach)[fitted].max(axis=0)


def in_box(points: Array, box: tuple[Array, Array]) -> NDArray[np.bool_]:
    """Points inside the axis-aligned ``box`` (lower and upper corner)."""
    lo, hi = box
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    return (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (z >= lo[2]) & (z <= hi[2])


def fit(model: ArticulatedModel, cues: Cues, criteria: Criteria = Criteria()) -> Fit:
    """Fit ``model`` (its poses are the start) to ``cues``; the model itself is not changed."""
    _check_names(model, cues, criteria)
    geo = _Geometry(model, criteria)
    count = len(geo.names)
    poses = np.stack([model.poses[n] for n in geo.names])
    sample = _Sample.draw(geo, poses, cues, criteria)
    iterations, change, residual = 0, np.inf, float("nan")
    while iterations < criteria.max_iterations:
        part, x, d, w, points = _pairs(geo, poses, cues, sample, criteria)
        moves = _rigid_fits(part, x, d, w, count)  # step 7
        moves[~geo.fitted] = np.eye(4)
        for p, c in geo.carried:  # a part not fitted rides on its parent (parents first)
            moves[c] = moves[p]
        before = _transform(poses, geo.anchors[:, :2])
        poses = moves @ poses
        iterations += 1
        after = _transform(poses, geo.anchors[:, :2])
        change = float(np.max(np.linalg.norm(after - before, axis=2)))
        moved = np.einsum("nij,nj->ni", moves[part[:points], :3, :3], x[:points])
        errors = moved + moves[part[:points], :3, 3] - d[:points]
        residual = float(np.sqrt(np.mean(np.sum(errors**2, axis=1)))) if points else float("nan")
        if change < criteria.min_change:
            break
    # Support counts every point of the frame that matches a part (not only the thinned
    # ones the iterations used): one more assignment, with the final poses.
    support = sample.support(geo, poses, criteria)
    cue_weight = np.zeros(count)
    measures: list[Relation | Ray] = [*cues.relations, *cues.rays]
    for cue in measures:
        cue_weight[geo.index[cue.part]] += cue.weight * geo.fitted[geo.index[cue.part]]
    weight = support * cues.point_weight * geo.part_weight + cue_weight
    return Fit(
        poses={n: poses[i] for i, n in enumerate(geo.names)},
        iterations=iterations,
        residual=residual,
        change=change,
        support={n: float(support[i]) for i, n in enumerate(geo.names)},
        weight={n: float(weight[i]) for i, n in enumerate(geo.names)},
    )


def _check_names(model: ArticulatedModel, cues: Cues, criteria: Criteria) -> None:
    """Every part the cues and criteria name is in the model: a typo is an error."""
    named = [
        *(("relation", c.part) for c in cues.relations),
        *(("ray", c.part) for c in cues.rays),
        *(("part points", name) for name in cues.part_points),
        *(("granularity", name) for name in criteria.granularity),
        *(("part weight", name) for name in criteria.part_weight),
    ]
    for what, name in named:
        if name not in model.parts:
            raise ValueError(f"{what} names part {name!r}, not in the model: {model.names}")
    for name, value in criteria.granularity.items():
        if value not in ("off", "coarse", "fine"):
            raise ValueError(f"granularity of {name}: {value!r} is not off, coarse or fine")


@dataclass(frozen=True)
class _Pairs:
    """(part, point) pairs, ordered by part, each with its point and whether it is pinned."""

    part: NDArray[np.int64]
    point: NDArray[np.int64]
    pinned: NDArray[np.bool_]  # known to be on this part: no boxes, no sharing
    points: Array  # (c, 3): the point of each pair

    def match(
        self,
        geo: _Geometry,
        poses: NDArray,
        in_body: NDArray[np.bool_],
        points: int,
        criteria: Criteria,
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], Array]:
        """Steps 2 and 4: the pairs that match, their parts and closest points (world)."""
        return kernels.match(
            self.points, self.part, self.point, self.pinned, in_body, poses,
            np.linalg.inv(poses), geo.sizes, geo.fitted, geo.adjacency,
            _POLICY[criteria.overlap], criteria.limb_margin, criteria.max_distance, points,
        )  # fmt: skip


_POLICY = {"shared": kernels.SHARED, "exclusive": kernels.EXCLUSIVE, "adjacent": kernels.ADJACENT}


@dataclass(frozen=True)
class _Sample:
    """The frame's points the iterations work on, and the parts each may go to.

    Steps 1 and 3 reduce the cloud once per frame, before the iterations: a part moves less
    than a margin within one frame, so the points its box could hold in any iteration are
    those in its box grown by a second margin (``every``: the candidates).  Each part thins
    its own candidates (the seed's factor, minimum and maximum); a kept point stays a
    candidate of every part whose grown box holds it, so that the overlap policy sees all
    of them (``thinned``, numbered among ``points``, the kept points).
    """

    cloud: Array  # (n, 3): every point the model can reach this frame
    cloud_known: NDArray[np.bool_]  # (n,): known to be on the body, step 1 keeps it
    every: _Pairs  # the candidates, numbered among ``cloud``
    points: Array  # (s, 3): the points some part kept
    known: NDArray[np.bool_]  # (s,)
    thinned: _Pairs  # the candidates of the kept points, numbered among ``points``

    @classmethod
    def draw(cls, geo: _Geometry, poses: NDArray, cues: Cues, criteria: Criteria) -> _Sample:
        reach = criteria.body_margin + criteria.limb_margin + criteria.max_distance
        free = cues.points[in_box(cues.points, geo.body_box(poses, reach))]
        points = np.concatenate([free, cues.body_points, *cues.part_points.values()])
        known = np.arange(len(points)) >= len(free)
        loose = len(free) + len(cues.body_points)
        part, point = kernels.in_boxes(
            points[:loose], np.linalg.inv(poses), geo.sizes, 2 * criteria.limb_margin
        )
        pinned_part, pinned_point, offset = [], [], loose
        for name, extra in cues.part_points.items():
            pinned_part.append(np.full(len(extra), geo.index[name]))
            pinned_point.append(np.arange(offset, offset + len(extra)))
            offset += len(extra)
        pinned = np.concatenate(
            [np.zeros(len(part), dtype=bool), *(np.ones(len(q), bool) for q in pinned_part)]
        )
        part = np.concatenate([part, *pinned_part]).astype(np.int64)
        point = np.concatenate([point, *pinned_point]).astype(np.int64)
        order = np.argsort(part, kind="stable")
        part, point, pinned = part[order], point[order], pinned[order]
        every = _Pairs(part, point, pinned, points[point])
        # Step 3: each part keeps every factor-th candidate, within its bounds.
        kept = _thin(part, geo.max_points, criteria)
        chosen = np.zeros(len(points), dtype=bool)
        chosen[point[kept]] = True
        stay = chosen[point]
        renumber = np.cumsum(chosen) - 1
        thinned = _Pairs(part[stay], renumber[point[stay]], pinned[stay], points[point[stay]])
        return cls(points, known, every, points[chosen], known[chosen], thinned)

    def support(self, geo: _Geometry, poses: NDArray, criteria: Criteria) -> Array:
        """Points of the frame that match each part (all, not only the kept ones)."""
        in_body = self.cloud_known | in_box(self.cloud, geo.body_box(poses, criteria.body_margin))
        _, part, _ = self.every.match(geo, poses, in_body, len(self.cloud), criteria)
        return np.bincount(part, minlength=len(geo.names)).astype(float)


def _pairs(
    geo: _Geometry, poses: NDArray, cues: Cues, sample: _Sample, criteria: Criteria
) -> tuple[NDArray[np.int64], Array, Array, Array, int]:
    """Steps 1, 2 and 4–6: the weighted pairs of one iteration (the measured 3D ones first).

    Returns part index, model point, data point and weight of every pair, and how many of
    them are measured 3D points.
    """
    count = len(geo.names)
    # Step 1: the whole body's box; points known to be on the body stay.
    in_body = sample.known | in_box(sample.points, geo.body_box(poses, criteria.body_margin))
    # Steps 2 and 4: each part's box, the closest points, the overlap policy, the gate.
    pair, part, model_points = sample.thinned.match(
        geo, poses, in_body, len(sample.points), criteria
    )
    weight = cues.point_weight * geo.part_weight[part]
    parts, models, datas, weights = [part], [model_points], [sample.thinned.points[pair]], [weight]
    # Step 4 (end) and 5: the point-to-point relations, and the rays, each ray paired with
    # its point nearest to the part's reference point.
    measures: list[Relation | Ray] = [*cues.relations, *cues.rays]
    for cue in measures:
        i = geo.index.get(cue.part)
        if i is None or not geo.fitted[i]:
            continue
        at = poses[i, :3, :3] @ cue.local + poses[i, :3, 3]
        target = cue.target if isinstance(cue, Relation) else cue.closest(at)
        parts.append(np.array([i]))
        models.append(at[None])
        datas.append(target[None])
        weights.append(np.array([cue.weight]))
    measured = np.bincount(
        np.concatenate(parts), weights=np.concatenate(weights), minlength=count
    ).astype(float)
    # Step 6: the elastic bands, scaled to the parts' measured weight (ratio r).
    artificial = np.maximum(criteria.artificial_ratio * measured, criteria.min_artificial)
    mine, theirs = geo.band_part, geo.band_other
    parts.append(mine)
    models.append(np.einsum("nij,nj->ni", poses[mine, :3, :3], geo.band_mine) + poses[mine, :3, 3])
    datas.append(
        np.einsum("nij,nj->ni", poses[theirs, :3, :3], geo.band_theirs) + poses[theirs, :3, 3]
    )
    weights.append(artificial[mine] * geo.band_share)
    # Inertia: a feather-weight pull of each part to where it is, so that a turn the pairs
    # leave open (about a cylinder's own axis, say) stays put instead of spinning.
    here = _transform(poses, geo.anchors).reshape(-1, 3)
    parts.append(np.repeat(np.arange(count), 3))
    models.append(here)
    datas.append(here)
    pull = criteria.inertia * np.maximum(measured, criteria.min_artificial) / 3
    weights.append(np.repeat(pull, 3))
    return (
        np.concatenate(parts),
        np.concatenate(models),
        np.concatenate(datas),
        np.concatenate(weights),
        len(part),
    )


def _thin(part: NDArray[np.int64], max_points: NDArray, criteria: Criteria) -> NDArray[np.int64]:
    """Step 3: every ``sampling``-th pair of each part (``part`` is sorted), within bounds."""
    out = []
    bounds = np.searchsorted(part, np.arange(len(max_points) + 1))
    for i in range(len(max_points)):
        n = bounds[i + 1] - bounds[i]
        if n == 0:
            continue
        k = min(n, max(criteria.min_points, min(-(-n // criteria.sampling), int(max_points[i]))))
        out.append(bounds[i] + (np.arange(k) * n) // k)
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)
