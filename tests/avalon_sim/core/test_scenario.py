"""Scenario loading: shipped files, unit conversion, one-line errors naming the key."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from avalon_sim.core.errors import ScenarioError
from avalon_sim.core.scenario import config_path, load_scenario
from avalon_sim.core.traffic import KNOT


def test_shipped_default_scenario_is_the_main_mission() -> None:
    sc = load_scenario(config_path("default"))
    assert len(sc.route.waypoints) == 4
    assert sc.environment.wind.speed == pytest.approx(12.0 * KNOT)
    assert sc.environment.wind.gusts.speed_std > 0 and sc.environment.wind.shifts
    assert sc.environment.current.speed > 0 and sc.environment.waves.period > 0
    assert len(sc.traffic.ships) == 2
    assert [f.kind for f in sc.faults] == ["freeze"] and sc.faults[0].target == "gps"
    assert sc.sim.physics_dt_s == 0.02 and sc.sim.steps_per_control == 5
    # the route has an upwind leg: some leg's bearing is within 45 deg of the wind direction
    wps = [(sc.start.x, sc.start.y)] + [(w.x, w.y) for w in sc.route.waypoints]
    bearings = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(wps, wps[1:], strict=False)]
    wind_from = sc.environment.wind.dir
    assert min(abs(math.remainder(b - wind_from, 2 * math.pi)) for b in bearings) < math.radians(45)


def test_shipped_short_scenario_loads() -> None:
    sc = load_scenario(config_path("short"))
    assert sc.sim.duration_s <= 120 and sc.traffic.ships


def test_units_are_converted(scenario_dict) -> None:
    d = scenario_dict(
        environment={
            "wind": {"speed_mps": 7.0, "from_deg": 90.0, "gusts": {"dir_std_deg": 10.0}},
            "current": {"speed_kn": 1.0, "towards_deg": 180.0},
        },
        start={"lat_deg": 46.5, "lon_deg": -4.0, "heading_deg": 450.0, "speed_kn": 4.0},
    )
    sc = load_scenario(d)
    assert sc.environment.wind.speed == 7.0
    assert sc.environment.wind.dir == pytest.approx(math.pi / 2)
    assert sc.environment.wind.gusts.dir_std == pytest.approx(math.radians(10))
    assert sc.environment.current.speed == pytest.approx(0.514444, rel=1e-5)
    assert sc.start.heading == pytest.approx(math.pi / 2) and sc.start.speed == pytest.approx(4 * KNOT)
    assert (sc.start.x, sc.start.y) == pytest.approx((0.0, 0.0), abs=1e-6)
    wp = sc.route.waypoints[0]
    assert sc.frame.to_ned(wp.lat, wp.lon) == pytest.approx((300.0, 0.0), abs=1e-6)
    assert sc.route.waypoints[0].radius_m == 10.0


def _err(d: Any) -> str:
    with pytest.raises(ScenarioError) as e:
        load_scenario(d)
    msg = str(e.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize(
    "mutate,key,problem",
    [
        (lambda d: d.update(wnd=1), "wnd", "unknown key"),
        (lambda d: d["environment"]["wind"].update(speeed_kn=3), "environment.wind.speeed_kn", "unknown key"),
        (
            lambda d: d["environment"]["wind"].update(speed_kn="fast"),
            "environment.wind.speed_kn",
            "expected a number",
        ),
        (
            lambda d: d["environment"]["wind"].update(speed_kn=True),
            "environment.wind.speed_kn",
            "expected a number",
        ),
        (lambda d: d["environment"]["wind"].update(speed_mps=3.0), "environment.wind.speed_kn", "not both"),
        (lambda d: d["environment"].update(wind=[1, 2]), "environment.wind", "expected a mapping"),
        (lambda d: d["environment"]["wind"].update(speed_kn=-1.0), "environment.wind.speed_kn", ">= 0"),
        (lambda d: d.pop("route"), "route", "missing required key"),
        (lambda d: d.pop("origin"), "origin", "missing required key"),
        (lambda d: d["origin"].pop("lon_deg"), "origin.lon_deg", "missing required key"),
        (lambda d: d["origin"].update(lat_deg=95.0), "origin.lat_deg", "<= 90"),
        (lambda d: d["route"].update(waypoints=[]), "route.waypoints", "at least one"),
        (lambda d: d["route"]["waypoints"][0].pop("y_m"), "route.waypoints[0].y_m", "missing required key"),
        (lambda d: d["sim"].update(integrator="euler"), "sim.integrator", "thesis, rk4"),
        (lambda d: d["sim"].update(control_period_s=0.05), "sim.control_period_s", "whole multiple"),
        (lambda d: d["sim"].update(physics_dt_s=0.1), "sim.physics_dt_s", "(0, 0.05]"),
        (lambda d: d["sim"].update(seed=1.5), "sim.seed", "expected an integer"),
        (lambda d: d.update(sensors={"imu": {"rate_hz": 0}}), "sensors.imu.rate_hz", "> 0"),
        (lambda d: d.update(sensors={"gyro": {}}), "sensors.gyro", "unknown key"),
        (lambda d: d.update(sensors={"imu": {"rate_hz": 20.0}}), "sensors.imu.rate_hz", "lockstep grid"),
        (
            lambda d: d.update(sensors={"imu": {"rate_hz": 10.0, "phase_s": 0.03}}),
            "sensors.imu.phase_s",
            "whole multiple",
        ),
        (lambda d: d.update(servos={"rudder": {"rate_deg": 3}}), "servos.rudder.rate_deg", "unknown key"),
        (lambda d: d.update(boat={"overrides": {"mass": 3}}), "boat.overrides.mass", "unknown"),
        (lambda d: d.update(boat={"overrides": {"mass_kg": -3}}), "boat.overrides.mass_kg", "> 0"),
        (lambda d: d.update(boat={"params_file": "nope.yaml"}), "boat.params_file", "no such file"),
        (
            lambda d: d.update(traffic={"ships": [{"mmsi": 1, "course_deg": 0, "speed_kn": 1}]}),
            "traffic.ships[0].start",
            "missing required key",
        ),
        (
            lambda d: d.update(
                traffic={
                    "ships": [
                        {
                            "mmsi": 1,
                            "course_deg": 0,
                            "speed_kn": 1,
                            "class": "C",
                            "start": {"x_m": 0, "y_m": 0},
                        }
                    ]
                }
            ),
            "traffic.ships[0].class",
            "must be one of A, B",
        ),
        (
            lambda d: d.update(
                traffic={
                    "ships": [{"mmsi": 7, "course_deg": 0, "speed_kn": 1, "start": {"x_m": 0, "y_m": 0}}] * 2
                }
            ),
            "traffic.ships[1].mmsi",
            "duplicate",
        ),
        (
            lambda d: d.update(faults=[{"kind": "freeze", "start_s": 1}]),
            "faults[0].target",
            "missing required key",
        ),
        (
            lambda d: d.update(faults=[{"kind": "freeze", "target": "radar", "start_s": 1}]),
            "faults[0].target",
            "radar",
        ),
        (
            lambda d: d.update(faults=[{"kind": "melt", "target": "gps", "start_s": 1}]),
            "faults[0].kind",
            "melt",
        ),
        (
            lambda d: d.update(faults=[{"kind": "freeze", "target": "gps", "start_s": 1, "duration_s": 0}]),
            "faults[0].duration_s",
            "> 0",
        ),
        (
            lambda d: d.update(
                faults=[{"kind": "freeze", "target": "gps", "start_s": 1, "params": {"x": 1}}]
            ),
            "faults[0].params.x",
            "unknown key",
        ),
    ],
)
def test_errors_are_one_line_and_name_the_key(scenario_dict, mutate, key: str, problem: str) -> None:
    d = scenario_dict()
    mutate(d)
    msg = _err(d)
    assert f"{key}:" in msg and problem in msg, msg


def test_yaml_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("origin: {lat_deg: 1\n  route: [\n")
    msg = _err(bad)
    assert "bad.yaml" in msg and "invalid YAML" in msg
    assert "cannot read" in _err(tmp_path / "missing.yaml")
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    assert "expected a mapping" in _err(top)


def test_file_errors_name_the_file_and_key(tmp_path: Path) -> None:
    p = tmp_path / "mission.yaml"
    p.write_text(
        "origin: {lat_deg: 46.5, lon_deg: -4.0}\nroute: {waypoints: [{x_m: 1, y_m: 2}]}\n"
        "environment: {wind: {speed_kn: twelve}}\n"
    )
    msg = _err(p)
    assert msg.startswith(str(p)) and "environment.wind.speed_kn: expected a number" in msg


def test_boat_params_file_relative_to_the_scenario(tmp_path: Path) -> None:
    (tmp_path / "boat.yaml").write_text("mass_kg: 350.0\n")
    p = tmp_path / "s.yaml"
    p.write_text(
        "origin: {lat_deg: 46.5, lon_deg: -4.0}\nroute: {waypoints: [{x_m: 1, y_m: 2}]}\n"
        "boat: {params_file: boat.yaml, overrides: {sail_area_m2: 6.0}}\n"
    )
    sc = load_scenario(p)
    assert sc.boat.mass_kg == 350.0 and sc.boat.sail_area_m2 == 6.0


def test_with_sim_validates(scenario_dict) -> None:
    sc = load_scenario(scenario_dict())
    assert sc.with_sim(control_period_s=0.2).sim.steps_per_control == 10
    with pytest.raises(ScenarioError, match="sim.control_period_s"):
        sc.with_sim(control_period_s=0.03)


def test_route_converts_to_the_shared_route_spec(scenario_dict) -> None:
    sc = load_scenario(scenario_dict())
    spec = sc.route.to_spec((sc.origin_lat, sc.origin_lon))
    assert spec.waypoints[0].latitude == sc.route.waypoints[0].lat
    assert spec.waypoints[0].radius_m == 10.0


def test_missing_shipped_scenario() -> None:
    with pytest.raises(ScenarioError, match="no shipped scenario"):
        config_path("does-not-exist")
