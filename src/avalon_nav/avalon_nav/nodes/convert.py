"""avalon_msgs <-> avalon_nav.core conversions used only by the navigation nodes.

Standard-message conversions (stamps, NavSatFix, TwistStamped ENU, Imu, Route) come from
``avalon_common.ros.conversions``; this module maps the navigation messages.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from avalon_common.core.ais import AisReport
from avalon_common.core.angles import wrap_2pi
from avalon_common.core.route import RouteSpec, WaypointSpec
from avalon_common.ros import conversions as conv
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_msgs.msg import (
    AvoidanceStatus,
    Contact,
    HeadingCommand,
    HealthStatus,
    MissionStatus,
    Route,
    RouterStatus,
    Waypoint,
)

from ..core.avoidance import AvoidanceDecision, Situation
from ..core.inputs import (
    FAILSAFE_COG_HEADING,
    FAILSAFE_DEAD_RECKONING,
    FAILSAFE_LAST_GOOD_WIND,
    FAILSAFE_NONE,
    FAILSAFE_SAFE,
    AvoidInputs,
    CommandInputs,
    HealthInputs,
)
from ..core.mission import Mission
from ..core.navigator import HeadingCommand as CoreHeading
from ..core.navigator import Maneuver, NavMode
from ..core.passage import PassageRouter
from ..core.replan import PlanStatus
from ..core.sailing import PointOfSail
from ..core.skipper import NavWaypoint, SkipperState, SkipperStatus
from ..core.tracker import AisFields, tracker_report
from ..core.tracker import Contact as CoreContact

NAN = math.nan

STATE = {
    SkipperState.IDLE: MissionStatus.STATE_IDLE,
    SkipperState.SAILING: MissionStatus.STATE_SAILING,
    SkipperState.HOLDING: MissionStatus.STATE_HOLDING,
    SkipperState.DONE: MissionStatus.STATE_DONE,
}

# The message has five points of sail: a close reach is reported as a beam reach.
POINT_OF_SAIL = {
    PointOfSail.IN_IRONS: HeadingCommand.POINT_OF_SAIL_IN_IRONS,
    PointOfSail.CLOSE_HAULED: HeadingCommand.POINT_OF_SAIL_CLOSE_HAULED,
    PointOfSail.CLOSE_REACH: HeadingCommand.POINT_OF_SAIL_BEAM_REACH,
    PointOfSail.BEAM_REACH: HeadingCommand.POINT_OF_SAIL_BEAM_REACH,
    PointOfSail.BROAD_REACH: HeadingCommand.POINT_OF_SAIL_BROAD_REACH,
    PointOfSail.RUNNING: HeadingCommand.POINT_OF_SAIL_RUNNING,
}

SITUATION = {
    Situation.NONE: Contact.SITUATION_NONE,
    Situation.HEAD_ON: Contact.SITUATION_HEAD_ON,
    Situation.CROSSING_GIVE_WAY: Contact.SITUATION_CROSSING_GIVE_WAY,
    Situation.CROSSING_STAND_ON: Contact.SITUATION_CROSSING_STAND_ON,
    Situation.OVERTAKING: Contact.SITUATION_OVERTAKING,
    Situation.BEING_OVERTAKEN: Contact.SITUATION_OVERTAKEN,
}


def finite_or_nan(v: float) -> float:
    """A float for a message field (NaN stays NaN)."""
    return float(v) if v is not None else NAN


def waypoint_to_msg(wp: NavWaypoint, lat: float, lon: float, stamp: Any) -> Waypoint:
    """Core waypoint (local NED) -> avalon_msgs/Waypoint (frame "map")."""
    msg = Waypoint(
        name=wp.name,
        index=int(wp.index),
        latitude=float(lat),
        longitude=float(lon),
        x=float(wp.x),
        y=float(wp.y),
        radius=float(wp.radius_m),
        leg_start_x=float(wp.leg_start_x),
        leg_start_y=float(wp.leg_start_y),
        hold=bool(wp.hold),
    )
    msg.header.stamp = stamp
    msg.header.frame_id = "map"
    return msg


def msg_to_waypoint(msg: Waypoint) -> NavWaypoint:
    """avalon_msgs/Waypoint -> core waypoint; a missing leg start means "from the mark"."""
    sx = msg.leg_start_x if math.isfinite(msg.leg_start_x) else msg.x
    sy = msg.leg_start_y if math.isfinite(msg.leg_start_y) else msg.y
    return NavWaypoint(msg.x, msg.y, msg.radius, msg.name, int(msg.index), sx, sy, bool(msg.hold))


def status_to_msg(
    st: SkipperStatus, mission_name: str, count: int, message: str, stamp: Any
) -> MissionStatus:
    """Core skipper status -> avalon_msgs/MissionStatus."""
    msg = MissionStatus()
    msg.header.stamp = stamp
    msg.state = STATE[st.state]
    msg.mission_name = mission_name
    msg.waypoint_index = int(st.index)
    msg.waypoint_count = int(count)
    msg.waypoint_name = st.waypoint.name if st.waypoint is not None else ""
    msg.distance = float(st.distance_m)
    msg.bearing = float(st.bearing_rad)
    msg.eta = float(st.eta_s)
    msg.distance_to_go = float(st.distance_to_go_m)
    msg.marks_reached = int(st.marks_reached)
    msg.message = message
    return msg


def mission_to_route_msg(mission: Mission, stamp: Any) -> Route:
    """A core mission (geodetic marks) -> avalon_msgs/Route (origin: its first mark)."""
    spec = RouteSpec(
        tuple(WaypointSpec(w.lat, w.lon, w.radius_m, w.name) for w in mission.waypoints),
        name=mission.name,
        loop=mission.loop,
        hold_at_end=mission.hold,
    )
    return conv.route_to_msg(spec, stamp)


def router_status_to_msg(
    router: PassageRouter, st: PlanStatus, arrived: bool, forecast: str, stamp: Any
) -> RouterStatus:
    """The router's state and the boat against the plan -> avalon_msgs/RouterStatus."""
    msg = RouterStatus()
    msg.header.stamp = stamp
    route = router.replanner.route
    if arrived:
        msg.state = RouterStatus.STATE_ARRIVED
    elif router.failed:
        msg.state = RouterStatus.STATE_FAILED
    else:
        msg.state = RouterStatus.STATE_ROUTING if route is not None else RouterStatus.STATE_IDLE
    d = router.destination
    msg.destination_name = d.name if d is not None else ""
    msg.destination_latitude = float(d.lat_deg) if d is not None else NAN
    msg.destination_longitude = float(d.lon_deg) if d is not None else NAN
    msg.eta = float(st.eta_s)
    msg.distance_remaining = float(st.remaining_m)
    msg.cross_track = float(st.cross_track_m)
    msg.next_replan = float(st.next_replan_s)
    msg.last_replan_reason = st.last_reason
    msg.replans = int(router.replans)
    msg.waypoint_count = len(route.waypoints) if route is not None else 0
    msg.forecast = forecast
    msg.message = router.message
    return msg


def heading_to_msg(cmd: CoreHeading, twd: float, tws: float, failsafe: int, stamp: Any) -> HeadingCommand:
    """Core heading command -> avalon_msgs/HeadingCommand (with the filtered true wind)."""
    msg = HeadingCommand()
    msg.header.stamp = stamp
    msg.heading = float(wrap_2pi(cmd.heading))
    msg.point_of_sail = POINT_OF_SAIL[cmd.point_of_sail]
    if cmd.maneuver == Maneuver.TACK:
        msg.maneuver = HeadingCommand.MANEUVER_TACK
    elif cmd.maneuver == Maneuver.JIBE:
        msg.maneuver = HeadingCommand.MANEUVER_JIBE
    elif cmd.mode == NavMode.IRONS_RECOVERY:
        msg.maneuver = HeadingCommand.MANEUVER_RECOVER_IRONS
    elif cmd.mode == NavMode.HOLD:
        msg.maneuver = HeadingCommand.MANEUVER_HOLD
    else:
        msg.maneuver = HeadingCommand.MANEUVER_NONE
    msg.tack = HeadingCommand.TACK_STARBOARD if cmd.tack >= 0 else HeadingCommand.TACK_PORT
    msg.avoidance_active = bool(cmd.avoidance_active)
    msg.target_x = float(cmd.target_x)
    msg.target_y = float(cmd.target_y)
    msg.cross_track_error = float(cmd.xtrack_m)
    msg.true_wind_direction = float(twd)
    msg.true_wind_speed = float(tws)
    msg.failsafe = int(failsafe)
    return msg


def msg_to_ais(msg: AisReportMsg, stamp_s: float) -> AisReport:
    """avalon_msgs/AisReport (SI, NaN = not available) -> core report at ``stamp_s``
    (:func:`avalon_nav.core.tracker.tracker_report`: length/beam fall back to the antenna
    dimensions when only those are given)."""
    fields = AisFields(
        mmsi=int(msg.mmsi),
        msg_type=int(msg.msg_type),
        class_b=msg.ais_class == AisReportMsg.CLASS_B,
        has_position=bool(msg.has_position),
        lat_deg=msg.latitude,
        lon_deg=msg.longitude,
        sog_mps=msg.sog,
        cog_rad=msg.cog,
        heading_rad=msg.heading,
        nav_status=int(msg.nav_status),
        length_m=msg.length,
        beam_m=msg.beam,
        dim_to_bow_m=msg.dim_to_bow,
        dim_to_stern_m=msg.dim_to_stern,
        dim_to_port_m=msg.dim_to_port,
        dim_to_starboard_m=msg.dim_to_starboard,
        name=msg.name,
    )
    return tracker_report(fields, stamp_s)


def decision_to_msg(
    dec: AvoidanceDecision,
    contacts: dict[int, CoreContact],
    now_s: float,
    own_xy: tuple,
    np_latlon: tuple,
    dropped: int,
    stamp: Any,
) -> AvoidanceStatus:
    """Core decision + tracked contacts -> avalon_msgs/AvoidanceStatus (frame "map")."""
    msg = AvoidanceStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = "map"
    msg.active = bool(dec.active)
    msg.all_blocked = bool(dec.all_blocked)
    msg.heading = float(dec.heading) if dec.active else NAN
    msg.evasive_x = float(dec.np_x) if dec.active else NAN
    msg.evasive_y = float(dec.np_y) if dec.active else NAN
    msg.evasive_latitude = float(np_latlon[0]) if dec.active else NAN
    msg.evasive_longitude = float(np_latlon[1]) if dec.active else NAN
    msg.min_cpa = float(dec.min_cpa_m)
    msg.reason = dec.reason
    msg.contacts_dropped_implausible = int(dropped)
    ox, oy = own_xy
    for a in dec.contacts:
        c = Contact()
        c.mmsi = int(a.mmsi)
        tc = contacts.get(int(a.mmsi))
        c.name = tc.name if tc is not None else ""
        c.x, c.y, c.vx, c.vy = float(a.x), float(a.y), float(a.vx), float(a.vy)
        c.radius = float(a.radius_m)
        c.distance = math.hypot(a.x - ox, a.y - oy)
        c.bearing = wrap_2pi(math.atan2(a.y - oy, a.x - ox))
        c.cpa = float(a.cpa_m)
        c.tcpa = float(a.tcpa_s)
        c.threat = int(a.threat)
        c.situation = SITUATION[a.situation]
        c.age = max(now_s - tc.t_last, 0.0) if tc is not None else NAN
        msg.contacts.append(c)
    return msg


def idle_status(reason: str, stamp: Any) -> AvoidanceStatus:
    """An inactive AvoidanceStatus that says why no decision was made (e.g. no fix yet)."""
    msg = AvoidanceStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = "map"
    msg.active = False
    msg.heading = msg.evasive_x = msg.evasive_y = NAN
    msg.evasive_latitude = msg.evasive_longitude = msg.min_cpa = NAN
    msg.reason = reason
    return msg


def implausible_count(counters: dict[str, int]) -> int:
    """Reports rejected by the tracker's plausibility filter (see core.tracker)."""
    keys: Iterable[str] = (
        "bad_mmsi",
        "not_available",
        "out_of_range",
        "sog_out_of_range",
        "position_jump",
        "own_echo",
        "too_far",
        "stale",
    )
    return int(sum(counters.get(k, 0) for k in keys))


def evasive_point(msg: AvoidanceStatus | None) -> tuple:
    """(active, x, y) from an AvoidanceStatus (inactive if None or NP not finite)."""
    if msg is None or not msg.active or not (math.isfinite(msg.evasive_x) and math.isfinite(msg.evasive_y)):
        return False, NAN, NAN
    return True, float(msg.evasive_x), float(msg.evasive_y)


def msg_to_avoid(msg: AvoidanceStatus, stamp: float) -> AvoidInputs:
    """AvoidanceStatus (received at header ``stamp`` s) -> the navigator latch's input."""
    active, x, y = evasive_point(msg)
    return AvoidInputs(stamp, active, x, y)


HEALTH_FAILSAFE = {
    HealthStatus.FAILSAFE_NONE: FAILSAFE_NONE,
    HealthStatus.FAILSAFE_GPS_DEAD_RECKONING: FAILSAFE_DEAD_RECKONING,
    HealthStatus.FAILSAFE_IMU_COG_HEADING: FAILSAFE_COG_HEADING,
    HealthStatus.FAILSAFE_WIND_LAST_GOOD: FAILSAFE_LAST_GOOD_WIND,
    HealthStatus.FAILSAFE_SAFE_SAIL: FAILSAFE_SAFE,
}
FAILSAFE_CODE = {v: k for k, v in HEALTH_FAILSAFE.items()}


def msg_to_health(msg: HealthStatus) -> HealthInputs:
    """HealthStatus -> the navigation latches' fail-safe inputs."""
    return HealthInputs(
        HEALTH_FAILSAFE.get(int(msg.failsafe), FAILSAFE_NONE),
        float(msg.dead_reckoning_latitude),
        float(msg.dead_reckoning_longitude),
        float(msg.last_good_true_wind_direction),
        float(msg.last_good_true_wind_speed),
    )


def msg_to_command(msg: HeadingCommand) -> CommandInputs:
    """HeadingCommand -> what avoidance and skipper take from it."""
    return CommandInputs(
        float(msg.true_wind_direction),
        float(msg.true_wind_speed),
        int(msg.tack),
        msg.maneuver in (HeadingCommand.MANEUVER_TACK, HeadingCommand.MANEUVER_JIBE),
    )
