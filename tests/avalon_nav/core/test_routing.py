"""Isochrone routing (avalon_nav.core.routing) over the model's polar."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.geodesy import gc_distance_m
from avalon_common.core.model import BoatParams
from avalon_common.core.polar import Polar, load_polar
from avalon_common.core.weather import MovingLowField, UniformField, WeatherField
from avalon_nav.core.landmask import LandMask
from avalon_nav.core.routing import RouteOptions, RoutingError, compute_route

START = (45.0, -20.0)
TWS = 6.0
WEST = UniformField.from_speed_dir(TWS, math.radians(270.0))  # wind from the west


@pytest.fixture(scope="module")
def polar() -> Polar:
    return load_polar(BoatParams())


def _east_of(start: tuple[float, float], nm: float) -> tuple[float, float]:
    return (start[0], start[1] + nm / 60.0 / math.cos(math.radians(start[0])))


def _north_of(start: tuple[float, float], nm: float) -> tuple[float, float]:
    return (start[0] + nm / 60.0, start[1])


def test_beam_reach_eta_is_distance_over_polar_speed(polar: Polar) -> None:
    dest = _north_of(START, 40.0)
    r = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=1800.0))
    d = float(gc_distance_m(*START, *dest))
    assert r.eta_s == pytest.approx(d / polar.speed(math.pi / 2, TWS), rel=0.01)
    assert r.distance_m == pytest.approx(d, rel=1e-3)  # straight line
    assert r.waypoints[0].lat_deg == START[0] and r.waypoints[-1].lat_deg == dest[0]
    etas = [w.eta_s for w in r.waypoints]
    assert etas == sorted(etas) and etas[-1] == r.eta_s


def test_upwind_eta_close_to_best_vmg_never_better(polar: Polar) -> None:
    dest = (START[0], START[1] - 30.0 / 60.0 / math.cos(math.radians(START[0])))  # dead upwind
    d = float(gc_distance_m(*START, *dest))
    vmg_bound = d / polar.best_upwind(TWS)[1]
    r = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=1800.0, tack_penalty_s=0.0))
    assert vmg_bound * 0.995 <= r.eta_s <= vmg_bound * 1.05
    # every leg sails outside the no-go zone
    for w in r.waypoints[1:-1]:
        twa = abs((w.twd_rad - w.heading_rad + math.pi) % (2 * math.pi) - math.pi)
        assert twa >= polar.no_go_angle(w.tws_mps) - 1e-9


def test_tack_penalty_costs_time_and_tacks(polar: Polar) -> None:
    dest = (START[0], START[1] - 30.0 / 60.0 / math.cos(math.radians(START[0])))
    free = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=1800.0, tack_penalty_s=0.0))
    dear = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=1800.0, tack_penalty_s=1200.0))

    def tacks(r) -> int:  # type: ignore[no-untyped-def]
        sides = [np.sign(math.sin(w.twd_rad - w.heading_rad)) for w in r.waypoints[1:]]
        return sum(1 for a, b in zip(sides, sides[1:], strict=False) if a != b)

    assert dear.eta_s > free.eta_s
    assert tacks(dear) <= tacks(free)
    assert tacks(dear) >= 1  # dead upwind needs at least one tack


def test_current_adds_to_speed_over_ground(polar: Polar) -> None:
    dest = _north_of(START, 30.0)
    fair = UniformField(WEST.wind_u, WEST.wind_v, 0.0, 0.5)  # 0.5 m/s flowing north
    foul = UniformField(WEST.wind_u, WEST.wind_v, 0.0, -0.5)
    d = float(gc_distance_m(*START, *dest))
    s = polar.speed(math.pi / 2, TWS)
    r_fair = compute_route(polar, fair, START, dest, 0.0, RouteOptions(step_s=1800.0))
    r_foul = compute_route(polar, foul, START, dest, 0.0, RouteOptions(step_s=1800.0))
    assert r_fair.eta_s == pytest.approx(d / (s + 0.5), rel=0.01)
    assert r_foul.eta_s == pytest.approx(d / (s - 0.5), rel=0.01)
    # a cross current: the router steers up-current and still arrives at the destination
    cross = UniformField(WEST.wind_u, WEST.wind_v, 0.4, 0.0)
    r = compute_route(polar, cross, START, dest, 0.0, RouteOptions(step_s=1800.0))
    assert r.waypoints[-1].lat_deg == dest[0]
    assert all(w.heading_rad > math.pi for w in r.waypoints[1:])  # heads west of north against it


class _Band(WeatherField):
    """Westerly of 6 m/s with a band of 20 m/s between two longitudes."""

    def wind(self, lat_deg, lon_deg, t_s):  # type: ignore[no-untyped-def]
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float))
        strong = (lon > -19.6) & (lon < -19.4) & (lat < 45.6)
        return np.where(strong, 20.0, TWS), np.zeros(lat.shape)

    def current(self, lat_deg, lon_deg, t_s):  # type: ignore[no-untyped-def]
        lat = np.broadcast_to(
            np.asarray(lat_deg, float), np.broadcast(np.asarray(lat_deg), np.asarray(lon_deg)).shape
        )
        return np.zeros(lat.shape), np.zeros(lat.shape)


def test_max_true_wind_is_avoided(polar: Polar) -> None:
    dest = _east_of(START, 40.0)
    band = _Band()
    free = compute_route(polar, band, START, dest, 0.0, RouteOptions(step_s=1800.0))
    capped = compute_route(polar, band, START, dest, 0.0, RouteOptions(step_s=1800.0, max_tws_mps=12.0))
    assert all(w.lat_deg < 45.6 for w in free.waypoints)  # straight through the band
    assert any(w.lat_deg >= 45.6 for w in capped.waypoints)  # round its northern end
    assert all(w.tws_mps <= 12.0 for w in capped.waypoints[1:])


def _dense_clear(mask: LandMask, la: np.ndarray, lo: np.ndarray) -> bool:
    """Every leg sampled every 1/50 of its length is farther than the clearance from land."""
    f = np.linspace(0.0, 1.0, 51)[None, :]
    pla = la[:-1, None] + f * (la[1:] - la[:-1])[:, None]
    plo = lo[:-1, None] + f * (lo[1:] - lo[:-1])[:, None]
    return bool(np.all(mask.distance(pla, plo) > mask.clearance_m))


def test_land_wall_with_a_gap_is_passed_through_the_gap(polar: Polar) -> None:
    cell = 0.01
    lat0, lon0 = 44.5, -20.5
    land = np.zeros((100, 100), dtype=bool)
    j_wall = int(round((-20.0 + 0.25 - lon0) / cell))  # a north-south wall 0.25 deg east of the start
    land[:, j_wall : j_wall + 3] = True
    land[70:76, j_wall : j_wall + 3] = False  # the gap at 45.2 .. 45.26 N
    mask = LandMask.from_land(land, lat0, lon0, cell, clearance_m=300.0)
    dest = (45.0, -19.6)
    r = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=900.0), land=mask)
    la = np.array([w.lat_deg for w in r.waypoints])
    lo = np.array([w.lon_deg for w in r.waypoints])
    assert _dense_clear(mask, la, lo)
    crossing = np.flatnonzero((lo[:-1] < -19.75) & (lo[1:] >= -19.75))
    assert len(crossing) == 1
    assert 45.19 < la[crossing[0]] < 45.28  # through the gap
    with pytest.raises(RoutingError, match="on land"):
        compute_route(polar, WEST, START, (45.0, -19.75 + 0.5 * cell), 0.0, land=mask)


def test_real_coast_route_keeps_off_land(polar: Polar) -> None:
    # from the Iroise sea off Brest round the Pointe du Raz to the Baie d'Audierne
    start, dest = (48.30, -4.75), (47.95, -4.50)
    mask = LandMask.for_box(47.7, 48.6, -5.4, -4.2, clearance_m=500.0)
    r = compute_route(
        polar, WEST, start, dest, 0.0, RouteOptions(step_s=600.0, heading_step_deg=5.0), land=mask
    )
    la = np.array([w.lat_deg for w in r.waypoints])
    lo = np.array([w.lon_deg for w in r.waypoints])
    assert _dense_clear(mask, la, lo)
    assert lo.min() < -4.72  # the Raz (4.73 W) is passed to its west
    assert r.distance_m > float(gc_distance_m(*start, *dest)) * 1.1  # the direct line crosses land
    assert not mask.legs_clear(
        np.array([start[0]]), np.array([start[1]]), np.array([dest[0]]), np.array([dest[1]])
    )[0]


def test_time_dependent_low_and_forecast_end(polar: Polar) -> None:
    low = MovingLowField(lat0_deg=47.0, lon0_deg=-25.0, t0_s=0.0, move_east_mps=8.0)
    dest = _east_of(START, 60.0)
    r = compute_route(polar, low, START, dest, 0.0, RouteOptions(step_s=1800.0))
    # the wind on each leg is the field's at that leg's start point and time
    for a, b in zip(r.waypoints[:-1], r.waypoints[1:], strict=True):
        u, v = low.wind(a.lat_deg, a.lon_deg, a.eta_s)
        assert b.tws_mps == pytest.approx(float(np.hypot(u, v)), rel=1e-9)

    class _Short(UniformField):
        @property
        def t_end_s(self) -> float:
            return 3 * 3600.0

    short = _Short(WEST.wind_u, WEST.wind_v)
    with pytest.raises(RoutingError, match="not reached within the forecast"):
        compute_route(polar, short, START, dest, 0.0, RouteOptions(step_s=1800.0))


def test_bad_options_are_named(polar: Polar) -> None:
    with pytest.raises(RoutingError, match="step_s"):
        compute_route(polar, WEST, START, _east_of(START, 5.0), 0.0, RouteOptions(step_s=0.0))
    with pytest.raises(RoutingError, match="not a valid position"):
        compute_route(polar, WEST, START, (95.0, 0.0), 0.0)


def test_speed_factor_scales_the_polar_by_wind_angle(polar: Polar) -> None:
    dest = _north_of(START, 40.0)  # a beam reach
    d = float(gc_distance_m(*START, *dest))
    uniform = compute_route(polar, WEST, START, dest, 0.0, RouteOptions(step_s=1800.0, speed_factor=(0.9,)))
    assert uniform.eta_s == pytest.approx(d / (0.9 * polar.speed(math.pi / 2, TWS)), rel=0.01)
    # by angle: 0.8 on the beam (interpolated between 60 and 120 deg), 1.0 close-hauled and running
    banded = RouteOptions(
        step_s=1800.0, speed_factor=(1.0, 0.8, 0.8, 1.0), speed_factor_twa_deg=(30, 60, 120, 150)
    )
    r = compute_route(polar, WEST, START, dest, 0.0, banded)
    assert r.eta_s == pytest.approx(d / (0.8 * polar.speed(math.pi / 2, TWS)), rel=0.01)
    scaled = polar.scaled((1.0, 0.8, 0.8, 1.0), (30, 60, 120, 150))
    assert scaled.speed(math.radians(170.0), TWS) == polar.speed(math.radians(170.0), TWS)
    assert scaled.speed(math.radians(45.0), TWS) == pytest.approx(0.9 * polar.speed(math.radians(45.0), TWS))
    for bad, match in (
        (RouteOptions(speed_factor=(0.0,)), "speed_factor values"),
        (RouteOptions(speed_factor=(0.9, 0.8)), "one angle per"),
        (RouteOptions(speed_factor=(0.9, 0.8), speed_factor_twa_deg=(90, 45)), "ascending"),
    ):
        with pytest.raises(RoutingError, match=match):
            compute_route(polar, WEST, START, dest, 0.0, bad)
