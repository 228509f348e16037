"""Passages sailed end to end by the batch stack with the weather router in the loop.

A passage (``src/avalon_tools/passages/NAME.yaml``) is a start, a destination, a start time
and a weather field (uniform or an analytic moving low) that is written to GRIB 2 through
eccodes (:func:`avalon_common.core.weather.write_grib`, cached by content) and read back
by both the simulator (the scenario's ``environment.wind/current: {grib: FILE}``) and the
router: the router plans on what a real forecast would give it.

Two ways to sail one:

* ``routed``: the stack (skipper, navigator, sailor, avoidance, health) with the router
  (:class:`avalon_nav.core.passage.PassageRouter`) fed the boat's GPS fixes; every plan
  becomes the skipper's route, as the ``router`` node's ``mission/route`` does in the graph.
* ``direct``: the same stack, weather and seed with the destination as a single mark: the
  navigator's VMG tactics only.

The passage simulation configuration (:data:`PASSAGE_SIM`): physics at 20 Hz and the
control period, IMU and actuator feedback at 2 Hz instead of 50 / 10 / 10 Hz. A passage of
60 h at the default configuration takes about 50 min (71x real time); at this one about
215x. The step is justified by the boat's time constants: the yaw response to the rudder
settles in seconds and the surge over tens of seconds, both much slower than 0.5 s; the
servo (0.1 s) still integrates inside the 0.05 s physics step.
``tests/avalon_tools/test_passage.py`` sails a short reach both ways and checks that the
time differs by less than 3 %. The health monitor is left out of passage runs (its sensor
feed and tick were 40 % of the batch loop): a passage measures routing and sailing, no
fault is injected, and fault detection has its own suites.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from avalon_common.core import weather
from avalon_common.core.polar import default_cache_dir, load_polar
from avalon_nav.core.landmask import LandMask
from avalon_nav.core.passage import Destination, PassageConfig, PassageRouter, Plan
from avalon_nav.core.replan import ReplanPolicy
from avalon_nav.core.routing import RouteOptions, RoutingError, land_box
from avalon_sim.core.samples import GpsFix
from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.simulation import Trajectory, run_closed_loop

from .batch import StackController, StackOptions
from .errors import CliError

PASSAGES_DIR = Path(__file__).resolve().parents[2] / "passages"
# physics step s, control period s, IMU and actuator feedback Hz (see the module docstring)
PASSAGE_SIM = {"physics_dt_s": 0.05, "control_period_s": 0.2}
PASSAGE_RATES_HZ = {"imu": 5.0, "actuators": 5.0}
ROUTER_CHECK_S = 60.0  # how often (sim s) the router looks at the boat's position


class PassageError(CliError):
    """A passage file that cannot be used (one line naming the problem)."""


@dataclass(frozen=True)
class Passage:
    """A passage definition (see the module docstring)."""

    name: str
    description: str
    start_time_s: float  # POSIX s
    start: dict[str, float]
    destination: Destination
    weather: dict[str, Any]
    router: dict[str, float | tuple[float, ...]]
    seed: int
    max_hours: float
    source: Path

    @property
    def start_latlon(self) -> tuple[float, float]:
        return float(self.start["lat_deg"]), float(self.start["lon_deg"])


def passage_path(name: str) -> Path:
    """A passage file: a path, or the name of one shipped in ``src/avalon_tools/passages/``."""
    p = Path(name)
    return p if p.suffix in (".yaml", ".yml") else PASSAGES_DIR / f"{name}.yaml"


def passage_names() -> list[str]:
    """The shipped passages."""
    return sorted(p.stem for p in PASSAGES_DIR.glob("*.yaml"))


def load_passage(name: str) -> Passage:
    """Read a passage by name or path; raises :class:`PassageError`."""
    path = passage_path(name)
    if not path.is_file():
        raise PassageError(f"no passage {name!r} (shipped: {', '.join(passage_names())})")
    d = yaml.safe_load(path.read_text())
    try:
        t = datetime.fromisoformat(str(d["start_time"]))
        t = t if t.tzinfo is not None else t.replace(tzinfo=timezone.utc)
        dest = d["destination"]
        return Passage(
            name=str(d["name"]),
            description=str(d.get("description", "")),
            start_time_s=t.timestamp(),
            start={k: float(v) for k, v in d["start"].items()},
            destination=Destination(
                float(dest["lat_deg"]), float(dest["lon_deg"]), float(dest["radius_m"]), str(dest["name"])
            ),
            weather=dict(d["weather"]),
            router={k: _number_or_list(v) for k, v in d["router"].items()},
            seed=int(d["seed"]),
            max_hours=float(d["max_hours"]),
            source=path,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise PassageError(f"{path}: bad passage: {exc}") from None


def _number_or_list(v: Any) -> float | tuple[float, ...]:
    return tuple(float(x) for x in v) if isinstance(v, list) else float(v)


def _num(r: dict[str, float | tuple[float, ...]], key: str, default: float) -> float:
    v = r.get(key, default)
    if isinstance(v, tuple):
        raise PassageError(f"router.{key} must be a number, got a list")
    return v


def _nums(r: dict[str, float | tuple[float, ...]], key: str, default: tuple[float, ...]) -> tuple[float, ...]:
    v = r.get(key, default)
    return v if isinstance(v, tuple) else (v,)


def passage_field(p: Passage) -> weather.WeatherField:
    """The passage's analytic weather field (what is written to GRIB)."""
    spec = dict(p.weather["field"])
    kind = spec.pop("type")
    if kind == "uniform":
        return weather.UniformField(**{k: float(v) for k, v in spec.items()})
    if kind == "moving_low":
        return weather.MovingLowField(t0_s=p.start_time_s, **{k: float(v) for k, v in spec.items()})
    raise PassageError(f"{p.source}: weather.field.type must be uniform or moving_low, got {kind!r}")


def passage_grib(p: Passage, cache_dir: Path | None = None) -> Path:
    """The passage's forecast as a GRIB 2 file (written once, cached by its content)."""
    w = p.weather
    key = json.dumps([w["field"], w["grid"], w["hours"], p.start_time_s], sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    out = (cache_dir or default_cache_dir() / "passages") / f"{p.name}-{digest}.grib2"
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    g = w["grid"]
    step = float(g["step_deg"])
    lat = np.arange(float(g["lat_deg"][0]), float(g["lat_deg"][1]) + 0.5 * step, step)
    lon = np.arange(float(g["lon_deg"][0]), float(g["lon_deg"][1]) + 0.5 * step, step)
    times = p.start_time_s + 3600.0 * np.arange(int(w["hours"]) + 1)
    tmp = out.with_suffix(f".{os.getpid()}.part")  # runs in parallel never share it
    weather.write_grib(tmp, passage_field(p), lat, lon, times)
    tmp.replace(out)
    return out


def passage_scenario(p: Passage, grib: Path, start_offset_s: float = 0.0) -> dict[str, Any]:
    """The simulator scenario of a passage (the destination as its single mark)."""
    iso = datetime.fromtimestamp(p.start_time_s + start_offset_s, tz=timezone.utc).isoformat()
    w = p.weather
    d = p.destination
    return {
        "name": f"passage-{p.name}",
        "origin": {"lat_deg": p.start["lat_deg"], "lon_deg": p.start["lon_deg"]},
        "start": {
            "x_m": 0.0,
            "y_m": 0.0,
            "heading_deg": p.start["heading_deg"],
            "speed_kn": p.start["speed_kn"],
            "sail_deg": p.start["sail_deg"],
        },
        "boat": {},
        "environment": {
            "start_time": iso,
            "wind": {"grib": str(grib), "gusts": dict(w.get("gusts", {}))},
            "current": {"grib": str(grib)},
            "waves": dict(w.get("waves", {"height_m": 0.5, "period_s": 3.5, "towards_deg": 90.0})),
        },
        "sensors": {
            "imu": {"rate_hz": PASSAGE_RATES_HZ["imu"]},
            "actuators": {"rate_hz": PASSAGE_RATES_HZ["actuators"]},
        },
        "route": {
            "name": p.name,
            "radius_m": d.radius_m,
            "waypoints": [{"name": d.name, "lat_deg": d.lat_deg, "lon_deg": d.lon_deg}],
        },
        "sim": {**PASSAGE_SIM, "seed": p.seed, "duration_s": p.max_hours * 3600.0},
    }


def passage_config(p: Passage) -> PassageConfig:
    """The router's configuration from the passage's ``router`` section."""
    r = p.router
    try:
        options = RouteOptions(
            step_s=_num(r, "step_s", 3600.0),
            speed_factor=_nums(r, "speed_factor", (1.0,)),
            speed_factor_twa_deg=_nums(r, "speed_factor_twa_deg", ()),
        )
        return PassageConfig(
            options=options,
            clearance_m=_num(r, "clearance_m", 1000.0),
            waypoint_radius_m=_num(r, "waypoint_radius_m", 300.0),
            policy=ReplanPolicy(_num(r, "replan_offtrack_m", 2000.0), _num(r, "replan_period_s", 21600.0)),
        )
    except RoutingError as exc:
        raise PassageError(f"{p.source}: router: {exc}") from None


@dataclass
class PassageResult:
    """One passage sailed: ``mode`` routed | direct; ``sailed_s`` start to arrival (NaN not
    arrived), ``eta_departure_s`` the router's ETA at departure (NaN direct), the plans,
    the track (lat, lon degrees every period), land checks, distance sailed."""

    name: str
    mode: str
    completed: bool
    sailed_s: float
    eta_departure_s: float
    plans: list[Plan] = field(default_factory=list)
    track_lat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    track_lon: np.ndarray = field(default_factory=lambda: np.zeros(0))
    track_on_land: int = 0
    plan_legs_near_land: int = 0
    min_land_distance_m: float = math.nan
    distance_sailed_m: float = math.nan
    cpu_s: float = math.nan
    events: list[str] = field(default_factory=list)

    @property
    def eta_error_pct(self) -> float:
        """(sailed - planned) / planned, percent."""
        return 100.0 * (self.sailed_s - self.eta_departure_s) / self.eta_departure_s

    @property
    def land_violations(self) -> int:
        """Track samples on land plus planned legs within the clearance of land."""
        return self.track_on_land + self.plan_legs_near_land


class RoutedStack:
    """The batch stack with the router beside it: ``(t, records) -> command``."""

    def __init__(self, stack: StackController, router: PassageRouter | None, start_time_s: float) -> None:
        self.stack = stack
        self.router = router
        self.start_time_s = start_time_s
        self.plans: list[Plan] = []
        self._next_check = 0.0
        self._fix: tuple[float, float] | None = None

    def __call__(self, t: float, records: list[Any]) -> Any:
        for r in records:
            if isinstance(r, GpsFix) and r.valid and math.isfinite(r.lat) and math.isfinite(r.lon):
                self._fix = (r.lat, r.lon)
        cmd = self.stack(t, records)
        if self.router is not None and self._fix is not None and t >= self._next_check:
            self._next_check = t + ROUTER_CHECK_S
            plan = self.router.update(self.start_time_s + t, *self._fix)
            if plan is not None:
                self.plans.append(plan)
                # what the skipper node does with a new mission/route: from the boat on
                pos = self.stack.frame.to_ned(*self._fix)
                self.stack.skipper.set_route(plan.mission.to_local(self.stack.frame), pos)
        return cmd


def sail_passage(
    p: Passage, mode: str = "routed", duration_s: float | None = None, grib: Path | None = None
) -> PassageResult:
    """Sail passage ``p`` in the batch stack (``mode`` routed | direct) to the destination
    or ``duration_s`` (default: the passage's ``max_hours``)."""
    if mode not in ("routed", "direct"):
        raise PassageError(f"mode must be routed or direct, got {mode!r}")
    grib = grib or passage_grib(p)
    sc = load_scenario(passage_scenario(p, grib))
    stack = StackController(sc, StackOptions(health=False))
    router = None
    if mode == "routed":
        router = PassageRouter(load_polar(sc.boat), passage_config(p))
        router.load_forecast(weather.read_grib([grib]))
        router.set_destination(p.destination)
    loop = RoutedStack(stack, router, p.start_time_s)
    t0 = time.process_time()
    traj = run_closed_loop(sc, loop, duration_s=duration_s, until=lambda: stack.completed)
    cpu = time.process_time() - t0
    t = traj.arrays["t"]
    res = PassageResult(
        p.name,
        mode,
        stack.completed,
        float(t[-1]) if stack.completed else math.nan,
        loop.plans[0].route.eta_s if loop.plans else math.nan,
        loop.plans,
        cpu_s=cpu,
        events=[f"{e.t:8.0f} s {e.kind}: {e.text}" for e in stack.events],
    )
    _track(res, sc, traj)
    _land_checks(res, p)
    return res


def _track(res: PassageResult, sc: Any, traj: Trajectory) -> None:
    a = traj.arrays
    every = max(1, int(round(10.0 / sc.sim.control_period_s)))  # a sample every 10 s
    x, y = a["x"][::every], a["y"][::every]
    ll = np.array([sc.frame.to_geodetic(float(xi), float(yi)) for xi, yi in zip(x, y, strict=True)])
    res.track_lat, res.track_lon = ll[:, 0], ll[:, 1]
    res.distance_sailed_m = float(np.sum(np.hypot(np.diff(a["x"]), np.diff(a["y"]))))


def _land_checks(res: PassageResult, p: Passage) -> None:
    """Track samples on land, and planned legs (every 1/100 of each) within the clearance."""
    clearance = _num(p.router, "clearance_m", 1000.0)
    box = land_box(p.start_latlon, (p.destination.lat_deg, p.destination.lon_deg))
    land = LandMask.for_box(*box, clearance_m=clearance)
    if len(res.track_lat):
        res.track_on_land = int(np.sum(land.is_land(res.track_lat, res.track_lon)))
        res.min_land_distance_m = float(np.min(land.distance(res.track_lat, res.track_lon)))
    f = np.linspace(0.0, 1.0, 101)[None, :]
    for plan in res.plans:
        la = np.array([w.lat_deg for w in plan.route.waypoints])
        lo = np.array([w.lon_deg for w in plan.route.waypoints])
        d = land.distance(la[:-1, None] + f * np.diff(la)[:, None], lo[:-1, None] + f * np.diff(lo)[:, None])
        res.plan_legs_near_land += int(np.sum(np.any(d <= clearance, axis=1)))


def describe(res: PassageResult) -> list[str]:
    """The result as lines for the terminal."""
    h = 3600.0
    lines = [
        f"passage {res.name} ({res.mode}): "
        + (f"arrived after {res.sailed_s / h:.2f} h" if res.completed else "did NOT arrive"),
        f"  sailed {res.distance_sailed_m / 1852.0:.1f} NM; CPU {res.cpu_s:.0f} s",
    ]
    if res.plans:
        r0 = res.plans[0].route
        lines.append(
            f"  router: ETA at departure {r0.eta_s / h:.2f} h over {r0.distance_m / 1852.0:.1f} NM; "
            f"{len(res.plans)} plans ({', '.join(pl.reason for pl in res.plans)})"
        )
        if res.completed:
            lines.append(f"  ETA error {res.eta_error_pct:+.2f} % (sailed vs planned at departure)")
    lines.append(
        f"  land: {res.track_on_land} track samples on land, {res.plan_legs_near_land} planned legs within "
        f"the clearance; closest approach {res.min_land_distance_m:.0f} m"
    )
    return lines
