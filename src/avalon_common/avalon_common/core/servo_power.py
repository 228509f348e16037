"""Rudder servo power: what steering costs in watts and watt-hours per day.

The servo turns a rudder against its hydrodynamic moment about the stock: the rudder's
force (the shared model's :func:`avalon_common.core.model.rudder_forces`, eq. 7-9 and 39)
times the hinge arm ``servo_hinge_arm_m``, the distance of the centre of pressure aft of
the stock. The flow pushes the rudder back towards zero angle of attack, so holding an
angle of attack ``alpha`` takes a servo torque ``sign(alpha) |F| arm`` and moving at
``rate`` takes the mechanical power ``torque * rate``. Electrical power per servo::

    P = servo_idle_w + |torque * rate| / servo_gear_efficiency

No energy is regained when the flow helps (a self-locking gearbox drives against its own
friction either way), so the load's work counts in both directions. Parameters in the
boat YAML (``avalon_common/config/avalon_boat.yaml``). Angles rad, rates rad/s, N·m, W, Wh.
"""

from __future__ import annotations

import math

import numpy as np

from .model import BoatParams, BoatState, rudder_forces, rudder_water_angle

SIDES = ("left", "right")
HOURS_PER_DAY = 24.0


def hinge_moment(params: BoatParams, state: BoatState, rudder_angle: float, side: str) -> float:
    """Servo torque that holds one rudder ("left"|"right") at ``rudder_angle`` rad in the flow
    of ``state``, N·m (+ in the direction of positive rudder angle)."""
    fx, fy, _ = rudder_forces(params, state, rudder_angle, side)
    alpha = rudder_angle - rudder_water_angle(params, state, side)
    sign = 1.0 if alpha > 0.0 else (-1.0 if alpha < 0.0 else 0.0)
    return sign * math.hypot(fx, fy) * params.servo_hinge_arm_m


def servo_power_w(params: BoatParams, torque_nm: float, rate_rps: float) -> float:
    """Electrical power of one servo delivering ``torque_nm`` at ``rate_rps``, W."""
    return params.servo_idle_w + abs(torque_nm * rate_rps) / params.servo_gear_efficiency


def steering_power_w(
    params: BoatParams,
    t: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    yaw_rate: np.ndarray,
    heel: np.ndarray,
    rudders: dict[str, np.ndarray],
) -> np.ndarray:
    """Electrical power of all servos in ``rudders`` ({side: angle rad}) over a sampled run
    (times s, body speeds m/s, yaw rate rad/s, heel rad), W per interval (len(t) - 1):
    the hinge moment at each interval's mean state and angle, the rate from the angle's
    change."""
    dt = np.diff(t)
    total = np.zeros(len(dt))
    for side, ang in rudders.items():
        rate = np.diff(ang) / np.where(dt > 0.0, dt, np.inf)
        mid = 0.5 * (ang[1:] + ang[:-1])
        torque = np.array(
            [
                hinge_moment(
                    params,
                    BoatState(0.0, 0.0, 0.0, float(u[i]), float(v[i]), float(yaw_rate[i]), float(heel[i])),
                    float(mid[i]),
                    side,
                )
                for i in range(len(dt))
            ]
        )
        total += params.servo_idle_w + np.abs(torque * rate) / params.servo_gear_efficiency
    return total


def energy_wh_per_day(t: np.ndarray, power_w: np.ndarray) -> float:
    """Mean of ``power_w`` (per interval of ``t``, s) over the run, as Wh per day."""
    dt = np.diff(t)
    span = float(np.sum(dt))
    if not span > 0.0:
        return math.nan
    return float(np.sum(power_w * dt) / span * HOURS_PER_DAY)
