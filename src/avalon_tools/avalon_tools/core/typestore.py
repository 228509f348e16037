"""Message type definitions for bags: rosbags typestores, no rclpy.

Bags carry, per topic, the message definition text (ROS 2 ``.msg`` with its dependencies
concatenated, as ``ros2 bag`` writes it) and the RIHS01 type hash. We take standard types
from rosbags' ROS 2 Jazzy typestore and every other type (avalon_msgs first of all) from
the ``.msg`` files installed under ``<prefix>/share/<pkg>/msg/`` of the ament prefixes. When
the running graph reports a type hash that the Jazzy store does not reproduce (a different
release of that package is installed), the installed ``.msg`` wins, so the definition in the
bag is always the one the publisher used.
"""
from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

AVALON_MSGS = "avalon_msgs"

_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "wstring"}


class TypeDefinitionError(LookupError):
    """No definition for a message type; the message names the type and where we looked."""


@dataclass(frozen=True)
class TypeDefinition:
    """What a bag stores about a message type."""

    msgtype: str      # "pkg/msg/Type"
    msgdef: str       # ros2msg text, dependencies after "=====\nMSG: pkg/Type" separators
    rihs01: str       # "RIHS01_<sha256 hex>"


def normalize_type(name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'; anything else raises TypeDefinitionError."""
    parts = name.strip().split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts) and parts[1] == "msg":
        return name.strip()
    raise TypeDefinitionError(f"'{name}' is not a message type (expected pkg/msg/Type, e.g. std_msgs/msg/String)")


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
        self._register_package(self.jazzy, AVALON_MSGS)

    def _register_package(self, store: Typestore, package: str) -> None:
        for prefix in self.prefixes:
            folder = prefix / "share" / package / "msg"
            if folder.is_dir():
                types = {}
                for f in sorted(folder.glob("*.msg")):
                    types.update(get_types_from_msg(f.read_text(), f"{package}/msg/{f.stem}"))
                store.register(types)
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

    def definition(self, msgtype: str, expected_rihs01: str | None = None) -> TypeDefinition:
        """Definition text and RIHS01 hash of ``msgtype`` (any 'pkg/Type' spelling).

        ``expected_rihs01`` is the hash the publisher announced (empty/None = unknown); the
        first store reproducing it wins. Raises TypeDefinitionError when none does.
        """
        msgtype = normalize_type(msgtype)
        tried: list[str] = []
        for store in (self.jazzy, self.installed):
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
