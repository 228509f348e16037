"""`avalon param|node|service|interface` and `topic info`: ros2cli's verbs, layouts and flags.

The layouts are checked on plain values; then every verb runs as a user runs it (a
`scripts/avalon` process) against live nodes: sailor, simulator and health monitor.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from avalon_tools.core.errors import CliError
from avalon_tools.core.interfaces import expand_definition, installed_interfaces, split_type
from avalon_tools.core.ros_text import (
    Endpoint,
    NodeInterfaces,
    ParamDescription,
    coerce_to_type,
    dump_yaml,
    format_describe,
    format_get,
    format_list,
    format_node_info,
    format_topic_info,
    node_name,
    parameters_for_node,
    parse_value,
)
from rosutil import Processes, start_short_sim_graph, wait_until

CLI = [sys.executable, "-m", "avalon_tools.cli"]

# ---------------------------------------------------------------- layouts on plain values


def test_get_labels_follow_ros2cli() -> None:
    assert format_get(3, 0.8) == "Double value is: 0.8"
    assert format_get(2, 5) == "Integer value is: 5"
    assert format_get(1, True) == "Boolean value is: True"
    assert format_get(9, ["a", "b"]) == "String values are: ['a', 'b']"
    assert format_get(3, 0.8, hide_type=True) == "0.8"
    assert format_get(0, None) == "Parameter not set."


def test_values_read_as_yaml_and_ints_become_doubles_for_double_parameters() -> None:
    assert parse_value("1") == 1 and isinstance(parse_value("1"), int)
    assert parse_value("0.5") == 0.5 and parse_value("true") is True and parse_value("abc") == "abc"
    assert parse_value("[1, 2.5]") == [1.0, 2.5]
    assert coerce_to_type(1, 3) == 1.0 and isinstance(coerce_to_type(1, 3), float)
    assert coerce_to_type(1, 2) == 1 and coerce_to_type(True, 3) is True
    with pytest.raises(CliError, match="one type"):
        parse_value("[1, a]")
    with pytest.raises(CliError, match="not a parameter value"):
        parse_value("{a: 1}")


def test_describe_and_list_layouts() -> None:
    d = ParamDescription("heading_pid.kp", 3, "gain, rad/s per rad", float_range=(0.0, 10.0, 0.0))
    assert format_describe(d).splitlines() == [
        "Parameter name: heading_pid.kp",
        "  Type: double",
        "  Description: gain, rad/s per rad",
        "  Constraints:",
        "    Min value: 0.0",
        "    Max value: 10.0",
    ]
    ro = ParamDescription("port", 4, "serial URL", read_only=True)
    assert "    Read only: true" in format_describe(ro).splitlines()
    assert format_list({"/a": ["y", "x"]}, show_header=False) == "  x\n  y"
    assert format_list({"/b": ["z"], "/a": ["x"]}, show_header=True) == "/a:\n  x\n/b:\n  z"


def test_params_file_sections_and_dump_roundtrip() -> None:
    doc = yaml.safe_load(dump_yaml({"/sailor": {"heading_pid.kp": 0.8, "gc_after_tick": True}}))
    assert doc == {"/sailor": {"ros__parameters": {"gc_after_tick": True, "heading_pid.kp": 0.8}}}
    both = {
        "/**": {"ros__parameters": {"a": 1, "heading_pid": {"kp": 0.5}}},
        "/sailor": {"ros__parameters": {"a": 2}},
    }
    assert parameters_for_node(both, "/sailor", "f.yaml") == {"a": 2, "heading_pid.kp": 0.5}
    assert parameters_for_node(both, "/other", "f.yaml") == {"a": 1, "heading_pid.kp": 0.5}
    with pytest.raises(CliError, match="no section for /x"):
        parameters_for_node({"/y": {"ros__parameters": {}}}, "/x", "f.yaml")
    with pytest.raises(CliError, match="has no 'ros__parameters'"):
        parameters_for_node({"/x": {"a": 1}}, "/x", "f.yaml")


def test_node_and_topic_info_layouts() -> None:
    assert node_name("sailor") == "/sailor" and node_name("/ns/sailor") == "/ns/sailor"
    info = NodeInterfaces(publishers={"/control/actuators": ["avalon_msgs/msg/ActuatorCommand"]})
    text = format_node_info("/sailor", info).splitlines()
    assert text[:4] == [
        "/sailor",
        "  Subscribers:",
        "  Publishers:",
        "    /control/actuators: avalon_msgs/msg/ActuatorCommand",
    ]
    assert text[-2:] == ["  Action Servers:", "  Action Clients:"]
    e = Endpoint(
        "sim", "/", "sensor_msgs/msg/Imu", "PUBLISHER", "01.02", "BEST_EFFORT", "KEEP_LAST", 5, "VOLATILE"
    )
    short = format_topic_info("sensor_msgs/msg/Imu", [e], [], verbose=False)
    assert short.splitlines() == ["Type: sensor_msgs/msg/Imu", "Publisher count: 1", "Subscription count: 0"]
    long = format_topic_info("sensor_msgs/msg/Imu", [e], [], verbose=True)
    assert "  Reliability: BEST_EFFORT" in long and "  History (Depth): KEEP_LAST (5)" in long


def test_interface_show_expands_nested_types(tmp_path: Path) -> None:
    (tmp_path / "p" / "msg").mkdir(parents=True)
    (tmp_path / "p" / "srv").mkdir()
    (tmp_path / "p" / "msg" / "Inner.msg").write_text("# inner\nfloat64 x  # m\n")
    (tmp_path / "p" / "msg" / "Outer.msg").write_text("uint8 A=1\nInner[] items\np/Inner one\nstring<=8 s\n")
    (tmp_path / "p" / "srv" / "Do.srv").write_text("Inner in\n---\nbool ok\n")
    shares = {"p": tmp_path / "p"}
    assert installed_interfaces(shares) == {
        "msg": ["p/msg/Inner", "p/msg/Outer"],
        "srv": ["p/srv/Do"],
        "action": [],
    }
    assert expand_definition("p/msg/Outer", shares).splitlines() == [
        "uint8 A=1",
        "Inner[] items",
        "\t# inner",
        "\tfloat64 x  # m",
        "p/Inner one",
        "\t# inner",
        "\tfloat64 x  # m",
        "string<=8 s",
    ]
    assert expand_definition("p/srv/Do", shares, comments=False).splitlines() == [
        "Inner in",
        "\tfloat64 x",
        "---",
        "bool ok",
    ]
    assert split_type("p/Inner") == ("p", "msg", "Inner")
    with pytest.raises(CliError, match="has no msg type 'Nope'"):
        expand_definition("p/msg/Nope", shares)
    with pytest.raises(CliError, match="not an interface type"):
        split_type("p/x/y/z")


# ---------------------------------------------------------------- against live nodes


def avalon(*args: str, timeout_s: float = 30.0) -> subprocess.CompletedProcess:
    """Run one verb as a user does; its output and exit code."""
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout_s)


@pytest.fixture(scope="module")
def live_graph(tmp_path_factory: pytest.TempPathFactory):
    """sailor, a simulator sailing the short scenario and a health monitor on sim time."""
    logs = tmp_path_factory.mktemp("verbs")
    procs = Processes()
    try:
        start_short_sim_graph(procs, logs, health_monitor=True)
        listed: list[str] = []

        def all_up() -> bool:
            listed[:] = avalon("node", "list").stdout.split()
            return {"/sailor", "/simulator", "/health_monitor"} <= set(listed)

        assert wait_until(all_up, timeout_s=60.0), f"nodes seen: {listed}"
        yield logs
    finally:
        procs.close()


def test_node_list_and_info(live_graph: Path) -> None:
    # a fresh participant each call: on a loaded machine discovery takes more than the
    # default second (CI once listed nobody), so give it ros2cli's --spin-time
    out = avalon("node", "list", "--spin-time", "5")
    assert out.returncode == 0 and {"/sailor", "/simulator", "/health_monitor"} <= set(out.stdout.split())
    assert not any(n.startswith("/_avalon") for n in out.stdout.split())
    info = avalon("node", "info", "/simulator", "--spin-time", "5")
    assert info.returncode == 0, info.stderr
    lines = info.stdout.splitlines()
    assert lines[0] == "/simulator"
    assert "    /sim/inject_fault: avalon_msgs/srv/InjectFault" in lines
    assert "    /imu/data: sensor_msgs/msg/Imu" in lines[lines.index("  Publishers:") :]
    missing = avalon("node", "info", "/nobody")
    assert missing.returncode == 2 and "unable to find node '/nobody'" in missing.stderr
    assert "Traceback" not in missing.stderr


def test_param_list_get_set_describe(live_graph: Path) -> None:
    names = avalon("param", "list", "/sailor").stdout.splitlines()
    assert "  heading_pid.kp" in names and "  lockstep_inputs" in names
    assert (
        avalon("param", "set", "/sailor", "heading_pid.kp", "1").stdout.strip() == "Set parameter successful"
    )
    assert avalon("param", "get", "/sailor", "heading_pid.kp").stdout.strip() == "Double value is: 1.0"
    assert avalon("param", "set", "/sailor", "heading_pid.kp", "0.8").returncode == 0
    assert avalon("param", "get", "/sailor", "heading_pid.kp", "--hide-type").stdout.strip() == "0.8"
    bad = avalon("param", "set", "/sailor", "heading_pid.kp", "-5")
    assert (
        bad.returncode == 1 and bad.stdout.startswith("Setting parameter failed:") and "range" in bad.stdout
    )
    assert avalon("param", "get", "/sailor", "heading_pid.kp", "--hide-type").stdout.strip() == "0.8"
    desc = avalon("param", "describe", "/sailor", "heading_pid.kp").stdout.splitlines()
    assert desc[:2] == ["Parameter name: heading_pid.kp", "  Type: double"]
    assert "    Min value: 0.0" in desc and "    Max value: 10.0" in desc
    # ros2cli's --spin-time: a loaded machine may need more than the default second to discover
    everyone = avalon("param", "list", "--spin-time", "5").stdout.splitlines()
    assert "/sailor:" in everyone and "/simulator:" in everyone


def test_param_dump_then_load_a_namespace_wildcard_file(live_graph: Path, tmp_path: Path) -> None:
    dumped = avalon("param", "dump", "/sailor")
    assert dumped.returncode == 0, dumped.stderr
    doc = yaml.safe_load(dumped.stdout)
    params = doc["/sailor"]["ros__parameters"]
    assert isinstance(params["heading_pid.kp"], float) and params["lockstep_inputs"] == []
    f = tmp_path / "sailor.yaml"
    f.write_text(
        yaml.safe_dump({"/**": {"ros__parameters": {"heading_pid": {"kp": 2}, "gc_after_tick": False}}})
    )
    loaded = avalon("param", "load", "/sailor", str(f))
    assert loaded.returncode == 0, loaded.stdout + loaded.stderr
    assert "Set parameter heading_pid.kp successful" in loaded.stdout
    assert avalon("param", "get", "/sailor", "heading_pid.kp").stdout.strip() == "Double value is: 2.0"
    assert avalon("param", "get", "/sailor", "gc_after_tick").stdout.strip() == "Boolean value is: False"
    absent = avalon("param", "load", "/sailor", str(tmp_path / "none.yaml"))
    assert absent.returncode == 2 and "cannot read" in absent.stderr and "Traceback" not in absent.stderr


def test_service_list_type_and_topic_info(live_graph: Path) -> None:
    # each call is a fresh participant: on a loaded machine one second of discovery once saw
    # the sailor's subscription and not yet the simulator's publisher (--spin-time, as ros2cli)
    spin = ("--spin-time", "5")
    listed = avalon("service", "list", "-t", *spin).stdout.splitlines()
    assert "/sim/inject_fault [avalon_msgs/srv/InjectFault]" in listed
    assert (
        avalon("service", "type", "sim/inject_fault", *spin).stdout.strip() == "avalon_msgs/srv/InjectFault"
    )
    info = avalon("topic", "info", "imu/data", *spin).stdout.splitlines()
    assert info[0] == "Type: sensor_msgs/msg/Imu" and info[1] == "Publisher count: 1"
    verbose = avalon("topic", "info", "imu/data", "-v", *spin).stdout
    assert "Node name: simulator" in verbose and "Endpoint type: PUBLISHER" in verbose
    assert "  Reliability: BEST_EFFORT" in verbose and "Node name: sailor" in verbose
    shown = avalon("interface", "show", "avalon_msgs/srv/InjectFault").stdout
    assert "uint8 KIND_ZERO=2" in shown and "---" in shown.splitlines()
    assert "    avalon_msgs/msg/Wind" in avalon("interface", "list", "-m").stdout.splitlines()


def health_status() -> dict | None:
    """One health/status message as `topic echo --once` prints it (None if none came)."""
    out = avalon("topic", "echo", "health/status", "--once", "--timeout", "10")
    return next(yaml.safe_load_all(out.stdout)) if out.returncode == 0 else None


def imu_health(status: dict | None) -> dict | None:
    return None if status is None else next(s for s in status["sensors"] if s["name"] == "imu")


def test_service_call_inject_fault_reaches_the_health_monitor(live_graph: Path) -> None:
    from avalon_msgs.msg import HealthStatus

    def imu_healthy() -> bool:
        imu = imu_health(health_status())
        return imu is not None and imu["faults"] == 0

    assert wait_until(imu_healthy, timeout_s=40.0, poll_s=0.5), "the IMU never looked healthy"
    call = avalon(
        "service",
        "call",
        "sim/inject_fault",
        "avalon_msgs/srv/InjectFault",
        "{kind: 2, target: imu, start: .nan, duration: 0.0, value: .nan}",
    )
    assert call.returncode == 0, call.stderr
    assert call.stdout.startswith("requester: making request: avalon_msgs.srv.InjectFault_Request(kind=2")
    assert "success=True" in call.stdout
    seen: list[dict | None] = []

    def imu_fault_reported() -> bool:
        status = health_status()
        seen.append(status)
        imu = imu_health(status)
        return (
            imu is not None
            and imu["faults"] != 0
            and imu["level"] >= HealthStatus.LEVEL_ERROR
            and status["failsafe"] == HealthStatus.FAILSAFE_IMU_COG_HEADING
        )

    assert wait_until(imu_fault_reported, timeout_s=40.0, poll_s=0.5), f"last status: {seen[-1:]}"
    bad = avalon("service", "call", "sim/inject_fault", "avalon_msgs/srv/InjectFault", "{nope: 1}")
    assert bad.returncode == 2 and "has no field 'nope'" in bad.stderr


def test_bag_record_takes_jazzys_exclude_regex_and_its_aliases() -> None:
    import argparse

    from avalon_tools.nodes.recorder import add_record_arguments, options_from_args

    for flag in ("--exclude-regex", "-x", "--exclude"):
        p = argparse.ArgumentParser()
        add_record_arguments(p)
        assert options_from_args(p.parse_args(["-a", flag, "^/rosout$"])).exclude == "^/rosout$"
    p = argparse.ArgumentParser()
    add_record_arguments(p)
    with pytest.raises(CliError, match="bad --exclude-regex regex"):
        options_from_args(p.parse_args(["-a", "--exclude-regex", "("]))
