"""Message type definitions for bags: rosbags typestores, no rclpy.

Bags carry, per topic, the message definition text (ROS 2 ``.msg`` with its dependencies
concatenated, as ``ros2 bag`` writes it) and the RIHS01 type hash. We take standard types
from rosbags' ROS 2 Jazzy typestore and every other type (avalon_msgs first of all) from
the ``.msg`` files installed under ``<prefix>/share/<pkg>/msg/`` of the ament prefixes. When
the running graph reports a type hash that the Jazzy store does not reproduce (a different
release of that package is installed), the installed ``.msg`` wins, so the definition in the
bag is always the one the publisher used.

Recording and reading bags (avalon_tools) and serialising messages with rosbags in the
drivers (``avalon_drivers.core.cdr``) share these stores.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

AVALON_MSGS = "avalon_msgs"

_PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}


class TypeDefinitionError(LookupError):
    """No definition for a message type; the message names the type and where we looked."""


@dataclass(frozen=True)
class TypeDefinition:
    """What a bag stores about a message type."""

    msgtype: str  # "pkg/msg/Type"
    msgdef: str  # ros2msg text, dependencies after "=====\nMSG: pkg/Type" separators
    rihs01: str  # "RIHS01_<sha256 hex>"


def normalize_type(name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'; anything else raises TypeDefinitionError."""
    parts = name.strip().split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts) and parts[1] == "msg":
        return name.strip()
    raise TypeDefinitionError(
        f"'{name}' is not a message type (expected pkg/msg/Type, e.g. std_msgs/msg/String)"
    )


def ament_prefixes() -> list[Path]:
    """The ament prefixes from AMENT_PREFIX_PATH, in order."""
    return [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


def find_msg_file(msgtype: str, prefixes: Sequence[Path]) -> Path | None:
    """The installed ``.msg`` of ``pkg/msg/Type`` in the first prefix that has it."""
    pkg, _, name = normalize_type(msgtype).split("/")
    for prefix in prefixes:
        path = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    return None


def _field_types(msgtype: str, text: str) -> set[str]:
    """Complex field types a ``.msg`` text refers to, as 'pkg/msg/Type'."""
    pkg = msgtype.split("/")[0]
    out: set[str] = set()
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]  # constants are always primitive, so no special case
        base = re.sub(r"\[.*\]$", "", token)
        base = re.sub(r"<=\d+$", "", base)
        if base in _PRIMITIVES:
            continue
        if base == "Header":
            out.add("std_msgs/msg/Header")
        elif "/" in base:
            out.add(normalize_type(base))
        else:
            out.add(f"{pkg}/msg/{base}")
    return out


_IDL_TO_MSG = {
    "boolean": "bool",
    "octet": "byte",
    "float": "float32",
    "double": "float64",
    "long double": "float64",
}


def _msg_type(idl: str) -> tuple[str, str | None]:
    """rosidl Python type string -> (.msg type, nested 'pkg/Type' or None)."""
    m = re.fullmatch(r"sequence<([^,>]+)(?:,\s*(\d+))?>", idl)
    if m:
        base, dep = _msg_type(m.group(1).strip())
        return (f"{base}[<={m.group(2)}]" if m.group(2) else f"{base}[]"), dep
    m = re.fullmatch(r"(.+)\[(\d+)\]", idl)
    if m:
        base, dep = _msg_type(m.group(1))
        return f"{base}[{m.group(2)}]", dep
    if "/" in idl:
        return idl, idl
    return _IDL_TO_MSG.get(idl, idl), None


def class_type_name(cls: type) -> str:
    """'pkg/msg/Type' of a generated message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def class_msg_text(cls: type) -> tuple[str, list[str]]:
    """(.msg text of the fields, nested type names) from a generated class's
    ``get_fields_and_field_types()`` (constants are not needed for the layout or hash)."""
    lines, deps = [], []
    for name, idl in cls.get_fields_and_field_types().items():  # type: ignore[attr-defined]
        t, dep = _msg_type(idl)
        lines.append(f"{t} {name}")
        if dep:
            deps.append(dep)
    return "\n".join(lines) + "\n", deps


def _import_class(type_name: str) -> type:
    import importlib

    parts = type_name.split("/")
    return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[-1])


def deserialize_lenient(store: Typestore, data: bytes | memoryview, typename: str) -> object:
    """Deserialize CDR like ``store.deserialize_cdr`` but accept trailing bytes.

    rclpy (Fast-CDR) sizes a serialized message by its estimate, which counts alignment
    padding of empty sequences, so messages with empty float64[] fields carry up to 4 bytes
    per sequence of trailing garbage; rosbags rejects more than 3. The fields parse fine.
    """
    if len(data) < 4 or bytes(data[:2]) not in (b"\x00\x00", b"\x00\x01"):
        raise ValueError(f"{typename}: invalid or unsupported CDR encapsulation")
    msgdef = store.get_msgdef(typename)
    func = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    message, _ = func(memoryview(data)[4:], 0, msgdef.cls, store)
    return message


class TypeRegistry:
    """Message definitions for recording, and a typestore for reading bags.

    ``jazzy`` is rosbags' ROS 2 Jazzy store plus every avalon_msgs type installed; types
    it lacks (or whose hash differs from what the graph reports) come from installed
    ``.msg`` files into a second store.
    """

    def __init__(self, prefixes: Sequence[Path] | None = None) -> None:
        self.prefixes = list(ament_prefixes() if prefixes is None else prefixes)
        self.jazzy: Typestore = get_typestore(Stores.ROS2_JAZZY)
        self.installed: Typestore = Typestore()
        self.classes: Typestore = Typestore()
        self._register_package(self.jazzy, AVALON_MSGS)

    def _register_package(self, store: Typestore, package: str) -> None:
        for prefix in self.prefixes:
            folder = prefix / "share" / package / "msg"
            if folder.is_dir():
                types = {}
                for f in sorted(folder.glob("*.msg")):
                    try:
                        types.update(get_types_from_msg(f.read_text(), f"{package}/msg/{f.stem}"))
                    except Exception:  # noqa: BLE001 - a broken file only loses that type
                        continue
                try:
                    store.register(types)
                except Exception:  # noqa: BLE001 - e.g. a dependency missing: per-type fallback later
                    pass
                return

    def _load_installed(self, msgtype: str, seen: set[str] | None = None) -> None:
        """Register ``msgtype`` and its dependencies from installed .msg files."""
        seen = set() if seen is None else seen
        if msgtype in seen or msgtype in self.installed.fielddefs:
            return
        seen.add(msgtype)
        path = find_msg_file(msgtype, self.prefixes)
        if path is None:
            where = ", ".join(str(p / "share") for p in self.prefixes) or "no AMENT_PREFIX_PATH"
            raise TypeDefinitionError(f"no definition for message type {msgtype} (looked in {where})")
        text = path.read_text()
        for dep in sorted(_field_types(msgtype, text)):
            self._load_installed(dep, seen)
        self.installed.register(get_types_from_msg(text, msgtype))

    def _load_class(self, cls: type, resolve: Callable[[str], type]) -> str:
        """Register the layout of a generated message class (and its nested types) in the
        ``classes`` store; returns its 'pkg/msg/Type' name."""
        name = class_type_name(cls)
        if name in self.classes.fielddefs:
            return name
        text, deps = class_msg_text(cls)
        for dep in deps:
            self._load_class(resolve(dep), resolve)
        self.classes.register(get_types_from_msg(text, name))
        return name

    def definition(
        self,
        msgtype: str,
        expected_rihs01: str | None = None,
        cls: type | None = None,
        resolve: Callable[[str], type] | None = None,
    ) -> TypeDefinition:
        """Definition text and RIHS01 hash of ``msgtype`` (any 'pkg/Type' spelling).

        ``expected_rihs01`` is the hash the publisher announced (empty/None = unknown). With
        the generated Python class ``cls`` (``resolve`` maps nested type names to classes),
        its field layout is the last resort and, without an expected hash, the reference:
        the definition stored must describe the bytes the class serializes. The first store
        reproducing the expected hash wins (Jazzy + avalon_msgs, installed .msg, the class).
        Raises TypeDefinitionError when none does.
        """
        msgtype = normalize_type(msgtype)
        if cls is not None:
            self._load_class(cls, resolve or _import_class)
            if not expected_rihs01:
                expected_rihs01 = self.classes.hash_rihs01(msgtype)
        tried: list[str] = []
        for store in (self.jazzy, self.installed, self.classes):
            if store is self.installed:
                try:
                    self._load_installed(msgtype)
                except TypeDefinitionError as exc:
                    tried.append(str(exc))
                    continue
            if msgtype not in store.fielddefs:
                continue
            rihs = store.hash_rihs01(msgtype)
            if expected_rihs01 and rihs != expected_rihs01:
                tried.append(f"{msgtype}: hash {rihs} differs from the publisher's {expected_rihs01}")
                continue
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            return TypeDefinition(msgtype, text, rihs)
        raise TypeDefinitionError("; ".join(tried) or f"no definition for message type {msgtype}")

    def store_for(self, msgtypes: Iterable[str]) -> Typestore:
        """A store that can deserialize all ``msgtypes`` (Jazzy + avalon_msgs, else installed)."""
        types = [normalize_type(t) for t in msgtypes]
        if all(t in self.jazzy.fielddefs for t in types):
            return self.jazzy
        for t in types:
            if t not in self.jazzy.fielddefs:
                self._load_installed(t)
        return self.installed if all(t in self.installed.fielddefs for t in types) else self.jazzy
