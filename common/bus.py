"""The bus: Zenoh sessions, key expressions, typed XML publish/subscribe, requests.

Every process opens its session through :class:`BusConfig` (a file in
``deploy/zenoh/``, then environment variables, then command-line flags) and
talks through one :class:`Bus`:

- keys are ``hri/<robot>/<service>/<topic>``, built by :func:`key` only;
- streams (sensor data, tracks, states) are best-effort and drop on
  congestion; commands and results are reliable and block on congestion;
- Zenoh callbacks only copy the payload into the bus's :class:`Inbox` (a ring
  per stream, a FIFO per command key); the service's own loop decodes,
  validates and dispatches, so no callback ever blocks or parses;
- an input that fails decoding is counted and answered with an ``Error``
  document on ``hri/<robot>/<service>/error``, and the loop goes on;
- requests go to queryables and end with a reply or a :class:`BusTimeout`;
- a liveliness token ``hri/<robot>/alive/<service>`` says the service is ready.
"""

from __future__ import annotations

import collections
import json
import logging
import os
import re
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import zenoh

from common.errors import BusError, BusTimeout, ConfigError, Rejected, RemoteError
from common.messages import Message, decode, encode
from common.messages.error import Error
from common.xml import registry

log = logging.getLogger(__name__)

DEFAULT_ROBOT = "biron"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEPLOY_DIR = Path(__file__).resolve().parents[1] / "deploy"
Mode = Literal["client", "peer", "router"]
MODES = ("client", "peer", "router")

#: What one part of a key may hold (between slashes, wildcards aside).
KEY_PART = re.compile(r"[A-Za-z0-9_.\-]+")
_ENDPOINT = re.compile(r"(tcp|udp|tls|quic|unixsock-stream|ws)/\S+")
_EXCERPT_BYTES = 120


# -- keys ----------------------------------------------------------------------


def key(robot: str, *parts: str) -> str:
    """The key expression ``hri/<robot>/<part>/...``; ``*`` and ``**`` are allowed as parts.

    >>> key("biron", "dialog", "utterance")
    'hri/biron/dialog/utterance'
    """
    for part in (robot, *parts):
        if part not in ("*", "**") and not KEY_PART.fullmatch(part):
            raise ValueError(f"key part {part!r} must match {KEY_PART.pattern} (or be * or **)")
    return "/".join(("hri", robot, *parts))


def resolve(robot: str, name: str) -> str:
    """A user's key: ``dialog/utterance`` means ``hri/<robot>/dialog/utterance``."""
    if name.startswith("hri/"):
        return name
    return key(robot, *name.strip("/").split("/"))


# -- configuration -----------------------------------------------------------


@dataclass(frozen=True)
class BusConfig:
    """How to open a Zenoh session; ``None`` fields come from the file or the defaults.

    Precedence: command-line flag, then environment (``HRI_ROBOT``,
    ``HRI_ZENOH_CONFIG``, ``HRI_ZENOH_MODE``, ``HRI_ZENOH_CONNECT``,
    ``HRI_ZENOH_LISTEN``; endpoint lists comma-separated), then the Zenoh
    JSON5 file, then the defaults: a client of the router on
    ``tcp/127.0.0.1:7447`` with multicast scouting off.
    """

    robot: str = DEFAULT_ROBOT
    mode: Mode | None = None
    connect: tuple[str, ...] | None = None
    listen: tuple[str, ...] | None = None
    config_file: Path | None = None

    def __post_init__(self) -> None:
        if not KEY_PART.fullmatch(self.robot):
            raise ConfigError(f"robot: {self.robot!r} must match {KEY_PART.pattern}")
        if self.mode is not None and self.mode not in MODES:
            raise ConfigError(f"mode: expected one of {', '.join(MODES)}, found {self.mode!r}")
        for name in ("connect", "listen"):
            for endpoint in getattr(self, name) or ():
                if not _ENDPOINT.fullmatch(endpoint):
                    raise ConfigError(
                        f"{name}: {endpoint!r} is not a Zenoh endpoint such as {DEFAULT_ENDPOINT}"
                    )
        if self.config_file is not None and not Path(self.config_file).is_file():
            raise ConfigError(f"config file: {self.config_file} does not exist")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None, **overrides: Any) -> BusConfig:
        """Read the ``HRI_*`` variables, then apply the non-``None`` ``overrides``."""
        env = os.environ if env is None else env

        def endpoints(name: str) -> tuple[str, ...] | None:
            value = env.get(name)
            return tuple(e.strip() for e in value.split(",") if e.strip()) if value else None

        config_file = env.get("HRI_ZENOH_CONFIG")
        values: dict[str, Any] = {
            "robot": env.get("HRI_ROBOT") or DEFAULT_ROBOT,
            "mode": env.get("HRI_ZENOH_MODE") or None,
            "connect": endpoints("HRI_ZENOH_CONNECT"),
            "listen": endpoints("HRI_ZENOH_LISTEN"),
            "config_file": Path(config_file) if config_file else None,
        }
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)

    def with_mode(self, mode: Mode) -> BusConfig:
        """The same configuration in another mode."""
        return replace(self, mode=mode)

    @property
    def effective_mode(self) -> Mode:
        """The mode the session will have."""
        if self.mode is not None:
            return self.mode
        if self.config_file is not None:
            mode = _file_value(self.config_file, "mode")
            if mode in MODES:
                return mode
        return "client"

    @property
    def effective_listen(self) -> tuple[str, ...]:
        """Endpoints a router or peer listens on."""
        if self.listen is not None:
            return self.listen
        if self.config_file is not None:
            found = _file_value(self.config_file, "listen/endpoints")
            if isinstance(found, list):
                return tuple(found)
            if isinstance(found, dict):  # per-mode form: {"router": [...], ...}
                return tuple(found.get(self.effective_mode, ()))
        return (DEFAULT_ENDPOINT,) if self.effective_mode == "router" else ()

    def zenoh_config(self) -> zenoh.Config:
        """The Zenoh configuration this describes."""
        if self.config_file is not None:
            config = zenoh.Config.from_file(str(self.config_file))
        else:
            config = zenoh.Config()
            # Tests run many systems side by side on one host: never discover by multicast.
            config.insert_json5("scouting/multicast/enabled", "false")
        mode = self.effective_mode
        config.insert_json5("mode", json.dumps(mode))
        if mode == "router" or self.listen is not None:
            config.insert_json5("listen/endpoints", json.dumps(list(self.effective_listen)))
        connect = self.connect
        if connect is None and self.config_file is None and mode != "router":
            connect = (DEFAULT_ENDPOINT,)
        if connect is not None:
            config.insert_json5("connect/endpoints", json.dumps(list(connect)))
        return config


def _file_value(path: Path, name: str) -> Any:
    """A value of a Zenoh configuration file, as Python data."""
    return json.loads(zenoh.Config.from_file(str(path)).get_json(name))


def open_session(config: BusConfig) -> zenoh.Session:
    """Open a Zenoh session, with an error that names the endpoints when it fails."""
    try:
        return zenoh.open(config.zenoh_config())
    except zenoh.ZError as exc:
        where = ", ".join(config.connect or config.listen or (DEFAULT_ENDPOINT,))
        raise BusError(f"cannot open a {config.effective_mode} session ({where}): {exc}") from None


# -- the inbox -----------------------------------------------------------------


class Channel:
    """A bounded queue of one subscription: ring (drop oldest) or FIFO (refuse newest)."""

    def __init__(self, capacity: int, *, ring: bool) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, found {capacity}")
        self.capacity = capacity
        self.ring = ring
        self.items: collections.deque[Any] = collections.deque()
        self.dropped = 0  # ring: replaced by newer samples; FIFO: refused when full

    def push(self, item: Any) -> None:
        if len(self.items) >= self.capacity:
            self.dropped += 1
            if not self.ring:
                return
            self.items.popleft()
        self.items.append(item)


class Inbox:
    """Where callbacks leave samples for the service's loop; never blocks a callback."""

    def __init__(self) -> None:
        self._ready = threading.Condition()
        self._channels: list[tuple[Any, Channel]] = []
        self._next = 0

    def add(self, owner: Any, chan: Channel) -> None:
        """Serve ``chan``; :meth:`get` returns its items paired with ``owner``."""
        with self._ready:
            self._channels.append((owner, chan))

    def put(self, chan: Channel, item: Any) -> None:
        with self._ready:
            chan.push(item)
            self._ready.notify()

    def get(self, timeout: float | None) -> tuple[Any, Any] | None:
        """The next ``(owner, item)``, taking channels in turn, or ``None`` after ``timeout``."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._ready:
            while True:
                count = len(self._channels)
                for i in range(count):
                    owner, chan = self._channels[(self._next + i) % count]
                    if chan.items:
                        self._next = (self._next + i + 1) % count
                        return owner, chan.items.popleft()
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return None
                self._ready.wait(remaining)


# -- the bus -------------------------------------------------------------------


Handler = Callable[[Message], None]
QueryHandler = Callable[[Message | None], Message]


class Publisher:
    """Publishes messages of one key, numbering them and naming their source."""

    def __init__(self, bus: Bus, key_expr: str, *, stream: bool) -> None:
        self.key = key_expr
        self.stream = stream
        self._source = bus.service
        self._seq = 0
        self._pub = bus.session.declare_publisher(
            key_expr,
            congestion_control=(
                zenoh.CongestionControl.DROP if stream else zenoh.CongestionControl.BLOCK
            ),
            reliability=zenoh.Reliability.BEST_EFFORT if stream else zenoh.Reliability.RELIABLE,
            express=True,
        )

    def put(self, message: Message) -> bytes:
        """Fill in ``seq`` and ``source``, validate, send; returns the bytes sent."""
        self._seq += 1
        message.seq = self._seq
        message.source = self._source
        payload = encode(message)
        self._pub.put(payload)
        return payload

    def wait_for_subscribers(self, timeout: float) -> bool:
        """Wait until some subscriber matches this key (routes settle after a declaration)."""
        deadline = time.monotonic() + timeout
        # The stub says bool; zenoh 1.10 returns a MatchingStatus: accept both.
        while not getattr(self._pub.matching_status, "matching", self._pub.matching_status):
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def put_bytes(self, payload: bytes) -> None:
        """Send a document that is already encoded (and validated by the caller)."""
        self._pub.put(payload)


@dataclass
class Subscription:
    """One declared input: key, accepted types, handler, and its counters."""

    key: str
    types: tuple[type[Message], ...] | None
    handler: Callable[..., Any]
    channel: Channel
    kind: Literal["sample", "query", "liveliness"] = "sample"
    raw: bool = False
    received: int = 0
    rejected: int = 0
    replies: int = 0
    reported_drops: int = 0
    zenoh_entity: Any = field(default=None, repr=False)


@dataclass(frozen=True)
class Received:
    """A decoded sample as the handler of a raw subscription sees it."""

    key: str
    payload: bytes
    message: Message | None
    error: Rejected | None


class Bus:
    """A service's connection to the bus: declarations, the inbox and its loop.

    Parameters
    ----------
    config : BusConfig
        Where and how to connect.
    service : str
        The service name: it owns ``hri/<robot>/<service>/...`` and its token.
    clock : callable, optional
        Wall time for the stamps of documents the bus makes itself (errors).
    """

    def __init__(
        self, config: BusConfig, service: str, *, clock: Callable[[], float] = time.time
    ) -> None:
        if not KEY_PART.fullmatch(service):
            raise ConfigError(f"service name {service!r} must match {KEY_PART.pattern}")
        self.config = config
        self.robot = config.robot
        self.service = service
        self.clock = clock
        self.session = open_session(config)
        # every document sent or received is validated: the schemas compile now (15 ms
        # and more), not on the first document someone waits for
        registry()
        self.inbox = Inbox()
        self.subscriptions: list[Subscription] = []
        self._token: Any = None
        self._timers: list[list[Any]] = []  # [period, next due (monotonic), callback]
        self._errors = Publisher(self, self.key(service, "error"), stream=False)
        self.errors_sent = 0
        self._queries = 0

    # -- keys --

    def key(self, *parts: str) -> str:
        """``hri/<robot>/<parts...>``."""
        return key(self.robot, *parts)

    def own(self, *topic: str) -> str:
        """A key of this service: ``hri/<robot>/<service>/<topic...>``."""
        return key(self.robot, self.service, *topic)

    # -- declarations --

    def publisher(self, key_expr: str, *, stream: bool) -> Publisher:
        """A publisher of ``key_expr``: ``stream`` for best-effort newest-wins data."""
        return Publisher(self, key_expr, stream=stream)

    def subscribe(
        self,
        key_expr: str,
        types: type[Message] | Iterable[type[Message]] | None,
        handler: Callable[..., Any],
        *,
        stream: bool,
        capacity: int | None = None,
        raw: bool = False,
    ) -> Subscription:
        """Deliver documents arriving on ``key_expr`` to ``handler(message)`` in the loop.

        ``types`` are the message types accepted (``None``: any registered type).
        A stream keeps only the newest ``capacity`` samples (default 1 per
        key pattern); a command subscription queues up to ``capacity``
        (default 1024) and reports overflow.  With ``raw`` the handler gets a
        :class:`Received` for every sample, valid or not, and nothing is
        reported: for tools that watch the bus rather than serve on it.
        """
        sub = self._add(
            Subscription(
                key_expr,
                _type_tuple(types),
                handler,
                Channel(capacity or (1 if stream else 1024), ring=stream),
                raw=raw,
            )
        )
        chan = sub.channel

        def on_sample(sample: zenoh.Sample) -> None:
            self.inbox.put(chan, (str(sample.key_expr), sample.payload.to_bytes()))

        sub.zenoh_entity = self.session.declare_subscriber(key_expr, on_sample)
        return sub

    def queryable(
        self,
        key_expr: str,
        types: type[Message] | Iterable[type[Message]] | None,
        handler: QueryHandler,
    ) -> Subscription:
        """Answer requests on ``key_expr``: ``handler(request)`` returns the reply message.

        With ``types`` of ``None`` the request has no body and the handler gets ``None``.
        A handler refuses a valid document it cannot serve by raising
        :class:`~common.errors.Rejected`: the asker gets the ``Error``, the service goes on.
        Any other exception is a bug: the asker gets an ``internal`` error and it propagates.
        """
        sub = self._add(
            Subscription(key_expr, _type_tuple(types), handler, Channel(1024, ring=False), "query")
        )
        chan = sub.channel

        def on_query(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            self.inbox.put(chan, (query, payload))

        sub.zenoh_entity = self.session.declare_queryable(key_expr, on_query)
        return sub

    def watch_alive(self, handler: Callable[[str, bool], None], pattern: str = "*") -> Subscription:
        """Call ``handler(service, alive)`` in the loop as liveliness tokens come and go."""
        sub = self._add(
            Subscription(
                self.key("alive", pattern), None, handler, Channel(4096, ring=False), "liveliness"
            )
        )
        chan = sub.channel

        def on_token(sample: zenoh.Sample) -> None:
            alive = sample.kind == zenoh.SampleKind.PUT
            self.inbox.put(chan, (str(sample.key_expr).rsplit("/", 1)[-1], alive))

        sub.zenoh_entity = self.session.liveliness().declare_subscriber(
            sub.key, on_token, history=True
        )
        return sub

    def _add(self, sub: Subscription) -> Subscription:
        self.inbox.add(sub, sub.channel)
        self.subscriptions.append(sub)
        return sub

    def every(self, period: float, callback: Callable[[], None]) -> None:
        """Run ``callback()`` in the loop every ``period`` seconds."""
        if period <= 0:
            raise ValueError(f"timer period must be positive, found {period}")
        self._timers.append([period, time.monotonic() + period, callback])

    def declare_alive(self) -> None:
        """Declare the liveliness token ``hri/<robot>/alive/<service>``: this service is ready."""
        if self._token is None:
            self._token = self.session.liveliness().declare_token(self.key("alive", self.service))

    def alive(self, timeout: float = 1.0) -> set[str]:
        """Names of the services whose tokens are alive now."""
        names = set()
        for reply in self.session.liveliness().get(self.key("alive", "*"), timeout=timeout):
            if reply.ok is not None:
                names.add(str(reply.ok.key_expr).rsplit("/", 1)[-1])
        return names

    # -- requests --

    def query(
        self,
        key_expr: str,
        request: Message | None,
        expected: type[Message] | Iterable[type[Message]],
        *,
        timeout: float,
    ) -> list[Message]:
        """Send a request and return every reply; never waits longer than ``timeout``.

        Like a publisher, the bus fills in the request's ``seq`` and ``source``.

        Raises
        ------
        BusTimeout
            No queryable answered (none exists, or none within ``timeout``).
        RemoteError
            A queryable answered with an ``Error`` document.
        Rejected
            A reply was not a valid document of an ``expected`` type.
        """
        if request is not None:  # numbered and named like a published document
            self._queries += 1
            request.seq, request.source = self._queries, self.service
        payload = encode(request) if request is not None else None
        started = time.monotonic()
        replies = self.session.get(
            key_expr,
            payload=payload,
            timeout=timeout,
            consolidation=zenoh.ConsolidationMode.NONE,
        )
        answers: list[Message] = []
        for reply in replies:
            if reply.ok is not None:
                answers.append(decode(reply.ok.payload.to_bytes(), expected))
            elif reply.err is not None:
                raise _remote_error(key_expr, reply.err.payload.to_bytes())
        if not answers:
            waited = time.monotonic() - started
            if waited < timeout / 2:
                raise BusTimeout(f"no service answers {key_expr}")
            raise BusTimeout(f"no reply on {key_expr} within {timeout:g} s")
        return answers

    def request_id(self) -> str:
        """A fresh correlation id for a request (``<service>-<hex>``)."""
        return f"{self.service}-{uuid.uuid4().hex[:12]}"

    # -- errors --

    def report(
        self,
        key_expr: str,
        code: str,
        reason: str,
        payload: bytes = b"",
        corr: str | None = None,
    ) -> Error:
        """Publish an ``Error`` document about input refused on ``key_expr``; returns it."""
        error = Error(
            stamp=self.clock(),
            code=code,
            key=key_expr[:512],
            corr=corr,
            reason=reason[:4096],
            excerpt=excerpt(payload) or None,
        )
        self._errors.put(error)
        self.errors_sent += 1
        log.warning("%s refused input on %s: %s: %s", self.service, key_expr, code, reason)
        return error

    # -- the loop --

    def spin_once(self, timeout: float | None = 0.1) -> bool:
        """Handle one inbox item or due timer; ``False`` if there was nothing within ``timeout``."""
        now = time.monotonic()
        for timer in self._timers:
            if timer[1] <= now:
                timer[1] = max(timer[1] + timer[0], now)
                timer[2]()
                return True
        if self._timers:
            next_due = min(t[1] for t in self._timers) - now
            timeout = next_due if timeout is None else min(timeout, next_due)
        got = self.inbox.get(max(timeout, 0.0) if timeout is not None else None)
        if got is None:
            return False
        sub, item = got
        self._dispatch(sub, item)
        return True

    def run(self, stop: threading.Event) -> None:
        """Serve until ``stop`` is set."""
        while not stop.is_set():
            self.spin_once(0.1)

    def _dispatch(self, sub: Subscription, item: Any) -> None:
        sub.received += 1
        if sub.channel.dropped > sub.reported_drops and not sub.channel.ring:
            lost = sub.channel.dropped - sub.reported_drops
            sub.reported_drops = sub.channel.dropped
            self.report(
                sub.key,
                "overflow",
                f"{lost} commands refused: the queue of {sub.channel.capacity} was full",
            )
        if sub.kind == "liveliness":
            sub.handler(*item)
            return
        if sub.kind == "query":
            self._answer(sub, *item)
            return
        sample_key, payload = item
        try:
            message = decode(payload, sub.types)
        except Rejected as exc:
            sub.rejected += 1
            if sub.raw:
                sub.handler(Received(sample_key, payload, None, exc))
            else:
                self.report(sample_key, exc.code, exc.reason, payload)
            return
        sub.handler(Received(sample_key, payload, message, None) if sub.raw else message)

    def _answer(self, sub: Subscription, query: zenoh.Query, payload: bytes) -> None:
        query_key = str(query.key_expr)
        try:
            try:
                request = _request(payload, sub.types)
            except Rejected as exc:
                sub.rejected += 1
                error = self.report(query_key, exc.code, exc.reason, payload)
                query.reply_err(encode(error))
                return
            try:
                reply = sub.handler(request)
                sub.replies += 1
                reply.seq = sub.replies
                reply.source = self.service
                query.reply(query.key_expr, encode(reply))
            except Rejected as exc:  # the handler refuses what was asked (e.g. a bad XPath)
                sub.rejected += 1
                error = self.report(query_key, exc.code, exc.reason, payload)
                query.reply_err(encode(error))
            except Exception as exc:
                # A bug of ours: tell the asker at once, then let the service fail loudly.
                error = self.report(query_key, "internal", f"{type(exc).__name__}: {exc}")
                query.reply_err(encode(error))
                raise
        finally:
            query.drop()

    def close(self) -> None:
        """Withdraw the token and close the session."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        self.session.close()

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def _request(payload: bytes, types: tuple[type[Message], ...] | None) -> Message | None:
    if types is not None:
        return decode(payload, types)
    if payload:
        raise Rejected("unexpected", "this queryable takes no request body")
    return None


def _type_tuple(
    types: type[Message] | Iterable[type[Message]] | None,
) -> tuple[type[Message], ...] | None:
    if types is None:
        return None
    return (types,) if isinstance(types, type) else tuple(types)


def _remote_error(key_expr: str, payload: bytes) -> BusError:
    try:
        error = decode(payload, Error)
    except Rejected as exc:
        return RemoteError(key_expr, "malformed", f"unreadable error reply ({exc.reason})")
    return RemoteError(key_expr, getattr(error, "code", "internal"), getattr(error, "reason", ""))


_UNPRINTABLE = re.compile(r"[^\t\n\r\x20-\ud7ff\ue000-\ufffd]")


def excerpt(payload: bytes) -> str:
    """The first bytes of an input, as text that is safe inside an XML document."""
    text = payload[:_EXCERPT_BYTES].decode("utf-8", errors="replace")
    return _UNPRINTABLE.sub("?", text)
