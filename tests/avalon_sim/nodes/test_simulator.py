"""Simulator node: lockstep determinism and equality with the ROS-free closed loop, fault
topics, runtime fault injection (incl. node kill), paced mode and clean exit."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import CLOCK, COMMAND, LATCHED, SENSOR
from avalon_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from avalon_msgs.msg import ActuatorState, AisReport, Heartbeat, Route, SimTruth, Wind
from avalon_msgs.srv import InjectFault
from avalon_sim.core import ActuatorCommand, config_path, load_scenario, run_closed_loop
from rosutil import ROOT, Processes, ros_node, spin_until, wait_until

DT = 0.02  # physics step of the scenarios used here


def command_at(t: float) -> ActuatorCommand:
    """A controller that depends only on time (so ROS and closed loop see the same inputs)."""
    r = 0.2 * math.sin(0.5 * t)
    return ActuatorCommand(r, r, 1.2)


def grid_time(stamp: Any) -> float:
    """Sim time of a stamp, recomputed exactly as the core does (ticks * dt)."""
    return round(conv.from_stamp(stamp) / DT) * DT


class Harness:
    """Test-side node: a time-based stand-in sailor answering every imu/data sample, plus
    recorders for every simulator topic."""

    def __init__(self, node: Any, answer: bool = True) -> None:
        self.node = node
        self.truth: list[SimTruth] = []
        self.topics: dict[str, list[Any]] = {
            k: [] for k in ("fix", "vel", "imu", "wind", "act", "ais", "route")
        }
        self.clock = -1.0
        self.cmd_pub = node.create_publisher(ActuatorCommandMsg, "control/actuators", COMMAND)
        self.answer = answer
        node.create_subscription(Imu, "imu/data", self._on_imu, SENSOR)
        node.create_subscription(SimTruth, "sim/truth", self.truth.append, COMMAND)
        node.create_subscription(NavSatFix, "gps/fix", self.topics["fix"].append, SENSOR)
        node.create_subscription(TwistStamped, "gps/vel", self.topics["vel"].append, SENSOR)
        node.create_subscription(Wind, "wind/apparent", self.topics["wind"].append, SENSOR)
        node.create_subscription(ActuatorState, "actuators/state", self.topics["act"].append, SENSOR)
        node.create_subscription(AisReport, "ais/report", self.topics["ais"].append, SENSOR)
        node.create_subscription(Route, "mission/route", self.topics["route"].append, LATCHED)
        node.create_subscription(Clock, "/clock", self._on_clock, CLOCK)

    def _on_clock(self, msg: Clock) -> None:
        self.clock = conv.from_stamp(msg.clock)

    def _on_imu(self, msg: Imu) -> None:
        self.topics["imu"].append(msg)
        if self.answer:
            c = command_at(grid_time(msg.header.stamp))
            out = ActuatorCommandMsg(rudder_left=c.rudder_left, rudder_right=c.rudder_right, sail=c.sail)
            out.header.stamp = msg.header.stamp
            self.cmd_pub.publish(out)


def run_node(procs: Processes, pkg: str, exe: str, *ros_args: str, log: Path) -> subprocess.Popen:
    """Start an installed node through scripts/avalon run (like `ros2 run`)."""
    return procs.start([str(ROOT / "scripts" / "avalon"), "run", pkg, exe, "--ros-args", *ros_args], log=log)


def in_window(msgs: list[Any], lo: float, hi: float) -> list[Any]:
    return [m for m in msgs if lo - 1e-6 <= conv.from_stamp(m.header.stamp) < hi - 1e-6]


def faulted_scenario(tmp_path: Path) -> Path:
    d = yaml.safe_load(config_path("short").read_text())
    d["traffic"]["ships"].append(
        {
            "mmsi": 227000002,
            "name": "FAST",
            "class": "A",
            "course_deg": 180.0,
            "speed_kn": 25.0,
            "start": {"x_m": 800.0, "y_m": 50.0},
        }
    )  # 2 s reports
    d["faults"] = [
        {"kind": "freeze", "target": "gps_fix", "start_s": 2.0, "duration_s": 2.0},
        {"kind": "dropout", "target": "gps_vel", "start_s": 2.0, "duration_s": 2.0},
        {"kind": "zero", "target": "wind", "start_s": 2.0, "duration_s": 2.0},
        {
            "kind": "random_walk",
            "target": "imu",
            "start_s": 2.0,
            "duration_s": 2.0,
            "params": {"fields": ["heading"], "scale": 2.0},
        },
        {"kind": "rudder_blocked", "target": "rudder_left", "start_s": 2.0, "params": {"angle_deg": 15.0}},
    ]
    p = tmp_path / "faulted.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def run_lockstep(procs: Processes, scenario: Path, duration: float, tmp_path: Path, tag: str) -> Harness:
    with ros_node(f"harness_{tag}") as (node, ex):
        h = Harness(node)
        sim = run_node(
            procs,
            "avalon_sim",
            "simulator",
            "-p",
            f"scenario:={scenario}",
            "-p",
            "mode:=lockstep",
            "-p",
            f"duration_s:={duration}",
            "-p",
            "exit_at_end:=true",
            "-p",
            "lockstep_timeout_s:=5.0",
            log=tmp_path / f"sim_{tag}.log",
        )
        n = int(round(duration / 0.1))
        spin_until(ex, lambda: len(h.truth) >= n or sim.poll() is not None, timeout_s=60.0)
        spin_until(ex, lambda: len(h.truth) >= n, timeout_s=1.0)  # anything still in flight
        ok = len(h.truth) >= n
        assert ok, (
            f"got {len(h.truth)} of {n} truth messages; "
            f"log: {(tmp_path / f'sim_{tag}.log').read_text()[-2000:]}"
        )
        assert sim.wait(15.0) == 0  # exit_at_end: a clean exit
        spin_until(ex, lambda: h.clock >= duration - 1e-6, timeout_s=2.0)
    return h


def test_lockstep_equals_closed_loop_and_is_deterministic_under_load(procs, tmp_path) -> None:
    scenario = faulted_scenario(tmp_path)
    duration = 8.0
    first = run_lockstep(procs, scenario, duration, tmp_path, "a")
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
    try:
        second = run_lockstep(procs, scenario, duration, tmp_path, "b")
    finally:
        burner.kill()
        burner.wait(5.0)

    def key(m: SimTruth) -> tuple:
        return (
            m.step,
            m.x,
            m.y,
            m.heading,
            m.u,
            m.v,
            m.yaw_rate,
            m.heel,
            m.rudder_left,
            m.rudder_right,
            m.sail,
            tuple(m.force_total),
            m.true_wind_speed,
        )

    assert [m.lockstep_timeouts for m in first.truth][-1] == 0
    assert [key(m) for m in first.truth] == [key(m) for m in second.truth]  # busy core: same run

    # the ROS graph in lockstep gives the closed loop's trajectory, bit for bit
    tr = run_closed_loop(load_scenario(scenario), lambda t, r: command_at(t), duration_s=duration)
    assert len(first.truth) == len(tr) - 1
    for i, m in enumerate(first.truth, start=1):
        assert conv.from_stamp(m.header.stamp) == pytest.approx(tr.t[i], abs=1e-9)
        assert (m.x, m.y, m.heading, m.u, m.v, m.yaw_rate, m.heel) == (
            tr.x[i],
            tr.y[i],
            tr.heading[i],
            tr.u[i],
            tr.v[i],
            tr.yaw_rate[i],
            tr.heel[i],
        )
        assert (m.rudder_left, m.rudder_right, m.sail) == (tr.rudder_left[i], tr.rudder_right[i], tr.sail[i])

    # each fault shows on its topic (faults active over [2, 4) s)
    t = first.topics
    frozen = in_window(t["fix"], 2.0, 4.0)
    assert len(frozen) >= 8 and len({(f.latitude, f.longitude) for f in frozen}) == 1
    assert len({(f.latitude, f.longitude) for f in in_window(t["fix"], 4.0, 8.0)}) > 5
    assert (
        in_window(t["vel"], 0.0, 2.0) and not in_window(t["vel"], 2.0, 4.0) and in_window(t["vel"], 4.0, 8.0)
    )
    zeros = in_window(t["wind"], 2.0, 4.0)
    assert zeros and all(w.angle == 0.0 and w.speed == 0.0 for w in zeros)
    headings = [conv.imu_to_attitude(m).heading for m in in_window(t["imu"], 2.0, 4.0)]
    jumps = [abs(math.remainder(b - a, 2 * math.pi)) for a, b in zip(headings, headings[1:], strict=False)]
    assert max(jumps) > 0.2
    stuck = in_window(t["act"], 2.1, 8.0)
    assert stuck and all(abs(s.rudder_left - math.radians(15.0)) < 0.02 for s in stuck)
    assert max(abs(s.rudder_left_target) for s in stuck) > 0.1
    assert t["ais"] and t["route"] and len(t["route"][-1].waypoints) == 1


def call(ex: Any, client: Any, req: InjectFault.Request) -> InjectFault.Response:
    fut = client.call_async(req)
    assert spin_until(ex, fut.done, timeout_s=10.0)
    return fut.result()


def test_runtime_fault_injection_and_node_kill(procs, tmp_path) -> None:
    victim = run_node(
        procs, "avalon_common", "dummy_node", "-r", "__node:=victim", log=tmp_path / "victim.log"
    )
    with ros_node("harness_inject") as (node, ex):
        h = Harness(node)
        beats: set[str] = set()
        node.create_subscription(Heartbeat, "heartbeat", lambda m: beats.add(m.node_name), COMMAND)
        run_node(
            procs,
            "avalon_sim",
            "simulator",
            "-p",
            "scenario:=short",
            "-p",
            "mode:=lockstep",
            "-p",
            "duration_s:=600.0",
            log=tmp_path / "sim.log",
        )
        client = node.create_client(InjectFault, "sim/inject_fault")
        assert client.wait_for_service(timeout_sec=20.0)
        assert spin_until(ex, lambda: len(h.truth) >= 10 and "/victim" in beats, timeout_s=30.0)

        resp = call(
            ex,
            client,
            InjectFault.Request(
                kind=InjectFault.Request.KIND_ZERO, target="imu", start=math.nan, duration=0.0, value=math.nan
            ),
        )
        assert resp.success, resp.message
        n0 = len(h.topics["imu"])
        assert spin_until(ex, lambda: len(h.topics["imu"]) >= n0 + 5, timeout_s=10.0)
        later = h.topics["imu"][n0 + 2 :]
        assert all(m.linear_acceleration.z == 0.0 and m.angular_velocity.z == 0.0 for m in later)

        resp = call(
            ex,
            client,
            InjectFault.Request(
                kind=InjectFault.Request.KIND_RUDDER_BLOCKED,
                target="rudder_left",
                start=math.nan,
                duration=0.0,
                value=0.25,
            ),
        )
        assert resp.success and resp.fault_id > 0
        n1 = len(h.topics["act"])
        assert spin_until(ex, lambda: len(h.topics["act"]) >= n1 + 10, timeout_s=10.0)
        assert all(abs(s.rudder_left - 0.25) < 0.02 for s in h.topics["act"][n1 + 2 :])

        resp = call(
            ex,
            client,
            InjectFault.Request(
                kind=InjectFault.Request.KIND_CLEAR, target="", start=math.nan, duration=0.0, value=math.nan
            ),
        )
        assert resp.success and "2 fault" in resp.message
        n2 = len(h.topics["imu"])
        assert spin_until(ex, lambda: len(h.topics["imu"]) >= n2 + 5, timeout_s=10.0)
        assert all(m.linear_acceleration.z > 9.0 for m in h.topics["imu"][n2 + 2 :])

        bad = call(
            ex,
            client,
            InjectFault.Request(
                kind=InjectFault.Request.KIND_FREEZE,
                target="sonar",
                start=math.nan,
                duration=1.0,
                value=math.nan,
            ),
        )
        assert not bad.success and "sonar" in bad.message

        resp = call(
            ex,
            client,
            InjectFault.Request(
                kind=InjectFault.Request.KIND_NODE_KILL,
                target="victim",
                start=math.nan,
                duration=0.0,
                value=math.nan,
            ),
        )
        assert resp.success
        assert wait_until(lambda: victim.poll() is not None, timeout_s=10.0)
        assert victim.returncode == -9  # SIGKILL, like a crash
        assert h.truth[-1].lockstep_timeouts == 0


def test_time_factor_mode_advances_without_a_controller(procs, tmp_path) -> None:
    with ros_node("harness_paced") as (node, ex):
        h = Harness(node, answer=False)  # paced modes wait for nobody
        sim = run_node(
            procs,
            "avalon_sim",
            "simulator",
            "-p",
            "scenario:=short",
            "-p",
            "mode:=time_factor",
            "-p",
            "time_factor:=20.0",
            "-p",
            "duration_s:=3600.0",
            log=tmp_path / "sim.log",
        )
        assert spin_until(ex, lambda: len(h.truth) >= 20 or sim.poll() is not None, timeout_s=30.0)
        assert sim.poll() is None and len(h.truth) >= 20
        stamps = [conv.from_stamp(m.header.stamp) for m in h.truth]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        assert h.clock > 0.0 and h.truth[-1].lockstep_timeouts == 0
        assert h.truth[-1].real_time_factor > 0.0


def test_bad_scenario_fails_with_one_line(procs, tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("origin: {lat_deg: 46.5, lon_deg: -4.0}\nroute: {waypoints: [{x_m: 1}]}\n")
    log = tmp_path / "sim.log"
    sim = run_node(procs, "avalon_sim", "simulator", "-p", f"scenario:={bad}", log=log)
    assert sim.wait(20.0) == 2
    text = log.read_text()
    assert "route.waypoints[0].y_m: missing required key" in text and "Traceback" not in text
