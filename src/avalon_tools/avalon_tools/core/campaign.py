"""Campaigns: scenario families x parameter grids or distributions x seeds, run by the batch
stack, one result row per run.

A campaign file (YAML)::

    name: robustness
    seed: 2026                      # campaign seed: every draw depends on it and the run only
    families:
      - name: legs
        runs: 100                   # runs per grid point (each its own draw and sim seed)
        grid: {twa_deg: [0, 90, 180]}   # optional: the cartesian product of these lists
        params:                     # a value, or {uniform: [lo, hi]}, {integers: [lo, hi]},
          wind_kn: {uniform: [4, 25]}   # {choice: [a, b, ...]}
          waves_m: {uniform: [0, 2.5]}
          ships: {integers: [0, 5]}
          fault: {choice: [none, gps_freeze, imu_freeze, rudder_blocked]}

A run's parameters and its simulator seed come from ``numpy.random.default_rng`` seeded
with (campaign seed, family index, grid index, run index) only, so a result never depends
on the worker or the order. Parameters (:data:`PARAMS`, defaults in brackets) build a
scenario from :data:`avalon_tools.core.evaluation.BASE`: one leg of ``leg_m`` at ``twa_deg``
from the wind (0 = dead upwind), out and back with ``return``; ships cross that leg with a
random COLREG geometry (head-on, crossing from either side, overtaking) at a random point
and time, each starting outside its safety radius; one fault of a kind in :data:`FAULTS` at
``fault_time_s``. ``course`` names a shipped scenario to sail instead (as it is, without
its traffic and faults); ``kind: encounters`` makes the run the kinematic avoidance Monte
Carlo (``avalon_nav.core.encounter``) of ``encounters`` encounters.

Scoring: a collision is a hull contact (our hull and the ship's, oriented rectangles of
length x beam, overlapping at a control period; :func:`ship_pass`), with its cause
(:func:`collision_cause`); the closest approach centre to centre is its own column. A false
alarm is a sensor or rudder alarm on a part that is not faulty (or before its fault); the
stability flag, which names no part, is counted apart (residual and limit cycle).
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import CliError

KNOT = 1852.0 / 3600.0
# a ship record without a beam gets length / this (merchant hulls: L/B about 6-7)
LENGTH_BEAM_RATIO = 7.0
MAX_SHIPS = 5

Value = float | int | str | bool

# parameter -> default (the type of the default is the type of the parameter)
PARAMS: dict[str, Value] = {
    "wind_kn": 12.0,  # true wind speed
    "wind_from_deg": 270.0,
    "gust_kn": 1.5,  # gust speed standard deviation (direction std 5 deg per 1.5 kn)
    "waves_m": 0.5,  # wave height; period 2.5 s + 1.2 s per metre
    "wave_towards_deg": 90.0,
    "current_kn": 0.0,
    "current_towards_deg": 180.0,
    "leg_m": 400.0,
    "twa_deg": 90.0,  # the leg's bearing from the wind direction (0 = dead upwind)
    "return": False,  # out and back
    "ships": 0,
    "fault": "none",
    "fault_time_s": 60.0,
    "mass_scale": 1.0,  # boat parameter perturbations
    "sail_area_scale": 1.0,
    "rudder_area_scale": 1.0,
    "damping_scale": 1.0,
    "duration_factor": 3.0,  # the run ends at this times the polar estimate + 120 s
    "max_duration_s": 3600.0,  # ... or at this, whichever comes first
    "kind": "stack",  # "stack": a batch-stack run; "encounters": the kinematic avoidance Monte Carlo
    "course": "leg",  # "leg": the leg above; else a shipped scenario sailed as it is, no traffic or faults
    "encounters": 100,  # kind "encounters": encounters per run
}
KINDS = ("stack", "encounters")

# fault name -> (kind, target, duration s); rudder_blocked: a random side and angle
FAULTS: dict[str, tuple[str, str, float]] = {
    "gps_freeze": ("freeze", "gps", 20.0),
    "gps_zero": ("zero", "gps", 20.0),
    "gps_random_walk": ("random_walk", "gps", 20.0),
    "gps_dropout": ("dropout", "gps", 20.0),
    "imu_freeze": ("freeze", "imu", 20.0),
    "imu_random_walk": ("random_walk", "imu", 20.0),
    "wind_freeze": ("freeze", "wind", 30.0),
    "wind_zero": ("zero", "wind", 30.0),
    "rudder_blocked": ("rudder_blocked", "rudder", math.inf),
}
ENCOUNTERS = ("head_on", "crossing_starboard", "crossing_port", "overtaking")


class CampaignError(CliError):
    """A campaign file that cannot be run (one line naming the problem)."""


@dataclass(frozen=True)
class Family:
    """One scenario family: ``runs`` per grid point, its grid and its parameter specs."""

    name: str
    runs: int
    grid: dict[str, list[Value]]
    params: dict[str, Any]


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign file."""

    name: str
    seed: int
    families: tuple[Family, ...]


@dataclass(frozen=True)
class RunSpec:
    """One run: its id (``family/grid/run``), family, simulator seed and parameters."""

    run_id: str
    family: str
    seed: int
    params: dict[str, Value] = field(default_factory=dict)


# --------------------------------------------------------------------------------------
# campaign file -> runs
# --------------------------------------------------------------------------------------


def _check_spec(where: str, name: str, spec: Any) -> None:
    if name not in PARAMS:
        raise CampaignError(f"{where}: unknown parameter {name!r} (known: {', '.join(PARAMS)})")
    if isinstance(spec, Mapping):
        if len(spec) != 1 or next(iter(spec)) not in ("uniform", "integers", "choice"):
            raise CampaignError(f"{where}.{name}: expected a value or one of uniform/integers/choice")
        kind, arg = next(iter(spec.items()))
        if not isinstance(arg, list) or not arg or (kind != "choice" and len(arg) != 2):
            raise CampaignError(f"{where}.{name}.{kind}: expected a list ([lo, hi] for {kind})")
        if kind == "choice" and name == "fault":
            for f in arg:
                if f != "none" and f not in FAULTS:
                    raise CampaignError(
                        f"{where}.fault: unknown fault {f!r} (known: none, {', '.join(FAULTS)})"
                    )
    elif name == "fault" and spec != "none" and spec not in FAULTS:
        raise CampaignError(f"{where}.fault: unknown fault {spec!r}")
    elif name == "kind" and spec not in KINDS:
        raise CampaignError(f"{where}.kind: expected one of {', '.join(KINDS)}, got {spec!r}")
    elif name == "course" and spec != "leg":
        from avalon_sim.core.scenario import ScenarioError, config_path

        try:
            config_path(str(spec))
        except ScenarioError:
            raise CampaignError(f"{where}.course: no shipped scenario {spec!r} (or 'leg')") from None


def parse_campaign(data: Any, source: str = "<campaign>") -> Campaign:
    """Validate a campaign mapping (see the module docstring); CampaignError names the problem."""
    if not isinstance(data, Mapping):
        raise CampaignError(f"{source}: expected a mapping with 'families'")
    fams = data.get("families")
    if not isinstance(fams, list) or not fams:
        raise CampaignError(f"{source}: 'families' must be a non-empty list")
    families = []
    for i, f in enumerate(fams):
        where = f"{source}: families[{i}]"
        if not isinstance(f, Mapping) or not isinstance(f.get("name"), str):
            raise CampaignError(f"{where}: expected a mapping with a 'name'")
        runs = f.get("runs", 1)
        if not isinstance(runs, int) or runs < 1:
            raise CampaignError(f"{where}.runs: expected an integer >= 1, got {runs!r}")
        grid = dict(f.get("grid") or {})
        for k, v in grid.items():
            _check_spec(where + ".grid", k, PARAMS.get(k, 0.0))
            if not isinstance(v, list) or not v:
                raise CampaignError(f"{where}.grid.{k}: expected a non-empty list")
            for value in v:
                _check_spec(where + ".grid", k, value)
        params = dict(f.get("params") or {})
        for k, v in params.items():
            _check_spec(where + ".params", k, v)
        families.append(Family(f["name"], runs, grid, params))
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or seed < 0:
        raise CampaignError(f"{source}: seed must be an integer >= 0")
    return Campaign(str(data.get("name", Path(source).stem)), seed, tuple(families))


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign YAML file."""
    import yaml

    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise CampaignError(f"cannot read campaign {p}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise CampaignError(f"campaign {p} is not valid YAML: {str(exc).splitlines()[0]}") from None
    return parse_campaign(data, str(p))


def _draw(rng: np.random.Generator, name: str, spec: Any) -> Value:
    default = PARAMS[name]
    if not isinstance(spec, Mapping):
        return type(default)(spec)
    kind, arg = next(iter(spec.items()))
    if kind == "uniform":
        return float(rng.uniform(float(arg[0]), float(arg[1])))
    if kind == "integers":
        return int(rng.integers(int(arg[0]), int(arg[1]) + 1))
    return type(default)(arg[int(rng.integers(len(arg)))])


def expand(c: Campaign) -> list[RunSpec]:
    """Every run of the campaign, in a fixed order, with its drawn parameters and seed."""
    out = []
    for fi, fam in enumerate(c.families):
        keys = sorted(fam.grid)
        points = list(itertools.product(*(fam.grid[k] for k in keys))) if keys else [()]
        for gi, point in enumerate(points):
            for ri in range(fam.runs):
                rng = np.random.default_rng([c.seed, fi, gi, ri])
                seed = int(rng.integers(1, 2**31 - 1))
                params: dict[str, Value] = dict(PARAMS)
                for k in sorted(fam.params):
                    params[k] = _draw(rng, k, fam.params[k])
                for k, v in zip(keys, point, strict=True):
                    params[k] = type(PARAMS[k])(v)
                out.append(RunSpec(f"{fam.name}/{gi:03d}/{ri:05d}", fam.name, seed, params))
    return out


# --------------------------------------------------------------------------------------
# run -> scenario
# --------------------------------------------------------------------------------------


# the avoidance's shortest horizon (AvoidanceParams.horizon_min_s): a ship meeting us sooner
# after the start leaves a boat starting at 1 kn no time to get way on and out of its path
MIN_WARNING_S = 45.0


def safety_radius_m(ship: Mapping[str, Any]) -> float:
    """The avoidance's enlarged radius around a ship of known size (m): our radius plus the
    safety margin (``AvoidanceParams`` defaults) plus half the ship's hull diagonal (the
    tracker's contact radius)."""
    from avalon_nav.core.avoidance import AvoidanceParams

    a = AvoidanceParams()
    length = float(ship["length_m"])
    beam = float(ship.get("beam_m", length / LENGTH_BEAM_RATIO))
    return a.own_radius_m + a.safety_margin_m + 0.5 * math.hypot(length, beam)


def _ship(
    rng: np.random.Generator, k: int, enc: str, leg: tuple[float, float], bearing: float, t_leg: float
) -> dict[str, Any]:
    """A ship meeting us on the first leg (end ``leg`` m, ``bearing`` rad) in geometry ``enc``:
    it passes the point ``frac`` along the leg when the polar estimate puts us there.

    Every ship starts outside its safety radius (:func:`safety_radius_m`) of our start and
    meets us no sooner than the avoidance's shortest horizon (``horizon_min_s``), so that no
    encounter is lost before the first AIS report or before the boat has way on: the start
    lies ``frac * |leg - v t_leg|`` from us and the meeting is at ``frac * t_leg``, and
    ``frac`` is raised (at most to 0.9) until both hold."""
    frac = float(rng.uniform(0.25, 0.75))
    if enc == "head_on":
        course, speed_kn = bearing + math.pi + math.radians(rng.uniform(-8.0, 8.0)), rng.uniform(6.0, 14.0)
    elif enc == "crossing_starboard":  # from our starboard side, heading to port
        course, speed_kn = bearing - math.radians(rng.uniform(60.0, 120.0)), rng.uniform(6.0, 14.0)
    elif enc == "crossing_port":
        course, speed_kn = bearing + math.radians(rng.uniform(60.0, 120.0)), rng.uniform(6.0, 14.0)
    else:  # overtaking: from astern, faster than any sailing speed
        course, speed_kn = bearing + math.radians(rng.uniform(-10.0, 10.0)), rng.uniform(12.0, 18.0)
    length = float(rng.uniform(20.0, 150.0))
    ship: dict[str, Any] = {
        "mmsi": 200_000_001 + k,
        "name": f"SHIP {k}",
        "class": "A",
        "ship_type": 70,
        "length_m": length,
        "beam_m": length / LENGTH_BEAM_RATIO,
        "course_deg": math.degrees(course) % 360.0,
        "speed_kn": float(speed_kn),
    }
    run = float(speed_kn) * KNOT * t_leg
    start_per_frac = math.hypot(leg[0] - run * math.cos(course), leg[1] - run * math.sin(course))
    if start_per_frac > 0.0 and t_leg > 0.0:
        need = max(safety_radius_m(ship) / start_per_frac, MIN_WARNING_S / t_leg)
        frac = min(max(frac, need), max(frac, 0.9))
    ship["passes_through"] = {"x_m": leg[0] * frac, "y_m": leg[1] * frac, "t_s": float(frac * t_leg)}
    return ship


def build_scenario(spec: RunSpec) -> tuple[dict[str, Any], list[str]]:
    """The scenario mapping of a run and the encounter type of each ship."""
    from avalon_common.core.polar import load_polar

    from .evaluation import leg_estimate

    p = spec.params
    if p["course"] != "leg":
        return _shipped_course(spec), []
    rng = np.random.default_rng([spec.seed, 1])  # geometry and fault details: the run's own seed
    wind_from = math.radians(float(p["wind_from_deg"]))
    bearing = wind_from + math.radians(float(p["twa_deg"]))
    leg_m = float(p["leg_m"])
    end = (leg_m * math.cos(bearing), leg_m * math.sin(bearing))
    wps = [{"name": "M1", "x_m": end[0], "y_m": end[1]}]
    if p["return"]:
        wps.append({"name": "M2", "x_m": 0.0, "y_m": 0.0})
    gust = float(p["gust_kn"])
    waves = float(p["waves_m"])
    boat = _nominal_boat()
    overrides = {
        "mass_kg": boat.mass_kg * float(p["mass_scale"]),
        "inertia_z_kgm2": boat.inertia_z_kgm2 * float(p["mass_scale"]),
        "sail_area_m2": boat.sail_area_m2 * float(p["sail_area_scale"]),
        "rudder_area_m2": boat.rudder_area_m2 * float(p["rudder_area_scale"]),
        "damp_surge": boat.damp_surge * float(p["damping_scale"]),
        "damp_sway": boat.damp_sway * float(p["damping_scale"]),
        "damp_yaw": boat.damp_yaw * float(p["damping_scale"]),
    }
    polar = load_polar(boat)
    tws = float(p["wind_kn"]) * KNOT
    t_leg = leg_estimate(polar, tws, wind_from, (0.0, 0.0), end)
    estimate = t_leg * (2.0 if p["return"] else 1.0)
    ships, encounters = [], []
    for k in range(min(int(p["ships"]), MAX_SHIPS)):
        enc = ENCOUNTERS[int(rng.integers(len(ENCOUNTERS)))]
        ships.append(_ship(rng, k, enc, end, bearing, t_leg))
        encounters.append(enc)
    faults = []
    if p["fault"] != "none":
        kind, target, dur = FAULTS[str(p["fault"])]
        f: dict[str, Any] = {"kind": kind, "target": target, "start_s": float(p["fault_time_s"])}
        if kind == "rudder_blocked":
            f["target"] = "rudder_right" if rng.integers(2) else "rudder_left"
            f["params"] = {"angle_deg": float(rng.choice([-1.0, 1.0]) * rng.uniform(4.0, 15.0))}
        if math.isfinite(dur):
            f["duration_s"] = dur
        faults.append(f)
    duration = min(float(p["duration_factor"]) * estimate + 120.0, float(p["max_duration_s"]))
    data = {
        "name": spec.run_id,
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": math.degrees(bearing) % 360.0, "speed_kn": 1.0},
        "boat": {"overrides": overrides},
        "environment": {
            "wind": {
                "speed_kn": float(p["wind_kn"]),
                "from_deg": float(p["wind_from_deg"]),
                "gusts": {
                    "speed_std_kn": gust,
                    "speed_tau_s": 8.0,
                    "dir_std_deg": 5.0 * gust / 1.5,
                    "dir_tau_s": 40.0,
                },
            },
            "current": {"speed_kn": float(p["current_kn"]), "towards_deg": float(p["current_towards_deg"])},
            "waves": {
                "height_m": waves,
                "period_s": 2.5 + 1.2 * waves,
                "towards_deg": float(p["wave_towards_deg"]),
            },
        },
        "traffic": {"ships": ships},
        "faults": faults,
        "route": {"name": spec.family, "radius_m": 15.0, "waypoints": wps},
        "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": spec.seed, "duration_s": duration},
    }
    return data, encounters


def _shipped_course(spec: RunSpec) -> dict[str, Any]:
    """A shipped scenario (``course``) as it is (its wind, sea, sensors, route, duration)
    without its traffic and faults, at the run's seed: the `avalon evaluate` course suite."""
    from .evaluation import load_scenario_dict

    data = load_scenario_dict(str(spec.params["course"]))
    data["name"] = spec.run_id
    data["traffic"] = {"ships": []}
    data["faults"] = []
    data["sim"] = {**data.get("sim", {}), "seed": spec.seed}
    return data


@functools.cache
def _nominal_boat() -> Any:
    """The packaged boat parameters (BoatParams defaults without the file)."""
    from avalon_common.core.model import BoatParams, default_params_path, load_params

    return load_params() if default_params_path().is_file() else BoatParams()


# --------------------------------------------------------------------------------------
# one run -> one row
# --------------------------------------------------------------------------------------

# result columns besides the parameters (p_<name>), in table order
COLUMNS = (
    "run_id",
    "family",
    "seed",
    "completed",
    "time_s",
    "estimate_s",
    "time_ratio",
    "tacks",
    "jibes",
    "ships",
    *(f"cpa_ship{k}_m" for k in range(MAX_SHIPS)),
    *(f"encounter_ship{k}" for k in range(MAX_SHIPS)),
    *(f"contact_ship{k}" for k in range(MAX_SHIPS)),
    "min_cpa_m",
    "collisions",
    "collision_causes",
    "fault_kind",
    "fault_target",
    "fault_start_s",
    "detect_delay_s",
    "false_alarms",
    "stability_flags",
    "limit_cycle_flags",
    "periods",
    "sim_s",
    "avoidance_decisions",
    "solver_steps",
    "solver_saturated",
    "solver_iterations_mean",
    "kinematic_encounters",
    "kinematic_collisions",
    "kinematic_collisions_without_avoidance",
    "kinematic_min_cpa_p01_m",
    "wall_s",
    "error",
)
# columns that depend on the machine, not on the run (left out when tables are compared)
TIMING_COLUMNS = ("wall_s",)


def _ship_track(ship: Mapping[str, Any], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """NED track (m) at times ``t`` of a scenario ship given by ``passes_through`` (straight)."""
    course = math.radians(float(ship["course_deg"]))
    v = float(ship["speed_kn"]) * KNOT
    pt = ship["passes_through"]
    dt = t - float(pt["t_s"])
    return float(pt["x_m"]) + v * math.cos(course) * dt, float(pt["y_m"]) + v * math.sin(course) * dt


def hulls_touch(
    a: tuple[np.ndarray, np.ndarray, np.ndarray],
    a_size: tuple[float, float],
    b: tuple[np.ndarray, np.ndarray, np.ndarray],
    b_size: tuple[float, float],
) -> np.ndarray:
    """Whether two hulls overlap, per sample: each an oriented rectangle of (length, beam) m
    centred at its NED position (x, y) m with its compass heading (rad) along the length.

    Separating axis test over the four edge normals, vectorised over the samples."""
    ax, ay, ah = (np.asarray(v, dtype=float) for v in a)
    bx, by, bh = (np.asarray(v, dtype=float) for v in b)
    dx, dy = bx - ax, by - ay
    # unit vectors: along (cos h, sin h) and across (-sin h, cos h) each hull, NED
    axes = [
        (np.cos(ah), np.sin(ah)),
        (-np.sin(ah), np.cos(ah)),
        (np.cos(bh), np.sin(bh)),
        (-np.sin(bh), np.cos(bh)),
    ]
    half = (a_size[0] / 2.0, a_size[1] / 2.0, b_size[0] / 2.0, b_size[1] / 2.0)
    touch = np.ones(np.broadcast(dx, ah, bh).shape, dtype=bool)
    for lx, ly in axes:
        reach = sum(h * np.abs(ux * lx + uy * ly) for h, (ux, uy) in zip(half, axes, strict=True))
        touch &= np.abs(dx * lx + dy * ly) <= reach
    return touch


def ship_pass(
    t: np.ndarray,
    own: tuple[np.ndarray, np.ndarray, np.ndarray],
    own_size: tuple[float, float],
    ship: Mapping[str, Any],
) -> tuple[float, float]:
    """One scenario ship against our track (times ``t`` s, NED x, y m, compass heading rad):
    the closest approach centre to centre (m) and the first time (s) the hulls touched
    (NaN: never).

    The ship's hull is its ``length_m`` x ``beam_m`` (beam: length / LENGTH_BEAM_RATIO when
    the record has none) along its course. Sampled at the control period: a ship moves along
    its length, so at 10 Hz and under 20 m/s relative speed it cannot step over a hull."""
    sx, sy = _ship_track(ship, t)
    d = np.hypot(own[0] - sx, own[1] - sy)
    if not d.size:
        return math.nan, math.nan
    length = float(ship["length_m"])
    beam = float(ship.get("beam_m", length / LENGTH_BEAM_RATIO))
    course = np.full(d.shape, math.radians(float(ship["course_deg"])))
    touch = hulls_touch(own, own_size, (sx, sy, course), (length, beam))
    return float(d.min()), float(t[np.argmax(touch)]) if touch.any() else math.nan


# why a collision happened, in the order they are tried (the first that applies is the cause)
COLLISION_CAUSES = ("started_close", "stalled", "overtaken", "fault", "several_ships", "avoidance")
STALL_SPEED_MPS = 0.5  # slower than this over the STALL_WINDOW_S before contact: cannot manoeuvre
STALL_WINDOW_S = 30.0


def collision_cause(
    t: np.ndarray,
    own_xy: tuple[np.ndarray, np.ndarray],
    speed_mps: np.ndarray,
    ships: Sequence[Mapping[str, Any]],
    encounters: Sequence[str],
    k: int,
    t_contact: float,
    fault: tuple[float, float] | None,
) -> str:
    """The cause (one of :data:`COLLISION_CAUSES`) of ship ``k`` touching our hull at
    ``t_contact`` s, from our track (times ``t`` s, NED m, speed through the water m/s), the
    scenario's ships and their encounter types and the fault's active interval (s):

    * ``started_close``: the ship started inside its safety radius, or touched us less than
      MIN_WARNING_S after the start (the encounter was lost before it began);
    * ``stalled``: we were slower than STALL_SPEED_MPS on average over the STALL_WINDOW_S
      before (in irons or becalmed: no steerage to get out of the way);
    * ``overtaken``: run down from astern;
    * ``fault``: a fault was active within STALL_WINDOW_S before the contact;
    * ``several_ships``: another ship was inside its safety radius of us then too;
    * ``avoidance``: none of these."""
    ship = ships[k]
    sx0, sy0 = _ship_track(ship, t[:1])
    inside = math.hypot(float(own_xy[0][0] - sx0[0]), float(own_xy[1][0] - sy0[0])) < safety_radius_m(ship)
    if inside or t_contact - float(t[0]) < MIN_WARNING_S:
        return "started_close"
    before = (t >= t_contact - STALL_WINDOW_S) & (t <= t_contact)
    if float(np.mean(speed_mps[before])) < STALL_SPEED_MPS:
        return "stalled"
    if encounters[k] == "overtaking":
        return "overtaken"
    if fault is not None and fault[0] <= t_contact and fault[1] >= t_contact - STALL_WINDOW_S:
        return "fault"
    for j, other in enumerate(ships):
        if j == k:
            continue
        ox, oy = _ship_track(other, t[before])
        if np.any(np.hypot(own_xy[0][before] - ox, own_xy[1][before] - oy) < safety_radius_m(other)):
            return "several_ships"
    return "avoidance"


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one campaign run with the batch stack; the result row (``error`` set and the
    outcome columns NaN if the run raised)."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {c: math.nan for c in COLUMNS}
    row.update(run_id=spec.run_id, family=spec.family, seed=spec.seed, error="")
    # a boolean column is null, not NaN, until set: Parquet cannot mix NaN into booleans
    row["completed"] = None
    for k in range(MAX_SHIPS):
        row[f"encounter_ship{k}"] = ""
        row[f"contact_ship{k}"] = None
    row.update(fault_kind="", fault_target="", collision_causes="")
    row.update({f"p_{k}": v for k, v in spec.params.items()})
    try:
        if spec.params.get("kind", "stack") == "encounters":
            _fill_encounters(row, spec)
        else:
            _fill(row, spec)
    except Exception as exc:  # noqa: BLE001 - a run that raises is a result, the campaign goes on
        row["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    row["wall_s"] = time.perf_counter() - t0
    return row


def _fill(row: dict[str, Any], spec: RunSpec) -> None:
    from avalon_sim.core.scenario import load_scenario

    from .batch import StackOptions
    from .evaluation import course_estimate, run

    data, encounters = build_scenario(spec)
    sc = load_scenario(data)
    # the stack keeps the nominal boat: the perturbations are the model error it must cope with
    res = run(sc, StackOptions(model=_nominal_boat(), solver_stats=True), stop_when_done=True)
    stack, traj = res.stack, res.trajectory
    arr = traj.arrays
    est = course_estimate(sc, stack.polar)
    t_done = res.t_complete
    row.update(
        completed=bool(res.completed),
        time_s=t_done,
        estimate_s=est,
        time_ratio=t_done / est if math.isfinite(t_done) and est > 0 else math.nan,
        tacks=stack.tacks,
        jibes=stack.jibes,
        ships=len(encounters),
        periods=len(arr["t"]) - 1,
        sim_s=float(arr["t"][-1]),
        avoidance_decisions=stack.avoidance_decisions,
        solver_steps=sum(stack.solver_cases.values()),
        solver_saturated=stack.solver_cases.get("saturated", 0),
        solver_iterations_mean=stack.solver_iterations / max(1, sum(stack.solver_cases.values())),
    )
    _fill_ships(row, data, encounters, arr)
    _fill_faults(row, data, stack)


def _fill_encounters(row: dict[str, Any], spec: RunSpec) -> None:
    """A kinematic run: ``encounters`` seeded encounters of ``avalon_nav.core.encounter``
    on the boat's polar at ``wind_kn``, flown with and without avoidance (the `avalon
    evaluate` encounter suite)."""
    from avalon_common.core.polar import load_polar
    from avalon_nav.core.encounter import run_monte_carlo

    s = run_monte_carlo(
        int(spec.params["encounters"]),
        spec.seed,
        load_polar(_nominal_boat()),
        tws=float(spec.params["wind_kn"]) * KNOT,
    )
    row.update(
        kinematic_encounters=s.encounters,
        kinematic_collisions=s.collisions,
        kinematic_collisions_without_avoidance=s.collisions_without,
        kinematic_min_cpa_p01_m=s.min_cpa_p01_m,
    )


def _fill_ships(
    row: dict[str, Any], data: Mapping[str, Any], encounters: Sequence[str], arr: Mapping[str, Any]
) -> None:
    """Per ship its closest approach centre to centre, whether its hull touched ours and
    why (:func:`collision_cause`); our hull is the nominal boat's length x beam."""
    t = np.asarray(arr["t"])
    own = (np.asarray(arr["x"]), np.asarray(arr["y"]), np.asarray(arr["heading"]))  # to the last mark
    speed = np.hypot(np.asarray(arr["u"]), np.asarray(arr["v"]))
    boat = _nominal_boat()
    ships = data["traffic"]["ships"]
    faults = data["faults"]
    fault = (
        (
            float(faults[0]["start_s"]),
            float(faults[0]["start_s"]) + float(faults[0].get("duration_s", math.inf)),
        )
        if faults
        else None
    )
    cpas, causes = [], []
    for k, (ship, enc) in enumerate(zip(ships, encounters, strict=True)):
        cpa, t_contact = ship_pass(t, own, (boat.length_m, boat.beam_m), ship)
        row[f"cpa_ship{k}_m"] = cpa
        row[f"encounter_ship{k}"] = enc
        row[f"contact_ship{k}"] = math.isfinite(t_contact)
        cpas.append(cpa)
        if math.isfinite(t_contact):
            causes.append(collision_cause(t, own[:2], speed, ships, encounters, k, t_contact, fault))
    row["min_cpa_m"] = min(cpas) if cpas else math.nan
    row["collisions"] = len(causes)
    row["collision_causes"] = " ".join(causes)


def _fill_faults(row: dict[str, Any], data: Mapping[str, Any], stack: Any) -> None:
    faults = data["faults"]
    target = faults[0]["target"] if faults else ""
    start = float(faults[0]["start_s"]) if faults else math.inf
    if faults:
        row.update(fault_kind=faults[0]["kind"], fault_target=target, fault_start_s=start)
        det = stack.fault_detect_times.get(target)
        if det is None:
            # a later alarm on the same sensor (first detection came before the fault)
            det = next(
                (
                    e.t
                    for e in stack.events
                    if e.kind == "fault_detected" and e.text.startswith(target) and e.t >= start
                ),
                None,
            )
        row["detect_delay_s"] = det - start if det is not None and det >= start else math.nan
    # a false alarm: a sensor or rudder alarm on anything but the faulty part, or on it
    # before the fault. The stability flag names no part (it says the boat does not answer
    # its rudders as the model predicts, or the steering cycles lock to lock): its onsets are
    # counted apart, by cause, whatever the fault
    false = residual = cycles = 0
    for e in stack.events:
        if e.kind != "fault_detected":
            continue
        name = e.text.split(":")[0].split(" ")[0]
        if name == "stability":
            cycles += int("limit cycle" in e.text)
            residual += int("limit cycle" not in e.text)
        elif name != target or e.t < start:
            false += 1
    row.update(false_alarms=false, stability_flags=residual, limit_cycle_flags=cycles)


# --------------------------------------------------------------------------------------
# summary
# --------------------------------------------------------------------------------------

WIND_BANDS_KN = (4.0, 8.0, 14.0, 20.0, 25.0001)
WAVE_BANDS_M = (0.0, 0.5, 1.5, 2.5001)


def _band(v: float, edges: Sequence[float], unit: str) -> str:
    for lo, hi in itertools.pairwise(edges):
        if lo <= v < hi:
            return f"{lo:g}-{round(hi, 2):g} {unit}"
    return f"other {unit}"


def summarize(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The robustness table: per condition (all; wind band; wave band; fault kind; ships)
    the runs, failures (raised), completion rate, median time ratio, collisions (hull
    contacts), runs with ships, fault detection rate and median delay, false alarms (sensor
    and rudder alarms) per run, and stability-residual and limit-cycle flags per run."""
    ok = [r for r in rows if not r.get("error") and r.get("p_kind", "stack") == "stack"]
    kinematic = [r for r in rows if not r.get("error") and r.get("p_kind", "stack") == "encounters"]
    groups: dict[str, list[Mapping[str, Any]]] = {"all": ok}
    for r in ok:
        groups.setdefault("wind " + _band(float(r["p_wind_kn"]), WIND_BANDS_KN, "kn"), []).append(r)
    for r in ok:
        groups.setdefault("waves " + _band(float(r["p_waves_m"]), WAVE_BANDS_M, "m"), []).append(r)
    for r in ok:
        groups.setdefault(f"fault {r['p_fault']}", []).append(r)
    for r in ok:
        groups.setdefault(f"ships {int(r['ships'])}", []).append(r)
    for r in ok:
        if r.get("p_course", "leg") != "leg":
            groups.setdefault(f"course {r['p_course']}", []).append(r)
    out = []
    for name, rs in groups.items():
        if not rs:
            continue
        faulty = [r for r in rs if r["fault_kind"]]
        delays = [float(r["detect_delay_s"]) for r in faulty if math.isfinite(float(r["detect_delay_s"]))]
        ratios = [float(r["time_ratio"]) for r in rs if math.isfinite(float(r["time_ratio"]))]
        out.append(
            {
                "condition": name,
                "runs": len(rs),
                "completed": float(np.mean([bool(r["completed"]) for r in rs])),
                "time_ratio_median": float(np.median(ratios)) if ratios else math.nan,
                "collisions": int(sum(int(r["collisions"]) for r in rs)),
                "runs_with_ships": sum(1 for r in rs if int(r["ships"]) > 0),
                "faults": len(faulty),
                "detected": len(delays) / len(faulty) if faulty else math.nan,
                "delay_median_s": float(np.median(delays)) if delays else math.nan,
                "false_alarms_per_run": float(np.mean([int(r["false_alarms"]) for r in rs])),
                "stability_flags_per_run": float(np.mean([int(r.get("stability_flags", 0)) for r in rs])),
                "limit_cycles_per_run": float(np.mean([int(r.get("limit_cycle_flags", 0)) for r in rs])),
            }
        )
    out.insert(1, {"condition": "raised", "runs": sum(1 for r in rows if r.get("error"))})
    if kinematic:
        # the kinematic Monte Carlo: its encounters stand in the ships column
        out.append(
            {
                "condition": "kinematic encounters",
                "runs": len(kinematic),
                "collisions": int(sum(int(r["kinematic_collisions"]) for r in kinematic)),
                "runs_with_ships": int(sum(int(r["kinematic_encounters"]) for r in kinematic)),
            }
        )
    return out


def format_summary(table: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table."""
    cols = (
        "condition",
        "runs",
        "completed",
        "time_ratio_median",
        "collisions",
        "runs_with_ships",
        "faults",
        "detected",
        "delay_median_s",
        "false_alarms_per_run",
        "stability_flags_per_run",
        "limit_cycles_per_run",
    )
    return _markdown(cols, table)


def encounter_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per encounter type: ships, the median and 10th percentile of the closest approach
    (centre to centre, m), hull contacts, and the contacts by cause (:data:`COLLISION_CAUSES`:
    the causes of a run's contacts are listed in ship order in ``collision_causes``)."""
    by: dict[str, list[tuple[float, bool, str]]] = {e: [] for e in ENCOUNTERS}
    for r in rows:
        if r.get("error"):
            continue
        causes = iter(str(r.get("collision_causes", "")).split())
        for k in range(MAX_SHIPS):
            enc = r.get(f"encounter_ship{k}")
            if enc:
                hit = bool(r.get(f"contact_ship{k}"))
                by[enc].append((float(r[f"cpa_ship{k}_m"]), hit, next(causes, "?") if hit else ""))
    out = []
    for enc, ships in by.items():
        cpa = np.array([c for c, _h, _w in ships])
        row: dict[str, Any] = {
            "encounter": enc,
            "ships": len(ships),
            "cpa_median_m": float(np.median(cpa)) if cpa.size else math.nan,
            "cpa_p10_m": float(np.percentile(cpa, 10)) if cpa.size else math.nan,
            "contacts": sum(1 for _c, h, _w in ships if h),
        }
        for cause in COLLISION_CAUSES:
            row[cause] = sum(1 for _c, _h, w in ships if w == cause)
        out.append(row)
    return out


def format_encounters(table: Sequence[Mapping[str, Any]]) -> str:
    """The encounter table as Markdown."""
    return _markdown(
        ("encounter", "ships", "cpa_median_m", "cpa_p10_m", "contacts", *COLLISION_CAUSES), table
    )


def _markdown(cols: Sequence[str], table: Sequence[Mapping[str, Any]]) -> str:
    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.3g}"
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in table:
        lines.append("| " + " | ".join(fmt(r.get(c, "")) for c in cols) + " |")
    return "\n".join(lines)
