"""The ROS graph sails the start of the coastal passage: `avalon sim --passage coastal`
(lockstep, the router in the profile) publishes the router's route on mission/route, the
skipper sails it, and the boat stays on its track and off land."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from avalon_nav.core.landmask import LandMask
from avalon_nav.core.replan import Replanner
from avalon_nav.core.routing import Route, Waypoint, land_box
from avalon_tools.core.passage import load_passage
from rosutil import run_avalon

pytestmark = pytest.mark.heavy

SIM_S = 150.0


def _read(bag: Path) -> tuple[list[Any], np.ndarray]:
    """(mission/route messages, sim/truth rows of t, lat, lon) of a bag."""
    from rosbags.highlevel import AnyReader

    from avalon_common.core.typestore import TypeRegistry, deserialize_lenient

    routes: list[Any] = []
    rows: list[tuple[float, float, float]] = []
    with AnyReader([bag], default_typestore=TypeRegistry().jazzy) as reader:
        conns = [c for c in reader.connections if c.topic.endswith(("mission/route", "sim/truth"))]
        for conn, _ts, data in reader.messages(connections=conns):
            m: Any = deserialize_lenient(reader.typestore, data, conn.msgtype)
            if conn.topic.endswith("mission/route"):
                routes.append(m)
            else:
                rows.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.latitude, m.longitude))
    return routes, np.array(sorted(rows))


def test_the_graph_sails_the_routers_route_round_the_headland(tmp_path: Path) -> None:
    out = run_avalon(
        ["sim", "--passage", "coastal", "--duration", str(SIM_S), "--run-dir", str(tmp_path / "run")]
    )
    assert "lockstep timeouts 0" in out, out[-3000:]
    routes, truth = _read(tmp_path / "run" / "bag")
    passage = load_passage("coastal")
    assert routes, out[-3000:]  # the router published (the simulator's own route is off)
    r = routes[0]
    marks = [(w.latitude, w.longitude) for w in r.waypoints]
    assert len(marks) >= 10 and r.waypoints[-1].name == passage.destination.name
    assert min(lon for _, lon in marks) < -4.7  # round Pointe du Raz, not across the land
    # the boat sails that route: near its track from the start mark on, off land all the way
    plan = Route(
        (Waypoint(*passage.start_latlon, 0.0), *(Waypoint(la, lo, 0.0) for la, lo in marks)),
        0.0,
        0.0,
        900.0,
        (),
    )
    rp = Replanner()
    rp.planned(plan, 0.0, "first plan")
    xt = np.array([rp.locate(la, lo)[0] for _, la, lo in truth[::10]])
    assert truth[-1, 0] >= SIM_S - 1.0 and float(np.max(xt)) < 300.0, xt
    start = np.array(passage.start_latlon)
    moved = float(np.hypot(*((truth[-1, 1:] - start) * [111_000.0, 74_000.0])))
    assert moved > 100.0  # under way along it
    land = LandMask.for_box(
        *land_box(passage.start_latlon, (passage.destination.lat_deg, passage.destination.lon_deg))
    )
    assert not np.any(land.is_land(truth[:, 1], truth[:, 2]))
    assert float(np.min(land.distance(truth[:, 1], truth[:, 2]))) > 1000.0
