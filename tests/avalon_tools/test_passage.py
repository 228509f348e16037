"""Passages in the batch stack: the shipped definitions, their forecast written to GRIB and
read back, the passage sim configuration against the default one, and the first part of
the coastal passage sailed with the router in the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.weather import read_grib, speed_dir_from
from avalon_nav.core.replan import Replanner
from avalon_sim.core.scenario import load_scenario
from avalon_tools.core import evaluation as ev
from avalon_tools.core.passage import (
    PASSAGE_RATES_HZ,
    PASSAGE_SIM,
    PassageError,
    load_passage,
    passage_config,
    passage_field,
    passage_grib,
    passage_names,
    passage_scenario,
    sail_passage,
)

START_S = 480.0  # s of the coastal passage sailed with the router


@pytest.fixture(scope="module")
def coastal_grib(tmp_path_factory):
    p = load_passage("coastal")
    return p, passage_grib(p, tmp_path_factory.mktemp("passages"))


def test_shipped_passages_and_a_bad_name() -> None:
    assert {"coastal", "offshore"} <= set(passage_names())
    off = load_passage("offshore")
    assert 280.0 < _nm(off) < 320.0
    # the straight line (26 NM) crosses Cap Sizun; the way round Pointe du Raz is about 50 NM
    assert 20.0 < _nm(load_passage("coastal")) < 35.0
    with pytest.raises(PassageError, match="no passage 'atlantis'"):
        load_passage("atlantis")


def test_the_routers_speed_factor_comes_from_the_passage(tmp_path) -> None:
    import yaml

    d = yaml.safe_load(load_passage("offshore").source.read_text())
    d["router"].update(speed_factor=[0.9, 0.8], speed_factor_twa_deg=[60.0, 150.0])
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump(d))
    opts = passage_config(load_passage(str(f))).options
    assert opts.speed_factor == (0.9, 0.8) and opts.speed_factor_twa_deg == (60.0, 150.0)
    d["router"].update(speed_factor=[0.9, 0.8], speed_factor_twa_deg=[60.0])
    f.write_text(yaml.safe_dump(d))
    with pytest.raises(PassageError, match="router: speed_factor_twa_deg needs one angle"):
        passage_config(load_passage(str(f)))


def _nm(p) -> float:
    from avalon_common.core.geodesy import gc_distance_m

    return float(gc_distance_m(*p.start_latlon, p.destination.lat_deg, p.destination.lon_deg)) / 1852.0


def test_the_forecast_is_a_grib_the_simulator_reads(coastal_grib) -> None:
    p, grib = coastal_grib
    fld = read_grib([grib])
    assert fld.t_start_s == p.start_time_s and fld.t_end_s == p.start_time_s + 3600.0 * p.weather["hours"]
    truth = passage_field(p)
    s, d = speed_dir_from(*fld.wind(48.0, -4.6, p.start_time_s + 5400.0))
    s0, d0 = speed_dir_from(*truth.wind(48.0, -4.6, p.start_time_s + 5400.0))
    assert float(s) == pytest.approx(float(s0), abs=0.01) and float(d) == pytest.approx(float(d0), abs=0.002)
    sc = load_scenario(passage_scenario(p, grib))
    assert (
        sc.environment.wind_field is not None and sc.sim.control_period_s == PASSAGE_SIM["control_period_s"]
    )
    assert len(sc.route.waypoints) == 1  # the destination: what the direct run sails to
    assert sc.route.waypoints[0].lat == pytest.approx(p.destination.lat_deg, abs=1e-9)


def _reach(passage_config: bool) -> float:
    """Time (s) to a mark 600 m ahead on a reach, default or passage sim configuration."""
    d = ev.base_scenario()
    d["route"] = {"name": "reach", "radius_m": 15.0, "waypoints": [{"name": "M1", "x_m": 0.0, "y_m": 600.0}]}
    d["start"] = {**d["start"], "heading_deg": 90.0}
    if passage_config:
        d["sim"] = {**d["sim"], **PASSAGE_SIM}
        d["sensors"] = {k: {"rate_hz": v} for k, v in PASSAGE_RATES_HZ.items()}
    res = ev.run(d, duration_s=400.0)
    assert res.completed
    return res.t_complete


def test_the_passage_sim_configuration_barely_changes_a_reach() -> None:
    """Physics at 20 Hz and control at 5 Hz (instead of 50 / 10 Hz): the same reach within 3 %."""
    base, fast = _reach(False), _reach(True)
    assert fast == pytest.approx(base, rel=0.03)


def test_the_coastal_passage_starts_on_the_routers_track_off_land(coastal_grib) -> None:
    """Eight minutes of the coastal passage with the router: one plan that keeps its
    clearance from land, the skipper sails its marks, and the boat stays near its track."""
    p, grib = coastal_grib
    res = sail_passage(p, "routed", duration_s=START_S, grib=grib)
    assert len(res.plans) == 1 and res.plans[0].reason == "first plan"
    route = res.plans[0].route
    assert 45.0 < route.distance_m / 1852.0 < 55.0 and route.eta_s > 6 * 3600.0  # round the headland
    lons = [w.lon_deg for w in route.waypoints]
    assert min(lons) < -4.7  # out west past Pointe du Raz (4.73 W) before turning south-east
    assert res.plan_legs_near_land == 0 and res.track_on_land == 0
    assert res.min_land_distance_m > 1000.0
    rp = Replanner()
    rp.planned(route, p.start_time_s, "first plan")
    xt = np.array([rp.locate(la, lo)[0] for la, lo in zip(res.track_lat, res.track_lon, strict=True)])
    assert float(np.max(xt)) < 300.0, xt
    assert res.distance_sailed_m > 0.5 * START_S * 2.0 and not math.isnan(res.eta_departure_s)
