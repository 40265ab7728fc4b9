"""A small, fast XML binding for pydantic models.

Why not pydantic-xml: it costs 30-50 µs to read and as much to write even the
smallest message, which alone exceeds the bus budget of 50 µs for a small
document, and it does not let shared sub-models (a ``Pose``, an ``Array``)
live unqualified under roots of different namespaces.  The schemas already
check structure, so the binding only has to map names: this one compiles a
plan per model class once and hands plain dicts to pydantic-core.

Mapping rules (override with :func:`attr`, :func:`element`, :func:`text`):

- scalar fields (numbers, strings, literals, tuples) are attributes;
- fields whose type is an :class:`XmlModel` (or a list of them) are child elements;
- a field marked :func:`element` with a scalar type is a child element's text;
- a field marked :func:`text` is the element's own text.

Local elements are unqualified; only a root gets a namespace, from the caller.
"""

from __future__ import annotations

import types
import typing
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field
from pydantic_core import PydanticUndefined

if TYPE_CHECKING:  # lxml loads on first use: importing the models alone stays light
    from lxml import etree

_KIND = "xml_kind"
_NAME = "xml_name"


def attr(default: Any = PydanticUndefined, *, name: str | None = None, **kw: Any) -> Any:
    """A field stored as an attribute (the default for scalars)."""
    return Field(default, json_schema_extra={_KIND: "attr", _NAME: name}, **kw)


def element(default: Any = PydanticUndefined, *, tag: str | None = None, **kw: Any) -> Any:
    """A field stored as child element(s): a sub-model, or a scalar as the child's text."""
    return Field(default, json_schema_extra={_KIND: "element", _NAME: tag}, **kw)


def text(default: Any = PydanticUndefined, **kw: Any) -> Any:
    """A field stored as the element's own text."""
    return Field(default, json_schema_extra={_KIND: "text", _NAME: None}, **kw)


@dataclass(frozen=True)
class _Child:
    field: str
    model: type[XmlModel] | None  # None: the child's text is the value
    repeated: bool


@dataclass(frozen=True)
class _Plan:
    attrs: tuple[tuple[str, str], ...]  # (field, attribute name)
    children: dict[str, _Child]  # by tag
    child_order: tuple[tuple[str, str], ...]  # (field, tag) in declaration order
    text: str | None


def _unwrap(annotation: Any) -> tuple[Any, bool]:
    """(inner type, repeated) of ``X``, ``X | None``, ``list[X]``, ``list[X] | None``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return _unwrap(args[0])
        return annotation, False
    if origin is list:
        return typing.get_args(annotation)[0], True
    return annotation, False


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, XmlModel)


class XmlModel(BaseModel):
    """A pydantic model with an XML form; see the module docstring for the rules."""

    model_config = ConfigDict(extra="forbid", validate_assignment=False)

    _plans: ClassVar[dict[type, _Plan]] = {}

    @classmethod
    def _plan(cls) -> _Plan:
        plan = XmlModel._plans.get(cls)
        if plan is not None:
            return plan
        attrs: list[tuple[str, str]] = []
        children: dict[str, _Child] = {}
        order: list[tuple[str, str]] = []
        own_text: str | None = None
        for name, info in cls.model_fields.items():
            extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
            inner, repeated = _unwrap(info.annotation)
            kind = extra.get(_KIND) or ("element" if _is_model(inner) else "attr")
            xml_name = str(extra.get(_NAME) or name)
            if kind == "attr":
                attrs.append((name, xml_name))
            elif kind == "text":
                own_text = name
            else:
                children[xml_name] = _Child(name, inner if _is_model(inner) else None, repeated)
                order.append((name, xml_name))
        plan = _Plan(tuple(attrs), children, tuple(order), own_text)
        XmlModel._plans[cls] = plan
        return plan

    # -- reading -------------------------------------------------------------

    @classmethod
    def _read(cls, el: etree._Element) -> dict[str, Any]:
        plan = cls._plan()
        attrib = el.attrib
        data: dict[str, Any] = {}
        for name, xml_name in plan.attrs:
            found = attrib.get(xml_name)
            if found is not None:
                data[name] = found
        if plan.text is not None:
            data[plan.text] = el.text or ""
        for child in el:
            tag = str(child.tag)
            spec = plan.children.get(tag)
            if spec is None:
                raise ValueError(f"<{el.tag!s}> has no child <{tag}> in {cls.__name__}")
            value: Any = spec.model._read(child) if spec.model else (child.text or "")
            if spec.repeated:
                data.setdefault(spec.field, []).append(value)
            else:
                data[spec.field] = value
        return data

    @classmethod
    def from_element(cls, el: etree._Element) -> typing.Self:
        """Build the model from an element whose tag and namespace the caller has checked."""
        return cls.model_validate(cls._read(el))

    # -- writing -------------------------------------------------------------

    def to_element(self, tag: str, nsmap: dict[str | None, str] | None = None) -> etree._Element:
        """The element of this model, named ``tag`` (Clark notation for a root)."""
        from lxml import etree

        el = etree.Element(tag, nsmap=nsmap)
        self._write(el, etree.SubElement)
        return el

    def _write(self, el: etree._Element, sub_element: Any) -> None:
        plan = self._plan()
        values = self.__dict__
        attrib = el.attrib
        for name, xml_name in plan.attrs:
            value = values[name]
            if value is not None:
                attrib[xml_name] = _lexical(value)
        if plan.text is not None:
            el.text = _lexical(values[plan.text])
        for name, tag in plan.child_order:
            value = values[name]
            if value is None:
                continue
            for item in value if plan.children[tag].repeated else (value,):
                child = sub_element(el, tag)
                if isinstance(item, XmlModel):
                    item._write(child, sub_element)
                else:
                    child.text = _lexical(item)


def _lexical(value: Any) -> str:
    """XML Schema lexical form of a Python value (shortest round-trip form for floats)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Enum):
        return str(value.value)
    if isinstance(value, tuple | list):
        return " ".join(_lexical(v) for v in value)
    return str(value)
