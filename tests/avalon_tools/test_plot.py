"""`avalon plot`: a course bag synthesised with rosbags' Writer -> an image with every panel."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer

from avalon_common.core.geodesy import LocalFrame
from avalon_common.core.typestore import TypeRegistry, class_type_name
from avalon_tools.core.bagdata import read_course
from avalon_tools.core.bagio import BagError
from avalon_tools.core.plotting import PANELS, PlotError, plot_course, plot_polar

ROOT = Path(__file__).resolve().parents[2]
ORIGIN = (47.30, 8.55)
T0_NS = 1_700_000_000 * 10**9


def _stamp(msg, t: float) -> None:
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int((t - int(t)) * 1e9)


def synth_course(path: Path, duration_s: float = 100.0, topics: set[str] | None = None) -> dict[str, int]:
    """A 10 Hz course bag: the boat beats north-east to a mark, an AIS ship crosses,
    the health monitor raises and clears a warning. Returns message counts per topic."""
    from sensor_msgs.msg import NavSatFix

    from avalon_msgs.msg import (
        ActuatorCommand,
        ActuatorState,
        AisReport,
        AvoidanceStatus,
        Contact,
        ControllerStatus,
        HeadingCommand,
        HealthStatus,
        Route,
        SimTruth,
        Waypoint,
    )

    reg = TypeRegistry()
    frame = LocalFrame(*ORIGIN)
    counts: dict[str, int] = {}
    want = topics
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns: dict[str, object] = {}

        def write(topic: str, msg, t: float) -> None:
            if want is not None and topic not in want:
                return
            if topic not in conns:
                d = reg.definition(class_type_name(type(msg)), cls=type(msg))
                conns[topic] = w.add_connection("/" + topic, d.msgtype, msgdef=d.msgdef, rihs01=d.rihs01)
            w.write(conns[topic], T0_NS + int(t * 1e9), serialize_message(msg))
            counts[topic] = counts.get(topic, 0) + 1

        mark_lat, mark_lon = frame.to_geodetic(300.0, 150.0)
        route = Route(name="synthetic", origin_latitude=ORIGIN[0], origin_longitude=ORIGIN[1])
        for i, (lat, lon, name) in enumerate([(*ORIGIN, "start"), (mark_lat, mark_lon, "mark")]):
            route.waypoints.append(Waypoint(name=name, index=i, latitude=lat, longitude=lon, radius=15.0))
        write("mission/route", route, 0.0)
        x = y = 0.0
        for k in range(int(duration_s * 10)):
            t = k * 0.1
            heading = math.radians(40.0 + (10.0 if (t // 30) % 2 else -10.0))
            speed = 1.6 + 0.2 * math.sin(t / 7.0)
            x += speed * math.cos(heading) * 0.1
            y += speed * math.sin(heading) * 0.1
            lat, lon = frame.to_geodetic(x, y)
            tr = SimTruth(
                step=k,
                x=x,
                y=y,
                latitude=lat,
                longitude=lon,
                heading=heading,
                u=speed,
                sog=speed,
                cog=heading,
                yaw_rate=0.01 * math.cos(t),
                rudder_left=0.05 * math.sin(t),
                rudder_right=0.05 * math.sin(t),
                sail=0.4,
                true_wind_speed=5.0,
                true_wind_direction=math.radians(10.0),
                apparent_wind_speed=6.0,
                apparent_wind_angle=math.radians(-35.0),
            )
            _stamp(tr, t)
            write("sim/truth", tr, t)
            if k % 10 == 0:
                fix = NavSatFix(latitude=lat, longitude=lon)
                _stamp(fix, t)
                write("gps/fix", fix, t)
                ais_lat, ais_lon = frame.to_geodetic(250.0 - 4.0 * t, 60.0 + 1.5 * t)
                rep = AisReport(
                    mmsi=244123000,
                    msg_type=1,
                    has_position=True,
                    latitude=ais_lat,
                    longitude=ais_lon,
                    sog=4.3,
                    cog=math.radians(160.0),
                    name="NORDIC STAR",
                )
                _stamp(rep, t)
                write("ais/report", rep, t)
                hs = HealthStatus(
                    level=1 if 40.0 <= t < 70.0 else 0,
                    last_event="wind sensor stale" if 40.0 <= t < 70.0 else "",
                )
                _stamp(hs, t)
                write("health/status", hs, t)
                wp = Waypoint(name="mark", index=1, latitude=mark_lat, longitude=mark_lon, radius=15.0)
                _stamp(wp, t)
                write("nav/waypoint", wp, t)
                av = AvoidanceStatus(active=50.0 <= t < 60.0, min_cpa=40.0)
                ev_lat, ev_lon = frame.to_geodetic(x + 30.0, y - 20.0)
                av.evasive_latitude, av.evasive_longitude = (
                    (ev_lat, ev_lon) if av.active else (math.nan, math.nan)
                )
                av.contacts.append(Contact(mmsi=244123000, cpa=40.0, tcpa=20.0))
                _stamp(av, t)
                write("avoidance/status", av, t)
            hc = HeadingCommand(heading=heading, true_wind_direction=math.radians(10.0), true_wind_speed=5.0)
            _stamp(hc, t)
            write("nav/heading_cmd", hc, t)
            cs = ControllerStatus(
                heading=heading,
                desired_heading=heading + 0.02,
                yaw_rate=0.01 * math.cos(t),
                desired_yaw_rate=0.012 * math.cos(t),
                rudder_left=0.05,
                rudder_right=0.05,
                sail=0.4,
            )
            _stamp(cs, t)
            write("control/status", cs, t)
            ac = ActuatorCommand(rudder_left=0.05 * math.sin(t), rudder_right=0.05 * math.sin(t), sail=0.4)
            _stamp(ac, t)
            write("control/actuators", ac, t)
            st = ActuatorState(
                rudder_left=0.05 * math.sin(t - 0.1), rudder_right=0.05 * math.sin(t - 0.1), sail=0.4
            )
            _stamp(st, t)
            write("actuators/state", st, t)
    return counts


class _Polar:
    """A small analytic polar (the real one is computed by avalon_common and cached)."""

    def speed(self, twa: float, tws: float) -> float:
        a = abs(twa)
        return 0.0 if a < math.radians(35) else 0.45 * tws * math.sin(a) ** 0.5

    def speeds_at(self, tws: float, twa: np.ndarray) -> np.ndarray:
        return np.array([self.speed(float(a), tws) for a in np.ravel(twa)])

    def best_upwind(self, tws: float) -> tuple[float, float]:
        return math.radians(45), 1.0

    def best_downwind(self, tws: float) -> tuple[float, float]:
        return math.radians(150), 1.0


def _is_image(path: Path) -> bool:
    head = path.read_bytes()[:8]
    return head == b"\x89PNG\r\n\x1a\n" or path.read_text(errors="ignore").lstrip().startswith("<?xml")


def test_course_plot_has_every_panel(tmp_path: Path) -> None:
    bag = tmp_path / "course"
    counts = synth_course(bag)
    data = read_course(bag)
    assert len(data.truth) == counts["sim/truth"]
    assert len(data.marks) == 2 and data.marks[1].name == "mark"
    # the mark is at 300 m north, 150 m east of the route origin
    assert data.marks[1].x == pytest.approx(300.0, abs=0.5) and data.marks[1].y == pytest.approx(
        150.0, abs=0.5
    )
    assert 244123000 in data.ais and data.ais_names[244123000] == "NORDIC STAR"
    assert len(data.cpas) == 1 and 0.0 < data.cpas[0].distance < 300.0
    assert [round(e.t) for e in data.health_events] == [40, 70]
    out = tmp_path / "course.png"
    report = plot_course(data, out, _Polar())
    assert report.panels == {p: True for p in PANELS}
    assert out.stat().st_size > 50_000 and _is_image(out)


def test_missing_topics_say_no_data(tmp_path: Path) -> None:
    bag = tmp_path / "partial"
    synth_course(bag, duration_s=20.0, topics={"sim/truth", "mission/route"})
    report = plot_course(read_course(bag), tmp_path / "p.png", None)
    assert report.panels["track"] and report.panels["speed"] and report.panels["heading"]
    assert report.panels["health"] is False
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_polar_diagram(tmp_path: Path) -> None:
    out = plot_polar(_Polar(), tmp_path / "polar.svg")
    assert _is_image(out.path)


def test_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="does not exist"):
        read_course(tmp_path / "nope")
    with pytest.raises(BagError, match="not a bag directory"):
        read_course(tmp_path)
    with pytest.raises(PlotError, match="must end in"):
        plot_course(read_course(_tiny(tmp_path)), tmp_path / "x.txt")


def _tiny(tmp_path: Path) -> Path:
    bag = tmp_path / "tiny"
    synth_course(bag, duration_s=2.0, topics={"control/status", "health/status"})
    return bag


def test_cli_plot_one_line_errors(tmp_path: Path) -> None:
    bag = _tiny(tmp_path)
    out = tmp_path / "cli.png"
    ok = subprocess.run(
        [sys.executable, "-m", "avalon_tools.cli", "plot", str(bag), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    assert out.exists() and "no data for" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "avalon_tools.cli", "plot", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2
    assert bad.stderr.strip().count("\n") == 0 and "does not exist" in bad.stderr
