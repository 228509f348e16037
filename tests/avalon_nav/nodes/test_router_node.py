"""router node: a forecast loaded through router/load_forecast, a fix and a destination in;
the skipper's route on mission/route and the plan on router/status out (installed executable)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from sensor_msgs.msg import NavSatFix

from avalon_common.core.weather import UniformField, write_grib
from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import LATCHED, SENSOR
from avalon_msgs.msg import Route, RouterStatus
from avalon_msgs.srv import LoadForecast
from rosutil import ros_node, spin_until

T0 = 1_717_221_600.0  # 2024-06-01 06:00 UTC
START = (45.0, -30.0)
DEST = (45.0, -29.7)


@pytest.fixture(scope="module")
def grib(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("router") / "north.grib2"
    lat, lon = np.arange(44.0, 46.01, 0.25), np.arange(-31.0, -28.99, 0.25)
    # the node's clock is wall time: a forecast round "now" (7 m/s from the north)
    t0 = 3600.0 * math.floor(time.time() / 3600.0) - 3600.0
    write_grib(path, UniformField.from_speed_dir(7.0, 0.0), lat, lon, t0 + 3600.0 * np.arange(30))
    return path


def test_router_node_loads_a_forecast_and_publishes_the_route(procs, tmp_path: Path, grib: Path):
    procs.run_node(
        "avalon_nav",
        "router",
        "-p",
        f"destination_latitude:={DEST[0]}",
        "-p",
        f"destination_longitude:={DEST[1]}",
        "-p",
        "destination_name:=finish",
        "-p",
        "step_s:=900.0",
        "-p",
        "check_period_s:=0.5",
        log=tmp_path / "router.log",
    )
    with ros_node("t_router") as (node, ex):
        routes: list[Route] = []
        sts: list[RouterStatus] = []
        node.create_subscription(Route, "mission/route", routes.append, LATCHED)
        node.create_subscription(RouterStatus, "router/status", sts.append, LATCHED)
        fpub = node.create_publisher(NavSatFix, "gps/fix", SENSOR)
        cli = node.create_client(LoadForecast, "router/load_forecast")
        log = lambda: (tmp_path / "router.log").read_text()  # noqa: E731
        assert spin_until(ex, lambda: cli.service_is_ready() and bool(sts), 30.0), log()
        assert sts[-1].state == RouterStatus.STATE_IDLE and sts[-1].destination_name == "finish"
        # a file that is not there: refused with one line, nothing planned
        fut = cli.call_async(LoadForecast.Request(files=[str(tmp_path / "none.grib2")]))
        assert spin_until(ex, fut.done, 20.0), log()
        assert not fut.result().success and "no such GRIB file" in fut.result().message
        fut = cli.call_async(LoadForecast.Request(files=[str(grib)]))
        assert spin_until(ex, fut.done, 120.0), log()  # cfgrib and xarray load on first use
        assert fut.result().success, fut.result().message

        def planned() -> bool:
            fpub.publish(conv.latlon_to_navsatfix(*START, node.get_clock().now().to_msg()))
            return bool(routes)

        assert spin_until(ex, planned, 60.0), log()
        r = routes[-1]
        marks = [(w.latitude, w.longitude) for w in r.waypoints]
        assert marks[-1] == pytest.approx(DEST) and r.waypoints[-1].name == "finish"
        assert len(marks) >= 2 and all(abs(la - 45.0) < 0.05 for la, _ in marks)  # a beam reach east
        assert r.origin_latitude == pytest.approx(marks[0][0])
        assert spin_until(ex, lambda: sts[-1].replans >= 1, 10.0), log()
        st = sts[-1]
        assert st.state == RouterStatus.STATE_ROUTING and st.last_replan_reason in (
            "first plan",
            "new forecast",
        )
        assert st.waypoint_count == len(marks) + 1  # the route's points: the boat's own position too
        assert st.cross_track < 10.0 and 20_000.0 < st.distance_remaining < 25_000.0
        assert st.eta > T0 and math.isfinite(st.next_replan)


def test_router_node_plans_with_a_polar_file_and_refuses_a_bad_one(tmp_path: Path) -> None:
    """In process: ``polar_file`` replaces the model's polar, ``speed_factor`` scales it, a bad
    file stops the node with the reader's one-line reason."""
    import rclpy
    from rclpy.parameter import Parameter

    from avalon_common.core.polar import KNOT_MPS
    from avalon_nav.nodes.router import RouterNode

    good, bad = tmp_path / "measured.csv", tmp_path / "bad.csv"
    good.write_text("TWA\\TWS;10;20\n0;0;0\n90;4;6\n180;3;5\n")
    bad.write_text("TWA\\TWS;10;20\n0;0;0\n90;4\n")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        over = [Parameter("polar_file", value=str(good)), Parameter("speed_factor", value=[0.5])]
        node = RouterNode(context=ctx, parameter_overrides=over)
        try:
            router = node.router
            # the router core plans with the file's polar scaled by the factor
            from avalon_nav.core.routing import Router

            r = Router(router.polar, UniformField.from_speed_dir(7.0, 0.0), None, router.config.options)
            assert r.polar.speed(math.pi / 2, 10 * KNOT_MPS) == pytest.approx(0.5 * 4 * KNOT_MPS)
        finally:
            node.destroy_node()
        with pytest.raises(ValueError, match=r"bad\.csv line 3: 2 cells"):
            RouterNode(context=ctx, parameter_overrides=[Parameter("polar_file", value=str(bad))])
    finally:
        rclpy.try_shutdown(context=ctx)
