"""The main job end to end: `avalon sim` on the shortened default scenario, through the
launcher (one process per node, lockstep), recording a bag and writing the plot."""

from __future__ import annotations

import os
import signal
import subprocess

import pytest
from rosbags.highlevel import AnyReader

from rosutil import ROOT

pytestmark = pytest.mark.heavy

AVALON = str(ROOT / "scripts" / "avalon")


def _start_sim(args: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [AVALON, "sim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        env=env,
    )


def _finish(p: subprocess.Popen, timeout_s: float, what: str) -> tuple[int, str]:
    try:
        out, _ = p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired as err:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        raise AssertionError(f"{what}:\n" + out[-3000:]) from err
    return p.returncode, out


def _run_sim(args: list[str], timeout_s: float, what: str = "avalon sim did not finish"):
    """Run `avalon sim ARGS` in its own session; (returncode, output). Killed, with the output
    in the assertion, if it runs past ``timeout_s``."""
    return _finish(_start_sim(args), timeout_s, what)


def test_sim_short_default_scenario_end_to_end(tmp_path):
    run_dir = tmp_path / "run"
    code, out = _run_sim(
        ["--scenario", "default_short", "--run-dir", str(run_dir), "--wall-timeout", "400"], 480
    )
    summary = out[out.find("=== summary ===") :]
    assert code == 0, out[-4000:]
    assert "mission      : COMPLETED (2/2 marks)" in summary
    assert "COLLISION" not in summary
    assert "fault        : freeze on gps at 100 s: detected after" in summary
    assert "mark 1/2 reached" in out and "fault detected  gps" in out
    assert "] mark 1/2 M1: " in out and " m, finish " in out  # the progress line's distances
    assert "manoeuvres   : " in summary
    bag = run_dir / "bag"
    assert (bag / "metadata.yaml").is_file()
    with AnyReader([bag]) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    for topic in (
        "/sim/truth",
        "/gps/fix",
        "/imu/data",
        "/control/actuators",
        "/nav/heading_cmd",
        "/health/status",
        "/ais/report",
        "/mission/status",
    ):
        assert topics.get(topic, 0) > 0, f"{topic} missing from the bag: {sorted(topics)}"
    plot = run_dir / "course.png"
    assert plot.is_file() and plot.stat().st_size > 20_000
    assert (run_dir / "logs" / "sailor.log").is_file()


def test_sim_ending_at_its_duration_stops_the_run_and_is_not_restarted(tmp_path):
    """--duration shorter than the mission: the simulator ends the run, says so in its last
    heartbeat, the health monitor does not restart it and `avalon sim` reports at once."""
    run_dir = tmp_path / "run"
    code, out = _run_sim(
        [
            "--scenario",
            "default_short",
            "--duration",
            "30",
            "--no-record",
            "--run-dir",
            str(run_dir),
            "--wall-timeout",
            "200",
        ],
        260,
        "avalon sim did not stop at the end of its duration",
    )
    summary = out[out.find("=== summary ===") :]
    assert code == 1, out[-4000:]  # the mission was not completed
    assert "mission      : NOT completed (0/2 marks)" in summary
    assert "sim time     : 0:00:30 (30 s)" in summary
    assert "lockstep timeouts 0" in summary
    console = (run_dir / "launcher-console.log").read_text()
    assert "restarting simulator" not in console, console[-3000:]
    sim_log = (run_dir / "logs" / "simulator.log").read_text()
    assert sim_log.count("run complete at t=30.00 s") == 1 and sim_log.count("simulator: scenario") == 1


def _sim_args(run_dir, duration_s) -> list[str]:
    return [
        "--scenario",
        "default_short",
        "--duration",
        str(duration_s),
        "--run-dir",
        str(run_dir),
        "--wall-timeout",
        "200",
    ]


def _read_series(run_dir) -> dict[str, dict[float, tuple]]:
    series: dict[str, dict[float, tuple]] = {
        "/control/actuators": {},
        "/nav/heading_cmd": {},
        "/sim/truth": {},
    }
    with AnyReader([run_dir / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic in series]
        for conn, _t, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            stamp = round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 3)
            if conn.topic == "/control/actuators":
                value = (m.rudder_left, m.rudder_right, m.sail)
            elif conn.topic == "/nav/heading_cmd":
                value = (m.heading, m.maneuver)
            else:
                value = (m.x, m.y, m.heading, m.u, m.v, m.yaw_rate, m.heel)
            series[conn.topic][stamp] = value
    return series


def _run_and_read(run_dir, duration_s):
    _code, out = _run_sim(_sim_args(run_dir, duration_s), 260)
    assert "lockstep timeouts 0" in out, out[-3000:]
    return _read_series(run_dir)


def _run_together_and_read(run_dirs, duration_s):
    """Several `avalon sim` runs started at once, as a user would in two terminals (no
    ROS_DOMAIN_ID set): each must pick a domain of its own."""
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    procs = [_start_sim(_sim_args(d, duration_s), env) for d in run_dirs]
    outs = [_finish(p, 300, "a concurrent avalon sim did not finish")[1] for p in procs]
    domains = set()
    for out in outs:
        assert "lockstep timeouts 0" in out, out[-3000:]
        assert "(a free domain)" in out, out[:2000]
        domains.add(out.split("ROS domain ", 1)[1].split()[0])
    assert len(domains) == len(run_dirs), f"runs shared a domain: {outs[0][:500]}"
    return [_read_series(d) for d in run_dirs]


def _assert_same(a, b, what: str) -> None:
    for topic in a:
        common = sorted(s for s in set(a[topic]) & set(b[topic]) if 1.0 <= s <= 39.0)
        # under load a run's recorder can join a topic a few seconds late (CI: 4.2 s), so
        # most, not all, periods are in both bags; every one that is must be equal
        assert len(common) >= 0.8 * (38 / (0.2 if topic == "/nav/heading_cmd" else 0.1)), topic
        diff = [s for s in common if a[topic][s] != b[topic][s]]
        assert not diff, (
            f"{what}: {topic} differs first at t={diff[0]}: {a[topic][diff[0]]} vs {b[topic][diff[0]]}"
        )


def test_lockstep_runs_are_identical_alone_and_side_by_side(tmp_path):
    """Deterministic lockstep: the same scenario and seed through six processes gives the
    same commands and the same trajectory, bit for bit, in every period (the bag's first
    and last second are left out: the recorder starts and stops around the run). Two runs
    started at once each take a private DDS domain, so neither hears the other: both give
    exactly what the run alone gave (in one domain, each would get the other's sensors)."""
    alone = _run_and_read(tmp_path / "alone", 40)
    b, c = _run_together_and_read([tmp_path / "b", tmp_path / "c"], 40)
    _assert_same(alone, b, "first of two side-by-side runs vs the run alone")
    _assert_same(alone, c, "second of two side-by-side runs vs the run alone")
