"""NED/FRD (thesis, compass) <-> ENU/FLU (REP-103) attitude math, pure Python.

Compass heading psi: radians clockwise from north. NED roll phi: + = starboard side down;
NED pitch theta: + = bow up. In ENU/FLU the same attitude has yaw = pi/2 - psi (counter-
clockwise from east), roll = phi (a + rotation about the forward axis lowers the starboard
side in both), pitch = -theta (FLU's y axis points to port).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .angles import wrap_2pi, wrap_pi


@dataclass(frozen=True)
class Attitude:
    """Attitude and rates in the thesis convention (radians, rad/s, m/s^2, body FRD)."""

    heading: float  # compass [0, 2pi)
    roll: float = 0.0  # + starboard down
    pitch: float = 0.0  # + bow up
    yaw_rate: float = 0.0  # + turning to starboard
    roll_rate: float = 0.0
    pitch_rate: float = 0.0
    accel_x: float = 0.0  # forward
    accel_y: float = 0.0  # starboard
    accel_z: float = 0.0  # down


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll) (3-2-1 Euler angles, rad).

    The formula holds in any right-handed pair of frames: FLU body in ENU (REP-103) as
    well as FRD body in NED (the IMU's convention).
    """
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def rpy_from_quaternion(
    x: float, y: float, z: float, w: float, min_norm: float = 0.0
) -> tuple[float, float, float]:
    """(roll, pitch, yaw) rad, inverse of :func:`quaternion_from_rpy`.

    Normalises the quaternion first; raises ValueError when its norm is not above ``min_norm``.
    Roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].
    """
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > min_norm:
        raise ValueError("zero-length orientation quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def compass_to_enu_yaw(heading: float) -> float:
    """Compass heading (cw from north) -> ENU yaw (ccw from east), (-pi, pi]."""
    return wrap_pi(math.pi / 2 - heading)


def enu_yaw_to_compass(yaw: float) -> float:
    """ENU yaw (ccw from east) -> compass heading [0, 2pi)."""
    return wrap_2pi(math.pi / 2 - yaw)


def velocity_to_cog_sog(v_east: float, v_north: float) -> tuple[float, float]:
    """ENU ground velocity (m/s) -> (course over ground rad compass, speed m/s).

    COG is NaN when the speed is exactly zero (the direction is undefined).
    """
    sog = math.hypot(v_east, v_north)
    cog = wrap_2pi(math.atan2(v_east, v_north)) if sog > 0.0 else math.nan
    return cog, sog


def cog_sog_to_velocity(cog: float, sog: float) -> tuple[float, float]:
    """(COG rad compass, SOG m/s) -> ENU ground velocity (v_east, v_north) m/s."""
    if not math.isfinite(cog):
        return (0.0, 0.0) if sog == 0.0 else (math.nan, math.nan)
    return sog * math.sin(cog), sog * math.cos(cog)
