"""Steering limit cycle: the controller itself makes the boat weave (thesis ch. 4.2).

The stability residual (eq. 26-28, :mod:`stability`) asks whether the boat answers the
rudder as the model says. A controller limit cycle passes that test: the rudder does
exactly what it is told, it is told the wrong thing. The old heading PID at kp 8 with the
rudder free (no travel budget, as the thesis ran it) slams the rudder from end stop to end
stop every ~3.5 s and the boat yaws +-0.5 rad/s, while e_SI stays at 0.010 rad/s (see the
table in :mod:`stability`). Within the sailor's default rudder travel budget
(``shaping.travel_budget_*``, 270 deg/min) the same gains give a slower weave: the rudder
swings to +-0.30-0.51 rad, the heading +-50-65 deg (integrated yaw rate), the yaw rate
+-0.33-0.46 rad/s, with a period of 16-20 s (half-periods 8-12.5 s, ~13 s periods in the
first minute after the gain switch; 240 s runs, seeds 7, 1, 2). This detector looks at the
loop instead of the model, and covers both.

Inputs, per IMU sample: the commanded rudder angle (mean of both rudders, rad) and the
measured yaw rate (rad/s). Over a sliding window of ``window_s`` it flags a sustained
oscillation when all of these hold:

1. repeated large rudder reversals: at least ``min_half_cycles`` half-cycles of the
   command (about zero, Schmitt trigger of +-``rudder_band_rad``), each shorter than
   ``max_half_period_s`` and reaching ``rudder_amplitude_rad``;
2. the yaw rate oscillates too: as many large half-cycles (``yaw_amplitude_rad_s``, about
   its slow mean over ``detrend_s``),
3. at the same period (mean half-periods within ``period_ratio_max`` of each other);
4. the rudder feeds the oscillation instead of damping it: the correlation of rudder
   command and yaw rate over the window is at least ``min_correlation``.

The window (75 s) holds six half-cycles of the slowest, budget-limited cycle (20 s
period plus margin), ``max_half_period_s`` (15 s) its longest half-cycle, and
``rudder_amplitude_rad`` (0.2 rad) is below its smallest swing (0.22 rad in the first
minute). The period and the regularity (3, 5) are taken from the latest
``min_half_cycles`` large half-cycles, not the whole window: a long window would
otherwise keep the onset (the rudder kicked at the gain switch, 1-2 s half-cycles, the
period still growing) for a minute and hold the flag back (seed 7, 60 s window: 61 s instead of 36 s).

Why 4 and 5: the period is no discriminator. The free kp 8 cycle is slew-limited (40
deg/s over +-30 deg plus a dwell at the stops) to ~3.5 s, the default mission's wave
period, and a stable controller in waves also reverses the rudder to the stops (the
controller without the travel budget: up to 14 large half-cycles in 20 s in the 0.6 m
sea). The difference is the energy flow. The yaw power the rudder delivers is ~ u r
(positive rudder turns to starboard, positive yaw rate is to starboard): a controller
holding its course against the wave yaw moment puts the rudder against the yaw rate
(negative correlation), while a self-sustained oscillation must be fed by the rudder
against the hull's yaw damping (u r > 0 on average). Both signals are high-passed (first
order, ``highpass_s``) before the correlation so that a turn (rudder and yaw rate to the
same side for ~10 s) does not count as feeding. What is left in 1 m waves is a controller
that cannot complete a bear-away: the rudder pumps between the stops for a minute with
the yaw rate following it (correlation up to +0.6), but kicked by the waves at irregular
intervals. A limit cycle is a periodic orbit, so
5. the large yaw-rate half-periods are regular: std / mean <= ``max_period_cv``.

The heading error (setpoint - heading) is not an input: the monitor does not receive
the navigator's heading command. It would not have helped either: in the 1 m sea episode
above the heading error stays at 1-2 rad for a minute too. An oscillation that decays
(after a tack) fails 1-2 within a window.

The flag goes up when 1-5 hold and clears (hysteresis) when the window holds at most
``clear_half_cycles`` large rudder or yaw half-cycles or the correlation falls below
``clear_correlation``: after a cycle stops the flag holds for up to one window (75 s). A
gap (no fresh command or IMU sample for ``max_gap_s``) resets the window and clears the
flag: missing samples do not make an oscillation.

Measured (batch stack of avalon_tools, default mission: 0.6 m / 3.5 s waves, 1.5 kn
gusts, 0.4 kn current, laps, no traffic or faults; default settings, the sailor with its
travel budget unless said; the columns offline from the recorded rudder command and yaw
rate, the flag from the monitor). "corr" is the rudder-yaw correlation in the windows
where 1-3 hold (p5 / median / max), "cv" the period std/mean there:

==========================================  =====================  =============  ===========
run                                         corr                   cv             flag up
==========================================  =====================  =============  ===========
nominal, 2 x 1 h (seeds 7, 1)               (1-3 never hold)                      never
1.0 m waves, 3.5 s, 1800 s (seeds 7, 2)     (1-3 never hold)                      never
1.0 m waves, 5 s period, 1800 s (seed 1)    (1-3 never hold)                      never
old heading PID, kp 8, kd 0 (seeds 7, 1, 2) +0.54 / +0.81 / +0.87  <= 0.61 (p95)  33-53 s
same, no travel budget (seed 7)             +0.65 / +0.82 / +0.84  <= 0.11 (p95)  11.3 s
--- the controller without the travel budget, 20 s window, 0.3 rad, 10 s half-periods:
nominal, 2 x 1 h (seeds 7, 1)               -0.30 / -0.14 / +0.02                 never
1.0 m waves, 3.5 s, 1800 s (bear-away fails  -0.71 / -0.56 / +0.60  >= 0.61 (p5)   never
at 1715 s; seed 7)
old heading PID, default gains, 2 x 1200 s  (1-3 never hold)                      never
old heading PID, kp 8, kd 0 (limit cycle)   +0.48 / +0.67 / +0.86  <= 0.39 (p95)  11.1-12.5 s
==========================================  =====================  =============  ===========

The kp 8 delay is from switching the gains at 120 s (``bench/health_bench.py``
``health.limit_cycle_delay_s``): six half-cycles (three periods) plus the first,
unrecorded, one, and the correlation over the window turning positive: 3 x 3.7 s without
the budget, 3 x 11-18 s with it. Without the travel budget, the regularity test (5)
stopped the 1 m sea run of 1800 s from raising the flag once at 1740 s, and the high-pass
the nominal seed 7 run twice at mark roundings (correlation +0.20 ... +0.33). With the
budget the stable controller's rudder no longer reverses to +-0.2 rad six times within
15 s half-periods in these seas (nor to +-0.1 rad: 1-3 never hold in the five runs above
with ``rudder_amplitude_rad`` 0.1 either; at most 4 large rudder half-cycles in a window,
1 m waves), so 1-3 already keep it quiet there; 4 and 5 stay for steeper seas and hard
manoeuvres.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from .common import HealthError, HealthEvent, require_positive


@dataclass(frozen=True)
class LimitCycleConfig:
    """Limit-cycle detector settings (see the module docstring); angles rad, rates rad/s,
    times s. ``enabled`` False keeps the detector silent."""

    enabled: bool = True
    window_s: float = 75.0
    rudder_amplitude_rad: float = 0.2
    yaw_amplitude_rad_s: float = 0.15
    min_half_cycles: int = 6
    clear_half_cycles: int = 2
    max_half_period_s: float = 15.0
    period_ratio_max: float = 1.5
    max_period_cv: float = 0.5
    min_correlation: float = 0.3
    clear_correlation: float = 0.1
    rudder_band_rad: float = 0.05
    yaw_band_rad_s: float = 0.03
    detrend_s: float = 20.0
    highpass_s: float = 3.0
    max_gap_s: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "window_s",
            "rudder_amplitude_rad",
            "yaw_amplitude_rad_s",
            "max_half_period_s",
            "rudder_band_rad",
            "yaw_band_rad_s",
            "detrend_s",
            "highpass_s",
            "max_gap_s",
        ):
            require_positive(name, getattr(self, name))
        for name in ("min_half_cycles", "clear_half_cycles"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 0:
                raise HealthError(f"{name} must be an integer >= 0, got {v!r}")
        if self.min_half_cycles < 2:
            raise HealthError(f"min_half_cycles must be >= 2, got {self.min_half_cycles!r}")
        if self.clear_half_cycles >= self.min_half_cycles:
            raise HealthError(
                f"clear_half_cycles ({self.clear_half_cycles}) must be below "
                f"min_half_cycles ({self.min_half_cycles})"
            )
        require_positive("max_period_cv", self.max_period_cv)
        if not self.period_ratio_max >= 1.0:
            raise HealthError(f"period_ratio_max must be >= 1, got {self.period_ratio_max!r}")
        for name in ("min_correlation", "clear_correlation"):
            v = getattr(self, name)
            if not -1.0 <= v <= 1.0:
                raise HealthError(f"{name} must be in [-1, 1], got {v!r}")
        if self.clear_correlation > self.min_correlation:
            raise HealthError(
                f"clear_correlation ({self.clear_correlation}) must not exceed "
                f"min_correlation ({self.min_correlation})"
            )
        if self.rudder_band_rad >= self.rudder_amplitude_rad:
            raise HealthError("rudder_band_rad must be below rudder_amplitude_rad")
        if self.yaw_band_rad_s >= self.yaw_amplitude_rad_s:
            raise HealthError("yaw_band_rad_s must be below yaw_amplitude_rad_s")


class HalfCycleCounter:
    """Half-cycles of one signal about its slow mean (EWMA over ``detrend_s`` s; None:
    about zero).

    A Schmitt trigger of +-``band`` on the detrended signal: each switch of side ends a
    half-cycle, recorded as (t_end s, duration s, peak |detrended| on that side). The
    first switch after a reset has no known start and is not recorded.
    """

    def __init__(self, band: float, detrend_s: float | None) -> None:
        self.band = band
        self.detrend_s = detrend_s
        self.halves: deque[tuple[float, float, float]] = deque()
        self.reset()

    def reset(self) -> None:
        """Forget the mean, the side and the half-cycles."""
        self.mean = math.nan
        self.side = 0
        self.t_switch = math.nan
        self.peak = 0.0
        self.t_prev = math.nan
        self.halves.clear()

    def update(self, t: float, x: float) -> None:
        """One sample ``x`` at ``t`` s (finite; the caller handles gaps)."""
        if self.detrend_s is None:
            self.mean = 0.0
        elif not math.isfinite(self.mean):
            self.mean = x
        else:
            a = 1.0 - math.exp(-max(t - self.t_prev, 0.0) / self.detrend_s)
            self.mean += a * (x - self.mean)
        self.t_prev = t
        d = x - self.mean
        if self.side != 0 and d * self.side > 0.0:
            self.peak = max(self.peak, abs(d))
        side = 1 if d > self.band else -1 if d < -self.band else self.side
        if side != self.side:
            if self.side != 0 and math.isfinite(self.t_switch):
                self.halves.append((t, t - self.t_switch, self.peak))
            self.side, self.t_switch, self.peak = side, t, abs(d)

    def prune(self, t_min: float) -> None:
        """Drop half-cycles that ended before ``t_min`` s."""
        while self.halves and self.halves[0][0] < t_min:
            self.halves.popleft()

    def large(self, amplitude: float, max_duration_s: float) -> list[tuple[float, float, float]]:
        """The recorded half-cycles reaching ``amplitude`` within ``max_duration_s``."""
        return [h for h in self.halves if h[2] >= amplitude and h[1] <= max_duration_s]


@dataclass(frozen=True)
class LimitCycleStatus:
    """``active`` flag; ``since`` s when it went up (NaN when down); in the window: large
    ``rudder_half_cycles`` and ``yaw_half_cycles``, their median peaks
    ``rudder_amplitude_rad`` / ``yaw_amplitude_rad_s`` (about the slow mean), the rudder
    oscillation ``period_s`` (2 x mean large half-period), the rudder-yaw rate
    ``correlation`` (NaN until defined); ``reason`` one line when active; ``period_cv``
    std / mean of the large yaw-rate half-periods."""

    active: bool
    since: float
    rudder_half_cycles: int
    yaw_half_cycles: int
    rudder_amplitude_rad: float
    yaw_amplitude_rad_s: float
    period_s: float
    correlation: float
    reason: str = ""
    period_cv: float = math.nan


def _median(values: list[float]) -> float:
    if not values:
        return math.nan
    s = sorted(values)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def _mean_cv(values: list[float]) -> tuple[float, float]:
    """Mean and std / mean (NaN, NaN when empty)."""
    if not values:
        return math.nan, math.nan
    m = sum(values) / len(values)
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / len(values)) / m


class LimitCycleDetector:
    """See the module docstring: ``update(t, rudder_cmd, yaw_rate)`` per IMU sample."""

    def __init__(self, config: LimitCycleConfig | None = None) -> None:
        self.config = c = config or LimitCycleConfig()
        self.rudder = HalfCycleCounter(c.rudder_band_rad, None)
        self.yaw = HalfCycleCounter(c.yaw_band_rad_s, c.detrend_s)
        # t, high-passed rudder command and yaw rate (the oscillation without the turns)
        self.samples: deque[tuple[float, float, float]] = deque()
        self.prev_t = math.nan
        self._hp_mean = (math.nan, math.nan)  # slow means of rudder, yaw rate
        self.active = False
        self.since = math.nan
        self.reason = ""
        self._last = LimitCycleStatus(False, math.nan, 0, 0, math.nan, math.nan, math.nan, math.nan)

    def reset(self) -> None:
        """Drop the window (a gap, an IMU fault, no command). The flag clears at the
        next evaluation (an empty window shows no oscillation)."""
        self.rudder.reset()
        self.yaw.reset()
        self.samples.clear()
        self.prev_t = math.nan
        self._hp_mean = (math.nan, math.nan)

    def correlation(self) -> float:
        """Pearson correlation of rudder command and yaw rate over the window (NaN when
        either is constant or fewer than 3 samples)."""
        n = len(self.samples)
        if n < 3:
            return math.nan
        mu = sum(s[1] for s in self.samples) / n
        mr = sum(s[2] for s in self.samples) / n
        suu = srr = sur = 0.0
        for _, u, r in self.samples:
            du, dr = u - mu, r - mr
            suu += du * du
            srr += dr * dr
            sur += du * dr
        if suu <= 0.0 or srr <= 0.0:
            return math.nan
        return sur / math.sqrt(suu * srr)

    def update(self, t: float, rudder_cmd: float, yaw_rate: float) -> list[HealthEvent]:
        """One IMU sample at ``t`` s: commanded rudder (rad, + = bow to starboard) and
        measured yaw rate (rad/s, + = to starboard). Non-finite input resets the window.
        Returns flag transitions."""
        c = self.config
        if not c.enabled:
            return []
        if not (math.isfinite(rudder_cmd) and math.isfinite(yaw_rate)):
            self.reset()
            return self._evaluate(t)
        if math.isfinite(self.prev_t) and not 0.0 < t - self.prev_t <= c.max_gap_s:
            self.reset()
        mu, mr = self._hp_mean
        if math.isfinite(mu):
            a = 1.0 - math.exp(-(t - self.prev_t) / c.highpass_s)
            mu, mr = mu + a * (rudder_cmd - mu), mr + a * (yaw_rate - mr)
        else:
            mu, mr = rudder_cmd, yaw_rate
        self._hp_mean = (mu, mr)
        self.prev_t = t
        self.rudder.update(t, rudder_cmd)
        self.yaw.update(t, yaw_rate)
        self.samples.append((t, rudder_cmd - mu, yaw_rate - mr))
        return self._evaluate(t)

    def _evaluate(self, t: float) -> list[HealthEvent]:
        c = self.config
        t_min = t - c.window_s
        while self.samples and self.samples[0][0] < t_min:
            self.samples.popleft()
        self.rudder.prune(t_min)
        self.yaw.prune(t_min)
        big_u = self.rudder.large(c.rudder_amplitude_rad, c.max_half_period_s)
        big_r = self.yaw.large(c.yaw_amplitude_rad_s, c.max_half_period_s)
        nu, nr = len(big_u), len(big_r)
        # period and regularity from the latest min_half_cycles swings: the onset (a kick,
        # a period still growing) must not spoil a long window that holds a slow cycle
        half_u, _ = _mean_cv([h[1] for h in big_u[-c.min_half_cycles :]])
        half_r, cv_r = _mean_cv([h[1] for h in big_r[-c.min_half_cycles :]])
        # the correlation costs a pass over the window: only when it can matter
        counts_set = nu >= c.min_half_cycles and nr >= c.min_half_cycles
        corr = self.correlation() if (counts_set or self.active) else math.nan
        events: list[HealthEvent] = []
        if not self.active:
            ratio = max(half_u, half_r) / min(half_u, half_r) if counts_set else math.inf
            if (
                counts_set
                and ratio <= c.period_ratio_max
                and cv_r <= c.max_period_cv
                and corr >= c.min_correlation
            ):
                self.active, self.since = True, t
                self.reason = (
                    f"steering limit cycle: {nu} rudder swings of "
                    f"{_median([h[2] for h in big_u]):.2f} rad, yaw rate "
                    f"+-{_median([h[2] for h in big_r]):.2f} rad/s, period "
                    f"{2.0 * half_u:.1f} s, rudder-yaw correlation {corr:+.2f}"
                )
                events.append(HealthEvent(t, "limit_cycle", "stable", "limit_cycle", self.reason))
        elif nu <= c.clear_half_cycles or nr <= c.clear_half_cycles or not corr >= c.clear_correlation:
            self.active, self.since, self.reason = False, math.nan, ""
            events.append(
                HealthEvent(
                    t,
                    "limit_cycle",
                    "limit_cycle",
                    "stable",
                    f"{nu} rudder / {nr} yaw swings, correlation {corr:+.2f}",
                )
            )
        self._last = LimitCycleStatus(
            self.active,
            self.since,
            nu,
            nr,
            _median([h[2] for h in big_u]),
            _median([h[2] for h in big_r]),
            2.0 * half_u,
            corr,
            self.reason,
            cv_r,
        )
        return events

    def status(self) -> LimitCycleStatus:
        """Snapshot as of the last update."""
        return self._last
