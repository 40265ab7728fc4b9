"""CONDENSATION, ICONDENSATION and mixed-state CONDENSATION with fused cues, on synthetic frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from services.perception.condensation import (
    DIF,
    DMIF,
    MIF,
    RANGES,
    ColourCue,
    Detection,
    Dynamics,
    ParticleTracker,
    ShapeCue,
    frame_of,
)

H, W = 240, 320
HEAD = (20.0, 28.0)  # the template: a face 20 × 28 pixels


def background(rng: np.random.Generator) -> np.ndarray:
    """A cluttered room: blocks of many colours."""
    image = np.full((H, W, 3), 170, np.uint8)
    for _ in range(60):
        u, v = rng.integers(0, W), rng.integers(0, H)
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        cv2.rectangle(image, (u, v), (u + rng.integers(5, 40), v + rng.integers(5, 40)), colour, -1)
    return image


def person(image: np.ndarray, u: float, v: float) -> np.ndarray:
    """A head at (u, v): a skin face under dark hair, a blue shirt below it."""
    out = image.copy()
    cv2.rectangle(out, (int(u - 16), int(v + 16)), (int(u + 16), int(v + 60)), (160, 60, 30), -1)
    cv2.ellipse(out, (int(u), int(v)), (10, 14), 0, 0, 360, (90, 130, 200), -1)
    cv2.ellipse(out, (int(u), int(v - 8)), (10, 7), 0, 180, 360, (30, 30, 40), -1)
    return out


def walk(positions: list[tuple[float, float]], seed: int = 0):
    """The frames of a person at each position over a fixed cluttered room, with a skin
    detection at each face (a little off, as a blob's centroid is)."""
    rng = np.random.default_rng(seed)
    room = background(rng)
    previous = None
    for u, v in positions:
        image = person(room, u, v)
        noise = rng.normal(0, 6, image.shape)
        image = np.clip(image + noise, 0, 255).astype(np.uint8)
        detection = Detection(u + rng.normal(0, 1.5), v + rng.normal(0, 1.5))
        yield frame_of(image, previous), [detection], (u, v)
        previous = image


def track(tracker: ParticleTracker, frames) -> list[float]:
    errors = []
    for k, (frame, detections, (u, v)) in enumerate(frames):
        if k == 0:
            tracker.fit(frame)
            continue
        tracker.predict()
        x = tracker.update(frame, detections)
        errors.append(float(np.hypot(x[0] - u, x[1] - v)))
    return errors


def mean_range_tracker(start, strategy, seed=0) -> ParticleTracker:
    return ParticleTracker(start, HEAD, RANGES["mean"].make_cues(), particles=150,
                           strategy=strategy, seed=seed)  # fmt: skip


@pytest.mark.parametrize("strategy", [DIF, MIF, DMIF], ids=["DIF", "MIF", "DMIF"])
def test_each_strategy_follows_a_walking_head_through_clutter(strategy):
    positions = [(80.0 + 4 * k, 100.0 + np.sin(k / 4) * 10) for k in range(30)]
    errors = track(mean_range_tracker((*positions[0], 1.0), strategy), walk(positions))
    assert np.mean(errors) < 5.0 and max(errors) < 12.0, np.round(errors, 1)


def test_the_importance_function_recovers_a_jump_the_dynamics_take_frames_to_follow():
    # the person jumps 120 pixels to the right in one frame (the LAAS "jump" scenario)
    positions = [(80.0 + 2 * k, 110.0) for k in range(12)] + [
        (200.0 + 2 * k, 110.0) for k in range(12)
    ]
    jump = 11  # the error of the frame the jump happens in (the first frame is the fit's)
    condensation = track(mean_range_tracker((*positions[0], 1.0), DIF), walk(positions))
    icondensation = track(mean_range_tracker((*positions[0], 1.0), DMIF), walk(positions))
    assert max(icondensation[jump + 1 :]) < 8.0, np.round(icondensation, 1)
    # the dynamics are still sweeping towards it three frames later
    assert min(condensation[jump : jump + 3]) > 30.0, np.round(condensation, 1)


def test_the_mixed_state_filter_tells_the_hand_s_motion_models_apart():
    # a hand moves right, then down, then holds still: 20 frames each
    path = [(60.0 + 5 * k, 80.0) for k in range(20)]
    path += [(155.0, 85.0 + 5 * k) for k in range(20)]
    path += [(155.0, 180.0)] * 20
    models = [
        Dynamics(keep=(1.0, 0.0), noise=(3.0, 0.7, 0.01)),  # horizontal
        Dynamics(keep=(0.0, 1.0), noise=(0.7, 3.0, 0.01)),  # vertical
        Dynamics(keep=(0.0, 0.0), noise=(0.7, 0.7, 0.01)),  # stationary
    ]
    T = np.full((3, 3), 0.05) + np.eye(3) * 0.85
    tracker = ParticleTracker((*path[0], 1.0), HEAD, [ColourCue(), ShapeCue()],
                              particles=300, models=models, transitions=T, seed=3)  # fmt: skip
    said = []
    for k, (frame, _, _) in enumerate(walk(path, seed=2)):
        if k == 0:
            tracker.fit(frame)
            continue
        tracker.predict()
        tracker.update(frame)
        said.append(tracker.model_)
    truth = np.array([0] * 19 + [1] * 20 + [2] * 20)
    said = np.array(said)
    for model in range(3):
        settled = truth == model
        settled[np.flatnonzero(settled)[:3]] = False  # a few frames to switch
        assert np.mean(said[settled] == model) > 0.65, (model, said.tolist())


def test_the_colour_model_is_updated_by_alpha_and_bad_settings_are_refused():
    frames = list(walk([(100.0, 100.0), (104.0, 100.0)]))
    cue = ColourCue(alpha=0.25)
    start = np.array([100.0, 100.0, 1.0, 0.0, 0.0])
    cue.fit(frames[0][0], start, HEAD)
    before = cue.references_.copy()
    moved = np.array([104.0, 100.0, 1.0, 0.0, 0.0])
    seen = ColourCue()
    seen.fit(frames[1][0], moved, HEAD)
    cue.adapt(frames[1][0], moved, HEAD)
    np.testing.assert_allclose(cue.references_, 0.75 * before + 0.25 * seen.references_)
    assert np.allclose(cue.references_.sum(axis=-1), 1.0)
    with pytest.raises(ValueError, match="rows sum to one"):
        ParticleTracker((0, 0, 1), HEAD, [cue], models=[Dynamics(), Dynamics()],
                        transitions=np.eye(2) * 0.5)  # fmt: skip
    with pytest.raises(ValueError, match="particles must be at least 1"):
        ParticleTracker((0, 0, 1), HEAD, [cue], particles=0)
    with pytest.raises(ValueError, match="H × W × 3 image"):
        frame_of(np.zeros((H, W), np.uint8))
    with pytest.raises(ValueError, match="previous image"):
        frame_of(np.zeros((H, W, 3), np.uint8), np.zeros((10, 10, 3), np.uint8))
