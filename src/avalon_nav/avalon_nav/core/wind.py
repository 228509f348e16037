"""True wind estimation from apparent wind, velocity over ground and heading.

The apparent wind (angle relative to the bow where it comes FROM, + = from starboard; speed
m/s) is turned into an air velocity in the local NED frame and the boat's velocity over
ground is added: the result is the true wind over ground (what a polar needs when there is
no current; with current it is the ground wind). Instantaneous estimates are noisy, and an
unaveraged wind makes tacking logic sail circles, so :class:`WindEstimator` averages them
over a time window: circular mean for the direction, arithmetic mean for the speed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from avalon_common.core.angles import circular_mean, wrap_2pi

# Below this ground speed a missing COG is harmless: the boat is (nearly) not moving.
_STATIONARY_SOG = 0.1


def true_wind(awa: float, aws: float, heading: float, cog: float, sog: float) -> tuple[float, float]:
    """Instantaneous true wind (direction FROM, compass rad [0, 2pi); speed m/s).

    ``awa`` rad relative to the bow (+ = from starboard), ``aws`` m/s, ``heading`` and
    ``cog`` compass rad, ``sog`` m/s. A NaN COG is accepted when ``sog`` < 0.1 m/s. Returns
    (NaN, NaN) when an input is unknown; the direction is NaN for a calm (speed < 1e-9).
    """
    if math.isnan(cog) and math.isfinite(sog) and sog < _STATIONARY_SOG:
        cog, sog = 0.0, 0.0
    vals = (awa, aws, heading, cog, sog)
    if not all(math.isfinite(v) for v in vals) or aws < 0.0 or sog < 0.0:
        return math.nan, math.nan
    src = heading + awa  # compass direction the apparent wind comes from
    ax, ay = -aws * math.cos(src), -aws * math.sin(src)  # air velocity relative to the boat
    tx, ty = ax + sog * math.cos(cog), ay + sog * math.sin(cog)
    tws = math.hypot(tx, ty)
    if tws < 1e-9:
        return math.nan, 0.0
    return float(wrap_2pi(math.atan2(-ty, -tx))), tws


@dataclass(frozen=True)
class WindEstimate:
    """Filtered true wind: ``twd`` compass rad (FROM), ``tws`` m/s, samples used, the window
    (s) and the speed spread (standard deviation, m/s). NaN when there are no samples."""

    twd: float
    tws: float
    n_samples: int
    window_s: float
    tws_std: float

    @property
    def valid(self) -> bool:
        """True when both direction and speed are known."""
        return math.isfinite(self.twd) and math.isfinite(self.tws)


@dataclass
class WindEstimator:
    """Sliding-window true wind filter.

    ``window_s``: averaging window in seconds (a parameter of the navigator node);
    ``min_direction_speed_mps``: samples slower than this contribute to the mean speed but
    not to the direction (the direction of a near calm is noise).
    """

    window_s: float = 20.0
    min_direction_speed_mps: float = 0.2
    rejected: int = 0
    _samples: deque[tuple[float, float, float]] = field(default_factory=deque, repr=False)

    def __post_init__(self) -> None:
        if not (self.window_s > 0.0 and math.isfinite(self.window_s)):
            raise ValueError(f"wind window_s must be > 0, got {self.window_s}")

    def reset(self) -> None:
        """Drop all samples."""
        self._samples.clear()

    def add(self, t: float, awa: float, aws: float, heading: float, cog: float, sog: float) -> bool:
        """Add one observation at time ``t`` (s); returns False (and counts it) if unusable."""
        twd, tws = true_wind(awa, aws, heading, cog, sog)
        if not math.isfinite(tws) or not math.isfinite(t):
            self.rejected += 1
            return False
        return self.add_true(t, twd, tws)

    def add_true(self, t: float, twd: float, tws: float) -> bool:
        """Add an already computed true wind sample (e.g. a sensor that reports true wind)."""
        if not (math.isfinite(t) and math.isfinite(tws)):
            self.rejected += 1
            return False
        self._samples.append((t, twd, tws))
        self._prune(t)
        return True

    def _prune(self, t: float) -> None:
        while self._samples and self._samples[0][0] < t - self.window_s:
            self._samples.popleft()

    def estimate(self, t: float | None = None) -> WindEstimate:
        """Mean over the samples within ``window_s`` before ``t`` (default: the newest)."""
        if t is not None:
            self._prune(t)
        if not self._samples:
            return WindEstimate(math.nan, math.nan, 0, self.window_s, math.nan)
        arr = np.asarray(self._samples, dtype=float)
        speeds = arr[:, 2]
        dirs = arr[:, 1]
        usable = np.isfinite(dirs) & (speeds >= self.min_direction_speed_mps)
        twd = circular_mean(dirs[usable]) if np.any(usable) else math.nan
        return WindEstimate(
            float(twd), float(np.mean(speeds)), len(arr), self.window_s, float(np.std(speeds))
        )


__all__ = ["true_wind", "WindEstimate", "WindEstimator"]
