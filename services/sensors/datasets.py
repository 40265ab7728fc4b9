"""``python -m services.sensors.datasets`` (``make data``): the data sets of the evaluations.

Each set is a list of sequences; each sequence a scenario rendered by the simulated world
into an MCAP recording of the streams its evaluation reads, deterministically from its
seed (same seed, same bytes), with a fixed epoch so that a file does not depend on when it
was made.  The sets follow the seed's protocols:

- ``activity``: the 11 activities of Table I × 2 subjects (one male, one female) × 10
  sequences, each labelled frame by frame (seed lines 6670–6720): body truth only, as the
  seed's motion-capture data; and as many of pointing.  Each performance stands between
  two spells of idling, which the seed's protocol leaves out and a running recogniser
  must stay quiet on.
- ``tracking``: colour images with ground-truth ellipses for the 2D trackers under clutter,
  occlusion by a passing person, an illumination change, sudden motion, two people and a
  close head (seed lines 3375–3520).
- ``fusion``: the ten movements of the VooDoo evaluation (point, walk, wave, shake hands,
  bow, clap, sit, kick, flap, call) by five people, twice each: 100 sequences of
  time-of-flight clouds with the body truth and the face and hand truth of the camera
  (without its images) (seed lines 4015–4035).
- ``oas``: the scenarios of ``deploy/scenarios/oas-*.toml``, every stream.

Files go to ``<out>/<set>/<sequence>.mcap`` with an ``index.json`` per set naming each
sequence, its labels and its scenario.  A sequence whose file exists with the same
scenario, rendered by the same code, is not rendered again.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from common.messages import encode
from common.recording import Recorder
from services.sensors.__main__ import load_scenario
from services.sensors.core import Stream, World
from services.sensors.motions import TABLE_I
from services.sensors.scenario import Scenario, parse_scenario

log = logging.getLogger("services.sensors.datasets")

#: Stamp of world time 0 in every data set (2027-01-15): files do not depend on the day.
EPOCH = 1_800_000_000.0
ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "deploy" / "scenarios"
#: The code a recording's bytes depend on: a change to it renders the data sets again.
_RENDERER = hashlib.sha256(
    b"".join(
        (ROOT / name).read_bytes()
        for name in ("common/body.py", *(f"services/sensors/{m}.py" for m in
                     ("audio", "core", "motions", "render", "scenario")))
    )
).hexdigest()  # fmt: skip


@dataclass(frozen=True)
class Sequence:
    """One sequence of a set: its scenario, the streams recorded, and its labels."""

    name: str
    scenario: dict[str, Any]
    streams: tuple[str, ...]
    labels: dict[str, Any] = field(default_factory=dict)

    def digest(self) -> str:
        """Changes with the scenario, the streams and the code that renders them."""
        text = json.dumps([self.scenario, self.streams, _RENDERER], sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# -- people ---------------------------------------------------------------------------

MALE: dict[str, Any] = {
    "name": "subject-m",
    "stature": 1.80,
    "build": 1.05,
    "speed": 0.95,
    "amplitude": 1.05,
    "handedness": 0.06,
    "voice": 120.0,
    "shirt": "navy",
    "trousers": "denim",
}
FEMALE: dict[str, Any] = {
    "name": "subject-f",
    "stature": 1.66,
    "build": 0.9,
    "speed": 1.1,
    "amplitude": 0.95,
    "handedness": 0.18,
    "voice": 210.0,
    "shirt": "red",
    "trousers": "black",
    "hair": "hair_blond",
}
FUSION_PEOPLE: tuple[dict[str, Any], ...] = (
    MALE,
    FEMALE,
    {
        "name": "tall",
        "stature": 1.95,
        "build": 1.15,
        "speed": 0.85,
        "shirt": "grey",
        "skin": "skin_dark",
    },
    {
        "name": "youngster",
        "stature": 1.55,
        "age_class": "youngster",
        "speed": 1.25,
        "shirt": "green",
        "trousers": "grey",
        "skin": "skin_medium",
    },
    {
        "name": "child",
        "stature": 1.2,
        "age_class": "child",
        "build": 0.9,
        "speed": 1.3,
        "amplitude": 1.1,
        "shirt": "yellow",
        "voice": 280.0,
    },
)
#: The ten movements of the VooDoo evaluation.
FUSION_MOVEMENTS = (
    "point",
    "walk",
    "wave",
    "handshake",
    "bow",
    "clap",
    "sit",
    "kick",
    "flap",
    "call",
)

_BODY_TRUTH = ("truth",)
_CLOUD = ("tof", "camera-truth")
_IMAGES = ("camera",)
_EVERYTHING = ("tof", "camera", "audio", "objects")


def _room(seed: int, name: str, **extra: Any) -> dict[str, Any]:
    base = {
        "name": name,
        "seed": seed,
        "table": {"centre": [2.4, 1.2], "size": [0.8, 1.0]},
        "objects": [
            {"id": "cup-blue", "type": "cup", "colour": "blue", "position": [2.2, 0.9]},
            {"id": "box-white", "type": "box", "colour": "white", "position": [2.3, 1.3]},
        ],
    }
    return base | extra


def _performer(person: dict[str, Any], activity: str, rep: int, pid: int = 1) -> dict[str, Any]:
    """A person at 2.5 m facing the robot, doing one activity (a walk comes from 5 m)."""
    step: dict[str, Any] = {"activity": activity}
    start = [2.5, -0.2 + 0.05 * (rep % 3)]
    if activity == "walk":
        start = [4.8, 0.3 - 0.1 * (rep % 4)]
        step["to"] = [1.9, 0.0]
    elif activity == "point":
        step |= {"target": "cup-blue", "duration": 2.0}
    return {"id": pid, **person, "start": start, "script": [step]}


def _chair_for(scenario: dict[str, Any]) -> None:
    """A chair behind a person who sits down, facing the way they face (the robot)."""
    person = scenario["people"][0]
    if any(step["activity"] == "sit" for step in person["script"]):
        x, y = person["start"]
        scenario["chairs"] = [{"centre": [x + 0.2, y], "heading": 90.0}]


def activity_set() -> list[Sequence]:
    """Table I's activities and pointing, each between two spells of standing idle (1–1.6 s):
    the frames a recogniser must stay quiet on."""
    out = []
    for a, activity in enumerate((*TABLE_I, "point")):
        for s, person in enumerate((MALE, FEMALE)):
            for rep in range(10):
                name = f"{activity}-{person['name'][-1]}-{rep:02d}"
                performer = _performer(person, activity, rep)
                performer["script"] = [
                    {"activity": "idle", "duration": 1.0 + 0.2 * (rep % 4)},
                    *performer["script"],
                    {"activity": "idle", "duration": 1.0 + 0.2 * ((rep + 2) % 4)},
                ]
                scenario = _room(1000 * s + 10 * a + rep, name, people=[performer])
                _chair_for(scenario)
                out.append(
                    Sequence(
                        name,
                        scenario,
                        _BODY_TRUTH,
                        {"activity": activity, "subject": person["name"], "repetition": rep},
                    )
                )
    return out


#: The two people the tracking set is played by: each sequence is recorded with each.
TRACKING_WALKERS: tuple[dict[str, Any], ...] = (
    {"name": "walker", "stature": 1.75, "shirt": "purple"},
    {"name": "walker-b", "stature": 1.68, "shirt": "grey", "trousers": "black",
     "skin": "skin_medium", "speed": 1.1},
)  # fmt: skip


def tracking_set() -> list[Sequence]:
    """The hard cases of the seed's person tracking (Zivkovic §6.2, LAAS lines 3375–3520):
    clutter, an occluding passer-by, a change of light, sudden motion, two people crossing,
    a close head; each 16 s, played by each of :data:`TRACKING_WALKERS`, who crosses the
    view back and forth and stays in it."""
    crossing = [
        {"activity": "walk", "to": [2.8, 0.8]},
        {"activity": "wave", "face": "robot"},
        {"activity": "walk", "to": [2.8, -0.8]},
        {"activity": "walk", "to": [2.8, 0.6]},
        {"activity": "walk", "to": [2.8, -0.6]},
    ]
    out = []
    for rep, walker in enumerate(TRACKING_WALKERS):
        cases: dict[str, dict[str, Any]] = {
            "clutter": {
                "room": {"clutter": 320},
                "people": [{"id": 1, **walker, "start": [2.8, -0.8], "script": crossing}],
            },
            "occlusion": {
                "people": [
                    {
                        "id": 1,
                        **walker,
                        "start": [3.2, -0.1],
                        "script": [{"activity": "wave", "cycles": 24}],
                    },
                    *(
                        {
                            "id": 2 + k,
                            "name": f"passer-{k}",
                            "stature": 1.7,
                            "shirt": "black",
                            "start": [1.8, side],
                            "enter": enter,
                            "script": [{"activity": "walk", "to": [1.8, -side]}],
                        }
                        for k, (side, enter) in enumerate(((-1.6, 1.5), (1.6, 8.0)))
                    ),
                ]
            },
            "illumination": {
                "lighting": [
                    [0, 1.0],
                    [2.5, 1.0],
                    [3.5, 0.35],
                    [6.5, 0.35],
                    [7.5, 1.3],
                    [11.0, 1.3],
                    [12.0, 0.6],
                ],
                "people": [{"id": 1, **walker, "start": [2.8, -0.8], "script": crossing}],
            },
            "sudden-motion": {
                "people": [
                    {
                        "id": 1,
                        **walker,
                        "speed": 1.6,
                        "start": [2.6, -0.8],
                        "script": [
                            {"activity": "walk", "to": [2.6, 0.8]},
                            {"activity": "walk", "to": [2.6, -0.8]},
                            {"activity": "idle", "duration": 1.0},
                            {"activity": "walk", "to": [2.6, 0.8]},
                            {"activity": "walk", "to": [2.6, -0.6]},
                            {"activity": "walk", "to": [2.6, 0.6]},
                        ],
                    }
                ]
            },
            "two-people": {
                "people": [
                    {
                        "id": 1,
                        **walker,
                        "start": [3.0, -0.8],
                        "script": [
                            {"activity": "walk", "to": [3.0, 0.8]},
                            {"activity": "walk", "to": [3.0, -0.8]},
                            {"activity": "walk", "to": [3.0, 0.8]},
                        ],
                    },
                    {
                        "id": 2,
                        **FEMALE,
                        "start": [2.4, 0.8],
                        "script": [
                            {"activity": "walk", "to": [2.4, -0.8]},
                            {"activity": "walk", "to": [2.4, 0.8]},
                            {"activity": "walk", "to": [2.4, -0.8]},
                        ],
                    },
                ]
            },
            "close-head": {
                "people": [
                    {
                        "id": 1,
                        **walker,
                        "start": [1.1, 0.0],
                        "script": [
                            {"activity": "idle", "face": "robot", "duration": 2.0},
                            {"activity": "bow"},
                            {"activity": "call"},
                            {"activity": "wave"},
                            {"activity": "bow"},
                        ],
                    }
                ]
            },
        }
        for i, (name, case) in enumerate(cases.items()):
            scenario = _room(2000 + 10 * rep + i, f"tracking-{name}-{rep}", duration=16.0, **case)
            labels = {"condition": name, "walker": walker["name"]}
            out.append(Sequence(f"tracking-{name}-{rep}", scenario, _IMAGES, labels))
    return out


def fusion_set() -> list[Sequence]:
    out = []
    for m, movement in enumerate(FUSION_MOVEMENTS):
        for p, person in enumerate(FUSION_PEOPLE):
            for rep in range(2):
                name = f"{movement}-{person['name']}-{rep}"
                scenario = _room(
                    3000 + 100 * m + 10 * p + rep, name, people=[_performer(person, movement, rep)]
                )
                _chair_for(scenario)
                out.append(
                    Sequence(
                        name, scenario, _CLOUD, {"movement": movement, "person": person["name"]}
                    )
                )
    return out


def oas_set() -> list[Sequence]:
    out = []
    for path in sorted(SCENARIOS.glob("oas-*.toml")):
        scenario = load_scenario(path).model_dump(mode="json")
        out.append(Sequence(path.stem, scenario, _EVERYTHING, {"scenario": path.name}))
    return out


SETS: dict[str, Callable[[], list[Sequence]]] = {
    "activity": activity_set,
    "tracking": tracking_set,
    "fusion": fusion_set,
    "oas": oas_set,
}


# -- rendering -----------------------------------------------------------------------


def streams_of(world: World, names: tuple[str, ...]) -> list[Stream]:
    """The world's streams by name.

    Two more: ``truth``, the body, activity and gesture truth alone (no cloud), and
    ``camera-truth``, everything the camera stream publishes but the image itself (the
    2D face and hand cues a fusion evaluation needs, without a gigabyte of pixels).
    """
    by_name = {name: (name, period, render) for name, period, render in world.streams()}
    out = []
    for name in names:
        if name == "truth":
            out.append(("truth", 1.0 / world.scenario.tof.rate, lambda t: world.truth(t)))
        elif name == "camera-truth":
            _, period, _ = by_name["camera"]
            out.append((name, period, lambda t: [o for o in world.camera(t) if o[0] != "camera"]))
        else:
            out.append(by_name[name])
    return out


def render(
    sequence: Sequence, path: Path, robot: str = "biron", span: tuple[float, float] | None = None
) -> dict[str, int]:
    """Render one sequence (or the ``span`` of world time) into ``path``; documents per key."""
    scenario: Scenario = parse_scenario(sequence.scenario, sequence.name)
    world = World(scenario, epoch=EPOCH)
    start, end = span or (0.0, world.duration)
    seq: dict[str, int] = {}
    partial = path.with_suffix(".part")
    partial.unlink(missing_ok=True)
    with Recorder(partial, robot, created_ns=int(EPOCH * 1e9)) as recorder:
        for t, outputs in world.frames(end, streams_of(world, sequence.streams), start):
            for topic, message in outputs:
                message.seq = seq[topic] = seq.get(topic, 0) + 1
                message.source = "sensors"
                when = round((EPOCH + t) * 1e9)
                recorder.write(f"sensors/{topic}", encode(message), when, when, type(message))
    partial.replace(path)
    return seq


def samples() -> list[tuple[Sequence, tuple[float, float] | None]]:
    """The small recordings committed in recordings/, and the span of each."""
    default = load_scenario(SCENARIOS / "default.toml").model_dump(mode="json")
    wave = next(s for s in activity_set() if s.name == "wave-m-00")
    return [
        (Sequence("sample-default", default, _EVERYTHING), (5.6, 6.2)),  # Anna waves
        (Sequence("sample-activity-wave", wave.scenario, wave.streams), None),
    ]


def _render_one(job: tuple[Sequence, Path]) -> tuple[str, dict[str, int]]:
    sequence, path = job
    return sequence.name, render(sequence, path)


def generate(names: list[str], out: Path, workers: int) -> None:
    for name in names:
        directory = out / name
        directory.mkdir(parents=True, exist_ok=True)
        sequences = SETS[name]()
        index_path = directory / "index.json"
        old = json.loads(index_path.read_text()) if index_path.exists() else {}
        done = {e["name"]: e for e in old.get("sequences", []) if (directory / e["file"]).exists()}
        todo = [s for s in sequences if done.get(s.name, {}).get("digest") != s.digest()]
        log.info("%s: %d sequences, %d to render", name, len(sequences), len(todo))
        counts: dict[str, dict[str, int]] = {}
        jobs = [(s, directory / f"{s.name}.mcap") for s in todo]
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for done_name, count in pool.map(_render_one, jobs):
                counts[done_name] = count
                log.info("%s/%s: %d documents", name, done_name, sum(count.values()))
        entries = []
        for s in sequences:
            entry = done.get(s.name, {}) if s.name not in counts else {}
            entries.append(
                {
                    "name": s.name,
                    "file": f"{s.name}.mcap",
                    "digest": s.digest(),
                    "labels": s.labels,
                    "streams": list(s.streams),
                    "documents": counts.get(s.name, entry.get("documents", {})),
                    "scenario": s.scenario,
                }
            )
        index = {"set": name, "epoch": EPOCH, "sequences": entries}
        index_path.write_text(json.dumps(index, indent=1, sort_keys=True) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.sensors.datasets", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(os.environ.get("HRI_DATA", "data")),
        help="output folder (default: data/, or $HRI_DATA)",
    )
    parser.add_argument(
        "--sets",
        default=",".join(SETS),
        help=f"comma-separated, of {', '.join(SETS)} (default: all)",
    )
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="processes rendering at once"
    )
    parser.add_argument(
        "--samples", type=Path, metavar="DIR", help="write the small sample recordings to DIR"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level="INFO", format="%(asctime)s %(message)s", stream=sys.stderr)
    names = [n.strip() for n in args.sets.split(",") if n.strip()]
    unknown = [n for n in names if n not in SETS]
    if unknown:
        parser.error(f"unknown set(s) {', '.join(unknown)}; the sets are {', '.join(SETS)}")
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, found {args.workers}")
    if args.samples is not None:
        for sequence, span in samples():
            path = args.samples / f"{sequence.name}.mcap"
            count = render(sequence, path, span=span)
            log.info(
                "%s: %d documents, %.1f MB", path, sum(count.values()), path.stat().st_size / 1e6
            )
        return 0
    generate(names, args.out, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
