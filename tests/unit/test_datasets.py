"""The data sets: the seed's protocols, valid scenarios, and the same bytes from the same seed."""

from __future__ import annotations

import itertools
import json
import math
from collections import Counter
from pathlib import Path

import pytest
from lxml import etree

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


def _same_document(rendered: bytes, committed: bytes) -> bool:
    """The same document, its numbers to within rounding: a CPU with other vector units
    (AVX-512 or not) rounds a float's last bit differently in a covariance's eigenvectors."""
    if rendered == committed:
        return True
    a, b = etree.fromstring(rendered), etree.fromstring(committed)
    for x, y in itertools.zip_longest(a.iter(), b.iter()):
        if x is None or y is None or x.tag != y.tag or set(x.attrib) != set(y.attrib):
            return False
        for value, other in [(x.text, y.text), *((x.get(k), y.get(k)) for k in x.attrib)]:
            if value != other and not _close(value, other):
                return False
    return True


def _close(value: str | None, other: str | None) -> bool:
    try:
        return math.isclose(float(value or ""), float(other or ""), rel_tol=1e-9, abs_tol=1e-12)
    except ValueError:
        return False


def test_the_committed_samples_are_what_make_samples_renders(tmp_path):
    for sequence, span in datasets.samples():
        path = tmp_path / f"{sequence.name}.mcap"
        datasets.render(sequence, path, span=span)
        committed = RECORDINGS / path.name
        assert committed.exists(), f"run 'make samples' to create {committed}"
        rendered, kept = list(Recording(path)), list(Recording(committed))
        assert len(rendered) == len(kept), f"{committed} is stale: make samples"
        for new, old in zip(rendered, kept, strict=True):
            assert (new.key, new.log_time_ns) == (old.key, old.log_time_ns), committed
            assert _same_document(new.data, old.data), f"{committed} is stale ({new.key})"


def test_a_sample_that_differs_in_more_than_rounding_is_stale():
    document = b'<Tracks stamp="1.5"><ellipse u="205.48716260697827" kind="hand"/></Tracks>'
    rounded = document.replace(b"205.48716260697827", b"205.48716260697830")
    assert _same_document(document, rounded)
    assert not _same_document(document, document.replace(b"205.487", b"205.488"))
    assert not _same_document(document, document.replace(b"hand", b"face"))
    assert not _same_document(document, document.replace(b' kind="hand"', b""))
