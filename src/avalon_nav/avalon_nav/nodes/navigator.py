"""navigator: desired heading (thesis ch. 3.2), a thin shell around
avalon_nav.core.navigator.Navigator and avalon_nav.core.wind.WindEstimator.

Subscribes: ``nav/waypoint`` (Waypoint, LATCHED), ``avoidance/status`` (AvoidanceStatus),
``wind/apparent`` (Wind), ``gps/fix`` (NavSatFix), ``gps/vel`` (TwistStamped ENU),
``imu/data`` (Imu), ``mission/route`` (Route, LATCHED: the map origin) and
``health/status`` (HealthStatus: GPS dead reckoning position, IMU -> COG heading, last good
true wind). Publishes ``nav/heading_cmd`` (HeadingCommand) at ``rate_hz``, stamped with the
tick time.

The true wind is estimated from the apparent wind, COG/SOG and heading, averaged over
``wind_window_s`` (circular mean of the direction). While ``avoidance/status`` is active
the navigator steers for its evasive waypoint and returns to the route when it clears.
``mode`` = "baseline" gives the ArduPilot-style fixed 45 deg / 10 m corridor navigator.

Lockstep (docs/architecture.md): ticks on the grid t_k = k / rate_hz; with ``lockstep`` on the
tick is computed when the ``imu/data`` sample stamped >= t_k arrives, the timer is a
fallback when the IMU is overdue.

Run: ``ros2 run avalon_nav navigator --ros-args -p use_sim_time:=true``.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace
from typing import Any

from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.core.lockstep import grid_time
from avalon_common.ros import conversions as conv
from avalon_common.ros.node import (
    BOAT_PARAMS_FIXED,
    ORIGIN_FIXED,
    AvalonNode,
    declare_lockstep_inputs,
    spin_node,
)
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, LATCHED, SENSOR
from avalon_msgs.msg import AvoidanceStatus, HeadingCommand, HealthStatus, Route, Waypoint, Wind

from ..core.inputs import FrameKeeper, NavigatorLatch, TickedInput, navigator_step
from ..core.navigator import Navigator, NavigatorParams
from ..core.skipper import NavWaypoint
from ..core.wind import WindEstimator
from .convert import FAILSAFE_CODE, heading_to_msg, msg_to_avoid, msg_to_health, msg_to_waypoint
from .skipper import load_polar_param

NAN = math.nan

# Navigator parameters exposed as ROS parameters: (name, description, range or None).
PARAMS = (
    ("xtrack_limit_m", "corridor half width around the leg (minimum), m", (1.0, 5000.0)),
    ("xtrack_leg_fraction", "corridor half width as a fraction of the leg length (0 = fixed)", (0.0, 1.0)),
    (
        "header_tack_rad",
        "tack when headed by more than this from the slow mean wind, rad (inf = never)",
        None,
    ),
    (
        "header_min_board_s",
        "a header tack only when the lifted board to the other layline lasts this long, s",
        (0.0, 3600.0),
    ),
    ("baseline_no_go_rad", "baseline mode: fixed no-go/beat angle, rad", (0.3, 1.4)),
    ("min_maneuver_interval_s", "minimum time between tacks/jibes, s", (0.0, 600.0)),
    ("wind_shift_threshold_rad", "wind shift that changes tack decisions, rad", (0.0, 1.0)),
    ("maneuver_tolerance_rad", "a manoeuvre ends within this heading error, rad", (0.02, 1.0)),
    ("maneuver_timeout_s", "a manoeuvre ends after this time anyway, s", (1.0, 600.0)),
    ("irons_speed_mps", "in irons below this speed (and half the close-hauled speed), m/s", (0.0, 3.0)),
    ("irons_time_s", "in irons after this long slow inside the no-go zone, s", (0.5, 120.0)),
    ("recovery_reach_rad", "irons recovery: true wind angle of the reach, rad", (0.8, 2.4)),
    ("hold_reach_rad", "station keeping: true wind angle of the reaches, rad", (0.8, 2.6)),
)


class NavigatorNode(AvalonNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("navigator", **kwargs)
        d = self.declare
        self.rate_hz = d("rate_hz", 5.0, "heading command rate, Hz", (0.5, 50.0))
        self.lockstep = d("lockstep", True, "compute tick t when imu/data stamped >= t arrives")
        mode = d(
            "mode",
            "polar",
            "navigator: 'polar' (VMG-optimal) or 'baseline' (ArduPilot-style)",
            read_only="it picks the default gains at start-up; the gains themselves change live",
        )
        window = d("wind_window_s", 20.0, "true wind averaging window, s", (0.5, 600.0))
        avoid_timeout_s = d(
            "avoidance_timeout_s", 10.0, "ignore an avoidance/status older than this, s", (0.5, 300.0)
        )
        self.frame = FrameKeeper(
            d("origin_latitude", NAN, "deg, map origin (NaN = from mission/route)", read_only=ORIGIN_FIXED),
            d("origin_longitude", NAN, "deg, map origin (NaN = from mission/route)", read_only=ORIGIN_FIXED),
        )
        boat = d(
            "boat_params",
            "",
            "boat parameter YAML for the polar ('' = defaults)",
            read_only=BOAT_PARAMS_FIXED,
        )
        base = NavigatorParams.baseline() if mode == "baseline" else NavigatorParams.tuned()
        values = {name: d(name, float(getattr(base, name)), desc, rng) for name, desc, rng in PARAMS}
        try:
            params = replace(base, **values)
        except ValueError as exc:
            raise ValueError(f"navigator parameters: {exc}") from None
        self.navigator = Navigator(load_polar_param(boat), params)
        self.wind = WindEstimator(window_s=window)
        self.latch = NavigatorLatch(self.frame, avoid_timeout_s)
        self.waypoint_in: TickedInput[NavWaypoint] = TickedInput()
        self.last_t: float | None = None
        self.pub = self.create_publisher(HeadingCommand, "nav/heading_cmd", COMMAND_DURABLE)
        self.create_subscription(Waypoint, "nav/waypoint", self._on_waypoint, LATCHED)
        self.inputs = declare_lockstep_inputs(self)
        self.create_subscription(
            AvoidanceStatus,
            "avoidance/status",
            self.inputs.wrap("avoidance/status", self._on_avoid),
            self.inputs.qos("avoidance/status", COMMAND),
        )
        self.create_subscription(Wind, "wind/apparent", self._on_wind, SENSOR)
        self.create_subscription(NavSatFix, "gps/fix", self._on_fix, SENSOR)
        self.create_subscription(TwistStamped, "gps/vel", self._on_vel, SENSOR)
        self.create_subscription(Imu, "imu/data", self._on_imu, SENSOR)
        self.create_subscription(Route, "mission/route", self._on_route, LATCHED)
        self.create_subscription(
            HealthStatus,
            "health/status",
            self.inputs.wrap("health/status", self._on_health),
            self.inputs.qos("health/status", COMMAND),
        )
        self.timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.on_parameters(
            self._apply_parameters,
            ["rate_hz", "lockstep", "wind_window_s", "avoidance_timeout_s", *(name for name, _, _ in PARAMS)],
        )
        self.get_logger().info(
            f"navigator '{params.mode}' at {self.rate_hz:g} Hz, corridor "
            f"{params.xtrack_limit_m:g} m, wind window {window:g} s"
        )

    # ------------------------------------------------------------------ parameters
    def _apply_parameters(self, changed: dict) -> None:
        names = {f.name for f in fields(NavigatorParams)}
        values = {k: float(v) for k, v in changed.items() if k in names}
        if values:
            self.navigator.params = replace(self.navigator.params, **values)  # ValueError -> rejected
        if "wind_window_s" in changed:
            self.wind.window_s = float(changed["wind_window_s"])
        if "avoidance_timeout_s" in changed:
            self.latch.avoid_timeout_s = float(changed["avoidance_timeout_s"])
        if "lockstep" in changed:
            self.lockstep = bool(changed["lockstep"])
        if "rate_hz" in changed and float(changed["rate_hz"]) != self.rate_hz:
            self.rate_hz = float(changed["rate_hz"])
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)

    # ------------------------------------------------------------------ inputs
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_route(self, msg: Route) -> None:
        lat, lon = msg.origin_latitude, msg.origin_longitude
        if not (math.isfinite(lat) and math.isfinite(lon)) and msg.waypoints:
            lat, lon = msg.waypoints[0].latitude, msg.waypoints[0].longitude
        if math.isfinite(lat) and math.isfinite(lon):
            self.frame.from_route(lat, lon)

    def _on_waypoint(self, msg: Waypoint) -> None:
        self.frame.from_waypoint(msg.latitude, msg.longitude, msg.x, msg.y)
        self.waypoint_in.offer(conv.from_stamp(msg.header.stamp), msg_to_waypoint(msg))

    def _on_avoid(self, msg: AvoidanceStatus) -> None:
        self.latch.avoid = msg_to_avoid(msg, conv.from_stamp(msg.header.stamp))

    def _on_health(self, msg: HealthStatus) -> None:
        self.latch.health = msg_to_health(msg)

    def _on_fix(self, msg: NavSatFix) -> None:
        ll = conv.navsatfix_to_latlon(msg)
        if ll is not None:
            self.latch.on_fix(ll[0], ll[1], conv.from_stamp(msg.header.stamp))

    def _on_vel(self, msg: TwistStamped) -> None:
        self.latch.on_vel(*conv.twist_to_cog_sog(msg), conv.from_stamp(msg.header.stamp))

    def _on_wind(self, msg: Wind) -> None:
        t = conv.from_stamp(msg.header.stamp)
        if msg.reference == Wind.REFERENCE_TRUE:
            self.latch.on_true_wind(self.wind, t, msg.true_direction, msg.true_speed)
        else:
            self.latch.on_wind(self.wind, t, msg.angle, msg.speed)

    def _on_imu(self, msg: Imu) -> None:
        att = conv.imu_to_attitude(msg)
        stamp = conv.from_stamp(msg.header.stamp)
        self.latch.on_imu(att.heading, stamp)
        if self.lockstep:
            self.inputs.schedule_tick(
                grid_time(stamp, self.rate_hz), self.last_t, 1.0 / self.rate_hz, self._compute
            )

    def _on_timer(self) -> None:
        t = self._now()
        if not self.lockstep or self.last_t is None or t - self.last_t > 1.5 / self.rate_hz:
            self._compute(t)

    # ------------------------------------------------------------------ tick
    def _compute(self, t: float) -> None:
        wp = self.waypoint_in.take(t)
        if wp is not None:
            self.latch.waypoint = wp
        cmd, twd, tws = navigator_step(self.latch, self.navigator, self.wind, t)
        self.last_t = t
        fs = FAILSAFE_CODE[self.latch.health.mode]
        self.pub.publish(heading_to_msg(cmd, twd, tws, fs, conv.to_stamp(t)))


def main(args: list[str] | None = None) -> None:
    """Console entry point ``navigator``."""
    raise SystemExit(spin_node(NavigatorNode, args))


if __name__ == "__main__":
    main()
