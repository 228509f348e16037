"""skipper: route -> current waypoint (thesis ch. 3.2), a thin shell around
avalon_nav.core.skipper.Skipper.

Subscribes: ``mission/route`` (avalon_msgs/Route, LATCHED), ``gps/fix`` (NavSatFix),
``nav/heading_cmd`` (avalon_msgs/HeadingCommand: the navigator's filtered true wind, for
ETAs). Publishes: ``nav/waypoint`` (avalon_msgs/Waypoint, LATCHED, on change and at
``status_rate_hz``) and ``mission/status`` (avalon_msgs/MissionStatus, LATCHED).

A route comes from ``mission/route`` or, at start-up, from the ``mission_file`` parameter
(YAML, see avalon_nav.core.mission). A bad route is rejected with one line in
``mission/status.message`` and the log; the previous route stays active. The map frame is
the route's origin (``origin_latitude``/``origin_longitude`` for a mission file; NaN = its
first mark). ``loop`` (run-time parameter) loops on request.

Run: ``ros2 run avalon_nav skipper --ros-args -p mission_file:=mission.yaml``.
"""

from __future__ import annotations

import math
from typing import Any

from sensor_msgs.msg import NavSatFix

from avalon_common.core.geodesy import LocalFrame
from avalon_common.ros import conversions as conv
from avalon_common.ros.node import (
    BOAT_PARAMS_FIXED,
    AvalonNode,
    PeriodicTick,
    declare_lockstep_inputs,
    spin_node,
)
from avalon_common.ros.qos import COMMAND, LATCHED, SENSOR
from avalon_msgs.msg import HeadingCommand, MissionStatus, Route, Waypoint

from ..core.mission import MissionError, load_mission, parse_mission
from ..core.skipper import Skipper
from .convert import status_to_msg, waypoint_to_msg

NAN = math.nan


def route_msg_to_mapping(msg: Route) -> dict:
    """avalon_msgs/Route -> the mission mapping the core validates (geodetic marks)."""
    wps = [
        {
            "name": w.name or f"wp{i}",
            "lat": float(w.latitude),
            "lon": float(w.longitude),
            "radius_m": float(w.radius),
        }
        for i, w in enumerate(msg.waypoints)
    ]
    return {"name": msg.name, "loop": bool(msg.loop), "hold": bool(msg.hold_at_end), "waypoints": wps}


def load_polar_param(path: str) -> Any:
    """The boat's polar (avalon_common) for ETAs; ``path`` = boat parameter YAML or ''."""
    from avalon_common.core.model import BoatParams, load_params
    from avalon_common.core.polar import load_polar

    return load_polar(load_params(path) if path else BoatParams())


class SkipperNode(AvalonNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("skipper", **kwargs)
        d = self.declare
        mission_file = d(
            "mission_file",
            "",
            "mission YAML loaded at start ('' = wait for mission/route)",
            read_only="read once at start-up; a new mission goes on mission/route (avalon mission load)",
        )
        origin_fixed = "the map origin of the start-up mission file"
        self.origin = (
            d(
                "origin_latitude",
                NAN,
                "deg, map origin for a mission file (NaN = first mark)",
                read_only=origin_fixed,
            ),
            d(
                "origin_longitude",
                NAN,
                "deg, map origin for a mission file (NaN = first mark)",
                read_only=origin_fixed,
            ),
        )
        self.loop = d("loop", False, "loop the route (run-time change = loop on request)")
        self.rate_hz = d("status_rate_hz", 1.0, "status/waypoint republish rate, Hz", (0.1, 20.0))
        boat = d(
            "boat_params",
            "",
            "boat parameter YAML for the polar ('' = defaults)",
            read_only=BOAT_PARAMS_FIXED,
        )
        self.skipper = Skipper(load_polar_param(boat))
        self.frame: LocalFrame | None = None
        self.mission_name = ""
        self.message = ""
        self.x = self.y = NAN
        self.twd = self.tws = NAN
        self.last_wp_key: tuple | None = None
        self.wp_pub = self.create_publisher(Waypoint, "nav/waypoint", LATCHED)
        self.status_pub = self.create_publisher(MissionStatus, "mission/status", LATCHED)
        self.create_subscription(Route, "mission/route", self._on_route, LATCHED)
        self.create_subscription(NavSatFix, "gps/fix", self._on_fix, SENSOR)
        self.inputs = declare_lockstep_inputs(self)
        self.create_subscription(
            HeadingCommand,
            "nav/heading_cmd",
            self.inputs.wrap("nav/heading_cmd", self._on_heading),
            self.inputs.qos("nav/heading_cmd", COMMAND),
        )
        self.tick = PeriodicTick(self, self.rate_hz, lambda t: self._publish(t), self.inputs)
        self.on_parameters(self._apply_parameters, ["loop", "status_rate_hz"])
        if mission_file:
            try:
                mission = load_mission(mission_file)
            except MissionError as exc:
                raise ValueError(str(exc)) from None
            lat0, lon0 = self.origin
            if not (math.isfinite(lat0) and math.isfinite(lon0)):
                lat0, lon0 = mission.waypoints[0].lat, mission.waypoints[0].lon
            self._activate(mission, LocalFrame(lat0, lon0))
        self._publish()

    # ------------------------------------------------------------------ inputs
    def _apply_parameters(self, changed: dict) -> None:
        if "loop" in changed:
            self.loop = bool(changed["loop"])
            self.skipper.set_loop(self.loop)
            self._publish()
        if "status_rate_hz" in changed and float(changed["status_rate_hz"]) != self.rate_hz:
            self.rate_hz = float(changed["status_rate_hz"])
            self.tick.set_rate(self.rate_hz)

    def _activate(self, mission: Any, frame: LocalFrame) -> None:
        pos = (self.x, self.y) if math.isfinite(self.x) else None
        if pos is not None and self.frame is not None:
            lat, lon = self.frame.to_geodetic(*pos)
            pos = frame.to_ned(lat, lon)
        self.skipper.load_mission(mission, frame, pos)  # raises MissionError before any change
        if self.loop:
            self.skipper.set_loop(True)
        self.frame = frame
        self.mission_name = mission.name
        self.message = ""
        self.last_wp_key = None
        self.get_logger().info(
            f"route '{mission.name}': {len(mission.waypoints)} marks, "
            f"loop {mission.loop or self.loop}, hold {mission.hold}"
        )

    def _on_route(self, msg: Route) -> None:
        try:
            mission = parse_mission(route_msg_to_mapping(msg))
            lat0, lon0 = msg.origin_latitude, msg.origin_longitude
            if not (math.isfinite(lat0) and math.isfinite(lon0)):
                lat0, lon0 = mission.waypoints[0].lat, mission.waypoints[0].lon
            self._activate(mission, LocalFrame(lat0, lon0))
        except (MissionError, ValueError) as exc:
            self.message = f"route '{msg.name}' rejected: {exc}"
            self.get_logger().error(self.message)
        self._publish()

    def _on_fix(self, msg: NavSatFix) -> None:
        ll = conv.navsatfix_to_latlon(msg)
        if ll is None or self.frame is None:
            return
        self.x, self.y = self.frame.to_ned(*ll)
        self.skipper.update(self.x, self.y, self.twd, self.tws)
        wp = self.skipper.current_waypoint()
        key = None if wp is None else (wp.index, wp.hold, self.skipper.laps)
        # On the boat a new waypoint goes out at once. Under sim time it goes out with the
        # next tick: the lockstep simulator waits for ticks, so the navigator then sees the
        # switch at the same sim time in every run.
        if key != self.last_wp_key and not self.tick.on_sim_clock:
            self._publish()

    def _on_heading(self, msg: HeadingCommand) -> None:
        self.twd, self.tws = msg.true_wind_direction, msg.true_wind_speed

    # ------------------------------------------------------------------ outputs
    def _publish(self, t: float | None = None) -> None:
        """Publish waypoint and status, stamped ``t`` (s; the periodic tick's time) or now."""
        stamp = conv.to_stamp(t) if t is not None else self.get_clock().now().to_msg()
        st = self.skipper.status(self.x, self.y, self.twd, self.tws)
        wp = st.waypoint
        if wp is not None and self.frame is not None:
            lat, lon = self.frame.to_geodetic(wp.x, wp.y)
            self.wp_pub.publish(waypoint_to_msg(wp, lat, lon, stamp))
            self.last_wp_key = (wp.index, wp.hold, self.skipper.laps)
        count = len(self.skipper.route.waypoints) if self.skipper.route is not None else 0
        self.status_pub.publish(status_to_msg(st, self.mission_name, count, self.message, stamp))


def main(args: list[str] | None = None) -> None:
    """Console entry point ``skipper``."""
    raise SystemExit(spin_node(SkipperNode, args))


if __name__ == "__main__":
    main()
