"""skipper, navigator and avoidance nodes: topics in, topics out, through installed
executables (like `ros2 run`)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.core.frames import Attitude
from avalon_common.core.geodesy import LocalFrame
from avalon_common.core.route import RouteSpec, WaypointSpec
from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import COMMAND, EVENTS, LATCHED, SENSOR
from avalon_msgs.msg import (
    AisReport,
    AvoidanceStatus,
    Contact,
    HeadingCommand,
    MissionStatus,
    Route,
    Waypoint,
    Wind,
)
from rosutil import ros_node, spin_until

LAT0, LON0 = 46.5, -4.0
FRAME = LocalFrame(LAT0, LON0)


def fix_msg(node, x: float, y: float) -> NavSatFix:
    lat, lon = FRAME.to_geodetic(x, y)
    return conv.latlon_to_navsatfix(lat, lon, node.get_clock().now().to_msg())


def imu_msg(node, heading: float) -> Imu:
    return conv.attitude_to_imu(Attitude(heading=heading), node.get_clock().now().to_msg())


def vel_msg(node, cog: float, sog: float) -> TwistStamped:
    return conv.cog_sog_to_twist(cog, sog, node.get_clock().now().to_msg())


def route_msg(node, marks, radius=10.0, name="test") -> Route:
    wps = tuple(
        WaypointSpec(*FRAME.to_geodetic(x, y), radius_m=radius, name=f"m{i}")
        for i, (x, y) in enumerate(marks)
    )
    return conv.route_to_msg(
        RouteSpec(waypoints=wps, name=name, origin=(LAT0, LON0)), node.get_clock().now().to_msg()
    )


def test_skipper_node_route_passage_and_rejected_route(procs, tmp_path: Path):
    procs.run_node("avalon_nav", "skipper", "-p", "status_rate_hz:=5.0", log=tmp_path / "skipper.log")
    with ros_node("t_skipper") as (node, ex):
        wps: list = []
        sts: list = []
        node.create_subscription(Waypoint, "nav/waypoint", wps.append, LATCHED)
        node.create_subscription(MissionStatus, "mission/status", sts.append, LATCHED)
        rpub = node.create_publisher(Route, "mission/route", LATCHED)
        fpub = node.create_publisher(NavSatFix, "gps/fix", SENSOR)
        rpub.publish(route_msg(node, [(200.0, 0.0), (200.0, 200.0)]))
        assert spin_until(
            ex,
            lambda: any(s.mission_name == "test" and s.state == MissionStatus.STATE_SAILING for s in sts),
            20.0,
        ), (tmp_path / "skipper.log").read_text()

        # The boat at the origin: heading for mark 0.
        def at(x, y, index):
            def cond():
                fpub.publish(fix_msg(node, x, y))
                return bool(wps) and wps[-1].index == index

            return spin_until(ex, cond, 10.0)

        assert at(0.0, 0.0, 0)
        w = wps[-1]
        assert w.x == pytest.approx(200.0, abs=0.01) and w.y == pytest.approx(0.0, abs=0.01)
        assert sts[-1].waypoint_count == 2
        # Past the perpendicular line 30 m abeam of mark 0: mark 1 is next.
        assert at(201.0, -30.0, 1)
        assert (wps[-1].leg_start_x, wps[-1].leg_start_y) == (
            pytest.approx(200.0, abs=0.01),
            pytest.approx(0.0, abs=0.01),
        )
        # A bad route is rejected with a one-line reason; the old one stays active.
        bad = route_msg(node, [(0.0, 500.0)], radius=0.0, name="bad")
        rpub.publish(bad)
        assert spin_until(ex, lambda: bool(sts) and "rejected" in sts[-1].message, 10.0)
        assert "radius_m must be > 0" in sts[-1].message and "\n" not in sts[-1].message
        assert sts[-1].mission_name == "test" and sts[-1].waypoint_index == 1


def test_navigator_node_beats_at_the_polar_angle(procs, tmp_path: Path):
    from avalon_common.core.model import BoatParams
    from avalon_common.core.polar import load_polar

    up = load_polar(BoatParams()).best_upwind(6.0)[0]
    procs.run_node(
        "avalon_nav",
        "navigator",
        "-p",
        "lockstep:=false",
        "-p",
        f"origin_latitude:={LAT0}",
        "-p",
        f"origin_longitude:={LON0}",
        "-p",
        "rate_hz:=5.0",
        log=tmp_path / "navigator.log",
    )
    with ros_node("t_navigator") as (node, ex):
        cmds: list = []
        node.create_subscription(HeadingCommand, "nav/heading_cmd", cmds.append, COMMAND)
        wpub = node.create_publisher(Waypoint, "nav/waypoint", LATCHED)
        pubs = {
            "fix": node.create_publisher(NavSatFix, "gps/fix", SENSOR),
            "vel": node.create_publisher(TwistStamped, "gps/vel", SENSOR),
            "imu": node.create_publisher(Imu, "imu/data", SENSOR),
            "wind": node.create_publisher(Wind, "wind/apparent", SENSOR),
        }
        mark = Waypoint(name="up", index=0, x=1000.0, y=0.0, radius=10.0, leg_start_x=0.0, leg_start_y=0.0)
        mark.latitude, mark.longitude = FRAME.to_geodetic(1000.0, 0.0)
        wpub.publish(mark)
        hdg = math.radians(300.0)  # starboard tack, wind from north 6 m/s, boat stopped

        def cond():
            pubs["fix"].publish(fix_msg(node, 0.0, 0.0))
            pubs["vel"].publish(vel_msg(node, hdg, 0.0))
            pubs["imu"].publish(imu_msg(node, hdg))
            w = Wind(
                reference=Wind.REFERENCE_APPARENT,
                angle=math.radians(60.0),
                speed=6.0,
                true_direction=math.nan,
                true_speed=math.nan,
            )
            w.header.stamp = node.get_clock().now().to_msg()
            pubs["wind"].publish(w)
            return bool(cmds) and math.isfinite(cmds[-1].true_wind_speed) and cmds[-1].target_x == 1000.0

        assert spin_until(ex, cond, 20.0), (tmp_path / "navigator.log").read_text()
        c = cmds[-1]
        assert c.true_wind_speed == pytest.approx(6.0, abs=0.05)
        assert math.remainder(c.true_wind_direction, 2 * math.pi) == pytest.approx(0.0, abs=0.01)
        assert c.heading == pytest.approx(2 * math.pi - up, abs=math.radians(0.5))
        assert c.point_of_sail == HeadingCommand.POINT_OF_SAIL_CLOSE_HAULED
        assert c.tack == HeadingCommand.TACK_STARBOARD and not c.avoidance_active
        # Avoidance active: steer for NP instead.
        apub = node.create_publisher(AvoidanceStatus, "avoidance/status", COMMAND)

        def cond2():
            st = AvoidanceStatus(active=True, evasive_x=0.0, evasive_y=300.0)
            st.header.stamp = node.get_clock().now().to_msg()
            apub.publish(st)
            cond()
            return cmds[-1].avoidance_active

        assert spin_until(ex, cond2, 10.0)
        assert cmds[-1].heading == pytest.approx(math.pi / 2, abs=1e-3)
        assert (cmds[-1].target_x, cmds[-1].target_y) == (0.0, 300.0)


def test_avoidance_node_head_on_starboard_turn_and_filter(procs, tmp_path: Path):
    procs.run_node(
        "avalon_nav",
        "avoidance",
        "-p",
        "rate_hz:=4.0",
        "-p",
        f"origin_latitude:={LAT0}",
        "-p",
        f"origin_longitude:={LON0}",
        log=tmp_path / "avoidance.log",
    )
    with ros_node("t_avoidance") as (node, ex):
        sts: list = []
        node.create_subscription(AvoidanceStatus, "avoidance/status", sts.append, COMMAND)
        pubs = {
            "fix": node.create_publisher(NavSatFix, "gps/fix", SENSOR),
            "vel": node.create_publisher(TwistStamped, "gps/vel", SENSOR),
            "imu": node.create_publisher(Imu, "imu/data", SENSOR),
            "ais": node.create_publisher(AisReport, "ais/report", EVENTS),  # the topic's contract
            "hc": node.create_publisher(HeadingCommand, "nav/heading_cmd", COMMAND),
        }
        wpub = node.create_publisher(Waypoint, "nav/waypoint", LATCHED)
        mark = Waypoint(name="n", index=0, x=3000.0, y=0.0, radius=10.0, leg_start_x=0.0, leg_start_y=0.0)
        mark.latitude, mark.longitude = FRAME.to_geodetic(3000.0, 0.0)
        wpub.publish(mark)
        t0 = node.get_clock().now().nanoseconds * 1e-9

        def ship(mmsi, x, y, cog, sog, lat=None):
            r = AisReport(
                mmsi=mmsi,
                msg_type=1,
                ais_class=AisReport.CLASS_A,
                has_position=True,
                sog=sog,
                cog=cog,
                heading=math.nan,
                rot=math.nan,
                nav_status=0,
                length=50.0,
                beam=10.0,
                dim_to_bow=math.nan,
                dim_to_stern=math.nan,
                dim_to_port=math.nan,
                dim_to_starboard=math.nan,
                name="HEADON",
            )
            r.latitude, r.longitude = FRAME.to_geodetic(x, y) if lat is None else (lat, 181.0)
            r.header.stamp = node.get_clock().now().to_msg()
            return r

        def cond():
            t = node.get_clock().now().nanoseconds * 1e-9 - t0
            pubs["fix"].publish(fix_msg(node, 2.0 * t, 0.0))
            pubs["vel"].publish(vel_msg(node, 0.0, 2.0))
            pubs["imu"].publish(imu_msg(node, 0.0))
            hc = HeadingCommand(
                heading=0.0,
                tack=HeadingCommand.TACK_PORT,
                true_wind_direction=math.radians(270.0),
                true_wind_speed=6.0,
                maneuver=HeadingCommand.MANEUVER_NONE,
            )
            hc.header.stamp = node.get_clock().now().to_msg()
            pubs["hc"].publish(hc)
            pubs["ais"].publish(ship(244000001, 450.0 - 3.0 * t, 5.0, math.pi, 3.0))
            pubs["ais"].publish(ship(244000002, 0.0, 0.0, 0.0, 1.0, lat=91.0))  # "not available" position
            return bool(sts) and sts[-1].active and sts[-1].contacts_dropped_implausible > 0

        assert spin_until(ex, cond, 30.0), (tmp_path / "avoidance.log").read_text()
        st = sts[-1]
        assert 0.0 < st.heading < math.radians(90.0)  # starboard turn
        assert math.isfinite(st.evasive_x) and math.isfinite(st.evasive_latitude)
        assert [c.mmsi for c in st.contacts] == [244000001]
        c = st.contacts[0]
        assert c.situation == Contact.SITUATION_HEAD_ON and c.threat >= Contact.THREAT_MEDIUM
        assert c.name == "HEADON" and c.radius > 50.0
        assert st.min_cpa >= c.radius - 1.0
