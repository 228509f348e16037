"""PassageRouter: plans from the boat to the destination, turns the route into the skipper's
marks, and replans for the right reasons only."""

from __future__ import annotations

import math

import pytest

from avalon_common.core.geodesy import gc_distance_m
from avalon_common.core.model import BoatParams
from avalon_common.core.polar import load_polar
from avalon_common.core.weather import UniformField
from avalon_nav.core.passage import Destination, PassageConfig, PassageRouter
from avalon_nav.core.replan import ReplanPolicy
from avalon_nav.core.routing import RouteOptions, RoutingError

T0 = 1_717_221_600.0
START = (45.0, -30.0)
DEST = Destination(45.0, -29.5, 300.0, "finish")  # ~21 NM east


@pytest.fixture(scope="module")
def polar():
    return load_polar(BoatParams())


def _router(polar, period_s: float = 6 * 3600.0, offtrack_m: float = 2000.0) -> PassageRouter:
    cfg = PassageConfig(
        options=RouteOptions(step_s=1800.0),
        waypoint_radius_m=250.0,
        policy=ReplanPolicy(offtrack_m, period_s),
        land=False,
    )
    r = PassageRouter(polar, cfg)
    r.load_forecast(UniformField.from_speed_dir(7.0, 0.0))  # 7 m/s from the north: a beam reach east
    r.set_destination(DEST)
    return r


def test_first_plan_becomes_the_skippers_marks(polar) -> None:
    r = _router(polar)
    plan = r.update(T0, *START)
    assert plan is not None and plan.reason == "first plan" and r.replans == 1
    wps = plan.route.waypoints
    marks = plan.mission.waypoints
    # the boat's own position is not a mark; every other route point is, the last the destination
    assert len(marks) == len(wps) - 1
    assert [(m.lat, m.lon) for m in marks[:-1]] == [(w.lat_deg, w.lon_deg) for w in wps[1:-1]]
    assert all(m.radius_m == 250.0 for m in marks[:-1])
    assert (marks[-1].lat, marks[-1].lon, marks[-1].radius_m, marks[-1].name) == (
        45.0,
        -29.5,
        300.0,
        "finish",
    )
    # a beam reach: about the straight line at the polar's beam-reach speed
    d = float(gc_distance_m(*START, DEST.lat_deg, DEST.lon_deg))
    v = float(polar.speed(math.pi / 2, 7.0))
    assert plan.route.eta_s == pytest.approx(d / v, rel=0.05)
    # on the plan: no replan; the status places the boat at the start of the track
    assert r.update(T0 + 60.0, *START) is None
    st = r.status(T0 + 60.0, *START)
    # (remaining distance in the tangent plane at the boat: within 1 % of the great circles)
    assert st.cross_track_m < 1.0 and st.remaining_m == pytest.approx(plan.route.distance_m, rel=0.01)
    assert st.eta_s == pytest.approx(T0 + 60.0 + plan.route.eta_s, abs=1.0)


def test_replans_off_track_on_a_new_forecast_and_periodically(polar) -> None:
    r = _router(polar, period_s=3600.0, offtrack_m=1000.0)
    r.update(T0, *START)
    off = (45.0 + 2000.0 / 111_000.0, -30.0)  # 2 km north of the track
    plan = r.update(T0 + 60.0, *off)
    assert plan is not None and plan.reason.startswith("off track 2.0 km")
    assert (plan.route.waypoints[0].lat_deg, plan.route.waypoints[0].lon_deg) == off
    assert r.update(T0 + 120.0, *off) is None
    r.load_forecast(UniformField.from_speed_dir(6.0, 0.0))
    plan = r.update(T0 + 180.0, *off)
    assert plan is not None and plan.reason == "new forecast"
    assert r.update(T0 + 180.0 + 3599.0, *off) is None
    plan = r.update(T0 + 180.0 + 3600.0, *off)
    assert plan is not None and plan.reason == "period" and r.replans == 4


def test_arrived_and_failed_routing_keep_the_previous_route(polar) -> None:
    r = _router(polar, period_s=600.0)
    first = r.update(T0, *START)
    assert first is not None
    assert r.update(T0 + 7200.0, DEST.lat_deg, DEST.lon_deg) is None  # inside the destination circle
    assert r.arrived(DEST.lat_deg, DEST.lon_deg)

    # a forecast that ends before the next plan could reach the destination: routing fails,
    # the message says why, the old route stays, and the next try is a period later
    class Short(UniformField):
        @property
        def t_end_s(self) -> float:
            return T0 + 1800.0

    r.load_forecast(Short(0.0, -7.0))
    assert r.update(T0 + 60.0, *START) is None
    assert r.failed and "routing failed (new forecast)" in r.message and "\n" not in r.message
    assert r.replanner.route is first.route
    assert r.update(T0 + 120.0, *START) is None and r.replans == 1


def test_bad_destination_and_config_raise() -> None:
    with pytest.raises(RoutingError, match="not valid"):
        Destination(math.nan, 0.0)
    with pytest.raises(RoutingError, match="waypoint_radius_m"):
        PassageConfig(waypoint_radius_m=0.0)
