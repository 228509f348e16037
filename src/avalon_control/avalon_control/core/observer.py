"""Surge/sway estimate for the model inversion from GPS velocity and the boat model.

The rudder's apparent water angle (eq. 24) depends one to one on the sway speed, and GPS
velocity noise (a few cm/s) would jitter the inverted rudder by a degree or more. A plain
low-pass filter lags: after a turn the sway decays over seconds, the filtered value trails
it and the inversion is biased exactly when it matters. So the sway is estimated by a
complementary observer: predicted with the shared model's sway acceleration
(:func:`avalon_common.core.model.derivatives`, at the estimated state with the measured
actuators and the estimated wind), corrected towards the GPS value with time constant
``tau_s``. Surge is only low-passed (the water angle is insensitive to small surge
errors, and the model cannot know e.g. a motor's thrust).

The sway is stiff: its damping rate k = -d(dv/dt)/dv grows with |v| (at 2 m/s of surge
and dt = 0.1 s: k dt = 0.36 at 0.1 m/s of sway, 1.4 at 0.5 m/s, 2.6 at 1 m/s). One explicit
Euler step overshoots the equilibrium beyond k dt = 1 and is unstable beyond 2: a GPS
velocity fault (a random walk: metres per second of sway) once drove the estimate there and
on to 1e210 m/s. So the prediction measures k by a difference and, where k dt >
``STABLE_STEP``, takes Euler sub-steps of k h <= ``SUB_STEP``; below it, one Euler step.
"""

from __future__ import annotations

import math

from avalon_common.core.model import (
    Actuators,
    BoatParams,
    BoatState,
    Environment,
    sway_acceleration_fn,
)

STABLE_STEP = 1.0
"""Largest k dt taken as one explicit Euler step of the sway (beyond it the step crosses
the equilibrium; beyond 2 it is unstable)."""
SUB_STEP = 0.25
"""k h of each sub-step where the sway is stiffer (accurate to a few per cent)."""
SWAY_DIFF_MPS = 1e-3
"""Sway step of the difference that measures the damping rate k, m/s."""
MAX_SUB_STEPS = 100
"""Sub-steps per prediction at most (stable up to k = 2000/s at dt = 0.1 s: a sway of tens
of m/s, far beyond any boat)."""
MAX_STEP_S = 1.0
"""A longer step (a clock jump, a pause) starts the estimate again from the measurement."""


class VelocityObserver:
    """Body-frame (surge, sway) estimate, m/s, over ground."""

    def __init__(self, tau_s: float = 1.0) -> None:
        self.tau_s = tau_s
        self.surge: float | None = None
        self.sway: float | None = None

    def reset(self) -> None:
        """Forget the estimate; the next measurement initialises it."""
        self.surge = None
        self.sway = None

    def update(
        self,
        params: BoatParams,
        env: Environment,
        dt: float,
        surge_meas: float,
        sway_meas: float,
        heading: float,
        yaw_rate: float,
        heel: float,
        act: Actuators,
        t: float = 0.0,
    ) -> tuple[float, float]:
        """Advance the estimate by ``dt`` s and correct it with the measured surge/sway (m/s;
        NaN = no new measurement, predict only). Returns (surge, sway), m/s."""
        have = not (math.isnan(surge_meas) or math.isnan(sway_meas))
        if self.surge is None or self.sway is None or self.tau_s <= 0.0 or not 0.0 < dt <= MAX_STEP_S:
            if have:
                self.surge, self.sway = surge_meas, sway_meas
            return (0.0 if self.surge is None else self.surge, 0.0 if self.sway is None else self.sway)
        u, v = self.surge, self.sway
        heel_ = 0.0 if math.isnan(heel) else heel
        state = BoatState(0.0, 0.0, heading, u, v, yaw_rate, heel_)
        v_pred = _predict_sway(params, state, env, act, t, dt)
        gain = dt / (self.tau_s + dt)
        if have:
            self.surge = u + gain * (surge_meas - u)
            self.sway = v_pred + gain * (sway_meas - v_pred)
        else:
            self.sway = v_pred
        return self.surge, self.sway


def _predict_sway(
    params: BoatParams, state: BoatState, env: Environment, act: Actuators, t: float, dt: float
) -> float:
    """The sway ``dt`` s on from ``state`` (m/s): one Euler step of the model's sway
    acceleration, or stable sub-steps where the sway is stiff (module docstring)."""
    v = state.v
    # the sway acceleration alone (equal bit for bit to derivatives()[4], without the others)
    sway_accel = sway_acceleration_fn(params, state, env, act, t)
    accel = sway_accel(v)
    stiffness = -(sway_accel(v + SWAY_DIFF_MPS) - accel) / SWAY_DIFF_MPS  # 1/s
    if not stiffness * dt > STABLE_STEP:
        return v + accel * dt
    n = min(math.ceil(stiffness * dt / SUB_STEP), MAX_SUB_STEPS)
    h = dt / n
    for k in range(n):
        v += (accel if k == 0 else sway_accel(v)) * h
    return v
