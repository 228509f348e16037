"""Ticks on a fixed time grid, for nodes driven by a clock that moves in steps (sim time)."""
from __future__ import annotations

import math


def grid_time(t: float, rate_hz: float) -> float:
    """The latest grid point k / rate_hz at or before ``t`` (s); 1 us tolerance for float steps."""
    return math.floor(t * rate_hz + 1e-6) / rate_hz


class GridTicker:
    """Decides when a node running at ``rate_hz`` ticks, on the grid t_k = k / rate_hz (s).

    Under a lockstep simulator, time only moves when /clock says so, in control-period steps.
    A tick is due at the first time at or after the next grid point, and is reported as that
    grid point, so every run ticks at the same sim times whatever the machine's load.
    """

    def __init__(self, rate_hz: float) -> None:
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.last: float | None = None

    def grid(self, t: float) -> float:
        """The latest grid point k / rate_hz at or before ``t`` (s)."""
        return grid_time(t, self.rate_hz)

    def due(self, t: float) -> float | None:
        """The grid tick to run now that the clock reads ``t`` (s), or None if it already ran."""
        tick = self.grid(t)
        if self.last is not None and tick <= self.last + 0.5 / self.rate_hz:
            return None
        self.last = tick
        return tick
