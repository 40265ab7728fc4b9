"""Keys, bus configuration and the inbox, without a network."""

from __future__ import annotations

import json
import threading

import pytest

from common.bus import DEPLOY_DIR, BusConfig, Channel, Inbox, excerpt, key, resolve
from common.errors import ConfigError

DEPLOY = DEPLOY_DIR / "zenoh"


def test_keys_have_the_documented_shape():
    assert key("biron", "dialog", "utterance") == "hri/biron/dialog/utterance"
    assert key("biron", "alive", "*") == "hri/biron/alive/*"
    assert resolve("biron", "dialog/reply") == "hri/biron/dialog/reply"
    assert resolve("biron", "hri/other/x") == "hri/other/x"


@pytest.mark.parametrize("bad", ["", "a b", "a/b", "ä", "$x"])
def test_bad_key_parts_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="key part"):
        key("biron", bad)


def test_defaults_are_a_client_of_the_local_router():
    config = BusConfig()
    assert config.effective_mode == "client"
    zc = config.zenoh_config()
    assert json.loads(zc.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(zc.get_json("scouting/multicast/enabled")) is False
    assert config.with_mode("router").effective_listen == ("tcp/127.0.0.1:7447",)


def test_environment_then_flags_take_precedence():
    env = {
        "HRI_ROBOT": "robby",
        "HRI_ZENOH_MODE": "peer",
        "HRI_ZENOH_CONNECT": "tcp/10.0.0.2:7447, tcp/10.0.0.3:7447",
    }
    config = BusConfig.from_env(env)
    assert config.robot == "robby"
    assert config.mode == "peer"
    assert config.connect == ("tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447")
    assert BusConfig.from_env(env, robot="other", mode=None).robot == "other"
    assert BusConfig.from_env(env, robot="other", mode=None).mode == "peer"


def test_a_config_file_is_read_and_overridden(tmp_path):
    path = tmp_path / "z.json5"
    path.write_text('{ mode: "router", listen: { endpoints: ["tcp/127.0.0.1:17000"] } }')
    config = BusConfig(config_file=path)
    assert config.effective_mode == "router"
    assert config.effective_listen == ("tcp/127.0.0.1:17000",)
    assert BusConfig(config_file=path, listen=("tcp/127.0.0.1:17001",)).effective_listen == (
        "tcp/127.0.0.1:17001",
    )


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("robot", "no spaces", "robot"),
        ("mode", "server", "mode: expected one of client, peer, router"),
        ("connect", ("127.0.0.1:7447",), "not a Zenoh endpoint"),
        ("config_file", "/no/such/file.json5", "does not exist"),
    ],
)
def test_bad_configuration_names_field_and_value(field, value, message):
    with pytest.raises(ConfigError, match=message):
        BusConfig(**{field: value})


def test_ring_channel_keeps_the_newest_and_fifo_refuses_the_newest():
    ring = Channel(2, ring=True)
    fifo = Channel(2, ring=False)
    for i in range(5):
        ring.push(i)
        fifo.push(i)
    assert list(ring.items) == [3, 4]
    assert list(fifo.items) == [0, 1]
    assert ring.dropped == fifo.dropped == 3
    with pytest.raises(ValueError, match="capacity"):
        Channel(0, ring=True)


def test_inbox_serves_channels_in_turn_and_wakes_on_put():
    inbox = Inbox()
    a, b = Channel(10, ring=False), Channel(10, ring=False)
    inbox.add("a", a)
    inbox.add("b", b)
    for i in range(3):
        inbox.put(a, i)
    inbox.put(b, "x")
    order = [inbox.get(0) for _ in range(4)]
    assert order == [("a", 0), ("b", "x"), ("a", 1), ("a", 2)]
    assert inbox.get(0.01) is None
    threading.Timer(0.05, inbox.put, args=(b, "late")).start()
    assert inbox.get(5) == ("b", "late")


def test_excerpt_is_printable_and_short():
    text = excerpt(bytes(range(256)) * 4)
    assert len(text) <= 120
    assert "\x00" not in text and "\x1b" not in text


@pytest.mark.parametrize("name", sorted(p.name for p in DEPLOY.glob("*.json5")))
def test_every_deployed_zenoh_config_is_readable(name):
    config = BusConfig(config_file=DEPLOY / name)
    assert config.effective_mode in ("client", "router")
    config.zenoh_config()
