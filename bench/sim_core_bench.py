"""Simulator core benchmark: closed loop without ROS. Run: `scripts/avalon bench` or
`.venv/bin/python -m bench.sim_core_bench` from the repo root."""

from __future__ import annotations

import statistics
import time

from bench.registry import benchmark


def _closed_loop_rtf(sim_s: float = 120.0, repeats: int = 3) -> float:
    from avalon_sim.core import ActuatorCommand, config_path, load_scenario, run_closed_loop

    # The default mission: gusts, current, waves, two AIS ships, a GPS fault; 50 Hz physics,
    # 10 Hz control, all sensors. Fixed rudders and sail: the cost of the simulator alone.
    scenario = load_scenario(config_path("default"))
    cmd = ActuatorCommand(0.05, 0.05, 1.0)
    rtfs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_closed_loop(scenario, lambda t, records: cmd, duration_s=sim_s)
        rtfs.append(sim_s / (time.perf_counter() - t0))
    return statistics.median(rtfs)


@benchmark("sim.closed_loop_rtf", unit="x", goal=">= 100")
def closed_loop_rtf() -> float:
    """Real-time factor of run_closed_loop on the default mission with a fixed-rudder
    controller (sim seconds per wall second); median of 3 runs of 120 s."""
    return _closed_loop_rtf()


if __name__ == "__main__":
    print(f"sim.closed_loop_rtf {_closed_loop_rtf():.0f} x")
