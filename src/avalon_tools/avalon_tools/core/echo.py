"""Generic message printing and filling, like rosidl_runtime_py (which the venv lacks).

Works on any ROS 2 Python message (it walks ``get_fields_and_field_types()``) and on
rosbags' message dataclasses, so no type has a hand-written printer. Output matches
`ros2 topic echo`: a YAML mapping per message in field order, ``---`` after each;
``--csv`` flattens every value in field order.
"""

from __future__ import annotations

import array
import dataclasses
import importlib
import math
import re
import sys
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import yaml


class MessageFieldError(ValueError):
    """A field path or a value does not fit the message; the message names the field."""


def is_message(obj: object) -> bool:
    """True for ROS 2 Python messages and rosbags message dataclasses."""
    return hasattr(type(obj), "get_fields_and_field_types") or (
        dataclasses.is_dataclass(obj) and not isinstance(obj, type) and hasattr(obj, "__msgtype__")
    )


def field_names(msg: Any) -> list[str]:
    """Field names of ``msg`` in definition order."""
    if hasattr(type(msg), "get_fields_and_field_types"):
        return list(type(msg).get_fields_and_field_types().keys())
    return [f.name for f in dataclasses.fields(msg)]


def _convert(value: Any, truncate_length: int | None) -> Any:
    if is_message(value):
        return message_to_ordereddict(value, truncate_length)
    if isinstance(value, (bytes, bytearray)):
        value = list(value)
    elif isinstance(value, array.array) or hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [_convert(v, truncate_length) for v in value]
        if truncate_length is not None and len(items) > truncate_length:
            items = items[:truncate_length] + ["..."]
        return items
    if isinstance(value, str) and truncate_length is not None and len(value) > truncate_length:
        return value[:truncate_length] + "..."
    return value


def message_to_ordereddict(msg: object, truncate_length: int | None = None) -> OrderedDict:
    """Every field of ``msg`` (recursively) as an OrderedDict of plain Python values."""
    return OrderedDict((name, _convert(getattr(msg, name), truncate_length)) for name in field_names(msg))


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(
    OrderedDict, lambda d, data: d.represent_mapping("tag:yaml.org,2002:map", data.items())
)


def to_yaml(value: object, flow_style: bool = False) -> str:
    """YAML text of a message, a field value or a plain value (``ros2 topic echo`` layout)."""
    data = _convert(value, None) if not isinstance(value, OrderedDict) else value
    return yaml.dump(
        data,
        Dumper=_Dumper,
        allow_unicode=True,
        width=sys.maxsize,
        sort_keys=False,
        default_flow_style=flow_style,
    )


def message_to_yaml(msg: object, truncate_length: int | None = None, flow_style: bool = False) -> str:
    """YAML text of every field of ``msg``."""
    return to_yaml(message_to_ordereddict(msg, truncate_length), flow_style)


def flatten(value: Any) -> Iterator[Any]:
    """Every leaf value in field order (arrays element by element)."""
    if is_message(value):
        for name in field_names(value):
            yield from flatten(getattr(value, name))
    elif isinstance(value, (list, tuple, array.array, bytes, bytearray)) or hasattr(value, "tolist"):
        seq = value.tolist() if hasattr(value, "tolist") else value
        for v in seq:
            yield from flatten(v)
    else:
        yield value


def _csv_value(v: object) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return str(v)


def message_to_csv(msg: object) -> str:
    """One CSV line: every leaf value of ``msg`` in field order (like ``ros2 topic echo --csv``)."""
    return ",".join(_csv_value(v) for v in flatten(msg))


def csv_header(msg: Any, prefix: str = "") -> list[str]:
    """Column names matching :func:`message_to_csv` (array elements as name[i])."""
    cols: list[str] = []
    if is_message(msg):
        for name in field_names(msg):
            cols += csv_header(getattr(msg, name), f"{prefix}{name}.")
        return cols
    if isinstance(msg, (list, tuple, array.array, bytes, bytearray)) or hasattr(msg, "tolist"):
        seq = msg.tolist() if hasattr(msg, "tolist") else msg
        for i, v in enumerate(seq):
            cols += csv_header(v, f"{prefix.rstrip('.')}[{i}].")
        return cols
    return [prefix.rstrip(".")]


def get_field(msg: Any, path: str) -> Any:
    """Value at a dotted ``path`` ('header.stamp.sec', 'contacts.0.cpa' or 'contacts[0].cpa')."""
    value = msg
    walked: list[str] = []
    for part in [p for p in re.split(r"\.|\[(\d+)\]", path) if p]:
        if part.isdigit() and (isinstance(value, (list, tuple, array.array)) or hasattr(value, "tolist")):
            idx = int(part)
            if idx >= len(value):
                raise MessageFieldError(
                    f"field '{'.'.join(walked)}' has {len(value)} elements, no index {idx}"
                )
            value = value[idx]
        elif is_message(value) and part in field_names(value):
            value = getattr(value, part)
        else:
            here = ".".join(walked) or "message"
            known = ", ".join(field_names(value)) if is_message(value) else "none (not a message)"
            raise MessageFieldError(f"{here} has no field '{part}' (fields: {known})")
        walked.append(part)
    return value


# --- filling messages (topic pub, YAML -> message) -------------------------------------------


def import_message_class(type_name: str) -> type:
    """The Python class of 'pkg/msg/Type' (or 'pkg/Type'), via importlib."""
    parts = type_name.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise MessageFieldError(f"'{type_name}' is not a message type (expected pkg/msg/Type)")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError:
        raise MessageFieldError(f"unknown message package '{pkg}' (is it built and sourced?)") from None
    cls = getattr(module, name, None)
    if cls is None or not hasattr(cls, "get_fields_and_field_types"):
        raise MessageFieldError(f"package '{pkg}' has no message type '{name}'")
    return cls


_INT_TYPES = {
    "byte",
    "octet",
    "char",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
}
_INT_RANGES = {
    "byte": (0, 255),
    "octet": (0, 255),
    "char": (0, 255),
    "uint8": (0, 2**8 - 1),
    "int8": (-(2**7), 2**7 - 1),
    "uint16": (0, 2**16 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint32": (0, 2**32 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint64": (0, 2**64 - 1),
    "int64": (-(2**63), 2**63 - 1),
}
_FLOAT_TYPES = {"float", "double", "long double", "float32", "float64"}


def _base_type(type_str: str) -> tuple[str, bool]:
    """('double', is_sequence) for 'double', 'double[3]', 'sequence<double>', 'sequence<double, 5>'."""
    m = re.fullmatch(r"sequence<([^,>]+)(?:,\s*\d+)?>", type_str)
    if m:
        return m.group(1).strip(), True
    m = re.fullmatch(r"(.+)\[\d*\]", type_str)
    if m:
        return m.group(1), True
    return re.sub(r"<=?\d+$", "", type_str), False


def _coerce(base: str, value: Any, where: str) -> Any:
    if base in _FLOAT_TYPES:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str) and value.strip().lower() in (
                "nan",
                ".nan",
                "inf",
                "-inf",
                ".inf",
                "-.inf",
            ):
                return float(value.strip().lower().replace(".", ""))
            raise MessageFieldError(f"field '{where}': expected a number, got {value!r}")
        return float(value)
    if base in _INT_TYPES:
        if base in ("byte", "octet") and isinstance(value, (bytes, bytearray)):
            return bytes(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise MessageFieldError(f"field '{where}': expected an integer, got {value!r}")
        lo, hi = _INT_RANGES.get(base, (-math.inf, math.inf))
        if not lo <= value <= hi:
            raise MessageFieldError(f"field '{where}': {value} is outside the {base} range [{lo}, {hi}]")
        return bytes([value]) if base in ("byte", "octet") else value
    if base == "boolean":
        if not isinstance(value, bool):
            raise MessageFieldError(f"field '{where}': expected true or false, got {value!r}")
        return value
    if base in ("string", "wstring") or base.startswith("string<") or base.startswith("wstring<"):
        if not isinstance(value, str):
            raise MessageFieldError(f"field '{where}': expected a string, got {value!r}")
        return value
    return value


def set_message_fields(
    msg: Any,
    values: Mapping[str, Any] | None,
    now_ns: Callable[[], int] | None = None,
    resolve: Callable[[str], type] = import_message_class,
    _path: str = "",
) -> Any:
    """Fill ``msg`` from a mapping (parsed YAML), recursively, checking names and types.

    ``now`` for a builtin_interfaces/Time and ``auto`` for a std_msgs/Header stamp it with
    ``now_ns()`` (like `ros2 topic pub`). Raises MessageFieldError naming the field.
    """
    if values is None:
        return msg
    if not isinstance(values, Mapping):
        raise MessageFieldError(f"{_path or 'message'}: expected a mapping of field names, got {values!r}")
    types = type(msg).get_fields_and_field_types()
    for key, value in values.items():
        where = f"{_path}{key}"
        if key not in types:
            raise MessageFieldError(
                f"{type(msg).__name__} has no field '{where}' (fields: {', '.join(types)})"
            )
        base, is_seq = _base_type(types[key])
        try:
            if "/" in base:  # nested message(s)
                if is_seq:
                    if not isinstance(value, (list, tuple)):
                        raise MessageFieldError(f"field '{where}': expected a list, got {value!r}")
                    cls = resolve(base)
                    setattr(
                        msg,
                        key,
                        [
                            set_message_fields(cls(), v, now_ns, resolve, f"{where}[{i}].")
                            for i, v in enumerate(value)
                        ],
                    )
                else:
                    current = getattr(msg, key)
                    if (
                        value in ("now", "auto")
                        and now_ns is not None
                        and base in ("builtin_interfaces/Time", "std_msgs/Header")
                    ):
                        t = now_ns()
                        stamp = current if base == "builtin_interfaces/Time" else current.stamp
                        stamp.sec, stamp.nanosec = t // 1_000_000_000, t % 1_000_000_000
                    else:
                        set_message_fields(current, value, now_ns, resolve, f"{where}.")
            elif is_seq:
                if not isinstance(value, (list, tuple)):
                    raise MessageFieldError(f"field '{where}': expected a list, got {value!r}")
                setattr(msg, key, [_coerce(base, v, f"{where}[{i}]") for i, v in enumerate(value)])
            else:
                setattr(msg, key, _coerce(base, value, where))
        except (AssertionError, TypeError, ValueError) as exc:
            if isinstance(exc, MessageFieldError):
                raise
            detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise MessageFieldError(f"field '{where}': {detail}") from None
    return msg


def parse_yaml_values(text: str) -> Any:
    """Parse the YAML argument of `topic pub` ('' or '{}' = defaults)."""
    if not text.strip():
        return {}
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MessageFieldError(f"bad YAML values: {str(exc).splitlines()[0]}") from None
