"""Parameter descriptors and the heartbeat helper, in-process with a private domain."""
import os
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from avalon_common.ros.node import AvalonNode
from avalon_common.ros.qos import COMMAND
from avalon_msgs.msg import Heartbeat


@pytest.fixture
def ros():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def spin_until(executor, cond, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return cond()


def test_declare_range_enforced_and_live_update(ros):
    node = AvalonNode("param_test", context=ros)
    seen = {}
    node.on_parameters(seen.update)
    assert node.declare("gain", 1.5, "a gain", (0.0, 10.0)) == 1.5
    desc = node.describe_parameter("gain")
    assert desc.description == "a gain"
    assert desc.floating_point_range[0].to_value == 10.0
    ok = node.set_parameters([Parameter("gain", value=3.0)])[0]
    assert ok.successful and seen == {"gain": 3.0}
    bad = node.set_parameters([Parameter("gain", value=11.0)])[0]
    assert not bad.successful
    assert node.get_parameter("gain").value == 3.0
    node.destroy_node()


def test_heartbeat_2hz_with_sequence(ros):
    node = AvalonNode("hb_test", context=ros)
    listener = rclpy.create_node("hb_listener", context=ros)
    got = []
    listener.create_subscription(Heartbeat, "heartbeat", got.append, COMMAND)
    ex = SingleThreadedExecutor(context=ros)
    ex.add_node(node)
    ex.add_node(listener)
    assert spin_until(ex, lambda: len(got) >= 3, timeout_s=5.0)
    assert [m.sequence for m in got[:3]] == [got[0].sequence, got[0].sequence + 1, got[0].sequence + 2]
    assert got[0].node_name == "/hb_test" and got[0].pid == os.getpid()
    ex.shutdown()
    node.destroy_node()
    listener.destroy_node()


def test_periodic_tick_follows_clock_grid_under_sim_time(ros):
    from rosgraph_msgs.msg import Clock as ClockMsg

    from avalon_common.ros import conversions as conv
    from avalon_common.ros.node import PeriodicTick, make_executor
    from avalon_common.ros.qos import CLOCK

    node = AvalonNode("tick_test", context=ros, parameter_overrides=[Parameter("use_sim_time", value=True)])
    src = rclpy.create_node("clock_src", context=ros)
    ticks = []
    tick = PeriodicTick(node, 2.0, ticks.append)
    assert tick.on_sim_clock
    pub = src.create_publisher(ClockMsg, "/clock", CLOCK)
    ex = make_executor(context=ros)
    ex.add_node(node)
    ex.add_node(src)
    assert spin_until(ex, lambda: pub.get_subscription_count() > 0)
    for k in range(0, 21):               # 0 .. 2.0 s in 0.1 s steps
        pub.publish(ClockMsg(clock=conv.to_stamp(0.1 * k)))
        spin_until(ex, lambda: False, 0.01)
    assert spin_until(ex, lambda: len(ticks) >= 5)
    assert ticks == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
    tick.set_rate(1.0)
    pub.publish(ClockMsg(clock=conv.to_stamp(3.05)))
    assert spin_until(ex, lambda: len(ticks) >= 6)
    assert ticks[-1] == pytest.approx(3.0)
    ex.shutdown()
    node.destroy_node()
    src.destroy_node()
