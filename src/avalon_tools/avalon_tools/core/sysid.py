"""System identification: the shared boat model fitted to a recorded run.

Method: **output error over short segments**. The log is resampled on a uniform grid
(``dt``); it is cut into segments of ``segment_s``; each segment starts from the measured
state (heading, surge and sway from the GPS velocity rotated into the body frame, yaw rate,
heel from the roll) and is integrated with ``avalon_common.core.model.step`` under the
measured rudder and sail angles and the true wind computed from the apparent wind. The
residuals are the predicted minus measured yaw rate, surge, sway and heading, each divided
by its noise level (:class:`Weights`), and ``scipy.optimize.least_squares`` fits the free
parameters (in log scale, so every bound is a physical factor range around the start and a
parameter stays positive) with a soft-L1 robust loss, which keeps a gust or a wave the
model does not know from dragging the fit.

Why short segments and not one long output-error run or full multiple shooting: a sailing
boat's heading and speed wander with the gusts, so one long simulation drifts away from the
log whatever the parameters and the cost surface gets rugged; short segments restarted from
the measured state keep each prediction close (a nearly linear problem) while still being
long enough (several seconds) for the damping and the rudder's effect on the yaw rate to
show. Multiple shooting would add every segment's initial state as unknowns; starting from
the measured states instead is cheaper and, with the sensors' noise levels, accurate enough
(the simulator round trip measures it).

Uncertainty: the covariance ``s^2 (J^T J)^-1`` at the solution (J the Jacobian of the
weighted residuals, s^2 the residual variance) gives a standard error per parameter and the
correlation matrix. A parameter is flagged unidentifiable when its relative standard error
exceeds ``max_rel_se`` or it correlates with another beyond ``max_corr``. These standard
errors assume independent residuals; residuals correlated in time (gusts, the sensor
timing) make them optimistic: on the simulator round trip the rudder lift slope comes out
2-7 % low and the yaw damping 2-12 % off, far beyond the quoted errors of a few tenths of
a per cent.

Validation: every ``holdout_every``-th segment is kept out of the fit; the yaw-rate and
speed prediction errors on those segments are reported for the start and fitted parameters.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, step

from .boatlog import BoatLog
from .polar_log import true_wind_over_ground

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
    u, v m/s body frame through the water assuming no current, heel rad), inputs (rudders and
    sail rad at the middle of each step, true wind speed m/s and direction compass rad from)
    and a validity mask."""

    t: np.ndarray
    heading: np.ndarray
    yaw_rate: np.ndarray
    u: np.ndarray
    v: np.ndarray
    heel: np.ndarray
    rudder_left: np.ndarray
    rudder_right: np.ndarray
    sail: np.ndarray
    tws: np.ndarray
    twd: np.ndarray
    ok: np.ndarray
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


def prepare(log: BoatLog, dt: float = 0.1, wind_smooth_s: float = 2.0, rate_smooth_s: float = 0.0) -> Grid:
    """Resample the log's topics onto one grid of step ``dt`` s (see :class:`Grid`).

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
    g = Grid(
        t=t - t[0],
        heading=hdg,
        yaw_rate=_smooth(_interp(t, log.imu.t, log.imu["yaw_rate"]), n_r),
        u=_smooth(vn * c + ve * s, n_r),
        v=_smooth(-vn * s + ve * c, n_r),
        heel=_interp(t, log.imu.t, log.imu["roll"]),
        # inputs at the middle of each step: their mean over the step under linear
        # interpolation (taken at the step's start they lag by dt/2, and the fit then
        # biased the yaw damping by about +10 % on the simulator round trip)
        rudder_left=_interp(t + 0.5 * dt, act.t, act["rudder_left"]),
        rudder_right=_interp(t + 0.5 * dt, act.t, act["rudder_right"]),
        sail=_interp(t + 0.5 * dt, act.t, act["sail"]),
        tws=tws,
        twd=twd,
        ok=np.zeros(len(t), dtype=bool),
    )
    cols = (g.heading, g.yaw_rate, g.u, g.v, g.heel, g.rudder_left, g.rudder_right, g.sail, g.tws, g.twd)
    g.ok = np.logical_and.reduce([np.isfinite(a) for a in cols])
    g.envs = [
        Environment(float(a), float(b)) if ok else Environment(0.0, 0.0)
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
        0.0,
        0.0,
        float(g.heading[i]),
        float(np.mean(g.u[sl])),
        float(np.mean(g.v[sl])),
        float(np.mean(g.yaw_rate[sl])),
        float(np.mean(g.heel[sl])),
    )


#: Model steps per grid step (the prediction integrates at dt / SUBSTEPS). Measured on the
#: simulator round trip: 2 substeps fit no better than 1 at the 0.1 s grid, at twice the cost.
SUBSTEPS = 1


def simulate_segment(params: BoatParams, g: Grid, i0: int, i1: int, dt: float) -> np.ndarray:
    """Predicted (heading, yaw rate, u, v) at grid indices i0..i1-1, shape (n, 4)."""
    h = dt / SUBSTEPS
    st = _start_state(g, i0)
    out = np.empty((i1 - i0, 4))
    out[0] = st.heading, st.yaw_rate, st.u, st.v
    rl, rr, sl, envs, t = g.rudder_left, g.rudder_right, g.sail, g.envs, g.t
    for j, i in enumerate(range(i0, i1 - 1), start=1):
        act = Actuators(rl[i], rr[i], sl[i])
        for k in range(SUBSTEPS):
            st = step(params, st, envs[i], act, t[i] + k * h, h)
        if not (abs(st.u) < 50.0 and abs(st.yaw_rate) < 10.0):  # diverged: stop predicting
            out[j:] = np.nan
            break
        out[j] = st.heading, st.yaw_rate, st.u, st.v
    return out


def _residuals(
    params: BoatParams, g: Grid, segs: Sequence[tuple[int, int]], dt: float, w: Weights
) -> np.ndarray:
    parts = []
    for i0, i1 in segs:
        p = simulate_segment(params, g, i0, i1, dt)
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
    (start and fitted), the segments used and held out, and the optimiser's summary."""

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

    def table(self) -> str:
        """Markdown table: name, start, fitted, standard error (and %), identifiable."""
        lines = ["| parameter | start | fitted | std. error | identifiable |", "|---|---|---|---|---|"]
        for i, n in enumerate(self.names):
            rel = self.std_err[i] / abs(self.value[i]) if self.value[i] else math.inf
            ok = "yes" if self.identifiable[i] else "**no**"
            se = f"{self.std_err[i]:.2g} ({rel:.1%})"
            lines.append(f"| {n} | {self.start[i]:.4g} | {self.value[i]:.4g} | {se} | {ok} |")
        return "\n".join(lines)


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
) -> FitResult:
    """Fit the ``free`` parameters of ``start`` to ``grid`` (see the module docstring)."""
    names = list(free)
    for n in names:
        if n not in FITTABLE:
            raise SysidError(f"cannot fit '{n}' (choose from: {', '.join(FITTABLE)})")
    if len(set(names)) != len(names) or not names:
        raise SysidError("give each free parameter once, at least one")
    segs = segments(grid, segment_s, dt)
    held = segs[holdout_every - 1 :: holdout_every] if holdout_every > 1 else []
    fit_segs = [s for s in segs if s not in held]
    if len(fit_segs) < len(names) or not held:
        raise SysidError(f"the log gives only {len(segs)} valid {segment_s:g} s segments: too short to fit")
    p0 = np.array([getattr(start, n) for n in names], dtype=float)
    if np.any(p0 <= 0.0):
        bad = names[int(np.argmax(p0 <= 0.0))]
        raise SysidError(f"start value of '{bad}' must be > 0 to fit it in log scale")

    def fun(theta: np.ndarray) -> np.ndarray:
        return _residuals(with_values(start, names, p0 * np.exp(theta)), grid, fit_segs, dt, weights)

    lim = math.log(BOUND_FACTOR)
    sol = least_squares(
        fun,
        np.zeros(len(names)),
        bounds=(-lim, lim),
        loss="soft_l1",
        f_scale=3.0,
        diff_step=1e-3,
        x_scale=1.0,
        max_nfev=max_nfev,
    )
    value = p0 * np.exp(sol.x)
    se_theta, corr = _uncertainty(sol.jac, sol.fun, len(names))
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
    )


def _uncertainty(jac: np.ndarray, res: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors (of the log-parameters) and correlation from the Jacobian."""
    m = len(res)
    s2 = float(res @ res) / max(m - n, 1)
    jtj = jac.T @ jac
    try:
        cov = np.linalg.pinv(jtj) * s2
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
