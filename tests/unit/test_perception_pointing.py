"""Condensation-based trajectory recognition (seed lines 7420–7550) on synthetic trajectories.

Each trajectory is the hand's speed (pixels per frame) and change of direction (radians
per frame), as the recogniser takes it: a pointing gesture drawn from the pointing model
scaled in amplitude and time, a wave, a hand at rest.  The context area is tried with a
hand at (100, 100) pointing along the image's u axis (direction 0 rad).
"""

from __future__ import annotations

import numpy as np

from services.perception.pointing import POINTING, Recognition, TrajectoryRecognizer

HAND = (100.0, 100.0)
AHEAD = (180.0, 100.0)  # 80 px along the pointing direction: inside the context area
BEHIND = (20.0, 100.0)  # 80 px against it
ASIDE = (100.0, 180.0)  # 80 px at 90° to it
SEEDS = range(10)
LEAD, HOLD = 10, 8  # frames of rest before and after the gesture
LATE = 5  # frames after the gesture's end by which it must be recognised


def pointing(amplitude: float = 6.0, rate: float = 1.2) -> tuple[np.ndarray, np.ndarray]:
    """The pointing model's speed and turn, ``amplitude`` times larger and ``rate`` faster."""
    frames = int(np.ceil((POINTING.length - 1) / rate)) + 1
    phase, index = np.arange(frames) * rate, np.arange(POINTING.length)
    return amplitude * np.interp(phase, index, POINTING.speed), np.interp(
        phase, index, POINTING.turn
    )


def at_rest(frames: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A hand held still: speed about 0.3 px per frame, the direction of the jitter random."""
    return np.abs(0.3 + rng.normal(0.0, 0.1, frames)), rng.normal(0.0, 0.3, frames)


def gesture(amplitude: float = 6.0) -> tuple[np.ndarray, np.ndarray, int]:
    """Rest, a pointing gesture, rest; and the frame the gesture ends in."""
    rng = np.random.default_rng(100)
    lead, (speed, turn), hold = at_rest(LEAD, rng), pointing(amplitude), at_rest(HOLD, rng)
    end = LEAD + len(speed) - 1
    return np.concatenate([lead[0], speed, hold[0]]), np.concatenate([lead[1], turn, hold[1]]), end


def run(
    speed: np.ndarray,
    turn: np.ndarray,
    seed: int = 0,
    objects: list[tuple[str, tuple[float, float]]] | None = None,
) -> list[Recognition | None]:
    recognizer = TrajectoryRecognizer(seed=seed)
    return [recognizer.update(s, t, HAND, 0.0, objects) for s, t in zip(speed, turn, strict=True)]


def first_pointing(found: list[Recognition | None]) -> tuple[int, Recognition] | None:
    return next(
        ((k, r) for k, r in enumerate(found) if r is not None and r.model == "pointing"), None
    )


def test_pointing_at_an_unknown_object_is_recognised_by_the_end_of_the_gesture():
    speed, turn, end = gesture()
    for seed in SEEDS:
        first = first_pointing(run(speed, turn, seed))
        assert first is not None, f"seed {seed}: not recognised"
        # measured: in the frame the gesture ends or the next (known object: always the former)
        assert end - 3 <= first[0] <= end + LATE, f"seed {seed}: frame {first[0]}, end {end}"


def test_pointing_at_a_known_object_is_recognised_by_the_end_of_the_gesture():
    speed, turn, end = gesture()
    for seed in SEEDS:
        first = first_pointing(run(speed, turn, seed, [("cup", AHEAD)]))
        assert first is not None, f"seed {seed}: not recognised"
        assert end - 3 <= first[0] <= end + LATE, f"seed {seed}: frame {first[0]}, end {end}"


def test_a_wave_is_waving_and_never_pointing():
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        speed = 8.0 + rng.normal(0.0, 0.5, 48)
        turn = np.tile([0.0, 0.0, 0.0, np.pi], 12) + rng.normal(0.0, 0.1, 48)
        models = {r.model for r in run(speed, turn, seed) if r is not None}
        assert models == {"waving"}, f"seed {seed}: {models}"


def test_a_hand_at_rest_is_not_pointing():
    for seed in SEEDS:
        speed, turn = at_rest(60, np.random.default_rng(seed))
        found = run(speed, turn, seed, [("cup", AHEAD)])
        assert first_pointing(found) is None, f"seed {seed}"


def test_the_object_in_the_context_area_is_the_one_pointed_at():
    speed, turn, _ = gesture()
    first = first_pointing(run(speed, turn, objects=[("cup", AHEAD)]))
    assert first is not None
    assert first[1].object == "cup" and first[1].object_probability > 0.3


def test_an_object_behind_the_hand_is_not_pointed_at():
    speed, turn, _ = gesture()
    for seed in SEEDS:
        found = run(speed, turn, seed, [("cup", BEHIND)])
        pointed = [r for r in found if r is not None and r.model == "pointing"]
        assert pointed and all(r.object is None for r in pointed), f"seed {seed}: {pointed}"


def test_of_two_objects_the_one_inside_the_context_area_is_pointed_at():
    speed, turn, _ = gesture()
    for seed in SEEDS:
        found = run(speed, turn, seed, [("aside", ASIDE), ("cup", AHEAD)])
        pointed = [r for r in found if r is not None and r.model == "pointing"]
        assert pointed and all(r.object == "cup" for r in pointed), f"seed {seed}: {pointed}"


def test_the_object_pointed_at_is_the_one_ahead_when_the_gesture_ends():
    speed, turn, end = gesture()
    objects = [("near", (100.0, 150.0)), ("cup", AHEAD)]
    start = end - len(pointing()[0]) + 1
    # the direction turns from down (at "near") to ahead (at "cup") over the first frames
    directions = np.pi / 2 * np.clip(1.0 - (np.arange(len(speed)) - start) / 3, 0.0, 1.0)
    for seed in SEEDS:
        recognizer = TrajectoryRecognizer(seed=seed)
        found = [
            recognizer.update(s, t, HAND, d, objects)
            for s, t, d in zip(speed, turn, directions, strict=True)
        ]
        named = {r.object for r in found if r is not None and r.model == "pointing"}
        assert named == {"cup"}, f"seed {seed}: {named}"


def test_the_same_seed_gives_the_same_recognitions():
    speed, turn, _ = gesture()
    objects = [("aside", ASIDE), ("cup", AHEAD)]
    assert run(speed, turn, 3, objects) == run(speed, turn, 3, objects)
    other = run(speed, turn, 4, objects)
    assert other != run(speed, turn, 3, objects)
    assert first_pointing(other) is not None
