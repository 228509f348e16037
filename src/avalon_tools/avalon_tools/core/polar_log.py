"""A measured speed polar from a real log, and the verdict sailing / motoring.

Pipeline (each step a function):

1. **Samples** (:class:`WindSamples`): true wind angle and speed and the boat's speed, one
   row per wind reading. From NMEA 0183 (:func:`samples_from_nmea`, decoded by
   ``avalon_drivers.core.nmea``): the instrument's true wind (MWV reference T) when the
   log has it, else true wind computed from the apparent wind (MWV R) and the speed through
   the water (VHW) with the boat moving along its bow (:func:`true_wind_from_apparent`,
   what wind instruments do; the heading is only needed for the true wind *direction*,
   not its angle off the bow). From a bag (:func:`samples_from_series`): the apparent wind
   rotated into NED with the IMU heading plus the GPS ground velocity, the angle taken off
   the course over ground and the speed over ground (the stack has no log/paddlewheel, so
   a current biases a bag's polar by the current's component).
2. **Steady segments** (:func:`steady_segments`): consecutive windows of ``window_s`` in
   which the boat speed, true wind speed and angle are steady and the wind stays on one side
   (no tack or gybe).
3. **Verdict** (:func:`classify`) per steady segment, rules and thresholds in
   :class:`MotoringRule`: stopped (not under way), motoring (any motoring rule fires),
   else sailing.
4. **Polar** (:func:`bin_polar`) from the samples of sailing segments only: median boat
   speed per (|TWA|, TWS) cell with counts and 10/90 % percentiles; :func:`polar_csv`
   writes qtVlm's layout.

Units: SI and radians inside; knots and degrees only in the CSV and the summary text.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from avalon_common.core.angles import wrap_pi_array

KNOT = 1852.0 / 3600.0  # m/s per knot
_DEG = math.pi / 180.0


class PolarLogError(ValueError):
    """A log that cannot give a polar (unreadable, no wind, no speed); one line."""


# ---------------------------------------------------------------------------- true wind


def true_wind_from_apparent(
    awa: np.ndarray, aws: np.ndarray, boat_speed: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """True wind (angle rad off the bow (-pi, pi], + from starboard; speed m/s) from the
    apparent wind (same angle convention, m/s) of a boat moving along its bow at
    ``boat_speed`` m/s through the water: the wind vector minus the boat's own headwind."""
    awa, aws, bs = (np.asarray(a, dtype=float) for a in (awa, aws, boat_speed))
    # "from" vectors in the body frame: the apparent wind is the true wind plus a headwind
    # of the boat's speed, so subtract it from the forward component.
    fx = aws * np.cos(awa) - bs
    fy = aws * np.sin(awa)
    return np.arctan2(fy, fx), np.hypot(fx, fy)


def true_wind_over_ground(
    awa: np.ndarray, aws: np.ndarray, heading: np.ndarray, vel_north: np.ndarray, vel_east: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """True wind over ground (direction it comes FROM, compass rad [0, 2pi); speed m/s)
    from the apparent wind (angle off the bow rad, m/s), the compass heading (rad) and the
    velocity over ground (NED, m/s)."""
    awa, aws, hdg, vn, ve = (np.asarray(a, dtype=float) for a in (awa, aws, heading, vel_north, vel_east))
    d = hdg + awa  # compass direction the apparent wind comes from
    # Air velocity (towards) = apparent air velocity relative to the boat + boat velocity.
    an = -aws * np.cos(d) + vn
    ae = -aws * np.sin(d) + ve
    return np.mod(np.arctan2(-ae, -an), 2.0 * math.pi), np.hypot(an, ae)


@dataclass(frozen=True)
class WindSamples:
    """One row per wind reading: ``t`` s, ``twa`` rad (-pi, pi] (+ from starboard),
    ``tws`` m/s, ``speed`` m/s boat speed; ``source`` says where the true wind and speed came
    from; ``check`` optional one-line comparison of two true-wind sources."""

    t: np.ndarray
    twa: np.ndarray
    tws: np.ndarray
    speed: np.ndarray
    source: str
    check: str = ""

    def __len__(self) -> int:
        return len(self.t)

    def __post_init__(self) -> None:
        n = len(self.t)
        if any(len(a) != n for a in (self.twa, self.tws, self.speed)):
            raise PolarLogError("wind samples: columns of different lengths")


# ---------------------------------------------------------------------------- NMEA


@dataclass
class _NmeaRows:
    """Decoded NMEA readings on the log's clock (the last fix time before each reading)."""

    true_wind: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, twa, tws, stw
    apparent: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, awa, aws, stw
    n_fix: int = 0
    n_stw: int = 0


def _decode_nmea(data: bytes, max_stw_age_s: float) -> _NmeaRows:
    from avalon_drivers.core.nmea import Fix, NmeaDecoder, WaterSpeed, Wind

    dec = NmeaDecoder()
    samples = dec.feed(data) + dec.flush()
    rows = _NmeaRows()
    t = math.nan
    day = 0.0
    last_tod = math.nan
    stw, stw_t = math.nan, -math.inf
    for s in samples:
        if isinstance(s, Fix):
            tod = s.time_utc_s
            if not math.isfinite(tod):
                continue
            if math.isfinite(last_tod) and tod < last_tod - 43200.0:
                day += 86400.0  # the log runs past midnight
            last_tod = tod
            t = tod + day
            rows.n_fix += 1
        elif isinstance(s, WaterSpeed):
            stw, stw_t = s.speed_mps, t
            rows.n_stw += 1
        elif isinstance(s, Wind) and math.isfinite(t):
            fresh = stw if t - stw_t <= max_stw_age_s else math.nan
            target = rows.apparent if s.is_apparent else rows.true_wind
            target.append((t, s.angle_rad, s.speed_mps, fresh))
    return rows


def samples_from_nmea(path: str | Path, true_wind: str = "auto", max_stw_age_s: float = 10.0) -> WindSamples:
    """Wind samples of an NMEA 0183 log (one sentence a line; times from GGA/GLL/RMC fixes).

    ``true_wind``: ``"mwv"`` the instrument's MWV T; ``"computed"`` from MWV R and VHW
    (:func:`true_wind_from_apparent`); ``"auto"`` MWV T when the log has any, else computed.
    The boat speed is VHW speed through the water (a reading older than ``max_stw_age_s``
    counts as missing). When both sources exist, ``check`` compares them.
    """
    if true_wind not in ("auto", "mwv", "computed"):
        raise PolarLogError(f"true wind source must be auto, mwv or computed, got {true_wind!r}")
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise PolarLogError(f"cannot read log '{path}': {exc.strerror}") from None
    rows = _decode_nmea(data, max_stw_age_s)
    if rows.n_fix == 0:
        raise PolarLogError(f"log '{path}' has no position fix (GGA/GLL/RMC) to give the times")
    if rows.n_stw == 0:
        raise PolarLogError(f"log '{path}' has no speed through the water (VHW)")
    computed = _computed(rows.apparent)
    instrument = _as_samples(
        rows.true_wind, "true wind from the instrument (MWV T), speed through water (VHW)"
    )
    use_mwv = true_wind == "mwv" or (true_wind == "auto" and len(instrument) > 0)
    chosen = instrument if use_mwv else computed
    if len(chosen) == 0:
        what = "MWV T" if use_mwv else "MWV R with VHW"
        raise PolarLogError(f"log '{path}' has no {what} wind readings")
    check = _compare(instrument, computed) if len(instrument) and len(computed) else ""
    return WindSamples(chosen.t, chosen.twa, chosen.tws, chosen.speed, chosen.source, check)


def _as_samples(rows: list[tuple[float, float, float, float]], source: str) -> WindSamples:
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return WindSamples(a[:, 0], a[:, 1], a[:, 2], a[:, 3], source)


def _computed(apparent: list[tuple[float, float, float, float]]) -> WindSamples:
    a = np.array(apparent, dtype=float).reshape(-1, 4)
    twa, tws = true_wind_from_apparent(a[:, 1], a[:, 2], a[:, 3])
    source = "true wind computed from apparent wind (MWV R) and speed through water (VHW), along the bow"
    return WindSamples(a[:, 0], twa, tws, a[:, 3], source)


def _compare(a: WindSamples, b: WindSamples) -> str:
    """Median differences of two true-wind series, each reading matched to the nearest in time."""
    j = np.clip(np.searchsorted(b.t, a.t), 0, len(b) - 1)
    ok = np.isfinite(a.twa) & np.isfinite(b.twa[j]) & (np.abs(b.t[j] - a.t) <= 5.0)
    if not np.any(ok):
        return ""
    dtwa = np.degrees(np.abs(wrap_pi_array(a.twa[ok] - b.twa[j][ok])))
    dtws = np.abs(a.tws[ok] - b.tws[j][ok]) / KNOT
    return (
        f"MWV T against the computed true wind: median |dTWA| {np.median(dtwa):.1f} deg, "
        f"median |dTWS| {np.median(dtws):.2f} kn over {int(ok.sum())} pairs"
    )


# ---------------------------------------------------------------------------- bag


def samples_from_series(
    wind_t: np.ndarray,
    awa: np.ndarray,
    aws: np.ndarray,
    imu_t: np.ndarray,
    heading: np.ndarray,
    vel_t: np.ndarray,
    vel_north: np.ndarray,
    vel_east: np.ndarray,
    max_gap_s: float = 1.0,
) -> WindSamples:
    """Wind samples of a recorded run: apparent wind (s, rad off the bow, m/s), IMU heading
    (s, compass rad) and GPS velocity over ground (s, NED m/s), each interpolated onto the
    wind times (a wind reading with no heading or velocity within ``max_gap_s`` is dropped).
    TWA is taken off the course over ground, the speed is the speed over ground."""
    wind_t = np.asarray(wind_t, dtype=float)
    if len(wind_t) == 0 or len(imu_t) == 0 or len(vel_t) == 0:
        raise PolarLogError("the bag needs wind/apparent, imu/data and gps/vel to give a polar")
    hdg = _interp_angle(wind_t, np.asarray(imu_t, float), np.asarray(heading, float), max_gap_s)
    vn = _interp(wind_t, np.asarray(vel_t, float), np.asarray(vel_north, float), max_gap_s)
    ve = _interp(wind_t, np.asarray(vel_t, float), np.asarray(vel_east, float), max_gap_s)
    twd, tws = true_wind_over_ground(awa, aws, hdg, vn, ve)
    cog = np.arctan2(ve, vn)
    ok = np.isfinite(twd) & np.isfinite(tws)
    source = (
        "true wind computed from apparent wind (wind/apparent), heading (imu/data) and velocity over "
        "ground (gps/vel); angle off the course over ground, speed over ground"
    )
    return WindSamples(wind_t[ok], wrap_pi_array(twd - cog)[ok], tws[ok], np.hypot(vn, ve)[ok], source)


def _interp(t: np.ndarray, ts: np.ndarray, ys: np.ndarray, max_gap_s: float) -> np.ndarray:
    out = np.interp(t, ts, ys)
    j = np.clip(np.searchsorted(ts, t), 1, len(ts) - 1) if len(ts) > 1 else np.zeros(len(t), int)
    gap = np.minimum(np.abs(ts[j] - t), np.abs(ts[j - 1] - t)) if len(ts) > 1 else np.abs(ts[0] - t)
    out[gap > max_gap_s] = np.nan
    return out


def _interp_angle(t: np.ndarray, ts: np.ndarray, ys: np.ndarray, max_gap_s: float) -> np.ndarray:
    c = _interp(t, ts, np.cos(ys), max_gap_s)
    s = _interp(t, ts, np.sin(ys), max_gap_s)
    return np.mod(np.arctan2(s, c), 2.0 * math.pi)


# ---------------------------------------------------------------------------- segments


@dataclass(frozen=True)
class SteadyRule:
    """What counts as a steady segment: windows of ``window_s`` with at least
    ``min_samples`` readings, boat speed std <= ``speed_std_kn``, true wind speed std <=
    ``tws_std_kn``, TWA circular spread <= ``twa_std_deg``, and every reading on one side
    (no tack/gybe; readings within ``side_margin_deg`` of head-to-wind or dead downwind
    count on either side)."""

    window_s: float = 60.0
    min_samples: int = 10
    speed_std_kn: float = 0.3
    tws_std_kn: float = 2.0
    twa_std_deg: float = 15.0
    side_margin_deg: float = 15.0


@dataclass
class Segment:
    """A steady stretch of the log: sample index range [i0, i1), times s, means (speed and
    tws m/s, |twa| rad), and the verdict ("sailing", "motoring", "stopped") with its reason."""

    i0: int
    i1: int
    t0: float
    t1: float
    speed: float
    speed_std: float
    tws: float
    twa: float
    verdict: str = ""
    reason: str = ""

    @property
    def duration_s(self) -> float:
        return self.t1 - self.t0


def steady_segments(s: WindSamples, rule: SteadyRule = SteadyRule()) -> list[Segment]:
    """Consecutive ``rule.window_s`` windows of ``s`` that pass ``rule`` (see SteadyRule)."""
    if len(s) == 0:
        return []
    ok = np.isfinite(s.twa) & np.isfinite(s.tws) & np.isfinite(s.speed)
    edges = np.arange(s.t[0], s.t[-1] + rule.window_s, rule.window_s)
    bounds = np.searchsorted(s.t, edges)
    out: list[Segment] = []
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=False):
        idx = np.arange(i0, i1)[ok[i0:i1]]
        if len(idx) < rule.min_samples:
            continue
        seg = _segment(s, idx, int(i0), int(i1), rule)
        if seg is not None:
            out.append(seg)
    return out


def _segment(s: WindSamples, idx: np.ndarray, i0: int, i1: int, rule: SteadyRule) -> Segment | None:
    sp, tws, twa = s.speed[idx], s.tws[idx], s.twa[idx]
    c, sn = float(np.mean(np.cos(twa))), float(np.mean(np.sin(twa)))
    spread = math.sqrt(max(0.0, -2.0 * math.log(max(math.hypot(c, sn), 1e-12))))  # circular std
    margin = rule.side_margin_deg * _DEG
    a = np.abs(twa)
    one_side = (a < margin) | (a > math.pi - margin)
    tack = bool(np.any((twa > 0) & ~one_side) and np.any((twa < 0) & ~one_side))
    if (
        np.std(sp) > rule.speed_std_kn * KNOT
        or np.std(tws) > rule.tws_std_kn * KNOT
        or spread > rule.twa_std_deg * _DEG
        or tack
    ):
        return None
    return Segment(
        i0,
        i1,
        float(s.t[idx[0]]),
        float(s.t[idx[-1]]),
        float(np.mean(sp)),
        float(np.std(sp)),
        float(np.mean(tws)),
        abs(math.atan2(sn, c)),
    )


# ---------------------------------------------------------------------------- verdict


@dataclass(frozen=True)
class MotoringRule:
    """When a steady segment is judged under engine (any rule), or stopped.

    - stopped: mean boat speed < ``under_way_kn`` (neither sailing nor motoring);
    - no-go: making >= ``no_go_speed_kn`` within ``no_go_deg`` of the true wind, where no
      sailing boat makes way;
    - faster than the wind: speed > ``wind_ratio`` x TWS + ``wind_margin_kn``: in light air a
      sailing boat is slower than the wind, an engine is not;
    - engine speed: among the steady under-way segments within ``stretch_s`` either side,
      at least ``stretch_min_segments`` hold this segment's speed within ``same_speed_kn``
      and either the strongest true wind among them is >= ``tws_ratio`` x the lightest, or
      at least ``engine_neighbours`` of them are judged motoring (by any rule: the verdict
      spreads along a stretch at the engine's speed until nothing changes). In light
      air a sailing boat's speed grows with the wind (nearly in proportion); an engine holds
      it. The wind test applies only where the lightest of those winds is below
      ``hull_speed_wind_ratio`` x the speed: a sailing boat at hull speed in strong wind also
      holds its speed whatever the wind.
    """

    under_way_kn: float = 0.5
    no_go_deg: float = 30.0
    no_go_speed_kn: float = 0.5
    wind_ratio: float = 1.2
    wind_margin_kn: float = 1.0
    stretch_s: float = 600.0
    stretch_min_segments: int = 4
    same_speed_kn: float = 0.3
    tws_ratio: float = 1.5
    engine_neighbours: int = 2
    hull_speed_wind_ratio: float = 2.0


def classify(segments: list[Segment], rule: MotoringRule = MotoringRule()) -> list[Segment]:
    """Set ``verdict`` and ``reason`` of every segment (in place; returns the list): first
    the rules of one segment (stopped, no-go, faster than the wind), then the engine-speed
    rule, which looks at the segments around, repeated until no verdict changes."""
    for g in segments:
        if g.speed < rule.under_way_kn * KNOT:
            g.verdict, g.reason = "stopped", f"speed {g.speed / KNOT:.1f} kn < {rule.under_way_kn:g} kn"
            continue
        reason = _no_go(g, rule) or _faster_than_wind(g, rule)
        g.verdict, g.reason = ("motoring", reason) if reason else ("sailing", "")
    moving = [g for g in segments if g.verdict != "stopped"]
    changed = True
    while changed:  # each pass can only turn sailing into motoring, so this ends
        changed = False
        engine = {id(g) for g in moving if g.verdict == "motoring"}
        for g in moving:
            if g.verdict == "sailing":
                reason = _engine_speed(g, moving, engine, rule)
                if reason:
                    g.verdict, g.reason = "motoring", reason
                    changed = True
    return segments


def _no_go(g: Segment, rule: MotoringRule) -> str:
    if g.twa < rule.no_go_deg * _DEG and g.speed >= rule.no_go_speed_kn * KNOT:
        return (
            f"no-go: {g.speed / KNOT:.1f} kn at {math.degrees(g.twa):.0f} deg TWA (< {rule.no_go_deg:g} deg)"
        )
    return ""


def _faster_than_wind(g: Segment, rule: MotoringRule) -> str:
    limit = rule.wind_ratio * g.tws + rule.wind_margin_kn * KNOT
    if g.speed > limit:
        return (
            f"faster than the wind: {g.speed / KNOT:.1f} kn in {g.tws / KNOT:.1f} kn "
            f"(> {rule.wind_ratio:g} x TWS + {rule.wind_margin_kn:g} kn)"
        )
    return ""


def _engine_speed(g: Segment, moving: list[Segment], engine: set[int], rule: MotoringRule) -> str:
    mid = 0.5 * (g.t0 + g.t1)
    same = [
        h
        for h in moving
        if abs(0.5 * (h.t0 + h.t1) - mid) <= rule.stretch_s
        and abs(h.speed - g.speed) <= rule.same_speed_kn * KNOT
    ]
    if len(same) < rule.stretch_min_segments:
        return ""
    tws = np.array([h.tws for h in same])
    lo, hi = float(np.min(tws)), float(np.max(tws))
    held = (
        f"{len(same)} segments within {rule.stretch_s:g} s hold "
        f"{g.speed / KNOT:.1f} +- {rule.same_speed_kn:g} kn"
    )
    if hi >= rule.tws_ratio * max(lo, 1e-9) and lo < rule.hull_speed_wind_ratio * g.speed:
        return f"engine speed: {held} while the true wind goes {lo / KNOT:.1f}-{hi / KNOT:.1f} kn"
    n_engine = sum(1 for h in same if id(h) in engine)
    if n_engine >= rule.engine_neighbours:
        return f"engine speed: {held}, {n_engine} of them judged motoring"
    return ""


# ---------------------------------------------------------------------------- polar


@dataclass(frozen=True)
class BinnedPolar:
    """Measured polar: ``twa_deg`` (bin centres, rows) x ``tws_kn`` (bin centres, columns).

    ``median_kn``, ``p10_kn``, ``p90_kn``: boat speed in knots (NaN where ``count`` <
    ``min_samples``); ``count``: readings per cell; ``model_kn`` (optional): the model polar
    evaluated at the same readings and binned the same way (NaN where empty).
    """

    twa_deg: np.ndarray
    tws_kn: np.ndarray
    median_kn: np.ndarray
    p10_kn: np.ndarray
    p90_kn: np.ndarray
    count: np.ndarray
    min_samples: int
    model_kn: np.ndarray | None = None

    @property
    def filled(self) -> np.ndarray:
        """Cells with enough readings."""
        return self.count >= self.min_samples


def sample_mask(n: int, segments: Iterable[Segment], verdict: str = "sailing") -> np.ndarray:
    """Boolean mask of the samples inside segments with ``verdict``."""
    mask = np.zeros(n, dtype=bool)
    for g in segments:
        if g.verdict == verdict:
            mask[g.i0 : g.i1] = True
    return mask


def bin_polar(
    s: WindSamples,
    mask: np.ndarray,
    twa_step_deg: float = 10.0,
    tws_step_kn: float = 2.0,
    min_samples: int = 10,
    model_speed: np.ndarray | None = None,
) -> BinnedPolar:
    """Bin the readings where ``mask`` (and all values finite) by |TWA| (centres 0,
    ``twa_step_deg``, ... 180) and TWS (centres ``tws_step_kn``, 2 x, ... up to the
    strongest wind). ``model_speed`` (m/s per reading, optional) is binned alongside."""
    if twa_step_deg <= 0.0 or tws_step_kn <= 0.0 or min_samples < 1:
        raise PolarLogError("polar bins need positive steps and min_samples >= 1")
    ok = mask & np.isfinite(s.twa) & np.isfinite(s.tws) & np.isfinite(s.speed)
    twa_c = np.arange(0.0, 180.0 + 1e-9, twa_step_deg)
    top = float(np.max(s.tws[ok])) / KNOT if np.any(ok) else tws_step_kn
    tws_c = np.arange(1, max(1, int(math.floor(top / tws_step_kn + 0.5))) + 1) * tws_step_kn
    ia = np.rint(np.degrees(np.abs(s.twa[ok])) / twa_step_deg).astype(int)
    iw = np.rint(s.tws[ok] / KNOT / tws_step_kn).astype(int) - 1
    sp = s.speed[ok] / KNOT
    msp = model_speed[ok] / KNOT if model_speed is not None else None
    shape = (len(twa_c), len(tws_c))
    med, p10, p90 = (np.full(shape, np.nan) for _ in range(3))
    mod = np.full(shape, np.nan) if msp is not None else None
    count = np.zeros(shape, dtype=int)
    inside = (iw >= 0) & (iw < len(tws_c))
    for a, w in set(zip(ia[inside].tolist(), iw[inside].tolist(), strict=False)):
        sel = (ia == a) & (iw == w)
        count[a, w] = int(sel.sum())
        if count[a, w] >= min_samples:
            med[a, w], p10[a, w], p90[a, w] = np.percentile(sp[sel], [50, 10, 90])
            if mod is not None and msp is not None:
                mod[a, w] = float(np.median(msp[sel]))
    return BinnedPolar(twa_c, tws_c, med, p10, p90, count, min_samples, mod)


def polar_csv(p: BinnedPolar) -> str:
    """qtVlm / OpenCPN weather-routing polar: ``TWA\\TWS;tws1;...`` then one row per TWA
    (degrees) with boat speeds in knots, empty where a cell has too few readings."""
    lines = ["TWA\\TWS;" + ";".join(f"{w:g}" for w in p.tws_kn)]
    for i, a in enumerate(p.twa_deg):
        cells = ["" if not p.filled[i, j] else f"{p.median_kn[i, j]:.2f}" for j in range(len(p.tws_kn))]
        lines.append(f"{a:g};" + ";".join(cells))
    return "\n".join(lines) + "\n"


def model_error_kn(p: BinnedPolar) -> float:
    """Median |measured - model| (kn) over the filled cells; NaN without a model or cells."""
    if p.model_kn is None:
        return math.nan
    d = np.abs(p.median_kn - p.model_kn)[p.filled & np.isfinite(p.model_kn)]
    return float(np.median(d)) if len(d) else math.nan


# ---------------------------------------------------------------------------- summary


@dataclass
class LogVerdict:
    """Everything the command reports: the samples, segments with verdicts and shares."""

    samples: WindSamples
    segments: list[Segment]
    duration_s: float
    steady_s: float
    share: dict[str, float]  # verdict -> share of the steady time
    reasons: dict[str, int]  # first word of the motoring reason -> segments

    def summary(self) -> str:
        """Several lines for the terminal: sources, shares and the motoring rules that fired."""
        lines = [self.samples.source + "."]
        if self.samples.check:
            lines.append(self.samples.check + ".")
        lines.append(
            f"{len(self.samples)} readings over {self.duration_s / 3600:.2f} h; steady segments "
            f"cover {self.steady_s / max(self.duration_s, 1e-9):.0%} of the log "
            f"({len(self.segments)} segments)."
        )
        shares = ", ".join(f"{k} {v:.0%}" for k, v in self.share.items())
        lines.append(f"Of the steady time: {shares}.")
        if self.reasons:
            why = "; ".join(f"{k}: {n} segments" for k, n in self.reasons.items())
            lines.append(f"Judged motoring because: {why}.")
        return "\n".join(lines)


def judge(
    s: WindSamples, steady: SteadyRule = SteadyRule(), motoring: MotoringRule = MotoringRule()
) -> LogVerdict:
    """Steady segments of ``s``, each classified, with the shares of each verdict."""
    segs = classify(steady_segments(s, steady), motoring)
    steady_s = sum(g.duration_s for g in segs)
    share: dict[str, float] = {}
    for v in ("sailing", "motoring", "stopped"):
        tv = sum(g.duration_s for g in segs if g.verdict == v)
        share[v] = tv / steady_s if steady_s > 0 else 0.0
    reasons: dict[str, int] = {}
    for g in segs:
        if g.verdict == "motoring":
            key = g.reason.split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
    duration = float(s.t[-1] - s.t[0]) if len(s) else 0.0
    return LogVerdict(s, segs, duration, steady_s, share, reasons)
