"""Training, evaluation and model files of the activity recogniser, on synthetic sequences.

Each synthetic activity lights up a feature column of its own (with noise), so every
method can learn it and a selector must find that column.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from common.errors import ConfigError
from services.activity import models
from services.activity.core import ActivityRecognizer
from services.activity.dataset import Labelled, splits
from services.activity.features import FEATURES
from services.activity.training import TABLE_III, Method, evaluate, select_features, train

ACTIVITIES = ("bow", "wave", "clap")
#: The column each synthetic activity lights up (one primitive, two beyond it).
SIGNATURE = {"bow": 0, "wave": 60, "clap": 111}
HRI = str(Path(sys.executable).parent / "hri")


#: Idle frames look like a bow in its column and differ only in one of their own.
IDLE_SIGNATURE = (SIGNATURE["bow"], 5)


def _sequences(seed: int = 0, idle: int = 0) -> list[Labelled]:
    """Per activity and subject ten sequences of 30 frames (5 initialisation, 20 activity,
    5 finalisation), with ``idle`` idle frames before them."""
    rng = np.random.default_rng(seed)
    out = []
    for activity in ACTIVITIES:
        for subject in ("subject-m", "subject-f"):
            for rep in range(10):
                features = rng.normal(0.0, 1.0, (idle + 30, len(FEATURES)))
                features[:idle, IDLE_SIGNATURE] += 4.0
                features[idle:, SIGNATURE[activity]] += 4.0
                labels = np.array(["idle"] * idle + [activity] * 30)
                phases = np.array(
                    ["activity"] * idle
                    + ["initialisation"] * 5 + ["activity"] * 20 + ["finalisation"] * 5
                )  # fmt: skip
                out.append(
                    Labelled(
                        f"{activity}-{subject}-{rep}", activity, subject, features, labels, phases
                    )
                )
    return out


def test_method_parse_and_labels():
    assert Method.parse("mifs10") == Method("mifs", 10)
    assert Method.parse(" Kwak-Choi5 ") == Method("kwak-choi", 5)
    assert Method.parse("all") == Method("all")
    assert Method("hcfs", 5).label == "HCFS 5 features"
    assert [m.label for m, _ in TABLE_III] == [
        "Primitive", "All features", "MIFS 5 features", "MIFS 10 features", "HCFS 5 features",
    ]  # fmt: skip
    with pytest.raises(ValueError, match="unknown method 'mifs'"):
        Method.parse("mifs")
    with pytest.raises(ValueError, match="mifs needs k ≥ 1 features, found 0"):
        Method("mifs", 0)
    with pytest.raises(ValueError, match="all selects nothing; it takes no k"):
        Method("all", 5)


@pytest.mark.parametrize("method", [Method("mifs", 1), Method("kwak-choi", 1), Method("hcfs", 1)])
def test_each_selector_finds_the_column_that_tells_the_activity(method):
    (split,) = splits(_sequences(), runs=1)
    from services.activity.dataset import frames

    X, y = frames(split.train, ACTIVITIES)
    Xv, yv = frames(split.validation, ACTIVITIES)
    for i, activity in enumerate(ACTIVITIES):
        assert select_features(method, X, y == i, (Xv, yv == i)) == (SIGNATURE[activity],)


def test_the_primitive_set_misses_what_only_later_features_tell():
    results = evaluate(
        _sequences(), [Method("primitive"), Method("all"), Method("mifs", 2)], ACTIVITIES, runs=2
    )
    primitive, everything, mifs = (r.mean_percent() for r in results)
    # 118 inputs, 115 of them noise, learn from 600 frames less well than the two that tell
    # (which leave about 2.3 % of frames on the wrong side: the columns are 4 σ apart)
    assert mifs[0] > 93 and 85 < everything[0] < mifs[0]
    # wave and clap are told by features 61 and 112, outside the primitive 45
    assert primitive[0] < 60
    by_activity = dict(zip(ACTIVITIES, results[0].correct_by_activity_percent(), strict=True))
    assert by_activity["wave"] < 60 and by_activity["clap"] < 60, by_activity
    # the activities weigh alike (as many test frames each): their mean is the whole's
    for result in results:
        assert np.mean(result.correct_by_activity_percent()) == pytest.approx(
            result.mean_percent()[0]
        )
    for result in results:
        assert len(result.scores) == 2 and len(result.seconds) == 2
        assert all(s.frames == 3 * 6 * 20 for s in result.scores)  # the 6 test sequences
        assert sum(result.mean_percent()) == pytest.approx(100.0)
    assert all(chosen["wave"][0] == SIGNATURE["wave"] for chosen in results[2].selected)


def test_learning_from_the_idle_frames_keeps_the_networks_quiet_on_them():
    sequences = _sequences(idle=10)
    seed_protocol, rest = (
        evaluate(sequences, [Method("mifs", 2)], ACTIVITIES, runs=1, rest=r)[0]
        for r in (False, True)
    )
    # trained on activity frames alone, the bow network takes an idle frame for a bow
    assert seed_protocol.false_alarms_percent() > 80
    assert rest.false_alarms_percent() < 5
    assert rest.mean_percent()[0] > 85
    assert rest.selected[0]["bow"] == (SIGNATURE["bow"], IDLE_SIGNATURE[1])
    assert all(s.frames == 3 * 6 * 20 for s in rest.scores)  # idle frames are not rated


def test_evaluation_in_two_processes_equals_one():
    sequences = _sequences()
    methods = [Method("mifs", 2)]
    one = evaluate(sequences, methods, ACTIVITIES, runs=2, jobs=1)[0]
    two = evaluate(sequences, methods, ACTIVITIES, runs=2, jobs=2)[0]
    assert one.scores == two.scores and one.selected == two.selected


def _recognizer() -> ActivityRecognizer:
    (split,) = splits(_sequences(), runs=1)
    recognizer, _ = train(Method("mifs", 2), split, ACTIVITIES)
    return recognizer


def test_a_model_file_round_trips_and_is_the_same_bytes_every_time(tmp_path):
    recognizer = _recognizer()
    first, second = tmp_path / "a.npz", tmp_path / "b.npz"
    models.save(first, recognizer, {"method": "MIFS 2"})
    models.save(second, recognizer, {"method": "MIFS 2"})
    assert first.read_bytes() == second.read_bytes()
    loaded, about = models.load(first)
    assert about == {"method": "MIFS 2"}
    X = np.random.default_rng(3).normal(size=(20, len(FEATURES)))
    np.testing.assert_array_equal(loaded.outputs(X), recognizer.outputs(X))
    assert loaded.activities == ACTIVITIES


def test_a_bad_model_file_is_refused_with_the_reason(tmp_path):
    with pytest.raises(ConfigError, match="not found: build it with 'make models'"):
        models.load(tmp_path / "missing.npz")
    garbage = tmp_path / "garbage.npz"
    garbage.write_text("not a model")
    with pytest.raises(ConfigError, match="not an activity model file"):
        models.load(garbage)
    other = tmp_path / "other.npz"
    np.savez(other, weights=np.zeros(3))
    with pytest.raises(ConfigError, match="not an activity model: no 'format' array"):
        models.load(other)
    arrays = _recognizer().to_arrays()
    arrays["feature_names"] = arrays["feature_names"][:100]
    older = tmp_path / "older.npz"
    np.savez(older, **arrays)
    with pytest.raises(ConfigError, match=r"trained on other features \(100 features"):
        models.load(older)


def test_the_service_stops_at_start_on_a_missing_model(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "services.activity", "--model", str(tmp_path / "none.npz"),
         "--connect", "tcp/127.0.0.1:9", "--mode", "peer"],
        capture_output=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert b"none.npz not found: build it with 'make models'" in result.stderr


def test_the_cli_names_a_missing_data_set(tmp_path):
    for action in ("train", "eval"):
        result = subprocess.run(
            [HRI, "activity", action, "--data", str(tmp_path / "nothing")],
            capture_output=True, timeout=60,
        )  # fmt: skip
        assert result.returncode == 1
        assert b"make the activity data set first (make data SETS=activity)" in result.stderr
    bad = subprocess.run([HRI, "activity", "eval", "--methods", "best"], capture_output=True)
    assert bad.returncode == 1 and b"unknown method 'best'" in bad.stderr


def test_the_committed_model_reads_every_feature_of_table_ii():
    recognizer, about = models.load(models.DEFAULT_MODEL)
    assert recognizer.activities == (
        "balance", "bow", "call", "clap", "flap", "handshake", "kick", "manipulate", "sit",
        "walk", "wave", "point",
    )  # fmt: skip
    assert about["method"] == "All features" and about["sequences"] == 240 and about["rest"]
    assert json.dumps(about)  # a plain description
