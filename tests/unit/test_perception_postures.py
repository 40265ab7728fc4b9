"""Hand postures and motions by mixed-state CONDENSATION, on rendered close views of a hand."""

from __future__ import annotations

import numpy as np
import pytest

from services.perception.condensation import (
    DIF,
    Dynamics,
    Outline,
    ParticleTracker,
    ShapeCue,
    frame_of,
)
from services.perception.postures import (
    FINGER_PATCHES,
    FingerCue,
    PostureTemplates,
    chain,
    hand_tracker,
)
from services.sensors.hand_views import (
    FINGERS,
    MOTIONS,
    POSTURES,
    SIZE,
    Look,
    compose,
    draw_hand,
    gesture_sequence,
)


@pytest.fixture(scope="module")
def templates() -> PostureTemplates:
    views = [v for seed in (100, 101, 102) for v in gesture_sequence(seed)]
    assert {v.posture for v in views} == set(POSTURES)
    return PostureTemplates().fit([v.mask for v in views], [(*v.centre, v.width) for v in views],
                                  [v.posture for v in views])  # fmt: skip


def skin_in(coverage: np.ndarray, patch, centre, width: float) -> float:
    """The share of a patch (palm widths from the palm's centre) the coverage fills."""
    u0, v0, u1, v1 = (round(centre[k % 2] + c * width) for k, c in enumerate(patch))
    return float(coverage[v0:v1, u0:u1].mean())


@pytest.mark.parametrize("posture", POSTURES)
def test_each_posture_shows_its_open_fingers_and_hides_the_others(posture):
    centre, width = (160.0, 150.0), 36.0
    skin, sleeve = draw_hand(SIZE, centre, width, posture)
    for finger, patch in zip(FINGERS, FINGER_PATCHES, strict=True):
        share = skin_in(skin, patch, centre, width)
        if finger in POSTURES[posture]:
            assert share > 0.6, (finger, share)
        else:
            assert share < 0.15, (finger, share)
    assert skin_in(skin, (-0.4, -0.4, 0.4, 0.4), centre, width) > 0.99  # the palm
    assert sleeve[-1].sum() > 0 and not np.any((skin > 0.5) & (sleeve > 0.5))


def test_a_sequence_is_its_seed_s_and_refuses_bad_hands():
    a, b = gesture_sequence(7, frames=12), gesture_sequence(7, frames=12)
    assert all(
        np.array_equal(x.image, y.image) and x.centre == y.centre for x, y in zip(a, b, strict=True)
    )
    assert not np.array_equal(a[0].image, gesture_sequence(8, frames=1)[0].image)
    assert len(a) == 12 and {v.motion for v in a} <= set(MOTIONS)
    with pytest.raises(ValueError, match="unknown posture 'six'"):
        draw_hand(SIZE, (100, 100), 30, "six")
    with pytest.raises(ValueError, match="at least 8 pixels wide, found 5"):
        draw_hand(SIZE, (100, 100), 5, "fist")


def test_the_templates_learn_each_posture_s_fingers_and_outline(templates):
    assert templates.classes_ == tuple(sorted(POSTURES))
    for name, occupancy in zip(templates.classes_, templates.occupancy_, strict=True):
        open_fingers = np.array([f in POSTURES[name] for f in FINGERS])
        assert np.all(occupancy[open_fingers] > 0.75), (name, occupancy)
        assert np.all(occupancy[~open_fingers] < 0.1), (name, occupancy)
    for outline, silhouette in zip(templates.outlines_, templates.silhouettes_, strict=True):
        assert outline.points.shape == outline.normals.shape == (templates.points, 2)
        np.testing.assert_allclose(np.linalg.norm(outline.normals, axis=1), 1.0)

        def inside(at: np.ndarray, silhouette: np.ndarray = silhouette) -> np.ndarray:
            cells = ((at - templates.extent[:2]) / templates.resolution).astype(int)
            i = np.clip(cells[:, 1], 0, silhouette.shape[0] - 1)
            j = np.clip(cells[:, 0], 0, silhouette.shape[1] - 1)
            return silhouette[i, j] > 0.5

        # outward normals: a cell out leaves the hand (the gaps between fingers are
        # narrow), a cell in enters it
        assert np.mean(~inside(outline.points + 0.04 * outline.normals)) > 0.95
        assert np.mean(inside(outline.points - 0.04 * outline.normals)) > 0.95
        # the cut wrist is no contour: no point on the window's lower border
        assert outline.points[:, 1].max() < templates.extent[3] - templates.resolution


def test_the_templates_refuse_what_they_cannot_learn_from():
    with pytest.raises(ValueError, match="as many masks, frames and labels"):
        PostureTemplates().fit([np.zeros((10, 10))], [], ["fist"])
    with pytest.raises(ValueError, match="H × W"):
        PostureTemplates().normalise(np.zeros((4, 4, 3)), (2, 2), 3)
    with pytest.raises(ValueError, match="positive, found 0"):
        PostureTemplates().normalise(np.zeros((4, 4)), (2, 2), 0)
    with pytest.raises(ValueError, match="has no contour"):
        PostureTemplates().fit([np.zeros((60, 60))], [(30, 30, 10)], ["fist"])
    with pytest.raises(ValueError, match="points must be at least 8"):
        PostureTemplates(points=3)


@pytest.mark.parametrize("posture", POSTURES)
def test_the_finger_cue_alone_tells_the_posture_over_a_plain_wall(templates, posture):
    # over clutter a patch of the room can look like skin in a channel or two: there the
    # outline decides with it (the tracker's test below)
    rng = np.random.default_rng(4)
    room = np.full((SIZE[1], SIZE[0], 3), (150, 90, 40), np.uint8)
    look = Look(skin=(100, 140, 200), sleeve=(60, 60, 60), width=34.0, gain=1.0)
    image, _ = compose(room, (160.0, 140.0), posture, look, rng)
    frame, palm, size = frame_of(image), np.array([160.0, 140.0, 1.0, 0.0, 0.0]), (34.0, 34.0)
    cue = FingerCue(templates.occupancy_)
    cue.fit(frame, palm, size)
    every = np.arange(len(templates.classes_))
    scores = cue.log_likelihood(frame, np.tile(palm, (len(every), 1)), size, every)
    assert templates.classes_[int(np.argmax(scores))] == posture, scores


def test_the_posture_cues_refuse_mismatched_postures(templates):
    with pytest.raises(ValueError, match="occupancy must be \\(postures, 5 patches\\)"):
        FingerCue(np.zeros((6, 4)))
    with pytest.raises(ValueError, match="shares in \\[0, 1\\]"):
        FingerCue(np.full((6, 5), 2.0))
    with pytest.raises(ValueError, match="as many points"):
        ShapeCue(outlines=[Outline(np.zeros((8, 2)), np.ones((8, 2))),
                           Outline(np.zeros((9, 2)), np.ones((9, 2)))])  # fmt: skip
    frame = frame_of(gesture_sequence(1, frames=1)[0].image)
    with pytest.raises(ValueError, match="posture 6 has no outline"):
        ShapeCue(outlines=templates.outlines_).log_likelihood(
            frame, np.array([[100.0, 100.0, 1.0, 0.0, 0.0]]), (30, 30), np.array([6])
        )
    with pytest.raises(ValueError, match="posture_transitions must be a 2 × 2 matrix"):
        ParticleTracker((0, 0, 1), (30, 30), [], models=[Dynamics()], strategy=DIF,
                        posture_transitions=np.array([[0.5, 0.6], [0.5, 0.5]]))  # fmt: skip
    with pytest.raises(ValueError, match="0 < stay ≤ 1"):
        chain(3, 0.0)
    np.testing.assert_allclose(chain(3, 0.9).sum(axis=1), 1.0)


def follow(views, tracker: ParticleTracker, classes) -> tuple[list[str], list[str], list[float]]:
    postures, motions, errors = [], [], []
    for k, view in enumerate(views):
        frame = frame_of(view.image, views[k - 1].image if k else None)
        if k == 0:
            tracker.fit(frame)
            continue
        tracker.predict()
        tracker.update(frame)
        postures.append(classes[tracker.posture_])
        motions.append(MOTIONS[tracker.model_])
        errors.append(float(np.hypot(*(tracker.x[:2] - view.centre))))
    return postures, motions, errors


def settled(views, lag: int = 3) -> np.ndarray:
    """Frames (from the second) more than ``lag`` frames after a change of posture and
    of motion, and after the start."""
    out, since = [], 0
    for k in range(1, len(views)):
        changed = (views[k].posture, views[k].motion) != (views[k - 1].posture, views[k - 1].motion)
        since = 0 if changed else since + 1
        out.append(since > lag and k > 5)
    return np.array(out)


def test_colour_and_shape_tell_the_postures_and_the_motions(templates):
    views = gesture_sequence(0)
    tracker = hand_tracker(views[0].centre, views[0].width, templates, seed=0)
    postures, motions, errors = follow(views, tracker, templates.classes_)
    keep = settled(views)
    truth = np.array([(v.posture, v.motion) for v in views[1:]])
    assert np.mean(np.array(postures)[keep] == truth[keep, 0]) > 0.97
    for motion in MOTIONS:
        mine = keep & (truth[:, 1] == motion)
        assert mine.sum() > 10 and np.mean(np.array(motions)[mine] == motion) > 0.8, motion
    assert np.median(errors) < 1.5


def test_colour_alone_follows_the_hand_and_knows_no_posture():
    views = gesture_sequence(1, frames=100)
    tracker = hand_tracker(views[0].centre, views[0].width, None, seed=1)
    postures, motions, errors = follow(views, tracker, ("any",))
    assert set(postures) == {"any"} and not np.any(tracker.postures_)
    assert np.median(errors) < 0.5 * views[0].width
    assert len(set(motions)) > 1
