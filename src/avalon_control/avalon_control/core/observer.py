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
"""

from __future__ import annotations

import math

from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, derivatives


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
        if self.surge is None or self.sway is None or self.tau_s <= 0.0:
            if have:
                self.surge, self.sway = surge_meas, sway_meas
            return (0.0 if self.surge is None else self.surge, 0.0 if self.sway is None else self.sway)
        u, v = self.surge, self.sway
        heel_ = 0.0 if math.isnan(heel) else heel
        d = derivatives(params, BoatState(0.0, 0.0, heading, u, v, yaw_rate, heel_), env, act, t)
        v_pred = v + d[4] * dt
        gain = dt / (self.tau_s + dt)
        if have:
            self.surge = u + gain * (surge_meas - u)
            self.sway = v_pred + gain * (sway_meas - v_pred)
        else:
            self.sway = v_pred
        return self.surge, self.sway
