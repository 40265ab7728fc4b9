"""Recordings of the bus in MCAP, and their playback.

A recording is an MCAP file with zstd-compressed chunks.  Every key gets a
channel whose topic is the key *below the robot* (``sensors/tof``, not
``hri/biron/sensors/tof``), so that a recording plays onto any robot; its
messages are the XML documents exactly as they travelled (message encoding
``xml``) and its schema is the XSD of the document's family (schema encoding
``xsd``, schema name the root element in Clark notation,
``{urn:hri:sensors:1}PointCloud``).  The file also holds a metadata record
``hri`` (robot, creation time, format version), every XSD file it uses as an
attachment ``schemas/<file>.xsd`` (``common.xsd`` included, which the others
include) and, when known, the supervisor's ``SystemState`` at the start as the
attachment ``system_state.xml``.

Reading tolerates damage.  :class:`Recording` streams the records in file
order with mcap's ``StreamReader``, keeping the byte offset of each, and yields
every valid message up to the first truncated or corrupt record (bad CRC, bad
zstd data, garbage), then raises :class:`~common.errors.RecordingError` with
that record's offset: the valid part still plays.  A message that fails the
hardened parser or its schema is skipped with a warning.  :func:`schedule`
turns messages into due times (pure: no clock, no bus) and :func:`play` sends
them at those times.
"""

from __future__ import annotations

import collections
import itertools
import logging
import math
import os
import re
import struct
import threading
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, BinaryIO, NamedTuple, cast

import zstandard
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, Header, McapRecord, Metadata, Schema
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from common.bus import KEY_PART
from common.errors import ConfigError, RecordingError, Rejected
from common.messages import Message, decode, type_of
from common.messages.system import SystemState
from common.xml import parse, registry, root_name

log = logging.getLogger(__name__)

#: Version of the layout described above; a reader refuses any other.
FORMAT = "1"
METADATA_NAME = "hri"
MESSAGE_ENCODING = "xml"
SCHEMA_ENCODING = "xsd"
SYSTEM_STATE_ATTACHMENT = "system_state.xml"
#: A chunk is closed when it holds this much (before compression) ...
CHUNK_BYTES = 1024 * 1024
#: ... or this much log time, so that a crash loses at most about a second.
CHUNK_SPAN_NS = 1_000_000_000
#: Largest record, and largest uncompressed chunk, a reader accepts: a chunk holds about
#: CHUNK_BYTES plus one document (4 MiB at most); a longer length field is corrupt.
MAX_RECORD_BYTES = 64 * 1024 * 1024
#: :func:`play` sleeps until this long before a message is due, then spins (s).
SPIN = 0.001
#: :func:`play` reads at most this many messages ahead of the one due next.
READ_AHEAD = 32
#: After a send, :func:`play` leaves the CPU to the transport this long before reading on (s).
SETTLE = 0.0003
#: Longest single sleep of :func:`play`, so that it notices ``stop`` (s).
STOP_POLL = 0.05

_MAGIC = b"\x89MCAP0\r\n"
# A key below the robot: parts that common.bus.key accepts, without its wildcards.
_PART = KEY_PART.pattern
_KEY = re.compile(rf"{_PART}(?:/{_PART})*")
# A Zenoh key-expression pattern: chunks that are *, ** or text with $* wildcards.
_CHUNK = r"(?:\*\*?|(?:[A-Za-z0-9_.\-]|\$\*)+)"
_PATTERN = re.compile(rf"{_CHUNK}(?:/{_CHUNK})*")
# What mcap and zstandard raise on bytes that are not what they should be.
_CORRUPT = (McapError, ValueError, struct.error, zstandard.ZstdError)


def relative_key(robot: str, key_expr: str) -> str:
    """A key below its robot: ``hri/biron/sensors/tof`` gives ``sensors/tof``.

    A key already below the robot (not starting with ``hri/``) is returned as it is.

    Raises
    ------
    ValueError
        The key belongs to another robot, has wildcards or is not a valid key.
    """
    prefix = f"hri/{robot}/"
    if key_expr.startswith(prefix):
        below = key_expr[len(prefix) :]
    elif key_expr.startswith("hri/"):
        raise ValueError(f"{key_expr} is not a key of robot {robot}")
    else:
        below = key_expr
    if not _KEY.fullmatch(below):
        raise ValueError(f"{key_expr!r} is not a key (parts must match {_PART}, no wildcards)")
    return below


def _schema_name(kind: type[Message]) -> str:
    return f"{{{kind.NAMESPACE}}}{kind.TAG}"


def _schema_type(schema: Schema | None) -> type[Message] | None:
    """The message type an MCAP schema describes, or ``None`` if it is not one of ours."""
    if schema is None or schema.encoding != SCHEMA_ENCODING or not schema.name.startswith("{"):
        return None
    namespace, closed, name = schema.name[1:].partition("}")
    return type_of(namespace, name) if closed else None


def _message_type(data: bytes) -> type[Message]:
    """The type of a document, from its root element (hardened parser, no schema)."""
    namespace, name = root_name(parse(data))
    kind = type_of(namespace, name)
    if kind is None:
        raise Rejected("unknown", f"no message type <{name}> in namespace {namespace!r}")
    return kind


# -- writing -----------------------------------------------------------------------


class Recorder:
    """Writes a recording; use it as a context manager so the file is always finished.

    Parameters
    ----------
    path : str or PathLike
        The file to create; an existing file is never overwritten (``FileExistsError``).
    robot : str
        The robot whose keys are recorded; keys are stored below it.
    system_state : bytes, optional
        A ``SystemState`` document, stored as the attachment ``system_state.xml``.
    chunk_bytes : int
        Size at which a chunk is closed, bytes before compression.
    created_ns : int, optional
        When recording began, ns since the Unix epoch (default: now); given, the
        same documents make the same file.

    Attributes
    ----------
    counts : Counter
        Documents written per key (below the robot).

    Raises
    ------
    Rejected
        ``system_state`` is not a valid ``SystemState`` document.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        robot: str,
        system_state: bytes | None = None,
        *,
        chunk_bytes: int = CHUNK_BYTES,
        created_ns: int | None = None,
    ) -> None:
        if not re.fullmatch(_PART, robot):
            raise ValueError(f"robot {robot!r} must match {_PART}")
        if system_state is not None:
            decode(system_state, SystemState)
        self.path = Path(path)
        self.robot = robot
        self.counts: collections.Counter[str] = collections.Counter()
        self._schemas: dict[type[Message], int] = {}
        self._channels: dict[tuple[str, type[Message]], int] = {}
        self._attached: set[str] = set()
        self._chunk_began: int | None = None
        self._file = self.path.open("xb")
        self._writer = Writer(self._file, chunk_size=chunk_bytes, compression=CompressionType.ZSTD)
        self._writer.start()
        now = time.time_ns() if created_ns is None else created_ns
        created = datetime.fromtimestamp(now / 1e9, UTC).isoformat(timespec="milliseconds")
        self._writer.add_metadata(
            METADATA_NAME, {"robot": robot, "created": created, "format": FORMAT}
        )
        self._attach(registry().directory / "common.xsd", now)
        if system_state is not None:
            self._writer.add_attachment(
                now, now, SYSTEM_STATE_ATTACHMENT, "application/xml", system_state
            )

    def write(
        self,
        key_expr: str,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int,
        kind: type[Message] | None = None,
    ) -> None:
        """Append one document, unchanged.

        Parameters
        ----------
        key_expr : str
            The key it travelled on, in full (``hri/<robot>/...``) or below the robot.
        data : bytes
            The document as it went over the bus.
        log_time_ns : int
            When it was received, ns since the Unix epoch.
        publish_time_ns : int
            Its ``stamp``, ns.
        kind : message type, optional
            The document's type when the caller has decoded it already (a subscriber, a
            generator of documents); otherwise the document is parsed to find it.

        Raises
        ------
        Rejected
            The bytes are not a document of a known message type; nothing is written.
        ValueError
            The key is not a key of this robot.
        """
        key_below = relative_key(self.robot, key_expr)
        kind = kind or _message_type(data)
        channel = self._channels.get((key_below, kind))
        if channel is None:
            channel = self._add_channel(key_below, kind, log_time_ns)
        self._writer.add_message(channel, log_time_ns, data, publish_time_ns)
        self.counts[key_below] += 1
        if self._chunk_began is None:
            self._chunk_began = log_time_ns
        elif log_time_ns - self._chunk_began >= CHUNK_SPAN_NS:
            self._writer.flush()
            self._chunk_began = None

    def _add_channel(self, key_below: str, kind: type[Message], log_time_ns: int) -> int:
        schema = self._schemas.get(kind)
        if schema is None:
            xsd = registry().file(kind.NAMESPACE)
            schema = self._writer.register_schema(
                _schema_name(kind), SCHEMA_ENCODING, xsd.read_bytes()
            )
            self._schemas[kind] = schema
            self._attach(xsd, log_time_ns)
        channel = self._writer.register_channel(key_below, MESSAGE_ENCODING, schema)
        self._channels[(key_below, kind)] = channel
        return channel

    def _attach(self, xsd: Path, log_time_ns: int) -> None:
        name = f"schemas/{xsd.name}"
        if name not in self._attached:
            self._writer.add_attachment(
                log_time_ns, log_time_ns, name, "application/xml", xsd.read_bytes()
            )
            self._attached.add(name)

    def close(self) -> None:
        """Write the summary and close the file; closing twice does nothing."""
        if self._file.closed:
            return
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


# -- reading -----------------------------------------------------------------------


@dataclass(frozen=True)
class RecordedMessage:
    """One document of a recording.

    Attributes
    ----------
    log_time_ns : int
        When the recorder received it, ns since the Unix epoch.
    publish_time_ns : int
        Its ``stamp``, ns.
    key : str
        The key below the robot, e.g. ``sensors/tof``.
    type_name : str
        Its root element's local name, e.g. ``PointCloud``.
    data : bytes
        The document as it went over the bus.
    """

    log_time_ns: int
    publish_time_ns: int
    key: str
    type_name: str
    data: bytes


class _Truncated(Exception):
    """A read past the end of the file."""


class _Source:
    """A file as StreamReader reads it, refusing short reads and knowing its position."""

    def __init__(self, file: BinaryIO, size: int) -> None:
        self._file = file
        self.size = size
        self.position = 0

    def read(self, count: int) -> bytes:
        # Checked before reading: a corrupt length must not make us allocate gigabytes.
        if count > self.size - self.position:
            raise _Truncated
        data = self._file.read(count)
        if len(data) < count:
            raise _Truncated
        self.position += count
        return data


def _truncation(offset: int, size: int) -> str:
    if offset >= size:
        return "truncated: the file ends here, before the end of the recording"
    return f"truncated: the record that starts here runs past the end of the file ({size} bytes)"


def _scan(path: Path) -> Generator[tuple[int, McapRecord], None, None]:
    """Every record of a file in order, with the byte offset it starts at.

    The records of a chunk come with the chunk's offset.  Raises
    :class:`RecordingError` at the first record that is truncated or corrupt.
    """
    size = path.stat().st_size
    with path.open("rb") as file:
        source = _Source(file, size)
        # StreamReader reads only through read(); it does not need a real IO object.
        reader = StreamReader(
            cast(IO[bytes], source), emit_chunks=True, record_size_limit=MAX_RECORD_BYTES
        )
        records = reader.records
        while True:
            offset = source.position
            try:
                record = next(records, None)
            except _Truncated:
                raise RecordingError(str(path), offset, _truncation(offset, size)) from None
            except _CORRUPT as exc:
                raise RecordingError(str(path), offset, f"corrupt record: {exc}") from None
            if record is None:
                return
            if isinstance(record, Chunk):
                for inner in _unpack(path, offset, record):
                    yield offset, inner
            else:
                yield offset, record


def _unpack(path: Path, offset: int, chunk: Chunk) -> list[McapRecord]:
    """The records of a chunk, after checking its size and CRC."""
    if chunk.uncompressed_size > MAX_RECORD_BYTES:
        raise RecordingError(
            str(path),
            offset,
            f"corrupt chunk: it claims {chunk.uncompressed_size} bytes uncompressed, "
            f"over the limit of {MAX_RECORD_BYTES}",
        )
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except _CORRUPT as exc:
        raise RecordingError(str(path), offset, f"corrupt chunk: {exc}") from None


def _check(data: bytes, kind: type[Message]) -> None:
    """Raise :class:`Rejected` unless ``data`` is a schema-valid document of ``kind``.

    The hardened parser (with the size limit of ``kind``) and the schema, not
    the model: receivers build the model anyway, and this costs a fraction of
    it for a camera frame, which matters when playing in real time.
    """
    root = parse(data, max_bytes=kind.MAX_BYTES)
    namespace, name = root_name(root)
    if (namespace, name) != (kind.NAMESPACE, kind.TAG):
        raise Rejected("unexpected", f"a <{name}> document on a channel of {kind.TAG}")
    registry().validate(root)


@dataclass(frozen=True)
class _Route:
    """A channel's key and type; ``problem`` says why its messages cannot be played."""

    key: str
    kind: type[Message] | None
    problem: str


def _route(channel: Channel, schemas: dict[int, Schema]) -> _Route:
    kind = _schema_type(schemas.get(channel.schema_id))
    problem = ""
    if channel.message_encoding != MESSAGE_ENCODING:
        problem = f"message encoding {channel.message_encoding!r}, not {MESSAGE_ENCODING!r}"
    elif not _KEY.fullmatch(channel.topic):
        problem = f"{channel.topic!r} is not a key below a robot"
    elif kind is None:
        problem = "its channel's schema is not an XSD of a known message type"
    return _Route(channel.topic, kind, problem)


def _hri_metadata(path: Path) -> tuple[int, Metadata | None]:
    """The ``hri`` metadata record, which follows the header, and its offset."""
    records = _scan(path)
    try:
        header = next(records, None)
        found = next(records, None)
    finally:
        records.close()
    if header is None or found is None or not isinstance(header[1], Header):
        return len(_MAGIC), None
    offset, metadata = found
    if isinstance(metadata, Metadata) and metadata.name == METADATA_NAME:
        return offset, metadata
    return offset, None


class Recording:
    """A recording opened for reading; iterating it yields its valid messages in file order.

    Every iteration reads the file again from the start, so a recording can be
    played several times (see :func:`schedule`).  An iteration yields every
    valid message before the first damaged record, then raises
    :class:`~common.errors.RecordingError` naming the record's offset; a message
    that fails the hardened parser or its schema is skipped with a warning
    naming its key and offset (the offset of its chunk).

    Parameters
    ----------
    path : str or PathLike
        The MCAP file.

    Attributes
    ----------
    robot : str
        The robot it was recorded on.
    created : str
        When recording began, ISO 8601.

    Raises
    ------
    OSError
        The file cannot be read.
    RecordingError
        It is not an MCAP file, not an hri recording, or of another format version.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        with self.path.open("rb") as file:
            if file.read(len(_MAGIC)) != _MAGIC:
                raise RecordingError(
                    str(self.path), 0, "not an MCAP file: it does not start with the MCAP magic"
                )
        offset, metadata = _hri_metadata(self.path)
        if metadata is None:
            raise RecordingError(
                str(self.path),
                offset,
                f"not an hri recording: no {METADATA_NAME!r} metadata after the MCAP header",
            )
        found = metadata.metadata.get("format")
        if found != FORMAT:
            raise RecordingError(
                str(self.path),
                offset,
                f"hri recording format {found!r}; this version reads format {FORMAT!r}",
            )
        self.robot = metadata.metadata.get("robot", "")
        self.created = metadata.metadata.get("created", "")

    def __iter__(self) -> Iterator[RecordedMessage]:
        schemas: dict[int, Schema] = {}
        routes: dict[int, _Route] = {}
        for offset, record in _scan(self.path):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                routes[record.id] = _route(record, schemas)
            elif isinstance(record, McapMessage):
                message = self._checked(offset, record, routes.get(record.channel_id))
                if message is not None:
                    yield message

    def _checked(
        self, offset: int, record: McapMessage, route: _Route | None
    ) -> RecordedMessage | None:
        if route is None:
            self._skip(offset, f"channel {record.channel_id}", "no channel record declares it")
            return None
        if route.problem or route.kind is None:
            self._skip(offset, route.key, route.problem)
            return None
        try:
            _check(record.data, route.kind)
        except Rejected as exc:
            self._skip(offset, route.key, str(exc))
            return None
        return RecordedMessage(
            record.log_time, record.publish_time, route.key, route.kind.TAG, record.data
        )

    def _skip(self, offset: int, where: str, reason: str) -> None:
        log.warning(
            "%s: skipped a message on %s (in the record at byte %d): %s",
            self.path,
            where,
            offset,
            reason,
        )


# -- summary -----------------------------------------------------------------------


@dataclass(frozen=True)
class KeySummary:
    """The messages of one key (and type) in a recording.

    Attributes
    ----------
    key : str
        Below the robot.
    type_name : str
        Message type, or the schema name when it is not a known type.
    count : int
    first_ns, last_ns : int
        Log times of the first and the last message, ns since the Unix epoch.
    """

    key: str
    type_name: str
    count: int
    first_ns: int
    last_ns: int

    @property
    def rate(self) -> float | None:
        """Mean rate, Hz; ``None`` with fewer than two messages."""
        span = (self.last_ns - self.first_ns) / 1e9
        return (self.count - 1) / span if self.count > 1 and span > 0 else None


@dataclass(frozen=True)
class RecordingInfo:
    """What ``hri bag info`` shows of a recording.

    Attributes
    ----------
    path : Path
    size : int
        File size, bytes.
    robot, created : str
        From the ``hri`` metadata.
    start_ns, end_ns : int or None
        Log times of the first and the last message; ``None`` without messages.
    keys : tuple of KeySummary
        Sorted by key.
    schemas : tuple of str
        Schema names, ``{namespace}Type``.
    attachments : tuple of str
        Attachment names in file order.
    damage : RecordingError or None
        Where the file breaks; everything above describes the part before it.
    """

    path: Path
    size: int
    robot: str
    created: str
    start_ns: int | None
    end_ns: int | None
    keys: tuple[KeySummary, ...]
    schemas: tuple[str, ...]
    attachments: tuple[str, ...]
    damage: RecordingError | None

    @property
    def duration(self) -> float:
        """Seconds from the first to the last message."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def message_count(self) -> int:
        return sum(k.count for k in self.keys)

    @property
    def has_system_state(self) -> bool:
        return SYSTEM_STATE_ATTACHMENT in self.attachments


def info(path: str | os.PathLike[str]) -> RecordingInfo:
    """Summarise a recording by scanning it, damaged or not.

    The scan checks the structure (records, chunk CRCs, zstd data), not the
    documents; playing also validates each document.

    Raises
    ------
    OSError, RecordingError
        As :class:`Recording` does when opening the file.
    """
    recording = Recording(path)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    seen: dict[int, list[int]] = {}  # channel id -> [count, first log time, last log time]
    attachments: list[str] = []
    damage = None
    try:
        for _offset, record in _scan(recording.path):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Attachment):
                attachments.append(record.name)
            elif isinstance(record, McapMessage):
                entry = seen.setdefault(record.channel_id, [0, record.log_time, record.log_time])
                entry[0] += 1
                entry[1] = min(entry[1], record.log_time)
                entry[2] = max(entry[2], record.log_time)
    except RecordingError as exc:
        damage = exc
    keys = []
    for channel_id, (count, first, last) in seen.items():
        channel = channels.get(channel_id)
        schema = schemas.get(channel.schema_id) if channel else None
        kind = _schema_type(schema)
        type_name = kind.TAG if kind else schema.name if schema else "?"
        topic = channel.topic if channel else f"(channel {channel_id})"
        keys.append(KeySummary(topic, type_name, count, first, last))
    return RecordingInfo(
        path=recording.path,
        size=recording.path.stat().st_size,
        robot=recording.robot,
        created=recording.created,
        start_ns=min((k.first_ns for k in keys), default=None),
        end_ns=max((k.last_ns for k in keys), default=None),
        keys=tuple(sorted(keys, key=lambda k: (k.key, k.type_name))),
        schemas=tuple(sorted({s.name for s in schemas.values()})),
        attachments=tuple(attachments),
        damage=damage,
    )


# -- playback ----------------------------------------------------------------------


def key_matches(pattern: str, key_below: str) -> bool:
    """Whether a key matches a Zenoh key-expression pattern; pure, without Zenoh.

    ``*`` matches one chunk (the text between two slashes), ``**`` any number
    of chunks including none, ``$*`` any text within a chunk: the same answer
    as ``zenoh.KeyExpr(pattern).intersects(zenoh.KeyExpr(key_below))`` for a
    key without wildcards.
    """
    return _match(pattern.split("/"), key_below.split("/"))


def _match(pattern: Sequence[str], chunks: Sequence[str]) -> bool:
    if not pattern:
        return not chunks
    head, rest = pattern[0], pattern[1:]
    if head == "**":
        return any(_match(rest, chunks[i:]) for i in range(len(chunks) + 1))
    return bool(chunks) and _chunk_matches(head, chunks[0]) and _match(rest, chunks[1:])


def _chunk_matches(pattern: str, chunk: str) -> bool:
    if pattern == "*":
        return True
    if "$*" not in pattern:
        return pattern == chunk
    return re.fullmatch(".*".join(map(re.escape, pattern.split("$*"))), chunk) is not None


@dataclass(frozen=True)
class PlayOptions:
    """How to play a recording.

    Attributes
    ----------
    rate : float or None
        Speed factor: 1.0 keeps the recorded timing, 2.0 plays twice as fast;
        ``None`` as fast as possible.
    start : float
        Where play begins, seconds after the first message of the recording.
    duration : float or None
        Seconds of the recording to play from ``start``; ``None``: to the end.
    keys : tuple of str
        Key-expression patterns below the robot (``sensors/*``, ``dialog/**``);
        a message plays if its key matches one.  Empty: every key.
    loops : int or None
        How many times to play; ``None``: forever.

    Raises
    ------
    ConfigError
        A value outside its range, named with the range and the value found.
    """

    rate: float | None = 1.0
    start: float = 0.0
    duration: float | None = None
    keys: tuple[str, ...] = ()
    loops: int | None = 1

    def __post_init__(self) -> None:
        if self.rate is not None and not (self.rate > 0 and math.isfinite(self.rate)):
            raise ConfigError(f"rate: expected a finite factor above 0, found {self.rate}")
        if not (self.start >= 0 and math.isfinite(self.start)):
            raise ConfigError(f"start: expected finite seconds ≥ 0, found {self.start}")
        if self.duration is not None and not self.duration > 0:
            raise ConfigError(f"duration: expected seconds above 0, found {self.duration}")
        if self.loops is not None and self.loops < 1:
            raise ConfigError(f"loops: expected at least 1 (or forever), found {self.loops}")
        for pattern in self.keys:
            if not _PATTERN.fullmatch(pattern):
                raise ConfigError(
                    f"keys: {pattern!r} is not a key expression below the robot, "
                    "such as sensors/tof, sensors/* or dialog/**"
                )


class Scheduled(NamedTuple):
    """One send of a play.

    Attributes
    ----------
    due : float
        Seconds after play began.
    key : str
        Below the robot.
    data : bytes
        The document.
    """

    due: float
    key: str
    data: bytes


def schedule(messages: Iterable[RecordedMessage], options: PlayOptions) -> Iterator[Scheduled]:
    """The sends of a play, in order; pure: no clock, no bus.

    A message of the window ``[start, start + duration]`` (seconds of log time
    after the first message) whose key matches is due at
    ``(log time - first - start) / rate``; as fast as possible, at 0.  Each
    loop begins where the previous one's last message was due.

    Parameters
    ----------
    messages : iterable of RecordedMessage
        In play order.  Iterated once per loop, so give something that can be
        iterated again (a :class:`Recording`, a list).
    options : PlayOptions

    Raises
    ------
    RecordingError
        From ``messages``, once the messages before the damage are scheduled.
    """
    selected: dict[str, bool] = {}
    began = 0.0
    for _ in itertools.count() if options.loops is None else range(options.loops):
        first: int | None = None
        last_due: float | None = None
        for message in messages:
            if first is None:
                first = message.log_time_ns
            at = (message.log_time_ns - first) / 1e9 - options.start
            if at < 0:
                continue
            if options.duration is not None and at > options.duration:
                break
            wanted = selected.get(message.key)
            if wanted is None:
                wanted = not options.keys or any(key_matches(p, message.key) for p in options.keys)
                selected[message.key] = wanted
            if wanted:
                last_due = 0.0 if options.rate is None else began + at / options.rate
                yield Scheduled(last_due, message.key, message.data)
        if last_due is None:  # nothing selected: looping would spin for ever
            return
        began = last_due


def play(
    messages: Iterable[RecordedMessage],
    options: PlayOptions,
    publish: Callable[[str, bytes], None],
    stop: threading.Event,
    clock: Callable[[], float] = time.perf_counter,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Send each document of a play when it is due; returns how many were sent.

    The driver sleeps until :data:`SPIN` before a message is due, then spins on
    ``clock``.  Reading a message (unpacking its chunk, validating it) can take
    a few milliseconds for a camera frame, so it is kept out of the way of the
    sends: the driver reads :data:`READ_AHEAD` messages before it starts the
    clock, and while it waits it reads more, :data:`SETTLE` after a send,
    starting a read only if the longest recent read would still end
    :data:`SPIN` before the next send is due.

    Parameters
    ----------
    messages : iterable of RecordedMessage
        See :func:`schedule`.
    options : PlayOptions
    publish : callable
        ``publish(key, data)`` sends one document; ``key`` is below the robot.
    stop : threading.Event
        Set it to end the play early (noticed within :data:`STOP_POLL`).
    clock, sleep : callable
        Monotonic seconds, and how to wait.

    Raises
    ------
    RecordingError
        After every valid message before the damage has been sent.
    """
    items = schedule(messages, options)
    ahead: collections.deque[Scheduled] = collections.deque()
    damage: RecordingError | None = None
    exhausted = False
    longest_read = 0.0

    def read_one() -> None:
        nonlocal damage, exhausted, longest_read
        began = clock()
        try:
            ahead.append(next(items))
        except StopIteration:
            exhausted = True
        except RecordingError as exc:
            damage, exhausted = exc, True
        # A maximum that forgets: one slow read (a cold cache) does not end read-ahead for good.
        longest_read = max(clock() - began, 0.99 * longest_read)

    while not exhausted and len(ahead) < READ_AHEAD:
        read_one()
    started = clock()
    sent = 0
    while ahead and not stop.is_set():
        deadline = started + ahead[0].due
        while (
            not exhausted and len(ahead) < READ_AHEAD and clock() + longest_read < deadline - SPIN
        ):
            read_one()
        if not _wait_until(deadline, stop, clock, sleep):
            break
        item = ahead.popleft()
        publish(item.key, item.data)
        sent += 1
        # Reading on at once (a chunk to unpack, a frame to validate) delays the delivery
        # of what was just sent: on loopback, its p99 timing error at the receiver goes
        # from about 0.5 ms to 2 ms.  Unless the next message is due sooner, wait a little.
        if ahead and started + ahead[0].due - clock() > SETTLE + SPIN:
            sleep(SETTLE)
        if not ahead and not exhausted:
            read_one()
    if damage is not None and not ahead:
        raise damage
    return sent


def _wait_until(
    deadline: float,
    stop: threading.Event,
    clock: Callable[[], float],
    sleep: Callable[[float], None],
) -> bool:
    """Sleep coarsely, then spin the last :data:`SPIN`; ``False`` if ``stop`` was set."""
    while not stop.is_set():
        left = deadline - clock()
        if left <= 0:
            return True
        if left > SPIN:
            sleep(min(left - SPIN, STOP_POLL))
    return False
