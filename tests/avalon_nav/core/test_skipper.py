"""Skipper: waypoint passage (radius and perpendicular line), hold, loop, status, ETA."""

from __future__ import annotations

import math

import pytest

from avalon_nav.core.mission import LocalRoute, LocalWaypoint, MissionError
from avalon_nav.core.skipper import Skipper, SkipperState


def route(*pts, radius=10.0, **kw) -> LocalRoute:
    return LocalRoute(tuple(LocalWaypoint(x, y, radius, f"w{i}") for i, (x, y) in enumerate(pts)), **kw)


def test_reached_inside_radius():
    s = Skipper()
    s.set_route(route((100.0, 0.0), (100.0, 100.0)), (0.0, 0.0))
    assert s.update(50.0, 0.0).index == 0
    st = s.update(92.0, 3.0)  # 8.5 m from the mark
    assert st.index == 1 and s.last_reached_by == "radius"
    assert st.waypoint.leg_start_x == 100.0 and st.waypoint.leg_start_y == 0.0


def test_reached_by_crossing_the_perpendicular_line_without_orbiting():
    s = Skipper()
    s.set_route(route((100.0, 0.0), (200.0, 0.0)), (0.0, 0.0))
    # A tack carried the boat 40 m abeam of the mark: still before the line...
    assert s.update(99.0, 40.0).index == 0
    # ...and just past it, far outside the radius: reached, no need to come back.
    st = s.update(100.5, 40.0)
    assert st.index == 1 and s.last_reached_by == "line"


def test_a_fix_thousands_of_km_beyond_the_line_passes_nothing():
    """A GPS zero fault: 0 N 0 E lies beyond every passage line of a route near 47 N. The
    mission goes on, and the real passage later counts."""
    s = Skipper()
    s.set_route(route((-100.0, -20.0), hold=False), (0.0, 0.0))  # a leg to the south-south-west
    s.update(-40.0, -5.0)
    st = s.update(-5.2e6, -6.3e5)  # 0 N 0 E seen from 47 N 8 E
    assert st.state == SkipperState.SAILING and s.index == 0 and s.marks_reached == 0
    assert s.update(-110.0, 10.0).state == SkipperState.DONE and s.last_reached_by == "line"


def test_not_reached_before_the_line_outside_radius():
    s = Skipper()
    s.set_route(route((100.0, 0.0)), (0.0, 0.0))
    for x, y in [(0, 0), (50, 30), (89, 12), (99.9, 60)]:
        assert s.update(float(x), float(y)).state == SkipperState.SAILING
        assert s.index == 0


def test_leg_measured_from_the_boat_when_already_past_the_next_line():
    # The second mark's line (perpendicular to w0->w1) is already behind the boat when w0
    # is passed far abeam; the mark must not be skipped.
    s = Skipper(route=None)
    s.set_route(route((100.0, 0.0), (100.0, 50.0), hold=False), (0.0, 0.0))
    s.update(101.0, 80.0)  # passes w0's line 80 m abeam, already "beyond" w1 in leg terms
    assert s.index == 1 and s.state == SkipperState.SAILING
    wp = s.current_waypoint()
    assert (wp.leg_start_x, wp.leg_start_y) == (101.0, 80.0)
    s.update(100.0, 70.0)
    assert s.state == SkipperState.SAILING
    s.update(100.0, 49.0)  # beyond the line measured from the boat's approach
    assert s.state == SkipperState.DONE


def test_hold_at_the_end_and_done_without_hold():
    s = Skipper()
    s.set_route(route((10.0, 0.0), hold=True, hold_radius_m=30.0), (0.0, 0.0))
    st = s.update(9.0, 0.0)
    assert st.state == SkipperState.HOLDING
    assert st.waypoint.hold and st.waypoint.radius_m == 30.0
    assert st.eta_s == 0.0
    s2 = Skipper()
    s2.set_route(route((10.0, 0.0), hold=False), (0.0, 0.0))
    st = s2.update(9.0, 0.0)
    assert st.state == SkipperState.DONE and st.waypoint is None and s2.current_waypoint() is None


def test_loop_flag_and_loop_on_request():
    s = Skipper()
    s.set_route(route((10.0, 0.0), (10.0, 10.0), radius=3.0, loop=True), (0.0, 0.0))
    assert s.update(10.0, 0.0).index == 1
    st = s.update(10.0, 10.0)
    assert st.index == 0 and st.laps == 1 and st.state == SkipperState.SAILING
    assert (st.waypoint.leg_start_x, st.waypoint.leg_start_y) == (10.0, 10.0)
    s2 = Skipper()
    s2.set_route(route((10.0, 0.0)), (0.0, 0.0))
    assert s2.update(10.0, 0.0).state == SkipperState.HOLDING
    s2.set_loop(True)
    assert s2.state == SkipperState.SAILING and s2.index == 0 and s2.laps == 1


def test_invalid_new_mission_keeps_previous_route(frame):
    s = Skipper()
    good = {"waypoints": [{"lat": 47.001, "lon": 8.0, "radius_m": 5}]}
    s.load_mission(good, frame, (0.0, 0.0))
    before = s.route
    with pytest.raises(MissionError, match="radius_m must be > 0"):
        s.load_mission({"waypoints": [{"lat": 47.0, "lon": 8.0, "radius_m": 0}]}, frame)
    with pytest.raises(MissionError, match="empty route"):
        s.load_mission({"waypoints": []}, frame)
    assert s.route is before and s.state == SkipperState.SAILING
    assert s.update(0.0, 0.0).waypoint.x == pytest.approx(111.32, rel=1e-6)


def test_status_distance_bearing_and_eta(polar):
    s = Skipper(polar)
    s.set_route(route((0.0, 300.0), (300.0, 300.0), hold=False), (0.0, 0.0))
    # Wind from north: the first leg (east) is a beam reach at v0 = 2 m/s.
    st = s.update(0.0, 0.0, twd=0.0, tws=5.0)
    assert st.distance_m == pytest.approx(300.0)
    assert st.bearing_rad == pytest.approx(math.pi / 2)
    assert st.eta_s == pytest.approx(150.0)
    # The second leg (north) is dead upwind: two boards at 45 deg, VMG 2 cos 45.
    assert st.eta_route_s == pytest.approx(150.0 + 300.0 / (2.0 * math.cos(math.radians(45.0))))
    assert st.distance_to_go_m == pytest.approx(600.0) and st.marks_reached == 0
    st = s.update(0.0, 295.0, twd=0.0, tws=5.0)
    assert st.index == 1 and st.marks_reached == 1
    assert st.distance_to_go_m == pytest.approx(math.hypot(300.0, 5.0))
    # Unknown wind: unknown ETA.
    assert math.isnan(s.update(0.0, 0.0).eta_s)


def test_one_mark_per_fix_even_with_overlapping_circles():
    s = Skipper()
    s.set_route(route((10.0, 0.0), (10.0, 5.0), loop=True), (0.0, 0.0))
    st = s.update(10.0, 2.0)  # inside both circles
    assert st.index == 1 and st.laps == 0
    st = s.update(10.0, 2.0)
    assert st.index == 0 and st.laps == 1


def test_idle_without_route():
    s = Skipper()
    st = s.update(1.0, 2.0)
    assert st.state == SkipperState.IDLE and st.waypoint is None and math.isnan(st.distance_m)


def test_advance_moves_the_route_as_update_does():
    a, b = Skipper(), Skipper()
    r = route((100.0, 0.0), (100.0, 100.0), (0.0, 0.0), loop=True)
    a.set_route(r, (0.0, 0.0))
    b.set_route(r, (0.0, 0.0))
    for k in range(120):  # round and round a square, 10 m a fix, past every mark
        p = (k % 40) * 10.0
        x, y = (p, 0.0) if p < 100 else (100.0, p - 100.0) if p < 200 else (300.0 - p, 300.0 - p)
        st = a.update(x, y)
        b.advance(x, y)
        assert (b.index, b.state, b.laps, b.marks_reached) == (st.index, st.state, st.laps, a.marks_reached)
        assert repr(b.status(x, y)) == repr(st)  # the ETAs are NaN without a polar
    assert a.laps >= 2
