"""System identification: the shared boat model fitted to a recorded run.

Method: **multiple shooting over short segments**. The log is resampled on a uniform grid
(``dt``); it is cut into segments of ``segment_s``; each segment starts from the measured
state (heading, surge and sway from the GPS velocity rotated into the body frame, yaw rate,
heel from the roll, position from the GPS velocity integrated) plus an offset on the yaw
rate, surge and sway that is fitted with the parameters, and is integrated with
``avalon_common.core.model.step`` under the measured rudder and sail angles, the true wind
computed from the apparent wind and the waves estimated from the IMU pitch
(:mod:`avalon_tools.core.sysid_waves`). The residuals are the predicted minus measured yaw
rate, surge, sway and heading, each divided by its noise level (:class:`Weights`), and
``scipy.optimize.least_squares`` fits the free parameters (in log scale, so every bound is
a physical factor range around the start and a parameter stays positive) with a soft-L1
robust loss, which keeps a gust the model does not know from dragging the fit. The
Jacobian's structure (a segment's residuals depend on its own offsets only) makes the
finite differences cost 3 + n_free evaluations, whatever the number of segments.

Why short segments: a sailing boat's heading and speed wander with the gusts, so one long
simulation drifts away from the log whatever the parameters and the cost surface gets
rugged; short segments restarted from the measured state keep each prediction close (a
nearly linear problem) while still being long enough (several seconds) for the damping and
the rudder's effect on the yaw rate to show. Why the start states are fitted (multiple
shooting) and not taken as measured (output error): a start state off by the sensors'
noise decays over the segment, and the fit speeds the decay to shrink that error. On the
simulator round trip (boat 0 of the benchmark, no gusts or waves, sensor noise) the yaw
damping came out +10 % with measured start states and -0.8 % with fitted ones.

Waves: in the default scenario's 0.6 m, 3.5 s sea the wave-driven motion is ten times the
sensor noise (with the true parameters and no wave model the segments' yaw-rate residual is
4.8 deg/s RMS and the surge's 0.54 m/s) and the fit without waves lands 10-111 % off
(boat 0 of the benchmark; the yaw damping -82 %); with
the waves estimated from the pitch and put into the predictor those residuals fall to
0.55 deg/s and 0.07 m/s. The predictor carries the wave forcing rather than filtering it
out because the model's response to it is not additive: the surge oscillation raises the
mean of ``u^2`` that the rudder's and the sail's forces scale with.

Integration step: the prediction integrates at ``dt / SUBSTEPS``. This was the rudder lift
slope's bias of -2 to -7 %: at one 0.1 s step per grid step (the thesis's explicit update,
five times the simulator's step) it came out -5.9 % on a noise-free simulated log (boat 0,
no gusts or waves, measured start states) and +1.7 % at 0.02 s; with sensor noise and fitted
start states, -1.3 % at 0.05 s (``SUBSTEPS = 2``) and +1.7 % at 0.02 s.

Uncertainty: the covariance ``s^2 (J^T J)^-1`` at the solution (J the Jacobian of the
weighted residuals over the parameters and the start-state offsets, s^2 the residual
variance) gives a standard error per parameter and the correlation matrix. A parameter is
flagged unidentifiable when its relative standard error exceeds ``max_rel_se`` or it
correlates with another beyond ``max_corr``. These standard errors assume independent
residuals; residuals correlated in time (gusts, the waves' unmodelled structure) make them
optimistic.

Validation: every ``holdout_every``-th segment is kept out of the fit; the yaw-rate and
speed prediction errors on those segments, started from the measured state, are reported
for the start and fitted parameters.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import csr_matrix, issparse, lil_matrix, spmatrix

from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, step

from .boatlog import BoatLog
from .polar_log import true_wind_over_ground
from .sysid_waves import NO_WAVES, WaveEstimate, estimate_waves, wave_slope_across

#: The coefficients the excitation run separates (fitted unless ``--free`` says otherwise).
DEFAULT_FREE = (
    "rudder_cl_slope",
    "damp_yaw",
    "damp_surge",
    "damp_sway",
    "sail_cl_slope",
    "sail_ce_dist_m",
)

#: Every parameter ``--free`` may name: the model's uncertain coefficients.
FITTABLE = DEFAULT_FREE + (
    "rudder_stall_rad",
    "sail_cd0",
    "sail_cd_induced",
    "sail_stall_rad",
    "wind_cx",
    "wind_cy",
    "wind_cn",
    "inertia_z_kgm2",
    "damp_yaw_lin",
    "damp_surge_lin",
    "damp_sway_lin",
)

#: Physical range of each fitted parameter, as a factor on the start value.
BOUND_FACTOR = 4.0


class SysidError(ValueError):
    """A log or option that cannot be fitted (missing topics, unknown parameter); one line."""


@dataclass(frozen=True)
class Weights:
    """Noise level (1 sigma) of each residual: yaw rate rad/s, surge and sway m/s, heading rad.

    The defaults are a little above the simulator's sensor noise (IMU yaw rate 0.3 deg/s,
    GPS velocity 0.05 m/s, heading 0.5 deg), leaving room for what the model does not know
    (waves, gust structure)."""

    yaw_rate: float = math.radians(0.5)
    surge: float = 0.07
    sway: float = 0.07
    heading: float = math.radians(1.0)


@dataclass
class Grid:
    """The log on a uniform time grid (s): measured outputs (heading rad, yaw rate rad/s,
    u, v m/s body frame through the water assuming no current, heel rad with the waves'
    slope taken out of the roll), the track (x, y m NED from the first sample, the GPS
    velocity integrated), inputs (rudders and sail rad at the middle of each step, true wind
    speed m/s and direction compass rad from), the waves estimated from the pitch (their
    parameters in ``envs``; the model is stepped at ``t - waves.time_shift_s``) and a
    validity mask."""

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    u: np.ndarray
    v: np.ndarray
    heel: np.ndarray
    x: np.ndarray
    y: np.ndarray
    rudder_left: np.ndarray
    rudder_right: np.ndarray
    sail: np.ndarray
    tws: np.ndarray
    twd: np.ndarray
    ok: np.ndarray
    waves: WaveEstimate = NO_WAVES
    envs: list[Environment] = field(default_factory=list)


def _interp(t: np.ndarray, ts: np.ndarray, ys: np.ndarray) -> np.ndarray:
    return np.interp(t, ts, ys, left=np.nan, right=np.nan)


def _interp_angle(t: np.ndarray, ts: np.ndarray, ys: np.ndarray) -> np.ndarray:
    return np.mod(np.arctan2(_interp(t, ts, np.sin(ys)), _interp(t, ts, np.cos(ys))), 2 * math.pi)


def _smooth(y: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return y
    k = np.ones(n) / n
    pad = np.pad(y, (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(pad, k, mode="valid")


def _track(v: np.ndarray, dt: float) -> np.ndarray:
    """Position (m) from velocity samples (m/s) on a grid of step dt, trapezoid rule, from 0;
    a gap (NaN) holds the last position."""
    inc = np.nan_to_num(0.5 * (v[1:] + v[:-1]) * dt, nan=0.0)
    return np.concatenate([[0.0], np.cumsum(inc)])


def prepare(
    log: BoatLog,
    dt: float = 0.1,
    wind_smooth_s: float = 2.0,
    rate_smooth_s: float = 0.0,
    waves: bool | WaveEstimate = True,
) -> Grid:
    """Resample the log's topics onto one grid of step ``dt`` s (see :class:`Grid`).

    ``waves``: True estimates regular waves from the IMU pitch
    (:func:`avalon_tools.core.sysid_waves.estimate_waves`) and puts them in the predictor;
    False fits without waves; a :class:`WaveEstimate` is taken as given.

    The true wind is averaged over ``wind_smooth_s`` (the vane's noise is not the wind's);
    yaw rate, surge and sway optionally over a centred ``rate_smooth_s`` window (0 = raw; on
    the simulator round trip 0.5 s fitted no better: the floor of the held-out error there is
    the gusts' unmeasured structure, not the sensor noise)."""
    if log.imu is None or log.vel is None or log.wind is None:
        raise SysidError(f"bag '{log.bag}' needs imu/data, gps/vel and wind/apparent")
    act = log.act if log.act is not None and np.isfinite(log.act["rudder_left"]).any() else log.cmd
    if act is None:
        raise SysidError(f"bag '{log.bag}' has neither actuators/state nor control/actuators")
    t0 = max(log.imu.t[0], log.vel.t[0], log.wind.t[0], act.t[0])
    t1 = min(log.imu.t[-1], log.vel.t[-1], log.wind.t[-1], act.t[-1])
    if not t1 - t0 > 10 * dt:
        raise SysidError(f"bag '{log.bag}': the topics overlap for less than {10 * dt:g} s")
    t = np.arange(t0, t1, dt)
    hdg = _interp_angle(t, log.imu.t, log.imu["heading"])
    vn = _interp(t, log.vel.t, log.vel["vel_north"])
    ve = _interp(t, log.vel.t, log.vel["vel_east"])
    c, s = np.cos(hdg), np.sin(hdg)
    # true wind at each wind reading, then smoothed: the vane's noise is not the wind's
    w = log.wind
    whdg = _interp_angle(w.t, log.imu.t, log.imu["heading"])
    wvn = _interp(w.t, log.vel.t, log.vel["vel_north"])
    wve = _interp(w.t, log.vel.t, log.vel["vel_east"])
    twd_w, tws_w = true_wind_over_ground(w["angle"], w["speed"], whdg, wvn, wve)
    n_s = max(1, int(round(wind_smooth_s / max(np.median(np.diff(w.t)), 1e-3))))
    good = np.isfinite(twd_w) & np.isfinite(tws_w)
    wn = _smooth(-tws_w[good] * np.cos(twd_w[good]), n_s)
    we = _smooth(-tws_w[good] * np.sin(twd_w[good]), n_s)
    gn, ge = _interp(t, w.t[good], wn), _interp(t, w.t[good], we)
    tws = np.hypot(gn, ge)
    twd = np.mod(np.arctan2(-ge, -gn), 2 * math.pi)
    n_r = max(1, int(round(rate_smooth_s / dt)))
    x, y = _track(vn, dt), _track(ve, dt)
    if waves is True:
        pitch = log.imu.cols.get("pitch")
        wv = NO_WAVES if pitch is None else estimate_waves(t - t[0], x, y, hdg, _interp(t, log.imu.t, pitch))
    else:
        wv = waves if isinstance(waves, WaveEstimate) else NO_WAVES
    roll = _interp(t, log.imu.t, log.imu["roll"])
    g = Grid(
        t=t - t[0],
        heading=hdg,
        yaw_rate=_smooth(_interp(t, log.imu.t, log.imu["yaw_rate"]), n_r),
        u=_smooth(vn * c + ve * s, n_r),
        v=_smooth(-vn * s + ve * c, n_r),
        # the IMU's roll is the heel minus the sea surface's slope across the hull
        heel=roll + np.arctan(wave_slope_across(wv, t - t[0], x, y, hdg)),
        x=x,
        y=y,
        # inputs at the middle of each step: their mean over the step under linear
        # interpolation (taken at the step's start they lag by dt/2, and the fit then
        # biased the yaw damping by about +10 % on the simulator round trip)
        rudder_left=_interp(t + 0.5 * dt, act.t, act["rudder_left"]),
        rudder_right=_interp(t + 0.5 * dt, act.t, act["rudder_right"]),
        sail=_interp(t + 0.5 * dt, act.t, act["sail"]),
        tws=tws,
        twd=twd,
        ok=np.zeros(len(t), dtype=bool),
        waves=wv,
    )
    cols = (g.heading, g.yaw_rate, g.u, g.v, g.heel, g.rudder_left, g.rudder_right, g.sail, g.tws, g.twd)
    g.ok = np.logical_and.reduce([np.isfinite(a) for a in cols])
    g.envs = [
        Environment(float(a), float(b), 0.0, 0.0, wv.height_m, wv.period_s, wv.towards)
        if ok
        else Environment(0.0, 0.0)
        for a, b, ok in zip(tws, twd, g.ok, strict=False)
    ]
    return g


def segments(g: Grid, segment_s: float, dt: float) -> list[tuple[int, int]]:
    """(start, end) index pairs of consecutive valid stretches of ``segment_s`` seconds."""
    n = int(round(segment_s / dt))
    out = []
    i = 0
    while i + n <= len(g.t):
        if g.ok[i : i + n].all():
            out.append((i, i + n))
            i += n
        else:
            i += 1
    return out


def _start_state(g: Grid, i: int, k: int = 2) -> BoatState:
    """Measured state at grid index i (rates averaged over +-k samples against the noise)."""
    sl = slice(max(0, i - k), i + k + 1)
    return BoatState(
        float(g.x[i]),
        float(g.y[i]),
        float(g.heading[i]),
        float(np.mean(g.u[sl])),
        float(np.mean(g.v[sl])),
        float(np.mean(g.yaw_rate[sl])),
        float(np.mean(g.heel[sl])),
    )


#: Model steps per grid step (the prediction integrates at dt / SUBSTEPS): see the module
#: docstring (one step biased the rudder lift slope by -6 %; five cost 2.5 times two for no
#: smaller error).
SUBSTEPS = 2


def simulate_segment(
    params: BoatParams, g: Grid, i0: int, i1: int, dt: float, offset: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """Predicted (heading, yaw rate, u, v) at grid indices i0..i1-1, shape (n, 4), from the
    measured start state plus ``offset`` (yaw rate rad/s, u, v m/s)."""
    h = dt / SUBSTEPS
    st = _start_state(g, i0)
    if any(offset):
        st = dataclasses.replace(st, yaw_rate=st.yaw_rate + offset[0], u=st.u + offset[1], v=st.v + offset[2])
    out = np.empty((i1 - i0, 4))
    out[0] = st.heading, st.yaw_rate, st.u, st.v
    envs = g.envs
    # inputs at the middle of each substep, interpolated between the grid's mid-step values
    tm = g.t[i0:i1] + 0.5 * dt
    tf = (g.t[i0:i1, None] + (np.arange(SUBSTEPS) + 0.5) * h).ravel()
    rl, rr, sl = (np.interp(tf, tm, a[i0:i1]) for a in (g.rudder_left, g.rudder_right, g.sail))
    # the model's time only sets the wave phase: the log's, shifted onto the estimated waves,
    # at the middle of each substep (a step holds the forces of its start: evaluated there,
    # the wave forcing lags by half a step)
    tw = tf - g.waves.time_shift_s
    for j, i in enumerate(range(i0, i1 - 1), start=1):
        for k in range(SUBSTEPS):
            f = (j - 1) * SUBSTEPS + k
            st = step(params, st, envs[i], Actuators(rl[f], rr[f], sl[f]), tw[f], h)
        if not (abs(st.u) < 50.0 and abs(st.yaw_rate) < 10.0):  # diverged: stop predicting
            out[j:] = np.nan
            break
        out[j] = st.heading, st.yaw_rate, st.u, st.v
    return out


def _residuals(
    params: BoatParams,
    g: Grid,
    segs: Sequence[tuple[int, int]],
    dt: float,
    w: Weights,
    offsets: np.ndarray | None = None,
) -> np.ndarray:
    """Weighted residuals of every segment, segment by segment (yaw rate, surge, sway,
    heading blocks of each); ``offsets`` (n_segments, 3) on the start states."""
    parts = []
    for k, (i0, i1) in enumerate(segs):
        p = simulate_segment(params, g, i0, i1, dt, (0.0, 0.0, 0.0) if offsets is None else offsets[k])
        dh = np.angle(np.exp(1j * (p[:, 0] - g.heading[i0:i1])))
        r = np.concatenate(
            [
                (p[:, 1] - g.yaw_rate[i0:i1]) / w.yaw_rate,
                (p[:, 2] - g.u[i0:i1]) / w.surge,
                (p[:, 3] - g.v[i0:i1]) / w.sway,
                dh / w.heading,
            ]
        )
        parts.append(np.nan_to_num(r, nan=1e3))
    return np.concatenate(parts) if parts else np.zeros(0)


def with_values(start: BoatParams, names: Sequence[str], values: Sequence[float]) -> BoatParams:
    """``start`` with the named parameters set."""
    # the names are BoatParams' float fields, checked by the caller: replace() cannot type them
    return dataclasses.replace(start, **{n: float(v) for n, v in zip(names, values, strict=False)})  # type: ignore[arg-type]


@dataclass
class Prediction:
    """Held-out prediction errors (RMS): yaw rate rad/s and speed through the water m/s."""

    yaw_rate_rms: float
    speed_rms: float


def prediction_error(params: BoatParams, g: Grid, segs: Sequence[tuple[int, int]], dt: float) -> Prediction:
    """RMS yaw-rate and speed prediction errors of ``params`` over ``segs``."""
    er, es = [], []
    for i0, i1 in segs:
        p = simulate_segment(params, g, i0, i1, dt)
        er.append(p[:, 1] - g.yaw_rate[i0:i1])
        es.append(np.hypot(p[:, 2], p[:, 3]) - np.hypot(g.u[i0:i1], g.v[i0:i1]))
    r, s = np.concatenate(er), np.concatenate(es)
    return Prediction(float(np.sqrt(np.nanmean(r * r))), float(np.sqrt(np.nanmean(s * s))))


@dataclass
class FitResult:
    """The fit: parameter names, start and fitted values (SI), standard errors, the
    correlation matrix, flags, the fitted :class:`BoatParams`, held-out prediction errors
    (start and fitted), the segments used and held out, the optimiser's summary and the
    waves the predictor carried."""

    names: list[str]
    start: np.ndarray
    value: np.ndarray
    std_err: np.ndarray
    corr: np.ndarray
    identifiable: np.ndarray
    params: BoatParams
    start_params: BoatParams
    before: Prediction
    after: Prediction
    fit_segments: list[tuple[int, int]]
    held_out: list[tuple[int, int]]
    cost: float
    nfev: int
    message: str
    waves: WaveEstimate = NO_WAVES

    def waves_text(self) -> str:
        """One line on the waves estimated from the IMU pitch."""
        w = self.waves
        if not w.present:
            return f"no waves found in the IMU pitch (pitch RMS {math.degrees(w.pitch_rms):.2f} deg)"
        return (
            f"waves from the IMU pitch: {w.height_m:.2f} m, {w.period_s:.2f} s, travelling towards "
            f"{math.degrees(w.towards):.0f} deg (pitch RMS {math.degrees(w.pitch_rms):.2f} deg, "
            f"{math.degrees(w.residual_rms):.2f} deg left unexplained)"
        )

    def table(self) -> str:
        """Markdown table: name, start, fitted, standard error (and %), identifiable."""
        lines = ["| parameter | start | fitted | std. error | identifiable |", "|---|---|---|---|---|"]
        for i, n in enumerate(self.names):
            rel = self.std_err[i] / abs(self.value[i]) if self.value[i] else math.inf
            ok = "yes" if self.identifiable[i] else "**no**"
            se = f"{self.std_err[i]:.2g} ({rel:.1%})"
            lines.append(f"| {n} | {self.start[i]:.4g} | {self.value[i]:.4g} | {se} | {ok} |")
        return "\n".join(lines)


def check_free(free: Sequence[str]) -> list[str]:
    """The free parameter names as a list; SysidError for an unknown or repeated one."""
    names = list(free)
    for n in names:
        if n not in FITTABLE:
            raise SysidError(f"cannot fit '{n}' (choose from: {', '.join(FITTABLE)})")
    if len(set(names)) != len(names) or not names:
        raise SysidError("give each free parameter once, at least one")
    return names


def fit(
    grid: Grid,
    start: BoatParams,
    free: Sequence[str] = DEFAULT_FREE,
    dt: float = 0.1,
    segment_s: float = 8.0,
    holdout_every: int = 4,
    weights: Weights = Weights(),
    max_rel_se: float = 0.1,
    max_corr: float = 0.98,
    max_nfev: int = 60,
    shooting: bool = True,
) -> FitResult:
    """Fit the ``free`` parameters of ``start`` to ``grid`` (see the module docstring).
    ``shooting`` estimates each fitted segment's start yaw rate, surge and sway with the
    parameters (multiple shooting); False starts every segment from the measured state."""
    names = check_free(free)
    segs = segments(grid, segment_s, dt)
    held = segs[holdout_every - 1 :: holdout_every] if holdout_every > 1 else []
    fit_segs = [s for s in segs if s not in held]
    if len(fit_segs) < len(names) or not held:
        raise SysidError(f"the log gives only {len(segs)} valid {segment_s:g} s segments: too short to fit")
    p0 = np.array([getattr(start, n) for n in names], dtype=float)
    if np.any(p0 <= 0.0):
        bad = names[int(np.argmax(p0 <= 0.0))]
        raise SysidError(f"start value of '{bad}' must be > 0 to fit it in log scale")

    n_p, n_s = len(names), len(fit_segs) if shooting else 0
    # start-state offsets in units of the residual weights, so every unknown is of order 1
    unit = np.array([weights.yaw_rate, weights.surge, weights.sway])

    def fun(x: np.ndarray) -> np.ndarray:
        params = with_values(start, names, p0 * np.exp(x[:n_p]))
        offsets = x[n_p:].reshape(n_s, 3) * unit if n_s else None
        return _residuals(params, grid, fit_segs, dt, weights, offsets)

    lim = math.log(BOUND_FACTOR)
    lo = np.concatenate([np.full(n_p, -lim), np.full(3 * n_s, -np.inf)])
    sol = least_squares(
        fun,
        np.zeros(n_p + 3 * n_s),
        bounds=(lo, -lo),
        loss="soft_l1",
        f_scale=3.0,
        diff_step=1e-3,
        x_scale=1.0,
        max_nfev=max_nfev,
        jac_sparsity=_sparsity(fit_segs, n_p) if n_s else None,
        ftol=1e-5,
        xtol=1e-5,
    )
    value = p0 * np.exp(sol.x[:n_p])
    se_theta, corr = _uncertainty(sol.jac, sol.fun, n_p)
    std_err = value * se_theta
    ident = se_theta <= max_rel_se
    off = np.abs(corr - np.eye(len(names)))
    ident &= ~(np.nan_to_num(off, nan=1.0) > max_corr).any(axis=1)
    fitted = with_values(start, names, value)
    return FitResult(
        names,
        p0,
        value,
        std_err,
        corr,
        ident,
        fitted,
        start,
        prediction_error(start, grid, held, dt),
        prediction_error(fitted, grid, held, dt),
        fit_segs,
        held,
        float(sol.cost),
        int(sol.nfev),
        str(sol.message),
        grid.waves,
    )


def _sparsity(segs: Sequence[tuple[int, int]], n_p: int) -> csr_matrix:
    """Jacobian structure of the multiple-shooting fit: every residual depends on the
    parameters, a segment's residuals on its own three start-state offsets only (so the
    finite differences perturb every segment's offsets at once: 3 + n_p evaluations)."""
    rows = [4 * (i1 - i0) for i0, i1 in segs]
    m = int(sum(rows))
    a = lil_matrix((m, n_p + 3 * len(segs)), dtype=np.int8)
    a[:, :n_p] = 1
    r0 = 0
    for k, n in enumerate(rows):
        a[r0 : r0 + n, n_p + 3 * k : n_p + 3 * k + 3] = 1
        r0 += n
    return a.tocsr()


def _uncertainty(jac: np.ndarray | spmatrix, res: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors (of the log-parameters, the first ``n`` unknowns) and their
    correlation from the Jacobian; the start-state offsets of multiple shooting count as
    unknowns (their covariance block is dropped, their uncertainty is in the rest)."""
    m, n_all = jac.shape
    s2 = float(res @ res) / max(m - n_all, 1)
    jtj = jac.T @ jac
    jtj = jtj.toarray() if issparse(jtj) else np.asarray(jtj)
    try:
        cov = (np.linalg.pinv(jtj) * s2)[:n, :n]
    except np.linalg.LinAlgError:
        return np.full(n, np.inf), np.full((n, n), np.nan)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    return se, corr


def perturbed(
    start: BoatParams, names: Sequence[str], seed: int, lo: float = 0.2, hi: float = 0.4
) -> BoatParams:
    """``start`` with each named parameter scaled by 1 +- U(lo, hi) (random sign), seeded."""
    rng = np.random.default_rng(seed)
    f = 1.0 + rng.choice([-1.0, 1.0], len(names)) * rng.uniform(lo, hi, len(names))
    return with_values(start, names, [getattr(start, n) * k for n, k in zip(names, f, strict=False)])
