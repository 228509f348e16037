"""Sail trim (thesis ch. 3.2) and the point-of-sail state machine (ch. 2.5, fig. 13).

The sail controller picks the sail's angle of attack ``alpha_sail`` over the apparent wind
angle, scales it down as the wind rises (depower schedule, so the boat stays
steerable in strong wind) and, optionally, when the boat heels beyond a limit. For the
balanced rig the boom angle follows from the apparent wind angle directly:

    angle of attack = wrap_pi(awa + sail)      (flow direction minus chord direction)
    sail            = wrap_pi(-awa + s * alpha_sail),   s = +1 on starboard tack (wind
                                                         from starboard), -1 on port tack

so the boom is always to leeward of the wind by ``alpha_sail``.

Where ``alpha_sail`` comes from (``alpha_source``): ``"model"`` (default) takes, at each
apparent wind angle, the angle of attack that maximises the driving force coefficient
``c_l sin|awa| - c_d cos|awa|`` of the boat's own sail foil (avalon_common's lift/drag
curves, the ones the simulator and the polar use). That is the polar's optimal trim: the
polar's speed-maximising boom angles give angles of attack within 0.5 deg of it on every
point of sail from 6 to 18 kn. ``"table"`` uses the hand table ``alpha_table_*`` instead
(the thesis's tuning approach; the old default table sheeted 6 deg too far out
close-hauled, costing 11 % boat speed). The tack ``s`` comes from the
point-of-sail state machine, whose hysteresis keeps the boom from flipping sides when the
apparent wind hovers around dead downwind. The command is rate limited like a real servo.

Angles in radians; apparent wind angle (-pi, pi], + = wind from starboard; sail (boom) angle
(-pi, pi] from the centreline, + = boom to starboard.
"""

from __future__ import annotations

import bisect
import enum
import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from avalon_common.core.angles import wrap_pi
from avalon_common.core.coefficients import FoilCoefficients, lift_drag
from avalon_common.core.model import BoatParams

from .errors import ControlConfigError

DEG = math.pi / 180.0


class PointOfSail(enum.Enum):
    """Sailing states of fig. 13, by |apparent wind angle|."""

    IN_IRONS = "in_irons"
    CLOSE_HAULED = "close_hauled"
    BEAM_REACH = "beam_reach"
    BROAD_REACH = "broad_reach"
    RUNNING = "running"


class Tack(enum.Enum):
    """Which side the wind comes from: starboard tack = wind from starboard (awa > 0)."""

    PORT = "port"
    STARBOARD = "starboard"

    @property
    def sign(self) -> int:
        """+1 for starboard tack, -1 for port tack."""
        return 1 if self is Tack.STARBOARD else -1


POINTS_OF_SAIL: tuple[PointOfSail, ...] = tuple(PointOfSail)
ALPHA_SOURCES: tuple[str, ...] = ("model", "table")


@dataclass(frozen=True)
class SailConfig:
    """Sail trim parameters (rad, m/s, s).

    Attributes:
        alpha_source: "model" (the drive-maximising angle of attack of the boat's sail foil)
            or "table" (alpha_table_awa/alpha_table_alpha).
        alpha_table_awa: |apparent wind angle| grid, rad, increasing in [0, pi].
        alpha_table_alpha: optimal angle of attack at each grid point, rad, in [0, pi/2].
        depower_start_mps: apparent wind speed at which depowering starts, m/s.
        depower_full_mps: apparent wind speed at which alpha_sail reaches zero, m/s.
        heel_limit_enabled: ease the sail when |heel| exceeds heel_max_rad.
        heel_max_rad: heel beyond which the sail is eased, rad.
        heel_ease_band_rad: extra heel over heel_max_rad at which alpha_sail is zero, rad.
        sail_limit_rad: largest |boom angle| the rig can reach, rad.
        sail_rate_max_rps: servo slew limit, rad/s.
        pos_boundaries_rad: |awa| boundaries in irons|close hauled|beam reach|broad reach|running.
        pos_hysteresis_rad: margin a boundary must be passed by before the state changes, rad.
        tack_hysteresis_rad: margin past 0 or pi before the tack changes, rad.
    """

    alpha_source: str = "model"
    alpha_table_awa: tuple[float, ...] = tuple(
        a * DEG for a in (0, 25, 35, 50, 70, 90, 110, 130, 150, 165, 180)
    )
    alpha_table_alpha: tuple[float, ...] = tuple(a * DEG for a in (0, 0, 14, 16, 17, 18, 22, 35, 60, 80, 90))
    depower_start_mps: float = 9.0
    depower_full_mps: float = 20.0
    heel_limit_enabled: bool = True
    heel_max_rad: float = 25.0 * DEG
    heel_ease_band_rad: float = 10.0 * DEG
    sail_limit_rad: float = 90.0 * DEG
    sail_rate_max_rps: float = 20.0 * DEG
    pos_boundaries_rad: tuple[float, float, float, float] = (30 * DEG, 60 * DEG, 110 * DEG, 150 * DEG)
    pos_hysteresis_rad: float = 5.0 * DEG
    tack_hysteresis_rad: float = 5.0 * DEG

    def __post_init__(self) -> None:
        if self.alpha_source not in ALPHA_SOURCES:
            raise ControlConfigError(
                f"sail alpha_source must be one of {ALPHA_SOURCES}, got {self.alpha_source!r}"
            )
        awa = np.asarray(self.alpha_table_awa, dtype=float)
        alpha = np.asarray(self.alpha_table_alpha, dtype=float)
        if awa.ndim != 1 or awa.size < 2 or awa.shape != alpha.shape:
            raise ControlConfigError("sail alpha_table_awa and alpha_table_alpha need the same length >= 2")
        if np.any(np.diff(awa) <= 0) or awa[0] < 0 or awa[-1] > math.pi + 1e-9:
            raise ControlConfigError("sail alpha_table_awa must increase within [0, pi]")
        if np.any(alpha < 0) or np.any(alpha > math.pi / 2 + 1e-9) or np.any(np.isnan(alpha)):
            raise ControlConfigError("sail alpha_table_alpha values must lie in [0, pi/2]")
        if not 0.0 <= self.depower_start_mps < self.depower_full_mps:
            raise ControlConfigError("sail depower_start_mps must be >= 0 and below depower_full_mps")
        if self.heel_max_rad <= 0 or self.heel_ease_band_rad <= 0:
            raise ControlConfigError("sail heel_max_rad and heel_ease_band_rad must be > 0")
        if not 0 < self.sail_limit_rad <= math.pi:
            raise ControlConfigError("sail sail_limit_rad must lie in (0, pi]")
        if self.sail_rate_max_rps <= 0:
            raise ControlConfigError("sail sail_rate_max_rps must be > 0")
        b = self.pos_boundaries_rad
        if len(b) != 4 or any(not 0 < x < math.pi for x in b) or list(b) != sorted(b):
            raise ControlConfigError("sail pos_boundaries_rad must be 4 increasing angles in (0, pi)")
        gaps = np.diff([0.0, *b, math.pi])
        if not 0 <= self.pos_hysteresis_rad < 0.5 * float(np.min(gaps)):
            raise ControlConfigError(
                "sail pos_hysteresis_rad must be >= 0 and below half the narrowest point-of-sail sector"
            )
        if not 0 <= self.tack_hysteresis_rad < math.pi / 4:
            raise ControlConfigError("sail tack_hysteresis_rad must lie in [0, pi/4)")


def interp_clamped(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Linear interpolation of (xs, ys) at x, held constant beyond the ends (as np.interp).

    xs increasing. Plain floats and bisect: one scalar per control step, where numpy's call
    overhead (and its cold code paths, once every 100 ms) costs more than the arithmetic.
    """
    i = bisect.bisect_right(xs, x)
    if i == 0:
        return ys[0]
    if i >= len(xs):
        return ys[-1]
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def table_alpha(cfg: SailConfig, awa: float) -> float:
    """Optimal sail angle of attack from the table, rad, linearly interpolated over |awa|."""
    return interp_clamped(abs(wrap_pi(awa)), cfg.alpha_table_awa, cfg.alpha_table_alpha)


def optimal_alpha(foil: FoilCoefficients, awa: float) -> float:
    """Sail angle of attack (rad, [0, pi/2]) that maximises the driving force along the bow
    at apparent wind angle ``awa`` (rad, either side): argmax of ``c_l(alpha) sin|awa| -
    c_d(alpha) cos|awa|`` over ``foil``'s lift/drag curves.

    A 1 deg scan finds the best basin (attached-flow lift and separated-flow drag maxima
    compete on a broad reach), then a bounded Brent step refines it.
    """
    a = abs(wrap_pi(awa))
    sa, ca = math.sin(a), math.cos(a)

    def neg_drive(alpha: float) -> float:
        cl, cd = lift_drag(alpha, foil)
        return -(cl * sa - cd * ca)

    scan = np.radians(np.arange(0.0, 90.5, 1.0))
    i = int(np.argmin([neg_drive(float(x)) for x in scan]))
    lo, hi = float(scan[max(i - 1, 0)]), float(scan[min(i + 1, len(scan) - 1)])
    res = minimize_scalar(neg_drive, bounds=(lo, hi), method="bounded", options={"xatol": 1e-5})
    best = float(res.x) if res.fun <= neg_drive(float(scan[i])) else float(scan[i])
    return min(max(best, 0.0), math.pi / 2)


@functools.lru_cache(maxsize=8)
def model_alpha_table(
    foil: FoilCoefficients, step_deg: float = 1.0
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(|awa| grid rad on [0, pi] every ``step_deg``, :func:`optimal_alpha` at each) for
    ``foil``; cached per foil (a few ms to build)."""
    awa = np.radians(np.arange(0.0, 180.0 + 1e-9, step_deg))
    awa[-1] = math.pi
    return (tuple(float(a) for a in awa), tuple(optimal_alpha(foil, float(a)) for a in awa))


def depower_factor(cfg: SailConfig, wind_speed: float) -> float:
    """Scale in [0, 1] for alpha_sail: 1 below depower_start_mps, 0 above depower_full_mps.

    A smooth (cosine) ramp between, so the trim does not kink in gusts. NaN speed -> 1.
    """
    if math.isnan(wind_speed) or wind_speed <= cfg.depower_start_mps:
        return 1.0
    if wind_speed >= cfg.depower_full_mps:
        return 0.0
    x = (wind_speed - cfg.depower_start_mps) / (cfg.depower_full_mps - cfg.depower_start_mps)
    return 0.5 * (1.0 + math.cos(math.pi * x))


def heel_factor(cfg: SailConfig, heel: float) -> float:
    """Scale in [0, 1] for alpha_sail from |heel| (rad): eases the sail past heel_max_rad."""
    if not cfg.heel_limit_enabled or math.isnan(heel):
        return 1.0
    excess = abs(heel) - cfg.heel_max_rad
    if excess <= 0.0:
        return 1.0
    return max(0.0, 1.0 - excess / cfg.heel_ease_band_rad)


def sail_angle_for(awa: float, alpha_sail: float, tack: Tack) -> float:
    """Boom angle (rad, (-pi, pi], + = to starboard) giving angle of attack ``alpha_sail``.

    The boom lies to leeward of the apparent wind on the given tack: the angle of attack
    wrap_pi(awa + sail) equals tack.sign * alpha_sail.
    """
    return wrap_pi(-awa + tack.sign * alpha_sail)


class PointOfSailTracker:
    """State machine over the apparent wind angle with hysteresis (fig. 13).

    A state changes only when |awa| has passed the boundary to the neighbouring state by
    more than ``pos_hysteresis_rad``; a jump across several states (e.g. after a restart)
    goes straight to the state the angle lies in. The tack changes only when the wind is
    clearly on the other side (more than ``tack_hysteresis_rad`` from both 0 and pi).
    """

    def __init__(self, cfg: SailConfig) -> None:
        self.cfg = cfg
        self.state: PointOfSail | None = None
        self.tack: Tack | None = None

    def reset(self) -> None:
        """Forget the state; the next update picks it from the angle alone."""
        self.state = None
        self.tack = None

    def _raw_index(self, abs_awa: float) -> int:
        return bisect.bisect_right(self.cfg.pos_boundaries_rad, abs_awa)

    def update(self, awa: float) -> tuple[PointOfSail, Tack]:
        """Feed one apparent wind angle (rad); returns the (possibly unchanged) state and tack.

        NaN keeps the previous state (defaults: close hauled, starboard tack).
        """
        cfg = self.cfg
        if math.isnan(awa):
            return (self.state or PointOfSail.CLOSE_HAULED, self.tack or Tack.STARBOARD)
        a = wrap_pi(awa)
        abs_a = abs(a)
        raw = self._raw_index(abs_a)
        if self.state is None:
            idx = raw
        else:
            idx = POINTS_OF_SAIL.index(self.state)
            b = cfg.pos_boundaries_rad
            h = cfg.pos_hysteresis_rad
            if abs(raw - idx) > 1:
                idx = raw
            elif raw == idx + 1 and abs_a > b[idx] + h:
                idx = raw
            elif raw == idx - 1 and abs_a < b[idx - 1] - h:
                idx = raw
        self.state = POINTS_OF_SAIL[idx]

        side = Tack.STARBOARD if a > 0 else Tack.PORT
        if self.tack is None:
            self.tack = side if a != 0 else Tack.STARBOARD
        elif side is not self.tack:
            ht = cfg.tack_hysteresis_rad
            if ht < abs_a < math.pi - ht:
                self.tack = side
        return self.state, self.tack


@dataclass(frozen=True)
class SailDecision:
    """Output of one sail-trim step (rad)."""

    alpha_sail: float  # commanded angle of attack magnitude, rad
    alpha_table: float  # model optimum or table value before depower / heel easing, rad
    depower: float  # depower factor from wind speed, [0, 1]
    heel_ease: float  # easing factor from heel, [0, 1]
    target: float  # boom angle before the servo rate limit, rad
    command: float  # rate-limited, range-limited boom command, rad
    point_of_sail: PointOfSail
    tack: Tack


@dataclass
class SailController:
    """Sail trim with depower, heel easing, point of sail and a servo rate limit.

    ``foil`` is the boat's sail lift/drag curve (``BoatParams.sail_foil``; default boat when
    omitted), used when ``cfg.alpha_source == "model"``.
    """

    cfg: SailConfig = field(default_factory=SailConfig)
    foil: FoilCoefficients = field(default_factory=lambda: BoatParams().sail_foil)

    def __post_init__(self) -> None:
        self.tracker = PointOfSailTracker(self.cfg)
        self.last_command: float | None = None

    def set_config(self, cfg: SailConfig) -> None:
        """Swap the parameters at run time, keeping the state machine and servo position."""
        self.cfg = cfg
        self.tracker.cfg = cfg

    def base_alpha(self, awa: float) -> float:
        """Angle of attack (rad) before depower and heel easing at apparent wind angle
        ``awa`` (rad): the model's drive optimum or the configured table."""
        if self.cfg.alpha_source == "model":
            grid, alpha = model_alpha_table(self.foil)
            return interp_clamped(abs(wrap_pi(awa)), grid, alpha)
        return table_alpha(self.cfg, awa)

    def reset(self, sail_angle: float | None = None) -> None:
        """Forget the state; ``sail_angle`` (rad) seeds the rate limiter (e.g. measured boom)."""
        self.tracker.reset()
        self.last_command = sail_angle

    def update(
        self,
        awa: float,
        aws: float,
        heel: float,
        dt: float,
        measured_sail: float = math.nan,
        force_luff: bool = False,
    ) -> SailDecision:
        """One trim step.

        Args:
            awa: apparent wind angle, rad (-pi, pi], + = from starboard.
            aws: apparent wind speed, m/s (drives the depower schedule).
            heel: heel angle, rad, + = starboard side down (NaN = unknown, no easing).
            dt: time since the previous step, s (> 0).
            measured_sail: measured boom angle, rad; seeds the rate limiter on the first step.
            force_luff: fail-safe: alpha_sail = 0 (the sail weathervanes, no drive).
        """
        if not dt > 0.0:
            raise ControlConfigError(f"sail dt must be > 0, got {dt}")
        cfg = self.cfg
        pos, tack = self.tracker.update(awa)
        if math.isnan(awa):
            # no wind information: hold the sail where it is
            hold = (
                self.last_command
                if self.last_command is not None
                else (0.0 if math.isnan(measured_sail) else measured_sail)
            )
            self.last_command = hold
            return SailDecision(math.nan, math.nan, 1.0, 1.0, hold, hold, pos, tack)
        a_tab = self.base_alpha(awa)
        dep = depower_factor(cfg, aws)
        ease = heel_factor(cfg, heel)
        alpha = 0.0 if force_luff else a_tab * dep * ease
        target = sail_angle_for(awa, alpha, tack)
        target = min(max(target, -cfg.sail_limit_rad), cfg.sail_limit_rad)
        prev = self.last_command
        if prev is None:
            prev = target if math.isnan(measured_sail) else measured_sail
        prev = min(max(prev, -cfg.sail_limit_rad), cfg.sail_limit_rad)
        # plain difference: within the rig's range the boom swings through the stern (0),
        # never through the bow
        max_step = cfg.sail_rate_max_rps * dt
        step = min(max(target - prev, -max_step), max_step)
        command = prev + step
        self.last_command = command
        return SailDecision(alpha, a_tab, dep, ease, target, command, pos, tack)
