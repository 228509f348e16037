"""Environment: OU gust statistics, scripted shifts, current and waves."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_sim.core._rng import stream
from avalon_sim.core.environment import (
    CurrentConfig,
    EnvironmentConfig,
    EnvironmentModel,
    GustConfig,
    WaveConfig,
    WindConfig,
    WindShift,
)
from avalon_sim.core.errors import EnvironmentConfigError


def _model(seed: int = 1, **wind: object) -> EnvironmentModel:
    cfg = EnvironmentConfig(wind=WindConfig(**wind))  # type: ignore[arg-type]
    return EnvironmentModel(cfg, stream(seed, "environment"))


def _series(env: EnvironmentModel, t_end: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    ts = np.arange(0.0, t_end, dt)
    snaps = [env.at(float(t)) for t in ts]
    return (np.array([s.true_wind_speed for s in snaps]), np.array([s.true_wind_dir for s in snaps]))


def test_gust_statistics_match_the_configured_ou_process() -> None:
    tau_s, std, tau_d, std_d = 5.0, 1.0, 20.0, 0.1
    env = _model(
        speed=8.0,
        dir=math.radians(270),
        gusts=GustConfig(speed_std=std, speed_tau_s=tau_s, dir_std=std_d, dir_tau_s=tau_d),
    )
    speed, direction = _series(env, 6000.0, 0.1)
    # standard error of the mean of an OU process ~ std*sqrt(2 tau / T)
    assert abs(speed.mean() - 8.0) < 4 * std * math.sqrt(2 * tau_s / 6000.0)
    assert speed.std() == pytest.approx(std, rel=0.12)
    rel = np.angle(np.exp(1j * (direction - math.radians(270))))
    assert abs(rel.mean()) < 4 * std_d * math.sqrt(2 * tau_d / 6000.0)
    assert rel.std() == pytest.approx(std_d, rel=0.2)
    # autocorrelation at one correlation time ~ 1/e
    g = speed - speed.mean()
    lag = int(tau_s / 0.1)
    rho = float(np.dot(g[:-lag], g[lag:]) / np.dot(g, g))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)


def test_no_gusts_gives_the_mean_wind_exactly() -> None:
    env = _model(speed=5.0, dir=1.0)
    speed, direction = _series(env, 30.0, 0.02)
    assert np.all(speed == 5.0) and np.allclose(direction, 1.0, atol=1e-15)


def test_gusts_do_not_depend_on_the_query_step() -> None:
    g = GustConfig(speed_std=1.5, speed_tau_s=4.0, dir_std=0.2, dir_tau_s=10.0)
    fine = _model(7, speed=6.0, dir=0.5, gusts=g)
    coarse = _model(7, speed=6.0, dir=0.5, gusts=g)
    f = {round(t, 6): fine.at(t).true_wind_speed for t in np.arange(0.0, 60.0, 0.02)}
    for t in np.arange(0.0, 60.0, 0.5):
        assert coarse.at(float(t)).true_wind_speed == pytest.approx(f[round(float(t), 6)], abs=1e-12)


def test_different_seeds_give_different_gusts() -> None:
    g = GustConfig(speed_std=1.0)
    a, _ = _series(_model(1, speed=6.0, gusts=g), 20.0, 0.1)
    b, _ = _series(_model(2, speed=6.0, gusts=g), 20.0, 0.1)
    assert not np.allclose(a, b)


def test_step_shift_applies_at_its_scripted_time() -> None:
    env = _model(
        speed=5.0,
        dir=math.radians(270),
        shifts=(WindShift(t_s=100.0, speed_delta=2.0, dir_delta=math.radians(20)),),
    )
    before, after = env.at(99.98), env.at(100.0)
    assert before.true_wind_speed == 5.0 and before.true_wind_dir == pytest.approx(math.radians(270))
    assert after.true_wind_speed == 7.0 and after.true_wind_dir == pytest.approx(math.radians(290))


def test_ramp_shift_is_linear_and_shifts_accumulate() -> None:
    env = _model(
        speed=5.0,
        dir=math.radians(350),
        shifts=(
            WindShift(t_s=10.0, dir_delta=math.radians(20), ramp_s=20.0),
            WindShift(t_s=50.0, speed_delta=-1.0),
        ),
    )
    assert env.at(20.0).true_wind_dir == pytest.approx(math.radians(0.0), abs=1e-9)  # wraps
    assert env.at(30.0).true_wind_dir == pytest.approx(math.radians(10.0))
    assert env.at(49.0).true_wind_speed == 5.0
    late = env.at(60.0)
    assert late.true_wind_speed == 4.0 and late.true_wind_dir == pytest.approx(math.radians(10.0))


def test_wind_speed_never_negative_in_strong_gusts() -> None:
    speed, _ = _series(_model(speed=0.5, gusts=GustConfig(speed_std=2.0, speed_tau_s=2.0)), 300.0, 0.1)
    assert speed.min() == 0.0 and speed.max() > 2.0


def test_query_back_in_time_raises() -> None:
    env = _model(speed=5.0, gusts=GustConfig(speed_std=1.0))
    env.at(10.0)
    with pytest.raises(EnvironmentConfigError, match="before"):
        env.at(5.0)


def test_bad_config_raises() -> None:
    with pytest.raises(EnvironmentConfigError, match="correlation time"):
        _model(speed=5.0, gusts=GustConfig(speed_std=1.0, speed_tau_s=0.0))


def test_current_and_waves() -> None:
    cfg = EnvironmentConfig(
        current=CurrentConfig(speed=0.5, dir=math.radians(90)),
        waves=WaveConfig(height=1.0, period=4.0, dir=math.radians(45)),
    )
    env = EnvironmentModel(cfg, stream(0, "environment"))
    cn, ce = env.current_ned()
    assert cn == pytest.approx(0.0, abs=1e-12) and ce == pytest.approx(0.5)
    snap = env.at(3.0)
    assert (snap.current_speed, snap.wave_height, snap.wave_period) == (0.5, 1.0, 4.0)
    model_env = snap.to_model()
    assert model_env.current_dir == pytest.approx(math.radians(90))
    # slope = numerical gradient of the elevation (eq. 11-12)
    x, y, t, h = 3.0, -7.0, 2.5, 1e-4
    gn, ge = env.wave_slope(x, y, t)
    assert gn == pytest.approx(
        (env.wave_elevation(x + h, y, t) - env.wave_elevation(x - h, y, t)) / (2 * h), rel=1e-5
    )
    assert ge == pytest.approx(
        (env.wave_elevation(x, y + h, t) - env.wave_elevation(x, y - h, t)) / (2 * h), rel=1e-5
    )
    # amplitude h/2 and deep-water slope k h / 2
    k = 4 * math.pi**2 / (9.81 * 16.0)
    els = [env.wave_elevation(0.0, 0.0, tt) for tt in np.linspace(0, 4, 401)]
    assert max(els) == pytest.approx(0.5, abs=1e-3)
    slopes = [math.hypot(*env.wave_slope(0.0, 0.0, tt)) for tt in np.linspace(0, 4, 401)]
    assert max(slopes) == pytest.approx(k * 0.5, rel=1e-3)
