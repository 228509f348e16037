"""Heartbeat countdown counters, dead vs hung, restart policy, back-off and escalation."""

from __future__ import annotations

import os

import pytest

from avalon_health.core.common import HealthError, Level
from avalon_health.core.heartbeats import HeartbeatConfig, HeartbeatMonitor, NodeState, read_proc_state

TICK = 0.1  # 10 Hz monitor
BEAT = 0.5  # 2 Hz heartbeats


class FakeProc:
    """Injectable /proc: pid -> state letter; missing pid = process gone."""

    def __init__(self) -> None:
        self.states: dict[int, str] = {}

    def __call__(self, pid: int) -> str | None:
        return self.states.get(pid)


def run(mon, t0, t1, beating, requests=None, events=None, seq=None, pids=None):
    """Tick at 10 Hz from t0 to t1; nodes in ``beating`` (a callable t -> names) send a
    heartbeat every 0.5 s. Returns (requests, events) lists with times."""
    requests = [] if requests is None else requests
    events = [] if events is None else events
    seq = {} if seq is None else seq
    k0 = round(t0 / TICK)
    k1 = round(t1 / TICK)
    for k in range(k0, k1 + 1):
        t = k * TICK
        if k % round(BEAT / TICK) == 0:
            for name in beating(t):
                seq[name] = seq.get(name, -1) + 1
                events += mon.heartbeat(name, seq[name], t, (pids or {}).get(name))
        req, ev = mon.tick(t)
        requests += req
        events += ev
    return requests, events


def test_dead_node_detected_within_1_5_s_and_restart_requested():
    proc = FakeProc()  # pid 1234 is not in it: the process is gone
    mon = HeartbeatMonitor(HeartbeatConfig(), proc_state=proc)
    kill_t = 10.23
    requests, events = run(mon, 0.0, 20.0, lambda t: ["sailor"] if t < kill_t else [], pids={"sailor": 1234})
    dead = [e for e in events if e.from_state == "alive" and e.to_state == "dead"]
    assert len(dead) == 1
    assert 0.0 < dead[0].t - kill_t <= 1.5
    assert requests and requests[0].node == "sailor" and requests[0].t == dead[0].t
    assert requests[0].attempt == 1


def test_dead_versus_hung_from_proc_state():
    proc = FakeProc()
    proc.states.update({1: "T", 2: "S"})  # 1: SIGSTOPped; 2 alive but silent; 3: gone
    mon = HeartbeatMonitor(proc_state=proc)
    run(mon, 0.0, 5.0, lambda t: ["a", "b", "c"] if t < 2.0 else [], pids={"a": 1, "b": 2, "c": 3})
    st = mon.status()
    assert st["a"].state == NodeState.HUNG and st["a"].proc_state == "T"
    assert st["b"].state == NodeState.HUNG and st["b"].proc_state == "S"
    assert st["c"].state == NodeState.DEAD and st["c"].proc_state is None
    assert all(s.level == Level.ERROR for s in st.values())
    assert all(s.restart_pending for s in st.values())


def test_unknown_pid_silent_node_counts_as_dead():
    mon = HeartbeatMonitor(proc_state=FakeProc())
    run(mon, 0.0, 3.0, lambda t: ["nav"] if t < 1.0 else [])
    assert mon.status()["nav"].state == NodeState.DEAD


def test_healthy_nodes_never_trip_with_jittery_heartbeats():
    mon = HeartbeatMonitor(proc_state=FakeProc())
    # an hour of 2 Hz heartbeats, every 7th one 0.3 s late (gaps up to 0.8 s)
    beats = [(k * BEAT + (0.3 if k % 7 == 0 else 0.0), k) for k in range(7200)]
    events = []
    i = 0
    for j in range(36000):
        t = j * TICK + 0.05
        while i < len(beats) and beats[i][0] <= t:
            events += mon.heartbeat("skipper", beats[i][1], beats[i][0])
            i += 1
        req, ev = mon.tick(t)
        assert not req
        events += ev
    assert mon.status()["skipper"].state == NodeState.ALIVE
    assert [e.to_state for e in events] == ["alive"]


def test_restarted_node_recovers_and_sequence_regression_is_reported():
    mon = HeartbeatMonitor(proc_state=FakeProc())
    seq: dict[str, int] = {}
    requests, events = run(mon, 0.0, 5.0, lambda t: ["imu_driver"] if t < 2.0 else [], seq=seq)
    assert len(requests) == 1
    seq["imu_driver"] = -1  # the relaunched process starts counting again from 0
    seq_before = 40
    mon.nodes["imu_driver"].last_seq = seq_before
    requests, events = run(mon, 5.5, 8.0, lambda t: ["imu_driver"], seq=seq)
    assert any(e.to_state == "restarted" for e in events)
    assert any(e.to_state == "alive" for e in events)
    st = mon.status()["imu_driver"]
    assert st.state == NodeState.ALIVE and st.restarts_observed == 1 and not st.restart_pending
    assert not requests


def test_backoff_then_escalation_after_repeated_failures():
    cfg = HeartbeatConfig(restart_grace_s=2.0, backoff_initial_s=1.0, backoff_factor=2.0, max_failures=3)
    mon = HeartbeatMonitor(cfg, proc_state=FakeProc())
    requests, events = run(mon, 0.0, 40.0, lambda t: ["servo_driver"] if t < 1.0 else [])
    times = [r.t for r in requests]
    # first request at detection, then each retry after grace + back-off 1, 2, 4 s ...
    assert len(times) >= 4
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    assert gaps[0] == pytest.approx(2.0 + 1.0, abs=0.11)
    assert gaps[1] == pytest.approx(2.0 + 2.0, abs=0.11)
    assert gaps[2] == pytest.approx(2.0 + 4.0, abs=0.11)
    failed = [e for e in events if e.to_state == "failed" and e.from_state != "failed"]
    assert len(failed) == 1
    assert mon.failed_nodes() == ["servo_driver"]
    assert mon.status()["servo_driver"].level == Level.ERROR
    # the escalation came with the third failure
    assert failed[0].t == pytest.approx(times[2] + 2.0, abs=0.11)


def test_refused_restart_counts_as_failure():
    mon = HeartbeatMonitor(HeartbeatConfig(max_failures=2), proc_state=FakeProc())
    requests, _ = run(mon, 0.0, 3.0, lambda t: ["avoidance"] if t < 1.0 else [])
    assert len(requests) == 1
    mon.restart_result("avoidance", 3.0, ok=False, message="no such node in profile")
    assert mon.status()["avoidance"].failures == 1
    mon.restart_result("avoidance", 3.1, ok=False)
    assert mon.failed_nodes() == ["avoidance"]
    with pytest.raises(HealthError, match="unknown node"):
        mon.restart_result("nobody", 3.2, ok=True)


def test_crash_loop_escalates():
    # the node comes back after each restart but dies again within stable_s
    cfg = HeartbeatConfig(max_failures=3, stable_s=30.0, backoff_initial_s=0.5)
    mon = HeartbeatMonitor(cfg, proc_state=FakeProc())
    requests: list = []
    events: list = []
    seq: dict[str, int] = {}
    alive_until = [2.0]

    def beating(t):
        return ["navigator"] if t < alive_until[0] else []

    t = 0.0
    while t < 60.0 and not mon.failed_nodes():
        n_req = len(requests)
        run(mon, t, t + 0.5, beating, requests, events, seq)
        t += 0.6
        if len(requests) > n_req:
            alive_until[0] = t + 2.0  # restarted: heartbeats again for 2 s, then dies
    assert mon.failed_nodes() == ["navigator"]
    assert len([e for e in events if e.to_state == "alive"]) >= 3


def test_failed_node_that_comes_back_is_alive_again():
    mon = HeartbeatMonitor(HeartbeatConfig(max_failures=1, restart_grace_s=1.0), proc_state=FakeProc())
    run(mon, 0.0, 4.0, lambda t: ["gps_driver"] if t < 1.0 else [])
    assert mon.failed_nodes() == ["gps_driver"]
    run(mon, 4.1, 5.0, lambda t: ["gps_driver"])
    assert mon.failed_nodes() == [] and mon.status()["gps_driver"].level == Level.OK


def test_expected_node_never_heard_is_stale_after_grace():
    mon = HeartbeatMonitor(
        HeartbeatConfig(startup_grace_ticks=20), expected=["ais_driver"], proc_state=FakeProc()
    )
    for k in range(10):
        mon.tick(k * TICK)
    assert mon.status()["ais_driver"].level == Level.OK
    for k in range(10, 25):
        mon.tick(k * TICK)
    assert mon.status()["ais_driver"].level == Level.STALE
    assert mon.status()["ais_driver"].state == NodeState.UNKNOWN


def test_for_timeout_and_config_validation():
    assert HeartbeatConfig.for_timeout(1.0, 0.1).initial_count == 10
    assert HeartbeatConfig.for_timeout(1.05, 0.1).initial_count == 11
    with pytest.raises(HealthError, match="initial_count"):
        HeartbeatConfig(initial_count=0)
    with pytest.raises(HealthError, match="backoff_factor"):
        HeartbeatConfig(backoff_factor=0.5)
    with pytest.raises(HealthError, match="empty"):
        HeartbeatMonitor().heartbeat("", 0, 0.0)


def test_read_proc_state_of_this_process_and_of_a_missing_one():
    assert read_proc_state(os.getpid()) in ("R", "S", "D")
    assert read_proc_state(2**22 + 12345) is None


def test_finished_node_is_not_restarted_and_alive_again_when_it_comes_back():
    mon = HeartbeatMonitor(HeartbeatConfig(), proc_state=FakeProc())
    requests, events = run(mon, 0.0, 5.0, lambda t: ["simulator"], pids={"simulator": 99})
    events += mon.heartbeat("simulator", 50, 5.05, 99, finished=True)
    assert events[-1].to_state == "finished"
    requests, events = run(mon, 5.1, 30.0, lambda t: [], requests, events)
    assert requests == []  # its silence is the end of the run
    st = mon.status()["simulator"]
    assert st.state == NodeState.FINISHED and st.level == Level.OK and not st.restart_pending
    assert mon.failed_nodes() == []
    # started again (a new run): alive, and watched again
    events += mon.heartbeat("simulator", 0, 30.5, 123)
    assert mon.status()["simulator"].state == NodeState.ALIVE
    requests, events = run(mon, 30.6, 33.0, lambda t: [], requests, events)
    assert [r.node for r in requests] == ["simulator"]
