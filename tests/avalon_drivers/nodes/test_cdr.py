"""FastPublisher's start-up check and its fallback to ordinary messages; `same_wire`; the AIS
conversion's leaf values against its ordinary message."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from avalon_common.ros.conversions import to_stamp
from avalon_drivers.core.ais import AisDecoder
from avalon_drivers.core.cdr import CdrPacker, msg_from_values, msg_values
from avalon_drivers.nodes.cdr import FastPublisher, same_wire
from avalon_drivers.nodes.convert import AIS_REPORT_FIELDS, ais_to_msg, ais_values, stamp_parts
from avalon_msgs.msg import AisReport, Wind
from datafiles import DATA
from rosutil import ros_node, spin_until


def test_same_wire_sees_a_changed_value_or_length() -> None:
    packer = CdrPacker(Wind)
    values = (1, 2, "base_link", 0, 0.5, 3.0, math.nan, math.nan)
    reference = serialize_message(msg_from_values(Wind, packer.fields, values))
    fields = packer.fields
    assert same_wire(packer.pack(values), reference, Wind, fields)
    assert not same_wire(
        packer.pack((1, 2, "base_link", 0, 0.5, 3.5, math.nan, math.nan)), reference, Wind, fields
    )
    assert not same_wire(
        packer.pack((1, 2, "base_lin", 0, 0.5, 3.0, math.nan, math.nan)), reference, Wind, fields
    )


def test_ais_values_are_the_message_of_ais_to_msg() -> None:
    """Every report of the real captures: the packed bytes decode to the message the
    ordinary conversion builds (NaN for not available included)."""
    packer = CdrPacker(AisReport)
    reports = []
    for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log", "gpsd-sample.aivdm"):
        reports += AisDecoder(comment_prefix=b"#").feed((DATA / "ais" / name).read_bytes(), 0.0)
    assert len(reports) > 1000 and {r.msg_type for r in reports} >= {1, 3, 5, 18, 24}
    for i, r in enumerate(reports):
        t_s = 1_700_000_000.0 + i * 0.37
        sec, nanosec = stamp_parts(t_s)
        assert (sec, nanosec) == (to_stamp(t_s).sec, to_stamp(t_s).nanosec)
        decoded = deserialize_message(packer.pack(ais_values(r, sec, nanosec)), AisReport)
        expected = ais_to_msg(r, to_stamp(t_s))
        np.testing.assert_equal(
            msg_values(decoded, AIS_REPORT_FIELDS), msg_values(expected, AIS_REPORT_FIELDS)
        )
        assert decoded.mmsi == r.mmsi and decoded.name == r.name and decoded.callsign == r.callsign
        assert decoded.msg_type == r.msg_type and decoded.own_ship == r.own_ship
        assert decoded.ais_class == (AisReport.CLASS_A if r.ais_class == "A" else AisReport.CLASS_B)
        np.testing.assert_equal(
            (decoded.latitude, decoded.longitude, decoded.sog, decoded.cog, decoded.heading, decoded.length),
            (r.lat_deg, r.lon_deg, r.sog_mps, r.cog_rad, r.heading_rad, r.length_m),
        )
        assert decoded.header.stamp.sec == sec and decoded.header.frame_id == "earth"


def _wind_store(definition: str) -> object:
    """The Jazzy store with avalon_msgs/Wind replaced by ``definition``."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(definition, "avalon_msgs/msg/Wind"))
    return store


_WIND_FIELDS = (
    "header.stamp.sec",
    "header.stamp.nanosec",
    "header.frame_id",
    "reference",
    "angle",
    "speed",
    "true_direction",
    "true_speed",
)
_WIND_PROBES = [(1_700_000_000, 123, "base_link", 1, -0.5, 3.0, math.nan, 2.5)]


def _published(pub: FastPublisher, node, ex, values: list[tuple]) -> list[tuple]:
    """Publish ``values`` through ``pub``; the leaf values a subscriber of its topic receives
    (in wire order)."""
    got: list[Wind] = []
    node.create_subscription(Wind, pub.publisher.topic_name, got.append, 100)
    assert spin_until(ex, lambda: pub.publisher.get_subscription_count() > 0, 10.0)
    for v in values:
        pub.publish(v)
    assert spin_until(ex, lambda: len(got) >= len(values), 10.0)
    return [msg_values(m, _WIND_FIELDS) for m in got]


_NARROW_WIND = (
    "std_msgs/Header header\nuint8 reference\nfloat64 angle\n"
    "float32 speed\n"  # padding before true_direction keeps the length; the values differ
    "float64 true_direction\nfloat64 true_speed\n"
)
_SEQUENCE_WIND = "std_msgs/Header header\nfloat64[] angle\n"
_SWAPPED = _WIND_FIELDS[:3] + ("angle", "reference") + _WIND_FIELDS[5:]


@pytest.mark.parametrize(
    "case, reason",
    [
        ("fast", "^$"),
        ("disabled", "disabled by parameter"),
        ("wrong_definition", "differ from the middleware"),
        ("wrong_order", "not in wire order"),
        ("sequence", "not supported"),
    ],
)
def test_fast_publisher_checks_then_falls_back(case: str, reason: str) -> None:
    """The middleware reads back the published values on either path; the rosbags path is
    only taken when its bytes match the middleware's at start-up."""
    kwargs = {"disabled": {"enabled": False}}.get(case, {})
    if case in ("wrong_definition", "sequence"):
        kwargs = {"store": _wind_store(_NARROW_WIND if case == "wrong_definition" else _SEQUENCE_WIND)}
    fields = _SWAPPED if case == "wrong_order" else _WIND_FIELDS
    values = [(1, 2 + i, "wind", 0, 0.25 * i, 3.5, math.nan, -1.0) for i in range(5)]
    with ros_node(f"cdr_{case}") as (node, ex):
        pub = FastPublisher(node, Wind, f"wind_{case}", 100, fields, _WIND_PROBES, **kwargs)
        assert pub.fast == (case == "fast") and re.search(reason, pub.reason), pub.reason
        swap = case == "wrong_order"  # the caller gives the values in its field order
        received = _published(pub, node, ex, [v[:3] + (v[4], v[3]) + v[5:] if swap else v for v in values])
    np.testing.assert_equal(received, values)
