"""The articulated model that fusion fits: rigid parts held together by elastic bands.

VooDoo moves every part as a rigid body of its own and keeps the body together with the
joint model of seed §V: each joint is a set of elastic bands, each band a pair of points,
one fixed in each of the two parts it joins (one band for a universal joint, two along the
axis of a hinge, four at the ends of an elliptic joint's axes).  The human model has the
ten parts and nine joints of :mod:`common.body`; the model can change between frames
(seed §IV: a new scale for a person's height, other part sizes, a part added, say a big
object in the hand, or removed).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass
from types import MappingProxyType

import cv2
import numpy as np
from numpy.typing import NDArray

from common.body import (
    JOINTS,
    BodyShape,
    Cylinder,
    JointKind,
    JointSpec,
    Matrix,
    Posture,
    body_shape,
    flexion_sign,
    forward_kinematics,
    joint_anchor,
    joint_angles,
    joint_rotation,
    rotation_z,
    transform,
)

Points = NDArray[np.float64]


@dataclass(frozen=True)
class Link:
    """One joint as elastic bands: ``parent_points[i]`` and ``child_points[i]`` are a band.

    Attributes
    ----------
    name : str
    parent, child : str
    kind : {"universal", "hinge", "elliptic"}
    parent_points : ndarray (n, 3)
        The bands' ends in the parent's frame.
    child_points : ndarray (n, 3)
        The bands' ends in the child's frame.
    weight : float
        W of seed §V-A.3: the joint's share of the artificial correspondences.
    spec : JointSpec or None
        The human joint it models (angles, limits); None for an attached object.
    """

    name: str
    parent: str
    child: str
    kind: JointKind
    parent_points: Points
    child_points: Points
    weight: float
    spec: JointSpec | None = None


def _link(shape: BodyShape, joint: JointSpec) -> Link:
    """The bands of a human joint: at zero angles the two ends of every band coincide."""
    bands = joint.band_points()
    at_rest = joint_anchor(shape, joint) + bands @ joint_rotation(joint, np.zeros(3)).T
    return Link(
        joint.name, joint.parent, joint.child, joint.kind, at_rest, bands, joint.weight, joint
    )


@dataclass
class ArticulatedModel:
    """Parts (cylinders with world poses) and the links between them.

    Build the human model with :func:`human_model`; :meth:`attach`, :meth:`remove` and
    :meth:`reshape` change it between frames.  ``parts`` keeps parents before children.
    """

    shape: BodyShape
    parts: dict[str, Cylinder]
    links: list[Link]
    poses: dict[str, Matrix]

    @property
    def names(self) -> list[str]:
        return list(self.parts)

    def copy(self) -> ArticulatedModel:
        return ArticulatedModel(
            self.shape,
            dict(self.parts),
            list(self.links),
            {k: v.copy() for k, v in self.poses.items()},
        )

    def links_of(self, part: str) -> Iterator[Link]:
        return (link for link in self.links if part in (link.parent, link.child))

    def adjacent(self, a: str, b: str) -> bool:
        """Whether a joint joins parts ``a`` and ``b``."""
        return any({link.parent, link.child} == {a, b} for link in self.links)

    # -- the pose --

    def human_links(self) -> list[Link]:
        return [link for link in self.links if link.spec is not None]

    def posture(self) -> Posture:
        """Torso pose and joint angles of the human parts (the parts' relative rotations)."""
        angles = {link.name: self._angles(link) for link in self.human_links()}
        return Posture(self.poses["torso"].copy(), angles)

    def settle_twists(self, min_bend: float = np.radians(15.0)) -> None:
        """Turn the parts below a universal joint about their own axes to meet their hinge.

        Nothing measures how a round part (an upper arm) is turned about its own axis: the
        seed's joint model settles it through the hinge below (§VI: "except for
        singularity poses").  Left to the fit, the part may settle half a turn off, and
        the hinge then reads as bent backwards.  So when the hinge is bent by more than
        ``min_bend``, the part above it is turned so that its x axis is the hinge's axis
        (the normal of the plane the two parts span, the way that keeps the joint above
        in its range of twist), and the part below likewise.  A straighter hinge says
        nothing about the turn: both parts are turned to no twist at their joints (the
        singular pose's rest).
        """
        universal = {link.child: link for link in self.links if link.kind == "universal"}
        for link in self.human_links():
            if link.kind != "hinge" or link.parent not in universal:
                continue
            upper, lower = self.poses[link.parent], self.poses[link.child]
            normal: Points = np.cross(upper[:3, 2], lower[:3, 2])
            if np.linalg.norm(normal) >= np.sin(min_bend):
                assert link.spec is not None
                axis = flexion_sign(link.spec) * normal / np.linalg.norm(normal)
                # of the two turns that put the hinge's axis on the plane's normal (half a
                # turn apart), the one that leaves the joint above least twisted: its range
                # (±90° at a shoulder) holds only that one; a hinge then bent backwards is
                # the fit's, and bend_hinges_into_range takes it back
                shoulder = universal[link.parent]
                assert shoulder.spec is not None
                parent = self.poses[shoulder.parent][:3, :3]
                turns = []
                for sign in (1.0, -1.0):
                    a = sign * axis
                    turn = float(np.arctan2(a @ upper[:3, 1], a @ upper[:3, 0]))
                    turned = upper[:3, :3] @ rotation_z(turn)
                    twist = joint_angles(shoulder.spec, parent.T @ turned)[2]
                    turns.append((abs(twist), sign))
                axis = min(turns)[1] * axis
                for pose in (upper, lower):
                    turn = float(np.arctan2(axis @ pose[:3, 1], axis @ pose[:3, 0]))
                    pose[:3, :3] = pose[:3, :3] @ rotation_z(turn)
                continue
            for joint in (universal[link.parent], link):  # the upper part first
                assert joint.spec is not None
                parent = self.poses[joint.parent][:3, :3]
                child = self.poses[joint.child]
                flex, abduct, _ = joint_angles(joint.spec, parent.T @ child[:3, :3])
                untwisted = np.array([flex, abduct, 0.0])
                child[:3, :3] = parent @ joint_rotation(joint.spec, untwisted)

    def bend_hinges_into_range(self) -> list[str]:
        """Bring each hinge's flexion back into its range; the names of those moved.

        Nothing in the ICP keeps a hinge from bending the wrong way where its lower part
        shows few points (a child's shins at the edge of the sensor's view): the seed
        leaves joint ranges to future work (§VII).  The lower part is turned about the
        joint until the flexion is at the nearer end of its range.
        """
        moved = []
        for link in self.human_links():
            if link.kind != "hinge":
                continue
            assert link.spec is not None
            flexion = self._angles(link)[0]
            low, high = link.spec.limits[0]
            if low <= flexion <= high:
                continue
            self.bend(link.child, float(np.clip(flexion, low, high)))
            moved.append(link.name)
        return moved

    def bend(self, child: str, flexion: float) -> None:
        """Turn ``child`` about the hinge above it to ``flexion`` (radians), its other
        angles kept (a part's frame starts at its joint, so the joint stays where it is)."""
        hinges = (link for link in self.human_links() if link.kind == "hinge")
        link = next((link for link in hinges if link.child == child), None)
        if link is None or link.spec is None:
            raise ValueError(f"{child} hangs from no hinge")
        angles = self._angles(link)
        angles[0] = flexion
        self.poses[child][:3, :3] = self.poses[link.parent][:3, :3] @ joint_rotation(
            link.spec, angles
        )

    def _angles(self, link: Link) -> Points:
        """(flexion, abduction, twist) of a human link, radians."""
        assert link.spec is not None
        relative = self.poses[link.parent][:3, :3].T @ self.poses[link.child][:3, :3]
        return joint_angles(link.spec, relative)

    def hang_unseen(self, unseen: set[str], share: float) -> list[str]:
        """Turn the limbs nothing measures ``share`` of the way to hanging plumb from
        their joints; the names of those turned.

        A limb the sensor does not see (legs below its view when a person comes close,
        shins behind a table) keeps whatever the fit left, and carried on by the
        prediction it drifts off; hanging is where an unseen limb most likely is (a
        sitting person's shins under the knees, a standing person's legs under the hips).
        A limb turns only when every part below it is unseen too, so that nothing seen
        comes loose; parents turn first and their children follow their joints.
        """
        children: dict[str, list[str]] = {}
        for link in self.human_links():
            children.setdefault(link.parent, []).append(link.child)

        def all_unseen(part: str) -> bool:
            return part in unseen and all(all_unseen(c) for c in children.get(part, ()))

        turned = []
        down = np.array([0.0, 0.0, -1.0])
        for link in self.human_links():  # parents before children
            if link.child == "head" or not all_unseen(link.child):
                continue
            pose = self.poses[link.child]
            axis = pose[:3, 2]  # a limb runs along its z axis from its joint
            normal = np.cross(axis, down)
            angle = float(np.arctan2(np.linalg.norm(normal), axis @ down))
            if np.linalg.norm(normal) > 1e-9:
                turn, _ = cv2.Rodrigues(normal / np.linalg.norm(normal) * share * angle)
                pose[:3, :3] = turn @ pose[:3, :3]
            parent = self.poses[link.parent]
            joint = parent[:3, :3] @ link.parent_points.mean(axis=0) + parent[:3, 3]
            pose[:3, 3] = joint - pose[:3, :3] @ link.child_points.mean(axis=0)
            turned.append(link.child)
        return turned

    # -- changes between frames (seed §IV) --

    def reshape(self, shape: BodyShape) -> None:
        """New sizes (another height, other part sizes); the posture is kept.

        The parts are placed again from the torso by the joint angles they had, so the
        joints close up at the new sizes.  Attached objects keep their place on their part.
        """
        posture = self.posture()
        poses = forward_kinematics(shape, posture)
        attached = [link for link in self.links if link.spec is None]
        offsets = {
            link.child: np.linalg.inv(self.poses[link.parent]) @ self.poses[link.child]
            for link in attached
        }
        self.shape = shape
        for name in list(self.parts):
            if name in shape.parts:
                self.parts[name] = shape.parts[name]
        self.links = [_link(shape, j) for j in JOINTS if j.child in self.parts] + attached
        for name in self.parts:
            if name in poses:
                self.poses[name] = poses[name]
        for link in attached:
            self.poses[link.child] = self.poses[link.parent] @ offsets[link.child]

    def attach(
        self,
        name: str,
        parent: str,
        cylinder: Cylinder,
        at: Points,
        weight: float = 4.0,
    ) -> None:
        """Add a rigid part hanging from ``parent`` at ``at`` (parent frame, metres).

        It is joined by an elliptic joint (four bands, seed §V-A) that holds it firmly:
        a thing held in the hand turns with the hand.  Its frame starts parallel to the
        parent's.
        """
        if name in self.parts:
            raise ValueError(f"the model has a part {name!r} already")
        if parent not in self.parts:
            raise ValueError(f"cannot attach {name!r} to {parent!r}: no such part")
        a = max(cylinder.major_top, 0.02)
        bands = np.array([[a, 0, 0], [-a, 0, 0], [0, a, 0], [0, -a, 0]], dtype=float)
        self.parts[name] = cylinder
        self.links.append(
            Link(
                f"{parent}/{name}", parent, name, "elliptic", np.asarray(at) + bands, bands, weight
            )
        )
        self.poses[name] = self.poses[parent] @ transform(np.eye(3), np.asarray(at, dtype=float))

    def remove(self, name: str) -> None:
        """Take a part out of the model with everything hanging from it (not the torso)."""
        if name == "torso" or name not in self.parts:
            why = "it is the root" if name == "torso" else "no such part"
            raise ValueError(f"cannot remove {name!r}: {why}")
        doomed = {name}
        for link in self.links:  # parents come before children
            if link.parent in doomed:
                doomed.add(link.child)
        for part in doomed:
            del self.parts[part]
            del self.poses[part]
        self.links = [link for link in self.links if link.child not in doomed]


def human_model(shape: BodyShape, posture: Posture) -> ArticulatedModel:
    """The ten-part human model of ``shape`` in ``posture``."""
    poses = forward_kinematics(shape, posture)
    return ArticulatedModel(
        shape,
        dict(shape.parts),
        [_link(shape, joint) for joint in JOINTS],
        {name: poses[name] for name in shape.parts},
    )


def rescaled(shape: BodyShape, stature: float) -> BodyShape:
    """``shape`` for a person of ``stature`` metres, of the same class and build."""
    girth = (
        shape.parts["torso"].minor_top
        / body_shape(shape.stature, shape.age_class).parts["torso"].minor_top
    )
    return body_shape(stature, shape.age_class, float(np.clip(girth, 0.8, 1.25)))


def resized(shape: BodyShape, part: str, **sizes: float) -> BodyShape:
    """``shape`` with one part's cylinder changed (``length``, ``major_top``...)."""
    if part not in shape.parts:
        raise ValueError(f"no part {part!r}")
    parts = dict(shape.parts)
    parts[part] = dataclasses.replace(parts[part], **sizes)
    return dataclasses.replace(shape, parts=MappingProxyType(parts))
