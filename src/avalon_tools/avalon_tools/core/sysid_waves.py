"""The sea state of a log, for system identification: regular waves estimated from the IMU.

The boat model (``avalon_common.core.model``, eq. 11-12) forces the hull with regular waves
of height ``H``, period ``T`` and travel direction ``psi_w`` whose phase at the boat is
``k (x cos psi_w + y sin psi_w) - omega t`` (``k = omega^2 / g``). A small boat follows waves
much longer than itself, so its pitch is the sea surface's slope along the hull:

    tan(pitch) = s(t) cos(psi_w - psi),   s(t) = -(k H / 2) sin(phase)

(the slope across the hull shows in the roll, mixed with the heel). :func:`estimate_waves`
fits ``H``, ``T``, ``psi_w`` and the phase to the measured pitch, heading and the track
integrated from the GPS velocity: a periodogram over (omega, psi_w) on the first
``first_window_s`` picks the start (the boat's own speed makes the encounter frequency
depend on the direction, which is how the direction is told from its opposite), then
``scipy.optimize.least_squares`` refines it on windows doubling to the whole log (the phase
must stay locked over hundreds of periods: a long window fitted from scratch has many local
minima in omega). The result is expressed as the model wants it: a time shift, so that the
model's phase at ``t - time_shift_s`` and the integrated position is the measured one.

Irregular seas are a sum of such waves; this estimator keeps the dominant one, which is what
the simulator makes and what a swell is. A log whose pitch shows no wave above the sensor
noise gets ``height_m = 0`` and the fit runs without waves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

G = 9.81  # m/s^2, as the model's deep-water dispersion uses


@dataclass(frozen=True)
class WaveEstimate:
    """Regular waves: height m (crest to trough), period s, direction travelled towards
    (compass rad), and the time shift s that puts the model's phase on the log's (the model
    is stepped at ``t - time_shift_s``); ``pitch_rms`` is the RMS of the measured pitch and
    ``residual_rms`` of the fit's residual (rad)."""

    height_m: float
    period_s: float
    towards: float
    time_shift_s: float
    pitch_rms: float
    residual_rms: float

    @property
    def present(self) -> bool:
        """Whether waves were found (height > 0)."""
        return self.height_m > 0.0


NO_WAVES = WaveEstimate(0.0, 0.0, 0.0, 0.0, math.nan, math.nan)


def _design(
    omega: float, towards: float, t: np.ndarray, x: np.ndarray, y: np.ndarray, hdg: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The two regressors of tan(pitch) = (a cos(theta) + b sin(theta)) cos(psi_w - psi),
    theta = k (x cos psi_w + y sin psi_w) - omega t: linear in (a, b)."""
    k = omega * omega / G
    theta = k * (x * math.cos(towards) + y * math.sin(towards)) - omega * t
    c = np.cos(towards - hdg)
    return c * np.cos(theta), c * np.sin(theta)


def _periodogram_start(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    hdg: np.ndarray,
    z: np.ndarray,
    period_range_s: tuple[float, float],
) -> tuple[float, float]:
    """(omega, towards) maximising the matched-filter power |sum z c e^{-i theta}|^2 on a
    grid fine enough for the window (omega step pi / (4 window), direction step 5 deg)."""
    span = float(t[-1] - t[0])
    w_lo, w_hi = 2 * math.pi / period_range_s[1], 2 * math.pi / period_range_s[0]
    omegas = np.arange(w_lo, w_hi, math.pi / (4.0 * max(span, 1.0)))
    best = (-1.0, w_lo, 0.0)
    for towards in np.radians(np.arange(0.0, 360.0, 5.0)):
        e = x * math.cos(towards) + y * math.sin(towards)
        c = np.cos(towards - hdg)
        theta = np.outer(omegas * omegas / G, e) - np.outer(omegas, t)
        zc = z * c
        power = np.abs(np.exp(-1j * theta) @ zc) ** 2 / max(float(c @ c), 1e-9)
        i = int(np.argmax(power))
        if power[i] > best[0]:
            best = (float(power[i]), float(omegas[i]), float(towards))
    return best[1], best[2]


def _refine(
    p: np.ndarray, t: np.ndarray, x: np.ndarray, y: np.ndarray, hdg: np.ndarray, z: np.ndarray
) -> np.ndarray:
    """(omega, towards, a, b) fitted to tan(pitch) ``z`` from the start ``p``."""

    def res(q: np.ndarray) -> np.ndarray:
        ca, sa = _design(q[0], q[1], t, x, y, hdg)
        return q[2] * ca + q[3] * sa - z

    return np.asarray(least_squares(res, p, x_scale="jac", max_nfev=60).x)


def estimate_waves(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    heading: np.ndarray,
    pitch: np.ndarray,
    period_range_s: tuple[float, float] = (1.5, 15.0),
    first_window_s: float = 120.0,
    min_snr: float = 2.0,
    step_s: float = 0.2,
) -> WaveEstimate:
    """Regular waves from a log (see the module docstring): times s, NED track m (over
    ground, any origin), heading compass rad, pitch rad (+ bow up), all on one grid (NaN
    where unknown). Waves whose fitted pitch amplitude is under ``min_snr`` times the
    residual's RMS count as none. Decimated to ``step_s`` (waves are slower than 1.5 s)."""
    ok = np.isfinite(t) & np.isfinite(x) & np.isfinite(y) & np.isfinite(heading) & np.isfinite(pitch)
    n_dec = max(1, int(round(step_s / max(float(np.median(np.diff(t))), 1e-3))))
    idx = np.flatnonzero(ok)[::n_dec]
    if len(idx) < 50:
        return NO_WAVES
    t, x, y, hdg = t[idx], x[idx], y[idx], heading[idx]
    z = np.tan(pitch[idx])
    z = z - np.mean(z)  # the trim is not a wave
    pitch_rms = float(np.sqrt(np.mean(z * z)))
    win = t <= t[0] + first_window_s
    omega, towards = _periodogram_start(t[win], x[win], y[win], hdg[win], z[win], period_range_s)
    ca, sa = _design(omega, towards, t[win], x[win], y[win], hdg[win])
    ab = np.linalg.lstsq(np.stack([ca, sa], axis=1), z[win], rcond=None)[0]
    p = np.array([omega, towards, ab[0], ab[1]])
    span = first_window_s
    while True:
        win = t <= t[0] + span
        p = _refine(p, t[win], x[win], y[win], hdg[win], z[win])
        if win.all():
            break
        span *= 2.0
    omega, towards, a, b = (float(v) for v in p)
    ca, sa = _design(omega, towards, t, x, y, hdg)
    resid = a * ca + b * sa - z
    r_rms = float(np.sqrt(np.mean(resid * resid)))
    amp = math.hypot(a, b)
    if omega <= 0.0 or not amp > min_snr * r_rms:
        return WaveEstimate(0.0, 0.0, 0.0, 0.0, pitch_rms, r_rms)
    # a cos(theta) + b sin(theta) = amp cos(theta - phi); the model's slope is
    # -(kH/2) sin(theta_m) = (kH/2) cos(theta_m + pi/2), so theta_m = theta - phi - pi/2,
    # and theta_m = theta + omega shift
    k = omega * omega / G
    phi = math.atan2(b, a)
    shift = -(phi + 0.5 * math.pi) / omega
    return WaveEstimate(2.0 * amp / k, 2 * math.pi / omega, towards % (2 * math.pi), shift, pitch_rms, r_rms)


def wave_slope_across(
    w: WaveEstimate, t: np.ndarray, x: np.ndarray, y: np.ndarray, hdg: np.ndarray
) -> np.ndarray:
    """Sea-surface slope across the hull (rise to starboard per metre) of ``w`` at the log's
    times and track: what the IMU adds to the heel in its roll."""
    if not w.present:
        return np.zeros_like(t)
    omega = 2 * math.pi / w.period_s
    k = omega * omega / G
    phase = k * (x * math.cos(w.towards) + y * math.sin(w.towards)) - omega * (t - w.time_shift_s)
    s = -0.5 * k * w.height_m * np.sin(phase)
    return np.asarray(s * np.sin(w.towards - hdg))
