import math

import numpy as np
import pytest

from avalon_common.core.frames import Attitude
from avalon_common.core.route import RouteSpec, WaypointSpec
from avalon_common.ros.conversions import (
    attitude_to_imu,
    cog_sog_to_twist,
    from_stamp,
    imu_to_attitude,
    latlon_to_navsatfix,
    msg_to_route,
    navsatfix_to_latlon,
    route_to_msg,
    to_stamp,
    twist_to_cog_sog,
)


def test_stamp_round_trip():
    for t in (0.0, 1.5, 12345.999999999, 0.1 + 0.2):
        assert from_stamp(to_stamp(t)) == pytest.approx(t, abs=1e-9)


@pytest.mark.parametrize("heading_deg", [0, 45, 90, 180, 270, 359])
def test_imu_heading_north_is_enu_yaw_90(heading_deg):
    att = Attitude(
        heading=math.radians(heading_deg),
        roll=0.1,
        pitch=-0.05,
        yaw_rate=0.2,
        accel_x=1.0,
        accel_y=0.5,
        accel_z=9.8,
    )
    msg = attitude_to_imu(att, to_stamp(1.0))
    q = msg.orientation
    # yaw in ENU = 90deg - heading (approximately, roll/pitch small)
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
    expected = math.radians(90 - heading_deg)
    assert math.cos(yaw - expected) > math.cos(0.02)
    # turning to starboard (clockwise seen from above) is negative z rate in FLU
    assert msg.angular_velocity.z == pytest.approx(-0.2)
    # gravity reads +z up in FLU for an accelerometer at rest
    assert msg.linear_acceleration.z == pytest.approx(-9.8)
    back = imu_to_attitude(msg)
    for name in ("roll", "pitch", "yaw_rate", "accel_x", "accel_y", "accel_z"):
        assert getattr(back, name) == pytest.approx(getattr(att, name), abs=1e-9)
    assert math.cos(back.heading - att.heading) == pytest.approx(1.0, abs=1e-12)


def test_imu_roll_starboard_down_positive_roll_in_flu():
    msg = attitude_to_imu(Attitude(heading=0.0, roll=0.3), to_stamp(0))
    q = msg.orientation
    roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x**2 + q.y**2))
    assert roll == pytest.approx(0.3)


def test_twist_cog_sog_both_ways():
    msg = cog_sog_to_twist(math.radians(90), 2.0, to_stamp(0))
    assert msg.twist.linear.x == pytest.approx(2.0)  # east
    assert msg.twist.linear.y == pytest.approx(0.0, abs=1e-12)
    cog, sog = twist_to_cog_sog(msg)
    assert cog == pytest.approx(math.radians(90))
    assert sog == pytest.approx(2.0)
    cog, sog = twist_to_cog_sog(cog_sog_to_twist(math.radians(200), 1.0, to_stamp(0)))
    assert cog == pytest.approx(math.radians(200))
    assert math.isnan(twist_to_cog_sog(cog_sog_to_twist(0.0, 0.0, to_stamp(0)))[0])


def test_navsatfix_both_ways_and_no_fix():
    msg = latlon_to_navsatfix(60.1, 24.9, to_stamp(2.0), horizontal_var=4.0)
    assert navsatfix_to_latlon(msg) == (60.1, 24.9)
    assert msg.position_covariance[0] == 4.0
    msg.status.status = -1
    assert navsatfix_to_latlon(msg) is None


def test_route_both_ways_with_local_coordinates():
    route = RouteSpec(
        waypoints=(
            WaypointSpec(60.0, 25.0, 20.0, "start"),
            WaypointSpec(60.01, 25.0, 15.0, "north"),
            WaypointSpec(60.01, 25.02, 30.0, "east", hold=True),
        ),
        name="test",
        loop=True,
    )
    msg = route_to_msg(route)
    assert [w.index for w in msg.waypoints] == [0, 1, 2]
    assert msg.waypoints[0].x == pytest.approx(0.0, abs=1e-6)
    assert msg.waypoints[1].x == pytest.approx(1113.0, rel=2e-3)
    assert msg.waypoints[2].y == pytest.approx(1115.0, rel=1e-2)
    assert math.isnan(msg.waypoints[0].leg_start_x)
    assert msg.waypoints[2].leg_start_x == pytest.approx(msg.waypoints[1].x)
    back = msg_to_route(msg)
    assert back.waypoints == route.waypoints
    assert back.loop and back.name == "test"
    assert np.allclose(back.origin, (60.0, 25.0))


def test_ned_velocity_twist_both_ways():
    from avalon_common.ros.conversions import ned_velocity_to_twist, twist_to_ned_velocity

    msg = ned_velocity_to_twist(1.5, -0.5, to_stamp(3.0))
    assert (msg.twist.linear.x, msg.twist.linear.y) == (-0.5, 1.5)  # ENU: x east, y north
    assert twist_to_ned_velocity(msg) == (1.5, -0.5)
    cog, sog = twist_to_cog_sog(msg)
    assert sog == pytest.approx(math.hypot(1.5, 0.5))
    assert cog == pytest.approx(math.atan2(-0.5, 1.5) % (2 * math.pi))
