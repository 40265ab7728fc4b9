"""Finding a person to track in a point cloud, and the body model to start from.

The seed leaves initialisation open (§VI: "other unsolved issues are the initialization
process") and points at depth heuristics for it (seed lines 5268–5296): segment the
person's profile, find the head from the top, the shoulders as the profile's extremes
just below it, and estimate sizes from head height and shoulder width.  Here the profile
is a cluster of the cloud above the floor (DBSCAN over a voxel grid), a cluster counts
as a person when it stands on the floor below ceiling height and ends at the top in
something the width of a head.  The key pose is upright (the crown above the feet),
facing the sensor, the body's axis a head's depth behind the crown's points (the sensor
sees only the near side): a person bowing or sitting is found once they stand.  The
plausibility checker's ratio rule picks the age class from the measured head height and
shoulder width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from sklearn.cluster import DBSCAN

from common.body import AGE_CLASSES, AgeClass, Posture, body_shape, rotation_z, transform
from services.fusion.model import ArticulatedModel, human_model
from services.fusion.plausibility import PlausibilityChecker

Array = NDArray[np.float64]

VOXEL = 0.05  # metres: the grid the profile is clustered on
UPRIGHT = 0.15  # metres: the crown may stand this far off the feet in the key pose
#: A slice this many head widths wide is the shoulders (infants 1.6, adults 2.6: the tables)
SHOULDERS = 1.4
SLICE = 0.02  # metres: height of the horizontal slices the head and shoulders are read from


@dataclass(frozen=True)
class Detection:
    """A person found in a cloud (tracker frame, z up from the floor).

    Attributes
    ----------
    crown : ndarray (3,)
        The top of the head.
    stature : float
    head : float
        Crown to the shoulders' height, metres.
    shoulder_width : float
    yaw : float
        Turn of the torso frame about z, radians: the person faces the sensor.
    points : int
        Voxels of the profile.
    """

    crown: Array
    stature: float
    head: float
    shoulder_width: float
    yaw: float
    points: int


def find_person(
    points: Array,
    viewpoint: Array,
    min_height: float = 0.5,
    max_height: float = 2.2,
) -> Detection | None:
    """The largest cluster of ``points`` that looks like a standing person, or None.

    ``viewpoint`` is the sensor's position (the person is taken to face it).
    """
    above = points[(points[:, 2] > 0.08) & (points[:, 2] < max_height + 0.1)]
    if len(above) < 50:
        return None
    cells, inverse, _counts = np.unique(
        np.floor(above / VOXEL).astype(np.int64), axis=0, return_inverse=True, return_counts=True
    )
    labels = DBSCAN(eps=1.8 * VOXEL, min_samples=2).fit_predict((cells + 0.5) * VOXEL)
    best: Detection | None = None
    for label in np.unique(labels[labels >= 0]):
        member = labels[inverse.ravel()] == label
        cluster = above[member]
        found = _person(cluster, viewpoint, min_height, max_height)
        if found is not None and (best is None or found.points > best.points):
            best = found
    return best


def _person(
    cluster: Array, viewpoint: Array, min_height: float, max_height: float
) -> Detection | None:
    top = float(cluster[:, 2].max())
    if not (min_height <= top <= max_height) or cluster[:, 2].min() > 0.35:
        return None  # not standing on the floor, or a wall cut at the ceiling
    crown_slice = cluster[cluster[:, 2] > top - 0.1]
    crown = np.array([*np.median(crown_slice[:, :2], axis=0), top])
    feet = cluster[cluster[:, 2] < 0.3 * top]
    if len(feet) < 5 or np.linalg.norm(np.median(feet[:, :2], axis=0) - crown[:2]) > UPRIGHT:
        return None  # not upright (bowing, sitting): wait for the key pose
    to_sensor = viewpoint[:2] - crown[:2]
    heading = float(np.arctan2(to_sensor[1], to_sensor[0]))
    # lateral offsets across the line of sight: width of each slice
    lateral = np.array([-np.sin(heading), np.cos(heading)])
    side = (cluster[:, :2] - crown[:2]) @ lateral
    widths = []
    z = top
    while z > top - 0.6 * top:
        mine = side[(cluster[:, 2] <= z) & (cluster[:, 2] > z - SLICE)]
        widths.append(float(np.ptp(mine)) if len(mine) > 2 else 0.0)
        z -= SLICE
    width = np.array(widths)
    head_width = float(np.median(width[: max(int(0.1 / SLICE), 1)]))
    if not 0.08 <= head_width <= 0.35:
        return None  # no head on top
    wide = np.flatnonzero(width > SHOULDERS * head_width)
    if len(wide) == 0:
        return None
    shoulders = int(wide[0])
    head = shoulders * SLICE  # the top of the first slice as wide as shoulders
    shoulder_width = float(np.max(width[shoulders : shoulders + int(0.12 / SLICE) + 1]))
    # the torso's y (forward) points at the sensor: its yaw is the bearing less 90°
    return Detection(crown, top, head, shoulder_width, heading - np.pi / 2, len(cluster))


def initial_model(
    found: Detection, checker: PlausibilityChecker | None = None
) -> tuple[ArticulatedModel, AgeClass]:
    """The human model of a detected person standing upright, arms down, facing its way.

    The age class is the checker's from the measured ratios, or the class of the stature
    when the ratios fit none (a measurement off by a slice); the stature is clipped into
    the class's range.
    """
    checker = checker or PlausibilityChecker()
    by_stature: AgeClass = next(
        (a for a in ("adult", "youngster", "child", "infant")
         if AGE_CLASSES[a].stature[0] <= found.stature <= AGE_CLASSES[a].stature[1]),
        "adult" if found.stature > 1.0 else "infant",
    )  # fmt: skip
    age = checker.age_class(found.stature, found.head, found.shoulder_width) or by_stature
    low, high = AGE_CLASSES[age].stature
    shape = body_shape(float(np.clip(found.stature, low, high)), age)
    turn = rotation_z(found.yaw)
    # the cloud holds the head's near side only: its axis is a head's depth farther away
    # (started on the crown's points, the torso's far side may settle on the front)
    away = -turn[:2, 1] * shape.parts["head"].minor_bottom
    root = transform(turn, np.array([*(found.crown[:2] + away), shape.leg_length]))
    return human_model(shape, Posture(root, {})), age
