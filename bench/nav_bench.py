"""Navigation benchmarks: avoidance decision cost and the encounter Monte Carlo.

The Monte Carlo runs the pure cores with a kinematic boat (avalon_nav.core.encounter); the
nav.upwind_vmg_ratio family sails the full simulator through ``avalon_tools.core.evaluation``
(``avalon_nav.core.legsim.upwind_leg_vmg`` takes any step function).
"""

from __future__ import annotations

import functools
import math
import statistics
import time

import numpy as np

from bench.registry import benchmark

MC_ENCOUNTERS = 600
MC_SEED = 20240601
MC_TWD = math.radians(225.0)
MC_TWS = 6.0


def _polar():
    """The project polar (avalon_common) if available, else the analytic stand-in."""
    try:
        from avalon_common.core.model import BoatParams
        from avalon_common.core.polar import load_polar

        return load_polar(BoatParams())
    except Exception:  # pragma: no cover - only while avalon_common is incomplete
        from avalon_nav.core.sailing import AnalyticPolar

        return AnalyticPolar()


@benchmark("avoid.decision_ms_100", unit="ms", goal="<= 1")
def decision_ms_100() -> float:
    """One full avoidance decision (a threat ahead, 100 tracked contacts), median of repeats."""
    from avalon_nav.core.avoidance import Avoidance, contact_arrays

    polar = _polar()
    rng = np.random.default_rng(7)
    n = 100
    pos = rng.uniform(-3000.0, 3000.0, (n, 2))
    vel = rng.uniform(-5.0, 5.0, (n, 2))
    pos[0], vel[0] = (400.0, 10.0), (-2.0, 0.0)  # head-on threat: the decision is active
    pos[1], vel[1] = (300.0, 300.0), (0.0, -2.0)
    c = contact_arrays(np.arange(n) + 1, pos, vel, rng.uniform(5.0, 60.0, n))
    av = Avoidance(polar)
    twd = math.radians(270.0)
    av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, twd, MC_TWS, c)  # warm the caches
    times = []
    for _ in range(200):
        av.last = None  # a fresh decision each time (no commit shortcut)
        t0 = time.perf_counter()
        dec = av.decide((0.0, 0.0), (2.0, 0.0), 0.0, 0.0, twd, MC_TWS, c)
        times.append(time.perf_counter() - t0)
    assert dec.active
    return statistics.median(times) * 1e3


@functools.lru_cache(maxsize=1)
def _monte_carlo():
    from avalon_nav.core.encounter import run_monte_carlo

    return run_monte_carlo(MC_ENCOUNTERS, MC_SEED, _polar(), twd=MC_TWD, tws=MC_TWS, dt=1.0)


@benchmark("avoid.encounters", unit="count", goal=">= 500")
def encounters() -> float:
    """Encounters flown (head-on, crossings both sides, overtaking both ways, 2-3 ships)."""
    return float(_monte_carlo().encounters)


@benchmark("avoid.collisions", unit="count", goal="0")
def collisions() -> float:
    """Encounters whose minimum distance fell below the safety radius, with avoidance."""
    return float(_monte_carlo().collisions)


@benchmark("avoid.collisions_without_avoidance", unit="count", goal="most of avoid.encounters")
def collisions_without_avoidance() -> float:
    """The same encounters flown straight: shows the scenarios are real collisions."""
    return float(_monte_carlo().collisions_without)


@benchmark("avoid.min_cpa_p01_m", unit="m", goal="> safety radius (33 m + contact)")
def min_cpa_p01_m() -> float:
    """1st percentile over encounters of the minimum distance to any contact, with avoidance."""
    return float(_monte_carlo().min_cpa_p01_m)


if __name__ == "__main__":
    from bench.registry import REGISTRY

    for name, b in sorted(REGISTRY.items()):
        if b.module == __name__:
            print(f"{name} = {b.fn():.4g} {b.unit} (goal {b.goal})", flush=True)
