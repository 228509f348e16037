"""Tests of the model-derived polar (avalon_common.core.polar)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from avalon_common.core import polar as polar_mod
from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, step
from avalon_common.core.polar import (
    Polar,
    PolarError,
    load_polar,
    polar_cache_path,
    steady_state,
)

P = BoatParams()
TWS = (2.0, 4.0, 7.0, 10.0)  # a small grid keeps the test fast


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("polar-cache")


@pytest.fixture(scope="module")
def polar(cache_dir) -> Polar:
    return load_polar(P, cache_dir=cache_dir, tws_grid=TWS)


def test_grid_shapes_and_digest(polar):
    assert polar.speeds.shape == (len(TWS), len(polar.twa_grid))
    assert polar.twa_grid[0] == 0.0 and polar.twa_grid[-1] == pytest.approx(math.pi)
    assert polar.digest == P.digest()
    assert np.all(polar.speeds >= 0.0)


def test_no_positive_vmg_closer_than_about_35_to_45_degrees(polar):
    for tws in TWS:
        for deg in np.arange(0.0, 35.0, 1.0):
            assert polar.speed(math.radians(deg), tws) == 0.0
        assert polar.speed(math.radians(50.0), tws) > 0.0
        twa, vmg = polar.best_upwind(tws)
        assert math.radians(35.0) <= twa <= math.radians(60.0)
        assert vmg > 0.0
        assert polar.no_go_angle(tws) == twa
        # nothing closer to the wind makes more progress upwind than the no-go angle
        closer = np.radians(np.arange(0.0, math.degrees(twa), 0.5))
        assert np.all(polar.speeds_at(tws, closer) * np.cos(closer) <= vmg + 1e-12)


def test_maximum_speed_on_a_reach(polar):
    for tws in TWS:
        twa, vmax = polar.max_speed(tws)
        assert math.radians(70.0) <= twa <= math.radians(135.0)
        assert vmax > polar.speed(math.radians(45.0), tws)
        assert vmax > polar.speed(math.pi, tws)
    # faster in more wind
    assert polar.max_speed(4.0)[1] < polar.max_speed(7.0)[1] < polar.max_speed(10.0)[1]
    # about 6 kn on a reach in 13.6 kn of true wind
    assert polar.max_speed(7.0)[1] / 0.514444 == pytest.approx(6.0, abs=0.5)


def test_best_downwind(polar):
    twa, vmg = polar.best_downwind(7.0)
    assert math.pi / 2 <= twa <= math.pi
    assert vmg == pytest.approx(-polar.speed(twa, 7.0) * math.cos(twa))
    assert vmg > 0.0


def test_speed_symmetric_interpolated_and_bounded(polar):
    a = math.radians(77.0)
    assert polar.speed(-a, 7.0) == polar.speed(a, 7.0)
    assert polar.speed(2 * math.pi - a, 7.0) == pytest.approx(polar.speed(a, 7.0))
    lo, hi = polar.speed(a, 4.0), polar.speed(a, 7.0)
    assert min(lo, hi) <= polar.speed(a, 5.5) <= max(lo, hi)
    assert polar.speed(a, 0.0) == 0.0
    assert polar.speed(a, 1.0) == pytest.approx(0.5 * polar.speed(a, 2.0))
    assert polar.speed(a, 30.0) == polar.speed(a, 10.0)
    assert math.isnan(polar.speed(math.nan, 5.0))
    # grid points are reproduced exactly
    j = 18
    assert polar.speed(polar.twa_grid[j], 7.0) == pytest.approx(polar.speeds[2, j])


def test_steady_state_is_an_equilibrium_of_the_model():
    st = steady_state(P, 7.0, math.radians(80.0), math.radians(-40.0))
    assert st is not None and st.u > 2.0
    env = Environment(7.0, math.radians(80.0))
    s = BoatState(0.0, 0.0, 0.0, st.u, st.v, 0.0, st.heel)
    act = Actuators(st.rudder, st.rudder, st.sail)
    for i in range(400):
        s = step(P, s, env, act, i * 0.05, 0.05)
    assert s.u == pytest.approx(st.u, abs=1e-5)
    assert s.v == pytest.approx(st.v, abs=1e-5)
    assert abs(s.yaw_rate) < 1e-6 and abs(s.heading) < 1e-4
    assert st.twa_course == pytest.approx(math.radians(80.0) - math.atan2(st.v, st.u))
    # in irons there is no forward equilibrium
    assert steady_state(P, 7.0, math.radians(5.0), 0.0) is None


def test_cache_hit_returns_same_arrays(polar, cache_dir, monkeypatch):
    path = polar_cache_path(P, cache_dir, tws_grid=TWS)
    assert path.exists() and P.digest() in path.name

    def boom(*a, **k):
        raise AssertionError("cache miss: the polar was recomputed")

    monkeypatch.setattr(polar_mod, "compute_polar", boom)
    again = load_polar(P, cache_dir=cache_dir, tws_grid=TWS)
    for name in ("twa_grid", "tws_grid", "speeds", "sails", "leeways"):
        assert np.array_equal(getattr(again, name), getattr(polar, name), equal_nan=True)
    assert again.digest == polar.digest
    # other parameters -> another cache file (would be computed)
    other = dataclasses.replace(P, damp_surge=30.0)
    assert polar_cache_path(other, cache_dir, tws_grid=TWS) != path
    with pytest.raises(AssertionError, match="cache miss"):
        load_polar(other, cache_dir=cache_dir, tws_grid=TWS)


def test_corrupt_cache_and_bad_grids_raise(tmp_path):
    path = polar_cache_path(P, tmp_path, tws_grid=(5.0,))
    path.write_bytes(b"not a zip")
    with pytest.raises(PolarError, match="unreadable"):
        load_polar(P, cache_dir=tmp_path, tws_grid=(5.0,))
    with pytest.raises(PolarError, match="tws_grid"):
        polar_cache_path(P, tmp_path, tws_grid=(5.0, 3.0))
    with pytest.raises(PolarError, match="twa_grid"):
        polar_cache_path(P, tmp_path, twa_grid=np.array([0.0, 4.0]))


def test_speed_array_equals_scalar_speed(polar):
    rng = np.random.default_rng(11)
    twa = rng.uniform(-2 * math.pi, 2 * math.pi, 2000)
    tws = rng.uniform(-1.0, 30.0, 2000)  # below 0, inside and beyond the grid
    want = np.array([polar.speed(a, w) for a, w in zip(twa, tws, strict=True)])
    np.testing.assert_allclose(polar.speed_array(twa, tws), want, atol=1e-12)
    assert np.isnan(polar.speed_array(np.array([np.nan]), np.array([5.0]))[0])
