"""``hri snapshot KEY FILE``: one frame from the bus, as a picture or a point cloud file.

An ``Image`` is written as PNG (or JPEG) with the ground truth of the same instant drawn
on it: the track ellipses and boxes, the faces with their gaze class and the hands, from
the ``truth/`` topics beside the image's key (``sensors/camera`` → ``sensors/truth/…``),
when the simulated world publishes them.  A ``PointCloud`` is written as PLY.
"""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from common.bus import Bus, resolve
from common.cli import EXIT_INTERRUPTED, EXIT_OK, CliError, _out
from common.messages import Message
from common.messages.perception import Ellipse, Face, Hand, Track2D
from common.messages.sensors import Image, PointCloud

TRUTH: dict[str, type[Message]] = {"tracks": Track2D, "faces": Face, "hands": Hand}
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
COLOURS = {  # BGR
    "person": (255, 200, 0),
    "head": (0, 255, 255),
    "hand_left": (255, 0, 255),
    "hand_right": (0, 128, 255),
    "face": (0, 255, 0),
}


def ellipse_axes(ellipse: Ellipse) -> tuple[tuple[float, float], float]:
    """Semi-axes (pixels) and angle (degrees) of the region a track's ellipse describes.

    V = UᵀU is the covariance of the region's pixels (seed eq. 1); a uniform elliptic
    region of covariance V has semi-axes twice the square roots of V's eigenvalues.
    """
    u = np.array([[ellipse.scale_x, ellipse.skew], [0.0, ellipse.scale_y]])
    values, vectors = np.linalg.eigh(u.T @ u)
    angle = float(np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1])))
    return (2 * float(np.sqrt(values[1])), 2 * float(np.sqrt(values[0]))), angle


def draw_truth(
    bgr: NDArray[np.uint8], truth: dict[str, Message], scale: int = 1
) -> NDArray[np.uint8]:
    """The image enlarged ``scale`` times with tracks, faces and hands drawn on it."""
    import cv2

    out = cv2.resize(bgr, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)

    def box(b: Any, colour: tuple[int, int, int], text: str | None = None) -> None:
        p0 = (round(b.u * scale), round(b.v * scale))
        p1 = (round((b.u + b.width) * scale), round((b.v + b.height) * scale))
        cv2.rectangle(out, p0, p1, colour, 1)
        if text:
            cv2.putText(out, text, (p0[0], max(p0[1] - 3, 10)), cv2.FONT_HERSHEY_SIMPLEX,
                        0.35 * scale, colour, 1, cv2.LINE_AA)  # fmt: skip

    tracks = truth.get("tracks")
    if isinstance(tracks, Track2D):
        for track in tracks.tracks:
            colour = COLOURS.get(track.label or "", (255, 255, 255))
            (a, b), angle = ellipse_axes(track.ellipse)
            centre = (round(track.ellipse.u * scale), round(track.ellipse.v * scale))
            cv2.ellipse(out, centre, (round(a * scale), round(b * scale)), angle, 0, 360, colour, 1)
            if track.box is not None and track.label == "person":
                box(track.box, colour, f"{track.label} {track.id}")
    faces = truth.get("faces")
    if isinstance(faces, Face):
        for face in faces.faces:
            box(face.box, COLOURS["face"], f"face {face.gaze}")
    hands = truth.get("hands")
    if isinstance(hands, Hand):
        for hand in hands.hands:
            if hand.box is not None:
                box(
                    hand.box,
                    COLOURS[f"hand_{hand.side}"] if hand.side != "unknown" else (255, 255, 255),
                )
    return np.asarray(out, dtype=np.uint8)


def pixels_for_file(image: Image) -> NDArray[Any]:
    """The image's pixels in the layout OpenCV writes (BGR, grey, or 16-bit depth)."""
    pixels = image.pixels.to_numpy()
    if image.pixel_format == "rgb8":
        return np.ascontiguousarray(pixels[..., ::-1])
    return pixels


def write_cloud(cloud: PointCloud, path: Path) -> None:
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points.to_numpy().astype(float)))
    if cloud.amplitude is not None:
        grey = cloud.amplitude.to_numpy().astype(float)
        grey = grey / max(float(grey.max()), 1e-9)
        pcd.colors = o3d.utility.Vector3dVector(np.repeat(grey[:, None], 3, axis=1))
    if not o3d.io.write_point_cloud(path, pcd):
        raise OSError(f"cannot write {path}")


def cmd_snapshot(args: argparse.Namespace, bus: Bus, stop: threading.Event) -> int:
    path = Path(args.file)
    suffix = path.suffix.lower()
    if suffix not in (*IMAGE_SUFFIXES, ".ply"):
        raise CliError(f"{path}: write .png, .jpg or .ply (found {suffix or 'no suffix'!r})")
    key = resolve(bus.robot, args.key)
    frames: list[Image | PointCloud] = []
    truth: dict[float, dict[str, Message]] = {}
    lock = threading.Lock()

    def on_frame(message: Message) -> None:
        if isinstance(message, Image | PointCloud):
            with lock:
                frames.append(message)

    bus.subscribe(key, (Image, PointCloud), on_frame, stream=True)
    base = key.rsplit("/", 1)[0]
    if args.truth:
        for name, kind in TRUTH.items():

            def on_truth(message: Message, name: str = name) -> None:
                with lock:
                    truth.setdefault(message.stamp, {})[name] = message

            bus.subscribe(f"{base}/truth/{name}", kind, on_truth, stream=False, capacity=64)
    deadline = time.monotonic() + args.timeout
    chosen: Image | PointCloud | None = None
    settle: float | None = None
    while chosen is None and not stop.is_set():
        now = time.monotonic()
        if now > deadline:
            raise CliError(f"no Image or PointCloud on {key} within {args.timeout:g} s")
        bus.spin_once(0.05)
        with lock:
            if not frames:
                continue
            frame = frames[-1]
            if (
                isinstance(frame, PointCloud)
                or not args.truth
                or len(truth.get(frame.stamp, {})) == len(TRUTH)
            ):
                chosen = frame
            elif settle is None:
                settle = now + 1.0  # the truth of an instant follows its image closely
            elif now > settle:
                chosen = frame  # no truth published for this stream: the image alone
    if chosen is None:
        return EXIT_INTERRUPTED
    if isinstance(chosen, PointCloud):
        if suffix != ".ply":
            raise CliError(f"{key} carries point clouds: write a .ply file, not {suffix}")
        write_cloud(chosen, path)
        count = chosen.points.shape[0]
        _out(f"{path}: {count} points, frame {chosen.frame}, stamp {chosen.stamp:.3f}")
        return EXIT_OK
    if suffix == ".ply":
        raise CliError(f"{key} carries images: write a .png or .jpg file, not .ply")
    import cv2

    found = truth.get(chosen.stamp, {})
    pixels = pixels_for_file(chosen)
    if found and chosen.pixel_format in ("bgr8", "rgb8"):
        pixels = draw_truth(pixels, found, args.scale)
    if not cv2.imwrite(str(path), pixels):
        raise CliError(f"cannot write {path}")
    drawn = ", ".join(sorted(found)) or "no truth"
    size = f"{chosen.width}x{chosen.height} {chosen.pixel_format}"
    _out(f"{path}: {size}, stamp {chosen.stamp:.3f}, {drawn}")
    return EXIT_OK


def add_parser(sub: Any) -> None:
    p = sub.add_parser("snapshot", help="write one camera image (with its truth) or point cloud")
    p.add_argument("key", help="an Image or PointCloud key, e.g. sensors/camera or sensors/tof")
    p.add_argument("file", help="output: .png or .jpg for an image, .ply for a point cloud")
    p.add_argument("--no-truth", dest="truth", action="store_false", help="the image alone")
    p.add_argument("--scale", type=int, default=2, choices=range(1, 9), metavar="N",
                   help="enlarge the drawn image N times (default 2)")  # fmt: skip
    p.add_argument("--timeout", type=float, default=10.0, help="wait this long for a frame (s)")
    p.set_defaults(run=cmd_snapshot)
