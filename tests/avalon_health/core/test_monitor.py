"""HealthMonitor end to end on synthetic streams: faults detected in time, fail-safe modes,
dead reckoning, restart requests, and no false alarms for moored / becalmed boats."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from avalon_health.core.common import FaultKind, HealthError, Level
from avalon_health.core.failsafe import FailsafeMode
from avalon_health.core.heartbeats import HeartbeatConfig
from avalon_health.core.monitor import HealthMonitor, MonitorConfig
from avalon_health.core.synthetic import (
    drive,
    gps_stream,
    gps_vel_stream,
    imu_stream,
    inject,
    make_track,
    merge,
    ned_to_latlon,
    wind_stream,
)

ORIGIN = (47.0, 8.4)


def streams(track, **faults):
    """All sensor streams of a track; ``faults`` maps a stream name to a list of
    (kind, t0, t1[, offset]) applied in order."""
    s = {
        "gps": gps_stream(track, sigma_m=1.5, origin=ORIGIN),
        "gps_vel": gps_vel_stream(track),
        "imu": imu_stream(track),
        "wind": wind_stream(track, tws_mps=6.0, twd_rad=1.0),
    }
    for name, fl in faults.items():
        for f in fl:
            s[name] = inject(s[name], f[0], f[1], f[2], *(f[3:] or ()))
    return s


def first(reports, pred):
    for r in reports:
        if pred(r):
            return r
    return None


@pytest.fixture(scope="module")
def sailing():
    return make_track(300.0, dt=0.05, speed_mps=2.5, seed=9)


def test_gps_freeze_mid_course_dead_reckons_until_the_fix_returns(sailing):
    s = streams(sailing, gps=[("freeze", 200.3, 260.0)], gps_vel=[("freeze", 200.3, 260.0)])
    mon = HealthMonitor()
    reports = drive(mon, merge(**s), 0.1)
    det = first(reports, lambda r: FaultKind.FREEZE in r.sensors["gps"].faults)
    assert det is not None and 0.0 < det.t - 200.3 <= 3.0
    assert det.failsafe.mode == FailsafeMode.DEAD_RECKONING
    assert det.dead_reckoning.active
    # while frozen, the dead-reckoned position follows the truth (not the frozen fix)
    r = first(reports, lambda r: r.t >= 255.0)
    assert r.failsafe.mode == FailsafeMode.DEAD_RECKONING
    i = np.searchsorted(sailing.t, r.t)
    lat, lon = ned_to_latlon(np.array([sailing.x[i]]), np.array([sailing.y[i]]), ORIGIN)
    frozen = [v for t, v in s["gps"] if t >= 250.0][0]
    err_dr = np.hypot(
        (r.dead_reckoning.lat - lat[0]) * 111195.0,
        (r.dead_reckoning.lon - lon[0]) * 111195.0 * math.cos(math.radians(47)),
    )
    err_frozen = np.hypot(
        (frozen[0] - lat[0]) * 111195.0, (frozen[1] - lon[0]) * 111195.0 * math.cos(math.radians(47))
    )
    assert err_frozen > 100.0 and err_dr < 10.0
    # fix back: no jump alarm, back to normal after the hysteresis and dwell
    end = reports[-1]
    assert end.failsafe.mode == FailsafeMode.NORMAL and end.level == Level.OK
    assert mon.checkers["gps"].jump.latch.n_detections == 0
    modes = [e.to_state for r in reports for e in r.events if e.source == "failsafe"]
    assert modes == ["dead_reckoning", "normal"]


def test_nominal_sailing_reports_all_ok(sailing):
    mon = HealthMonitor()
    reports = drive(mon, merge(**streams(sailing)), 0.1)
    bad = [(r.t, r.alarms()) for r in reports if r.alarms()]
    assert bad == []
    assert all(r.failsafe.mode == FailsafeMode.NORMAL for r in reports)
    tws, twd, _ = reports[-1].last_good_true_wind
    assert tws == pytest.approx(6.0, abs=2.0)
    assert abs(math.remainder(twd - 1.0, 2 * math.pi)) < 0.4


@pytest.mark.parametrize(
    "kind, offset, delay_max",
    [
        ("zero", None, 0.11),  # the next IMU sample (10 Hz) after the onset
        ("jump", (0.8, 0.0), 0.11),
        ("freeze", None, 3.0),
    ],
)
def test_imu_faults_switch_to_cog_heading(sailing, kind, offset, delay_max):
    f = (kind, 150.02, 200.0) + ((offset,) if offset else ())
    if kind == "jump":
        f = (kind, 150.02, 150.12, offset)  # one wild sample (at 150.1 s)
    s = streams(sailing, imu=[f])
    reports = drive(HealthMonitor(), merge(**s), 0.1)
    assert not any(r.alarms() for r in reports if r.t < 150.0)
    # (a frozen IMU whose last yaw rate was not ~0 breaks the heading/rate invariant too,
    # so drift may show first; the freeze residual itself must still fire in time)
    det = first(reports, lambda r: FaultKind(kind) in r.sensors["imu"].faults)
    assert det.sensors["imu"].level == Level.ERROR
    assert 0.0 < det.sensors["imu"].detected_at[kind] - 150.02 <= delay_max
    assert det.failsafe.mode == FailsafeMode.COG_HEADING
    assert (
        abs(
            math.remainder(
                det.heading_from_cog - sailing.heading[np.searchsorted(sailing.t, det.t)], 2 * math.pi
            )
        )
        < 0.2
    )


def test_wind_fault_keeps_the_last_good_true_wind(sailing):
    s = streams(sailing, wind=[("zero", 100.1, 300.0)])
    reports = drive(HealthMonitor(), merge(**s), 0.1)
    r = first(reports, lambda r: r.t >= 250.0)
    assert r.failsafe.mode == FailsafeMode.LAST_GOOD_WIND
    tws, twd, t_good = r.last_good_true_wind
    assert t_good < 100.1 and tws == pytest.approx(6.0, abs=2.0)
    assert r.failsafe.tack_margin_extra_rad > 0.0


def test_gps_stale_then_several_faults_heave_to(sailing):
    s = streams(
        sailing,
        gps=[("stale", 100.05, 400.0)],
        gps_vel=[("stale", 100.05, 400.0)],
        wind=[("zero", 150.1, 400.0)],
    )
    reports = drive(HealthMonitor(), merge(**s), 0.1)
    st = first(reports, lambda r: r.sensors["gps"].level == Level.STALE)
    assert 100.0 < st.t <= 100.0 + 3 * 1.0
    assert st.failsafe.mode == FailsafeMode.DEAD_RECKONING
    safe = first(reports, lambda r: r.failsafe.mode == FailsafeMode.SAFE)
    assert 150.0 < safe.t < 150.5 and safe.failsafe.rudder_centred


def moored_streams(hours: float, seed: int = 0):
    track = make_track(hours * 3600.0, dt=0.1, moored=True, seed=seed)
    s = {
        "gps": gps_stream(track, sigma_m=1.5, corr_s=60.0, quantum_min=0.001, origin=ORIGIN, seed=seed + 1),
        "gps_vel": gps_vel_stream(track, sigma_mps=0.05, seed=seed + 2),
        "imu": imu_stream(track, period_s=0.5, seed=seed + 3),
        "wind": wind_stream(track, tws_mps=5.0, period_s=1.0, seed=seed + 4),
    }
    return track, s


def test_moored_boat_for_two_hours_raises_no_alarm():
    _, s = moored_streams(2.0)
    mon = HealthMonitor()
    reports = drive(mon, merge(**s), 1.0)
    assert len(reports) >= 7200
    assert [(r.t, r.alarms()) for r in reports if r.alarms()] == []
    # the quantised fixes repeat for long stretches: the freeze residual saw them
    assert max(r.sensors["gps"].values["freeze_run_s"] for r in reports) > 10.0


def test_becalmed_boat_raises_no_alarm():
    track = make_track(1800.0, dt=0.1, moored=True)
    t_w = np.arange(0.0, 1800.0, 1.0)
    # cups at 0 with the vane left where the last puff put it, then "no data", then zeros
    wind = (
        [(t, (1.29, 0.0)) for t in t_w if t < 600]
        + [(t, (math.nan, math.nan)) for t in t_w if 600 <= t < 1200]
        + [(t, (0.0, 0.0)) for t in t_w if t >= 1200]
    )
    s = {
        "gps": gps_stream(track, sigma_m=1.0, corr_s=30.0, origin=ORIGIN),
        "gps_vel": gps_vel_stream(track, sigma_mps=0.03),
        "imu": imu_stream(track, period_s=0.2),
        "wind": wind,
    }
    reports = drive(HealthMonitor(), merge(**s), 1.0)
    assert [(r.t, r.alarms()) for r in reports if r.alarms()] == []


def test_dead_node_restart_request_and_escalation_to_safe_mode():
    cfg = MonitorConfig(sensors=(), heartbeat=HeartbeatConfig(max_failures=2, restart_grace_s=2.0))
    mon = HealthMonitor(cfg, proc_state=lambda pid: None)
    requests, modes = [], []
    for k in range(400):
        t = 0.1 * k
        if k % 5 == 0 and t < 5.0:
            mon.feed_heartbeat("sailor", k // 5, t, pid=4242)
        if k % 5 == 0:
            mon.feed_heartbeat("skipper", k // 5, t)
        r = mon.tick(t)
        requests += r.restart_requests
        modes.append(r.failsafe.mode)
        for req in r.restart_requests:
            mon.restart_result(req.node, t, ok=True)
    assert requests[0].node == "sailor" and 5.0 < requests[0].t <= 5.0 + 1.5
    assert r.nodes["sailor"].level == Level.ERROR and r.nodes["skipper"].level == Level.OK
    assert modes[-1] == FailsafeMode.SAFE and "node_failed:sailor" in r.failsafe.flags
    assert r.level == Level.ERROR


def test_blocked_rudder_is_reported_and_feeds_the_prediction():
    calls = []

    def predictor(x, t, dt):
        calls.append(x.rudder_left)
        return x.yaw_rate

    mon = HealthMonitor(MonitorConfig(sensors=("imu", "wind")), predictor=predictor)
    for k in range(300):
        t = 0.1 * k
        cmd = 0.2 * math.sin(2 * math.pi * t / 10.0)
        mon.feed_command(t, cmd, cmd, -0.5)
        left = 0.17 if t >= 10.0 else cmd
        mon.feed_actuator_state(t, left, cmd, -0.5, cmd, cmd)
        mon.feed("imu", t, (1.0 + 0.001 * math.sin(7 * t), 0.001 * math.cos(3 * t), 0.05))
        mon.feed("wind", t, (0.8 + 0.01 * math.sin(5 * t), 5.0 + 0.1 * math.cos(2 * t)))
        r = mon.tick(t)
    assert r.rudders.blocked and r.rudders.blocked[0][0] == "left"
    assert r.failsafe.mode == FailsafeMode.NORMAL and "rudder_blocked" in r.failsafe.flags
    assert r.level == Level.WARN
    # once located, eq. 29: the predictor sees the blocked angle instead of the command
    assert calls[-1] == pytest.approx(r.rudders.left.angle)


def test_stability_flag_reaches_the_report():
    mon = HealthMonitor(MonitorConfig(sensors=("imu", "wind")), predictor=lambda x, t, dt: x.yaw_rate + 0.2)
    for k in range(100):
        t = 0.1 * k
        mon.feed_command(t, 0.0, 0.0, 0.0)
        mon.feed("imu", t, (1.0 + 0.001 * math.sin(7 * t), 0.001 * math.cos(3 * t)))
        mon.feed("wind", t, (0.8 + 0.01 * math.sin(5 * t), 5.0))
        r = mon.tick(t)
    assert r.stability is not None and r.stability.unstable and r.level == Level.WARN


def test_stability_residual_pauses_without_a_good_gps_speed(sailing):
    # a predictor that is right for a moving boat and wrong (by 0.2 rad/s) for one at rest:
    # what the model does when the speed through the water is unknown (u = v = 0)
    seen = []

    def predictor(x, t, dt):
        seen.append((t, x.u))
        return x.yaw_rate if x.u > 0.5 else x.yaw_rate + 0.2

    s = streams(sailing, gps=[("stale", 100.0, 140.0)], gps_vel=[("stale", 100.0, 140.0)])
    mon = HealthMonitor(predictor=predictor)
    mon.feed_command(0.0, 0.0, 0.0, 0.0)
    reports = drive(mon, merge(**s), 0.1)
    assert FaultKind.STALE in first(reports, lambda r: r.t > 110.0).sensors["gps"].faults
    assert not any(r.stability.unstable for r in reports)
    assert seen and all(u > 0.5 for _t, u in seen)  # never predicted at rest
    assert not any(105.0 < t < 140.0 for t, _u in seen)  # paused while the GPS is stale
    assert any(t > 150.0 for t, _u in seen)  # and back with it


def test_a_faulted_gps_course_is_no_evidence_against_the_imu():
    """A GPS fault that moves the fix and the course (a random walk) is flagged on the GPS;
    its wild course must not make a steady, healthy IMU look frozen (the course says the boat
    turned, the IMU says it did not). With the course swinging while the GPS is trusted,
    the same steady IMU is a freeze: the evidence itself still works."""
    straight = make_track(200.0, dt=0.05, speed_mps=2.5, turn_amp_rad_s=0.0, seed=4)

    def imu_faults(gps_faulted: bool) -> list:
        s = streams(straight)
        if gps_faulted:
            s["gps"] = inject(s["gps"], "jump", 100.0, 140.0, (0.002, 0.002))  # ~250 m away
        s["gps_vel"] = inject(s["gps_vel"], "jump", 100.0, 140.0, (0.0, 0.6))  # the course 0.6 rad off
        reports = drive(HealthMonitor(), merge(**s), 0.1)
        assert not any(r.sensors["imu"].faults for r in reports if r.t < 100.0)
        return [r for r in reports if FaultKind.FREEZE in r.sensors["imu"].faults]

    assert imu_faults(gps_faulted=False), "a steady IMU under a turning, trusted course is a freeze"
    assert imu_faults(gps_faulted=True) == []


def test_bad_input_raises():
    mon = HealthMonitor()
    with pytest.raises(HealthError, match="unknown sensor"):
        mon.feed("sonar", 0.0, (1.0,))
    with pytest.raises(HealthError, match="gps_vel value"):
        mon.feed("gps_vel", 0.0, (1.0,))
    with pytest.raises(HealthError, match="unknown sensor"):
        MonitorConfig(sensors=("gps", "lidar"))


def test_reconfigure_keeps_the_node_table_and_applies_new_limits():
    cfg = MonitorConfig(sensors=(), heartbeat=HeartbeatConfig(max_failures=2, restart_grace_s=2.0))
    mon = HealthMonitor(cfg, proc_state=lambda pid: None)
    for k in range(50):  # sailor beats for 5 s, then falls silent
        if k % 5 == 0:
            mon.feed_heartbeat("sailor", k // 5, 0.1 * k, pid=4242)
        mon.tick(0.1 * k)
    # a longer timeout (counter of 100 ticks = 10 s) applies to the silence already running
    longer = dataclasses.replace(cfg, heartbeat=dataclasses.replace(cfg.heartbeat, initial_count=100))
    mon.reconfigure(longer, None)
    requests = []
    for k in range(50, 120):
        requests += mon.tick(0.1 * k).restart_requests
    assert requests == [] and "sailor" in mon.tick(12.0).nodes
    with pytest.raises(HealthError, match="sensors"):
        mon.reconfigure(dataclasses.replace(longer, sensors=("gps",)), None)


def test_reconfigure_restarts_only_the_changed_sensor_checks(sailing):
    events = merge(**streams(sailing))
    mon = HealthMonitor()
    drive(mon, [e for e in events if e[0] < events[0][0] + 20.0], 0.1)
    imu_last = mon.checkers["imu"].last_t
    assert math.isfinite(imu_last) and math.isfinite(mon.checkers["gps"].last_t)
    new = dataclasses.replace(mon.config, gps=dataclasses.replace(mon.config.gps, max_speed_mps=9.0))
    mon.reconfigure(new, None)
    assert mon.checkers["gps"].config.max_speed_mps == 9.0 and mon.config is new
    assert math.isnan(mon.checkers["gps"].last_t)  # its checks start again under the new limit
    assert mon.checkers["imu"].last_t == imu_last  # untouched
