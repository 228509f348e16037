"""Tests of the Sailor (sail + rudder behind one update), its flat parameters and inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.angles import wrap_pi
from avalon_common.core.model import (
    Actuators,
    BoatState,
    Environment,
    apparent_wind,
    compute_forces,
)
from avalon_control.core.errors import ControlConfigError, ControlError
from avalon_control.core.inputs import InputLatch
from avalon_control.core.sailor import (
    PARAM_SPECS,
    Sailor,
    SailorConfig,
    SailorInputs,
    config_from_params,
    config_to_params,
    true_wind_from_apparent,
    with_param,
)
from avalon_sim.core.samples import ActuatorStateSample, AisReport, GpsVel, ImuSample, WindSample

D = math.radians


def sensor_view(
    state: BoatState, env: Environment, heading_cmd: float, act: Actuators | None = None
) -> SailorInputs:
    aws, awa = apparent_wind(state, env)
    c, s = math.cos(state.heading), math.sin(state.heading)
    return SailorInputs(
        heading_cmd=heading_cmd,
        heading=state.heading,
        yaw_rate=state.yaw_rate,
        heel=state.heel,
        apparent_wind_speed=aws,
        apparent_wind_angle=awa,
        vel_north=state.u * c - state.v * s,
        vel_east=state.u * s + state.v * c,
        rudder_left_measured=act.rudder_left if act else math.nan,
        rudder_right_measured=act.rudder_right if act else math.nan,
        sail_measured=act.sail if act else math.nan,
    )


@pytest.mark.parametrize("heading,u,v", [(0.3, 2.0, 0.1), (4.0, 0.5, -0.2), (2.0, 0.0, 0.0)])
def test_true_wind_is_inverse_of_model_apparent_wind(heading: float, u: float, v: float) -> None:
    env = Environment(7.0, D(250))
    st = BoatState(0, 0, heading, u, v, 0.0)
    aws, awa = apparent_wind(st, env)
    c, s = math.cos(heading), math.sin(heading)
    tws, twd = true_wind_from_apparent(aws, awa, heading, u * c - v * s, u * s + v * c)
    assert tws == pytest.approx(7.0)
    assert wrap_pi(twd - D(250)) == pytest.approx(0.0, abs=1e-12)


def test_every_parameter_has_a_range_and_description_and_round_trips() -> None:
    cfg = SailorConfig()
    flat = config_to_params(cfg)
    assert set(flat) == {s.name for s in PARAM_SPECS}
    for spec in PARAM_SPECS:
        assert spec.description
        v = flat[spec.name]
        if spec.kind in ("float", "int"):
            assert spec.lo <= v <= spec.hi, spec.name
        if spec.kind == "str":
            assert v in spec.choices
    assert config_from_params(flat) == cfg
    assert flat["rudder_mode"] == "yaw_rate_cascade"


def test_with_param_validates() -> None:
    cfg = SailorConfig()
    with pytest.raises(ControlConfigError, match="unknown sailor parameter"):
        with_param(cfg, "rudder.kp", 1.0)
    with pytest.raises(ControlConfigError, match="rudder_limit_rad"):
        with_param(cfg, "rudder_limit_rad", 5.0)
    with pytest.raises(ControlConfigError, match="rudder_mode"):
        with_param(cfg, "rudder_mode", "autopilot")
    with pytest.raises(ControlConfigError, match="leeway.enabled"):
        with_param(cfg, "leeway.enabled", 1.0)
    # consistency checks of the sub-configs run too
    with pytest.raises(ControlConfigError, match="depower"):
        with_param(cfg, "sail.depower_start_mps", 50.0)
    assert with_param(cfg, "heading_pid.kp", 2.0).rudder.heading_pid.kp == 2.0
    # the yaw-rate limit owns PID 1's output limits
    c2 = with_param(cfg, "yaw_rate_max_rps", 0.1)
    assert c2.rudder.heading_pid.output_max == 0.1


ENV = Environment(6.0, D(300))


def test_set_param_takes_effect_at_once() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0)
    cmd, status = sailor.update(0.0, sensor_view(st, ENV, D(60)))
    assert status.mode == "yaw_rate_cascade"
    sailor.set_param("rudder_limit_rad", D(3))
    sailor.set_param("rudder_rate_max_rps", 10.0)
    cmd, status = sailor.update(0.1, sensor_view(st, ENV, D(60)))
    assert abs(cmd.rudder_left) <= D(3) + 1e-12
    sailor.set_param("rudder_mode", "heading_pid")
    cmd, status = sailor.update(0.2, sensor_view(st, ENV, D(60)))
    assert status.mode == "heading_pid" and status.solver_case == "none"
    before = sailor.config
    with pytest.raises(ControlConfigError):
        sailor.set_param("sail.rate_max_rps", -1.0)
    assert sailor.config is before
    assert sailor.get_param("rudder_limit_rad") == pytest.approx(D(3))


def test_status_carries_what_a_tuner_needs() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, 0.0, 2.2, 0.1, 0.02, D(8))
    cmd, s = sailor.update(0.0, sensor_view(st, ENV, D(15)))
    assert s.yaw_rate_desired > 0 and s.yaw_rate_measured == 0.02
    assert s.solver_case == "root" and s.solver_iterations > 0
    assert math.isfinite(s.torque_desired) and math.isfinite(s.alpha_sail)
    assert s.leeway_correction < 0.0  # heeled to starboard, drifting to starboard
    assert s.point_of_sail == "close_hauled" and s.tack == "port"
    assert s.true_wind_speed == pytest.approx(6.0)
    assert (cmd.rudder_left, cmd.rudder_right, cmd.sail) == (
        s.rudder_left_cmd,
        s.rudder_right_cmd,
        s.sail_cmd,
    )


def test_command_first_then_the_status_of_that_step() -> None:
    with pytest.raises(ControlError, match="before the first control step"):
        Sailor().status()
    a, b = Sailor(), Sailor()
    st = BoatState(0, 0, 0.0, 2.2, 0.1, 0.02, D(8))
    for k in range(5):
        inp = sensor_view(st, ENV, D(15 + 10 * k))
        cmd_a, status_a = a.update(0.1 * k, inp)
        cmd_b = b.command(0.1 * k, inp)
        assert cmd_b == cmd_a and b.last_command == cmd_b
        assert b.last_status is None  # built only when asked for
        assert b.status() == status_a and b.status() is b.status()
    # a status asked for late still describes its own step
    b.command(0.5, sensor_view(st, ENV, D(90)))
    late = b.status()
    b.command(0.6, sensor_view(st, ENV, D(-90)))
    assert late.stamp == 0.5 and b.status().stamp == pytest.approx(0.6)


def test_sail_command_gives_alpha_sail_in_the_model() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, D(30), 2.0, 0.0, 0.0)  # wind from 300: awa -90, beam reach
    act = Actuators(0.0, 0.0, 0.0)
    for k in range(100):  # let the sail servo rate limit settle
        cmd, s = sailor.update(0.1 * k, sensor_view(st, ENV, D(30)))
        act = Actuators(cmd.rudder_left, cmd.rudder_right, cmd.sail)
    f = compute_forces(sailor.params, st, ENV, act)
    assert abs(f.alpha_sail) == pytest.approx(s.alpha_sail, abs=1e-9)
    assert cmd.sail > 0.0  # wind from port: boom to starboard
    assert s.point_of_sail == "beam_reach"
    assert f.sail[0] > 0.0  # the sail drives the boat forward


def test_blocked_rudder_is_reported_and_held() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0)
    base = sensor_view(st, ENV, 0.0, Actuators(0.15, 0.0, D(40)))
    inp = SailorInputs(**{**base.__dict__, "blocked": {"left": 0.15}})
    cmd, s = sailor.update(0.0, inp)
    assert s.blocked_rudder == "left"
    assert cmd.rudder_left == pytest.approx(0.15)
    assert cmd.rudder_right < 0.0


def test_time_handling_and_bad_input() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0)
    sailor.update(5.0, sensor_view(st, ENV, D(20)))
    sailor.update(5.1, sensor_view(st, ENV, D(20)))
    assert sailor.rudder.heading_pid.last is not None
    sailor.update(1.0, sensor_view(st, ENV, D(20)))  # time went backwards: reset, no error
    with pytest.raises(ControlError, match="heading"):
        sailor.update(2.0, SailorInputs(0.0, math.nan, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0))


def test_input_latch_assembles_newest_values() -> None:
    latch = InputLatch()
    assert not latch.ready
    latch.feed(
        [
            ImuSample(0.0, 1.0, 0.1, 0.0, 0.02, 0.0, 0.0, -9.81),
            WindSample(0.0, -1.0, 5.0),
            GpsVel(0.0, 1.0, 2.0, math.hypot(1.0, 2.0), 0.0),
            ActuatorStateSample(0.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0),
            ImuSample(0.05, 1.1, 0.12, 0.0, 0.03, 0.0, 0.0, -9.81),
            AisReport(mmsi=123456789, msg_type=1, stamp=0.05, lat_deg=1.0, lon_deg=2.0, sog_mps=3.0),
            object(),
        ]
    )
    latch.on_heading_cmd(2.0)
    latch.on_blocked({"right": 0.2})
    inp = latch.inputs()
    assert latch.ready
    assert (inp.heading, inp.yaw_rate, inp.heel) == (1.1, 0.03, 0.12)
    assert (inp.apparent_wind_angle, inp.apparent_wind_speed) == (-1.0, 5.0)
    assert (inp.vel_north, inp.vel_east) == (1.0, 2.0)
    assert (inp.rudder_left_measured, inp.sail_measured) == (0.1, 0.3)
    assert inp.heading_cmd == 2.0 and inp.blocked == {"right": 0.2}
    assert np.isnan(InputLatch().inputs().heading)


def test_safe_mode_centres_rudders_and_luffs_the_sail() -> None:
    sailor = Sailor()
    st = BoatState(0, 0, D(30), 2.0, 0.0, 0.0)
    for k in range(30):
        cmd, s = sailor.update(0.1 * k, sensor_view(st, ENV, D(80)))
    assert abs(cmd.rudder_left) > D(2)
    base = sensor_view(st, ENV, D(80))
    safe = SailorInputs(**{**base.__dict__, "safe_mode": True})
    rate = sailor.config.rudder.rate_max_rps
    prev = cmd.rudder_left
    for k in range(30, 200):
        cmd, s = sailor.update(0.1 * k, safe)
        assert abs(cmd.rudder_left - prev) <= rate * 0.1 + 1e-12
        prev = cmd.rudder_left
    assert s.mode == "safe" and s.alpha_sail == 0.0
    assert cmd.rudder_left == 0.0 and cmd.rudder_right == 0.0
    aws, awa = apparent_wind(st, ENV)
    assert wrap_pi(awa + cmd.sail) == pytest.approx(0.0, abs=1e-9)  # luffing


def test_latch_steers_by_course_over_ground_in_imu_failsafe() -> None:
    latch = InputLatch()
    latch.on_failsafe(False, cog_heading=True)
    latch.cog_rate_filter_s = 0.0
    for k in range(5):  # turning to starboard at 0.05 rad/s, 2 m/s
        cog = 0.3 + 0.05 * 0.2 * k
        latch.on_gps_vel(2.0 * math.cos(cog), 2.0 * math.sin(cog), 0.2 * k)
    assert latch.ready
    inp = latch.inputs()
    assert inp.heading == pytest.approx(0.3 + 0.05 * 0.8)
    assert inp.yaw_rate == pytest.approx(0.05)
    latch.on_failsafe(True)
    assert latch.inputs().safe_mode and math.isnan(latch.inputs().heading)


def test_packaged_parameter_file_matches_the_core_defaults() -> None:
    from pathlib import Path

    import yaml

    path = Path(__file__).resolve().parents[3] / "src" / "avalon_control" / "config" / "sailor.yaml"
    params = yaml.safe_load(path.read_text())["/**"]["ros__parameters"]
    node_only = {"rate_hz", "lockstep", "gc_after_tick", "boat_params", "lockstep_input_timeout_s"}
    flat = {k: v for k, v in params.items() if k not in node_only}
    cfg = config_from_params(flat)
    defaults = config_to_params(SailorConfig())
    assert set(flat) | {"control_period_s"} == set(defaults)
    for k, v in config_to_params(cfg).items():
        assert v == pytest.approx(defaults[k], rel=1e-9) if not isinstance(v, str) else v == defaults[k]


def test_status_residual_is_at_the_inverted_angle() -> None:
    sailor = Sailor()
    sailor.set_param("rudder_rate_max_rps", 0.05)  # the command lags the inversion
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0)
    sailor.update(0.0, sensor_view(st, ENV, 0.0))
    cmd, s = sailor.update(0.1, sensor_view(st, ENV, D(30)))
    assert s.solver_case == "root" and abs(s.solver_residual) < 1e-6 * max(1.0, abs(s.torque_desired))
    assert abs(s.torque_achieved - s.torque_desired) > 1.0  # slew-limited command falls short
