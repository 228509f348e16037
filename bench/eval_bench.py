"""Benchmarks measured on the batch simulator with the full stack's cores (avalon_tools.core.evaluation)."""

from __future__ import annotations

import functools

from bench.registry import benchmark


@functools.cache
def _ev():
    from avalon_tools.core import evaluation

    return evaluation


@functools.cache
def _blocked() -> dict:
    return _ev().blocked_rudder_course()


@benchmark("nav.upwind_vmg_ratio", unit="ratio", goal=">= 0.95")
def upwind_vmg_ratio() -> float:
    """2 km dead-upwind leg, 12 kn with gusts and waves: achieved VMG / polar best VMG."""
    return _ev().upwind_leg()["ratio"]


@benchmark("nav.upwind_vmg_ratio_baseline45", unit="ratio", goal="(baseline)")
def upwind_vmg_ratio_baseline45() -> float:
    """The same leg with the ArduPilot-style navigator: fixed 45 deg, 10 m corridor."""
    return _ev().upwind_leg(baseline=True)["ratio"]


@benchmark("nav.course_time_ratio", unit="ratio", goal="<= 1.10")
def course_time_ratio() -> float:
    """Default 4-mark course (no traffic/faults): sailed time / polar-optimal estimate."""
    return _ev().course_time()["ratio"]


@benchmark("health.false_alarms_1h", unit="count", goal="0")
def health_false_alarms_1h() -> float:
    """One hour of nominal sailing (laps of the default course) with gusts, waves, current."""
    return _ev().nominal_false_alarms(duration_s=3600.0)["false_alarms"]


@benchmark("health.blocked_rudder_course_done", unit="bool", goal="1")
def health_blocked_rudder_course_done() -> float:
    """Right rudder blocked at +10 deg at t = 300 s on the 4-mark course: 1 if completed."""
    return _blocked()["completed"]


@benchmark("health.blocked_rudder_detect_s", unit="s", goal="<= 2")
def health_blocked_rudder_detect_s() -> float:
    return _blocked()["detect_delay_s"]


@benchmark("health.sim_delay_zero_s", unit="s", goal="<= 1 sample (0.2 s at 5 Hz GPS)")
def health_sim_delay_zero_s() -> float:
    """GPS zero output injected in the simulator: seconds until the health monitor alarms."""
    return _ev().fault_delay("zero", "gps")


@benchmark("health.sim_delay_jump_s", unit="s", goal="<= 1 sample (0.2 s)")
def health_sim_delay_jump_s() -> float:
    """GPS random walk (wild points) injected in the simulator."""
    return _ev().fault_delay("random_walk", "gps")


@benchmark("health.sim_delay_freeze_s", unit="s", goal="<= 3")
def health_sim_delay_freeze_s() -> float:
    """GPS freeze injected in the simulator while sailing."""
    return _ev().fault_delay("freeze", "gps")


@benchmark("eval.batch_rtf", unit="x real time", goal=">= 500")
def batch_rtf() -> float:
    """The whole batch stack (health, skipper, navigator, avoidance, sailor, simulator) on the
    default mission: sim seconds per wall second, median of 3 runs."""
    import statistics
    import time

    from avalon_sim.core.scenario import config_path, load_scenario

    sc = load_scenario(config_path("default"))
    rates = []
    for _ in range(3):
        t0 = time.perf_counter()
        res = _ev().run(sc, stop_when_done=True)
        wall = time.perf_counter() - t0
        sim_s = float(res.trajectory.arrays["t"][-1])
        rates.append(sim_s / wall)
    return statistics.median(rates)


@benchmark("eval.batch_graph_max_abs_diff", unit="m | rad | m/s", goal="0")
def batch_graph_max_abs_diff() -> float:
    """The default mission sailed by `avalon sim` (the ROS graph in lockstep) and by the batch
    stack: the largest difference of any sim/truth state field over every period."""
    import subprocess
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [str(root / "scripts" / "avalon"), "sim", "--scenario", "default", "--run-dir", tmp],
            check=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            timeout=1800,
        )
        return _ev().batch_against_graph("default", Path(tmp) / "bag").max_abs


BENCH_CAMPAIGN = {
    "name": "bench",
    "seed": 11,
    "families": [
        {
            "name": "short_legs",
            "runs": 32,
            "params": {
                "leg_m": 150.0,
                "twa_deg": {"uniform": [50, 130]},
                "wind_kn": {"uniform": [6, 20]},
                "waves_m": {"uniform": [0, 1.5]},
                "ships": {"integers": [0, 2]},
                "fault": {"choice": ["none", "gps_freeze", "imu_freeze", "rudder_blocked"]},
                "fault_time_s": {"uniform": [5, 15]},
                "max_duration_s": 150.0,
            },
        }
    ],
}


@functools.cache
def _campaign_rates() -> tuple[float, float]:
    """Runs per minute of the same 32-run campaign on a LocalCluster of 1 and of 2 workers,
    from the submission to the last result (cluster start-up and shutdown left out, each
    worker's first import and the last run's tail kept in)."""
    import tempfile

    from avalon_tools.campaign_runner import run_campaign
    from avalon_tools.core.campaign import parse_campaign

    rates = []
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            rep = run_campaign(parse_campaign(BENCH_CAMPAIGN), tmp, workers=workers, progress=None)
        rates.append(60.0 * rep.ran / rep.runs_wall_s)
    return rates[0], rates[1]


@benchmark("eval.campaign_runs_per_min_1w", unit="runs/min", goal="(reference)")
def campaign_runs_per_min_1w() -> float:
    """32 runs (150 m legs, ships, faults, ~3 CPU s each) on a LocalCluster of 1 worker process."""
    return _campaign_rates()[0]


@benchmark("eval.campaign_runs_per_min_2w", unit="runs/min", goal="(2 x the 1-worker rate)")
def campaign_runs_per_min_2w() -> float:
    """The same campaign on 2 worker processes."""
    return _campaign_rates()[1]


@benchmark("eval.campaign_scaling_2w", unit="ratio", goal=">= 1.8")
def campaign_scaling_2w() -> float:
    """Runs per minute on 2 workers / on 1 worker, same campaign, same bench run."""
    one, two = _campaign_rates()
    return two / one


@functools.cache
def _maneuvers(header_min_board_s: float | None = None) -> dict:
    import dataclasses

    from avalon_nav.core.navigator import NavigatorParams

    nav = NavigatorParams.tuned()
    if header_min_board_s is not None:
        nav = dataclasses.replace(nav, header_min_board_s=header_min_board_s)
    return _ev().maneuver_suite(navigator=nav)


@benchmark("nav.tack_loss_m", unit="m", goal="(reference; lower is better)")
def tack_loss_m() -> float:
    """Median distance lost per tack on the 2 km upwind leg (seeds 1-3) against sailing the
    polar's best VMG for the tack's duration (avalon_tools.core.maneuvers)."""
    return _maneuvers()["tack_loss_m"]


@benchmark("nav.failed_tacks", unit="count", goal="0")
def failed_tacks() -> float:
    """Tacks undone (reversed, or tacked back within 60 s with no wind shift and no mark
    rounded) over the upwind legs (seeds 1-3), the 4-mark course and the default mission."""
    return _maneuvers()["failed_tacks"]


@benchmark("nav.failed_tacks_without_board_rule", unit="count", goal="(peer: header_min_board_s = 0)")
def failed_tacks_without_board_rule() -> float:
    """The same suite with header tacks allowed whatever the lifted board's length."""
    return _maneuvers(0.0)["failed_tacks"]
