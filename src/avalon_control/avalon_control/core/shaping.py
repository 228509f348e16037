"""Rudder command shaping: spend servo effort where it pays.

Four pieces between the controller's rudder angle and the servo:

* a deadband on the rudder change: a new angle closer than ``deadband`` to the last command
  is not sent (the rudder rests instead of following every small correction);
* a rate limit from an energy budget: ``energy_budget_wh_per_day`` of steering work (above
  the servos' idle draw, all servos together) affords each servo a mean mechanical power
  ``P = budget / 24 h / n_servos * efficiency``; at the present hinge moment ``M``
  (:func:`avalon_common.core.servo_power.hinge_moment`, floored at
  ``hinge_moment_floor_nm``) that is a mean rudder speed ``P / M``, and the rate limit is
  ``peak_factor`` times it (a rudder must be able to move faster than its mean);
* a rudder travel budget (:class:`TravelBudget`, a leaky bucket): each servo may travel
  ``travel_budget_rps`` on average, with a reserve of ``travel_burst_s`` seconds of it for a
  manoeuvre; a step never moves the rudder further than the bucket holds, so over any
  window of ``T`` seconds the travel is at most ``rate * (T + travel_burst_s)``. While the
  bucket runs low the wave passthrough falls with its fill (:func:`budget_passthrough`):
  the loops first stop chasing the waves, and only an LF demand beyond the budget meets the
  hard limit;
* one ``response`` setting, 1 (calm: least effort) .. 9 (tight: most accurate), as
  commercial autopilots have. With ``s = (response - 1) / 8`` it sets, along this curve:

  ====================  ==================================================================
  wave passthrough      ``passthrough_min + (passthrough_max - passthrough_min) * s``: the
                        share of the wave filter's estimated wave-frequency (WF) motion the
                        rudder loops still see (0: they steer the low-frequency motion
                        alone and let the boat yaw with the waves; 1: they fight the waves
                        too, the filter then only removes sensor noise), times a sea
                        factor falling linearly from 1 to 0 as the estimated WF yaw-rate
                        RMS grows from ``sea_rate_lo_rps`` to ``sea_rate_hi_rps``
                        (:func:`sea_factor`): in a sea that yaws the boat more than its
                        rudders can correct, fighting the waves only costs control
  deadband              ``deadband_max_rad * (1 - s)`` (linear to 0 at response 9)
  rate-limit factor     ``peak_factor_min + (peak_factor_max - peak_factor_min) * s``
  wave-filter bandwidth ``lf_accel_std_rps2 * bandwidth_scale_min * (max/min)**s``
                        (geometric: each step of response multiplies the LF bandwidth)
  travel budget         ``travel_budget_min_rps * (max/min)**s`` (geometric; with the
                        defaults 90, 156, 270, 468, 810 deg/min at response 1, 3, 5, 7, 9)
  ====================  ==================================================================

  Every quantity grows (passthrough, bandwidth, rate) or shrinks (deadband) monotonically with
  ``response``: higher response, more rudder effort, tighter heading.

Angles rad, rates rad/s, moments N·m, energy Wh, power W.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from .errors import ControlConfigError

DEG = math.pi / 180.0
RESPONSE_MIN = 1.0
RESPONSE_MAX = 9.0
HOURS_PER_DAY = 24.0


@dataclass(frozen=True)
class ShapingConfig:
    """Rudder shaping settings (see the module docstring).

    Attributes:
        enabled: shape the rudder command (off = the controller's angle goes to the servo
            rate limit as it is, and the yaw-acceleration feed-forward acts at every step).
        response: 1 (least effort) .. 9 (most accurate).
        passthrough_min, passthrough_max: share of the estimated WF motion the rudder loops
            see at response 1 and 9 (0..1).
        sea_rate_lo_rps, sea_rate_hi_rps: WF yaw-rate RMS (rad/s) where the passthrough
            starts to fall and where it reaches 0.
        deadband_max_rad: deadband on the rudder change at response 1, rad.
        energy_budget_wh_per_day: steering work above idle afforded, all servos, Wh/day.
        peak_factor_min, peak_factor_max: rate limit over the budget's mean rudder speed at
            response 1 and 9.
        bandwidth_scale_min, bandwidth_scale_max: factor on the wave filter's LF bandwidth
            (``lf_accel_std_rps2``) at response 1 and 9.
        hinge_moment_floor_nm: the rate limit takes at least this hinge moment, N·m (no
            infinite rate at zero angle of attack).
        travel_budget_min_rps, travel_budget_max_rps: mean rudder travel afforded each servo
            at response 1 and 9, rad/s.
        travel_burst_s: the travel budget's reserve (bucket capacity), seconds of budget.
    """

    enabled: bool = True
    response: float = 5.0
    passthrough_min: float = 0.0
    passthrough_max: float = 1.0
    sea_rate_lo_rps: float = 7.0 * DEG
    sea_rate_hi_rps: float = 10.0 * DEG
    deadband_max_rad: float = 1.0 * DEG
    energy_budget_wh_per_day: float = 10.0
    peak_factor_min: float = 2.0
    peak_factor_max: float = 10.0
    bandwidth_scale_min: float = 0.5
    bandwidth_scale_max: float = 2.0
    hinge_moment_floor_nm: float = 0.5
    travel_budget_min_rps: float = 90.0 * DEG / 60.0
    travel_budget_max_rps: float = 810.0 * DEG / 60.0
    travel_burst_s: float = 20.0

    def __post_init__(self) -> None:
        if not RESPONSE_MIN <= self.response <= RESPONSE_MAX:
            raise ControlConfigError(f"shaping response must lie in [{RESPONSE_MIN:g}, {RESPONSE_MAX:g}]")
        if not 0.0 <= self.passthrough_min <= self.passthrough_max <= 1.0:
            raise ControlConfigError("shaping needs 0 <= passthrough_min <= passthrough_max <= 1")
        if not 0.0 < self.sea_rate_lo_rps < self.sea_rate_hi_rps:
            raise ControlConfigError("shaping needs 0 < sea_rate_lo_rps < sea_rate_hi_rps")
        if not 0.0 <= self.deadband_max_rad <= 0.2:
            raise ControlConfigError("shaping deadband_max_rad must lie in [0, 0.2]")
        if not self.energy_budget_wh_per_day > 0.0:
            raise ControlConfigError("shaping energy_budget_wh_per_day must be > 0")
        if not 0.0 < self.peak_factor_min <= self.peak_factor_max:
            raise ControlConfigError("shaping needs 0 < peak_factor_min <= peak_factor_max")
        if not 0.0 < self.bandwidth_scale_min <= self.bandwidth_scale_max:
            raise ControlConfigError("shaping needs 0 < bandwidth_scale_min <= bandwidth_scale_max")
        if not self.hinge_moment_floor_nm > 0.0:
            raise ControlConfigError("shaping hinge_moment_floor_nm must be > 0")
        if not 0.0 < self.travel_budget_min_rps <= self.travel_budget_max_rps:
            raise ControlConfigError("shaping needs 0 < travel_budget_min_rps <= travel_budget_max_rps")
        if not self.travel_burst_s > 0.0:
            raise ControlConfigError("shaping travel_burst_s must be > 0")


@dataclass(frozen=True)
class ResponseCurve:
    """What one response setting means: share of the WF motion steered, deadband (rad),
    rate-limit factor over the budget's mean rudder speed, factor on the wave filter's LF
    bandwidth, mean rudder travel afforded each servo (rad/s)."""

    wave_passthrough: float
    deadband_rad: float
    peak_factor: float
    bandwidth_scale: float
    travel_budget_rps: float


@functools.lru_cache(maxsize=64)
def response_curve(cfg: ShapingConfig) -> ResponseCurve:
    """The documented curve (module docstring) at ``cfg.response``."""
    s = (cfg.response - RESPONSE_MIN) / (RESPONSE_MAX - RESPONSE_MIN)
    return ResponseCurve(
        cfg.passthrough_min + (cfg.passthrough_max - cfg.passthrough_min) * s,
        cfg.deadband_max_rad * (1.0 - s),
        cfg.peak_factor_min + (cfg.peak_factor_max - cfg.peak_factor_min) * s,
        cfg.bandwidth_scale_min * (cfg.bandwidth_scale_max / cfg.bandwidth_scale_min) ** s,
        cfg.travel_budget_min_rps * (cfg.travel_budget_max_rps / cfg.travel_budget_min_rps) ** s,
    )


def sea_factor(cfg: ShapingConfig, wave_yaw_rate_rms: float) -> float:
    """Factor (0..1) on the wave passthrough at the estimated WF yaw-rate RMS (rad/s): 1 up
    to ``sea_rate_lo_rps``, linear to 0 at ``sea_rate_hi_rps``."""
    if not math.isfinite(wave_yaw_rate_rms):
        return 1.0
    f = (cfg.sea_rate_hi_rps - wave_yaw_rate_rms) / (cfg.sea_rate_hi_rps - cfg.sea_rate_lo_rps)
    return min(max(f, 0.0), 1.0)


def budget_rate_limit(
    cfg: ShapingConfig, hinge_moment_nm: float, gear_efficiency: float, n_servos: int = 2
) -> float:
    """Rudder rate limit, rad/s, that the energy budget affords one of ``n_servos`` servos at
    the hinge moment ``hinge_moment_nm`` (N·m), with the response's peak factor."""
    p_mech = cfg.energy_budget_wh_per_day / HOURS_PER_DAY / max(n_servos, 1) * gear_efficiency
    moment = max(abs(hinge_moment_nm), cfg.hinge_moment_floor_nm) if math.isfinite(hinge_moment_nm) else 0.0
    if moment <= 0.0:
        moment = cfg.hinge_moment_floor_nm
    return response_curve(cfg).peak_factor * p_mech / moment


def shape_step(target: float, previous: float, deadband: float, rate_limit: float, dt: float) -> float:
    """The next rudder command, rad: ``previous`` while ``target`` lies within ``deadband``
    of it, else ``target`` moved towards at most ``rate_limit * dt``."""
    if abs(target - previous) < deadband:
        return previous
    step = rate_limit * dt
    return min(max(target, previous - step), previous + step)


class TravelBudget:
    """Leaky-bucket rudder travel budget of one servo (module docstring).

    The bucket holds at most ``rate * burst_s`` rad of travel and refills at ``rate`` rad/s;
    :meth:`allowance` is what the next step may move, :meth:`spend` takes the step's travel.
    It starts full.
    """

    def __init__(self) -> None:
        self._level: float | None = None  # rad; None = full at the next step

    def fill(self, cfg: ShapingConfig) -> float:
        """Share of the bucket still held (0..1; 1 before the first step)."""
        cap = _capacity(cfg)
        return 1.0 if self._level is None else min(max(self._level / cap, 0.0), 1.0)

    def allowance(self, cfg: ShapingConfig, dt: float) -> float:
        """Travel (rad) the step of ``dt`` seconds may spend: the bucket refilled for it."""
        cap = _capacity(cfg)
        level = cap if self._level is None else self._level
        self._level = min(cap, level + response_curve(cfg).travel_budget_rps * dt)
        return self._level

    def spend(self, travel_rad: float) -> None:
        """Take ``|travel_rad|`` out of the bucket (after :meth:`allowance`)."""
        if self._level is not None:
            self._level = max(self._level - abs(travel_rad), 0.0)

    def reset(self) -> None:
        """Full again."""
        self._level = None


def _capacity(cfg: ShapingConfig) -> float:
    return response_curve(cfg).travel_budget_rps * cfg.travel_burst_s


def budget_passthrough(passthrough: float, fill: float) -> float:
    """The wave passthrough (0..1) with the travel budget's bucket ``fill`` (0..1) left: the
    share falls linearly with the fill, so a budget being spent faster than it refills first
    stops the chase of the waves."""
    return passthrough * min(max(fill, 0.0), 1.0)
