"""Simulator records (avalon_sim.core) -> ROS messages, and service requests -> faults.

Standard-message frame conversions (ENU IMU orientation, ENU twist, NavSatFix) go through
avalon_common.ros.conversions; this module only maps the simulator's own records.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from avalon_common.core.ais import AisReport
from avalon_common.core.frames import Attitude
from avalon_common.ros import conversions as conv
from avalon_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from avalon_msgs.msg import ActuatorState, SimTruth, Wind
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_msgs.srv import InjectFault
from avalon_sim.core.samples import (
    ActuatorCommand,
    ActuatorStateSample,
    GpsFix,
    GpsVel,
    ImuSample,
    WindSample,
)
from avalon_sim.core.sensors import SensorsConfig
from avalon_sim.core.simulation import Truth

NAN = math.nan

KIND_NAMES = {
    InjectFault.Request.KIND_FREEZE: "freeze",
    InjectFault.Request.KIND_RANDOM_WALK: "random_walk",
    InjectFault.Request.KIND_ZERO: "zero",
    InjectFault.Request.KIND_DROPOUT: "dropout",
    InjectFault.Request.KIND_RUDDER_BLOCKED: "rudder_blocked",
    InjectFault.Request.KIND_NODE_KILL: "node_kill",
}


def gps_fix(s: GpsFix, cfg: SensorsConfig) -> NavSatFix:
    """GpsFix -> sensor_msgs/NavSatFix (per-axis variance from the reported accuracy)."""
    var = s.horizontal_std_m**2 if math.isfinite(s.horizontal_std_m) else 0.0
    return conv.latlon_to_navsatfix(
        s.lat,
        s.lon,
        conv.to_stamp(s.stamp),
        alt=s.alt,
        status=NavSatStatus.STATUS_FIX if s.valid else NavSatStatus.STATUS_NO_FIX,
        horizontal_var=var,
    )


def gps_vel(s: GpsVel) -> TwistStamped:
    """GpsVel -> geometry_msgs/TwistStamped, ENU linear velocity over ground."""
    return conv.ned_velocity_to_twist(s.vel_north, s.vel_east, conv.to_stamp(s.stamp))


def imu(s: ImuSample, cfg: SensorsConfig) -> Imu:
    """ImuSample -> sensor_msgs/Imu (ENU orientation, FLU rates and specific force)."""
    c = cfg.imu
    att = Attitude(
        heading=s.heading,
        roll=s.roll,
        pitch=s.pitch,
        yaw_rate=s.yaw_rate,
        accel_x=s.accel_x,
        accel_y=s.accel_y,
        accel_z=s.accel_z,
    )
    return conv.attitude_to_imu(
        att,
        conv.to_stamp(s.stamp),
        orientation_var=max(c.heading_noise, c.roll_noise, c.pitch_noise) ** 2,
        gyro_var=c.yaw_rate_noise**2,
        accel_var=c.accel_noise**2,
    )


def wind(s: WindSample) -> Wind:
    """WindSample -> avalon_msgs/Wind (apparent; true fields unknown)."""
    msg = Wind()
    msg.header.stamp = conv.to_stamp(s.stamp)
    msg.header.frame_id = "base_link"
    msg.reference = Wind.REFERENCE_APPARENT
    msg.angle, msg.speed = s.angle, s.speed
    msg.true_direction = msg.true_speed = NAN
    return msg


def actuator_state(s: ActuatorStateSample) -> ActuatorState:
    """ActuatorStateSample -> avalon_msgs/ActuatorState."""
    msg = ActuatorState()
    msg.header.stamp = conv.to_stamp(s.stamp)
    msg.rudder_left, msg.rudder_right, msg.sail = s.rudder_left, s.rudder_right, s.sail
    msg.rudder_left_target = s.cmd_rudder_left
    msg.rudder_right_target = s.cmd_rudder_right
    msg.sail_target = s.cmd_sail
    msg.failsafe_active = False
    return msg


def ais_report(s: AisReport) -> AisReportMsg:
    """Core AisReport -> avalon_msgs/AisReport (antenna assumed amidships)."""
    msg = AisReportMsg()
    msg.header.stamp = conv.to_stamp(s.stamp)
    msg.header.frame_id = "earth"
    msg.mmsi = s.mmsi
    msg.msg_type = s.msg_type
    msg.ais_class = AisReportMsg.CLASS_A if s.ais_class == "A" else AisReportMsg.CLASS_B
    msg.own_ship = False
    msg.has_position = s.msg_type in (1, 2, 3, 18, 19)
    msg.latitude, msg.longitude = s.lat_deg, s.lon_deg
    msg.sog, msg.cog, msg.heading, msg.rot = s.sog_mps, s.cog_rad, s.heading_rad, s.rot_rad_s
    msg.nav_status = s.nav_status if 0 <= s.nav_status <= 15 else AisReportMsg.NAV_NOT_DEFINED
    msg.position_accuracy = msg.has_position
    msg.name = s.name
    msg.callsign = ""
    msg.ship_type = s.ship_type if s.ship_type >= 0 else 0
    msg.length, msg.beam = s.length_m, s.beam_m
    half_l, half_b = s.length_m / 2.0, s.beam_m / 2.0
    msg.dim_to_bow = msg.dim_to_stern = half_l
    msg.dim_to_port = msg.dim_to_starboard = half_b
    return msg


def sim_truth(tr: Truth, step: int, lockstep_timeouts: int, rtf: float) -> SimTruth:
    """Truth -> avalon_msgs/SimTruth."""
    msg = SimTruth()
    msg.header.stamp = conv.to_stamp(tr.t)
    msg.header.frame_id = "map"
    msg.step = step
    s = tr.state
    msg.x, msg.y, msg.latitude, msg.longitude = s.x, s.y, tr.lat, tr.lon
    msg.heading, msg.u, msg.v, msg.yaw_rate, msg.heel = s.heading, s.u, s.v, s.yaw_rate, s.heel
    msg.sog, msg.cog = tr.sog, tr.cog
    a = tr.actuators
    msg.rudder_left, msg.rudder_right, msg.sail = a.rudder_left, a.rudder_right, a.sail
    f = tr.forces
    msg.force_sail, msg.force_rudder_left, msg.force_rudder_right = (
        list(f.sail),
        list(f.rudder_left),
        list(f.rudder_right),
    )
    msg.force_damping, msg.force_current, msg.force_wind = (list(f.damping), list(f.current), list(f.wind))
    msg.force_waves, msg.force_total = list(f.waves), list(f.total)
    e = tr.environment
    msg.true_wind_speed, msg.true_wind_direction = e.true_wind_speed, e.true_wind_dir
    msg.apparent_wind_speed, msg.apparent_wind_angle = f.apparent_wind_speed, f.apparent_wind_angle
    msg.alpha_sail = f.alpha_sail
    msg.current_speed, msg.current_direction = e.current_speed, e.current_dir
    msg.wave_height, msg.wave_period, msg.wave_direction = e.wave_height, e.wave_period, e.wave_dir
    msg.lockstep_timeouts = lockstep_timeouts
    msg.real_time_factor = rtf
    msg.ship_mmsi = [sh.mmsi for sh in tr.ships]
    msg.ship_x = [sh.x for sh in tr.ships]
    msg.ship_y = [sh.y for sh in tr.ships]
    msg.ship_course = [sh.course for sh in tr.ships]
    msg.ship_speed = [sh.speed for sh in tr.ships]
    return msg


def command(msg: ActuatorCommandMsg) -> ActuatorCommand:
    """avalon_msgs/ActuatorCommand -> core ActuatorCommand."""
    return ActuatorCommand(msg.rudder_left, msg.rudder_right, msg.sail)


def stamp_s(stamp: Time) -> float:
    """builtin_interfaces/Time -> seconds."""
    return conv.from_stamp(stamp)
