"""Lift/drag coefficient curves of the sail and rudders, and the hull windage curves.

Foil curves (thesis fig. 9, eq. 3-4 and 7-8) cover the whole angle-of-attack range
(-pi, pi]:

* attached flow (|alpha| below stall): thin-foil lift ``c_l = a * alpha`` and a parabolic
  drag polar ``c_d = c_d0 + k * (a * alpha)^2`` (profile + induced drag);
* fully separated flow: flat plate with normal-force coefficient ``c_n = c_dmax * sin(alpha)``,
  i.e. ``c_l = c_dmax/2 * sin(2 alpha)`` and ``c_d = c_d0 + c_dmax * sin^2(alpha)``;
* the two are joined by a logistic weight ``sigma = 1/(1 + exp(-(|alpha| - alpha_stall)/w))``
  which makes the curves smooth (C-infinity), gives the lift peak just below ``alpha_stall``
  and the rapid drop after it, as in fig. 9.

``c_l`` is odd and ``c_d`` even in alpha, which keeps the model exactly mirror symmetric.
The hull windage coefficients c_X, c_Y, c_N (thesis ch. 2.3.4, "Wind") are the usual
first-harmonic shapes in the relative wind angle gamma_R.

Everything is plain ``math`` on floats: these functions sit in the simulator's hot path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class FoilCoefficients:
    """Parameters of one lift/drag curve family (all angles in rad).

    cl_slope: lift slope a of attached flow, 1/rad.
    alpha_stall_rad: centre of the attached -> separated transition.
    stall_width_rad: width w of the transition (smaller = sharper stall).
    cd0: zero-lift (profile) drag coefficient, also present when separated.
    cd_induced: k in c_d = c_d0 + k c_l^2 of attached flow (about 1/(pi AR e)).
    cd_flat: flat-plate normal-force coefficient at 90 deg (c_d at alpha = 90 deg minus c_d0).
    """

    cl_slope: float
    alpha_stall_rad: float
    stall_width_rad: float
    cd0: float
    cd_induced: float
    cd_flat: float


def foil_lift_drag(
    alpha: float, slope: float, stall: float, width: float, cd0: float, k_ind: float, cd_flat: float
) -> tuple[float, float]:
    """(c_l, c_d) at angle of attack ``alpha`` (rad, any value; wrapped to (-pi, pi]).

    Positional-argument form of :func:`lift_drag` for the model's hot path.
    """
    if alpha > _PI or alpha <= -_PI:
        alpha = _PI - (_PI - alpha) % _TWO_PI
    a_abs = alpha if alpha >= 0.0 else -alpha
    z = (a_abs - stall) / width
    # Guard the exponential; beyond +-40 widths the weight is exactly 0 or 1 in float.
    if z > 40.0:
        sig = 1.0
    elif z < -40.0:
        sig = 0.0
    else:
        sig = 1.0 / (1.0 + math.exp(-z))
    s = math.sin(alpha)
    cl_att = slope * alpha
    cl = (1.0 - sig) * cl_att + sig * cd_flat * s * math.cos(alpha)
    cd = cd0 + (1.0 - sig) * k_ind * cl_att * cl_att + sig * cd_flat * s * s
    return cl, cd


def lift_drag(alpha: float, foil: FoilCoefficients) -> tuple[float, float]:
    """(c_l, c_d) of ``foil`` at angle of attack ``alpha`` (rad), see module docstring."""
    return foil_lift_drag(
        alpha,
        foil.cl_slope,
        foil.alpha_stall_rad,
        foil.stall_width_rad,
        foil.cd0,
        foil.cd_induced,
        foil.cd_flat,
    )


def hull_wind_coefficients(gamma_r: float, cx: float, cy: float, cn: float) -> tuple[float, float, float]:
    """(c_X, c_Y, c_N) of the hull windage at relative wind angle ``gamma_r`` (rad).

    gamma_r is the direction the relative wind comes FROM, relative to the bow, + from
    starboard. With X = 1/2 rho V^2 c_X L^2 etc. (thesis, "Wind"): head wind pushes aft
    (c_X = -cx), beam wind from starboard pushes to port (c_Y = -cy) and wind on the bow
    quarter turns the bow away from the wind (c_N = -cn sin(2 gamma_r)).
    """
    c = math.cos(gamma_r)
    s = math.sin(gamma_r)
    return -cx * c, -cy * s, -2.0 * cn * s * c
