"""Mission files: a route of geodetic waypoints, parsed and validated.

File format (YAML)::

    name: harbour-loop          # optional, free text
    loop: false                 # optional: start over at the first waypoint after the last
    default_radius_m: 15        # optional: radius for waypoints that give none (default 10 m)
    hold: true                  # optional: after the last waypoint, station-keep there
    hold_radius_m: 20           # optional: hold radius, default the last waypoint's radius
    waypoints:                  # required, at least one
      - {name: A, lat: 47.3700, lon: 8.5400, radius_m: 10}
      - {lat: 47.3710, lon: 8.5420}

``hold`` may also be a mapping ``{radius_m: 20}``. Latitudes/longitudes are WGS84 degrees;
radii metres. Any problem raises :class:`MissionError` with a one-line message naming it.
The local conversion uses a geodesy frame with the ``avalon_common.core.geodesy.LocalFrame``
signature (``to_ned(lat, lon) -> (x, y)`` metres, NED).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import yaml

DEFAULT_RADIUS_M = 10.0

_TOP_KEYS = {"name", "loop", "default_radius_m", "hold", "hold_radius_m", "waypoints"}
_WP_KEYS = {"name", "lat", "lon", "radius_m"}


class MissionError(ValueError):
    """A mission file or route is invalid; the message is one line naming the problem."""


class FrameLike(Protocol):
    """Geodetic <-> local NED conversion (``avalon_common.core.geodesy.LocalFrame``)."""

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        """(x north, y east) metres of a WGS84 position in degrees."""
        ...

    def to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        """(lat, lon) degrees of a local NED position in metres."""
        ...


@dataclass(frozen=True)
class GeoWaypoint:
    """One waypoint: WGS84 ``lat``/``lon`` degrees, acceptance ``radius_m`` > 0, a name."""

    lat: float
    lon: float
    radius_m: float
    name: str


@dataclass(frozen=True)
class LocalWaypoint:
    """One waypoint in the local NED frame: ``x`` north / ``y`` east metres, radius metres."""

    x: float
    y: float
    radius_m: float
    name: str


@dataclass(frozen=True)
class Mission:
    """A validated route. ``hold_radius_m`` is NaN when the last waypoint's radius applies."""

    waypoints: tuple[GeoWaypoint, ...]
    loop: bool = False
    hold: bool = True
    hold_radius_m: float = math.nan
    name: str = ""

    def to_local(self, frame: FrameLike) -> LocalRoute:
        """Convert every waypoint to the local NED frame of ``frame``."""
        wps = []
        for i, wp in enumerate(self.waypoints):
            x, y = frame.to_ned(wp.lat, wp.lon)
            if not (math.isfinite(x) and math.isfinite(y)):
                raise MissionError(f"waypoint {i} ({wp.name}): cannot convert to the local frame")
            wps.append(LocalWaypoint(float(x), float(y), wp.radius_m, wp.name))
        hold_r = self.hold_radius_m if math.isfinite(self.hold_radius_m) else wps[-1].radius_m
        return LocalRoute(tuple(wps), loop=self.loop, hold=self.hold, hold_radius_m=hold_r, name=self.name)


@dataclass(frozen=True)
class LocalRoute:
    """A route in the local NED frame, ready for the :class:`~avalon_nav.core.skipper.Skipper`."""

    waypoints: tuple[LocalWaypoint, ...]
    loop: bool = False
    hold: bool = True
    hold_radius_m: float = DEFAULT_RADIUS_M
    name: str = ""

    def __post_init__(self) -> None:
        if not self.waypoints:
            raise MissionError("route: no waypoints")
        for i, wp in enumerate(self.waypoints):
            if not (math.isfinite(wp.x) and math.isfinite(wp.y)):
                raise MissionError(f"waypoint {i} ({wp.name}): position is not finite")
            if not (wp.radius_m > 0.0 and math.isfinite(wp.radius_m)):
                raise MissionError(f"waypoint {i} ({wp.name}): radius_m must be > 0, got {wp.radius_m}")
        if not (self.hold_radius_m > 0.0 and math.isfinite(self.hold_radius_m)):
            raise MissionError(f"route: hold_radius_m must be > 0, got {self.hold_radius_m}")


def _number(value: object, what: str) -> float:
    # bool is an int subclass in Python; "lat: yes" must not become 1.0.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise MissionError(f"{what} must be finite, got {value!r}")
    return v


def _radius(value: object, what: str) -> float:
    r = _number(value, what)
    if r <= 0.0:
        raise MissionError(f"{what} must be > 0, got {value!r}")
    return r


def _bool(value: object, what: str) -> bool:
    if not isinstance(value, bool):
        raise MissionError(f"{what} must be true or false, got {value!r}")
    return value


def parse_mission(data: object) -> Mission:
    """Validate a mission given as a mapping (parsed YAML, or built from a Route message).

    Raises :class:`MissionError` for: a non-mapping document, unknown keys, a missing or
    empty ``waypoints`` list, missing / non-numeric / non-finite / out-of-range ``lat`` or
    ``lon``, ``radius_m`` <= 0, and badly typed ``loop``/``hold``.
    """
    if not isinstance(data, Mapping):
        raise MissionError(f"mission: expected a mapping at the top level, got {type(data).__name__}")
    unknown = sorted(str(k) for k in data if k not in _TOP_KEYS)
    if unknown:
        raise MissionError(f"mission: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_TOP_KEYS))})")
    name = str(data.get("name", "") or "")
    loop = _bool(data.get("loop", False), "mission: loop")
    default_r = _radius(data.get("default_radius_m", DEFAULT_RADIUS_M), "mission: default_radius_m")
    hold_raw = data.get("hold", True)
    hold_radius = math.nan
    if isinstance(hold_raw, Mapping):
        extra = sorted(str(k) for k in hold_raw if k != "radius_m")
        if extra:
            raise MissionError(f"mission: unknown key {extra[0]!r} in hold (allowed: radius_m)")
        hold = True
        if "radius_m" in hold_raw:
            hold_radius = _radius(hold_raw["radius_m"], "mission: hold.radius_m")
    else:
        hold = _bool(hold_raw, "mission: hold")
    if "hold_radius_m" in data:
        hold_radius = _radius(data["hold_radius_m"], "mission: hold_radius_m")

    if "waypoints" not in data or data["waypoints"] is None:
        raise MissionError("mission: no waypoints (empty route)")
    raw_wps = data["waypoints"]
    if not isinstance(raw_wps, (list, tuple)):
        raise MissionError(f"mission: waypoints must be a list, got {type(raw_wps).__name__}")
    if len(raw_wps) == 0:
        raise MissionError("mission: no waypoints (empty route)")

    wps = []
    for i, raw in enumerate(raw_wps):
        if not isinstance(raw, Mapping):
            raise MissionError(f"waypoint {i}: expected a mapping with lat/lon, got {raw!r}")
        wp_name = str(raw.get("name", f"wp{i}"))
        label = f"waypoint {i} ({wp_name})"
        unknown = sorted(str(k) for k in raw if k not in _WP_KEYS)
        if unknown:
            raise MissionError(
                f"{label}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_WP_KEYS))})"
            )
        for key in ("lat", "lon"):
            if key not in raw or raw[key] is None:
                raise MissionError(f"{label}: missing {key}")
        lat = _number(raw["lat"], f"{label}: lat")
        lon = _number(raw["lon"], f"{label}: lon")
        if not -90.0 <= lat <= 90.0:
            raise MissionError(f"{label}: lat {lat} outside [-90, 90] deg")
        if not -180.0 <= lon <= 180.0:
            raise MissionError(f"{label}: lon {lon} outside [-180, 180] deg")
        radius = _radius(raw.get("radius_m", default_r), f"{label}: radius_m")
        wps.append(GeoWaypoint(lat, lon, radius, wp_name))
    return Mission(tuple(wps), loop=loop, hold=hold, hold_radius_m=hold_radius, name=name)


def load_mission(source: str | Path) -> Mission:
    """Read and validate a mission YAML file; :class:`MissionError` names any problem."""
    path = Path(source)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise MissionError(f"mission file {path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise MissionError(f"mission file {path}: YAML syntax error{where}") from None
    if data is None:
        raise MissionError(f"mission file {path}: empty file (empty route)")
    try:
        return parse_mission(data)
    except MissionError as exc:
        raise MissionError(f"mission file {path.name}: {exc}") from None


def mission_from_source(source: str | Path | Mapping[str, Any] | Mission) -> Mission:
    """Accept a path, a mapping or an already parsed :class:`Mission`."""
    if isinstance(source, Mission):
        return source
    if isinstance(source, Mapping):
        return parse_mission(source)
    return load_mission(source)


__all__ = [
    "MissionError",
    "FrameLike",
    "GeoWaypoint",
    "LocalWaypoint",
    "Mission",
    "LocalRoute",
    "parse_mission",
    "load_mission",
    "mission_from_source",
    "DEFAULT_RADIUS_M",
]
