"""Message models and the codec between them and bytes on the bus.

The XSDs in ``schemas/`` are the source of truth; each model here maps one
root element of one family one-to-one.  Local elements are unqualified (only
the root carries the family namespace), so the models describe the local
structure and :func:`encode` / :func:`decode` put the namespace on the root.

``encode`` validates what we send (a failure is our bug: ``ContractError``);
``decode`` parses with the hardened parser, checks the size limit of the
expected type, validates against the schema and builds the model, refusing
anything else with :class:`~common.errors.Rejected`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, ClassVar, TypeVar

from pydantic import ValidationError

from common.binding import XmlModel, attr
from common.errors import ContractError, Rejected

if TYPE_CHECKING:  # the XML layer loads on first use: a core may hold messages without it
    from lxml import etree

DEFAULT_MAX_BYTES = 64 * 1024


class Message(XmlModel):
    """Base of every root document: the header attributes.

    ``seq`` and ``source`` are filled in by the publisher; ``stamp`` is sensor
    time and must be given by whoever makes the message.
    """

    TAG: ClassVar[str] = ""
    NAMESPACE: ClassVar[str] = ""
    PREFIX: ClassVar[str] = ""
    MAX_BYTES: ClassVar[int] = DEFAULT_MAX_BYTES

    stamp: float = attr()
    seq: int = attr(default=0)
    source: str = attr(default="")

    @classmethod
    def type_name(cls) -> str:
        """The root element's local name, e.g. ``Utterance``."""
        return cls.TAG


class Spatial(Message):
    """A document whose content is expressed in a coordinate frame."""

    frame: str = attr()


class Answer(Message):
    """A document that answers a request; ``corr`` is the request's ``id``."""

    corr: str = attr()


M = TypeVar("M", bound=Message)

_TYPES: dict[tuple[str, str], type[Message]] = {}


def register(cls: type[M]) -> type[M]:
    """Class decorator: make a model known to :func:`decode` by its root element."""
    if not (cls.TAG and cls.NAMESPACE and cls.PREFIX):
        raise ContractError(f"{cls.__name__} needs TAG, NAMESPACE and PREFIX")
    name = (cls.NAMESPACE, cls.type_name())
    if name in _TYPES and _TYPES[name] is not cls:
        raise ContractError(f"{name} is registered twice: {_TYPES[name].__name__}, {cls.__name__}")
    _TYPES[name] = cls
    return cls


def message_types() -> list[type[Message]]:
    """Every registered message model, sorted by namespace and name."""
    return [_TYPES[k] for k in sorted(_TYPES)]


def type_of(namespace: str, name: str) -> type[Message] | None:
    """The model of a root element, or ``None`` if no family declares it."""
    return _TYPES.get((namespace, name))


def prefixes() -> dict[str, str]:
    """Namespace prefix of every family (``{"dialog": "urn:hri:dialog:1", ...}``), for XPath."""
    return {cls.PREFIX: cls.NAMESPACE for cls in _TYPES.values()}


def to_tree(message: Message) -> etree._Element:
    """The validated element tree of a message, root in its family namespace."""
    from common.xml import registry

    cls = type(message)
    if type_of(cls.NAMESPACE, cls.type_name()) is not cls:
        raise ContractError(f"{cls.__name__} is not a registered message type")
    root = message.to_element(f"{{{cls.NAMESPACE}}}{cls.TAG}", {cls.PREFIX: cls.NAMESPACE})
    try:
        registry().validate(root)
    except Rejected as exc:
        raise ContractError(f"{cls.__name__} we built breaks its schema: {exc.reason}") from None
    return root


def encode(message: Message) -> bytes:
    """Serialise a message to the bytes that go on the bus, validating it first."""
    from lxml import etree

    return etree.tostring(to_tree(message), encoding="utf-8")


def from_tree(root: etree._Element, expected: Iterable[type[Message]] | None = None) -> Message:
    """Validate a parsed tree and build its model (see :func:`decode`)."""
    from common.xml import registry, root_name

    namespace, name = root_name(root)
    cls = type_of(namespace, name)
    if cls is None:
        raise Rejected("unknown", f"no message type <{name}> in namespace {namespace!r}")
    allowed = tuple(expected) if expected is not None else None
    if allowed is not None and cls not in allowed:
        wanted = " or ".join(t.type_name() for t in allowed)
        raise Rejected("unexpected", f"got a {name} document where {wanted} was expected")
    registry().validate(root)
    try:
        return cls.from_element(root)
    except ValueError as exc:
        if not isinstance(exc, ValidationError):
            raise Rejected("invalid", str(exc)) from None
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or name
        raise Rejected("invalid", f"{name} {where}: {first['msg']}") from None


def decode(data: bytes, expected: Iterable[type[Message]] | type[Message] | None = None) -> Message:
    """Turn untrusted bytes into a message model, or raise :class:`Rejected`.

    Parameters
    ----------
    data : bytes
        The document as received.
    expected : message type or types, optional
        The types acceptable here; the size limit is the largest of theirs.
        Without it any registered type is accepted, up to the global limit.
    """
    from common.xml import parse

    if isinstance(expected, type):
        expected = (expected,)
    allowed = tuple(expected) if expected is not None else None
    limit = max(t.MAX_BYTES for t in allowed) if allowed else None
    root = parse(data, max_bytes=limit) if limit else parse(data)
    return from_tree(root, allowed)


# Importing the family modules registers their models; they need the names above.
from common.messages import (  # noqa: E402, F401
    activity,
    body,
    config,
    dialog,
    error,
    oas,
    perception,
    scene,
    sensors,
    system,
    truth,
)
