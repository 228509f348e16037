"""Diagnostics as diagnostic_updater does them, from a namespaced launch of the sim profile:
every node on the absolute ``/diagnostics``, statuses named ``<node>: <task>`` with a
hardware_id, about once a second from each node."""

from __future__ import annotations

import subprocess
import time
from collections import defaultdict
from pathlib import Path

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from avalon_common.ros.qos import COMMAND
from rosutil import ROOT, ros_node, spin_until, stop_group

NAMESPACE = "diagtest"
WINDOW_S = 5.0


def namespaced_sim_profile(tmp_path: Path) -> tuple[Path, list[str]]:
    """The sim profile with every node in NAMESPACE, sailing the short scenario; its node names."""
    data = yaml.safe_load((ROOT / "src" / "avalon_tools" / "profiles" / "sim.yaml").read_text())
    for node in data["nodes"]:
        node["namespace"] = NAMESPACE
        if node["name"] == "simulator":
            node["parameters"]["scenario"] = "short"
    path = tmp_path / "sim-namespaced.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, [n["name"] for n in data["nodes"]]


def test_every_node_of_a_namespaced_launch_reports_on_slash_diagnostics_at_1hz(tmp_path: Path) -> None:
    profile, names = namespaced_sim_profile(tmp_path)
    out = tmp_path / "launcher.out"
    launcher = subprocess.Popen(
        [str(ROOT / "scripts" / "avalon"), "launch", str(profile), "--run-dir", str(tmp_path / "run")],
        stdout=open(out, "wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        arrivals: dict[str, list[float]] = defaultdict(list)
        statuses: dict[str, dict[str, str]] = {}  # status name -> hardware_id, per node prefix
        inputs: dict[str, str] = {}  # node -> its newest inputs message when not OK

        def on_diag(msg: DiagnosticArray) -> None:
            node = msg.status[0].name.split(": ", 1)[0] if msg.status else ""
            arrivals[node].append(time.monotonic())
            for s in msg.status:
                statuses.setdefault(node, {})[s.name] = s.hardware_id
                if s.name == f"{node}: inputs":
                    inputs[node] = s.message if s.level != DiagnosticStatus.OK else ""

        with ros_node("diag_echo") as (node, ex):
            node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, COMMAND)
            assert spin_until(ex, lambda: all(n in arrivals for n in names), 60.0), (
                f"diagnostics from {sorted(arrivals)} only; want {names}\n" + out.read_text()[-3000:]
            )
            t0 = time.monotonic()
            spin_until(ex, lambda: False, WINDOW_S)
            t1 = time.monotonic()
            # nodes outside the namespace would be another run's: the names are this launch's
            publishers = {
                f"{i.node_namespace}/{i.node_name}" for i in node.get_publishers_info_by_topic("/diagnostics")
            }
        assert {f"/{NAMESPACE}/{n}" for n in names} <= publishers
        assert launcher.poll() is None, out.read_text()[-3000:]
    finally:
        stop_group(launcher)

    for n in names:
        named = statuses[n]
        assert all(s.startswith(f"{n}: ") and len(s) > len(n) + 2 for s in named), named
        assert all(hw for hw in named.values()), f"{n}: a status without hardware_id: {named}"
        assert f"{n}: inputs" in named
        assert inputs[n] == "", f"{n}: {inputs[n]}"  # one publisher per input in this graph
        rate = sum(t0 <= t < t1 for t in arrivals[n]) / (t1 - t0)
        assert 0.4 <= rate <= 2.5, f"{n}: {rate:.2f} diagnostics/s over {t1 - t0:.1f} s"
    monitor = statuses["health_monitor"]
    assert {"health_monitor: gps", "health_monitor: imu", "health_monitor: failsafe"} <= set(monitor)
    assert "health_monitor: node sailor" in monitor and monitor["health_monitor: gps"] == "gps"
