"""ais_driver: !AIVDM / !AIVDO over any pyserial URL or a replay file (pyais).

Publishes (SENSOR QoS):
- ``ais/report`` avalon_msgs/AisReport for every type 1/2/3/5/18/19/24 message of other
  vessels (!AIVDM);
- ``ais/own_ship`` avalon_msgs/AisReport for our own transponder (!AIVDO), kept apart so
  it is never taken for a contact;
- ``diagnostics``: port state and counters, including other message types by number.

Multipart messages are reassembled per sequence id and channel; an incomplete one is
dropped after ``multipart_timeout_s`` (node clock).

Reports go out as CDR bytes serialised by rosbags through `cdr.FastPublisher` (checked
against the middleware's serializer at start-up; ``fast_publish:=false`` or a failed check
publishes ordinary messages): at thousands of sentences per second, building and
converting rclpy messages would cost as much as decoding.

Run: ``ros2 run avalon_drivers ais_driver --ros-args -p port:=/dev/ttyUSB2 -p baudrate:=38400``.
"""

from __future__ import annotations

from typing import Any

from avalon_common.ros.node import spin_node
from avalon_common.ros.qos import EVENTS, SENSOR
from avalon_msgs.msg import AisReport as AisReportMsg

from ..core.ais import DEFAULT_MULTIPART_TIMEOUT_S, AisCounters, AisParser, AisReport
from .base import LineDriverNode
from .cdr import FastPublisher
from .convert import AIS_REPORT_FIELDS, ais_values, stamp_parts

#: Reports rosbags must serialise like the middleware (same values read back) before it is used.
_PROBES = (
    AisReport(
        mmsi=244123456,
        msg_type=1,
        own_ship=False,
        channel="A",
        lat_deg=52.1,
        lon_deg=4.25,
        sog_mps=5.5,
        cog_rad=1.25,
        rot_rad_s=-0.01,
        nav_status=0,
        position_accuracy=True,
    ),
    AisReport(
        mmsi=9,
        msg_type=24,
        own_ship=True,
        channel="B",
        name="ÅSA VIKING",
        callsign="PD1234",
        ship_type=37,
        dim_to_bow_m=7.0,
        dim_to_stern_m=3.0,
        dim_to_port_m=1.5,
        dim_to_starboard_m=2.0,
        length_m=10.0,
        beam_m=3.5,
        part=1,
    ),
)


class AisDriver(LineDriverNode):
    """AIS receiver driver (see module docstring)."""

    def __init__(self) -> None:
        counters = AisCounters()
        super().__init__("ais_driver", "/dev/ttyUSB2", 38400, counters=counters)
        timeout_s = self.declare(
            "multipart_timeout_s",
            DEFAULT_MULTIPART_TIMEOUT_S,
            "drop an incomplete multipart message after this long, s",
            (0.1, 60.0),
        )
        fast = self.declare(
            "fast_publish",
            True,
            "publish reports as CDR serialised by rosbags (verified at start-up) instead "
            "of building rclpy messages",
            read_only="the publishing path is chosen and checked at start-up",
        )
        self.parser = AisParser(counters, timeout_s=timeout_s)
        self.on_parameters(self._apply, ["multipart_timeout_s"])
        probes = [ais_values(r, 1_700_000_000, 123_456_789) for r in _PROBES]
        probes.append(ais_values(_PROBES[0], 0, 0, ""))
        # reports are events: reliable whatever publisher_qos says about sample streams
        events = EVENTS if self.sensor_qos is SENSOR else self.sensor_qos
        self.report_pub = FastPublisher(
            self, AisReportMsg, "ais/report", events, AIS_REPORT_FIELDS, probes, enabled=fast
        )
        self.own_pub = FastPublisher(
            self, AisReportMsg, "ais/own_ship", events, AIS_REPORT_FIELDS, probes, enabled=fast
        )
        if fast and not self.report_pub.fast:
            self.get_logger().warning(f"fast publishing off: {self.report_pub.reason}")
        self.published = {"report": 0, "own_ship": 0}
        self.start()

    def _apply(self, changed: dict[str, Any]) -> None:
        if "multipart_timeout_s" in changed:
            self.parser.timeout_s = float(changed["multipart_timeout_s"])

    def handle_sentence(self, sentence: bytes, t_s: float) -> int:
        """Decode one sentence and publish a completed report, if any."""
        reports = self.parser.parse(sentence, t_s)
        if not reports:
            return 0
        sec, nanosec = stamp_parts(t_s)
        for report in reports:
            values = ais_values(report, sec, nanosec)
            if report.own_ship:
                self.own_pub.publish(values)
                self.published["own_ship"] += 1
            else:
                self.report_pub.publish(values)
                self.published["report"] += 1
        return len(reports)

    def extra_diagnostics(self) -> dict[str, int | bool]:
        """Messages published per topic, pending multipart groups, publishing path."""
        return {
            "published_report": self.published["report"],
            "published_own_ship": self.published["own_ship"],
            "pending_multipart": self.parser.pending_groups,
            "fast_publish": self.report_pub.fast,
        }


def main(args: list[str] | None = None) -> None:
    """Console script entry point."""
    raise SystemExit(spin_node(AisDriver, args))


if __name__ == "__main__":
    main()
