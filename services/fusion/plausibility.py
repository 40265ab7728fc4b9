"""The plausibility checker: is a tracked body configuration human, and of which age?

The report's §2.2 (seed lines 300–307): rules and facts from anthropometric tables tell
infants, children, youngsters and adults apart.  First the ratios of head to body size
and of shoulder width to body size pick the age class; then, for that class, the length
of each limb and then the joint angles are checked.  The tables are those the simulated
people are built from (:data:`common.body.AGE_CLASSES`), with the bound of deviation a
real body of the class shows; the joint limits are those of :data:`common.body.JOINTS`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from common.body import (
    AGE_CLASSES,
    JOINT_BY_NAME,
    REPORTED_ANGLES,
    AgeClass,
    AgeClassSpec,
    Proportions,
)

Verdict = Literal["plausible", "implausible"]

#: The shoulder ratio's bound as a multiple of the class's tolerance (girth varies it).
SHOULDER_BOUND = 2.0

#: Limb lengths the checker reads, by the proportion of :class:`Proportions` they match.
SEGMENTS: Mapping[str, str] = {
    "torso": "torso",
    "upper_arm_left": "upper_arm",
    "upper_arm_right": "upper_arm",
    "lower_arm_left": "lower_arm",
    "lower_arm_right": "lower_arm",
    "upper_leg_left": "upper_leg",
    "upper_leg_right": "upper_leg",
    "lower_leg_left": "lower_leg",
    "lower_leg_right": "lower_leg",
}


@dataclass(frozen=True)
class Measurements:
    """What the checker reads off a body, metres and radians.

    Attributes
    ----------
    stature : float
    head : float
        Neck joint to crown.
    shoulder_width : float
        Full width across the shoulders.
    segments : mapping of str to float
        Lengths of the limbs of :data:`SEGMENTS` that were measured (others are skipped).
    angles : mapping of str to ndarray (3,)
        Flexion, abduction and twist of the joints that were measured.
    """

    stature: float
    head: float
    shoulder_width: float
    segments: Mapping[str, float] = field(default_factory=dict)
    angles: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)


@dataclass(frozen=True)
class Check:
    """The checker's answer: the verdict, the age class, and the first rule that failed."""

    verdict: Verdict
    age_class: AgeClass | None
    failed_rule: str | None = None


class PlausibilityChecker:
    """Rules over anthropometric tables (report §2.2).

    Parameters
    ----------
    classes : mapping of age class to AgeClassSpec
        The tables: stature range, proportions and tolerance of each class.
    angle_slack : float
        How far (radians) a joint angle may pass its limit: the limits are those of a
        typical body, and a fit is noisy.
    stature_slack : float
        How far (metres) a measured stature may lie outside a class's range and still
        compete for it: a measurement is a few centimetres off.
    """

    def __init__(
        self,
        classes: Mapping[AgeClass, AgeClassSpec] = AGE_CLASSES,
        angle_slack: float = np.radians(15.0),
        stature_slack: float = 0.04,
    ) -> None:
        self.classes = classes
        self.angle_slack = angle_slack
        self.stature_slack = stature_slack

    def age_class(self, stature: float, head: float, shoulder_width: float) -> AgeClass | None:
        """The class whose head/body and shoulder/body ratios lie nearest, if within bounds.

        Only classes whose stature range holds the stature (within the slack) compete.
        The shoulder ratio gets a wider bound than the head's: girth (build 0.8–1.25)
        changes the shoulders' width, not the head's height.
        """
        best: tuple[float, AgeClass] | None = None
        for name, spec in self.classes.items():
            low, high = spec.stature
            if not low - self.stature_slack <= stature <= high + self.stature_slack:
                continue
            head_off = _deviation(head / stature, spec.proportions.head) / spec.tolerance
            shoulder_off = _deviation(shoulder_width / stature, spec.proportions.shoulder_width) / (
                SHOULDER_BOUND * spec.tolerance
            )
            if max(head_off, shoulder_off) <= 1 and (
                best is None or head_off + shoulder_off < best[0]
            ):
                best = (head_off + shoulder_off, name)
        return None if best is None else best[1]

    def check(self, body: Measurements) -> Check:
        """Ratios first, then limb lengths, then joint angles (report §2.2).

        Raises ValueError for a segment or joint the tables do not know.
        """
        unknown = [s for s in body.segments if s not in SEGMENTS] + [
            j for j in body.angles if j not in JOINT_BY_NAME
        ]
        if unknown:
            raise ValueError(f"no rule for {unknown}: segments are {sorted(SEGMENTS)}")
        if not (np.isfinite(body.stature) and body.stature > 0):
            return Check("implausible", None, "stature")
        age = self.age_class(body.stature, body.head, body.shoulder_width)
        if age is None:
            return Check("implausible", None, self._ratio_rule(body))
        proportions: Proportions = self.classes[age].proportions
        tolerance = self.classes[age].tolerance
        for segment, length in body.segments.items():
            expected = getattr(proportions, SEGMENTS[segment]) * body.stature
            if _deviation(length, expected) > 2 * tolerance:
                return Check("implausible", age, f"length of {segment}")
        for joint, angles in body.angles.items():
            spec = JOINT_BY_NAME[joint]
            reported = REPORTED_ANGLES[spec.kind]  # a hinge's held angles are not measured
            limits, angles = spec.limits[:reported], np.asarray(angles)[:reported]
            if np.any(angles < limits[:, 0] - self.angle_slack) or np.any(
                angles > limits[:, 1] + self.angle_slack
            ):
                return Check("implausible", age, f"angle of {joint}")
        return Check("plausible", age)

    def _ratio_rule(self, body: Measurements) -> str:
        """Which ratio rules the body out: the one no class of its stature comes near."""
        near_head = near_shoulders = False
        for spec in self.classes.values():
            near_head |= (
                _deviation(body.head / body.stature, spec.proportions.head) <= spec.tolerance
            )
            near_shoulders |= (
                _deviation(body.shoulder_width / body.stature, spec.proportions.shoulder_width)
                <= SHOULDER_BOUND * spec.tolerance
            )
        if not near_head:
            return "head/body ratio"
        if not near_shoulders:
            return "shoulder/body ratio"
        return "stature for its proportions"


def _deviation(value: float, expected: float) -> float:
    return abs(value - expected) / expected
