"""Yaw-rate stability residual (eq. 26-28) with an injected predictor, plus one test with
the shared boat model."""
from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_health.core.common import HealthError
from avalon_health.core.stability import (StabilityConfig, StabilityMonitor, YawInputs,
                                          model_yaw_predictor, true_wind_from_apparent,
                                          yaw_inputs_from_measurements)

B, TAU, DT = 0.5, 1.5, 0.1   # first-order yaw model: r' = (B * rudder - r) / TAU


def linear_predictor(x: YawInputs, t: float, dt: float) -> float:
    """Eq. 26 for the linear test boat: r + N/I_z dt."""
    d = 0.5 * (x.rudder_left + x.rudder_right)
    return x.yaw_rate + dt * (B * d - x.yaw_rate) / TAU


def inputs(r: float, rudder: float) -> YawInputs:
    return YawInputs(heading=1.0, u=2.0, v=0.0, yaw_rate=r, true_wind_speed=5.0,
                     true_wind_dir=0.0, rudder_left=rudder, rudder_right=rudder, sail=0.3)


def simulate(config: StabilityConfig, disturbance_from: float = math.inf,
             disturbance_to: float = math.inf, rudder_lost_from: float = math.inf,
             duration: float = 200.0, seed: int = 0):
    """Linear boat under a sinusoidal rudder command, process and IMU noise. From
    ``disturbance_from`` an unmodelled yaw moment (1 rad/s^2 at 0.3 Hz, e.g. broaching);
    from ``rudder_lost_from`` the rudders have no effect. Returns (times, flags, monitor)."""
    rng = np.random.default_rng(seed)
    mon = StabilityMonitor(linear_predictor, config)
    r = 0.0
    times, flags, esi = [], [], []
    for k in range(int(duration / DT)):
        t = k * DT
        cmd = 0.3 * math.sin(2 * math.pi * t / 8.0)
        eff = 0.0 if t >= rudder_lost_from else cmd
        acc = (B * eff - r) / TAU + rng.normal(0.0, 0.02)
        if disturbance_from <= t < disturbance_to:
            acc += 1.0 * math.sin(2 * math.pi * 0.3 * t)
        r += DT * acc
        meas = r + rng.normal(0.0, 0.01)
        mon.update(t, inputs(meas, cmd), meas)
        times.append(t)
        flags.append(mon.unstable)
        esi.append(mon.e_si)
    return np.array(times), np.array(flags), np.array(esi), mon


def test_nominal_noisy_yaw_never_flags():
    for h in (1, 10):
        t, flags, esi, _ = simulate(StabilityConfig(horizon_steps=h), duration=1200.0, seed=h)
        assert not flags.any()
        assert np.nanmax(esi) < 0.5 * StabilityConfig().threshold_rad_s


def test_unmodelled_yaw_moment_raises_the_flag_and_it_clears_after():
    t, flags, esi, mon = simulate(StabilityConfig(horizon_steps=1), disturbance_from=60.0,
                                  disturbance_to=120.0, duration=160.0)
    assert not flags[t < 60.0].any()
    first = t[flags][0]
    assert 60.0 < first < 66.0          # within about one window of the onset
    assert not flags[-1]                # the disturbance ended: flag down again
    assert np.nanmax(esi[(t > 70) & (t < 120)]) > StabilityConfig().threshold_rad_s


def test_lost_rudder_effect_needs_the_chained_prediction():
    # one-step (eq. 26 as is): the missing rudder moment is too small per 0.1 s step
    t, flags1, esi1, _ = simulate(StabilityConfig(horizon_steps=1), rudder_lost_from=100.0)
    # ten chained steps (1 s): the error accumulates and the flag goes up
    t, flags10, esi10, _ = simulate(StabilityConfig(horizon_steps=10), rudder_lost_from=100.0)
    assert not flags1.any()
    assert not flags10[t < 100.0].any() and flags10[t > 110.0].any()
    assert np.nanmax(esi10[t > 100]) > 2.5 * np.nanmax(esi1[t > 100])


def test_e_si_is_the_mean_absolute_error_over_the_window():
    # predictor always 0.1 rad/s too high: e_SI = 0.1 exactly, bias = -0.1
    mon = StabilityMonitor(lambda x, t, dt: x.yaw_rate + 0.1,
                           StabilityConfig(window_s=2.0, min_samples=5, horizon_steps=1))
    for k in range(50):
        mon.update(k * DT, inputs(0.0, 0.0), 0.0)
    st = mon.status()
    assert st.e_si == pytest.approx(0.1) and st.bias == pytest.approx(-0.1)
    assert st.unstable and st.n == 21   # samples within the last 2 s


def test_gap_in_the_imu_resets_the_window():
    mon = StabilityMonitor(lambda x, t, dt: x.yaw_rate + 0.1,
                           StabilityConfig(min_samples=5, horizon_steps=1))
    for k in range(20):
        mon.update(k * DT, inputs(0.0, 0.0), 0.0)
    assert mon.status().n == 19
    mon.update(10.0, inputs(0.0, 0.0), 0.0)      # 8 s gap > max_dt_s
    assert mon.status().n == 0 and math.isnan(mon.e_si)
    mon.update(10.1, inputs(0.0, 0.0), math.nan)  # NaN measurement: reset too
    assert mon.prev_inputs is None


def test_true_wind_from_apparent_inverts_the_triangle():
    # boat heading north at 3 m/s, true wind 5 m/s from the east (90 deg)
    # apparent: air relative = (-3 north, -5 east) -> from atan2(5, 3) to starboard
    awa = math.atan2(5.0, 3.0)
    tws, twd = true_wind_from_apparent(0.0, 3.0, 0.0, awa, math.hypot(3.0, 5.0))
    assert tws == pytest.approx(5.0) and twd == pytest.approx(math.pi / 2)
    x = yaw_inputs_from_measurements(0.0, 0.01, 3.0, 0.1, awa, math.hypot(3.0, 5.0),
                                     0.05, 0.05, -0.4)
    assert x.u == pytest.approx(3.0 * math.cos(0.1)) and x.v == pytest.approx(3.0 * math.sin(0.1))


def test_config_validation():
    with pytest.raises(HealthError, match="clear_ratio"):
        StabilityConfig(clear_ratio=1.5)
    with pytest.raises(HealthError, match="horizon_steps"):
        StabilityConfig(horizon_steps=0)


def test_with_the_shared_boat_model_a_blocked_rudder_raises_the_flag():
    """Integration: avalon_common.core.model both as the truth (step) and, through
    model_yaw_predictor, as eq. 26. The left rudder blocks at +10 deg at 60 s while the
    predictor keeps using the command."""
    from avalon_common.core import model as m

    params = m.BoatParams()
    env = m.Environment(true_wind_speed=6.0, true_wind_dir=math.radians(60.0))
    predictor = model_yaw_predictor(params)
    state = m.BoatState(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    # the adapter reproduces the model's own eq. 26
    act = m.Actuators(0.1, 0.1, -0.6)
    x = YawInputs(heading=0.0, u=2.0, v=0.0, yaw_rate=0.0, true_wind_speed=6.0,
                  true_wind_dir=math.radians(60.0), rudder_left=0.1, rudder_right=0.1, sail=-0.6)
    assert predictor(x, 0.0, 0.1) == pytest.approx(m.predict_yaw_rate(params, state, env, act,
                                                                      0.0, 0.1))
    rng = np.random.default_rng(1)
    mon = StabilityMonitor(predictor, StabilityConfig())
    flagged_before = flagged_after = False
    for k in range(1200):
        t = k * DT
        cmd = 0.15 * math.sin(2 * math.pi * t / 10.0)
        left = math.radians(10.0) if t >= 60.0 else cmd
        meas = state.yaw_rate + rng.normal(0.0, 0.005)
        mon.update(t, YawInputs(heading=state.heading, u=state.u, v=state.v, yaw_rate=meas,
                                true_wind_speed=6.0, true_wind_dir=math.radians(60.0),
                                rudder_left=cmd, rudder_right=cmd, sail=-0.6,
                                heel=state.heel), meas)
        if t < 60.0:
            flagged_before |= mon.unstable
        else:
            flagged_after |= mon.unstable
        state = m.step(params, state, env, m.Actuators(left, cmd, -0.6), t, DT)
    assert not flagged_before and flagged_after
