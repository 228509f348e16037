"""Navigator: direct vs beat/run at polar VMG angles, layline and corridor tacks with
hysteresis, jibes, in-irons recovery, avoidance hand-over, hold, ArduPilot baseline."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from avalon_nav.core.navigator import Maneuver, Navigator, NavigatorParams, NavInput, NavMode, cross_track
from avalon_nav.core.sailing import PointOfSail
from avalon_nav.core.skipper import NavWaypoint

TWD = 0.0  # wind from north
TWS = 6.0


def wp(x, y, sx=0.0, sy=0.0, radius=10.0, hold=False, index=0) -> NavWaypoint:
    return NavWaypoint(x, y, radius, "m", index, sx, sy, hold)


def inp(t, x, y, heading_deg, waypoint, sog=2.0, twd=TWD, **kw) -> NavInput:
    return NavInput(t, x, y, math.radians(heading_deg) % (2 * math.pi), sog, twd, TWS, waypoint, **kw)


def deg(a: float) -> float:
    return math.degrees(a) % 360.0


def test_cross_track_sign_and_bearing():
    e, brg = cross_track(50.0, 10.0, 0.0, 0.0, 100.0, 0.0)
    assert e == pytest.approx(10.0) and brg == pytest.approx(0.0)  # east of a northbound leg = right
    e, _ = cross_track(50.0, -10.0, 0.0, 0.0, 100.0, 0.0)
    assert e == pytest.approx(-10.0)


def test_direct_when_sailable(polar):
    nav = Navigator(polar)
    cmd = nav.update(inp(0.0, 0.0, 0.0, 90.0, wp(0.0, 500.0)))  # mark east: beam reach
    assert cmd.mode == NavMode.DIRECT and deg(cmd.heading) == pytest.approx(90.0)
    assert cmd.point_of_sail == PointOfSail.BEAM_REACH and cmd.maneuver == Maneuver.NONE
    assert cmd.tack == -1  # wind from port


def test_beats_at_the_polar_optimal_angle_not_a_fixed_one(make_polar):
    for up in (45.0, 52.0):
        nav = Navigator(make_polar(up_deg=up))
        cmd = nav.update(inp(0.0, 0.0, 0.0, 300.0, wp(1000.0, 0.0)))  # dead upwind, on starboard tack
        assert cmd.mode == NavMode.BEAT and cmd.tack == 1
        assert deg(cmd.heading) == pytest.approx(360.0 - up)
        assert cmd.point_of_sail == PointOfSail.CLOSE_HAULED and cmd.maneuver == Maneuver.NONE


def test_runs_at_the_polar_optimal_downwind_angle(polar):
    nav = Navigator(polar)
    # Mark dead downwind, heading 200 (wind over the starboard quarter): starboard-tack run
    # at the best downwind VMG angle, 150 deg off the wind.
    cmd = nav.update(inp(0.0, 0.0, 0.0, 200.0, wp(-1000.0, 0.0)))
    assert cmd.mode == NavMode.RUN and cmd.tack == 1
    assert deg(cmd.heading) == pytest.approx(210.0)
    assert cmd.point_of_sail == PointOfSail.RUNNING


def test_tacks_on_the_layline(polar):
    nav = Navigator(polar, NavigatorParams(min_maneuver_interval_s=0.0, xtrack_limit_m=1000.0))
    mark = wp(1000.0, 0.0)
    # Starboard tack (heading 315) west of the mark: the mark bears 10-40 deg off the wind.
    cmd = nav.update(inp(0.0, 0.0, 0.0, 315.0, mark))
    assert cmd.tack == 1 and cmd.mode == NavMode.BEAT
    # Still inside the laylines: bearing 30 deg -> keep beating on starboard.
    cmd = nav.update(
        inp(
            1.0, 1000.0 - 400.0 * math.cos(math.radians(30)), -400.0 * math.sin(math.radians(30)), 315.0, mark
        )
    )
    assert cmd.tack == 1 and cmd.maneuver == Maneuver.NONE
    # On the port layline: the mark bears 46 deg (beyond the 45 deg beat angle): tack.
    b = math.radians(46.0)
    cmd = nav.update(inp(2.0, 1000.0 - 400.0 * math.cos(b), -400.0 * math.sin(b), 315.0, mark))
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK and nav.tacks == 1
    assert deg(cmd.heading) == pytest.approx(46.0)
    # The manoeuvre lasts until the heading is within tolerance of the command.
    cmd = nav.update(inp(3.0, 1000.0 - 400.0 * math.cos(b), -400.0 * math.sin(b), 10.0, mark))
    assert cmd.maneuver == Maneuver.TACK
    cmd = nav.update(inp(4.0, 1000.0 - 400.0 * math.cos(b), -400.0 * math.sin(b), 40.0, mark))
    assert cmd.maneuver == Maneuver.NONE and nav.tacks == 1


def test_corridor_tack_with_minimum_interval(polar):
    p = NavigatorParams(xtrack_limit_m=50.0, min_maneuver_interval_s=30.0)
    nav = Navigator(polar, p)
    mark = wp(2000.0, 0.0)  # leg north from the origin, dead upwind
    assert nav.update(inp(0.0, 100.0, -40.0, 315.0, mark)).tack == 1  # inside the corridor
    nav.last_maneuver_t = 0.0  # as if we had just tacked at t = 0
    # 60 m left of the leg and heading further left (315): tack, but not before 30 s.
    cmd = nav.update(inp(10.0, 200.0, -60.0, 315.0, mark))
    assert cmd.tack == 1 and cmd.maneuver == Maneuver.NONE
    cmd = nav.update(inp(20.0, 210.0, -62.0, 315.0, mark))
    assert cmd.tack == 1  # held off by the minimum interval
    cmd = nav.update(inp(31.0, 220.0, -64.0, 315.0, mark))
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK and deg(cmd.heading) == pytest.approx(45.0)
    # On port tack heading back in: no tack though still outside.
    cmd = nav.update(inp(70.0, 230.0, -58.0, 45.0, mark))
    assert cmd.tack == -1 and nav.tacks == 1
    # Outside on the other side heading out: tack back.
    cmd = nav.update(inp(110.0, 300.0, 55.0, 45.0, mark))
    assert cmd.tack == 1 and nav.tacks == 2


def test_wind_shift_threshold_hysteresis_at_the_layline(polar):
    nav = Navigator(
        polar,
        NavigatorParams(
            min_maneuver_interval_s=0.0, wind_shift_threshold_rad=math.radians(8), xtrack_limit_m=1000.0
        ),
    )
    mark = wp(1000.0, 0.0)
    b = math.radians(43.0)  # 2 deg inside the port layline (beat angle 45)
    x, y = 1000.0 - 400.0 * math.cos(b), -400.0 * math.sin(b)
    assert nav.update(inp(0.0, x, y, 315.0, mark)).tack == 1
    # The wind veers 5 deg (mark now 38 deg off): below the threshold, decisions keep the
    # reference wind and nothing flips; a 5 deg back the other way neither.
    for t, w in [(1.0, 5.0), (2.0, -5.0), (3.0, 4.0)]:
        cmd = nav.update(inp(t, x, y, 315.0, mark, twd=math.radians(w) % (2 * math.pi)))
        assert cmd.tack == 1 and cmd.maneuver == Maneuver.NONE
        # ...while the steered angle follows the wind.
        assert deg(cmd.heading) == pytest.approx((w - 45.0) % 360.0)
    # A 10 deg backing (mark 53 deg off the wind) is a real shift: tack onto the layline.
    cmd = nav.update(inp(4.0, x, y, 315.0, mark, twd=math.radians(-10.0) % (2 * math.pi)))
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK


def test_jibes_downwind_on_the_corridor(polar):
    nav = Navigator(polar, NavigatorParams(xtrack_limit_m=50.0, min_maneuver_interval_s=0.0))
    mark = wp(-2000.0, 0.0)  # dead downwind
    cmd = nav.update(inp(0.0, -100.0, 10.0, 150.0, mark))
    assert cmd.mode == NavMode.RUN and cmd.tack == -1 and deg(cmd.heading) == pytest.approx(150.0)
    cmd = nav.update(inp(10.0, -300.0, 60.0, 150.0, mark))  # 60 m right of the leg, heading out (east)
    assert cmd.tack == 1 and cmd.maneuver == Maneuver.JIBE and nav.jibes == 1
    assert deg(cmd.heading) == pytest.approx(210.0)


def test_in_irons_detected_and_recovered(polar):
    nav = Navigator(polar, NavigatorParams(irons_time_s=5.0))
    mark = wp(1000.0, 0.0)
    # Bow 10 deg to starboard of the wind, no way on.
    for t in range(5):
        cmd = nav.update(inp(float(t), 0.0, 0.0, 10.0, mark, sog=0.05))
        assert cmd.mode != NavMode.IRONS_RECOVERY
    cmd = nav.update(inp(5.0, 0.0, 0.0, 10.0, mark, sog=0.05))
    assert cmd.mode == NavMode.IRONS_RECOVERY and cmd.in_irons
    # Falls off the way the bow points: wind on the port bow -> port tack reach at 90 deg.
    assert cmd.tack == -1 and deg(cmd.heading) == pytest.approx(90.0)
    assert cmd.point_of_sail == PointOfSail.BEAM_REACH
    cmd = nav.update(inp(8.0, 0.0, 0.0, 60.0, mark, sog=0.5))
    assert cmd.mode == NavMode.IRONS_RECOVERY  # no way on yet
    cmd = nav.update(inp(12.0, 0.0, 0.0, 85.0, mark, sog=1.2))
    assert cmd.mode == NavMode.BEAT and cmd.tack == -1 and not cmd.in_irons
    # A normal tack through the wind (short slow-down) is not "in irons".
    nav2 = Navigator(polar, NavigatorParams(irons_time_s=5.0))
    for t in range(4):
        assert nav2.update(inp(float(t), 0.0, 0.0, 0.0, mark, sog=0.2)).mode != NavMode.IRONS_RECOVERY


def test_avoidance_waypoint_then_back_to_route(polar):
    nav = Navigator(polar)
    mark = wp(0.0, 1000.0)  # east, beam reach
    cmd = nav.update(inp(0.0, 0.0, 0.0, 90.0, mark, avoid_active=True, avoid_x=-100.0, avoid_y=100.0))
    assert cmd.avoidance_active and (cmd.target_x, cmd.target_y) == (-100.0, 100.0)
    assert deg(cmd.heading) == pytest.approx(135.0)
    assert deg(cmd.route_heading) == pytest.approx(90.0)
    cmd = nav.update(inp(10.0, -70.0, 70.0, 135.0, mark))
    assert not cmd.avoidance_active and (cmd.target_x, cmd.target_y) == (0.0, 1000.0)
    assert deg(cmd.heading) == pytest.approx(math.degrees(math.atan2(930.0, 70.0)))


def test_avoidance_manoeuvre_not_delayed_by_the_interval(polar):
    nav = Navigator(polar, NavigatorParams(min_maneuver_interval_s=1000.0))
    mark = wp(1000.0, 0.0)
    nav.update(inp(0.0, 0.0, 0.0, 315.0, mark))
    nav.last_maneuver_t = 0.0
    # NP on the other tack: tack at once.
    cmd = nav.update(inp(1.0, 0.0, 0.0, 315.0, mark, avoid_active=True, avoid_x=100.0, avoid_y=200.0))
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK


def test_hold_reaches_across_the_wind_through_the_mark(polar):
    nav = Navigator(polar, NavigatorParams(min_maneuver_interval_s=0.0))
    mark = wp(0.0, 0.0, radius=40.0, hold=True)
    cmd = nav.update(inp(0.0, 0.0, -10.0, 90.0, mark))  # 10 m west of the mark: reach east
    assert cmd.mode == NavMode.HOLD and 60.0 < deg(cmd.heading) < 120.0
    cmd = nav.update(inp(10.0, 0.0, 10.0, 95.0, mark))  # just past it: keep going
    assert 60.0 < deg(cmd.heading) < 120.0
    cmd = nav.update(inp(20.0, 0.0, 25.0, 95.0, mark))  # half a radius past: turn back west
    assert 240.0 < deg(cmd.heading) < 300.0 and cmd.maneuver != Maneuver.NONE
    # Downwind of the mark: sail higher.
    hi = nav.update(inp(30.0, -20.0, 0.0, 270.0, mark))
    assert abs(math.remainder(hi.heading - TWD, 2 * math.pi)) < math.radians(90.0)
    # Outside the radius: sail back to it like to any mark.
    cmd = nav.update(inp(40.0, 0.0, 200.0, 270.0, mark))
    assert cmd.mode == NavMode.DIRECT and deg(cmd.heading) == pytest.approx(270.0)


def test_baseline_uses_fixed_45_and_10m_corridor(make_polar):
    polar = make_polar(up_deg=52.0)
    nav = Navigator(polar, NavigatorParams.baseline())
    assert nav.params.xtrack_limit_m == 10.0
    mark = wp(1000.0, 0.0)
    cmd = nav.update(inp(0.0, 0.0, 0.0, 315.0, mark))
    assert deg(cmd.heading) == pytest.approx(315.0)  # 45 deg, not the polar's 52
    nav.last_maneuver_t = -100.0
    cmd = nav.update(inp(30.0, 20.0, -12.0, 315.0, mark))  # 12 m out: tack
    assert cmd.maneuver == Maneuver.TACK
    # Dead downwind it runs straight (no VMG jibing).
    nav2 = Navigator(polar, NavigatorParams.baseline())
    cmd = nav2.update(inp(0.0, 0.0, 0.0, 180.0, wp(-1000.0, 0.0)))
    assert deg(cmd.heading) == pytest.approx(180.0) and cmd.mode == NavMode.DIRECT


def test_idle_without_waypoint_or_wind(polar):
    nav = Navigator(polar)
    cmd = nav.update(inp(0.0, 0.0, 0.0, 123.0, None))
    assert cmd.mode == NavMode.IDLE and deg(cmd.heading) == pytest.approx(123.0)
    cmd = nav.update(NavInput(0.0, 0.0, 0.0, 1.0, 1.0, math.nan, math.nan, wp(10.0, 0.0)))
    assert cmd.mode == NavMode.IDLE


def test_bad_params():
    with pytest.raises(ValueError, match="mode"):
        NavigatorParams(mode="fast")
    with pytest.raises(ValueError, match="xtrack_limit_m"):
        NavigatorParams(xtrack_limit_m=0.0)


def test_stateless_route_heading(polar):
    from avalon_nav.core.navigator import route_heading

    up = wp(1000.0, 0.0)
    assert deg(route_heading(0.0, 0.0, up, TWD, TWS, 1, polar)) == pytest.approx(315.0)
    assert deg(route_heading(0.0, 0.0, up, TWD, TWS, -1, polar)) == pytest.approx(45.0)
    assert deg(route_heading(0.0, 0.0, wp(0.0, 100.0), TWD, TWS, 1, polar)) == pytest.approx(90.0)
    assert deg(route_heading(0.0, 0.0, wp(-1000.0, 0.0), TWD, TWS, 1, polar)) == pytest.approx(210.0)


def test_corridor_scales_with_leg_length(polar):
    """With xtrack_leg_fraction the corridor half-width is a fraction of the leg (at least
    xtrack_limit_m): 200 m off a 2 km leg is inside a 0.15 corridor, outside a 150 m one."""
    mark = wp(0.0, -2000.0, radius=15.0)
    # wind from the west, mark 2 km upwind; the boat 200 m north of the leg on port tack
    # (heading NW, outwards)
    inp = NavInput(
        t=100.0,
        x=200.0,
        y=-500.0,
        heading=math.radians(320.0),
        sog=1.9,
        twd=math.radians(270.0),
        tws=TWS,
        waypoint=mark,
    )
    fixed = Navigator(polar, NavigatorParams(xtrack_limit_m=150.0))
    scaled = Navigator(polar, NavigatorParams(xtrack_limit_m=150.0, xtrack_leg_fraction=0.15))
    assert fixed.update(inp).tack == 1  # tacks back into the corridor
    assert scaled.update(inp).tack == -1  # still inside the 300 m corridor


def test_header_tack(polar):
    """Beating on port tack (heading = twd + angle, NW in a westerly), the wind veers 10 deg
    from its slow mean: the bow turns away from the mean wind (headed), so the navigator
    tacks; backing by as much lifts port tack and keeps it there."""
    mark = wp(0.0, -2000.0, radius=15.0)
    up = polar.best_upwind(TWS)[0]

    def run(shift_deg: float, params: NavigatorParams) -> int:
        nav = Navigator(polar, params)
        twd = math.radians(270.0)
        for k in range(300):  # settle the slow mean on 270 deg, on port tack
            nav.update(
                NavInput(
                    t=float(k),
                    x=0.0,
                    y=-10.0 * k / 300,
                    heading=twd + up,
                    sog=1.9,
                    twd=twd,
                    tws=TWS,
                    waypoint=mark,
                )
            )
        twd2 = math.radians(270.0 + shift_deg)
        cmd = nav.update(
            NavInput(t=300.0, x=0.0, y=-10.0, heading=twd2 + up, sog=1.9, twd=twd2, tws=TWS, waypoint=mark)
        )
        return cmd.tack

    on = NavigatorParams(header_tack_rad=math.radians(8.0))
    assert run(0.0, on) == -1
    assert run(+10.0, on) == 1  # veered: headed on port tack -> tack
    assert run(-10.0, on) == -1  # backed: lifted
    assert run(+10.0, NavigatorParams()) == -1  # off by default
    with pytest.raises(ValueError, match="header_tack_rad"):
        NavigatorParams(header_tack_rad=0.0)
    with pytest.raises(ValueError, match="xtrack_leg_fraction"):
        NavigatorParams(xtrack_leg_fraction=-0.1)


def _headed_on_port(polar, x: float, y: float, params: NavigatorParams, mark: NavWaypoint) -> int:
    """Beat on port tack at (x, y) in a westerly until the slow mean settles, then veer the
    wind 10 deg (headed on port); the tack the navigator then wants."""
    up = polar.best_upwind(TWS)[0]
    nav = Navigator(polar, params)
    twd = math.radians(270.0)
    for k in range(300):
        nav.update(NavInput(float(k), x, y, twd + up, 1.9, twd, TWS, mark))
    twd2 = math.radians(280.0)
    return nav.update(NavInput(300.0, x, y, twd2 + up, 1.9, twd2, TWS, mark)).tack


def test_no_header_tack_when_the_lifted_board_would_be_short(polar):
    """Headed 10 deg with the mark 13 deg inside the port layline: far from the mark the
    starboard board is long and the header tack pays; 100 m from it the board would last a
    few seconds before the port layline calls the boat back (a tack and its undoing), so the
    navigator stays on port."""
    up = polar.best_upwind(TWS)[0]
    mark = wp(0.0, -2000.0, radius=15.0)
    b = math.radians(270.0) + up - math.radians(3.0)  # bearing boat -> mark
    params = NavigatorParams(header_tack_rad=math.radians(8.0), xtrack_limit_m=5000.0)

    def at(d: float) -> tuple[float, float]:
        return mark.x - d * math.cos(b), mark.y - d * math.sin(b)

    assert _headed_on_port(polar, *at(1500.0), params, mark) == 1  # long board: tack
    assert _headed_on_port(polar, *at(100.0), params, mark) == -1  # a few seconds: stay
    # without the board rule the short header tack is taken (the old behaviour)
    assert _headed_on_port(polar, *at(100.0), replace(params, header_min_board_s=0.0), mark) == 1


def test_no_header_tack_into_the_corridor_edge(polar):
    """Headed on port in the corridor's middle: tack; 10 m from the edge the lifted
    (starboard, south-westerly) board would cross it in seconds and the corridor would tack
    the boat back: stay."""
    mark = wp(0.0, -2000.0, radius=15.0)  # leg west from the origin; left of it = south
    params = NavigatorParams(header_tack_rad=math.radians(8.0), xtrack_limit_m=150.0)
    assert _headed_on_port(polar, 0.0, -500.0, params, mark) == 1
    assert _headed_on_port(polar, -140.0, -500.0, params, mark) == -1
    assert _headed_on_port(polar, -140.0, -500.0, replace(params, header_min_board_s=0.0), mark) == 1


def test_no_new_tack_while_one_is_in_progress(polar):
    """A layline tack is under way (the bow still on the old side) when the wind veers 12
    deg, a header on the new tack: the navigator finishes the tack first (no reversal
    mid-tack), and only then tacks for the header."""
    params = NavigatorParams(
        min_maneuver_interval_s=0.0,
        xtrack_limit_m=1000.0,
        header_tack_rad=math.radians(8.0),
        header_min_board_s=0.0,
    )
    nav = Navigator(polar, params)
    mark = wp(1000.0, 0.0)
    b = math.radians(46.0)  # just past the port layline (45 deg)
    x, y = 1000.0 - 400.0 * math.cos(b), -400.0 * math.sin(b)
    nav.update(inp(0.0, x, y, 315.0, mark))
    cmd = nav.update(inp(1.0, x, y, 315.0, mark))
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK
    veered = math.radians(12.0)
    cmd = nav.update(inp(2.0, x, y, 350.0, mark, twd=veered))  # mid-tack, headed on port
    assert cmd.tack == -1 and cmd.maneuver == Maneuver.TACK and nav.tacks == 1
    cmd = nav.update(inp(3.0, x, y, deg(cmd.heading), mark, twd=veered))  # on the new course
    assert cmd.maneuver == Maneuver.NONE and nav.tacks == 1
    cmd = nav.update(inp(4.0, x, y, deg(cmd.heading), mark, twd=veered))  # now the header counts
    assert cmd.tack == 1 and nav.tacks == 2
