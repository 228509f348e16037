"""imu_driver: VectorNav ASCII ($VNYMR, $VNQMR) or NMEA attitude (HDT/THS + ROT + XDR).

Publishes ``imu/data`` (sensor_msgs/Imu, ENU orientation, FLU rates and accelerations,
SENSOR QoS) with diagonal covariances from parameters, and ``diagnostics``.
Quantities a sentence does not carry follow the sensor_msgs/Imu rules (covariance[0] = -1
for rates/accelerations not provided; roll/pitch unknown get a huge variance).

Run: ``ros2 run avalon_drivers imu_driver --ros-args -p port:=/dev/ttyUSB1 -p baudrate:=115200``.
"""

from __future__ import annotations

from typing import Any

from sensor_msgs.msg import Imu

from avalon_common.ros.conversions import to_stamp
from avalon_common.ros.node import spin_node

from ..core.imu import DEFAULT_MAX_AGE_S, ImuParser
from .base import LineDriverNode
from .convert import imu_sample_to_msg


class ImuDriver(LineDriverNode):
    """VectorNav / NMEA attitude driver (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("imu_driver", "/dev/ttyUSB1", 115200, vectornav=True)
        self.orientation_var = self.declare(
            "orientation_variance", 0.0003, "orientation variance per axis, rad^2", (0.0, 10.0)
        )
        self.gyro_var = self.declare("gyro_variance", 1.0e-5, "angular rate variance, (rad/s)^2", (0.0, 10.0))
        self.accel_var = self.declare(
            "accel_variance", 0.01, "acceleration variance, (m/s^2)^2", (0.0, 100.0)
        )
        max_age = self.declare(
            "nmea_max_age_s",
            DEFAULT_MAX_AGE_S,
            "NMEA attitude: pitch/roll/ROT older than this are unknown, s",
            (0.0, 60.0),
        )
        magnetic = self.declare(
            "accept_magnetic", False, "NMEA attitude: also use magnetic headings (HDM, HDG without variation)"
        )
        self.frame_id = self.declare("frame_id", "base_link", "frame_id of imu/data")
        self.parser = ImuParser(self.counters, max_age_s=max_age, accept_magnetic=magnetic)
        self.on_parameters(
            self._apply,
            [
                "orientation_variance",
                "gyro_variance",
                "accel_variance",
                "nmea_max_age_s",
                "accept_magnetic",
                "frame_id",
            ],
        )
        self.pub = self.create_publisher(Imu, "imu/data", self.sensor_qos)
        self.published = 0
        self.start()

    def _apply(self, changed: dict[str, Any]) -> None:
        # read by the decoder thread per sentence; one attribute each, replaced whole
        self.orientation_var = float(changed.get("orientation_variance", self.orientation_var))
        self.gyro_var = float(changed.get("gyro_variance", self.gyro_var))
        self.accel_var = float(changed.get("accel_variance", self.accel_var))
        self.frame_id = str(changed.get("frame_id", self.frame_id))
        if "nmea_max_age_s" in changed:
            self.parser.nmea.max_age_s = float(changed["nmea_max_age_s"])
        if "accept_magnetic" in changed:
            self.parser.nmea.accept_magnetic = bool(changed["accept_magnetic"])

    def handle_sentence(self, sentence: bytes, t_s: float) -> int:
        """Decode one sentence and publish its samples."""
        samples = self.parser.parse(sentence, t_s)
        stamp = to_stamp(t_s)
        for sample in samples:
            self.pub.publish(
                imu_sample_to_msg(
                    sample, stamp, self.orientation_var, self.gyro_var, self.accel_var, self.frame_id
                )
            )
        self.published += len(samples)
        return len(samples)

    def extra_diagnostics(self) -> dict[str, int]:
        """Messages published."""
        return {"published_imu": self.published}


def main(args: list[str] | None = None) -> None:
    """Console script entry point."""
    raise SystemExit(spin_node(ImuDriver, args))


if __name__ == "__main__":
    main()
