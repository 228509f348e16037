"""Mission file parsing and validation."""

from __future__ import annotations

import math

import pytest

from avalon_nav.core.mission import (
    DEFAULT_RADIUS_M,
    LocalRoute,
    LocalWaypoint,
    MissionError,
    load_mission,
    parse_mission,
)

GOOD = """
name: lake test
loop: false
default_radius_m: 15
hold: {radius_m: 25}
waypoints:
  - {name: A, lat: 47.0010, lon: 8.0000, radius_m: 8}
  - {lat: 47.0010, lon: 8.0020}
"""


def write(tmp_path, text: str):
    p = tmp_path / "mission.yaml"
    p.write_text(text)
    return p


def error_of(tmp_path, text: str) -> str:
    with pytest.raises(MissionError) as exc:
        load_mission(write(tmp_path, text))
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_good_file_parses_with_defaults(tmp_path, frame):
    m = load_mission(write(tmp_path, GOOD))
    assert m.name == "lake test" and not m.loop and m.hold
    assert [w.name for w in m.waypoints] == ["A", "wp1"]
    assert m.waypoints[0].radius_m == 8.0
    assert m.waypoints[1].radius_m == 15.0  # default_radius_m
    assert m.hold_radius_m == 25.0
    route = m.to_local(frame)
    assert route.waypoints[0].x == pytest.approx(0.001 * 111_320.0, rel=1e-9)
    assert route.waypoints[0].y == pytest.approx(0.0, abs=1e-6)
    assert route.waypoints[1].y == pytest.approx(0.002 * 111_320.0 * math.cos(math.radians(47.0)), rel=1e-9)
    assert route.hold_radius_m == 25.0


def test_defaults_without_optional_keys():
    m = parse_mission({"waypoints": [{"lat": 1.0, "lon": 2.0}]})
    assert m.waypoints[0].radius_m == DEFAULT_RADIUS_M
    assert m.hold and not m.loop and math.isnan(m.hold_radius_m)


@pytest.mark.parametrize(
    "wp, needle",
    [
        ("{lon: 8.0}", "missing lat"),
        ("{lat: 47.0}", "missing lon"),
        ("{lat: abc, lon: 8.0}", "lat must be a number"),
        ("{lat: .nan, lon: 8.0}", "lat must be finite"),
        ("{lat: true, lon: 8.0}", "lat must be a number"),
        ("{lat: 95.0, lon: 8.0}", "outside [-90, 90]"),
        ("{lat: 47.0, lon: 181.0}", "outside [-180, 180]"),
        ("{lat: 47.0, lon: 8.0, radius_m: 0}", "radius_m must be > 0"),
        ("{lat: 47.0, lon: 8.0, radius_m: -5}", "radius_m must be > 0"),
        ("{lat: 47.0, lon: 8.0, radius: 5}", "unknown key 'radius'"),
        ("[47.0, 8.0]", "expected a mapping"),
    ],
)
def test_bad_waypoints_name_the_problem(tmp_path, wp, needle):
    msg = error_of(tmp_path, f"waypoints:\n  - {{lat: 47.0, lon: 8.0}}\n  - {wp}\n")
    assert needle in msg
    assert "waypoint 1" in msg  # names which waypoint


@pytest.mark.parametrize(
    "text, needle",
    [
        ("waypoints: []\n", "empty route"),
        ("name: x\n", "empty route"),
        ("", "empty"),
        ("waypoints:\n", "empty route"),
        ("lopp: true\nwaypoints: [{lat: 1, lon: 2}]\n", "unknown key 'lopp'"),
        ("loop: 3\nwaypoints: [{lat: 1, lon: 2}]\n", "loop must be true or false"),
        ("default_radius_m: 0\nwaypoints: [{lat: 1, lon: 2}]\n", "default_radius_m must be > 0"),
        ("hold: {radius_m: -1}\nwaypoints: [{lat: 1, lon: 2}]\n", "hold.radius_m must be > 0"),
        ("hold: {r: 1}\nwaypoints: [{lat: 1, lon: 2}]\n", "unknown key 'r' in hold"),
        ("waypoints: {lat: 1, lon: 2}\n", "waypoints must be a list"),
        ("waypoints: [{lat: 1, lon: 2}\n", "YAML syntax error"),
        ("- 1\n- 2\n", "expected a mapping at the top level"),
    ],
)
def test_bad_files_name_the_problem(tmp_path, text, needle):
    assert needle in error_of(tmp_path, text)


def test_missing_file_is_a_mission_error(tmp_path):
    with pytest.raises(MissionError, match="cannot read"):
        load_mission(tmp_path / "nope.yaml")


def test_local_route_validates_itself():
    with pytest.raises(MissionError, match="no waypoints"):
        LocalRoute(())
    with pytest.raises(MissionError, match="radius_m must be > 0"):
        LocalRoute((LocalWaypoint(0.0, 0.0, 0.0, "a"),))
    with pytest.raises(MissionError, match="not finite"):
        LocalRoute((LocalWaypoint(math.nan, 0.0, 5.0, "a"),))
