"""Encounter Monte Carlo: the generated scenarios are real collisions, and the avoidance
(kinematic boat at polar speed, first-order heading response) avoids every one."""

from __future__ import annotations

import collections
import math

import numpy as np

from avalon_nav.core.avoidance import AvoidanceParams
from avalon_nav.core.encounter import (
    ALL_KINDS,
    generate_encounters,
    run_monte_carlo,
    safety_radius,
    simulate_encounter,
    straight_line_min_dist,
)

TWD = math.radians(200.0)


def test_generator_is_seeded_pure_data_and_covers_the_space(polar):
    a = generate_encounters(168, 5, polar, TWD, 6.0)
    b = generate_encounters(168, 5, polar, TWD, 6.0)
    assert a == b  # same seed, same data (frozen dataclasses compare by value)
    assert a != generate_encounters(168, 6, polar, TWD, 6.0)
    kinds = collections.Counter(e.kind for e in a)
    assert set(kinds) == set(ALL_KINDS) and len(set(kinds.values())) == 1
    # Every point of sail on both tacks.
    twa = {round(math.degrees(e.twa_rad)) for e in a}
    assert twa == {45, 60, 90, 120, 150}  # fake polar: best upwind 45, best downwind 150
    tacks = {int(np.sign(math.remainder(TWD - e.route_heading, 2 * math.pi))) for e in a}
    assert tacks == {1, -1}
    sizes = collections.Counter(len(e.contacts) for e in a)
    assert set(sizes) == {1, 2, 3}
    for e in a:
        for s in e.contacts:
            ratio = math.hypot(s.vx, s.vy) / e.own_speed
            assert 0.5 - 1e-9 <= ratio <= 1.5 + 1e-9
    sub = collections.Counter(s.kind for e in a for s in e.contacts)
    assert set(sub) == {"head-on", "crossing-port", "crossing-starboard", "overtaking", "being-overtaken"}


def test_generated_situations_are_what_they_claim(polar):
    from avalon_nav.core.avoidance import Situation, classify_situations

    expect = {
        "head-on": Situation.HEAD_ON,
        "crossing-starboard": Situation.CROSSING_GIVE_WAY,
        "crossing-port": Situation.CROSSING_STAND_ON,
        "overtaking": Situation.OVERTAKING,
        "being-overtaken": Situation.BEING_OVERTAKEN,
    }
    for e in generate_encounters(50, 8, polar, TWD, 6.0, kinds=tuple(expect)):
        s = e.contacts[0]
        got = classify_situations(np.array([[s.x0, s.y0]]), np.array([[s.vx, s.vy]]), e.route_heading)[0]
        assert got == expect[s.kind], (s.kind, got)


def test_every_encounter_collides_without_avoidance(polar):
    params = AvoidanceParams()
    encs = generate_encounters(84, 9, polar, TWD, 6.0, params)
    for e in encs:
        md = straight_line_min_dist(e)
        assert min(m - safety_radius(params, s.radius_m) for m, s in zip(md, e.contacts, strict=False)) < 0.0


def test_single_head_on_encounter_is_avoided(polar):
    e = generate_encounters(1, 3, polar, TWD, 6.0, kinds=("head-on",))[0]
    without = simulate_encounter(e, polar, with_avoidance=False)
    with_av = simulate_encounter(e, polar)
    assert without.collided and not with_av.collided
    assert with_av.decisions > 0 and with_av.max_deviation_rad > math.radians(10.0)


def test_monte_carlo_500_encounters_no_collision(polar):
    # >= 500 encounters, all kinds, points of sail and speed ratios. A decision every 4 s on
    # a 2 s step keeps it quick and is harsher than the nodes' rate (the minimum distance is
    # exact within each step); the benchmark flies 1 s steps with decisions every 2 s.
    s = run_monte_carlo(504, 2024, polar, twd=TWD, tws=6.0, dt=2.0, decision_period_s=4.0)
    assert s.encounters == 504
    assert s.collisions == 0, [(r.index, r.kind, r.min_clearance_m) for r in s.results if r.collided]
    assert s.collisions_without > 0.5 * s.encounters  # most collide without avoidance
    assert s.min_clearance_p01_m >= 0.0
    assert s.min_cpa_p01_m > AvoidanceParams().own_radius_m + AvoidanceParams().safety_margin_m


def test_contacts_start_well_outside_the_safety_radius_even_in_light_air(polar):
    params = AvoidanceParams()
    for tws in (1.0, 6.0):
        for e in generate_encounters(84, 4, polar, TWD, tws, params):
            for s in e.contacts:
                assert math.hypot(s.x0, s.y0) >= 3.0 * safety_radius(params, s.radius_m) - 1e-6
