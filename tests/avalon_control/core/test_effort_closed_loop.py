"""Closed loop (simulator core, lockstep, seeded): the wave filter and the rudder shaping
keep the rudder travel within its budget, far below the thesis cascade on the IMU, and the
response setting trades one for the heading accuracy."""

from __future__ import annotations

import math

import numpy as np

from avalon_control.core.sailor import Sailor, thesis_config


def _run(closed_loop, sailor: Sailor, seed: int = 1) -> tuple[float, float, list]:
    """(heading RMS deg, left rudder travel deg/min) after 10 s of a 50 s heading hold in
    0.5 m waves and gusts, and the status log."""
    scenario, run = closed_loop
    sailor.set_param("leeway.enabled", False)
    traj, log = run(sailor, scenario(waves_m=0.5), lambda t: 0.0, 50.0, seed)
    late = traj.t >= 10.0
    h = np.degrees(np.unwrap(traj.heading))[late]
    rudder = np.degrees(traj.rudder_left)[late]
    travel = float(np.sum(np.abs(np.diff(rudder)))) / (40.0 / 60.0)
    return float(np.sqrt(np.mean(h**2))), travel, log


def test_filtered_shaped_cascade_keeps_to_its_travel_budget(closed_loop) -> None:
    rms_old, travel_old, _ = _run(closed_loop, Sailor(config=thesis_config()))
    rms_new, travel_new, log = _run(closed_loop, Sailor())
    # the default response's budget (270 deg/min, 20 s of it in reserve) over the 40 s counted
    assert travel_new <= 270.0 * (40.0 + 20.0) / 40.0
    assert travel_new < 0.3 * travel_old
    # the boat yaws with the waves (about 3 deg RMS in this sea) instead of chasing them
    assert rms_new < rms_old + 2.5
    # the status carries the filter's estimate; the thesis cascade has none
    assert all(math.isfinite(s.heading_lf) and math.isfinite(s.yaw_rate_lf) for s in log)
    assert 1.0 < log[-1].wave_frequency < 3.0


def test_response_trades_rudder_travel_for_heading_accuracy(closed_loop) -> None:
    runs = []
    for response in (1.0, 5.0, 9.0):
        s = Sailor()
        s.set_param("response", response)
        runs.append(_run(closed_loop, s)[:2])
    rms = [r[0] for r in runs]
    travel = [r[1] for r in runs]
    assert travel[0] < travel[1] < travel[2]
    assert rms[0] > rms[1] > rms[2]


def test_wave_filter_switches_off_and_on_live(closed_loop) -> None:
    s = Sailor()
    s.set_param("wave_filter.mode", "none")
    _, _, log = _run(closed_loop, s)
    assert all(math.isnan(x.heading_lf) for x in log)
