"""Time series of a recorded course, read from a bag with rosbags (pure Python, no rclpy).

Every position is converted from WGS84 to one local NED frame (the route's origin, else the
first true or GPS position), so the track, the marks, AIS contacts and the evasive
waypoint line up. Times are seconds since the first message, taken from ``header.stamp``
(sim time in a simulation) and from the bag timestamp where a stamp is zero.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from avalon_common.core.geodesy import LocalFrame
from avalon_common.core.typestore import TypeRegistry, deserialize_lenient

from .bagio import BagError, open_reader

#: topic (relative) -> message type the plots understand
TOPICS = {
    "sim/truth": "avalon_msgs/msg/SimTruth",
    "gps/fix": "sensor_msgs/msg/NavSatFix",
    "nav/heading_cmd": "avalon_msgs/msg/HeadingCommand",
    "control/status": "avalon_msgs/msg/ControllerStatus",
    "control/actuators": "avalon_msgs/msg/ActuatorCommand",
    "actuators/state": "avalon_msgs/msg/ActuatorState",
    "ais/report": "avalon_msgs/msg/AisReport",
    "avoidance/status": "avalon_msgs/msg/AvoidanceStatus",
    "health/status": "avalon_msgs/msg/HealthStatus",
    "mission/route": "avalon_msgs/msg/Route",
    "nav/waypoint": "avalon_msgs/msg/Waypoint",
}

LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
FAILSAFES = {0: "none", 1: "GPS dead reckoning", 2: "IMU: COG heading", 3: "wind: last good", 4: "safe sail"}


@dataclass
class Series:
    """Samples of one topic: ``t`` seconds and named columns of equal length."""

    t: np.ndarray
    cols: dict[str, np.ndarray]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.cols[key]

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class Mark:
    """A route waypoint in the local frame."""

    name: str
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class ContactCpa:
    """Closest approach between us and one AIS contact over the recording."""

    mmsi: int
    name: str
    t: float
    distance: float
    own_xy: tuple[float, float]
    contact_xy: tuple[float, float]


@dataclass(frozen=True)
class HealthEvent:
    """A change of the health level or fail-safe, or a new last_event text."""

    t: float
    level: int
    text: str


@dataclass
class CourseData:
    """Everything the course plot shows; a missing topic leaves its entry None/empty."""

    bag: Path
    origin: tuple[float, float] | None
    duration_s: float
    truth: Series | None = None
    fix: Series | None = None
    heading_cmd: Series | None = None
    status: Series | None = None
    actuators_cmd: Series | None = None
    actuators_state: Series | None = None
    avoidance: Series | None = None
    health: Series | None = None
    waypoint: Series | None = None
    ais: dict[int, Series] = field(default_factory=dict)
    ais_names: dict[int, str] = field(default_factory=dict)
    marks: list[Mark] = field(default_factory=list)
    health_events: list[HealthEvent] = field(default_factory=list)
    cpas: list[ContactCpa] = field(default_factory=list)
    topics_present: set[str] = field(default_factory=set)


def _rel(topic: str) -> str:
    return topic.lstrip("/")


def _stamp_s(msg: Any) -> float | None:
    h = getattr(msg, "header", None)
    return None if h is None else h.stamp.sec + h.stamp.nanosec * 1e-9


def _times(raw: dict[str, list[tuple[float, float | None, Any]]]) -> dict[str, list[tuple[float, Any]]]:
    """One time base for all topics: header stamps where a topic has any non-zero stamp (a
    zero stamp at sim time 0 stays 0), else the bag time shifted onto the stamp clock by the
    median offset seen on stamped topics."""
    offsets = [b - st for rows in raw.values() for b, st, _ in rows if st]
    shift = float(np.median(offsets)) if offsets else 0.0
    out: dict[str, list[tuple[float, Any]]] = {}
    for key, rows in raw.items():
        stamped = any(st for _, st, _ in rows)
        out[key] = [((st or 0.0) if stamped else b - shift, m) for b, st, m in rows]
    return out


def _series(rows: list[tuple[float, dict[str, float]]], t0: float) -> Series | None:
    if not rows:
        return None
    t = np.array([r[0] for r in rows]) - t0
    keys = rows[0][1].keys()
    return Series(t, {k: np.array([r[1][k] for r in rows], dtype=float) for k in keys})


def _finite(*vals: float) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals)


def read_course(path: str | os.PathLike[str], registry: TypeRegistry | None = None) -> CourseData:
    """Read the plotted topics of a bag (any namespace prefix is ignored by matching the
    topic's tail). BagError for a missing, foreign or unfinished bag."""
    bag = Path(path)
    open_reader(bag).close()  # one clear error for bad paths and unfinished bags
    store = registry.jazzy if registry is not None else _default_store()
    raw: dict[str, list[tuple[float, float | None, Any]]] = {k: [] for k in TOPICS}
    try:
        with AnyReader([bag], default_typestore=store) as reader:
            conns = [c for c in reader.connections if _match(c.topic) is not None]
            for conn, ts, data in reader.messages(connections=conns):
                key = _match(conn.topic)
                assert key is not None
                msg = deserialize_lenient(reader.typestore, data, conn.msgtype)
                raw[key].append((ts * 1e-9, _stamp_s(msg), msg))
    except Exception as exc:  # rosbags raises several types for corrupt data
        if isinstance(exc, BagError):
            raise
        raise BagError(f"cannot read bag '{bag}': {exc}") from None
    return _build(bag, _times(raw))


def _default_store() -> Typestore:
    try:
        return TypeRegistry().jazzy
    except Exception:  # noqa: BLE001 - no avalon_msgs installed: types come from the bag itself
        return get_typestore(Stores.ROS2_JAZZY)


def _match(topic: str) -> str | None:
    rel = _rel(topic)
    for key in TOPICS:
        if rel == key or rel.endswith("/" + key):
            return key
    return None


Rows = dict[str, list[tuple[float, Any]]]  # topic key -> (t s, message) in time order
ToLocal = Callable[[float, float], tuple[float, float]]  # (lat, lon) deg -> (x north, y east) m


def _build(bag: Path, raw: Rows) -> CourseData:
    times = [t for rows in raw.values() for t, _ in rows]
    t0 = min(times) if times else 0.0
    duration = (max(times) - t0) if times else 0.0
    origin = _origin(raw)
    local = functools.partial(_to_local, LocalFrame(*origin) if origin is not None else None)
    d = CourseData(
        bag=bag, origin=origin, duration_s=duration, topics_present={k for k, v in raw.items() if v}
    )
    d.truth = _series([(t, _truth_row(m, local)) for t, m in raw["sim/truth"]], t0)
    d.fix = _series([(t, _fix_row(m, local)) for t, m in raw["gps/fix"]], t0)
    _add_commands(d, raw, t0)
    d.avoidance = _series([(t, _avoidance_row(m, local)) for t, m in raw["avoidance/status"]], t0)
    d.waypoint = _series([(t, _waypoint_row(m, local)) for t, m in raw["nav/waypoint"]], t0)
    _add_ais(d, raw, t0, local)
    if raw["mission/route"]:
        r = raw["mission/route"][-1][1]
        for w in r.waypoints:
            x, y = local(w.latitude, w.longitude)
            d.marks.append(Mark(w.name, x, y, w.radius))
    _add_health(d, raw, t0)
    _add_cpas(d)
    return d


def _origin(raw: Rows) -> tuple[float, float] | None:
    """The local frame's origin (deg): the route's origin or first mark, else the first valid
    true position, else the first valid GPS fix."""
    if raw["mission/route"]:
        r = raw["mission/route"][-1][1]
        if _finite(r.origin_latitude, r.origin_longitude):
            return (r.origin_latitude, r.origin_longitude)
        if r.waypoints:
            return (r.waypoints[0].latitude, r.waypoints[0].longitude)
    for key in ("sim/truth", "gps/fix"):
        for _, m in raw[key]:
            if _finite(m.latitude, m.longitude):
                return (m.latitude, m.longitude)
    return None


def _to_local(frame: LocalFrame | None, lat: float, lon: float) -> tuple[float, float]:
    """(x north, y east) m of a WGS84 position; NaN without a frame or for an invalid position."""
    if frame is None or not _finite(lat, lon) or not (-90 <= lat <= 90 and -180 <= lon <= 180):
        return math.nan, math.nan
    return frame.to_ned(lat, lon)


def _truth_row(m: Any, local: ToLocal) -> dict[str, float]:
    x, y = local(m.latitude, m.longitude)
    return dict(
        x=x,
        y=y,
        heading=m.heading,
        yaw_rate=m.yaw_rate,
        u=m.u,
        sog=m.sog,
        cog=m.cog,
        rudder_left=m.rudder_left,
        rudder_right=m.rudder_right,
        sail=m.sail,
        tws=m.true_wind_speed,
        twd=m.true_wind_direction,
        aws=m.apparent_wind_speed,
        awa=m.apparent_wind_angle,
    )


def _fix_row(m: Any, local: ToLocal) -> dict[str, float]:
    x, y = local(m.latitude, m.longitude)
    return dict(x=x, y=y, lat=m.latitude, lon=m.longitude)


def _avoidance_row(m: Any, local: ToLocal) -> dict[str, float]:
    x, y = local(m.evasive_latitude, m.evasive_longitude)
    return dict(active=float(m.active), evasive_x=x, evasive_y=y, min_cpa=m.min_cpa)


def _waypoint_row(m: Any, local: ToLocal) -> dict[str, float]:
    x, y = local(m.latitude, m.longitude)
    return dict(index=float(m.index), x=x, y=y, radius=m.radius)


#: ControllerStatus fields that may carry the wave-filtered (low-frequency) yaw rate, rad/s:
#: the first one a message has is plotted over the measured rate
FILTERED_YAW_RATE_FIELDS = ("yaw_rate_filtered", "filtered_yaw_rate", "yaw_rate_lf", "yaw_rate_estimate")


def _optional(m: Any, names: tuple[str, ...]) -> float:
    """The first of ``names`` that ``m`` has, as a float; NaN when it has none."""
    for name in names:
        v = getattr(m, name, None)
        if isinstance(v, (int, float)):
            return float(v)
    return math.nan


def _add_commands(d: CourseData, raw: Rows, t0: float) -> None:
    """Heading commands, controller status, actuator commands and measured actuators."""
    d.heading_cmd = _series(
        [
            (
                t,
                dict(
                    heading=m.heading,
                    tws=m.true_wind_speed,
                    twd=m.true_wind_direction,
                    avoidance_active=float(m.avoidance_active),
                ),
            )
            for t, m in raw["nav/heading_cmd"]
        ],
        t0,
    )
    d.status = _series(
        [
            (
                t,
                dict(
                    heading=m.heading,
                    desired_heading=m.desired_heading,
                    yaw_rate=m.yaw_rate,
                    desired_yaw_rate=m.desired_yaw_rate,
                    yaw_rate_filtered=_optional(m, FILTERED_YAW_RATE_FIELDS),
                    rudder_left=m.rudder_left,
                    rudder_right=m.rudder_right,
                    sail=m.sail,
                ),
            )
            for t, m in raw["control/status"]
        ],
        t0,
    )
    d.actuators_cmd = _series(
        [
            (t, dict(rudder_left=m.rudder_left, rudder_right=m.rudder_right, sail=m.sail))
            for t, m in raw["control/actuators"]
        ],
        t0,
    )
    d.actuators_state = _series(
        [
            (t, dict(rudder_left=m.rudder_left, rudder_right=m.rudder_right, sail=m.sail))
            for t, m in raw["actuators/state"]
        ],
        t0,
    )


def _add_ais(d: CourseData, raw: Rows, t0: float, local: ToLocal) -> None:
    """Contact names, and one track per MMSI of the reports with a position (not our own)."""
    ais_rows: dict[int, list[tuple[float, dict[str, float]]]] = {}
    for t, m in raw["ais/report"]:
        if m.name:
            d.ais_names[m.mmsi] = m.name.strip()
        if m.own_ship or not m.has_position:
            continue
        x, y = local(m.latitude, m.longitude)
        ais_rows.setdefault(m.mmsi, []).append((t, dict(x=x, y=y, sog=m.sog, cog=m.cog)))
    d.ais = {k: s for k, v in ais_rows.items() if (s := _series(v, t0)) is not None}


def _add_health(d: CourseData, raw: Rows, t0: float) -> None:
    """Health level and fail-safe over time, and an event at every change of them or of the text."""
    rows = []
    last: tuple[int, int, str] | None = None
    for t, m in raw["health/status"]:
        rows.append((t, dict(level=float(m.level), failsafe=float(m.failsafe))))
        state = (m.level, m.failsafe, m.last_event)
        if last is not None and state != last:
            text = (
                m.last_event
                or f"{LEVELS.get(m.level, m.level)}, fail-safe {FAILSAFES.get(m.failsafe, m.failsafe)}"
            )
            d.health_events.append(HealthEvent(t - t0, int(m.level), text))
        last = state
    d.health = _series(rows, t0)


def _add_cpas(d: CourseData) -> None:
    """The closest approach to every AIS contact, along the true track (else the GPS track)."""
    own = d.truth if d.truth is not None else d.fix
    if own is not None and len(own) > 1:
        for mmsi, s in d.ais.items():
            cpa = closest_approach(own, s)
            if cpa is not None:
                t, dist, oxy, cxy = cpa
                d.cpas.append(ContactCpa(mmsi, d.ais_names.get(mmsi, ""), t, dist, oxy, cxy))


def closest_approach(
    own: Series, other: Series
) -> tuple[float, float, tuple[float, float], tuple[float, float]] | None:
    """(t, distance m, own xy, other xy) of the smallest distance, with ``other`` linearly
    interpolated at our sample times inside its time span; None without overlap."""
    ok = np.isfinite(other["x"]) & np.isfinite(other["y"])
    if ok.sum() < 1:
        return None
    ot, ox, oy = other.t[ok], other["x"][ok], other["y"][ok]
    inside = (own.t >= ot[0]) & (own.t <= ot[-1]) & np.isfinite(own["x"])
    if not inside.any():
        return None
    t = own.t[inside]
    cx, cy = np.interp(t, ot, ox), np.interp(t, ot, oy)
    dist = np.hypot(own["x"][inside] - cx, own["y"][inside] - cy)
    i = int(np.argmin(dist))
    return (
        float(t[i]),
        float(dist[i]),
        (float(own["x"][inside][i]), float(own["y"][inside][i])),
        (float(cx[i]), float(cy[i])),
    )
