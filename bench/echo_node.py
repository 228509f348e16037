"""The null controller of ``control.latency_floor_p99_ms``: subscribes to what the sailor
subscribes to (same QoS, same executor) and answers each ``imu/data`` sample at once with
an ``control/actuators`` message carrying its stamp. What the sailor adds on top of this is
its own work. Run by bench/control_bench.py as ``python -m bench.echo_node``."""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu

from avalon_common.ros.node import make_executor
from avalon_common.ros.qos import COMMAND, SENSOR
from avalon_msgs.msg import ActuatorCommand, HeadingCommand, Wind


def main() -> None:
    rclpy.init()
    node = rclpy.create_node(
        "sailor", parameter_overrides=[rclpy.parameter.Parameter("use_sim_time", value=True)]
    )
    pub = node.create_publisher(ActuatorCommand, "control/actuators", COMMAND)

    def on_imu(msg: Imu) -> None:
        out = ActuatorCommand()
        out.header.stamp = msg.header.stamp
        pub.publish(out)

    node.create_subscription(Imu, "imu/data", on_imu, SENSOR)
    node.create_subscription(Wind, "wind/apparent", lambda _m: None, SENSOR)
    node.create_subscription(TwistStamped, "gps/vel", lambda _m: None, SENSOR)
    node.create_subscription(HeadingCommand, "nav/heading_cmd", lambda _m: None, COMMAND)
    ex = make_executor()
    ex.add_node(node)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
