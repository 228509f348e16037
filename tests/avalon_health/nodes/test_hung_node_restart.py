"""End to end: the launcher supervises the health_monitor and a dummy node; the dummy is
SIGSTOPped (alive but silent, which the launcher cannot see). The monitor must report it
hung and restart it through launcher/restart_node; a new process then heartbeats and the
monitor reports it alive again. The bounds are hang guards, not timing requirements (the
timing is bench/health_bench.py: health.delay_dead_node_s, health.restart_s)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from avalon_common.ros.qos import COMMAND
from avalon_msgs.msg import HealthStatus, Heartbeat
from rosutil import ROOT, ros_node, spin_until, stop_group


def process_state(pid: int) -> str | None:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


@pytest.fixture
def stack(tmp_path):
    profile = tmp_path / "profile.yaml"
    profile.write_text(
        yaml.safe_dump(
            {
                "nodes": [
                    {
                        "name": "health_monitor",
                        "package": "avalon_health",
                        "executable": "health_monitor",
                        "parameters": {
                            "rate_hz": 10.0,
                            "sensors": [""],
                            "use_model": False,
                            "expected_nodes": ["victim"],
                            "restart_grace_s": 20.0,
                        },
                    },
                    {
                        "name": "victim",
                        "package": "avalon_common",
                        "executable": "dummy_node",
                        "respawn": False,
                    },
                ]
            }
        )
    )
    proc = subprocess.Popen(
        [str(ROOT / "scripts" / "avalon"), "launch", str(profile), "--run-dir", str(tmp_path / "run")],
        stdout=open(tmp_path / "launcher.out", "wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    stopped: list[int] = []
    try:
        yield tmp_path / "run", stopped
    finally:
        for pid in stopped:  # never leave a stopped process behind
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        stop_group(proc, 15.0)


def test_sigstopped_node_is_reported_hung_and_restarted_by_the_monitor(stack):
    run_dir, stopped = stack
    with ros_node("hung_test") as (node, ex):
        beats: list[tuple[float, int]] = []
        status: list[HealthStatus] = []

        def on_beat(msg: Heartbeat) -> None:
            if msg.node_name == "/victim":
                beats.append((time.monotonic(), int(msg.pid)))

        node.create_subscription(Heartbeat, "heartbeat", on_beat, COMMAND)
        node.create_subscription(HealthStatus, "health/status", status.append, COMMAND)

        def victim():
            st = status[-1] if status else None
            return next((n for n in st.nodes if n.name == "victim"), None) if st else None

        log = lambda: (run_dir / "launcher.log").read_text() if (run_dir / "launcher.log").exists() else ""  # noqa: E731
        assert spin_until(ex, lambda: beats and victim() is not None and victim().alive, 60.0), log()
        old_pid = beats[-1][1]
        assert victim().restarts_requested == 0
        os.kill(old_pid, signal.SIGSTOP)
        stopped.append(old_pid)
        t_stop = time.monotonic()

        assert spin_until(ex, lambda: victim().hung, 15.0), (victim(), log())
        assert not victim().alive and victim().level == HealthStatus.LEVEL_ERROR
        assert spin_until(ex, lambda: any(t > t_stop and p != old_pid for t, p in beats), 30.0), log()
        new_pid = next(p for t, p in beats if t > t_stop and p != old_pid)
        assert spin_until(ex, lambda: victim().alive and not victim().hung, 15.0), victim()
        # one request normally; on a loaded machine the monitor may retry once (back-off)
        # before the new process's first heartbeat is in, which is its documented policy
        assert 1 <= victim().restarts_requested <= 2, (victim(), log())
        # the new process keeps heartbeating; the stopped one was killed, not resumed
        n = len(beats)
        assert spin_until(ex, lambda: len(beats) >= n + 2, 10.0)
        assert {p for t, p in beats[n:]} == {new_pid}
        assert process_state(old_pid) in (None, "Z")
    text = log()
    assert "restarting victim on request" in text and "no heartbeat" in text, text
    assert "victim exited" not in text  # the launcher itself never saw it die
