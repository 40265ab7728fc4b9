"""Bus overhead: one-way latency at 30 Hz and request/reply round trip, ours beside raw Zenoh.

A router session and two client sessions in this process talk over loopback
TCP, exactly as services talk through the supervisor's router.  "Raw" sends
the same bytes with bare Zenoh calls and handles them in the callback; "ours"
goes through the Bus: encode and validate, the inbox, the loop, decode and
validate, the model.  The point-cloud row measures from the sender's numpy
array to the receiver's numpy array.
"""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import zenoh

from bench.codec import point_cloud, small_document
from bench.report import ms, percentile, table
from common.arrays import Array
from common.bus import Bus, BusConfig
from common.messages import Message, encode
from common.messages.dialog import Reply, Utterance
from common.messages.sensors import PointCloud

RATE = 30.0
COUNT = 150


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Rig:
    """A router and two client buses on a free port."""

    def __init__(self) -> None:
        self.endpoint = endpoint = f"tcp/127.0.0.1:{_free_port()}"
        self.router = Bus(BusConfig(robot="bench", mode="router", listen=(endpoint,)), "router")
        client = BusConfig(robot="bench", mode="client", connect=(endpoint,))
        self.a = Bus(client, "sender")
        self.b = Bus(client, "receiver")
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.b.run, args=(self.stop,), daemon=True)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        for bus in (self.a, self.b, self.router):
            bus.close()


def _paced(send: callable, count: int) -> None:
    period = 1.0 / RATE
    next_at = time.perf_counter()
    for i in range(count):
        send(i)
        next_at += period
        time.sleep(max(0.0, next_at - time.perf_counter()))


def one_way(
    rig: Rig, message: Message, kind: type[Message], *, stream: bool, count: int
) -> tuple[list[float], list[float]]:
    """Latencies (s) of raw Zenoh bytes and of our typed pipeline for the same document."""
    payload = encode(message)
    sent: dict[int, float] = {}
    raw: list[float] = []
    ours: list[float] = []
    raw_key, our_key = f"hri/bench/raw/{kind.TAG}", f"hri/bench/ours/{kind.TAG}"

    def on_raw(sample: zenoh.Sample) -> None:
        data = sample.payload.to_bytes()
        raw.append(time.perf_counter() - sent[int.from_bytes(data[:4], "little")])

    raw_sub = rig.b.session.declare_subscriber(raw_key, on_raw)
    raw_pub = rig.a.session.declare_publisher(raw_key)

    def on_ours(msg: Message) -> None:
        if isinstance(msg, PointCloud):
            msg.points.to_numpy()
        ours.append(time.perf_counter() - sent[msg.seq])

    rig.b.subscribe(our_key, kind, on_ours, stream=stream, capacity=8)
    pub = rig.a.publisher(our_key, stream=stream)
    time.sleep(0.5)

    def send_raw(i: int) -> None:
        sent[i] = time.perf_counter()
        raw_pub.put(i.to_bytes(4, "little") + payload)

    def send_ours(i: int) -> None:
        seq = i + 1
        sent[seq] = time.perf_counter()
        if isinstance(message, PointCloud):
            # from the sender's array: wrapping it is part of the cost
            message.points = Array.from_numpy(cloud)
        pub.put(message)

    cloud = message.points.to_numpy().copy() if isinstance(message, PointCloud) else np.zeros(1)
    _paced(send_raw, count)
    sent.clear()
    _paced(send_ours, count)
    time.sleep(0.3)
    raw_sub.undeclare()
    return raw, ours


def round_trip(rig: Rig, count: int) -> tuple[list[float], list[float]]:
    """Request/reply round trips (s): raw queryable answering in its callback, and ours."""
    request = small_document()
    payload = encode(request)
    reply = encode(Reply(stamp=1.0, source="x", corr="cli-1", act="inform", text="OK"))

    raw_q = rig.b.session.declare_queryable(
        "hri/bench/raw/ask", lambda q: q.reply(q.key_expr, reply)
    )
    rig.b.queryable(
        "hri/bench/ours/ask",
        Utterance,
        lambda m: Reply(stamp=m.stamp, corr=m.id, act="inform", text="OK"),  # type: ignore[union-attr]
    )
    time.sleep(0.5)
    raw: list[float] = []
    ours: list[float] = []
    for _ in range(count):
        start = time.perf_counter()
        list(rig.a.session.get("hri/bench/raw/ask", payload=payload, timeout=2.0))
        raw.append(time.perf_counter() - start)
    for _ in range(count):
        start = time.perf_counter()
        rig.a.query("hri/bench/ours/ask", request, Reply, timeout=2.0)
        ours.append(time.perf_counter() - start)
    raw_q.undeclare()
    return raw, ours


def run() -> str:
    rig = Rig()
    rig.thread.start()
    rows = []
    try:
        cases = [
            ("small event, one-way, 30 Hz", small_document(), Utterance, False, "p99 ≤ 3 ms"),
            (
                "point cloud 19,840 pts, array to array, 30 Hz",
                point_cloud(),
                PointCloud,
                True,
                "≤ 4 ms",
            ),
        ]
        for name, message, kind, stream, target in cases:
            raw, ours = one_way(rig, message, kind, stream=stream, count=COUNT)
            rows.append(_row(name, raw, ours, target))
        raw, ours = round_trip(rig, COUNT)
        rows.append(_row("request/reply round trip", raw, ours, "p99 ≤ 5 ms"))
    finally:
        rig.close()
    return table(
        f"Bus latency ({COUNT} messages each, loopback, router + 2 clients)",
        ["case", "raw Zenoh p50", "raw p99", "ours p50", "ours p99", "received", "target"],
        rows,
    )


def _row(name: str, raw: list[float], ours: list[float], target: str) -> list[str]:
    return [
        name,
        ms(percentile(raw, 50)),
        ms(percentile(raw, 99)),
        ms(percentile(ours, 50)),
        ms(percentile(ours, 99)),
        f"{len(raw)}/{COUNT}, {len(ours)}/{COUNT}",
        target,
    ]


if __name__ == "__main__":
    print(run())
