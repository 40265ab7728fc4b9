"""Fusion on a real bus: the tracked body of the simulated person, bad input, new settings.

The sensors play a person who stands, then waves, and fusion fits its body model to the
ToF cloud and the ground truth's face and hand cues (``--cues truth``).
"""

from __future__ import annotations

import numpy as np
import pytest

from common.arrays import Array
from common.messages import encode
from common.messages.body import BodyModel
from common.messages.config import ConfigAck, TrackerConfig
from common.messages.error import Error
from common.messages.perception import Hand, HandEntry, Point2
from common.messages.sensors import PointCloud
from tests.conftest import ROOT, WORLD, System, service_table, spinning, wait_for
from tests.integration.test_sensors import Collector

pytestmark = WORLD

# Bert of bow-and-wave, standing long enough for fusion to find him however long the
# start takes on a loaded machine (found while waving, his raised arm hides the head the
# age class is read from), then waving.
SCENARIO = f"""base = "{ROOT / "deploy" / "scenarios" / "bow-and-wave.toml"}"
name = "stand-and-wave"
duration = 40.0
[[people]]
id = 1
name = "bert"
stature = 1.78
start = [2.5, -0.2]
[[people.script]]
activity = "idle"
face = "robot"
duration = 30.0
[[people.script]]
activity = "wave"
face = "robot"
"""


@pytest.fixture(scope="module")
def fusion(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fusion")
    scenario = folder / "stand-and-wave.toml"
    scenario.write_text(SCENARIO)
    system = System(
        folder,
        service_table("sensors", "services.sensors", "--scenario", str(scenario))
        + service_table("fusion", "services.fusion", "--cues", "truth"),
    )
    probe = system.client("probe")
    wait_for(lambda: {"sensors", "fusion"} <= probe.alive(), timeout=60)
    yield system
    probe.close()
    system.stop()


def _joints(body: BodyModel) -> dict[str, np.ndarray]:
    """Where the joints are: each part's origin is its proximal joint (the torso's, the pelvis)."""
    return {part.name: part.pose.to_matrix()[:3, 3] for part in body.parts}


def test_the_body_is_tracked_with_confidences_close_to_the_truth(fusion):
    with fusion.client() as bus:
        bodies, truths = Collector(), Collector()
        bus.subscribe(bus.key("fusion", "body"), BodyModel, bodies, stream=False, capacity=256)
        bus.subscribe(
            bus.key("sensors", "truth", "body"), BodyModel, truths, stream=False, capacity=256
        )
        with spinning(bus):
            wait_for(lambda: len(bodies.snapshot()) >= 40, 60)
        assert bus.errors_sent == 0
    truth = {t.stamp: t for t in truths.snapshot()}
    settled = bodies.snapshot()[10:]  # the first frames after the start may still converge
    tracked = [b for b in settled if b.stamp in truth and not b.lost]
    assert len(tracked) >= 20
    errors = []
    for body in tracked:
        mine, true = _joints(body), _joints(truth[body.stamp])
        errors.append(np.mean([np.linalg.norm(mine[p] - true[p]) for p in mine]))
        assert {p.name for p in body.parts} == {p.name for p in truth[body.stamp].parts}
        torso = next(p for p in body.parts if p.name == "torso")
        assert torso.confidence > 0.3 and torso.support > 100
        assert 1 <= body.iterations <= 40
    assert np.median(errors) < 0.10, errors  # live, from wherever in the script it starts
    # every frame is of an adult; the checker flags a share of the live frames' joint
    # angles (a shoulder's twist, a knee overstretched): most frames pass
    verdicts = [(b.plausibility.verdict, b.plausibility.age_class) for b in tracked]
    assert {age for _, age in verdicts} == {"adult"}
    assert verdicts.count(("plausible", "adult")) >= 0.5 * len(verdicts), [
        b.plausibility.failed_rule for b in tracked
    ]
    assert abs(tracked[-1].height - 1.78) < 0.05


def _cloud(points: np.ndarray) -> bytes:
    cloud = PointCloud(
        stamp=1.0, source="tester", frame="tof", width=160, height=124,
        min_range=0.5, max_range=7.5, points=Array.from_numpy(points.astype(np.float32)),
    )  # fmt: skip
    return encode(cloud)


FOUR = np.array([[0.0, 0.0, 2.0], [0.1, 0.0, 2.0], [0.0, 0.1, 2.0], [0.1, 0.1, 2.0]])


@pytest.mark.parametrize(
    ("document", "reason"),
    [
        (_cloud(np.zeros((0, 3))), "no points"),
        (_cloud(np.where(FOUR > 0.05, np.nan, FOUR)), "not finite"),
        # 4 × 3 floats read as 6 × 2: the schema's shape type wants three columns
        (_cloud(FOUR).replace(b'shape="4 3"', b'shape="6 2"'), "shape"),
    ],
    ids=["empty", "nan", "wrong-shape"],
)
def test_a_bad_cloud_is_refused_and_the_track_goes_on(fusion, document, reason):
    with fusion.client() as bus:
        errors, bodies = Collector(), Collector()
        bus.subscribe(bus.key("fusion", "error"), Error, errors, stream=False)
        bus.subscribe(bus.key("fusion", "body"), BodyModel, bodies, stream=False)
        bad = bus.publisher(bus.key("sensors", "tof"), stream=False)
        with spinning(bus):
            wait_for(lambda: bodies.snapshot(), 30)
            bad.wait_for_subscribers(5)

            def refused() -> bool:
                bad.put_bytes(document)  # again: a stream keeps only the newest clouds
                return any(reason in e.reason for e in errors.snapshot())

            wait_for(refused, 15, every=0.2)
            after = len(bodies.snapshot())
            wait_for(lambda: len(bodies.snapshot()) >= after + 5, 15)
    assert not bodies.snapshot()[-1].lost


def test_a_hand_at_no_pixel_is_refused(fusion):
    hand = Hand(
        stamp=0.0,
        source="tester",
        frame="camera",
        hands=[HandEntry(id=1, side="left", confidence=1.0, centre=Point2(u=3.0, v=10.0))],
    )
    document = encode(hand).replace(b'u="3.0"', b'u="NaN"')
    with fusion.client() as bus:
        errors = Collector()
        bus.subscribe(bus.key("fusion", "error"), Error, errors, stream=False)
        bad = bus.publisher(bus.key("sensors", "truth", "hands"), stream=False)
        with spinning(bus):
            bad.wait_for_subscribers(5)

            def sent_and_refused() -> list[Error]:
                bad.put_bytes(document)  # again: a stream keeps only the newest hands
                return [e for e in errors.snapshot() if "NaN" in e.reason]

            refused = wait_for(sent_and_refused, 15, every=0.2)
    assert refused[0].key.endswith("sensors/truth/hands")


def test_settings_from_above_bound_the_iterations(fusion):
    with fusion.client() as bus:
        bodies = Collector()
        bus.subscribe(bus.key("fusion", "body"), BodyModel, bodies, stream=False, capacity=256)
        config = bus.publisher(bus.key("fusion", "config"), stream=False)
        with spinning(bus):
            config.wait_for_subscribers(5)
            wait_for(lambda: bodies.snapshot(), 30)
            config.put(TrackerConfig(stamp=0.0, target="fusion", max_iterations=2))
            wait_for(lambda: [b for b in bodies.snapshot() if b.iterations <= 2], 15)
            settled = len(bodies.snapshot())
            wait_for(lambda: len(bodies.snapshot()) >= settled + 5, 15)
            seen = bodies.snapshot()
            config.put(TrackerConfig(stamp=0.0, target="fusion", max_iterations=10))
    # a new person's first fit (from the key pose) takes the tracker's own first_iterations
    same_track = [
        b for a, b in zip(seen[settled - 1 :], seen[settled:], strict=False) if a.person == b.person
    ]
    assert same_track and all(b.iterations <= 2 for b in same_track)


def test_a_stature_from_above_rescales_the_body_and_is_acknowledged(fusion):
    with fusion.client() as bus:
        bodies, acks, errors = Collector(), Collector(), Collector()
        bus.subscribe(bus.key("fusion", "body"), BodyModel, bodies, stream=False, capacity=256)
        bus.subscribe(bus.key("fusion", "config", "ack"), ConfigAck, acks, stream=False)
        bus.subscribe(bus.key("fusion", "error"), Error, errors, stream=False)
        config = bus.publisher(bus.key("fusion", "config"), stream=False)
        with spinning(bus):
            config.wait_for_subscribers(5)
            wait_for(lambda: [b for b in bodies.snapshot() if not b.lost], 30)
            config.put(TrackerConfig(stamp=0.0, target="fusion", id="tall", stature=1.70))
            config.put(TrackerConfig(stamp=0.0, target="activity", id="elsewhere"))
            config.put(TrackerConfig(stamp=0.0, target="fusion", id="a-child", stature=1.0))
            wait_for(lambda: len(acks.snapshot()) >= 3, 15)
            wait_for(lambda: [b for b in bodies.snapshot() if abs(b.height - 1.70) < 1e-6], 15)
    answers = {a.corr: a for a in acks.snapshot()}
    assert answers["tall"].applied
    assert not answers["elsewhere"].applied and "activity" in answers["elsewhere"].reason
    assert not answers["a-child"].applied and "adult" in answers["a-child"].reason
    assert {e.corr for e in errors.snapshot()} >= {"elsewhere", "a-child"}
    last = bodies.snapshot()[-1]
    assert abs(last.height - 1.70) < 1e-6  # the refused 1.0 m changed nothing
    torso = next(p for p in last.parts if p.name == "torso")
    assert torso.length == pytest.approx(0.30 * 1.70, rel=0.01)  # adult proportions
