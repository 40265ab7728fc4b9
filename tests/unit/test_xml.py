"""The hardened parser: every door an attacker could use is closed, with a reason."""

from __future__ import annotations

import pytest

from common.errors import Rejected
from common.messages import DEFAULT_MAX_BYTES, decode, encode
from common.messages.dialog import Utterance
from common.xml import parse, pretty, registry

DOC = encode(Utterance(stamp=1.0, source="cli", id="u1", text="This is my blue cup"))


def nested(depth: int) -> bytes:
    return b"<a>" * depth + b"</a>" * depth


def test_a_plain_document_parses():
    root = parse(DOC)
    assert root.tag == "{urn:hri:dialog:1}Utterance"
    assert root.find("text").text == "This is my blue cup"


def test_an_xml_declaration_is_allowed():
    assert parse(b'<?xml version="1.0" encoding="UTF-8"?>\n' + DOC) is not None


@pytest.mark.parametrize(
    ("data", "code", "reason"),
    [
        (b"<!DOCTYPE a><a/>", "hostile", "DOCTYPE"),
        (b'<a><!ENTITY x "y"></a>', "hostile", "entity declarations"),
        (b"<?pi data?><a/>", "hostile", "processing instructions"),
        (b"<a><?pi data?></a>", "hostile", "processing instructions"),
        (
            b'<a xmlns:xi="http://www.w3.org/2001/XInclude"><xi:include href="x"/></a>',
            "hostile",
            "XInclude",
        ),
        (b"<a>&undefined;</a>", "malformed", "Entity 'undefined' not defined"),
        (b"<a>", "malformed", "not well-formed"),
        (b"", "malformed", ""),
        (b"\xff\xfe<a/>", "malformed", ""),
    ],
)
def test_hostile_and_malformed_input_is_refused(data, code, reason):
    with pytest.raises(Rejected) as refused:
        parse(data)
    assert refused.value.code == code
    assert reason in refused.value.reason


def test_xinclude_namespace_named_only_in_text_is_fine():
    assert parse(b"<a>see http://www.w3.org/2001/XInclude</a>") is not None


def test_size_limit_boundary():
    doc = b"<a>" + b"x" * (100 - 7) + b"</a>"
    assert len(doc) == 100
    assert parse(doc, max_bytes=100) is not None
    with pytest.raises(Rejected, match="oversized: document of 101 bytes exceeds the limit of 100"):
        parse(doc[:-4] + b"x</a>", max_bytes=100)


def test_depth_limit_boundary():
    assert parse(nested(16), max_depth=16) is not None
    with pytest.raises(Rejected, match="nested deeper than 16"):
        parse(nested(17), max_depth=16)


def test_depth_limit_holds_for_documents_with_few_tags():
    # Self-closing elements give the fewest "<" for a depth: the shortcut for
    # small documents must still see one level too deep.
    assert parse(b"<a><b><c/></b></a>", max_depth=3) is not None
    with pytest.raises(Rejected, match="nested deeper than 2"):
        parse(b"<a><b><c/></b></a>", max_depth=2)
    with pytest.raises(Rejected, match="nested deeper than 1"):
        parse(b"<a><b/></a>", max_depth=1)


def test_only_bytes_are_parsed():
    with pytest.raises(TypeError, match="bytes"):
        parse("<a/>")  # type: ignore[arg-type]


def test_the_size_limit_of_the_expected_type_applies():
    big = DOC.replace(b"blue cup", b"x" * DEFAULT_MAX_BYTES)
    with pytest.raises(Rejected, match="oversized"):
        decode(big, Utterance)


def test_schema_errors_name_the_problem():
    with pytest.raises(Rejected, match="attribute 'stamp'"):
        registry().validate(parse(DOC.replace(b'stamp="1.0"', b'stamp="soon"')))


def test_pretty_indents_without_changing_content():
    text = pretty(parse(DOC))
    assert "\n  <text>This is my blue cup</text>\n" in text
    assert parse(text.encode()).find("text").text == "This is my blue cup"
