"""Every AvalonNode's diagnostics: ``/diagnostics`` named ``<node>: <task>``, and a WARN naming
the topic and both publishers when an input has a second publisher."""

from __future__ import annotations

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Imu

from avalon_common.ros.node import AvalonNode
from avalon_common.ros.qos import COMMAND, SENSOR
from rosutil import spin_until


def test_a_second_publisher_of_an_input_is_a_warning_naming_both(ros) -> None:
    node = AvalonNode("diag_consumer", namespace="/diagns", context=ros)
    node.create_subscription(Imu, "imu/data", lambda _m: None, SENSOR)
    node.create_subscription(Imu, "heartbeat_like", lambda _m: None, SENSOR)
    node.diagnostics.many_publisher_topics.add("heartbeat_like")
    first = rclpy.create_node("imu_source", namespace="/diagns", context=ros)
    first.create_publisher(Imu, "imu/data", SENSOR)
    for i in range(2):
        other = rclpy.create_node(f"other_{i}", namespace="/diagns", context=ros)
        other.create_publisher(Imu, "heartbeat_like", SENSOR)
    listener = rclpy.create_node("diag_listener", context=ros)
    got: list[DiagnosticStatus] = []

    def on_diag(msg: DiagnosticArray) -> None:
        got.extend(s for s in msg.status if s.name == "diag_consumer: inputs")

    listener.create_subscription(DiagnosticArray, "/diagnostics", on_diag, COMMAND)
    ex = SingleThreadedExecutor(context=ros)
    for n in (node, listener):
        ex.add_node(n)

    assert spin_until(ex, lambda: any(s.values for s in got), 10.0)
    one = got[-1]
    assert one.level == DiagnosticStatus.OK, one.message
    assert {kv.key: kv.value for kv in one.values}["/diagns/imu/data"] == "/diagns/imu_source"
    assert one.hardware_id  # the host when the node has no device

    fake = rclpy.create_node("fake_imu", context=ros)
    fake.create_publisher(Imu, "/diagns/imu/data", SENSOR)
    assert spin_until(ex, lambda: got[-1].level == DiagnosticStatus.WARN, 10.0)
    assert got[-1].message == "/diagns/imu/data from 2 publishers: /diagns/imu_source, /fake_imu"
    ex.shutdown()
