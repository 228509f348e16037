"""Acceptance tests of the thesis ch. 2 boat model (avalon_common.core.model)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from avalon_common.core.angles import wrap_pi
from avalon_common.core.coefficients import foil_lift_drag, hull_wind_coefficients, lift_drag
from avalon_common.core.model import (
    Actuators,
    BoatParams,
    BoatState,
    Environment,
    ModelError,
    ModelParamsError,
    RudderMomentCurve,
    apparent_wind,
    compute_forces,
    derivatives,
    load_params,
    moment_without_rudders,
    predict_yaw_rate,
    rudder_forces,
    rudder_moment,
    rudder_water_angle,
    step,
)
from avalon_common.core.polar import best_steady_state

KN = 0.514444
P = BoatParams()
DT = 0.05


def simulate(env, act_fn, state, seconds, dt=DT, method="thesis", params=P):
    """Integrate; act_fn(t, state) -> Actuators. Returns the list of states."""
    out = [state]
    for i in range(int(round(seconds / dt))):
        t = i * dt
        state = step(params, state, env, act_fn(t, state), t, dt, method)
        out.append(state)
    return out


def heading_hold(target, sail, gain=1.0, damp=0.8, trim=0.0):
    """Simple PD rudder law around ``trim`` (positive rudder turns to starboard)."""

    def act(t, s):
        d = trim - gain * wrap_pi(s.heading - target) - damp * s.yaw_rate
        d = max(-P.rudder_limit_rad, min(P.rudder_limit_rad, d))
        return Actuators(d, d, sail)

    return act


def fixed(act):
    return lambda t, s: act


# ---------------------------------------------------------------- basic physics


@pytest.mark.parametrize("method", ["thesis", "rk4"])
def test_no_wind_no_current_boat_stays_still(method):
    env = Environment(0.0, 0.0)
    traj = simulate(
        env, fixed(Actuators(0.2, -0.1, 0.7)), BoatState(5.0, -3.0, 1.0, 0, 0, 0), 20.0, method=method
    )
    last = traj[-1]
    assert (last.x, last.y, last.heading) == (5.0, -3.0, 1.0)
    assert (last.u, last.v, last.yaw_rate, last.heel) == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("method", ["thesis", "rk4"])
def test_current_only_drifts_with_the_current(method):
    cs, cd = 0.8, math.radians(60.0)
    # "Current only": the air moves with the water, so nothing acts on the boat relative
    # to the water and it is carried exactly at the current's velocity over ground.
    env = Environment(cs, (cd + math.pi) % (2 * math.pi), current_speed=cs, current_dir=cd)
    traj = simulate(env, fixed(Actuators(0.0, 0.0, 0.0)), BoatState(0, 0, 0.3, 0, 0, 0), 30.0, method=method)
    last = traj[-1]
    assert last.x == pytest.approx(cs * math.cos(cd) * 30.0, rel=1e-9)
    assert last.y == pytest.approx(cs * math.sin(cd) * 30.0, rel=1e-9)
    assert abs(last.u) < 1e-12 and abs(last.v) < 1e-12 and abs(last.yaw_rate) < 1e-12
    # In still air the drift makes a small head wind that holds the boat back slightly
    # (sail kept feathered so it cannot sail on that wind).
    env_still = Environment(0.0, 0.0, cs, cd)
    feathered = lambda t, s: Actuators(0.0, 0.0, -apparent_wind(s, env_still)[1])  # noqa: E731
    still_air = simulate(env_still, feathered, BoatState(0, 0, 0.3, 0, 0, 0), 30.0, method=method)[-1]
    along = still_air.x * math.cos(cd) + still_air.y * math.sin(cd)
    assert 0.97 * cs * 30.0 < along < cs * 30.0


@pytest.mark.parametrize("method", ["thesis", "rk4"])
def test_uniform_current_leaves_motion_through_water_unchanged(method):
    # Turning boat, air moving with the water: the current terms of eq. 13-14 must cancel
    # exactly, so the water-relative velocities do not depend on the current and the track
    # is just shifted by the current.
    start = BoatState(0, 0, 0.2, 2.5, 0.1, 0.05)
    act = fixed(Actuators(0.3, 0.3, 0.0))
    still = simulate(Environment(0.0, 0.0), act, start, 20.0, method=method)
    cs, cd = 1.0, math.radians(200.0)
    env = Environment(cs, cd - math.pi, cs, cd)
    flowing = simulate(env, act, start, 20.0, method=method)
    for a, b in zip(still, flowing, strict=False):
        assert b.u == pytest.approx(a.u, abs=1e-9)
        assert b.v == pytest.approx(a.v, abs=1e-9)
        assert b.yaw_rate == pytest.approx(a.yaw_rate, abs=1e-9)
    assert flowing[-1].x - still[-1].x == pytest.approx(cs * math.cos(cd) * 20.0, abs=1e-6)
    assert flowing[-1].y - still[-1].y == pytest.approx(cs * math.sin(cd) * 20.0, abs=1e-6)
    # ... and the reported current forces are the thesis's m*v_c*r terms.
    f = compute_forces(P, flowing[100], env, Actuators(0.3, 0.3, 0.0))
    psi = flowing[100].heading
    vc = cs * math.sin(cd - psi)
    assert f.current[0] == pytest.approx(-P.mass_kg * vc * flowing[100].yaw_rate)


@pytest.mark.parametrize("method", ["thesis", "rk4"])
def test_damping_only_speed_decays_monotonically(method):
    traj = simulate(
        Environment(0.0, 0.0),
        fixed(Actuators(0.0, 0.0, 0.0)),
        BoatState(0, 0, 0, 3.5, 0.6, 0.3),
        60.0,
        method=method,
    )
    speed = np.array([math.hypot(s.u, s.v) for s in traj])
    energy = np.array(
        [0.5 * P.mass_kg * (s.u**2 + s.v**2) + 0.5 * P.inertia_z_kgm2 * s.yaw_rate**2 for s in traj]
    )
    assert np.all(np.diff(speed) < 0.0)
    assert np.all(np.diff(energy) < 0.0)
    assert speed[-1] < 0.2 * speed[0]
    assert abs(traj[-1].yaw_rate) < 0.01


def test_wind_from_port_and_starboard_give_mirrored_trajectories():
    twa = math.radians(70.0)
    env_s = Environment(7.0, twa, 0.3, math.radians(30), 0.4, 3.0, math.radians(120))
    env_p = Environment(
        7.0,
        -twa % (2 * math.pi),
        0.3,
        math.radians(-30) % (2 * math.pi),
        0.4,
        3.0,
        math.radians(-120) % (2 * math.pi),
    )

    def act_s(t, s):
        d = 0.15 * math.sin(0.3 * t)
        return Actuators(d, 0.8 * d, -0.6)

    def act_p(t, s):  # mirrored: left <-> right swap sides and signs
        a = act_s(t, s)
        return Actuators(-a.rudder_right, -a.rudder_left, -a.sail)

    for method in ("thesis", "rk4"):
        ts = simulate(env_s, act_s, BoatState(0, 0, 0, 1.0, 0, 0), 40.0, method=method)
        tp = simulate(env_p, act_p, BoatState(0, 0, 0, 1.0, 0, 0), 40.0, method=method)
        for a, b in zip(ts, tp, strict=False):
            assert b.x == pytest.approx(a.x, abs=1e-9)
            assert b.y == pytest.approx(-a.y, abs=1e-9)
            assert wrap_pi(b.heading + a.heading) == pytest.approx(0.0, abs=1e-9)
            assert b.u == pytest.approx(a.u, abs=1e-9)
            assert b.v == pytest.approx(-a.v, abs=1e-9)
            assert b.yaw_rate == pytest.approx(-a.yaw_rate, abs=1e-9)
            assert b.heel == pytest.approx(-a.heel, abs=1e-9)
        assert abs(ts[-1].y) > 5.0  # the run actually went somewhere sideways


@pytest.mark.parametrize("delta", [0.1, 0.3])
def test_positive_rudder_turns_bow_to_starboard(delta):
    env = Environment(0.0, 0.0)
    start = BoatState(0, 0, 1.0, 2.0, 0, 0)
    right = simulate(env, fixed(Actuators(delta, delta, 0.0)), start, 5.0)
    left = simulate(env, fixed(Actuators(-delta, -delta, 0.0)), start, 5.0)
    assert right[-1].yaw_rate > 0.0 and wrap_pi(right[-1].heading - 1.0) > 0.1
    assert left[-1].yaw_rate < 0.0 and wrap_pi(left[-1].heading - 1.0) < -0.1
    # each rudder alone does it too
    one = simulate(env, fixed(Actuators(0.0, delta, 0.0)), start, 5.0)
    assert 0.0 < wrap_pi(one[-1].heading - 1.0) < wrap_pi(right[-1].heading - 1.0)


@pytest.mark.parametrize("awa_deg", [-150.0, -90.0, -40.0, 20.0, 60.0, 120.0])
def test_sail_at_zero_angle_of_attack_gives_only_drag(awa_deg):
    state = BoatState(0, 0, 0.0, 0.0, 0.0, 0.0, 0.1)
    env = Environment(6.0, math.radians(awa_deg) % (2 * math.pi))
    aws, awa = apparent_wind(state, env)
    sail = -awa  # alpha_sail = awa + sail = 0: sail feathered in the wind
    f = compute_forces(P, state, env, Actuators(0.0, 0.0, sail))
    assert f.alpha_sail == pytest.approx(0.0, abs=1e-12)
    xs, ys, _ = f.sail
    # Force along the apparent wind's flow direction only (no lift), of drag size.
    flow = (-math.cos(awa), -math.sin(awa))
    assert xs * flow[1] - ys * flow[0] == pytest.approx(0.0, abs=1e-9)
    q = 0.5 * P.rho_air * aws**2 * P.sail_area_m2 * math.cos(0.1) ** 2
    assert math.hypot(xs, ys) == pytest.approx(q * P.sail_cd0, rel=1e-9)
    if abs(awa_deg) < 90.0:
        assert xs < 0.0  # no drive upwind


def test_sail_drives_when_trimmed_and_heels_to_leeward():
    env = Environment(7.0, math.radians(90.0))  # wind from starboard
    state = BoatState(0, 0, 0, 0.0, 0, 0)
    f = compute_forces(P, state, env, Actuators(0, 0, math.radians(-75.0)))  # alpha 15 deg
    assert f.sail[0] > 0.5 * 0.5 * P.rho_air * 49.0 * P.sail_area_m2
    assert f.sail[1] < 0.0  # pushed to port
    assert f.heel_target < 0.0  # port side down
    # Quasi-static heel balances heeling and righting moments.
    w_gm = P.mass_kg * P.gravity * P.metacentric_height_m
    assert w_gm * math.sin(f.heel_target) == pytest.approx(f.sail[1] * P.sail_ce_height_m)


def test_beam_reach_settles_at_steady_speed():
    env = Environment(6.5, math.radians(90.0))
    traj = simulate(env, heading_hold(0.0, math.radians(-50.0)), BoatState(0, 0, 0, 0, 0, 0), 150.0)
    u = np.array([s.u for s in traj])
    tail = u[-int(30.0 / DT) :]
    assert tail.max() - tail.min() < 0.005 * tail.mean()
    assert tail.mean() > 2.0
    assert abs(wrap_pi(traj[-1].heading)) < 0.1  # PD hold: small offset for the weather helm
    assert abs(traj[-1].yaw_rate) < 1e-6


@pytest.mark.parametrize("tws_kn", [12.0, 13.5, 15.0])
def test_top_speed_on_reach_about_6_knots_with_small_drift(tws_kn):
    tws = tws_kn * KN
    best = max((best_steady_state(P, tws, math.radians(h)) for h in (80, 95, 110)), key=lambda s: s.speed)
    # The steady state is reached by simulation from rest with that sail.
    traj = simulate(
        Environment(tws, best.twa_heading),
        heading_hold(0.0, best.sail, trim=best.rudder),
        BoatState(0, 0, 0, 0, 0, 0),
        120.0,
    )
    last = traj[-1]
    assert last.u == pytest.approx(best.u, rel=0.01)
    assert 5.0 * KN < last.u < 7.0 * KN
    assert abs(last.v) < 0.08 * last.u  # leeway under ~4.5 deg


def test_13_5_knots_reach_is_close_to_6_knots():
    best = max(
        (best_steady_state(P, 13.5 * KN, math.radians(h)) for h in (85, 95, 105)), key=lambda s: s.speed
    )
    assert best.u / KN == pytest.approx(6.0, abs=0.4)


@pytest.mark.parametrize("tws", [6.0, 20.0])
def test_stable_at_dt_0_05_and_thesis_agrees_with_rk4(tws):
    env = Environment(tws, math.radians(100.0), 0.4, 1.0, 0.6 if tws > 10 else 0.0, 3.5, 2.0)

    def act(t, s):  # a zig-zag on a reach with rudder and sail changes
        d = 0.15 * math.sin(2 * math.pi * t / 20.0)
        return Actuators(d, d, -0.7 - 0.3 * 0.5 * (1 - math.cos(math.pi * t / 60.0)))

    start = BoatState(0, 0, 0, 0.5, 0, 0)
    th = simulate(env, act, start, 60.0, method="thesis")
    rk = simulate(env, act, start, 60.0, method="rk4")
    # reference: fine steps with the same zero-order hold of the actuators as dt = 0.05
    held = lambda t, s: act(math.floor(t / DT + 1e-6) * DT, s)  # noqa: E731
    ref = simulate(env, held, start, 60.0, dt=0.005, method="rk4")[::10]
    for traj in (th, rk):
        assert all(math.isfinite(s.x + s.y + s.u + s.v + s.yaw_rate + s.heel) for s in traj)
        assert max(abs(s.u) for s in traj) < 6.0
        assert max(abs(s.yaw_rate) for s in traj) < 1.5
    dist = max(math.hypot(s.x, s.y) for s in ref)
    for a, b, c in zip(th, rk, ref, strict=False):
        assert math.hypot(a.x - c.x, a.y - c.y) < 0.03 * dist
        assert math.hypot(b.x - c.x, b.y - c.y) < 0.005 * dist
        assert abs(a.u - c.u) < 0.15 and abs(b.u - c.u) < 0.02  # thesis: 1st order
        assert abs(wrap_pi(a.heading - b.heading)) < 0.05


def test_bad_inputs_rejected():
    args = (P, BoatState(0, 0, 0, 0, 0, 0), Environment(0, 0), Actuators(0, 0, 0), 0.0)
    with pytest.raises(ModelError, match="method"):
        step(*args, DT, method="euler")
    with pytest.raises(ModelError, match="dt"):
        step(*args, 0.0)
    with pytest.raises(ModelError, match="dt"):
        step(*args, math.nan)
    with pytest.raises(ModelError, match="side"):
        rudder_moment(P, args[1], args[2], 0.1, "middle")


@pytest.mark.parametrize("method", ["thesis", "rk4"])
def test_heel_lag_and_quasi_static_heel(method):
    env = Environment(8.0, math.radians(90.0))
    act = Actuators(0.0, 0.0, math.radians(-70.0))
    s0 = BoatState(0, 0, 0, 1.0, 0, 0, 0.0)
    target = compute_forces(P, s0, env, act).heel_target
    assert target < -0.05
    lagged = step(P, s0, env, act, 0.0, DT, method)
    assert target < lagged.heel < 0.0  # moves towards the target, not all the way
    assert lagged.heel == pytest.approx(target * DT / P.heel_tau_s, rel=0.1)
    static = dataclasses.replace(P, heel_tau_s=0.0)
    assert step(static, s0, env, act, 0.0, DT, method).heel == pytest.approx(target)


# ---------------------------------------------------------------- rudders, eq. 7-9, 20-26, 39

CRUISE = BoatState(0, 0, 0.5, 3.0, -0.15, 0.03, -0.2)
ENV = Environment(7.0, 1.9, 0.2, 0.5, 0.3, 3.0, 2.5)


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("state", [CRUISE, dataclasses.replace(CRUISE, u=2.0, v=-0.1, heel=0.3)])
def test_rudder_moment_monotonic_within_limits_at_cruising_speed(side, state):
    lim = P.rudder_limit_rad
    moments = np.array([rudder_moment(P, state, ENV, d, side) for d in np.linspace(-lim, lim, 301)])
    assert np.all(np.diff(moments) > 0.0)
    assert moments[0] < 0.0 < moments[-1]


def test_moment_split_adds_up_to_total():
    act = Actuators(0.12, -0.05, -0.7)
    f = compute_forces(P, CRUISE, ENV, act, t=3.0)
    n = (
        moment_without_rudders(P, CRUISE, ENV, act.sail, t=3.0)
        + rudder_moment(P, CRUISE, ENV, act.rudder_left, "left", t=3.0)
        + rudder_moment(P, CRUISE, ENV, act.rudder_right, "right", t=3.0)
    )
    assert n == pytest.approx(f.total[2], rel=1e-12)
    assert rudder_forces(P, CRUISE, act.rudder_left, "left") == pytest.approx(f.rudder_left)
    for i in range(3):
        assert f.total[i] == pytest.approx(
            sum(
                getattr(f, k)[i]
                for k in ("sail", "rudder_left", "rudder_right", "damping", "current", "wind", "waves")
            )
        )


def test_rudder_water_angle_is_the_zero_lift_rudder_angle():
    for side in ("left", "right"):
        wa = rudder_water_angle(P, CRUISE, side)
        # eq. 9: sway plus rotation at the rudder, both turn the local flow
        ry = -P.rudder_y_m if side == "left" else P.rudder_y_m
        expect = -math.atan2(CRUISE.v + CRUISE.yaw_rate * P.rudder_x_m, CRUISE.u - CRUISE.yaw_rate * ry)
        assert wa == pytest.approx(expect)
        fx, fy, _ = rudder_forces(P, CRUISE, wa, side)
        # at zero angle of attack only drag: force along the rudder's velocity
        vx, vy = CRUISE.u - CRUISE.yaw_rate * ry, CRUISE.v + CRUISE.yaw_rate * P.rudder_x_m
        assert fx * vy - fy * vx == pytest.approx(0.0, abs=1e-9)
        assert fx < 0.0


def test_heel_dependent_rudder_area_eq39():
    heeled = dataclasses.replace(CRUISE, v=0.0, yaw_rate=0.0, heel=0.3)  # starboard down
    upright = dataclasses.replace(heeled, heel=0.0)
    d = 0.2
    nl, nr = (rudder_moment(P, heeled, ENV, d, s) for s in ("left", "right"))
    nl0, nr0 = (rudder_moment(P, upright, ENV, d, s) for s in ("left", "right"))
    assert nr == pytest.approx(nr0)  # leeward rudder stays in
    assert nl == pytest.approx(nl0 * (1.0 - 0.3 / P.heel_rudder_out_rad))  # windward lifts out
    # both together: A_r (1 - beta / (2 beta_max)) as eq. 39 (compare the side forces: at
    # zero yaw rate both rudders see the same flow)
    yl, yr = (rudder_forces(P, heeled, d, s)[1] for s in ("left", "right"))
    yl0, yr0 = (rudder_forces(P, upright, d, s)[1] for s in ("left", "right"))
    assert yl + yr == pytest.approx((yl0 + yr0) * (1.0 - 0.3 / (2 * P.heel_rudder_out_rad)))
    out = dataclasses.replace(heeled, heel=-0.7)  # port down beyond beta_max: right rudder out
    assert rudder_moment(P, out, ENV, d, "right") == 0.0
    off = dataclasses.replace(P, heel_rudder_area=False)
    assert rudder_moment(off, heeled, ENV, d, "left") == pytest.approx(nl0)


@pytest.mark.parametrize("heel_area", [True, False])
def test_rudder_moment_curve_is_rudder_moment_at_a_frozen_flow(heel_area):
    params = dataclasses.replace(P, heel_rudder_area=heel_area)
    rng = np.random.default_rng(4)
    for _ in range(40):
        st = BoatState(
            0.0,
            0.0,
            rng.uniform(0, 6.28),
            rng.uniform(-0.5, 3.5),
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.8, 0.8),
        )
        both = RudderMomentCurve(params, st)
        left = RudderMomentCurve(params, st, ("left",))
        right = RudderMomentCurve(params, st, ("right",))
        for d in rng.uniform(-3.2, 3.2, 7):  # past stall and wrapped too
            nl = rudder_moment(params, st, ENV, d, "left")
            nr = rudder_moment(params, st, ENV, d, "right")
            assert left(d) == pytest.approx(nl, rel=1e-12, abs=1e-9)
            assert right(d) == pytest.approx(nr, rel=1e-12, abs=1e-9)
            assert both(d) == pytest.approx(nl + nr, rel=1e-12, abs=1e-9)
    rest = BoatState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert RudderMomentCurve(P, rest)(0.3) == 0.0
    with pytest.raises(ModelError, match="rudder side"):
        RudderMomentCurve(P, rest, ("middle",))


def test_predict_yaw_rate_matches_thesis_step():
    act = Actuators(0.1, 0.1, -0.6)
    nxt = step(P, CRUISE, ENV, act, 2.0, DT, "thesis")
    assert predict_yaw_rate(P, CRUISE, ENV, act, 2.0, DT) == pytest.approx(nxt.yaw_rate, rel=1e-12)
    f = compute_forces(P, CRUISE, ENV, act, 2.0)
    assert nxt.yaw_rate == pytest.approx(CRUISE.yaw_rate + f.total[2] / P.inertia_z_kgm2 * DT)


def test_derivatives_consistent_with_forces():
    act = Actuators(0.1, 0.0, -0.6)
    f = compute_forces(P, CRUISE, ENV, act, 1.0)
    d = derivatives(P, CRUISE, ENV, act, 1.0)
    u_c = 0.2 * math.cos(0.5 - CRUISE.heading)
    v_c = 0.2 * math.sin(0.5 - CRUISE.heading)
    m = P.mass_kg
    # eq. 13 with the Coriolis term on the velocity over ground
    assert d[3] == pytest.approx(f.total[0] / m + (CRUISE.v + v_c) * CRUISE.yaw_rate)
    assert d[4] == pytest.approx(f.total[1] / m - (CRUISE.u + u_c) * CRUISE.yaw_rate)
    assert d[5] == pytest.approx(f.total[2] / P.inertia_z_kgm2)
    assert d[3:6] == pytest.approx(f.accel)
    assert d[6] == pytest.approx((f.heel_target - CRUISE.heel) / P.heel_tau_s)


# ---------------------------------------------------------------- environment terms


def test_apparent_wind_vector_sum():
    env = Environment(5.0, math.radians(45.0), 1.0, math.radians(90.0))
    s = BoatState(0, 0, 0.0, 2.0, 0.0, 0.0)
    aws, awa = apparent_wind(s, env)
    # over ground the boat moves (2, 1) (north, east); wind blows towards (-3.54, -3.54)
    wx, wy = -5.0 * math.cos(math.pi / 4) - 2.0, -5.0 * math.sin(math.pi / 4) - 1.0
    assert aws == pytest.approx(math.hypot(wx, wy))
    assert awa == pytest.approx(math.atan2(-wy, -wx))
    assert 0.0 < awa < math.radians(45.0)  # apparent wind comes from further forward
    f = compute_forces(P, s, env, Actuators(0, 0, 0))
    assert (f.apparent_wind_speed, f.apparent_wind_angle) == pytest.approx((aws, awa))


def test_hull_windage_pushes_downwind():
    s = BoatState(0, 0, 0, 0, 0, 0)
    ahead = compute_forces(P, s, Environment(10.0, 0.0), Actuators(0, 0, 0))
    beam = compute_forces(P, s, Environment(10.0, math.pi / 2), Actuators(0, 0, 0))
    assert ahead.wind[0] < 0.0 and ahead.wind[1] == pytest.approx(0.0, abs=1e-9)
    assert beam.wind[1] < 0.0 and beam.wind[0] == pytest.approx(0.0, abs=1e-9)
    cx, cy, cn = hull_wind_coefficients(math.pi / 4, 0.03, 0.08, 0.01)
    assert (cx, cy, cn) == pytest.approx((-0.03 / math.sqrt(2), -0.08 / math.sqrt(2), -0.01))


def test_wave_forces_repeat_at_encounter_period():
    h, tw = 0.5, 3.0
    env = Environment(0.0, 0.0, wave_height=h, wave_period=tw, wave_dir=0.3)
    omega = 2 * math.pi / tw
    k = omega**2 / 9.81
    u = 2.0
    heading = 0.0
    omega_e = omega - k * u * math.cos(0.3 - heading)  # boat heads north at u
    te = 2 * math.pi / abs(omega_e)

    def waves(t):
        s = BoatState(u * t, 0.0, heading, u, 0.0, 0.0)
        return compute_forces(P, s, env, Actuators(0, 0, 0), t).waves

    for t0 in (0.0, 0.7, 2.1):
        assert waves(t0 + te) == pytest.approx(waves(t0), abs=1e-6)
        assert waves(t0 + 0.5 * te) == pytest.approx(tuple(-f for f in waves(t0)), abs=1e-6)
    amp = max(abs(waves(t)[0]) for t in np.linspace(0, te, 50))
    a = 1025 * 9.81 * (1 - math.exp(-k * P.hull_draft_m)) / k**2
    b, c = k * P.length_m / 2 * math.cos(0.3), k * P.beam_m / 2 * math.sin(0.3)
    # eq. 11-12: X amplitude 2 a B sin(b) sin(c)/c * k h/2
    assert amp == pytest.approx(2 * a * P.beam_m * math.sin(b) * math.sin(c) / c * k * h / 2, rel=1e-3)
    calm = compute_forces(P, BoatState(0, 0, 0, u, 0, 0), Environment(0.0, 0.0), Actuators(0, 0, 0))
    assert calm.waves == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------- coefficient curves


@pytest.mark.parametrize("foil", [P.sail_foil, P.rudder_foil])
def test_coefficient_curves_shape(foil):
    alphas = np.radians(np.linspace(-180, 180, 721))
    cl = np.array([lift_drag(a, foil)[0] for a in alphas])
    cd = np.array([lift_drag(a, foil)[1] for a in alphas])
    assert np.allclose(cl, -cl[::-1], atol=1e-12)  # odd
    assert np.allclose(cd, cd[::-1], atol=1e-12)  # even
    assert np.all(cd >= foil.cd0 - 1e-12)
    assert lift_drag(0.01, foil)[0] == pytest.approx(foil.cl_slope * 0.01, rel=0.01)
    # lift peaks near stall then drops towards the flat plate
    i_peak = int(np.argmax(cl))
    assert math.degrees(alphas[i_peak]) == pytest.approx(math.degrees(foil.alpha_stall_rad), abs=8.0)
    assert lift_drag(foil.alpha_stall_rad + 0.25, foil)[0] < 0.8 * cl[i_peak]
    cl90, cd90 = lift_drag(math.pi / 2, foil)
    assert cl90 == pytest.approx(0.0, abs=1e-4)
    assert cd90 == pytest.approx(foil.cd0 + foil.cd_flat, abs=1e-4)
    assert max(np.abs(np.diff(cl))) < 0.1  # smoothly joined (0.5 deg steps)
    # wrapping: alpha and alpha + 2 pi are the same
    assert foil_lift_drag(0.3 + 2 * math.pi, *dataclasses.astuple(foil)) == pytest.approx(
        lift_drag(0.3, foil)
    )


# ---------------------------------------------------------------- parameters


def test_default_yaml_matches_defaults_and_digest_is_stable():
    p = load_params()
    assert p == BoatParams()
    assert p.digest() == BoatParams().digest()
    assert dataclasses.replace(p, mass_kg=401.0).digest() != p.digest()
    assert 3.5 < p.length_m < 4.5 and 300 < p.mass_kg < 500 and 7 < p.sail_area_m2 < 9
    assert 0.45 < p.rudder_limit_rad < 0.6


def test_params_yaml_bad_key_names_the_key(tmp_path):
    f = tmp_path / "boat.yaml"
    f.write_text("mass_kg: 380\nsail_aera_m2: 8\n")
    with pytest.raises(ModelParamsError, match="sail_aera_m2"):
        load_params(f)
    f.write_text("boat:\n  mass_kg: 380\n  rudder_area_m2: 0.05\n")
    p = load_params(f)
    assert p.mass_kg == 380.0 and p.rudder_area_m2 == 0.05
    f.write_text("mass_kg: heavy\n")
    with pytest.raises(ModelParamsError, match="mass_kg"):
        load_params(f)
    f.write_text("damp_sway: -3\n")
    with pytest.raises(ModelParamsError, match="damp_sway"):
        load_params(f)
    f.write_text("heel_rudder_area: 1\n")
    with pytest.raises(ModelParamsError, match="heel_rudder_area"):
        load_params(f)
    with pytest.raises(ModelParamsError, match="missing.yaml"):
        load_params(tmp_path / "missing.yaml")
    with pytest.raises(ModelParamsError, match="rudder_x_m"):
        BoatParams.from_dict({"rudder_x_m": 1.0})
    with pytest.raises(ModelParamsError, match="mapping"):
        BoatParams.from_dict([1, 2])  # type: ignore[arg-type]


def _random_wind_sea_and_actuators(rng: np.random.Generator):
    """Wind, current, regular waves (or none) and actuator angles drawn over the model's range."""
    from avalon_common.core import model as m

    env = m.Environment(
        true_wind_speed=rng.uniform(0.0, 12.0),
        true_wind_dir=rng.uniform(0.0, 2 * math.pi),
        current_speed=rng.uniform(0.0, 1.0),
        current_dir=rng.uniform(0.0, 2 * math.pi),
        wave_height=rng.uniform(0.0, 2.0),
        wave_period=rng.choice([0.0, 3.5]),
        wave_dir=rng.uniform(0.0, 2 * math.pi),
    )
    return env, m.Actuators(*rng.uniform(-0.5, 0.5, 2), sail=rng.uniform(-1.4, 1.4))


def test_predict_yaw_rates_equals_one_prediction_per_rate_bit_for_bit():
    from avalon_common.core import model as m

    p = m.BoatParams()
    rng = np.random.default_rng(4)
    for _ in range(300):
        env, act = _random_wind_sea_and_actuators(rng)
        u, v, r, heel = rng.uniform(-0.5, 4.0), rng.uniform(-0.5, 0.5), 0.1, rng.uniform(-0.7, 0.7)
        st = m.BoatState(3.0, -2.0, rng.uniform(0.0, 2 * math.pi), u, v, r, heel)
        rates = [*rng.uniform(-0.5, 0.5, 8), 0.0]
        one = [
            m.predict_yaw_rate(p, dataclasses.replace(st, yaw_rate=float(q)), env, act, 12.3, 0.1)
            for q in rates
        ]
        assert m.predict_yaw_rates(p, st, env, act, 12.3, 0.1, rates) == one


def test_sway_acceleration_fn_equals_the_derivative_bit_for_bit():
    from avalon_common.core import model as m

    p = m.BoatParams()
    rng = np.random.default_rng(5)
    for _ in range(200):
        env, act = _random_wind_sea_and_actuators(rng)
        st = m.BoatState(*rng.uniform(-50, 50, 2), rng.uniform(0, 6.3), *rng.uniform(-0.5, 3.0, 4))
        accel = m.sway_acceleration_fn(p, st, env, act, 7.5)
        for v in rng.uniform(-2.0, 2.0, 5):
            assert accel(v) == m.derivatives(p, dataclasses.replace(st, v=float(v)), env, act, 7.5)[4]
