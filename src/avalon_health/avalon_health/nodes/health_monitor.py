"""health_monitor: sensor faults, dead/hung nodes, yaw-rate stability, steering limit
cycle, blocked rudder, fail-safe mode (issue 6). A thin shell around
avalon_health.core.monitor.HealthMonitor.

Subscribes: ``gps/fix`` (NavSatFix), ``gps/vel`` (TwistStamped ENU), ``gps/water_speed``
(TwistStamped, body x = speed through water), ``imu/data`` (Imu), ``wind/apparent``
(avalon_msgs/Wind; only REFERENCE_APPARENT), ``heartbeat`` (avalon_msgs/Heartbeat),
``control/actuators`` (ActuatorCommand), ``actuators/state`` (ActuatorState).
Publishes at ``rate_hz``: ``health/status`` (avalon_msgs/HealthStatus) and ``diagnostics``
(diagnostic_msgs/DiagnosticArray, one status per sensor and node). Calls
``launcher/restart_node`` for a dead or hung node (with back-off; escalates to the safe
mode after ``max_restart_failures``). Every transition is logged.

Times: message header stamps (the sender's clock, sim time under use_sim_time); a zero
stamp falls back to the reception time. Node names are the last component of the
heartbeat's fully qualified name, as the launcher expects.

Run: ``ros2 run avalon_health health_monitor --ros-args -p use_sim_time:=true``.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros.conversions import (
    from_stamp,
    imu_to_attitude,
    navsatfix_to_latlon,
    to_stamp,
    twist_to_cog_sog,
)
from avalon_common.ros.node import AvalonNode, PeriodicTick, declare_lockstep_inputs, spin_node
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, SENSOR
from avalon_msgs.msg import ActuatorCommand, ActuatorState, HealthStatus, Heartbeat, Wind
from avalon_msgs.srv import RestartNode

from ..core.blocked_rudder import BlockedRudderConfig
from ..core.common import HealthError
from ..core.failsafe import FailsafeConfig
from ..core.heartbeats import HeartbeatConfig, RestartRequest
from ..core.limit_cycle import LimitCycleConfig
from ..core.monitor import SENSORS, HealthMonitor, MonitorConfig
from ..core.sensor_checks import GpsCheckConfig, ImuCheckConfig, WindCheckConfig
from ..core.stability import StabilityConfig, YawPredictor, model_yaw_predictor
from .convert import event_text, report_to_diagnostics, report_to_status


class HealthMonitorNode(AvalonNode):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("health_monitor")
        d = self.declare
        rate = d("rate_hz", 10.0, "monitor tick rate, Hz (heartbeat counters count ticks)", (0.5, 100.0))
        sensors = self._string_list("sensors", list(SENSORS), "monitored sensor streams (gps, imu, wind)")
        expected = self._string_list("expected_nodes", [], "nodes reported STALE if never heard")
        critical = self._string_list(
            "critical_nodes", [], "nodes whose loss forces the safe mode; empty = all"
        )
        hb_timeout = d(
            "heartbeat_timeout_s",
            1.0,
            "silence after which a node is not running, s (2 missed 2 Hz beats)",
            (0.1, 60.0),
        )
        hb = HeartbeatConfig.for_timeout(
            hb_timeout,
            1.0 / rate,
            restart_enabled=d("restart_enabled", True, "ask the launcher to restart dead nodes"),
            restart_grace_s=d(
                "restart_grace_s", 5.0, "wait for a heartbeat after a restart request, s", (0.1, 600.0)
            ),
            backoff_initial_s=d(
                "restart_backoff_s", 1.0, "first back-off after a failed restart, s", (0.01, 600.0)
            ),
            backoff_max_s=d("restart_backoff_max_s", 30.0, "largest back-off, s", (0.01, 3600.0)),
            max_failures=d("max_restart_failures", 3, "failures before escalating to ERROR", (1, 1000)),
            stable_s=d(
                "restart_stable_s", 30.0, "alive this long after a restart = recovered, s", (0.0, 3600.0)
            ),
        )
        gps = GpsCheckConfig(
            max_speed_mps=d("gps_max_speed_mps", 5.0, "fastest the boat can move, m/s", (0.1, 100.0)),
            assumed_std_m=d(
                "gps_assumed_std_m", 2.0, "fix 1-sigma when NavSatFix carries no covariance, m", (0.01, 100.0)
            ),
            identical_is_fault=d(
                "gps_identical_is_fault", False, "bitwise repeated fixes are a freeze (receiver always noisy)"
            ),
        )
        imu = ImuCheckConfig(
            max_yaw_rate_rad_s=d("imu_max_yaw_rate_rad_s", 1.0, "fastest yaw, rad/s", (0.01, 20.0)),
            identical_is_fault=d(
                "imu_identical_is_fault",
                True,
                "bitwise repeated IMU samples are a freeze (gyro always noisy)",
            ),
        )
        wind = WindCheckConfig(
            identical_is_fault=d(
                "wind_identical_is_fault",
                False,
                "bitwise repeated wind samples are a freeze (false for real, damped instruments)",
            )
        )
        freeze_window = d("freeze_window_s", 2.0, "freeze window, s", (0.1, 600.0))
        stale_periods = d("stale_periods", 2.5, "stale after this many expected periods", (1.0, 100.0))
        gps, imu, wind = (
            replace(c, freeze_window_s=freeze_window, stale_periods=stale_periods) for c in (gps, imu, wind)
        )
        sdef = StabilityConfig()
        stab_kw = dict(
            threshold_rad_s=d(
                "stability_threshold_rad_s",
                sdef.threshold_rad_s,
                "e_SI threshold, rad/s (nominal 0.6 m sea: max 0.056 over 3 h)",
                (1e-4, 10.0),
            ),
            window_s=d("stability_window_s", sdef.window_s, "e_SI window, s", (0.1, 600.0)),
            statistic=d(
                "stability_statistic",
                sdef.statistic,
                "e_SI over the window: bias = |mean error| (wave yaw averages out), "
                "mean_abs = mean |error| (eq. 28 as printed)",
            ),
            horizon_steps=d(
                "stability_horizon_steps",
                sdef.horizon_steps,
                "eq. 26 chained over this many IMU steps (1 = one step)",
                (1, 1000),
            ),
        )
        ldef = LimitCycleConfig()
        cycle_kw = dict(
            enabled=d(
                "limit_cycle_enabled",
                ldef.enabled,
                "flag a steering limit cycle (rudder feeding a yaw oscillation) as unstable",
            ),
            window_s=d(
                "limit_cycle_window_s",
                ldef.window_s,
                "limit-cycle window, s (holds min_half_cycles of the slowest cycle)",
                (1.0, 600.0),
            ),
            rudder_amplitude_rad=d(
                "limit_cycle_rudder_amplitude_rad",
                ldef.rudder_amplitude_rad,
                "a large rudder swing reaches this far from its slow mean, rad (the kp 8 cycle: 0.52)",
                (0.01, 1.6),
            ),
            yaw_amplitude_rad_s=d(
                "limit_cycle_yaw_amplitude_rad_s",
                ldef.yaw_amplitude_rad_s,
                "a large yaw-rate swing reaches this far from its slow mean, rad/s",
                (0.01, 5.0),
            ),
            min_half_cycles=d(
                "limit_cycle_min_half_cycles",
                ldef.min_half_cycles,
                "large rudder and yaw half-cycles in the window to flag",
                (2, 1000),
            ),
            clear_half_cycles=d(
                "limit_cycle_clear_half_cycles",
                ldef.clear_half_cycles,
                "clear at this many large half-cycles or fewer (hysteresis)",
                (0, 999),
            ),
            max_half_period_s=d(
                "limit_cycle_max_half_period_s",
                ldef.max_half_period_s,
                "longest half-cycle counted as oscillation, s",
                (0.1, 600.0),
            ),
            period_ratio_max=d(
                "limit_cycle_period_ratio_max",
                ldef.period_ratio_max,
                "rudder and yaw-rate half-periods agree within this ratio",
                (1.0, 10.0),
            ),
            min_correlation=d(
                "limit_cycle_min_correlation",
                ldef.min_correlation,
                "rudder-yaw rate correlation to flag (> 0: the rudder feeds the "
                "oscillation; a stable controller in waves is < 0)",
                (-1.0, 1.0),
            ),
            clear_correlation=d(
                "limit_cycle_clear_correlation",
                ldef.clear_correlation,
                "clear below this correlation (hysteresis)",
                (-1.0, 1.0),
            ),
            highpass_s=d(
                "limit_cycle_highpass_s",
                ldef.highpass_s,
                "high-pass time constant before the correlation (removes turns), s",
                (0.1, 600.0),
            ),
        )
        sway = d(
            "stability_sway",
            "model",
            "sway velocity for eq. 26: model = quasi-static drift of the boat model "
            "(immune to current and compass bias), gps = from course/speed over ground",
        )
        rudder = BlockedRudderConfig(
            tolerance_rad=d("rudder_tolerance_rad", 0.05, "tracking error tolerance, rad", (0.001, 1.0)),
            window_s=d("rudder_window_s", 1.0, "error must persist this long, s", (0.05, 60.0)),
            servo_rate_rad_s=d(
                "servo_rate_rad_s", 1.0, "servo slew rate of the reference, rad/s", (0.01, 100.0)
            ),
            max_angle_rad=d("rudder_max_angle_rad", 0.52, "rudder end stop, rad", (0.01, 1.6)),
        )
        fs = FailsafeConfig(
            critical_nodes=tuple(critical) or None,
            min_dwell_s=d(
                "failsafe_dwell_s", 3.0, "wait before stepping down to a milder mode, s", (0.0, 600.0)
            ),
        )
        use_model = d("use_model", True, "yaw-rate residual with the shared boat model")
        params_path = d("boat_params", "", "boat parameter YAML ('' = defaults)")
        try:
            stab = StabilityConfig(**stab_kw)
            cycle = LimitCycleConfig(**cycle_kw)
            config = MonitorConfig(
                sensors=tuple(sensors),
                gps=gps,
                imu=imu,
                wind=wind,
                heartbeat=hb,
                expected_nodes=tuple(expected),
                stability=stab,
                limit_cycle=cycle,
                rudder=rudder,
                failsafe=fs,
            )
            predictor = self._predictor(use_model, params_path, sway)
        except HealthError as exc:
            raise ValueError(str(exc)) from None
        self.monitor = HealthMonitor(config, predictor)
        self.own_name = self.get_name()
        self.last_event = ""
        self.restart_client = self.create_client(RestartNode, "launcher/restart_node")
        self.status_pub = self.create_publisher(HealthStatus, "health/status", COMMAND_DURABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", COMMAND)
        # Best effort like the publishers, but a deep queue: in an accelerated simulation a
        # busy monitor must fall behind, not drop samples and call the sensor stale.
        sensor_qos = QoSProfile(
            depth=200, reliability=SENSOR.reliability, durability=SENSOR.durability, history=SENSOR.history
        )
        self._data_t = math.nan  # newest sensor stamp seen, s
        self._last_sample_t: dict[str, float] = {}
        self.create_subscription(NavSatFix, "gps/fix", self._on_fix, sensor_qos)
        self.create_subscription(TwistStamped, "gps/vel", self._on_vel, sensor_qos)
        self.create_subscription(TwistStamped, "gps/water_speed", self._on_water, sensor_qos)
        self.create_subscription(Imu, "imu/data", self._on_imu, sensor_qos)
        self.create_subscription(Wind, "wind/apparent", self._on_wind, sensor_qos)
        self.create_subscription(Heartbeat, "heartbeat", self._on_heartbeat, COMMAND)
        self.inputs = declare_lockstep_inputs(self)
        self.create_subscription(
            ActuatorCommand,
            "control/actuators",
            self.inputs.wrap("control/actuators", self._on_command),
            self.inputs.qos("control/actuators", COMMAND),
        )
        self.create_subscription(ActuatorState, "actuators/state", self._on_actuators, SENSOR)
        # under sim time it ticks from /clock on the k/rate grid (PeriodicTick), so a lockstep
        # simulator gets one health/status per period at the same sim times in every run
        self.tick = PeriodicTick(self, rate, self._tick, self.inputs)
        # Under sim time, node liveness is judged on the steady clock (see tick_heartbeats).
        self._sim_time = bool(self.get_parameter("use_sim_time").value)
        if self._sim_time:
            self.create_timer(
                1.0 / rate, self._tick_heartbeats, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
        self.get_logger().info(
            f"monitoring {', '.join(sensors) or 'no sensors'}; heartbeat "
            f"timeout {hb.initial_count} ticks at {rate:g} Hz; "
            f"stability {'on' if predictor else 'off'}; limit cycle "
            f"{'on' if cycle.enabled else 'off'}"
        )

    # ------------------------------------------------------------------ setup helpers
    def _string_list(self, name: str, default: list[str], description: str) -> list[str]:
        """A string-array parameter; an empty default needs the type declared explicitly."""
        desc = ParameterDescriptor(name=name, description=description)
        if default:
            value = self.declare_parameter(name, default, desc).value
        else:
            value = self.declare_parameter(name, Parameter.Type.STRING_ARRAY, desc).value
        return [v for v in (value or []) if v]

    def _predictor(self, use_model: bool, params_path: str, sway: str) -> YawPredictor | None:
        if not use_model:
            return None
        from avalon_common.core import model

        params = model.load_params(params_path) if params_path else model.BoatParams()
        return model_yaw_predictor(params, sway)

    def _t(self, stamp: Any) -> float:
        t = from_stamp(stamp)
        return t if t > 0.0 else self.get_clock().now().nanoseconds * 1e-9

    def _fresh(self, stream: str, t: float) -> bool:
        """False for a sample not newer than the last one of its stream (a duplicate, e.g. the
        lockstep simulator re-sending a period a late subscriber missed): it carries nothing
        new, and counting it twice would make runs differ."""
        if t <= self._last_sample_t.get(stream, -math.inf):
            return False
        self._last_sample_t[stream] = t
        return True

    def _feed(self, sensor: str, t: float, value: tuple[float, ...]) -> None:
        if not self._fresh(sensor, t):
            return
        if not t <= self._data_t:
            self._data_t = t
        try:
            self.monitor.feed(sensor, t, value)
        except HealthError as exc:
            self.get_logger().warning(f"{sensor}: {exc}", throttle_duration_sec=10.0)

    # ------------------------------------------------------------------ callbacks
    def _on_fix(self, msg: NavSatFix) -> None:
        ll = navsatfix_to_latlon(msg)
        var = msg.position_covariance[0]
        std = (
            math.sqrt(var)
            if (msg.position_covariance_type != NavSatFix.COVARIANCE_TYPE_UNKNOWN and var > 0.0)
            else math.nan
        )
        lat, lon = ll if ll is not None else (math.nan, math.nan)
        self._feed("gps", self._t(msg.header.stamp), (lat, lon, std))

    def _on_vel(self, msg: TwistStamped) -> None:
        cog, sog = twist_to_cog_sog(msg)
        self._feed("gps_vel", self._t(msg.header.stamp), (sog, cog))

    def _on_water(self, msg: TwistStamped) -> None:
        self._feed("water_speed", self._t(msg.header.stamp), (msg.twist.linear.x,))

    def _on_imu(self, msg: Imu) -> None:
        att = imu_to_attitude(msg)
        self._feed("imu", self._t(msg.header.stamp), (att.heading, att.yaw_rate, att.roll))

    def _on_wind(self, msg: Wind) -> None:
        if msg.reference != Wind.REFERENCE_APPARENT:
            return
        self._feed("wind", self._t(msg.header.stamp), (msg.angle, msg.speed))

    def _on_heartbeat(self, msg: Heartbeat) -> None:
        name = msg.node_name.rstrip("/").split("/")[-1]
        if not name or name == self.own_name:
            return
        t = self._hb_now() if self._sim_time else self._t(msg.header.stamp)
        self.monitor.feed_heartbeat(
            name,
            int(msg.sequence),
            t,
            int(msg.pid) if msg.pid else None,
            finished=msg.state == Heartbeat.STATE_FINISHED,
        )

    def _on_command(self, msg: ActuatorCommand) -> None:
        self.monitor.feed_command(self._t(msg.header.stamp), msg.rudder_left, msg.rudder_right, msg.sail)

    def _on_actuators(self, msg: ActuatorState) -> None:
        if not self._fresh("actuators", self._t(msg.header.stamp)):
            return
        self.monitor.feed_actuator_state(
            self._t(msg.header.stamp),
            msg.rudder_left,
            msg.rudder_right,
            msg.sail,
            msg.rudder_left_target,
            msg.rudder_right_target,
        )

    # ------------------------------------------------------------------ tick
    def _tick(self, now: float) -> None:
        t = now
        if self.get_parameter("use_sim_time").value and math.isfinite(self._data_t):
            # Under sim time the simulator is the only clock and the sensor source at once:
            # judge staleness against the newest data processed, so a monitor that lags the
            # accelerated /clock does not see every stream as stale (a dead simulator stops
            # the clock too). On the boat (wall time) the clock is the reference.
            t = min(t, self._data_t)
        report = self.monitor.tick(t, heartbeats=not self._sim_time)
        log = self.get_logger()
        for e in report.events:
            text = event_text(e)
            if e.source == "failsafe":
                self.last_event = text
            if e.to_state in ("ok", "alive", "stable", "normal"):
                log.info(text)
            else:
                log.warning(text)
        for req in report.restart_requests:
            self._restart(req)
        # Stamped with the clock, not the data time: a lockstep simulator waiting for this
        # tick's health/status (lockstep_topics) sees it as done for the current period.
        stamp = to_stamp(now)
        self.status_pub.publish(report_to_status(report, stamp, self.last_event))
        self.diag_pub.publish(report_to_diagnostics(report, stamp))

    def _hb_now(self) -> float:
        """Time for heartbeats and restarts: steady wall time under sim time, else ROS time."""
        return time.monotonic() if self._sim_time else self.get_clock().now().nanoseconds * 1e-9

    def _tick_heartbeats(self) -> None:
        for req in self.monitor.tick_heartbeats(self._hb_now()):
            self._restart(req)

    def _restart(self, req: RestartRequest) -> None:
        log = self.get_logger()
        t = self._hb_now()
        if not self.restart_client.service_is_ready():
            log.warning(f"restart {req.node}: launcher/restart_node not available")
            self.monitor.restart_result(req.node, t, False, "launcher/restart_node not available")
            return
        log.warning(f"restart {req.node} (attempt {req.attempt}): {req.reason}")
        future = self.restart_client.call_async(RestartNode.Request(node_name=req.node, reason=req.reason))

        def done(fut: Any, node: str = req.node) -> None:
            t_done = self._hb_now()
            try:
                resp = fut.result()
            except Exception as exc:  # noqa: BLE001 - the service call itself failed
                self.monitor.restart_result(node, t_done, False, str(exc))
                return
            if not resp.success:
                log.warning(f"restart {node} refused: {resp.message}")
            self.monitor.restart_result(node, t_done, bool(resp.success), resp.message)

        future.add_done_callback(done)


def main(args: list[str] | None = None) -> None:
    """Console entry point."""
    raise SystemExit(spin_node(HealthMonitorNode, args))
