"""The batch stack is the ROS graph: the same scenario sailed by `avalon sim` (six processes,
lockstep) and by StackController in one process gives the same sim/truth, bit for bit."""

from __future__ import annotations

import yaml

from avalon_tools.core.evaluation import batch_against_graph, load_scenario_dict
from rosutil import run_avalon


def _sim(scenario: str, run_dir, duration_s: float) -> str:
    return run_avalon(
        ["sim", "--scenario", scenario, "--duration", str(duration_s), "--run-dir", str(run_dir)]
    )


def test_batch_run_equals_the_graph_run_with_a_blocked_rudder_and_an_imu_fault(tmp_path):
    """The shortened default mission (crossing ship, avoidance on) with the right rudder
    blocked at 8 deg from 10 s and the IMU frozen from 20 s: every period's boat state of
    the batch run equals the graph's sim/truth exactly."""
    data = load_scenario_dict("default_short")
    data["faults"] = [
        {"kind": "rudder_blocked", "target": "rudder_right", "start_s": 10.0, "params": {"angle_deg": 8.0}},
        {"kind": "freeze", "target": "imu", "start_s": 20.0, "duration_s": 10.0},
    ]
    path = tmp_path / "faults.yaml"
    path.write_text(yaml.safe_dump(data))
    out = _sim(str(path), tmp_path / "run", 35.0)
    assert "lockstep timeouts 0" in out, out[-3000:]
    diff = batch_against_graph(path, tmp_path / "run" / "bag")
    assert diff.periods >= 300, diff
    assert diff.max_abs == 0.0, f"{diff.field} differs first at t={diff.t_first} s: {diff.per_field}"
