"""One hardened XML parser for every input, and the registry of compiled schemas.

Every document that enters a process goes through :func:`parse` (bytes only):
it refuses a DOCTYPE (and with it every entity declaration, so no billion
laughs and no external entities), entity references, processing instructions,
XInclude, documents over a size limit and nesting deeper than a limit, before
any schema sees the document.  :class:`SchemaRegistry` compiles each XSD in
``schemas/`` once and validates a tree against the schema of its root
namespace.
"""

from __future__ import annotations

import functools
import os
import re
import threading
from collections.abc import Iterator
from pathlib import Path

from lxml import etree

from common.errors import ContractError, Rejected

#: Depth of the deepest message family plus headroom; lxml's own limit is 256.
DEFAULT_MAX_DEPTH = 16
#: Size limit when the expected message type is not known.
DEFAULT_MAX_BYTES = 4 * 1024 * 1024
SCHEMA_DIR = Path(os.environ.get("HRI_SCHEMAS", Path(__file__).resolve().parents[1] / "schemas"))

_local = threading.local()
_HOSTILE = re.compile(rb"<!DOCTYPE|<!ENTITY|<\?")
_HOSTILE_REASON = {
    b"<!D": "DOCTYPE declarations",
    b"<!E": "entity declarations",
    b"<?": "processing instructions",
}
XINCLUDE_NS = "http://www.w3.org/2001/XInclude"
_DECLARATION = re.compile(rb"\A(?:\xef\xbb\xbf)?<\?xml[ \t\r\n][^?>]*\?>")


def _declaration_end(raw: bytes) -> int:
    match = _DECLARATION.match(raw)
    return match.end() if match else 0


def _parser() -> etree.XMLParser:
    # lxml parsers must not be shared between threads: one per thread.
    parser = getattr(_local, "parser", None)
    if parser is None:
        parser = etree.XMLParser(
            resolve_entities=False,
            no_network=True,
            load_dtd=False,
            dtd_validation=False,
            huge_tree=False,
            remove_comments=True,
            collect_ids=False,
        )
        _local.parser = parser
    return parser


def parse(
    data: bytes, *, max_bytes: int = DEFAULT_MAX_BYTES, max_depth: int = DEFAULT_MAX_DEPTH
) -> etree._Element:
    """Parse untrusted bytes into an element tree, or raise :class:`Rejected`.

    Parameters
    ----------
    data : bytes
        The raw document, as it came off the bus or out of a file.
    max_bytes : int
        Size limit of the expected message type.
    max_depth : int
        Deepest element nesting accepted; the root is at depth 1.
    """
    if not isinstance(data, bytes | bytearray | memoryview):
        raise TypeError(f"parse takes bytes, not {type(data).__name__}")
    if len(data) > max_bytes:
        raise Rejected(
            "oversized", f"document of {len(data)} bytes exceeds the limit of {max_bytes}"
        )
    raw = bytes(data)
    # One scan of the bytes closes these doors before libxml2 reads a byte: a
    # DOCTYPE is the only way to declare entities (billion laughs, external
    # entities), and "<?" past the XML declaration is a processing instruction.
    # Text never holds a literal "<", so only a CDATA section could trip this,
    # and it is refused as well.
    found = _HOSTILE.search(raw, _declaration_end(raw))
    if found is not None:
        raise Rejected("hostile", f"{_HOSTILE_REASON[found.group()[:3]]} are not allowed")
    try:
        root = etree.fromstring(raw, _parser())
    except etree.XMLSyntaxError as exc:
        raise Rejected("malformed", f"not well-formed XML: {exc}") from None
    # XInclude must name its namespace; only then is the tree searched for it.
    if XINCLUDE_NS.encode() in raw and next(root.iter(f"{{{XINCLUDE_NS}}}*"), None) is not None:
        raise Rejected("hostile", "XInclude elements are not allowed")
    # A document with no more "<" than the limit cannot nest deeper than it:
    # small messages skip the tree walk.
    if raw.count(b"<") > max_depth and _deeper_than(max_depth)(root):
        raise Rejected("hostile", f"elements nested deeper than {max_depth} levels")
    return root


@functools.cache
def _deeper_than(depth: int) -> etree.XPath:
    return etree.XPath("boolean(/*" + "/*" * depth + ")")


def root_name(root: etree._Element) -> tuple[str, str]:
    """Return ``(namespace, local name)`` of a document's root element."""
    tag = str(root.tag)
    if tag[0] == "{":
        namespace, _, name = tag[1:].partition("}")
        return namespace, name
    return "", tag


def pretty(root: etree._Element) -> str:
    """Indented text of a tree, for people (the CLI), never for the bus."""
    copy = etree.fromstring(etree.tostring(root), _parser())
    etree.cleanup_namespaces(copy)  # a selected part keeps only the prefixes it uses
    etree.indent(copy, space="  ")
    return etree.tostring(copy, encoding="unicode")


class SchemaRegistry:
    """Every XSD of a directory, compiled once, looked up by target namespace.

    Parameters
    ----------
    directory : Path
        Folder holding one ``*.xsd`` per message family.  Files without a
        ``targetNamespace`` (shared type libraries, included by the others)
        are not registered on their own.
    """

    def __init__(self, directory: Path = SCHEMA_DIR) -> None:
        self.directory = Path(directory)
        self._schemas: dict[str, etree.XMLSchema] = {}
        self._files: dict[str, Path] = {}
        self._lock = threading.Lock()  # an XMLSchema keeps one error log
        trusted = etree.XMLParser(no_network=True, resolve_entities=False)
        for path in sorted(self.directory.glob("*.xsd")):
            doc = etree.parse(str(path), trusted)
            namespace = doc.getroot().get("targetNamespace")
            if namespace is None:
                continue
            if namespace in self._schemas:
                raise ContractError(
                    f"{path.name} and {self._files[namespace].name} both declare {namespace}"
                )
            try:
                self._schemas[namespace] = etree.XMLSchema(doc)
            except etree.XMLSchemaParseError as exc:
                raise ContractError(f"{path.name} does not compile: {exc}") from None
            self._files[namespace] = path

    @property
    def namespaces(self) -> list[str]:
        """Target namespaces of all compiled schemas, sorted."""
        return sorted(self._schemas)

    def file(self, namespace: str) -> Path:
        """The XSD file that declares ``namespace``."""
        return self._files[namespace]

    def __iter__(self) -> Iterator[tuple[str, Path]]:
        return iter(sorted(self._files.items()))

    def validate(self, root: etree._Element) -> None:
        """Raise :class:`Rejected` unless ``root`` is valid against its namespace's schema."""
        namespace, name = root_name(root)
        schema = self._schemas.get(namespace)
        if schema is None:
            raise Rejected("unknown", f"no schema declares <{name}> in namespace {namespace!r}")
        with self._lock:
            if schema.validate(root):
                return
            error = schema.error_log.last_error
        if error is None:
            raise Rejected("invalid", "fails its schema")
        raise Rejected("invalid", f"line {error.line}: {error.message}")


_registry: SchemaRegistry | None = None
_registry_lock = threading.Lock()


def registry() -> SchemaRegistry:
    """The process-wide registry over ``schemas/``, compiled on first use."""
    global _registry
    with _registry_lock:
        if _registry is None:
            _registry = SchemaRegistry()
        return _registry
