"""Route types shared by the skipper, the mission loader and the message conversions."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class WaypointSpec:
    """One mark: WGS84 degrees, capture radius in metres, optional station-keeping."""

    latitude: float
    longitude: float
    radius_m: float
    name: str = ""
    hold: bool = False


@dataclass(frozen=True)
class RouteSpec:
    """A mission route. ``origin`` (lat, lon deg) of the local NED frame; None = first mark."""

    waypoints: tuple[WaypointSpec, ...]
    name: str = ""
    loop: bool = False
    hold_at_end: bool = True
    origin: tuple[float, float] | None = field(default=None)

    def origin_or_first(self) -> tuple[float, float]:
        """Origin of the local frame: the explicit one or the first mark's position."""
        if self.origin is not None and all(math.isfinite(v) for v in self.origin):
            return self.origin
        if not self.waypoints:
            raise ValueError("route has no waypoints")
        return (self.waypoints[0].latitude, self.waypoints[0].longitude)
