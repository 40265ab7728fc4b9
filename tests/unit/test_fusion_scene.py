"""The still scene: voxels whose points stay away from the body are left out of the fit."""

from __future__ import annotations

import numpy as np
import pytest

from services.fusion.scene import StillScene

BOX = (np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]))
#: A chair leg beside the body: a column of points 20 cm from it.
LEG = np.array([[0.5, 0.2, z] for z in np.arange(0.05, 0.45, 0.02)])


def away(points):
    return np.full(len(points), 0.2)


def test_points_that_stay_away_from_the_body_become_the_scene_after_the_frames():
    scene = StillScene(voxel=0.03, frames=3, margin=0.04)
    for _ in range(2):
        scene.update(LEG, BOX, away)
        assert not scene.mask(LEG).any()
    scene.update(LEG, BOX, away)
    assert scene.mask(LEG).all()
    # a point elsewhere, or the body's, is not the scene's
    assert not scene.mask(np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 0.2]])).any()


def test_a_voxel_the_body_comes_near_starts_over():
    scene = StillScene(voxel=0.03, frames=3, margin=0.04)
    for _ in range(3):
        scene.update(LEG, BOX, away)
    # the fitted body reaches the lowest point
    scene.update(LEG, BOX, lambda points: np.where(points[:, 2] < 0.06, 0.01, 0.2))
    masked = scene.mask(LEG)
    assert not masked[0] and masked[1:].all()


def test_a_voxel_that_shows_no_point_for_a_frame_keeps_its_count():
    # the sensor's noise moves a surface's points from voxel to voxel
    scene = StillScene(voxel=0.03, frames=3, margin=0.04)
    scene.update(LEG, BOX, away)
    scene.update(LEG[:5], BOX, away)
    scene.update(LEG, BOX, away)
    masked = scene.mask(LEG)
    assert masked[5:].sum() == 0 and masked[:5].all()  # two frames with points, not three
    scene.update(LEG, BOX, away)
    assert scene.mask(LEG).all()


def test_voxels_out_of_the_region_around_the_body_are_forgotten():
    scene = StillScene(voxel=0.03, frames=2, margin=0.04)
    for _ in range(2):
        scene.update(LEG, BOX, away)
    elsewhere = (BOX[0] + 3.0, BOX[1] + 3.0)  # the person walked on
    scene.update(np.zeros((0, 3)), elsewhere, away)
    assert len(scene.keys_) == 0
    scene.update(LEG, BOX, away)  # back: the leg counts from the start
    assert not scene.mask(LEG).any()


def test_points_out_of_the_box_are_not_counted():
    scene = StillScene(voxel=0.03, frames=1, margin=0.04)
    beyond = LEG + np.array([2.0, 0.0, 0.0])
    scene.update(beyond, BOX, away)
    assert len(scene.keys_) == 0 and not scene.mask(beyond).any()


def test_negative_coordinates_have_voxels_of_their_own():
    scene = StillScene(voxel=0.03, frames=1, margin=0.04)
    mirrored = LEG * np.array([-1.0, -1.0, 1.0])
    scene.update(mirrored, BOX, away)
    assert scene.mask(mirrored).all() and not scene.mask(LEG).any()


@pytest.mark.parametrize(
    "voxel, frames, margin", [(0.0, 3, 0.04), (0.03, 0, 0.04), (0.03, 3, -0.1)]
)
def test_bad_settings_are_refused(voxel, frames, margin):
    with pytest.raises(ValueError, match="still scene"):
        StillScene(voxel, frames, margin)
