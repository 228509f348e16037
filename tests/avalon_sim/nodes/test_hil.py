"""End to end in the `hil` profile: the simulator's sensors go out as real protocol over
ptys, the real drivers read them, the stack sails a short two-mark course, the servo driver
commands the emulated Maestro and the simulator follows its targets.

The bundled profile is used as it is, except for private pty links, a tiny scenario and a
start hold: the simulator starts at the slowest time factor and gets the profile's own once
every node is up and every driver has its port open (nothing in the profile waits for the
others, and the boat should not sail for a minute while 12 processes start)."""

from __future__ import annotations

import math
import os
import signal
import statistics
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import COMMAND, LATCHED, SENSOR
from avalon_msgs.msg import ActuatorCommand, ActuatorState, Heartbeat, MissionStatus, SimTruth
from rosutil import ROOT, ros_node, spin_until, wait_until

PROFILE = ROOT / "src" / "avalon_tools" / "profiles" / "hil.yaml"
LINK_DIR = "/tmp/avalon-hil"
DEVICES = ("gps", "imu", "ais", "maestro")
DRIVERS = ("gps_driver", "imu_driver", "ais_driver", "servo_driver")
# each driver's diagnostics task for its port
DRIVER_TASKS = {
    "gps_driver": "serial",
    "imu_driver": "serial",
    "ais_driver": "serial",
    "servo_driver": "maestro",
}
MARKS = ((50.0, 0.0), (100.0, 15.0))  # x north, y east, m: two reaches in a westerly
RADIUS_M = 10.0

SCENARIO = {
    "name": "hil-tiny",
    "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
    "start": {"heading_deg": 0.0, "speed_kn": 2.0, "sail_deg": 70.0},
    "environment": {"wind": {"speed_kn": 10.0, "from_deg": 270.0}},
    # far away (no avoidance), but their class A and B reports cross the AIS pty
    "traffic": {
        "ships": [
            {
                "mmsi": 227000001,
                "name": "FAR CARGO",
                "class": "A",
                "ship_type": 70,
                "length_m": 80.0,
                "beam_m": 12.0,
                "course_deg": 0.0,
                "speed_kn": 8.0,
                "start": {"x_m": -1500.0, "y_m": 1500.0},
            },
            {
                "mmsi": 227000002,
                "name": "FAR YACHT",
                "class": "B",
                "ship_type": 36,
                "length_m": 10.0,
                "beam_m": 3.0,
                "course_deg": 180.0,
                "speed_kn": 5.0,
                "start": {"x_m": 1500.0, "y_m": -1500.0},
            },
        ]
    },
    "route": {
        "name": "hil-tiny",
        "radius_m": RADIUS_M,
        "waypoints": [{"name": f"M{i + 1}", "x_m": x, "y_m": y} for i, (x, y) in enumerate(MARKS)],
    },
    "sim": {
        "physics_dt_s": 0.02,
        "control_period_s": 0.1,
        "integrator": "thesis",
        "seed": 3,
        "duration_s": 300.0,
    },
}


@pytest.fixture
def procs_close_timeout_s() -> float:
    return 25.0  # the HIL stack needs longer to stop than one node


def private_profile(tmp_path: Path) -> tuple[Path, float]:
    """The bundled hil profile with links under tmp_path, the tiny scenario and a start
    hold; returns (path, the profile's time factor)."""
    profile = yaml.safe_load(PROFILE.read_text())
    links = tmp_path / "links"
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    factor = None
    for node in profile["nodes"]:
        params = node.setdefault("parameters", {})
        for key, value in params.items():
            if isinstance(value, str) and value.startswith(LINK_DIR):
                params[key] = str(links) + value[len(LINK_DIR) :]
        if node["name"] == "simulator":
            factor = float(params["time_factor"])
            params.update(scenario=str(scenario), time_factor=0.01)
    assert factor is not None and factor > 1.0, "the hil profile should run faster than real time"
    out = tmp_path / "hil.yaml"
    out.write_text(yaml.safe_dump(profile))
    return out, factor


def diag_values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_hil_profile_sails_a_short_course(procs, tmp_path: Path) -> None:
    profile, factor = private_profile(tmp_path)
    t_start = time.monotonic()
    procs.start(
        [str(ROOT / "scripts" / "avalon"), "launch", str(profile), "--run-dir", str(tmp_path / "run")],
        log=tmp_path / "launch.log",
    )
    with ros_node("hil_e2e") as (node, ex):
        status: list[MissionStatus] = []
        truth: list[SimTruth] = []
        act: list[ActuatorState] = []
        servo_cmds: list[ActuatorCommand] = []
        diags: dict[str, dict[str, str]] = {}
        rates: dict[str, list[float]] = {d: [] for d in DEVICES}
        pids: dict[str, int] = {}
        node.create_subscription(MissionStatus, "mission/status", status.append, LATCHED)
        node.create_subscription(SimTruth, "sim/truth", truth.append, COMMAND)
        node.create_subscription(ActuatorState, "actuators/state", act.append, SENSOR)
        node.create_subscription(ActuatorCommand, "sim/servo_command", servo_cmds.append, COMMAND)
        node.create_subscription(
            Heartbeat, "heartbeat", lambda m: pids.__setitem__(m.node_name.rsplit("/", 1)[-1], m.pid), COMMAND
        )

        def on_diag(msg: DiagnosticArray) -> None:
            for s in msg.status:
                diags[s.name] = diag_values(s)
                dev = s.name.split(": ", 1)[-1]
                if (
                    s.name.startswith("serial_bridge: ")
                    and dev in DEVICES
                    and truth
                    and truth[-1].real_time_factor > 0.5 * factor
                ):
                    rates[dev].append(float(diags[s.name]["lines_per_s"]))

        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, COMMAND)

        # 1. every node up, every driver on its pty (the bridge's diagnostics are wall-clocked)
        def ready() -> bool:
            names = set(node.get_node_names())
            want = {
                "serial_bridge",
                *DRIVERS,
                "skipper",
                "avoidance",
                "navigator",
                "sailor",
                "health_monitor",
                "simulator",
            }
            return (
                want <= names
                and all(diags.get(f"serial_bridge: {d}", {}).get("connected") == "True" for d in DEVICES)
                and node.count_publishers("nav/heading_cmd") > 0
                and node.count_publishers("control/actuators") > 0
                and node.count_subscribers("sim/servo_command") > 0
            )

        assert spin_until(ex, ready, 90.0), f"stack not up; see {tmp_path / 'run'}"
        t_ready = time.monotonic()

        # 2. release the hold: the profile's time factor
        client = node.create_client(SetParameters, "simulator/set_parameters")
        assert client.wait_for_service(timeout_sec=10.0)
        req = SetParameters.Request(parameters=[Parameter("time_factor", value=factor).to_parameter_msg()])
        future = client.call_async(req)
        assert spin_until(ex, future.done, 10.0) and future.result().results[0].successful

        # 3. sail until the skipper holds at (or is done with) the last mark
        def finished() -> bool:
            s = status[-1] if status else None
            return (
                s is not None
                and s.state in (MissionStatus.STATE_HOLDING, MissionStatus.STATE_DONE)
                and s.marks_reached >= len(MARKS)
            )

        def too_late() -> bool:
            return bool(truth) and conv.from_stamp(truth[-1].header.stamp) > 150.0

        spin_until(ex, lambda: finished() or too_late(), 120.0)
        t_done = time.monotonic()
        assert finished(), (
            f"course not completed: last status {status[-1] if status else None}, "
            f"sim t={conv.from_stamp(truth[-1].header.stamp) if truth else 'none'}"
        )
        assert spin_until(ex, lambda: all(f"{d}: {DRIVER_TASKS[d]}" in diags for d in DRIVERS), 10.0), (
            "no driver diagnostics"
        )
        publishers = [i.node_name for i in node.get_publishers_info_by_topic("actuators/state")]

    # the boat really went round: the true track passes each mark within its radius + GPS error
    for mx, my in MARKS:
        closest = min(math.hypot(t.x - mx, t.y - my) for t in truth)
        assert closest <= RADIUS_M + 5.0, f"mark ({mx}, {my}) missed by {closest:.1f} m"
    # data really flowed through the ptys and the drivers
    gps, imu, ais, servo = (diags[f"{d}: {DRIVER_TASKS[d]}"] for d in DRIVERS)
    assert (
        int(gps["published_fix"]) > 50 and int(gps["published_vel"]) > 50 and int(gps["published_wind"]) > 20
    )
    assert int(imu["published_imu"]) > 100 and int(ais["published_report"]) >= 3
    for d in (gps, imu, ais):
        assert d["bad_checksum"] == "0" and d["errors"] == "0" and d["connected"] == "True"
    assert int(servo["commands"]) > 100 and servo["connected"] == "True"
    bridge = {d: diags[f"serial_bridge: {d}"] for d in DEVICES}
    assert int(bridge["maestro"]["replies"]) > 100 and int(bridge["maestro"]["commands_published"]) > 100
    assert len(servo_cmds) > 100
    # actuators/state is the servo driver's, from the Maestro's position feedback: it moves,
    # and it is what the simulated servos do
    assert publishers == ["servo_driver"]
    rudder = [m.rudder_left for m in act if math.isfinite(m.rudder_left)]
    assert len(rudder) > 100 and max(rudder) - min(rudder) > 0.1
    by_t = {round(conv.from_stamp(t.header.stamp), 1): t.rudder_left for t in truth}
    diffs = [
        abs(m.rudder_left - by_t[k])
        for m in act
        if math.isfinite(m.rudder_left) and (k := round(conv.from_stamp(m.header.stamp), 1)) in by_t
    ]
    assert len(diffs) > 50 and statistics.median(diffs) < 0.05

    sim_s = conv.from_stamp(truth[-1].header.stamp)
    report = (
        f"hil e2e: ready after {t_ready - t_start:.1f} s wall, course in {t_done - t_ready:.1f} s wall "
        f"(sim t={sim_s:.1f} s, factor {factor:g}); lines/s wall through the ptys (median): "
        + ", ".join(f"{d} {statistics.median(r):.1f}" for d, r in rates.items() if r)
    )
    (tmp_path / "report.txt").write_text(report + "\n")
    print(report)

    # 4. stop: SIGINT the launcher's group; everything it started must be gone
    procs.close(timeout_s=25.0)
    assert pids, "no heartbeats seen"

    def all_gone() -> bool:
        for pid in pids.values():
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                continue
            return False
        return True

    gone = wait_until(all_gone, 15.0)
    if not gone:
        for pid in pids.values():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert gone, "nodes left running after the launcher stopped"
    assert not any((tmp_path / "links" / d).is_symlink() for d in DEVICES), "pty links left behind"
