"""Acceptance: record 10 min of simulated sailing with `avalon launch PROFILE --record DIR`.

The simulator runs 600 s of sim time at 20x (about 30 s wall) next to the sailor; the
recorder of the launch records every topic. Nothing the publishers sent may be missing:
the publishers' own counters (SimTruth.step, Heartbeat.sequence per node) and the
simulator's fixed-period stamps must run without a gap. The bag must read with rosbags
and with the mcap library, `bag info` must count what is in it, and playing a slice back
must give the recorded topic rates.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from avalon_common.core.typestore import deserialize_lenient
from avalon_tools.core.bagio import read_info
from avalon_tools.core.resolve import ResolveError, resolve_executable
from rosutil import Processes, ros_node, spin_until, wait_until

CLI = [sys.executable, "-m", "avalon_tools.cli"]
SIM_S = 600.0
FACTOR = 20.0
PERIODIC = ("/sim/truth", "/clock", "/imu/data", "/gps/fix", "/gps/vel", "/actuators/state", "/wind/apparent")


def _have(pkg: str, exe: str) -> bool:
    try:
        resolve_executable(pkg, exe)
        return True
    except ResolveError:
        return False


pytestmark = [
    pytest.mark.heavy,
    pytest.mark.skipif(
        not _have("avalon_sim", "simulator"),
        reason="needs the avalon_sim simulator executable (scripts/setup)",
    ),
]


def _profile(path: Path) -> Path:
    nodes = [
        {
            "name": "simulator",
            "package": "avalon_sim",
            "executable": "simulator",
            "respawn": False,
            "parameters": {
                "mode": "time_factor",
                "time_factor": FACTOR,
                "duration_s": SIM_S,
                "exit_at_end": True,
            },
        }
    ]
    if _have("avalon_control", "sailor"):
        nodes.append({"name": "sailor", "package": "avalon_control", "executable": "sailor"})
    path.write_text(yaml.safe_dump({"use_sim_time": True, "restart": {"max_restarts": 0}, "nodes": nodes}))
    return path


def _read(bag: Path) -> tuple[dict[str, int], dict[str, list[float]], list[int], dict[str, list[int]]]:
    counts: dict[str, int] = defaultdict(int)
    stamps: dict[str, list[float]] = defaultdict(list)
    steps: list[int] = []
    beats: dict[str, list[int]] = defaultdict(list)
    with AnyReader(
        [bag], default_typestore=get_typestore(Stores.EMPTY)
    ) as r:  # only the bag's own definitions
        for c, _, d in r.messages():
            counts[c.topic] += 1
            m = deserialize_lenient(r.typestore, d, c.msgtype)
            if c.topic == "/clock":
                stamps[c.topic].append(m.clock.sec + m.clock.nanosec * 1e-9)
            elif c.topic in PERIODIC:
                stamps[c.topic].append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
            if c.topic == "/sim/truth":
                steps.append(m.step)
            elif c.topic == "/heartbeat":
                beats[m.node_name].append(m.sequence)
    return dict(counts), stamps, steps, beats


def test_record_ten_minutes_of_sim(tmp_path: Path) -> None:
    procs = Processes()
    bag, log = tmp_path / "sim_bag", tmp_path / "launch.log"
    try:
        p = procs.start(
            [
                *CLI,
                "launch",
                str(_profile(tmp_path / "sim.yaml")),
                "--record",
                str(bag),
                "--run-dir",
                str(tmp_path / "run"),
                "--duration",
                "300",
            ],
            log=log,
        )
        assert wait_until(lambda: "simulator exited" in log.read_text() or p.poll() is not None, 240.0), (
            log.read_text()[-3000:]
        )
        os.killpg(p.pid, signal.SIGINT)
        assert p.wait(60) == 0, log.read_text()[-3000:]
    finally:
        procs.close()
    assert "simulator exited with code 0" in log.read_text()

    info = read_info(bag)
    counts, stamps, steps, beats = _read(bag)
    assert {t.name: t.count for t in info.topics if t.count} == counts, "bag info counts what is in the bag"
    n_mcap = 0
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            n_mcap += sum(1 for _ in make_reader(fh).iter_messages())
    assert n_mcap == info.message_count

    # the publishers' own counters: no message missing from the first recorded to the last
    d = np.diff(steps)
    assert len(d) and (d == d[0]).all(), f"SimTruth.step gaps: {sorted(set(d.tolist()))[:8]}"
    for node, seq in beats.items():
        assert seq == list(range(seq[0], seq[0] + len(seq))), f"heartbeat sequence gap for {node}"
    for topic in PERIODIC:
        t = np.array(stamps[topic])
        gaps = np.diff(t)
        period = float(np.median(gaps))
        assert gaps.max() < 1.5 * period, f"{topic}: a {gaps.max():.2f} s hole in a {period:.2f} s stream"
    truth = np.array(stamps["/sim/truth"])
    assert truth[-1] == pytest.approx(SIM_S) and truth[-1] - truth[0] >= SIM_S - 30.0, "10 min of sim time"

    # playing a slice back gives the recorded topic rates
    # a slice from 5 s after the sensors started (bag time is sim time: before the recorder's
    # first /clock it stamps 0, e.g. the latched route)
    dur_s = 8.0
    recorded: dict[str, list[float]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as r:
        first_imu = next(ts for c, ts, _ in r.messages() if c.topic == "/imu/data" and ts > 0)
        t0 = first_imu + 5 * 10**9
        offset_s = (t0 - r.start_time) / 1e9
        for c, ts, _ in r.messages():
            if t0 <= ts < t0 + int(dur_s * 1e9) and c.topic in ("/imu/data", "/sim/truth", "/gps/fix"):
                recorded.setdefault(c.topic, []).append(ts * 1e-9)
    assert all(len(v) >= 20 for v in recorded.values()) and len(recorded) == 3, {
        k: len(v) for k, v in recorded.items()
    }
    got: dict[str, list[float]] = defaultdict(list)
    from sensor_msgs.msg import Imu, NavSatFix

    from avalon_msgs.msg import SimTruth

    procs = Processes()
    try:
        with ros_node("sim_bag_replay") as (node, ex):
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
            for topic, cls in (("/imu/data", Imu), ("/sim/truth", SimTruth), ("/gps/fix", NavSatFix)):
                node.create_subscription(
                    cls, topic, lambda _m, _t=topic: got[_t].append(time.monotonic()), qos
                )
            play = procs.start(
                [
                    *CLI,
                    "bag",
                    "play",
                    str(bag),
                    "--topics",
                    "/imu/data",
                    "/sim/truth",
                    "/gps/fix",
                    "--start-offset",
                    str(offset_s),
                    "--playback-duration",
                    str(dur_s),
                    "--wait-for-subscribers",
                    "30",
                    "--delay",
                    "1.0",
                ],
                log=tmp_path / "play.log",
            )
            assert spin_until(ex, lambda: play.poll() is not None, 90.0)
            spin_until(ex, lambda: all(len(got[t]) >= len(v) for t, v in recorded.items()), 5.0)
    finally:
        procs.close()
    for topic, ts in recorded.items():
        rate_bag = (len(ts) - 1) / (ts[-1] - ts[0])
        rx = got[topic]
        assert len(rx) >= 0.95 * len(ts), f"{topic}: {len(rx)} of {len(ts)} played messages arrived"
        rate_play = (len(rx) - 1) / (rx[-1] - rx[0])
        assert rate_play == pytest.approx(rate_bag, rel=0.15), topic
    assert re.search(r"Published \d+ messages", (tmp_path / "play.log").read_text())
