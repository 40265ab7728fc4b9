"""Body family (``urn:hri:body:1``): the 3D body model that fusion fits to one person.

Ten body parts, each a degenerate cylinder (length and two end radii, with its pose: the
five parameters of the seed's model), a tree of joints rooted at the torso, and the
verdict of the anthropometric plausibility check.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import BeforeValidator, model_validator

from common.binding import XmlModel, attr, element
from common.messages import Spatial, register
from common.messages.geometry import Pose, check_unique

NS = "urn:hri:body:1"


def _split_floats(value: Any) -> Any:
    return tuple(float(v) for v in value.split()) if isinstance(value, str) else value


#: An ``xs:list`` of numbers: "0.1 -0.25" in XML, ``(0.1, -0.25)`` in Python.
FloatList = Annotated[tuple[float, ...], BeforeValidator(_split_floats)]

PartName = Literal[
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
]


class Part(XmlModel):
    """One body part: a degenerate cylinder (truncated cone).

    Attributes
    ----------
    name : PartName
    confidence : float
        In [0, 1].
    support : int
        Number of cloud points assigned to the part in the last fit.
    length : float
        Along local z, metres.
    radius_top, radius_bottom : float
        Semi-axes along local x of the proximal and distal ends, metres.
    minor_top, minor_bottom : float, optional
        Semi-axes along local y, metres; absent, the section is circular.
    pose : Pose
        Origin at the centre of the top (proximal) end, axis along local z, in the
        document's frame.
    """

    name: PartName = attr()
    confidence: float = attr()
    support: int = attr()
    length: float = attr()
    radius_top: float = attr()
    radius_bottom: float = attr()
    minor_top: float | None = attr(default=None)
    minor_bottom: float | None = attr(default=None)
    pose: Pose = element()


class Joint(XmlModel):
    """One joint between two parts.

    Attributes
    ----------
    name : str
        e.g. ``neck``, ``shoulder_left``, ``elbow_left``, ``knee_right``.
    kind : {"universal", "hinge", "elliptic"}
    angles : tuple of float
        One to three angles, radians, one per degree of freedom reported.
    """

    name: str = attr()
    kind: Literal["universal", "hinge", "elliptic"] = attr()
    angles: FloatList = element()


class Plausibility(XmlModel):
    """Whether the fitted proportions are human, and of which age class."""

    verdict: Literal["plausible", "implausible", "unknown"] = attr()
    age_class: Literal["infant", "child", "youngster", "adult", "unknown"] = attr()
    failed_rule: str | None = attr(default=None)


@register
class BodyModel(Spatial):
    """The body model of one person after the fit of one frame.

    Attributes
    ----------
    person : int
        Track id of the person.
    iterations : int
        Fit iterations this frame took, 0 to 1000.
    residual : float
        RMS distance of the points to the model after the last iteration, metres.
    lost : bool
        True when the fit diverged and the model is only predicted.
    height : float, optional
        Estimated standing height, metres.
    parts : list of Part
        Exactly ten, one of each :data:`PartName`.
    joints : list of Joint
        0 to 32.
    plausibility : Plausibility
    """

    TAG: ClassVar[str] = "BodyModel"
    NAMESPACE: ClassVar[str] = NS
    PREFIX: ClassVar[str] = "body"
    MAX_BYTES: ClassVar[int] = 256 * 1024

    person: int = attr()
    iterations: int = attr()
    residual: float = attr()
    lost: bool = attr()
    height: float | None = attr(default=None)
    parts: list[Part] = element(tag="part")
    joints: list[Joint] = element(default_factory=list, tag="joint")
    plausibility: Plausibility = element()

    @model_validator(mode="after")
    def _check_names(self) -> BodyModel:
        check_unique((part.name for part in self.parts), "part name")
        check_unique((joint.name for joint in self.joints), "joint name")
        return self
