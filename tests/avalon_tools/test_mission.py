"""`avalon mission load FILE`: the skipper's loader parses it, a latched Route goes out."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from avalon_common.core.geodesy import LocalFrame
from avalon_common.ros.qos import LATCHED
from avalon_tools.core.errors import CliError
from avalon_tools.verbs.mission import route_from_file
from rosutil import Processes, ros_node, spin_until

CLI = [sys.executable, "-m", "avalon_tools.cli"]
MISSION = """\
name: harbour-loop
default_radius_m: 12
hold: true
waypoints:
  - {name: A, lat: 47.3700, lon: 8.5400, radius_m: 10}
  - {name: B, lat: 47.3730, lon: 8.5450}
  - {lat: 47.3710, lon: 8.5480, radius_m: 20}
"""


def test_route_from_file(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text(MISSION)
    r = route_from_file(f)
    assert r.name == "harbour-loop" and r.hold_at_end and not r.loop
    assert [w.name for w in r.waypoints] == ["A", "B", "wp2"]
    assert [w.radius_m for w in r.waypoints] == [10.0, 12.0, 20.0]
    assert [w.hold for w in r.waypoints] == [False, False, True]
    bad = tmp_path / "bad.yaml"
    bad.write_text("waypoints:\n  - {lat: 95.0, lon: 8.5}\n")
    with pytest.raises(CliError, match="lat 95.0 outside"):
        route_from_file(bad)


def test_load_sends_latched_route_to_skipper(tmp_path: Path) -> None:
    from avalon_msgs.msg import MissionStatus, Route

    f = tmp_path / "m.yaml"
    f.write_text(MISSION)
    procs = Processes()
    routes: list[Route] = []
    try:
        with ros_node("fake_skipper") as (node, ex):
            status = node.create_publisher(MissionStatus, "mission/status", LATCHED)

            def on_route(msg: Route) -> None:  # what the skipper does: take it, report it
                routes.append(msg)
                status.publish(
                    MissionStatus(
                        state=MissionStatus.STATE_SAILING,
                        mission_name=msg.name,
                        waypoint_index=0,
                        waypoint_count=len(msg.waypoints),
                        waypoint_name=msg.waypoints[0].name,
                    )
                )

            node.create_subscription(Route, "mission/route", on_route, LATCHED)
            log = tmp_path / "load.log"
            p = procs.start([*CLI, "mission", "load", str(f), "--timeout", "30"], log=log)
            assert spin_until(ex, lambda: p.poll() is not None, 60.0), log.read_text()
    finally:
        procs.close()
    out = log.read_text()
    assert p.returncode == 0, out
    assert "sent route 'harbour-loop' with 3 waypoints" in out and "skipper: mission 'harbour-loop'" in out
    assert len(routes) == 1
    r = routes[0]
    assert [w.name for w in r.waypoints] == ["A", "B", "wp2"] and r.waypoints[2].hold and r.hold_at_end
    frame = LocalFrame(r.origin_latitude, r.origin_longitude)
    x, y = frame.to_ned(r.waypoints[1].latitude, r.waypoints[1].longitude)
    assert r.waypoints[1].x == pytest.approx(x) and r.waypoints[1].y == pytest.approx(y) and x > 300.0


def test_errors_are_one_line(tmp_path: Path) -> None:
    f = tmp_path / "m.yaml"
    f.write_text(MISSION)
    empty = tmp_path / "empty.yaml"
    empty.write_text("name: x\nwaypoints: []\n")
    for args, needle in (
        ((str(f), "--timeout", "1", "--namespace", "nobody_here"), "is the skipper running?"),
        ((str(empty),), "no waypoints"),
        ((str(tmp_path / "missing.yaml"),), "cannot read"),
    ):
        res = subprocess.run([*CLI, "mission", "load", *args], capture_output=True, text=True, timeout=60)
        assert res.returncode == 2, res
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], res.stderr
