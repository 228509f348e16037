"""Driver core dataclasses -> ROS messages (standard ones through avalon_common conversions)."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from avalon_common.core.frames import Attitude
from avalon_common.ros.conversions import attitude_to_imu, latlon_to_navsatfix
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_msgs.msg import Wind as WindMsg

from ..core.ais import AisReport
from ..core.cdr import msg_from_values
from ..core.imu import ImuSample
from ..core.nmea import Fix, WaterSpeed, Wind

#: Variance used for an attitude angle the sensor did not give (orientation must hold a
#: number): large enough that no consumer trusts it.
UNKNOWN_ANGLE_VAR = 1.0e6


def fix_status(quality: int) -> int:
    """GGA fix quality -> NavSatStatus status (2 = SBAS/DGPS, 4/5 = RTK -> GBAS)."""
    if quality <= 0:
        return NavSatStatus.STATUS_NO_FIX
    if quality == 2:
        return NavSatStatus.STATUS_SBAS_FIX
    if quality in (4, 5):
        return NavSatStatus.STATUS_GBAS_FIX
    return NavSatStatus.STATUS_FIX


def fix_to_navsatfix(fix: Fix, stamp: Time, uere_m: float, frame_id: str = "gps") -> NavSatFix:
    """Fix -> NavSatFix. Altitude is above the ellipsoid when the geoid separation is known,
    else above mean sea level; horizontal variance (HDOP * UERE)^2 when HDOP is known."""
    alt = fix.alt_m + fix.geoid_sep_m if not math.isnan(fix.geoid_sep_m) else fix.alt_m
    var = (fix.hdop * uere_m) ** 2 if math.isfinite(fix.hdop) and fix.hdop > 0.0 else 0.0
    return latlon_to_navsatfix(
        fix.lat_deg,
        fix.lon_deg,
        stamp,
        alt=alt,
        status=fix_status(fix.fix_quality),
        horizontal_var=var,
        frame_id=frame_id,
    )


def wind_to_msg(wind: Wind, stamp: Time, frame_id: str = "base_link") -> WindMsg:
    """MWV wind -> avalon_msgs/Wind; reference R -> APPARENT, T -> TRUE (bow-relative angle)."""
    msg = WindMsg()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.reference = WindMsg.REFERENCE_APPARENT if wind.is_apparent else WindMsg.REFERENCE_TRUE
    msg.angle = wind.angle_rad
    msg.speed = wind.speed_mps
    msg.true_direction = math.nan  # needs the heading; the navigator estimates it
    msg.true_speed = math.nan if wind.is_apparent else wind.speed_mps
    return msg


def water_speed_to_twist(ws: WaterSpeed, stamp: Time, frame_id: str = "base_link") -> TwistStamped:
    """VHW speed through water -> TwistStamped in the body frame (linear.x forward, m/s)."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x = ws.speed_mps
    return msg


def heading_to_imu(heading_rad: float, stamp: Time, heading_var: float, frame_id: str = "base_link") -> Imu:
    """A heading alone as sensor_msgs/Imu (REP-145 style): yaw valid, roll/pitch unknown
    (huge variance), rates and accelerations not provided (covariance[0] = -1)."""
    msg = attitude_to_imu(Attitude(heading=heading_rad), stamp, frame_id, orientation_var=heading_var)
    msg.orientation_covariance[0] = msg.orientation_covariance[4] = UNKNOWN_ANGLE_VAR
    msg.angular_velocity_covariance[0] = -1.0
    msg.linear_acceleration_covariance[0] = -1.0
    return msg


def imu_sample_to_msg(
    s: ImuSample,
    stamp: Time,
    orientation_var: float,
    gyro_var: float,
    accel_var: float,
    frame_id: str = "base_link",
) -> Imu:
    """ImuSample (compass/NED, FRD body) -> sensor_msgs/Imu (ENU, FLU) with covariances.

    Unknown roll/pitch are sent as 0 with `UNKNOWN_ANGLE_VAR`; unknown rates or
    accelerations as 0 with covariance[0] = -1 ("not provided", sensor_msgs/Imu rule).
    """
    roll_known = not math.isnan(s.roll_rad)
    pitch_known = not math.isnan(s.pitch_rad)
    gyro = s.gyro_rad_s
    gyro_known = not any(math.isnan(v) for v in gyro)
    yaw_rate = s.yaw_rate_rad_s
    accel = s.accel_mps2
    accel_known = not any(math.isnan(v) for v in accel)
    att = Attitude(
        heading=s.heading_rad,
        roll=s.roll_rad if roll_known else 0.0,
        pitch=s.pitch_rad if pitch_known else 0.0,
        yaw_rate=yaw_rate if not math.isnan(yaw_rate) else 0.0,
        roll_rate=gyro[0] if gyro_known else 0.0,
        pitch_rate=gyro[1] if gyro_known else 0.0,
        accel_x=accel[0] if accel_known else 0.0,
        accel_y=accel[1] if accel_known else 0.0,
        accel_z=accel[2] if accel_known else 0.0,
    )
    msg = attitude_to_imu(att, stamp, frame_id, orientation_var, gyro_var, accel_var)
    if not roll_known:
        msg.orientation_covariance[0] = UNKNOWN_ANGLE_VAR
    if not pitch_known:
        msg.orientation_covariance[4] = UNKNOWN_ANGLE_VAR
    if math.isnan(yaw_rate):
        msg.angular_velocity_covariance[0] = -1.0
    elif not gyro_known:
        # Only the yaw rate (NMEA ROT) is known: roll/pitch rates unknown.
        msg.angular_velocity_covariance[0] = msg.angular_velocity_covariance[4] = UNKNOWN_ANGLE_VAR
    if not accel_known:
        msg.linear_acceleration_covariance[0] = -1.0
    return msg


#: Leaf fields of avalon_msgs/AisReport in wire order: what `ais_values` returns.
AIS_REPORT_FIELDS = (
    "header.stamp.sec",
    "header.stamp.nanosec",
    "header.frame_id",
    "mmsi",
    "msg_type",
    "ais_class",
    "own_ship",
    "has_position",
    "latitude",
    "longitude",
    "sog",
    "cog",
    "heading",
    "rot",
    "nav_status",
    "position_accuracy",
    "name",
    "callsign",
    "ship_type",
    "length",
    "beam",
    "dim_to_bow",
    "dim_to_stern",
    "dim_to_port",
    "dim_to_starboard",
)


def stamp_parts(t_s: float) -> tuple[int, int]:
    """Seconds -> (sec, nanosec) of builtin_interfaces/Time, rounded like `to_stamp`."""
    sec = math.floor(t_s)
    nsec = int(round((t_s - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return int(sec), nsec


def ais_values(r: AisReport, sec: int, nanosec: int, frame_id: str = "earth") -> tuple:
    """Core AisReport -> leaf values of avalon_msgs/AisReport (`AIS_REPORT_FIELDS` order),
    NaN kept for "not available"; for `cdr.FastPublisher`."""
    return (
        sec,
        nanosec,
        frame_id,
        r.mmsi,
        r.msg_type,
        AisReportMsg.CLASS_A if r.ais_class == "A" else AisReportMsg.CLASS_B,
        r.own_ship,
        r.has_position,
        r.lat_deg,
        r.lon_deg,
        r.sog_mps,
        r.cog_rad,
        r.heading_rad,
        r.rot_rad_s,
        max(0, min(15, r.nav_status)),
        r.position_accuracy,
        r.name,
        r.callsign,
        max(0, min(255, r.ship_type)),
        r.length_m,
        r.beam_m,
        r.dim_to_bow_m,
        r.dim_to_stern_m,
        r.dim_to_port_m,
        r.dim_to_starboard_m,
    )


def ais_to_msg(r: AisReport, stamp: Time, frame_id: str = "earth") -> AisReportMsg:
    """Core AisReport -> avalon_msgs/AisReport (NaN kept for "not available")."""
    return msg_from_values(AisReportMsg, AIS_REPORT_FIELDS, ais_values(r, stamp.sec, stamp.nanosec, frame_id))
