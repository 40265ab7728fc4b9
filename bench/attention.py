"""Person attention: the seed's experiments with the voice validation and the person memory.

Each trial runs the simulated world in a closed loop with the perception service's parts
(no bus): every 0.1 s audio chunk goes through the speaker localisation, every 15 Hz
camera frame through the face finder, and both through :class:`PersonAttention`, whose
head turns go back to the world's pan-tilt head.  People, places, statures, skins, shirts
and voices are drawn from a seeded generator per trial; people stand 1.6–2.5 m away
(nearer, a tall person's face is above the view of a camera that does not tilt to faces).
The protocols (seed lines 4540–4640):

* **Fig. 8, a call from out of view**: Anna stands in front of the robot and greets it;
  Bert, 35–75° to one side (the camera sees ±25°), calls it up to three times, 3 s apart.
  Success: his voice trusted (and he grounded) at the first call, by the second, by the third.
* **Fig. 7, showing an object**: the head leaves a trusted, standing Anna for 4 s (60–80°
  away, as when she shows an object) and comes back.  Success: she is grounded again as the
  same person within 3 s.
* **Fig. 9, attention shifts**: Anna and Bert, too far apart to be seen at once, have both
  greeted the robot; the head shifts between them every 5 s (the seed's "basic attention
  functionality").  Success per shift: the person looked at is grounded again, same id.
* **Fig. 12, a person who left**: the head leaves Anna; she walks away meanwhile; the head
  returns to her place up to three times, 7 s apart.  Counted: the returns until the
  memory forgets her.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bench.report import table
from common.messages.sensors import AudioChunk, CameraCommand, CameraInfo, Image
from services.perception.attention import (
    Anchor,
    PersonAttention,
    Settings,
    Validation,
    angle_between,
    pan_towards,
    percept_of,
    view_of_camera,
)
from services.perception.core import Perception
from services.perception.speakers import SpeakerLocalizer
from services.sensors.core import World
from services.sensors.scenario import parse_scenario

CAMERA_RATE = 15.0
AUDIO_CHUNK = 0.1
#: How near the truth a person or a voice must be to be the one scored: the memory's gate.
GATE = Settings().gate
#: Not skin_dark: the face finder's intensity band (from 0.3) misses it, and these
#: experiments are of the memory (see bench/NOTES.md).
SKINS = ("skin_light", "skin_medium")
SHIRTS = ("orange", "navy", "green", "grey", "purple", "red", "white", "black")
CALL = "Robot, look at me"
#: When the head returns to the place of the person who left (Fig. 12).
RETURNS = (8.0, 15.0, 22.0)


@dataclass
class Snapshot:
    """What the attention knows after one camera frame."""

    t: float
    persons: list[tuple[int, Anchor, float, bool]]  # id, state, azimuth, trusted
    trusted: list[float]  # azimuths of the trusted sources


@dataclass
class Trial:
    """One run of the world: the scenario, how long, and the head's scripted turns."""

    scenario: dict[str, Any]
    seconds: float
    turns: list[tuple[float, float]] = field(default_factory=list)  # (t, world azimuth)
    head_free: bool = False  # whether the attention may turn the head itself


def run_trial(trial: Trial) -> list[Snapshot]:
    """The closed loop of world and person attention, one snapshot per camera frame."""
    world = World(parse_scenario(trial.scenario, trial.scenario["name"]))
    perception, localizer = Perception(), SpeakerLocalizer()
    attention = PersonAttention(microphones=localizer.geometry)
    turns = sorted(trial.turns)
    camera: CameraInfo | None = None
    snapshots = []
    n_frames, n_chunks = int(trial.seconds * CAMERA_RATE), int(trial.seconds / AUDIO_CHUNK)
    events = sorted([(k / CAMERA_RATE, "camera") for k in range(n_frames)]
                    + [(k * AUDIO_CHUNK, "audio") for k in range(n_chunks)])  # fmt: skip
    for t, sensor in events:
        while turns and turns[0][0] <= t and camera is not None:
            _, azimuth = turns.pop(0)
            _turn(world, camera, azimuth, t)
        if sensor == "audio":
            chunk = dict(world.audio(t))["audio"]
            assert isinstance(chunk, AudioChunk)
            sources = localizer.locate(chunk.samples.to_numpy() / 32768.0, chunk.sample_rate)
            attention.hear(t, [s.azimuth for s in sources])
            continue
        out = dict(world.camera(t))
        image, info = out["camera"], out["camera/info"]
        assert isinstance(image, Image) and isinstance(info, CameraInfo)
        camera = info
        seen = perception.update(t, image.pixels.to_numpy())
        view = view_of_camera(camera)
        faces = [percept_of(camera, face) for face in seen.faces]
        target = attention.see(t, view, faces, head_free=trial.head_free)
        if target is not None:
            _turn(world, camera, target, t)
        snapshots.append(
            Snapshot(
                t,
                [(p.id, p.state, p.azimuth, p.trusted) for p in attention.memory.persons_],
                [s.azimuth for s in attention.validator.sources_ if s.state is Validation.TRUSTED],
            )
        )
    return snapshots


def _turn(world: World, camera: CameraInfo, azimuth: float, t: float) -> None:
    pan = pan_towards(camera, azimuth)
    world.command(CameraCommand(stamp=t, id=f"turn-{t:.2f}", pan=pan, tilt=camera.tilt or 0.0), t)


# -- the scenarios --


def _person(rng: np.random.Generator, pid: int, name: str, azimuth: float, distance: float,
            script: list[dict[str, Any]]) -> dict[str, Any]:  # fmt: skip
    return {
        "id": pid,
        "name": name,
        "stature": round(float(rng.uniform(1.58, 1.92)), 2),
        "voice": round(float(rng.uniform(100.0, 240.0)), 1),
        "skin": SKINS[int(rng.integers(len(SKINS)))],
        "shirt": SHIRTS[int(rng.integers(len(SHIRTS)))],
        "start": [round(distance * np.cos(azimuth), 3), round(distance * np.sin(azimuth), 3)],
        "script": script,
    }


def _room(name: str, seed: int, people: list[dict[str, Any]]) -> dict[str, Any]:
    # the table stands behind the robot: nothing on it is in any view here
    return {"name": name, "seed": seed, "table": {"centre": [-2.0, 0.0], "size": [0.8, 1.0]},
            "people": people}  # fmt: skip


def _idle(seconds: float, say: str | None = None) -> dict[str, Any]:
    step: dict[str, Any] = {"activity": "idle", "face": "robot", "duration": seconds}
    return step | ({"say": say} if say else {})


#: Metres from the robot: nearer, a tall person's face is above the camera's view (the head
#: does not tilt to faces).
NEAR, FAR = 1.6, 2.5


def _front(rng: np.random.Generator) -> tuple[float, float]:
    return float(np.radians(rng.uniform(-10.0, 10.0))), float(rng.uniform(NEAR, FAR))


def call_trial(seed: int) -> Trial:
    rng = np.random.default_rng(seed)
    side = 1 if seed % 2 else -1
    bert = side * np.radians(rng.uniform(35.0, 75.0))
    anna = _person(
        rng, 1, "anna", *_front(rng), [_idle(0.5), _idle(2.5, "Hello robot"), _idle(20.0)]
    )
    calls = [_idle(3.0, CALL) for _ in range(3)]
    bert_spec = _person(
        rng, 2, "bert", bert, float(rng.uniform(NEAR, FAR)), [_idle(3.0), *calls, _idle(5.0)]
    )
    return Trial(_room(f"call-{seed}", seed, [anna, bert_spec]), 13.0, head_free=True)


def object_trial(seed: int) -> Trial:
    rng = np.random.default_rng(seed)
    azimuth, distance = _front(rng)
    anna = _person(
        rng, 1, "anna", azimuth, distance, [_idle(0.5), _idle(2.0, "Hello robot"), _idle(20.0)]
    )
    away = azimuth + (1 if seed % 2 else -1) * np.radians(rng.uniform(60.0, 80.0))
    return Trial(_room(f"object-{seed}", seed, [anna]), 11.0, [(3.0, away), (7.0, azimuth)])


def shift_trial(seed: int) -> Trial:
    rng = np.random.default_rng(seed)
    anna_at, bert_at = np.radians(rng.uniform(-55.0, -35.0)), np.radians(rng.uniform(35.0, 55.0))
    anna = _person(rng, 1, "anna", anna_at, float(rng.uniform(NEAR, FAR)),
                   [_idle(0.5), _idle(2.5, "Hello robot"), _idle(40.0)])  # fmt: skip
    bert = _person(rng, 2, "bert", bert_at, float(rng.uniform(NEAR, FAR)),
                   [_idle(5.5), _idle(2.5, "Hello robot"), _idle(40.0)])  # fmt: skip
    # Anna first, Bert when he greets, then five shifts 5 s apart
    turns = [(0.0, anna_at), (5.0, bert_at)] + [
        (10.0 + 5.0 * k, anna_at if k % 2 == 0 else bert_at) for k in range(5)
    ]
    return Trial(_room(f"shift-{seed}", seed, [anna, bert]), 35.0, turns)


def leave_trial(seed: int) -> Trial:
    rng = np.random.default_rng(seed)
    azimuth, distance = _front(rng)
    side = 1 if seed % 2 else -1
    exit_at = [round(distance * 0.3, 2), round(side * 3.2, 2)]
    anna = _person(rng, 1, "anna", azimuth, distance,
                   [_idle(0.5), _idle(2.0, "Hello robot"), _idle(1.0),
                    {"activity": "walk", "to": exit_at}, _idle(30.0)])  # fmt: skip
    away = azimuth - side * np.radians(70.0)  # away from where she goes
    turns = [(3.0, away)]
    for back in RETURNS:  # back to her place for 4.5 s, then away again
        turns += [(back, azimuth), (back + 4.5, away)]
    return Trial(_room(f"leave-{seed}", seed, [anna]), RETURNS[-1] + 4.5, turns)


# -- the scores --


def _truth_azimuths(trial: Trial) -> dict[int, float]:
    return {p["id"]: float(np.arctan2(p["start"][1], p["start"][0]))
            for p in trial.scenario["people"]}  # fmt: skip


def _grounded_at(snapshot: Snapshot, azimuth: float) -> int | None:
    for pid, state, at, _ in snapshot.persons:
        if state is Anchor.GROUNDED and angle_between(at, azimuth) <= GATE:
            return pid
    return None


def score_call(trial: Trial, snapshots: list[Snapshot]) -> int | None:
    """The call (1–3) by which Bert's voice is trusted and he is grounded, or None."""
    bert = _truth_azimuths(trial)[2]
    for s in snapshots:
        trusted = any(angle_between(a, bert) <= GATE for a in s.trusted)
        if trusted and _grounded_at(s, bert) is not None and s.t >= 3.0:
            return min(int((s.t - 3.0) // 3.0) + 1, 3)
    return None


def _kept_on_return(snapshots: list[Snapshot], azimuth: float, back: float, before: float) -> bool:
    """Whether the person grounded at ``azimuth`` just ``before`` the head left is grounded
    again, same id, within 3 s of the head's return at ``back``."""
    who = next((_grounded_at(s, azimuth) for s in reversed(snapshots) if s.t < before), None)
    if who is None:
        return False
    return any(_grounded_at(s, azimuth) == who for s in snapshots if back <= s.t <= back + 3.0)


def score_object(trial: Trial, snapshots: list[Snapshot]) -> bool:
    return _kept_on_return(snapshots, _truth_azimuths(trial)[1], 7.0, 3.0)


def score_shifts(trial: Trial, snapshots: list[Snapshot]) -> list[bool]:
    """Per shift: the person looked at again is the one the head left 5 s before."""
    truth = _truth_azimuths(trial)
    return [
        _kept_on_return(snapshots, truth[1] if k % 2 == 0 else truth[2], t, t - 5.0)
        for k, t in enumerate(10.0 + 5.0 * k for k in range(5))
    ]


def score_leave(trial: Trial, snapshots: list[Snapshot]) -> int | None:
    """Returns to her place until the memory holds nobody there (None: never forgotten)."""
    anna = _truth_azimuths(trial)[1]
    for k, back in enumerate(RETURNS):
        after = [s for s in snapshots if back + 4.0 <= s.t < back + 4.5]
        if after and all(
            not any(angle_between(at, anna) <= GATE for _, _, at, _ in s.persons) for s in after
        ):
            return k + 1
    return None


# -- the report --


def _trials(make: Callable[[int], Trial], seeds: range) -> list[tuple[Trial, list[Snapshot]]]:
    trials = [make(seed) for seed in seeds]
    with ProcessPoolExecutor(max_workers=2) as pool:
        return list(zip(trials, pool.map(run_trial, trials), strict=True))


def _percent(hits: int, total: int) -> str:
    return f"{100.0 * hits / total:.0f} % ({hits}/{total})"


def run() -> str:
    out = ["## Person attention (issue 7)\n", __doc__.split("\n\n")[1] + "\n",
           __doc__.split("\n\n")[2] + "\n"]  # fmt: skip
    calls = [score_call(t, s) for t, s in _trials(call_trial, range(20))]
    out.append(table(
        "Fig. 8: a call from out of view, 20 trials (voice trusted and the caller grounded)",
        ["", "seed", "ours"],
        [["at the first call", "70 %", _percent(sum(c == 1 for c in calls), len(calls))],
         ["by the second call", "90 %",
          _percent(sum(c is not None and c <= 2 for c in calls), len(calls))],
         ["by the third call", "100 %", _percent(sum(c is not None for c in calls), len(calls))]],
    ))  # fmt: skip
    kept = [score_object(t, s) for t, s in _trials(object_trial, range(100, 111))]
    shifts = [ok for t, s in _trials(shift_trial, range(200, 204)) for ok in score_shifts(t, s)]
    out.append(table(
        "Figs. 7 and 9: the person memory keeps people out of view",
        ["", "seed", "ours"],
        [["Fig. 7: tracked again after an object was shown (11 trials)", "91 % (10/11)",
          _percent(sum(kept), len(kept))],
         ["Fig. 9: relocated after an attention shift (20 shifts)", "90 % (18/20)",
          _percent(sum(shifts), len(shifts))]],
    ))  # fmt: skip
    returns = [score_leave(t, s) for t, s in _trials(leave_trial, range(300, 320))]
    found = [r for r in returns if r is not None]
    out.append(table(
        "Fig. 12: returns to the place of a person who left until she is forgotten (20 trials)",
        ["", "seed", "ours"],
        [["mean returns", "1.05", f"{np.mean(found):.2f}" if found else "-"],
         ["never forgotten (within 3 returns)", "-", str(len(returns) - len(found))]],
    ))  # fmt: skip
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
