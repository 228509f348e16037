"""Replanning decisions and the boat's place on a plan (avalon_nav.core.replan)."""

from __future__ import annotations

import pytest

from avalon_common.core.geodesy import gc_distance_m
from avalon_nav.core.replan import Replanner, ReplanPolicy
from avalon_nav.core.routing import Route, RoutingError, Waypoint

# a plan due north along 20 W: 45.0 -> 45.2 -> 45.4 N, 2 h per leg
PLAN = Route(
    (Waypoint(45.0, -20.0, 0.0), Waypoint(45.2, -20.0, 7200.0), Waypoint(45.4, -20.0, 14400.0)),
    eta_s=14400.0,
    start_time_s=1000.0,
    step_s=7200.0,
    isochrones=(),
)


def test_reasons_in_order() -> None:
    r = Replanner(ReplanPolicy(offtrack_m=1000.0, period_s=3600.0))
    assert r.due(0.0, 45.0, -20.0) == "first plan"
    r.planned(PLAN, 1000.0, "first plan")
    assert r.due(1500.0, 45.1, -20.0) is None
    r.forecast_loaded()
    assert r.due(1500.0, 45.1, -20.0) == "new forecast"
    r.planned(PLAN, 1500.0, "new forecast")
    off = r.due(1600.0, 45.1, -19.98)  # about 1.6 km east of the track
    assert off is not None and off.startswith("off track 1.")
    assert r.due(1500.0 + 3600.0, 45.1, -20.0) == "period"


def test_locate_and_status() -> None:
    r = Replanner()
    r.planned(PLAN, 1000.0, "first plan")
    xt, rem, t_plan = r.locate(45.1, -20.0)
    assert xt == pytest.approx(0.0, abs=1.0)
    assert rem == pytest.approx(float(gc_distance_m(45.1, -20.0, 45.4, -20.0)), rel=2e-3)
    assert t_plan == pytest.approx(3600.0, rel=1e-3)
    # an hour late at the plan's one-hour point: the ETA moves an hour later
    st = r.status(1000.0 + 7200.0, 45.1, -20.0)
    assert st.eta_s == pytest.approx(1000.0 + 7200.0 + 14400.0 - 3600.0, abs=20.0)
    assert st.next_replan_s == 1000.0 + 6 * 3600.0 and st.last_reason == "first plan"
    east = r.locate(45.3, -19.99)[0]
    assert east == pytest.approx(float(gc_distance_m(45.3, -20.0, 45.3, -19.99)), rel=0.01)


def test_bad_policy_and_no_plan() -> None:
    with pytest.raises(RoutingError):
        ReplanPolicy(offtrack_m=0.0)
    with pytest.raises(RoutingError):
        Replanner().locate(45.0, -20.0)
