"""Every avalon_msgs type round-trips through rclpy serialization and reads in rosbags."""

from __future__ import annotations

import importlib
import math
import random
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

PKG = Path(__file__).resolve().parents[2] / "src" / "avalon_msgs"
MSG_FILES = sorted((PKG / "msg").glob("*.msg"))
SRV_FILES = sorted((PKG / "srv").glob("*.srv"))

DESIGN_TYPES = {
    "Wind",
    "AisReport",
    "Waypoint",
    "Route",
    "MissionStatus",
    "AvoidanceStatus",
    "HeadingCommand",
    "ActuatorCommand",
    "ActuatorState",
    "ControllerStatus",
    "Heartbeat",
    "HealthStatus",
    "SimTruth",
}


def all_types():
    """(ros type name, python class) for every msg and srv request/response."""
    out = []
    mod = importlib.import_module("avalon_msgs.msg")
    for f in MSG_FILES:
        out.append((f"avalon_msgs/msg/{f.stem}", getattr(mod, f.stem)))
    smod = importlib.import_module("avalon_msgs.srv")
    for f in SRV_FILES:
        srv = getattr(smod, f.stem)
        out.append((f"avalon_msgs/srv/{f.stem}_Request", srv.Request))
        out.append((f"avalon_msgs/srv/{f.stem}_Response", srv.Response))
    return out


def fill(msg, rng: random.Random, depth: int = 0):
    """Set every field to a non-default value, recursing into nested and array fields."""
    for name, typ in msg.get_fields_and_field_types().items():
        cur = getattr(msg, name)
        setattr(msg, name, value_for(typ, cur, rng, depth))
    return msg


def value_for(typ: str, cur, rng: random.Random, depth: int):
    if typ.startswith("sequence<"):
        inner = typ[len("sequence<") : -1]
        n = 2 if depth < 2 else 0
        return [value_for(inner, None, rng, depth + 1) for _ in range(n)]
    if "[" in typ:  # fixed array like double[3]
        inner, size = typ[:-1].split("[")
        vals = [value_for(inner, None, rng, depth) for _ in range(int(size))]
        return np.array(vals) if inner in ("double", "float") else vals
    if typ in ("double", "float"):
        return round(rng.uniform(-100, 100), 3)
    if typ == "boolean":
        return True
    if typ == "string":
        return f"s{rng.randint(0, 999)}"
    if typ.startswith("uint") or typ in ("octet", "char"):
        bits = {"uint8": 8, "uint16": 16, "uint32": 32, "uint64": 64, "octet": 8, "char": 8}[typ]
        return rng.randint(1, min(2**bits - 1, 250))
    if typ.startswith("int"):
        return rng.randint(-100, 100)
    # nested message "pkg/Type"
    pkg, name = typ.split("/")
    cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    return fill(cls(), rng, depth + 1)


def test_every_design_type_exists():
    assert DESIGN_TYPES <= {f.stem for f in MSG_FILES}
    assert {"RestartNode", "InjectFault"} <= {f.stem for f in SRV_FILES}


def test_every_field_is_documented():
    for f in MSG_FILES + SRV_FILES:
        for line in f.read_text().splitlines():
            s = line.strip()
            if s and not s.startswith("#") and s != "---" and "=" not in s.split("#")[0]:
                assert "#" in s, f"{f.name}: field without a comment: {s}"


@pytest.mark.parametrize("ros_name, cls", all_types(), ids=lambda v: v if isinstance(v, str) else "")
def test_rclpy_roundtrip(ros_name, cls):
    msg = fill(cls(), random.Random(ros_name))
    back = deserialize_message(serialize_message(msg), cls)
    assert back == msg


def _typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in MSG_FILES:
        types.update(get_types_from_msg(f.read_text(), f"avalon_msgs/msg/{f.stem}"))
    for f in SRV_FILES:
        req, resp = f.read_text().split("\n---\n")
        # rosbags names a parsed srv part ".../srv/msg/X"; register it under the ROS 2 name
        for part, text in (("Request", req), ("Response", resp)):
            name = f"avalon_msgs/srv/{f.stem}_{part}"
            (defn,) = get_types_from_msg(text, name).values()
            types[name] = defn
    store.register(types)
    return store


def assert_same(rclpy_msg, rb_msg, path="msg"):
    for name in rclpy_msg.get_fields_and_field_types():
        a, b = getattr(rclpy_msg, name), getattr(rb_msg, name)
        if hasattr(a, "get_fields_and_field_types"):
            assert_same(a, b, f"{path}.{name}")
        elif isinstance(a, (list, tuple)) and a and hasattr(a[0], "get_fields_and_field_types"):
            assert len(a) == len(b), f"{path}.{name}"
            for i, (x, y) in enumerate(zip(a, b, strict=False)):
                assert_same(x, y, f"{path}.{name}[{i}]")
        elif isinstance(a, float):
            assert a == b or (math.isnan(a) and math.isnan(b)), f"{path}.{name}: {a} != {b}"
        else:
            assert np.array_equal(np.asarray(a), np.asarray(b)), f"{path}.{name}: {a!r} != {b!r}"


@pytest.mark.parametrize("ros_name, cls", all_types(), ids=lambda v: v if isinstance(v, str) else "")
def test_rosbags_reads_rclpy_bytes(ros_name, cls):
    store = _typestore()
    msg = fill(cls(), random.Random(ros_name + "rb"))
    raw = serialize_message(msg)
    decoded = store.deserialize_cdr(raw, ros_name)
    assert_same(msg, decoded)
    # and what rosbags writes (e.g. into a bag) reads back in rclpy as the same message;
    # the bytes may differ only in CDR padding, which neither side interprets
    assert deserialize_message(bytes(store.serialize_cdr(decoded, ros_name)), cls) == msg
