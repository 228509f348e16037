"""Simulation: determinism, independent random streams, truth, closed loop without ROS."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from avalon_common.core import model
from avalon_common.core.angles import wrap_pi
from avalon_sim.core import (
    ActuatorCommand,
    GpsFix,
    GpsVel,
    ImuSample,
    SimError,
    Simulation,
    WindSample,
    config_path,
    load_scenario,
    run_closed_loop,
)

SAIL = 1.2  # boom to starboard: drives with the wind from port (west, boat heading north)

GUSTY = {
    "wind": {"speed_kn": 10.0, "from_deg": 270.0, "gusts": {"speed_std_kn": 1.5, "dir_std_deg": 5.0}},
    "current": {"speed_kn": 0.5, "towards_deg": 180.0},
    "waves": {"height_m": 0.5, "period_s": 3.0, "towards_deg": 90.0},
}
SHIP = {"mmsi": 227000001, "course_deg": 90.0, "speed_kn": 12.0, "start": {"x_m": 100.0, "y_m": -300.0}}


def fixed(t: float, records: list[Any]) -> ActuatorCommand:
    return ActuatorCommand(0.0, 0.0, SAIL)


def heading_keeper(target: float) -> Any:
    """A trivial P controller on the IMU heading, sail trimmed from the wind vane."""
    state = {"heading": math.nan, "awa": -math.pi / 2}

    def ctrl(t: float, records: list[Any]) -> ActuatorCommand:
        for r in records:
            if isinstance(r, ImuSample):
                state["heading"] = r.heading
            elif isinstance(r, WindSample):
                state["awa"] = r.angle
        if math.isnan(state["heading"]):
            return ActuatorCommand(0.0, 0.0, SAIL)
        rudder = max(-0.5, min(0.5, 1.5 * wrap_pi(target - state["heading"])))
        awa = state["awa"]
        sail = -awa + math.copysign(math.radians(25), awa)  # boom to leeward, ~25 deg attack
        return ActuatorCommand(rudder, rudder, sail)

    return ctrl


def test_same_seed_is_bit_identical_and_other_seeds_differ(scenario_dict) -> None:
    d = scenario_dict(environment=GUSTY, traffic={"ships": [SHIP], "loss_probability": 0.2})
    a = run_closed_loop(d, heading_keeper(math.radians(20)), seed=5, duration_s=15.0, keep_samples=True)
    b = run_closed_loop(d, heading_keeper(math.radians(20)), seed=5, duration_s=15.0, keep_samples=True)
    c = run_closed_loop(d, heading_keeper(math.radians(20)), seed=6, duration_s=15.0, keep_samples=True)
    assert a.identical(b) and a.samples == b.samples
    assert not a.identical(c)
    assert not np.array_equal(a.tws, c.tws) and not np.array_equal(a.x, c.x)
    assert a.samples != c.samples


def test_seed_defaults_to_the_scenario(scenario_dict) -> None:
    d = scenario_dict(environment=GUSTY)
    d["sim"]["seed"] = 11
    assert run_closed_loop(d, fixed, duration_s=5.0).identical(
        run_closed_loop(d, fixed, seed=11, duration_s=5.0)
    )


def test_components_have_independent_random_streams(scenario_dict) -> None:
    """Changing a sensor (rate, noise) does not change the wind or the boat's path."""
    base = scenario_dict(environment=GUSTY)
    other = scenario_dict(
        environment=GUSTY,
        sensors={"imu": {"rate_hz": 50.0, "heading_noise_deg": 2.0}, "gps": {"fix_rate_hz": 10.0}},
    )
    a = run_closed_loop(base, fixed, seed=2, duration_s=10.0)
    b = run_closed_loop(other, fixed, seed=2, duration_s=10.0)
    assert np.array_equal(a.tws, b.tws) and np.array_equal(a.twd, b.twd)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.heading, b.heading)
    assert a.counts["ImuSample"] != b.counts["ImuSample"]


def test_closed_loop_trivial_controller_holds_a_heading(scenario_dict) -> None:
    d = scenario_dict(environment=GUSTY, start={"heading_deg": 0.0, "speed_kn": 2.0, "sail_deg": 70.0})
    target = math.radians(20.0)
    tr = run_closed_loop(d, heading_keeper(target), seed=1, duration_s=60.0)
    assert len(tr) == 601 and tr.t[-1] == pytest.approx(60.0)
    late = tr.t > 30.0
    err = np.abs(np.angle(np.exp(1j * (tr.heading[late] - target))))
    assert err.max() < math.radians(10.0)
    assert tr.u[late].mean() > 1.0  # sailing, not drifting
    dist = math.hypot(tr.x[-1] - tr.x[0], tr.y[-1] - tr.y[0])
    assert dist > 60.0
    # logged commands are the controller's, actual angles lag and stay in travel
    assert np.abs(tr.rudder_left).max() <= 0.52 + 1e-12
    assert tr.counts["GpsFix"] == 300 and tr.counts["WindSample"] == 240


def test_controller_returning_none_keeps_the_last_command(scenario_dict) -> None:
    calls = []

    def lazy(t: float, records: list[Any]) -> ActuatorCommand | None:
        calls.append(t)
        return ActuatorCommand(0.2, 0.2, SAIL) if len(calls) == 1 else None

    tr = run_closed_loop(scenario_dict(), lazy, duration_s=2.0)
    assert np.all(tr.cmd_rudder_left[1:] == 0.2)
    assert calls == pytest.approx([0.1 * i for i in range(1, 21)])
    with pytest.raises(SimError, match="ActuatorCommand"):
        run_closed_loop(scenario_dict(), lambda t, r: 3, duration_s=1.0)


def test_truth_matches_the_model_and_the_sensors(scenario_dict) -> None:
    d = scenario_dict(
        environment=GUSTY, sensors={"gps": {"pos_noise_m": 0.0, "pos_bias_m": 0.0, "vel_noise_mps": 0.0}}
    )
    sim = Simulation(d)
    recs: list[Any] = []
    for _ in range(30):
        recs = sim.step_control_period(ActuatorCommand(0.05, 0.05, SAIL))
    truth = sim.truth
    assert truth.t == pytest.approx(3.0) and sim.ticks == 150
    f = model.compute_forces(sim.params, truth.state, truth.environment.to_model(), truth.actuators, truth.t)
    assert truth.forces.total == f.total
    assert truth.sog == pytest.approx(math.hypot(truth.vel_north, truth.vel_east))
    # over ground = through the water rotated + current (0.5 kn towards south)
    s = truth.state
    cn = -0.5 * 1852 / 3600
    vn = s.u * math.cos(s.heading) - s.v * math.sin(s.heading) + cn
    assert truth.vel_north == pytest.approx(vn, abs=0.02)
    fix = [r for r in recs if isinstance(r, GpsFix)][-1]
    assert fix.stamp == pytest.approx(3.0)
    assert (fix.lat, fix.lon) == pytest.approx((truth.lat, truth.lon), abs=1e-9)
    vel = [r for r in recs if isinstance(r, GpsVel)][-1]
    assert (vel.vel_north, vel.vel_east) == pytest.approx((truth.vel_north, truth.vel_east), abs=1e-12)
    assert truth.ships == ()


def test_boat_at_rest_reads_gravity_and_drifts_with_the_current(scenario_dict) -> None:
    d = scenario_dict(
        environment={"current": {"speed_mps": 0.4, "towards_deg": 90.0}},
        start={"heading_deg": 0.0, "speed_kn": 0.0, "sail_deg": 0.0},
    )
    sim = Simulation(d)
    recs = [r for _ in range(100) for r in sim.step_control_period(ActuatorCommand(0.0, 0.0, 0.0))]
    imu = [r for r in recs if isinstance(r, ImuSample)]
    assert np.mean([s.accel_z for s in imu]) == pytest.approx(-sim.params.gravity, abs=0.01)
    assert np.mean([s.accel_x for s in imu]) == pytest.approx(0.0, abs=0.01)
    vel = [r for r in recs if isinstance(r, GpsVel)]
    # carried by the current; the still air it moves through holds it back a little
    assert np.mean([v.vel_east for v in vel]) == pytest.approx(0.4, abs=0.03)
    assert np.mean([v.vel_north for v in vel]) == pytest.approx(0.0, abs=0.01)
    assert sim.truth.vel_east == pytest.approx(0.4, abs=0.03)
    assert sim.truth.state.y == pytest.approx(0.4 * 10.0, abs=0.3)


def test_waves_rock_the_imu(scenario_dict) -> None:
    d = scenario_dict(
        environment={"waves": {"height_m": 1.0, "period_s": 4.0, "towards_deg": 90.0}},
        start={"heading_deg": 0.0, "speed_kn": 0.0, "sail_deg": 0.0},
    )
    sim = Simulation(d)
    recs = [r for _ in range(80) for r in sim.step_control_period(ActuatorCommand(0.0, 0.0, 0.0))]
    roll = np.array([r.roll for r in recs if isinstance(r, ImuSample)])
    k = 4 * math.pi**2 / (9.81 * 16.0)
    assert np.ptp(roll) == pytest.approx(2 * math.atan(k * 0.5), rel=0.2)  # beam sea: roll, not pitch


def test_step_is_one_physics_step_and_rk4_runs(scenario_dict) -> None:
    d = scenario_dict()
    d["sim"]["integrator"] = "rk4"
    sim = Simulation(d)
    sim.step(ActuatorCommand(0.0, 0.0, SAIL))
    assert sim.t == pytest.approx(0.02) and sim.ticks == 1
    sim.run_until(1.0, ActuatorCommand(0.0, 0.0, SAIL))
    assert sim.ticks == 50
    thesis = run_closed_loop(scenario_dict(), fixed, duration_s=10.0)
    rk4 = run_closed_loop(d, fixed, duration_s=10.0)
    assert not rk4.identical(thesis)
    assert rk4.x[-1] == pytest.approx(thesis.x[-1], rel=0.05)  # same physics, other integrator


def test_default_mission_runs_deterministically_for_a_while() -> None:
    sc = load_scenario(config_path("default"))
    a = run_closed_loop(sc, heading_keeper(0.0), duration_s=30.0)
    b = run_closed_loop(sc, heading_keeper(0.0), duration_s=30.0)
    assert a.identical(b) and a.seed == sc.sim.seed
    assert a.counts.get("AisReport", 0) >= 2


def test_bad_seed_raises(scenario_dict) -> None:
    with pytest.raises(SimError, match="seed"):
        Simulation(scenario_dict(), seed=-1)
