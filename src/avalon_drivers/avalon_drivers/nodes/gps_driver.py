"""gps_driver: NMEA 0183 GPS / wind / heading / log over any pyserial URL or a replay file.

Publishes (all SENSOR QoS, stamped with the node clock at reception):
- ``gps/fix`` sensor_msgs/NavSatFix from GGA, GLL, GNS, RMC (one per epoch: a second
  sentence with the same UTC time as the last published fix is skipped when
  ``one_fix_per_epoch``);
- ``gps/vel`` geometry_msgs/TwistStamped (ENU, over ground) from VTG and RMC;
- ``wind/apparent`` avalon_msgs/Wind from every valid MWV with reference R (apparent wind);
- ``wind/true`` avalon_msgs/Wind, reference TRUE, from MWV with reference T: the instrument's
  own true wind (still bow-relative);
- ``gps/heading`` sensor_msgs/Imu, heading only (HDT, HDG, THS), when present;
- ``gps/water_speed`` geometry_msgs/TwistStamped, body frame, linear.x = speed through
  water (VHW);
- ``diagnostics``: port state, reconnects and the framer/parser counters.

Run: ``ros2 run avalon_drivers gps_driver --ros-args -p port:=socket://localhost:10110``.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros.conversions import cog_sog_to_twist, to_stamp
from avalon_common.ros.node import spin_node
from avalon_msgs.msg import Wind as WindMsg

from ..core.nmea import Fix, Heading, NmeaParser, Velocity, WaterSpeed, Wind
from .base import LineDriverNode
from .convert import fix_to_navsatfix, heading_to_imu, water_speed_to_twist, wind_to_msg


class GpsDriver(LineDriverNode):
    """NMEA GPS + wind + heading driver (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("gps_driver", "/dev/ttyUSB0", 4800)
        self.uere_m = self.declare(
            "uere_m", 3.0, "user equivalent range error, m: horizontal sigma = HDOP * uere_m", (0.01, 100.0)
        )
        self.heading_var = self.declare("heading_variance", 0.0003, "heading variance, rad^2", (0.0, 10.0))
        self.one_fix_per_epoch = self.declare(
            "one_fix_per_epoch", True, "skip a fix with the same UTC time as the last one"
        )
        self.frame_id = self.declare("frame_id", "gps", "frame_id of gps/fix")
        self.on_parameters(self._apply, ["uere_m", "heading_variance", "one_fix_per_epoch", "frame_id"])
        self.parser = NmeaParser(self.counters)
        self.fix_pub = self.create_publisher(NavSatFix, "gps/fix", self.sensor_qos)
        self.vel_pub = self.create_publisher(TwistStamped, "gps/vel", self.sensor_qos)
        self.wind_pub = self.create_publisher(WindMsg, "wind/apparent", self.sensor_qos)
        self.true_wind_pub = self.create_publisher(WindMsg, "wind/true", self.sensor_qos)
        self.heading_pub = self.create_publisher(Imu, "gps/heading", self.sensor_qos)
        self.water_pub = self.create_publisher(TwistStamped, "gps/water_speed", self.sensor_qos)
        self._last_fix_time = math.nan
        self.published = {
            "fix": 0,
            "vel": 0,
            "wind": 0,
            "wind_true": 0,
            "heading": 0,
            "water_speed": 0,
            "fix_skipped_same_epoch": 0,
        }
        self.start()

    def _apply(self, changed: dict[str, Any]) -> None:
        # read by the decoder thread per sentence; one attribute each, replaced whole
        self.uere_m = float(changed.get("uere_m", self.uere_m))
        self.heading_var = float(changed.get("heading_variance", self.heading_var))
        self.one_fix_per_epoch = bool(changed.get("one_fix_per_epoch", self.one_fix_per_epoch))
        self.frame_id = str(changed.get("frame_id", self.frame_id))

    def handle_sentence(self, sentence: bytes, t_s: float) -> int:
        """Decode one sentence and publish its samples."""
        count = 0
        stamp = to_stamp(t_s)
        for sample in self.parser.parse(sentence):
            if isinstance(sample, Fix):
                if (
                    self.one_fix_per_epoch
                    and not math.isnan(sample.time_utc_s)
                    and sample.time_utc_s == self._last_fix_time
                ):
                    self.published["fix_skipped_same_epoch"] += 1
                    continue
                self._last_fix_time = sample.time_utc_s
                self.fix_pub.publish(fix_to_navsatfix(sample, stamp, self.uere_m, self.frame_id))
                self.published["fix"] += 1
            elif isinstance(sample, Velocity):
                self.vel_pub.publish(cog_sog_to_twist(sample.cog_rad, sample.sog_mps, stamp))
                self.published["vel"] += 1
            elif isinstance(sample, Wind) and sample.reference == "T":
                self.true_wind_pub.publish(wind_to_msg(sample, stamp))
                self.published["wind_true"] += 1
            elif isinstance(sample, Wind):
                self.wind_pub.publish(wind_to_msg(sample, stamp))
                self.published["wind"] += 1
            elif isinstance(sample, Heading):
                if sample.reference != "T":
                    continue  # magnetic only: no variation known, not a true heading
                self.heading_pub.publish(heading_to_imu(sample.heading_rad, stamp, self.heading_var))
                self.published["heading"] += 1
            elif isinstance(sample, WaterSpeed):
                self.water_pub.publish(water_speed_to_twist(sample, stamp))
                self.published["water_speed"] += 1
            else:
                continue
            count += 1
        return count

    def extra_diagnostics(self) -> dict[str, int]:
        """Messages published per topic."""
        return {f"published_{k}": v for k, v in self.published.items()}


def main(args: list[str] | None = None) -> None:
    """Console script entry point."""
    raise SystemExit(spin_node(GpsDriver, args))


if __name__ == "__main__":
    main()
