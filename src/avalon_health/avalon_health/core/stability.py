"""System stability residual (thesis eq. 26-28).

At step k the monitor knows the state (measured yaw rate r_k included) and the rudder
command u_k. Eq. 26 predicts r_{k+1} = N/I_z dt + r_k with the shared boat model
(``avalon_common.core.model.predict_yaw_rate``); at step k+1 the IMU measures r_{k+1}
(eq. 27), and eq. 28 compares the two over a window. ``horizon_steps`` > 1 chains the
prediction over that many steps feeding back its own yaw rate (the other inputs come from
each step's measurements), which makes a persistent moment error (a blocked rudder) stand
out against noise; 1 is eq. 26 exactly (default 10, see :class:`StabilityConfig`).

Two statistics of the errors e = r_measured - r_predicted over the window:

* ``"bias"`` (default): e_SI = |1/n sum e|, the norm of the mean error;
* ``"mean_abs"``: e_SI = 1/n sum |e|, eq. 28 as printed (the mean of the norms).

Why the default departs from the printed eq. 28: in waves the model (which cannot know
the sea) misses the wave yaw moment, so e oscillates at the encounter period (2.5-7 s)
with an amplitude that grows with the sea state. The mean of |e| measures that amplitude
(0.065-0.1 rad/s in the default mission's 0.6 m sea, above any useful threshold), the
mean of e averages it out over a window of a few wave periods, while what the residual is
for (a rudder that does not act as commanded, a model that no longer fits the boat) gives
a persistent error of one sign (measured distributions below).

The stability flag goes up once e_SI has stayed above ``threshold_rad_s`` for ``hold_s``
and clears below ``clear_ratio * threshold_rad_s``. The hold is what tells a fault from a
hard manoeuvre in a steep sea: there the model misses the wave yaw moment and the
non-steady sway of the turn, and the window mean crossed 0.09 for about 1-1.4 s at a time in
the encounter runs looked at (``health.false_alarms_encounters``: 0.090-0.097 rad/s, 5 of
200 runs); a rudder that does not act as commanded keeps e_SI up for as long as it lasts
(the +10 deg blocked rudder below: above 0.09 from 4.9 s after the failure, and for good;
with the hold the flag goes up 8.8 s after it).

The flag is also held while the boat is driven by a force the model does not know, which
the yaw residual cannot tell from a fault: surf riding. In a following sea whose waves
travel at the boat's speed (0.75 m / 2.55 s waves: 4.0 m/s) the boat stays on one slope of
a wave for tens of seconds (4.3 m/s, while the model brakes it at 2.4 m/s^2); the wave's push and
yaw moment are then steady, not periodic, and e_SI rose to 0.11 rad/s for good in one of
the 200 encounter runs. The monitor sees it in the surge: over the window the speed (from
GPS) changes by the integral of the model's du/dt plus whatever the model misses. Sailing,
that difference (``surge_residual``) had a 1st percentile of -0.28 m/s^2 and a maximum of
+0.35 (the default mission for 900 s and seven encounter runs); surf riding it is
+1.6..+2.5 m/s^2 (the model's wave-making drag brakes
a boat that does not slow). Above ``surge_gate_mps2`` (1.0) the boat is ``driven`` and the
flag does not go up. A blocked rudder adds drag the model does not know, so its surge
residual stays low (1st percentile -0.05, maximum +0.03 m/s^2 below) and the gate
never hides it.

The sway velocity through the water v matters: the keel's side force makes the yaw
moment very sensitive to it (1 deg of drift angle at 2.5 m/s is ~0.04 m/s). v from GPS
(sog sin(cog - heading)) carries the current and the compass bias; with the default
mission's 0.4 kn current and 1 deg heading bias that was a constant ~0.09 m/s error, which
the chained prediction turned into a constant 0.055 rad/s e_SI on a calm sea - above the
old 0.05 threshold by itself. :class:`ModelYawPredictor` therefore replaces v by the
quasi-static drift of the model (sway force balance, solved with scipy's brentq),
which knows neither current nor compass bias (``sway="gps"`` keeps the GPS value).

Measured (batch stack of avalon_tools, default mission: 0.6 m / 3.5 s waves, 1.5 kn
gusts, 0.4 kn current, no traffic or faults, laps; horizon 10 steps, window 10 s), rad/s:

================================================  ========  ======  =====  ==========
run                                               statistic median  max    flag up
================================================  ========  ======  =====  ==========
nominal, 3 x 1 h (seeds 7, 1, 2)                  bias      0.021   0.056  never
same                                              mean_abs  0.090   0.130
same, old residual (GPS sway, mean_abs, 5 s)      mean_abs  0.066   0.125  71-75 %
calm sea (no waves), 600 s                        bias      0.004   0.012  never
1.0 m waves, 3.5 s / 5 s period, 900 s            bias      0.041   0.077  never
right rudder stuck +10 deg, no actuator feedback  bias      0.22    0.40   7.6 s + hold
sail CE 0.35 m / 0.5 m aft of the model's         bias      0.10    0.17   86 / 95 %
both rudders half the modelled area               bias      0.05    0.09   5 %
old heading PID, kp 8, kd 0 (limit cycle)         bias      0.010   0.051  never
================================================  ========  ======  =====  ==========

The nominal maxima come at mark roundings. Default threshold 0.09 = 1.6 x the nominal
maximum (1.2 x in the 1 m sea), cleared below 0.6 x. The old heading PID oscillates
(yaw-rate std 0.30 rad/s against 0.075 nominal) but the model explains that motion: the
rudder does what it is told, so a controller limit cycle is not a model residual and eq.
26-28 cannot flag it. :mod:`limit_cycle` does (the rudder feeding a periodic yaw
oscillation; 11-13 s after the switch to kp 8, never in the nominal or 1 m sea runs
above); the monitor's report carries either cause in ``HealthReport.unstable``.

================================================  ==============================  ==========
limit-cycle detector (:mod:`limit_cycle`)         run                             flag up
================================================  ==============================  ==========
nominal, 2 x 1 h (seeds 7, 1)                     default controller              never
1.0 m waves, 1800 s, 3.5 s / 5 s / 3.5 s period   default controller, seeds 7/1/2 never
old heading PID, default gains, 2 x 1200 s        seeds 7, 1                      never
old heading PID, kp 8, kd 0 from 120 s            seeds 7, 1, 2                   11.1-12.5 s
================================================  ==============================  ==========

The residual pauses (its window dropped) while the GPS speed is not good (lost, stale or
flagged) when the monitor has a GPS: the model's yaw moment needs the speed through the
water, and at u = v = 0 it predicts a boat at rest, so every turn of the GPS outage
became a residual of 0.11-0.22 rad/s and a flag 8-12 s into it (in the robustness campaign's
GPS zero, freeze and dropout runs, with and without the boat perturbations).

The predictor is injected: any ``YawPredictor`` callable ``(inputs, t, dt) -> r_{k+1}``;
if it also has ``prepare(inputs) -> inputs`` that is applied once per sample (e.g. the
sway estimate), and ``predict_many(inputs, yaw_rates, t, dt)`` is used for the chains of
one step. :func:`model_yaw_predictor` adapts the shared model.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from avalon_common.core.angles import wrap_2pi

from .common import HealthError, HealthEvent, require_non_negative, require_positive

if TYPE_CHECKING:
    from avalon_common.core.model import Actuators, BoatParams, Environment


@dataclass(frozen=True)
class YawInputs:
    """What eq. 26 needs at step k.

    heading compass rad; u, v body-frame velocity through the water, m/s; yaw_rate rad/s
    (+ = to starboard); heel rad (+ = starboard down); true wind speed m/s and direction it
    comes FROM (compass rad); current speed m/s / direction it flows TOWARDS (compass rad);
    rudder angles rad (+ = bow to starboard) - the commanded ones, with a blocked rudder
    replaced by its estimated angle (eq. 29); sail = boom angle rad (+ = to starboard).
    """

    heading: float
    u: float
    v: float
    yaw_rate: float
    true_wind_speed: float
    true_wind_dir: float
    rudder_left: float
    rudder_right: float
    sail: float
    heel: float = 0.0
    current_speed: float = 0.0
    current_dir: float = 0.0


YawPredictor = Callable[[YawInputs, float, float], float]
"""(inputs at step k, t_k s, dt s) -> predicted yaw rate at t_k + dt, rad/s."""


SWAY_SOURCES = ("model", "gps")
STATISTICS = ("bias", "mean_abs")


class ModelYawPredictor:
    """``avalon_common.core.model.predict_yaw_rate`` (eq. 26) as a :data:`YawPredictor`.

    ``params`` a ``BoatParams`` (default: the model's defaults). ``sway`` "model": the
    sway velocity v is replaced (in :meth:`prepare`) by the model's quasi-static drift;
    "gps": the inputs' v (from velocity over ground) is used as it is. Imports the model
    lazily so the rest of the health core works without it.
    """

    def __init__(
        self, params: BoatParams | None = None, sway: str = "model", max_sway_mps: float = 2.0
    ) -> None:
        from scipy.optimize import brentq  # noqa: PLC0415 - only needed with the model

        from avalon_common.core import model as m  # noqa: PLC0415 - optional dependency

        if sway not in SWAY_SOURCES:
            raise HealthError(f"sway source must be one of {', '.join(SWAY_SOURCES)}, got {sway!r}")
        require_positive("max_sway_mps", max_sway_mps)
        self._m = m
        self._brentq = brentq
        self.params = params if params is not None else m.BoatParams()
        self.sway = sway
        self.max_sway_mps = max_sway_mps
        self._last_sway = math.nan  # warm start of the drift root search, m/s

    def _env_act(self, x: YawInputs) -> tuple[Environment, Actuators]:
        m = self._m
        env = m.Environment(
            true_wind_speed=x.true_wind_speed,
            true_wind_dir=x.true_wind_dir,
            current_speed=x.current_speed,
            current_dir=x.current_dir,
        )
        act = m.Actuators(rudder_left=x.rudder_left, rudder_right=x.rudder_right, sail=x.sail)
        return env, act

    def quasi_static_sway(self, x: YawInputs) -> float:
        """Sway velocity through the water (m/s, + = to starboard) at which the model's
        sway acceleration vanishes for the other inputs of ``x``; NaN when no root lies
        within +-``max_sway_mps`` (or an input is NaN). The bracket starts around the
        previous root (the drift changes little from one sample to the next)."""
        m = self._m
        env, act = self._env_act(x)
        state = m.BoatState(0.0, 0.0, x.heading, x.u, 0.0, x.yaw_rate, x.heel)
        sway_accel = m.sway_acceleration_fn(self.params, state, env, act)  # = derivatives(...)[4]

        vmax = self.max_sway_mps
        centre = min(max(self._last_sway, -vmax), vmax) if math.isfinite(self._last_sway) else 0.0
        half = 0.05
        while True:
            lo, hi = max(centre - half, -vmax), min(centre + half, vmax)
            f_lo, f_hi = sway_accel(lo), sway_accel(hi)
            if not (math.isfinite(f_lo) and math.isfinite(f_hi)):
                return math.nan
            if f_lo * f_hi <= 0.0:
                break
            if lo <= -vmax and hi >= vmax:
                return math.nan
            half *= 4.0
        v = float(self._brentq(sway_accel, lo, hi, xtol=2e-4))
        self._last_sway = v
        return v

    def prepare(self, x: YawInputs) -> YawInputs:
        """The inputs the prediction chain uses: v from :meth:`quasi_static_sway` when
        ``sway`` is "model" (the GPS value is kept when the balance has no root)."""
        if self.sway != "model":
            return x
        v = self.quasi_static_sway(x)
        return replace(x, v=v) if math.isfinite(v) else x

    def surge_acceleration(self, x: YawInputs) -> float:
        """The model's surge acceleration du/dt (m/s^2) at the inputs ``x``: what the sail,
        rudders and hull do to the speed, without the waves the model does not know."""
        m = self._m
        env, act = self._env_act(x)
        state = m.BoatState(0.0, 0.0, x.heading, x.u, x.v, x.yaw_rate, x.heel)
        return float(m.derivatives(self.params, state, env, act)[3])

    def predict_many(self, x: YawInputs, yaw_rates: Sequence[float], t: float, dt: float) -> list[float]:
        """Eq. 26 from the inputs ``x`` with each of ``yaw_rates`` (rad/s) in place of
        ``x.yaw_rate``: the chained predictions of one step share everything else."""
        m = self._m
        env, act = self._env_act(x)
        state = m.BoatState(0.0, 0.0, x.heading, x.u, x.v, x.yaw_rate, x.heel)
        # the moments that do not depend on the yaw rate once: equal to one predict_yaw_rate
        # per rate bit for bit, in a third of the time for the 10 chains
        return m.predict_yaw_rates(self.params, state, env, act, t, dt, [float(r) for r in yaw_rates])

    def __call__(self, x: YawInputs, t: float, dt: float) -> float:
        return self.predict_many(x, (x.yaw_rate,), t, dt)[0]


def model_yaw_predictor(params: BoatParams | None = None, sway: str = "model") -> ModelYawPredictor:
    """The shared model as the stability residual's predictor (see :class:`ModelYawPredictor`)."""
    return ModelYawPredictor(params, sway)


def true_wind_from_apparent(
    heading: float, sog: float, cog: float, awa: float, aws: float
) -> tuple[float, float]:
    """True wind (speed m/s, compass direction it comes FROM, rad) over ground from the
    apparent wind (awa rad relative to the bow, + = from starboard; aws m/s), the heading
    and the velocity over ground (sog m/s, cog compass rad). NaN in -> NaN out."""
    # air velocity relative to the boat, NED: blows from (heading + awa) towards the boat
    frm = heading + awa
    air_rel_n, air_rel_e = -aws * math.cos(frm), -aws * math.sin(frm)
    air_n = air_rel_n + sog * math.cos(cog)
    air_e = air_rel_e + sog * math.sin(cog)
    speed = math.hypot(air_n, air_e)
    if not math.isfinite(speed):
        return math.nan, math.nan
    direction = wrap_2pi(math.atan2(-air_e, -air_n))
    return speed, direction


def yaw_inputs_from_measurements(
    heading: float,
    yaw_rate: float,
    sog: float,
    cog: float,
    awa: float,
    aws: float,
    rudder_left: float,
    rudder_right: float,
    sail: float,
    heel: float = 0.0,
) -> YawInputs:
    """Build :class:`YawInputs` from sensor values (units as in :class:`YawInputs`).

    With no current known, velocity over ground stands in for velocity through the water:
    u = sog cos(cog - heading), v = sog sin(cog - heading). Unknown sog/cog -> u = v = 0.
    """
    if math.isfinite(sog) and math.isfinite(cog):
        rel = cog - heading
        u, v = sog * math.cos(rel), sog * math.sin(rel)
        tws, twd = true_wind_from_apparent(heading, sog, cog, awa, aws)
    else:
        u = v = 0.0
        tws, twd = true_wind_from_apparent(heading, 0.0, 0.0, awa, aws)
    return YawInputs(
        heading=heading,
        u=u,
        v=v,
        yaw_rate=yaw_rate,
        true_wind_speed=tws,
        true_wind_dir=twd,
        rudder_left=rudder_left,
        rudder_right=rudder_right,
        sail=sail,
        heel=heel if math.isfinite(heel) else 0.0,
    )


@dataclass(frozen=True)
class StabilityConfig:
    """e_SI window (s), statistic (see the module docstring), threshold (rad/s),
    hysteresis ratio, the minimum window fill (samples and fraction of ``window_s``
    covered) before e_SI is defined, the largest step (s) still predicted across, and the
    prediction horizon in steps. The defaults come from the measurements in the module
    docstring."""

    window_s: float = 10.0
    threshold_rad_s: float = 0.09
    statistic: str = "bias"
    clear_ratio: float = 0.6
    min_samples: int = 10
    min_fill: float = 0.5
    max_dt_s: float = 1.0
    # e_SI must stay above the threshold this long before the flag goes up (see the module
    # docstring): 3 s is over twice the longest excursion of a manoeuvre in the encounter
    # runs looked at, and delays a blocked rudder's flag by as much.
    hold_s: float = 3.0
    # The flag is held while the boat is driven by a force the model does not know: the
    # window's measured surge acceleration above the model's by more than this, m/s^2 (see
    # the module docstring: at most +0.35 in sailing, +1.6 to +2.5 surf riding a wave).
    surge_gate_mps2: float = 1.0
    # Eq. 26 chained over this many IMU steps (1 = the thesis's one-step prediction). One
    # step at 10 Hz moves N/I_z dt so little that a +10 deg blocked rudder stays within
    # the noise (e_SI 0.007 -> 0.022 rad/s with the shared model); 10 steps (1 s) lift it
    # to ~0.1 rad/s while the nominal stays ~0.005 rad/s.
    horizon_steps: int = 10

    def __post_init__(self) -> None:
        require_positive("window_s", self.window_s)
        require_positive("threshold_rad_s", self.threshold_rad_s)
        require_positive("max_dt_s", self.max_dt_s)
        require_positive("surge_gate_mps2", self.surge_gate_mps2)
        require_non_negative("hold_s", self.hold_s)
        if self.statistic not in STATISTICS:
            raise HealthError(f"statistic must be one of {', '.join(STATISTICS)}, got {self.statistic!r}")
        if not 0.0 < self.clear_ratio <= 1.0:
            raise HealthError(f"clear_ratio must be in (0, 1], got {self.clear_ratio!r}")
        if not 0.0 <= self.min_fill <= 1.0:
            raise HealthError(f"min_fill must be in [0, 1], got {self.min_fill!r}")
        for name in ("min_samples", "horizon_steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise HealthError(f"{name} must be an integer >= 1, got {v!r}")


@dataclass(frozen=True)
class StabilityStatus:
    """``unstable`` flag; ``e_si`` rad/s, the configured statistic (NaN until the window
    is filled enough); ``bias`` the signed mean error (measured - predicted) and
    ``mean_abs`` the mean |error| (eq. 28 as printed), rad/s; ``n`` samples in the window;
    ``last_prediction`` rad/s; ``since`` s when the flag went up (NaN when down);
    ``reason`` one line while it is up ("" otherwise); ``surge_residual`` m/s^2 the
    window's measured minus modelled surge acceleration and ``driven`` whether it is above
    the gate (the flag is held, see the module docstring). The system's flag, residual or
    steering limit cycle, is :attr:`~avalon_health.core.monitor.HealthReport.unstable`."""

    unstable: bool
    e_si: float
    bias: float
    n: int
    last_prediction: float
    since: float
    mean_abs: float = math.nan
    reason: str = ""
    surge_residual: float = math.nan
    driven: bool = False


class StabilityMonitor:
    """Eq. 26-28 over a sliding window, with an injected yaw-rate predictor."""

    def __init__(self, predictor: YawPredictor, config: StabilityConfig | None = None) -> None:
        self.predictor = predictor
        # optional extras of a predictor (ModelYawPredictor has both)
        self._prepare: Callable[[YawInputs], YawInputs] | None = getattr(predictor, "prepare", None)
        self._predict_many: Callable[..., list[float]] | None = getattr(predictor, "predict_many", None)
        self._surge_acceleration: Callable[[YawInputs], float] | None = getattr(
            predictor, "surge_acceleration", None
        )
        self.config = config or StabilityConfig()
        self.prev_t = math.nan
        self.prev_inputs: YawInputs | None = None
        # open chained predictions: [steps done, predicted yaw rate]
        self.chains: deque[list[float]] = deque()
        self.errors: deque[tuple[float, float]] = deque()
        # (t s, surge u m/s, the model's du/dt m/s^2) over the window, for the surge gate
        self.surge: deque[tuple[float, float, float]] = deque()
        # running sums over the two windows (each update would otherwise re-add ~100 samples)
        self._sum_error = self._sum_abs_error = self._sum_accel = 0.0
        self.unstable = False
        self.since = math.nan
        self.above_since = math.nan  # s, when e_SI last rose above the threshold (NaN: below)
        self.last_prediction = math.nan

    def reset(self) -> None:
        """Drop the window (after a gap or a sensor fault)."""
        self.prev_t = math.nan
        self.prev_inputs = None
        self.chains.clear()
        self.errors.clear()
        self.surge.clear()
        self._sum_error = self._sum_abs_error = self._sum_accel = 0.0
        self.above_since = math.nan

    def update(self, t: float, inputs: YawInputs, measured_yaw_rate: float) -> list[HealthEvent]:
        """Step k+1 at ``t`` s: compare the prediction made at step k with the IMU's
        ``measured_yaw_rate`` (rad/s), then store ``inputs`` (whose yaw_rate should be the
        same measurement) for the next prediction. Returns flag transitions."""
        c = self.config
        events: list[HealthEvent] = []
        if not (math.isfinite(measured_yaw_rate) and math.isfinite(inputs.yaw_rate)):
            self.reset()
            return events
        if self._prepare is not None:
            inputs = self._prepare(inputs)
        if self.prev_inputs is not None:
            dt = t - self.prev_t
            if dt <= 0.0 or dt > c.max_dt_s:
                self.reset()
            else:
                # each chain continues from its own predicted yaw rate (k-step prediction)
                self.chains.append([0.0, self.prev_inputs.yaw_rate])
                if self._predict_many is not None:
                    preds = self._predict_many(
                        self.prev_inputs, [ch[1] for ch in self.chains], self.prev_t, dt
                    )
                else:
                    preds = [
                        float(self.predictor(replace(self.prev_inputs, yaw_rate=ch[1]), self.prev_t, dt))
                        for ch in self.chains
                    ]
                for chain, pred in zip(self.chains, preds, strict=False):
                    chain[1] = pred
                    chain[0] += 1
                # chains advance together, so the oldest is the one that is complete
                while self.chains and self.chains[0][0] >= c.horizon_steps:
                    _, pred = self.chains.popleft()
                    self.last_prediction = pred
                    if math.isfinite(pred):
                        self._add_error(t, measured_yaw_rate - pred)
        while self.errors and self.errors[0][0] < t - c.window_s:
            _, old = self.errors.popleft()
            self._sum_error -= old
            self._sum_abs_error -= abs(old)
        if not self.errors:
            self._sum_error = self._sum_abs_error = 0.0
        self._update_surge(t, inputs)
        self.prev_t, self.prev_inputs = t, inputs
        return self._update_flag(t, self.e_si)

    def _add_error(self, t: float, error: float) -> None:
        self.errors.append((t, error))
        self._sum_error += error
        self._sum_abs_error += abs(error)

    def _update_surge(self, t: float, inputs: YawInputs) -> None:
        if self._surge_acceleration is None or not math.isfinite(inputs.u):
            return
        accel = self._surge_acceleration(inputs)
        if math.isfinite(accel):
            self.surge.append((t, inputs.u, accel))
            self._sum_accel += accel
        while self.surge and self.surge[0][0] < t - self.config.window_s:
            self._sum_accel -= self.surge.popleft()[2]
        if not self.surge:
            self._sum_accel = 0.0

    @property
    def surge_residual(self) -> float:
        """Measured minus modelled surge acceleration over the window, m/s^2: the speed's
        change over the window against the mean of the model's du/dt (NaN until the window
        is filled enough, or without a model)."""
        c = self.config
        if len(self.surge) < c.min_samples:
            return math.nan
        (t0, u0, _), (t1, u1, _) = self.surge[0], self.surge[-1]
        if t1 - t0 < c.min_fill * c.window_s - 1e-9:
            return math.nan
        modelled = self._sum_accel / len(self.surge)
        return (u1 - u0) / (t1 - t0) - modelled

    @property
    def driven(self) -> bool:
        """Whether a force the model does not know drives the boat (see the module docstring)."""
        return self.surge_residual > self.config.surge_gate_mps2

    def _update_flag(self, t: float, e_si: float) -> list[HealthEvent]:
        """Raise the flag after e_SI has been above the threshold for ``hold_s`` with the
        boat not :attr:`driven`; clear it below ``clear_ratio`` of the threshold."""
        c = self.config
        if not math.isfinite(e_si):
            return []
        above = e_si > c.threshold_rad_s and not self.driven
        if not above:
            self.above_since = math.nan
        elif not math.isfinite(self.above_since):
            self.above_since = t
        if not self.unstable and above and t - self.above_since >= c.hold_s - 1e-9:
            self.unstable, self.since = True, t
            text = f"e_SI {e_si:.3g} rad/s > {c.threshold_rad_s:.3g} for {t - self.above_since:.1f} s"
            return [HealthEvent(t, "stability", "stable", "unstable", text)]
        if self.unstable and e_si < c.clear_ratio * c.threshold_rad_s:
            self.unstable, self.since = False, math.nan
            return [HealthEvent(t, "stability", "unstable", "stable", f"e_SI {e_si:.3g} rad/s")]
        return []

    def _filled(self) -> bool:
        c = self.config
        return (
            len(self.errors) >= c.min_samples
            and self.errors[-1][0] - self.errors[0][0] >= c.min_fill * c.window_s - 1e-9
        )

    @property
    def bias(self) -> float:
        """Signed mean error (measured - predicted) over the window, rad/s (NaN if empty)."""
        return self._sum_error / len(self.errors) if self.errors else math.nan

    @property
    def mean_abs(self) -> float:
        """Eq. 28 as printed: mean |prediction - measurement| over the window, rad/s."""
        return self._sum_abs_error / len(self.errors) if self.errors else math.nan

    @property
    def e_si(self) -> float:
        """The configured statistic over the window, rad/s (NaN until filled enough)."""
        if not self._filled():
            return math.nan
        return abs(self.bias) if self.config.statistic == "bias" else self.mean_abs

    def status(self) -> StabilityStatus:
        """Snapshot."""
        e_si = self.e_si
        reason = (
            (f"yaw-rate residual e_SI {e_si:.3g} rad/s (threshold {self.config.threshold_rad_s:.3g})")
            if self.unstable
            else ""
        )
        return StabilityStatus(
            self.unstable,
            e_si,
            self.bias,
            len(self.errors),
            self.last_prediction,
            self.since,
            self.mean_abs,
            reason=reason,
            surge_residual=self.surge_residual,
            driven=self.driven,
        )
