"""The fit's inner loops over point pairs, compiled (Numba): boxes, closest points, sharing.

Every iteration of the fit visits each (part, point) pair of the frame's sample: is the
point in the part's box, where is its closest point on the part's cylinder, which part
gets a point that several boxes hold.  As NumPy array expressions these cost more in
calls than in arithmetic (a couple of thousand pairs, a hundred calls); one compiled
loop does them at the speed of the arithmetic.  The geometry is that of
:func:`services.fusion.icp.closest_on_cylinder`, which calls :func:`closest_on_cylinders`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

SHARED, EXCLUSIVE, ADJACENT = 0, 1, 2  # the overlap policies (seed §IV-B.2)


@njit(cache=True, fastmath=False)
def _closest(
    x: float, y: float, z: float, length: float, a0: float, b0: float, a1: float, b1: float
) -> tuple[float, float, float, float]:
    """Closest point (x, y, z) and distance on one degenerate cylinder; see icp's doc."""
    rho = math.hypot(x, y)
    if rho > 1e-12:
        cos, sin = x / rho, y / rho
    else:
        cos, sin = 1.0, 0.0
    r0 = a0 * b0 / math.sqrt((b0 * cos) ** 2 + (a0 * sin) ** 2)
    r1 = a1 * b1 / math.sqrt((b1 * cos) ** 2 + (a1 * sin) ** 2)
    # the side, from (r0, 0) to (r1, length)
    dr = r1 - r0
    f = ((rho - r0) * dr + z * length) / (dr * dr + length * length)
    f = min(max(f, 0.0), 1.0)
    best_r, best_z = r0 + f * dr, f * length
    best = (rho - best_r) ** 2 + (z - best_z) ** 2
    # the end discs, at z = 0 (radius r0) and z = length (radius r1)
    for height, radius in ((0.0, r0), (length, r1)):
        disc_r = min(rho, radius)
        d = (rho - disc_r) ** 2 + (z - height) ** 2
        if d < best:
            best, best_r, best_z = d, disc_r, height
    return best_r * cos, best_r * sin, best_z, math.sqrt(best)


@njit(cache=True)
def _inside(
    x: float, y: float, z: float, length: float, a0: float, b0: float, a1: float, b1: float
) -> bool:
    """Whether the point lies inside the degenerate cylinder."""
    if z < 0.0 or z > length:
        return False
    f = z / length if length > 0 else 0.0
    a, b = a0 + f * (a1 - a0), b0 + f * (b1 - b0)
    return (x / a) ** 2 + (y / b) ** 2 <= 1.0 if a > 0 and b > 0 else False


@njit(cache=True)
def closest_on_cylinders(
    local: NDArray[np.float64],
    length: NDArray[np.float64],
    a0: NDArray[np.float64],
    b0: NDArray[np.float64],
    a1: NDArray[np.float64],
    b1: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_closest` for each point, with its own cylinder's parameters."""
    n = local.shape[0]
    out = np.empty((n, 3))
    distance = np.empty(n)
    for k in range(n):
        cx, cy, cz, d = _closest(
            local[k, 0], local[k, 1], local[k, 2], length[k], a0[k], b0[k], a1[k], b1[k]
        )
        out[k, 0], out[k, 1], out[k, 2], distance[k] = cx, cy, cz, d
    return out, distance


@njit(cache=True)
def match(
    pair_points: NDArray[np.float64],
    part: NDArray[np.int64],
    point: NDArray[np.int64],
    pinned: NDArray[np.bool_],
    in_body: NDArray[np.bool_],
    poses: NDArray[np.float64],
    inverse: NDArray[np.float64],
    sizes: NDArray[np.float64],
    fitted: NDArray[np.bool_],
    adjacency: NDArray[np.bool_],
    policy: int,
    margin: float,
    max_distance: float,
    points: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Steps 2 and 4 of an iteration for every pair: the pairs that match, and where.

    A pair matches when its point is in the body's box (``in_body``, step 1) and in its
    part's box grown by ``margin`` (step 2), the part keeps it by the overlap ``policy``
    and its closest point lies within ``max_distance`` (step 4).  The nearest part of a
    point (for the exclusive and adjacent policies) is the one it lies inside, else the
    one whose surface is nearest; of several it lies inside, the first.  A ``pinned`` pair (a
    point known to be on its part) skips the boxes and the policy.  ``sizes`` holds each
    part's length, a0, b0, a1, b1, half x and half y.  Returns the indices of the matching
    pairs, their parts and their closest points in the tracker's frame.
    """
    n = part.shape[0]
    distance = np.full(n, np.inf)
    closest = np.empty((n, 3))
    nearest = np.full(points, -1)
    nearest_distance = np.full(points, np.inf)
    for k in range(n):
        p = part[k]
        q = pair_points[k]
        x = inverse[p, 0, 0] * q[0] + inverse[p, 0, 1] * q[1] + inverse[p, 0, 2] * q[2]
        y = inverse[p, 1, 0] * q[0] + inverse[p, 1, 1] * q[1] + inverse[p, 1, 2] * q[2]
        z = inverse[p, 2, 0] * q[0] + inverse[p, 2, 1] * q[1] + inverse[p, 2, 2] * q[2]
        x, y, z = x + inverse[p, 0, 3], y + inverse[p, 1, 3], z + inverse[p, 2, 3]
        length = sizes[p, 0]
        if not pinned[k] and not (
            in_body[point[k]]
            and abs(x) <= sizes[p, 5] + margin
            and abs(y) <= sizes[p, 6] + margin
            and -margin <= z <= length + margin
        ):
            continue
        cx, cy, cz, d = _closest(
            x, y, z, length, sizes[p, 1], sizes[p, 2], sizes[p, 3], sizes[p, 4]
        )
        distance[k] = d
        closest[k, 0], closest[k, 1], closest[k, 2] = cx, cy, cz
        # a point inside a part is that part's: a model broader than the person holds
        # the person's surface inside it, nearer to a neighbour's outside than its own
        inside = _inside(x, y, z, length, sizes[p, 1], sizes[p, 2], sizes[p, 3], sizes[p, 4])
        owner = 0.0 if inside else d
        if not pinned[k] and owner < nearest_distance[point[k]]:
            nearest_distance[point[k]] = owner
            nearest[point[k]] = p
    kept = np.empty(n, dtype=np.int64)
    count = 0
    for k in range(n):
        p = part[k]
        if not (fitted[p] and distance[k] <= max_distance):
            continue
        if not pinned[k] and policy != SHARED:
            best = nearest[point[k]]
            if policy == EXCLUSIVE and best != p:
                continue
            if policy == ADJACENT and not adjacency[best, p]:
                continue
        kept[count] = k
        count += 1
    kept = kept[:count]
    world = np.empty((count, 3))
    for i in range(count):
        k = kept[i]
        p = part[k]
        for r in range(3):
            world[i, r] = (
                poses[p, r, 0] * closest[k, 0]
                + poses[p, r, 1] * closest[k, 1]
                + poses[p, r, 2] * closest[k, 2]
                + poses[p, r, 3]
            )
    return kept, part[kept], world


@njit(cache=True)
def in_boxes(
    points: NDArray[np.float64],
    inverse: NDArray[np.float64],
    sizes: NDArray[np.float64],
    margin: float,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The (part, point) pairs with the point in the part's box grown by ``margin``.

    Ordered by part, then point.  ``sizes`` as for :func:`match`.
    """
    parts, n = inverse.shape[0], points.shape[0]
    part = np.empty(parts * n, dtype=np.int64)
    point = np.empty(parts * n, dtype=np.int64)
    count = 0
    for p in range(parts):
        hx, hy, length = sizes[p, 5] + margin, sizes[p, 6] + margin, sizes[p, 0] + margin
        for k in range(n):
            q = points[k]
            x = inverse[p, 0, 0] * q[0] + inverse[p, 0, 1] * q[1] + inverse[p, 0, 2] * q[2]
            if abs(x + inverse[p, 0, 3]) > hx:
                continue
            y = inverse[p, 1, 0] * q[0] + inverse[p, 1, 1] * q[1] + inverse[p, 1, 2] * q[2]
            if abs(y + inverse[p, 1, 3]) > hy:
                continue
            z = inverse[p, 2, 0] * q[0] + inverse[p, 2, 1] * q[1] + inverse[p, 2, 2] * q[2]
            z += inverse[p, 2, 3]
            if -margin <= z <= length:
                part[count], point[count] = p, k
                count += 1
    return part[:count], point[:count]


@njit(cache=True)
def weighted_sums(
    part: NDArray[np.int64],
    model: NDArray[np.float64],
    data: NDArray[np.float64],
    weight: NDArray[np.float64],
    parts: int,
) -> NDArray[np.float64]:
    """Per part: Σw, Σw·x (3), Σw·d (3), Σw·x dᵀ (9): what a weighted rigid fit needs."""
    out = np.zeros((parts, 16))
    for k in range(part.shape[0]):
        p, w = part[k], weight[k]
        out[p, 0] += w
        for i in range(3):
            out[p, 1 + i] += w * model[k, i]
            out[p, 4 + i] += w * data[k, i]
            for j in range(3):
                out[p, 7 + 3 * i + j] += w * model[k, i] * data[k, j]
    return out


def warm_up() -> None:
    """Compile every kernel now (or load it from the cache), with the types the fit uses.

    The first compilation takes a few seconds; a service calls this before it says it is
    ready, so that its first frame is not late by that much.
    """
    points = np.zeros((1, 3))
    one = np.zeros(1, dtype=np.int64)
    flag = np.ones(1, dtype=np.bool_)
    poses = np.eye(4)[None].copy()
    sizes = np.ones((1, 7))
    closest_on_cylinders(points, *(np.ones(1) for _ in range(5)))
    match(points, one, one, flag, flag, poses, poses, sizes, flag, flag[None], 1, 0.1, 0.1, 1)
    in_boxes(points, poses, sizes, 0.1)
    weighted_sums(one, points, points, np.ones(1), 1)
