"""Parameter descriptors and the heartbeat, in-process with a private domain."""

import os

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from avalon_common.ros.node import AvalonNode
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE
from avalon_msgs.msg import Heartbeat
from rosutil import spin_until


def test_declare_range_enforced_and_live_update(ros):
    node = AvalonNode("param_test", context=ros)
    seen = {}
    node.on_parameters(seen.update, ["gain"])
    assert node.declare("gain", 1.5, "a gain", (0.0, 10.0)) == 1.5
    desc = node.describe_parameter("gain")
    assert desc.description == "a gain"
    assert desc.floating_point_range[0].to_value == 10.0
    ok = node.set_parameters([Parameter("gain", value=3.0)])[0]
    assert ok.successful and seen == {"gain": 3.0}
    bad = node.set_parameters([Parameter("gain", value=11.0)])[0]
    assert not bad.successful
    assert node.get_parameter("gain").value == 3.0
    as_int = node.set_parameters([Parameter("gain", value=4)])[0]  # `param set /n gain 4`
    assert as_int.successful and node.get_parameter("gain").value == 4.0 and seen == {"gain": 4.0}
    node.destroy_node()


def test_read_only_and_unhandled_parameters_are_refused_with_the_reason(ros):
    node = AvalonNode("refusal_test", context=ros)
    node.declare("port", "/dev/ttyUSB0", "serial port", read_only="the port is opened at start-up")
    node.declare("orphan", 1.0, "a value nothing applies")
    desc = node.describe_parameter("port")
    assert desc.read_only and desc.description == "serial port (read-only: the port is opened at start-up)"
    assert node.unhandled_parameters() == ["orphan"]
    port = node.set_parameters([Parameter("port", value="/dev/ttyUSB1")])[0]
    assert not port.successful
    assert port.reason == "parameter port is read-only: the port is opened at start-up"
    orphan = node.set_parameters([Parameter("orphan", value=2.0)])[0]
    assert not orphan.successful and "no run-time handler" in orphan.reason
    sim_time = node.set_parameters([Parameter("use_sim_time", value=True)])[0]
    assert not sim_time.successful and "read-only" in sim_time.reason
    assert node.get_parameter("port").value == "/dev/ttyUSB0" and node.get_parameter("orphan").value == 1.0

    def refuse(changed):
        raise ValueError(f"orphan {changed['orphan']} does not fit")

    node.on_parameters(refuse, ["orphan"])
    assert node.unhandled_parameters() == []
    refused = node.set_parameters([Parameter("orphan", value=2.0)])[0]
    assert not refused.successful and refused.reason == "orphan 2.0 does not fit"
    node.destroy_node()


def test_an_integer_override_of_a_float_parameter_is_taken_as_a_float(ros):
    node = AvalonNode(
        "override_test",
        context=ros,
        parameter_overrides=[Parameter("gain", value=3), Parameter("words", value=["a"])],
    )
    assert node.declare("gain", 1.5, "a gain", (0.0, 10.0)) == 3.0
    desc = node.describe_parameter("gain")
    assert desc.type == Parameter.Type.DOUBLE.value and not desc.dynamic_typing
    assert desc.floating_point_range[0].to_value == 10.0
    assert node.get_parameter("gain").type_ == Parameter.Type.DOUBLE
    with pytest.raises(ValueError, match="out of range|gain"):
        AvalonNode("override_test2", context=ros, parameter_overrides=[Parameter("gain", value=30)]).declare(
            "gain", 1.5, "a gain", (0.0, 10.0)
        )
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
    for k in range(0, 21):  # 0 .. 2.0 s in 0.1 s steps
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


def test_lockstep_inputs_hold_a_producers_message_until_the_barrier_passes_it(ros):
    """A periodic node with lockstep_inputs: a message stamped t_k that arrives before the
    node's tick at t_k is not seen by that tick; the tick at t_k waits for the t_k-1 one."""
    from rosgraph_msgs.msg import Clock as ClockMsg

    from avalon_common.ros import conversions as conv
    from avalon_common.ros.node import PeriodicTick, declare_lockstep_inputs, make_executor
    from avalon_common.ros.qos import CLOCK

    node = AvalonNode(
        "gate_test",
        context=ros,
        parameter_overrides=[
            Parameter("use_sim_time", value=True),
            Parameter("lockstep_inputs", value=["heartbeat_in"]),
        ],
    )
    inputs = declare_lockstep_inputs(node)
    assert inputs.active
    seen: list[float] = []
    ticks: list[tuple[float, float]] = []
    node.create_subscription(
        Heartbeat,
        "heartbeat_in",
        inputs.wrap("heartbeat_in", lambda m: seen.append(conv.from_stamp(m.header.stamp))),
        COMMAND,
    )
    PeriodicTick(node, 10.0, lambda t: ticks.append((t, seen[-1] if seen else -1.0)), inputs)
    src = rclpy.create_node("gate_src", context=ros)
    clock = src.create_publisher(ClockMsg, "/clock", CLOCK)
    data = src.create_publisher(Heartbeat, "heartbeat_in", COMMAND_DURABLE)
    ex = make_executor(context=ros)
    ex.add_node(node)
    ex.add_node(src)
    assert spin_until(ex, lambda: clock.get_subscription_count() >= 2 and data.get_subscription_count() > 0)

    def beat(t):
        msg = Heartbeat()
        msg.header.stamp = conv.to_stamp(t)
        data.publish(msg)

    clock.publish(ClockMsg(clock=conv.to_stamp(0.0)))
    assert spin_until(ex, lambda: len(ticks) == 1)
    beat(0.1)  # the producer's answer for t = 0.1 ...
    spin_until(ex, lambda: False, 0.1)
    clock.publish(ClockMsg(clock=conv.to_stamp(0.1)))
    assert spin_until(ex, lambda: len(ticks) == 2)
    assert ticks[1] == (pytest.approx(0.1), -1.0)  # ... is not for the tick at 0.1
    clock.publish(ClockMsg(clock=conv.to_stamp(0.2)))  # tick 0.2 needs the 0.1 answer: here
    assert spin_until(ex, lambda: len(ticks) == 3)
    assert ticks[2] == (pytest.approx(0.2), pytest.approx(0.1))
    clock.publish(ClockMsg(clock=conv.to_stamp(0.3)))  # the 0.2 answer comes late
    spin_until(ex, lambda: False, 0.1)
    assert len(ticks) == 3  # the tick waits for it
    beat(0.2)
    assert spin_until(ex, lambda: len(ticks) == 4)
    assert ticks[3] == (pytest.approx(0.3), pytest.approx(0.2)) and inputs.timeouts == 0
    clock.publish(ClockMsg(clock=conv.to_stamp(0.4)))  # never answered: runs after the timeout
    assert spin_until(ex, lambda: len(ticks) == 5, 3.0)
    assert inputs.timeouts == 1
    ex.shutdown()
    node.destroy_node()
    src.destroy_node()


def test_lockstep_inputs_off_by_default_and_bad_entries_rejected(ros):
    from avalon_common.ros.node import declare_lockstep_inputs

    node = AvalonNode("gate_off", context=ros)
    inputs = declare_lockstep_inputs(node)
    handler = print
    assert not inputs.active and inputs.wrap("x", handler) is handler
    ran = []
    inputs.run_when_ready(1.0, ran.append)
    assert ran == [1.0]
    node.destroy_node()
    bad = AvalonNode(
        "gate_bad",
        context=ros,
        parameter_overrides=[Parameter("lockstep_inputs", value=["nav/heading_cmd@fast"])],
    )
    with pytest.raises(ValueError, match="parameter lockstep_inputs: .*period"):
        declare_lockstep_inputs(bad)
    bad.destroy_node()


def test_gated_input_sent_before_the_subscription_matched_still_arrives(ros):
    """The producer answered before this node's subscription had matched (start-up): the
    durable QoS of gated inputs delivers it anyway, so the tick does not wait in vain."""
    from avalon_common.ros import conversions as conv
    from avalon_common.ros.node import declare_lockstep_inputs, make_executor

    src = rclpy.create_node("late_src", context=ros)
    data = src.create_publisher(Heartbeat, "late_in", COMMAND_DURABLE)
    for t in (0.0, 0.2):
        msg = Heartbeat()
        msg.header.stamp = conv.to_stamp(t)
        data.publish(msg)
    node = AvalonNode(
        "late_gate",
        context=ros,
        parameter_overrides=[
            Parameter("use_sim_time", value=True),
            Parameter("lockstep_inputs", value=["late_in@0.2"]),
        ],
    )
    inputs = declare_lockstep_inputs(node)
    seen: list[float] = []
    node.create_subscription(
        Heartbeat,
        "late_in",
        inputs.wrap("late_in", lambda m: seen.append(conv.from_stamp(m.header.stamp))),
        inputs.qos("late_in", COMMAND),
    )
    ex = make_executor(context=ros)
    ex.add_node(node)
    ex.add_node(src)
    assert spin_until(ex, lambda: not inputs.gate.missing(0.3))
    inputs.run_when_ready(0.4, lambda t: None)  # barrier: no /clock yet -> nothing released
    assert seen == []
    assert [s for _, s, _ in inputs.gate.release(0.3)] == [0.0, 0.2]
    ex.shutdown()
    node.destroy_node()
    src.destroy_node()
