"""Contracts: the XSDs are the source of truth, and every document keeps to them.

- every XSD compiles, and every family has valid and invalid examples;
- every valid example validates, parses into its model, and the model writes
  an equivalent document that validates again;
- every invalid example is refused with the code and reason its first line names;
- released examples never change (see ``schemas/examples/RELEASED``): a change
  that would break one is a new namespace version, and the old examples stay valid.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import pytest
from lxml import etree

from common.errors import Rejected
from common.messages import decode, encode, message_types, to_tree
from common.xml import SCHEMA_DIR, SchemaRegistry, parse, registry, root_name

EXAMPLES = SCHEMA_DIR / "examples"
VALID = sorted((EXAMPLES / "valid").glob("*/*.xml"))
INVALID = sorted((EXAMPLES / "invalid").glob("*/*.xml"))
RELEASED = EXAMPLES / "RELEASED"
_EXPECT = re.compile(rb"<!-- expect: (\w+): (.*?) -->")


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.stem}"


def test_every_schema_compiles_and_declares_a_versioned_namespace():
    reg = SchemaRegistry(SCHEMA_DIR)
    assert len(reg.namespaces) >= 3
    for namespace, path in reg:
        assert re.fullmatch(r"urn:hri:[a-z_]+:\d+", namespace), namespace
        assert path.stem == namespace.split(":")[2]


def test_every_family_has_valid_and_invalid_examples():
    families = {ns.split(":")[2] for ns in registry().namespaces}
    assert families <= {p.parent.name for p in VALID}
    assert families <= {p.parent.name for p in INVALID}


def test_every_message_type_has_a_valid_example():
    covered = {root_name(parse(p.read_bytes())) for p in VALID}
    missing = [t.TAG for t in message_types() if (t.NAMESPACE, t.TAG) not in covered]
    assert missing == []


def _shape(el: etree._Element) -> tuple:
    """Names of elements and attributes, in order: what 'equivalent' compares."""
    return (el.tag, sorted(el.attrib), [_shape(c) for c in el])


@pytest.mark.parametrize("path", VALID, ids=_id)
def test_valid_example_round_trips_through_its_model(path):
    data = path.read_bytes()
    message = decode(data)
    assert path.parent.name == type(message).NAMESPACE.split(":")[2]
    written = encode(message)
    again = decode(written)
    assert again == message
    # the model's document carries the same elements and attributes as the example
    assert _shape(parse(written)) == _shape(parse(data))
    registry().validate(to_tree(message))


@pytest.mark.parametrize("path", INVALID, ids=_id)
def test_invalid_example_is_refused_with_its_reason(path):
    data = path.read_bytes()
    expect = _EXPECT.match(data)
    assert expect, f"{path.name} must start with <!-- expect: CODE: reason -->"
    code, reason = (g.decode() for g in expect.groups())
    with pytest.raises(Rejected) as refused:
        decode(data)
    assert refused.value.code == code
    assert reason in refused.value.reason


def _manifest() -> dict[str, str]:
    entries = {}
    for line in RELEASED.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            digest, name = line.split(maxsplit=1)
            entries[name] = digest
    return entries


def test_released_examples_are_unchanged_and_still_valid():
    """A released example is frozen: if a schema change breaks it, bump the version."""
    released = _manifest()
    assert released, "schemas/examples/RELEASED lists no example"
    for name, digest in released.items():
        path = EXAMPLES / name
        assert path.is_file(), f"released example {name} was removed"
        assert hashlib.sha256(path.read_bytes()).hexdigest() == digest, (
            f"released example {name} was edited; add a new version instead"
        )
        decode(path.read_bytes())


def test_every_valid_example_is_released():
    released = _manifest()
    unlisted = [
        str(p.relative_to(EXAMPLES)) for p in VALID if str(p.relative_to(EXAMPLES)) not in released
    ]
    assert unlisted == [], (
        "run `make release-examples` to add new examples to schemas/examples/RELEASED"
    )
