"""Velocity obstacles (thesis 5.3) against hand-computed cones, CPA/TCPA, COLREG
classification and the evasive decision (5.4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_nav.core.avoidance import (
    Avoidance,
    AvoidanceParams,
    Situation,
    classify_situations,
    collision_cone_mask,
    cone_half_angle,
    contact_arrays,
    cpa_tcpa,
    derive_horizon,
    velocity_obstacle_mask,
)


def unit(deg: float, speed: float = 1.0) -> np.ndarray:
    a = math.radians(deg)
    return speed * np.array([math.cos(a), math.sin(a)])


# ---- geometry ------------------------------------------------------------------------
def test_cone_half_angle_hand_computed():
    assert math.degrees(cone_half_angle(100.0, 50.0)) == pytest.approx(30.0)
    assert cone_half_angle(40.0, 50.0) == pytest.approx(math.pi / 2)


def test_stationary_obstacle_cone_is_the_relative_cone():
    # Obstacle 100 m north, enlarged radius 50 m: cone +-30 deg around north.
    d = np.array([[100.0, 0.0]])
    r = np.array([50.0])
    vels = np.stack([unit(0), unit(29), unit(-29), unit(31), unit(-31), unit(180), unit(90)])
    vo = velocity_obstacle_mask(vels, d, np.zeros((1, 2)), r)[:, 0]
    assert vo.tolist() == [True, True, True, False, False, False, False]
    # Identical to the collision cone with v_B = 0 (thesis: "the VO of a stationary
    # obstacle is identical to its relative velocity cone").
    assert np.array_equal(vo, collision_cone_mask(d, vels[:, None, :], r)[:, 0])


def test_head_on_vo_is_cone_shifted_by_v_b():
    # Contact 200 m north coming south at 2 m/s; R = 20 m -> half angle asin(0.1) = 5.74 deg.
    d = np.array([[200.0, 0.0]])
    vb = np.array([[-2.0, 0.0]])
    r = np.array([20.0])
    half = math.degrees(math.asin(0.1))
    # v_A = v_B + w, with w on either side of the cone edge (|w| = 4).
    inside = vb[0] + unit(half - 0.5, 4.0)
    outside = vb[0] + unit(half + 0.5, 4.0)
    assert velocity_obstacle_mask(np.stack([inside, outside]), d, vb, r)[:, 0].tolist() == [True, False]
    # Going north at 2 m/s is a collision; 2 m/s at 10 deg: w = (2cos10+2, 2sin10) -> 5.0 deg: collision too;
    # 2 m/s at 15 deg: w angle 7.5 deg > 5.74: free.
    vels = np.stack([unit(0, 2.0), unit(10, 2.0), unit(15, 2.0)])
    assert velocity_obstacle_mask(vels, d, vb, r)[:, 0].tolist() == [True, True, False]
    # Stopping (v_A = 0) does not help against a head-on ship: w = -v_B points at it.
    assert velocity_obstacle_mask(np.zeros((1, 2)), d, vb, r)[0, 0]


def test_crossing_vo_hand_computed():
    # Contact at (100, 100) (NE, 141.4 m) moving west at 1 m/s, R = 30 m:
    # cone half angle asin(30/141.42) = 12.25 deg around bearing 45 deg.
    d = np.array([[100.0, 100.0]])
    vb = np.array([[0.0, -1.0]])
    r = np.array([30.0])
    # v_A = (1, 0): w = (1, 1), exactly at 45 deg -> collision.
    # v_A = (2, 0): w = (2, 1) at 26.6 deg < 45 - 12.25 = 32.75 -> free (pass ahead of it).
    # v_A = (0.5, 0): w = (0.5, 1) at 63.4 deg > 57.25 -> free (pass astern).
    vels = np.array([[1.0, 0.0], [2.0, 0.0], [0.5, 0.0]])
    assert velocity_obstacle_mask(vels, d, vb, r)[:, 0].tolist() == [True, False, False]


def test_overtaking_vo():
    # Slow contact 100 m ahead going our way at 1 m/s, R = 20 m.
    d = np.array([[100.0, 0.0]])
    vb = np.array([[1.0, 0.0]])
    r = np.array([20.0])
    vels = np.array([[2.0, 0.0], [0.9, 0.0], [2.0, 0.9]])
    # Faster behind it: collision; slower: never catch up; (2, 0.9): w = (1, 0.9) at 42 deg
    # outside the 11.5 deg half angle.
    assert velocity_obstacle_mask(vels, d, vb, r)[:, 0].tolist() == [True, False, False]


def test_union_of_velocity_obstacles():
    d = np.array([[100.0, 0.0], [0.0, 100.0]])  # north and east, both stationary
    vb = np.zeros((2, 2))
    r = np.array([30.0, 30.0])
    vels = np.stack([unit(0), unit(90), unit(45), unit(225)])
    m = velocity_obstacle_mask(vels, d, vb, r)
    assert m.tolist() == [[True, False], [False, True], [False, False], [False, False]]
    assert m.any(axis=1).tolist() == [True, True, False, False]


def test_time_horizon_removes_far_collisions_eq35():
    # Stationary obstacle 200 m north, R = 50 m -> d_m = 150 m; T_h = 100 s:
    # relative speeds <= 1.5 m/s collide only after T_h and are removed.
    d = np.array([[200.0, 0.0]])
    r = np.array([50.0])
    vels = np.array([[1.0, 0.0], [1.49, 0.0], [1.51, 0.0], [3.0, 0.0]])
    full = velocity_obstacle_mask(vels, d, np.zeros((1, 2)), r)[:, 0]
    within = velocity_obstacle_mask(vels, d, np.zeros((1, 2)), r, horizon_s=100.0)[:, 0]
    assert full.tolist() == [True, True, True, True]
    assert within.tolist() == [False, False, True, True]
    # Per-contact horizons broadcast.
    two = velocity_obstacle_mask(
        vels[:1],
        np.vstack([d, d]),
        np.zeros((2, 2)),
        np.array([50.0, 50.0]),
        horizon_s=np.array([100.0, 200.0]),
    )
    assert two.tolist() == [[False, True]]


def test_inside_the_disc_only_opening_velocities_are_free():
    d = np.array([[10.0, 0.0]])
    r = np.array([50.0])
    vels = np.stack([unit(0), unit(80), unit(100), unit(180)])
    assert velocity_obstacle_mask(vels, d, np.zeros((1, 2)), r)[:, 0].tolist() == [True, True, False, False]


def test_cpa_tcpa_hand_computed():
    # Head-on, 1000 m, closing 4 m/s, 100 m offset: CPA 100 m after 250 s.
    cpa, tcpa = cpa_tcpa(np.array([[1000.0, 100.0]]), np.array([[4.0, 0.0]]))
    assert cpa[0] == pytest.approx(100.0) and tcpa[0] == pytest.approx(250.0)
    # Diverging: TCPA negative, CPA = present distance.
    cpa, tcpa = cpa_tcpa(np.array([[300.0, 400.0]]), np.array([[-1.0, 0.0]]))
    assert tcpa[0] == pytest.approx(-300.0) and cpa[0] == pytest.approx(500.0)
    # No relative motion.
    cpa, tcpa = cpa_tcpa(np.array([[30.0, 40.0]]), np.zeros((1, 2)))
    assert tcpa[0] == 0.0 and cpa[0] == pytest.approx(50.0)


def test_derived_horizon_grows_with_contact_size_and_slow_boat():
    p = AvoidanceParams()
    h_small, h_big = derive_horizon(p, 2.0, np.array([5.0, 100.0]))
    assert h_big > h_small
    assert derive_horizon(p, 0.6, 5.0) > derive_horizon(p, 3.0, 5.0)
    assert derive_horizon(AvoidanceParams(horizon_s=77.0), 2.0, 5.0) == 77.0


# ---- COLREG situations ------------------------------------------------------------------
def test_classify_situations():
    own_course = 0.0  # north
    rel = np.array(
        [
            [500.0, 20.0],  # ahead, coming south: head-on
            [300.0, 300.0],  # NE, going west: crossing, contact on our starboard side
            [300.0, -300.0],  # NW, going east: crossing, on our port side
            [200.0, 0.0],  # ahead, same course (slower): we overtake
            [-200.0, 10.0],  # astern, same course: being overtaken
            [100.0, 100.0],  # stationary
        ]
    )
    vel = np.array([[-3.0, 0.0], [0.0, -3.0], [0.0, 3.0], [1.0, 0.0], [4.0, 0.0], [0.0, 0.0]])
    got = classify_situations(rel, vel, own_course)
    assert got == [
        Situation.HEAD_ON,
        Situation.CROSSING_GIVE_WAY,
        Situation.CROSSING_STAND_ON,
        Situation.OVERTAKING,
        Situation.BEING_OVERTAKEN,
        Situation.NONE,
    ]
    # The vectorised path (many contacts) agrees with the scalar path.
    many = classify_situations(np.tile(rel, (3, 1)), np.tile(vel, (3, 1)), own_course)
    assert many == got * 3


# ---- decisions -------------------------------------------------------------------------
TWD = math.radians(270.0)  # wind from the west: heading north is a beam reach
TWS = 6.0


def straight_min_dist(own_v, contact_p, contact_v, t_max=600.0):
    """Brute-force minimum distance over sampled times (independent of cpa_tcpa)."""
    t = np.linspace(0.0, t_max, 6001)[:, None]
    rel = (np.asarray(contact_p) + np.asarray(contact_v) * t) - np.asarray(own_v) * t
    return float(np.min(np.hypot(rel[:, 0], rel[:, 1]))), rel


def test_head_on_turns_to_starboard(polar):
    av = Avoidance(polar)
    c = contact_arrays([1], [[400.0, 0.0]], [[-2.0, 0.0]], [10.0])
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert dec.active and not dec.all_blocked
    assert dec.contacts[0].situation == Situation.HEAD_ON
    assert dec.contacts[0].threat == 3
    assert 0.0 < math.remainder(dec.heading, 2 * math.pi) < math.radians(90.0)  # a starboard turn
    assert "head-on" in dec.reason
    # The evasive velocity at polar speed keeps the enlarged radius.
    v = polar.speed(abs(math.remainder(TWD - dec.heading, 2 * math.pi)), TWS) * unit(
        math.degrees(dec.heading)
    )
    md, _ = straight_min_dist(v, [400.0, 0.0], [-2.0, 0.0])
    assert md >= dec.contacts[0].radius_m
    assert dec.min_cpa_m == pytest.approx(md, abs=0.05)  # reported CPA on the chosen heading


def test_crossing_from_starboard_passes_astern(polar):
    av = Avoidance(polar)
    # Contact on our starboard bow going west; as is we would meet it in 100 s.
    p0 = np.array([200.0, 200.0])
    vb = np.array([0.0, -2.0])
    c = contact_arrays([7], [p0], [vb], [15.0])
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert dec.active and dec.contacts[0].situation == Situation.CROSSING_GIVE_WAY
    assert math.remainder(dec.heading, 2 * math.pi) > 0.0  # starboard
    v = polar.speed(abs(math.remainder(TWD - dec.heading, 2 * math.pi)), TWS) * unit(
        math.degrees(dec.heading)
    )
    md, rel = straight_min_dist(v, p0, vb)
    assert md >= dec.contacts[0].radius_m
    # At the closest approach we are behind the contact (its rear semicircle, fig. 36).
    k = int(np.argmin(np.hypot(rel[:, 0], rel[:, 1])))
    own_rel_contact = -rel[k]
    assert own_rel_contact @ (vb / np.linalg.norm(vb)) < 0.0


def test_evasive_heading_is_sailable(polar):
    # Beating north-west... wind from north; a contact right ahead on the close-hauled course.
    av = Avoidance(polar)
    twd = 0.0
    pref = math.radians(45.0)  # close-hauled on port tack
    p0 = 300.0 * unit(45.0)
    c = contact_arrays([3], [p0], [-1.0 * unit(45.0)], [10.0])
    dec = av.decide((0.0, 0.0), tuple(2.0 * unit(45.0)), pref, pref, twd, TWS, c)
    assert dec.active
    assert abs(math.remainder(dec.heading - twd, 2 * math.pi)) >= polar.no_go_angle(TWS)


def test_np_lies_on_the_evasive_heading(polar):
    av = Avoidance(polar)
    c = contact_arrays([1], [[400.0, 0.0]], [[-2.0, 0.0]], [10.0])
    dec = av.decide((10.0, 20.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    brg = math.atan2(dec.np_y - 20.0, dec.np_x - 10.0)
    assert math.remainder(brg - dec.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    # t_s = time the contact needs to the collision point on our preferred course: it is
    # 390 m ahead (and 20 m to port), closing at 2 + 2 m/s -> 97.5 s.
    speed = polar.speed(abs(math.remainder(TWD - dec.heading, 2 * math.pi)), TWS)
    assert math.hypot(dec.np_x - 10.0, dec.np_y - 20.0) == pytest.approx(speed * 97.5, rel=1e-9)


def test_all_blocked_picks_the_largest_cpa_and_flags_it(polar):
    # Eight ships converging on us from all round, close: nothing sailable is free.
    n = 8
    ang = np.radians(np.arange(n) * 45.0 + 10.0)
    p = 120.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    v = -3.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    c = contact_arrays(np.arange(n) + 1, p, v, np.full(n, 20.0))
    av = Avoidance(polar)
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert dec.active and dec.all_blocked and "all sailable headings blocked" in dec.reason
    # Brute force over the same sailable candidates: minimum over contacts of the sampled
    # minimum distance minus R within the horizon; the decision must be the best of them.
    heads, speeds, vels = av.candidate_velocities(TWD, TWS)
    R = av.params.own_radius_m + av.params.safety_margin_m + 20.0
    horizon = derive_horizon(av.params, 2.0, 20.0)
    best = -np.inf
    best_h = None
    t = np.linspace(0.0, horizon, 2001)[:, None]
    for h, vel in zip(heads, vels, strict=False):
        worst = np.inf
        for j in range(n):
            rel = p[j] + v[j] * t - vel * t
            worst = min(worst, float(np.min(np.hypot(rel[:, 0], rel[:, 1]))) - R)
        if worst > best + 1e-6:
            best, best_h = worst, h
    got = dec.heading
    got_clear = min(
        float(np.min(np.hypot(*(p[j] + v[j] * t - vels[int(np.argmin(np.abs(heads - got)))] * t).T))) - R
        for j in range(n)
    )
    assert got_clear == pytest.approx(best, abs=1.0)
    assert best_h is not None


def test_no_new_decision_while_maneuvering(polar):
    av = Avoidance(polar)
    c = contact_arrays([1], [[400.0, 0.0]], [[-2.0, 0.0]], [10.0])
    held = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c, maneuvering=True)
    assert not held.active and held.held  # no decision taken during the tack
    assert held.contacts[0].threat == 3  # but the picture is still reported
    first = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert first.active
    # A new, different threat appears during a tack: the previous decision is held.
    c2 = contact_arrays([1, 2], [[400.0, 0.0], [150.0, 150.0]], [[-2.0, 0.0], [0.0, -2.0]], [10.0, 10.0])
    held = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c2, maneuvering=True, now_s=0.0)
    assert held.active and held.held and held.heading == first.heading
    # ... but not forever (a stalled tack must not freeze avoidance).
    late = av.decide(
        (0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c2, maneuvering=True, now_s=av.params.max_hold_s + 1.0
    )
    assert not late.held


def test_clears_when_contact_passed_and_when_none(polar):
    av = Avoidance(polar)
    assert not av.decide((0, 0), (2, 0), 0.0, 0.0, TWD, TWS, contact_arrays([], [], [], [])).active
    c = contact_arrays([1], [[400.0, 0.0]], [[-2.0, 0.0]], [10.0])
    assert av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c).active
    # Later: the contact is abeam to port and opening.
    c = contact_arrays([1], [[0.0, -150.0]], [[-2.0, 0.0]], [10.0])
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert not dec.active and dec.reason == "clear" and dec.contacts[0].situation == Situation.NONE


def test_far_collision_beyond_horizon_does_not_trigger(polar):
    av = Avoidance(polar)
    c = contact_arrays([1], [[5000.0, 0.0]], [[-1.0, 0.0]], [10.0])  # collision in ~1700 s
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert not dec.active and dec.contacts[0].threat == 2  # on a collision course, not imminent


def test_crossing_from_port_stand_on_does_not_turn_to_port(polar):
    # Rule 17(c): the stand-on vessel acting alone does not alter to port for a vessel on
    # her own port side. Our policy acts anyway, turning to starboard.
    av = Avoidance(polar)
    c = contact_arrays([9], [[200.0, -200.0]], [[0.0, 2.0]], [15.0])
    dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, c)
    assert dec.active and dec.contacts[0].situation == Situation.CROSSING_STAND_ON
    assert math.remainder(dec.heading, 2 * math.pi) > 0.0


def test_commits_to_the_evasive_heading_while_it_keeps_its_margin(polar):
    av = Avoidance(polar)
    p0, vb = np.array([400.0, 0.0]), np.array([-2.0, 0.0])
    first = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, TWD, TWS, contact_arrays([1], [p0], [vb], [10.0]))
    # 10 s later along the evasive heading the same heading is kept.
    v = polar.speed(abs(math.remainder(TWD - first.heading, 2 * math.pi)), TWS) * unit(
        math.degrees(first.heading)
    )
    own = v * 10.0
    again = av.decide(
        tuple(own),
        tuple(v),
        first.heading,
        0.0,
        TWD,
        TWS,
        contact_arrays([1], [p0 + vb * 10.0], [vb], [10.0]),
    )
    assert again.active and again.heading == first.heading
