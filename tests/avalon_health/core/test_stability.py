"""Yaw-rate stability residual (eq. 26-28) with an injected predictor, plus tests with the
shared boat model (quasi-static sway, a blocked rudder in closed loop)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from avalon_common.core.angles import signed_diff
from avalon_health.core.common import HealthError
from avalon_health.core.stability import (
    ModelYawPredictor,
    StabilityConfig,
    StabilityMonitor,
    YawInputs,
    model_yaw_predictor,
    true_wind_from_apparent,
    yaw_inputs_from_measurements,
)

B, TAU, DT = 0.5, 1.5, 0.1  # first-order yaw model: r' = (B * rudder - r) / TAU


def linear_predictor(x: YawInputs, t: float, dt: float) -> float:
    """Eq. 26 for the linear test boat: r + N/I_z dt."""
    d = 0.5 * (x.rudder_left + x.rudder_right)
    return x.yaw_rate + dt * (B * d - x.yaw_rate) / TAU


def inputs(r: float, rudder: float) -> YawInputs:
    return YawInputs(
        heading=1.0,
        u=2.0,
        v=0.0,
        yaw_rate=r,
        true_wind_speed=5.0,
        true_wind_dir=0.0,
        rudder_left=rudder,
        rudder_right=rudder,
        sail=0.3,
    )


def simulate(
    config: StabilityConfig,
    disturbance=lambda t: 0.0,
    rudder_lost_from: float = math.inf,
    cmd_offset: float = 0.0,
    duration: float = 200.0,
    seed: int = 0,
):
    """Linear boat under a sinusoidal rudder command (plus ``cmd_offset``), process and IMU
    noise, an unmodelled yaw acceleration ``disturbance(t)`` rad/s^2; from
    ``rudder_lost_from`` the rudders have no effect. Returns (times, flags, e_SI, monitor)."""
    rng = np.random.default_rng(seed)
    mon = StabilityMonitor(linear_predictor, config)
    r = 0.0
    times, flags, esi = [], [], []
    for k in range(int(duration / DT)):
        t = k * DT
        cmd = cmd_offset + 0.3 * math.sin(2 * math.pi * t / 8.0)
        eff = 0.0 if t >= rudder_lost_from else cmd
        acc = (B * eff - r) / TAU + rng.normal(0.0, 0.02) + disturbance(t)
        r += DT * acc
        meas = r + rng.normal(0.0, 0.01)
        mon.update(t, inputs(meas, cmd), meas)
        times.append(t)
        flags.append(mon.unstable)
        esi.append(mon.e_si)
    return np.array(times), np.array(flags), np.array(esi), mon


@pytest.mark.parametrize("statistic", ["bias", "mean_abs"])
def test_nominal_noisy_yaw_never_flags(statistic):
    for h in (1, 10):
        cfg = StabilityConfig(horizon_steps=h, statistic=statistic)
        t, flags, esi, _ = simulate(cfg, duration=300.0, seed=h)
        assert not flags.any()
        assert np.nanmax(esi) < 0.5 * cfg.threshold_rad_s


def test_one_sided_unmodelled_moment_raises_the_flag_and_it_clears_after():
    # e.g. a broach: the boat is pushed round one way for a minute
    cfg = StabilityConfig()
    t, flags, esi, mon = simulate(
        cfg, disturbance=lambda t: 0.25 if 60.0 <= t < 120.0 else 0.0, duration=160.0
    )
    assert not flags[t < 60.0].any()
    first = t[flags][0]
    assert 60.0 < first < 60.0 + cfg.window_s  # within one window of the onset
    assert not flags[-1]  # the disturbance ended: flag down again
    assert np.nanmin(esi[(t > 75) & (t < 120)]) > cfg.threshold_rad_s
    assert mon.status().bias < 0.2 * cfg.threshold_rad_s


def test_wave_like_oscillating_moment_averages_out_of_the_bias_but_not_of_the_mean_abs():
    # an unpredicted yaw moment at a wave encounter period (2.9 s): zero mean
    waves = lambda t: 0.3 * math.sin(2 * math.pi * t / 2.9)  # noqa: E731
    t, flags, esi, mon = simulate(StabilityConfig(statistic="bias"), disturbance=waves, duration=300.0)
    assert not flags.any()
    t, flags_abs, esi_abs, _ = simulate(
        StabilityConfig(statistic="mean_abs"), disturbance=waves, duration=300.0
    )
    assert flags_abs[t > 30.0].all()  # eq. 28 as printed sees only the waves
    assert np.nanmax(esi) < 0.5 * np.nanmin(esi_abs[t > 30.0])


def test_lost_rudder_effect_needs_the_chained_prediction():
    # the command has a mean (weather helm): without rudder effect the boat turns away
    cfg1 = StabilityConfig(horizon_steps=1, threshold_rad_s=0.03)
    cfg10 = StabilityConfig(horizon_steps=10, threshold_rad_s=0.03)
    t, flags1, esi1, _ = simulate(cfg1, rudder_lost_from=100.0, cmd_offset=0.15)
    t, flags10, esi10, _ = simulate(cfg10, rudder_lost_from=100.0, cmd_offset=0.15)
    # one step (eq. 26 as is): the missing rudder moment is too small per 0.1 s step
    assert not flags1.any()
    # ten chained steps (1 s): the error accumulates and the flag goes up
    assert not flags10[t < 100.0].any() and flags10[t > 110.0].any()
    assert np.nanmax(esi10[t > 100]) > 2.5 * np.nanmax(esi1[t > 100])


def test_e_si_statistics_over_the_window():
    # predictor always 0.1 rad/s too high: both statistics 0.1, bias -0.1
    for statistic in ("bias", "mean_abs"):
        mon = StabilityMonitor(
            lambda x, t, dt: x.yaw_rate + 0.1,
            StabilityConfig(window_s=2.0, min_samples=5, horizon_steps=1, statistic=statistic),
        )
        for k in range(50):
            mon.update(k * DT, inputs(0.0, 0.0), 0.0)
        st = mon.status()
        assert st.e_si == pytest.approx(0.1) and st.bias == pytest.approx(-0.1)
        assert st.mean_abs == pytest.approx(0.1)
        assert st.unstable and st.n == 21  # samples within the last 2 s
    # errors alternating +-0.1: no bias, mean |error| 0.1
    for statistic, expected in (("bias", 0.0), ("mean_abs", 0.1)):
        mon = StabilityMonitor(
            lambda x, t, dt: x.yaw_rate + (0.1 if round(t / DT) % 2 else -0.1),
            StabilityConfig(window_s=2.0, min_samples=5, horizon_steps=1, statistic=statistic),
        )
        for k in range(50):
            mon.update(k * DT, inputs(0.0, 0.0), 0.0)
        assert mon.e_si == pytest.approx(expected, abs=0.01)
        assert mon.unstable == (statistic == "mean_abs")


def test_e_si_is_undefined_until_the_window_is_half_full():
    mon = StabilityMonitor(
        lambda x, t, dt: x.yaw_rate + 0.1,
        StabilityConfig(window_s=10.0, min_samples=5, horizon_steps=1, hold_s=0.0),
    )
    for k in range(40):  # 3.9 s of errors < 5 s
        mon.update(k * DT, inputs(0.0, 0.0), 0.0)
    assert math.isnan(mon.e_si) and not mon.unstable and mon.status().n == 39
    for k in range(40, 60):
        mon.update(k * DT, inputs(0.0, 0.0), 0.0)
    assert mon.e_si == pytest.approx(0.1) and mon.unstable


def test_the_flag_waits_for_e_si_to_stay_above_the_threshold_for_the_hold():
    # the predictor is 0.1 rad/s too high for 2.5 s (a hard manoeuvre), later for good
    def predictor(x: YawInputs, t: float, dt: float) -> float:
        return x.yaw_rate + (0.1 if 20.0 <= t < 22.5 or t >= 40.0 else 0.0)

    cfg = StabilityConfig(window_s=1.0, min_samples=5, horizon_steps=1, hold_s=3.0)
    mon = StabilityMonitor(predictor, cfg)
    events = [e for k in range(600) for e in mon.update(k * DT, inputs(0.0, 0.0), 0.0)]
    ups = [e.t for e in events if e.to_state == "unstable"]
    # the first excursion is shorter than the hold; the second raises it 3 s after e_SI rose
    assert len(ups) == 1 and 40.0 + cfg.hold_s <= ups[0] <= 40.0 + cfg.hold_s + cfg.window_s + DT, ups
    no_hold = StabilityMonitor(predictor, replace(cfg, hold_s=0.0))
    early = [
        e.t
        for k in range(600)
        for e in no_hold.update(k * DT, inputs(0.0, 0.0), 0.0)
        if e.to_state == "unstable"
    ]
    assert early and 20.0 < early[0] < 23.0  # without the hold the manoeuvre is a fault


class SurfingPredictor:
    """The linear test boat that also gives the model's surge acceleration: ``accel`` m/s^2
    while the boat (in truth) holds its speed; its yaw prediction is 0.1 rad/s too high."""

    def __init__(self, accel: float) -> None:
        self.accel = accel

    def __call__(self, x: YawInputs, t: float, dt: float) -> float:
        return x.yaw_rate + 0.1

    def surge_acceleration(self, x: YawInputs) -> float:
        return self.accel


def test_a_boat_driven_by_a_force_the_model_does_not_know_holds_the_flag():
    # surf riding: the model brakes the boat at 2.4 m/s^2, the speed does not change
    cfg = StabilityConfig(window_s=2.0, min_samples=5, horizon_steps=1)
    surfing = StabilityMonitor(SurfingPredictor(-2.4), cfg)
    sailing = StabilityMonitor(SurfingPredictor(0.0), cfg)
    for k in range(100):
        surfing.update(k * DT, inputs(0.0, 0.0), 0.0)
        sailing.update(k * DT, inputs(0.0, 0.0), 0.0)
    st = surfing.status()
    assert st.surge_residual == pytest.approx(2.4) and st.driven and not st.unstable
    assert st.e_si == pytest.approx(0.1)  # the residual itself is still reported
    assert sailing.unstable and not sailing.status().driven
    # a blocked rudder's extra drag: the boat slower than the model, never gated
    drag = StabilityMonitor(SurfingPredictor(0.3), cfg)
    for k in range(100):
        drag.update(k * DT, inputs(0.0, 0.0), 0.0)
    assert drag.status().surge_residual == pytest.approx(-0.3) and drag.unstable


def test_gap_in_the_imu_resets_the_window():
    mon = StabilityMonitor(lambda x, t, dt: x.yaw_rate + 0.1, StabilityConfig(min_samples=5, horizon_steps=1))
    for k in range(20):
        mon.update(k * DT, inputs(0.0, 0.0), 0.0)
    assert mon.status().n == 19
    mon.update(10.0, inputs(0.0, 0.0), 0.0)  # 8 s gap > max_dt_s
    assert mon.status().n == 0 and math.isnan(mon.e_si)
    mon.update(10.1, inputs(0.0, 0.0), math.nan)  # NaN measurement: reset too
    assert mon.prev_inputs is None


def test_true_wind_from_apparent_inverts_the_triangle():
    # boat heading north at 3 m/s, true wind 5 m/s from the east (90 deg)
    # apparent: air relative = (-3 north, -5 east) -> from atan2(5, 3) to starboard
    awa = math.atan2(5.0, 3.0)
    tws, twd = true_wind_from_apparent(0.0, 3.0, 0.0, awa, math.hypot(3.0, 5.0))
    assert tws == pytest.approx(5.0) and twd == pytest.approx(math.pi / 2)
    x = yaw_inputs_from_measurements(0.0, 0.01, 3.0, 0.1, awa, math.hypot(3.0, 5.0), 0.05, 0.05, -0.4)
    assert x.u == pytest.approx(3.0 * math.cos(0.1)) and x.v == pytest.approx(3.0 * math.sin(0.1))


def test_config_validation():
    with pytest.raises(HealthError, match="clear_ratio"):
        StabilityConfig(clear_ratio=1.5)
    with pytest.raises(HealthError, match="horizon_steps"):
        StabilityConfig(horizon_steps=0)
    with pytest.raises(HealthError, match="statistic"):
        StabilityConfig(statistic="median")
    with pytest.raises(HealthError, match="surge_gate_mps2"):
        StabilityConfig(surge_gate_mps2=0.0)
    with pytest.raises(HealthError, match="hold_s"):
        StabilityConfig(hold_s=-1.0)
    with pytest.raises(HealthError, match="min_fill"):
        StabilityConfig(min_fill=2.0)
    with pytest.raises(HealthError, match="sway source"):
        ModelYawPredictor(sway="log")


def _steady_sailing(params, env, act, seconds: float = 120.0):
    """The model integrated with constant inputs until it settles (a steady turn)."""
    from avalon_common.core import model as m

    state = m.BoatState(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    for k in range(int(seconds / 0.05)):
        state = m.step(params, state, env, act, k * 0.05, 0.05)
    return state


def test_quasi_static_sway_is_the_models_steady_drift_and_ignores_the_current():
    from avalon_common.core import model as m

    params = m.BoatParams()
    twd, tws, sail = math.radians(80.0), 7.0, -0.8
    act = m.Actuators(0.03, 0.03, sail)
    current = (0.3, math.radians(200.0))  # flows towards SSW at 0.3 m/s
    env = m.Environment(tws, twd, *current)
    s = _steady_sailing(params, env, act)
    d = m.derivatives(params, s, env, act)
    assert abs(d[4]) < 1e-4 and abs(d[5]) < 1e-4 and abs(s.v) > 0.02  # settled, drifting
    # what the monitor measures: velocity over ground (current included), true wind over
    # ground from the apparent wind
    vn, ve = d[0], d[1]
    sog, cog = math.hypot(vn, ve), math.atan2(ve, vn) % (2 * math.pi)
    aws, awa = m.apparent_wind(s, env)
    x = yaw_inputs_from_measurements(
        s.heading, s.yaw_rate, sog, cog, awa, aws, act.rudder_left, act.rudder_right, sail, s.heel
    )
    assert abs(x.v - s.v) > 0.05  # GPS sway is off by the current
    pred = model_yaw_predictor(params)
    v = pred.prepare(x).v
    # the balance of the model at the measured inputs: the true drift through the water,
    # up to the small error of u taken over ground
    assert v == pytest.approx(s.v, abs=0.02)
    gps = model_yaw_predictor(params, sway="gps")
    assert gps.prepare(x).v == x.v
    # the same inputs but the true water velocities: the root is the steady drift exactly
    x_water = YawInputs(
        heading=s.heading,
        u=s.u,
        v=0.0,
        yaw_rate=s.yaw_rate,
        true_wind_speed=tws,
        true_wind_dir=twd,
        rudder_left=act.rudder_left,
        rudder_right=act.rudder_right,
        sail=sail,
        heel=s.heel,
        current_speed=current[0],
        current_dir=current[1],
    )
    assert model_yaw_predictor(params).quasi_static_sway(x_water) == pytest.approx(s.v, abs=1e-3)


def test_with_the_shared_boat_model_a_blocked_rudder_raises_the_flag():
    """Integration: avalon_common.core.model both as the truth (step) and, through
    model_yaw_predictor, as eq. 26. A heading controller weaves the boat gently; the left
    rudder blocks at +10 deg at 60 s while the predictor keeps using the command (no
    actuator feedback), and the controller compensates with the other rudder."""
    from avalon_common.core import model as m

    params = m.BoatParams()
    tws, twd, sail = 7.0, math.radians(90.0), -0.9  # beam reach
    env = m.Environment(true_wind_speed=tws, true_wind_dir=twd)
    predictor = model_yaw_predictor(params)
    # the adapter reproduces the model's own eq. 26
    x = YawInputs(
        heading=0.0,
        u=2.0,
        v=0.05,
        yaw_rate=0.02,
        true_wind_speed=tws,
        true_wind_dir=twd,
        rudder_left=0.1,
        rudder_right=0.1,
        sail=sail,
    )
    assert predictor(x, 0.0, 0.1) == pytest.approx(
        m.predict_yaw_rate(
            params, m.BoatState(0.0, 0.0, 0.0, 2.0, 0.05, 0.02), env, m.Actuators(0.1, 0.1, sail), 0.0, 0.1
        )
    )
    state = m.BoatState(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    rng = np.random.default_rng(1)
    mon = StabilityMonitor(predictor, StabilityConfig())
    flagged_before, first = False, math.nan
    for k in range(1000):
        t = k * DT
        meas = state.yaw_rate + rng.normal(0.0, 0.005)
        ref = 0.3 * math.sin(2 * math.pi * t / 40.0)
        cmd = max(-0.5, min(0.5, -signed_diff(state.heading, ref) - meas))
        left = math.radians(10.0) if t >= 60.0 else cmd
        mon.update(
            t,
            YawInputs(
                heading=state.heading,
                u=state.u,
                v=state.v,
                yaw_rate=meas,
                true_wind_speed=tws,
                true_wind_dir=twd,
                rudder_left=cmd,
                rudder_right=cmd,
                sail=sail,
                heel=state.heel,
            ),
            meas,
        )
        if t < 60.0:
            flagged_before |= mon.unstable
        elif mon.unstable and math.isnan(first):
            first = t
        state = m.step(params, state, env, m.Actuators(left, cmd, sail), t, DT)
    assert not flagged_before
    assert 60.0 < first < 60.0 + StabilityConfig().window_s
    assert mon.unstable and mon.status().bias > 0.0  # turns to starboard more than predicted
