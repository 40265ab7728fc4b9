"""The data sets: the seed's protocols, valid scenarios, and the same bytes from the same seed."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from common.messages import decode
from common.messages.truth import ActivityLabel
from common.recording import Recording
from services.sensors import datasets
from services.sensors.motions import TABLE_I
from services.sensors.scenario import parse_scenario

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"


def test_activity_set_is_eleven_activities_and_pointing_by_two_subjects_ten_times():
    sequences = datasets.activity_set()
    assert len(sequences) == 12 * 2 * 10
    per = Counter((s.labels["activity"], s.labels["subject"]) for s in sequences)
    assert set(per.values()) == {10}
    assert {a for a, _ in per} == {*TABLE_I, "point"}
    assert len({s.scenario["seed"] for s in sequences}) == len(sequences)
    for sequence in sequences:  # each performance between two spells of idling
        steps = [step["activity"] for step in sequence.scenario["people"][0]["script"]]
        assert steps == ["idle", sequence.labels["activity"], "idle"]


def test_fusion_set_is_ten_movements_by_five_people_twice():
    sequences = datasets.fusion_set()
    assert len(sequences) == 100
    assert len({s.labels["movement"] for s in sequences}) == 10
    assert len({s.labels["person"] for s in sequences}) == 5


def test_tracking_set_has_the_hard_cases_of_the_seed():
    conditions = {s.labels["condition"] for s in datasets.tracking_set()}
    assert {"clutter", "occlusion", "illumination", "sudden-motion", "two-people"} <= conditions


@pytest.mark.parametrize("name", sorted(datasets.SETS))
def test_every_sequence_is_a_valid_scenario(name):
    for sequence in datasets.SETS[name]():
        scenario = parse_scenario(sequence.scenario, sequence.name)
        assert scenario.name == sequence.name or name == "oas"


def test_a_sequence_renders_the_same_bytes_twice_with_its_labels(tmp_path):
    sequence = next(s for s in datasets.activity_set() if s.name == "clap-f-03")
    first, second = tmp_path / "a.mcap", tmp_path / "b.mcap"
    counts = datasets.render(sequence, first)
    datasets.render(sequence, second)
    assert first.read_bytes() == second.read_bytes()
    messages = list(Recording(first))
    assert Counter(m.key for m in messages) == {f"sensors/{k}": v for k, v in counts.items()}
    labels = [decode(m.data) for m in messages if m.key == "sensors/truth/activity"]
    runs = [(label.activity, label.phase) for label in labels if isinstance(label, ActivityLabel)]
    segments = [r for i, r in enumerate(runs) if i == 0 or runs[i - 1] != r]
    idle = [("idle", phase) for phase in ("initialisation", "activity", "finalisation")]
    clap = [("clap", phase) for phase in ("initialisation", "activity", "finalisation")]
    assert segments == idle + clap + idle


def test_generate_writes_an_index_and_keeps_what_is_done(tmp_path, monkeypatch):
    few = datasets.tracking_set()[:1]
    few = [
        datasets.Sequence(s.name, s.scenario | {"duration": 0.5}, s.streams, s.labels) for s in few
    ]
    monkeypatch.setitem(datasets.SETS, "tracking", lambda: few)
    datasets.generate(["tracking"], tmp_path, workers=1)
    index = json.loads((tmp_path / "tracking" / "index.json").read_text())
    entry = index["sequences"][0]
    assert entry["name"] == few[0].name and entry["documents"]["camera"] == 8
    recording = tmp_path / "tracking" / entry["file"]
    before = recording.stat().st_mtime_ns
    datasets.generate(["tracking"], tmp_path, workers=1)  # nothing changed: nothing rendered
    assert recording.stat().st_mtime_ns == before
    assert json.loads((tmp_path / "tracking" / "index.json").read_text()) == index


def test_the_committed_samples_are_what_make_samples_renders(tmp_path):
    for sequence, span in datasets.samples():
        path = tmp_path / f"{sequence.name}.mcap"
        datasets.render(sequence, path, span=span)
        committed = RECORDINGS / path.name
        assert committed.exists(), f"run 'make samples' to create {committed}"
        assert path.read_bytes() == committed.read_bytes(), f"{committed} is stale: make samples"
