"""The navigation input latches: which value each decision takes."""

from __future__ import annotations

import math

from avalon_nav.core.inputs import (
    FAILSAFE_COG_HEADING,
    FAILSAFE_DEAD_RECKONING,
    FAILSAFE_LAST_GOOD_WIND,
    FAILSAFE_NONE,
    AvoidanceLatch,
    AvoidInputs,
    FrameKeeper,
    HealthInputs,
    NavigatorLatch,
)
from avalon_nav.core.wind import WindEstimator

LAT0, LON0 = 46.5, -4.0


def _latch() -> NavigatorLatch:
    latch = NavigatorLatch(FrameKeeper(LAT0, LON0), avoid_timeout_s=10.0)
    latch.on_fix(LAT0 + 0.001, LON0, 1.0)
    latch.on_imu(0.5, 1.0)
    latch.on_vel(0.8, 2.0, 1.0)
    return latch


def test_heading_is_the_gps_course_only_in_the_cog_failsafe():
    latch = _latch()
    assert latch.heading() == 0.5
    latch.health = HealthInputs(FAILSAFE_COG_HEADING)
    assert latch.heading() == 0.8
    latch.own.cog = math.nan  # no course yet: the IMU is all there is
    assert latch.heading() == 0.5


def test_position_is_dead_reckoned_only_in_the_gps_failsafe():
    latch = _latch()
    x, y = latch.position()
    assert 100.0 < x < 125.0 and abs(y) < 1e-6
    latch.health = HealthInputs(FAILSAFE_DEAD_RECKONING, LAT0, LON0 + 0.001)
    x, y = latch.position()
    assert abs(x) < 1e-3 and 70.0 < y < 80.0
    latch.health = HealthInputs(FAILSAFE_NONE, LAT0, LON0 + 0.001)
    assert latch.position()[0] > 100.0


def test_true_wind_is_the_last_good_one_in_the_wind_failsafe():
    latch = _latch()
    wind = WindEstimator()
    latch.on_true_wind(wind, 1.0, 4.7, 6.0)
    latch.on_true_wind(wind, 1.0, 0.0, 20.0)  # a re-sent sample adds nothing
    twd, tws = latch.true_wind(wind, 1.5)
    assert math.isclose(twd, 4.7, abs_tol=1e-9) and math.isclose(tws, 6.0)
    latch.health = HealthInputs(FAILSAFE_LAST_GOOD_WIND, last_good_twd=1.0, last_good_tws=3.0)
    assert latch.true_wind(wind, 1.5) == (1.0, 3.0)


def test_a_stale_avoidance_point_is_dropped():
    latch = _latch()
    latch.avoid = AvoidInputs(100.0, True, 50.0, 60.0)
    assert latch.avoid_point(105.0) == (True, 50.0, 60.0)
    active, x, _y = latch.avoid_point(110.5)
    assert not active and math.isnan(x)
    latch.avoid = AvoidInputs(100.0, True, math.nan, 60.0)
    assert not latch.avoid_point(100.0)[0]


def test_avoidance_heading_falls_back_to_the_course():
    latch = AvoidanceLatch(FrameKeeper(LAT0, LON0))
    latch.own.cog, latch.own.sog = 1.2, 2.0
    assert latch.heading() == 1.2
    latch.own.heading = 0.3
    assert latch.heading() == 0.3


def test_a_ticked_input_takes_effect_at_the_first_tick_after_its_stamp():
    from avalon_nav.core.inputs import TickedInput

    waypoints: TickedInput[str] = TickedInput()
    assert waypoints.take(0.0) is None
    waypoints.offer(1.0, "M1")
    # arrived before the tick it was stamped for: it waits, as it would had it come later
    assert waypoints.take(1.0) is None
    waypoints.offer(1.2, "M2")
    assert waypoints.take(1.2) == "M1"  # the newest stamped before this tick
    assert waypoints.take(1.4) == "M2" and waypoints.take(1.6) is None
    waypoints.offer(2.0, "M3")
    waypoints.offer(2.0, "M4")  # republished at the same tick: the newest wins
    assert waypoints.take(2.2) == "M4"
