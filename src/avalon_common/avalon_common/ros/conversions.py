"""The one place where standard/Avalon messages meet core types and REP-103 frames.

Core code is NED/compass; `sensor_msgs/Imu` is ENU/FLU and `TwistStamped` is ENU, per
REP-103. Every node converts through these functions.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from avalon_msgs.msg import Route, Waypoint

from ..core.frames import (
    Attitude,
    cog_sog_to_velocity,
    compass_to_enu_yaw,
    enu_yaw_to_compass,
    quaternion_from_rpy,
    rpy_from_quaternion,
    velocity_to_cog_sog,
)
from ..core.geodesy import LocalFrame
from ..core.route import RouteSpec, WaypointSpec

NAN = math.nan


def to_stamp(t_s: float) -> Time:
    """Seconds (float, sim or wall time) -> builtin_interfaces/Time."""
    sec = math.floor(t_s)
    nsec = int(round((t_s - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


def from_stamp(stamp: Time) -> float:
    """builtin_interfaces/Time -> seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


# --- IMU -----------------------------------------------------------------------------------


def attitude_to_imu(
    att: Attitude,
    stamp: Time,
    frame_id: str = "base_link",
    orientation_var: float = 0.0,
    gyro_var: float = 0.0,
    accel_var: float = 0.0,
) -> Imu:
    """Thesis-convention attitude -> sensor_msgs/Imu (ENU orientation, FLU rates/accelerations).

    Variances (rad^2, (rad/s)^2, (m/s^2)^2) fill the covariance diagonals.
    """
    msg = Imu()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    qx, qy, qz, qw = quaternion_from_rpy(att.roll, -att.pitch, compass_to_enu_yaw(att.heading))
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = qx, qy, qz, qw
    msg.angular_velocity.x = att.roll_rate
    msg.angular_velocity.y = -att.pitch_rate
    msg.angular_velocity.z = -att.yaw_rate
    msg.linear_acceleration.x = att.accel_x
    msg.linear_acceleration.y = -att.accel_y
    msg.linear_acceleration.z = -att.accel_z
    for cov, var in (
        (msg.orientation_covariance, orientation_var),
        (msg.angular_velocity_covariance, gyro_var),
        (msg.linear_acceleration_covariance, accel_var),
    ):
        cov[0] = cov[4] = cov[8] = var
    return msg


def imu_to_attitude(msg: Imu) -> Attitude:
    """sensor_msgs/Imu (ENU/FLU) -> thesis-convention Attitude."""
    o = msg.orientation
    roll, pitch_flu, yaw = rpy_from_quaternion(o.x, o.y, o.z, o.w)
    return Attitude(
        heading=enu_yaw_to_compass(yaw),
        roll=roll,
        pitch=-pitch_flu,
        yaw_rate=-msg.angular_velocity.z,
        roll_rate=msg.angular_velocity.x,
        pitch_rate=-msg.angular_velocity.y,
        accel_x=msg.linear_acceleration.x,
        accel_y=-msg.linear_acceleration.y,
        accel_z=-msg.linear_acceleration.z,
    )


# --- GPS -----------------------------------------------------------------------------------


def cog_sog_to_twist(cog: float, sog: float, stamp: Time, frame_id: str = "earth") -> TwistStamped:
    """Course (rad compass) and speed over ground (m/s) -> TwistStamped, ENU linear velocity."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x, msg.twist.linear.y = cog_sog_to_velocity(cog, sog)
    return msg


def ned_velocity_to_twist(
    vel_north: float, vel_east: float, stamp: Time, frame_id: str = "earth"
) -> TwistStamped:
    """NED ground velocity (m/s) -> TwistStamped with the ENU linear velocity of REP-103."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x, msg.twist.linear.y = vel_east, vel_north
    return msg


def twist_to_ned_velocity(msg: TwistStamped) -> tuple[float, float]:
    """TwistStamped (ENU linear velocity) -> (vel_north, vel_east) m/s."""
    return msg.twist.linear.y, msg.twist.linear.x


def twist_to_cog_sog(msg: TwistStamped) -> tuple[float, float]:
    """TwistStamped ENU -> (COG rad compass, SOG m/s); COG NaN at zero speed."""
    return velocity_to_cog_sog(msg.twist.linear.x, msg.twist.linear.y)


def latlon_to_navsatfix(
    lat: float,
    lon: float,
    stamp: Time,
    alt: float = NAN,
    status: int = NavSatStatus.STATUS_FIX,
    horizontal_var: float = 0.0,
    frame_id: str = "gps",
) -> NavSatFix:
    """WGS84 degrees -> sensor_msgs/NavSatFix (GPS service; diagonal covariance if given)."""
    msg = NavSatFix()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.status.status = status
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = float(lat), float(lon), float(alt)
    if horizontal_var > 0.0:
        msg.position_covariance[0] = msg.position_covariance[4] = horizontal_var
        msg.position_covariance[8] = 4.0 * horizontal_var
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def navsatfix_to_latlon(msg: NavSatFix) -> tuple[float, float] | None:
    """NavSatFix -> (lat, lon) degrees, or None when the receiver reports no fix."""
    if msg.status.status < NavSatStatus.STATUS_FIX or not (
        math.isfinite(msg.latitude) and math.isfinite(msg.longitude)
    ):
        return None
    return msg.latitude, msg.longitude


# --- Route -----------------------------------------------------------------------------------


def route_to_msg(route: RouteSpec, stamp: Time | None = None) -> Route:
    """Core RouteSpec -> avalon_msgs/Route, with local NED x/y of every mark."""
    msg = Route()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = "map"
    msg.name = route.name
    lat0, lon0 = route.origin_or_first()
    msg.origin_latitude, msg.origin_longitude = lat0, lon0
    msg.loop, msg.hold_at_end = route.loop, route.hold_at_end
    frame = LocalFrame(lat0, lon0)
    prev: tuple[float, float] | None = None
    for i, wp in enumerate(route.waypoints):
        x, y = frame.to_ned(wp.latitude, wp.longitude)
        w = Waypoint(
            name=wp.name,
            index=i,
            latitude=wp.latitude,
            longitude=wp.longitude,
            x=x,
            y=y,
            radius=wp.radius_m,
            hold=wp.hold,
        )
        w.header.frame_id = "map"
        w.leg_start_x, w.leg_start_y = prev if prev is not None else (NAN, NAN)
        msg.waypoints.append(w)
        prev = (x, y)
    return msg


def msg_to_route(msg: Route) -> RouteSpec:
    """avalon_msgs/Route -> core RouteSpec (geodetic marks are authoritative)."""
    origin = (msg.origin_latitude, msg.origin_longitude)
    return RouteSpec(
        waypoints=tuple(
            WaypointSpec(
                latitude=w.latitude, longitude=w.longitude, radius_m=w.radius, name=w.name, hold=w.hold
            )
            for w in msg.waypoints
        ),
        name=msg.name,
        loop=msg.loop,
        hold_at_end=msg.hold_at_end,
        origin=origin if all(math.isfinite(v) for v in origin) else None,
    )
