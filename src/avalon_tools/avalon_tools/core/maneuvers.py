"""Tacks and gybes of a run, found in its state sequence, and what each one cost.

Input: the boat's state each period (time s, NED position m, compass heading rad, speed
m/s, true wind FROM rad and its speed m/s) -- the simulator's truth or a log's best
estimates. A manoeuvre is the bow (tack) or the stern (gybe) passing through the true wind:
the side the wind comes over changes, with a hysteresis band so that wave yaw near the
wind axis does not count twice. For each one:

* start: the last moment before the crossing the boat still sailed its old angle to the
  wind (within ``tolerance_rad`` of its median over ``steady_s`` before the turn);
* end: the first moment after the crossing it sails its new angle (within the tolerance of
  the median over ``steady_s`` after); NaN when it never did (reversed, or the run ended);
* the minimum speed between start and end;
* the distance lost: what the polar's best VMG (upwind for a tack, downwind for a gybe, at
  the mean true wind speed of the manoeuvre) would have made along the wind in the
  manoeuvre's duration, less what the boat made along the mean wind.

A failed manoeuvre is one reversed before it completed, or followed by a manoeuvre of the
same kind back within ``failed_window_s`` with neither a wind shift of more than
``shift_rad`` (the mean wind over ``steady_s`` before each) nor a leg change (a mark
rounded, ``leg_change_times``) between them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from avalon_nav.core.sailing import PolarLike

#: manoeuvre kinds
TACK = "tack"
GYBE = "gybe"


@dataclass(frozen=True)
class DetectParams:
    """Detection settings: ``band_rad`` hysteresis around the wind axis; ``steady_s`` window
    of the old/new angle to the wind; ``tolerance_rad`` how close to it counts as on course;
    ``failed_window_s`` and ``shift_rad`` for a tack back without a wind shift."""

    band_rad: float = math.radians(10.0)
    steady_s: float = 20.0
    settle_s: float = 8.0  # the new angle is measured from this long after the crossing
    tolerance_rad: float = math.radians(10.0)
    failed_window_s: float = 60.0
    shift_rad: float = math.radians(8.0)


@dataclass(frozen=True)
class Maneuver:
    """One tack or gybe: times s (start, crossing of the wind axis, end; ``t_end`` NaN when it
    never reached its new course), ``duration_s`` (NaN likewise), ``min_speed_mps`` between
    start and end (or start and the next crossing), ``loss_m`` the distance lost against the
    polar's best VMG, ``new_tack`` +1 starboard / -1 port, ``failed`` (see the module)."""

    kind: str
    t_start: float
    t_cross: float
    t_end: float
    duration_s: float
    min_speed_mps: float
    loss_m: float
    new_tack: int
    failed: bool = False

    @property
    def completed(self) -> bool:
        """The boat settled on its new course."""
        return math.isfinite(self.t_end)


@dataclass(frozen=True)
class Track:
    """A run's state sequence: equal-length arrays (see the module docstring)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    twd: np.ndarray
    tws: np.ndarray


def _twa(heading: np.ndarray, twd: np.ndarray) -> np.ndarray:
    """True wind angle off the bow, rad (-pi, pi], + = wind from starboard."""
    return np.angle(np.exp(1j * (np.asarray(twd, float) - np.asarray(heading, float))))


def _decided(twa: np.ndarray, band_rad: float) -> np.ndarray:
    a = np.abs(twa)
    return np.isfinite(twa) & (a > band_rad) & (a < math.pi - band_rad)


def wind_sides(twa: np.ndarray, band_rad: float) -> np.ndarray:
    """The side the wind comes over (+1 starboard, -1 port) each sample, held while the wind
    is within ``band_rad`` of the bow or the stern (and 0 before the first decided sample)."""
    decided = _decided(twa, band_rad)
    raw = np.where(decided, np.sign(twa), 0.0)
    idx = np.where(decided, np.arange(len(twa)), -1)
    last = np.maximum.accumulate(idx) if len(idx) else idx
    return np.where(last >= 0, raw[np.maximum(last, 0)], 0.0).astype(int)


def _crossings(twa: np.ndarray, band_rad: float) -> list[tuple[int, str, int]]:
    """(index of the first sample on the new side, kind, new side) of every side change."""
    side = wind_sides(twa, band_rad)
    decided = np.flatnonzero(_decided(twa, band_rad))
    out = []
    for i in np.flatnonzero((side[1:] != side[:-1]) & (side[:-1] != 0)) + 1:
        p = int(decided[np.searchsorted(decided, i) - 1])  # the last sample on the old side
        between = np.abs(twa[p + 1 : i])
        if between.size:  # the wind axis the boat turned through: bow or stern
            tack = float(np.median(between)) < math.pi / 2
        else:  # no sample in the band: the shorter way round
            tack = abs(twa[p]) + abs(twa[i]) <= math.pi
        out.append((int(i), TACK if tack else GYBE, int(side[i])))
    return out


def _circ_mean(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.arctan2(np.mean(np.sin(a)), np.mean(np.cos(a)))) if a.size else math.nan


def _window(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return np.flatnonzero((t >= lo) & (t <= hi))


def _measure(
    tr: Track,
    twa: np.ndarray,
    i: int,
    kind: str,
    side: int,
    prev_i: int,
    next_i: int,
    polar: PolarLike,
    p: DetectParams,
) -> Maneuver:
    """Start, end, minimum speed and loss of the crossing at sample ``i`` (neighbours
    ``prev_i``/``next_i``: the previous and next crossings, bounding the windows)."""
    t = tr.t
    a = np.abs(twa)
    tc = float(t[i])
    t_lo, t_hi = float(t[prev_i]), float(t[next_i]) if next_i < len(t) else math.inf
    sign = 1.0 if kind == TACK else -1.0  # a tack turns |twa| down to 0, a gybe up to pi
    before = _window(t, max(t_lo, tc - p.steady_s - p.settle_s), tc - p.settle_s)
    after = _window(t, tc + p.settle_s, min(t_hi, tc + p.settle_s + p.steady_s))
    ref_before = float(np.nanmedian(a[before])) if before.size else float(a[max(i - 1, 0)])
    start = i - 1
    while start > prev_i and sign * (a[start] - (ref_before - sign * p.tolerance_rad)) < 0.0:
        start -= 1
    end = -1
    if after.size:
        ref_after = float(np.nanmedian(a[after]))
        ok = np.flatnonzero(sign * (a[i:next_i] - (ref_after - sign * p.tolerance_rad)) >= 0.0)
        end = i + int(ok[0]) if ok.size else -1
    stop = end if end >= 0 else min(next_i, len(t)) - 1
    seg = slice(start, stop + 1)
    t_start = float(t[start])
    t_end = float(t[end]) if end >= 0 else math.nan
    min_speed = float(np.nanmin(tr.speed[seg]))
    loss = math.nan
    if end >= 0:
        wind = _circ_mean(tr.twd[seg])
        up = wind if kind == TACK else wind + math.pi  # the direction VMG is made towards
        made = (tr.x[end] - tr.x[start]) * math.cos(up) + (tr.y[end] - tr.y[start]) * math.sin(up)
        tws = float(np.nanmean(tr.tws[seg]))
        best = (polar.best_upwind(tws) if kind == TACK else polar.best_downwind(tws))[1]
        loss = best * (t_end - t_start) - float(made)
    return Maneuver(kind, t_start, tc, t_end, t_end - t_start, min_speed, loss, side)


def detect(
    tr: Track,
    polar: PolarLike,
    params: DetectParams = DetectParams(),
    leg_change_times: Sequence[float] = (),
) -> list[Maneuver]:
    """Every tack and gybe of ``tr`` in time order, measured and judged (module docstring)."""
    twa = _twa(tr.heading, tr.twd)
    cross = _crossings(twa, params.band_rad)
    out: list[Maneuver] = []
    for k, (i, kind, side) in enumerate(cross):
        prev_i = cross[k - 1][0] if k > 0 else 0
        next_i = cross[k + 1][0] if k + 1 < len(cross) else len(tr.t)
        out.append(_measure(tr, twa, i, kind, side, prev_i, next_i, polar, params))
    return _judge(out, tr, params, leg_change_times)


def _judge(
    ms: list[Maneuver], tr: Track, p: DetectParams, leg_change_times: Sequence[float]
) -> list[Maneuver]:
    """Mark the failed ones: reversed before completing, or undone within the window with
    no wind shift and no leg change in between."""
    legs = np.asarray(sorted(leg_change_times), dtype=float)
    out = []
    for k, m in enumerate(ms):
        nxt = ms[k + 1] if k + 1 < len(ms) else None
        failed = False
        if nxt is not None and nxt.kind == m.kind:
            soon = nxt.t_cross - m.t_cross <= p.failed_window_s
            new_leg = bool(np.any((legs > m.t_start) & (legs <= nxt.t_cross)))
            shift = abs(_shift(tr, m.t_start, nxt.t_start, p.steady_s))
            failed = (not m.completed or soon) and not new_leg and not shift > p.shift_rad
        out.append(replace(m, failed=failed))
    return out


def _shift(tr: Track, t0: float, t1: float, window_s: float) -> float:
    """Change of the mean true wind direction (rad) over ``window_s`` before ``t1`` against
    before ``t0``."""
    w0 = _circ_mean(tr.twd[_window(tr.t, t0 - window_s, t0)])
    w1 = _circ_mean(tr.twd[_window(tr.t, t1 - window_s, t1)])
    return float(np.angle(np.exp(1j * (w1 - w0)))) if math.isfinite(w0) and math.isfinite(w1) else 0.0


@dataclass(frozen=True)
class ManeuverSummary:
    """Counts and medians of a run's manoeuvres (NaN medians when there are none)."""

    tacks: int
    gybes: int
    failed_tacks: int
    failed_gybes: int
    tack_duration_s: float
    tack_loss_m: float
    tack_min_speed_mps: float
    gybe_duration_s: float
    gybe_loss_m: float


def summarize(ms: Sequence[Maneuver]) -> ManeuverSummary:
    """Counts, failures and the medians over the completed ones of each kind."""

    def med(kind: str, attr: str) -> float:
        v = [getattr(m, attr) for m in ms if m.kind == kind and m.completed]
        v = [x for x in v if math.isfinite(x)]
        return float(np.median(v)) if v else math.nan

    tacks = [m for m in ms if m.kind == TACK]
    gybes = [m for m in ms if m.kind == GYBE]
    return ManeuverSummary(
        len(tacks),
        len(gybes),
        sum(m.failed for m in tacks),
        sum(m.failed for m in gybes),
        med(TACK, "duration_s"),
        med(TACK, "loss_m"),
        med(TACK, "min_speed_mps"),
        med(GYBE, "duration_s"),
        med(GYBE, "loss_m"),
    )


def format_table(ms: Sequence[Maneuver], clock: bool = True) -> list[str]:
    """One line per manoeuvre: time of the crossing, kind, duration, minimum speed, loss."""
    lines = []
    for m in ms:
        t = _clock(m.t_cross) if clock else f"{m.t_cross:7.1f} s"
        dur = f"{m.duration_s:5.1f} s" if m.completed else "  not completed"
        loss = f"{m.loss_m:5.1f} m lost" if math.isfinite(m.loss_m) else ""
        tag = "  FAILED" if m.failed else ""
        lines.append(f"{t}  {m.kind:4s} {dur}  min {m.min_speed_mps:4.2f} m/s  {loss}{tag}".rstrip())
    return lines


def _clock(t: float) -> str:
    t = max(0.0, t)
    return f"{int(t // 3600)}:{int(t % 3600 // 60):02d}:{int(t % 60):02d}"


__all__ = [
    "TACK",
    "GYBE",
    "DetectParams",
    "Maneuver",
    "ManeuverSummary",
    "Track",
    "detect",
    "summarize",
    "format_table",
    "wind_sides",
]
