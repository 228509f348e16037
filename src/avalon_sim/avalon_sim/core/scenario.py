"""Scenario files: start pose, boat, environment, sensors, servos, traffic, faults, route, sim.

A scenario is YAML (or an equivalent dict). Units are in the key names: ``_deg`` degrees
(converted to radians), ``_m`` metres, ``_s`` seconds, ``_hz``; every speed can be given
either as ``<name>_kn`` (knots) or ``<name>_mps`` (m/s). Positions are ``lat_deg``/``lon_deg``
(WGS84) or ``x_m``/``y_m`` (local NED from ``origin``). Directions: wind ``from_deg``,
current and waves ``towards_deg``, compass degrees. Everything but ``origin`` and
``route.waypoints`` has a default; see ``config/default.yaml`` for a full example.

``load_scenario(path | dict)`` returns a frozen :class:`Scenario` or raises
:class:`ScenarioError` with one line naming the key (unknown key, wrong type, bad value,
missing required key).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn, TypeVar

import yaml

from avalon_common.core import model
from avalon_common.core.angles import wrap_2pi
from avalon_common.core.geodesy import GeodesyError, LocalFrame
from avalon_common.core.route import RouteSpec, WaypointSpec

from .environment import (
    CurrentConfig,
    EnvironmentConfig,
    FieldSource,
    GustConfig,
    WaveConfig,
    WindConfig,
    WindShift,
)
from .errors import FaultError, ScenarioError
from .faults import FaultSpec, validate_fault
from .sensors import (
    ActuatorSensorConfig,
    GpsConfig,
    ImuConfig,
    SensorsConfig,
    ServoConfig,
    ServosConfig,
    WindSensorConfig,
)
from .traffic import KNOT, ShipChange, ShipSpec

__all__ = [
    "Scenario",
    "SimSettings",
    "StartPose",
    "Waypoint",
    "Route",
    "TrafficConfig",
    "ScenarioError",
    "load_scenario",
    "config_path",
    "INTEGRATORS",
]

INTEGRATORS = ("thesis", "rk4")


class _Required(enum.Enum):
    """The default of a reader that has none: the key must be present."""

    TOKEN = 0


_REQUIRED = _Required.TOKEN
_D = TypeVar("_D")  # a reader's default when the key is absent (e.g. None)


# ---------------------------------------------------------------------------- records


@dataclass(frozen=True)
class SimSettings:
    """Physics step (s, <= 0.05 i.e. >= 20 Hz; default 50 Hz), control period (s, a whole
    multiple of the physics step), integrator ("thesis" eq. 15-16 or "rk4"), default seed
    and duration (s)."""

    physics_dt_s: float = 0.02
    control_period_s: float = 0.1
    integrator: str = "thesis"
    seed: int = 0
    duration_s: float = 600.0

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period_s / self.physics_dt_s))


@dataclass(frozen=True)
class StartPose:
    """Initial boat state: NED position m, compass heading rad, surge speed m/s through the
    water, initial sail (boom) angle rad."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    speed: float = 0.0
    sail: float = 0.0


@dataclass(frozen=True)
class Waypoint:
    """A route mark: WGS84 degrees plus the same point in the local frame (m); the skipper
    counts it reached within ``radius_m``."""

    lat: float
    lon: float
    x: float
    y: float
    radius_m: float
    name: str = ""


@dataclass(frozen=True)
class Route:
    """The skipper's route, in order."""

    waypoints: tuple[Waypoint, ...] = ()
    name: str = ""
    loop: bool = False

    def to_spec(self, origin: tuple[float, float] | None = None) -> RouteSpec:
        """The same route as an ``avalon_common.core.route.RouteSpec`` (what the skipper
        and the ``mission/route`` conversions use)."""
        return RouteSpec(
            waypoints=tuple(WaypointSpec(w.lat, w.lon, w.radius_m, w.name) for w in self.waypoints),
            name=self.name,
            loop=self.loop,
            origin=origin,
        )


@dataclass(frozen=True)
class TrafficConfig:
    """AIS ships, per-message loss probability and the traffic time grid (s)."""

    ships: tuple[ShipSpec, ...] = ()
    loss_probability: float = 0.0
    tick_s: float = 0.1


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario."""

    name: str
    origin_lat: float
    origin_lon: float
    boat: model.BoatParams
    description: str = ""
    start: StartPose = field(default_factory=StartPose)
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    servos: ServosConfig = field(default_factory=ServosConfig)
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    faults: tuple[FaultSpec, ...] = ()
    route: Route = field(default_factory=Route)
    sim: SimSettings = field(default_factory=SimSettings)
    source: str = "<dict>"

    @property
    def frame(self) -> LocalFrame:
        """The local NED frame at the origin."""
        return LocalFrame(self.origin_lat, self.origin_lon)

    def with_sim(self, **changes: Any) -> Scenario:
        """A copy with some :class:`SimSettings` fields changed (validated)."""
        sim = dataclasses.replace(self.sim, **changes)
        _check_sim(sim, self.source)
        _check_imu_lockstep(self.sensors.imu, sim, self.source)
        return dataclasses.replace(self, sim=sim)


# ---------------------------------------------------------------------------- reader


def _type_name(v: object) -> str:
    return "null" if v is None else type(v).__name__


class _Node:
    """A mapping being read; records which keys were consumed to reject unknown ones."""

    def __init__(self, data: object, path: str, src: str) -> None:
        self.src, self.path = src, path
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            self.fail(None, f"expected a mapping, got {_type_name(data)}")
        for k in data:
            if not isinstance(k, str):
                self.fail(None, f"keys must be strings, got {k!r}")
        self.d: Mapping[str, Any] = data
        self.used: set[str] = set()

    def key(self, k: str | None) -> str:
        if k is None:
            return self.path or "<top level>"
        return f"{self.path}.{k}" if self.path else k

    def fail(self, k: str | None, msg: str) -> NoReturn:
        raise ScenarioError(f"{self.src}: {self.key(k)}: {msg}")

    def has(self, k: str) -> bool:
        return k in self.d

    def raw(self, k: str, default: object = _REQUIRED) -> Any:
        if k not in self.d:
            if default is _REQUIRED:
                self.fail(k, "missing required key")
            return default
        self.used.add(k)
        return self.d[k]

    def number(
        self,
        k: str,
        default: _D | _Required = _REQUIRED,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        allow_inf: bool = False,
    ) -> float | _D:
        if k not in self.d and not isinstance(default, _Required):
            return default
        v = self.raw(k, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(k, f"expected a number, got {_type_name(v)} {v!r}")
        v = float(v)
        if math.isnan(v) or (math.isinf(v) and not allow_inf):
            self.fail(k, f"expected a finite number, got {v!r}")
        if lo is not None and (v < lo or (lo_open and v == lo)):
            self.fail(k, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            self.fail(k, f"must be <= {hi:g}, got {v:g}")
        return v

    def integer(
        self, k: str, default: _D | _Required = _REQUIRED, *, lo: int | None = None, hi: int | None = None
    ) -> int | _D:
        if k not in self.d and not isinstance(default, _Required):
            return default
        v = self.raw(k, default)
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(k, f"expected an integer, got {_type_name(v)} {v!r}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(k, f"must be in [{lo}, {hi}], got {v}")
        return int(v)

    def string(
        self, k: str, default: _D | _Required = _REQUIRED, choices: tuple[str, ...] | None = None
    ) -> str | _D:
        if k not in self.d and not isinstance(default, _Required):
            return default
        v = self.raw(k, default)
        if not isinstance(v, str):
            self.fail(k, f"expected a string, got {_type_name(v)} {v!r}")
        if choices is not None and v not in choices:
            self.fail(k, f"must be one of {', '.join(choices)}, got {v!r}")
        return v

    def angle(self, base: str, default: _D | _Required = _REQUIRED, **kw: Any) -> float | _D:
        """``<base>_deg`` -> radians (``default``, in radians, when absent)."""
        k = f"{base}_deg"
        if not self.has(k) and default is not _REQUIRED:
            return default
        return math.radians(self.number(k, **kw))

    def speed(self, base: str, default: _D | _Required = _REQUIRED, **kw: Any) -> float | _D:
        """``<base>_kn`` or ``<base>_mps`` -> m/s (exactly one of them)."""
        kn, mps = f"{base}_kn", f"{base}_mps"
        if self.has(kn) and self.has(mps):
            self.fail(kn, f"give either {kn} or {mps}, not both")
        if self.has(kn):
            return self.number(kn, **kw) * KNOT
        if self.has(mps) or default is _REQUIRED:
            return self.number(mps, default, **kw)
        return default

    def node(self, k: str) -> _Node:
        return _Node(self.raw(k, None), self.key(k), self.src)

    def nodes(self, k: str, required: bool = False) -> list[_Node]:
        v = self.raw(k, _REQUIRED if required else None)
        if v is None:
            return []
        if not isinstance(v, list):
            self.fail(k, f"expected a list, got {_type_name(v)}")
        return [_Node(item, f"{self.key(k)}[{i}]", self.src) for i, item in enumerate(v)]

    def done(self) -> None:
        for k in self.d:
            if k not in self.used:
                self.fail(k, "unknown key")


_T = TypeVar("_T")


def _fill(n: _Node, cls: type[_T], table: list[tuple[str, str, Callable[..., float]]]) -> _T:
    """Build dataclass ``cls`` from ``table`` rows (yaml key, field, reader(n, key))."""
    kwargs = {fname: read(n, ykey) for ykey, fname, read in table if n.has(ykey)}
    n.done()
    return cls(**kwargs)


def _nn(n: _Node, k: str) -> float:
    return n.number(k, lo=0.0)


def _pos(n: _Node, k: str) -> float:
    return n.number(k, lo=0.0, lo_open=True)


def _deg_nn(n: _Node, k: str) -> float:
    return math.radians(n.number(k, lo=0.0))


def _deg(n: _Node, k: str) -> float:
    return math.radians(n.number(k))


def _any(n: _Node, k: str) -> float:
    return n.number(k)


# ---------------------------------------------------------------------------- sections


def _position(n: _Node, frame: LocalFrame, required: bool = True) -> tuple[float, float] | None:
    """``x_m``/``y_m`` or ``lat_deg``/``lon_deg`` (not both) -> NED (x, y)."""
    has_xy = n.has("x_m") or n.has("y_m")
    has_ll = n.has("lat_deg") or n.has("lon_deg")
    if has_xy and has_ll:
        n.fail("x_m", "give either x_m/y_m or lat_deg/lon_deg, not both")
    if has_xy:
        return n.number("x_m"), n.number("y_m")
    if has_ll:
        lat, lon = n.number("lat_deg", lo=-90, hi=90), n.number("lon_deg", lo=-180, hi=180)
        return frame.to_ned(lat, lon)
    if required:
        n.fail("lat_deg", "missing required key (or x_m/y_m)")
    return None


def _origin(top: _Node) -> tuple[float, float]:
    n = top.node("origin")
    if not top.has("origin"):
        top.fail("origin", "missing required key")
    lat, lon = n.number("lat_deg", lo=-90, hi=90), n.number("lon_deg", lo=-180, hi=180)
    n.done()
    return lat, lon


def _start(n: _Node, frame: LocalFrame) -> StartPose:
    xy = _position(n, frame, required=False) or (0.0, 0.0)
    sp = StartPose(
        x=xy[0],
        y=xy[1],
        heading=wrap_2pi(n.angle("heading", 0.0)),
        speed=n.speed("speed", 0.0, lo=0.0),
        sail=n.angle("sail", 0.0, lo=-180, hi=180),
    )
    n.done()
    return sp


def _boat(n: _Node) -> model.BoatParams:
    src_dir = Path(n.src).parent if n.src != "<dict>" else Path.cwd()
    pfile = n.string("params_file", "")
    ov = n.node("overrides")
    overrides = dict(ov.d)
    ov.used.update(overrides)
    n.done()
    try:
        if pfile:
            p = Path(pfile)
            p = p if p.is_absolute() else src_dir / p
            if not p.is_file():
                n.fail("params_file", f"no such file {str(p)!r}")
            base = model.load_params(p)
        elif model.default_params_path().is_file():
            base = model.load_params()
        else:
            base = model.BoatParams()
        if not overrides:
            return base
        return model.BoatParams.from_dict({**base.to_dict(), **overrides})
    except model.ModelParamsError as e:
        msg = str(e).splitlines()[0]
        if e.key is not None and e.key in overrides:
            where = n.key(f"overrides.{e.key}")
        else:
            where = n.key("params_file" if pfile else "overrides")
        raise ScenarioError(f"{n.src}: {where}: {msg}") from None


def _params_dict(params: Any) -> dict[str, Any]:
    if hasattr(params, "to_dict"):
        return dict(params.to_dict())
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}


def _iso_time(n: _Node, k: str) -> float | None:
    """An ISO 8601 time (UTC if no zone) as POSIX seconds; None when absent."""
    from datetime import datetime, timezone

    text = n.string(k, "")
    if not text:
        return None
    try:
        t = datetime.fromisoformat(text)
    except ValueError:
        n.fail(k, f"expected an ISO 8601 time, got {text!r}")
    return (t if t.tzinfo is not None else t.replace(tzinfo=timezone.utc)).timestamp()


_FIELD_KEYS = ("grib", "persist", "level_hpa", "analytic")


def _weather_field(n: _Node, start_time: float | None, what: str) -> FieldSource | None:
    """``grib: FILE | [FILE...]`` (+ ``persist``, ``level_hpa``) or ``analytic: {type:
    uniform | moving_low, ...}`` in a wind/current section; None when neither is given."""
    if not (n.has("grib") or n.has("analytic")):
        return None
    from avalon_common.core import weather

    if n.has("grib") and n.has("analytic"):
        n.fail("grib", "give either grib or analytic, not both")
    if n.has("grib"):
        files = n.raw("grib")
        files = [files] if isinstance(files, str) else files
        if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
            n.fail("grib", "expected a file name or a list of file names")
        src_dir = Path(n.src).parent if n.src != "<dict>" else Path.cwd()
        paths = [p if p.is_absolute() else src_dir / p for p in map(Path, files)]
        persist = n.raw("persist", False)
        if not isinstance(persist, bool):
            n.fail("persist", f"expected true or false, got {persist!r}")
        level = n.number("level_hpa", None, lo=0.0, lo_open=True) if n.has("level_hpa") else None
        try:
            fld: Any = weather.read_grib(paths, persist=persist, level_hpa=level)
        except weather.WeatherError as e:
            n.fail("grib", str(e))
        if what == "current" and not fld.has_current:
            n.fail("grib", "the GRIB files have no surface current")
    else:
        a = n.node("analytic")
        kind = a.string("type", choices=("uniform", "moving_low"))
        cls = weather.UniformField if kind == "uniform" else weather.MovingLowField
        names = {f.name for f in dataclasses.fields(cls)} - {"t0_s"}
        kwargs = {k: a.number(k) for k in list(a.d) if k in names}
        a.done()
        if kind == "moving_low":
            kwargs["t0_s"] = start_time if start_time is not None else 0.0
        fld = cls(**kwargs)
    t0 = start_time if start_time is not None else fld.t_start_s
    if not math.isfinite(t0):
        t0 = 0.0
    if not (fld.t_start_s <= t0 <= fld.t_end_s):
        n.fail("grib", f"the start time is outside the forecast ({fld.describe()})")
    return FieldSource(fld, t0)


def _environment(n: _Node) -> EnvironmentConfig:
    start_time = _iso_time(n, "start_time")
    wind_field = _weather_field(n.node("wind"), start_time, "wind") if n.has("wind") else None
    current_field = _weather_field(n.node("current"), start_time, "current") if n.has("current") else None
    cfg = _environment_constant(n, wind_field is not None, current_field is not None)
    return dataclasses.replace(cfg, wind_field=wind_field, current_field=current_field)


def _environment_constant(n: _Node, wind_from_field: bool, current_from_field: bool) -> EnvironmentConfig:
    w = n.node("wind")
    if wind_from_field:
        for k in ("speed_kn", "speed_mps", "from_deg"):
            if w.has(k):
                w.fail(k, "the wind comes from the weather field (grib/analytic); remove this")
        w.used.update(k for k in _FIELD_KEYS if w.has(k))
    g = w.node("gusts")
    gusts = GustConfig(
        speed_std=g.speed("speed_std", 0.0, lo=0.0),
        speed_tau_s=g.number("speed_tau_s", 10.0, lo=0.0, lo_open=True),
        dir_std=g.angle("dir_std", 0.0, lo=0.0),
        dir_tau_s=g.number("dir_tau_s", 30.0, lo=0.0, lo_open=True),
    )
    g.done()
    shifts = []
    for s in w.nodes("shifts"):
        shifts.append(
            WindShift(
                t_s=s.number("t_s", lo=0.0),
                speed_delta=s.speed("speed_delta", 0.0),
                dir_delta=s.angle("dir_delta", 0.0),
                ramp_s=s.number("ramp_s", 0.0, lo=0.0),
            )
        )
        s.done()
    wind = WindConfig(
        speed=w.speed("speed", 0.0, lo=0.0),
        dir=wrap_2pi(w.angle("from", 0.0)),
        gusts=gusts,
        shifts=tuple(shifts),
    )
    w.done()
    c = n.node("current")
    if current_from_field:
        for k in ("speed_kn", "speed_mps", "towards_deg"):
            if c.has(k):
                c.fail(k, "the current comes from the weather field (grib/analytic); remove this")
        c.used.update(k for k in _FIELD_KEYS if c.has(k))
    current = CurrentConfig(speed=c.speed("speed", 0.0, lo=0.0), dir=wrap_2pi(c.angle("towards", 0.0)))
    c.done()
    v = n.node("waves")
    waves = WaveConfig(
        height=v.number("height_m", 0.0, lo=0.0),
        period=v.number("period_s", 0.0, lo=0.0),
        dir=wrap_2pi(v.angle("towards", 0.0)),
    )
    v.done()
    grid = n.number("gust_grid_dt_s", 0.1, lo=0.0, lo_open=True)
    n.done()
    return EnvironmentConfig(wind=wind, current=current, waves=waves, grid_dt_s=grid)


_GPS = [
    ("fix_rate_hz", "fix_rate_hz", _pos),
    ("vel_rate_hz", "vel_rate_hz", _pos),
    ("fix_phase_s", "fix_phase_s", _nn),
    ("vel_phase_s", "vel_phase_s", _nn),
    ("pos_noise_m", "pos_noise_m", _nn),
    ("pos_bias_m", "pos_bias_m", _nn),
    ("pos_bias_tau_s", "pos_bias_tau_s", _pos),
    ("vel_noise_mps", "vel_noise_mps", _nn),
]
_IMU = [
    ("rate_hz", "rate_hz", _pos),
    ("phase_s", "phase_s", _nn),
    ("heading_noise_deg", "heading_noise", _deg_nn),
    ("heading_bias_deg", "heading_bias", _deg),
    ("roll_noise_deg", "roll_noise", _deg_nn),
    ("pitch_noise_deg", "pitch_noise", _deg_nn),
    ("yaw_rate_noise_deg_s", "yaw_rate_noise", _deg_nn),
    ("yaw_rate_bias_deg_s", "yaw_rate_bias", _deg),
    ("accel_noise_mps2", "accel_noise", _nn),
    ("accel_bias_mps2", "accel_bias", _any),
]
_WIND = [
    ("rate_hz", "rate_hz", _pos),
    ("phase_s", "phase_s", _nn),
    ("angle_noise_deg", "angle_noise", _deg_nn),
    ("angle_bias_deg", "angle_bias", _deg),
    ("speed_noise_mps", "speed_noise", _nn),
    ("speed_gain", "speed_gain", _nn),
]
_ACT = [
    ("rate_hz", "rate_hz", _pos),
    ("phase_s", "phase_s", _nn),
    ("angle_noise_deg", "angle_noise", _deg_nn),
]
_SERVO = [("tau_s", "tau_s", _nn), ("rate_deg_s", "rate_max", _deg_nn), ("limit_deg", "limit", _deg_nn)]


def _sensors(n: _Node) -> SensorsConfig:
    cfg = SensorsConfig(
        gps=_fill(n.node("gps"), GpsConfig, _GPS),
        imu=_fill(n.node("imu"), ImuConfig, _IMU),
        wind=_fill(n.node("wind"), WindSensorConfig, _WIND),
        actuators=_fill(n.node("actuators"), ActuatorSensorConfig, _ACT),
    )
    n.done()
    return cfg


def _servo(n: _Node, base: ServoConfig) -> ServoConfig:
    kwargs = {fname: read(n, ykey) for ykey, fname, read in _SERVO if n.has(ykey)}
    n.done()
    return dataclasses.replace(base, **kwargs)


def _servos(n: _Node, boat: model.BoatParams) -> ServosConfig:
    """Servo settings; travel limits default to the boat's rudder and sail limits."""
    d = ServosConfig()
    rudder0 = dataclasses.replace(d.rudder, limit=float(getattr(boat, "rudder_limit_rad", d.rudder.limit)))
    sail0 = dataclasses.replace(d.sail, limit=float(getattr(boat, "sail_limit_rad", d.sail.limit)))
    cfg = ServosConfig(rudder=_servo(n.node("rudder"), rudder0), sail=_servo(n.node("sail"), sail0))
    n.done()
    return cfg


def _ship(n: _Node, frame: LocalFrame) -> ShipSpec:
    mmsi = n.integer("mmsi", lo=1, hi=999_999_999)
    course = wrap_2pi(n.angle("course"))
    speed = n.speed("speed", lo=0.0)
    changes = []
    for c in n.nodes("changes"):
        course_c = c.angle("course", None)
        changes.append(
            ShipChange(
                t_s=c.number("t_s", lo=0.0),
                course=None if course_c is None else wrap_2pi(course_c),
                speed=c.speed("speed", None, lo=0.0) if (c.has("speed_kn") or c.has("speed_mps")) else None,
                turn_rate=math.radians(c.number("turn_rate_deg_s", 2.0, lo=0.0, lo_open=True)),
                accel=c.number("accel_mps2", 0.1, lo=0.0, lo_open=True),
                nav_status=c.integer("nav_status", None, lo=0, hi=15) if c.has("nav_status") else None,
            )
        )
        c.done()
    if n.has("start") and n.has("passes_through"):
        n.fail("passes_through", "give either start or passes_through, not both")
    if n.has("passes_through"):
        p = n.node("passes_through")
        px, py = _position(p, frame)  # type: ignore[misc]
        tp = p.number("t_s", lo=0.0)
        p.done()
        # back-propagate along the initial course and speed
        x0, y0 = px - speed * math.cos(course) * tp, py - speed * math.sin(course) * tp
    else:
        s = n.node("start")
        if not n.has("start"):
            n.fail("start", "missing required key (or passes_through)")
        x0, y0 = _position(s, frame)  # type: ignore[misc]
        s.done()
    spec = ShipSpec(
        mmsi=mmsi,
        name=n.string("name", ""),
        x0=x0,
        y0=y0,
        course=course,
        speed=speed,
        ais_class=n.string("class", "A", choices=("A", "B")),
        ship_type=n.integer("ship_type", 70, lo=0, hi=99),
        length_m=n.number("length_m", 100.0, lo=0.0, lo_open=True),
        beam_m=n.number("beam_m", 16.0, lo=0.0, lo_open=True),
        nav_status=n.integer("nav_status", 0, lo=0, hi=15),
        changes=tuple(changes),
    )
    n.done()
    return spec


def _traffic(n: _Node, frame: LocalFrame) -> TrafficConfig:
    ships = tuple(_ship(s, frame) for s in n.nodes("ships"))
    seen: set[int] = set()
    for i, s in enumerate(ships):
        if s.mmsi in seen:
            n.fail(f"ships[{i}].mmsi", f"duplicate mmsi {s.mmsi}")
        seen.add(s.mmsi)
    cfg = TrafficConfig(
        ships=ships,
        loss_probability=n.number("loss_probability", 0.0, lo=0.0, hi=1.0),
        tick_s=n.number("tick_s", 0.1, lo=0.0, lo_open=True),
    )
    n.done()
    return cfg


def _faults(top: _Node) -> tuple[FaultSpec, ...]:
    out = []
    for f in top.nodes("faults"):
        kind, target = f.string("kind"), f.string("target")
        start = f.number("start_s", lo=0.0)
        duration = f.number("duration_s", math.inf, lo=0.0, lo_open=True, allow_inf=True)
        p = f.node("params")
        params: dict[str, Any] = {}
        if p.has("angle_deg"):
            params["angle"] = math.radians(p.number("angle_deg"))
        if p.has("scale"):
            params["scale"] = p.number("scale", lo=0.0)
        if p.has("step"):
            params["step"] = p.number("step", lo=0.0)
        if p.has("fields"):
            fields = p.raw("fields")
            if not (isinstance(fields, list) and all(isinstance(x, str) for x in fields)):
                p.fail("fields", "expected a list of field names")
            params["fields"] = tuple(fields)
        p.done()
        f.done()
        try:
            out.append(validate_fault(FaultSpec(kind, target, start, duration, params)))
        except FaultError as e:
            key = {"start": "start_s", "duration": "duration_s", "params.angle": "params.angle_deg"}.get(
                e.key or "", e.key
            )
            f.fail(key, str(e))
    return tuple(out)


def _route(n: _Node, frame: LocalFrame) -> Route:
    radius = n.number("radius_m", 10.0, lo=0.0, lo_open=True)
    wps: list[Waypoint] = []
    for w in n.nodes("waypoints", required=True):
        x, y = _position(w, frame)  # type: ignore[misc]
        lat, lon = frame.to_geodetic(x, y)
        wps.append(
            Waypoint(
                lat=lat,
                lon=lon,
                x=x,
                y=y,
                radius_m=w.number("radius_m", radius, lo=0.0, lo_open=True),
                name=w.string("name", f"WP{len(wps) + 1}"),
            )
        )
        w.done()
    if not wps:
        n.fail("waypoints", "needs at least one waypoint")
    route = Route(tuple(wps), name=n.string("name", ""), loop=bool(n.raw("loop", False)))
    if not isinstance(n.d.get("loop", False), bool):
        n.fail("loop", "expected true or false")
    n.done()
    return route


def _check_sim(s: SimSettings, src: str) -> None:
    def fail(k: str, msg: str) -> None:
        raise ScenarioError(f"{src}: sim.{k}: {msg}")

    if not (0.0 < s.physics_dt_s <= 0.05):
        fail("physics_dt_s", f"must be in (0, 0.05] s (physics at >= 20 Hz), got {s.physics_dt_s:g}")
    ratio = s.control_period_s / s.physics_dt_s
    if not (s.control_period_s > 0.0 and ratio >= 1.0 - 1e-9 and abs(ratio - round(ratio)) < 1e-6):
        fail(
            "control_period_s",
            f"must be a whole multiple of physics_dt_s={s.physics_dt_s:g}, got {s.control_period_s:g}",
        )
    if s.integrator not in INTEGRATORS:
        fail("integrator", f"must be one of {', '.join(INTEGRATORS)}, got {s.integrator!r}")
    if not s.duration_s > 0.0:
        fail("duration_s", f"must be > 0, got {s.duration_s:g}")


def _whole(a: float, b: float) -> bool:
    """a is a whole (>= 1) multiple of b."""
    r = a / b
    return r >= 1.0 - 1e-9 and abs(r - round(r)) < 1e-6


def _check_imu_lockstep(imu: ImuConfig, sim: SimSettings, src: str) -> None:
    """Lockstep (docs/architecture.md) triggers on the IMU sample stamped at every control
    period, so the IMU must sample on the physics grid and on every control boundary."""
    period = 1.0 / imu.rate_hz
    if not (_whole(period, sim.physics_dt_s) and _whole(sim.control_period_s, period)):
        raise ScenarioError(
            f"{src}: sensors.imu.rate_hz: {imu.rate_hz:g} Hz does not fit the lockstep grid: the "
            f"IMU period must be a whole multiple of sim.physics_dt_s ({sim.physics_dt_s:g} s) and "
            f"sim.control_period_s ({sim.control_period_s:g} s) a whole multiple of the IMU period"
        )
    if not math.isnan(imu.phase_s) and not _whole(imu.phase_s + period, period):
        raise ScenarioError(
            f"{src}: sensors.imu.phase_s: must be a whole multiple of the IMU "
            f"period ({period:g} s) so a sample lands on every control period"
        )


def _sim(n: _Node) -> SimSettings:
    s = SimSettings(
        physics_dt_s=n.number("physics_dt_s", 0.02),
        control_period_s=n.number("control_period_s", 0.1),
        integrator=n.string("integrator", "thesis"),
        seed=n.integer("seed", 0, lo=0),
        duration_s=n.number("duration_s", 600.0),
    )
    n.done()
    _check_sim(s, n.src)
    return s


# ---------------------------------------------------------------------------- entry points


def load_scenario(source: str | os.PathLike[str] | Mapping[str, Any]) -> Scenario:
    """Load and validate a scenario from a YAML file path or a dict.

    Relative ``boat.params_file`` paths are resolved against the scenario file's directory
    (the working directory for a dict). Raises :class:`ScenarioError` (one line, naming the
    key) for any problem, including unreadable or malformed YAML.
    """
    if isinstance(source, Mapping):
        data, src = source, "<dict>"
    else:
        src = str(source)
        try:
            with open(source, encoding="utf-8") as fh:
                data = yaml.safe_load(fh)
        except OSError as e:
            raise ScenarioError(f"{src}: cannot read scenario: {e.strerror}") from None
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            problem = getattr(e, "problem", None) or "malformed YAML"
            raise ScenarioError(f"{src}: invalid YAML{where}: {problem}") from None
    top = _Node(data, "", src)
    name = top.string("name", Path(src).stem if src != "<dict>" else "scenario")
    description = top.string("description", "")
    lat0, lon0 = _origin(top)
    try:
        frame = LocalFrame(lat0, lon0)
    except GeodesyError as e:
        raise ScenarioError(f"{src}: origin: {e}") from None
    sim = _sim(top.node("sim"))
    start = _start(top.node("start"), frame)
    boat = _boat(top.node("boat"))
    environment = _environment(top.node("environment"))
    sensors = _sensors(top.node("sensors"))
    _check_imu_lockstep(sensors.imu, sim, src)
    servos = _servos(top.node("servos"), boat)
    traffic = _traffic(top.node("traffic"), frame)
    faults = _faults(top)
    if not top.has("route"):
        top.fail("route", "missing required key")
    route = _route(top.node("route"), frame)
    top.done()
    return Scenario(
        name=name,
        description=description,
        origin_lat=lat0,
        origin_lon=lon0,
        boat=boat,
        start=start,
        environment=environment,
        sensors=sensors,
        servos=servos,
        traffic=traffic,
        faults=faults,
        route=route,
        sim=sim,
        source=src,
    )


def config_path(name: str = "default") -> Path:
    """Path of a shipped scenario ``<name>.yaml``: the source tree's ``config/`` first, then
    ``share/avalon_sim/config`` under each AMENT_PREFIX_PATH entry and ``sys.prefix``.
    Raises ScenarioError if it is nowhere."""
    fname = name if name.endswith((".yaml", ".yml")) else f"{name}.yaml"
    candidates = [Path(__file__).resolve().parents[2] / "config" / fname]
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    candidates += [Path(p) / "share" / "avalon_sim" / "config" / fname for p in prefixes + [sys.prefix]]
    for c in candidates:
        if c.is_file():
            return c
    raise ScenarioError(f"no shipped scenario named {name!r} (looked in {candidates[0].parent})")
