"""System stability residual (thesis eq. 26-28).

At step k the monitor knows the state (measured yaw rate r_k included) and the rudder
command u_k. Eq. 26 predicts r_{k+1} = N/I_z dt + r_k with the shared boat model
(``avalon_common.core.model.predict_yaw_rate``); at step k+1 the IMU measures r_{k+1}
(eq. 27) and eq. 28 averages |prediction - measurement| over a window:

    e_SI = 1/n sum |r^_{k+1} - r_{k+1}|

Above ``threshold_rad_s`` the stability flag goes up; it clears below
``clear_ratio * threshold_rad_s``. ``horizon_steps`` > 1 chains the prediction over that
many steps feeding back its own yaw rate (the other inputs come from each step's
measurements), which makes a persistent moment error (a blocked rudder) stand out
against noise; 1 is eq. 26 exactly (default 10, see :class:`StabilityConfig`).

The predictor is injected: any ``YawPredictor`` callable ``(inputs, t, dt) -> r_{k+1}``;
:func:`model_yaw_predictor` adapts the shared model to it.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .common import HealthError, HealthEvent, require_positive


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


def model_yaw_predictor(params: Any = None) -> YawPredictor:
    """Adapt ``avalon_common.core.model.predict_yaw_rate`` (eq. 26) to :data:`YawPredictor`.

    ``params`` a ``BoatParams`` (default: the model's defaults). Imports the model lazily
    so the rest of the health core works without it.
    """
    from avalon_common.core import model as m  # noqa: PLC0415 - optional dependency

    p = params if params is not None else m.BoatParams()

    def predict(x: YawInputs, t: float, dt: float) -> float:
        state = m.BoatState(x=0.0, y=0.0, heading=x.heading, u=x.u, v=x.v,
                            yaw_rate=x.yaw_rate, heel=x.heel)
        env = m.Environment(true_wind_speed=x.true_wind_speed, true_wind_dir=x.true_wind_dir,
                            current_speed=x.current_speed, current_dir=x.current_dir)
        act = m.Actuators(rudder_left=x.rudder_left, rudder_right=x.rudder_right, sail=x.sail)
        return float(m.predict_yaw_rate(p, state, env, act, t, dt))

    return predict


def true_wind_from_apparent(heading: float, sog: float, cog: float, awa: float,
                            aws: float) -> tuple[float, float]:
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
    direction = math.atan2(-air_e, -air_n) % (2.0 * math.pi)
    return speed, direction


def yaw_inputs_from_measurements(heading: float, yaw_rate: float, sog: float, cog: float,
                                 awa: float, aws: float, rudder_left: float,
                                 rudder_right: float, sail: float,
                                 heel: float = 0.0) -> YawInputs:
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
    return YawInputs(heading=heading, u=u, v=v, yaw_rate=yaw_rate, true_wind_speed=tws,
                     true_wind_dir=twd, rudder_left=rudder_left, rudder_right=rudder_right,
                     sail=sail, heel=heel if math.isfinite(heel) else 0.0)


@dataclass(frozen=True)
class StabilityConfig:
    """e_SI window (s), threshold (rad/s), hysteresis ratio, minimum sample count, the
    largest step (s) still predicted across, and the prediction horizon in steps."""

    window_s: float = 5.0
    threshold_rad_s: float = 0.05
    clear_ratio: float = 0.6
    min_samples: int = 10
    max_dt_s: float = 1.0
    # Eq. 26 chained over this many IMU steps (1 = the thesis's one-step prediction). One
    # step at 10 Hz moves N/I_z dt so little that a +10 deg blocked rudder stays within
    # the noise (e_SI 0.007 -> 0.022 rad/s with the shared model); 10 steps (1 s) lift it
    # to ~0.1 rad/s while the nominal stays ~0.005 rad/s.
    horizon_steps: int = 10

    def __post_init__(self) -> None:
        require_positive("window_s", self.window_s)
        require_positive("threshold_rad_s", self.threshold_rad_s)
        require_positive("max_dt_s", self.max_dt_s)
        if not 0.0 < self.clear_ratio <= 1.0:
            raise HealthError(f"clear_ratio must be in (0, 1], got {self.clear_ratio!r}")
        for name in ("min_samples", "horizon_steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise HealthError(f"{name} must be an integer >= 1, got {v!r}")


@dataclass(frozen=True)
class StabilityStatus:
    """``unstable`` flag; ``e_si`` rad/s (eq. 28, NaN until enough samples); ``bias`` the
    signed mean error (measured - predicted) rad/s; ``n`` samples in the window;
    ``last_prediction`` rad/s; ``since`` s when the flag went up (NaN when down)."""

    unstable: bool
    e_si: float
    bias: float
    n: int
    last_prediction: float
    since: float


class StabilityMonitor:
    """Eq. 26-28 over a sliding window, with an injected yaw-rate predictor."""

    def __init__(self, predictor: YawPredictor, config: StabilityConfig | None = None) -> None:
        self.predictor = predictor
        self.config = config or StabilityConfig()
        self.prev_t = math.nan
        self.prev_inputs: YawInputs | None = None
        # open chained predictions: [steps done, predicted yaw rate]
        self.chains: deque[list[float]] = deque()
        self.errors: deque[tuple[float, float]] = deque()
        self.unstable = False
        self.since = math.nan
        self.last_prediction = math.nan

    def reset(self) -> None:
        """Drop the window (after a gap or a sensor fault)."""
        self.prev_t = math.nan
        self.prev_inputs = None
        self.chains.clear()
        self.errors.clear()

    def update(self, t: float, inputs: YawInputs, measured_yaw_rate: float) -> list[HealthEvent]:
        """Step k+1 at ``t`` s: compare the prediction made at step k with the IMU's
        ``measured_yaw_rate`` (rad/s), then store ``inputs`` (whose yaw_rate should be the
        same measurement) for the next prediction. Returns flag transitions."""
        c = self.config
        events: list[HealthEvent] = []
        if not (math.isfinite(measured_yaw_rate) and math.isfinite(inputs.yaw_rate)):
            self.reset()
            return events
        if self.prev_inputs is not None:
            dt = t - self.prev_t
            if dt <= 0.0 or dt > c.max_dt_s:
                self.reset()
            else:
                # each chain continues from its own predicted yaw rate (k-step prediction)
                self.chains.append([0.0, self.prev_inputs.yaw_rate])
                for chain in self.chains:
                    x = (self.prev_inputs if chain[0] == 0
                         else replace(self.prev_inputs, yaw_rate=chain[1]))
                    chain[1] = float(self.predictor(x, self.prev_t, dt))
                    chain[0] += 1
                # chains advance together, so the oldest is the one that is complete
                while self.chains and self.chains[0][0] >= c.horizon_steps:
                    _, pred = self.chains.popleft()
                    self.last_prediction = pred
                    if math.isfinite(pred):
                        self.errors.append((t, measured_yaw_rate - pred))
        while self.errors and self.errors[0][0] < t - c.window_s:
            self.errors.popleft()
        self.prev_t, self.prev_inputs = t, inputs
        e_si = self.e_si
        if math.isfinite(e_si):
            if not self.unstable and e_si > c.threshold_rad_s:
                self.unstable, self.since = True, t
                events.append(HealthEvent(t, "stability", "stable", "unstable",
                                          f"e_SI {e_si:.3g} rad/s > {c.threshold_rad_s:.3g}"))
            elif self.unstable and e_si < c.clear_ratio * c.threshold_rad_s:
                self.unstable, self.since = False, math.nan
                events.append(HealthEvent(t, "stability", "unstable", "stable",
                                          f"e_SI {e_si:.3g} rad/s"))
        return events

    @property
    def e_si(self) -> float:
        """Eq. 28: mean |prediction - measurement| over the window, rad/s (NaN if too few)."""
        if len(self.errors) < self.config.min_samples:
            return math.nan
        return float(np.mean(np.abs([e for _, e in self.errors])))

    def status(self) -> StabilityStatus:
        """Snapshot."""
        bias = float(np.mean([e for _, e in self.errors])) if self.errors else math.nan
        return StabilityStatus(self.unstable, self.e_si, bias, len(self.errors),
                               self.last_prediction, self.since)
