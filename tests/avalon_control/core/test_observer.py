"""The surge/sway observer: the model-predicted sway, corrected towards the GPS, stays stable
where the sway is stiff (a GPS velocity fault), and is the single Euler step elsewhere."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from avalon_common.core.model import Actuators, BoatState, Environment, derivatives, load_params
from avalon_control.core.observer import VelocityObserver

PARAMS = load_params()
ENV = Environment(6.0, 0.5)
ACT = Actuators(0.02, 0.02, 0.5)
DT = 0.1


def _observer(surge: float, sway: float) -> VelocityObserver:
    obs = VelocityObserver(tau_s=1.0)
    obs.update(PARAMS, ENV, DT, surge, sway, 0.3, 0.0, 0.0, ACT)  # initialises
    return obs


def test_a_small_sway_is_one_euler_step_of_the_model() -> None:
    obs = _observer(2.0, 0.1)
    d = derivatives(PARAMS, BoatState(0.0, 0.0, 0.3, 2.0, 0.1, 0.0, 0.0), ENV, ACT, 0.0)
    surge, sway = obs.update(PARAMS, ENV, DT, math.nan, math.nan, 0.3, 0.0, 0.0, ACT)
    assert surge == 2.0 and sway == 0.1 + d[4] * DT


def test_a_stiff_sway_follows_the_model_instead_of_blowing_up() -> None:
    """From 1.5 m/s of sway (k dt = 4: one Euler step overshoots to -1.56 m/s, the next to
    +1.59, then on to 1e6 within 8 steps) the prediction follows the model's own solution to
    its equilibrium."""
    obs = _observer(2.0, 1.5)
    sways = [obs.update(PARAMS, ENV, DT, math.nan, math.nan, 0.3, 0.0, 0.0, ACT)[1] for _ in range(20)]

    def rhs(_t: float, v: np.ndarray) -> list[float]:
        return [derivatives(PARAMS, BoatState(0.0, 0.0, 0.3, 2.0, float(v[0]), 0.0, 0.0), ENV, ACT, 0.0)[4]]

    exact = solve_ivp(rhs, (0.0, 2.0), [1.5], t_eval=np.arange(1, 21) * DT, method="Radau", rtol=1e-8)
    assert abs(sways[0] - exact.y[0][0]) < 0.05  # the stiff step, sub-stepped
    assert all(abs(v) <= 1.5 for v in sways)
    assert abs(sways[-1] - exact.y[0][-1]) < 0.01  # the same equilibrium


def test_a_clock_jump_starts_again_from_the_measurement() -> None:
    """A node that switches from sim time to wall time sees a step of ~1e9 s: no prediction
    over it (sub-steps for k dt ~ 1e10 would never end), the measurement is the estimate."""
    obs = _observer(2.0, 0.1)
    assert obs.update(PARAMS, ENV, 1.8e9, 2.5, 0.05, 0.3, 0.0, 0.0, ACT) == (2.5, 0.05)
    assert obs.update(PARAMS, ENV, 1.8e9, math.nan, math.nan, 0.3, 0.0, 0.0, ACT) == (2.5, 0.05)
