"""Sailor benchmarks. Run: `scripts/avalon bench` or `.venv/bin/python -m bench.control_bench`
from the repo root.

* control.heading_rms_deg / control.heading_rms_deg_old: heading-hold RMS error (deg) of the
  new cascade and the old heading PID in the simulator core (lockstep, no ROS), 0.5 m
  waves, gusts, default sensor noise, seeds 1-3, 60 s each (first 10 s skipped), mean of
  the three RMS values. Leeway correction off: this measures steering only.
* control.loop_area_ratio: reverse-spiral hysteresis-loop area of the new controller over
  the old one's (maneuvers.reverse_spiral_test, motor ship, seeds 0-3, summed).
* control.inversion_us: one torque -> rudder inversion (root case), median of 9 x 200.
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from bench.registry import benchmark

_ROOT = Path(__file__).resolve().parents[1]
for _pkg in ("avalon_common", "avalon_control", "avalon_sim"):
    _p = str(_ROOT / "src" / _pkg)
    if _p not in sys.path:
        sys.path.insert(0, _p)

RMS_SEEDS = (1, 2, 3)
LOOP_SEEDS = (0, 1, 2, 3)


def _scenario(waves_m: float = 0.5) -> dict[str, Any]:
    return {
        "name": "control-bench", "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"heading_deg": 0.0, "speed_kn": 4.0, "sail_deg": 45.0},
        "environment": {
            "wind": {"speed_kn": 12.0, "from_deg": 300.0,
                     "gusts": {"speed_std_kn": 1.5, "speed_tau_s": 8.0, "dir_std_deg": 5.0,
                               "dir_tau_s": 30.0}},
            "waves": {"height_m": waves_m, "period_s": 3.0, "towards_deg": 90.0}},
        "route": {"waypoints": [{"x_m": 1000.0, "y_m": 0.0}]},
        "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 1, "duration_s": 60.0},
    }


def heading_rms(mode: str, seed: int, duration_s: float = 60.0) -> float:
    """Heading-hold RMS error (deg) of one run of ``mode`` on ``seed``."""
    import numpy as np

    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor
    from avalon_sim.core.simulation import run_closed_loop

    sailor = Sailor()
    sailor.set_param("rudder_mode", mode)
    sailor.set_param("leeway.enabled", False)
    latch = InputLatch()
    latch.on_heading_cmd(0.0)

    def ctl(t: float, records: list[Any]) -> Any:
        latch.feed(records)
        if not latch.ready:
            return None
        return sailor.update(t, latch.inputs())[0]

    traj = run_closed_loop(_scenario(), ctl, seed=seed, duration_s=duration_s)
    h = np.degrees(np.unwrap(traj.heading))[traj.t >= 10.0]
    return float(np.sqrt(np.mean(h ** 2)))


@benchmark("control.heading_rms_deg", unit="deg", goal="<= 2")
def heading_rms_deg() -> float:
    """New controller: mean heading RMS over seeds 1-3 (0.5 m waves, gusts)."""
    return statistics.fmean(heading_rms("yaw_rate_cascade", s) for s in RMS_SEEDS)


@benchmark("control.heading_rms_deg_old", unit="deg", goal="> control.heading_rms_deg")
def heading_rms_deg_old() -> float:
    """Old heading PID on the same seeds and scenario."""
    return statistics.fmean(heading_rms("heading_pid", s) for s in RMS_SEEDS)


@benchmark("control.loop_area_ratio", unit="ratio", goal="<= 0.1")
def loop_area_ratio() -> float:
    """Reverse-spiral loop area new / old, seeds 0-3 summed."""
    from avalon_control.core.maneuvers import WorldSetup, reverse_spiral_test

    setup = WorldSetup()
    new = sum(reverse_spiral_test("new", setup, seed=s).loop_area for s in LOOP_SEEDS)
    old = sum(reverse_spiral_test("old", setup, seed=s).loop_area for s in LOOP_SEEDS)
    return new / old


@benchmark("control.inversion_us", unit="us", goal="<= 300")
def inversion_us(repeats: int = 9, n: int = 200) -> float:
    """One torque -> rudder inversion at cruising speed (root found); median of repeats."""
    from avalon_common.core.model import BoatParams, BoatState, Environment
    from avalon_control.core.rudder import invert_rudder_torque

    params = BoatParams()
    env = Environment(6.0, math.radians(300.0))
    state = BoatState(0.0, 0.0, 0.3, 2.3, 0.08, 0.05, 0.12)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n):
            res = invert_rudder_torque(params, state, env, 0.7, -300.0 + 3.0 * i)
        times.append((time.perf_counter() - t0) / n * 1e6)
        if res.case != "root":
            raise RuntimeError(f"benchmark inversion ended in case {res.case}")
    return statistics.median(times)


if __name__ == "__main__":
    for name, fn in (("control.inversion_us", inversion_us),
                     ("control.heading_rms_deg", heading_rms_deg),
                     ("control.heading_rms_deg_old", heading_rms_deg_old),
                     ("control.loop_area_ratio", loop_area_ratio)):
        t0 = time.perf_counter()
        print(f"{name} {fn():.4g}   ({time.perf_counter() - t0:.1f} s)")
