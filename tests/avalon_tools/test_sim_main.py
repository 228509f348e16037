"""The main job end to end: `avalon sim` on the shortened default scenario, through the
launcher (one process per node, lockstep), recording a bag and writing the plot."""

from __future__ import annotations

import os
import signal
import subprocess

from rosbags.highlevel import AnyReader

from rosutil import ROOT

AVALON = str(ROOT / "scripts" / "avalon")


def _run_sim(args: list[str], timeout_s: float, what: str = "avalon sim did not finish"):
    """Run `avalon sim ARGS` in its own session; (returncode, output). Killed, with the output
    in the assertion, if it runs past ``timeout_s``."""
    p = subprocess.Popen(
        [AVALON, "sim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired as err:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        raise AssertionError(f"{what}:\n" + out[-3000:]) from err
    return p.returncode, out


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


def _run_and_read(run_dir, duration_s):
    _code, out = _run_sim(
        [
            "--scenario",
            "default_short",
            "--duration",
            str(duration_s),
            "--run-dir",
            str(run_dir),
            "--wall-timeout",
            "200",
        ],
        260,
    )
    assert "lockstep timeouts 0" in out, out[-3000:]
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


def test_two_lockstep_runs_of_the_whole_graph_are_identical(tmp_path):
    """Deterministic lockstep: the same scenario and seed through six processes gives the
    same commands and the same trajectory, bit for bit, in every period (the bag's first
    and last second are left out: the recorder starts and stops around the run)."""
    a = _run_and_read(tmp_path / "a", 40)
    b = _run_and_read(tmp_path / "b", 40)
    for topic in a:
        common = sorted(s for s in set(a[topic]) & set(b[topic]) if 1.0 <= s <= 39.0)
        # under load a run's recorder can join a topic a few seconds late (CI: 4.2 s), so
        # most, not all, periods are in both bags; every one that is must be equal
        assert len(common) >= 0.8 * (38 / (0.2 if topic == "/nav/heading_cmd" else 0.1)), topic
        diff = [s for s in common if a[topic][s] != b[topic][s]]
        assert not diff, f"{topic} differs first at t={diff[0]}: {a[topic][diff[0]]} vs {b[topic][diff[0]]}"
