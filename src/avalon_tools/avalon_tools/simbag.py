"""Write simulator records into a rosbag2 bag exactly as the simulator node publishes them.

The messages are built by the simulator node's own conversions (``avalon_sim.nodes.convert``)
and serialized by rclpy, then written by the project's bag writer, so a bag made from a
batch run reads through the same path as one recorded from the running stack. Topics:
``/imu/data``, ``/gps/fix``, ``/gps/vel``, ``/wind/apparent``, ``/actuators/state`` and
``/control/actuators`` (the command the servos follow).
"""

from __future__ import annotations

import os
from collections.abc import Iterable

from avalon_common.core.typestore import TypeRegistry, class_type_name
from avalon_sim.core.samples import ActuatorStateSample, GpsFix, GpsVel, ImuSample, SensorEvent, WindSample
from avalon_sim.core.sensors import SensorsConfig

from .core.bagio import BagWriter


def write_sim_bag(
    path: str | os.PathLike[str], records: Iterable[SensorEvent], sensors: SensorsConfig | None = None
) -> int:
    """Write ``records`` (sim time stamps, s) to a new bag at ``path``; returns the number of
    messages. ``sensors`` gives the covariances the IMU and GPS messages carry."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu, NavSatFix

    from avalon_msgs.msg import ActuatorCommand as ActuatorCommandMsg
    from avalon_msgs.msg import ActuatorState, Wind
    from avalon_sim.nodes import convert

    cfg = sensors if sensors is not None else SensorsConfig()
    reg = TypeRegistry()
    w = BagWriter(path)
    ids = {
        name: w.add_topic(name, reg.definition(class_type_name(cls), cls=cls))
        for name, cls in (
            ("/imu/data", Imu),
            ("/gps/fix", NavSatFix),
            ("/gps/vel", TwistStamped),
            ("/wind/apparent", Wind),
            ("/actuators/state", ActuatorState),
            ("/control/actuators", ActuatorCommandMsg),
        )
    }
    n = 0
    try:
        for r in records:
            ns = int(round(r.stamp * 1e9))
            if isinstance(r, ImuSample):
                w.write(ids["/imu/data"], ns, serialize_message(convert.imu(r, cfg)))
            elif isinstance(r, GpsFix):
                w.write(ids["/gps/fix"], ns, serialize_message(convert.gps_fix(r, cfg)))
            elif isinstance(r, GpsVel):
                w.write(ids["/gps/vel"], ns, serialize_message(convert.gps_vel(r)))
            elif isinstance(r, WindSample):
                w.write(ids["/wind/apparent"], ns, serialize_message(convert.wind(r)))
            elif isinstance(r, ActuatorStateSample):
                w.write(ids["/actuators/state"], ns, serialize_message(convert.actuator_state(r)))
                cmd = ActuatorCommandMsg()
                cmd.header.stamp = convert.conv.to_stamp(r.stamp)
                cmd.rudder_left, cmd.rudder_right, cmd.sail = (
                    r.cmd_rudder_left,
                    r.cmd_rudder_right,
                    r.cmd_sail,
                )
                w.write(ids["/control/actuators"], ns, serialize_message(cmd))
                n += 1
            else:
                continue
            n += 1
    finally:
        w.close()
    return n
