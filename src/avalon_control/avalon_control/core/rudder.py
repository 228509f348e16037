"""Rudder control: the cascaded yaw-rate controller of thesis ch. 4.3 and the old
heading-error PID of ch. 3.2, plus leeway compensation (eq. 17-18).

New controller (fig. 25)::

    heading error --PID 1--> desired yaw rate --PID 2 (IMU yaw rate)--> desired torque N*
    N* --(model inversion, eq. 19-24)--> rudder angle

The inversion solves ``f(a) = n(s) + N_left(a) + N_right(a) - N* = 0`` for the common rudder
angle ``a`` with the shared boat model (:mod:`avalon_common.core.model`), evaluated at the
current state, wind and sail. ``n(s)`` is :func:`moment_without_rudders` (eq. 20), the rudder
moments come from :func:`rudder_moment` (with the heel-dependent area of eq. 39 when the
model's ``heel_rudder_area`` flag is on). With one rudder blocked (eq. 29) the blocked
rudder's moment at its stuck angle joins ``n(s)`` as a constant and only the working rudder
is solved for.

Search (eq. 23-24, fig. 23-24):

1. the bracket starts at the apparent water angle at the rudder(s) +- 7 deg (zero angle of
   attack is at the water angle) and widens in steps to the rudder limits until ``f``
   changes sign;
2. before a root is trusted ``f`` is sampled across the bracket and must be monotone
   (increasing: positive rudder turns the bow to starboard); past stall the sampled
   sub-interval that brackets the root on the rising branch closest to the water angle is
   used instead;
3. ``scipy.optimize.brentq`` finds the root -> case ``"root"``;
4. at low speed (< 0.5 kn) or when no trusted root exists, the angle minimising ``|f|``
   (``scipy.optimize.minimize_scalar``, bounded) is taken -> ``"minimum"``, or
   ``"saturated"`` when that angle is a rudder limit.

Angles in rad, moments in N·m, rates in rad/s, speeds in m/s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.model import (
    BoatParams,
    BoatState,
    Environment,
    RudderMomentCurve,
    moment_without_rudders,
    rudder_moment,
    rudder_water_angle,
)
from avalon_common.core.servo_power import hinge_moment

from .errors import ControlConfigError, ControlError
from .pid import Pid, PidGains
from .shaping import ShapingConfig, TravelBudget, budget_rate_limit, response_curve, shape_step

DEG = math.pi / 180.0
KNOT = 1852.0 / 3600.0
SIDES = ("left", "right")
RUDDER_MODES = ("yaw_rate_cascade", "heading_pid")
CASES = ("root", "minimum", "saturated", "blocked")


# --------------------------------------------------------------------------------------
# Model inversion
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class InversionSettings:
    """Search settings of the torque -> rudder inversion.

    Attributes:
        bracket_halfwidth_rad: initial half-width around the water angle (eq. 23), rad.
        widen_factor: each widening multiplies the half-width by this (until the limits).
        monotone_samples: interior samples used to check monotonicity of f in a bracket.
        low_speed_mps: below this water speed at the rudders the minimum of |f| is taken.
        xtol_rad: root / minimum tolerance on the angle, rad.
    """

    bracket_halfwidth_rad: float = 7.0 * DEG
    widen_factor: float = 2.0
    monotone_samples: int = 3
    low_speed_mps: float = 0.5 * KNOT
    xtol_rad: float = 1e-10

    def __post_init__(self) -> None:
        if not 0.0 < self.bracket_halfwidth_rad <= math.pi / 2:
            raise ControlConfigError("inversion bracket_halfwidth_rad must lie in (0, pi/2]")
        if self.widen_factor <= 1.0:
            raise ControlConfigError("inversion widen_factor must be > 1")
        if not 1 <= int(self.monotone_samples) <= 50:
            raise ControlConfigError("inversion monotone_samples must lie in [1, 50]")
        if self.low_speed_mps < 0.0:
            raise ControlConfigError("inversion low_speed_mps must be >= 0")
        if not 0.0 < self.xtol_rad < 1e-2:
            raise ControlConfigError("inversion xtol_rad must lie in (0, 0.01)")


@dataclass(frozen=True)
class InversionResult:
    """Outcome of one inversion.

    angle: rudder angle for the working rudder(s), rad (within the limits).
    case: "root" | "minimum" | "saturated" | "blocked" (both rudders blocked: nothing to solve).
    iterations: iterations of brentq / minimize_scalar (0 when none ran).
    function_calls: evaluations of f in total (sampling included).
    torque_cmd: N* asked for, N·m.
    torque_achieved: total yaw moment the model predicts at ``angle``, N·m.
    moment_without_rudders: n(s) of eq. 20 (blocked rudder's moment included), N·m.
    water_angle: bracket centre, the apparent water angle at the working rudder(s), rad.
    bracket: (lo, hi) of the last bracket searched, rad.
    working: rudders solved for ("left", "right", or both).
    """

    angle: float
    case: str
    iterations: int
    function_calls: int
    torque_cmd: float
    torque_achieved: float
    moment_without_rudders: float
    water_angle: float
    bracket: tuple[float, float]
    working: tuple[str, ...]

    @property
    def residual(self) -> float:
        """N* minus the achieved moment, N·m (0 for a root)."""
        return self.torque_cmd - self.torque_achieved


def invert_rudder_torque(
    params: BoatParams,
    state: BoatState,
    env: Environment,
    sail: float,
    torque_cmd: float,
    *,
    t: float = 0.0,
    limits: tuple[float, float] | None = None,
    blocked: dict[str, float] | None = None,
    settings: InversionSettings = InversionSettings(),
) -> InversionResult:
    """Rudder angle that makes the model's total yaw moment equal ``torque_cmd`` (N·m).

    Args:
        params, state, env: the shared model evaluated at the current state and wind.
        sail: boom angle, rad (its moment is part of n(s)).
        torque_cmd: desired total yaw moment N*, N·m (+ = bow to starboard).
        t: time, s (wave phase in n(s)).
        limits: (min, max) rudder angle, rad; default +- params.rudder_limit_rad.
        blocked: {side: stuck angle rad} for blocked rudders (eq. 29).
        settings: search settings.

    Steps: n(s) with the blocked rudders' moments; a trusted bracketed root at speed
    (eq. 23-24); else the angle minimising the residual.

    Raises ControlError for NaN inputs or bad limits.
    """
    lim_lo, lim_hi, blocked, working = _inversion_inputs(params, sail, torque_cmd, limits, blocked)
    n_free = moment_without_rudders(params, state, env, sail, t)
    n_const = n_free + sum(rudder_moment(params, state, env, ang, side, t) for side, ang in blocked.items())
    if not working:
        return InversionResult(
            math.nan, "blocked", 0, 0, torque_cmd, n_const, n_const, math.nan, (lim_lo, lim_hi), ()
        )
    target = torque_cmd - n_const
    # the flow at the rudders does not depend on their angle: freeze it once per step
    f = _Residual(RudderMomentCurve(params, state, working), target)
    water = [rudder_water_angle(params, state, s) for s in working]
    centre = sum(water) / len(water)
    centre_c = min(max(centre, lim_lo), lim_hi)
    # water speed at the rudders (eq. 9) decides the low-speed case of fig. 24
    speed = math.hypot(
        state.u - state.yaw_rate * params.rudder_y_m, state.v + state.yaw_rate * params.rudder_x_m
    )
    if speed >= settings.low_speed_mps:
        found = _bracketed_root(f, centre, centre_c, lim_lo, lim_hi, settings)
        if found is not None:
            root, nit, lo, hi = found
            calls = f.calls
            return InversionResult(
                root, "root", nit, calls, torque_cmd, f(root) + torque_cmd, n_const, centre, (lo, hi), working
            )
    angle, nit = _minimise_abs(f, lim_lo, lim_hi, centre_c, target, settings, f.cache)
    at_limit = abs(angle - lim_lo) < 1e-9 or abs(angle - lim_hi) < 1e-9
    calls = f.calls
    return InversionResult(
        angle,
        "saturated" if at_limit else "minimum",
        nit,
        calls,
        torque_cmd,
        f(angle) + torque_cmd,
        n_const,
        centre,
        (lim_lo, lim_hi),
        working,
    )


def _inversion_inputs(
    params: BoatParams,
    sail: float,
    torque_cmd: float,
    limits: tuple[float, float] | None,
    blocked: dict[str, float] | None,
) -> tuple[float, float, dict[str, float], tuple[str, ...]]:
    """(lowest, highest angle rad, blocked rudders, working rudders), checked."""
    if math.isnan(torque_cmd) or math.isnan(sail):
        raise ControlError("rudder inversion: torque_cmd or sail is NaN")
    lim_lo, lim_hi = limits if limits is not None else (-params.rudder_limit_rad, params.rudder_limit_rad)
    if not lim_lo < lim_hi:
        raise ControlError(f"rudder inversion: limits {lim_lo}..{lim_hi} are empty")
    stuck = dict(blocked or {})
    for side, ang in stuck.items():
        if side not in SIDES:
            raise ControlError(f"rudder inversion: unknown blocked rudder {side!r}")
        if math.isnan(ang):
            raise ControlError(f"rudder inversion: blocked {side} rudder angle is NaN")
    return lim_lo, lim_hi, stuck, tuple(s for s in SIDES if s not in stuck)


class _Residual:
    """f(a) = the working rudders' moment at angle ``a`` minus ``target`` (N·m), cached
    per angle; ``calls`` counts the model evaluations."""

    def __init__(self, moment: RudderMomentCurve, target: float) -> None:
        self.moment = moment
        self.target = target
        self.calls = 0
        self.cache: dict[float, float] = {}

    def __call__(self, a: float) -> float:
        hit = self.cache.get(a)
        if hit is not None:
            return hit
        self.calls += 1
        val = self.moment(a) - self.target
        self.cache[a] = val
        return val


def _bracketed_root(
    f: _Residual, centre: float, centre_c: float, lim_lo: float, lim_hi: float, settings: InversionSettings
) -> tuple[float, int, float, float] | None:
    """(root rad, brentq iterations, bracket lo, hi) from a bracket about the water angle
    ``centre`` that widens to the limits until a trusted sign change is found; None if
    there is none."""
    half = settings.bracket_halfwidth_rad
    while True:
        lo = max(lim_lo, centre - half)
        hi = min(lim_hi, centre + half)
        if hi - lo > 1e-12:
            found = _trusted_bracket(f, lo, hi, centre_c, settings.monotone_samples)
            if found is not None:
                a0, b0 = found
                fa, fb = f(a0), f(b0)
                if fa == 0.0 or fb == 0.0:
                    return (a0 if fa == 0.0 else b0), 0, lo, hi
                root, info = brentq(
                    f, a0, b0, xtol=settings.xtol_rad, maxiter=100, full_output=True, disp=False
                )
                if info.converged:
                    return float(root), int(info.iterations), lo, hi
        if lo <= lim_lo and hi >= lim_hi:
            return None
        half *= settings.widen_factor


def _trusted_bracket(
    f: Callable[[float], float], lo: float, hi: float, centre: float, n_interior: int
) -> tuple[float, float] | None:
    """A sub-interval of [lo, hi] where f changes sign and rises monotonically, or None.

    f is sampled at the ends and ``n_interior`` interior points. If the samples rise
    monotonically and the ends differ in sign, the whole bracket is trusted and the
    sampled interval with the sign change is returned. Otherwise the
    sampled interval with a sign change on a rising stretch (both neighbouring slopes
    positive) closest to ``centre`` is returned.
    """
    f_lo, f_hi = f(lo), f(hi)
    if (f_lo > 0.0 and f_hi > 0.0) or (f_lo < 0.0 and f_hi < 0.0):
        # A non-monotone f could still cross zero twice inside (past stall); the rising
        # branch through the water angle is what matters, and it is monotone within
        # +-stall of the water angle, so an equal-sign bracket has no usable root.
        return None
    # plain floats: this runs every control step, numpy's overhead would dominate
    step = (hi - lo) / (n_interior + 1)
    grid = [lo + i * step for i in range(n_interior + 1)] + [hi]
    vals = [f_lo, *[f(a) for a in grid[1:-1]], f_hi]
    d = [b - a for a, b in zip(vals, vals[1:], strict=False)]
    if all(x > 0.0 for x in d):
        # rising with f_lo <= 0 <= f_hi: the root lies between the two samples around the
        # sign change, a bracket 1 / (n_interior + 1) as wide for brentq
        i = next(i for i in range(len(grid) - 1) if vals[i] <= 0.0 <= vals[i + 1])
        return grid[i], grid[i + 1]
    best: tuple[float, float] | None = None
    best_dist = math.inf
    for i in range(len(grid) - 1):
        if d[i] <= 0.0 or not (vals[i] <= 0.0 <= vals[i + 1]):
            continue
        # the neighbouring stretches must rise too: the root is on the attached-flow branch
        if i > 0 and d[i - 1] <= 0.0:
            continue
        if i + 1 < len(d) and d[i + 1] <= 0.0:
            continue
        dist = abs(0.5 * (grid[i] + grid[i + 1]) - centre)
        if dist < best_dist:
            best, best_dist = (grid[i], grid[i + 1]), dist
    return best


def _minimise_abs(
    f: Callable[[float], float],
    lo: float,
    hi: float,
    centre: float,
    target: float,
    settings: InversionSettings,
    cache: dict[float, float],
) -> tuple[float, int]:
    """Angle in [lo, hi] minimising |f| (fig. 24): sampled (a 2.5 deg grid plus every point
    the root search already evaluated), then refined with a bounded Brent search between
    the neighbours of the best sample. A flat f (no rudder authority) gives the limit in
    the direction of the demand, or the water angle when nothing is demanded."""
    n = max(9, int(math.ceil((hi - lo) / (2.5 * DEG))) + 1, settings.monotone_samples + 2)
    for a in np.linspace(lo, hi, n):
        f(float(a))
    pts = sorted((a, v) for a, v in cache.items() if lo <= a <= hi)
    grid = np.array([a for a, _ in pts])
    vals = np.array([v for _, v in pts])
    absv = np.abs(vals)
    spread = float(np.max(vals) - np.min(vals))
    if spread <= 1e-9 * (1.0 + abs(target)):
        if abs(target) <= 1e-9:
            return centre, 0
        return (hi if target > 0.0 else lo), 0
    m = len(grid)
    i = int(np.argmin(absv))
    if i in (0, m - 1):
        # |f| still falling towards a limit: the limit itself is the minimum (saturated)
        j = 1 if i == 0 else m - 2
        if absv[j] > absv[i]:
            return float(grid[i]), 0
    a_lo = float(grid[max(i - 1, 0)])
    a_hi = float(grid[min(i + 1, m - 1)])
    res = minimize_scalar(
        lambda a: abs(f(a)),
        bounds=(a_lo, a_hi),
        method="bounded",
        options={"xatol": max(settings.xtol_rad, 1e-9)},
    )
    best = float(res.x)
    best_abs = abs(f(best))
    # the bounded search never lands exactly on a bound: prefer the sample if it is better
    if absv[i] <= best_abs:
        best = float(grid[i])
    return best, int(res.nit)


# --------------------------------------------------------------------------------------
# Leeway (eq. 17-18)
# --------------------------------------------------------------------------------------


def leeway_correction(
    surge: float,
    sway: float,
    heel: float,
    heave: float = 0.0,
    *,
    max_rad: float = 15.0 * DEG,
    min_speed_mps: float = 0.3,
) -> float:
    """Heading correction for leeway drift, rad, to ADD to the desired heading (eq. 17-18).

    v_drift = sqrt(sway^2 + heave^2) * sign(heel) (eq. 18). Heel to starboard (> 0) means
    the wind comes from port and pushes the boat to starboard, so the bow must point closer
    to the wind, i.e. to port: the correction is -atan(v_drift / v_boat). (The thesis writes
    +atan with its roll sign convention; ours is heel > 0 = starboard side down.) The
    result is limited to +-max_rad and is 0 below ``min_speed_mps`` surge or for NaN input.

    Args:
        surge: boat speed along the bow, m/s.
        sway: lateral speed, m/s (+ = to starboard).
        heel: heel (roll) angle, rad, + = starboard side down.
        heave: vertical speed, m/s (eq. 18's v_z; usually 0).
    """
    if any(math.isnan(x) for x in (surge, sway, heel, heave)) or surge < min_speed_mps:
        return 0.0
    v_drift = math.hypot(sway, heave) * (1.0 if heel > 0.0 else (-1.0 if heel < 0.0 else 0.0))
    corr = -math.atan(v_drift / surge)
    return min(max(corr, -max_rad), max_rad)


# --------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------


def _default_heading_pid() -> PidGains:
    # higher derivative term (on the IMU yaw rate) than proportional, as in ch. 4.3
    return PidGains(
        kp=1.0,
        ki=0.0,
        kd=2.0,
        derivative_on_measurement=True,
        angle_error=True,
        output_min=-0.2,
        output_max=0.2,
        integral_limit=0.05,
    )


def _default_yaw_rate_pid() -> PidGains:
    return PidGains(
        kp=1200.0,
        ki=1500.0,
        kd=0.0,
        derivative_filter_s=0.2,
        output_min=-2000.0,
        output_max=2000.0,
        integral_limit=600.0,
    )


def _default_old_pid() -> PidGains:
    # a plain autopilot heading PID (derivative from the IMU yaw rate), as in ch. 3.2
    return PidGains(
        kp=1.0,
        ki=0.1,
        kd=0.5,
        derivative_on_measurement=True,
        angle_error=True,
        output_min=-0.52,
        output_max=0.52,
        integral_limit=0.52,
    )


@dataclass(frozen=True)
class RudderConfig:
    """Rudder controller parameters.

    Attributes:
        mode: "yaw_rate_cascade" (ch. 4.3) or "heading_pid" (old, ch. 3.2).
        heading_pid: PID 1, heading error (rad) -> desired yaw rate (rad/s); its output
            limits are +-yaw_rate_max_rps.
        yaw_rate_pid: PID 2, yaw-rate error (rad/s) -> desired torque (N·m); output limits
            +-torque_max_nm.
        old_pid: heading error (rad) -> rudder angle (rad); output limits +-limit_rad.
        yaw_rate_max_rps: limit of the desired yaw rate, rad/s.
        yaw_accel_max_rps2: slew limit of the desired yaw rate, rad/s^2: a heading step
            asks for a yaw-rate ramp rather than a step the rudders cannot follow.
        yaw_accel_feedforward: add I_z * d(desired yaw rate)/dt to the desired torque.
        servo_lag_tolerance_rad: a rudder whose feedback trails its command by more than
            this counts as saturated (anti-windup), rad.
        yaw_rate_prediction: PID 2 acts on the yaw rate predicted one control period ahead
            from the model moment at the measured rudder angles (eq. 26), compensating the
            servo and sampling delay.
        torque_max_nm: limit of the desired torque, N·m.
        limit_rad: rudder angle limit, rad (at most the model's rudder_limit_rad).
        rate_max_rps: rudder servo slew limit, rad/s.
        inversion: search settings of the torque -> rudder inversion.
        leeway_enabled: correct the heading command for leeway (eq. 17-18).
        leeway_max_rad: limit of the leeway correction, rad.
        leeway_min_speed_mps: no leeway correction below this surge speed, m/s.
        leeway_filter_s: low-pass time constant of the leeway correction, s (0 = none).
        heel_rudder_area: evaluate the model with the heel-dependent rudder area (eq. 39);
            sets the model's own ``heel_rudder_area`` flag, the one the simulator uses.
        shaping: rudder command shaping (deadband, energy-budget rate limit, response;
            :mod:`shaping`). While it is on, the yaw-acceleration feed-forward acts only
            while the desired yaw rate is slew-limited (a planned ramp), not on every
            change of a noisy desired rate.
    """

    mode: str = "yaw_rate_cascade"
    heading_pid: PidGains = field(default_factory=_default_heading_pid)
    yaw_rate_pid: PidGains = field(default_factory=_default_yaw_rate_pid)
    old_pid: PidGains = field(default_factory=_default_old_pid)
    yaw_rate_max_rps: float = 0.2
    yaw_accel_max_rps2: float = 0.3
    yaw_accel_feedforward: bool = True
    servo_lag_tolerance_rad: float = 1.0 * DEG
    yaw_rate_prediction: bool = True
    torque_max_nm: float = 2000.0
    limit_rad: float = 0.52
    rate_max_rps: float = 40.0 * DEG
    inversion: InversionSettings = field(default_factory=InversionSettings)
    leeway_enabled: bool = True
    leeway_max_rad: float = 15.0 * DEG
    leeway_min_speed_mps: float = 0.3
    leeway_filter_s: float = 5.0
    heel_rudder_area: bool = True
    shaping: ShapingConfig = field(default_factory=ShapingConfig)

    def __post_init__(self) -> None:
        if self.mode not in RUDDER_MODES:
            raise ControlConfigError(f"rudder mode {self.mode!r} not one of {RUDDER_MODES}")
        if not 0.0 < self.yaw_rate_max_rps <= 2.0:
            raise ControlConfigError("rudder yaw_rate_max_rps must lie in (0, 2]")
        if not 0.0 < self.yaw_accel_max_rps2 <= 20.0:
            raise ControlConfigError("rudder yaw_accel_max_rps2 must lie in (0, 20]")
        if not 0.0 < self.servo_lag_tolerance_rad <= 0.5:
            raise ControlConfigError("rudder servo_lag_tolerance_rad must lie in (0, 0.5]")
        if not self.torque_max_nm > 0.0:
            raise ControlConfigError("rudder torque_max_nm must be > 0")
        if not 0.0 < self.limit_rad <= math.pi / 2:
            raise ControlConfigError("rudder limit_rad must lie in (0, pi/2]")
        if not self.rate_max_rps > 0.0:
            raise ControlConfigError("rudder rate_max_rps must be > 0")
        if not 0.0 <= self.leeway_max_rad <= math.pi / 4:
            raise ControlConfigError("rudder leeway_max_rad must lie in [0, pi/4]")
        if self.leeway_min_speed_mps < 0.0 or self.leeway_filter_s < 0.0:
            raise ControlConfigError("rudder leeway_min_speed_mps and leeway_filter_s must be >= 0")
        # the loop limits are owned by the named fields; keep the PIDs consistent
        object.__setattr__(
            self,
            "heading_pid",
            replace(
                self.heading_pid,
                output_min=-self.yaw_rate_max_rps,
                output_max=self.yaw_rate_max_rps,
                angle_error=True,
            ),
        )
        object.__setattr__(
            self,
            "yaw_rate_pid",
            replace(
                self.yaw_rate_pid,
                output_min=-self.torque_max_nm,
                output_max=self.torque_max_nm,
                angle_error=False,
            ),
        )
        object.__setattr__(
            self,
            "old_pid",
            replace(self.old_pid, output_min=-self.limit_rad, output_max=self.limit_rad, angle_error=True),
        )


@dataclass(frozen=True)
class RudderInputs:
    """What the rudder controller sees at one step.

    heading_cmd: desired heading, compass rad (NaN = hold the current heading).
    heading: measured heading, compass rad. yaw_rate: IMU yaw rate, rad/s.
    heel: rad (+ = starboard down). surge, sway: body-frame speeds, m/s (through the water
    when known, else over ground). sail: current boom angle, rad.
    env: the wind the model should assume (true wind estimated from apparent wind).
    yaw_rate_cmd: direct desired yaw rate, rad/s, bypassing PID 1 (tuning, reverse spiral);
    NaN = use PID 1.
    blocked: {side: stuck angle rad} from the health monitor.
    rudder_left_measured, rudder_right_measured: servo feedback, rad (NaN = unknown): a
    rudder still far from its last command counts as saturated for the anti-windup.
    """

    heading_cmd: float
    heading: float
    yaw_rate: float
    heel: float
    surge: float
    sway: float
    sail: float
    env: Environment
    yaw_rate_cmd: float = math.nan
    blocked: dict[str, float] = field(default_factory=dict)
    heave: float = 0.0
    rudder_left_measured: float = math.nan
    rudder_right_measured: float = math.nan


@dataclass(frozen=True)
class RudderDecision:
    """Output of one rudder step (rad, rad/s, N·m)."""

    rudder_left: float
    rudder_right: float
    heading_cmd_corrected: float
    leeway_correction: float
    heading_error: float
    yaw_rate_desired: float
    torque_desired: float
    torque_achieved: float
    solver_case: str
    solver_iterations: int
    solver_calls: int
    rudder_target: float
    saturation: int
    solver_residual: float = math.nan  # N m, model moment at rudder_target minus desired


def _body_state(inp: RudderInputs) -> BoatState:
    """The model state the rudder step evaluates (position 0, heel 0 when unknown)."""
    heel = 0.0 if math.isnan(inp.heel) else inp.heel
    return BoatState(0.0, 0.0, inp.heading, inp.surge, inp.sway, inp.yaw_rate, heel)


class _HeadingTarget(NamedTuple):
    """The heading to steer (compass rad, leeway-corrected), the leeway correction and the
    heading error (rad, (-pi, pi])."""

    heading: float
    leeway: float
    error: float


class RudderController:
    """Both rudder controllers behind one interface, switchable by ``config.mode``.

    Holds the PIDs, the rate limiter state and the leeway filter. ``set_config`` swaps
    gains and limits at run time (the PIDs keep their integrators, re-clamped).
    """

    def __init__(self, params: BoatParams, config: RudderConfig = RudderConfig()) -> None:
        self._base_params = params
        self.config = config
        self.heading_pid = Pid(config.heading_pid)
        self.yaw_rate_pid = Pid(config.yaw_rate_pid)
        self.old_pid = Pid(config.old_pid)
        self._apply_params()
        self._prev: dict[str, float] = {}
        self._budget = {s: TravelBudget() for s in SIDES}
        self._leeway = 0.0
        self._hold_heading: float | None = None
        self._r_des: float | None = None
        self.last: RudderDecision | None = None

    def _apply_params(self) -> None:
        # eq. 39 is the model's own function, switched through its flag
        self.params = replace(self._base_params, heel_rudder_area=self.config.heel_rudder_area)

    def set_config(self, config: RudderConfig) -> None:
        """Apply new parameters at once; switching mode resets the newly active loops."""
        old_mode = self.config.mode
        self.config = config
        self.heading_pid.set_gains(config.heading_pid)
        self.yaw_rate_pid.set_gains(config.yaw_rate_pid)
        self.old_pid.set_gains(config.old_pid)
        self._apply_params()
        if config.mode != old_mode:
            self._r_des = None
            self.heading_pid.reset()
            self.yaw_rate_pid.reset()
            self.old_pid.reset()

    def set_params(self, params: BoatParams) -> None:
        """Swap the boat model parameters (the eq. 39 flag still follows the config)."""
        self._base_params = params
        self._apply_params()

    def reset(self, rudder_left: float = math.nan, rudder_right: float = math.nan) -> None:
        """Clear integrators, filters and the rate limiter (seeded with measured angles)."""
        self.heading_pid.reset()
        self.yaw_rate_pid.reset()
        self.old_pid.reset()
        self._prev = {k: v for k, v in (("left", rudder_left), ("right", rudder_right)) if not math.isnan(v)}
        for budget in self._budget.values():
            budget.reset()
        self._leeway = 0.0
        self._hold_heading = None
        self._r_des = None
        self.last = None

    def budget_fill(self) -> float:
        """Share (0..1) of the rudder travel budget still held: the emptier servo's bucket."""
        return min(b.fill(self.config.shaping) for b in self._budget.values())

    def _rate_limit(
        self, side: str, target: float, dt: float, deadband: float = 0.0, rate_rps: float = math.inf
    ) -> float:
        """The command sent to one servo, rad: ``target`` within the travel limits, held
        within ``deadband`` of the last command, slewed at most min(``rate_rps``, the servo
        limit)."""
        cfg = self.config
        lim = min(cfg.limit_rad, self.params.rudder_limit_rad)
        target = min(max(target, -lim), lim)
        prev = self._prev.get(side, target)
        out = shape_step(target, prev, deadband, min(cfg.rate_max_rps, rate_rps), dt)
        # the travel limit wins over the slew limit (e.g. right after the limit was reduced)
        out = min(max(out, -lim), lim)
        self._prev[side] = out
        return out

    def safe(self, heading: float, dt: float) -> RudderDecision:
        """Fail-safe step: rudders centred (rate-limited), loops reset; rad."""
        self.heading_pid.reset()
        self.yaw_rate_pid.reset()
        self.old_pid.reset()
        self._r_des = None
        self._hold_heading = None
        left = self._rate_limit("left", 0.0, dt)
        right = self._rate_limit("right", 0.0, dt)
        dec = RudderDecision(
            left, right, math.nan, 0.0, math.nan, math.nan, math.nan, math.nan, "none", 0, 0, 0.0, 0
        )
        self.last = dec
        return dec

    def update(self, inp: RudderInputs, dt: float, t: float = 0.0) -> RudderDecision:
        """One control step of ``dt`` seconds at time ``t``; see the module docstring.

        The heading target (with leeway) is common to both controllers; ``config.mode``
        then picks the strategy: :meth:`_heading_pid_step` (the old heading-error PID) or
        :meth:`_cascade_step` (yaw-rate cascade and model inversion).

        Raises ControlError for dt <= 0 or a NaN heading / yaw rate.
        """
        if not dt > 0.0:
            raise ControlError(f"rudder dt must be > 0, got {dt}")
        if math.isnan(inp.heading) or math.isnan(inp.yaw_rate):
            raise ControlError("rudder controller needs heading and yaw_rate (got NaN)")
        target = self._heading_target(inp, dt)
        blocked = {s: a for s, a in inp.blocked.items() if s in SIDES and not math.isnan(a)}
        working = [s for s in SIDES if s not in blocked]
        if self.config.mode == "heading_pid":
            dec = self._heading_pid_step(inp, target, blocked, working, dt)
        else:
            dec = self._cascade_step(inp, target, blocked, working, dt, t)
        self.last = dec
        return dec

    def _heading_target(self, inp: RudderInputs, dt: float) -> _HeadingTarget:
        """The heading to steer (the command, or the present heading held while nothing is
        commanded) corrected by the filtered leeway (eq. 17-18), and its error, rad."""
        cfg = self.config
        if math.isnan(inp.heading_cmd):
            if self._hold_heading is None:
                self._hold_heading = inp.heading
            heading_cmd = self._hold_heading
        else:
            self._hold_heading = None
            heading_cmd = inp.heading_cmd
        raw_leeway = 0.0
        if cfg.leeway_enabled:
            raw_leeway = leeway_correction(
                inp.surge,
                inp.sway,
                inp.heel,
                inp.heave,
                max_rad=cfg.leeway_max_rad,
                min_speed_mps=cfg.leeway_min_speed_mps,
            )
        if cfg.leeway_filter_s > 0.0:
            self._leeway += dt / (cfg.leeway_filter_s + dt) * (raw_leeway - self._leeway)
        else:
            self._leeway = raw_leeway
        leeway = self._leeway if cfg.leeway_enabled else 0.0
        heading_opt = wrap_2pi(heading_cmd + leeway)
        return _HeadingTarget(heading_opt, leeway, wrap_pi(heading_opt - inp.heading))

    def _commands(
        self, angle: float, blocked: dict[str, float], working: list[str], dt: float, state: BoatState
    ) -> tuple[dict[str, float], dict[str, float]]:
        """(commands, commands without the deadband), rad: ``angle`` for the working rudders,
        shaped (:mod:`shaping`) when that is on, and rate-limited; the stuck angle for a
        blocked one (so its command follows where it is). The anti-windup looks at the
        second: a rudder resting in the deadband is not a saturated one."""
        sh = self.config.shaping
        unheld: dict[str, float] = {}
        cmds: dict[str, float] = {}
        for s in working:
            if not sh.enabled:
                cmds[s] = unheld[s] = self._rate_limit(s, angle, dt)
                continue
            prev = self._prev.get(s, angle)
            moment = hinge_moment(self.params, state, prev, s)
            rate = budget_rate_limit(sh, moment, self.params.servo_gear_efficiency, len(working))
            # the travel budget: never more in one step than its bucket holds
            rate = min(rate, self._budget[s].allowance(sh, dt) / dt)
            lim = min(self.config.limit_rad, self.params.rudder_limit_rad)
            target = min(max(angle, -lim), lim)
            unheld[s] = shape_step(target, prev, 0.0, min(self.config.rate_max_rps, rate), dt)
            cmds[s] = self._rate_limit(s, angle, dt, response_curve(sh).deadband_rad, rate)
            self._budget[s].spend(cmds[s] - prev)
        for s, a in blocked.items():
            cmds[s] = unheld[s] = self._rate_limit(s, a, dt)
        return cmds, unheld

    def _heading_pid_step(
        self,
        inp: RudderInputs,
        target: _HeadingTarget,
        blocked: dict[str, float],
        working: list[str],
        dt: float,
    ) -> RudderDecision:
        """The old controller (ch. 3.2): one PID from heading error straight to rudder angle."""
        angle = self.old_pid.update(target.heading, inp.heading, dt, measurement_rate=inp.yaw_rate)
        cmds, unheld = self._commands(angle, blocked, working, dt, _body_state(inp))
        sat = 0
        if working and abs(unheld[working[0]] - angle) > 1e-12:
            sat = 1 if angle > unheld[working[0]] else -1
        return RudderDecision(
            cmds["left"],
            cmds["right"],
            target.heading,
            target.leeway,
            target.error,
            math.nan,
            math.nan,
            math.nan,
            "none",
            0,
            0,
            angle,
            sat,
        )

    def _cascade_step(
        self,
        inp: RudderInputs,
        target: _HeadingTarget,
        blocked: dict[str, float],
        working: list[str],
        dt: float,
        t: float,
    ) -> RudderDecision:
        """The new controller (ch. 4.3, fig. 25): PID 1 heading -> desired yaw rate, PID 2
        yaw rate -> desired torque, the model inversion torque -> rudder angle."""
        cfg = self.config
        lim = min(cfg.limit_rad, self.params.rudder_limit_rad)
        sat_prev = self._downstream_saturation(inp, working)
        r_des, ff = self._desired_yaw_rate(inp, target.heading, dt, sat_prev)
        state = _body_state(inp)
        sail = 0.0 if math.isnan(inp.sail) else inp.sail
        r_meas = self._predicted_yaw_rate(inp, state, sail, blocked, dt, t)
        torque = self.yaw_rate_pid.update(r_des, r_meas, dt, feedforward=ff, downstream_saturation=sat_prev)
        inv = invert_rudder_torque(
            self.params,
            state,
            inp.env,
            sail,
            torque,
            t=t,
            limits=(-lim, lim),
            blocked=blocked,
            settings=cfg.inversion,
        )
        cmds, unheld = self._commands(inv.angle, blocked, working, dt, state)
        # torque the commanded (limited, rate-limited) rudders really give, a rudder resting
        # in the deadband taken where it would have gone (that is no saturation)
        if working:
            achieved = inv.moment_without_rudders + sum(
                rudder_moment(self.params, state, inp.env, unheld[s], s, t) for s in working
            )
        else:
            achieved = inv.torque_achieved
        residual = torque - achieved
        tol = 1e-6 * max(1.0, abs(torque)) + 1e-3
        sat = 0 if abs(residual) <= tol else (1 if residual > 0.0 else -1)
        return RudderDecision(
            cmds["left"],
            cmds["right"],
            target.heading,
            target.leeway,
            target.error,
            r_des,
            torque,
            achieved,
            inv.case,
            inv.iterations,
            inv.function_calls,
            inv.angle,
            sat,
            inv.torque_achieved - inv.torque_cmd,
        )

    def _downstream_saturation(self, inp: RudderInputs, working: list[str]) -> int:
        """Anti-windup direction (+1/-1, 0 = none): both integrators stop in the direction
        the rudders cannot follow, whether limited (previous step's torque shortfall) or
        still travelling (servo lag/slew: feedback behind the last command)."""
        last = self.last
        sat_prev = last.saturation if last is not None else 0
        if sat_prev == 0 and last is not None:
            lag = 0.0
            for side, meas in (("left", inp.rudder_left_measured), ("right", inp.rudder_right_measured)):
                if side in working and not math.isnan(meas):
                    prev_cmd = last.rudder_left if side == "left" else last.rudder_right
                    lag += prev_cmd - meas
            if abs(lag) > self.config.servo_lag_tolerance_rad * max(1, len(working)):
                sat_prev = 1 if lag > 0.0 else -1
        return sat_prev

    def _desired_yaw_rate(
        self, inp: RudderInputs, heading_opt: float, dt: float, sat_prev: int
    ) -> tuple[float, float]:
        """(desired yaw rate rad/s, yaw-acceleration feed-forward N m): PID 1's output or
        the commanded yaw rate, clamped and slew-limited (from the measured rate after a
        reset)."""
        cfg = self.config
        if math.isnan(inp.yaw_rate_cmd):
            r_raw = self.heading_pid.update(
                heading_opt, inp.heading, dt, measurement_rate=inp.yaw_rate, downstream_saturation=sat_prev
            )
        else:
            r_raw = min(max(inp.yaw_rate_cmd, -cfg.yaw_rate_max_rps), cfg.yaw_rate_max_rps)
        r_prev = self._r_des if self._r_des is not None else inp.yaw_rate
        max_step = cfg.yaw_accel_max_rps2 * dt
        r_des = min(max(r_raw, r_prev - max_step), r_prev + max_step)
        ramping = r_des != r_raw
        r_des = min(max(r_des, -cfg.yaw_rate_max_rps), cfg.yaw_rate_max_rps)
        # feed-forward of the planned yaw acceleration (I_z * d r*/dt): a yaw-rate ramp
        # then needs no integral action, which would overshoot at the ramp's end. With the
        # shaping on only a ramp is fed forward: differencing every step's desired rate
        # would turn its noise into torque steps of I_z / dt times it.
        ff = 0.0
        planned = ramping or not cfg.shaping.enabled
        if cfg.yaw_accel_feedforward and self._r_des is not None and planned:
            ff = self.params.inertia_z_kgm2 * (r_des - self._r_des) / dt
        self._r_des = r_des
        return r_des, ff

    def _predicted_yaw_rate(
        self,
        inp: RudderInputs,
        state: BoatState,
        sail: float,
        blocked: dict[str, float],
        dt: float,
        t: float,
    ) -> float:
        """The yaw rate PID 2 regulates, rad/s: the measured one, or its one-period
        prediction (eq. 26 with the measured rudders) -- the new command only acts after
        the servos move."""
        if not self.config.yaw_rate_prediction:
            return inp.yaw_rate
        meas = {"left": inp.rudder_left_measured, "right": inp.rudder_right_measured}
        meas.update(blocked)
        if any(math.isnan(a) for a in meas.values()):
            return inp.yaw_rate
        n_now = moment_without_rudders(self.params, state, inp.env, sail, t) + sum(
            rudder_moment(self.params, state, inp.env, a, side, t) for side, a in meas.items()
        )
        return inp.yaw_rate + n_now / self.params.inertia_z_kgm2 * dt
