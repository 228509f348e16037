"""Flat ROS messages -> CDR bytes with `struct`, for rclpy's ``publish(bytes)``.

Why: publishing an avalon_msgs/AisReport the usual way costs ~13 us to build the Python
message (25 property setters and a nested Header) and ~20 us in ``publish`` (the C
conversion reads every field back through its Python property) per message, about as
much as decoding the sentence. `CdrPacker` writes the same bytes from a tuple of values in
a few struct calls; ``publish(bytes)`` then only hands them to the middleware (~4 us).

The layout is not written by hand: it is derived from the message class
(``get_fields_and_field_types``: basic types, unbounded strings, nested messages and
fixed-size arrays of basic types; anything else raises `CdrError`), following classic CDR
(XCDR1, little endian, the ROS 2 default): a 4-byte encapsulation header, then every
primitive aligned to its size (8 at most) from the start of the payload, strings as a
uint32 length (with the NUL) + bytes + NUL. `FastPublisher` checks its packer against
``rclpy.serialization.serialize_message`` (the middleware's own serializer) at start-up
and falls back to ordinary messages if they ever differ, so a different RMW or message
definition cannot produce wrong bytes silently.
"""
from __future__ import annotations

import functools
import re
import struct
from collections.abc import Callable, Sequence
from typing import Any

_BASIC: dict[str, str] = {"boolean": "?", "octet": "B", "uint8": "B", "int8": "b", "uint16": "H",
                          "int16": "h", "uint32": "I", "int32": "i", "uint64": "Q", "int64": "q",
                          "float": "f", "double": "d"}
_ARRAY = re.compile(r"(\w+)\[(\d+)\]")
#: Encapsulation header: CDR, little endian, no options.
CDR_LE_HEADER = b"\x00\x01\x00\x00"
_STRING = "string"
_U32 = struct.Struct("<I")
_PAD = (b"", b"\0", b"\0\0", b"\0\0\0")


class CdrError(ValueError):
    """A message type the packer cannot lay out, or values that do not fit it."""


def leaf_fields(msg_cls: type, prefix: str = "") -> list[tuple[str, str]]:
    """(dotted name, basic type or 'string') of every leaf of ``msg_cls`` in wire order.

    Fixed arrays become one leaf per element (``name[i]``); nested messages are expanded.
    """
    out: list[tuple[str, str]] = []
    sample = None
    for name, typ in msg_cls.get_fields_and_field_types().items():  # type: ignore[attr-defined]
        full = f"{prefix}{name}"
        array = _ARRAY.fullmatch(typ)
        if typ in _BASIC or typ == _STRING:
            out.append((full, typ))
        elif array and array.group(1) in _BASIC:
            out += [(f"{full}[{i}]", array.group(1)) for i in range(int(array.group(2)))]
        elif "/" in typ and "<" not in typ and "[" not in typ:
            if sample is None:
                sample = msg_cls()
            out += leaf_fields(type(getattr(sample, name)), f"{full}.")
        else:
            raise CdrError(f"{msg_cls.__name__}.{name}: field type {typ!r} not supported by the CDR packer")
    return out


def _segment_structs(codes: str) -> list[struct.Struct]:
    """For a run of primitives, one Struct per start offset modulo 8 (padding included)."""
    structs = []
    for start in range(8):
        fmt, pos = "<", start
        for code in codes:
            size = struct.calcsize(code)
            pad = -pos % size
            fmt += "x" * pad + code
            pos += pad + size
        structs.append(struct.Struct(fmt))
    return structs


class CdrPacker:
    """Serialises one message type from a flat tuple of its leaf values (see `fields`)."""

    def __init__(self, msg_cls: type) -> None:
        self.msg_cls = msg_cls
        leaves = leaf_fields(msg_cls)
        #: Dotted leaf names, the order `pack` expects its values in.
        self.fields: tuple[str, ...] = tuple(name for name, _ in leaves)
        # Plan: ("s", None) for a string, or (n values, structs by start offset % 8).
        self._plan: list[tuple[int, list[struct.Struct] | None]] = []
        run = ""
        for _, typ in leaves + [("", _STRING)]:  # sentinel string flushes the last run
            if typ == _STRING:
                if run:
                    self._plan.append((len(run), _segment_structs(run)))
                    run = ""
                self._plan.append((1, None))
            else:
                run += _BASIC[typ]
        self._plan.pop()  # the sentinel

    def pack(self, values: Sequence[Any]) -> bytes:
        """CDR bytes (with the encapsulation header) of the message with these leaf values.

        Raises CdrError for a wrong number of values or a value that does not fit its type.
        """
        if len(values) != len(self.fields):
            raise CdrError(f"{self.msg_cls.__name__}: {len(values)} values for {len(self.fields)} fields")
        parts = [CDR_LE_HEADER]
        append, u32 = parts.append, _U32.pack
        pos = i = 0
        try:
            for count, structs in self._plan:
                if structs is None:
                    text = values[i].encode()
                    pad = -pos % 4
                    append(_PAD[pad])
                    append(u32(len(text) + 1))
                    append(text)
                    append(b"\0")
                    pos += pad + 5 + len(text)
                else:
                    st = structs[pos & 7]
                    append(st.pack(*values[i:i + count]))
                    pos += st.size
                i += count
        except (struct.error, AttributeError) as exc:
            raise CdrError(f"{self.msg_cls.__name__}: value does not fit: {exc}") from None
        return b"".join(parts)


@functools.lru_cache(maxsize=64)
def _setter_plan(fields: tuple[str, ...]) -> tuple[tuple[tuple[str, ...], str, int], ...]:
    """(path of parents, leaf attribute, array index or -1) per dotted field name."""
    plan = []
    for name in fields:
        *path, leaf = name.split(".")
        array = _ARRAY.fullmatch(leaf)
        plan.append((tuple(path), array.group(1), int(array.group(2))) if array else (tuple(path), leaf, -1))
    return tuple(plan)


def msg_from_values(msg_cls: type, fields: Sequence[str], values: Sequence[Any]) -> Any:
    """An ordinary message of ``msg_cls`` with the leaf ``fields`` (dotted, ``name[i]`` for
    array elements) set to ``values``."""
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


def msg_values(msg: Any, fields: Sequence[str]) -> tuple:
    """The leaf values of ``msg`` (inverse of `msg_from_values`)."""
    out = []
    for name in fields:
        obj = msg
        for part in name.split("."):
            array = _ARRAY.fullmatch(part)
            obj = getattr(obj, array.group(1))[int(array.group(2))] if array else getattr(obj, part)
        out.append(obj.item() if hasattr(obj, "item") else obj)
    return tuple(out)


def same_wire(a: bytes, b: bytes, msg_cls: type) -> bool:
    """True when two CDR serialisations of ``msg_cls`` have the same length and decode to the
    same leaf values (NaN equal to NaN). Byte equality is too strict: the middleware leaves
    alignment padding uninitialised."""
    from rclpy.serialization import deserialize_message

    if len(a) != len(b) or a[:4] != b[:4]:
        return False
    fields = [name for name, _ in leaf_fields(msg_cls)]
    va = msg_values(deserialize_message(a, msg_cls), fields)
    vb = msg_values(deserialize_message(b, msg_cls), fields)
    return all(x == y or (x != x and y != y) for x, y in zip(va, vb, strict=True))


class FastPublisher:
    """A publisher fed with leaf-value tuples, serialised by `CdrPacker` once verified.

    Args:
        node: the rclpy node; msg_cls, topic, qos: as for ``create_publisher``.
        fields: the dotted leaf names the values come in (see `CdrPacker.fields`).
        probes: value tuples on which the packer must reproduce
            ``serialize_message`` exactly at start-up (use NaN, strings, non-zero fields).
        enabled: False forces ordinary messages.

    Otherwise (packer not verified, fields not in wire order) ordinary messages are built
    with `msg_from_values` and published; ``fast`` tells which path is in use and
    ``reason`` why the fallback was taken.
    """

    def __init__(self, node: Any, msg_cls: type, topic: str, qos: Any, fields: Sequence[str],
                 probes: Sequence[Sequence[Any]], enabled: bool = True) -> None:
        from rclpy.serialization import serialize_message

        self.publisher = node.create_publisher(msg_cls, topic, qos)
        self.msg_cls = msg_cls
        self.fields = tuple(fields)
        self.fast = False
        self.reason = "" if enabled else "disabled by parameter"
        self._pack: Callable[[Sequence[Any]], bytes] | None = None
        if enabled:
            try:
                packer = CdrPacker(msg_cls)
                if packer.fields != self.fields:
                    raise CdrError(f"{msg_cls.__name__}: fields are not in wire order {packer.fields}")
                for values in probes:
                    if not same_wire(packer.pack(values), serialize_message(msg_from_values(msg_cls, self.fields,
                                                                                         values)), msg_cls):
                        raise CdrError(f"{msg_cls.__name__}: packed bytes differ from the middleware's")
                self._pack, self.fast = packer.pack, True
            except CdrError as exc:
                self.reason = str(exc)

    def publish(self, values: Sequence[Any]) -> None:
        """Publish the message with these leaf values (CdrError if they do not fit)."""
        if self._pack is not None:
            self.publisher.publish(self._pack(values))
        else:
            self.publisher.publish(msg_from_values(self.msg_cls, self.fields, values))
