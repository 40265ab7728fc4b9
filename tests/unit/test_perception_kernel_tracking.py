"""The kernel Kalman tracker on a short synthetic sequence, and the seed's overlap measure."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from common.messages.geometry import Box2
from services.perception.kernel import HS_BINS, Feature, hue_saturation_bins, state_of, target_of
from services.perception.kernel_tracking import (
    BootstrapParticleFilter,
    KalmanTracker,
    MeanShiftParticleFilter,
    MixtureKalmanTracker,
    laplace,
    overlap,
    random_walk_from,
)

H, W = 240, 320


def frame(k: int, rng: np.random.Generator) -> tuple[np.ndarray, Box2, np.ndarray]:
    """Frame k: a red-and-blue player walking right (3 px a frame) and nearer (1 % a frame)
    over a noisy green field with darker patches; its box and its pixels' moments."""
    image = np.clip(np.full((H, W, 3), (60, 140, 60)) + rng.normal(0, 12, (H, W, 3)), 0, 255)
    for u in range(20, W, 70):
        image[40:200, u : u + 25] = (40, 90, 40)
    centre = (int(80 + 3 * k), 120)
    axes = (round(14 * 1.01**k), round(30 * 1.01**k))
    mask = np.zeros((H, W), np.uint8)
    cv2.ellipse(mask, centre, axes, 0, 0, 360, 1, -1)
    kit = np.zeros((H, W, 3))
    kit[: centre[1]], kit[centre[1] :] = (40, 40, 200), (200, 60, 30)
    image = np.where(mask[..., None] > 0, kit + rng.normal(0, 10, (H, W, 3)), image)
    v, u = np.nonzero(mask)
    pixels = np.stack([u, v], axis=1).astype(float)
    box = Box2(u=u.min(), v=v.min(), width=u.max() - u.min() + 1, height=v.max() - v.min() + 1)
    state = state_of(pixels.mean(axis=0), np.cov(pixels.T, bias=True))
    return np.clip(image, 0, 255).astype(np.uint8), box, state


def test_the_overlap_of_an_ellipse_and_its_box_is_pi_over_4():
    state = state_of(np.array([160.0, 120.0]), np.diag([20.0**2, 40.0**2]))
    box = Box2(u=120, v=40, width=80, height=160)  # the 2σ ellipse's box
    assert overlap(state, box, (H, W)) == pytest.approx(np.pi / 4, abs=0.01)
    assert overlap(state, Box2(u=0, v=0, width=10, height=10), (H, W)) == 0.0


def test_the_laplace_approximation_is_tight_where_the_likelihood_is_peaked():
    rng = np.random.default_rng(0)
    image, _, truth = frame(0, rng)
    bins = hue_saturation_bins(image)
    features = [Feature(bins, target_of(bins, HS_BINS**2, truth))]
    seen = laplace(features, truth)
    variances = np.diag(seen.covariance)
    assert np.all(variances > 0)
    assert np.all(np.sqrt(variances[:2]) < 6.0)  # the position, within a few pixels


def test_the_kalman_tracker_follows_the_walking_player():
    rng = np.random.default_rng(1)
    image, box, start = frame(0, rng)
    bins = hue_saturation_bins(image)
    target = target_of(bins, HS_BINS**2, start)
    tracker = KalmanTracker(start)
    overlaps = []
    for k in range(1, 31):
        image, box, _ = frame(k, rng)
        tracker.predict()
        state = tracker.update([Feature(hue_saturation_bins(image), target)])
        overlaps.append(overlap(state, box, (H, W)))
    # the random walk (A = I) lags a walk a little; the best an ellipse can do is π/4
    assert min(overlaps) > 0.45, np.round(overlaps, 2)
    assert np.mean(overlaps) > 0.6


def test_the_bootstrap_particle_filter_follows_the_walking_player():
    rng = np.random.default_rng(1)
    image, box, start = frame(0, rng)
    bins = hue_saturation_bins(image)
    target = target_of(bins, HS_BINS**2, start)
    tracker = BootstrapParticleFilter(start, particles=100, seed=5)
    overlaps = []
    for k in range(1, 21):
        image, box, _ = frame(k, rng)
        tracker.predict()
        state = tracker.update([Feature(hue_saturation_bins(image), target)])
        overlaps.append(overlap(state, box, (H, W)))
    assert min(overlaps) > 0.45, np.round(overlaps, 2)
    assert tracker.weights_.sum() == pytest.approx(1.0)
    again = BootstrapParticleFilter(start, particles=100, seed=5)
    again.predict()
    first = BootstrapParticleFilter(start, particles=100, seed=5)
    first.predict()
    np.testing.assert_array_equal(again.particles_, first.particles_)  # seeded
    with pytest.raises(ValueError, match="particles must be at least 1, found 0"):
        BootstrapParticleFilter(start, particles=0)


def test_the_mixture_kalman_filter_follows_the_walking_player():
    rng = np.random.default_rng(1)
    image, box, start = frame(0, rng)
    bins = hue_saturation_bins(image)
    target = target_of(bins, HS_BINS**2, start)
    tracker = MixtureKalmanTracker(start, modes=5, alpha=0.9, seed=2)
    overlaps = []
    for k in range(1, 13):
        image, box, _ = frame(k, rng)
        tracker.predict()
        state = tracker.update([Feature(hue_saturation_bins(image), target)])
        overlaps.append(overlap(state, box, (H, W)))
        assert 1 <= len(tracker.components_) <= 5
        assert sum(c.weight for c in tracker.components_) == pytest.approx(1.0)
    assert min(overlaps) > 0.45, np.round(overlaps, 2)
    with pytest.raises(ValueError, match="alpha in"):
        MixtureKalmanTracker(start, alpha=1.5)


def test_the_particle_filter_with_the_mean_shift_proposal_follows_the_walking_player():
    rng = np.random.default_rng(1)
    image, box, start = frame(0, rng)
    bins = hue_saturation_bins(image)
    target = target_of(bins, HS_BINS**2, start)
    tracker = MeanShiftParticleFilter(start, particles=50, seed=4)
    overlaps = []
    for k in range(1, 13):
        image, box, _ = frame(k, rng)
        tracker.predict()
        state = tracker.update([Feature(hue_saturation_bins(image), target)])
        overlaps.append(overlap(state, box, (H, W)))
    assert min(overlaps) > 0.5, np.round(overlaps, 2)
    assert tracker.weights_.sum() == pytest.approx(1.0)


def test_the_random_walk_is_estimated_from_tracks_without_a_step_between_them():
    rng = np.random.default_rng(7)
    sigma = np.array([6.0, 2.5, 1.4, 1.6, 2.2])
    # three people's tracks far apart in the image: their starts are no step of the walk
    tracks = [
        np.array([100.0 * k, 50, 20, 40, 0]) + np.cumsum(rng.normal(0, sigma, (400, 5)), axis=0)
        for k in range(3)
    ]
    estimated = random_walk_from(tracks)
    assert estimated == pytest.approx(sigma, rel=0.06)
    # a one-frame track adds nothing
    assert random_walk_from([*tracks, tracks[0][:1]]) == pytest.approx(estimated)


@pytest.mark.parametrize(
    ("tracks", "says"),
    [
        ([np.zeros((10, 4))], r"track 0 must be states of 5 values.*\(10, 4\)"),
        ([np.zeros((10, 5)), np.zeros(5)], r"track 1 must be states of 5 values.*\(5,\)"),
        ([np.zeros((3, 5)), np.full((3, 5), np.nan)], "track 1 has a state that is not finite"),
        ([np.zeros((1, 5))], "two frames or more"),
        ([], "two frames or more"),
    ],
)
def test_tracks_the_random_walk_cannot_come_from_are_refused_by_what_is_wrong(tracks, says):
    with pytest.raises(ValueError, match=says):
        random_walk_from(tracks)
