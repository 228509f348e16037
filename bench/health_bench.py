"""Health-monitor benchmarks measurable on the pure core (no simulator, no ROS yet).

Detection delays are measured on cheap synthetic streams (avalon_health.core.synthetic:
a kinematic boat at 2.5 m/s, GPS 1 Hz with 1.5 m noise, IMU 10 Hz, apparent wind 4 Hz) fed
through a full HealthMonitor ticking at 10 Hz: delay = time of the first report that shows
the fault - fault onset, in seconds, WORST over 10 onsets at random phases and over the
three sensors (so the 1 Hz GPS dominates: "1 sample" = 1.0 s). The dead-node delay uses
synthetic 2 Hz heartbeats and a 10 Hz tick (the HeartbeatMonitor's countdown counters).
The simulator-based ones (false alarms in 1 h, restart time, blocked-rudder course) are to
be wired once the simulator and launcher run the stack.

Run: `.venv/bin/python -m bench.health_bench` from the repo root, or `scripts/avalon bench`.
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from bench.registry import benchmark

_ROOT = Path(__file__).resolve().parents[1]
for _pkg in ("avalon_common", "avalon_health"):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

TICK_S = 0.1
N_ONSETS = 10


def _streams(seed: int):
    from avalon_health.core import synthetic as syn

    track = syn.make_track(45.0, dt=0.05, speed_mps=2.5, seed=seed)
    return {"gps": syn.gps_stream(track, sigma_m=1.5, seed=seed + 1),
            "gps_vel": syn.gps_vel_stream(track, seed=seed + 2),
            "imu": syn.imu_stream(track, seed=seed + 3),
            "wind": syn.wind_stream(track, seed=seed + 4)}


def _delay(sensor: str, kind: str, onset: float, seed: int) -> float:
    """Seconds from ``onset`` until a report shows ``kind`` on ``sensor``."""
    from avalon_health.core import synthetic as syn
    from avalon_health.core.common import FaultKind
    from avalon_health.core.monitor import HealthMonitor

    s = _streams(seed)
    offsets = {"gps": (math.degrees(80.0 / 6371008.8), 0.0), "imu": (0.8, 0.0),
               "wind": (1.5, 0.0)}
    if kind == "jump":
        # one wild sample: the first one at or after the onset
        t_first = next(t for t, _ in s[sensor] if t >= onset)
        s[sensor] = syn.inject(s[sensor], "jump", onset, t_first + 1e-6, offsets[sensor])
    else:
        s[sensor] = syn.inject(s[sensor], kind, onset)
        if sensor == "gps" and kind == "freeze":   # the receiver freezes as a whole
            s["gps_vel"] = syn.inject(s["gps_vel"], "freeze", onset)
    mon = HealthMonitor()
    for r in syn.drive(mon, syn.merge(**s), TICK_S):
        if r.t >= onset and FaultKind(kind) in r.sensors[sensor].faults:
            return r.t - onset
    return math.inf


def worst_delay_s(kind: str, sensors: tuple[str, ...] = ("gps", "imu", "wind")) -> float:
    """Worst detection delay (s) of ``kind`` over sensors and N_ONSETS random onsets."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for sensor in sensors:
        for i in range(N_ONSETS):
            onset = 30.0 + float(rng.uniform(0.0, 1.0))
            worst = max(worst, _delay(sensor, kind, onset, seed=100 + i))
    return worst


@benchmark("health.delay_zero_s", unit="s", goal="<= 1.0 (one GPS sample at 1 Hz)")
def delay_zero_s() -> float:
    """Zero output: worst delay over GPS/IMU/wind and 10 onsets (synthetic streams)."""
    return worst_delay_s("zero")


@benchmark("health.delay_jump_s", unit="s", goal="<= 1.0 (one GPS sample at 1 Hz)")
def delay_jump_s() -> float:
    """Jump (one wild sample): worst delay over GPS/IMU/wind and 10 onsets."""
    return worst_delay_s("jump")


@benchmark("health.delay_freeze_s", unit="s", goal="<= 3")
def delay_freeze_s() -> float:
    """Freeze while sailing: GPS (fix and velocity frozen) and IMU (bitwise repeats);
    worst over 10 onsets. The wind freeze is left out: with the default (real-log) tuning
    a straight-line wind freeze needs a turn or ~50 s to show (see WindCheckConfig)."""
    return worst_delay_s("freeze", ("gps", "imu"))


@benchmark("health.delay_dead_node_s", unit="s", goal="<= 1.5")
def delay_dead_node_s() -> float:
    """Dead node: 2 Hz heartbeats stop at a random phase; worst delay over 20 onsets until
    the 10 Hz-ticked countdown counter reports it (core only; no real process killed)."""
    from avalon_health.core.heartbeats import HeartbeatMonitor

    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        death = 10.0 + float(rng.uniform(0.0, 0.5))
        mon = HeartbeatMonitor(proc_state=lambda pid: None)
        for k in range(200):
            t = k * TICK_S
            if k % 5 == 0 and t < death:
                mon.heartbeat("sailor", k // 5, t)
            _, events = mon.tick(t)
            if any(e.to_state == "dead" for e in events):
                worst = max(worst, t - death)
                break
    return worst


@benchmark("health.monitor_tick_us", unit="us", goal="<= 1000")
def monitor_tick_us() -> float:
    """Core cost per monitor tick incl. the messages of one 0.1 s tick period (GPS 1 Hz,
    IMU 10 Hz, wind 4 Hz, velocity 1 Hz), no predictor; median of 5 x 600 ticks."""
    from avalon_health.core import synthetic as syn
    from avalon_health.core.monitor import HealthMonitor

    events = syn.merge(**_streams(1))
    events = [e for e in events if e[0] <= 60.0]
    times = []
    for _ in range(5):
        mon = HealthMonitor()
        t0 = time.perf_counter()
        reports = syn.drive(mon, events, TICK_S)
        times.append((time.perf_counter() - t0) / len(reports) * 1e6)
    return statistics.median(times)


if __name__ == "__main__":
    for name, fn in (("health.delay_zero_s", delay_zero_s), ("health.delay_jump_s", delay_jump_s),
                     ("health.delay_freeze_s", delay_freeze_s),
                     ("health.delay_dead_node_s", delay_dead_node_s),
                     ("health.monitor_tick_us", monitor_tick_us)):
        print(f"{name} {fn():.3f}")
