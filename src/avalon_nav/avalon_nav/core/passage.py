"""The weather router at sea: one destination, a forecast, and the route the skipper sails.

:class:`PassageRouter` is what the ``router`` node and the batch stack run. It holds the
destination, the loaded forecast (a :class:`~avalon_common.core.weather.WeatherField`) with
its land mask, and a :class:`~avalon_nav.core.replan.Replanner`. :meth:`PassageRouter.update`
is called with the boat's position and the time; when a replan is due (first plan, new
forecast, off track, period) it computes an isochrone route from the boat to the
destination and returns it as a :class:`~avalon_nav.core.mission.Mission` for the skipper:
the route's waypoints after the boat's own position, the intermediate ones with
``waypoint_radius_m`` (the skipper also passes a mark by crossing the line at it square to
the leg, so a radius of a few hundred metres keeps the boat on the planned track without
circling back), the destination with its own radius.

Times are POSIX seconds (the forecast's clock); positions WGS84 degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from avalon_common.core.geodesy import gc_distance_m
from avalon_common.core.polar import Polar
from avalon_common.core.weather import WeatherField

from .landmask import LandMask, LandMaskError
from .mission import GeoWaypoint, Mission
from .replan import PlanStatus, Replanner, ReplanPolicy
from .routing import Route, RouteOptions, Router, RoutingError, land_box


@dataclass(frozen=True)
class Destination:
    """Where the passage ends: WGS84 degrees, ``radius_m`` (arrived inside it), ``name``."""

    lat_deg: float
    lon_deg: float
    radius_m: float = 100.0
    name: str = "destination"

    def __post_init__(self) -> None:
        ok = math.isfinite(self.lat_deg) and math.isfinite(self.lon_deg) and -90.0 < self.lat_deg < 90.0
        if not ok or not self.radius_m > 0.0:
            raise RoutingError(f"destination {self.lat_deg}, {self.lon_deg} r {self.radius_m} m is not valid")


@dataclass(frozen=True)
class PassageConfig:
    """How the router plans: ``options`` (isochrone step, headings, penalties, limits),
    ``clearance_m`` from land, ``waypoint_radius_m`` of the intermediate marks, the replan
    ``policy``, ``land``: check land at all (off only for open-ocean tests)."""

    options: RouteOptions = field(default_factory=RouteOptions)
    clearance_m: float = 1000.0
    waypoint_radius_m: float = 300.0
    policy: ReplanPolicy = field(default_factory=ReplanPolicy)
    land: bool = True

    def __post_init__(self) -> None:
        self.options.check()
        if not (self.clearance_m >= 0.0 and self.waypoint_radius_m > 0.0):
            raise RoutingError("clearance_m must be >= 0 and waypoint_radius_m > 0")


@dataclass(frozen=True)
class Plan:
    """A replan: the route, the skipper's mission from it, the time (POSIX s) and the reason."""

    route: Route
    mission: Mission
    t_s: float
    reason: str


class PassageRouter:
    """See the module docstring."""

    def __init__(self, polar: Polar, config: PassageConfig | None = None) -> None:
        self.polar = polar
        self.config = config or PassageConfig()
        self.replanner = Replanner(self.config.policy)
        self.field: WeatherField | None = None
        self.destination: Destination | None = None
        self.replans = 0
        self.message = ""
        self.failed = False
        self._land: LandMask | None = None
        self._land_key: tuple[float, float, float, float] | None = None

    # --- inputs ---------------------------------------------------------------------------
    def load_forecast(self, fld: WeatherField) -> None:
        """A new forecast: the next :meth:`update` replans with it."""
        self.field = fld
        self.replanner.forecast_loaded()

    def set_destination(self, dest: Destination) -> None:
        """A new destination: the next :meth:`update` plans to it from scratch."""
        if dest != self.destination:
            self.destination = dest
            self.replanner = Replanner(self.config.policy)

    # --- the plan -------------------------------------------------------------------------
    def arrived(self, lat_deg: float, lon_deg: float) -> bool:
        """The boat is inside the destination's radius."""
        d = self.destination
        if d is None:
            return False
        return float(gc_distance_m(lat_deg, lon_deg, d.lat_deg, d.lon_deg)) <= d.radius_m

    def update(self, t_s: float, lat_deg: float, lon_deg: float) -> Plan | None:
        """Replan when due; the new :class:`Plan`, or None (no change, or routing failed:
        then :attr:`message` says why and the previous route stays)."""
        if self.field is None or self.destination is None:
            return None
        if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)) or self.arrived(lat_deg, lon_deg):
            return None
        try:
            reason = self.replanner.due(t_s, lat_deg, lon_deg)
        except RoutingError:
            reason = "first plan"
        if reason is None:
            return None
        return self.plan(t_s, lat_deg, lon_deg, reason)

    def plan(self, t_s: float, lat_deg: float, lon_deg: float, reason: str) -> Plan | None:
        """Compute a route from the boat now (see :meth:`update`)."""
        assert self.field is not None and self.destination is not None
        dest = (self.destination.lat_deg, self.destination.lon_deg)
        try:
            land = self._land_for((lat_deg, lon_deg), dest)
            route = Router(self.polar, self.field, land, self.config.options).route(
                (lat_deg, lon_deg), dest, t_s
            )
        except (RoutingError, LandMaskError) as exc:
            self.failed = True
            self.message = f"routing failed ({reason}): {exc}"
            self.replanner.failed(t_s)
            return None
        self.replanner.planned(route, t_s, reason)
        self.replans += 1
        self.failed = False
        self.message = ""
        return Plan(route, self.mission_of(route), t_s, reason)

    def _land_for(self, start: tuple[float, float], dest: tuple[float, float]) -> LandMask | None:
        if not self.config.land:
            return None
        box = land_box(start, dest)
        k = self._land_key
        inside = k is not None and k[0] <= box[0] and box[1] <= k[1] and k[2] <= box[2] and box[3] <= k[3]
        if not inside:  # the mask of the first plan covers every later one from on its track
            self._land = LandMask.for_box(*box, clearance_m=self.config.clearance_m)
            self._land_key = box
        return self._land

    def mission_of(self, route: Route) -> Mission:
        """The skipper's marks from a route (its waypoints after the start)."""
        assert self.destination is not None
        pts = route.waypoints[1:]
        r = self.config.waypoint_radius_m
        marks = [GeoWaypoint(p.lat_deg, p.lon_deg, r, f"R{i + 1}") for i, p in enumerate(pts[:-1])]
        d = self.destination
        marks.append(GeoWaypoint(d.lat_deg, d.lon_deg, d.radius_m, d.name))
        return Mission(tuple(marks), loop=False, hold=True, name=f"route to {d.name}")

    def status(self, t_s: float, lat_deg: float, lon_deg: float) -> PlanStatus:
        """Where the boat stands on the current plan (NaN fields without one)."""
        if self.replanner.route is None or not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
            return PlanStatus(math.nan, math.nan, math.nan, math.nan, self.replanner.last_reason)
        return self.replanner.status(t_s, lat_deg, lon_deg)
