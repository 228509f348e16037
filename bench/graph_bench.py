"""Benchmarks of the ROS graph (separate processes through DDS, started by the launcher)."""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import yaml

from bench import ROOT
from bench.registry import benchmark


def _lockstep_rtf(
    nodes: list[dict], t_from: float = 10.0, t_to: float = 70.0, timeout_s: float = 300.0
) -> float:
    """Sim seconds per wall second of the graph in lockstep between sim times t_from and t_to."""
    import rclpy

    from avalon_common.ros.conversions import from_stamp
    from avalon_common.ros.qos import COMMAND
    from avalon_msgs.msg import SimTruth

    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    with tempfile.TemporaryDirectory() as tmp:
        profile = Path(tmp) / "bench.yaml"
        sim = {
            "name": "simulator",
            "package": "avalon_sim",
            "executable": "simulator",
            "respawn": False,
            "parameters": {
                "scenario": "default",
                "mode": "lockstep",
                "duration_s": t_to + 5.0,
                "exit_at_end": True,
            },
        }
        profile.write_text(yaml.safe_dump({"use_sim_time": True, "nodes": [sim, *nodes]}))
        proc = subprocess.Popen(
            [str(ROOT / "scripts" / "avalon"), "launch", str(profile), "--run-dir", str(Path(tmp) / "run")],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("rtf_bench", context=ctx)
        marks: dict[str, tuple[float, float]] = {}

        def on_truth(msg: SimTruth) -> None:
            t = from_stamp(msg.header.stamp)
            if t >= t_from and "a" not in marks:
                marks["a"] = (t, time.monotonic())
            if t >= t_to and "b" not in marks:
                marks["b"] = (t, time.monotonic())

        node.create_subscription(SimTruth, "sim/truth", on_truth, COMMAND)
        deadline = time.monotonic() + timeout_s
        from rclpy.executors import SingleThreadedExecutor

        try:
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            while "b" not in marks and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.1)
        finally:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
    if "b" not in marks:
        return float("nan")
    (ta, wa), (tb, wb) = marks["a"], marks["b"]
    return (tb - ta) / (wb - wa)


@benchmark("sim.graph_rtf_lockstep", unit="x", goal=">= 20")
def graph_rtf_lockstep() -> float:
    """Simulator + sailor as two processes in lockstep on the default scenario (no navigator:
    the sailor holds its heading); sim seconds per wall second over sim t = 10..70 s."""
    return _lockstep_rtf([{"name": "sailor", "package": "avalon_control", "executable": "sailor"}])


@benchmark("sim.graph_rtf_lockstep_full", unit="x", goal="(main job needs >= 7.5)")
def graph_rtf_lockstep_full() -> float:
    """The whole `sim` profile (simulator, skipper, navigator, avoidance, sailor, health)."""
    nodes = [
        {"name": n, "package": p, "executable": n}
        for p, n in (
            ("avalon_nav", "skipper"),
            ("avalon_nav", "navigator"),
            ("avalon_nav", "avoidance"),
            ("avalon_control", "sailor"),
            ("avalon_health", "health_monitor"),
        )
    ]
    return _lockstep_rtf(nodes)
