"""Tests of the torque -> rudder inversion and the rudder controllers."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from avalon_common.core.model import (
    BoatParams,
    BoatState,
    Environment,
    moment_without_rudders,
    rudder_moment,
    rudder_water_angle,
)
from avalon_control.core.errors import ControlConfigError, ControlError
from avalon_control.core.rudder import (
    InversionSettings,
    RudderConfig,
    RudderController,
    RudderInputs,
    invert_rudder_torque,
    leeway_correction,
)

D = math.radians
P = BoatParams()
ENV = Environment(6.0, D(300))
SAIL = D(40)


def total_moment(params, state, env, sail, left, right):
    return (
        moment_without_rudders(params, state, env, sail)
        + rudder_moment(params, state, env, left, "left")
        + rudder_moment(params, state, env, right, "right")
    )


STATES = [
    BoatState(0, 0, 0.0, 2.5, 0.05, 0.0, D(8)),
    BoatState(0, 0, D(90), 1.2, -0.1, 0.15, D(-12)),
    BoatState(0, 0, D(200), 3.0, 0.2, -0.2, D(20)),
]


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("torque", [-600.0, -150.0, 0.0, 40.0, 300.0])
def test_inverted_angle_reproduces_torque(state: BoatState, torque: float) -> None:
    res = invert_rudder_torque(P, state, ENV, SAIL, torque)
    achieved = total_moment(P, state, ENV, SAIL, res.angle, res.angle)
    if res.case == "root":
        assert abs(achieved - torque) <= 1e-6 * max(abs(torque), 1.0)
        assert res.iterations > 0 or abs(achieved - torque) == 0.0
        assert abs(res.angle) <= P.rudder_limit_rad
    else:
        # not reachable: then no angle within the limits gets closer
        grid = np.linspace(-P.rudder_limit_rad, P.rudder_limit_rad, 401)
        best = min(abs(total_moment(P, state, ENV, SAIL, a, a) - torque) for a in grid)
        assert abs(achieved - torque) <= best + 1e-6 * max(abs(torque), 1.0)
    assert res.torque_achieved == pytest.approx(achieved, rel=1e-12, abs=1e-9)


def test_bracket_starts_at_water_angle_and_widens() -> None:
    st = STATES[0]
    wa = np.mean([rudder_water_angle(P, st, s) for s in ("left", "right")])
    small = invert_rudder_torque(P, st, ENV, SAIL, 50.0)
    assert small.case == "root"
    assert small.water_angle == pytest.approx(wa)
    assert small.bracket == pytest.approx((wa - D(7), wa + D(7)))
    big = invert_rudder_torque(P, st, ENV, SAIL, 700.0)
    assert big.case == "root"
    assert big.bracket[1] - big.bracket[0] > D(14) + 1e-9  # had to widen
    assert abs(big.angle - wa) > D(7)


def test_unreachable_torque_saturates_at_the_limit() -> None:
    st = STATES[0]
    res = invert_rudder_torque(P, st, ENV, SAIL, 1e5)
    assert res.case == "saturated"
    assert res.angle == pytest.approx(P.rudder_limit_rad)
    assert res.residual > 0
    neg = invert_rudder_torque(P, st, ENV, SAIL, -1e5)
    assert neg.case == "saturated" and neg.angle == pytest.approx(-P.rudder_limit_rad)


def test_minimum_taken_past_stall_when_no_root() -> None:
    # a wide rudder range with an early stall: |f| has an interior minimum at the lift peak
    p = replace(P, rudder_limit_rad=D(60), rudder_stall_rad=D(25), rudder_stall_width_rad=D(2))
    st = BoatState(0, 0, 0.0, 2.0, 0.0, 0.0, 0.0)
    grid = np.linspace(-p.rudder_limit_rad, p.rudder_limit_rad, 2001)
    peak = max(total_moment(p, st, ENV, SAIL, a, a) for a in grid)
    res = invert_rudder_torque(p, st, ENV, SAIL, peak + 200.0, limits=(-D(60), D(60)))
    assert res.case == "minimum"
    assert D(15) < res.angle < D(35)  # at the stall peak, not at the limit
    assert res.torque_achieved == pytest.approx(peak, rel=1e-3)


def test_low_speed_takes_minimum_of_abs_f() -> None:
    st = BoatState(0, 0, 0.0, 0.15, 0.0, 0.0, 0.0)  # < 0.5 kn
    res = invert_rudder_torque(P, st, ENV, SAIL, 5.0)
    assert res.case in ("minimum", "saturated")
    grid = np.linspace(-P.rudder_limit_rad, P.rudder_limit_rad, 401)
    vals = [abs(total_moment(P, st, ENV, SAIL, a, a) - 5.0) for a in grid]
    assert abs(res.torque_achieved - 5.0) <= min(vals) + 1e-6
    # a reachable small torque at low speed is still met through the minimum
    n0 = total_moment(P, st, ENV, SAIL, 0.0, 0.0)
    res2 = invert_rudder_torque(P, st, ENV, SAIL, n0 + 0.05)
    assert res2.case == "minimum"
    assert res2.torque_achieved == pytest.approx(n0 + 0.05, abs=1e-4)


def test_no_rudder_authority_at_rest_gives_limit_towards_demand() -> None:
    st = BoatState(0, 0, 0.0, 0.0, 0.0, 0.0, 0.0)
    env = Environment(0.0, 0.0)
    res = invert_rudder_torque(P, st, env, 0.0, 10.0)
    assert res.case == "saturated" and res.angle == pytest.approx(P.rudder_limit_rad)


def test_blocked_rudder_solves_for_working_rudder_only() -> None:
    st = STATES[0]
    blocked = D(20)
    res = invert_rudder_torque(P, st, ENV, SAIL, -100.0, blocked={"left": blocked})
    assert res.case == "root" and res.working == ("right",)
    achieved = total_moment(P, st, ENV, SAIL, blocked, res.angle)  # eq. 29
    assert achieved == pytest.approx(-100.0, rel=1e-6)
    n_free = moment_without_rudders(P, st, ENV, SAIL)
    assert res.moment_without_rudders == pytest.approx(n_free + rudder_moment(P, st, ENV, blocked, "left"))
    # the working rudder has to work against the stuck one
    both = invert_rudder_torque(P, st, ENV, SAIL, -100.0)
    assert res.angle < both.angle
    assert res.water_angle == pytest.approx(rudder_water_angle(P, st, "right"))
    none = invert_rudder_torque(P, st, ENV, SAIL, 0.0, blocked={"left": 0.1, "right": -0.1})
    assert none.case == "blocked" and none.working == ()


def test_inversion_rejects_bad_input() -> None:
    with pytest.raises(ControlError, match="NaN"):
        invert_rudder_torque(P, STATES[0], ENV, SAIL, math.nan)
    with pytest.raises(ControlError, match="blocked rudder"):
        invert_rudder_torque(P, STATES[0], ENV, SAIL, 0.0, blocked={"middle": 0.0})
    with pytest.raises(ControlError, match="limits"):
        invert_rudder_torque(P, STATES[0], ENV, SAIL, 0.0, limits=(0.2, 0.1))
    with pytest.raises(ControlConfigError, match="bracket_halfwidth"):
        InversionSettings(bracket_halfwidth_rad=0.0)


def test_heel_dependent_area_is_the_models_flag() -> None:
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0, D(25))
    on = RudderController(P, RudderConfig(heel_rudder_area=True))
    off = RudderController(P, RudderConfig(heel_rudder_area=False))
    assert on.params.heel_rudder_area and not off.params.heel_rudder_area
    r_on = invert_rudder_torque(on.params, st, ENV, SAIL, 200.0)
    r_off = invert_rudder_torque(off.params, st, ENV, SAIL, 200.0)
    # heeled: the windward rudder loses area, so more rudder is needed for the same torque
    assert r_on.angle > r_off.angle
    assert total_moment(on.params, st, ENV, SAIL, r_on.angle, r_on.angle) == pytest.approx(200.0)


def test_leeway_sign_and_limits() -> None:
    # heeled to starboard (wind from port) and drifting to starboard: steer to port
    c = leeway_correction(2.0, 0.1, D(10))
    assert c == pytest.approx(-math.atan(0.1 / 2.0))
    assert leeway_correction(2.0, -0.1, D(-10)) == pytest.approx(math.atan(0.1 / 2.0))
    assert leeway_correction(2.0, 0.1, 0.0) == 0.0  # sign(roll) = 0
    assert leeway_correction(0.1, 0.1, D(10)) == 0.0  # too slow
    assert leeway_correction(2.0, 5.0, D(10), max_rad=D(5)) == pytest.approx(-D(5))
    assert leeway_correction(math.nan, 0.1, D(10)) == 0.0
    assert leeway_correction(2.0, 0.06, D(10), heave=0.08) == pytest.approx(-math.atan(0.1 / 2.0))


def _inputs(**kw) -> RudderInputs:
    base = dict(heading_cmd=0.0, heading=0.0, yaw_rate=0.0, heel=0.0, surge=2.5, sway=0.0, sail=SAIL, env=ENV)
    base.update(kw)
    return RudderInputs(**base)


@pytest.mark.parametrize("mode", ["yaw_rate_cascade", "heading_pid"])
def test_rudder_limits_and_rate_limits_hold(mode: str) -> None:
    cfg = RudderConfig(mode=mode, limit_rad=D(25), rate_max_rps=D(20), leeway_enabled=False)
    ctl = RudderController(P, cfg)
    ctl.reset(0.0, 0.0)
    dt = 0.1
    prev = (0.0, 0.0)
    rng = np.random.default_rng(3)
    for k in range(200):
        heading_cmd = D(120) if (k // 40) % 2 == 0 else D(240)
        dec = ctl.update(
            _inputs(
                heading_cmd=heading_cmd,
                heading=float(rng.uniform(0, 6.28)),
                yaw_rate=float(rng.normal(0, 0.1)),
            ),
            dt,
        )
        for a, b in zip((dec.rudder_left, dec.rudder_right), prev, strict=False):
            assert abs(a) <= D(25) + 1e-12
            assert abs(a - b) <= D(20) * dt + 1e-12
        prev = (dec.rudder_left, dec.rudder_right)


def test_anti_windup_bounds_both_integrators() -> None:
    cfg = RudderConfig(
        leeway_enabled=False,
        heading_pid=replace(RudderConfig().heading_pid, ki=0.5),
        yaw_rate_pid=replace(RudderConfig().yaw_rate_pid, integral_limit=1e4),
    )
    ctl = RudderController(P, cfg)
    # a slow boat that cannot turn: the demand saturates the rudders for a long time
    for _ in range(600):
        dec = ctl.update(_inputs(heading_cmd=D(90), heading=0.0, yaw_rate=0.0, surge=0.6), 0.1)
    assert dec.solver_case == "saturated" and dec.saturation == 1
    # without anti-windup: ki * error * t = 0.5 * 1.57 * 60 s = 47 rad/s and 1500 * 0.2 * 60
    assert ctl.heading_pid.integral <= 0.2 + 1e-9
    assert ctl.yaw_rate_pid.integral < 100.0
    assert abs(dec.rudder_left) == pytest.approx(cfg.limit_rad)


def test_cascade_status_and_direct_yaw_rate_command() -> None:
    ctl = RudderController(P, RudderConfig(leeway_enabled=False))
    dec = ctl.update(_inputs(heading_cmd=D(10)), 0.1)
    assert dec.yaw_rate_desired > 0.0 and dec.torque_desired > 0.0
    assert dec.solver_case == "root" and dec.solver_iterations > 0
    assert dec.rudder_left == dec.rudder_right > 0.0
    ctl.reset()
    dec = ctl.update(_inputs(heading_cmd=D(10), yaw_rate_cmd=-0.01), 0.1)
    assert dec.yaw_rate_desired == pytest.approx(-0.01)  # PID 1 bypassed
    ctl.reset()
    # NaN heading command: hold the heading at the first NaN
    d1 = ctl.update(_inputs(heading_cmd=math.nan, heading=D(50)), 0.1)
    d2 = ctl.update(_inputs(heading_cmd=math.nan, heading=D(45)), 0.1)
    assert d1.heading_cmd_corrected == pytest.approx(D(50))
    assert d2.heading_cmd_corrected == pytest.approx(D(50)) and d2.yaw_rate_desired > 0


def test_desired_yaw_rate_limited_and_slewed() -> None:
    cfg = RudderConfig(leeway_enabled=False, yaw_rate_max_rps=0.1, yaw_accel_max_rps2=0.2)
    ctl = RudderController(P, cfg)
    rs = [ctl.update(_inputs(heading_cmd=D(170)), 0.1).yaw_rate_desired for _ in range(20)]
    assert max(rs) == pytest.approx(0.1)
    assert np.all(np.diff([0.0, *rs]) <= 0.2 * 0.1 + 1e-12)


def test_old_controller_is_heading_pid_straight_to_rudder() -> None:
    cfg = RudderConfig(mode="heading_pid", leeway_enabled=False, rate_max_rps=10.0)
    ctl = RudderController(P, cfg)
    dec = ctl.update(_inputs(heading_cmd=D(10), heading=0.0, yaw_rate=0.0), 0.1)
    g = cfg.old_pid
    assert dec.rudder_target == pytest.approx(g.kp * D(10) + g.ki * D(10) * 0.1)
    assert dec.solver_case == "none" and math.isnan(dec.torque_desired)
    # switching mode at run time resets the loops and uses the cascade
    ctl.set_config(replace(cfg, mode="yaw_rate_cascade"))
    assert ctl.old_pid.integral == 0.0
    assert ctl.update(_inputs(heading_cmd=D(10)), 0.1).solver_case == "root"


def test_blocked_rudder_in_controller_holds_stuck_angle() -> None:
    ctl = RudderController(P, RudderConfig(leeway_enabled=False, rate_max_rps=10.0))
    ctl.reset(0.2, 0.0)
    dec = ctl.update(
        _inputs(heading_cmd=0.0, blocked={"left": 0.2}, rudder_left_measured=0.2, rudder_right_measured=0.0),
        0.1,
    )
    assert dec.rudder_left == pytest.approx(0.2)
    assert dec.rudder_right < 0.0  # counters the stuck left rudder
    st = BoatState(0, 0, 0.0, 2.5, 0.0, 0.0, 0.0)
    assert total_moment(ctl.params, st, ENV, SAIL, 0.2, dec.rudder_target) == pytest.approx(
        dec.torque_desired, rel=1e-6, abs=1e-6
    )


def test_config_validation() -> None:
    with pytest.raises(ControlConfigError, match="mode"):
        RudderConfig(mode="autopilot")
    with pytest.raises(ControlConfigError, match="limit_rad"):
        RudderConfig(limit_rad=3.0)
    with pytest.raises(ControlError, match="dt"):
        RudderController(P).update(_inputs(), 0.0)
    with pytest.raises(ControlError, match="NaN"):
        RudderController(P).update(_inputs(heading=math.nan), 0.1)


def test_reduced_limit_holds_at_once_despite_the_slew_limit() -> None:
    cfg = RudderConfig(leeway_enabled=False, mode="heading_pid", rate_max_rps=D(10))
    ctl = RudderController(P, cfg)
    ctl.reset(0.0, 0.0)
    for _ in range(50):
        dec = ctl.update(_inputs(heading_cmd=D(60)), 0.1)
    assert dec.rudder_left > D(20)
    ctl.set_config(replace(cfg, limit_rad=D(5)))
    dec = ctl.update(_inputs(heading_cmd=D(60)), 0.1)
    assert dec.rudder_left == pytest.approx(D(5))
