"""System identification round trip on a short simulated excitation run in 0.6 m waves: a
boat with a weaker rudder and more hull drag than the defaults, recorded into a bag, fitted
back."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from avalon_common.core.model import load_params
from avalon_common.core.polar import load_polar
from avalon_tools.core.boatlog import read_boat_log
from avalon_tools.core.simruns import ExcitationPlan, excitation_run
from avalon_tools.core.sysid import SysidError, fit, perturbed, prepare
from avalon_tools.simbag import write_sim_bag

FREE = ["rudder_cl_slope", "damp_surge"]
PLAN = ExcitationPlan(twa_deg=(90.0,), sail_fractions=(1.0,))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    p0 = load_params()
    true = dataclasses.replace(p0, rudder_cl_slope=0.7 * p0.rudder_cl_slope, damp_surge=1.3 * p0.damp_surge)
    bag = tmp_path_factory.mktemp("sysid") / "excite"
    write_sim_bag(
        bag,
        excitation_run(
            true,
            load_polar(p0),
            5.0,
            PLAN,
            gust_std=0.3,
            wave_height_m=0.6,
            wave_period_s=3.5,
            seed=3,
            physics_dt_s=0.05,
        ),
    )
    return p0, true, bag


@pytest.fixture(scope="module")
def grid(run):
    return prepare(read_boat_log(run[2]))


def test_fit_recovers_the_boat_and_predicts_better(run, grid):
    p0, true, _ = run
    assert grid.waves.height_m == pytest.approx(0.6, rel=0.05)  # the sea, from the IMU pitch
    assert grid.waves.period_s == pytest.approx(3.5, rel=0.01)
    res = fit(grid, p0, FREE)
    for name, value in zip(res.names, res.value, strict=True):
        assert value == pytest.approx(getattr(true, name), rel=0.1), name
    assert res.identifiable.all()
    assert np.all(res.std_err > 0) and res.corr.shape == (2, 2)
    assert res.after.yaw_rate_rms < 0.6 * res.before.yaw_rate_rms


def test_cli_writes_boat_params_and_report(run, tmp_path):
    _, true, bag = run
    out = tmp_path / "boat.yaml"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "avalon_tools.cli",
            "sysid",
            str(bag),
            "--free",
            *FREE,
            "-o",
            str(out),
            "--report",
            str(tmp_path / "rep"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    fitted = load_params(out)  # a valid boat_params file
    assert fitted.rudder_cl_slope == pytest.approx(true.rudder_cl_slope, rel=0.1)
    assert fitted.mass_kg == true.mass_kg  # what was not fitted keeps the start value
    _drives_the_simulator_sailor_monitor_and_polar(fitted)
    for name in ("signals.png", "residuals.png", "report.md"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    assert "held-out yaw-rate RMS" in r.stdout and "waves from the IMU pitch:" in r.stdout


def test_cli_names_a_bad_free_parameter(run, tmp_path):
    _, _, bag = run
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "avalon_tools.cli",
            "sysid",
            str(bag),
            "--free",
            "mast_colour",
            "-o",
            str(tmp_path / "b.yaml"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "mast_colour" in r.stderr and "Traceback" not in r.stderr


def test_perturbed_boats_are_seeded_and_within_the_range():
    p0 = load_params()
    a, b = perturbed(p0, FREE, 5), perturbed(p0, FREE, 5)
    assert a == b
    for name in FREE:
        f = abs(getattr(a, name) / getattr(p0, name) - 1.0)
        assert 0.2 <= f <= 0.4


def test_fit_refuses_an_unknown_parameter(run, grid):
    with pytest.raises(SysidError, match="mass_colour"):
        fit(grid, run[0], ["mass_colour"])


def _drives_the_simulator_sailor_monitor_and_polar(params):
    """The fitted parameters as each consumer takes them: the simulator sails, the sailor
    steers (towards port for a target to port), the health monitor's yaw predictor and the
    polar compute finite values that differ from the start parameters' where they depend on
    the fitted coefficients."""
    from avalon_common.core.polar import compute_polar
    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor
    from avalon_health.core.monitor import HealthMonitor
    from avalon_health.core.stability import YawInputs, model_yaw_predictor
    from avalon_sim.core.samples import ActuatorCommand
    from avalon_sim.core.simulation import Simulation
    from avalon_tools.core.simruns import base_scenario

    sim = Simulation(base_scenario(params, 5.0))
    sim.step_control_period(ActuatorCommand(0.1, 0.1, -0.6))
    assert np.isfinite([sim.state.u, sim.state.yaw_rate]).all() and sim.state.yaw_rate > 0.0
    latch = InputLatch()
    latch.on_imu(math.radians(90.0), 0.0, 0.0, 1.0)
    latch.on_gps_vel(0.0, 1.5, 1.0)
    latch.on_wind(math.radians(-90.0), 5.0)
    latch.on_heading_cmd(math.radians(60.0))
    act, _ = Sailor(params).update(1.0, latch.inputs())
    assert act.rudder_left < 0.0 and act.rudder_right < 0.0
    x = YawInputs(math.radians(90.0), 1.5, 0.0, 0.0, 5.0, 0.0, 0.2, 0.2, -0.6)
    r_fit = HealthMonitor(predictor=model_yaw_predictor(params)).stability.predictor(x, 0.0, 0.5)
    r_start = model_yaw_predictor(load_params())(x, 0.0, 0.5)
    assert math.isfinite(r_fit) and r_fit > 0.0 and r_fit != r_start
    polar = compute_polar(params, np.radians([60.0, 90.0, 135.0]), (5.0,))
    assert np.isfinite(polar.speeds).all() and (polar.speeds > 0.3).all()


def test_without_waves_the_predictor_has_none(run, grid):
    calm = prepare(read_boat_log(run[2]), waves=False)
    assert not calm.waves.present and all(e.wave_height == 0.0 for e in calm.envs)
    assert grid.waves.present and all(
        e.wave_height == grid.waves.height_m for e, ok in zip(grid.envs, grid.ok, strict=True) if ok
    )
    # the waves' slope across the hull is taken out of the roll to give the heel
    assert np.nanstd(grid.heel - calm.heel) > 1e-3
