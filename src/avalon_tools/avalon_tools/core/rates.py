"""Message rate statistics over a sliding window (what `ros2 topic hz` prints). Pure Python."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class RateStats:
    """Rate over the window: mean rate Hz and period min/max/std dev in seconds."""

    rate_hz: float
    min_s: float
    max_s: float
    std_s: float
    window: int

    def format(self) -> str:
        """Two lines laid out like ``ros2 topic hz``."""
        return (
            f"average rate: {self.rate_hz:.3f}\n"
            f"\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s std dev: {self.std_s:.5f}s "
            f"window: {self.window}"
        )


class RateMeter:
    """Arrival times (seconds, any monotonic clock) -> rate statistics over the last ``window``."""

    def __init__(self, window: int = 10000) -> None:
        if window < 2:
            raise ValueError(f"window must be >= 2 messages, got {window}")
        self._times: deque[float] = deque(maxlen=window)
        self.count = 0

    def add(self, t_s: float) -> None:
        """Record one arrival at ``t_s``."""
        self._times.append(t_s)
        self.count += 1

    def stats(self) -> RateStats | None:
        """Statistics, or None with fewer than two arrivals in the window."""
        n = len(self._times)
        if n < 2:
            return None
        times = list(self._times)
        periods = [b - a for a, b in zip(times, times[1:], strict=False)]
        mean = (times[-1] - times[0]) / (n - 1)
        var = sum((p - mean) ** 2 for p in periods) / len(periods)
        return RateStats(
            rate_hz=1.0 / mean if mean > 0 else math.inf,
            min_s=min(periods),
            max_s=max(periods),
            std_s=math.sqrt(var),
            window=n,
        )
