"""Cost of XML handling per message: parse + validate + model, and the way back.

Baseline in the same run: lxml's bare ``fromstring`` of the same bytes.
"""

from __future__ import annotations

import numpy as np
from lxml import etree

from bench.report import per_call, table, us
from common.arrays import Array
from common.messages import decode, encode
from common.messages.dialog import Utterance
from common.messages.sensors import PointCloud

TARGET_SMALL = 50e-6


def small_document() -> Utterance:
    return Utterance(stamp=12.5, source="cli", id="cli-1", user="Anna", text="This is my blue cup")


def point_cloud(points: int = 19_840) -> PointCloud:
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-3, 3, size=(points, 3)).astype(np.float32)
    return PointCloud(
        stamp=1.0,
        source="bench",
        frame="tof",
        width=160,
        height=124,
        min_range=0.5,
        max_range=7.5,
        points=Array.from_numpy(xyz),
    )


def run() -> str:
    rows = []
    for name, message, kind, number in (
        ("small (Utterance)", small_document(), Utterance, 5000),
        ("point cloud, 19,840 points", point_cloud(), PointCloud, 50),
    ):
        data = encode(message)
        parser = etree.XMLParser()
        bare = per_call(lambda d=data, p=parser: etree.fromstring(d, p), number=number)
        receive = per_call(lambda d=data, k=kind: decode(d, k), number=number)
        send = per_call(lambda m=message: encode(m), number=number)
        target = us(TARGET_SMALL) if kind is Utterance else "-"
        rows.append(
            [
                name,
                f"{len(data):,} B",
                us(bare),
                us(receive),
                f"{receive / bare:.1f}×",
                us(send),
                target,
            ]
        )
    return table(
        "XML handling per message (parse + validate + model)",
        [
            "document",
            "size",
            "bare lxml parse",
            "decode (ours)",
            "ratio",
            "encode (ours)",
            "target",
        ],
        rows,
    )


if __name__ == "__main__":
    print(run())
