"""The activity bench's table of tracking against the truth, on hand-made features, and
the digest its tracked bodies are kept by."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from bench.activity import _code_digest, _tracking_errors
from services.activity.dataset import Labelled
from services.activity.features import FEATURE_BY_NAME, FEATURES


def column(name: str) -> int:
    return FEATURE_BY_NAME[name].number - 1


def sequence(name: str, activity: str, frames: int, seed: int) -> Labelled:
    features = np.random.default_rng(seed).normal(size=(frames, len(FEATURES)))
    labels = np.array(["idle", *[activity] * (frames - 2), "idle"])
    phases = np.array(["initialisation", *["activity"] * (frames - 2), "finalisation"])
    return Labelled(name, activity, "f", features, labels, phases)


def rows(markdown: str) -> dict[str, list[str]]:
    lines = [line for line in markdown.splitlines() if line.startswith("| ")][1:]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    return {c[0]: c[1:] for c in cells}


def test_errors_per_activity_are_the_rms_of_the_differences_worked_out_by_hand():
    sit = sequence("sit-f-00", "sit", 22, seed=0)
    clap = sequence("clap-f-00", "clap", 12, seed=1)
    truth = [sit, clap, sequence("wave-f-00", "wave", 10, seed=2)]
    off = sit.features.copy()
    off[:, column("left_lower_leg_angle_flexion")] += 0.1  # one knee 0.1 rad off
    off[:, column("right_hand_position_x")] += 0.03  # one hand 3 cm off
    off[:10, column("right_lower_arm_angle_flexion")] -= 0.6  # an elbow 34° off, 10 frames
    tracked_sit = dataclasses.replace(sit, features=off[:-1], labels=sit.labels[:-1],
                                      phases=sit.phases[:-1])  # fmt: skip
    # the truth has a last frame the tracker did not reach; the wave's labels are not the
    # truth's (its frames shifted by one): it is left out
    wave = truth[2]
    shifted = dataclasses.replace(wave, labels=np.roll(wave.labels, 1))
    per_activity, worst = _tracking_errors(truth, [tracked_sit, clap, shifted], left_out=2)
    table = rows(per_activity)
    assert set(table) == {"sit", "clap"}
    frames, knees, hips, elbows, shoulders, hands, feet, far = table["sit"]
    assert frames == "20"  # the activity frames of the 21 tracked
    assert knees == f"{np.degrees(np.sqrt(0.1**2 / 2)):.0f}" == "4"
    elbow = np.degrees(np.sqrt(0.6**2 * 9 / 20 / 2))  # 9 of the 10 are activity frames
    assert elbows == f"{elbow:.0f}"
    assert (hips, shoulders, feet) == ("0", "0", "0.0")
    assert hands == f"{100 * np.sqrt(0.03**2 / 2):.1f}" == "2.1"
    assert far == f"{100 * 9 / 20:.0f}"
    assert table["clap"][1:] == ["0", "0", "0", "0", "0.0", "0.0", "0"]  # tracked exactly
    # the sequences, worst first: the sit's hand is off, the clap is exact
    assert list(rows(worst).items()) == [
        ("sit-f-00", ["20", hands, feet, far]),
        ("clap-f-00", ["10", "0.0", "0.0", "0"]),
    ]


def test_the_title_says_how_many_sequences_were_left_out():
    truth = [sequence("sit-f-00", "sit", 8, seed=0)]
    assert "left out" not in _tracking_errors(truth, truth)[0].splitlines()[0]
    title = _tracking_errors(truth, [], left_out=3)[0].splitlines()[0]
    assert title.endswith(": 3")


def test_the_tracked_bodies_are_kept_through_a_docstring_edit_and_made_again_for_code(
    tmp_path: Path,
):
    module = tmp_path / "tracker.py"

    def digest(text: str) -> str:
        module.write_text(text)
        return _code_digest([module])

    first = digest('"""Tracks."""\nREACH = 0.1  # m\n\ndef fit():\n    return REACH\n')
    reworded = digest('"""A."""\nREACH = 0.1\n\n\ndef fit():\n    """Fit."""\n    return  REACH\n')
    retuned = digest('"""Tracks."""\nREACH = 0.2  # m\n\ndef fit():\n    return REACH\n')
    assert reworded == first
    assert retuned != first
