"""The launcher process: supervises a profile's nodes and serves `launcher/restart_node`.

``launcher PROFILE [--duration S] [--run-dir DIR] [--record DIR] [--network localhost|subnet]``
(console script) and
``avalon launch`` take the same arguments (:func:`add_launch_arguments`) and run :func:`launch`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import signal
import sys
import threading
import time
from pathlib import Path

import rclpy
from rclpy.signals import SignalHandlerOptions

from avalon_common.ros.node import make_executor
from avalon_msgs.srv import RestartNode

from ..core.profile import (
    DISCOVERY_RANGES,
    Profile,
    ProfileError,
    default_run_dir,
    discovery_range,
    load_profile,
    profile_path,
    with_recorder,
)
from ..core.supervisor import Supervisor


def run_launcher(
    profile: Profile,
    run_dir: Path,
    duration_s: float | None = None,
    on_started=None,
    should_stop=None,
    extra_node=None,
    console=None,
) -> int:
    """Run until SIGINT/SIGTERM (or ``duration_s`` wall seconds, or ``should_stop(supervisor)``).

    ``extra_node(context)`` may build one more rclpy node (e.g. a progress monitor) that the
    launcher's executor spins alongside its own. ``console`` receives the prefixed node and
    launcher lines (default stdout). Returns 0 on a clean stop, 1 if a node gave up.
    """
    stop = threading.Event()

    def on_signal(signum: int, _frame) -> None:
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    sup = Supervisor(profile, run_dir, console=console)
    if profile.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(profile.domain_id)
    if profile.network is not None:  # the launcher's restart service is seen where its nodes are
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery_range(profile.network)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("launcher", context=ctx)
    executor = make_executor(context=ctx)
    executor.add_node(node)

    def restart_cb(req: RestartNode.Request, resp: RestartNode.Response) -> RestartNode.Response:
        name = req.node_name.lstrip("/").split("/")[-1]
        resp.success, resp.message, resp.restarts = sup.restart(name, req.reason)
        return resp

    node.create_service(RestartNode, "launcher/restart_node", restart_cb)
    extra = extra_node(ctx) if extra_node is not None else None
    if extra is not None:
        executor.add_node(extra)
    sup.say(f"profile {profile.path} with {len(profile.nodes)} node(s); logs in {run_dir}")
    sup.start_all()
    if on_started is not None:
        on_started(sup)
    t_end = None if duration_s is None else time.monotonic() + duration_s
    code = 0
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
            sup.poll()
            if t_end is not None and time.monotonic() >= t_end:
                sup.say(f"duration {duration_s:.1f} s reached")
                break
            if should_stop is not None and should_stop(sup):
                break
    finally:
        sup.say("stopping")
        sup.stop_all()
        executor.shutdown()
        if extra is not None:
            extra.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for s, h in old.items():
            signal.signal(s, h)
    if any(n.state == "failed" for n in sup.nodes.values()):
        code = 1
    return code


def add_launch_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``launcher`` and ``avalon launch``."""
    parser.add_argument("profile", help="profile YAML, or a bundled profile name: sim, hil, boat, replay")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after S wall seconds (default: until Ctrl-C)",
    )
    parser.add_argument(
        "--run-dir", type=Path, default=None, help="where logs go (default runs/<time>-<profile>)"
    )
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="DIR",
        help="record every topic of the run into a bag at DIR",
    )
    parser.add_argument(
        "--network",
        choices=sorted(DISCOVERY_RANGES),
        default=None,
        help="DDS discovery of the nodes: localhost (default) or subnet, for a boat watched "
        "from shore (sets ROS_AUTOMATIC_DISCOVERY_RANGE; overrides the profile's 'network')",
    )


def launch(args: argparse.Namespace) -> int:
    """Load the profile of ``args`` (see :func:`add_launch_arguments`), add the recorder when
    asked, and run it; ProfileError names a bad profile or record output."""
    path = profile_path(args.profile)
    profile = load_profile(path)
    run_dir = args.run_dir or default_run_dir(path)
    if args.record is not None:
        profile = with_recorder(profile, args.record)
    if getattr(args, "network", None) is not None:
        profile = dataclasses.replace(profile, network=args.network)
    return run_launcher(profile, run_dir, duration_s=args.duration)


def main(argv: list[str] | None = None) -> None:
    """Console entry: `launcher PROFILE.yaml [--duration S]` (same as `avalon launch`)."""
    parser = argparse.ArgumentParser(
        prog="launcher", description="start a launch profile, one process per node"
    )
    add_launch_arguments(parser)
    args = parser.parse_args(argv)
    try:
        code = launch(args)
    except ProfileError as exc:
        print(f"launcher: error: {exc}", file=sys.stderr)
        code = 2
    raise SystemExit(code)
