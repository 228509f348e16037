"""Closed loop in the simulator core (lockstep, fixed seeds): the acceptance behaviours."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_control.core.maneuvers import yaw_rate_overshoot
from avalon_control.core.sailor import Sailor

D = math.radians


def _sailor(mode: str = "yaw_rate_cascade", leeway: bool = False) -> Sailor:
    s = Sailor()
    s.set_param("rudder_mode", mode)
    s.set_param("leeway.enabled", leeway)
    return s


@pytest.mark.parametrize("seed", [1, 2])
def test_90_degree_turn_settles_without_overshoot(closed_loop, seed: int) -> None:
    scenario, run = closed_loop
    traj, log = run(_sailor(), scenario(), lambda t: 0.0 if t < 10.0 else D(90), 45.0, seed)
    h = np.degrees(np.unwrap(traj.heading))
    t = traj.t
    assert h[t > 10.0].max() - 90.0 <= 5.0  # overshoot
    assert np.all(np.abs(h[t >= 30.0] - 90.0) <= 3.0)  # settled within 20 s
    assert traj.u[-1] > 1.0  # still sailing at speed
    # the desired yaw rate respected its limit and the solver found roots
    assert max(abs(s.yaw_rate_desired) for s in log) <= 0.2 + 1e-12
    cases = [s.solver_case for s in log]
    assert cases.count("root") > 0.95 * len(cases)


@pytest.mark.parametrize("seed", [1, 2])
def test_steady_heading_rms_in_waves_and_gusts(closed_loop, seed: int) -> None:
    # at the top response (wave passthrough and travel budget at their most) the heading
    # is held within 2 deg RMS, better than the old controller on the same seed; the
    # default response keeps to its rudder travel budget and lets the boat yaw with the waves
    scenario, run = closed_loop
    tight = _sailor()
    tight.set_param("response", 9.0)
    traj, _ = run(tight, scenario(waves_m=0.5), lambda t: 0.0, 50.0, seed)
    h = np.degrees(np.unwrap(traj.heading))
    err = h[traj.t >= 10.0]
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms <= 2.0
    traj_old, _ = run(_sailor("heading_pid"), scenario(waves_m=0.5), lambda t: 0.0, 50.0, seed)
    h_old = np.degrees(np.unwrap(traj_old.heading))[traj_old.t >= 10.0]
    assert rms < float(np.sqrt(np.mean(h_old**2)))


def test_zigzag_yaw_rate_overshoot(closed_loop) -> None:
    scenario, run = closed_loop
    switches = [5.0 + 12.0 * k for k in range(4)]

    def profile(t: float) -> float:
        if t < switches[0]:
            return 0.0
        k = int((t - switches[0]) // 12.0)
        return D(20) if k % 2 == 0 else D(340)

    for seed in (1, 2):
        traj, log = run(_sailor(), scenario(), profile, 53.0, seed)
        t = np.array([s.stamp for s in log])
        desired = np.array([s.yaw_rate_desired for s in log])
        actual = np.interp(t, traj.t, traj.yaw_rate)  # true yaw rate
        over = yaw_rate_overshoot(t, desired, actual, switches)
        assert len(over) == 4
        assert over.max() <= 10.0
        # the heading really zig-zags: each swing reaches the other side
        h = np.degrees(np.unwrap(traj.heading))
        assert h.max() > 15.0 and h.min() < -15.0


def test_blocked_rudder_compensation_keeps_the_heading(closed_loop) -> None:
    scenario, run = closed_loop
    sc = scenario()
    sc["faults"] = [
        {"kind": "rudder_blocked", "target": "rudder_left", "start_s": 5.0, "params": {"angle_deg": 12.0}}
    ]

    def told(t: float) -> dict[str, float]:
        return {"left": D(12)} if t > 6.0 else {}  # the health monitor reports it 1 s later

    traj, log = run(_sailor(), sc, lambda t: 0.0, 40.0, 1, blocked=told)
    blind, _ = run(_sailor(), sc, lambda t: 0.0, 40.0, 1)
    h = np.degrees(np.unwrap(traj.heading))
    h_blind = np.degrees(np.unwrap(blind.heading))
    assert np.degrees(traj.rudder_left[-1]) == pytest.approx(12.0, abs=0.5)
    assert np.degrees(traj.cmd_rudder_left[-1]) == pytest.approx(12.0)  # no fight with it
    assert np.degrees(blind.cmd_rudder_left[-1]) < 0.0  # fights the net
    assert np.all(np.abs(h[traj.t >= 20.0]) <= 3.0)
    assert np.abs(h).max() < np.abs(h_blind).max()
    assert np.degrees(np.mean(traj.rudder_right[traj.t >= 20.0])) < -5.0
    assert log[-1].blocked_rudder == "left"


def test_leeway_compensation_brings_course_over_ground_to_the_command(closed_loop) -> None:
    scenario, run = closed_loop
    errs = {}
    for leeway in (False, True):
        traj, log = run(_sailor(leeway=leeway), scenario(gust_kn=0.5), lambda t: 0.0, 60.0, 1)
        sel = traj.t >= 30.0
        cog_err = np.degrees(np.angle(np.exp(1j * traj.cog[sel])))
        errs[leeway] = abs(float(np.mean(cog_err)))
        if leeway:
            assert np.mean([s.leeway_correction for s in log[-100:]]) < 0.0
    assert errs[True] < 0.5 * errs[False]
