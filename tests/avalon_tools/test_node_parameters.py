"""Parameters that mean what they say, for every node of the `sim` and `boat` profiles.

The walk starts every node once (one process, the boat drivers on pseudo-ttys) and goes
through each node's parameter services with the verbs' client: list, describe, get, then
for every parameter a valid and an invalid set. A live parameter takes the valid value
(the get shows it) and refuses the invalid one with a reason; a read-only one refuses any
set with the reason its description gives. The servo driver's safe sail angle is followed
to its output (actuators/state). The shipped parameter files are checked against the
nodes' declared defaults, and one is loaded under a namespace.
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from avalon_tools.core.errors import CliError
from avalon_tools.core.ros_text import ParamDescription, parameters_for_node
from param_nodes import NODES, RCLPY, listed, node_class, params_file, profile_executables
from rosutil import ROOT, Processes, ros_node, spin_until

NS = "/pwalk"
# The simulator refuses to start beside another publisher of its sensor topics, and the boat
# profile's drivers publish those: it is walked in a namespace of its own.
SIM_NS = "/pwalk_sim"


def node_path(exe: str) -> str:
    """The walked node's fully qualified name."""
    return f"{SIM_NS if exe == 'simulator' else NS}/{exe}"


WALKED = sorted(set(profile_executables("sim")) | set(profile_executables("boat")))
#: valid new values of the live string parameters (their cores check the choices)
STRING_CHOICES = {
    "mode": "time_factor",  # simulator
    "rudder_mode": "heading_pid",
    "anti_windup": "back_calculation",
    "stability_statistic": "mean_abs",
    "stability_sway": "gps",
    "sail.alpha_source": "table",
    "frame_id": "other_frame",
    "destination_name": "PENMARCH",  # router: any name
    "wave_filter.mode": "none",  # sailor
    "boat_params": str(ROOT / "src" / "avalon_common" / "config" / "avalon_boat.yaml"),
}
#: values of live string parameters their cores must refuse (not a choice, no such file)
STRING_REFUSED = {
    name: "no_such_choice" for name in STRING_CHOICES if name not in ("frame_id", "destination_name")
} | {"boat_params": "/no/such/boat.yaml"}


def test_every_node_of_the_profiles_is_walked() -> None:
    assert set(WALKED) <= set(NODES), f"profile nodes without a parameter walk: {set(WALKED) - set(NODES)}"


# ---------------------------------------------------------------------- shipped files


@pytest.fixture(scope="module")
def default_context() -> Iterator[None]:
    import rclpy

    rclpy.init(args=[])
    yield
    rclpy.try_shutdown()


@pytest.mark.parametrize("exe", sorted(NODES))
def test_shipped_parameter_file_is_the_declared_defaults(default_context, exe: str) -> None:
    path = params_file(exe)
    shipped = parameters_for_node(yaml.safe_load(path.read_text()), f"/{exe}", str(path))
    node = node_class(exe)()
    try:
        assert node.unhandled_parameters() == [], "neither applied at run time nor read-only"
        declared = {
            n: node.get_parameter(n).value for n in node.list_parameters([], 0).names if n not in RCLPY
        }
        for name in declared:
            desc = node.describe_parameter(name)
            assert desc.description, f"{name}: no description"
    finally:
        node.destroy_node()
    assert set(shipped) == {n for n, v in declared.items() if listed(v)}
    for name, value in shipped.items():
        assert (
            value == pytest.approx(declared[name], rel=1e-12)
            if isinstance(value, float)
            else (value == declared[name])
        ), name


def test_installed_parameter_files_load_under_a_namespace(procs: Processes, tmp_path: Path) -> None:
    from ament_index_python.packages import get_package_share_directory

    installed = {
        exe: Path(get_package_share_directory(pkg)) / "config" / f"{exe}.yaml"
        for exe, (pkg, _) in NODES.items()
    }
    assert all(p.is_file() for p in installed.values()), "a parameters file is not installed"
    doc = yaml.safe_load(installed["health_monitor"].read_text())
    doc["/**"]["ros__parameters"]["stability_threshold_rad_s"] = 0.2
    edited = tmp_path / "health_monitor.yaml"
    edited.write_text(yaml.safe_dump(doc))
    procs.run_node(
        "avalon_health",
        "health_monitor",
        "-r",
        "__ns:=/boat_a",
        "--params-file",
        str(edited),
        "-p",
        "gps_max_speed_mps:=7",  # an integer for a double parameter
        log=tmp_path / "health.log",
    )
    from avalon_tools.nodes.graphio import ParameterClient

    with ros_node("param_file_check") as (node, ex):
        client = ParameterClient(node, ex, "/boat_a/health_monitor", 30.0)
        names = ["stability_threshold_rad_s", "gps_max_speed_mps", "rate_hz"]
        got = dict(zip(names, client.get(names), strict=True))
    assert got["stability_threshold_rad_s"] == (3, 0.2)  # PARAMETER_DOUBLE, from the file
    assert got["gps_max_speed_mps"] == (3, 7.0)  # -p ...:=7 taken as a double
    assert got["rate_hz"] == (3, 10.0)  # the file's default


# ---------------------------------------------------------------------- the walk


class PtyPeer(threading.Thread):
    """The far end of a driver's pty: reads what the driver writes (so it never blocks)
    and answers as a Maestro would (the drivers' own emulator; sensor drivers send nothing)."""

    def __init__(self, fd: int) -> None:
        super().__init__(daemon=True)
        self.fd = fd

    def run(self) -> None:
        from avalon_drivers.core.maestro import MaestroEmulator

        emu = MaestroEmulator()
        while True:
            try:
                data = os.read(self.fd, 4096)
            except OSError:
                return
            reply = emu.feed(data)
            if reply:
                os.write(self.fd, reply)


@pytest.fixture(scope="module")
def walk_nodes(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    tmp = tmp_path_factory.mktemp("walk")
    masters, ports = [], {}
    for exe in ("gps_driver", "imu_driver", "ais_driver", "servo_driver"):
        master, slave = os.openpty()
        masters.append(master)
        ports[exe] = os.ttyname(slave)
    drain = [PtyPeer(m) for m in masters]
    for t in drain:
        t.start()
    sections = {f"{NS}/{exe}": {"ros__parameters": {"port": port}} for exe, port in ports.items()}
    sections[f"{NS}/servo_driver"]["ros__parameters"].update(read_timeout_s=0.01, command_timeout_s=0.2)
    params = tmp / "ports.yaml"
    params.write_text(yaml.safe_dump(sections))
    procs = Processes()
    log = tmp / "nodes.log"
    argv = [sys.executable, str(ROOT / "tests" / "param_nodes.py"), *WALKED]
    # the servo driver hears no command (its own remap): it holds the safe position
    ros_args = [
        "-r",  # before the global rule: rcl takes the first rule that matches
        f"simulator:__ns:={SIM_NS}",
        "-r",
        f"__ns:={NS}",
        "-r",
        "servo_driver:control/actuators:=servo_idle",
        "--params-file",
        str(params),
    ]
    procs.start([*argv, "--ros-args", *ros_args], log=log)
    try:
        yield
    finally:
        procs.close()
        for m in masters:
            os.close(m)


def _range(d: ParamDescription) -> tuple[float, float] | None:
    rng = d.float_range or d.integer_range
    return (rng[0], rng[1]) if rng else None


def valid_candidates(name: str, value: Any, d: ParamDescription) -> list[Any]:
    """New values to try, in order; the first the node takes is the valid set (a
    neighbouring value can clash with another parameter, which the core refuses)."""
    rng = _range(d)
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, int):
        out = [value + k for k in (1, -1, 2, -2, 3, 5)]
        return [v for v in out if rng is None or rng[0] <= v <= rng[1]]
    if isinstance(value, float) and math.isnan(value):  # "not set": a number within the range
        return [0.5 * (rng[0] + rng[1]) if rng else 1.0]
    if isinstance(value, float):
        span = (rng[1] - rng[0]) if rng else 1.0
        out = [value * 1.05, value * 0.95, value + 0.01 * span, value - 0.01 * span]
        return [v for v in out if v != value and (rng is None or rng[0] <= v <= rng[1])]
    if isinstance(value, str):
        assert name.split(".")[-1] in STRING_CHOICES or name in STRING_CHOICES, f"no valid value for {name}"
        return [STRING_CHOICES.get(name, STRING_CHOICES.get(name.split(".")[-1]))]
    if isinstance(value, list) and value and isinstance(value[0], str):
        return [[*value, "sailor"] if "sailor" not in value else value[:-1]] if value else [["sailor"]]
    return [list(value)]  # a number array: the same values again (any change must keep the table valid)


def invalid_values(name: str, value: Any, d: ParamDescription) -> list[Any]:
    """Values the node must refuse: out of range, of the wrong type, not a choice."""
    rng = _range(d)
    out: list[Any] = ["not a number"] if isinstance(value, bool | int | float) else [12345]
    key = name if name in STRING_REFUSED else name.split(".")[-1]
    if isinstance(value, str) and key in STRING_REFUSED:
        out.append(STRING_REFUSED[key])
    if rng is not None and not isinstance(value, bool):
        out.append(type(value)(rng[1] + max(1, abs(rng[1] - rng[0]))))
    return out


def plain(value: Any) -> Any:
    """A parameter value as a plain Python value (arrays as lists)."""
    return value if isinstance(value, bool | int | float | str) else list(value)


def same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def check_read_only(client: Any, exe: str, names: list[str], d: dict, values: dict) -> None:
    """Every read-only parameter (and use_sim_time) refuses a set, with its reason."""
    wanted = {}
    for name in names:
        value = values[name]
        wanted[name] = value + "_x" if isinstance(value, str) else valid_candidates(name, value, d[name])[0]
    for name, ok, reason in client.set(wanted):
        assert not ok and "read-only" in reason, f"{exe} {name}: {reason}"
        if name not in RCLPY:
            why = d[name].description.rsplit("(read-only: ", 1)[1][:-1]
            assert why in reason, f"{exe} {name}: reason {reason!r} lacks {why!r}"
    after = dict(zip(names, (plain(v) for _t, v in client.get(names)), strict=True))
    assert all(same(after[n], values[n]) for n in names), f"{exe}: a read-only value changed"


def check_live(client: Any, exe: str, names: list[str], d: dict, values: dict) -> None:
    """Every live parameter takes a valid value (the get shows it) and refuses invalid ones.

    The valid values go in one request (set one after another, each checked against the
    values before it); a refused one (a clash with another parameter, which the core
    reports) tries its next candidate alone. The values are restored in reverse order,
    which passes back through states the node accepted.
    """
    candidates = {n: valid_candidates(n, values[n], d[n]) for n in names}
    taken: dict[str, Any] = {}
    order: list[str] = []
    for name, ok, reason in client.set({n: c[0] for n, c in candidates.items()}):
        if ok:
            taken[name] = candidates[name][0]
            order.append(name)
        else:
            assert reason, f"{exe} {name}: refused without a reason"
    for name in [n for n in names if n not in taken]:
        for candidate in candidates[name][1:]:
            ((_n, ok, reason),) = client.set({name: candidate})
            if ok:
                taken[name] = candidate
                order.append(name)
                break
            assert reason, f"{exe} {name}: refused without a reason"
    assert set(taken) == set(names), f"{exe}: no valid value taken for {sorted(set(names) - set(taken))}"
    got = dict(zip(names, (plain(v) for _t, v in client.get(names)), strict=True))
    for name, value in taken.items():
        assert got[name] == pytest.approx(value) if isinstance(value, float) else got[name] == value, (
            exe,
            name,
        )
    bad = [(n, v) for n in names for v in invalid_values(n, values[n], d[n])]
    for k in range(max(len(vs) for vs in [invalid_values(n, values[n], d[n]) for n in names])):
        batch = {}
        for name in names:
            vs = invalid_values(name, values[name], d[name])
            if k < len(vs):
                batch[name] = vs[k]
        for name, ok, reason in client.set(batch):
            assert not ok and reason, f"{exe} {name}: {batch[name]!r} accepted"
    assert bad
    for name, ok, reason in client.set({n: values[n] for n in reversed(order)}):
        assert ok, f"{exe} {name}: restoring {values[name]!r} refused: {reason}"


def walk_one(client: Any, exe: str) -> dict[str, int]:
    """Walk every parameter of one node; returns counts of live and read-only ones."""
    names = client.list_names()
    assert names, f"{exe}: no parameters"
    d = dict(zip(names, client.describe(names), strict=True))
    values = {n: plain(v) for n, (_t, v) in zip(names, client.get(names), strict=True)}
    fixed = [n for n in names if n == "use_sim_time" or d[n].read_only]
    live = [n for n in names if n not in fixed]
    check_read_only(client, exe, fixed, d, values)
    check_live(client, exe, live, d, values)
    return {"live": len(live), "read_only": len(fixed)}


def test_walk_every_parameter_of_every_profile_node(walk_nodes) -> None:
    from avalon_tools.nodes.graphio import ParameterClient

    totals = {}
    with ros_node("param_walk") as (node, ex):
        for exe in WALKED:
            try:
                client = ParameterClient(node, ex, node_path(exe), 60.0)
            except CliError as exc:
                pytest.fail(f"{exc}")
            totals[exe] = walk_one(client, exe)
    assert all(c["live"] > 0 and c["read_only"] > 0 for c in totals.values()), totals


def test_a_live_servo_parameter_changes_the_output(walk_nodes) -> None:
    from avalon_common.ros.qos import SENSOR
    from avalon_msgs.msg import ActuatorState
    from avalon_tools.nodes.graphio import ParameterClient

    states: list[ActuatorState] = []
    with ros_node("param_behaviour") as (node, ex):
        node.create_subscription(ActuatorState, f"{NS}/actuators/state", states.append, SENSOR)
        client = ParameterClient(node, ex, f"{NS}/servo_driver", 60.0)
        for eased in (0.9, 0.6):
            assert client.set({"sail_eased_rad": eased})[0][1]
            # no command reaches it for 0.2 s: the safe position eases the sail to +-eased
            states.clear()
            assert spin_until(
                ex, lambda e=eased: any(abs(abs(s.sail_target) - e) < 0.01 for s in states), 10.0
            ), f"sail_target never {eased}: {[s.sail_target for s in states[-3:]]}"
        ((_n, ok, _r),) = client.set({"sail_eased_rad": 1.2})
        assert ok


def test_a_live_health_parameter_changes_its_output(walk_nodes) -> None:
    import itertools
    import statistics

    from avalon_common.ros.conversions import from_stamp
    from avalon_common.ros.qos import COMMAND
    from avalon_msgs.msg import HealthStatus
    from avalon_tools.nodes.graphio import ParameterClient

    stamps: list[float] = []
    with ros_node("health_behaviour") as (node, ex):
        node.create_subscription(
            HealthStatus, f"{NS}/health/status", lambda m: stamps.append(from_stamp(m.header.stamp)), COMMAND
        )
        client = ParameterClient(node, ex, f"{NS}/health_monitor", 60.0)
        assert spin_until(ex, lambda: len(stamps) >= 3, 10.0)
        for rate_hz in (2.0, 10.0):
            assert client.set({"rate_hz": rate_hz})[0][1]
            spin_until(ex, lambda: False, 0.3)  # a tick of the old period may still come
            stamps.clear()
            assert spin_until(ex, lambda: len(stamps) >= 5, 10.0)
            period = statistics.median(b - a for a, b in itertools.pairwise(stamps))
            assert period == pytest.approx(1.0 / rate_hz, rel=0.2), stamps  # the tick follows the rate
