"""The live dashboard's picture of the boat, built from messages given as plain mappings.

Pure Python (no rclpy): the dashboard node turns every message into a mapping with the
generic :func:`avalon_tools.core.echo.message_to_ordereddict` and calls
:meth:`DashboardState.update`; :meth:`DashboardState.snapshot` is the JSON the page draws
(NaN/inf become null). Positions are in one local NED frame: the route's origin, else the
first position seen; the track is kept in WGS84 and re-projected when the origin changes.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from avalon_common.core.geodesy import LocalFrame

if TYPE_CHECKING:
    from avalon_common.core.polar import Polar

#: topics (relative) the dashboard listens to, with their types
TOPICS: dict[str, str] = {
    "sim/truth": "avalon_msgs/msg/SimTruth",
    "gps/fix": "sensor_msgs/msg/NavSatFix",
    "gps/vel": "geometry_msgs/msg/TwistStamped",
    "wind/apparent": "avalon_msgs/msg/Wind",
    "actuators/state": "avalon_msgs/msg/ActuatorState",
    "control/actuators": "avalon_msgs/msg/ActuatorCommand",
    "control/status": "avalon_msgs/msg/ControllerStatus",
    "nav/heading_cmd": "avalon_msgs/msg/HeadingCommand",
    "nav/waypoint": "avalon_msgs/msg/Waypoint",
    "ais/report": "avalon_msgs/msg/AisReport",
    "avoidance/status": "avalon_msgs/msg/AvoidanceStatus",
    "health/status": "avalon_msgs/msg/HealthStatus",
    "mission/route": "avalon_msgs/msg/Route",
    "mission/status": "avalon_msgs/msg/MissionStatus",
    "router/status": "avalon_msgs/msg/RouterStatus",
}
#: topics published latched (reliable, transient local): subscribe so to get the last one
LATCHED_TOPICS = {"mission/route", "mission/status", "router/status"}

# Labels keyed by a message field as received (any JSON value; unknown ones are not found).
LEVELS: dict[object, str] = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
FAILSAFES: dict[object, str] = {
    0: "none",
    1: "GPS dead reckoning",
    2: "IMU: COG heading",
    3: "wind: last good",
    4: "safe sail",
}
MISSION_STATES: dict[object, str] = {0: "idle", 1: "sailing", 2: "holding", 3: "done"}
ROUTER_STATES: dict[object, str] = {0: "idle", 1: "routing", 2: "failed", 3: "arrived"}
THREATS = {0: "none", 1: "low", 2: "medium", 3: "high"}
SITUATIONS = {
    0: "none",
    1: "head-on",
    2: "crossing, give way",
    3: "crossing, stand on",
    4: "overtaking",
    5: "overtaken",
}
POINTS_OF_SAIL: dict[object, str] = {
    0: "in irons",
    1: "close hauled",
    2: "beam reach",
    3: "broad reach",
    4: "running",
}
CONTACT_TIMEOUT_S = 600.0


def _num(v: object) -> float | None:
    """JSON-safe float: NaN/inf/non-numbers -> None."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v) if math.isfinite(v) else None


def _valid_latlon(lat: Any, lon: Any) -> bool:
    return _num(lat) is not None and _num(lon) is not None and -90 <= lat <= 90 and -180 <= lon <= 180


class DashboardState:
    """Thread-safe aggregate of the latest messages; ``clock()`` is wall seconds (ages)."""

    def __init__(
        self,
        track_points: int = 3000,
        track_spacing_m: float = 2.0,
        clock: Callable[[], float] = time.monotonic,
        polar: Polar | None = None,
    ) -> None:
        self._lock = threading.Lock()
        self._clock = clock
        self.polar = polar
        self.version = 0
        self._last: dict[str, tuple[float, Mapping[str, Any]]] = {}
        self._counts: dict[str, int] = {}
        self._origin: tuple[float, float] | None = None
        self._origin_from_route = False
        self._frame: LocalFrame | None = None
        self._track_ll: deque[tuple[float, float]] = deque(maxlen=track_points)
        self._track_xy: deque[tuple[float, float]] = deque(maxlen=track_points)
        self._spacing = track_spacing_m
        self._ais: dict[int, tuple[float, Mapping[str, Any]]] = {}
        self._names: dict[int, str] = {}

    # --- frame -----------------------------------------------------------------------------
    def _set_origin(self, lat: float, lon: float, from_route: bool) -> None:
        self._origin = (lat, lon)
        self._origin_from_route = from_route
        self._frame = LocalFrame(lat, lon)
        self._track_xy = deque(
            (self._frame.to_ned(a, b) for a, b in self._track_ll), maxlen=self._track_xy.maxlen
        )

    def _xy(self, lat: Any, lon: Any) -> tuple[float | None, float | None]:
        if self._frame is None or not _valid_latlon(lat, lon):
            return None, None
        x, y = self._frame.to_ned(float(lat), float(lon))
        return x, y

    # --- input -----------------------------------------------------------------------------
    def update(self, topic: str, msg: Mapping[str, Any]) -> None:
        """Take one message of ``topic`` (relative name, any namespace prefix allowed)."""
        key = next((k for k in TOPICS if topic.lstrip("/") == k or topic.endswith("/" + k)), None)
        if key is None:
            return
        now = self._clock()
        with self._lock:
            self._last[key] = (now, msg)
            self._counts[key] = self._counts.get(key, 0) + 1
            if key == "mission/route":
                lat, lon = msg.get("origin_latitude", math.nan), msg.get("origin_longitude", math.nan)
                wps = msg.get("waypoints") or []
                if not _valid_latlon(lat, lon) and wps:
                    lat, lon = wps[0].get("latitude", math.nan), wps[0].get("longitude", math.nan)
                if _valid_latlon(lat, lon):
                    self._set_origin(float(lat), float(lon), True)
            elif key in ("sim/truth", "gps/fix"):
                if key == "gps/fix" and self._fresh("sim/truth", now, 2.0):
                    pass  # the truth draws the track while it is there
                else:
                    self._add_track(msg.get("latitude"), msg.get("longitude"))
            elif key == "ais/report":
                mmsi = int(msg.get("mmsi", 0))
                if msg.get("name"):
                    self._names[mmsi] = str(msg["name"]).strip()
                if msg.get("has_position") and not msg.get("own_ship"):
                    self._ais[mmsi] = (now, msg)
            self.version += 1

    def _add_track(self, lat: Any, lon: Any) -> None:
        if not _valid_latlon(lat, lon):
            return
        lat, lon = float(lat), float(lon)
        if self._frame is None:
            self._set_origin(lat, lon, False)
        assert self._frame is not None
        x, y = self._frame.to_ned(lat, lon)
        if self._track_xy:
            px, py = self._track_xy[-1]
            if math.hypot(x - px, y - py) < self._spacing:
                return
        self._track_ll.append((lat, lon))
        self._track_xy.append((x, y))

    def _fresh(self, key: str, now: float, max_age_s: float) -> bool:
        got = self._last.get(key)
        return got is not None and now - got[0] <= max_age_s

    def _msg(self, key: str) -> Mapping[str, Any] | None:
        got = self._last.get(key)
        return got[1] if got else None

    # --- output ----------------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Everything the page shows, JSON-ready."""
        now = self._clock()
        with self._lock:
            return self._snapshot(now)

    def _snapshot(self, now: float) -> dict[str, Any]:
        truth = self._msg("sim/truth")
        status = self._msg("control/status")
        hcmd = self._msg("nav/heading_cmd")
        boat = self._boat(now, truth, status, hcmd)
        speed = _speed(truth, self._msg("gps/vel"))
        true_wind = _true_wind(truth, hcmd)
        speed["polar"] = self._polar_speed(boat["heading"], true_wind)
        route = self._msg("mission/route")
        waypoints = self._waypoints(route)
        wp_msg = self._msg("nav/waypoint")
        current_wp = int(wp_msg["index"]) if wp_msg is not None and "index" in wp_msg else None
        av = self._msg("avoidance/status")
        return {
            "version": self.version,
            "sim_time": _sim_time(truth),
            "origin": list(self._origin) if self._origin else None,
            "boat": boat,
            "speed": speed,
            "true_wind": true_wind,
            "apparent_wind": _apparent_wind(self._msg("wind/apparent"), truth),
            "current": _current(truth),
            "waves": _waves(truth),
            "track": [[round(x, 2), round(y, 2)] for x, y in self._track_xy],
            "waypoints": waypoints,
            "current_waypoint": current_wp,
            "evasive": self._evasive(av),
            "avoidance": {
                "active": bool(av.get("active")),
                "reason": av.get("reason", ""),
                "min_cpa": _num(av.get("min_cpa")),
            }
            if av
            else None,
            "contacts": self._contacts(now, av),
            "health": _health(self._msg("health/status")),
            "mission": _mission(self._msg("mission/status"), route, current_wp, len(waypoints)),
            "router": _router(self._msg("router/status")),
            "nav": _nav(hcmd),
            "ages": {k: round(now - t, 2) for k, (t, _) in self._last.items()},
            "counts": dict(self._counts),
        }

    def _boat(
        self,
        now: float,
        truth: Mapping[str, Any] | None,
        status: Mapping[str, Any] | None,
        hcmd: Mapping[str, Any] | None,
    ) -> dict[str, Any]:
        """Position (the truth while fresh, else the GPS fix), heading, rates, actuators."""
        fix = self._msg("gps/fix")
        act = self._msg("actuators/state")
        cmd = self._msg("control/actuators")
        boat: dict[str, Any] = {"x": None, "y": None, "latitude": None, "longitude": None}
        src = truth if truth is not None and self._fresh("sim/truth", now, 5.0) else fix
        if src is not None and _valid_latlon(src.get("latitude"), src.get("longitude")):
            boat["latitude"], boat["longitude"] = _num(src["latitude"]), _num(src["longitude"])
            boat["x"], boat["y"] = self._xy(src["latitude"], src["longitude"])
        heading = truth.get("heading") if truth is not None else (status.get("heading") if status else None)
        boat["heading"] = _num(heading)
        boat["desired_heading"] = (
            _num(status.get("desired_heading")) if status else (_num(hcmd.get("heading")) if hcmd else None)
        )
        boat["yaw_rate"] = (
            _num(truth.get("yaw_rate")) if truth else (_num(status.get("yaw_rate")) if status else None)
        )
        boat["heel"] = _num(truth.get("heel")) if truth else None
        meas = act if act is not None else truth
        for k in ("rudder_left", "rudder_right", "sail"):
            boat[k] = _num(meas.get(k)) if meas is not None else None
            boat[k + "_cmd"] = _num(cmd.get(k)) if cmd is not None else None
        return boat

    def _polar_speed(self, heading: float | None, true_wind: Mapping[str, Any]) -> float | None:
        """The polar's boat speed (m/s) at the true wind angle of ``heading``; None without inputs."""
        if (
            self.polar is None
            or heading is None
            or true_wind["direction"] is None
            or true_wind["speed"] is None
        ):
            return None
        twa = abs((true_wind["direction"] - heading + math.pi) % (2 * math.pi) - math.pi)
        return _num(self.polar.speed(twa, true_wind["speed"]))

    def _waypoints(self, route: Mapping[str, Any] | None) -> list[dict[str, Any]]:
        """The route's marks in the local frame."""
        waypoints = []
        for w in (route.get("waypoints") or []) if route else []:
            x, y = self._xy(w.get("latitude"), w.get("longitude"))
            waypoints.append(
                {
                    "name": w.get("name", ""),
                    "x": x,
                    "y": y,
                    "radius": _num(w.get("radius")),
                    "hold": bool(w.get("hold")),
                }
            )
        return waypoints

    def _evasive(self, av: Mapping[str, Any] | None) -> dict[str, float] | None:
        """The evasive waypoint in the local frame while avoidance is active."""
        if av is None or not av.get("active"):
            return None
        ex, ey = self._xy(av.get("evasive_latitude"), av.get("evasive_longitude"))
        return {"x": ex, "y": ey} if ex is not None and ey is not None else None

    def _contacts(self, now: float, av: Mapping[str, Any] | None) -> list[dict[str, Any]]:
        """AIS contacts seen within ``CONTACT_TIMEOUT_S`` with the avoidance's view of each, then
        those the avoidance tracks without an AIS position here (e.g. a replay)."""
        av_contacts = {int(c.get("mmsi", 0)): c for c in (av.get("contacts") or [])} if av else {}
        contacts = []
        for mmsi, (t, rep) in sorted(self._ais.items()):
            if now - t > CONTACT_TIMEOUT_S:
                continue
            x, y = self._xy(rep.get("latitude"), rep.get("longitude"))
            c = av_contacts.get(mmsi, {})
            contacts.append(
                {
                    "mmsi": mmsi,
                    "name": self._names.get(mmsi, ""),
                    "x": x,
                    "y": y,
                    "cog": _num(rep.get("cog")),
                    "sog": _num(rep.get("sog")),
                    "cpa": _num(c.get("cpa")),
                    "tcpa": _num(c.get("tcpa")),
                    "distance": _num(c.get("distance")),
                    "bearing": _num(c.get("bearing")),
                    "threat": THREATS.get(c.get("threat"), None) if c else None,
                    "situation": SITUATIONS.get(c.get("situation"), None) if c else None,
                    "age": now - t,
                }
            )
        for mmsi, c in av_contacts.items():
            if mmsi not in self._ais:
                contacts.append(
                    {
                        "mmsi": mmsi,
                        "name": c.get("name", ""),
                        "x": None,
                        "y": None,
                        "cog": None,
                        "sog": None,
                        "cpa": _num(c.get("cpa")),
                        "tcpa": _num(c.get("tcpa")),
                        "distance": _num(c.get("distance")),
                        "bearing": _num(c.get("bearing")),
                        "threat": THREATS.get(c.get("threat")),
                        "situation": SITUATIONS.get(c.get("situation")),
                        "age": None,
                    }
                )
        return contacts


# --- snapshot parts that need only the messages --------------------------------------------


def _speed(truth: Mapping[str, Any] | None, vel: Mapping[str, Any] | None) -> dict[str, Any]:
    """SOG, STW, COG (m/s, rad) from the truth, else SOG and COG from the GPS velocity (ENU)."""
    speed: dict[str, Any] = {"sog": None, "stw": None, "cog": None, "polar": None}
    if truth is not None:
        speed.update(sog=_num(truth.get("sog")), stw=_num(truth.get("u")), cog=_num(truth.get("cog")))
    elif vel is not None:
        lin = vel.get("twist", {}).get("linear", {})
        e, n = _num(lin.get("x")), _num(lin.get("y"))  # ENU
        if e is not None and n is not None:
            speed["sog"] = math.hypot(e, n)
            speed["cog"] = math.atan2(e, n) % (2 * math.pi)
    return speed


def _true_wind(truth: Mapping[str, Any] | None, hcmd: Mapping[str, Any] | None) -> dict[str, Any]:
    """True wind from the truth, else the navigator's estimate in its heading command."""
    if truth is not None:
        return {
            "speed": _num(truth.get("true_wind_speed")),
            "direction": _num(truth.get("true_wind_direction")),
            "source": "truth",
        }
    if hcmd is not None:
        return {
            "speed": _num(hcmd.get("true_wind_speed")),
            "direction": _num(hcmd.get("true_wind_direction")),
            "source": "navigator estimate",
        }
    return {"speed": None, "direction": None, "source": None}


def _apparent_wind(wind: Mapping[str, Any] | None, truth: Mapping[str, Any] | None) -> dict[str, Any]:
    """Apparent wind from the anemometer (reference 0), else from the truth."""
    if wind is not None and wind.get("reference", 0) == 0:
        return {
            "speed": _num(wind.get("speed")),
            "angle": _num(wind.get("angle")),
            "source": "anemometer",
        }
    if truth is not None:
        return {
            "speed": _num(truth.get("apparent_wind_speed")),
            "angle": _num(truth.get("apparent_wind_angle")),
            "source": "truth",
        }
    return {"speed": None, "angle": None, "source": None}


def _current(truth: Mapping[str, Any] | None) -> dict[str, float | None]:
    if not truth:
        return {"speed": None, "direction": None}
    return {"speed": _num(truth.get("current_speed")), "direction": _num(truth.get("current_direction"))}


def _waves(truth: Mapping[str, Any] | None) -> dict[str, float | None]:
    if not truth:
        return {"height": None, "period": None, "direction": None}
    return {
        "height": _num(truth.get("wave_height")),
        "period": _num(truth.get("wave_period")),
        "direction": _num(truth.get("wave_direction")),
    }


def _health(hs: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The health monitor's status: level, failsafe, flags, every sensor and node."""
    if hs is None:
        return None
    return {
        "level": LEVELS.get(hs.get("level"), str(hs.get("level"))),
        "failsafe": FAILSAFES.get(hs.get("failsafe"), str(hs.get("failsafe"))),
        "unstable": bool(hs.get("unstable")),
        "rudder_blocked": bool(hs.get("rudder_blocked")),
        "last_event": hs.get("last_event", ""),
        "sensors": [
            {
                "name": s.get("name", ""),
                "level": LEVELS.get(s.get("level"), "?"),
                "faults": int(s.get("faults", 0)),
                "age": _num(s.get("age")),
            }
            for s in hs.get("sensors") or []
        ],
        "nodes": [
            {
                "name": n.get("name", ""),
                "level": LEVELS.get(n.get("level"), "?"),
                "alive": bool(n.get("alive")),
                "hung": bool(n.get("hung")),
            }
            for n in hs.get("nodes") or []
        ],
    }


def _mission(
    ms: Mapping[str, Any] | None,
    route: Mapping[str, Any] | None,
    current_wp: int | None,
    n_waypoints: int,
) -> dict[str, Any] | None:
    """The skipper's mission status; before the first one, what the route alone tells."""
    if ms is not None:
        return {
            "state": MISSION_STATES.get(ms.get("state"), str(ms.get("state"))),
            "name": ms.get("mission_name", ""),
            "waypoint_index": ms.get("waypoint_index"),
            "waypoint_count": ms.get("waypoint_count"),
            "waypoint_name": ms.get("waypoint_name", ""),
            "distance": _num(ms.get("distance")),
            "bearing": _num(ms.get("bearing")),
            "eta": _num(ms.get("eta")),
            "distance_to_go": _num(ms.get("distance_to_go")),
            "marks_reached": ms.get("marks_reached"),
            "message": ms.get("message", ""),
        }
    if route is not None:
        return {
            "state": "route received",
            "name": route.get("name", ""),
            "waypoint_index": current_wp,
            "waypoint_count": n_waypoints,
            "waypoint_name": "",
            "distance": None,
            "bearing": None,
            "eta": None,
            "distance_to_go": None,
            "marks_reached": None,
            "message": "",
        }
    return None


def _router(rs: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The weather router's status (times POSIX s, distances m); None without a router."""
    if rs is None:
        return None
    return {
        "state": ROUTER_STATES.get(rs.get("state"), str(rs.get("state"))),
        "destination": rs.get("destination_name", ""),
        "eta": _num(rs.get("eta")),
        "distance_remaining": _num(rs.get("distance_remaining")),
        "cross_track": _num(rs.get("cross_track")),
        "next_replan": _num(rs.get("next_replan")),
        "last_replan_reason": rs.get("last_replan_reason", ""),
        "replans": rs.get("replans"),
        "waypoint_count": rs.get("waypoint_count"),
        "forecast": rs.get("forecast", ""),
        "message": rs.get("message", ""),
    }


def _nav(hcmd: Mapping[str, Any] | None) -> dict[str, Any] | None:
    if hcmd is None:
        return None
    return {
        "heading": _num(hcmd.get("heading")),
        "point_of_sail": POINTS_OF_SAIL.get(hcmd.get("point_of_sail"), None),
        "avoidance_active": bool(hcmd.get("avoidance_active")),
    }


def _sim_time(truth: Mapping[str, Any] | None) -> float | None:
    """The truth's header stamp (s), the simulation time."""
    if truth is None:
        return None
    st = truth.get("header", {}).get("stamp", {})
    return _num(st.get("sec", 0) + st.get("nanosec", 0) * 1e-9)
