"""Closed loop (wind estimator -> skipper -> navigator -> kinematic boat): legs reach the
mark without orbiting, sane tack counts, polar navigator beats the 45 deg baseline, in-irons
recovery. The full-dynamics versions run later on the simulator."""

from __future__ import annotations

import math

import numpy as np

from avalon_nav.core.kinematic import KinematicBoat
from avalon_nav.core.legsim import course_time_ratio, kinematic_step, sail_route, upwind_leg_vmg
from avalon_nav.core.mission import LocalRoute, LocalWaypoint
from avalon_nav.core.navigator import NavigatorParams

TWD, TWS = math.radians(30.0), 6.0


def boat(heading_deg=90.0, speed=1.5) -> KinematicBoat:
    return KinematicBoat(heading=math.radians(heading_deg), speed=speed)


def test_upwind_leg_reaches_mark_with_good_vmg_and_sane_tacks(make_polar):
    polar = make_polar(up_deg=50.0)
    step, obs = kinematic_step(boat(), TWD, TWS, polar)
    ratio, res = upwind_leg_vmg(step, obs, polar, TWD, TWS, leg_m=2000.0)
    assert res.completed and not res.orbited
    assert 2 <= res.tacks <= 20 and res.jibes == 0
    assert ratio > 0.9  # kinematic boat; the >= 95 % acceptance is on the simulator
    # The track stays inside the corridor (the default half-width for a 2 km leg) plus a
    # manoeuvre's overshoot.
    p = NavigatorParams()
    half_width = max(p.xtrack_limit_m, p.xtrack_leg_fraction * 2000.0)
    tr = res.track
    along = np.array([math.cos(TWD), math.sin(TWD)])
    lateral = tr[:, 1] * -along[1] + tr[:, 2] * along[0]
    assert np.max(np.abs(lateral)) < half_width + 40.0


def test_baseline_45_deg_is_slower_and_tacks_more(make_polar):
    polar = make_polar(up_deg=50.0)
    s1, o1 = kinematic_step(boat(), TWD, TWS, polar)
    r_polar, res_polar = upwind_leg_vmg(s1, o1, polar, TWD, TWS, leg_m=1000.0)
    s2, o2 = kinematic_step(boat(), TWD, TWS, polar)
    r_base, res_base = upwind_leg_vmg(
        s2, o2, polar, TWD, TWS, leg_m=1000.0, nav_params=NavigatorParams.baseline()
    )
    assert res_base.completed and not res_base.orbited
    assert r_base < r_polar
    assert res_base.tacks > 2 * res_polar.tacks


def test_four_mark_course_close_to_the_polar_estimate(polar):
    marks = [(600.0, 0.0), (600.0, 600.0), (0.0, 600.0), (0.0, 0.0)]
    step, obs = kinematic_step(boat(), TWD, TWS, polar)
    ratio, res = course_time_ratio(marks, step, obs, polar, TWD, TWS)
    assert res.completed and not res.orbited and len(res.reached_at_s) == 4
    assert 1.0 <= ratio < 1.25


def test_start_in_irons_triggers_recovery_and_completes(polar):
    # Start head to wind with no way on and a boat that cannot steer without way. (The
    # kinematic bow falls off by itself too, so this checks the recovery engages and hands
    # back cleanly; its decision logic is unit-tested in test_navigator.)
    b = KinematicBoat(
        heading=TWD + math.radians(3.0), speed=0.0, min_turn_fraction=0.0, fall_off_rate_rad_s=0.01
    )
    step, obs = kinematic_step(b, TWD, TWS, polar)
    mark = (obs.x + 400.0 * math.cos(TWD), obs.y + 400.0 * math.sin(TWD))
    route = LocalRoute((LocalWaypoint(mark[0], mark[1], 10.0, "up"),), hold=False)
    res = sail_route(route, step, obs, polar, NavigatorParams(irons_time_s=4.0), max_time_s=1500.0)
    assert res.completed and not res.orbited
    assert res.mode_steps.get("irons_recovery", 0) > 0
