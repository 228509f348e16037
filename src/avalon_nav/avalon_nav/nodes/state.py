"""Input latches shared by the navigation nodes: the local map frame and the own ship.

The map frame (local NED at the route origin, frame_id "map") is taken, in this order, from
``mission/route`` (its origin, or its first mark), from the node's ``origin_latitude`` /
``origin_longitude`` parameters, or reconstructed from a ``nav/waypoint`` (which carries
both the mark's lat/lon and its map x/y). No ROS here: the nodes feed plain values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from avalon_common.core.geodesy import LocalFrame

NAN = math.nan


def origin_from_mark(lat: float, lon: float, x: float, y: float) -> tuple[float, float]:
    """Map origin (deg) of a mark at (lat, lon) deg with map coordinates (x, y) m: the point
    (-x, -y) from the mark in the mark's tangent plane (exact to ~1e-4 of the distance)."""
    return LocalFrame(lat, lon).to_geodetic(-x, -y)


class FrameKeeper:
    """The current map frame and where it came from ("route", "parameter", "waypoint")."""

    def __init__(self, origin_lat: float = NAN, origin_lon: float = NAN) -> None:
        self.frame: LocalFrame | None = None
        self.source = ""
        self.origin: tuple[float, float] = (NAN, NAN)
        if math.isfinite(origin_lat) and math.isfinite(origin_lon):
            self._set(origin_lat, origin_lon, "parameter")

    def _set(self, lat: float, lon: float, source: str) -> bool:
        if self.frame is not None and self.origin == (lat, lon):
            self.source = source if source == "route" else self.source
            return False
        self.frame = LocalFrame(lat, lon)
        self.origin = (lat, lon)
        self.source = source
        return True

    def from_route(self, lat: float, lon: float) -> bool:
        """Use a route's origin; returns True if the frame changed."""
        return self._set(lat, lon, "route")

    def from_waypoint(self, lat: float, lon: float, x: float, y: float) -> bool:
        """Reconstruct the origin from a mark, unless a route or parameter already set it."""
        if self.frame is not None and self.source in ("route", "parameter"):
            return False
        if not all(math.isfinite(v) for v in (lat, lon, x, y)):
            return False
        o = origin_from_mark(lat, lon, x, y)
        if self.frame is not None and math.hypot(*self.frame.to_ned(*o)) < 1.0:
            return False  # same map within a metre: keep it (no churn from rounding)
        return self._set(o[0], o[1], "waypoint")

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        """Map (x, y) m of a position, (NaN, NaN) without a frame or position."""
        if self.frame is None or not (math.isfinite(lat) and math.isfinite(lon)):
            return NAN, NAN
        return self.frame.to_ned(lat, lon)

    def to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        """(lat, lon) deg of a map point, NaN without a frame."""
        if self.frame is None or not (math.isfinite(x) and math.isfinite(y)):
            return NAN, NAN
        return self.frame.to_geodetic(x, y)


@dataclass
class OwnShip:
    """Latest own-ship inputs: position (deg), heading (rad), yaw rate (rad/s), COG (rad),
    SOG (m/s) with the times (s) they were received."""

    lat: float = NAN
    lon: float = NAN
    t_fix: float = NAN
    heading: float = NAN
    t_imu: float = NAN
    cog: float = NAN
    sog: float = NAN
    t_vel: float = NAN

    @property
    def has_fix(self) -> bool:
        """True once a position is known."""
        return math.isfinite(self.lat) and math.isfinite(self.lon)

    def course(self) -> float:
        """COG when moving, else the heading (rad; NaN if neither)."""
        if math.isfinite(self.cog) and math.isfinite(self.sog) and self.sog > 0.3:
            return self.cog
        return self.heading

    def velocity(self) -> tuple[float, float]:
        """NED velocity over ground (m/s) from COG/SOG (heading when COG is unknown)."""
        c = self.cog if math.isfinite(self.cog) else self.heading
        s = self.sog if math.isfinite(self.sog) else 0.0
        if not math.isfinite(c):
            return 0.0, 0.0
        return s * math.cos(c), s * math.sin(c)
