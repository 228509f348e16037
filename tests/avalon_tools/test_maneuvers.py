"""Tacks and gybes found in a state sequence: timing, minimum speed, distance lost against
the polar's best VMG, failed ones; and the default mission's first leg tacks cleanly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.model import BoatParams
from avalon_common.core.polar import load_polar
from avalon_tools.core import maneuvers as mv

DT = 0.1
TWS = 6.0


@pytest.fixture(scope="module")
def polar():
    return load_polar(BoatParams())


def sail(
    legs: list[tuple[float, float]], turn_deg_s: float = 10.0, speed=None, twd=None, jitter_deg: float = 0.0
):
    """A track in a wind from north: (heading deg, seconds) legs joined by turns at
    ``turn_deg_s`` the short way round; ``speed(t, heading)`` m/s and ``twd(t)`` rad."""
    speed = speed or (lambda t, h: 2.0)
    twd = twd or (lambda t: 0.0)
    heads: list[float] = []
    for k, (h, secs) in enumerate(legs):
        if k:
            prev = heads[-1]
            delta = (h - prev + 180.0) % 360.0 - 180.0
            n = int(round(abs(delta) / turn_deg_s / DT))
            heads.extend(prev + delta * (i + 1) / n for i in range(n))
        heads.extend([h] * int(round(secs / DT)))
    t = np.arange(len(heads)) * DT
    rng = np.random.default_rng(3)
    hd = np.radians(np.array(heads) + jitter_deg * rng.standard_normal(len(heads)))
    v = np.array([speed(ti, hi) for ti, hi in zip(t, hd, strict=True)])
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(hd[:-1]) * DT)])
    y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(hd[:-1]) * DT)])
    w = np.array([twd(ti) for ti in t])
    return mv.Track(t, x, y, hd, v, w, np.full(len(t), TWS))


def slows_head_to_wind(t, h):
    """2 m/s close-hauled, down to 0.5 m/s head to wind."""
    return 0.5 + 1.5 * min(1.0, abs(math.remainder(h, 2 * math.pi)) / math.radians(45.0))


def test_a_clean_tack_measured(polar):
    tr = sail([(315.0, 60.0), (45.0, 60.0)], speed=slows_head_to_wind)
    (m,) = mv.detect(tr, polar)
    assert m.kind == mv.TACK and m.new_tack == -1 and m.completed and not m.failed
    # 90 deg at 10 deg/s; start and end 10 deg (the tolerance) inside the old and new angles
    assert m.duration_s == pytest.approx(7.0, abs=0.25)
    assert m.t_start < m.t_cross < m.t_end
    assert m.min_speed_mps == pytest.approx(0.5, abs=0.05)
    best = polar.best_upwind(TWS)[1]
    assert 0.0 < m.loss_m < best * m.duration_s  # lost something, not everything
    # a slower turn loses more
    (slow,) = mv.detect(sail([(315.0, 60.0), (45.0, 60.0)], turn_deg_s=4.0, speed=slows_head_to_wind), polar)
    assert slow.duration_s > m.duration_s and slow.loss_m > m.loss_m


def test_gybe_and_wave_yaw_near_the_wind_axis(polar):
    tr = sail([(160.0, 60.0), (200.0, 60.0), (200.0, 1.0)], jitter_deg=3.0)
    ms = mv.detect(tr, polar)
    assert [m.kind for m in ms] == [mv.GYBE] and ms[0].new_tack == 1
    # a heading wobbling +-3 deg about 5 deg off the wind never changes side
    side = mv.wind_sides(np.radians(5.0 + 3.0 * np.sin(np.arange(200))), math.radians(10.0))
    assert set(side.tolist()) == {0}


def test_a_tack_undone_is_failed_unless_the_wind_shifted_or_a_leg_began(polar):
    legs = [(315.0, 60.0), (45.0, 20.0), (315.0, 60.0)]
    ms = mv.detect(sail(legs, speed=slows_head_to_wind), polar)
    assert [m.kind for m in ms] == [mv.TACK, mv.TACK]
    assert ms[0].failed and not ms[1].failed
    assert mv.summarize(ms).failed_tacks == 1
    # the same tack back after a 15 deg veer between them: called for by the shift
    veer = sail(legs, speed=slows_head_to_wind, twd=lambda t: math.radians(15.0) if t > 75.0 else 0.0)
    assert not any(m.failed for m in mv.detect(veer, polar))
    # or after rounding a mark
    ms = mv.detect(sail(legs, speed=slows_head_to_wind), polar, leg_change_times=[75.0])
    assert not any(m.failed for m in ms)
    # a tack well apart from the next is no failure
    ms = mv.detect(sail([(315.0, 60.0), (45.0, 120.0), (315.0, 60.0)]), polar)
    assert not any(m.failed for m in ms) and mv.summarize(ms).tacks == 2


def test_a_tack_reversed_before_completing_is_failed(polar):
    # the bow goes 20 deg through the wind and falls back onto the old tack
    tr = sail([(315.0, 60.0), (20.0, 0.5), (315.0, 60.0)], speed=slows_head_to_wind)
    ms = mv.detect(tr, polar)
    assert [m.kind for m in ms] == [mv.TACK, mv.TACK]
    assert not ms[0].completed and ms[0].failed
    lines = mv.format_table(ms)
    assert "not completed" in lines[0] and "FAILED" in lines[0]


def test_default_mission_first_leg_tacks_in_one_go():
    """The default mission's first 300 s (the first leg after the avoidance of the cargo
    ship, with the mark near the layline and a veer): no tack undone."""
    from avalon_sim.core.scenario import config_path, load_scenario
    from avalon_tools.core import evaluation as ev

    res = ev.run(load_scenario(config_path("default")), duration_s=300.0)
    ms = ev.run_maneuvers(res)
    assert not [m for m in ms if m.failed], mv.format_table(ms)
