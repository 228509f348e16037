"""Simulator core benchmarks (model part). Run: `scripts/avalon bench` or
`.venv/bin/python -m bench.sim_bench` from the repo root."""

from __future__ import annotations

import math
import statistics
import time

from bench.registry import benchmark


def _median_step_us(method: str, repeats: int = 15, n: int = 2000) -> float:
    from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, step

    params = BoatParams()
    # Full model: wind, current and waves all active, boat sailing and turning, heeled.
    env = Environment(6.9, 1.6, 0.3, 2.0, 0.5, 3.0, 1.0)
    state = BoatState(0.0, 0.0, 0.1, 2.5, -0.1, 0.02, -0.1)
    act = Actuators(0.05, 0.05, -0.8)
    dt = 0.05
    times = []
    for _ in range(repeats):
        s = state
        t = 0.0
        t0 = time.perf_counter()
        for _ in range(n):
            s = step(params, s, env, act, t, dt, method)
            t += dt
        times.append((time.perf_counter() - t0) / n * 1e6)
        if not math.isfinite(s.u):
            raise RuntimeError("benchmark run diverged")
    return statistics.median(times)


@benchmark("sim.core_step_us", unit="us", goal="<= 20")
def core_step_us() -> float:
    """One physics step of the full model (eq. 15-16 update), pure core; median of 15 x 2000 steps."""
    return _median_step_us("thesis")


if __name__ == "__main__":
    print(f"sim.core_step_us (thesis) {_median_step_us('thesis'):.2f} us")
    print(f"  rk4 step for reference   {_median_step_us('rk4'):.2f} us")
