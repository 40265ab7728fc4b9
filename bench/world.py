"""The simulated world: cost of one frame of each sensor against its frame budget.

Renders the default scenario at moments with the person in view and times each stream's
frame (rendering, truth and the models of its documents), then encoding those documents.
The baseline is Open3D casting the same rays at the same scene, measured in the same run:
the ratio says what our shading, noise and truth cost on top of the ray casting itself.
The budget is one frame period at the sensor's rate; the live node skips frames above it.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from bench.report import ms, per_call, table
from common.messages import encode
from services.sensors.__main__ import DEFAULT_SCENARIO, load_scenario
from services.sensors.core import World

TIMES = np.linspace(5.5, 11.5, 12)  # waving, then pointing


def _raw_cast(world: World, stream: str) -> float:
    """Seconds for Open3D alone to cast the camera's rays at the frame's meshes."""
    _, stage, _ = world._stage_at(float(TIMES[0]))
    camera = world.tof_camera if stream == "tof" else world.colour_camera(float(TIMES[0]))
    scene = o3d.t.geometry.RaycastingScene()
    for mesh in stage.meshes:
        scene.add_triangles(mesh)
    directions = camera.directions() @ camera.pose[:3, :3].T
    rays = np.hstack([np.broadcast_to(camera.pose[:3, 3], directions.shape), directions])
    tensor = o3d.core.Tensor(rays.astype(np.float32))
    return per_call(lambda: scene.cast_rays(tensor), number=10)


def run() -> str:
    world = World(load_scenario(DEFAULT_SCENARIO), epoch=1.8e9)
    rows = []
    for name, period, render in world.streams():
        if name not in ("tof", "camera", "audio"):
            continue
        cycle = iter(np.tile(TIMES, 1000))

        def frame(render=render, cycle=cycle) -> list:
            world._staged = None  # each frame places the people anew, as live
            return render(float(next(cycle)))

        cost = per_call(frame, number=len(TIMES))
        outputs = frame()
        for _, message in outputs:
            message.source = "sensors"
        encoding = per_call(lambda outputs=outputs: [encode(m) for _, m in outputs], number=5)
        size = sum(len(encode(m)) for _, m in outputs)
        raw = _raw_cast(world, name) if name in ("tof", "camera") else None
        total = cost + encoding
        rows.append([
            name, f"{1 / period:g} Hz", ms(cost), ms(encoding), ms(total),
            f"{total / period:.0%}", ms(raw) if raw else "-",
            f"{cost / raw:.1f}×" if raw else "-", f"{size / 1024:.0f} KiB",
        ])  # fmt: skip
    header = ["stream", "rate", "render + truth", "encode", "frame", "of budget",
              "Open3D cast alone", "ours / cast", "documents"]  # fmt: skip
    return table("Simulated world: one frame per sensor (default scenario)", header, rows)
