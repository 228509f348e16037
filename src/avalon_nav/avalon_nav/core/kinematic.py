"""A kinematic sailboat for fast closed-loop checks of the navigation cores.

Not the simulator (``avalon_sim`` integrates the full dynamics of eq. 15-16): heading follows
the command with a first-order response and a turn-rate limit that shrinks without
steerage way; speed relaxes towards the polar speed of the present true wind angle, so a
tack through the no-go zone costs speed, and a boat stopped head to wind slowly falls off.
Local NED frame, metres, seconds, compass radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from avalon_common.core.angles import signed_diff, wrap_2pi

from .sailing import PolarLike


@dataclass
class KinematicBoat:
    """State ``x``/``y`` NED m, ``heading`` rad, ``speed`` m/s through the water (= over
    ground: no current, no leeway). Parameters: heading time constant ``heading_tau_s``,
    ``max_turn_rate_rad_s``, speed time constant ``speed_tau_s``, ``steerage_speed_mps``
    (turn rate scales down below it to ``min_turn_fraction``), ``fall_off_rate_rad_s`` (bow
    falling away from the wind when stopped inside the no-go zone)."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    speed: float = 0.0
    heading_tau_s: float = 2.5
    max_turn_rate_rad_s: float = 0.15
    speed_tau_s: float = 8.0
    steerage_speed_mps: float = 0.6
    min_turn_fraction: float = 0.25
    fall_off_rate_rad_s: float = 0.03

    def step(self, heading_cmd: float, dt: float, twd: float, tws: float, polar: PolarLike) -> None:
        """Advance ``dt`` s steering for ``heading_cmd`` (rad) in the true wind ``twd``/``tws``."""
        frac = min(1.0, max(self.speed / self.steerage_speed_mps, self.min_turn_fraction))
        rate_max = self.max_turn_rate_rad_s * frac
        err = signed_diff(heading_cmd, self.heading) if math.isfinite(heading_cmd) else 0.0
        rate = max(-rate_max, min(rate_max, err / self.heading_tau_s))
        rel = signed_diff(twd, self.heading)  # wind from starboard > 0
        if abs(rel) < polar.no_go_angle(tws) and self.speed < self.steerage_speed_mps:
            # Stopped head to wind: the bow is pushed away from the wind (to port if the
            # wind is on the starboard bow), slowly.
            rate += -math.copysign(self.fall_off_rate_rad_s, rel if rel != 0.0 else 1.0) * (
                1.0 - self.speed / self.steerage_speed_mps
            )
        self.heading = wrap_2pi(self.heading + rate * dt)
        target = polar.speed(abs(signed_diff(twd, self.heading)), tws)
        self.speed += (target - self.speed) * (1.0 - math.exp(-dt / self.speed_tau_s))
        self.x += self.speed * math.cos(self.heading) * dt
        self.y += self.speed * math.sin(self.heading) * dt

    @property
    def velocity(self) -> tuple:
        """NED velocity (m/s)."""
        return self.speed * math.cos(self.heading), self.speed * math.sin(self.heading)


__all__ = ["KinematicBoat"]
