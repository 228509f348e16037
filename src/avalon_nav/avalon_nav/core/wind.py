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

    The samples live in three growing numpy columns (time, direction, speed) with the
    window as a slice, so an estimate reduces contiguous arrays instead of converting a
    deque of tuples each time (the navigator asks at 5 Hz; the same values in the same
    order give the same means bit for bit).
    """

    window_s: float = 20.0
    min_direction_speed_mps: float = 0.2
    rejected: int = 0
    _t: np.ndarray = field(default_factory=lambda: np.empty(64), repr=False)
    _dir: np.ndarray = field(default_factory=lambda: np.empty(64), repr=False)
    _speed: np.ndarray = field(default_factory=lambda: np.empty(64), repr=False)
    _lo: int = field(default=0, repr=False)  # the window is [_lo, _hi) of the columns
    _hi: int = field(default=0, repr=False)

    def __post_init__(self) -> None:
        if not (self.window_s > 0.0 and math.isfinite(self.window_s)):
            raise ValueError(f"wind window_s must be > 0, got {self.window_s}")

    def reset(self) -> None:
        """Drop all samples."""
        self._lo = self._hi = 0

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
        if self._hi == len(self._t):
            self._make_room()
        i = self._hi
        self._t[i], self._dir[i], self._speed[i] = t, twd, tws
        self._hi = i + 1
        self._prune(t)
        return True

    def _make_room(self) -> None:
        n = self._hi - self._lo
        size = len(self._t) if n < len(self._t) // 2 else 2 * len(self._t)
        for name in ("_t", "_dir", "_speed"):
            col = np.empty(size)
            col[:n] = getattr(self, name)[self._lo : self._hi]
            setattr(self, name, col)
        self._lo, self._hi = 0, n

    def _prune(self, t: float) -> None:
        lo, hi, times = self._lo, self._hi, self._t
        while lo < hi and times[lo] < t - self.window_s:
            lo += 1
        self._lo = lo

    def estimate(self, t: float | None = None) -> WindEstimate:
        """Mean over the samples within ``window_s`` before ``t`` (default: the newest)."""
        if t is not None:
            self._prune(t)
        if self._hi == self._lo:
            return WindEstimate(math.nan, math.nan, 0, self.window_s, math.nan)
        speeds = self._speed[self._lo : self._hi]
        dirs = self._dir[self._lo : self._hi]
        usable = np.isfinite(dirs) & (speeds >= self.min_direction_speed_mps)
        twd = circular_mean(dirs[usable]) if np.any(usable) else math.nan
        return WindEstimate(
            float(twd), float(np.mean(speeds)), len(speeds), self.window_s, float(np.std(speeds))
        )


__all__ = ["true_wind", "WindEstimate", "WindEstimator"]
