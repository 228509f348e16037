"""sailor node: steers from imu/wind/gps/heading_cmd, publishes control/actuators and
control/status, and applies parameter changes made through the parameter services at once
(or rejects them with a reason)."""

from __future__ import annotations

import math
import time

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import Imu

from avalon_common.core.frames import Attitude
from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import COMMAND, SENSOR
from avalon_msgs.msg import (
    ActuatorCommand,
    ActuatorState,
    ControllerStatus,
    HeadingCommand,
    HealthStatus,
    Wind,
)
from rosutil import ROOT, Processes, ros_node, spin_until


@pytest.fixture
def sailor_process(tmp_path):
    procs = Processes()
    log = tmp_path / "sailor.log"
    try:
        procs.start(
            [
                str(ROOT / "scripts" / "avalon"),
                "run",
                "avalon_control",
                "sailor",
                "--ros-args",
                "--params-file",
                str(ROOT / "src" / "avalon_control" / "config" / "sailor.yaml"),
                "-p",
                "rate_hz:=10.0",
            ],
            log=log,
        )
        yield log
    finally:
        procs.close()


def _call(ex, future, timeout_s=10.0):
    assert spin_until(ex, future.done, timeout_s)
    return future.result()


def test_sailor_steers_and_applies_parameters_at_once(sailor_process):
    with ros_node("sailor_test") as (node, ex):
        cmds: list[ActuatorCommand] = []
        stats: list[ControllerStatus] = []
        node.create_subscription(ActuatorCommand, "control/actuators", cmds.append, COMMAND)
        node.create_subscription(ControllerStatus, "control/status", stats.append, COMMAND)
        imu_pub = node.create_publisher(Imu, "imu/data", SENSOR)
        wind_pub = node.create_publisher(Wind, "wind/apparent", SENSOR)
        vel_pub = node.create_publisher(TwistStamped, "gps/vel", SENSOR)
        hdg_pub = node.create_publisher(HeadingCommand, "nav/heading_cmd", COMMAND)
        health_pub = node.create_publisher(HealthStatus, "health/status", COMMAND)
        health = {"msg": None}
        boat = {"heading": 0.0, "yaw_rate": 0.0}

        def publish():
            stamp = conv.to_stamp(time.time())
            # a boat whose yaw rate follows the sailor's desired yaw rate with a 0.5 s lag
            want = stats[-1].desired_yaw_rate if stats else 0.0
            want = want if math.isfinite(want) else 0.0
            boat["yaw_rate"] += (want - boat["yaw_rate"]) * 0.05 / 0.5
            boat["heading"] = (boat["heading"] + boat["yaw_rate"] * 0.05) % (2 * math.pi)
            imu_pub.publish(
                conv.attitude_to_imu(
                    Attitude(heading=boat["heading"], roll=0.05, yaw_rate=boat["yaw_rate"]), stamp
                )
            )
            w = Wind(reference=Wind.REFERENCE_APPARENT, angle=-1.2, speed=6.0)
            w.header.stamp = stamp
            wind_pub.publish(w)
            vel_pub.publish(conv.cog_sog_to_twist(0.0, 2.5, stamp))
            h = HeadingCommand(heading=math.radians(30.0))
            h.header.stamp = stamp
            hdg_pub.publish(h)
            if health["msg"] is not None:
                health_pub.publish(health["msg"])

        node.create_timer(0.05, publish)  # 20 Hz, like the IMU

        # the fake boat ignores the rudders, so the demand grows into saturation later on; on a
        # loaded machine the first ticks may also come before the speed arrives (no root then)
        def roots() -> list[ControllerStatus]:
            return [x for x in stats if x.solver_case == ControllerStatus.SOLVER_ROOT]

        assert spin_until(ex, lambda: len(stats) >= 5 and bool(roots()), 30.0), (
            [x.solver_case for x in stats],
            sailor_process.read_text(),
        )
        s = stats[-1]
        assert s.rudder_mode == ControllerStatus.RUDDER_MODE_YAW_RATE_CASCADE
        assert all(
            x.solver_evaluations > x.solver_iterations > 0 and abs(x.solver_residual) < 1e-3 for x in roots()
        )
        assert s.desired_yaw_rate > 0.0 and s.desired_torque > 0.0
        assert cmds[-1].rudder_left > 0.0  # turn to starboard towards 30 deg
        assert s.desired_heading == pytest.approx(math.radians(30.0) + s.leeway_correction)
        # the wave filter's low-frequency estimate the loops steered by, for plots
        assert math.isfinite(s.heading_lf) and math.isfinite(s.yaw_rate_lf) and s.wave_frequency > 0.0

        params = AsyncParameterClient(node, "sailor")
        assert params.wait_for_services(10.0)
        # every gain/limit is declared with a description and, for numbers, a range
        desc = _call(
            ex, params.describe_parameters(["rudder_limit_rad", "yaw_rate_pid.kp", "rudder_mode"])
        ).descriptors
        assert all(d.description for d in desc)
        assert desc[0].floating_point_range[0].to_value == pytest.approx(math.pi / 2)

        # a new rudder limit holds from the very next command
        res = _call(ex, params.set_parameters([Parameter("rudder_limit_rad", value=0.02)]))
        assert res.results[0].successful
        t_set = time.time()
        n = len(cmds)
        assert spin_until(ex, lambda: len(cmds) >= n + 3, 10.0)
        after = [c for c in cmds[n:] if conv.from_stamp(c.header.stamp) > t_set]
        assert after and all(abs(c.rudder_left) <= 0.02 + 1e-9 for c in after)

        # out of range (descriptor) and inconsistent (core check) values are rejected
        res = _call(ex, params.set_parameters([Parameter("rudder_limit_rad", value=5.0)]))
        assert not res.results[0].successful
        res = _call(ex, params.set_parameters([Parameter("sail.depower_start_mps", value=79.0)]))
        assert not res.results[0].successful and "depower" in res.results[0].reason
        res = _call(ex, params.set_parameters([Parameter("rudder_mode", value="autopilot")]))
        assert not res.results[0].successful
        got = _call(ex, params.get_parameters(["rudder_limit_rad"])).values[0].double_value
        assert got == pytest.approx(0.02)

        # switching the controller at run time
        res = _call(ex, params.set_parameters([Parameter("rudder_mode", value="heading_pid")]))
        assert res.results[0].successful
        n = len(stats)
        assert spin_until(ex, lambda: len(stats) >= n + 2, 10.0)
        assert stats[-1].rudder_mode == ControllerStatus.RUDDER_MODE_HEADING_PID
        assert stats[-1].solver_case == ControllerStatus.SOLVER_NONE

        # a blocked rudder from health/status is held at its angle and compensated
        _call(
            ex,
            params.set_parameters(
                [Parameter("rudder_mode", value="yaw_rate_cascade"), Parameter("rudder_limit_rad", value=0.5)]
            ),
        )
        hs = HealthStatus(
            rudder_blocked=True, blocked_rudder=HealthStatus.RUDDER_LEFT, blocked_rudder_angle=-0.1
        )
        health["msg"] = hs
        assert spin_until(ex, lambda: stats and stats[-1].blocked_rudder_compensation, 10.0)
        n = len(cmds)
        assert spin_until(ex, lambda: len(cmds) >= n + 2, 10.0)
        assert cmds[-1].rudder_left == pytest.approx(-0.1, abs=0.05)
        assert cmds[-1].rudder_right > cmds[-1].rudder_left


@pytest.mark.parametrize("gc_after_tick", [True, False])
def test_garbage_collection_after_each_tick_and_given_back_on_destroy(gc_after_tick):
    import gc

    import rclpy

    from avalon_control.nodes.sailor import SailorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = SailorNode(
            context=ctx,
            parameter_overrides=[
                Parameter("use_sim_time", value=True),
                Parameter("gc_after_tick", value=gc_after_tick),
            ],
        )
        assert gc.isenabled() is not gc_after_tick
        node._on_heading(HeadingCommand(heading=0.3))
        node._on_actuators(ActuatorState(rudder_left=0.0, rudder_right=0.0, sail=0.5))
        for k in range(1, 4):
            node._on_imu(conv.attitude_to_imu(Attitude(heading=0.0), conv.to_stamp(0.1 * k)))
        assert node.ticks == 3
        assert node.gc.calls == (3 if gc_after_tick else 0)
        node.destroy_node()
        assert gc.isenabled()
    finally:
        gc.enable()
        rclpy.try_shutdown(context=ctx)


@pytest.fixture
def sim_time_sailor():
    """A sailor node in this process on sim time (no /clock: t = 0), lockstep on; its
    callbacks are called directly, so nothing depends on discovery."""
    import rclpy

    from avalon_control.nodes.sailor import SailorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = SailorNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _imu(t: float) -> Imu:
    return conv.attitude_to_imu(Attitude(heading=0.2, yaw_rate=0.01), conv.to_stamp(t))


def test_the_first_lockstep_tick_waits_for_the_servo_feedback(sim_time_sailor):
    """A lockstep simulator's first period whose actuators/state was dropped by a
    subscription still matching: the IMU alone does not step the controller (it would start
    from rudders and sail at 0); the period sent again, feedback first, does, from the
    measured angles. Later ticks do not wait."""
    node = sim_time_sailor
    node._on_imu(_imu(0.0))
    assert node.ticks == 0
    node._on_actuators(ActuatorState(rudder_left=0.05, rudder_right=0.05, sail=1.0))
    node._on_imu(_imu(0.0))
    assert node.ticks == 1
    assert node.sailor.last_command.sail == pytest.approx(1.0, abs=0.1)
    node._on_imu(_imu(0.1))
    assert node.ticks == 2


def test_without_any_servo_feedback_the_timer_steers(sim_time_sailor):
    """No actuators/state at all (a servo driver that never reports): the IMU-triggered first
    tick waits, the timer fallback steps the controller instead, and the IMU triggers the
    ticks after it."""
    node = sim_time_sailor
    node._on_imu(_imu(0.0))
    assert node.ticks == 0
    node._on_timer()
    assert node.ticks == 1
    node._on_imu(_imu(0.1))
    assert node.ticks == 2
