"""avoidance: AIS contact tracking and velocity-obstacle collision avoidance (thesis ch. 5),
a thin shell around avalon_nav.core.tracker.ContactTracker and
avalon_nav.core.avoidance.Avoidance.

Subscribes: ``ais/report`` (avalon_msgs/AisReport), ``ais/own_ship`` (our own transponder:
its MMSI is never a contact), ``gps/fix`` (NavSatFix), ``gps/vel`` (TwistStamped ENU),
``imu/data`` (Imu), ``nav/waypoint`` (Waypoint, LATCHED), ``nav/heading_cmd``
(HeadingCommand: filtered true wind, tack, manoeuvre in progress) and ``mission/route``
(Route, LATCHED: map origin). Publishes ``avoidance/status`` (AvoidanceStatus) at ``rate_hz``.

The preferred heading is what the route alone asks for (bearing to the waypoint, or the
polar beat/run angle on the current tack); the evasive heading is chosen among sailable
headings at polar speed (see core.avoidance for the VO, COLREG and NP rules). No new
decision is taken while the navigator reports a tack or jibe.

Run: ``ros2 run avalon_nav avoidance --ros-args -p use_sim_time:=true``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros import conversions as conv
from avalon_common.ros.node import (
    BOAT_PARAMS_FIXED,
    ORIGIN_FIXED,
    AvalonNode,
    PeriodicTick,
    declare_lockstep_inputs,
    spin_node,
)
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, EVENTS, LATCHED, SENSOR
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_msgs.msg import AvoidanceStatus, HeadingCommand, Route, Waypoint

from ..core.avoidance import Avoidance, AvoidanceParams
from ..core.inputs import AvoidanceLatch, FrameKeeper, TickedInput, avoidance_step
from ..core.skipper import NavWaypoint
from ..core.tracker import ContactTracker, TrackerParams
from .convert import (
    decision_to_msg,
    idle_status,
    implausible_count,
    msg_to_ais,
    msg_to_command,
    msg_to_waypoint,
)
from .skipper import load_polar_param

NAN = math.nan

AVOID_PARAMS = (
    ("own_radius_m", "own boat radius, m", (0.5, 50.0)),
    ("safety_margin_m", "distance kept beyond both hulls, m", (0.0, 2000.0)),
    ("selection_margin", "evasive velocity should clear R times this", (1.0, 3.0)),
    ("clear_margin", "the route must clear R times this to end avoidance", (1.0, 3.0)),
    ("horizon_s", "time horizon T_h, s (0 = derived from the dynamics)", (0.0, 3600.0)),
    ("turn_rate_rad_s", "boat's maximum turn rate for T_h, rad/s", (0.01, 2.0)),
    ("heading_step_rad", "candidate heading resolution, rad", (0.005, 0.5)),
)
TRACK_PARAMS = (
    ("max_speed_mps", "plausibility: fastest believable contact, m/s", (1.0, 100.0)),
    ("own_echo_radius_m", "a contact this close to us is our own echo, m", (0.0, 200.0)),
    ("max_range_m", "contacts farther than this are implausible, m", (1000.0, 1e7)),
    ("timeout_factor", "drop a contact after this many expected report intervals", (1.0, 100.0)),
    ("min_timeout_s", "... but not before this, s", (1.0, 3600.0)),
)


class AvoidanceNode(AvalonNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("avoidance", **kwargs)
        d = self.declare
        self.rate_hz = d("rate_hz", 1.0, "decision rate, Hz", (0.1, 20.0))
        self.frame = FrameKeeper(
            d("origin_latitude", NAN, "deg, map origin (NaN = from mission/route)", read_only=ORIGIN_FIXED),
            d("origin_longitude", NAN, "deg, map origin (NaN = from mission/route)", read_only=ORIGIN_FIXED),
        )
        own_mmsi = d("own_mmsi", 0, "our MMSI (0 = learn it from ais/own_ship)", (0, 999_999_999))
        boat = d(
            "boat_params",
            "",
            "boat parameter YAML for the polar ('' = defaults)",
            read_only=BOAT_PARAMS_FIXED,
        )
        ap = AvoidanceParams()
        av_values = {}
        for name, desc, rng in AVOID_PARAMS:
            default = 0.0 if name == "horizon_s" else float(getattr(ap, name))
            av_values[name] = d(name, default, desc, rng)
        tp = TrackerParams(own_mmsi=own_mmsi or None)
        tr_values = {name: d(name, float(getattr(tp, name)), desc, rng) for name, desc, rng in TRACK_PARAMS}
        self.avoidance = Avoidance(load_polar_param(boat), self._avoid_params(ap, av_values))
        self.tracker_params = replace(tp, **tr_values)
        self.tracker: ContactTracker | None = None
        self.latch = AvoidanceLatch(self.frame)
        self.waypoint_in: TickedInput[NavWaypoint] = TickedInput()
        self.own = self.latch.own
        self.pub = self.create_publisher(AvoidanceStatus, "avoidance/status", COMMAND_DURABLE)
        self.create_subscription(AisReportMsg, "ais/report", self._on_ais, EVENTS)
        self.create_subscription(AisReportMsg, "ais/own_ship", self._on_own_ais, EVENTS)
        self.create_subscription(NavSatFix, "gps/fix", self._on_fix, SENSOR)
        self.create_subscription(TwistStamped, "gps/vel", self._on_vel, SENSOR)
        self.create_subscription(Imu, "imu/data", self._on_imu, SENSOR)
        self.create_subscription(Waypoint, "nav/waypoint", self._on_waypoint, LATCHED)
        self.inputs = declare_lockstep_inputs(self)
        self.create_subscription(
            HeadingCommand,
            "nav/heading_cmd",
            self.inputs.wrap("nav/heading_cmd", self._on_heading),
            self.inputs.qos("nav/heading_cmd", COMMAND),
        )
        self.create_subscription(Route, "mission/route", self._on_route, LATCHED)
        self.tick = PeriodicTick(self, self.rate_hz, self._tick, self.inputs)
        self.on_parameters(
            self._apply_parameters,
            [
                "rate_hz",
                "own_mmsi",
                *(name for name, _, _ in AVOID_PARAMS),
                *(name for name, _, _ in TRACK_PARAMS),
            ],
        )
        self._ensure_tracker()

    # ------------------------------------------------------------------ parameters
    @staticmethod
    def _avoid_params(base: AvoidanceParams, values: dict) -> AvoidanceParams:
        v = dict(values)
        if "horizon_s" in v:
            v["horizon_s"] = float(v["horizon_s"]) if float(v["horizon_s"]) > 0.0 else NAN
        return replace(base, **{k: float(x) for k, x in v.items()})

    def _apply_parameters(self, changed: dict) -> None:
        av = {k: v for k, v in changed.items() if k in {n for n, _, _ in AVOID_PARAMS}}
        if av:
            self.avoidance.params = self._avoid_params(self.avoidance.params, av)
            self.avoidance._cand_cache.clear()
        tr = {k: float(v) for k, v in changed.items() if k in {n for n, _, _ in TRACK_PARAMS}}
        if "own_mmsi" in changed:
            tr["own_mmsi"] = int(changed["own_mmsi"]) or None
        if tr:
            self.tracker_params = replace(self.tracker_params, **tr)
            if self.tracker is not None:
                self.tracker.params = self.tracker_params
        if "rate_hz" in changed and float(changed["rate_hz"]) != self.rate_hz:
            self.rate_hz = float(changed["rate_hz"])
            self.tick.set_rate(self.rate_hz)

    # ------------------------------------------------------------------ inputs
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _ensure_tracker(self) -> None:
        if self.frame.frame is None:
            return
        if self.tracker is None:
            self.tracker = ContactTracker(self.frame.frame, self.tracker_params)
        elif self.tracker.frame is not self.frame.frame:
            self.tracker.set_frame(self.frame.frame)

    def _on_route(self, msg: Route) -> None:
        lat, lon = msg.origin_latitude, msg.origin_longitude
        if not (math.isfinite(lat) and math.isfinite(lon)) and msg.waypoints:
            lat, lon = msg.waypoints[0].latitude, msg.waypoints[0].longitude
        if math.isfinite(lat) and math.isfinite(lon) and self.frame.from_route(lat, lon):
            self._ensure_tracker()

    def _on_waypoint(self, msg: Waypoint) -> None:
        if self.frame.from_waypoint(msg.latitude, msg.longitude, msg.x, msg.y):
            self._ensure_tracker()
        self.waypoint_in.offer(conv.from_stamp(msg.header.stamp), msg_to_waypoint(msg))

    def _on_heading(self, msg: HeadingCommand) -> None:
        self.latch.command = msg_to_command(msg)

    def _on_fix(self, msg: NavSatFix) -> None:
        ll = conv.navsatfix_to_latlon(msg)
        if ll is None:
            return
        self.own.lat, self.own.lon = ll
        self.own.t_fix = conv.from_stamp(msg.header.stamp)
        if self.frame.frame is None:
            # No map yet: contacts still need a frame; the route's will replace it.
            self.frame._set(ll[0], ll[1], "fix")
            self._ensure_tracker()

    def _on_vel(self, msg: TwistStamped) -> None:
        self.own.cog, self.own.sog = conv.twist_to_cog_sog(msg)

    def _on_imu(self, msg: Imu) -> None:
        self.own.heading = conv.imu_to_attitude(msg).heading

    def _on_own_ais(self, msg: AisReportMsg) -> None:
        if self.tracker_params.own_mmsi != int(msg.mmsi) and msg.mmsi:
            self.tracker_params = replace(self.tracker_params, own_mmsi=int(msg.mmsi))
            if self.tracker is not None:
                self.tracker.params = self.tracker_params
            self.get_logger().info(f"own MMSI {msg.mmsi} from ais/own_ship")

    def _on_ais(self, msg: AisReportMsg) -> None:
        if msg.own_ship or self.tracker is None:
            return
        self.tracker.update(msg_to_ais(msg, conv.from_stamp(msg.header.stamp)))

    # ------------------------------------------------------------------ tick
    def _tick(self, t: float) -> None:
        # every tick publishes, also without a decision: the status says why, and a lockstep
        # simulator waiting for this node's tick (lockstep_topics) is answered
        wp = self.waypoint_in.take(t)
        if wp is not None:
            self.latch.waypoint = wp
        step = avoidance_step(self.latch, self.tracker, self.avoidance, t)
        dec = step.decision
        if dec is None or self.tracker is None:
            self.pub.publish(idle_status(step.idle, conv.to_stamp(t)))
            return
        np_ll = self.frame.to_geodetic(dec.np_x, dec.np_y)
        contacts = {c.mmsi: c for c in self.tracker.contacts(t)}
        self.pub.publish(
            decision_to_msg(
                dec,
                contacts,
                t,
                (step.x, step.y),
                np_ll,
                implausible_count(self.tracker.counters),
                conv.to_stamp(t),
            )
        )


def main(args: list[str] | None = None) -> None:
    """Console entry point ``avoidance``."""
    raise SystemExit(spin_node(AvoidanceNode, args))


if __name__ == "__main__":
    main()
