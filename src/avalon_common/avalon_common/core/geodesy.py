"""WGS84 geodetic <-> local NED tangent plane.

The local frame is the tangent plane at an origin on the ellipsoid: x north, y east, in
metres, the thesis's NED frame with down dropped. ``to_ned`` projects a point on the
ellipsoid (height 0) orthogonally onto that plane; ``to_geodetic`` inverts it exactly by
finding the ellipsoid point that projects to (x, y), so a round trip is exact to well below
a millimetre at ocean-crossing-leg distances. Distances in the plane match geodesic
distances from the origin to within ~0.01 % at 100 km (the plane's chord shortening).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np


@dataclass(frozen=True)
class Ellipsoid:
    """An Earth ellipsoid: semi-major axis ``a_m`` (m) and flattening ``f``."""

    a_m: float
    f: float

    @property
    def e2(self) -> float:
        """First eccentricity squared."""
        return self.f * (2.0 - self.f)

    @property
    def b_m(self) -> float:
        """Semi-minor (polar) axis, m."""
        return self.a_m * (1.0 - self.f)

    @property
    def mean_radius_m(self) -> float:
        """Mean radius (2a + b) / 3, m: the radius of a sphere standing in for the ellipsoid."""
        return (2.0 * self.a_m + self.b_m) / 3.0


#: The project's Earth model: every conversion between degrees and metres uses it.
WGS84 = Ellipsoid(a_m=6378137.0, f=1.0 / 298.257223563)

# the hot paths read plain floats
_A = WGS84.a_m
_E2 = WGS84.e2

Array = np.ndarray
ArrayLike = float | np.ndarray


class GeodesyError(ValueError):
    """Raised for latitudes/longitudes outside their valid range."""


def _check_latlon(lat_deg: float, lon_deg: float) -> None:
    if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
        raise GeodesyError(f"latitude {lat_deg!r} deg is outside [-90, 90]")
    if not (math.isfinite(lon_deg) and -180.0 <= lon_deg <= 360.0):
        raise GeodesyError(f"longitude {lon_deg!r} deg is outside [-180, 360]")


def geodetic_to_ecef(lat_deg: float, lon_deg: float, h_m: float = 0.0) -> tuple[float, float, float]:
    """WGS84 latitude/longitude (deg) and ellipsoidal height (m) to ECEF metres."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    n = _A / math.sqrt(1.0 - _E2 * sl * sl)
    return ((n + h_m) * cl * math.cos(lon), (n + h_m) * cl * math.sin(lon), (n * (1.0 - _E2) + h_m) * sl)


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """ECEF metres to WGS84 latitude/longitude (deg) and height (m) (Bowring + refinement)."""
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - _E2))
    h = 0.0
    for _ in range(6):
        sl = math.sin(lat)
        n = _A / math.sqrt(1.0 - _E2 * sl * sl)
        h = p / math.cos(lat) - n if abs(lat) < math.radians(89.0) else z / sl - n * (1.0 - _E2)
        lat = math.atan2(z, p * (1.0 - _E2 * n / (n + h)))
    return math.degrees(lat), math.degrees(lon), h


def metres_per_radian(lat_deg: float) -> tuple[float, float]:
    """(north, east) metres per radian of latitude and of longitude at ``lat_deg`` on WGS84.

    The meridional radius of curvature and the prime-vertical one times cos(lat): small
    offsets (metres) become degree offsets by dividing by these, as the local frame does.
    """
    sl = math.sin(math.radians(lat_deg))
    w2 = 1.0 - _E2 * sl * sl
    return _A * (1.0 - _E2) / (w2 * math.sqrt(w2)), _A / math.sqrt(w2) * math.cos(math.radians(lat_deg))


@dataclass(frozen=True)
class LocalFrame:
    """Local NED tangent plane at ``(origin_lat, origin_lon)`` in degrees.

    ``to_ned(lat, lon) -> (x_north_m, y_east_m)``; ``to_geodetic(x, y) -> (lat, lon)``.
    """

    if TYPE_CHECKING:
        # Set by __post_init__ (attributes, not dataclass fields): NED rows in ECEF, origin in ECEF.
        _r: ClassVar[
            tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
        ]
        _o: ClassVar[tuple[float, float, float]]

    origin_lat: float
    origin_lon: float

    def __post_init__(self) -> None:
        _check_latlon(self.origin_lat, self.origin_lon)
        lat, lon = math.radians(self.origin_lat), math.radians(self.origin_lon)
        sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        # rows: north, east, down unit vectors in ECEF
        object.__setattr__(self, "_r", ((-sl * co, -sl * so, cl), (-so, co, 0.0), (-cl * co, -cl * so, -sl)))
        object.__setattr__(self, "_o", geodetic_to_ecef(self.origin_lat, self.origin_lon))

    def to_ned(self, lat_deg: float, lon_deg: float, h_m: float = 0.0) -> tuple[float, float]:
        """Geodetic degrees to local (north, east) metres."""
        _check_latlon(lat_deg, lon_deg)
        p = geodetic_to_ecef(lat_deg, lon_deg, h_m)
        d = (p[0] - self._o[0], p[1] - self._o[1], p[2] - self._o[2])
        rn, re, _ = self._r
        return (rn[0] * d[0] + rn[1] * d[1] + rn[2] * d[2], re[0] * d[0] + re[1] * d[1] + re[2] * d[2])

    def to_geodetic(self, x_north_m: float, y_east_m: float) -> tuple[float, float]:
        """Local (north, east) metres to geodetic degrees on the ellipsoid (height 0)."""
        rn, re, rd = self._r
        # Start from the sphere's drop below the tangent plane, then correct the down
        # offset by the residual ellipsoidal height until the point lies on the ellipsoid.
        down = (x_north_m**2 + y_east_m**2) / (2.0 * _A)
        lat = lon = 0.0
        for _ in range(8):
            ex = self._o[0] + rn[0] * x_north_m + re[0] * y_east_m + rd[0] * down
            ey = self._o[1] + rn[1] * x_north_m + re[1] * y_east_m + rd[1] * down
            ez = self._o[2] + rn[2] * x_north_m + re[2] * y_east_m + rd[2] * down
            lat, lon, h = ecef_to_geodetic(ex, ey, ez)
            # moving along the plane's down axis changes height by about -cos(angle) * step
            up_lat, up_lon = math.radians(lat), math.radians(lon)
            up = (math.cos(up_lat) * math.cos(up_lon), math.cos(up_lat) * math.sin(up_lon), math.sin(up_lat))
            cos_angle = -(up[0] * rd[0] + up[1] * rd[1] + up[2] * rd[2])
            down += h / cos_angle
            if abs(h) < 1e-6:
                break
        if lon > 180.0:
            lon -= 360.0
        return lat, lon


# --- great circles on the WGS84 mean sphere (vectorised) ----------------------------------------
# Ocean-passage legs (routing, isochrones) use a sphere of the ellipsoid's mean radius
# R1 = (2a + b) / 3: distances then differ from the WGS84 geodesic by at most ~0.5 %, far below
# a forecast's error, and every operation is a closed-form numpy expression over arrays.
EARTH_MEAN_RADIUS_M = WGS84.mean_radius_m


def gc_distance_m(
    lat1_deg: ArrayLike, lon1_deg: ArrayLike, lat2_deg: ArrayLike, lon2_deg: ArrayLike
) -> Array:
    """Great-circle distance (m) on the mean sphere between points in degrees (haversine)."""
    p1, p2 = np.radians(lat1_deg), np.radians(lat2_deg)
    dp, dl = p2 - p1, np.radians(np.asarray(lon2_deg, dtype=float) - lon1_deg)
    h = np.sin(0.5 * dp) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(0.5 * dl) ** 2
    return 2.0 * EARTH_MEAN_RADIUS_M * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))


def gc_bearing(lat1_deg: ArrayLike, lon1_deg: ArrayLike, lat2_deg: ArrayLike, lon2_deg: ArrayLike) -> Array:
    """Initial great-circle bearing (compass rad in [0, 2pi)) from point 1 to point 2 (degrees)."""
    p1, p2 = np.radians(lat1_deg), np.radians(lat2_deg)
    dl = np.radians(np.asarray(lon2_deg, dtype=float) - lon1_deg)
    y = np.sin(dl) * np.cos(p2)
    x = np.cos(p1) * np.sin(p2) - np.sin(p1) * np.cos(p2) * np.cos(dl)
    return np.mod(np.arctan2(y, x), 2.0 * math.pi)


def gc_destination(
    lat_deg: ArrayLike, lon_deg: ArrayLike, bearing_rad: ArrayLike, dist_m: ArrayLike
) -> tuple[Array, Array]:
    """Point (lat, lon degrees, lon in [-180, 180)) reached from (lat, lon) along the great
    circle of initial compass bearing ``bearing_rad`` after ``dist_m`` metres on the mean sphere."""
    p1, l1 = np.radians(lat_deg), np.radians(lon_deg)
    d = np.asarray(dist_m, dtype=float) / EARTH_MEAN_RADIUS_M
    b = np.asarray(bearing_rad, dtype=float)
    sp1, cp1, sd, cd = np.sin(p1), np.cos(p1), np.sin(d), np.cos(d)
    sp2 = np.clip(sp1 * cd + cp1 * sd * np.cos(b), -1.0, 1.0)
    p2 = np.arcsin(sp2)
    l2 = l1 + np.arctan2(np.sin(b) * sd * cp1, cd - sp1 * sp2)
    return np.degrees(p2), np.mod(np.degrees(l2) + 180.0, 360.0) - 180.0
