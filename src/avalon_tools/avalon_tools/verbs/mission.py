"""`avalon mission load FILE`: send a mission route to the skipper.

The file is parsed by the skipper's own loader (avalon_nav.core.mission), converted with
avalon_common.ros.conversions.route_to_msg and published on ``mission/route`` with the
LATCHED QoS. We wait until the skipper's subscription acknowledged it, then for its
``mission/status`` naming the new mission (it reports a rejection in ``message``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="mission_verb", metavar="VERB", required=True)
    p = sub.add_parser(
        "load",
        help="send a mission file to the skipper",
        description="send a mission YAML (waypoints with lat/lon/radius_m/name) to the skipper",
    )
    p.add_argument("file", type=Path, help="mission YAML")
    p.add_argument("--namespace", default="", help="namespace of the boat's nodes (default: root)")
    p.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="wait S s for the skipper to take the route (default 10)",
    )


def route_from_file(path: Path) -> Any:
    """Mission file -> avalon_common RouteSpec (CliError with the loader's one-line message)."""
    from avalon_common.core.route import RouteSpec, WaypointSpec
    from avalon_nav.core.mission import MissionError, load_mission

    try:
        mission = load_mission(path)
    except MissionError as exc:
        raise CliError(str(exc)) from None
    last = len(mission.waypoints) - 1
    wps = tuple(
        WaypointSpec(
            latitude=w.lat, longitude=w.lon, radius_m=w.radius_m, name=w.name, hold=mission.hold and i == last
        )
        for i, w in enumerate(mission.waypoints)
    )
    return RouteSpec(
        waypoints=wps, name=mission.name or path.stem, loop=mission.loop, hold_at_end=mission.hold
    )


def main(args: argparse.Namespace) -> int:
    route = route_from_file(args.file)
    from rclpy.duration import Duration

    from avalon_common.ros.conversions import route_to_msg
    from avalon_common.ros.qos import LATCHED
    from avalon_msgs.msg import MissionStatus, Route

    from ..nodes.rosio import cli_node

    ns = "/" + args.namespace.strip("/") if args.namespace.strip("/") else ""
    route_topic, status_topic = f"{ns}/mission/route", f"{ns}/mission/status"
    with cli_node("_avalon_mission_load") as (node, ex):
        statuses: list[Any] = []
        node.create_subscription(MissionStatus, status_topic, statuses.append, LATCHED)
        pub = node.create_publisher(Route, route_topic, LATCHED)
        deadline = time.monotonic() + args.timeout
        while pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise CliError(
                    f"no subscriber on {route_topic} within {args.timeout:g} s (is the skipper running?)"
                )
            ex.spin_once(timeout_sec=0.05)
        msg = route_to_msg(route, node.get_clock().now().to_msg())
        statuses.clear()
        pub.publish(msg)
        if not pub.wait_for_all_acked(Duration(seconds=max(0.1, deadline - time.monotonic()))):
            raise CliError(
                f"the skipper did not acknowledge the route on {route_topic} within {args.timeout:g} s"
            )
        print(f"sent route '{route.name}' with {len(route.waypoints)} waypoints to {route_topic}", flush=True)
        while time.monotonic() < deadline:
            for st in statuses:
                if st.message and st.mission_name != route.name:
                    raise CliError(f"the skipper rejected route '{route.name}': {st.message}")
                if st.mission_name == route.name:
                    print(
                        f"skipper: mission '{st.mission_name}', waypoint {st.waypoint_index + 1}/"
                        f"{st.waypoint_count} '{st.waypoint_name}'",
                        flush=True,
                    )
                    return 0
            statuses.clear()
            ex.spin_once(timeout_sec=0.05)
        print(
            f"warning: no {status_topic} for '{route.name}' within {args.timeout:g} s "
            "(the route was delivered)",
            flush=True,
        )
    return 0
