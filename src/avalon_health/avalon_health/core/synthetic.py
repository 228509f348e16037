"""Cheap synthetic sensor streams with injected faults, for tests and benchmarks.

Not a simulator: a kinematic track (heading, yaw rate, speed over ground, position) and
noisy GPS / IMU / apparent-wind samples derived from it, vectorised with numpy. Faults are
applied to a stream afterwards (:func:`inject`). A stream is a list of ``(t, value)`` with
values as :class:`~.monitor.HealthMonitor` takes them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from avalon_common.core.angles import wrap_2pi_array, wrap_pi_array
from avalon_common.core.geodesy import metres_per_radian

from .common import HealthError

if TYPE_CHECKING:
    from .monitor import HealthMonitor, HealthReport

Stream = list[tuple[float, tuple[float, ...]]]


@dataclass(frozen=True)
class Track:
    """Ground truth on a regular grid: t s, x/y NED m, heading compass rad, yaw_rate rad/s,
    sog m/s (the track assumes no current and no leeway: course = heading)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    sog: np.ndarray


def make_track(
    duration_s: float,
    dt: float = 0.05,
    speed_mps: float = 2.5,
    turn_amp_rad_s: float = 0.05,
    turn_period_s: float = 90.0,
    heading0: float = 0.3,
    wave_yaw_amp_rad: float = 0.0,
    wave_period_s: float = 4.0,
    moored: bool = False,
    seed: int = 0,
) -> Track:
    """A boat sailing with slowly varying yaw rate (sinusoid plus a small random part) and
    optional wave-induced yaw; ``moored`` swings slowly about an anchor point at zero speed."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s + 1e-9, dt)
    if moored:
        heading = heading0 + 0.2 * np.sin(2 * np.pi * t / 120.0)
        yaw = 0.2 * 2 * np.pi / 120.0 * np.cos(2 * np.pi * t / 120.0)
        z = np.zeros_like(t)
        return Track(t, z, z.copy(), wrap_2pi_array(heading), yaw, z.copy())
    # smooth random yaw-rate component: low-pass filtered white noise
    k = max(1, int(10.0 / dt))
    noise = np.convolve(rng.normal(0.0, 1.0, t.size + k), np.ones(k) / k, mode="same")[: t.size]
    yaw = turn_amp_rad_s * np.sin(2 * np.pi * t / turn_period_s) + 0.3 * turn_amp_rad_s * noise
    if wave_yaw_amp_rad > 0:
        w = 2 * np.pi / wave_period_s
        yaw = yaw + wave_yaw_amp_rad * w * np.cos(w * t)
    heading = heading0 + np.concatenate([[0.0], np.cumsum(0.5 * (yaw[1:] + yaw[:-1]) * dt)])
    sog = np.full_like(t, speed_mps)
    x = np.concatenate([[0.0], np.cumsum(sog[:-1] * np.cos(heading[:-1]) * dt)])
    y = np.concatenate([[0.0], np.cumsum(sog[:-1] * np.sin(heading[:-1]) * dt)])
    return Track(t, x, y, wrap_2pi_array(heading), yaw, sog)


def _sample(track: Track, period_s: float, phase_s: float = 0.0) -> np.ndarray:
    ts = np.arange(track.t[0] + phase_s, track.t[-1] + 1e-9, period_s)
    return np.clip(np.searchsorted(track.t, ts - 1e-9), 0, track.t.size - 1)


def ned_to_latlon(x: np.ndarray, y: np.ndarray, origin: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Small-area inverse of the equirectangular projection at ``origin`` (deg), WGS84 radii there."""
    lat0, lon0 = origin
    north_m_per_rad, east_m_per_rad = metres_per_radian(lat0)
    lat = lat0 + np.degrees(x / north_m_per_rad)
    lon = lon0 + np.degrees(y / east_m_per_rad)
    return lat, lon


def gps_stream(
    track: Track,
    period_s: float = 1.0,
    sigma_m: float = 1.5,
    corr_s: float = 0.0,
    quantum_min: float = 0.0,
    origin: tuple[float, float] = (47.0, 8.4),
    report_std: bool = False,
    seed: int = 1,
) -> Stream:
    """GPS fixes ``(lat, lon[, std])``: noise sigma_m per axis, white (corr_s = 0) or AR(1)
    with correlation time corr_s; ``quantum_min`` > 0 rounds to NMEA minutes resolution
    (0.001 = 3 decimals)."""
    rng = np.random.default_rng(seed)
    idx = _sample(track, period_s)
    n = idx.size
    e = rng.normal(0.0, sigma_m, (n, 2))
    if corr_s > 0:
        a = math.exp(-period_s / corr_s)
        for i in range(1, n):
            e[i] = a * e[i - 1] + math.sqrt(1 - a * a) * e[i]
    lat, lon = ned_to_latlon(track.x[idx] + e[:, 0], track.y[idx] + e[:, 1], origin)
    if quantum_min > 0:
        q = quantum_min / 60.0
        lat, lon = np.round(lat / q) * q, np.round(lon / q) * q
    ts = track.t[idx]
    if report_std:
        return [(float(ts[i]), (float(lat[i]), float(lon[i]), sigma_m)) for i in range(n)]
    return [(float(ts[i]), (float(lat[i]), float(lon[i]))) for i in range(n)]


def gps_vel_stream(track: Track, period_s: float = 1.0, sigma_mps: float = 0.05, seed: int = 2) -> Stream:
    """GPS velocity ``(sog, cog)`` with noise on the NED components (m/s)."""
    rng = np.random.default_rng(seed)
    idx = _sample(track, period_s)
    vn = track.sog[idx] * np.cos(track.heading[idx]) + rng.normal(0, sigma_mps, idx.size)
    ve = track.sog[idx] * np.sin(track.heading[idx]) + rng.normal(0, sigma_mps, idx.size)
    sog, cog = np.hypot(vn, ve), wrap_2pi_array(np.arctan2(ve, vn))
    return [(float(track.t[i]), (float(s), float(c))) for i, s, c in zip(idx, sog, cog, strict=False)]


def imu_stream(
    track: Track, period_s: float = 0.1, sigma_heading: float = 0.005, sigma_rate: float = 0.01, seed: int = 3
) -> Stream:
    """IMU samples ``(heading, yaw_rate)`` with white noise (rad, rad/s)."""
    rng = np.random.default_rng(seed)
    idx = _sample(track, period_s)
    h = wrap_2pi_array(track.heading[idx] + rng.normal(0, sigma_heading, idx.size))
    r = track.yaw_rate[idx] + rng.normal(0, sigma_rate, idx.size)
    return [(float(track.t[i]), (float(a), float(b))) for i, a, b in zip(idx, h, r, strict=False)]


def wind_stream(
    track: Track,
    tws_mps: float = 6.0,
    twd_rad: float = 0.0,
    period_s: float = 0.25,
    gust_sigma_mps: float = 0.8,
    gust_corr_s: float = 5.0,
    shift_sigma_rad: float = 0.08,
    sigma_angle: float = 0.03,
    sigma_speed: float = 0.15,
    seed: int = 4,
) -> Stream:
    """Apparent wind ``(angle, speed)`` from a gusty, shifty true wind (AR(1) gusts and
    shifts) and the boat's velocity, plus vane/cup noise."""
    rng = np.random.default_rng(seed)
    idx = _sample(track, period_s)
    n = idx.size
    a = math.exp(-period_s / gust_corr_s)
    g = np.zeros((n, 2))
    w = rng.normal(0.0, 1.0, (n, 2)) * math.sqrt(1 - a * a)
    for i in range(1, n):
        g[i] = a * g[i - 1] + w[i]
    tws = np.maximum(tws_mps + gust_sigma_mps * g[:, 0], 0.0)
    twd = twd_rad + shift_sigma_rad * g[:, 1]
    hd = track.heading[idx]
    # air velocity over ground (NED), blowing from twd
    an, ae = -tws * np.cos(twd), -tws * np.sin(twd)
    # relative to the boat
    rn = an - track.sog[idx] * np.cos(hd)
    re = ae - track.sog[idx] * np.sin(hd)
    speed = np.hypot(rn, re) + rng.normal(0, sigma_speed, n)
    frm = np.arctan2(-re, -rn) - hd + rng.normal(0, sigma_angle, n)
    ang = wrap_pi_array(frm)
    return [(float(track.t[i]), (float(x), float(abs(s)))) for i, x, s in zip(idx, ang, speed, strict=False)]


def inject(
    stream: Stream, kind: str, t_start: float, t_end: float = math.inf, offset: Sequence[float] | None = None
) -> Stream:
    """Apply a fault to the samples with ``t_start <= t < t_end``.

    kind: ``"zero"`` (all fields 0.0), ``"freeze"`` (repeat the last sample before
    ``t_start`` bit for bit), ``"stale"`` (drop samples), ``"jump"`` (add ``offset`` to
    each field: a wild point when the window holds one sample, else a step), ``"nan"``.
    """
    if kind not in ("zero", "freeze", "stale", "jump", "nan"):
        raise HealthError(f"unknown fault kind {kind!r}")
    out: Stream = []
    frozen: tuple[float, ...] | None = None
    for t, v in stream:
        if t < t_start or t >= t_end:
            out.append((t, v))
            if t < t_start:
                frozen = v
            continue
        if kind == "zero":
            out.append((t, tuple(0.0 for _ in v)))
        elif kind == "nan":
            out.append((t, tuple(math.nan for _ in v)))
        elif kind == "freeze":
            out.append((t, frozen if frozen is not None else v))
        elif kind == "jump":
            if offset is None:
                raise HealthError("jump fault needs an offset")
            out.append((t, tuple(a + b for a, b in zip(v, offset, strict=False))))
        # stale: drop
    return out


def merge(**streams: Stream) -> list[tuple[float, str, tuple[float, ...]]]:
    """Time-ordered ``(t, sensor, value)`` from named streams (stable for equal times)."""
    items = [(t, name, v) for name, s in streams.items() for t, v in s]
    items.sort(key=lambda e: e[0])
    return items


def ticks(t0: float, t1: float, period_s: float) -> Iterable[float]:
    """Monitor tick times from t0 to t1 inclusive."""
    n = int(math.floor((t1 - t0) / period_s + 1e-9))
    return (t0 + i * period_s for i in range(n + 1))


def drive(
    monitor: HealthMonitor,
    events: Sequence[tuple[float, str, tuple[float, ...]]],
    tick_period_s: float = 0.1,
    t_end: float | None = None,
) -> list[HealthReport]:
    """Feed merged ``events`` into a :class:`~.monitor.HealthMonitor`, ticking every
    ``tick_period_s`` on the same clock (messages up to a tick's time first); returns the
    reports, one per tick."""
    reports: list[HealthReport] = []
    if not events:
        return reports
    t0 = events[0][0]
    last = events[-1][0] if t_end is None else t_end
    i, k = 0, 0
    while (t_tick := t0 + k * tick_period_s) <= last + 1e-9:
        while i < len(events) and events[i][0] <= t_tick + 1e-9:
            t, name, v = events[i]
            monitor.feed(name, t, v)
            i += 1
        reports.append(monitor.tick(t_tick))
        k += 1
    return reports
