"""Steering limit-cycle detector: synthetic loops (a clean rudder-fed limit cycle, a
stable controller fighting wave yaw, a cycle that stops), its place in the HealthMonitor
report, and one short batch-stack run with the old heading PID at kp 8. Times are
simulation seconds (no wall clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_health.core.common import HealthError, Level
from avalon_health.core.limit_cycle import LimitCycleConfig, LimitCycleDetector
from avalon_health.core.monitor import HealthMonitor

DT = 0.1
LIMIT = 0.52


def limit_cycle(
    t: np.ndarray, period_s: float = 3.6, onset_s: float = 0.0, end_s: float = math.inf, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """A kp 8 style loop: a slew-limited bang-bang rudder (trapezoid between the stops)
    and the first-order yaw response it drives (yaw rate lags the rudder, +-0.5 rad/s),
    plus gyro noise. Quiet (rudder 0, yaw noise) outside [onset, end)."""
    rng = np.random.default_rng(seed)
    phase = 2.0 * np.pi * (t - onset_s) / period_s
    rudder = np.clip(2.0 * LIMIT * np.sin(phase), -LIMIT, LIMIT)
    on = (t >= onset_s) & (t < end_s)
    rudder = np.where(on, rudder, 0.0)
    yaw = np.zeros_like(t)
    tau = 0.8  # hull yaw time constant, s
    for k in range(1, len(t)):
        yaw[k] = yaw[k - 1] + DT / tau * (1.0 * rudder[k - 1] - yaw[k - 1])
    return rudder, yaw + rng.normal(0.0, 0.01, len(t))


def wave_yaw(t: np.ndarray, period_s: float = 3.5, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A stable controller in waves: the wave yaws the boat +-0.25 rad/s at the encounter
    period and the rudder answers against the yaw rate, out to the stops at times."""
    rng = np.random.default_rng(seed)
    yaw = 0.25 * np.sin(2.0 * np.pi * t / period_s) + rng.normal(0.0, 0.02, len(t))
    rudder = np.clip(-2.2 * yaw + rng.normal(0.0, 0.03, len(t)), -LIMIT, LIMIT)
    return rudder, yaw


def drive(det: LimitCycleDetector, t, rudder, yaw) -> tuple[np.ndarray, list]:
    flags, events = [], []
    for ti, u, r in zip(t, rudder, yaw, strict=False):
        events += det.update(float(ti), float(u), float(r))
        flags.append(det.active)
    return np.array(flags), events


def test_clean_limit_cycle_is_flagged_within_about_three_periods():
    t = np.arange(0.0, 60.0, DT)
    rudder, yaw = limit_cycle(t, period_s=3.6, onset_s=10.0)
    det = LimitCycleDetector()
    flags, events = drive(det, t, rudder, yaw)
    assert not flags[t < 10.0].any()
    first = t[flags][0]
    # min_half_cycles = 6 half-cycles = 3 periods of 3.6 s, plus the first (unknown start)
    assert 10.0 + 3 * 3.6 - 2.0 < first < 10.0 + 4 * 3.6 + 1.0, first
    assert flags[t > first].all()
    assert [e.to_state for e in events] == ["limit_cycle"]
    st = det.status()
    assert st.active and st.since == pytest.approx(first)
    assert st.period_s == pytest.approx(3.6, rel=0.1)
    assert st.rudder_amplitude_rad == pytest.approx(LIMIT, abs=0.01)
    assert st.correlation > 0.3 and "limit cycle" in st.reason


def test_slow_budget_limited_cycle_in_waves_is_flagged():
    # kp 8 within the rudder travel budget: the rudder slews at its budget rate between
    # +-0.33 rad (a triangle, period 17 s), the yaw rate follows it, and the waves add
    # +-0.1 rad/s at 3.5 s on top (which split the yaw half-cycles now and then)
    t = np.arange(0.0, 150.0, DT)
    period_s, onset_s = 17.0, 10.0
    phase = ((t - onset_s) / period_s) % 1.0
    rudder = np.where(t >= onset_s, 0.33 * (4.0 * np.abs(phase - 0.5) - 1.0), 0.0)
    yaw = np.zeros_like(t)
    for k in range(1, len(t)):
        yaw[k] = yaw[k - 1] + DT / 2.0 * (1.2 * rudder[k - 1] - yaw[k - 1])
    rng = np.random.default_rng(3)
    yaw += 0.1 * np.sin(2.0 * np.pi * t / 3.5) + rng.normal(0.0, 0.01, len(t))
    det = LimitCycleDetector()
    flags, events = drive(det, t, rudder, yaw)
    assert not flags[t < onset_s + 2 * period_s].any()  # not before two periods
    first = t[flags][0]
    assert first < onset_s + 4 * period_s, first
    assert flags[t > first].all()
    st = det.status()
    assert st.period_s == pytest.approx(period_s, rel=0.15)
    assert st.correlation > 0.5
    assert [e.to_state for e in events] == ["limit_cycle"]


def test_wave_like_yaw_with_a_damping_rudder_is_not_flagged():
    # same period and rudder amplitude as the limit cycle, yaw rate as large: only the
    # sign of the rudder-yaw coupling differs (the rudder takes energy out)
    t = np.arange(0.0, 300.0, DT)
    rudder, yaw = wave_yaw(t)
    det = LimitCycleDetector()
    flags, _ = drive(det, t, rudder, yaw)
    st = det.status()
    assert st.rudder_half_cycles >= LimitCycleConfig().min_half_cycles  # it does oscillate
    assert st.yaw_half_cycles >= LimitCycleConfig().min_half_cycles
    assert st.correlation < -0.5
    assert not flags.any()


def test_irregular_oscillation_is_not_a_limit_cycle():
    # rudder-fed and large, but the half-periods go 1, 1.2, 5 s over and over (std / mean
    # 0.8 in any window): a wave-kicked pumping rudder, not a periodic orbit
    halves = np.tile([1.0, 1.2, 5.0], 30)
    edges = np.concatenate([[0.0], np.cumsum(halves)])
    t = np.arange(0.0, edges[-1], DT)
    sign = np.where(np.searchsorted(edges, t, side="right") % 2 == 0, -1.0, 1.0)
    rudder = LIMIT * sign
    yaw = np.zeros_like(t)
    for k in range(1, len(t)):
        yaw[k] = yaw[k - 1] + DT / 0.8 * (rudder[k - 1] - yaw[k - 1])
    det = LimitCycleDetector()
    flags, _ = drive(det, t, rudder, yaw)
    assert not flags.any()
    # the same signals pass with the regularity test relaxed: it is what rejects them
    loose = LimitCycleDetector(LimitCycleConfig(max_period_cv=5.0, period_ratio_max=5.0))
    assert drive(loose, t, rudder, yaw)[0].any()


def test_flag_clears_with_hysteresis_after_the_cycle_stops():
    c = LimitCycleConfig()
    t = np.arange(0.0, 60.0 + c.window_s + 30.0, DT)
    rudder, yaw = limit_cycle(t, period_s=3.6, onset_s=5.0, end_s=60.0)
    det = LimitCycleDetector(c)
    flags, events = drive(det, t, rudder, yaw)
    assert flags[(t > 30.0) & (t < 60.0)].all()
    cleared = t[(t > 60.0) & ~flags][0]
    # it holds while the window still shows more than clear_half_cycles swings...
    assert cleared > 60.0 + c.window_s * 0.5, cleared
    # ...and clears within one window once they are gone, and stays down
    assert cleared <= 60.0 + c.window_s + 1.0, cleared
    assert not flags[t > cleared].any()
    assert [e.to_state for e in events] == ["limit_cycle", "stable"]


def test_gap_resets_the_window():
    t = np.arange(0.0, 60.0, DT)
    rudder, yaw = limit_cycle(t, period_s=3.6)
    det = LimitCycleDetector()
    flags = []
    for ti, u, r in zip(t, rudder, yaw, strict=False):
        if 25.0 <= ti < 27.0:  # IMU silent for 2 s, more than max_gap_s
            flags.append(det.active)
            continue
        det.update(float(ti), float(u), float(r))
        flags.append(det.active)
    flags = np.array(flags)
    assert flags[(t > 20.0) & (t < 25.0)].all()
    # no evidence after the gap: down at once, up again only after three new periods
    back = t[(t >= 27.0) & flags][0]
    assert not flags[(t >= 27.0) & (t < back)].any()
    assert 27.0 + 3 * 3.6 - 2.0 < back < 27.0 + 4 * 3.6 + 1.0, back
    det.update(61.0, math.nan, 0.0)  # a NaN sample resets and clears too
    assert not det.active


def test_bad_config_names_the_parameter():
    with pytest.raises(HealthError, match="clear_half_cycles"):
        LimitCycleConfig(min_half_cycles=4, clear_half_cycles=4)
    with pytest.raises(HealthError, match="min_correlation"):
        LimitCycleConfig(min_correlation=1.5)
    with pytest.raises(HealthError, match="window_s"):
        LimitCycleConfig(window_s=0.0)


def test_monitor_reports_the_limit_cycle_as_unstable_without_a_predictor():
    t = np.arange(0.0, 40.0, DT)
    rudder, yaw = limit_cycle(t, period_s=3.6)
    heading = np.cumsum(yaw) * DT % (2 * math.pi)
    mon = HealthMonitor()
    reports = []
    for k, ti in enumerate(t):
        mon.feed_command(float(ti), float(rudder[k]), float(rudder[k]), 0.0)
        mon.feed("imu", float(ti) + 0.05, (float(heading[k]), float(yaw[k])))
        reports.append(mon.tick(float(ti) + 0.05))
    last = reports[-1]
    assert last.stability is None  # no predictor: no residual
    assert last.limit_cycle is not None and last.limit_cycle.active
    assert last.unstable and "limit cycle" in last.unstable_reason
    assert last.level >= Level.WARN
    assert any(e.source == "limit_cycle" for r in reports for e in r.events)
    assert not reports[50].unstable  # 5 s in: not yet three cycles


@pytest.mark.parametrize(
    ("budget_rps", "duration_s", "max_delay_s"),
    [
        # the default sailor: the rudder travel budget slows the cycle to a ~15-20 s weave
        (None, 130.0, 80.0),
        # the rudder free of the budget, as the thesis ran it: stop to stop every ~3.5 s
        (100.0, 75.0, 25.0),
    ],
    ids=["default_budget", "no_budget"],
)
def test_batch_stack_old_pid_kp8_is_flagged_and_counted_as_a_stability_alarm(
    budget_rps: float | None, duration_s: float, max_delay_s: float
):
    """The default mission (0.6 m waves, gusts, current) with the old heading PID: its
    default gains for 40 s, then kp 8 / kd 0 (the limit cycle). The flag must come after
    the switch, through ``report.unstable`` (what the batch stack counts)."""
    from avalon_control.core.sailor import SailorConfig, with_param
    from avalon_sim.core.scenario import load_scenario
    from avalon_sim.core.simulation import run_closed_loop
    from avalon_tools.core.batch import StackController, StackOptions
    from avalon_tools.core.evaluation import load_scenario_dict

    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = []
    data["sim"] = {**data["sim"], "seed": 7, "duration_s": duration_s}
    sc = load_scenario(data)
    cfg = with_param(SailorConfig(), "rudder_mode", "heading_pid")
    if budget_rps is not None:
        cfg = with_param(cfg, "shaping.travel_budget_max_rps", budget_rps)
        cfg = with_param(cfg, "shaping.travel_budget_min_rps", budget_rps)
    stack = StackController(sc, StackOptions(sailor=cfg))
    t_switch = 40.0
    ticks = []

    def controller(t, records):
        if t >= t_switch and stack.sailor.get_param("old_pid.kp") != 8.0:
            stack.sailor.set_param("old_pid.kp", 8.0)
            stack.sailor.set_param("old_pid.kd", 0.0)
        cmd = stack(t, records)
        rep = stack.last_health
        ticks.append((t, rep.limit_cycle.active, rep.unstable, rep.stability.unstable))
        return cmd

    run_closed_loop(sc, controller)
    a = np.array(ticks, dtype=float)
    t, cycle, unstable, residual = a[:, 0], a[:, 1] > 0, a[:, 2] > 0, a[:, 3] > 0
    assert not cycle[t < t_switch].any()
    first = t[cycle][0]
    assert first < t_switch + max_delay_s, first
    assert cycle[t > first + 1.0].all()
    assert not residual.any()  # eq. 26-28 alone cannot see it
    assert (unstable == cycle).all()  # the report's stability flag carries it
    events = [e for e in stack.events if e.kind == "fault_detected"]
    assert [e.t for e in events] == [pytest.approx(first)]
