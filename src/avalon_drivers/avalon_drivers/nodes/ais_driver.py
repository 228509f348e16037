"""ais_driver: !AIVDM / !AIVDO over any pyserial URL or a replay file (pyais).

Publishes (SENSOR QoS):
- ``ais/report`` avalon_msgs/AisReport for every type 1/2/3/5/18/19/24 message of other
  vessels (!AIVDM);
- ``ais/own_ship`` avalon_msgs/AisReport for our own transponder (!AIVDO), kept apart so
  it is never taken for a contact;
- ``diagnostics``: port state and counters, including other message types by number.

Multipart messages are reassembled per sequence id and channel; an incomplete one is
dropped after ``multipart_timeout_s`` (node clock).

Run: ``ros2 run avalon_drivers ais_driver --ros-args -p port:=/dev/ttyUSB2 -p baudrate:=38400``.
"""
from __future__ import annotations

from avalon_common.ros.conversions import to_stamp
from avalon_common.ros.node import spin_node
from avalon_msgs.msg import AisReport as AisReportMsg

from ..core.ais import AisCounters, AisParser
from .base import LineDriverNode
from .convert import ais_to_msg


class AisDriver(LineDriverNode):
    """AIS receiver driver (see module docstring)."""

    def __init__(self) -> None:
        counters = AisCounters()
        super().__init__("ais_driver", "/dev/ttyUSB2", 38400, counters=counters)
        timeout_s = self.declare("multipart_timeout_s", 2.0,
                                 "drop an incomplete multipart message after this long, s", (0.1, 60.0))
        self.parser = AisParser(counters, timeout_s=timeout_s)
        self.report_pub = self.create_publisher(AisReportMsg, "ais/report", self.sensor_qos)
        self.own_pub = self.create_publisher(AisReportMsg, "ais/own_ship", self.sensor_qos)
        self.published = {"report": 0, "own_ship": 0}
        self.start()

    def handle_sentence(self, sentence: bytes, t_s: float) -> int:
        """Decode one sentence and publish a completed report, if any."""
        reports = self.parser.parse(sentence, t_s)
        stamp = to_stamp(t_s)
        for report in reports:
            if report.own_ship:
                self.own_pub.publish(ais_to_msg(report, stamp))
                self.published["own_ship"] += 1
            else:
                self.report_pub.publish(ais_to_msg(report, stamp))
                self.published["report"] += 1
        return len(reports)

    def extra_diagnostics(self) -> dict[str, int]:
        """Messages published per topic and pending multipart groups."""
        return {"published_report": self.published["report"],
                "published_own_ship": self.published["own_ship"],
                "pending_multipart": self.parser.pending_groups}


def main(args: list[str] | None = None) -> None:
    """Console script entry point."""
    raise SystemExit(spin_node(AisDriver, args))


if __name__ == "__main__":
    main()
