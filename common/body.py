"""The articulated human body model shared by the simulated world and by fusion.

Ten rigid parts, each a degenerate cylinder: two parallel, unrotated ellipses joined along
the part's axis, five parameters in all (seed lines 3046–3065: major and minor axis at both
ends, and the length).  The parts form a tree rooted at the torso; each child hangs from a
joint of its parent by a homogeneous transform (seed lines 3057–3063).  Joints are of the
three kinds of seed §V-A: universal (one elastic band), hinge (two bands along the hinge
axis) and elliptic (four bands at the ends of an ellipse's axes).  Feature points carry
H-Anim names (seed line 3735) so that 2D and 3D cues can address the same spot.

Frames
------
World: x, y on the floor, z up, metres.  Torso: origin at the centre of the pelvis (between
the hip joints), x to the person's right, y forward (where the person faces), z up to the
neck.  Every part's origin is the centre of its proximal end with local z along the part
towards its distal end; the limbs hang with local z down and local x to the person's right,
so that each joint's first angle (flexion) turns about local x.

Sizes come from stature and the proportions of four age classes, infant to adult
(:data:`AGE_CLASSES`), the same tables the plausibility checker uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from common.messages.body import PartName

AgeClass = Literal["infant", "child", "youngster", "adult"]
JointKind = Literal["universal", "hinge", "elliptic"]
Matrix = NDArray[np.float64]

PARTS: tuple[PartName, ...] = (
    "torso",
    "head",
    "upper_arm_left",
    "lower_arm_left",
    "upper_arm_right",
    "lower_arm_right",
    "upper_leg_left",
    "lower_leg_left",
    "upper_leg_right",
    "lower_leg_right",
)


@dataclass(frozen=True)
class Cylinder:
    """A degenerate cylinder: the five parameters of seed §IV.

    Attributes
    ----------
    length : float
        Along local z, metres.
    major_top, minor_top : float
        Semi-axes (along local x and y) of the proximal ellipse at z = 0, metres.
    major_bottom, minor_bottom : float
        Semi-axes of the distal ellipse at z = length, metres.
    """

    length: float
    major_top: float
    minor_top: float
    major_bottom: float
    minor_bottom: float

    def axes_at(self, z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Semi-axes (along x, along y) of the cross-section at heights ``z``, metres."""
        f = np.clip(np.asarray(z, dtype=float) / self.length, 0.0, 1.0)
        return (
            self.major_top + f * (self.major_bottom - self.major_top),
            self.minor_top + f * (self.minor_bottom - self.minor_top),
        )


# -- anthropometry ----------------------------------------------------------------


@dataclass(frozen=True)
class Proportions:
    """Body proportions of one age class, each a fraction of stature.

    ``head`` runs from the neck joint to the crown, ``torso`` from the hip joints to the
    neck joint, ``lower_arm`` from the elbow to the fingertips (hand included), ``lower_leg``
    from the knee to the sole.  Widths are full widths; radii are semi-axes.
    """

    head: float
    torso: float
    upper_arm: float
    lower_arm: float
    hand: float
    upper_leg: float
    lower_leg: float
    foot_height: float
    shoulder_width: float
    hip_width: float
    chest_depth: float
    head_radius: float
    neck_radius: float
    arm_radius: float
    leg_radius: float


@dataclass(frozen=True)
class AgeClassSpec:
    """Stature range (metres) and typical proportions of one age class.

    ``tolerance`` is the relative deviation from the typical proportions a real body of the
    class shows (the plausibility checker's bound; the simulated subjects stay inside it).
    """

    stature: tuple[float, float]
    proportions: Proportions
    tolerance: float = 0.15


# Proportions after Drillis & Contini (adults) and the changing head-to-stature ratio of
# growth (about 1/4 at birth, 1/6 at six years, 1/7.5 for adults).
AGE_CLASSES: MappingProxyType[AgeClass, AgeClassSpec] = MappingProxyType(
    {
        "infant": AgeClassSpec(
            (0.50, 0.95),
            Proportions(
                head=0.26,
                torso=0.33,
                upper_arm=0.16,
                lower_arm=0.21,
                hand=0.09,
                upper_leg=0.19,
                lower_leg=0.22,
                foot_height=0.04,
                shoulder_width=0.27,
                hip_width=0.20,
                chest_depth=0.16,
                head_radius=0.085,
                neck_radius=0.05,
                arm_radius=0.03,
                leg_radius=0.05,
            ),
        ),
        "child": AgeClassSpec(
            (0.95, 1.40),
            Proportions(
                head=0.20,
                torso=0.32,
                upper_arm=0.17,
                lower_arm=0.23,
                hand=0.10,
                upper_leg=0.23,
                lower_leg=0.25,
                foot_height=0.04,
                shoulder_width=0.26,
                hip_width=0.19,
                chest_depth=0.14,
                head_radius=0.062,
                neck_radius=0.04,
                arm_radius=0.026,
                leg_radius=0.046,
            ),
        ),
        "youngster": AgeClassSpec(
            (1.40, 1.75),
            Proportions(
                head=0.18,
                torso=0.31,
                upper_arm=0.18,
                lower_arm=0.245,
                hand=0.105,
                upper_leg=0.245,
                lower_leg=0.265,
                foot_height=0.04,
                shoulder_width=0.255,
                hip_width=0.19,
                chest_depth=0.13,
                head_radius=0.052,
                neck_radius=0.036,
                arm_radius=0.025,
                leg_radius=0.045,
            ),
        ),
        "adult": AgeClassSpec(
            (1.50, 2.05),
            Proportions(
                head=0.17,
                torso=0.30,
                upper_arm=0.186,
                lower_arm=0.254,
                hand=0.108,
                upper_leg=0.245,
                lower_leg=0.285,
                foot_height=0.039,
                shoulder_width=0.259,
                hip_width=0.191,
                chest_depth=0.13,
                head_radius=0.05,
                neck_radius=0.034,
                arm_radius=0.025,
                leg_radius=0.045,
            ),
        ),
    }
)


@dataclass(frozen=True)
class BodyShape:
    """The sizes of one person: a :class:`Cylinder` per part and the joint offsets.

    Build it with :func:`body_shape`.  ``hip_offset`` and ``shoulder_offset`` are the
    lateral distances of the hip and shoulder joints from the torso axis, metres.
    """

    stature: float
    age_class: AgeClass
    parts: MappingProxyType[str, Cylinder]
    hip_offset: float
    shoulder_offset: float
    shoulder_drop: float
    hand_length: float
    foot_height: float

    @property
    def shoulder_width(self) -> float:
        """Full width across the shoulders (the outsides of the upper arms), metres."""
        return 2 * (self.shoulder_offset + self.parts["upper_arm_left"].major_top)

    @property
    def leg_length(self) -> float:
        """Hip joint to sole, metres: the pelvis height of the person standing."""
        return self.parts["upper_leg_left"].length + self.parts["lower_leg_left"].length


def body_shape(stature: float, age_class: AgeClass = "adult", build: float = 1.0) -> BodyShape:
    """The body of a person of ``stature`` metres with the proportions of ``age_class``.

    Parameters
    ----------
    stature : float
        Standing height, metres, inside the age class's range.
    age_class : {"infant", "child", "youngster", "adult"}
    build : float
        Girth factor in [0.8, 1.25] scaling every radius (slim to broad).

    Raises
    ------
    ValueError
        If the stature is outside the class's range or ``build`` outside its range.
    """
    if age_class not in AGE_CLASSES:
        raise ValueError(f"age class {age_class!r} is not one of {sorted(AGE_CLASSES)}")
    spec = AGE_CLASSES[age_class]
    low, high = spec.stature
    if not low <= stature <= high:
        raise ValueError(f"stature {stature} m is outside the {age_class} range [{low}, {high}]")
    if not 0.8 <= build <= 1.25:
        raise ValueError(f"build {build} is outside [0.8, 1.25]")
    p, h, g = spec.proportions, stature, build
    half_shoulder = p.shoulder_width / 2 * h
    arm_top = p.arm_radius * h * g
    leg_top = p.leg_radius * h * g
    limbs = {
        "upper_arm": Cylinder(p.upper_arm * h, arm_top, arm_top, 0.8 * arm_top, 0.8 * arm_top),
        "lower_arm": Cylinder(
            p.lower_arm * h, 0.75 * arm_top, 0.7 * arm_top, 0.55 * arm_top, 0.35 * arm_top
        ),
        "upper_leg": Cylinder(p.upper_leg * h, leg_top, leg_top, 0.65 * leg_top, 0.65 * leg_top),
        "lower_leg": Cylinder(
            p.lower_leg * h, 0.6 * leg_top, 0.6 * leg_top, 0.4 * leg_top, 0.4 * leg_top
        ),
    }
    parts: dict[str, Cylinder] = {
        "torso": Cylinder(
            p.torso * h,
            p.hip_width / 2 * h * g,
            p.chest_depth / 2 * h * g,
            half_shoulder * g - arm_top,
            p.chest_depth / 2 * h * g,
        ),
        "head": Cylinder(
            p.head * h,
            p.neck_radius * h,
            p.neck_radius * h,
            p.head_radius * h,
            1.1 * p.head_radius * h,
        ),
    }
    for side in ("left", "right"):
        for limb, cylinder in limbs.items():
            parts[f"{limb}_{side}"] = cylinder
    return BodyShape(
        stature=stature,
        age_class=age_class,
        parts=MappingProxyType(parts),
        hip_offset=p.hip_width / 2 * h - leg_top,
        shoulder_offset=half_shoulder * g - arm_top,
        shoulder_drop=arm_top,
        hand_length=p.hand * h,
        foot_height=p.foot_height * h,
    )


# -- joints -----------------------------------------------------------------------


#: Angles a joint reports, by kind: a hinge's one real degree of freedom (its other two
#: are held by the bands, not measured), all three of the others.
REPORTED_ANGLES: MappingProxyType[JointKind, int] = MappingProxyType(
    {"universal": 3, "hinge": 1, "elliptic": 3}
)


@dataclass(frozen=True)
class JointSpec:
    """One joint: where the child hangs from its parent, its kind, limits and bands.

    Attributes
    ----------
    name : str
    parent, child : PartName
    kind : {"universal", "hinge", "elliptic"}
    side : int
        +1 for a joint of the right side, -1 for the left, 0 on the midline: abduction and
        twist are mirrored so that equal angles give mirror-image postures.
    limits : ndarray (3, 2)
        Lower and upper bound of flexion, abduction and twist, radians.
    band_axes : tuple of float
        Semi-axes (a along local x, b along local y) of the elastic-band ellipse, metres
        (seed §V-A.1): both 0 for a universal joint, b = 0 for a hinge.
    weight : float
        Weight W of the joint's correspondences against measured ones (seed §V-A.3).
    """

    name: str
    parent: str
    child: str
    kind: JointKind
    side: int
    limits: NDArray[np.float64]
    band_axes: tuple[float, float]
    weight: float

    def band_points(self) -> NDArray[np.float64]:
        """Ends of the elastic bands in the child frame, ``(n, 3)``: 1, 2 or 4 points."""
        a, b = self.band_axes
        if self.kind == "universal":
            return np.zeros((1, 3))
        if self.kind == "hinge":
            return np.array([[a, 0.0, 0.0], [-a, 0.0, 0.0]])
        return np.array([[a, 0, 0], [-a, 0, 0], [0, b, 0], [0, -b, 0]], dtype=float)


def _limits(*bounds: tuple[float, float]) -> NDArray[np.float64]:
    return np.radians(np.array(bounds, dtype=float))


def _joints() -> tuple[JointSpec, ...]:
    joints = [
        JointSpec(
            "neck", "torso", "head", "elliptic", 0,
            _limits((-50, 60), (-35, 35), (-70, 70)), (0.04, 0.03), 4.0,
        ),
    ]  # fmt: skip
    for side, sign in (("left", -1), ("right", 1)):
        joints += [
            JointSpec(
                f"shoulder_{side}", "torso", f"upper_arm_{side}", "universal", sign,
                _limits((-60, 180), (-30, 170), (-90, 90)), (0.0, 0.0), 1.0,
            ),
            JointSpec(
                f"elbow_{side}", f"upper_arm_{side}", f"lower_arm_{side}", "hinge", sign,
                _limits((0, 150), (0, 0), (-80, 80)), (0.04, 0.0), 2.0,
            ),
            # The hip has one free degree of freedom and two restricted ones (seed §V-A):
            # a hinge whose abduction and twist may move a little.
            JointSpec(
                f"hip_{side}", "torso", f"upper_leg_{side}", "hinge", sign,
                _limits((-30, 120), (-20, 45), (-30, 30)), (0.06, 0.0), 2.0,
            ),
            JointSpec(
                f"knee_{side}", f"upper_leg_{side}", f"lower_leg_{side}", "hinge", sign,
                _limits((0, 150), (0, 0), (0, 0)), (0.05, 0.0), 2.0,
            ),
        ]  # fmt: skip
    return tuple(joints)


JOINTS: tuple[JointSpec, ...] = _joints()
JOINT_BY_NAME: MappingProxyType[str, JointSpec] = MappingProxyType({j.name: j for j in JOINTS})

# Flexion sense per joint: +1 turns the distal end forward (shoulder, elbow, hip),
# -1 backward (knee); the neck's local y points forward, so its nod is a negative turn.
_FLEX_SIGN = {"neck": -1.0, "knee": -1.0}


def joint_anchor(shape: BodyShape, joint: JointSpec) -> NDArray[np.float64]:
    """Position of the joint centre in the parent's frame, metres, ``(3,)``."""
    base = joint.name.split("_")[0]
    torso = shape.parts["torso"]
    if base == "neck":
        return np.array([0.0, 0.0, torso.length])
    if base == "shoulder":
        return np.array(
            [joint.side * shape.shoulder_offset, 0.0, torso.length - shape.shoulder_drop]
        )
    if base == "hip":
        return np.array([joint.side * shape.hip_offset, 0.0, 0.0])
    return np.array([0.0, 0.0, shape.parts[joint.parent].length])  # elbow, knee


def rotation_x(angle: float) -> Matrix:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rotation_y(angle: float) -> Matrix:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rotation_z(angle: float) -> Matrix:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def transform(rotation: Matrix, translation: NDArray[np.float64]) -> Matrix:
    """The 4×4 homogeneous transform of a rotation and a translation."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


# Limbs hang down: local z along the limb, x still to the person's right.
_HANGING = rotation_x(np.pi)


def rest_rotation(joint: JointSpec) -> Matrix:
    """The child's rotation in the parent frame at zero angles (limbs hang down)."""
    return _HANGING if joint.name.split("_")[0] in ("shoulder", "hip") else np.eye(3)


def joint_rotation(joint: JointSpec, angles: NDArray[np.float64]) -> Matrix:
    """Rotation of the child frame in the parent frame for (flexion, abduction, twist).

    Flexion turns about local x, then abduction about local y, then twist about the part's
    axis; abduction and twist are mirrored on the left side.
    """
    flex, abduct, twist = (float(a) for a in angles)
    side = joint.side if joint.side else 1
    return (
        rest_rotation(joint)
        @ rotation_x(flexion_sign(joint) * flex)
        @ rotation_y(side * abduct)
        @ rotation_z(side * twist)
    )


def flexion_sign(joint: JointSpec) -> float:
    """+1 when the joint's flexion turns the part about its local +x, -1 about -x."""
    return _FLEX_SIGN.get(joint.name.split("_")[0], 1.0)


def angle_signs(joint: JointSpec) -> NDArray[np.float64]:
    """What turns (Rx, Ry, Rz) angles into the joint's (flexion, abduction, twist)."""
    side = joint.side if joint.side else 1
    return np.array([flexion_sign(joint), 1.0 / side, 1.0 / side])


def xyz_angles(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """(a, b, c) with ``rotation = Rx(a) Ry(b) Rz(c)``, radians, for ``(..., 3, 3)``.

    The (0, 2) entry is sin b, (1, 2) and (2, 2) give a, (0, 0) and (0, 1) give c: exact
    for |b| < 90°.
    """
    m = rotation
    a = np.arctan2(-m[..., 1, 2], m[..., 2, 2])
    b = np.arcsin(np.clip(m[..., 0, 2], -1.0, 1.0))
    c = np.arctan2(-m[..., 0, 1], m[..., 0, 0])
    return np.stack([a, b, c], axis=-1)


def joint_angles(joint: JointSpec, rotation: Matrix) -> NDArray[np.float64]:
    """(flexion, abduction, twist) of the child's rotation in the parent frame, radians.

    The inverse of :func:`joint_rotation` for |abduction| < 90°.
    """
    return xyz_angles(rest_rotation(joint).T @ rotation) * angle_signs(joint)


@dataclass
class Posture:
    """Where the torso is and how every joint is bent.

    Attributes
    ----------
    root : ndarray (4, 4)
        Torso frame in the world frame.
    angles : dict of str to ndarray (3,)
        Flexion, abduction and twist of each joint, radians; a missing joint is straight.
    """

    root: Matrix = field(default_factory=lambda: np.eye(4))
    angles: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def angles_of(self, joint: str) -> NDArray[np.float64]:
        return self.angles.get(joint, np.zeros(3))


def clip_to_limits(angles: dict[str, NDArray[np.float64]]) -> dict[str, NDArray[np.float64]]:
    """The angles moved into each joint's limits."""
    return {
        name: np.clip(value, JOINT_BY_NAME[name].limits[:, 0], JOINT_BY_NAME[name].limits[:, 1])
        for name, value in angles.items()
    }


def limit_violations(angles: dict[str, NDArray[np.float64]], slack: float = 1e-9) -> list[str]:
    """Names of the joints whose angles leave their limits (by more than ``slack`` rad)."""
    out = []
    for name, value in angles.items():
        limits = JOINT_BY_NAME[name].limits
        if np.any(value < limits[:, 0] - slack) or np.any(value > limits[:, 1] + slack):
            out.append(name)
    return out


def forward_kinematics(shape: BodyShape, posture: Posture) -> dict[str, Matrix]:
    """The world transform (4×4) of every part's frame.

    Each child's transform is its parent's times the joint's: translation to the joint
    anchor, then the joint rotation (seed lines 3057–3063: a tree of homogeneous transforms
    rooted at the torso).
    """
    poses: dict[str, Matrix] = {"torso": np.asarray(posture.root, dtype=float)}
    for joint in JOINTS:  # ordered parents first
        local = transform(
            joint_rotation(joint, posture.angles_of(joint.name)), joint_anchor(shape, joint)
        )
        poses[joint.child] = poses[joint.parent] @ local
    return poses


# -- feature points ----------------------------------------------------------------

#: Feature points by H-Anim name (joints and sites); ``head_centre``, ``l_hand``/``r_hand``
#: (centre of the palm) and ``l_sole``/``r_sole`` have no H-Anim site and keep our names.
FEATURE_POINTS: tuple[str, ...] = (
    "sacroiliac",
    "vc7",
    "skullbase",
    "head_centre",
    "skull_vertex",
    "sellion",
    *(
        f"{s}_{name}"
        for s in ("l", "r")
        for name in ("shoulder", "elbow", "wrist", "hand", "dactylion", "hip", "knee", "ankle")
    ),
    "l_sole",
    "r_sole",
)


def feature_points(shape: BodyShape, poses: dict[str, Matrix]) -> dict[str, NDArray[np.float64]]:
    """World positions ``(3,)`` of the :data:`FEATURE_POINTS`, metres."""

    def at(part: str, local: tuple[float, float, float]) -> NDArray[np.float64]:
        return (poses[part] @ np.array([*local, 1.0]))[:3]

    head = shape.parts["head"]
    points = {
        "sacroiliac": at("torso", (0, 0, 0)),
        "vc7": at("torso", (0, 0, shape.parts["torso"].length)),
        "skullbase": at("head", (0, 0, 0)),
        "head_centre": at("head", (0, 0, 0.6 * head.length)),
        "skull_vertex": at("head", (0, 0, head.length)),
        "sellion": at("head", (0, head.minor_bottom * 0.95, 0.65 * head.length)),
    }
    for s, side in (("l", "left"), ("r", "right")):
        arm = shape.parts[f"lower_arm_{side}"]
        leg = shape.parts[f"lower_leg_{side}"]
        lower_arm, lower_leg = f"lower_arm_{side}", f"lower_leg_{side}"
        points |= {
            f"{s}_shoulder": at(f"upper_arm_{side}", (0, 0, 0)),
            f"{s}_elbow": at(lower_arm, (0, 0, 0)),
            f"{s}_wrist": at(lower_arm, (0, 0, arm.length - shape.hand_length)),
            f"{s}_hand": at(lower_arm, (0, 0, arm.length - 0.55 * shape.hand_length)),
            f"{s}_dactylion": at(lower_arm, (0, 0, arm.length)),
            f"{s}_hip": at(f"upper_leg_{side}", (0, 0, 0)),
            f"{s}_knee": at(lower_leg, (0, 0, 0)),
            f"{s}_ankle": at(lower_leg, (0, 0, leg.length - shape.foot_height)),
            f"{s}_sole": at(lower_leg, (0, 0, leg.length)),
        }
    return points
