"""Scenario wind and current from a weather field (GRIB written through eccodes, or analytic),
sampled at the boat's position and sim time, gusts on top."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.weather import MovingLowField, UniformField, speed_dir_from, write_grib
from avalon_sim.core.errors import ScenarioError
from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.simulation import Simulation

T0 = 1_704_067_200.0  # 2024-01-01T00:00Z
LOW = MovingLowField(lat0_deg=47.5, lon0_deg=-6.0, t0_s=T0, move_east_mps=12.0, current_u=0.3, current_v=0.2)


@pytest.fixture(scope="module")
def grib(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("wx") / "low.grib2"
    write_grib(
        path, LOW, np.arange(45.0, 48.01, 0.25), np.arange(-6.0, -1.99, 0.25), T0 + 3600.0 * np.arange(3)
    )
    return str(path)


def _env(grib: str, **wind: object) -> dict:
    return {
        "start_time": "2024-01-01T00:30:00Z",
        "wind": {"grib": grib, **wind},
        "current": {"grib": grib},
    }


def test_wind_and_current_from_grib_at_the_boat(scenario_dict, grib: str) -> None:
    sc = load_scenario(scenario_dict(environment=_env(grib)))
    assert sc.environment.wind_field is not None and sc.environment.wind_field.start_time_s == T0 + 1800.0
    sim = Simulation(sc)
    for _ in range(50):  # 5 s
        sim.step_control_period(sim._cmd)
    tr = sim.truth
    want_s, want_d = speed_dir_from(*LOW.wind(tr.lat, tr.lon, T0 + 1800.0 + tr.t))
    # sampled every second of sim time, 16-bit packed, bilinear on a 0.25 deg grid
    assert tr.environment.true_wind_speed == pytest.approx(float(want_s), abs=0.15)
    assert abs(math.remainder(tr.environment.true_wind_dir - float(want_d), 2 * math.pi)) < math.radians(2.0)
    assert tr.environment.current_speed == pytest.approx(math.hypot(0.3, 0.2), abs=0.01)
    assert tr.environment.current_dir == pytest.approx(math.atan2(0.3, 0.2), abs=0.02)


def test_gusts_ride_on_the_field(scenario_dict, grib: str) -> None:
    env = _env(grib, gusts={"speed_std_kn": 3.0, "speed_tau_s": 2.0})
    sim = Simulation(load_scenario(scenario_dict(environment=env)))
    diffs = []
    for _ in range(100):
        sim.step_control_period(sim._cmd)
        tr = sim.truth
        mean, _ = speed_dir_from(
            *sim.environment.cfg.wind_field.field.wind(tr.lat, tr.lon, T0 + 1800.0 + tr.t)
        )
        diffs.append(tr.environment.true_wind_speed - float(mean))
    assert np.std(diffs) > 0.5  # the gust process adds to the field's mean wind


def test_analytic_fields(scenario_dict) -> None:
    env = {
        "start_time": "2024-01-01T00:00:00Z",
        "wind": {"analytic": {"type": "moving_low", "lat0_deg": 47.0, "lon0_deg": -5.0, "vmax_mps": 12.0}},
        "current": {"analytic": {"type": "uniform", "current_u": 0.5, "current_v": 0.0}},
    }
    sim = Simulation(load_scenario(scenario_dict(environment=env)))
    sim.step_control_period(sim._cmd)
    tr = sim.truth
    low = MovingLowField(lat0_deg=47.0, lon0_deg=-5.0, vmax_mps=12.0, t0_s=T0)
    s, _ = speed_dir_from(*low.wind(tr.lat, tr.lon, T0 + tr.t))
    assert tr.environment.true_wind_speed == pytest.approx(float(s), rel=1e-3)
    assert tr.environment.current_dir == pytest.approx(math.pi / 2)  # flowing east
    assert isinstance(sim.environment.cfg.current_field.field, UniformField)


@pytest.mark.parametrize(
    ("env", "problem"),
    [
        (lambda g: {"wind": {"grib": g, "speed_kn": 5.0}}, "environment.wind.speed_kn"),
        (lambda g: {"wind": {"grib": "missing.grib2"}}, "no such GRIB file"),
        (lambda g: {"start_time": "2025-01-01T00:00:00Z", "wind": {"grib": g}}, "outside the forecast"),
        (lambda g: {"start_time": "yesterday", "wind": {"grib": g}}, "ISO 8601"),
        (lambda g: {"wind": {"analytic": {"type": "moving_low", "size": 3}}}, "analytic.size: unknown key"),
        (lambda g: {"wind": {"grib": g, "analytic": {"type": "uniform"}}}, "not both"),
    ],
)
def test_field_errors_are_one_line(scenario_dict, grib: str, env, problem: str) -> None:
    with pytest.raises(ScenarioError, match=problem) as err:
        load_scenario(scenario_dict(environment=env(grib)))
    assert "\n" not in str(err.value)
