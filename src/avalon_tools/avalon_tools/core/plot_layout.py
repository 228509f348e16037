"""Numbers behind the run plot's layout, free of matplotlib: heading unwrapping, rudder
travel, the track panel's frame, and label rows that do not overlap.

Angles rad (compass headings, clockwise from north), times s, positions m (NED).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def unwrap_heading(a: np.ndarray) -> np.ndarray:
    """Compass headings (rad) made continuous in time: every step is the short way round,
    so a course through north, or a southerly leg, never jumps by 2 pi. NaNs stay NaN and
    are stepped over; the first finite value stays in [0, 2 pi)."""
    a = np.asarray(a, dtype=float)
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a)
    if ok.any():
        out[ok] = np.unwrap(np.mod(a[ok], 2 * math.pi))
    return out


def unwrap_about(t_ref: np.ndarray, ref: np.ndarray, t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Headings ``a`` (rad) at times ``t`` placed on the turn of the unwrapped reference
    ``ref`` at ``t_ref`` (e.g. the boat's heading): each value within pi of the reference
    at its time, so a command and the heading it steers share one axis. Without a finite
    reference: ``unwrap_heading(a)``."""
    t_ref, ref = np.asarray(t_ref, dtype=float), np.asarray(ref, dtype=float)
    a = np.asarray(a, dtype=float)
    ok = np.isfinite(t_ref) & np.isfinite(ref)
    if not ok.any():
        return unwrap_heading(a)
    r = np.interp(np.asarray(t, dtype=float), t_ref[ok], ref[ok])
    return r + np.angle(np.exp(1j * (a - r)))


def heading_ticks(lo_rad: float, hi_rad: float, max_ticks: int = 9) -> tuple[np.ndarray, list[str]]:
    """Tick positions (deg, on the unwrapped axis) every 45, 90 or 180 deg between the
    limits, and their compass labels (deg mod 360)."""
    lo, hi = math.degrees(lo_rad), math.degrees(hi_rad)
    step = next((s for s in (45.0, 90.0, 180.0, 360.0) if (hi - lo) / s <= max_ticks), 720.0)
    ticks = np.arange(math.ceil(lo / step) * step, hi + 1e-9, step)
    return ticks, [f"{t % 360:.0f}" for t in ticks]


def travel_per_minute(t: np.ndarray, angle: np.ndarray, window_s: float = 60.0) -> np.ndarray:
    """Actuator travel (rad per minute) over the trailing ``window_s`` at each sample: the
    sum of |change| of ``angle`` (rad) in the window, scaled to 60 s (shorter windows at the
    start are scaled by their own length; NaN for the first sample)."""
    t, a = np.asarray(t, dtype=float), np.asarray(angle, dtype=float)
    if t.size < 2:
        return np.full(t.shape, np.nan)
    step = np.abs(np.diff(a))
    cum = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(step), step, 0.0))])
    t_back = np.maximum(t - window_s, t[0])
    c_back = np.interp(t_back, t, cum)
    span = t - t_back
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = (cum - c_back) / span * 60.0
    rate[span <= 0.0] = np.nan
    return rate


def mean_travel_per_minute(t: np.ndarray, angle: np.ndarray) -> float:
    """Total travel of ``angle`` (rad) over the record divided by its length in minutes."""
    t, a = np.asarray(t, dtype=float), np.asarray(angle, dtype=float)
    if t.size < 2 or not t[-1] > t[0]:
        return math.nan
    step = np.abs(np.diff(a))
    return float(np.nansum(step) / ((t[-1] - t[0]) / 60.0))


def frame(
    xs: Sequence[np.ndarray], ys: Sequence[np.ndarray], margin: float = 0.08, min_span: float = 50.0
) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) that hold every finite point of the arrays with a margin
    (a fraction of the larger span) and at least ``min_span`` across; a unit box around 0
    when there is no point."""
    x = np.concatenate([np.asarray(v, dtype=float).ravel() for v in xs]) if xs else np.array([])
    y = np.concatenate([np.asarray(v, dtype=float).ravel() for v in ys]) if ys else np.array([])
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return -0.5 * min_span, 0.5 * min_span, -0.5 * min_span, 0.5 * min_span
    x, y = x[ok], y[ok]
    span = max(float(np.ptp(x)), float(np.ptp(y)), min_span)
    pad = margin * span
    cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
    hx = max(0.5 * float(np.ptp(x)), 0.5 * min_span) + pad
    hy = max(0.5 * float(np.ptp(y)), 0.5 * min_span) + pad
    return cx - hx, cx + hx, cy - hy, cy + hy


def stack_rows(lefts: Sequence[float], widths: Sequence[float], rows: int, pad: float = 0.0) -> list[int]:
    """Row of each label (0 = first; -1 = no room) so that no two labels in a row overlap:
    label ``i`` spans [lefts[i], lefts[i] + widths[i]] (any unit) and takes the first row
    whose last label ends ``pad`` before it. Labels are placed in the order given."""
    ends = [-math.inf] * rows
    out = []
    for left, width in zip(lefts, widths, strict=True):
        row = next((r for r in range(rows) if ends[r] + pad <= left), -1)
        if row >= 0:
            ends[row] = left + width
        out.append(row)
    return out


__all__ = [
    "unwrap_heading",
    "unwrap_about",
    "heading_ticks",
    "travel_per_minute",
    "mean_travel_per_minute",
    "frame",
    "stack_rows",
]
