"""Live dashboard in headless Chromium (Debian's /usr/bin/chromium driven by Playwright).

A dashboard process subscribes to topics we publish here; the page must render, show the
boat on the map canvas (pixels of the hull colour at the position the page reports), and
update its values when the published state changes.
"""

from __future__ import annotations

import io
import json
import math
import re
import sys
import urllib.request
from pathlib import Path

import pytest
from PIL import Image

from avalon_common.core.geodesy import LocalFrame
from avalon_common.ros.qos import LATCHED, SENSOR
from rosutil import Processes, ros_node, wait_until

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
HULL_RGB = (253, 126, 20)  # #fd7e14 in app.js
SEA_RGB = (234, 242, 248)  # #eaf2f8
ORIGIN = (47.30, 8.55)


def _get(url: str, timeout: float = 2.0) -> dict | None:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return json.loads(r.read())
    except OSError:
        return None


@pytest.fixture()
def dashboard(tmp_path: Path):
    procs = Processes()
    log = tmp_path / "dashboard.log"
    try:
        procs.start([sys.executable, "-m", "avalon_tools.nodes.dashboard", "--port", "0"], log=log)
        port: list[int] = []

        def started() -> bool:
            m = re.search(r"Dashboard on http://127\.0\.0\.1:(\d+)/", log.read_text() if log.exists() else "")
            if m:
                port.append(int(m.group(1)))
            return bool(m)

        assert wait_until(started, 30.0), log.read_text()
        yield f"http://127.0.0.1:{port[0]}"
    finally:
        procs.close()


class Stack:
    """Publishes a small scene: route, boat truth, actuators, an AIS ship, avoidance, health, mission,
    the weather router's status."""

    def __init__(self, node) -> None:
        from avalon_msgs.msg import (
            ActuatorState,
            AisReport,
            AvoidanceStatus,
            Contact,
            HealthStatus,
            MissionStatus,
            Route,
            RouterStatus,
            SensorHealth,
            SimTruth,
            Waypoint,
        )

        self.m = dict(
            RouterStatus=RouterStatus,
            ActuatorState=ActuatorState,
            AisReport=AisReport,
            AvoidanceStatus=AvoidanceStatus,
            Contact=Contact,
            HealthStatus=HealthStatus,
            MissionStatus=MissionStatus,
            Route=Route,
            SensorHealth=SensorHealth,
            SimTruth=SimTruth,
            Waypoint=Waypoint,
        )
        self.frame = LocalFrame(*ORIGIN)
        self.pubs = {
            "route": node.create_publisher(Route, "mission/route", LATCHED),
            "mission": node.create_publisher(MissionStatus, "mission/status", LATCHED),
            "truth": node.create_publisher(SimTruth, "sim/truth", SENSOR),
            "act": node.create_publisher(ActuatorState, "actuators/state", SENSOR),
            "ais": node.create_publisher(AisReport, "ais/report", SENSOR),
            "avoid": node.create_publisher(AvoidanceStatus, "avoidance/status", SENSOR),
            "health": node.create_publisher(HealthStatus, "health/status", SENSOR),
            "router": node.create_publisher(RouterStatus, "router/status", LATCHED),
        }

    def matched(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self.pubs.values())

    def publish(self, heading: float, sog: float, level: int, x: float = 40.0, y: float = 20.0) -> None:
        m = self.m
        route = m["Route"](name="harbour loop", origin_latitude=ORIGIN[0], origin_longitude=ORIGIN[1])
        for i, (wx, wy) in enumerate([(0.0, 0.0), (200.0, 120.0)]):
            lat, lon = self.frame.to_geodetic(wx, wy)
            route.waypoints.append(
                m["Waypoint"](name=f"M{i}", index=i, latitude=lat, longitude=lon, radius=15.0)
            )
        self.pubs["route"].publish(route)
        self.pubs["mission"].publish(
            m["MissionStatus"](
                state=1,
                mission_name="harbour loop",
                waypoint_index=1,
                waypoint_count=2,
                waypoint_name="M1",
                distance=180.0,
            )
        )
        lat, lon = self.frame.to_geodetic(x, y)
        self.pubs["truth"].publish(
            m["SimTruth"](
                latitude=lat,
                longitude=lon,
                x=x,
                y=y,
                heading=heading,
                sog=sog,
                u=sog,
                true_wind_speed=6.0,
                true_wind_direction=math.radians(20.0),
                apparent_wind_speed=7.0,
                apparent_wind_angle=math.radians(-30.0),
                current_speed=0.3,
                current_direction=math.radians(90.0),
                wave_height=0.8,
                wave_period=4.0,
                wave_direction=math.radians(200.0),
            )
        )
        self.pubs["act"].publish(m["ActuatorState"](rudder_left=0.1, rudder_right=0.1, sail=0.5))
        alat, alon = self.frame.to_geodetic(150.0, 160.0)
        self.pubs["ais"].publish(
            m["AisReport"](
                mmsi=244123000,
                msg_type=1,
                has_position=True,
                latitude=alat,
                longitude=alon,
                sog=4.0,
                cog=math.radians(250.0),
                name="NORDIC STAR",
            )
        )
        elat, elon = self.frame.to_geodetic(60.0, -10.0)
        av = m["AvoidanceStatus"](
            active=True,
            reason="crossing 244123000: give way",
            evasive_latitude=elat,
            evasive_longitude=elon,
            min_cpa=35.0,
        )
        av.contacts.append(
            m["Contact"](mmsi=244123000, name="NORDIC STAR", cpa=35.0, tcpa=42.0, distance=170.0, threat=3)
        )
        self.pubs["avoid"].publish(av)
        hs = m["HealthStatus"](level=level, last_event="wind sensor stale" if level else "")
        hs.sensors.append(m["SensorHealth"](name="wind", level=level))
        self.pubs["health"].publish(hs)
        self.pubs["router"].publish(
            m["RouterStatus"](
                state=1,
                destination_name="M1",
                eta=1_717_236_000.0,  # 2024-06-01 10:00 UTC
                distance_remaining=25_000.0,
                cross_track=120.0,
                last_replan_reason="first plan",
                replans=1,
                waypoint_count=5,
                forecast="gfs 0.25 deg",
            )
        )


def _publish_until(stack: Stack, ex, url: str, cond, timeout_s: float, **kw) -> dict:
    """Publish the scene and poll the API until ``cond(state)`` (each round spins briefly)."""
    got: dict = {}

    def check() -> bool:
        stack.publish(**kw)
        ex.spin_once(timeout_sec=0.05)
        s = _get(url + "/api/state")
        if s is not None and cond(s):
            got.update(s)
            return True
        return False

    assert wait_until(check, timeout_s, poll_s=0.2), f"dashboard never showed the published state: {got}"
    return got


def _hull_pixels(png: bytes, cx: float, cy: float, r: int = 9) -> int:
    img = Image.open(io.BytesIO(png)).convert("RGB")
    n = 0
    for dx in range(-r, r + 1):
        for dy in range(-r, r + 1):
            px = img.getpixel((int(cx) + dx, int(cy) + dy))
            if all(abs(a - b) < 40 for a, b in zip(px, HULL_RGB, strict=False)):
                n += 1
    return n


def test_page_shows_boat_and_live_values(dashboard: str, tmp_path: Path) -> None:
    from playwright.sync_api import sync_playwright

    with ros_node("dashboard_test_pub") as (node, ex):
        stack = Stack(node)
        assert wait_until(lambda: (ex.spin_once(timeout_sec=0.05), stack.matched())[1], 30.0), (
            "the dashboard never subscribed to every topic"
        )
        s = _publish_until(
            stack,
            ex,
            dashboard,
            lambda s: (
                s["boat"]["heading"] is not None
                and s["mission"]
                and s["health"]
                and s["contacts"]
                and s["waypoints"]
                and s["router"]
            ),
            30.0,
            heading=math.radians(45.0),
            sog=1.5,
            level=1,
        )
        assert s["boat"]["x"] == pytest.approx(40.0, abs=0.5) and s["boat"]["y"] == pytest.approx(
            20.0, abs=0.5
        )
        assert s["evasive"]["x"] == pytest.approx(60.0, abs=0.5)
        assert s["contacts"][0]["cpa"] == 35.0 and s["contacts"][0]["name"] == "NORDIC STAR"

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 820}, device_scale_factor=1)
                page.goto(dashboard + "/", timeout=20_000)
                page.wait_for_function(
                    "document.getElementById('map').dataset.boatX !== undefined", timeout=20_000
                )
                page.wait_for_function(
                    "document.getElementById('heading').textContent === '45°'", timeout=20_000
                )
                canvas = page.locator("#map")
                bx = float(canvas.get_attribute("data-boat-x"))
                by = float(canvas.get_attribute("data-boat-y"))
                shot = canvas.screenshot()
                assert _hull_pixels(shot, bx, by) > 40, "no boat hull drawn where the page says the boat is"
                img = Image.open(io.BytesIO(shot)).convert("RGB")
                corner = img.getpixel((5, img.height // 2))
                assert all(abs(a - b) < 10 for a, b in zip(corner, SEA_RGB, strict=False))
                assert page.text_content("#speed-sog").startswith("1.50 m/s")
                assert page.text_content("#health-badge") == "health: WARN"
                assert page.text_content("#mission-state") == "sailing"
                tw, cur = page.text_content("#true-wind"), page.text_content("#current")
                assert tw.startswith("6.00 m/s") and tw.endswith("from 20°")
                assert cur.startswith("0.30 m/s") and cur.endswith("to 90°")
                assert "0.8 m" in page.text_content("#waves")
                assert "NORDIC STAR" in page.text_content("#contacts") and "35 m" in page.text_content(
                    "#contacts"
                )
                assert page.text_content("#avoidance").startswith("ACTIVE")
                assert page.text_content("#router-state") == "routing"
                assert page.text_content("#router-eta") == "2024-06-01 10:00"
                assert page.text_content("#router-dtg") == "25.0 km / 120 m"
                assert page.text_content("#router-plans") == "1, 5 points (last: first plan)"
                page.screenshot(path=str(tmp_path / "dashboard.png"))

                # the simulation moves on: new heading, speed, health; the page follows live
                _publish_until(
                    stack,
                    ex,
                    dashboard,
                    lambda s: s["speed"]["sog"] == 2.5,
                    30.0,
                    heading=math.radians(120.0),
                    sog=2.5,
                    level=0,
                    x=60.0,
                    y=45.0,
                )
                page.wait_for_function(
                    "document.getElementById('heading').textContent === '120°'", timeout=20_000
                )
                assert page.text_content("#speed-sog").startswith("2.50 m/s")
                page.wait_for_function(
                    "document.getElementById('health-badge').textContent === 'health: OK'", timeout=20_000
                )
                bx2 = float(canvas.get_attribute("data-boat-x"))
                by2 = float(canvas.get_attribute("data-boat-y"))
                assert (bx2, by2) != (bx, by)
                assert _hull_pixels(canvas.screenshot(), bx2, by2) > 40
            finally:
                browser.close()


def test_remote_client_is_refused_without_token() -> None:
    """Served on all interfaces, a request from a non-loopback address gets 401 without the token."""
    import asyncio

    from aiohttp import web
    from aiohttp.test_utils import TestClient, TestServer

    from avalon_tools.core.dashboard_state import DashboardState
    from avalon_tools.nodes.dashboard import _is_loopback, build_app

    assert _is_loopback("127.0.0.1") and _is_loopback("::1") and not _is_loopback("192.168.1.20")

    async def run() -> tuple[int, int, int]:
        app = build_app(DashboardState(), token="s3cret")

        @web.middleware
        async def pretend_remote(request: web.Request, handler):  # the peer address a LAN client would have
            return await handler(request.clone(remote="192.168.1.20"))

        app.middlewares.insert(0, pretend_remote)
        async with TestClient(TestServer(app)) as client:
            a = (await client.get("/api/state")).status
            b = (await client.get("/api/state?token=wrong")).status
            c = (await client.get("/api/state?token=s3cret")).status
        return a, b, c

    assert asyncio.run(run()) == (401, 401, 200)


def test_state_shows_the_routers_route_and_status() -> None:
    """The router node's own messages (its core plan through its conversions) reach the page's
    state: the route's marks on the map in order, the router card's ETA, plans and reason."""
    from avalon_common.core.geodesy import LocalFrame as Frame
    from avalon_common.core.model import BoatParams
    from avalon_common.core.polar import load_polar
    from avalon_common.core.weather import UniformField
    from avalon_common.ros import conversions as conv
    from avalon_nav.core.passage import Destination, PassageConfig, PassageRouter
    from avalon_nav.core.routing import RouteOptions
    from avalon_nav.nodes.convert import mission_to_route_msg, router_status_to_msg
    from avalon_tools.core.dashboard_state import DashboardState
    from avalon_tools.core.echo import message_to_ordereddict

    t0, start = 1_717_221_600.0, (45.0, -30.0)
    router = PassageRouter(
        load_polar(BoatParams()), PassageConfig(options=RouteOptions(step_s=1800.0), land=False)
    )
    router.load_forecast(UniformField.from_speed_dir(7.0, 0.0))
    router.set_destination(Destination(45.0, -29.5, 300.0, "finish"))
    plan = router.update(t0, *start)
    assert plan is not None
    stamp = conv.to_stamp(0.0)
    state = DashboardState()
    state.update("mission/route", message_to_ordereddict(mission_to_route_msg(plan.mission, stamp)))
    st = router_status_to_msg(router, router.status(t0, *start), False, "uniform 7 m/s", stamp)
    state.update("/boat/router/status", message_to_ordereddict(st))
    s = state.snapshot()

    marks = plan.mission.waypoints
    assert [w["name"] for w in s["waypoints"]] == [w.name for w in marks] and marks[-1].name == "finish"
    frame = Frame(*s["origin"])
    for w, m in zip(s["waypoints"], marks, strict=True):
        x, y = frame.to_ned(m.lat, m.lon)
        assert (w["x"], w["y"]) == pytest.approx((x, y), abs=0.5)
    r = s["router"]
    assert r["state"] == "routing" and r["destination"] == "finish"
    assert r["eta"] == pytest.approx(t0 + plan.route.eta_s, abs=1.0)
    assert r["distance_remaining"] == pytest.approx(plan.route.distance_m, rel=0.02)
    assert r["last_replan_reason"] == "first plan" and r["replans"] == 1
    assert r["waypoint_count"] == len(plan.route.waypoints) and r["forecast"] == "uniform 7 m/s"
    json.dumps(s, allow_nan=False)  # what the server sends
