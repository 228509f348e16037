"""health_monitor: sensor faults, dead/hung nodes, yaw-rate stability, steering limit
cycle, blocked rudder, fail-safe mode (thesis 4.4). A thin shell around
avalon_health.core.monitor.HealthMonitor.

Subscribes: ``gps/fix`` (NavSatFix), ``gps/vel`` (TwistStamped ENU), ``gps/water_speed``
(TwistStamped, body x = speed through water), ``imu/data`` (Imu), ``wind/apparent``
(avalon_msgs/Wind; only REFERENCE_APPARENT), ``heartbeat`` (avalon_msgs/Heartbeat),
``control/actuators`` (ActuatorCommand), ``actuators/state`` (ActuatorState).
Publishes at ``rate_hz``: ``health/status`` (avalon_msgs/HealthStatus); the newest report goes
to ``/diagnostics`` once a second (``health_monitor: gps``, ``health_monitor: node sailor``,
``health_monitor: failsafe``...: one task per sensor and node, stability, limit cycle,
rudders, fail-safe). Calls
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
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros.conversions import (
    from_stamp,
    imu_to_attitude,
    navsatfix_to_latlon,
    to_stamp,
    twist_to_cog_sog,
)
from avalon_common.ros.node import (
    AvalonNode,
    PeriodicTick,
    declare_lockstep_inputs,
    declare_string_list,
    spin_node,
)
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, SENSOR
from avalon_msgs.msg import ActuatorCommand, ActuatorState, HealthStatus, Heartbeat, Wind
from avalon_msgs.srv import RestartNode

from ..core.common import HealthError
from ..core.heartbeats import RestartRequest
from ..core.monitor import SENSORS, HealthMonitor, HealthReport
from ..core.params import PARAM_SPECS, monitor_config
from ..core.stability import YawPredictor, model_yaw_predictor
from .convert import event_text, report_to_diagnostics, report_to_status


class HealthMonitorNode(AvalonNode):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("health_monitor")
        sensors = self._string_list(
            "sensors",
            list(SENSORS),
            "monitored sensor streams (gps, imu, wind)",
            read_only="the sensor checkers are made at start-up",
        )
        expected = self._string_list(
            "expected_nodes",
            [],
            "nodes reported STALE if never heard",
            read_only="the node table starts with them; a node heard later is tracked anyway",
        )
        critical = self._string_list(
            "critical_nodes", [], "nodes whose loss forces the safe mode; empty = all"
        )
        values = {s.name: self.declare(s.name, s.default, s.description, s.value_range) for s in PARAM_SPECS}
        rate = float(values["rate_hz"])
        self._lists = (sensors, expected, critical)
        try:
            config = monitor_config(values, sensors, expected, critical)
            predictor = self._predictor(
                bool(values["use_model"]), str(values["boat_params"]), str(values["stability_sway"])
            )
        except HealthError as exc:
            raise ValueError(str(exc)) from None
        self.monitor = HealthMonitor(config, predictor)
        self.predictor = predictor
        self.rate_hz = rate
        self.on_parameters(self._apply_parameters, [*(s.name for s in PARAM_SPECS), "critical_nodes"])
        self.own_name = self.get_name()
        self.last_event = ""
        self.restart_client = self.create_client(RestartNode, "launcher/restart_node")
        self.status_pub = self.create_publisher(HealthStatus, "health/status", COMMAND_DURABLE)
        self._report: HealthReport | None = None
        self.diagnostics.add(self._diagnostics)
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
        self._hb_timer = None
        if self._sim_time:
            self._hb_timer = self.create_timer(
                1.0 / rate, self._tick_heartbeats, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
        self.get_logger().info(
            f"monitoring {', '.join(sensors) or 'no sensors'}; heartbeat "
            f"timeout {config.heartbeat.initial_count} ticks at {rate:g} Hz; "
            f"stability {'on' if predictor else 'off'}; limit cycle "
            f"{'on' if config.limit_cycle.enabled else 'off'}"
        )

    # ------------------------------------------------------------------ parameters
    def _apply_parameters(self, changed: dict[str, Any]) -> None:
        """Build the whole configuration from the parameters with the changes (the core
        checks it: HealthError = refused with the reason), then apply it at once."""
        values = {s.name: changed.get(s.name, self.get_parameter(s.name).value) for s in PARAM_SPECS}
        sensors, expected, critical = self._lists
        if "critical_nodes" in changed:
            critical = [v for v in (changed["critical_nodes"] or []) if v]
        predictor = self.predictor
        try:
            config = monitor_config(values, sensors, expected, critical)
            if {"use_model", "boat_params", "stability_sway"} & set(changed):
                predictor = self._predictor(
                    bool(values["use_model"]), str(values["boat_params"]), str(values["stability_sway"])
                )
            self.monitor.reconfigure(config, predictor)
        except (HealthError, OSError) as exc:
            raise ValueError(str(exc)) from None
        self.predictor = predictor
        self._lists = (sensors, expected, critical)
        rate = float(values["rate_hz"])
        if rate != self.rate_hz:
            self.rate_hz = rate
            self.tick.set_rate(rate)
            if self._hb_timer is not None:
                self.destroy_timer(self._hb_timer)
                self._hb_timer = self.create_timer(
                    1.0 / rate, self._tick_heartbeats, clock=Clock(clock_type=ClockType.STEADY_TIME)
                )
        self.get_logger().info(f"parameters applied: {', '.join(sorted(changed))}")

    # ------------------------------------------------------------------ setup steps
    def _string_list(self, name: str, default: list[str], description: str, read_only: str = "") -> list[str]:
        return declare_string_list(self, name, default, description, read_only)

    def _predictor(self, use_model: bool, params_path: str, sway: str) -> YawPredictor | None:
        """The yaw predictor, None without the model; a boat_params file is read (checked) either way."""
        from avalon_common.core import model

        params = model.load_params(params_path) if params_path else model.BoatParams()
        return model_yaw_predictor(params, sway) if use_model else None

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
        self._report = report

    def _diagnostics(self) -> list[DiagnosticStatus]:
        """The newest report's diagnostics tasks (one STALE status before the first tick)."""
        if self._report is None:
            return [DiagnosticStatus(level=DiagnosticStatus.STALE, name="monitor", message="no tick yet")]
        return report_to_diagnostics(self._report)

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
