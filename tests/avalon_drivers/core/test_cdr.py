"""CdrPacker (rosbags' serializer) against the middleware's own on the drivers' message types:
the bytes decode to the values, fields follow the definition, bad types and values raise."""

from __future__ import annotations

import math
import random

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.core.typestore import class_type_name
from avalon_drivers.core.cdr import (
    CdrError,
    CdrPacker,
    default_store,
    leaf_fields,
    msg_from_values,
    msg_values,
)
from avalon_drivers.nodes.cdr import same_wire
from avalon_drivers.nodes.convert import AIS_REPORT_FIELDS
from avalon_msgs.msg import AisReport, Wind

_RANGES = {
    "byte": (0, 255),
    "uint8": (0, 255),
    "int8": (-128, 127),
    "uint16": (0, 65535),
    "int16": (-32768, 32767),
    "uint32": (0, 2**32 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint64": (0, 2**64 - 1),
    "int64": (-(2**63), 2**63 - 1),
}


def _random_values(msg_cls: type, rng: random.Random) -> tuple:
    """Random leaf values of every kind, strings of random length (so alignment after them
    varies), NaN/inf sometimes."""
    out = []
    for _, typ in leaf_fields(default_store(msg_cls), class_type_name(msg_cls)):
        if typ == "bool":
            out.append(rng.random() < 0.5)
        elif typ in _RANGES:
            out.append(rng.randint(*_RANGES[typ]))
        elif typ == "string":
            out.append("".join(rng.choice("abcÅé xyz0123") for _ in range(rng.randint(0, 13))))
        elif typ == "float32":
            out.append(float(rng.choice([math.nan, math.inf, 0.0, 0.5, -2.25])))  # exact in float32
        else:
            out.append(rng.choice([math.nan, -math.inf, rng.uniform(-1e6, 1e6)]))
    return tuple(out)


def _same(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x == y or (x != x and y != y) for x, y in zip(a, b, strict=False))


@pytest.mark.parametrize("msg_cls", [AisReport, NavSatFix, Imu, TwistStamped, Wind])
def test_packer_matches_serialize_message(msg_cls: type) -> None:
    packer = CdrPacker(msg_cls)
    rng = random.Random(7)
    for _ in range(200):
        values = _random_values(msg_cls, rng)
        packed = packer.pack(values)
        reference = serialize_message(msg_from_values(msg_cls, packer.fields, values))
        assert len(packed) == len(reference) and packed[:4] == reference[:4]
        assert _same(msg_values(deserialize_message(packed, msg_cls), packer.fields), values)
        assert same_wire(packed, reference, msg_cls, packer.fields)


def test_fields_follow_the_message_definition() -> None:
    assert CdrPacker(AisReport).fields == AIS_REPORT_FIELDS
    fields = CdrPacker(NavSatFix).fields
    assert fields[:5] == (
        "header.stamp.sec",
        "header.stamp.nanosec",
        "header.frame_id",
        "status.status",
        "status.service",
    )
    assert fields[8:17] == tuple(f"position_covariance[{i}]" for i in range(9))


def test_bad_types_and_values_raise_cdr_error() -> None:
    with pytest.raises(CdrError, match="not supported"):
        CdrPacker(DiagnosticArray)  # a sequence of messages
    packer = CdrPacker(Wind)
    with pytest.raises(CdrError, match="7 values for 8 fields"):
        packer.pack((1, 2, "x", 0, 0.5, 3.0, 0.0))
    with pytest.raises(CdrError, match="does not fit"):
        packer.pack((1, 2, "x", 300, 0.5, 3.0, 0.0, 0.0))  # uint8 reference
    with pytest.raises(CdrError, match="does not fit"):
        packer.pack((1, 2, None, 0, 0.5, 3.0, 0.0, 0.0))
    with pytest.raises(CdrError, match="does not fit"):
        packer.pack((1, 2, "x", 0, "0.5", 3.0, 0.0, 0.0))
