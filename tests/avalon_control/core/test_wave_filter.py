"""The wave filter separates the low-frequency heading from the wave-frequency yaw motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_control.core.errors import ControlConfigError
from avalon_control.core.wave_filter import EncounterFrequency, WaveFilter, WaveFilterConfig, wave_transition

D = math.radians
DT = 0.1


def _synthetic(seed: int, omega_w: float = 1.8, amp_deg: float = 4.0, duration_s: float = 240.0):
    """LF heading (a slow weave), its yaw rate and acceleration, and IMU heading / yaw rate with
    a wave-frequency oscillation and white noise of the simulator's IMU."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, DT)
    w_lf = 2.0 * math.pi / 80.0
    psi_lf = 1.0 + D(10.0) * np.sin(w_lf * t)
    r_lf = D(10.0) * w_lf * np.cos(w_lf * t)
    a_lf = -D(10.0) * w_lf**2 * np.sin(w_lf * t)
    psi_w = D(amp_deg) * np.sin(omega_w * t + 0.3)
    r_w = D(amp_deg) * omega_w * np.cos(omega_w * t + 0.3)
    heading = np.mod(psi_lf + psi_w + rng.normal(0.0, D(0.5), t.size), 2.0 * math.pi)
    yaw_rate = r_lf + r_w + rng.normal(0.0, D(0.3), t.size)
    return t, psi_lf, r_lf, a_lf, heading, yaw_rate


def _run(cfg: WaveFilterConfig, heading, yaw_rate, accel):
    f = WaveFilter(cfg)
    est = [
        f.update(DT, float(h), float(r), float(a)) for h, r, a in zip(heading, yaw_rate, accel, strict=True)
    ]
    return (
        np.array([e.heading for e in est]),
        np.array([e.yaw_rate for e in est]),
        np.array([e.omega_e for e in est]),
    )


def _amplitude_at(t: np.ndarray, x: np.ndarray, omega: float) -> float:
    """Least-squares amplitude of the omega component of x (with a mean and a trend)."""
    a = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(a, x, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


@pytest.mark.parametrize("seed", [1, 2])
def test_filter_separates_the_low_frequency_heading_from_the_waves(seed: int) -> None:
    omega_w = 1.8
    t, psi_lf, r_lf, a_lf, heading, yaw_rate = _synthetic(seed, omega_w)
    h_est, r_est, omega = _run(WaveFilterConfig(), heading, yaw_rate, a_lf)
    late = t >= 60.0
    # the encounter frequency was found from the IMU alone
    assert abs(np.median(omega[late]) - omega_w) < 0.1 * omega_w
    err = np.angle(np.exp(1j * (h_est - psi_lf)))[late]
    raw = np.angle(np.exp(1j * (heading - psi_lf)))[late]
    # the wave component is attenuated to a tenth or less in the heading and the yaw rate
    assert _amplitude_at(t[late], err, omega_w) < 0.1 * _amplitude_at(t[late], raw, omega_w)
    assert _amplitude_at(t[late], (r_est - r_lf)[late], omega_w) < 0.1 * _amplitude_at(
        t[late], (yaw_rate - r_lf)[late], omega_w
    )
    # and the low-frequency heading is tracked within 0.75 deg RMS (raw: about 3 deg)
    assert np.sqrt(np.mean(err**2)) < D(0.75) < 0.3 * np.sqrt(np.mean(raw**2))


def test_filter_follows_a_new_heading_without_the_model_input() -> None:
    """No model acceleration (a boat the model does not know): the bias state and the IMU
    still carry the estimate to a new steady heading."""
    t = np.arange(0.0, 120.0, DT)
    psi = np.where(t < 30.0, 0.5, 0.5 + D(20.0) * np.minimum(1.0, (t - 30.0) / 10.0))
    rate = np.where((t >= 30.0) & (t < 40.0), D(2.0), 0.0)
    heading = psi + D(3.0) * np.sin(1.5 * t)
    yaw_rate = rate + D(3.0) * 1.5 * np.cos(1.5 * t)
    h_est, _, _ = _run(WaveFilterConfig(), heading, yaw_rate, np.zeros_like(t))
    assert abs(h_est[-1] - psi[-1]) < D(0.5)


def test_encounter_frequency_from_zero_crossings() -> None:
    ef = EncounterFrequency(WaveFilterConfig(omega_initial_rps=0.6))
    for k in range(3000):
        ef.update(k * DT, D(5.0) * math.sin(1.2 * k * DT))
    assert ef.omega == pytest.approx(1.2, rel=0.05)
    # noise inside the hysteresis band is no crossing
    before = ef.crossings
    for k in range(3000, 3100):
        ef.update(k * DT, D(0.1) * (-1) ** k)
    assert ef.crossings == before


def test_wave_transition_is_the_damped_oscillator() -> None:
    from scipy.linalg import expm

    omega, lam, dt = 1.3, 0.1, 0.1
    a = np.array([[0.0, 1.0], [-(omega**2), -2.0 * lam * omega]])
    assert np.allclose(wave_transition(omega, lam, dt), expm(a * dt), atol=1e-12)


def test_config_rejects_bad_values_with_the_name() -> None:
    with pytest.raises(ControlConfigError, match="mode"):
        WaveFilterConfig(mode="notch")
    with pytest.raises(ControlConfigError, match="omega_min_rps"):
        WaveFilterConfig(omega_min_rps=5.0, omega_max_rps=4.0)
    with pytest.raises(ControlConfigError, match="wave_damping"):
        WaveFilterConfig(wave_damping=1.0)


def test_a_gap_restarts_the_estimate_from_the_measurement() -> None:
    wf = WaveFilter()
    for k in range(100):
        wf.update(0.1, 1.0 + 0.05 * math.sin(2.0 * k * 0.1), 0.1 * math.cos(2.0 * k * 0.1), 0.0)
    # a node that switches from sim time to wall time sees a step of ~1e9 s
    est = wf.update(1.8e9, 2.0, 0.0, 0.0)
    assert est.heading == pytest.approx(2.0) and est.yaw_rate == 0.0
    assert est.wave_heading == 0.0 and est.wave_yaw_rate == 0.0
    for _ in range(20):  # and it goes on from there, finite
        est = wf.update(0.1, 2.0, 0.0, 0.0)
    assert math.isfinite(est.heading) and est.heading == pytest.approx(2.0, abs=0.01)
