"""True wind from apparent wind, velocity over ground and heading; windowed filter."""

from __future__ import annotations

import math

import pytest

from avalon_nav.core.wind import WindEstimator, true_wind


def test_stationary_boat_sees_the_true_wind():
    twd, tws = true_wind(awa=math.radians(30.0), aws=6.0, heading=math.radians(100.0), cog=math.nan, sog=0.0)
    assert math.degrees(twd) == pytest.approx(130.0)
    assert tws == pytest.approx(6.0)


def test_motion_only_wind_is_calm():
    # Sailing north at 2 m/s in a calm: 2 m/s apparent wind from dead ahead.
    twd, tws = true_wind(0.0, 2.0, 0.0, 0.0, 2.0)
    assert tws == pytest.approx(0.0, abs=1e-9)


def test_hand_computed_beam_wind():
    # True wind 5 m/s from the east, boat north at 3 m/s: the apparent air moves
    # (-3, -5) over the boat, i.e. it comes from atan2(5, 3) = 59.04 deg at sqrt(34) m/s.
    awa = math.atan2(5.0, 3.0)
    twd, tws = true_wind(awa, math.sqrt(34.0), 0.0, 0.0, 3.0)
    assert math.degrees(twd) == pytest.approx(90.0)
    assert tws == pytest.approx(5.0)


def test_heading_differs_from_course():
    # Same situation but the bow points 10 deg to port of the course (leeway/current):
    # the apparent angle relative to the bow is 10 deg larger, the true wind unchanged.
    awa = math.atan2(5.0, 3.0) + math.radians(10.0)
    twd, tws = true_wind(awa, math.sqrt(34.0), math.radians(-10.0) % (2 * math.pi), 0.0, 3.0)
    assert math.degrees(twd) == pytest.approx(90.0)
    assert tws == pytest.approx(5.0)


def test_unknown_inputs_give_nan():
    assert all(math.isnan(v) for v in true_wind(math.nan, 5.0, 0.0, 0.0, 1.0))
    assert all(math.isnan(v) for v in true_wind(0.0, 5.0, 0.0, math.nan, 2.0))


def test_circular_mean_across_north_and_mean_speed():
    est = WindEstimator(window_s=10.0)
    for i, (d, s) in enumerate([(350.0, 4.0), (10.0, 6.0), (355.0, 5.0), (5.0, 5.0)]):
        assert est.add_true(float(i), math.radians(d), s)
    e = est.estimate()
    assert e.valid and e.n_samples == 4
    assert math.degrees(math.remainder(e.twd, 2 * math.pi)) == pytest.approx(0.0, abs=1e-9)
    assert e.tws == pytest.approx(5.0)


def test_window_drops_old_samples_and_counts_rejects():
    est = WindEstimator(window_s=5.0)
    est.add_true(0.0, math.radians(90.0), 10.0)
    est.add_true(10.0, math.radians(180.0), 4.0)
    e = est.estimate(12.0)
    assert e.n_samples == 1 and math.degrees(e.twd) == pytest.approx(180.0) and e.tws == pytest.approx(4.0)
    assert not est.add(13.0, math.nan, 5.0, 0.0, 0.0, 1.0)
    assert est.rejected == 1
    assert not WindEstimator().estimate().valid


def test_filter_smooths_a_noisy_apparent_wind():
    import numpy as np

    rng = np.random.default_rng(3)
    est = WindEstimator(window_s=30.0)
    twd_true, tws_true, hdg, sog = math.radians(45.0), 6.0, math.radians(135.0), 2.0
    for k in range(300):
        # Air velocity of the true wind minus the boat velocity -> apparent, then noise.
        wx, wy = -tws_true * math.cos(twd_true), -tws_true * math.sin(twd_true)
        ax, ay = wx - sog * math.cos(hdg), wy - sog * math.sin(hdg)
        awa = math.atan2(-ay, -ax) - hdg + rng.normal(0.0, math.radians(15.0))
        est.add(k * 0.1, awa, math.hypot(ax, ay) + rng.normal(0.0, 0.5), hdg, hdg, sog)
    e = est.estimate()
    assert abs(math.degrees(math.remainder(e.twd - twd_true, 2 * math.pi))) < 3.0
    assert e.tws == pytest.approx(tws_true, abs=0.3)


def test_bad_window_rejected():
    with pytest.raises(ValueError, match="window_s"):
        WindEstimator(window_s=0.0)
