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

Lockstep (docs/ROS_READY.md): ticks on the grid t_k = k / rate_hz; with ``lockstep`` on the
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
from avalon_common.ros.node import AvalonNode, declare_lockstep_inputs, spin_node
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, LATCHED, SENSOR
from avalon_msgs.msg import AvoidanceStatus, HeadingCommand, HealthStatus, Route, Waypoint, Wind

from ..core.navigator import Navigator, NavigatorParams, NavInput
from ..core.skipper import NavWaypoint
from ..core.wind import WindEstimator
from .convert import evasive_point, heading_to_msg, msg_to_waypoint
from .skipper import load_polar_param
from .state import FrameKeeper, OwnShip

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
        mode = d("mode", "polar", "navigator: 'polar' (VMG-optimal) or 'baseline' (ArduPilot-style)")
        window = d("wind_window_s", 20.0, "true wind averaging window, s", (0.5, 600.0))
        self.avoid_timeout_s = d(
            "avoidance_timeout_s", 10.0, "ignore an avoidance/status older than this, s", (0.5, 300.0)
        )
        self.frame = FrameKeeper(
            d("origin_latitude", NAN, "deg, map origin (NaN = from mission/route)"),
            d("origin_longitude", NAN, "deg, map origin (NaN = from mission/route)"),
        )
        boat = d("boat_params", "", "boat parameter YAML for the polar ('' = defaults)")
        base = NavigatorParams.baseline() if mode == "baseline" else NavigatorParams.tuned()
        values = {name: d(name, float(getattr(base, name)), desc, rng) for name, desc, rng in PARAMS}
        try:
            params = replace(base, **values)
        except ValueError as exc:
            raise ValueError(f"navigator parameters: {exc}") from None
        self.navigator = Navigator(load_polar_param(boat), params)
        self.wind = WindEstimator(window_s=window)
        self.own = OwnShip()
        self.waypoint: NavWaypoint | None = None
        self.avoid: AvoidanceStatus | None = None
        self.health: HealthStatus | None = None
        self.last_t: float | None = None
        self._last_wind_t = -math.inf  # stamp of the newest wind sample taken, s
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
        self.on_parameters(self._apply_parameters)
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
            self.avoid_timeout_s = float(changed["avoidance_timeout_s"])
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
        self.waypoint = msg_to_waypoint(msg)

    def _on_avoid(self, msg: AvoidanceStatus) -> None:
        self.avoid = msg

    def _on_health(self, msg: HealthStatus) -> None:
        self.health = msg

    def _on_fix(self, msg: NavSatFix) -> None:
        ll = conv.navsatfix_to_latlon(msg)
        if ll is not None:
            self.own.lat, self.own.lon = ll
            self.own.t_fix = conv.from_stamp(msg.header.stamp)

    def _on_vel(self, msg: TwistStamped) -> None:
        self.own.cog, self.own.sog = conv.twist_to_cog_sog(msg)
        self.own.t_vel = conv.from_stamp(msg.header.stamp)

    def _on_wind(self, msg: Wind) -> None:
        t = conv.from_stamp(msg.header.stamp)
        if t <= self._last_wind_t:  # a duplicate (e.g. a re-sent lockstep period) adds nothing
            return
        self._last_wind_t = t
        if msg.reference == Wind.REFERENCE_TRUE:
            self.wind.add_true(t, msg.true_direction, msg.true_speed)
        else:
            self.wind.add(t, msg.angle, msg.speed, self._heading(), self.own.cog, self.own.sog)

    def _on_imu(self, msg: Imu) -> None:
        att = conv.imu_to_attitude(msg)
        stamp = conv.from_stamp(msg.header.stamp)
        self.own.heading, self.own.t_imu = att.heading, stamp
        if self.lockstep:
            self.inputs.schedule_tick(
                grid_time(stamp, self.rate_hz), self.last_t, 1.0 / self.rate_hz, self._compute
            )

    def _on_timer(self) -> None:
        t = self._now()
        if not self.lockstep or self.last_t is None or t - self.last_t > 1.5 / self.rate_hz:
            self._compute(t)

    # ------------------------------------------------------------------ tick
    def _failsafe(self) -> int:
        return int(self.health.failsafe) if self.health is not None else HealthStatus.FAILSAFE_NONE

    def _heading(self) -> float:
        if self._failsafe() == HealthStatus.FAILSAFE_IMU_COG_HEADING and math.isfinite(self.own.cog):
            return self.own.cog
        return self.own.heading

    def _compute(self, t: float) -> None:
        fs = self._failsafe()
        lat, lon = self.own.lat, self.own.lon
        h = self.health
        if (
            fs == HealthStatus.FAILSAFE_GPS_DEAD_RECKONING
            and h is not None
            and math.isfinite(h.dead_reckoning_latitude)
        ):
            lat, lon = h.dead_reckoning_latitude, h.dead_reckoning_longitude
        est = self.wind.estimate(t)
        twd, tws = est.twd, est.tws
        if (
            fs == HealthStatus.FAILSAFE_WIND_LAST_GOOD
            and h is not None
            and math.isfinite(h.last_good_true_wind_direction)
        ):
            twd, tws = h.last_good_true_wind_direction, h.last_good_true_wind_speed
        x, y = self.frame.to_ned(lat, lon)
        avoid = self.avoid
        if avoid is not None and t - conv.from_stamp(avoid.header.stamp) > self.avoid_timeout_s:
            avoid = None  # the avoidance went quiet: back to the route rather than an old NP
        active, ax, ay = evasive_point(avoid)
        inp = NavInput(
            t,
            x,
            y,
            self._heading(),
            self.own.sog,
            twd,
            tws,
            self.waypoint,
            cog=self.own.cog,
            avoid_active=active,
            avoid_x=ax,
            avoid_y=ay,
        )
        cmd = self.navigator.update(inp)
        self.last_t = t
        self.pub.publish(heading_to_msg(cmd, twd, tws, fs, conv.to_stamp(t)))


def main(args: list[str] | None = None) -> None:
    """Console entry point ``navigator``."""
    raise SystemExit(spin_node(NavigatorNode, args))


if __name__ == "__main__":
    main()
