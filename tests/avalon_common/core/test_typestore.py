"""Typestores from rosbags' Jazzy store and the installed .msg files: type names, the
definitions bags store, the store the drivers serialise with, lenient CDR reading."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from avalon_common.core.typestore import (
    TypeDefinitionError,
    TypeRegistry,
    ament_prefixes,
    class_msg_text,
    class_type_name,
    deserialize_lenient,
    find_msg_file,
    normalize_type,
)

REG = TypeRegistry()


def test_type_names() -> None:
    from sensor_msgs.msg import NavSatFix

    from avalon_msgs.msg import AisReport

    assert normalize_type("std_msgs/String") == "std_msgs/msg/String"
    assert normalize_type(" std_msgs/msg/String ") == "std_msgs/msg/String"
    for bad in ("String", "a/b/c/d", "std_msgs/srv/Foo", "/String"):
        with pytest.raises(TypeDefinitionError, match="not a message type"):
            normalize_type(bad)
    assert class_type_name(AisReport) == "avalon_msgs/msg/AisReport"
    assert class_type_name(NavSatFix) == "sensor_msgs/msg/NavSatFix"
    text, deps = class_msg_text(NavSatFix)
    assert "float64[9] position_covariance" in text.splitlines() and deps == [
        "std_msgs/Header",
        "sensor_msgs/NavSatStatus",
    ]


def test_avalon_msgs_are_in_the_jazzy_store_with_the_built_class_hash() -> None:
    """What the drivers serialise with: the installed AisReport, the same layout (hash) as the
    generated class, and rosbags' bytes read back by the middleware."""
    from avalon_msgs.msg import AisReport

    assert find_msg_file("avalon_msgs/AisReport", ament_prefixes()) is not None
    store = REG.store_for(["avalon_msgs/msg/AisReport", "std_msgs/Header"])
    assert store is REG.jazzy
    d = REG.definition("avalon_msgs/AisReport", cls=AisReport)
    assert d.rihs01 == store.hash_rihs01("avalon_msgs/msg/AisReport")
    types = store.types
    msg = types["avalon_msgs/msg/AisReport"](
        types["std_msgs/msg/Header"](types["builtin_interfaces/msg/Time"](7, 8), "earth"),
        244123456,
        1,
        0,
        False,
        True,
        52.1,
        4.25,
        5.5,
        1.25,
        math.nan,
        -0.01,
        0,
        True,
        "ÅSA",
        "PD1234",
        37,
        10.0,
        3.5,
        7.0,
        3.0,
        1.5,
        2.0,
    )
    back = deserialize_message(
        bytes(store.serialize_cdr(msg, "avalon_msgs/msg/AisReport", little_endian=True)), AisReport
    )
    assert (back.header.stamp.sec, back.header.frame_id, back.mmsi, back.name, back.dim_to_starboard) == (
        7,
        "earth",
        244123456,
        "ÅSA",
        2.0,
    ) and math.isnan(back.heading)


def test_definitions_and_a_stale_installed_msg(tmp_path: Path) -> None:
    from avalon_msgs.msg import ActuatorCommand, AvoidanceStatus

    d = REG.definition("avalon_msgs/AvoidanceStatus", cls=AvoidanceStatus)
    assert d.msgtype == "avalon_msgs/msg/AvoidanceStatus" and d.rihs01.startswith("RIHS01_")
    assert "MSG: avalon_msgs/Contact" in d.msgdef and "MSG: std_msgs/Header" in d.msgdef
    # an installed .msg that no longer matches the built code: the class's layout wins
    share = tmp_path / "prefix" / "share" / "avalon_msgs" / "msg"
    share.mkdir(parents=True)
    (share / "ActuatorCommand.msg").write_text("std_msgs/Header header\nfloat64 rudder_left\n")
    stale = TypeRegistry(prefixes=[tmp_path / "prefix"])
    good = REG.definition("avalon_msgs/msg/ActuatorCommand", cls=ActuatorCommand)
    got = stale.definition("avalon_msgs/msg/ActuatorCommand", cls=ActuatorCommand)
    assert got.rihs01 == good.rihs01 and "float64 sail" in got.msgdef
    with pytest.raises(TypeDefinitionError, match="differs from the publisher"):
        stale.definition("avalon_msgs/msg/ActuatorCommand", expected_rihs01="RIHS01_" + "0" * 64)
    shutil.rmtree(tmp_path / "prefix")
    with pytest.raises(TypeDefinitionError, match="no definition for message type nope_msgs/msg/X"):
        REG.definition("nope_msgs/X")


def test_deserialize_lenient_takes_trailing_bytes_and_rejects_bad_headers() -> None:
    from std_msgs.msg import Float64MultiArray

    m = Float64MultiArray()
    m.data = [1.5, -2.0]
    raw = serialize_message(m)
    for extra in (b"", b"\0" * 4, b"\0" * 7):
        assert list(deserialize_lenient(REG.jazzy, raw + extra, "std_msgs/msg/Float64MultiArray").data) == [
            1.5,
            -2.0,
        ]
    for bad in (b"\x00\x01", b"\x01\x00\x00\x00" + raw[4:]):
        with pytest.raises(ValueError, match="invalid or unsupported CDR encapsulation"):
            deserialize_lenient(REG.jazzy, bad, "std_msgs/msg/Float64MultiArray")
