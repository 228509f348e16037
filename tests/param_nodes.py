"""The nodes of the `sim` and `boat` profiles, by executable, for the parameter tests and bench.

``python param_nodes.py EXE [EXE ...] [--ros-args ...]`` runs the named nodes in one
process (one executor): the parameter services are each node's own, and one interpreter
start-up serves them all. ``python param_nodes.py --write-yaml EXE...`` writes those nodes'
shipped parameters files (``src/<package>/config/<node>.yaml``) from the defaults the
nodes declare; the tests check every shipped file against them.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]

#: executable -> (package, "module:Class") of every node the sim and boat profiles start
NODES: dict[str, tuple[str, str]] = {
    "simulator": ("avalon_sim", "avalon_sim.nodes.simulator:SimulatorNode"),
    "skipper": ("avalon_nav", "avalon_nav.nodes.skipper:SkipperNode"),
    "navigator": ("avalon_nav", "avalon_nav.nodes.navigator:NavigatorNode"),
    "avoidance": ("avalon_nav", "avalon_nav.nodes.avoidance:AvoidanceNode"),
    "router": ("avalon_nav", "avalon_nav.nodes.router:RouterNode"),
    "sailor": ("avalon_control", "avalon_control.nodes.sailor:SailorNode"),
    "health_monitor": ("avalon_health", "avalon_health.nodes.health_monitor:HealthMonitorNode"),
    "gps_driver": ("avalon_drivers", "avalon_drivers.nodes.gps_driver:GpsDriver"),
    "imu_driver": ("avalon_drivers", "avalon_drivers.nodes.imu_driver:ImuDriver"),
    "ais_driver": ("avalon_drivers", "avalon_drivers.nodes.ais_driver:AisDriver"),
    "servo_driver": ("avalon_drivers", "avalon_drivers.nodes.servo_driver:ServoDriver"),
}
#: rclpy's own parameters, not in the shipped files
RCLPY = {"use_sim_time", "start_type_description_service"}


def node_class(executable: str) -> type:
    """The node class of ``executable``."""
    module, cls = NODES[executable][1].split(":")
    return getattr(importlib.import_module(module), cls)


def params_file(executable: str) -> Path:
    """The shipped parameters file of ``executable`` in the source tree."""
    return ROOT / "src" / NODES[executable][0] / "config" / f"{executable}.yaml"


def profile_executables(profile: str) -> list[str]:
    """The executables a bundled launch profile starts."""
    doc = yaml.safe_load((ROOT / "src" / "avalon_tools" / "profiles" / f"{profile}.yaml").read_text())
    return [n["executable"] for n in doc["nodes"]]


def listed(value: Any) -> bool:
    """A default the file lists: NaN and empty arrays cannot be written in a ROS params file."""
    if isinstance(value, float) and math.isnan(value):
        return False
    return not (isinstance(value, list | tuple) and len(value) == 0)


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        mantissa, e, exp = text.partition("e")
        if e and "." not in mantissa:  # YAML reads 1e-05 as a string, 1.0e-05 as a float
            text = f"{mantissa}.0e{exp}"
        return text
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return str(value)


def defaults_yaml(node: Any, executable: str) -> str:
    """The params file text of a node just constructed with its defaults."""
    package = NODES[executable][0]
    lines = [
        f"# {executable}: every parameter at its default (the node's declarations; a test checks",
        "# this file against them). ROS 2 format; '/**' applies under any namespace and node name.",
        f"# Use: ros2 run {package} {executable} --ros-args --params-file <a copy of this file>",
        "# ('read-only' parameters take effect at start-up only; the others also change live).",
        "/**:",
        "  ros__parameters:",
    ]
    for name in node.list_parameters([], 0).names:
        if name in RCLPY:
            continue
        value = node.get_parameter(name).value
        why = node.describe_parameter(name).description.replace("\n", " ")
        entry = f"{name}: {_yaml_value(value) if listed(value) else ''}"
        if listed(value):
            lines.append(f"    {entry}  # {why}")
        else:
            shown = ".nan" if isinstance(value, float) else "[]"
            lines.append(f"    # {name}: {shown}  (not settable in a params file) {why}")
    return "\n".join(lines) + "\n"


def write_yaml(executables: list[str]) -> None:
    """Write these nodes' shipped parameters files from their declared defaults."""
    import rclpy

    rclpy.init(args=[])
    try:
        for exe in executables:
            node = node_class(exe)()
            params_file(exe).write_text(defaults_yaml(node, exe))
            node.destroy_node()
    finally:
        rclpy.try_shutdown()


def run(executables: list[str], args: list[str]) -> int:
    """Spin the named nodes in one process until SIGINT/SIGTERM."""
    import signal

    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from avalon_common.ros.node import make_executor

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda s, _f: stop.append(s))
    nodes = [node_class(exe)() for exe in executables]
    executor = make_executor()
    for n in nodes:
        executor.add_node(n)
    print("ready", flush=True)
    while rclpy.ok() and not stop:
        executor.spin_once(timeout_sec=0.1)
    executor.shutdown()
    for n in nodes:
        n.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--write-yaml"]:
        write_yaml(sys.argv[2:])  # the sailor's file is written by hand, with comments
        raise SystemExit(0)
    argv = sys.argv[1:]
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    raise SystemExit(run(argv[:cut], [sys.argv[0], *argv[cut:]]))
