"""The stability residual in the simulator with the whole stack (avalon_tools' batch
StackController, the cores the ROS graph runs): quiet in the default mission's waves and
gusts, raised by a rudder that does not act as commanded and by a boat that no longer
matches its model. Times are simulation seconds (deterministic, seeded)."""

from __future__ import annotations

import numpy as np

from avalon_common.core.model import BoatParams
from avalon_health.core.monitor import HealthMonitor, MonitorConfig
from avalon_health.core.stability import StabilityConfig, StabilityMonitor, model_yaw_predictor
from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.simulation import run_closed_loop
from avalon_tools.core.batch import StackController
from avalon_tools.core.evaluation import load_scenario_dict


def mission(duration_s: float, seed: int, faults=(), boat=None) -> dict:
    """The default mission (0.6 m waves, gusts, current) without traffic, as laps."""
    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = list(faults)
    data["route"] = {**data["route"], "loop": True}
    data["sim"] = {**data["sim"], "seed": seed, "duration_s": duration_s}
    if boat:
        data["boat"] = {"overrides": boat}
    return data


def run(data: dict, monitor_params: BoatParams | None = None, shadow: StabilityMonitor | None = None):
    """Run the stack; returns (tick times, unstable flags, e_SI) of its health monitor.
    ``monitor_params``: the boat the monitor believes in (default: the simulated one);
    ``shadow``: a second residual fed the very same inputs."""
    sc = load_scenario(data)
    stack = StackController(sc)
    if monitor_params is not None:
        stack.monitor = HealthMonitor(MonitorConfig(), predictor=model_yaw_predictor(monitor_params))
    if shadow is not None:
        own = stack.monitor.stability.update

        def both(t, inputs, measured):
            shadow.update(t, inputs, measured)
            return own(t, inputs, measured)

        stack.monitor.stability.update = both
    ticks = []

    def controller(t, records):
        cmd = stack(t, records)
        rep = stack.last_health
        shadow_flag = shadow.unstable if shadow is not None else False
        ticks.append((t, rep.stability.unstable, rep.stability.e_si, shadow_flag))
        return cmd

    run_closed_loop(sc, controller)
    a = np.array(ticks, dtype=float)
    return a[:, 0], a[:, 1] > 0, a[:, 2], a[:, 3] > 0


def test_nominal_waves_and_gusts_never_raise_the_flag_where_the_old_residual_did():
    # the old residual: sway from GPS, mean |error| (eq. 28 as printed), 5 s, 0.05 rad/s, no hold
    old = StabilityMonitor(
        model_yaw_predictor(sway="gps"),
        StabilityConfig(window_s=5.0, threshold_rad_s=0.05, statistic="mean_abs", hold_s=0.0),
    )
    t, flags, esi, old_flags = run(mission(270.0, seed=11), shadow=old)  # leg 1, M1 at 222 s, the beat
    assert not flags.any(), f"flag up at {t[flags][:3]}"
    assert np.nanmax(esi) < 0.8 * StabilityConfig().threshold_rad_s
    assert old_flags.mean() > 0.3  # the reported problem: WARN much of the time


def test_rudder_blocked_without_feedback_raises_the_flag_within_seconds():
    # no actuator feedback (so the blocked-rudder detector is blind), right rudder stuck at
    # +10 deg from 40 s: only the yaw-rate residual can tell
    faults = [
        {"kind": "dropout", "target": "actuators", "start_s": 0.0},
        {"kind": "rudder_blocked", "target": "rudder_right", "start_s": 40.0, "params": {"angle_deg": 10.0}},
    ]
    t, flags, esi, _ = run(mission(60.0, seed=3, faults=faults))
    assert not flags[t < 40.0].any()
    first = t[flags][0]
    # one window (10 s) at most, + 1 s chain, + the hold
    assert first < 40.0 + 11.0 + StabilityConfig().hold_s, first
    assert flags[t > first].all()


def test_boat_that_no_longer_matches_its_model_raises_the_flag():
    # the sail's centre of effort 0.5 m further aft than the monitor's model believes
    # (weather helm the model does not know: a persistent moment error)
    t, flags, esi, _ = run(mission(60.0, seed=5, boat={"sail_ce_dist_m": 0.75}), monitor_params=BoatParams())
    assert flags[t > 30.0].mean() > 0.8
    assert np.nanmedian(esi[t > 30.0]) > StabilityConfig().threshold_rad_s
