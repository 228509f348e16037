"""Flat message values <-> CDR bytes by rosbags' serializer, and leaf-value access to messages.

A message is built as the rosbags dataclass of its type (from `avalon_common.core.typestore`:
the Jazzy store plus the installed avalon_msgs) straight from a tuple of leaf values and
serialised by ``Typestore.serialize_cdr`` (little endian, as Fast DDS writes it); see
``avalon_drivers.nodes.cdr`` for why the drivers publish these bytes and how they are
checked against the middleware. `msg_from_values` / `msg_values` set and read the same leaf
values on any message object (rclpy or rosbags) by attribute.
"""

from __future__ import annotations

import functools
import re
import struct
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError
from rosbags.typesys.store import Typestore

from avalon_common.core.typestore import TypeDefinitionError, TypeRegistry, class_type_name

_ARRAY = re.compile(r"(\w+)\[(\d+)\]")


class CdrError(ValueError):
    """A message type the packer cannot lay out, or values that do not fit it."""


@functools.lru_cache(maxsize=1)
def _registry() -> TypeRegistry:
    # One per process: building the Jazzy store takes ~0.5 s.
    return TypeRegistry()


def default_store(msg_cls: type) -> Typestore:
    """The typestore that knows ``msg_cls`` (Jazzy + installed avalon_msgs, else installed .msg)."""
    try:
        return _registry().store_for([class_type_name(msg_cls)])
    except TypeDefinitionError as exc:
        raise CdrError(str(exc)) from None


def leaf_fields(store: Typestore, typename: str, prefix: str = "") -> list[tuple[str, str]]:
    """(dotted name, basic type) of every leaf of ``typename`` ('pkg/msg/Type') in wire order.

    Fixed arrays of basic types become one leaf per element (``name[i]``); nested messages
    are expanded; sequences raise CdrError (a flat tuple cannot say how long they are).
    """
    if typename not in store.fielddefs:
        raise CdrError(f"{typename}: not in the typestore")
    out: list[tuple[str, str]] = []
    for name, desc in store.fielddefs[typename][1]:
        full = f"{prefix}{name}"
        if desc[0] == Nodetype.BASE:
            out.append((full, desc[1][0]))
        elif desc[0] == Nodetype.NAME:
            out += leaf_fields(store, desc[1], f"{full}.")
        elif desc[0] == Nodetype.ARRAY and desc[1][0][0] == Nodetype.BASE:
            out += [(f"{full}[{i}]", desc[1][0][1][0]) for i in range(desc[1][1])]
        else:
            raise CdrError(
                f"{typename}.{name}: field type not supported by the CDR packer "
                "(a sequence or an array of messages)"
            )
    return out


_NUMPY_DTYPE = {"bool": "bool_", "byte": "uint8", "char": "uint8"}  # other basic names are numpy's


def _constructor(
    store: Typestore, typename: str, start: int = 0
) -> tuple[Callable[[Sequence[Any]], Any], int]:
    """(``build(values)`` -> the rosbags dataclass of ``typename`` from the leaf values at
    ``values[start:]``, number of leaves). Offsets are fixed (no sequences), so a run of
    basic fields is one slice: an AisReport is two slices and three dataclass calls."""
    cls = store.types[typename]
    # Parts: ("run", a, b, None) = values[a:b] as arguments; ("array", a, b, f) = f(values[a:b])
    # as one argument; ("nested", a, b, f) = f(values), a nested message from values[a:b].
    parts: list[tuple[str, int, int, Callable[[Any], Any] | None]] = []
    pos = start
    for _, desc in store.fielddefs[typename][1]:
        if desc[0] == Nodetype.BASE:
            if parts and parts[-1][0] == "run":
                parts[-1] = ("run", parts[-1][1], pos + 1, None)
            else:
                parts.append(("run", pos, pos + 1, None))
            pos += 1
        elif desc[0] == Nodetype.NAME:
            nested, count = _constructor(store, desc[1], pos)
            parts.append(("nested", pos, pos + count, nested))
            pos += count
        else:  # fixed array of a basic type (leaf_fields rejected the rest): numpy, as rosbags reads them
            base, count = desc[1][0][1][0], desc[1][1]
            make = (
                list if base == "string" else functools.partial(np.array, dtype=_NUMPY_DTYPE.get(base, base))
            )
            parts.append(("array", pos, pos + count, make))
            pos += count
    if len(parts) == 1 and parts[0][0] == "run":  # only basic fields, e.g. builtin_interfaces/Time
        a, b = parts[0][1:3]
        return (lambda values: cls(*values[a:b])), pos - start

    def build(values: Sequence[Any]) -> Any:
        args: list[Any] = []
        for kind, a, b, f in parts:
            if kind == "run":
                args += values[a:b]
            elif kind == "nested":
                args.append(f(values))  # type: ignore[misc]
            else:
                args.append(f(values[a:b]))  # type: ignore[misc]
        return cls(*args)

    return build, pos - start


class CdrPacker:
    """Serialises one message type from a flat tuple of its leaf values (see `fields`) with
    rosbags (``store``: default `default_store`)."""

    def __init__(self, msg_cls: type, store: Typestore | None = None) -> None:
        self.msg_cls = msg_cls
        self.typename = class_type_name(msg_cls)
        self.store = default_store(msg_cls) if store is None else store
        #: Dotted leaf names, the order `pack` expects its values in.
        self.fields: tuple[str, ...] = tuple(name for name, _ in leaf_fields(self.store, self.typename))
        self._build = _constructor(self.store, self.typename)[0]

    def message(self, values: Sequence[Any]) -> Any:
        """The rosbags dataclass with these leaf values."""
        if len(values) != len(self.fields):
            raise CdrError(f"{self.typename}: {len(values)} values for {len(self.fields)} fields")
        return self._build(values)

    def pack(self, values: Sequence[Any]) -> bytes:
        """CDR bytes (with the encapsulation header) of the message with these leaf values.

        Raises CdrError for a wrong number of values or a value that does not fit its type.
        """
        msg = self.message(values)
        try:
            return bytes(self.store.serialize_cdr(msg, self.typename, little_endian=True))
        except (struct.error, SerdeError, AttributeError, TypeError, ValueError) as exc:
            raise CdrError(f"{self.typename}: value does not fit: {exc}") from None


@functools.lru_cache(maxsize=64)
def _setter_plan(fields: tuple[str, ...]) -> tuple[tuple[tuple[str, ...], str, int], ...]:
    """(path of parents, leaf attribute, array index or -1) per dotted field name."""
    plan = []
    for name in fields:
        *path, leaf = name.split(".")
        array = _ARRAY.fullmatch(leaf)
        plan.append((tuple(path), array.group(1), int(array.group(2))) if array else (tuple(path), leaf, -1))
    return tuple(plan)


_Msg = TypeVar("_Msg")


def msg_from_values(msg_cls: type[_Msg], fields: Sequence[str], values: Sequence[Any]) -> _Msg:
    """An ordinary (rclpy) message of ``msg_cls`` with the leaf ``fields`` (dotted, ``name[i]``
    for array elements) set to ``values``."""
    msg = msg_cls()
    for (path, leaf, index), value in zip(_setter_plan(tuple(fields)), values, strict=True):
        obj = msg
        for part in path:
            obj = getattr(obj, part)
        if index >= 0:
            getattr(obj, leaf)[index] = value
        else:
            setattr(obj, leaf, value)
    return msg


def msg_values(msg: object, fields: Sequence[str]) -> tuple[Any, ...]:
    """The leaf values of ``msg`` (an rclpy message or a rosbags dataclass; inverse of
    `msg_from_values`)."""
    out = []
    for path, leaf, index in _setter_plan(tuple(fields)):
        obj = msg
        for part in path:
            obj = getattr(obj, part)
        obj = getattr(obj, leaf)[index] if index >= 0 else getattr(obj, leaf)
        out.append(obj.item() if hasattr(obj, "item") else obj)
    return tuple(out)
