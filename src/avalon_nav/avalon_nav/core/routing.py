"""Weather routing by the isochrone method over the boat's polar.

From the start, every ``step_s`` each point of the current isochrone is expanded along
headings every ``heading_step_deg``: speed through the water from the polar
(``avalon_common.core.polar.Polar``, the model's own, as the navigator uses) at the true
wind angle and speed of the weather field at that point and time, plus the surface current
gives the velocity over ground; the leg ends where that velocity carries the boat in the
step (great circles on the mean sphere, ``avalon_common.core.geodesy``). The wind and
current are taken at the start of each leg (explicit Euler in time; a step of an hour moves
a sailing boat far less than a forecast's grid spacing).

Constraints, all vectorised over the (points x headings) candidates:

* no-go zone: headings closer to the wind than the polar's best-VMG angle at that wind
  speed are not sailed (the polar also gives 0 there);
* a tack or gybe (the wind changes side from the previous leg) costs ``tack_penalty_s`` /
  ``gybe_penalty_s`` of the step's sailing time;
* a point where the true wind exceeds ``max_tws_mps`` or the wave height ``max_wave_m``
  (when the field has waves) is not sailed from or into;
* land: no leg crosses land or comes within the land mask's clearance of it
  (:class:`avalon_nav.core.landmask.LandMask`); legs must stay inside the weather field.

Pruning keeps, in each sector of ``sector_deg`` seen from the start, only the candidate
farthest from the start: the others are dominated (reached later than a point ahead of
them along the same bearing), as qtVlm's sector/wake pruning does. Each step the points of
the isochrone also try the direct leg to the destination (heading corrected for the cross
current); the first step where any can reach it gives the earliest arrival.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avalon_common.core.geodesy import gc_bearing, gc_destination, gc_distance_m
from avalon_common.core.polar import Polar
from avalon_common.core.weather import WeatherField, speed_dir_from

from .landmask import LandMask

TWO_PI = 2.0 * math.pi


class RoutingError(ValueError):
    """Bad routing input, or no route to the destination within the forecast."""


@dataclass(frozen=True)
class RouteOptions:
    """Routing parameters. ``step_s``: isochrone time step (s); ``heading_step_deg``: heading
    resolution; ``sector_deg``: pruning sector width seen from the start; penalties in s;
    ``max_tws_mps`` / ``max_wave_m``: limits the boat may be routed through; ``max_steps``:
    give up after this many isochrones; ``speed_factor`` (at the |TWA| degrees
    ``speed_factor_twa_deg``, or one value for all): the polar's speeds are multiplied by it
    (:meth:`~avalon_common.core.polar.Polar.scaled`), the boat as sailed against its polar."""

    step_s: float = 3600.0
    heading_step_deg: float = 5.0
    sector_deg: float = 1.0
    tack_penalty_s: float = 60.0
    gybe_penalty_s: float = 60.0
    max_tws_mps: float = math.inf
    max_wave_m: float = math.inf
    max_steps: int = 2000
    speed_factor: tuple[float, ...] = (1.0,)
    speed_factor_twa_deg: tuple[float, ...] = ()

    def check(self) -> None:
        """Raise :class:`RoutingError` for a parameter out of range."""
        checks = [
            (self.step_s > 0.0, "step_s must be > 0"),
            (0.5 <= self.heading_step_deg <= 45.0, "heading_step_deg must be in [0.5, 45]"),
            (0.05 <= self.sector_deg <= 30.0, "sector_deg must be in [0.05, 30]"),
            (self.tack_penalty_s >= 0.0 and self.gybe_penalty_s >= 0.0, "penalties must be >= 0"),
            (self.max_tws_mps > 0.0 and self.max_wave_m > 0.0, "max_tws_mps and max_wave_m must be > 0"),
            (self.max_steps >= 1, "max_steps must be >= 1"),
            (
                len(self.speed_factor) >= 1 and all(0.1 <= f <= 2.0 for f in self.speed_factor),
                "speed_factor values must be in [0.1, 2]",
            ),
            (
                len(self.speed_factor) == 1 or len(self.speed_factor_twa_deg) == len(self.speed_factor),
                "speed_factor_twa_deg needs one angle per speed_factor value",
            ),
            (
                all(0.0 <= a <= 180.0 for a in self.speed_factor_twa_deg)
                and all(np.diff(self.speed_factor_twa_deg) > 0.0),
                "speed_factor_twa_deg must be ascending angles in [0, 180]",
            ),
        ]
        for ok, msg in checks:
            if not ok:
                raise RoutingError(msg)


@dataclass(frozen=True)
class Waypoint:
    """A route point: WGS84 degrees, ``eta_s`` seconds after the start; the leg sailed INTO
    this point: ``heading_rad`` (compass, through the water), ``sog_mps``, and the true wind
    (``tws_mps``, ``twd_rad`` FROM) at its start. NaN at the start point."""

    lat_deg: float
    lon_deg: float
    eta_s: float
    heading_rad: float = math.nan
    sog_mps: float = math.nan
    tws_mps: float = math.nan
    twd_rad: float = math.nan


@dataclass(frozen=True)
class Route:
    """A computed route: waypoints from start to destination, ``eta_s`` (s after
    ``start_time_s``, POSIX s), the isochrones (each an (n, 2) array of lat, lon degrees,
    ordered by bearing from the start; isochrone k is at ``(k + 1) * step_s``)."""

    waypoints: tuple[Waypoint, ...]
    eta_s: float
    start_time_s: float
    step_s: float
    isochrones: tuple[np.ndarray, ...]

    @property
    def distance_m(self) -> float:
        """Length of the route along its legs (m)."""
        w = self.waypoints
        la = np.array([p.lat_deg for p in w])
        lo = np.array([p.lon_deg for p in w])
        return float(np.sum(gc_distance_m(la[:-1], lo[:-1], la[1:], lo[1:])))

    def to_json(self) -> dict[str, object]:
        """``{"eta_s", "start_time_s", "distance_m", "waypoints": [{"lat_deg", "lon_deg", "eta_s"}]}``."""
        return {
            "eta_s": self.eta_s,
            "start_time_s": self.start_time_s,
            "distance_m": self.distance_m,
            "waypoints": [
                {"lat_deg": p.lat_deg, "lon_deg": p.lon_deg, "eta_s": p.eta_s} for p in self.waypoints
            ],
        }


@dataclass
class _Front:
    """One isochrone: positions, the tack side of the leg into each point (+1 wind from
    starboard, -1 port, 0 at the start), parent index, and the leg's heading/sog/wind."""

    lat: np.ndarray
    lon: np.ndarray
    side: np.ndarray
    parent: np.ndarray
    heading: np.ndarray
    sog: np.ndarray
    tws: np.ndarray
    twd: np.ndarray
    edge: np.ndarray | None = None  # True on the outer edge (the isochrone proper)


class _NoGo:
    """The polar's no-go half-angle (rad) against wind speed, tabulated on its TWS grid."""

    def __init__(self, polar: Polar) -> None:
        self.tws = np.concatenate([[0.0], polar.tws_grid])
        angles = [polar.no_go_angle(float(w)) for w in polar.tws_grid]
        self.angle = np.concatenate([[angles[0]], angles])

    def __call__(self, tws: np.ndarray) -> np.ndarray:
        return np.interp(tws, self.tws, self.angle)


def _wrap_pi(a: np.ndarray) -> np.ndarray:
    return np.mod(a + math.pi, TWO_PI) - math.pi


class Router:
    """Isochrone router over ``polar`` (boat) and ``field`` (weather); ``land`` optional."""

    def __init__(
        self,
        polar: Polar,
        field: WeatherField,
        land: LandMask | None = None,
        options: RouteOptions | None = None,
    ) -> None:
        self.field = field
        self.land = land
        self.opt = options or RouteOptions()
        self.opt.check()
        self.polar = polar.scaled(self.opt.speed_factor, self.opt.speed_factor_twa_deg)
        self._nogo = _NoGo(self.polar)
        self._headings = np.radians(np.arange(0.0, 360.0, self.opt.heading_step_deg))

    # --- one step -------------------------------------------------------------------------

    def _weather_ok(
        self, lat: np.ndarray, lon: np.ndarray, t: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ok, tws, twd) at points: inside the field and within the wind/wave limits."""
        ok = self.field.covers(lat, lon)
        tws = np.full(lat.shape, np.nan)
        twd = np.full(lat.shape, np.nan)
        if np.any(ok):
            u, v = self.field.wind(lat[ok], lon[ok], t)
            s, d = speed_dir_from(u, v)
            tws[ok], twd[ok] = s, d
            lim = s <= self.opt.max_tws_mps
            if math.isfinite(self.opt.max_wave_m) and self.field.has_waves:
                hs = self.field.wave_height(lat[ok], lon[ok], t)
                lim &= ~(hs > self.opt.max_wave_m)
            ok[ok] = lim
        return ok, tws, twd

    def _water_speed(
        self, heading: np.ndarray, tws: np.ndarray, twd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(speed through the water m/s, twa rad signed + = wind from starboard) for headings."""
        twa = _wrap_pi(twd - heading)
        spd = self.polar.speed_array(twa, tws)
        spd = np.where(np.abs(twa) < self._nogo(tws), 0.0, spd)
        return np.nan_to_num(spd, nan=0.0), twa

    def _penalty(self, old_side: np.ndarray, twa: np.ndarray) -> np.ndarray:
        new_side = np.where(twa >= 0.0, 1, -1)
        change = (old_side != 0) & (new_side != old_side)
        pen = np.where(np.abs(twa) < 0.5 * math.pi, self.opt.tack_penalty_s, self.opt.gybe_penalty_s)
        return np.where(change, pen, 0.0)

    def _expand(
        self, f: _Front, t: float, start: tuple[float, float], dest: tuple[float, float]
    ) -> _Front | None:
        """The next isochrone from ``f`` at time ``t`` (None if nothing can move)."""
        dt = self.opt.step_s
        ok, tws, twd = self._weather_ok(f.lat, f.lon, t)
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            return None
        h = self._headings[None, :]
        tw, td = tws[idx, None], twd[idx, None]
        spd, twa = self._water_speed(h, tw, td)
        cu, cv = self.field.current(f.lat[idx], f.lon[idx], t)
        vn = spd * np.cos(h) + cv[:, None]
        ve = spd * np.sin(h) + cu[:, None]
        sail = np.maximum(dt - self._penalty(f.side[idx, None], twa), 0.0)
        dist = np.hypot(vn, ve) * sail
        cog = np.mod(np.arctan2(ve, vn), TWO_PI)
        moving = (spd > 0.0) & (dist > 0.0)
        pi, hj = np.nonzero(moving)
        parent = idx[pi]
        lat, lon = gc_destination(f.lat[parent], f.lon[parent], cog[pi, hj], dist[pi, hj])
        keep = self.field.covers(lat, lon)
        if math.isfinite(self.opt.max_tws_mps) or math.isfinite(self.opt.max_wave_m):
            # nor sailed into: the limits hold at the end of the leg too
            keep[keep] = self._weather_ok(lat[keep], lon[keep], t + dt)[0]
        side = np.where(twa[pi, hj] >= 0.0, 1, -1)
        cand = (lat, lon, parent, hj, side, (dist / dt)[pi, hj], tw[pi, 0], td[pi, 0])
        cand = tuple(a[keep] for a in cand)
        if self.land is not None and len(cand[0]):
            p = cand[2]
            clear = self.land.legs_clear(f.lat[p], f.lon[p], cand[0], cand[1], length_m=cand[5] * dt)
            cand = tuple(a[clear] for a in cand)
        if len(cand[0]) == 0:
            return None
        lat, lon, parent, hj, side, sog, tw1, td1 = cand
        to_dest = gc_distance_m(lat, lon, dest[0], dest[1])
        progress = gc_distance_m(f.lat, f.lon, dest[0], dest[1])[parent] - to_dest
        sel, edge = self._prune(lat, lon, start, to_dest, progress, sog * dt)
        return _Front(
            lat[sel],
            lon[sel],
            side[sel],
            parent[sel],
            self._headings[hj[sel]],
            sog[sel],
            tw1[sel],
            td1[sel],
            edge,
        )

    def _prune(
        self,
        lat: np.ndarray,
        lon: np.ndarray,
        start: tuple[float, float],
        to_dest: np.ndarray,
        progress_m: np.ndarray,
        leg_m: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(indices, on-the-edge flags) kept in each sector (by bearing from the start): the
        candidate farthest from the start (the isochrone's outer edge) and, among the candidates whose leg
        brought them closer to the destination by a tenth of its length or more
        (``progress_m`` >= 0.1 ``leg_m``), the one nearest the destination. The second
        matters behind land or a no-sail area, where the reachable set is not star-shaped
        from the start and its outer edge passes the destination by; the progress condition
        keeps points stuck against the obstacle from holding those sectors."""
        b = gc_bearing(start[0], start[1], lat, lon)
        d = gc_distance_m(start[0], start[1], lat, lon)
        sector = np.floor(np.degrees(b) / self.opt.sector_deg)
        keep = []
        # one float sort per criterion: sector * 1e8 m + key (every key is < 4e7 m)
        for key, valid in ((-d, None), (to_dest, progress_m >= 0.1 * leg_m)):
            combined = sector * 1e8 + key
            if valid is not None:
                combined = np.where(valid, combined, np.inf)
            order = np.argsort(combined, kind="stable")
            so = sector[order]
            first = np.ones(len(order), dtype=bool)
            first[1:] = so[1:] != so[:-1]
            first &= np.isfinite(combined[order])
            keep.append(order[first])
        flag = np.zeros(len(lat), dtype=np.int8)
        flag[keep[1]] = 1
        flag[keep[0]] = 2
        sel = np.flatnonzero(flag)
        return sel, flag[sel] == 2

    def _arrival(
        self, f: _Front, t: float, dest: tuple[float, float]
    ) -> tuple[float, int, float, float, float, float] | None:
        """Earliest direct arrival from the isochrone within this step:
        (time s, point index, heading, sog, tws, twd), or None."""
        dt = self.opt.step_s
        ok, tws, twd = self._weather_ok(f.lat, f.lon, t)
        if not np.any(ok):
            return None
        idx = np.flatnonzero(ok)
        lat, lon = f.lat[idx], f.lon[idx]
        dist = gc_distance_m(lat, lon, dest[0], dest[1])
        brg = gc_bearing(lat, lon, dest[0], dest[1])
        cu, cv = self.field.current(lat, lon, t)
        c_along = cv * np.cos(brg) + cu * np.sin(brg)
        c_cross = -cv * np.sin(brg) + cu * np.cos(brg)  # to the right of the course
        h = brg.copy()
        for _ in range(3):  # steer up-current so that the course over ground is the bearing
            spd, twa = self._water_speed(h, tws[idx], twd[idx])
            h = brg - np.arcsin(np.clip(c_cross / np.maximum(spd, 1e-6), -1.0, 1.0))
        spd, twa = self._water_speed(h, tws[idx], twd[idx])
        sog = spd * np.cos(h - brg) + c_along
        pen = self._penalty(f.side[idx], twa)
        reach = (spd > 0.0) & (sog > 0.0) & (dist <= sog * np.maximum(dt - pen, 0.0))
        reach &= np.abs(c_cross) < spd  # the heading correction is possible
        if self.land is not None and np.any(reach):
            r = np.flatnonzero(reach)
            reach[r] = self.land.legs_clear(
                lat[r], lon[r], np.full(len(r), dest[0]), np.full(len(r), dest[1])
            )
        if not np.any(reach):
            return None
        arrive = np.where(reach, t + pen + dist / np.maximum(sog, 1e-9), np.inf)
        k = int(np.argmin(arrive))
        return (
            float(arrive[k]),
            int(idx[k]),
            float(np.mod(h[k], TWO_PI)),
            float(sog[k]),
            float(tws[idx[k]]),
            float(twd[idx[k]]),
        )

    # --- the whole route ------------------------------------------------------------------

    def route(self, start: tuple[float, float], dest: tuple[float, float], t0_s: float) -> Route:
        """The fastest route from ``start`` to ``dest`` (lat, lon degrees) leaving at ``t0_s``
        (POSIX s). Raises :class:`RoutingError` when there is none within the forecast."""
        self._check_ends(start, dest, t0_s)
        one = np.ones(1)
        nan = np.full(1, np.nan)
        front = _Front(
            np.array([start[0]]),
            np.array([start[1]]),
            np.zeros(1, dtype=int),
            -one.astype(int),
            nan,
            nan,
            nan,
            nan,
        )
        fronts = [front]
        best_d = float(gc_distance_m(start[0], start[1], dest[0], dest[1]))
        for k in range(self.opt.max_steps):
            t = t0_s + k * self.opt.step_s
            if t > self.field.t_end_s:
                break
            arr = self._arrival(front, t, dest)
            if arr is not None:
                return self._build(fronts, arr, dest, t0_s)
            if t + self.opt.step_s > self.field.t_end_s:
                break
            nxt = self._expand(front, t, start, dest)
            if nxt is None:
                raise RoutingError(
                    f"no way on from the isochrone at {(t - t0_s) / 3600.0:.1f} h "
                    "(land, the wind limits or the forecast area close it)"
                )
            front = nxt
            fronts.append(front)
            best_d = min(best_d, float(np.min(gc_distance_m(front.lat, front.lon, dest[0], dest[1]))))
        raise RoutingError(
            f"destination not reached within the forecast ({len(fronts) - 1} steps of "
            f"{self.opt.step_s / 3600.0:g} h); closest approach {best_d / 1852.0:.1f} NM"
        )

    def _check_ends(self, start: tuple[float, float], dest: tuple[float, float], t0_s: float) -> None:
        for name, (la, lo) in (("start", start), ("destination", dest)):
            if not (math.isfinite(la) and math.isfinite(lo) and -90.0 < la < 90.0):
                raise RoutingError(f"{name} {la}, {lo} is not a valid position")
            if not bool(self.field.covers(la, lo)):
                raise RoutingError(f"{name} {la:.4f}, {lo:.4f} is outside the weather field")
            if self.land is not None and bool(self.land.blocked(la, lo)):
                raise RoutingError(
                    f"{name} {la:.4f}, {lo:.4f} is on land or within {self.land.clearance_m:.0f} m of it"
                )
        if self.field.t_start_s == self.field.t_end_s:
            raise RoutingError("the forecast is valid at a single time; hold it constant with persist")
        if not (self.field.t_start_s <= t0_s < self.field.t_end_s):
            raise RoutingError("the start time is outside the forecast")

    def _build(
        self,
        fronts: list[_Front],
        arr: tuple[float, int, float, float, float, float],
        dest: tuple[float, float],
        t0_s: float,
    ) -> Route:
        t_arr, i, heading, sog, tws, twd = arr
        pts = [Waypoint(dest[0], dest[1], t_arr - t0_s, heading, sog, tws, twd)]
        for k in range(len(fronts) - 1, -1, -1):
            f = fronts[k]
            pts.append(
                Waypoint(
                    float(f.lat[i]),
                    float(f.lon[i]),
                    k * self.opt.step_s,
                    float(f.heading[i]),
                    float(f.sog[i]),
                    float(f.tws[i]),
                    float(f.twd[i]),
                )
            )
            i = int(f.parent[i])
        isos = tuple(
            np.column_stack([f.lat[f.edge], f.lon[f.edge]])
            if f.edge is not None
            else np.column_stack([f.lat, f.lon])
            for f in fronts[1:]
        )
        return Route(tuple(pts[::-1]), t_arr - t0_s, t0_s, self.opt.step_s, isos)


def land_box(
    start: tuple[float, float], dest: tuple[float, float], margin_deg: float = 1.0, grow: float = 0.3
) -> tuple[float, float, float, float]:
    """A lat/lon box (lat_min, lat_max, lon_min, lon_max) round start and destination,
    widened by ``grow`` of its span and ``margin_deg``: where a route may go."""
    lat_a, lat_b = sorted((start[0], dest[0]))
    dlon = (dest[1] - start[1] + 180.0) % 360.0 - 180.0
    lon_a, lon_b = sorted((start[1], start[1] + dlon))
    span = max(lat_b - lat_a, (lon_b - lon_a) * math.cos(math.radians(0.5 * (lat_a + lat_b))))
    pad = margin_deg + grow * span
    coslat = max(0.1, math.cos(math.radians(max(abs(lat_a), abs(lat_b)))))
    return (
        max(-88.0, lat_a - pad),
        min(88.0, lat_b + pad),
        lon_a - pad / coslat,
        lon_b + pad / coslat,
    )


def compute_route(
    polar: Polar,
    field: WeatherField,
    start: tuple[float, float],
    dest: tuple[float, float],
    t0_s: float,
    options: RouteOptions | None = None,
    land: LandMask | None = None,
) -> Route:
    """One-call form of :meth:`Router.route`."""
    return Router(polar, field, land, options).route(start, dest, t0_s)
