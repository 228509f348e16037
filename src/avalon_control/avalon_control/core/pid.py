"""A discrete PID controller for the sailor's cascades.

Features the rudder cascade needs (thesis ch. 3.2 and 4.3):

* derivative on the measurement (no derivative kick on set-point steps), optionally fed
  with a measured rate (e.g. the IMU yaw rate for a heading loop) instead of a finite
  difference;
* a first-order low-pass filter on the derivative term;
* output limits;
* anti-windup: the integral term is bounded, and either integrated conditionally
  ("clamp": it stops integrating while the output or a downstream actuator is saturated in
  the direction the error pushes) or by back-calculation (the integrator is pulled back by
  the difference between the saturated and the unsaturated output);
* wrapped angle errors for heading loops;
* gains that may change at run time without a bump: the integral is stored as its
  contribution to the output, so changing ``ki`` does not step the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from avalon_common.core.angles import wrap_pi

from .errors import ControlConfigError

ANTI_WINDUP_MODES = ("clamp", "back_calculation")


@dataclass(frozen=True)
class PidGains:
    """Gains and limits of one PID loop.

    Units follow the loop: for a heading loop ``kp`` is (output unit)/rad, ``ki`` is
    (output unit)/(rad*s), ``kd`` is (output unit)*s/rad.

    Attributes:
        kp: proportional gain.
        ki: integral gain.
        kd: derivative gain.
        output_min: lower output limit.
        output_max: upper output limit.
        integral_limit: bound on |integral term| in output units (inf = only the output limits).
        derivative_on_measurement: differentiate -measurement instead of the error.
        derivative_filter_s: time constant of the derivative low-pass, s (0 = unfiltered).
        angle_error: wrap the error (and measurement differences) to (-pi, pi].
        anti_windup: "clamp" (conditional integration) or "back_calculation".
        tracking_time_s: back-calculation time constant, s (how fast the integrator unwinds).
    """

    kp: float = 1.0
    ki: float = 0.0
    kd: float = 0.0
    output_min: float = -math.inf
    output_max: float = math.inf
    integral_limit: float = math.inf
    derivative_on_measurement: bool = True
    derivative_filter_s: float = 0.0
    angle_error: bool = False
    anti_windup: str = "clamp"
    tracking_time_s: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "kp",
            "ki",
            "kd",
            "output_min",
            "output_max",
            "integral_limit",
            "derivative_filter_s",
            "tracking_time_s",
        ):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or math.isnan(value):
                raise ControlConfigError(f"PID {name} must be a number, got {value!r}")
        if self.output_min >= self.output_max:
            raise ControlConfigError(
                f"PID output_min {self.output_min} must be below output_max {self.output_max}"
            )
        if self.integral_limit < 0.0:
            raise ControlConfigError(f"PID integral_limit {self.integral_limit} must be >= 0")
        if self.derivative_filter_s < 0.0:
            raise ControlConfigError(f"PID derivative_filter_s {self.derivative_filter_s} must be >= 0")
        if self.tracking_time_s <= 0.0:
            raise ControlConfigError(f"PID tracking_time_s {self.tracking_time_s} must be > 0")
        if self.anti_windup not in ANTI_WINDUP_MODES:
            raise ControlConfigError(f"PID anti_windup {self.anti_windup!r} not one of {ANTI_WINDUP_MODES}")


@dataclass(frozen=True)
class PidTerms:
    """The terms of the last update, for status/diagnostics (output units)."""

    error: float
    p: float
    i: float
    d: float
    unsaturated: float
    output: float
    saturated: int  # +1 at the upper limit, -1 at the lower, 0 inside


class Pid:
    """Discrete PID with derivative filter, output limits and anti-windup.

    Call :meth:`update` once per control period. Gains can be changed at any time with
    :meth:`set_gains` (or the ``gains`` property); the integral state is kept (and
    re-clamped to the new limits).
    """

    def __init__(self, gains: PidGains) -> None:
        self._gains = gains
        self.integral = 0.0  # integral term in output units
        self._d_filtered = 0.0
        self._prev_error: float | None = None
        self._prev_measurement: float | None = None
        self.last: PidTerms | None = None

    @property
    def gains(self) -> PidGains:
        """Current gains."""
        return self._gains

    @gains.setter
    def gains(self, gains: PidGains) -> None:
        self.set_gains(gains)

    def set_gains(self, gains: PidGains | None = None, **changes: float | bool | str) -> None:
        """Replace the gains (whole, or single fields by keyword); takes effect next update.

        Raises ControlConfigError for unknown fields or invalid values.
        """
        new = gains if gains is not None else self._gains
        if changes:
            known = {f.name for f in fields(PidGains)}
            for key in changes:
                if key not in known:
                    raise ControlConfigError(f"unknown PID gain {key!r}")
            new = replace(new, **changes)  # type: ignore[arg-type]
        self._gains = new
        self.integral = self._clamp_integral(self.integral)

    def reset(self, integral: float = 0.0) -> None:
        """Forget the history (integral set to ``integral``, output units; derivative zeroed)."""
        self.integral = self._clamp_integral(integral)
        self._d_filtered = 0.0
        self._prev_error = None
        self._prev_measurement = None
        self.last = None

    def _clamp_integral(self, value: float) -> float:
        g = self._gains
        lim = g.integral_limit
        lo = max(-lim, g.output_min) if math.isfinite(g.output_min) else -lim
        hi = min(lim, g.output_max) if math.isfinite(g.output_max) else lim
        # an integral term beyond the output range can only wind up
        return min(max(value, lo), hi)

    def _diff(self, a: float, b: float) -> float:
        return wrap_pi(a - b) if self._gains.angle_error else a - b

    def update(
        self,
        setpoint: float,
        measurement: float,
        dt: float,
        *,
        measurement_rate: float | None = None,
        feedforward: float = 0.0,
        downstream_saturation: int = 0,
    ) -> float:
        """Advance the controller one step and return the limited output.

        Args:
            setpoint: desired value (loop units; rad for angle loops).
            measurement: measured value (same units).
            dt: time since the previous update, s (> 0).
            measurement_rate: measured d(measurement)/dt (units/s); when given and the
                derivative is on the measurement, it replaces the finite difference (e.g.
                the IMU yaw rate for a heading loop).
            feedforward: added to the output before limiting (output units).
            downstream_saturation: +1/-1 when a later stage (e.g. the rudder) cannot follow
                a larger/smaller output; the integrator then stops in that direction.

        Raises ControlConfigError for dt <= 0 or NaN inputs.
        """
        if not dt > 0.0:
            raise ControlConfigError(f"PID dt must be > 0, got {dt}")
        if math.isnan(setpoint) or math.isnan(measurement):
            raise ControlConfigError("PID setpoint or measurement is NaN")
        g = self._gains
        error = self._diff(setpoint, measurement)

        # derivative (of -measurement or of the error), low-pass filtered
        if g.derivative_on_measurement:
            if measurement_rate is not None and not math.isnan(measurement_rate):
                d_raw = -measurement_rate
            elif self._prev_measurement is None:
                d_raw = 0.0
            else:
                d_raw = -self._diff(measurement, self._prev_measurement) / dt
        else:
            d_raw = 0.0 if self._prev_error is None else (error - self._prev_error) / dt
        if g.derivative_filter_s > 0.0 and self._prev_measurement is not None:
            self._d_filtered += dt / (g.derivative_filter_s + dt) * (d_raw - self._d_filtered)
        else:
            self._d_filtered = d_raw
        self._prev_error = error
        self._prev_measurement = measurement

        p = g.kp * error
        d = g.kd * self._d_filtered
        # candidate integral (trapezoid-free forward Euler keeps it simple and causal)
        increment = g.ki * error * dt
        unsat_before = p + self.integral + d + feedforward
        out_before = min(max(unsat_before, g.output_min), g.output_max)
        if g.anti_windup == "clamp":
            sat_dir = downstream_saturation
            if unsat_before > g.output_max:
                sat_dir = 1
            elif unsat_before < g.output_min:
                sat_dir = -1
            # conditional integration: only integrate away from the saturated side
            if not (sat_dir > 0 and increment > 0.0) and not (sat_dir < 0 and increment < 0.0):
                self.integral = self._clamp_integral(self.integral + increment)
        else:
            # back-calculation: the tracking error (limited - unlimited) unwinds the integrator
            tracking = (out_before - unsat_before) * dt / g.tracking_time_s
            if downstream_saturation != 0 and increment * downstream_saturation > 0.0:
                increment = 0.0
            self.integral = self._clamp_integral(self.integral + increment + tracking)

        unsat = p + self.integral + d + feedforward
        out = min(max(unsat, g.output_min), g.output_max)
        saturated = 1 if unsat > g.output_max else (-1 if unsat < g.output_min else 0)
        self.last = PidTerms(
            error=error, p=p, i=self.integral, d=d, unsaturated=unsat, output=out, saturated=saturated
        )
        return out
