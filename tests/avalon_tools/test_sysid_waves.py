"""Regular waves estimated from the IMU pitch along a track: a synthetic log made with the
sea surface the simulator's IMU sees (eq. 11-12), noise on the pitch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_tools.core.sysid_waves import G, estimate_waves, wave_slope_across


def _log(height: float, period: float, towards: float, seed: int = 0):
    """A boat sailing 300 s at 1.8 m/s on headings changing every 50 s, and the pitch its
    IMU shows in waves (0.3 deg noise); the sea's phase is zero at t = 0, x = y = 0."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 300.0, 0.1)
    hdg = np.radians(np.array([40.0, 130.0, 220.0, 310.0, 10.0, 180.0]))[(t // 50).astype(int)]
    hdg = hdg + 0.05 * np.sin(0.7 * t)
    x = np.cumsum(1.8 * np.cos(hdg)) * 0.1
    y = np.cumsum(1.8 * np.sin(hdg)) * 0.1
    omega = 2 * math.pi / period
    k = omega * omega / G
    s = -0.5 * k * height * np.sin(k * (x * math.cos(towards) + y * math.sin(towards)) - omega * t)
    pitch = np.arctan(s * np.cos(towards - hdg)) + math.radians(0.3) * rng.standard_normal(len(t))
    return t, x, y, hdg, pitch, s


def test_waves_come_back_from_the_pitch_with_the_models_phase():
    towards = math.radians(70.0)
    t, x, y, hdg, pitch, s = _log(0.6, 3.5, towards)
    w = estimate_waves(t, x, y, hdg, pitch)
    assert w.present
    assert w.height_m == pytest.approx(0.6, rel=0.03)
    assert w.period_s == pytest.approx(3.5, rel=0.002)
    assert abs(math.remainder(w.towards - towards, 2 * math.pi)) < math.radians(2.0)
    # the model stepped at t - time_shift_s sees the same sea surface slope across the hull
    across = s * np.sin(towards - hdg)
    got = wave_slope_across(w, t, x, y, hdg)
    assert np.sqrt(np.mean((got - across) ** 2)) < 0.1 * np.sqrt(np.mean(across**2))


def test_a_flat_sea_gives_no_waves():
    t, x, y, hdg, pitch, _ = _log(0.0, 3.5, 0.0, seed=1)
    w = estimate_waves(t, x, y, hdg, pitch)
    assert not w.present
    assert np.all(wave_slope_across(w, t, x, y, hdg) == 0.0)
