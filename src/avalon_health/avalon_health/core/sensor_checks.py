"""Sensor-signal residuals of thesis 4.4 and the weighted residual R_s of eq. 40.

Each sensor stream (GPS position, IMU heading/yaw rate, apparent wind) gets independent
residuals, one per failure type, each latched with hysteresis (:class:`~.common.Latch`):

* **zero** - every field is exactly 0.0 (a dead link filling in zeros); detected on the
  sample. The caller may declare all-zero plausible (a becalmed vane reading 0 deg).
* **jump** - the step from the last trusted sample leaves the reachable region (fig. 28):
  maximum rate x dt + noise margin; detected on the sample that jumps. The reference is
  the last *trusted* sample, so a single wild point is rejected and, after a persistent
  offset, the region grows with the elapsed time until the new values become reachable.
* **freeze** - the samples stay inside a small circle around the first sample of the run
  (fig. 29) for at least ``freeze_window_s`` and ``freeze_min_samples`` samples while the
  other evidence says the value should have changed by at least
  ``freeze_min_expected_change`` (a moored or becalmed boat supplies no such evidence, so
  it is never a freeze), or - for sensors that always show noise (``identical_is_fault``)
  - the samples are bitwise identical.
* **stale** - no message for ``stale_periods`` expected periods; the period is given or
  learnt as the median of recent intervals. A sensor never heard is stale after
  ``startup_grace_s``.
* **invalid** - messages arrive but carry NaN for longer than ``invalid_window_s``.
* **drift** (IMU) - a random walk that passes the jump check step by step: over a window
  the heading change no longer matches the integrated yaw rate.

The per-sensor residual of eq. 40, ``R_s = sum_i m_i (c_i - c^_i)``, is evaluated with the
latched indicators of the individual residuals (each already the normalised comparison of
a measurement with its prediction): ``R_s = sum_i m_i f_i``, f_i in {0, 1}. The sensor is
ERROR when R_s >= ``error_threshold``, WARN when R_s >= ``warn_threshold``, STALE when the
stale residual is set. With the default weights (all 1) any one fault is an ERROR; lowering
a weight below the error threshold makes that kind count only in combination.

Values: GPS ``(lat_deg, lon_deg[, horizontal_std_m])`` WGS84; IMU ``(heading_rad,
yaw_rate_rad_s)`` compass heading [0, 2pi), yaw rate + = to starboard; wind
``(angle_rad, speed_mps)`` apparent wind, angle it comes FROM relative to the bow (-pi, pi].
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields

from avalon_common.core.angles import signed_diff, wrap_pi
from avalon_common.core.geodesy import WGS84

from .common import (
    CheckResult,
    FaultKind,
    HealthError,
    HealthEvent,
    Latch,
    Level,
    require_non_negative,
    require_positive,
)

Value = tuple[float, ...]
JumpRatio = Callable[[Value, Value, float], float]
"""(trusted previous value, new value, dt s) -> step / allowed step (> 1 = jump)."""
Distance = Callable[[Value, Value], float]
"""(anchor value, value) -> distance in the sensor's freeze units."""
ValueAngle = Callable[[Value], float]
"""value -> the angle (rad) an angle evidence is compared with, e.g. the IMU heading."""

EARTH_RADIUS_M = WGS84.mean_radius_m  # the mean sphere: plenty for step-size thresholds


# --------------------------------------------------------------------------- configs


@dataclass(frozen=True)
class CheckWeights:
    """Weights m_i of eq. 40 per residual kind (dimensionless, >= 0)."""

    zero: float = 1.0
    jump: float = 1.0
    freeze: float = 1.0
    stale: float = 1.0
    invalid: float = 1.0
    drift: float = 1.0

    def of(self, kind: FaultKind) -> float:
        """Weight of ``kind``."""
        return float(getattr(self, kind.value))


@dataclass(frozen=True)
class SensorCheckConfig:
    """Thresholds common to every sensor stream (units of the sensor where noted).

    freeze_radius / freeze_min_expected_change are in the sensor's freeze units
    (GPS: m; IMU: rad of heading; wind: m/s of the apparent-wind vector).
    """

    expected_period_s: float | None = None  # None: learn from the stream
    fallback_period_s: float = 1.0  # used until enough intervals are learnt
    stale_periods: float = 2.5
    startup_grace_s: float = 5.0
    period_learn_n: int = 15
    jump_baseline_s: float = 2.0  # older trusted samples also checked (random walk)
    freeze_window_s: float = 2.0
    freeze_min_samples: int = 3
    freeze_radius: float = 0.5
    freeze_min_expected_change: float = 3.0
    freeze_angle_evidence_weight: float = 1.0  # weight of an angle evidence's change (see FreezeCheck)
    identical_is_fault: bool = False
    invalid_window_s: float = 5.0
    clear_samples: int = 3
    clear_s: float = 1.0
    weights: CheckWeights = field(default_factory=CheckWeights)
    warn_threshold: float = 0.5
    error_threshold: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("weights", "identical_is_fault"):
                continue
            if f.name == "expected_period_s":
                if v is not None:
                    require_positive(f.name, v)
                continue
            if f.name in ("freeze_min_samples", "clear_samples", "period_learn_n"):
                if not isinstance(v, int) or v < 1:
                    raise HealthError(f"{f.name} must be an integer >= 1, got {v!r}")
                continue
            if f.name in (
                "clear_s",
                "freeze_min_expected_change",
                "freeze_radius",
                "drift_rel",
                "freeze_angle_evidence_weight",
                "jump_baseline_s",
                "drift_bias_rad_s",
                "time_margin_s",
                "jump_margin_m",
                "jump_margin_frac",
                "fluctuation_rate_mps2",
                "calm_speed_mps",
            ):
                require_non_negative(f.name, v)
                continue
            require_positive(f.name, v)
        for f in fields(self.weights):
            require_non_negative(f"weights.{f.name}", getattr(self.weights, f.name))
        if self.warn_threshold > self.error_threshold:
            raise HealthError("warn_threshold must not exceed error_threshold")


@dataclass(frozen=True)
class GpsCheckConfig(SensorCheckConfig):
    """GPS position: reachable radius = max_speed_mps*(dt + time_margin_s) + jump_margin_m
    + jump_sigma_k * sqrt(std_a^2 + std_b^2), std the receiver-reported 1-sigma per fix
    or ``assumed_std_m`` when the fix carries none (set it from the receiver's spec)."""

    max_speed_mps: float = 5.0  # AVALON tops ~3 m/s; + current and surfing
    time_margin_s: float = 0.2  # fix timing jitter
    jump_margin_m: float = 3.0
    jump_sigma_k: float = 5.0
    assumed_std_m: float = 2.0
    freeze_radius: float = 0.5  # below the 1.85 m quantum of 3-decimal NMEA minutes
    freeze_min_expected_change: float = 3.0  # m the boat should have moved
    invalid_window_s: float = 5.0


@dataclass(frozen=True)
class ImuCheckConfig(SensorCheckConfig):
    """IMU heading/yaw rate: heading step <= max_yaw_rate*dt + heading_margin; yaw-rate step
    <= max_yaw_accel*dt + rate_margin."""

    max_yaw_rate_rad_s: float = 1.0
    heading_margin_rad: float = 0.1
    max_yaw_accel_rad_s2: float = 3.0
    rate_margin_rad_s: float = 0.15
    fallback_period_s: float = 0.1
    freeze_radius: float = 0.02  # rad of heading
    freeze_min_expected_change: float = 0.1  # rad the heading should have turned
    # COG turns count at 40 %: on a straight course leeway and current make the COG wander
    # by several degrees as the speed changes (an hour of gusty sailing showed 6 deg).
    freeze_angle_evidence_weight: float = 0.4
    freeze_min_samples: int = 5
    identical_is_fault: bool = True  # a gyro always shows noise
    invalid_window_s: float = 1.0
    # drift: |heading change - integral of yaw rate| over drift_window_s must stay below
    # drift_margin_rad + drift_rel * |integral| (heel makes body yaw rate differ from the
    # heading rate by a few %) + drift_bias_rad_s * window (gyro bias)
    drift_window_s: float = 2.0
    drift_margin_rad: float = 0.06
    drift_rel: float = 0.1
    drift_bias_rad_s: float = 0.01


@dataclass(frozen=True)
class WindCheckConfig(SensorCheckConfig):
    """Apparent wind as a vector: step <= 2 W sin(min(max_yaw_rate*dt, pi)/2) (the boat
    turning rotates it) + max_gust_accel*dt + jump_margin_mps + jump_margin_frac*W."""

    max_yaw_rate_rad_s: float = 1.0
    max_gust_accel_mps2: float = 1.5
    jump_margin_mps: float = 1.5
    jump_margin_frac: float = 0.3  # vane/cup noise grows with wind speed
    fallback_period_s: float = 0.25
    freeze_radius: float = 0.05  # m/s of the vector: bitwise-identical-ish
    freeze_min_expected_change: float = 0.5
    identical_is_fault: bool = False  # anemometers read steady zeros in a calm
    invalid_window_s: float = 5.0
    calm_speed_mps: float = 1.0  # below this the boat is becalmed: no wind evidence
    # Expected vector change while moving, m/s per s: a slow backstop only. Real masthead
    # units damp and quantise (0.2 kn, 1 deg): signalk-plaka.log holds identical apparent
    # wind for up to 24 s at 6 kn, so 0.01 needs ~50 s of identical readings.
    fluctuation_rate_mps2: float = 0.01


# --------------------------------------------------------------------- geometry


def gps_step_m(a: Value, b: Value) -> float:
    """Horizontal distance in metres between two (lat_deg, lon_deg, ...) values
    (equirectangular; fine for the short steps between fixes)."""
    lat_a, lat_b = math.radians(a[0]), math.radians(b[0])
    dlon = wrap_pi(math.radians(b[1] - a[1]))
    dn = (lat_b - lat_a) * EARTH_RADIUS_M
    de = dlon * EARTH_RADIUS_M * math.cos(0.5 * (lat_a + lat_b))
    return math.hypot(dn, de)


def gps_jump_ratio(cfg: GpsCheckConfig) -> JumpRatio:
    """Jump residual for GPS positions: step (m) / reachable radius (m)."""

    def std(v: Value) -> float:
        s = v[2] if len(v) > 2 else math.nan
        return s if math.isfinite(s) and s > 0 else cfg.assumed_std_m

    def ratio(prev: Value, cur: Value, dt: float) -> float:
        bound = (
            cfg.max_speed_mps * (dt + cfg.time_margin_s)
            + cfg.jump_margin_m
            + cfg.jump_sigma_k * math.hypot(std(prev), std(cur))
        )
        return gps_step_m(prev, cur) / bound

    return ratio


def imu_jump_ratio(cfg: ImuCheckConfig) -> JumpRatio:
    """Jump residual for IMU samples: the larger of the heading and yaw-rate step ratios."""

    def ratio(prev: Value, cur: Value, dt: float) -> float:
        dh = abs(signed_diff(cur[0], prev[0]))
        dr = abs(cur[1] - prev[1])
        return max(
            dh / (cfg.max_yaw_rate_rad_s * dt + cfg.heading_margin_rad),
            dr / (cfg.max_yaw_accel_rad_s2 * dt + cfg.rate_margin_rad_s),
        )

    return ratio


def imu_heading(v: Value) -> float:
    """Heading of an IMU value, compass rad: what its course-over-ground evidence is compared with."""
    return v[0]


def imu_heading_distance(a: Value, b: Value) -> float:
    """|heading difference| in rad, the IMU's freeze distance."""
    return abs(signed_diff(b[0], a[0]))


def wind_vector(v: Value) -> tuple[float, float]:
    """Apparent-wind (angle, speed) as a body-frame vector (m/s) pointing where it comes from."""
    return v[1] * math.cos(v[0]), v[1] * math.sin(v[0])


def wind_distance(a: Value, b: Value) -> float:
    """Distance between two apparent-wind samples as vectors, m/s."""
    ax, ay = wind_vector(a)
    bx, by = wind_vector(b)
    return math.hypot(bx - ax, by - ay)


def wind_jump_ratio(cfg: WindCheckConfig) -> JumpRatio:
    """Jump residual for apparent wind: vector step / plausible change (m/s)."""

    def ratio(prev: Value, cur: Value, dt: float) -> float:
        w = max(abs(prev[1]), abs(cur[1]))
        turn = min(cfg.max_yaw_rate_rad_s * dt, math.pi)
        bound = (
            2.0 * w * math.sin(0.5 * turn)
            + cfg.max_gust_accel_mps2 * dt
            + cfg.jump_margin_mps
            + cfg.jump_margin_frac * w
        )
        return wind_distance(prev, cur) / bound

    return ratio


# ---------------------------------------------------------------------- single checks


class ZeroCheck:
    """Zero output: every field exactly 0.0. Detected on the sample."""

    kind = FaultKind.ZERO

    def __init__(self, clear_samples: int = 3, clear_s: float = 1.0) -> None:
        self.latch = Latch(clear_samples, clear_s)
        self.last_bad = False

    @staticmethod
    def is_zero(value: Value) -> bool:
        """True when every field is exactly zero (a real noisy sensor never does that)."""
        return all(x == 0.0 for x in value)

    def update(self, t: float, value: Value, plausible: bool = False) -> CheckResult:
        """Evaluate one sample at ``t`` s; ``plausible`` True when all-zero is a real
        state here (a becalmed anemometer whose vane happens to read 0)."""
        bad = self.is_zero(value) and not plausible
        self.last_bad = bad
        self.latch.update(t, bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state."""
        return CheckResult(
            self.kind, self.latch.active, self.latch.detected_at, 1.0 if self.last_bad else 0.0, self.last_bad
        )


class JumpCheck:
    """Jump / random walk (fig. 28): the step from a trusted sample exceeds the reachable
    region given by ``ratio_fn``. Detected on the sample that jumps.

    The new sample is checked against the last trusted sample and, for a random walk whose
    single steps stay small, against older trusted samples up to ``baseline_s`` back (lags
    1, 2, 4, 8, ... samples): the walk's displacement grows like sqrt(n) x step while the
    region grows like max speed x n x dt, so the longer baselines catch it within a few
    samples. The newest trusted sample is always kept, so after a persistent offset the
    region keeps growing with the elapsed time until the new values become reachable.
    """

    kind = FaultKind.JUMP

    def __init__(
        self, ratio_fn: JumpRatio, clear_samples: int = 3, clear_s: float = 1.0, baseline_s: float = 0.0
    ) -> None:
        self.ratio_fn = ratio_fn
        self.baseline_s = baseline_s
        self.latch = Latch(clear_samples, clear_s)
        self.refs: deque[tuple[float, Value]] = deque()
        self.last_ratio = math.nan
        self.last_bad = False

    @property
    def ref_value(self) -> Value | None:
        """The newest trusted sample's value (None before the first)."""
        return self.refs[-1][1] if self.refs else None

    @property
    def ref_t(self) -> float:
        """The newest trusted sample's time, s (NaN before the first)."""
        return self.refs[-1][0] if self.refs else math.nan

    def set_reference(self, t: float, value: Value, keep_older: bool = False) -> None:
        """Make ``value`` at ``t`` the newest trusted reference; unless ``keep_older``,
        forget the others (e.g. rewinding to the anchor of a freeze)."""
        if not keep_older:
            self.refs.clear()
        self.refs.append((t, value))
        while len(self.refs) > 1 and self.refs[0][0] < t - self.baseline_s:
            self.refs.popleft()

    def update(self, t: float, value: Value, trust: bool = True) -> CheckResult:
        """Evaluate one sample at ``t`` s; an accepted sample becomes the newest reference
        unless ``trust`` is False (e.g. inside a detected freeze)."""
        if not self.refs:
            self.last_ratio, self.last_bad = 0.0, False
            if trust:
                self.set_reference(t, value)
        else:
            n = len(self.refs)
            ratio = 0.0
            lag = 1
            while lag <= n:
                rt, rv = self.refs[n - lag]
                ratio = max(ratio, self.ratio_fn(rv, value, max(t - rt, 0.0)))
                lag *= 2
            self.last_ratio = ratio
            self.last_bad = ratio > 1.0
            if not self.last_bad and trust:
                self.set_reference(t, value, keep_older=True)
        self.latch.update(t, self.last_bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state."""
        return CheckResult(
            self.kind, self.latch.active, self.latch.detected_at, self.last_ratio, self.last_bad
        )


class FreezeCheck:
    """Signal freeze (fig. 29): samples inside a circle of ``radius`` around the run's
    first sample for >= ``window_s`` and >= ``min_samples`` samples, while the evidence
    says the value should have changed by >= ``min_expected_change``, or (if
    ``identical_is_fault``) the samples are bitwise identical.

    Evidence per sample: ``evidence_rate`` (freeze units per second, integrated with its
    sign over the run, the magnitude counts; e.g. speed through water for GPS, the
    reported yaw rate for the IMU heading) and/or ``evidence_angle`` (rad, e.g. GPS course
    over ground for the IMU heading; its largest change since the run start counts).

    With ``value_angle`` (the IMU heading of a value) an evidence angle counts only as far
    as it moves *away* from the run's value: the largest growth of |evidence - value angle|
    over its size at the run start. A course converging onto a steady heading is what a
    working compass shows after a turn - the smoothed course over ground lags the turn by
    its smoothing time and keeps turning onto the new heading for many seconds (counted as
    a turn, it raised a false IMU freeze right after the jibe of an avoidance manoeuvre),
    and leeway shrinks as the boat picks up speed. A frozen heading on a turning boat
    instead sees the course run away from it.
    """

    kind = FaultKind.FREEZE

    def __init__(
        self,
        distance_fn: Distance,
        radius: float,
        window_s: float,
        min_samples: int,
        min_expected_change: float,
        identical_is_fault: bool,
        clear_samples: int = 3,
        clear_s: float = 1.0,
        angle_evidence_weight: float = 1.0,
        value_angle: ValueAngle | None = None,
    ) -> None:
        self.value_angle = value_angle
        # An angle evidence (GPS COG for the heading) wanders on a straight course as leeway
        # and the current's share change with boat speed; it counts at this weight.
        self.angle_evidence_weight = angle_evidence_weight
        self.distance_fn = distance_fn
        self.radius = radius
        self.window_s = window_s
        self.min_samples = min_samples
        self.min_expected_change = min_expected_change
        self.identical_is_fault = identical_is_fault
        self.latch = Latch(clear_samples, clear_s)
        self.anchor_t = math.nan
        self.anchor_value: Value | None = None
        self.n = 0
        self.prev_t = math.nan
        self.integrated = 0.0
        self.angle0 = math.nan
        self.offset0 = math.nan  # |evidence angle - value angle| at the evidence's first sample
        self.angle_change = 0.0
        self.prev_value: Value | None = None
        self.ident_t0 = math.nan  # start of the current run of bitwise-repeated samples
        self.ident_n = 0
        self.last_bad = False
        self.last_residual = 0.0

    def _start_run(self, t: float, value: Value, evidence_angle: float) -> None:
        self.anchor_t, self.anchor_value = t, value
        self.n = 1
        self.integrated = 0.0
        self.angle_change = 0.0
        self._start_angle(evidence_angle)

    def _start_angle(self, evidence_angle: float) -> None:
        self.angle0 = evidence_angle
        if self.value_angle is not None and self.anchor_value is not None:
            self.offset0 = abs(signed_diff(evidence_angle, self.value_angle(self.anchor_value)))

    def _angle_turn(self, evidence_angle: float) -> float:
        """How far the evidence angle turned since the run start, rad (see the class doc)."""
        if self.value_angle is None or self.anchor_value is None:
            return abs(signed_diff(evidence_angle, self.angle0))
        return abs(signed_diff(evidence_angle, self.value_angle(self.anchor_value))) - self.offset0

    @property
    def expected_change(self) -> float:
        """Change the evidence says the value should have shown since the run start."""
        return abs(self.integrated) + self.angle_evidence_weight * self.angle_change

    def update(
        self, t: float, value: Value, evidence_rate: float = 0.0, evidence_angle: float = math.nan
    ) -> CheckResult:
        """Evaluate one sample at ``t`` s with the evidence valid at that time."""
        if self.anchor_value is None or self.distance_fn(self.anchor_value, value) > self.radius:
            self._start_run(t, value, evidence_angle)
        else:
            self.n += 1
            if math.isfinite(evidence_rate):
                # signed: noise on a rate evidence (e.g. a gyro) averages out
                self.integrated += evidence_rate * max(t - self.prev_t, 0.0)
            if math.isfinite(evidence_angle):
                if math.isfinite(self.angle0):
                    self.angle_change = max(self.angle_change, self._angle_turn(evidence_angle))
                else:
                    self._start_angle(evidence_angle)
        if self.prev_value is not None and tuple(value) == tuple(self.prev_value):
            self.ident_n += 1
        else:
            self.ident_t0, self.ident_n = t, 1
        self.prev_value = value
        self.prev_t = t
        duration = t - self.anchor_t
        evidence = (
            self.expected_change / self.min_expected_change if self.min_expected_change > 0 else math.inf
        )
        residual = min(duration / self.window_s, self.n / self.min_samples, evidence)
        if self.identical_is_fault and self.ident_n > 1:
            # bitwise repeats where a real sensor always shows noise need no evidence
            residual = max(
                residual, min((t - self.ident_t0) / self.window_s, self.ident_n / self.min_samples)
            )
        self.last_bad = residual >= 1.0
        self.last_residual = residual
        self.latch.update(t, self.last_bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state (``info`` has the run's duration and expected change)."""
        return CheckResult(
            self.kind,
            self.latch.active,
            self.latch.detected_at,
            self.last_residual,
            self.last_bad,
            {
                "freeze_run_s": (self.prev_t - self.anchor_t) if self.n else 0.0,
                "freeze_expected_change": self.expected_change,
            },
        )


class StaleCheck:
    """Stale: no message for ``stale_periods`` x the expected period (given, or learnt as
    the median of the last ``learn_n`` positive intervals). Evaluated on monitor ticks.
    Clears on the first tick after a message arrives."""

    kind = FaultKind.STALE

    def __init__(
        self,
        stale_periods: float = 2.5,
        expected_period_s: float | None = None,
        fallback_period_s: float = 1.0,
        startup_grace_s: float = 5.0,
        learn_n: int = 15,
    ) -> None:
        self.stale_periods = stale_periods
        self.expected_period_s = expected_period_s
        self.fallback_period_s = fallback_period_s
        self.startup_grace_s = startup_grace_s
        self.intervals: deque[float] = deque(maxlen=learn_n)
        self._period = math.nan  # cached median of the intervals
        self.last_msg_t = math.nan
        self.start_t = math.nan
        self.latch = Latch(clear_samples=1, clear_s=0.0)
        self.last_residual = 0.0
        self.last_bad = False

    def message(self, t: float) -> None:
        """Record a message arrival at ``t`` s."""
        if math.isfinite(self.last_msg_t) and t > self.last_msg_t:
            self.intervals.append(t - self.last_msg_t)
            self._period = math.nan
        self.last_msg_t = t

    @property
    def learnt(self) -> bool:
        """True when the period is configured or learnt from >= 3 intervals."""
        return self.expected_period_s is not None or len(self.intervals) >= 3

    @property
    def period_s(self) -> float:
        """Expected period, s: configured, else learnt (>= 3 intervals), else fallback."""
        if self.expected_period_s is not None:
            return self.expected_period_s
        if len(self.intervals) >= 3:
            if not math.isfinite(self._period):
                self._period = statistics.median(self.intervals)
            return self._period
        return max([self.fallback_period_s, *self.intervals])

    @property
    def limit_s(self) -> float:
        """Age above which the stream is stale, s (while still learning the period, at
        least ``startup_grace_s`` so a slow stream is not called stale before its rate
        is known)."""
        limit = self.stale_periods * self.period_s
        return limit if self.learnt else max(limit, self.startup_grace_s)

    def evaluate(self, t: float) -> CheckResult:
        """Tick at ``t`` s."""
        if not math.isfinite(self.start_t):
            self.start_t = t
        if math.isfinite(self.last_msg_t):
            self.last_residual = (t - self.last_msg_t) / self.limit_s
        else:
            self.last_residual = (t - self.start_t) / self.startup_grace_s
        self.last_bad = self.last_residual > 1.0
        self.latch.update(t, self.last_bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state (``info`` has the message age and period)."""
        age = self.start_t if not math.isfinite(self.last_msg_t) else self.last_msg_t
        return CheckResult(
            self.kind,
            self.latch.active,
            self.latch.detected_at,
            self.last_residual,
            self.last_bad,
            {"period_s": self.period_s, "last_msg_t": age},
        )


class InvalidCheck:
    """Invalid: messages keep arriving with NaN fields for >= ``window_s``."""

    kind = FaultKind.INVALID

    def __init__(self, window_s: float, clear_samples: int = 3, clear_s: float = 1.0) -> None:
        self.window_s = window_s
        self.latch = Latch(clear_samples, clear_s)
        self.nan_since = math.nan
        self.last_bad = False
        self.last_residual = 0.0

    def update(self, t: float, value: Value, exempt: bool = False) -> CheckResult:
        """Evaluate one sample; ``exempt`` True when NaN is expected (e.g. becalmed vane)."""
        if any(math.isnan(x) for x in value):
            if not math.isfinite(self.nan_since):
                self.nan_since = t
            self.last_residual = 0.0 if exempt else (t - self.nan_since) / self.window_s
        else:
            self.nan_since = math.nan
            self.last_residual = 0.0
        self.last_bad = self.last_residual >= 1.0
        self.latch.update(t, self.last_bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state."""
        return CheckResult(
            self.kind, self.latch.active, self.latch.detected_at, self.last_residual, self.last_bad
        )


class DriftCheck:
    """Random walk seen as an inconsistency between a heading and its rate: over the last
    ``window_s`` the heading change must match the integrated yaw rate within
    ``margin_rad + rel * |integral| + bias_rad_s * window``. A slow random walk on either
    field passes the jump check step by step but breaks this invariant."""

    kind = FaultKind.DRIFT

    def __init__(
        self,
        window_s: float,
        margin_rad: float,
        rel: float,
        bias_rad_s: float,
        clear_samples: int = 3,
        clear_s: float = 1.0,
    ) -> None:
        self.window_s = window_s
        self.margin_rad = margin_rad
        self.rel = rel
        self.bias_rad_s = bias_rad_s
        self.latch = Latch(clear_samples, clear_s)
        self.samples: deque[tuple[float, float, float]] = deque()  # t, heading, yaw rate
        self.integral = 0.0  # integral of the yaw rate over the samples held
        self.last_bad = False
        self.last_residual = 0.0

    def reset(self) -> None:
        """Forget the window (a gap or a rejected sample breaks the integration)."""
        self.samples.clear()
        self.integral = 0.0

    def update(self, t: float, heading: float, yaw_rate: float) -> CheckResult:
        """Add one sample (compass rad, rad/s) and evaluate the window."""
        if self.samples:
            t1, _, r1 = self.samples[-1]
            if t - t1 > self.window_s or t < t1:
                self.reset()
            else:
                self.integral += 0.5 * (r1 + yaw_rate) * (t - t1)
        self.samples.append((t, heading, yaw_rate))
        while len(self.samples) > 2 and self.samples[1][0] <= t - self.window_s:
            t0, _, r0 = self.samples.popleft()
            ta, _, ra = self.samples[0]
            self.integral -= 0.5 * (r0 + ra) * (ta - t0)
        span = t - self.samples[0][0]
        if span >= 0.9 * self.window_s:
            dh = signed_diff(heading, self.samples[0][1])
            allowed = self.margin_rad + self.rel * abs(self.integral) + self.bias_rad_s * span
            self.last_residual = abs(dh - self.integral) / allowed
        else:
            self.last_residual = 0.0
        self.last_bad = self.last_residual > 1.0
        self.latch.update(t, self.last_bad)
        return self.result()

    def result(self) -> CheckResult:
        """Current state."""
        return CheckResult(
            self.kind, self.latch.active, self.latch.detected_at, self.last_residual, self.last_bad
        )


# ------------------------------------------------------------------- one sensor stream


@dataclass(frozen=True)
class SensorStatus:
    """Health of one sensor stream.

    ``level`` OK/WARN/ERROR/STALE; ``faults`` the latched kinds; ``residual`` R_s (eq. 40);
    ``detected_at`` s per latched kind; ``values`` key numbers for diagnostics (last value
    fields, instantaneous normalised residuals, period, age); ``last_good`` the last
    trusted (t, value) or None.
    """

    name: str
    level: Level
    faults: tuple[FaultKind, ...]
    residual: float
    detected_at: dict[str, float]
    values: dict[str, float]
    last_good: tuple[float, Value] | None

    @property
    def ok(self) -> bool:
        """True when the stream can be used (OK or WARN)."""
        return self.level in (Level.OK, Level.WARN)


class SensorChecker:
    """All residuals of one sensor stream plus R_s and the level (eq. 40).

    ``update(t, value, ...)`` per message, ``tick(t)`` per monitor tick (stale check).
    Both return the :class:`~.common.HealthEvent` transitions they caused.
    """

    field_names: tuple[str, ...] = ()

    def __init__(
        self,
        name: str,
        config: SensorCheckConfig,
        jump_ratio: JumpRatio,
        distance: Distance,
        n_fields: Sequence[int],
        value_angle: ValueAngle | None = None,
    ) -> None:
        self.name = name
        self.config = config
        self.n_fields = tuple(n_fields)
        c = config
        self.zero = ZeroCheck(c.clear_samples, c.clear_s)
        self.jump = JumpCheck(jump_ratio, c.clear_samples, c.clear_s, c.jump_baseline_s)
        self.freeze = FreezeCheck(
            distance,
            c.freeze_radius,
            c.freeze_window_s,
            c.freeze_min_samples,
            c.freeze_min_expected_change,
            c.identical_is_fault,
            c.clear_samples,
            c.clear_s,
            c.freeze_angle_evidence_weight,
            value_angle,
        )
        self.stale = StaleCheck(
            c.stale_periods, c.expected_period_s, c.fallback_period_s, c.startup_grace_s, c.period_learn_n
        )
        self.invalid = InvalidCheck(c.invalid_window_s, c.clear_samples, c.clear_s)
        self.last_t = math.nan
        self.last_value: Value | None = None
        self.last_good: tuple[float, Value] | None = None
        self.last_accepted = False

    def _checks(
        self,
    ) -> tuple[ZeroCheck | JumpCheck | FreezeCheck | StaleCheck | InvalidCheck | DriftCheck, ...]:
        return (self.zero, self.jump, self.freeze, self.stale, self.invalid)

    def _snapshot(self) -> dict[FaultKind, bool]:
        return {c.kind: c.latch.active for c in self._checks()}

    def _events(self, t: float, before: dict[FaultKind, bool], why: str = "") -> list[HealthEvent]:
        events = []
        for c in self._checks():
            if c.latch.active != before[c.kind]:
                to = "fault" if c.latch.active else "ok"
                events.append(
                    HealthEvent(
                        t,
                        f"{self.name}/{c.kind.value}",
                        "ok" if to == "fault" else "fault",
                        to,
                        why or f"{c.kind.value} residual {c.result().residual:.3g}",
                    )
                )
        return events

    def reset(self) -> None:
        """Forget the stream (time went backwards, e.g. a bag restarted)."""
        SensorChecker.__init__(
            self,
            self.name,
            self.config,
            self.jump.ratio_fn,
            self.freeze.distance_fn,
            self.n_fields,
            self.freeze.value_angle,
        )

    def update(
        self,
        t: float,
        value: Sequence[float],
        evidence_rate: float = 0.0,
        evidence_angle: float = math.nan,
        exempt_invalid: bool = False,
        zero_plausible: bool = False,
    ) -> list[HealthEvent]:
        """Process one message at ``t`` s. ``evidence_rate``/``evidence_angle`` feed the
        freeze residual (:class:`FreezeCheck`); ``exempt_invalid`` suspends the invalid
        residual (NaN expected, e.g. becalmed); ``zero_plausible`` suspends the zero
        residual (all zeros are a real state, e.g. becalmed vane at 0)."""
        if len(value) not in self.n_fields:
            raise HealthError(
                f"{self.name} value needs {' or '.join(map(str, self.n_fields))} fields, got {len(value)}"
            )
        if not math.isfinite(t):
            raise HealthError(f"{self.name} message time must be finite, got {t!r}")
        v: Value = tuple(float(x) for x in value)
        pre: list[HealthEvent] = []
        if math.isfinite(self.last_t) and t < self.last_t:
            pre.append(
                HealthEvent(t, self.name, "running", "reset", f"time went back {self.last_t - t:.3g} s")
            )
            self.reset()
        before = self._snapshot()
        self.last_t, self.last_value = t, v
        self.stale.message(t)
        self.invalid.update(t, v, exempt_invalid)
        self.last_accepted = False
        if any(math.isnan(x) for x in v):
            return pre + self._events(t, before)  # no data: only the invalid residual sees it
        self.zero.update(t, v, zero_plausible)
        if self.zero.is_zero(v):
            return pre + self._events(t, before)
        freeze_was = self.freeze.latch.active
        self.freeze.update(t, v, evidence_rate, evidence_angle)
        if self.freeze.latch.active and not freeze_was and self.freeze.anchor_value is not None:
            # the frozen samples were never real: trust only the run's first sample
            self.jump.set_reference(self.freeze.anchor_t, self.freeze.anchor_value)
            self.last_good = (self.freeze.anchor_t, self.freeze.anchor_value)
        in_freeze = self.freeze.latch.active and self.freeze.last_bad
        self.jump.update(t, v, trust=not in_freeze)
        self._update_extra(t, v)
        if not self.jump.last_bad and not in_freeze:
            self.last_good = (t, v)
            self.last_accepted = True
        return pre + self._events(t, before)

    def _update_extra(self, t: float, v: Value) -> None:
        """Hook for sensor-specific residuals on a valid, non-zero sample."""

    def tick(self, t: float) -> list[HealthEvent]:
        """Monitor tick at ``t`` s: evaluates the stale residual."""
        before = self._snapshot()
        self.stale.evaluate(t)
        return self._events(t, before)

    @property
    def faults(self) -> tuple[FaultKind, ...]:
        """Latched fault kinds."""
        return tuple(c.kind for c in self._checks() if c.latch.active)

    @property
    def residual(self) -> float:
        """R_s of eq. 40 with latched indicators."""
        w = self.config.weights
        return float(sum(w.of(c.kind) for c in self._checks() if c.latch.active))

    @property
    def level(self) -> Level:
        """STALE if stale, else ERROR/WARN/OK from R_s and the thresholds."""
        return self._level(self.residual)

    def _level(self, r: float) -> Level:
        if self.stale.latch.active:
            return Level.STALE
        if r >= self.config.error_threshold:
            return Level.ERROR
        if r >= self.config.warn_threshold:
            return Level.WARN
        return Level.OK

    def status(self) -> SensorStatus:
        """Snapshot for reports and diagnostics."""
        values: dict[str, float] = {}
        if self.last_value is not None:
            for name, x in zip(self.field_names, self.last_value, strict=False):
                values[name] = x
        values["jump_ratio"] = self.jump.result().residual
        fr = self.freeze.result()
        values["freeze_residual"] = fr.residual
        values.update(fr.info)
        values["stale_residual"] = self.stale.last_residual
        values["period_s"] = self.stale.period_s
        values["last_msg_t"] = self.stale.last_msg_t
        r = self.residual  # once: the level and the report share it
        values["R_s"] = r
        detected = {c.kind.value: c.latch.detected_at for c in self._checks() if c.latch.active}
        return SensorStatus(self.name, self._level(r), self.faults, r, detected, values, self.last_good)


class GpsChecker(SensorChecker):
    """GPS position stream: value ``(lat_deg, lon_deg[, horizontal_std_m])``; freeze
    evidence rate = speed the boat moves at by other evidence, m/s."""

    field_names = ("lat_deg", "lon_deg", "horizontal_std_m")

    def __init__(self, config: GpsCheckConfig | None = None, name: str = "gps") -> None:
        cfg = config or GpsCheckConfig()
        super().__init__(name, cfg, gps_jump_ratio(cfg), gps_step_m, (2, 3))


class ImuChecker(SensorChecker):
    """IMU stream: value ``(heading_rad, yaw_rate_rad_s)``; freeze evidence = expected turn
    rate (rad/s, e.g. the reported yaw rate itself) and/or GPS course over ground (rad),
    which counts only as far as it moves away from the heading (see :class:`FreezeCheck`)."""

    field_names = ("heading_rad", "yaw_rate_rad_s")

    def __init__(self, config: ImuCheckConfig | None = None, name: str = "imu") -> None:
        cfg = config or ImuCheckConfig()
        super().__init__(name, cfg, imu_jump_ratio(cfg), imu_heading_distance, (2,), imu_heading)
        self.drift = DriftCheck(
            cfg.drift_window_s,
            cfg.drift_margin_rad,
            cfg.drift_rel,
            cfg.drift_bias_rad_s,
            cfg.clear_samples,
            cfg.clear_s,
        )

    def reset(self) -> None:
        """Forget the stream (time went backwards)."""
        super().reset()
        cfg: ImuCheckConfig = self.config  # type: ignore[assignment]
        self.drift = DriftCheck(
            cfg.drift_window_s,
            cfg.drift_margin_rad,
            cfg.drift_rel,
            cfg.drift_bias_rad_s,
            cfg.clear_samples,
            cfg.clear_s,
        )

    def _checks(
        self,
    ) -> tuple[ZeroCheck | JumpCheck | FreezeCheck | StaleCheck | InvalidCheck | DriftCheck, ...]:
        return (*super()._checks(), self.drift)

    def _update_extra(self, t: float, v: Value) -> None:
        if self.jump.last_bad:
            self.drift.reset()  # a wild point is the jump residual's, not a drift
        else:
            self.drift.update(t, v[0], v[1])


class WindChecker(SensorChecker):
    """Apparent-wind stream: value ``(angle_rad, speed_mps)``; freeze evidence rate in m/s
    per s of the apparent-wind vector (see :func:`wind_evidence_rate`)."""

    field_names = ("angle_rad", "speed_mps")

    def __init__(self, config: WindCheckConfig | None = None, name: str = "wind") -> None:
        cfg = config or WindCheckConfig()
        super().__init__(name, cfg, wind_jump_ratio(cfg), wind_distance, (2,))

    @property
    def becalmed(self) -> bool:
        """True when the last valid wind speed was below ``calm_speed_mps``."""
        cfg: WindCheckConfig = self.config  # type: ignore[assignment]
        return self.last_good is not None and abs(self.last_good[1][1]) < cfg.calm_speed_mps


def wind_evidence_rate(
    cfg: WindCheckConfig,
    wind_speed_mps: float,
    yaw_rate_rad_s: float,
    boat_speed_mps: float,
    moving_speed_mps: float = 0.5,
) -> float:
    """Expected rate of change of the apparent-wind vector, m/s per s.

    A turning boat rotates the apparent wind (W |r|); a boat moving at >= ``moving_speed_mps``
    in a wind above calm sees it fluctuate at least ``fluctuation_rate_mps2``. Unknown
    inputs (NaN) count as no evidence; a becalmed boat gives none.
    """
    w = wind_speed_mps if math.isfinite(wind_speed_mps) else 0.0
    if abs(w) < cfg.calm_speed_mps:
        return 0.0
    rate = abs(w) * abs(yaw_rate_rad_s) if math.isfinite(yaw_rate_rad_s) else 0.0
    if math.isfinite(boat_speed_mps) and boat_speed_mps >= moving_speed_mps:
        rate += cfg.fluctuation_rate_mps2
    return rate
