"""Kernel tracking: the observation model and the extended mean-shift (seed eqs. 1–17, Fig. 1)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from services.perception.kernel import (
    HS_BINS,
    Criteria,
    Feature,
    extended_mean_shift,
    histogram,
    hue_saturation_bins,
    log_likelihood,
    log_likelihoods,
    moments_of,
    observe,
    state_of,
    target_of,
)

H, W = 240, 320
COUNT = HS_BINS**2


def player() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fig. 1's scene: a player (red shirt, blue shorts) on a green field, and the first
    and second moments of the player's pixels (eq. 1)."""
    rng = np.random.default_rng(3)
    field = np.clip(np.full((H, W, 3), (60, 140, 60)) + rng.normal(0, 12, (H, W, 3)), 0, 255)
    kit = np.zeros((H, W, 3))
    kit[:120], kit[120:] = (40, 40, 200), (200, 60, 30)  # BGR
    kit = np.clip(kit + rng.normal(0, 10, (H, W, 3)), 0, 255)
    mask = np.zeros((H, W), np.uint8)
    cv2.ellipse(mask, (150, 120), (14, 30), 0, 0, 360, 1, -1)
    image = np.where(mask[..., None] > 0, kit, field).astype(np.uint8)
    v, u = np.nonzero(mask)
    pixels = np.stack([u, v], axis=1).astype(float)
    return image, pixels.mean(axis=0), np.cov(pixels.T, bias=True)


def axes(V: np.ndarray) -> tuple[np.ndarray, float]:
    """Standard deviations along the principal axes, and the major axis' direction (°)."""
    values, vectors = np.linalg.eigh(V)
    return np.sqrt(values), float(np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1])) % 180)


def test_the_state_is_the_cholesky_factor_of_the_second_moments():
    theta, V = np.array([100.0, 80.0]), np.array([[50.0, 12.0], [12.0, 30.0]])
    s = state_of(theta, V)
    scale_x, scale_y, skew = s[2:]
    upper = np.array([[scale_x, skew], [0.0, scale_y]])
    assert upper.T @ upper == pytest.approx(V)  # eq. 3
    back_theta, back_V = moments_of(s)
    assert back_theta == pytest.approx(theta) and back_V == pytest.approx(V)
    with pytest.raises(ValueError, match="not positive definite"):
        state_of(theta, np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_the_kernel_histogram_weights_the_centre_and_scales_with_the_region():
    bins = np.zeros((H, W), np.intp)
    bins[:, 160:] = 1  # left half bin 0, right half bin 1
    s = state_of(np.array([150.0, 120.0]), np.diag([100.0, 100.0]))
    every_pixel = 10**6  # no sampling: 2500 pixels in the region
    r = histogram(bins, 2, s, Criteria(gamma=0.0, max_samples=every_pixel))
    # 10 px left of the border: most of the Gaussian's mass is in bin 0 (Φ(1) = 0.84)
    assert r[0] / r.sum() == pytest.approx(0.841, abs=0.01)
    # the 2.5σ cut along each axis keeps 0.9876² of the mass
    assert r.sum() == pytest.approx(0.9876**2, abs=0.01)
    wide = histogram(bins, 2, s, Criteria(gamma=0.1, max_samples=every_pixel))
    assert wide.sum() / r.sum() == pytest.approx(100.0**0.1)  # |V|^(γ/2), eq. 4


def test_a_large_region_is_sampled_on_a_grid_with_the_same_histogram():
    image, theta, _ = player()
    bins = hue_saturation_bins(image)  # the player, the field around him
    s = state_of(theta + 1.3, np.array([[900.0, 200.0], [200.0, 400.0]]))
    full = histogram(bins, COUNT, s, Criteria(max_samples=10**6))  # 14 700 pixels
    sampled = histogram(bins, COUNT, s)  # 1000 samples at most: every 4th row and column
    assert sampled.sum() == pytest.approx(full.sum(), rel=0.01)
    # the Bhattacharyya coefficient of the two, as eq. 6 compares them
    assert np.sum(np.sqrt(sampled / sampled.sum() * full / full.sum())) > 0.985


def test_hue_saturation_bins_are_the_seeds_8_by_8():
    colours = np.array([[[0, 0, 255], [255, 0, 0], [128, 128, 128], [0, 255, 0]]], np.uint8)
    bins = hue_saturation_bins(colours)
    assert bins.shape == (1, 4) and bins.max() < COUNT
    assert bins[0, 0] == 0 * 8 + 7  # red: hue 0, full saturation
    assert bins[0, 2] % 8 == 0  # grey: no saturation
    assert len(set(bins[0].tolist())) == 4


def test_the_extended_mean_shift_recovers_the_scale_and_rotation_of_fig_1():
    image, theta, V = player()
    # run to convergence on every pixel: the shape creeps a fraction of a pixel an iteration
    exact = Criteria(tolerance=0.02, max_iterations=400, max_samples=10**6)
    target = target_of(hue_saturation_bins(image), COUNT, state_of(theta, V), exact)
    # the image scaled 1.5 times vertically, then rotated 45° about its centre
    angle = np.radians(45.0)
    A = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]) @ np.diag(
        [1.0, 1.5]
    )
    t = np.array([W / 2, H / 2]) - A @ np.array([W / 2, H / 2])
    warped = cv2.warpAffine(image, np.hstack([A, t[:, None]]), (W, H), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REFLECT)  # fmt: skip
    true_theta, true_V = A @ theta + t, A @ V @ A.T
    features = [Feature(hue_saturation_bins(warped), target)]
    start = state_of(true_theta + np.array([6.0, -5.0]), V)  # the old shape, a little off
    found = extended_mean_shift(features, start, exact)
    assert found.converged
    assert np.linalg.norm(found.theta - true_theta) < 2.0
    (minor, major), direction = axes(found.V)
    (true_minor, true_major), true_direction = axes(true_V)
    assert major == pytest.approx(true_major, rel=0.1) and minor == pytest.approx(
        true_minor, rel=0.1
    )
    assert direction == pytest.approx(true_direction, abs=5.0)
    assert found.log_likelihood > log_likelihood(features, start, exact)
    # the position-only mean-shift of the seed's Fig. 1b keeps the old, upright shape:
    # its likelihood is below the extended search's
    upright = state_of(found.theta, V)
    assert log_likelihood(features, upright, exact) < found.log_likelihood


def test_a_search_from_the_mode_stays_there_and_a_line_search_never_loses():
    image, theta, V = player()
    bins = hue_saturation_bins(image)
    s = state_of(theta, V)
    features = [Feature(bins, target_of(bins, COUNT, s))]
    stay = extended_mean_shift(features, s)
    assert np.linalg.norm(stay.theta - theta) < 1.0 and stay.iterations <= 3
    start = state_of(theta + np.array([8.0, 6.0]), V * 0.6)
    careful = extended_mean_shift(features, start, Criteria(line_search=True, max_iterations=1))
    assert careful.log_likelihood >= log_likelihood(features, start)


def test_an_ellipse_off_the_image_is_refused_or_ends_where_it_began():
    image, theta, V = player()
    bins = hue_saturation_bins(image)
    with pytest.raises(ValueError, match="holds no pixel"):
        target_of(bins, COUNT, state_of(np.array([-500.0, -500.0]), V))
    features = [Feature(bins, target_of(bins, COUNT, state_of(theta, V)))]
    away = state_of(np.array([-500.0, -500.0]), V)
    lost = extended_mean_shift(features, away)
    assert not lost.converged and lost.iterations == 0 and lost.state == pytest.approx(away)


def test_a_search_that_nears_a_known_mode_stops_there_and_others_climb_on():
    image, theta, V = player()
    bins = hue_saturation_bins(image)
    features = [Feature(bins, target_of(bins, COUNT, state_of(theta, V)))]
    start = state_of(theta + np.array([8.0, -6.0]), V * 0.8)
    alone = extended_mean_shift(features, start)
    assert alone.converged and alone.joined is None
    elsewhere = state_of(np.array([40.0, 40.0]), V)
    joined = extended_mean_shift(features, start, known=np.vstack([elsewhere, alone.state]))
    assert joined.joined == 1
    assert joined.iterations < alone.iterations
    assert np.linalg.norm(joined.state - alone.state) < 1.0
    # a known mode off its path leaves the search as it was
    apart = extended_mean_shift(features, start, known=elsewhere[None])
    assert apart.joined is None and apart.state == pytest.approx(alone.state)


def test_a_frame_observed_once_gives_what_its_features_give_and_bad_features_are_named():
    image, theta, V = player()
    bins = hue_saturation_bins(image)
    foreground = (np.abs(image.astype(int) - (60, 140, 60)).max(axis=2) > 60).astype(np.intp)
    s = state_of(theta, V)
    features = [Feature(bins, target_of(bins, COUNT, s)),
                Feature(foreground, target_of(foreground, 2, s), sigma=0.05)]  # fmt: skip
    seen = observe(features)
    assert observe(seen) is seen and seen.targets.shape == (2, COUNT)
    start = state_of(theta + np.array([8.0, -6.0]), V * 0.8)
    once, again = extended_mean_shift(seen, start), extended_mean_shift(features, start)
    assert np.array_equal(once.state, again.state) and once.iterations == again.iterations
    states = np.vstack([s, start])
    assert np.array_equal(log_likelihoods(seen, states), log_likelihoods(features, states))
    with pytest.raises(ValueError, match="no feature"):
        observe([])
    with pytest.raises(ValueError, match="differ in size"):
        observe([features[0], Feature(foreground[:10], features[1].target)])
