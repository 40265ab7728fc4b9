"""Fusion: the VooDoo evaluations of the seed on the simulated sequences.

- **The 100 sequences** (seed Table I, lines 4015–4035): the ten movements of the fusion
  data set (point, walk, wave, shake hands, bow, clap, sit, kick, flap, call) by five
  people (adult man and woman, a tall man, a youngster, a child), twice each, tracked with
  the ToF cloud and the face and hand rays as the node runs them (``--cues truth``: the
  rays through the faces and hands the rendered image shows, a perfect skin detector).
  The seed judged each sequence by eye; here each is classified from the joint-position
  error e(t), the mean distance of the 14 joints of :data:`JOINTS` from the truth:
  **lost (0)** when e(t) stays above :data:`LOST` for :data:`LOST_TIME` or more (or the
  person is not found within it), **good (2)** when the 95th percentile of e(t) is at most
  :data:`GOOD`, **acceptable (1)** otherwise.
- **The fusion comparison** (seed Fig. 4): the bow and wave sequences tracked with the
  cloud alone, the rays alone (started from the first frame's detection) and both; the
  mean error of each body part's distal joint.  The wave once more as the seed's "fast
  waving": its people at the fastest and widest a simulated person moves
  (:data:`FAST_WAVE`).
- **Speed**: the full loop (document to observation, predict, fit) on one core on the
  19,840-point frames, at 10 iterations and as it runs; beside one rigid Open3D ICP of
  the same points, 10 iterations, as a baseline; and the latency from a cloud's arrival to
  its body model on a real bus.  A frame's fits are the body's and the refit of each
  poorly seen limb; its iterations and the time per iteration count them all.
- **Plausibility**: the checker on bodies of the four age classes (statures across each
  range, builds 0.85–1.2, postures within the joint limits; their sizes exact, and with
  2 cm of noise as the cloud measures them) and on broken ones (a head, an arm,
  shoulders out of proportion; joints past their limits): right is plausible and of its
  class, or implausible.
"""

from __future__ import annotations

import copy
import itertools
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import open3d as o3d

from bench.report import percentile, table
from common.body import AGE_CLASSES, AgeClass, body_shape, feature_points, forward_kinematics
from common.body import JOINTS as BODY_JOINTS
from common.messages.body import BodyModel
from common.messages.sensors import PointCloud
from common.messages.truth import ActivityLabel
from services.fusion.core import BodyTracker, Observation, Settings, observation_of
from services.fusion.plausibility import Measurements, PlausibilityChecker
from services.sensors.core import World
from services.sensors.datasets import Sequence, fusion_set
from services.sensors.scenario import parse_scenario
from tests.conftest import ROOT, System, service_table, wait_for

JOINTS = (
    "head_centre", "vc7", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist",
    "r_wrist", "l_hip", "r_hip", "l_knee", "r_knee", "l_ankle", "r_ankle",
)  # fmt: skip
GOOD = 0.08  # metres: 95th percentile of e(t) for a good sequence
LOST = 0.20  # metres: e(t) above this ...
LOST_TIME = 1.0  # ... for this long (seconds) is a lost track
RATE = 15.0
#: Each part's error is its distal joint's (left and right together).
PART_JOINTS = {
    "head": ("head_centre",), "torso": ("vc7",), "upper arms": ("l_elbow", "r_elbow"),
    "lower arms": ("l_wrist", "r_wrist"), "upper legs": ("l_knee", "r_knee"),
    "lower legs": ("l_ankle", "r_ankle"),
}  # fmt: skip
MODES = ("3D only", "2D only", "fused")
#: The fastest and widest a simulated person moves: a wave of about 3 Hz.
FAST_WAVE = {"speed": 1.6, "amplitude": 1.4}
HAND_OFF = 0.15  # metres: a wrist this far from the truth has lost the hand


@dataclass(frozen=True)
class Frame:
    observation: Observation
    truth: dict[str, np.ndarray]
    label: ActivityLabel


def frames_of(sequence: Sequence) -> Iterator[Frame]:
    """A one-person sequence's frames at 15 Hz: the observation as the fusion node makes
    it, the joint truth and the activity label."""
    world = World(parse_scenario(sequence.scenario, sequence.name))
    for k in range(int(world.duration * RATE)):
        t = k / RATE
        tof, camera = dict(world.tof(t)), dict(world.camera(t))
        observation = observation_of(
            tof["tof"], tof["tof/info"], camera["truth/faces"], camera["truth/hands"],
            camera["camera/info"],
        )  # fmt: skip
        ((actor, frame, _),) = world.people_at(t)
        shape = actor.subject.shape
        truth = feature_points(shape, forward_kinematics(shape, frame.posture))
        yield Frame(observation, truth, tof["truth/activity"])  # type: ignore[arg-type]


Errors = list[dict[str, float] | None]
Results = dict[str, dict[str, tuple[Errors, list[bool]]]]


def _track(frames: list[Frame], mode: str) -> tuple[Errors, list[bool]]:
    """Per frame, each joint's error (None while nobody is tracked), and per tracked frame
    whether the plausibility checker found it plausible."""
    lost_never = Settings(lost_frames=10**9)
    tracker = BodyTracker(lost_never if mode == "2D only" else None)
    out: Errors = []
    plausible: list[bool] = []
    for frame in frames:
        seen = frame.observation
        if mode == "3D only":
            seen = replace(seen, features=())
        elif mode == "2D only" and tracker.model_ is not None:
            seen = replace(seen, points=np.zeros((0, 3)))
        tracker.predict(seen.stamp)
        estimate = tracker.update(seen)
        if estimate is None or estimate.lost:
            out.append(None)
            continue
        mine = feature_points(estimate.model.shape, estimate.model.poses)
        out.append({j: float(np.linalg.norm(mine[j] - frame.truth[j])) for j in JOINTS})
        plausible.append(estimate.check.verdict == "plausible")
    return out, plausible


def _mean(errors: dict[str, float]) -> float:
    """e(t): the mean error of a frame's joints."""
    return float(np.mean(list(errors.values())))


def classify(errors: Errors) -> int:
    """Lost (0), acceptable (1) or good (2), by the thresholds of the module's docstring."""
    e = np.array([_mean(x) if x else np.inf for x in errors])
    run = 0
    for bad in e > LOST:
        run = run + 1 if bad else 0
        if run >= LOST_TIME * RATE:
            return 0
    return 2 if np.percentile(e, 95) <= GOOD else 1


def _evaluate(sequence: Sequence) -> tuple[str, dict[str, tuple[Errors, list[bool]]]]:
    frames = list(frames_of(sequence))
    compared = sequence.name.split("-")[0] in ("bow", "wave", "fastwave")
    modes = MODES if compared else ("fused",)
    return sequence.name, {mode: _track(frames, mode) for mode in modes}


def _sequences(sequences: list[Sequence]) -> Results:
    with ProcessPoolExecutor(2) as pool:
        return dict(pool.map(_evaluate, sequences))


def fast_waves() -> list[Sequence]:
    """The wave sequences with their people waving at :data:`FAST_WAVE`."""
    out = []
    for sequence in fusion_set():
        if sequence.name.startswith("wave-"):
            scenario = copy.deepcopy(sequence.scenario)
            scenario["people"][0].update(FAST_WAVE)
            out.append(replace(sequence, name="fast" + sequence.name, scenario=scenario))
    return out


# -- speed -------------------------------------------------------------------------------


def _speed() -> list[list[str]]:
    name = "wave-subject-m-0"
    sequence = next(s for s in fusion_set() if s.name == name)
    world = World(parse_scenario(sequence.scenario, name))
    documents = []
    for k in range(45):
        tof, camera = dict(world.tof(k / RATE)), dict(world.camera(k / RATE))
        documents.append((tof["tof"], tof["tof/info"], camera))
    rows = []
    for label, settings in (
        ("VooDoo, 10 iterations", Settings(criteria=replace(Settings().criteria, min_change=0.0))),
        ("VooDoo, as it runs", Settings()),
    ):
        tracker = BodyTracker(settings)
        costs, iterations, fits = [], [], []
        for cloud, info, camera in documents:
            start = time.perf_counter()
            seen = observation_of(
                cloud, info, camera["truth/faces"], camera["truth/hands"], camera["camera/info"]
            )
            tracker.predict(seen.stamp)
            estimate = tracker.update(seen)
            costs.append(time.perf_counter() - start)
            assert estimate is not None
            iterations.append(estimate.iterations + sum(estimate.refits))
            fits.append(1 + len(estimate.refits))
        # the first frame finds the person
        rows.append((label, costs[1:], iterations[1:], fits[1:]))
    # baseline: one rigid point-to-point ICP of the same points (the body's surroundings)
    tracker = BodyTracker()
    seen = observation_of(*documents[0][:2])
    tracker.update(seen)
    assert tracker.model_ is not None
    centre = tracker.model_.poses["torso"][:3, 3]
    clouds = []
    for cloud, info, _ in documents:
        points = observation_of(cloud, info).points
        near = points[np.linalg.norm(points[:, :2] - centre[:2], axis=1) < 0.8]
        clouds.append(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(near)))
    criteria = o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=10)
    estimation = o3d.pipelines.registration.TransformationEstimationPointToPoint()
    base = []
    for before, after in itertools.pairwise(clouds):
        start = time.perf_counter()
        o3d.pipelines.registration.registration_icp(
            after, before, 0.1, np.eye(4), estimation, criteria
        )
        base.append(time.perf_counter() - start)
    baseline = float(np.median(base))
    out = [["rigid ICP (Open3D), 10 iterations, baseline", f"{len(clouds[0].points)} points",
            f"{1 / baseline:.0f}", "1", "10", f"{baseline * 1e3 / 10:.2f} ms", "1.0×",
            "-"]]  # fmt: skip
    for label, costs, iterations, fits in rows:
        per_frame = float(np.median(costs))
        out.append([
            label, "19,840 points", f"{1 / per_frame:.0f}", f"{np.mean(fits):.1f}",
            f"{np.mean(iterations):.1f} ({min(iterations)}–{max(iterations)})",
            f"{per_frame * 1e3 / np.mean(iterations):.2f} ms", f"{per_frame / baseline:.1f}×",
            "≥ 60 fps at 10 iterations" if "10" in label else "seed: 10–14 Hz, 3–15 iterations",
        ])  # fmt: skip
    return out


def _latency() -> list[str]:
    """A cloud's arrival to its body model, on a real bus (sensors and fusion, truth cues)."""
    scenario = ROOT / "deploy" / "scenarios" / "bow-and-wave.toml"
    with tempfile.TemporaryDirectory() as folder:
        system = System(
            Path(folder),
            service_table("sensors", "services.sensors", "--scenario", str(scenario))
            + service_table("fusion", "services.fusion", "--cues", "truth"),
        )
        bus = system.client("bench")
        try:
            wait_for(lambda: {"sensors", "fusion"} <= bus.alive(), timeout=60)
            clouds: dict[float, float] = {}
            bodies: dict[float, float] = {}

            def on_cloud(cloud: PointCloud) -> None:
                clouds[cloud.stamp] = time.perf_counter()

            def on_body(body: BodyModel) -> None:
                bodies[body.stamp] = time.perf_counter()

            bus.subscribe(bus.key("sensors", "tof"), PointCloud, on_cloud, stream=False)
            bus.subscribe(bus.key("fusion", "body"), BodyModel, on_body, stream=False)
            end = time.monotonic() + 20.0
            while time.monotonic() < end:
                bus.spin_once(0.01)
        finally:
            bus.close()
            system.stop()
    delays = [bodies[s] - clouds[s] for s in bodies if s in clouds]
    return [f"{len(delays)}/{len(clouds)}", f"{percentile(delays, 50) * 1e3:.1f} ms",
            f"{percentile(delays, 99) * 1e3:.1f} ms"]  # fmt: skip


# -- plausibility ---------------------------------------------------------------------------


def _measured(
    age: AgeClass, stature: float, build: float, rng: np.random.Generator, noise: float = 0.02
) -> Measurements:
    """A body of the class as the tracker measures it: ``noise`` (metres) on every length."""
    shape = body_shape(stature, age, build)

    def noisy(length: float) -> float:
        return length + rng.normal(0.0, noise)

    arms_and_legs = ("torso", "upper_arm_left", "upper_arm_right", "upper_leg_left",
                     "upper_leg_right")  # fmt: skip
    return Measurements(
        stature=noisy(stature),
        head=noisy(shape.parts["head"].length),
        shoulder_width=noisy(shape.shoulder_width),
        segments={name: noisy(shape.parts[name].length) for name in arms_and_legs},
        angles={j.name: 0.8 * rng.uniform(j.limits[:, 0], j.limits[:, 1]) for j in BODY_JOINTS},
    )


BROKEN = {
    "head twice as high": lambda m: replace(m, head=2 * m.head),
    "upper arm 1.6× long": lambda m: replace(
        m, segments={**m.segments, "upper_arm_left": 1.6 * m.segments["upper_arm_left"]}
    ),
    "shoulders 1.6× wide": lambda m: replace(m, shoulder_width=1.6 * m.shoulder_width),
    "elbow bent 40° backwards": lambda m: replace(
        m, angles={**m.angles, "elbow_left": np.array([-np.radians(40), 0.0, 0.0])}
    ),
    "knee bent 40° backwards": lambda m: replace(
        m, angles={**m.angles, "knee_right": np.array([-np.radians(40), 0.0, 0.0])}
    ),
}


def _plausibility() -> list[list[str]]:
    rng = np.random.default_rng(5)
    checker = PlausibilityChecker()
    rows = []
    for age, spec in AGE_CLASSES.items():
        low, high = spec.stature
        shares = []
        for noise in (0.0, 0.02):
            right = total = 0
            for stature in np.linspace(low, high, 10):
                for build in (0.85, 1.0, 1.2):
                    check = checker.check(_measured(age, float(stature), build, rng, noise))
                    total += 1
                    right += check.verdict == "plausible" and check.age_class == age
            shares.append(f"{right / total:.2f}")
        rows.append([f"{age} ({low:.2f}–{high:.2f} m)", f"{total}", *shares])
    for label, breaking in BROKEN.items():
        right = total = 0
        for age, spec in AGE_CLASSES.items():
            for stature in np.linspace(*spec.stature, 5):
                check = checker.check(breaking(_measured(age, float(stature), 1.0, rng)))
                total += 1
                right += check.verdict == "implausible"
        rows.append([f"broken: {label}", f"{total}", "-", f"{right / total:.2f}"])
    return rows


def _comparison(results: Results, fast: Results) -> str:
    """The Fig. 4 table: each part's error per movement and cues, and how often a hand is
    lost (the worse wrist more than :data:`HAND_OFF` off)."""
    rows = []
    for movement, runs in (("bow", results), ("wave", results), ("fast wave", fast)):
        prefix = movement.replace(" ", "") + "-"
        for mode in MODES:
            per_frame = [x for n, m in runs.items() if n.startswith(prefix)
                         for x in m[mode][0]]  # fmt: skip
            tracked = [x for x in per_frame if x]
            cells = [
                f"{np.mean([np.mean([x[j] for j in joints]) for x in tracked]) * 100:.1f}"
                if tracked
                else "-"
                for joints in PART_JOINTS.values()
            ]
            off = np.mean([max(x["l_wrist"], x["r_wrist"]) > HAND_OFF for x in tracked])
            rows.append([movement, mode, *cells, f"{off:.0%}", f"{len(tracked)}/{len(per_frame)}"])
    return table(
        "Fusion comparison (seed Fig. 4): mean error of each part's distal joint, cm",
        ["movement", "cues", *PART_JOINTS, f"a hand over {HAND_OFF * 100:.0f} cm off",
         "frames tracked"],
        rows,
    )  # fmt: skip


# -- the report -----------------------------------------------------------------------------


def run() -> str:
    results = _sequences(fusion_set())
    fast = _sequences(fast_waves())
    classes = [classify(modes["fused"][0]) for modes in results.values()]
    counts = [classes.count(c) for c in (0, 1, 2)]
    out = "## Body model fusion (issue 5)\n\n" + table(
        "Fusion: the 100 sequences (seed Table I; lost 0 / acceptable 1 / good 2)",
        ["", "lost (0)", "acceptable (1)", "good (2)", "mean", "goal"],
        [
            ["seed (VooDoo, by eye)", "5", "32", "63", "1.58", "-"],
            ["ours (fused, by the joint error)", *map(str, counts),
             f"{np.mean(classes):.2f}", "none lost, ≥ 90 good"],
        ],
    )  # fmt: skip
    by_movement: dict[str, list[int]] = {}
    for name, c in zip(results, classes, strict=True):
        by_movement.setdefault(name.split("-")[0], []).append(c)
    rows = []
    for movement, cs in by_movement.items():
        errors = [_mean(x) for n, m in results.items() if n.startswith(movement + "-")
                  for x in m["fused"][0] if x]  # fmt: skip
        checks = [c for n, m in results.items() if n.startswith(movement + "-")
                  for c in m["fused"][1]]  # fmt: skip
        rows.append([movement, *(str(cs.count(c)) for c in (0, 1, 2)),
                     f"{np.median(errors) * 100:.1f} cm", f"{np.mean(checks):.2f}"])  # fmt: skip
    out += "\n" + table(
        "Fusion: the 100 sequences by movement (10 each)",
        ["movement", "lost", "acceptable", "good", "median e(t)", "plausible frames"],
        rows,
    )
    out += "\n" + _comparison(results, fast)
    out += "\n" + table(
        "Fusion speed (one core; the seed: 10–14 Hz on a 3.2 GHz Pentium 4)",
        ["loop", "frame", "frames per second", "fits per frame", "iterations per frame",
         "per iteration", "time ratio", "target"],
        _speed(),
    )  # fmt: skip
    out += "\n" + table(
        "Fusion latency: a cloud's arrival to its body model (bus, sensors and fusion, 20 s)",
        ["clouds with a body", "p50", "p99"],
        [_latency()],
    )
    out += "\n" + table(
        "Plausibility checker: share classified correctly",
        ["bodies", "n", "right, exact sizes", "right, 2 cm of noise"],
        _plausibility(),
    )
    return out
