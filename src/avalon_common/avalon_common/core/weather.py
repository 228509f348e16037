"""Weather field: true wind at 10 m and surface current as functions of (lat, lon, time).

A :class:`WeatherField` answers, for arrays of WGS84 latitudes/longitudes (degrees) and
times (POSIX seconds, UTC), the true wind and the surface current as (u east, v north) in
m/s — the meteorological convention of GRIB files — and optionally the significant wave
height (m). Three kinds:

* :class:`GriddedField`: read from GRIB 1 / GRIB 2 files (:func:`read_grib`, through
  cfgrib + xarray, which use eccodes), several steps and files. Bilinear in space on the
  regular lat/lon grid (longitude wraps on a global grid), linear in time. A point outside
  the grid or a time outside the forecast raises :class:`WeatherError`; nothing is
  extrapolated. The cells touching a pole row are refused: u/v at a pole depend on the
  meridian chosen and are not a vector field there. A forecast with a single step is held
  constant in time only when built with ``persist=True`` (``persisted`` then says so).
* :class:`UniformField`: one wind and current everywhere, at every time.
* :class:`MovingLowField`: an analytic mid-latitude low (cyclonic vortex with inflow)
  moving at constant velocity over a background wind, with a trailing cold front across
  which the wind veers, for tests and scenarios.

:func:`write_grib` writes any field sampled on a grid to a multi-step GRIB file through
eccodes itself, so tests and scenarios read analytic weather through the real GRIB path.
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from avalon_common.core.geodesy import WGS84

Array = np.ndarray
ArrayLike = float | np.ndarray

# GRIB shortNames (eccodes) of each quantity; both editions' names, first found wins.
WIND_10M = ("10u", "10v")
WIND_PRESSURE = ("u", "v")
CURRENT_NAMES = (("ocu", "sve", "ucurr"), ("ocv", "svn", "vcurr"))
WAVE_NAMES = ("swh",)
_GRID_TOL = 1e-6  # deg: grid spacing must be uniform to this


class WeatherError(ValueError):
    """A weather file that cannot be used, or a query outside the field's area or time."""


class WeatherField(ABC):
    """True wind and surface current as functions of position and time.

    Latitudes/longitudes in degrees (WGS84), times in POSIX seconds (UTC). Arguments
    broadcast against each other. Components are (u east, v north) in m/s.
    """

    @property
    def t_start_s(self) -> float:
        """First valid time (POSIX s); -inf for a field valid at every time."""
        return -math.inf

    @property
    def t_end_s(self) -> float:
        """Last valid time (POSIX s); +inf for a field valid at every time."""
        return math.inf

    @property
    def has_current(self) -> bool:
        """True when the field carries a current (else :meth:`current` is zero)."""
        return True

    @property
    def has_waves(self) -> bool:
        """True when the field carries a significant wave height."""
        return False

    @property
    def persisted(self) -> bool:
        """True when a single-step forecast is held constant in time."""
        return False

    @abstractmethod
    def wind(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        """True wind at 10 m, (u east, v north) m/s."""

    @abstractmethod
    def current(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        """Surface current over ground, (u east, v north) m/s; zeros if none is known."""

    def wave_height(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> Array:
        """Significant wave height (m); NaN where the field has none."""
        shape = np.broadcast(np.asarray(lat_deg), np.asarray(lon_deg), np.asarray(t_s)).shape
        return np.full(shape, np.nan)

    def covers(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> Array:
        """True where the field can be evaluated (inside its area, away from a pole)."""
        lat, lon, _ = _broadcast(lat_deg, lon_deg, 0.0)
        return np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) < 90.0)

    def describe(self) -> str:
        """One line saying what the field is."""
        return type(self).__name__


def speed_dir_from(u: ArrayLike, v: ArrayLike) -> tuple[Array, Array]:
    """(speed m/s, compass direction the wind comes FROM, rad in [0, 2pi)) of (u east, v north)."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    return np.hypot(u, v), np.mod(np.arctan2(-u, -v), 2.0 * math.pi)


def speed_dir_towards(u: ArrayLike, v: ArrayLike) -> tuple[Array, Array]:
    """(speed m/s, compass direction it flows TOWARDS, rad in [0, 2pi)) of (u east, v north)."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    return np.hypot(u, v), np.mod(np.arctan2(u, v), 2.0 * math.pi)


def _broadcast(lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array, Array]:
    lat, lon, t = np.broadcast_arrays(
        np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float), np.asarray(t_s, dtype=float)
    )
    return lat, lon, t


# --- constant and analytic fields -------------------------------------------------------------


@dataclass(frozen=True)
class UniformField(WeatherField):
    """The same wind and current everywhere and always; (u east, v north) m/s.
    ``wave_height_m`` NaN = no wave information."""

    wind_u: float = 0.0
    wind_v: float = 0.0
    current_u: float = 0.0
    current_v: float = 0.0
    wave_height_m: float = math.nan

    @staticmethod
    def from_speed_dir(
        wind_speed: float, wind_from_rad: float, current_speed: float = 0.0, current_to_rad: float = 0.0
    ) -> UniformField:
        """Wind ``wind_speed`` m/s FROM compass ``wind_from_rad``; current TOWARDS ``current_to_rad``."""
        return UniformField(
            -wind_speed * math.sin(wind_from_rad),
            -wind_speed * math.cos(wind_from_rad),
            current_speed * math.sin(current_to_rad),
            current_speed * math.cos(current_to_rad),
        )

    @property
    def has_waves(self) -> bool:
        return math.isfinite(self.wave_height_m)

    def wind(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, _, _ = _broadcast(lat_deg, lon_deg, t_s)
        return np.full(lat.shape, self.wind_u), np.full(lat.shape, self.wind_v)

    def current(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, _, _ = _broadcast(lat_deg, lon_deg, t_s)
        return np.full(lat.shape, self.current_u), np.full(lat.shape, self.current_v)

    def wave_height(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> Array:
        lat, _, _ = _broadcast(lat_deg, lon_deg, t_s)
        return np.full(lat.shape, self.wave_height_m)

    def describe(self) -> str:
        s, d = speed_dir_from(self.wind_u, self.wind_v)
        return f"uniform wind {float(s):.1f} m/s from {math.degrees(float(d)):.0f} deg"


@dataclass(frozen=True)
class MovingLowField(WeatherField):
    """An analytic moving low with a trailing cold front (northern-hemisphere sense).

    The centre is at (``lat0_deg``, ``lon0_deg``) at time ``t0_s`` (POSIX s) and moves at
    (``move_east_mps``, ``move_north_mps``). Around it a modified Rankine vortex: tangential
    speed grows linearly to ``vmax_mps`` at ``rmax_m`` and decays as (rmax/r)^0.6 beyond,
    turning counter-clockwise (cyclonic) with ``inflow_deg`` towards the centre. Added to a
    background wind (``bg_u``, ``bg_v``) m/s that veers by ``front_veer_deg`` across a
    cold front: a straight line from the centre towards compass ``front_bearing_deg``,
    ``front_width_m`` wide (tanh). Distances in the centre's local tangent plane, which is
    accurate to well under 1 % within 1,000 km. The current is uniform (``current_u``, ``current_v``).
    """

    lat0_deg: float = 50.0
    lon0_deg: float = -20.0
    t0_s: float = 0.0
    move_east_mps: float = 10.0
    move_north_mps: float = 2.0
    vmax_mps: float = 15.0
    rmax_m: float = 150e3
    inflow_deg: float = 20.0
    bg_u: float = 4.0
    bg_v: float = 0.0
    front_bearing_deg: float = 200.0
    front_veer_deg: float = 50.0
    front_width_m: float = 40e3
    current_u: float = 0.0
    current_v: float = 0.0

    def centre(self, t_s: ArrayLike) -> tuple[Array, Array]:
        """Centre (lat, lon) in degrees at ``t_s``."""
        dt = np.asarray(t_s, dtype=float) - self.t0_s
        lat = self.lat0_deg + np.degrees(self.move_north_mps * dt / WGS84.a_m)
        mid = np.radians(0.5 * (lat + self.lat0_deg))  # eastward motion at the track's mean latitude
        lon = self.lon0_deg + np.degrees(self.move_east_mps * dt / (WGS84.a_m * np.cos(mid)))
        return lat, lon

    def wind(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, lon, t = _broadcast(lat_deg, lon_deg, t_s)
        clat, clon = self.centre(t)
        # local east/north offsets from the centre (m)
        dlon = np.mod(lon - clon + 180.0, 360.0) - 180.0
        x_e = np.radians(dlon) * WGS84.a_m * np.cos(np.radians(lat))
        y_n = np.radians(lat - clat) * WGS84.a_m
        r = np.hypot(x_e, y_n)
        rr = np.maximum(r, 1.0) / self.rmax_m
        vt = self.vmax_mps * np.where(rr < 1.0, rr, rr**-0.6)
        # counter-clockwise tangent (east, north) = (-y, x)/r, turned inwards by the inflow
        tx, ty = -y_n / np.maximum(r, 1.0), x_e / np.maximum(r, 1.0)
        a = math.radians(self.inflow_deg)
        ca, sa = math.cos(a), math.sin(a)
        # rotate the tangent counter-clockwise by the inflow angle (towards the centre)
        vx, vy = vt * (ca * tx - sa * ty), vt * (sa * tx + ca * ty)
        bu, bv = self._background(x_e, y_n)
        return bu + vx, bv + vy

    def _background(self, x_e: Array, y_n: Array) -> tuple[Array, Array]:
        """Background wind veered behind the front (the side of the line clockwise of it)."""
        b = math.radians(self.front_bearing_deg)
        fx, fy = math.sin(b), math.cos(b)  # unit vector along the front (east, north)
        along = x_e * fx + y_n * fy
        # signed distance from the line: positive to its right looking along it from the low
        # (west of a front trailing south-west: the cold air behind it), negative in the warm sector
        side = x_e * fy - y_n * fx
        w = 0.5 * (1.0 + np.tanh(side / self.front_width_m))  # 1 behind the front, 0 ahead
        w = np.where(along > 0.0, w, 0.0)  # the front trails on one side of the centre only
        veer = -math.radians(self.front_veer_deg) * w  # veer = clockwise turn of the vector
        c, s = np.cos(veer), np.sin(veer)
        return c * self.bg_u - s * self.bg_v, s * self.bg_u + c * self.bg_v

    def current(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, _, _ = _broadcast(lat_deg, lon_deg, t_s)
        return np.full(lat.shape, self.current_u), np.full(lat.shape, self.current_v)

    def describe(self) -> str:
        return (
            f"analytic low at {self.lat0_deg:.1f}, {self.lon0_deg:.1f} moving "
            f"({self.move_east_mps:.1f}, {self.move_north_mps:.1f}) m/s, vmax {self.vmax_mps:.0f} m/s"
        )


# --- gridded fields ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Grid:
    """A regular lat/lon grid: ascending ``lat_deg`` (nlat) and ``lon_deg`` (nlon, ascending,
    any start), uniform spacing. ``global_lon``: the longitudes close the circle."""

    lat_deg: Array
    lon_deg: Array

    def __post_init__(self) -> None:
        for name, a in (("latitude", self.lat_deg), ("longitude", self.lon_deg)):
            if a.ndim != 1 or len(a) < 2:
                raise WeatherError(f"grid {name}s must be a 1-D axis of at least 2 points")
            d = np.diff(a)
            if np.any(d <= 0.0) or np.ptp(d) > _GRID_TOL * max(1.0, abs(float(d[0]))) + _GRID_TOL:
                raise WeatherError(f"grid {name}s are not uniformly spaced: not a regular lat/lon grid")
        if self.lat_deg[0] < -90.0 - _GRID_TOL or self.lat_deg[-1] > 90.0 + _GRID_TOL:
            raise WeatherError("grid latitudes outside [-90, 90]")

    @property
    def dlat(self) -> float:
        return float(self.lat_deg[1] - self.lat_deg[0])

    @property
    def dlon(self) -> float:
        return float(self.lon_deg[1] - self.lon_deg[0])

    @property
    def global_lon(self) -> bool:
        return abs(len(self.lon_deg) * self.dlon - 360.0) < 1e-3

    def same_as(self, other: Grid) -> bool:
        return (
            self.lat_deg.shape == other.lat_deg.shape
            and self.lon_deg.shape == other.lon_deg.shape
            and bool(np.allclose(self.lat_deg, other.lat_deg, atol=1e-6))
            and bool(np.allclose(np.mod(self.lon_deg - other.lon_deg + 180.0, 360.0) - 180.0, 0.0, atol=1e-6))
        )

    def covers(self, lat: Array, lon: Array) -> Array:
        """True where :meth:`weights` succeeds (inside the grid, not in a polar cell)."""
        lat, lon = np.broadcast_arrays(np.asarray(lat, dtype=float), np.asarray(lon, dtype=float))
        lo_lat, hi_lat = float(self.lat_deg[0]), float(self.lat_deg[-1])
        if lo_lat <= -90.0 + 1e-9:
            lo_lat = float(self.lat_deg[1])
        if hi_lat >= 90.0 - 1e-9:
            hi_lat = float(self.lat_deg[-2])
        ok = (lat >= lo_lat - 1e-9) & (lat <= hi_lat + 1e-9)
        if not self.global_lon:
            fj = np.mod(lon - self.lon_deg[0], 360.0) / self.dlon
            n = len(self.lon_deg)
            ok &= (fj <= n - 1 + 1e-9) | (fj >= 360.0 / self.dlon - 1e-9)
        return ok

    def weights(self, lat: Array, lon: Array) -> tuple[Array, Array, Array, Array, Array, Array]:
        """Bilinear cell indices and fractions: (i_lat0, i_lat1, f_lat, j_lon0, j_lon1, f_lon).
        Raises :class:`WeatherError` for any point outside the grid or in a polar cell."""
        nlat, nlon = len(self.lat_deg), len(self.lon_deg)
        fi = (lat - self.lat_deg[0]) / self.dlat
        bad = ~((fi >= -1e-9) & (fi <= nlat - 1 + 1e-9))
        if np.any(bad):
            k = int(np.argmax(bad))
            raise WeatherError(
                f"latitude {float(lat.flat[k]):.4f} deg is outside the forecast area "
                f"[{self.lat_deg[0]:.2f}, {self.lat_deg[-1]:.2f}]"
            )
        i0 = np.clip(np.floor(fi).astype(np.intp), 0, nlat - 2)
        fl = np.clip(fi - i0, 0.0, 1.0)
        i1 = i0 + 1
        polar = np.abs(self.lat_deg) >= 90.0 - 1e-9
        if polar.any():
            touch = (polar[i0] & (fl < 1.0 - 1e-12)) | (polar[i1] & (fl > 1e-12))
            if np.any(touch):
                k = int(np.argmax(touch))
                raise WeatherError(
                    f"latitude {float(lat.flat[k]):.4f} deg is in a grid cell at a pole, "
                    "where wind components are undefined"
                )
        fj = np.mod(lon - self.lon_deg[0], 360.0) / self.dlon
        if self.global_lon:
            j0 = np.floor(fj).astype(np.intp) % nlon
            fo = fj - np.floor(fj)
            j1 = (j0 + 1) % nlon
        else:
            # a point just west of the first column wraps to ~360: bring it back to ~0
            fj = np.where(fj > nlon - 1 + 1e-9, fj - 360.0 / self.dlon, fj)
            bad = ~((fj >= -1e-9) & (fj <= nlon - 1 + 1e-9))
            if np.any(bad):
                k = int(np.argmax(bad))
                raise WeatherError(
                    f"longitude {float(lon.flat[k]):.4f} deg is outside the forecast area "
                    f"[{self.lon_deg[0]:.2f}, {self.lon_deg[-1]:.2f}]"
                )
            j0 = np.clip(np.floor(fj).astype(np.intp), 0, nlon - 2)
            fo = np.clip(fj - j0, 0.0, 1.0)
            j1 = j0 + 1
        return i0, i1, fl, j0, j1, fo


@dataclass(frozen=True)
class GridSeries:
    """One scalar on a :class:`Grid` at ascending ``times_s`` (POSIX s); ``values``
    (nt, nlat, nlon) float32/64."""

    grid: Grid
    times_s: Array
    values: Array
    name: str = ""

    def __post_init__(self) -> None:
        nt = len(self.times_s)
        if self.values.shape != (nt, len(self.grid.lat_deg), len(self.grid.lon_deg)):
            raise WeatherError(f"{self.name}: values shape {self.values.shape} does not match grid and times")
        if nt < 1 or np.any(np.diff(self.times_s) <= 0.0):
            raise WeatherError(f"{self.name}: forecast times must be distinct and ascending")


def _iso(t_s: float) -> str:
    return np.datetime_as_string(np.datetime64(int(round(t_s)), "s")) + "Z"


@dataclass(frozen=True)
class GriddedField(WeatherField):
    """Wind (and optionally current and wave height) on regular grids at forecast steps.

    All components share one set of times; current and waves may be on their own grids.
    ``persist``: a single-step forecast is valid at every time (else only at that time).
    """

    wind_u: GridSeries
    wind_v: GridSeries
    current_u: GridSeries | None = None
    current_v: GridSeries | None = None
    waves: GridSeries | None = None
    persist: bool = False
    sources: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        pairs = [(self.wind_u, self.wind_v)]
        if (self.current_u is None) != (self.current_v is None):
            raise WeatherError("current needs both its u and v components")
        if self.current_u is not None and self.current_v is not None:
            pairs.append((self.current_u, self.current_v))
        for a, b in pairs:
            if not a.grid.same_as(b.grid) or not np.array_equal(a.times_s, b.times_s):
                raise WeatherError(f"{a.name} and {b.name} are not on the same grid and times")
        if self.persist and len(self.wind_u.times_s) > 1:
            raise WeatherError("persist holds a single-step forecast constant; this one has several steps")

    @property
    def t_start_s(self) -> float:
        return -math.inf if self.persisted else float(self.wind_u.times_s[0])

    @property
    def t_end_s(self) -> float:
        return math.inf if self.persisted else float(self.wind_u.times_s[-1])

    @property
    def has_current(self) -> bool:
        return self.current_u is not None

    @property
    def has_waves(self) -> bool:
        return self.waves is not None

    @property
    def persisted(self) -> bool:
        return self.persist and len(self.wind_u.times_s) == 1

    def covers(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> Array:
        ok = self.wind_u.grid.covers(np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float))
        for s in (self.current_u, self.waves):
            if s is not None:
                ok = ok & s.grid.covers(np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float))
        return ok

    def _time_weights(self, series: GridSeries, t: Array) -> tuple[Array, Array, Array]:
        ts = series.times_s
        if len(ts) == 1:
            if not self.persist and np.any(np.abs(t - ts[0]) > 1e-6):
                k = int(np.argmax(np.abs(t - ts[0]) > 1e-6))
                raise WeatherError(
                    f"time {_iso(float(t.flat[k]))} is not the single forecast time {_iso(float(ts[0]))}; "
                    "hold it constant with persist"
                )
            z = np.zeros(t.shape, dtype=np.intp)
            return z, z, np.zeros(t.shape)
        bad = (t < ts[0] - 1e-6) | (t > ts[-1] + 1e-6)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise WeatherError(
                f"time {_iso(float(t.flat[k]))} is outside the forecast "
                f"[{_iso(float(ts[0]))}, {_iso(float(ts[-1]))}]"
            )
        k0 = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
        f = np.clip((t - ts[k0]) / (ts[k0 + 1] - ts[k0]), 0.0, 1.0)
        return k0, k0 + 1, f

    def _interp(self, series: Sequence[GridSeries], lat: Array, lon: Array, t: Array) -> list[Array]:
        g = series[0].grid
        i0, i1, fl, j0, j1, fo = g.weights(lat, lon)
        k0, k1, ft = self._time_weights(series[0], t)
        out = []
        for s in series:
            v = s.values

            def at(k: Array, v: Array = v) -> Array:
                a = v[k, i0, j0] + fo * (v[k, i0, j1] - v[k, i0, j0])
                b = v[k, i1, j0] + fo * (v[k, i1, j1] - v[k, i1, j0])
                return a + fl * (b - a)

            lo = at(k0)
            out.append(lo if len(s.times_s) == 1 else lo + ft * (at(k1) - lo))
        return [np.asarray(o, dtype=float) for o in out]

    def wind(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, lon, t = _broadcast(lat_deg, lon_deg, t_s)
        u, v = self._interp((self.wind_u, self.wind_v), lat, lon, t)
        return u, v

    def current(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> tuple[Array, Array]:
        lat, lon, t = _broadcast(lat_deg, lon_deg, t_s)
        if self.current_u is None or self.current_v is None:
            return np.zeros(lat.shape), np.zeros(lat.shape)
        u, v = self._interp((self.current_u, self.current_v), lat, lon, t)
        return u, v

    def wave_height(self, lat_deg: ArrayLike, lon_deg: ArrayLike, t_s: ArrayLike) -> Array:
        lat, lon, t = _broadcast(lat_deg, lon_deg, t_s)
        if self.waves is None:
            return np.full(lat.shape, np.nan)
        return self._interp((self.waves,), lat, lon, t)[0]

    def describe(self) -> str:
        g, ts = self.wind_u.grid, self.wind_u.times_s
        span = f"{_iso(float(ts[0]))}" + (f" .. {_iso(float(ts[-1]))}" if len(ts) > 1 else "")
        extra = [x for x, on in (("current", self.has_current), ("waves", self.has_waves)) if on]
        text = (
            f"GRIB wind {len(g.lat_deg)}x{len(g.lon_deg)} at {abs(g.dlat):g}x{g.dlon:g} deg, "
            f"{len(ts)} step(s) {span}" + (f", with {' and '.join(extra)}" if extra else "")
        )
        if self.persisted:
            text += "; single step held constant in time (persist)"
        return text


# --- GRIB reading -----------------------------------------------------------------------------


def _open_datasets(path: Path) -> list:
    """All hypercubes of one GRIB file as xarray datasets (cfgrib, no index file)."""
    import warnings

    import cfgrib  # type: ignore[import-untyped]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        try:
            return list(cfgrib.open_datasets(str(path), backend_kwargs={"indexpath": ""}))
        except Exception as exc:  # cfgrib raises many kinds for a non-GRIB or damaged file
            raise WeatherError(f"{path}: not a readable GRIB file ({type(exc).__name__}: {exc})") from None


def _series_from(da, name: str, level_hpa: float | None, path: Path) -> GridSeries:  # type: ignore[no-untyped-def]
    """A :class:`GridSeries` from one cfgrib DataArray (any leading time dimensions)."""
    if level_hpa is not None and "isobaricInhPa" in da.dims:
        levels = np.atleast_1d(da["isobaricInhPa"].values)
        if not np.any(np.isclose(levels, level_hpa)):
            raise WeatherError(
                f"{path}: {name} has no {level_hpa:g} hPa level (has {sorted(levels.tolist())})"
            )
        da = da.sel(isobaricInhPa=levels[np.isclose(levels, level_hpa)][0])
    if "latitude" not in da.dims or "longitude" not in da.dims:
        raise WeatherError(f"{path}: {name} is not on a regular lat/lon grid")
    lead = [d for d in da.dims if d not in ("latitude", "longitude")]
    da = da.transpose(*lead, "latitude", "longitude")
    vt = np.broadcast_to(np.asarray(da["valid_time"].values), da.shape[: len(lead)])
    times = vt.astype("datetime64[s]").astype(np.int64).astype(float).reshape(-1)
    vals = np.asarray(da.values, dtype=np.float32).reshape(len(times), da.sizes["latitude"], -1)
    lat = np.asarray(da["latitude"].values, dtype=float)
    lon = np.asarray(da["longitude"].values, dtype=float)
    if lat[0] > lat[-1]:
        lat, vals = lat[::-1], vals[:, ::-1, :]
    # a grid crossing the meridian may come as e.g. 320 .. 359, 0: continue it past 360
    lon = lon[0] + np.mod(lon - lon[0], 360.0)
    order = np.argsort(times)
    return GridSeries(Grid(lat.copy(), lon.copy()), times[order], np.ascontiguousarray(vals[order]), name)


def _find(datasets: list, names: Sequence[str], want_height_10: bool) -> list:
    """The DataArrays whose GRIB shortName is in ``names``, first name found wins."""
    for n in names:
        out = []
        for ds in datasets:
            for da in ds.data_vars.values():
                if da.attrs.get("GRIB_shortName") != n:
                    continue
                if want_height_10 and da.attrs.get("GRIB_typeOfLevel") == "heightAboveGround":
                    lv = da.coords.get("heightAboveGround")
                    if lv is not None and not np.all(np.isclose(np.atleast_1d(lv.values), 10.0)):
                        continue
                out.append(da)
        if out:
            return out
    return []


def _merge(parts: list[GridSeries], name: str) -> GridSeries | None:
    """Join the steps of several files into one series (same grid, distinct times)."""
    if not parts:
        return None
    grid = parts[0].grid
    for p in parts[1:]:
        if not p.grid.same_as(grid):
            raise WeatherError(f"{name}: the files are on different grids")
    times = np.concatenate([p.times_s for p in parts])
    vals = np.concatenate([p.values for p in parts])
    order = np.argsort(times, kind="stable")
    times, vals = times[order], vals[order]
    dup = np.diff(times) == 0.0
    if np.any(dup):
        raise WeatherError(f"{name}: two files give the time {_iso(float(times[1:][dup][0]))}")
    return GridSeries(grid, times, np.ascontiguousarray(vals), name)


def read_grib(
    paths: Sequence[str | os.PathLike[str]], *, persist: bool = False, level_hpa: float | None = None
) -> GriddedField:
    """A :class:`GriddedField` from GRIB 1/2 files (any mix of steps and files).

    Wind: the 10 m u/v components (``10u``/``10v``), or with ``level_hpa`` the u/v on that
    isobaric level. Surface current (``ocu``/``ocv``, ``sve``/``svn``, ``ucurr``/``vcurr``)
    and significant wave height (``swh``) are taken when present, from any of the files.
    ``persist``: hold a single-step forecast constant in time. Raises :class:`WeatherError`.
    """
    if not paths:
        raise WeatherError("no GRIB file given")
    wind_names = WIND_10M if level_hpa is None else WIND_PRESSURE
    parts: dict[str, list[GridSeries]] = {k: [] for k in ("wind_u", "wind_v", "cur_u", "cur_v", "swh")}
    for p in paths:
        path = Path(p)
        if not path.is_file():
            raise WeatherError(f"{path}: no such GRIB file")
        dss = _open_datasets(path)
        wanted = (
            ("wind_u", (wind_names[0],), level_hpa is None),
            ("wind_v", (wind_names[1],), level_hpa is None),
            ("cur_u", CURRENT_NAMES[0], False),
            ("cur_v", CURRENT_NAMES[1], False),
            ("swh", WAVE_NAMES, False),
        )
        for key, names, h10 in wanted:
            for da in _find(dss, names, h10):
                level = level_hpa if key.startswith("wind") else None
                parts[key].append(_series_from(da, key.replace("_", " "), level, path))
    where = "10 m" if level_hpa is None else f"{level_hpa:g} hPa"
    for key in ("wind_u", "wind_v"):
        if not parts[key]:
            comp = key[-1]
            raise WeatherError(f"{', '.join(map(str, paths))}: no {where} {comp} wind component")
    wu, wv = _merge(parts["wind_u"], "wind u"), _merge(parts["wind_v"], "wind v")
    assert wu is not None and wv is not None
    cu, cv = _merge(parts["cur_u"], "current u"), _merge(parts["cur_v"], "current v")
    sw = _merge(parts["swh"], "wave height")
    for extra in (cu, cv, sw):
        if extra is not None and not np.array_equal(extra.times_s, wu.times_s):
            raise WeatherError(f"{extra.name} is not given at the wind's forecast times")
    return GriddedField(wu, wv, cu, cv, sw, persist=persist, sources=tuple(str(p) for p in paths))


# --- GRIB writing (fixtures, scenarios) --------------------------------------------------------


def sample_grid(fld: WeatherField, lat_deg: Array, lon_deg: Array, times_s: Array) -> dict[str, Array]:
    """``fld`` on the grid: arrays (nt, nlat, nlon) keyed ``wind_u``, ``wind_v``, ``cur_u``, ``cur_v``."""
    t, la, lo = np.meshgrid(times_s, lat_deg, lon_deg, indexing="ij")
    wu, wv = fld.wind(la, lo, t)
    cu, cv = fld.current(la, lo, t)
    return {"wind_u": wu, "wind_v": wv, "cur_u": cu, "cur_v": cv}


def _grib_names(edition: int) -> dict[str, str]:
    cur = ("ocu", "ocv") if edition == 1 else ("sve", "svn")
    return {"wind_u": "10u", "wind_v": "10v", "cur_u": cur[0], "cur_v": cur[1]}


def write_grib(
    path: str | os.PathLike[str],
    fld: WeatherField,
    lat_deg: Sequence[float] | Array,
    lon_deg: Sequence[float] | Array,
    times_s: Sequence[float] | Array,
    *,
    edition: int = 2,
    current: bool = True,
    bits_per_value: int = 16,
) -> Path:
    """Write ``fld`` sampled on the regular grid (ascending ``lat_deg``, ``lon_deg`` in
    degrees; ``times_s`` POSIX s, whole hours after the first) as a GRIB ``edition`` 1 or 2
    file through eccodes: one message per quantity and step, reference time = the first time.
    ``current``: also write the surface current. Returns the path."""
    import eccodes  # type: ignore[import-untyped]

    lat, lon, ts = (np.asarray(a, dtype=float) for a in (lat_deg, lon_deg, times_s))
    Grid(lat, lon)  # validates the axes
    steps_h = (ts - ts[0]) / 3600.0
    if np.any(np.abs(steps_h - np.round(steps_h)) > 1e-9) or np.any(np.diff(ts) <= 0):
        raise WeatherError("write_grib: times must be ascending whole hours after the first")
    data = sample_grid(fld, lat, lon, ts)
    ref = np.datetime64(int(ts[0]), "s").astype(object)
    sample = "regular_ll_sfc_grib1" if edition == 1 else "regular_ll_sfc_grib2"
    names = _grib_names(edition)
    keys = ["wind_u", "wind_v"] + (["cur_u", "cur_v"] if current else [])
    out = Path(path)
    with open(out, "wb") as fh:
        for key in keys:
            for k, step in enumerate(np.round(steps_h).astype(int)):
                h = eccodes.codes_grib_new_from_samples(sample)
                try:
                    header: list[tuple[str, int | float | str]] = [
                        ("Ni", len(lon)),
                        ("Nj", len(lat)),
                        ("latitudeOfFirstGridPointInDegrees", float(lat[0])),
                        ("latitudeOfLastGridPointInDegrees", float(lat[-1])),
                        ("longitudeOfFirstGridPointInDegrees", float(lon[0])),
                        ("longitudeOfLastGridPointInDegrees", float(lon[-1])),
                        ("iDirectionIncrementInDegrees", float(lon[1] - lon[0])),
                        ("jDirectionIncrementInDegrees", float(lat[1] - lat[0])),
                        ("jScansPositively", 1),
                        ("dataDate", int(ref.strftime("%Y%m%d"))),
                        ("dataTime", int(ref.strftime("%H%M"))),
                        ("stepUnits", "h"),
                    ]
                    for name, value in header:
                        eccodes.codes_set(h, name, value)
                    if key.startswith("wind"):
                        eccodes.codes_set(h, "typeOfLevel", "heightAboveGround")
                        eccodes.codes_set(h, "level", 10)
                    eccodes.codes_set(h, "shortName", names[key])
                    eccodes.codes_set(h, "step", int(step))
                    eccodes.codes_set(h, "bitsPerValue", bits_per_value)
                    eccodes.codes_set_values(h, np.ascontiguousarray(data[key][k], dtype=float).ravel())
                    eccodes.codes_write(h, fh)
                finally:
                    eccodes.codes_release(h)
    return out
