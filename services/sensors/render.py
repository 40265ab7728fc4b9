"""Rendering the simulated world by ray casting (Open3D's ``RaycastingScene``).

The room, the furniture and the objects are triangle meshes made once; the people are
the ten degenerate cylinders of :mod:`common.body` placed by forward kinematics each
frame, so the time-of-flight points lie on the very surfaces the fusion service fits.
Both cameras cast one ray per pixel through a pinhole model.  The colour camera shades
each hit (ambient plus a ceiling light, scaled by the scenario's lighting), paints skin
on the face and hands, hair, eyes and mouth on the head, clothes on the body and posters
and shelves on the walls, then adds sensor noise; the time-of-flight camera returns the
radial distance with noise that grows with range, and a reflected amplitude.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from common.body import BodyShape, Cylinder, rotation_y, rotation_z

Array = NDArray[np.float64]
RGB = tuple[float, float, float]

#: Rotation from the optical frame (x right, y down, z forward) of a camera looking along
#: world +x to the world frame: its columns are the optical axes in world coordinates.
OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class Pinhole:
    """A pinhole camera: intrinsics and its optical frame in the world."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    pose: Array  # (4, 4) optical frame → world

    @classmethod
    def looking(
        cls, width: int, height: int, hfov_deg: float, position: Array, pan: float, tilt: float
    ) -> Pinhole:
        """A camera at ``position`` turned by pan (left +) and tilt (up +) from world +x."""
        fx = (width / 2) / np.tan(np.radians(hfov_deg) / 2)
        pose = np.eye(4)
        pose[:3, :3] = rotation_z(pan) @ rotation_y(-tilt) @ OPTICAL
        pose[:3, 3] = position
        return cls(width, height, fx, fx, (width - 1) / 2, (height - 1) / 2, pose)

    def directions(self) -> Array:
        """Unit ray directions in the optical frame, ``(height * width, 3)``, row-major."""
        return _directions(self.width, self.height, self.fx, self.fy, self.cx, self.cy)

    def project(self, points: Array) -> tuple[Array, Array]:
        """Pixel coordinates ``(n, 2)`` of world points and their depth along z, metres."""
        world_to_optical = np.linalg.inv(self.pose)
        local = points @ world_to_optical[:3, :3].T + world_to_optical[:3, 3]
        z = local[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack(
                [self.fx * local[:, 0] / z + self.cx, self.fy * local[:, 1] / z + self.cy], 1
            )
        return uv, z


@functools.lru_cache(maxsize=8)
def _directions(width: int, height: int, fx: float, fy: float, cx: float, cy: float) -> Array:
    v, u = np.mgrid[0:height, 0:width]
    d = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones(u.shape)], axis=-1).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d.flags.writeable = False  # shared by every frame of the camera
    return d


#: Linear radiance (4096 steps in [0, 1]) to 8-bit sRGB-like values, gamma 2.2.
_GAMMA = (np.linspace(0.0, 1.0, 4096) ** (1 / 2.2) * 255.0).astype(np.float32)


@functools.lru_cache(maxsize=4)
def _noise_pool(size: int) -> NDArray[np.float32]:
    pool = np.random.default_rng(size).standard_normal(4 * size, dtype=np.float32)
    pool.flags.writeable = False
    return pool


def _noise_field(size: int, rng: np.random.Generator) -> NDArray[np.float32]:
    """Unit Gaussian pixel noise: a window of a fixed pool at a random offset.

    Drawing fresh numbers for every pixel of every frame costs more than the shading;
    a window four frames long at a random offset looks the same to any tracker.
    """
    pool = _noise_pool(size)
    start = int(rng.integers(0, len(pool) - size))
    return pool[start : start + size]


def linear(rgb: RGB) -> RGB:
    """An sRGB colour (as authored, gamma 2.2) in linear light, where shading adds up."""
    r, g, b = (float(c) ** 2.2 for c in rgb)
    return (r, g, b)


_EYES = linear((0.08, 0.06, 0.05))
_MOUTH = linear((0.45, 0.12, 0.12))
_SHOES = linear((0.05, 0.05, 0.05))


@dataclass
class Surface:
    """What a geometry in the ray-casting scene is, and how it looks.

    Colours are given in sRGB, as authored; the stage keeps them in linear light.

    ``texture`` is an image laid on a plane: texel (row, col) = ((p − origin)·v_axis,
    (p − origin)·u_axis) × ``texels_per_metre``.  A body part carries its person, part
    name, world-to-part transform and the person's colours.
    """

    kind: str
    colour: RGB
    texture: NDArray[np.float32] | None = None
    texture_frame: tuple[Array, Array, Array] | None = None  # origin, u axis, v axis
    texels_per_metre: float = 100.0
    person: int | None = None
    part: str | None = None
    object_id: str | None = None
    to_local: Array | None = None
    looks: dict[str, RGB] = field(default_factory=dict)
    length: float = 0.0
    hand_length: float = 0.0


@functools.lru_cache(maxsize=256)
def frustum_mesh(cylinder: Cylinder, segments: int = 24) -> tuple[Array, NDArray[np.int32]]:
    """A closed triangle mesh of a degenerate cylinder in its own frame.

    Returns vertices ``(2 * segments + 2, 3)`` (ring at z = 0, ring at z = length, the two
    cap centres) and triangles ``(4 * segments, 3)``.
    """
    angle = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    c, s = np.cos(angle), np.sin(angle)
    top = np.stack([cylinder.major_top * c, cylinder.minor_top * s, np.zeros(segments)], 1)
    bottom = np.stack(
        [cylinder.major_bottom * c, cylinder.minor_bottom * s, np.full(segments, cylinder.length)],
        1,
    )
    vertices = np.vstack([top, bottom, [[0, 0, 0]], [[0, 0, cylinder.length]]])
    i = np.arange(segments)
    j = (i + 1) % segments
    n = segments
    triangles = np.vstack(
        [
            np.stack([i, j, n + i], 1),
            np.stack([j, n + j, n + i], 1),
            np.stack([np.full(n, 2 * n), j, i], 1),
            np.stack([np.full(n, 2 * n + 1), n + i, n + j], 1),
        ]
    ).astype(np.int32)
    vertices.flags.writeable = False  # cached: shared by every frame
    triangles.flags.writeable = False
    return vertices, triangles


def to_tensor_mesh(vertices: Array, triangles: NDArray[np.int32]) -> o3d.t.geometry.TriangleMesh:
    mesh = o3d.t.geometry.TriangleMesh()
    mesh.vertex.positions = o3d.core.Tensor.from_numpy(
        np.ascontiguousarray(vertices, dtype=np.float32)
    )
    mesh.triangle.indices = o3d.core.Tensor.from_numpy(
        np.ascontiguousarray(triangles, dtype=np.int32)
    )
    return mesh


def legacy_to_arrays(mesh: o3d.geometry.TriangleMesh) -> tuple[Array, NDArray[np.int32]]:
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.triangles, dtype=np.int32)


def box(size: Array, corner: Array) -> tuple[Array, NDArray[np.int32]]:
    """An axis-aligned box of ``size`` with its lowest corner at ``corner``."""
    vertices, triangles = legacy_to_arrays(o3d.geometry.TriangleMesh.create_box(*size))
    return vertices + corner, triangles


@dataclass
class Hits:
    """What the rays of one camera hit: distance, geometry index and normal per ray."""

    distance: NDArray[np.float32]  # inf where nothing was hit
    geometry: NDArray[np.int64]  # index into the surfaces, -1 where nothing was hit
    normal: NDArray[np.float32]
    points: NDArray[np.float32]  # world hit points, (n, 3)


class Stage:
    """The meshes of one frame, ready to cast rays at."""

    def __init__(self) -> None:
        self.meshes: list[o3d.t.geometry.TriangleMesh] = []
        self.surfaces: list[Surface] = []
        self._scene: o3d.t.geometry.RaycastingScene | None = None

    def add(self, vertices: Array, triangles: NDArray[np.int32], surface: Surface) -> None:
        if self._scene is not None:
            raise RuntimeError("the stage was cast at: make an extended() copy to add to it")
        self.meshes.append(to_tensor_mesh(vertices, triangles))
        texture = surface.texture
        self.surfaces.append(
            replace(
                surface,
                colour=linear(surface.colour),
                texture=None if texture is None else np.power(texture, np.float32(2.2)),
                looks={name: linear(rgb) for name, rgb in surface.looks.items()},
            )
        )

    def extended(self) -> Stage:
        """A copy sharing the meshes made so far (the static ones), to add a frame's people."""
        out = Stage()
        out.meshes, out.surfaces = list(self.meshes), list(self.surfaces)
        return out

    def add_body(
        self, person: int, shape: BodyShape, poses: dict[str, Array], looks: dict[str, RGB]
    ) -> None:
        for part, pose in poses.items():
            vertices, triangles = frustum_mesh(shape.parts[part])
            world = vertices @ pose[:3, :3].T + pose[:3, 3]
            self.add(
                world,
                triangles,
                Surface(
                    "body",
                    looks["shirt"],
                    person=person,
                    part=part,
                    to_local=np.linalg.inv(pose).astype(np.float64),
                    looks=looks,
                    length=shape.parts[part].length,
                    hand_length=shape.hand_length,
                ),
            )

    def cast(self, origin: Array, directions: Array) -> Hits:
        if self._scene is None:  # built once, then shared by both cameras
            self._scene = o3d.t.geometry.RaycastingScene()
            for mesh in self.meshes:
                self._scene.add_triangles(mesh)
        rays = np.hstack([np.broadcast_to(origin, directions.shape), directions]).astype(np.float32)
        result = self._scene.cast_rays(o3d.core.Tensor.from_numpy(rays))
        distance = result["t_hit"].numpy()
        geometry = result["geometry_ids"].numpy().astype(np.int64)
        hit = np.isfinite(distance)
        geometry[~hit] = -1
        points = (origin + directions * np.where(hit, distance, 0.0)[:, None]).astype(np.float32)
        return Hits(distance, geometry, result["primitive_normals"].numpy(), points)


# -- the colour camera ---------------------------------------------------------------


@dataclass(frozen=True)
class ColourFrame:
    """A rendered colour image and, per pixel, what it shows."""

    bgr: NDArray[np.uint8]  # (height, width, 3)
    geometry: NDArray[np.int64]  # (height, width) surface index, -1 for nothing
    skin: NDArray[np.bool_]  # (height, width) face or hand skin
    face: NDArray[np.bool_]  # (height, width) skin of the front of a head


def _paint_body(
    surface: Surface, local: Array
) -> tuple[Array, NDArray[np.bool_], NDArray[np.bool_]]:
    """Colours of hits on one body part (part-frame points), with skin and face masks."""
    looks, part, length = surface.looks, surface.part or "", surface.length
    n = len(local)
    colour = np.tile(np.asarray(looks["shirt"]), (n, 1))
    skin = np.zeros(n, bool)
    face = np.zeros(n, bool)
    z = local[:, 2] / max(length, 1e-9)
    if part == "head":
        # angle from the face direction (+y), positive to the person's right (+x)
        around = np.arctan2(local[:, 0], local[:, 1])
        front = np.abs(around) < np.radians(75)
        neck = z < 0.18
        skin = neck | (front & (z < 0.78))
        face = front & (z >= 0.18) & (z < 0.78)
        colour[:] = looks["hair"]
        colour[skin] = looks["skin"]
        eyes = face & (np.abs(z - 0.6) < 0.05) & (np.abs(np.abs(around) - 0.45) < 0.16)
        mouth = face & (np.abs(z - 0.34) < 0.035) & (np.abs(around) < 0.35)
        brows = face & (np.abs(z - 0.69) < 0.02) & (np.abs(np.abs(around) - 0.45) < 0.22)
        colour[eyes | brows] = _EYES
        colour[mouth] = _MOUTH
    elif part.startswith("lower_arm"):
        hand = local[:, 2] > length - surface.hand_length
        skin = hand
        colour[hand] = looks["skin"]
    elif part.startswith("upper_leg"):
        colour[:] = looks["trousers"]
    elif part.startswith("lower_leg"):
        colour[:] = looks["trousers"]
        colour[z > 0.92] = _SHOES
    return colour, skin, face


def shade_colour(
    stage: Stage,
    camera: Pinhole,
    light: Array,
    intensity: float,
    noise: float,
    rng: np.random.Generator,
) -> ColourFrame:
    """Render the colour image seen by ``camera`` with a point ``light`` at ``intensity``."""
    directions = camera.directions() @ camera.pose[:3, :3].T
    hits = stage.cast(camera.pose[:3, 3], directions)
    n = len(directions)
    skin = np.zeros(n, bool)
    face = np.zeros(n, bool)
    # Plain surfaces in one look-up; only textured ones and body parts need their own pass.
    palette = np.array([s.colour for s in stage.surfaces] + [(0.0, 0.0, 0.0)], np.float32)
    colour = palette[hits.geometry]
    present = np.bincount(hits.geometry + 1, minlength=len(stage.surfaces) + 1)[1:]
    for index, surface in enumerate(stage.surfaces):
        if not present[index] or (surface.texture is None and surface.kind != "body"):
            continue
        rows = np.flatnonzero(hits.geometry == index)
        points = hits.points[rows]
        if surface.kind == "body" and surface.to_local is not None:
            local = points @ surface.to_local[:3, :3].T + surface.to_local[:3, 3]
            colour[rows], skin[rows], face[rows] = _paint_body(surface, local)
        elif surface.texture is not None and surface.texture_frame is not None:
            origin, u_axis, v_axis = surface.texture_frame
            rel = points - origin
            tex = surface.texture
            col = np.clip(
                (rel @ u_axis * surface.texels_per_metre).astype(int), 0, tex.shape[1] - 1
            )
            row = np.clip(
                (rel @ v_axis * surface.texels_per_metre).astype(int), 0, tex.shape[0] - 1
            )
            colour[rows] = tex[row, col]
    # Lambert shading from a point light, plus ambient; normals may face either way.
    to_light = light.astype(np.float32) - hits.points
    normal = hits.normal
    facing = np.sign(np.einsum("ij,ij->i", directions.astype(np.float32), normal))
    lambert = -facing * np.einsum("ij,ij->i", normal, to_light)
    lambert /= np.sqrt(np.einsum("ij,ij->i", to_light, to_light))
    np.clip(lambert, 0.0, 1.0, out=lambert)
    radiance = colour * (intensity * (0.35 + 0.65 * lambert))[:, None]
    radiance[hits.geometry < 0] = 0.0
    srgb = _GAMMA[np.clip(radiance * 4095.0, 0, 4095).astype(np.intp)]
    if noise > 0:
        srgb += _noise_field(srgb.size, rng).reshape(srgb.shape) * np.float32(noise)
    rgb = np.clip(np.rint(srgb), 0, 255).astype(np.uint8)
    shape2 = (camera.height, camera.width)
    return ColourFrame(
        bgr=np.ascontiguousarray(rgb[:, ::-1].reshape(*shape2, 3)),
        geometry=hits.geometry.reshape(shape2),
        skin=skin.reshape(shape2),
        face=face.reshape(shape2),
    )


# -- the time-of-flight camera --------------------------------------------------------


@dataclass(frozen=True)
class DepthFrame:
    """Time-of-flight points (optical frame), amplitudes, and the surface of each point."""

    points: NDArray[np.float32]  # (n, 3)
    amplitude: NDArray[np.float32]  # (n,)
    geometry: NDArray[np.int64]  # (n,)


def cast_depth(
    stage: Stage,
    camera: Pinhole,
    min_range: float,
    max_range: float,
    noise: float,
    rng: np.random.Generator,
) -> DepthFrame:
    """The point cloud of the time-of-flight camera, points inside its measuring range."""
    optical = camera.directions()
    directions = optical @ camera.pose[:3, :3].T
    hits = stage.cast(camera.pose[:3, 3], directions)
    distance = hits.distance.astype(float)
    # range noise of ~1 cm at 1 m, growing with distance as the returned signal weakens
    measured = distance + rng.normal(0.0, 1.0, distance.shape) * noise * (0.5 + 0.5 * distance)
    keep = np.isfinite(distance) & (measured >= min_range) & (measured <= max_range)
    albedo = np.array([np.mean(s.colour) * 0.8 + 0.2 for s in stage.surfaces] + [0.0])
    cosine = np.abs(np.sum(hits.normal.astype(float) * directions, axis=1))
    amplitude = albedo[hits.geometry] * cosine / np.maximum(distance, min_range) ** 2
    return DepthFrame(
        points=(optical[keep] * measured[keep, None]).astype(np.float32),
        amplitude=np.clip(amplitude[keep], 0.0, 1.0).astype(np.float32),
        geometry=hits.geometry[keep],
    )
