"""Sensor-signal residuals: detection delays on noisy synthetic streams, no false alarms."""

from __future__ import annotations

import math

import pytest

from avalon_health.core.common import FaultKind, HealthError, Latch, Level
from avalon_health.core.sensor_checks import (
    CheckWeights,
    FreezeCheck,
    GpsCheckConfig,
    GpsChecker,
    ImuCheckConfig,
    ImuChecker,
    StaleCheck,
    WindCheckConfig,
    WindChecker,
    gps_step_m,
    wind_distance,
)
from avalon_health.core.synthetic import gps_stream, imu_stream, inject, make_track, ticks, wind_stream


def first_detection(checker, stream, kind, evidence_rate=0.0, tick_period=None):
    """Feed ``stream``; return the sample time at which ``kind`` was first latched."""
    for t, v in stream:
        checker.update(t, v, evidence_rate=evidence_rate)
        if kind in checker.faults:
            return t
    return math.nan


def samples_after(stream, t_fault, t_detect):
    """Number of samples from the fault start up to and including the detection."""
    return sum(1 for t, _ in stream if t_fault <= t <= t_detect)


# ------------------------------------------------------------------ latch


def test_latch_sets_at_once_and_clears_with_hysteresis():
    latch = Latch(clear_samples=3, clear_s=1.0)
    assert latch.update(0.0, False) is None
    assert latch.update(1.0, True) == "set" and latch.detected_at == 1.0
    assert latch.update(1.5, False) is None  # 1 good
    assert latch.update(1.6, False) is None  # 2 good
    assert latch.update(1.7, False) is None  # 3 good but only 0.7 s
    assert latch.update(2.1, False) == "clear"
    assert not latch.active and math.isnan(latch.detected_at)


# ------------------------------------------------------------------ GPS


@pytest.fixture(scope="module")
def track():
    return make_track(600.0, seed=5)


def test_gps_zero_output_detected_on_first_zero_sample(track):
    stream = inject(gps_stream(track, sigma_m=1.5), "zero", 300.2)
    ch = GpsChecker()
    t = first_detection(ch, stream, FaultKind.ZERO)
    assert samples_after(stream, 300.2, t) == 1
    assert ch.level == Level.ERROR and ch.faults == (FaultKind.ZERO,)


def test_gps_wild_point_detected_on_the_sample_and_cleared(track):
    stream = gps_stream(track, sigma_m=1.5)
    # a 60 m wild point north-east for one sample
    dlat = math.degrees(60.0 / 6371008.8)
    stream = inject(stream, "jump", 300.0, 300.5, offset=(dlat, dlat))
    ch = GpsChecker()
    t = first_detection(ch, stream, FaultKind.JUMP)
    assert t == 300.0
    # the wild point was not trusted: the next real sample is accepted as good
    for tt, v in stream:
        if tt > t:
            ch.update(tt, v)
    assert ch.level == Level.OK and ch.jump.latch.n_detections == 1
    assert ch.last_good is not None and ch.last_good[0] == stream[-1][0]


def test_gps_step_offset_is_eventually_reachable_again(track):
    dlat = math.degrees(40.0 / 6371008.8)
    stream = inject(gps_stream(track, sigma_m=1.0), "jump", 200.0, offset=(dlat, 0.0))
    ch = GpsChecker()
    t = first_detection(ch, stream, FaultKind.JUMP)
    assert t == 200.0
    for tt, v in stream:
        if tt > t:
            ch.update(tt, v)
    # 40 m becomes reachable after ~7 s at 5 m/s: the step is accepted and the fault clears
    assert ch.level == Level.OK


def test_gps_freeze_detected_within_3_s_when_moving(track):
    stream = inject(gps_stream(track, sigma_m=1.5), "freeze", 300.3, 400.0)
    ch = GpsChecker()
    t = first_detection(ch, stream, FaultKind.FREEZE, evidence_rate=2.5)
    assert 0.0 < t - 300.3 <= 3.0
    # the jump reference went back to the last real fix: no jump when the freeze ends
    for tt, v in stream:
        if tt > t:
            ch.update(tt, v, evidence_rate=2.5)
    assert ch.jump.latch.n_detections == 0
    assert ch.level == Level.OK


def test_gps_freeze_not_flagged_without_motion_evidence(track):
    stream = inject(gps_stream(track, sigma_m=1.5), "freeze", 300.3, 400.0)
    ch = GpsChecker()
    assert math.isnan(first_detection(ch, stream, FaultKind.FREEZE, evidence_rate=0.0))


def test_moored_boat_quantised_gps_jitter_for_hours_is_no_fault():
    moored = make_track(4 * 3600.0, dt=0.5, moored=True)
    # correlated 1.5 m jitter, 3-decimal NMEA minutes: long runs of identical fixes
    stream = gps_stream(moored, sigma_m=1.5, corr_s=60.0, quantum_min=0.001, seed=11)
    ch = GpsChecker()
    identical = max_identical_run(stream)
    assert identical >= 10  # the test really contains frozen-looking stretches
    for t, v in stream:
        ch.update(t, v, evidence_rate=0.0)  # nothing says the boat moves
        assert ch.level == Level.OK, (t, ch.faults)


def max_identical_run(stream):
    best = run = 0
    for (_, a), (_, b) in zip(stream, stream[1:], strict=False):
        run = run + 1 if a == b else 0
        best = max(best, run)
    return best


def test_gps_receiver_reported_std_widens_the_region():
    cfg = GpsCheckConfig(assumed_std_m=1.0)
    a, b = (47.0, 8.0, 10.0), (47.0 + math.degrees(40.0 / 6371008.8), 8.0, 10.0)
    assert GpsChecker(cfg).jump.ratio_fn(a, b, 1.0) < 1.0  # 10 m sigma: reachable
    assert GpsChecker(cfg).jump.ratio_fn(a[:2], b[:2], 1.0) > 1.0  # 1 m assumed: a jump


def test_gps_step_m_matches_a_known_distance():
    # one minute of latitude is ~1852 m
    assert gps_step_m((47.0, 8.0), (47.0 + 1.0 / 60.0, 8.0)) == pytest.approx(1853.2, rel=2e-3)
    # across the antimeridian
    assert gps_step_m((0.0, 179.9999), (0.0, -179.9999)) == pytest.approx(22.2, rel=1e-2)


# ------------------------------------------------------------------ stale


def test_stale_within_3_learnt_periods_and_clears_on_return(track):
    stream = inject(gps_stream(track, period_s=1.0), "stale", 300.05, 320.0)
    ch = GpsChecker()
    feed = iter(stream)
    pending = next(feed)
    detected = math.nan
    last_msg = math.nan
    for tk in ticks(0.0, 330.0, 0.1):
        while pending is not None and pending[0] <= tk + 1e-9:
            ch.update(*pending)
            last_msg = pending[0]
            pending = next(feed, None)
        ch.tick(tk)
        if math.isnan(detected) and FaultKind.STALE in ch.faults:
            detected = tk
            assert ch.level == Level.STALE
            assert 300.0 + 2.0 < detected <= last_msg + 3 * 1.0
    assert not math.isnan(detected)
    assert ch.level == Level.OK  # messages came back at 320 s


def test_stale_with_configured_period_and_never_heard():
    s = StaleCheck(stale_periods=2.5, expected_period_s=0.2, startup_grace_s=3.0)
    s.evaluate(0.0)
    assert not s.evaluate(2.9).active
    assert s.evaluate(3.1).active  # never heard after the grace period
    s.message(3.2)
    assert not s.evaluate(3.3).active
    assert not s.evaluate(3.7).active  # 0.5 s = 2.5 periods: not yet
    assert s.evaluate(3.75).active


def test_slow_stream_is_not_stale_while_its_period_is_learnt():
    ch = WindChecker()  # fallback period 0.25 s, but this vane talks every 4 s
    for k in range(6):
        ch.update(4.0 * k, (0.5, 5.0))
        for tk in (4.0 * k + 1.0, 4.0 * k + 3.9):
            ch.tick(tk)
            assert FaultKind.STALE not in ch.faults
    assert ch.stale.period_s == 4.0


# ------------------------------------------------------------------ IMU


def test_imu_heading_jump_detected_on_the_sample(track):
    stream = inject(imu_stream(track), "jump", 250.0, 250.05, offset=(0.6, 0.0))
    ch = ImuChecker()
    t = first_detection(ch, stream, FaultKind.JUMP)
    assert t == pytest.approx(250.0)


def test_imu_heading_jump_across_north_is_not_a_jump():
    ch = ImuChecker()
    ch.update(0.0, (2 * math.pi - 0.01, 0.1))
    ch.update(0.1, (0.005, 0.1))
    assert ch.level == Level.OK


def test_imu_yaw_rate_jump_detected(track):
    stream = inject(imu_stream(track), "jump", 250.0, 250.05, offset=(0.0, 0.8))
    t = first_detection(ImuChecker(), stream, FaultKind.JUMP)
    assert t == pytest.approx(250.0)


def test_imu_zero_output_detected_on_first_sample(track):
    stream = inject(imu_stream(track), "zero", 100.03)
    ch = ImuChecker()
    t = first_detection(ch, stream, FaultKind.ZERO)
    assert samples_after(stream, 100.03, t) == 1


def test_imu_bitwise_freeze_detected_within_3_s_even_when_moored():
    moored = make_track(200.0, moored=True)
    stream = inject(imu_stream(moored), "freeze", 100.02)
    t = first_detection(ImuChecker(), stream, FaultKind.FREEZE)
    assert 0.0 < t - 100.02 <= 3.0


def test_imu_freeze_of_a_quantised_imu_caught_by_its_own_yaw_rate(track):
    # an IMU whose output is not always noisy (identical values allowed), frozen while the
    # boat turns: the frozen yaw rate itself says the heading must change
    cfg = ImuCheckConfig(identical_is_fault=False)
    stream = inject(imu_stream(track), "freeze", 22.0)
    frozen_rate = [v for t, v in stream if t >= 22.0][0][1]
    assert abs(frozen_rate) > 0.03
    ch = ImuChecker(cfg)
    t = math.nan
    for tt, v in stream:
        ch.update(tt, v, evidence_rate=v[1])
        if FaultKind.FREEZE in ch.faults:
            t = tt
            break
    assert 0.0 < t - 22.0 <= 3.0


def test_imu_still_heading_with_noisy_rate_is_no_freeze():
    # a steady AHRS heading (e.g. fused, smooth) with a noisy zero-mean gyro: the signed
    # integral of the rate stays small, so there is no evidence the heading must change
    import numpy as np

    rng = np.random.default_rng(3)
    ch = ImuChecker(ImuCheckConfig(identical_is_fault=False))
    for k in range(20000):
        t = 0.1 * k
        ch.update(t, (1.0 + 0.001 * rng.normal(), 0.01 * rng.normal()), evidence_rate=0.0)
        assert ch.level == Level.OK


def smoothed_course(t, course0, course1, tau_s=8.0):
    """A course smoothed with time constant ``tau_s`` (the monitor's COG evidence), ``t`` s
    after the real course stepped from ``course0`` to ``course1`` (rad)."""
    return course1 + (course0 - course1) * math.exp(-t / tau_s)


def test_imu_steady_heading_with_the_smoothed_course_catching_up_is_no_freeze():
    # just after a turn onto 1.6 rad the heading holds while the smoothed course is still
    # 0.9 rad behind and turns 0.4 rad onto it in 5 s: that confirms the heading
    ch = ImuChecker()
    for k in range(60):
        t = 0.1 * k
        heading = 1.6 + 0.003 * math.sin(1.7 * k)  # compass noise, never bitwise equal
        ch.update(t, (heading, 0.001 * math.cos(k)), evidence_angle=smoothed_course(t + 4.0, 0.7, 1.6))
        assert FaultKind.FREEZE not in ch.faults, (t, ch.status().values)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_imu_frozen_heading_with_the_course_running_away_is_a_freeze(direction):
    # the heading (noisy, not bitwise frozen) and yaw rate hold while the course over ground
    # leaves the heading at 0.15 rad/s, to either side and from a lagging start on that side
    ch = ImuChecker()
    t_freeze = math.nan
    for k in range(60):
        t = 0.1 * k
        heading = 1.6 + 0.003 * math.sin(1.7 * k)
        course = 1.6 + direction * (0.1 + 0.15 * t)
        ch.update(t, (heading, 0.001 * math.cos(k)), evidence_angle=course)
        if FaultKind.FREEZE in ch.faults:
            t_freeze = t
            break
    # 0.25 rad away (0.1 rad of course change at the 0.4 weight) takes 1.7 s; 2 s window
    assert 2.0 <= t_freeze <= 2.2


# ------------------------------------------------------------------ wind


def test_wind_zero_output_detected_on_first_sample(track):
    stream = inject(wind_stream(track), "zero", 400.1)
    ch = WindChecker()
    t = first_detection(ch, stream, FaultKind.ZERO)
    assert samples_after(stream, 400.1, t) == 1


def test_wind_jump_detected_on_the_sample(track):
    stream = inject(wind_stream(track), "jump", 400.0, 400.2, offset=(1.5, 0.0))
    t = first_detection(WindChecker(), stream, FaultKind.JUMP)
    assert t == pytest.approx(400.0)


def test_wind_freeze_detected_within_3_s_when_the_boat_turns(track):
    stream = inject(wind_stream(track, tws_mps=6.0), "freeze", 300.1)
    ch = WindChecker()
    t = math.nan
    for tt, v in stream:
        ch.update(tt, v, evidence_rate=v[1] * 0.06)  # turning at 0.06 rad/s
        if FaultKind.FREEZE in ch.faults:
            t = tt
            break
    assert 0.0 < t - 300.1 <= 3.0


def test_becalmed_wind_is_not_a_fault():
    ch = WindChecker()
    # vane stuck where the last puff left it, cups at 0, then the unit says "invalid"
    for k in range(400):
        ch.update(0.25 * k, (1.29, 0.0), evidence_rate=0.0)
    for k in range(400, 1200):
        ch.update(
            0.25 * k,
            (math.nan, math.nan),
            evidence_rate=0.0,
            exempt_invalid=ch.becalmed,
            zero_plausible=ch.becalmed,
        )
    for k in range(1200, 1300):
        ch.update(0.25 * k, (0.0, 0.0), zero_plausible=ch.becalmed)
    assert ch.level == Level.OK
    assert ch.becalmed


def test_wind_vector_distance_handles_angle_wrap():
    assert wind_distance((math.pi - 0.01, 5.0), (-math.pi + 0.01, 5.0)) == pytest.approx(0.1, rel=1e-3)


# ------------------------------------------------------------------ no false alarms


def test_no_false_alarm_on_hours_of_nominal_noisy_streams():
    track = make_track(2 * 3600.0, dt=0.1, wave_yaw_amp_rad=0.05, seed=21)
    streams = {
        "gps": (GpsChecker(), gps_stream(track, sigma_m=2.0, seed=22), 2.5),
        "imu": (ImuChecker(), imu_stream(track, period_s=0.25, seed=23), 0.0),
        "wind": (WindChecker(), wind_stream(track, period_s=0.5, seed=24), 0.0),
    }
    for name, (ch, stream, ev) in streams.items():
        next_tick = 0.0
        for t, v in stream:
            rate = ev if name != "imu" else (v[1] if abs(v[1]) > 0.02 else 0.0)
            if name == "wind":
                rate = v[1] * abs(float(track.yaw_rate[int(t / 0.1)])) + 0.01
            ch.update(t, v, evidence_rate=rate)
            if t >= next_tick:
                ch.tick(t + 0.05)
                next_tick += 1.0
            assert ch.level == Level.OK, (name, t, ch.faults, ch.status().values)
        assert len(stream) >= 2 * 3600  # at least one sample a second for 2 h


# ------------------------------------------------------------------ R_s (eq. 40)


def test_weighted_residual_combines_kinds():
    cfg = WindCheckConfig(weights=CheckWeights(jump=0.5, freeze=0.5))
    ch = WindChecker(cfg)
    ch.update(0.0, (0.2, 5.0))
    ch.update(0.25, (2.5, 5.0))  # wild angle: jump only, weight 0.5
    assert ch.faults == (FaultKind.JUMP,)
    assert ch.residual == pytest.approx(0.5) and ch.level == Level.WARN
    ch.update(0.5, (0.0, 0.0))  # zeros (weight 1) on top
    assert ch.residual == pytest.approx(1.5) and ch.level == Level.ERROR
    st = ch.status()
    assert set(st.detected_at) == {"jump", "zero"} and st.values["R_s"] == pytest.approx(1.5)


def test_freeze_check_evidence_by_course_angle():
    fc = FreezeCheck(
        lambda a, b: abs(a[0] - b[0]),
        radius=0.02,
        window_s=2.0,
        min_samples=3,
        min_expected_change=0.1,
        identical_is_fault=False,
    )
    for k in range(31):
        r = fc.update(0.1 * k, (1.0,), evidence_angle=0.2 + 0.005 * k)
    assert r.active and fc.expected_change == pytest.approx(0.15)


# ------------------------------------------------------------------ bad input


def test_bad_config_and_values_raise_health_error():
    with pytest.raises(HealthError, match="max_speed_mps"):
        GpsCheckConfig(max_speed_mps=-1.0)
    with pytest.raises(HealthError, match="freeze_min_samples"):
        ImuCheckConfig(freeze_min_samples=0)
    with pytest.raises(HealthError, match="warn_threshold"):
        WindCheckConfig(warn_threshold=2.0)
    with pytest.raises(HealthError, match="weights.jump"):
        WindCheckConfig(weights=CheckWeights(jump=-1.0))
    with pytest.raises(HealthError, match="gps value needs"):
        GpsChecker().update(0.0, (1.0,))
    with pytest.raises(HealthError, match="time must be finite"):
        ImuChecker().update(math.nan, (1.0, 0.0))


def test_time_going_back_resets_the_stream():
    ch = ImuChecker()
    ch.update(10.0, (1.0, 0.0))
    ch.update(10.1, (1.0, 0.0))
    ch.update(5.0, (2.5, 0.0))  # bag restarted: no jump against the old stream
    assert ch.level == Level.OK


# ------------------------------------------------------------------ random walk (sim style)


def random_walk(stream, t0, steps, seed=0):
    """Add a random walk growing by N(0, step_i) per sample on each field (the simulator's
    ``random_walk`` fault)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    off = [0.0] * len(steps)
    out = []
    for t, v in stream:
        if t >= t0:
            off = [o + s * rng.normal() for o, s in zip(off, steps, strict=False)]
            v = tuple(a + b for a, b in zip(v, off, strict=False))
        out.append((t, v))
    return out


@pytest.mark.parametrize("seed", range(5))
def test_imu_yaw_rate_random_walk_is_caught_as_drift(track, seed):
    # only the yaw rate wanders (0.05 rad/s per sample at 10 Hz): each step passes the
    # jump check, the heading/rate invariant does not
    stream = random_walk(imu_stream(track, seed=seed), 300.0, (0.0, 0.05), seed=seed)
    ch = ImuChecker()
    t = math.nan
    for tt, v in stream:
        ch.update(tt, v)
        if ch.level == Level.ERROR:
            t = tt
            break
    assert FaultKind.DRIFT in ch.faults and FaultKind.JUMP not in ch.faults
    assert 0.0 < t - 300.0 <= 3.0


def test_gps_and_heading_random_walk_caught_within_seconds(track):
    # the simulator's random walk: 10 m (GPS, 5 Hz) or 0.2 rad (heading, 10 Hz) 1-sigma per
    # sample. Single steps are often inside the noise margin, so detection is statistical:
    # over 10 seeds the median delay is <= 1 s and the worst <= 3 s.
    import numpy as np

    dlat = math.degrees(10.0 / 6371008.8)
    for name in ("gps", "imu"):
        delays = []
        for seed in range(10):
            if name == "gps":
                ch = GpsChecker()
                stream = random_walk(
                    gps_stream(track, period_s=0.2, sigma_m=1.0, report_std=True, seed=seed),
                    300.0,
                    (dlat, dlat),
                    seed,
                )
            else:
                ch = ImuChecker()
                stream = random_walk(imu_stream(track, seed=seed), 300.0, (0.2, 0.0), seed)
            t = math.inf
            for tt, v in stream:
                ch.update(tt, v)
                assert tt >= 300.0 or ch.level == Level.OK
                if ch.level == Level.ERROR:
                    t = tt
                    break
            delays.append(t - 300.0)
        assert float(np.median(delays)) <= 1.0 and max(delays) <= 3.0, (name, delays)
