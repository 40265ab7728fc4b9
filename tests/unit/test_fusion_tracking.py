"""The body tracker on rendered sequences of the simulated world: found, followed, good.

Each frame is rendered by the simulated world (time-of-flight cloud, colour camera with
the faces and hands it shows), turned into an observation as the fusion node does, and
tracked; the joints are compared with the world's truth.
"""

from __future__ import annotations

import functools
from dataclasses import replace
from itertools import islice

import numpy as np
import pytest

from bench.fusion import GOOD, HAND_OFF, JOINTS, Frame, fast_waves, frames_of
from common.body import feature_points, forward_kinematics
from services.fusion.core import (
    BodyTracker,
    Settings,
    SightLines,
    body_message,
    observation_of,
)
from services.fusion.icp import Cues, fit
from services.fusion.initial import find_person, initial_model
from services.sensors.core import World
from services.sensors.datasets import activity_set, fusion_set
from services.sensors.scenario import parse_scenario


def _track(
    name: str, seconds: float, rays: bool = True, wrist: str | None = None
) -> tuple[list[float], list]:
    """Per frame the mean joint error (or the ``wrist``'s error) and the estimate."""
    sequence = next(s for s in [*fusion_set(), *fast_waves()] if s.name == name)
    world = World(parse_scenario(sequence.scenario, name))
    tracker, errors, estimates = BodyTracker(), [], []
    for k in range(int(seconds * 15)):
        t = k / 15
        tof, camera = dict(world.tof(t)), dict(world.camera(t))
        seen = observation_of(
            tof["tof"], tof["tof/info"], camera["truth/faces"], camera["truth/hands"],
            camera["camera/info"],
        )  # fmt: skip
        if not rays:
            seen = replace(seen, features=())
        tracker.predict(t)
        estimate = tracker.update(seen)
        assert estimate is not None, f"nobody found at {t:.2f} s"
        ((actor, frame, _),) = world.people_at(t)
        shape = actor.subject.shape
        truth = feature_points(shape, forward_kinematics(shape, frame.posture))
        mine = feature_points(estimate.model.shape, estimate.model.poses)
        joints = (wrist,) if wrist else JOINTS
        errors.append(float(np.mean([np.linalg.norm(mine[j] - truth[j]) for j in joints])))
        estimates.append(estimate)
    return errors, estimates


@pytest.mark.parametrize("name", ["wave-subject-m-0", "bow-subject-f-0"])
def test_a_rendered_sequence_is_tracked_within_the_good_threshold(name):
    errors, estimates = _track(name, 2.5)
    assert np.percentile(errors, 95) <= GOOD, errors
    assert not any(e.lost for e in estimates)
    assert len({e.person for e in estimates}) == 1  # one track from start to end
    last = estimates[-1]
    assert min(last.confidence[p] for p in ("torso", "head")) > 0.3
    assert last.check.verdict == "plausible"
    assert 1 <= last.iterations <= 10
    body = body_message(last)  # a valid document of the ten parts
    assert len(body.parts) == 10 and body.person == 1


def test_a_slim_persons_hands_keep_to_their_own_arms():
    # Her model, broader than she is, takes torso points on its arms: the hands met in
    # front of the body after the first frame, and by the hands alone their rays were
    # swapped and the arms crossed for good (the sequence was lost).
    errors, estimates = _track("point-subject-f-0", 3.0)
    assert not any(e.lost for e in estimates)
    assert np.mean(errors[-15:]) <= GOOD, errors


def test_a_fast_wave_loses_the_hand_without_its_ray_and_keeps_it_with_it():
    # Seed Fig. 4: the cloud alone fails on fast waving, the fused cues do not.
    alone, _ = _track("fastwave-subject-m-0", 2.0, rays=False, wrist="r_wrist")
    fused, _ = _track("fastwave-subject-m-0", 2.0, wrist="r_wrist")
    assert np.mean(np.array(alone) > HAND_OFF) > 0.25, alone
    assert np.mean(np.array(fused) > HAND_OFF) <= 0.05 and np.mean(fused) < 0.05, fused


def test_a_track_without_its_person_is_lost_and_the_person_found_again_as_a_new_one():
    sequence = next(s for s in fusion_set() if s.name == "clap-subject-f-0")
    world = World(parse_scenario(sequence.scenario, sequence.name))

    def seen(t: float):
        tof = dict(world.tof(t))
        return observation_of(tof["tof"], tof["tof/info"])

    tracker = BodyTracker()
    for k in range(5):
        first = tracker.update(seen(k / 15))
    assert first is not None and not first.lost and first.person == 1
    background = seen(0.5)
    far = background.points[:, 0] > 3.5  # the wall and the floor behind her: she is gone
    empty = replace(background, points=background.points[far])
    gone = [
        tracker.update(replace(empty, stamp=1.0 + k / 15))
        for k in range(tracker.settings.lost_frames)
    ]
    assert [e.lost for e in gone if e is not None][-1] is True
    assert tracker.model_ is None
    again = tracker.update(seen(1.5))
    assert again is not None and again.person == 2 and not again.lost


@functools.lru_cache(maxsize=1)  # the tests track one sequence under several settings
def _frames(name: str, count: int) -> tuple[Frame, ...]:
    """The first ``count`` frames of the activity set's sequence ``name``, rendered once."""
    sequence = next(s for s in activity_set() if s.name == name)
    return tuple(islice(frames_of(sequence), count))


def _worse_end_off(
    name: str, frames: int, activity: str | None, settings: Settings, ends: str = "ankle"
) -> tuple[list[float], list[tuple[int, ...]]]:
    """The worse of the two ``ends``' (ankles, wrists) distance from the truth, and the
    refits run, per frame of the ``activity`` (None: per frame) in the first ``frames``
    frames of the activity set's sequence ``name``."""
    tracker, off, refits = BodyTracker(settings), [], []
    for frame in _frames(name, frames):
        tracker.predict(frame.observation.stamp)
        estimate = tracker.update(frame.observation)
        assert estimate is not None and not estimate.lost
        if activity is not None and (
            frame.label.activity != activity or frame.label.phase != "activity"
        ):
            continue
        mine = feature_points(estimate.model.shape, estimate.model.poses)
        pair = (f"l_{ends}", f"r_{ends}")
        off.append(max(np.linalg.norm(mine[j] - frame.truth[j]) for j in pair))
        refits.append(estimate.refits)
    assert len(off) >= 10, off
    return off, refits


def test_the_first_fit_finds_the_body_behind_the_crowns_points():
    # The cloud holds the near side of the head and the body.  Started on the crown's
    # points, about 9 cm in front of the body's axis, the first fit settled the torso's
    # far side on the front of the cloud (flap-f-04, call-f-02: 19 cm off, and the limbs
    # after it all sequence long).  Started a head's depth behind them, it finds the body.
    settings = Settings()
    criteria = replace(settings.criteria, max_iterations=settings.first_iterations)
    for name in ("flap-f-04", "call-f-02"):
        first = _frames(name, 1)[0]
        observation, truth = first.observation, first.truth["sacroiliac"]
        points = observation.points[observation.points[:, 2] > settings.floor]
        cues = Cues(points=points, point_weight=settings.weights.points)
        found = find_person(observation.points, observation.viewpoint)
        assert found is not None
        start, _ = initial_model(found)
        behind = fit(start, cues, criteria).poses["torso"][:3, 3]
        assert np.linalg.norm(behind - truth) <= 0.05, (name, behind, truth)
        ahead = start.poses["torso"][:3, 1] * start.parts["head"].minor_bottom
        on_crown, _ = initial_model(replace(found, crown=found.crown + ahead))
        front = fit(on_crown, cues, criteria).poses["torso"][:3, 3]
        assert np.linalg.norm(front - truth) >= 0.15, (name, front, truth)


def test_a_sitting_persons_shins_stay_under_the_knees():
    # Seated, the shins show few points below the thighs, and the chair stands beside them:
    # the fit folded them up under the seat (the ankles 40-57 cm off), onto the chair's
    # legs and its seat's edge.  With the chair's points left out (the still scene) and the
    # shins refitted from hanging, they stay under the knees.  Sitting down (the first
    # frames of the activity) uncovers the chair's front legs behind the shins, and a shin
    # may hang on to one for a frame or two (bench/NOTES.md); seated, none does.
    seated, runs = _worse_end_off("sit-m-00", 73, "sit", Settings())
    assert sum(off > 0.1 for off in seated) <= 3 and max(seated[8:]) <= 0.1, seated
    # the estimates say what ran: seated shins are refitted, within the fit's iterations
    assert sum(bool(r) for r in runs) >= len(seated) / 2, runs
    assert all(1 <= n <= Settings().criteria.max_iterations for r in runs for n in r), runs
    with_chair, _ = _worse_end_off("sit-m-00", 73, "sit", Settings(still_frames=0))
    assert max(with_chair) > 0.3, with_chair  # the chair's points in, the shins' refit alone
    alone = Settings(still_frames=0, shin_refit_support=0.0, arm_refit_support=0.0)
    folded, none = _worse_end_off("sit-m-00", 73, "sit", alone)
    assert max(folded) > 0.3, folded  # the fit alone
    assert not any(none), none


def test_chair_points_under_a_folded_shin_do_not_win_it_the_comparison():
    # Sitting down, her left shin folded under the seat for ten frames, onto chair points
    # the still scene had not yet counted: with each point counting up to 10 cm, the fold
    # left the points below the hips 0.1 mm nearer the body than the hanging shin did.
    # Counting up to 4 cm, the chair's points gain the fold too little.
    seated, _ = _worse_end_off("sit-f-02", 78, "sit", Settings())
    assert max(seated) <= 0.1, seated
    folded, _ = _worse_end_off("sit-f-02", 78, "sit", Settings(near_cap=0.10))
    assert max(folded) > 0.3, folded


def test_hands_that_meet_in_a_clap_keep_their_own_rays():
    # Her hands met 5-12 cm apart (frames 54-56) and her left model hand passed nearer the
    # right hand's ray: given the best pair first, it took that ray and the swap held (both
    # wrists 20-45 cm off to the end of the clap).  The least total cost keeps each ray on
    # its own hand.
    clapping, _ = _worse_end_off("clap-f-03", 80, "clap", Settings(), ends="wrist")
    assert max(clapping) <= 0.15, clapping


def test_sight_lines_refute_a_spot_only_where_a_point_was_measured_behind_it():
    # the sensor at the origin looks along +x at a wall 3 m away (a 1 cm grid) of which
    # something near it hides the half with y > 0: the wall's points there are not measured
    ys, zs = np.meshgrid(np.arange(-0.6, 0.0, 0.01), np.arange(-0.5, 0.5, 0.01))
    wall = np.column_stack([np.full(ys.size, 3.0), ys.ravel(), zs.ravel()])
    sight = SightLines(wall, np.zeros(3))
    assert sight.share_seen_through(np.array([[2.0, -0.2, 0.0]])) == 1.0  # the wall behind
    assert sight.share_seen_through(np.array([[2.0, 0.2, 0.0]])) == 0.0  # hidden behind
    assert sight.share_seen_through(np.array([[2.95, -0.2, 0.0]])) == 0.0  # the wall's own
    assert sight.share_seen_through(np.array([[2.0, -0.2, 1.0]])) == 0.0  # above the wall
    spots = np.array([[2.0, y, 0.0] for y in (-0.3, -0.1, 0.1, 0.3)])
    assert sight.share_seen_through(spots) == 0.5
    assert SightLines(np.empty((0, 3)), np.zeros(3)).share_seen_through(spots) == 0.0


def test_a_kicks_back_swing_hidden_behind_the_thigh_is_found_folded():
    # The kick begins with a back-swing: the foot rises behind the knee where the thigh
    # and the other leg hide the shin (its support 3-9 points).  Hanging, its refit and
    # the fit none of them is a shin folded back, and the foot lay 34-51 cm off until the
    # forward kick showed it again.  Tried folded at 60 and 110 deg of knee flexion too,
    # and judged by what the sensor saw through as well as by the points, it is found.
    kicking, _ = _worse_end_off("kick-m-04", 64, "kick", Settings())
    assert max(kicking) <= 0.25 and sum(o > 0.15 for o in kicking) <= 2, kicking
    unfolded, _ = _worse_end_off("kick-m-04", 64, "kick", Settings(shin_folds=()))
    assert sum(o > 0.3 for o in unfolded) >= 4, unfolded


def test_a_walkers_feet_below_the_sensors_view_are_not_folded():
    # Near the sensor, the walker's feet are below its view and her shins show 0-30 points:
    # hidden, as a back-swing's.  Nothing refutes them hanging, though: no sight line
    # passes where they would hang.  Folds offered all the same took the left shin up
    # behind the knee (the ankle 39-56 cm off for nine frames, 85-93, as she stops).
    hanging, _ = _worse_end_off("walk-f-03", 94, None, Settings())
    assert max(hanging[84:]) <= 0.2, hanging
    # folds whatever the sight lines say
    folded, _ = _worse_end_off("walk-f-03", 94, None, Settings(hang_refuted=0.0))
    assert min(folded[85:]) >= 0.3, folded


def test_a_balancing_persons_lifted_shin_stays_where_the_fit_put_it():
    # A lifted shin shows as few points as a seated one, and is truly where the fit put
    # it: of the fit, the shin hanging and its refit, the fit leaves the cloud nearest the
    # body.  Without the still scene the fit is no candidate (the chair would win it) and
    # the shin was left hanging, the foot 20-26 cm off.
    kept, _ = _worse_end_off("balance-m-00", 89, "balance", Settings())
    assert np.percentile(kept, 95) <= 0.05, kept
    hung, _ = _worse_end_off("balance-m-00", 89, "balance", Settings(still_frames=0))
    assert np.median(hung) >= 0.15, hung


def test_a_walkers_arm_that_lost_its_points_is_found_again():
    # Walking towards the sensor, the arm that the prediction carried past the turn of its
    # swing lost its points (the torso took them) and the hand ray held the hand on the
    # ray at any depth: 60 cm behind the body.  Refitted from hanging, it finds them again.
    sequence = next(s for s in activity_set() if s.name == "walk-f-00")
    frames = list(islice(frames_of(sequence), 60))
    walking = [k for k, f in enumerate(frames) if f.label.phase == "activity"]

    def hand_off(settings: Settings) -> list[float]:
        tracker, off = BodyTracker(settings), []
        for frame in frames:
            tracker.predict(frame.observation.stamp)
            estimate = tracker.update(frame.observation)
            assert estimate is not None and not estimate.lost
            mine = feature_points(estimate.model.shape, estimate.model.poses)
            off.append(float(np.linalg.norm(mine["l_hand"] - frame.truth["l_hand"])))
        return [off[k] for k in walking]

    assert len(walking) >= 15
    found = hand_off(Settings())
    assert max(found) <= 0.2, found
    lost = hand_off(Settings(arm_refit_support=0.0))  # the arm's refit off
    assert max(lost) > 0.4, lost
