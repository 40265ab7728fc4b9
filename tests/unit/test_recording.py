"""Recordings: what is written reads back unchanged, damage stops reading where it is, and
the scheduler and the driver keep the recorded timing."""

from __future__ import annotations

import itertools
import logging
import threading
from pathlib import Path

import numpy as np
import pytest
import zenoh
from mcap.reader import make_reader
from mcap.writer import Writer

from common.arrays import Array
from common.errors import ConfigError, RecordingError, Rejected
from common.messages import Message, encode
from common.messages.dialog import Reply, Utterance
from common.messages.sensors import PointCloud
from common.messages.system import SystemState
from common.recording import (
    SPIN,
    PlayOptions,
    RecordedMessage,
    Recorder,
    Recording,
    info,
    key_matches,
    play,
    relative_key,
    schedule,
)
from common.xml import SCHEMA_DIR
from tests.conftest import ROOT

T0 = 1_800_000_000 * 10**9  # log times: ns since the epoch
MS = 10**6
INVALID = ROOT / "schemas" / "examples" / "invalid"


def cloud(stamp: float, points: int = 500) -> PointCloud:
    xyz = np.random.default_rng(int(stamp * 1000)).uniform(-3, 3, (points, 3)).astype(np.float32)
    return PointCloud(
        stamp=stamp,
        source="sensors",
        frame="tof",
        width=160,
        height=124,
        min_range=0.5,
        max_range=7.5,
        points=Array.from_numpy(xyz),
    )


def session(count: int = 12) -> list[tuple[str, Message]]:
    """Utterances, their replies and point clouds, in the order they went over the bus."""
    out: list[tuple[str, Message]] = []
    for i in range(count // 3):
        stamp = 1000.0 + i * 0.1
        out.append(
            (
                "hri/biron/dialog/utterance",
                Utterance(stamp=stamp, source="cli", id=f"u{i}", text="hi"),
            )
        )
        out.append(
            (
                "hri/biron/dialog/reply",
                Reply(stamp=stamp, source="dialog", corr=f"u{i}", act="inform", text="hello"),
            )
        )
        out.append(("hri/biron/sensors/tof", cloud(stamp)))
    return out


def record(path: Path, *, chunk_bytes: int = 5_000, system_state: bytes | None = None):
    """Write the session; returns the messages as they must read back."""
    expected = []
    with Recorder(path, "biron", system_state, chunk_bytes=chunk_bytes) as recorder:
        for i, (key, message) in enumerate(session()):
            data = encode(message)
            log_time, publish_time = T0 + i * 10 * MS, round(message.stamp * 1e9)
            recorder.write(key, data, log_time, publish_time)
            below = key.removeprefix("hri/biron/")
            expected.append(RecordedMessage(log_time, publish_time, below, message.TAG, data))
    return expected


def read(path: Path) -> tuple[list[RecordedMessage], RecordingError | None]:
    """Every message an iteration yields, and the error that ends it, if any."""
    got: list[RecordedMessage] = []
    try:
        for message in Recording(path):
            got.append(message)
    except RecordingError as exc:
        return got, exc
    return got, None


def chunks(path: Path) -> list:
    with path.open("rb") as file:
        summary = make_reader(file).get_summary()
    assert summary is not None
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


# -- writing and reading --------------------------------------------------------------


def test_what_is_written_reads_back_message_by_message(tmp_path):
    path = tmp_path / "session.mcap"
    expected = record(path)
    got, damage = read(path)
    assert damage is None
    assert got == expected
    assert len(chunks(path)) > 3  # the damage tests below need several chunks


def test_keys_are_stored_below_the_robot(tmp_path):
    assert relative_key("biron", "hri/biron/sensors/tof") == "sensors/tof"
    assert relative_key("biron", "sensors/tof") == "sensors/tof"
    with pytest.raises(ValueError, match="not a key of robot biron"):
        relative_key("biron", "hri/other/sensors/tof")
    with pytest.raises(ValueError, match="no wildcards"):
        relative_key("biron", "sensors/*")
    path = tmp_path / "r.mcap"
    record(path)
    with path.open("rb") as file:
        summary = make_reader(file).get_summary()
    assert summary is not None
    topics = {c.topic for c in summary.channels.values()}
    assert topics == {"dialog/utterance", "dialog/reply", "sensors/tof"}


def test_a_document_of_no_known_type_is_refused_and_not_written(tmp_path):
    path = tmp_path / "r.mcap"
    with Recorder(path, "biron") as recorder:
        with pytest.raises(Rejected, match="no message type <Thing>") as refused:
            recorder.write("x/y", b'<Thing xmlns="urn:other:1" stamp="1"/>', T0, T0)
        assert refused.value.code == "unknown"
        with pytest.raises(Rejected) as refused:
            recorder.write("x/y", b"<unclosed", T0, T0)
        assert refused.value.code == "malformed"
    assert read(path) == ([], None)
    assert info(path).keys == ()


def test_schemas_attachments_and_metadata_are_stored(tmp_path):
    path = tmp_path / "r.mcap"
    state = SystemState(stamp=1.0, source="supervisor", robot="biron", host="h", phase="running")
    record(path, system_state=encode(state))
    with path.open("rb") as file:
        reader = make_reader(file)
        summary = reader.get_summary()
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert summary is not None
    schemas = {s.name: s for s in summary.schemas.values()}
    assert set(schemas) == {
        "{urn:hri:dialog:1}Utterance",
        "{urn:hri:dialog:1}Reply",
        "{urn:hri:sensors:1}PointCloud",
    }
    for name, schema in schemas.items():
        assert schema.encoding == "xsd"
        family = "sensors" if "sensors" in name else "dialog"
        assert schema.data == (SCHEMA_DIR / f"{family}.xsd").read_bytes()
    assert {c.message_encoding for c in summary.channels.values()} == {"xml"}
    assert set(attachments) == {
        "schemas/common.xsd",
        "schemas/dialog.xsd",
        "schemas/sensors.xsd",
        "system_state.xml",
    }
    assert attachments["schemas/common.xsd"] == (SCHEMA_DIR / "common.xsd").read_bytes()
    assert attachments["system_state.xml"] == encode(state)
    assert metadata["hri"]["robot"] == "biron"
    assert metadata["hri"]["format"] == "1"
    assert metadata["hri"]["created"][:2] == "20"


def test_a_system_state_that_is_not_one_is_refused(tmp_path):
    with pytest.raises(Rejected):
        utterance = Utterance(stamp=1, source="cli", id="u", text="hi")
        Recorder(tmp_path / "r.mcap", "biron", encode(utterance))
    assert not (tmp_path / "r.mcap").exists()


def test_an_existing_file_is_never_overwritten(tmp_path):
    path = tmp_path / "r.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(FileExistsError):
        Recorder(path, "biron")
    assert path.read_bytes() == b"precious"


# -- damage -----------------------------------------------------------------------------


@pytest.mark.parametrize("where", ["inside chunk 2", "end of chunk 2", "inside the summary", "end"])
def test_a_truncated_file_yields_the_messages_before_the_cut(tmp_path, where):
    path = tmp_path / "r.mcap"
    expected = record(path)
    index = chunks(path)
    data = path.read_bytes()
    cut = {
        "inside chunk 2": index[2].chunk_start_offset + index[2].chunk_length // 2,
        "end of chunk 2": index[2].chunk_start_offset + index[2].chunk_length,
        "inside the summary": len(data) - 100,
        "end": len(data) - 1,
    }[where]
    (tmp_path / "cut.mcap").write_bytes(data[:cut])
    got, damage = read(tmp_path / "cut.mcap")
    whole_chunks = [c for c in index if c.chunk_start_offset + c.chunk_length <= cut]
    last_time = max(c.message_end_time for c in whole_chunks)
    assert got == [m for m in expected if m.log_time_ns <= last_time]
    assert damage is not None
    assert damage.offset <= cut
    assert "truncated" in damage.reason
    assert f"at byte {damage.offset}" in str(damage)
    if where == "inside chunk 2":
        assert damage.offset == index[2].chunk_start_offset


@pytest.mark.parametrize("cut", [10, 30, 200])
def test_a_file_cut_in_its_first_records_yields_nothing_and_an_offset(tmp_path, cut):
    path = tmp_path / "r.mcap"
    record(path)
    (tmp_path / "cut.mcap").write_bytes(path.read_bytes()[:cut])
    got, damage = read(tmp_path / "cut.mcap")
    assert got == []
    assert damage is not None
    assert damage.offset <= cut
    assert "truncated" in damage.reason


def damaged(tmp_path: Path, chunk: int, damage) -> tuple[list, list, int]:
    """Record, damage one chunk with ``damage(bytearray, start, length)``, read it back."""
    path = tmp_path / "r.mcap"
    expected = record(path)
    target = chunks(path)[chunk]
    data = bytearray(path.read_bytes())
    damage(data, target.chunk_start_offset, target.chunk_length)
    (tmp_path / "damaged.mcap").write_bytes(data)
    before = [m for m in expected if m.log_time_ns < target.message_start_time]
    got, error = read(tmp_path / "damaged.mcap")
    assert error is not None
    assert error.offset == target.chunk_start_offset
    return got, before, error


def test_a_flipped_byte_inside_a_chunk_stops_reading_at_that_chunk(tmp_path):
    def flip(data: bytearray, start: int, length: int) -> None:
        data[start + length // 2] ^= 0x40

    got, before, error = damaged(tmp_path, 3, flip)
    assert got == before
    assert "corrupt chunk" in error.reason


def test_garbage_over_a_chunk_stops_reading_at_that_chunk(tmp_path):
    def garbage(data: bytearray, start: int, _length: int) -> None:
        data[start : start + 64] = np.random.default_rng(1).bytes(64)

    got, before, error = damaged(tmp_path, 2, garbage)
    assert got == before
    assert "corrupt record" in error.reason


def test_an_invalid_document_is_skipped_with_its_key_named(tmp_path, caplog):
    path = tmp_path / "r.mcap"
    valid = encode(Utterance(stamp=1, source="cli", id="u1", text="hi"))
    missing_id = (INVALID / "dialog" / "missing-id.xml").read_bytes()
    with Recorder(path, "biron") as recorder:
        recorder.write("dialog/utterance", valid, T0, T0)
        recorder.write("dialog/utterance", missing_id, T0 + MS, T0)
        recorder.write("dialog/utterance", valid, T0 + 2 * MS, T0)
    with caplog.at_level(logging.WARNING, logger="common.recording"):
        got, damage = read(path)
    assert damage is None
    assert [m.log_time_ns for m in got] == [T0, T0 + 2 * MS]
    (warning,) = caplog.records
    assert "dialog/utterance" in warning.getMessage()
    assert "at byte" in warning.getMessage()
    assert "'id' is required" in warning.getMessage()


def test_a_file_that_is_not_an_mcap_file_is_refused(tmp_path):
    path = tmp_path / "r.mcap"
    path.write_text("<xml/>")
    with pytest.raises(RecordingError, match="not an MCAP file") as refused:
        Recording(path)
    assert refused.value.offset == 0


@pytest.mark.parametrize(
    ("metadata", "reason"),
    [
        (
            {"robot": "biron", "format": "2"},
            "hri recording format '2'; this version reads format '1'",
        ),
        (None, "not an hri recording"),
    ],
)
def test_an_mcap_file_of_another_format_is_refused(tmp_path, metadata, reason):
    path = tmp_path / "other.mcap"
    with path.open("wb") as file:
        writer = Writer(file)
        writer.start()
        if metadata is not None:
            writer.add_metadata("hri", metadata)
        writer.finish()
    with pytest.raises(RecordingError, match=reason):
        Recording(path)


# -- info -------------------------------------------------------------------------------


def test_info_summarises_keys_counts_rates_and_stored_parts(tmp_path):
    path = tmp_path / "r.mcap"
    state = SystemState(stamp=1.0, source="supervisor", robot="biron", host="h", phase="running")
    record(path, system_state=encode(state))
    summary = info(path)
    assert summary.robot == "biron"
    assert summary.size == path.stat().st_size
    assert summary.message_count == 12
    assert summary.duration == pytest.approx(0.11)
    assert [(k.key, k.type_name, k.count) for k in summary.keys] == [
        ("dialog/reply", "Reply", 4),
        ("dialog/utterance", "Utterance", 4),
        ("sensors/tof", "PointCloud", 4),
    ]
    assert summary.keys[0].rate == pytest.approx(1 / 0.03)
    assert "{urn:hri:sensors:1}PointCloud" in summary.schemas
    assert "schemas/sensors.xsd" in summary.attachments
    assert summary.has_system_state
    assert summary.damage is None


def test_info_of_a_truncated_file_describes_the_part_before_the_cut(tmp_path):
    path = tmp_path / "r.mcap"
    expected = record(path)
    index = chunks(path)
    cut = index[3].chunk_start_offset + 10
    (tmp_path / "cut.mcap").write_bytes(path.read_bytes()[:cut])
    summary = info(tmp_path / "cut.mcap")
    assert summary.damage is not None
    assert summary.damage.offset == index[3].chunk_start_offset
    before = [m for m in expected if m.log_time_ns < index[3].message_start_time]
    assert summary.message_count == len(before)
    assert not summary.has_system_state


# -- scheduling -------------------------------------------------------------------------


def stream(times_ms: list[int], key: str = "sensors/tof") -> list[RecordedMessage]:
    return [RecordedMessage(T0 + t * MS, 0, key, "PointCloud", b"%d" % t) for t in times_ms]


def dues(messages, **options) -> list[float]:
    return [item.due for item in schedule(messages, PlayOptions(**options))]


def test_at_rate_1_due_times_are_the_recorded_times():
    assert dues(stream([0, 10, 35]), rate=1.0) == pytest.approx([0.0, 0.010, 0.035])


def test_rate_2_halves_the_gaps():
    assert dues(stream([0, 10, 35]), rate=2.0) == pytest.approx([0.0, 0.005, 0.0175])


def test_fast_makes_every_message_due_at_once():
    assert dues(stream([0, 10, 35]), rate=None) == [0.0, 0.0, 0.0]


def test_start_and_duration_select_a_window_of_the_recording():
    messages = stream([0, 100, 200, 300, 400])
    items = list(schedule(messages, PlayOptions(start=0.1, duration=0.2)))
    assert [i.data for i in items] == [b"100", b"200", b"300"]
    assert [i.due for i in items] == pytest.approx([0.0, 0.1, 0.2])


def test_key_filters_follow_zenoh_wildcards():
    messages = [
        *stream([0], "sensors/tof"),
        *stream([1], "sensors/truth/tracks"),
        *stream([2], "dialog/utterance"),
    ]

    def keys(*patterns: str) -> list[str]:
        return [i.key for i in schedule(messages, PlayOptions(keys=patterns))]

    assert keys("sensors/*") == ["sensors/tof"]
    assert keys("sensors/**") == ["sensors/tof", "sensors/truth/tracks"]
    assert keys("sensors/tof", "dialog/**") == ["sensors/tof", "dialog/utterance"]
    assert keys() == ["sensors/tof", "sensors/truth/tracks", "dialog/utterance"]


@pytest.mark.parametrize(
    "pattern",
    ["sensors/*", "sensors/**", "**", "**/tof", "*/tof", "sensors/t$*", "a/**/b", "sensors", "*"],
)
@pytest.mark.parametrize("key", ["sensors/tof", "sensors/truth/tracks", "a/b", "a/x/y/b", "tof"])
def test_the_pure_matcher_agrees_with_zenoh(pattern, key):
    assert key_matches(pattern, key) == zenoh.KeyExpr(pattern).intersects(zenoh.KeyExpr(key))


def test_each_loop_starts_where_the_previous_one_ended():
    items = list(schedule(stream([0, 10, 30]), PlayOptions(loops=3)))
    assert [i.data for i in items] == [b"0", b"10", b"30"] * 3
    assert [i.due for i in items] == pytest.approx(
        [0.0, 0.01, 0.03, 0.03, 0.04, 0.06, 0.06, 0.07, 0.09]
    )


def test_looping_for_ever_keeps_going_and_an_empty_selection_ends():
    forever = schedule(stream([0, 10]), PlayOptions(loops=None))
    assert len(list(itertools.islice(forever, 101))) == 101
    assert list(schedule(stream([0, 10]), PlayOptions(loops=None, keys=("dialog/**",)))) == []


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"rate": 0.0}, "rate: expected a finite factor above 0, found 0.0"),
        ({"rate": float("nan")}, "rate: expected"),
        ({"start": -1.0}, "start: expected finite seconds ≥ 0, found -1.0"),
        ({"duration": 0.0}, "duration: expected seconds above 0, found 0.0"),
        ({"loops": 0}, "loops: expected at least 1"),
        ({"keys": ("sensors//tof",)}, "'sensors//tof' is not a key expression"),
    ],
)
def test_bad_options_are_refused_with_the_value(options, message):
    with pytest.raises(ConfigError, match=message):
        PlayOptions(**options)


# -- the driver -----------------------------------------------------------------------


class FakeClock:
    """Time that passes only when asked: a reading takes 10 µs, a sleep its duration."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        self.now += 1e-5
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def test_the_driver_sends_each_document_at_its_due_time_in_order():
    clock = FakeClock()
    messages = stream([0, 0, 3, 10, 11, 500, 501, 2000])
    sent: list[tuple[float, bytes]] = []
    count = play(
        messages,
        PlayOptions(),
        lambda _key, data: sent.append((clock.now, data)),
        threading.Event(),
        clock,
        clock.sleep,
    )
    assert count == len(messages)
    assert [data for _, data in sent] == [m.data for m in messages]
    first = sent[0][0]
    for (at, _), message in zip(sent, messages, strict=True):
        due = (message.log_time_ns - T0) / 1e9
        assert at - first == pytest.approx(due, abs=1e-4)


def test_the_driver_stops_when_asked():
    clock = FakeClock()
    stop = threading.Event()
    sent: list[bytes] = []

    def publish(_key: str, data: bytes) -> None:
        sent.append(data)
        if len(sent) == 2:
            stop.set()

    assert play(stream([0, 10, 20, 30]), PlayOptions(), publish, stop, clock, clock.sleep) == 2
    assert sent == [b"0", b"10"]


def test_the_driver_sends_the_valid_part_then_reports_the_damage(tmp_path):
    path = tmp_path / "r.mcap"
    expected = record(path)
    index = chunks(path)
    (tmp_path / "cut.mcap").write_bytes(path.read_bytes()[: index[3].chunk_start_offset + 10])
    sent: list[bytes] = []
    clock = FakeClock()
    with pytest.raises(RecordingError, match="truncated") as damage:
        play(
            Recording(tmp_path / "cut.mcap"),
            PlayOptions(),
            lambda _key, data: sent.append(data),
            threading.Event(),
            clock,
            clock.sleep,
        )
    assert damage.value.offset == index[3].chunk_start_offset
    assert sent == [m.data for m in expected if m.log_time_ns < index[3].message_start_time]


def test_the_driver_spins_only_the_last_moment():
    clock = FakeClock()
    sleeps: list[float] = []

    def sleep(seconds: float) -> None:
        sleeps.append(seconds)
        clock.sleep(seconds)

    play(stream([0, 40]), PlayOptions(), lambda *_: None, threading.Event(), clock, sleep)
    assert sum(sleeps) == pytest.approx(0.040 - SPIN, abs=1e-4)
