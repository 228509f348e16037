"""Seeded evaluation suites through the batch simulator (the full stack's cores).

Each function builds a scenario from :func:`base_scenario`, runs
:func:`avalon_sim.core.simulation.run_closed_loop` with a :class:`StackController` and
returns plain numbers; `avalon evaluate` prints them as one table and the benchmarks in
``bench/eval_bench.py`` register them under their fixed names.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from avalon_common.core.angles import signed_diff
from avalon_common.core.polar import Polar, load_polar
from avalon_nav.core.navigator import NavigatorParams
from avalon_sim.core.scenario import Scenario, load_scenario
from avalon_sim.core.simulation import Trajectory, run_closed_loop

from . import maneuvers as mv
from .batch import StackController, StackOptions

KNOT = 1852.0 / 3600.0

BASE: dict[str, Any] = {
    "name": "evaluation",
    "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0, "speed_kn": 1.0, "sail_deg": 60.0},
    "boat": {},
    "environment": {
        "wind": {
            "speed_kn": 12.0,
            "from_deg": 270.0,
            "gusts": {"speed_std_kn": 1.5, "speed_tau_s": 8.0, "dir_std_deg": 5.0, "dir_tau_s": 40.0},
        },
        "current": {"speed_kn": 0.0, "towards_deg": 180.0},
        "waves": {"height_m": 0.5, "period_s": 3.5, "towards_deg": 90.0},
    },
    "route": {"name": "eval", "radius_m": 15.0, "waypoints": [{"name": "M1", "x_m": 600.0, "y_m": 0.0}]},
    "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 1, "duration_s": 600.0},
}


def base_scenario(**overrides: Any) -> dict[str, Any]:
    """A deep copy of :data:`BASE` with top-level sections replaced by ``overrides``."""
    data = copy.deepcopy(BASE)
    for key, value in overrides.items():
        data[key] = value
    return data


@dataclass
class RunResult:
    """One batch run: the controller (events, final status) and the trajectory."""

    scenario: Scenario
    stack: StackController
    trajectory: Trajectory  # up to completion when the run stopped there
    completed: bool
    t_complete: float
    extra: dict[str, float] = field(default_factory=dict)


def run(
    scenario: Scenario | dict[str, Any],
    options: StackOptions | None = None,
    seed: int | None = None,
    duration_s: float | None = None,
    stop_when_done: bool = True,
) -> RunResult:
    """Run the stack on ``scenario``; with ``stop_when_done`` the run ends at the last mark
    (the trajectory then ends there too)."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    stack = StackController(sc, options)
    done_at = [math.nan]

    def controller(t: float, records: list) -> Any:
        cmd = stack(t, records)
        if stack.completed and math.isnan(done_at[0]):
            done_at[0] = t
        return cmd

    def done() -> bool:
        return stop_when_done and stack.completed

    traj = run_closed_loop(sc, controller, seed=seed, duration_s=duration_s, until=done)
    return RunResult(sc, stack, traj, stack.completed, done_at[0])


def run_maneuvers(res: RunResult) -> list[mv.Maneuver]:
    """The tacks and gybes of a run (:func:`avalon_tools.core.maneuvers.detect` on its true
    state; the marks rounded are its leg changes)."""
    a = res.trajectory.arrays
    track = mv.Track(
        np.asarray(a["t"]),
        np.asarray(a["x"]),
        np.asarray(a["y"]),
        np.asarray(a["heading"]),
        np.hypot(np.asarray(a["u"]), np.asarray(a["v"])),
        np.asarray(a["twd"]),
        np.asarray(a["tws"]),
    )
    marks = [e.t for e in res.stack.events if e.kind == "mark"]
    return mv.detect(track, res.stack.polar, leg_change_times=marks)


def maneuver_figures(ms: list[mv.Maneuver]) -> dict[str, float]:
    """The manoeuvre columns of a suite's row: median tack duration and loss, failed tacks."""
    s = mv.summarize(ms)
    return {
        "tack_s": s.tack_duration_s,
        "tack_loss_m": s.tack_loss_m,
        "failed_tacks": float(s.failed_tacks),
    }


def leg_estimate(
    polar: Polar, tws: float, twd: float, start: tuple[float, float], end: tuple[float, float]
) -> float:
    """Polar-optimal time (s) for one leg: beat or run at the best VMG when the direct course
    is outside the sailable range, else the polar speed on the direct course."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    dist = math.hypot(dx, dy)
    if dist == 0.0:
        return 0.0
    bearing = math.atan2(dy, dx)
    twa = abs(signed_diff(twd, bearing))
    up_twa, up_vmg = polar.best_upwind(tws)
    dn_twa, dn_vmg = polar.best_downwind(tws)
    if twa < up_twa:
        return dist / (up_vmg * math.cos(twa) if twa > 0 else up_vmg)
    if twa > dn_twa:
        return dist / (dn_vmg * math.cos(math.pi - twa))
    return dist / polar.speed(twa, tws)


def course_estimate(sc: Scenario, polar: Polar) -> float:
    """Polar-optimal estimate (s) for the scenario's route from its start, at its mean wind."""
    env = sc.environment.wind
    tws, twd = env.speed, env.dir
    pts = [(sc.start.x, sc.start.y)] + [sc.frame.to_ned(w.lat, w.lon) for w in sc.route.waypoints]
    return sum(leg_estimate(polar, tws, twd, a, b) for a, b in zip(pts, pts[1:], strict=False))


def upwind_run(
    seed: int = 1,
    length_m: float = 2000.0,
    navigator: NavigatorParams | None = None,
    tws_kn: float = 12.0,
) -> RunResult:
    """The batch run of a beat to a mark ``length_m`` dead upwind (tuned navigator unless
    ``navigator`` is given; no health monitor)."""
    data = base_scenario(
        route={
            "name": "upwind",
            "radius_m": 15.0,
            "waypoints": [{"name": "W", "x_m": 0.0, "y_m": -length_m}],
        },
        sim={**BASE["sim"], "seed": seed, "duration_s": 8.0 * length_m},
    )
    data["environment"]["wind"]["speed_kn"] = tws_kn
    nav = navigator if navigator is not None else NavigatorParams.tuned()
    return run(load_scenario(data), StackOptions(navigator=nav, health=False))


def upwind_leg(
    seed: int = 1, length_m: float = 2000.0, baseline: bool = False, tws_kn: float = 12.0
) -> dict[str, float]:
    """Beat to a mark ``length_m`` dead upwind. VMG ratio = achieved VMG / polar best VMG."""
    nav = NavigatorParams.baseline() if baseline else NavigatorParams.tuned()
    res = upwind_run(seed, length_m, nav, tws_kn)
    polar = res.stack.polar
    best = polar.best_upwind(tws_kn * KNOT)[1]
    t = res.t_complete
    vmg = (length_m - res.scenario.route.waypoints[0].radius_m) / t if math.isfinite(t) else 0.0
    return {
        "completed": float(res.completed),
        "time_s": t,
        "vmg_mps": vmg,
        "polar_vmg_mps": best,
        "ratio": vmg / best,
        "tacks": float(res.stack.tacks),
        **maneuver_figures(run_maneuvers(res)),
    }


def maneuver_suite(
    seeds: tuple[int, ...] = (1, 2, 3), length_m: float = 2000.0, navigator: NavigatorParams | None = None
) -> dict[str, float]:
    """Tacks over the evaluation's missions: the upwind leg on each seed, the 4-mark course
    without traffic (seed 1) and the default mission as `avalon sim` sails it (traffic,
    GPS freeze). ``tack_loss_m`` and ``tack_s``: medians over the upwind legs' tacks;
    ``failed_tacks``: the count over every run."""
    nav = navigator if navigator is not None else NavigatorParams.tuned()
    upwind = [m for s in seeds for m in run_maneuvers(upwind_run(s, length_m, nav))]
    course = load_scenario_dict("default")
    course["traffic"] = {"ships": []}
    course["faults"] = []
    others = [
        m
        for data in (course, load_scenario_dict("default"))
        for m in run_maneuvers(run(load_scenario(data), StackOptions(navigator=nav)))
    ]
    up = mv.summarize(upwind)
    return {
        "upwind_tacks": float(up.tacks),
        "tack_s": up.tack_duration_s,
        "tack_loss_m": up.tack_loss_m,
        "tack_min_speed_mps": up.tack_min_speed_mps,
        "failed_tacks": float(up.failed_tacks + mv.summarize(others).failed_tacks),
        "runs": float(len(seeds) + 2),
    }


def course_time(seed: int = 1) -> dict[str, float]:
    """The default 4-mark course without traffic or faults: time against the polar estimate."""
    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = []
    data["sim"] = {**data["sim"], "seed": seed}
    sc = load_scenario(data)
    res = run(sc, StackOptions())
    est = course_estimate(sc, res.stack.polar)
    return {
        "completed": float(res.completed),
        "time_s": res.t_complete,
        "estimate_s": est,
        "ratio": res.t_complete / est,
        "tacks": float(res.stack.tacks),
        **maneuver_figures(run_maneuvers(res)),
    }


def load_scenario_dict(name: str) -> dict[str, Any]:
    """The raw mapping of a shipped scenario (avalon_sim/config/<name>.yaml)."""
    import yaml

    from avalon_sim.core.scenario import config_path

    return yaml.safe_load(config_path(name).read_text())


def nominal_false_alarms(duration_s: float = 3600.0, seed: int = 7) -> dict[str, float]:
    """Health alarms in a nominal run (gusts, waves, current; no faults) sailing laps."""
    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = []
    data["route"] = {**data["route"], "loop": True}
    data["sim"] = {**data["sim"], "seed": seed, "duration_s": duration_s}
    res = run(load_scenario(data), StackOptions(), stop_when_done=False)
    alarms = [e for e in res.stack.events if e.kind == "fault_detected"]
    return {
        "false_alarms": float(len(alarms)),
        "sim_s": duration_s,
        "marks": float(res.stack.last_status.marks_reached if res.stack.last_status else 0),
    }


def blocked_rudder_course(
    seed: int = 3, angle_deg: float = 10.0, t_block_s: float = 300.0
) -> dict[str, float]:
    """The 4-mark course with the right rudder blocked at ``angle_deg`` from ``t_block_s``."""
    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = [
        {
            "kind": "rudder_blocked",
            "target": "rudder_right",
            "start_s": t_block_s,
            "params": {"angle_deg": angle_deg},
        }
    ]
    data["sim"] = {**data["sim"], "seed": seed, "duration_s": 2400.0}
    res = run(load_scenario(data), StackOptions())
    det = res.stack.fault_detect_times.get("rudder_right")
    rep = res.stack.last_health
    return {
        "completed": float(res.completed),
        "time_s": res.t_complete,
        "detect_delay_s": (det - t_block_s) if det is not None else math.nan,
        "estimated_angle_deg": math.degrees(rep.rudders.right.angle) if rep is not None else math.nan,
    }


def fault_delay(kind: str, target: str, seed: int = 5, t_fault_s: float = 120.0, **params: Any) -> float:
    """Seconds from injecting ``kind`` on ``target`` to the health monitor's alarm (NaN: missed)."""
    data = base_scenario(
        faults=[{"kind": kind, "target": target, "start_s": t_fault_s, "duration_s": 60.0, **params}],
        sim={**BASE["sim"], "seed": seed, "duration_s": t_fault_s + 40.0},
    )
    res = run(load_scenario(data), StackOptions(), stop_when_done=False)
    det = res.stack.fault_detect_times.get(target)
    return (det - t_fault_s) if det is not None and det >= t_fault_s else math.nan


def encounter_suite(n: int = 500, seed: int = 11, tws_kn: float = 12.0) -> dict[str, float]:
    """The avoidance Monte Carlo (seeded kinematic encounters of avalon_nav.core.encounter)
    on this boat's polar: collisions with and without avoidance, 1st-percentile min CPA."""
    from avalon_common.core.model import load_params
    from avalon_nav.core.encounter import run_monte_carlo

    s = run_monte_carlo(n, seed, load_polar(load_params()), tws=tws_kn * KNOT)
    return {
        "encounters": float(s.encounters),
        "collisions": float(s.collisions),
        "collisions_without_avoidance": float(s.collisions_without),
        "min_cpa_p01_m": s.min_cpa_p01_m,
        "all_blocked": float(s.all_blocked_decisions),
    }


def summarize(values: list[float]) -> tuple[float, float]:
    """(median, max) ignoring NaN."""
    arr = np.asarray(values, dtype=float)
    arr = arr[np.isfinite(arr)]
    return (float(np.median(arr)), float(np.max(arr))) if arr.size else (math.nan, math.nan)


# --------------------------------------------------------------------------------------
# batch stack against the ROS graph
# --------------------------------------------------------------------------------------

# the boat state both record each period: SimTruth field -> Trajectory column
TRUTH_FIELDS = {
    "x": "x",
    "y": "y",
    "heading": "heading",
    "u": "u",
    "v": "v",
    "yaw_rate": "yaw_rate",
    "heel": "heel",
    "rudder_left": "rudder_left",
    "rudder_right": "rudder_right",
    "sail": "sail",
}


def read_truth(bag: str | Path) -> dict[str, np.ndarray]:
    """The ``sim/truth`` sequence of a bag recorded by ``avalon sim``: ``t`` s (the header
    stamp) and the :data:`TRUTH_FIELDS`, one row per control period, in stamp order (a
    period the simulator re-sent is kept once)."""
    from rosbags.highlevel import AnyReader

    from avalon_common.core.typestore import TypeRegistry, deserialize_lenient

    rows: dict[float, tuple[float, ...]] = {}
    with AnyReader([Path(bag)], default_typestore=TypeRegistry().jazzy) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("sim/truth")]
        for conn, _ts, data in reader.messages(connections=conns):
            m: Any = deserialize_lenient(reader.typestore, data, conn.msgtype)  # a SimTruth
            t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            rows[round(t, 6)] = (t, *(float(getattr(m, f)) for f in TRUTH_FIELDS))
    ordered = [rows[k] for k in sorted(rows)]
    arr = np.array(ordered, dtype=float).reshape(-1, 1 + len(TRUTH_FIELDS))
    return {"t": arr[:, 0], **{f: arr[:, i + 1] for i, f in enumerate(TRUTH_FIELDS)}}


@dataclass
class GraphDiff:
    """Batch run against a graph run, period by period: ``periods`` compared (those both
    hold), ``max_abs`` the largest absolute difference of any state field (m, rad, m/s),
    ``field`` and ``t_first`` s: the field and first time of any difference, ``per_field``
    the largest difference of each field."""

    periods: int
    max_abs: float
    field: str
    t_first: float
    per_field: dict[str, float]


def compare_truth(truth: dict[str, np.ndarray], traj: Trajectory) -> GraphDiff:
    """Compare a graph's ``sim/truth`` (:func:`read_truth`) with a batch trajectory at the
    periods both hold (matched by time to 1 us)."""
    tb = np.round(np.asarray(traj.arrays["t"]), 6)
    tg = np.round(truth["t"], 6)
    common, ib, ig = np.intersect1d(tb, tg, return_indices=True)
    per: dict[str, float] = {}
    first = math.inf
    for f, col in TRUTH_FIELDS.items():
        a = np.asarray(traj.arrays[col])[ib]
        b = truth[f][ig]
        d = np.abs(a - b)
        if f == "heading":
            d = np.abs(np.angle(np.exp(1j * (a - b))))
        d = np.where(np.isnan(a) & np.isnan(b), 0.0, d)
        per[f] = float(np.nanmax(d)) if d.size else math.nan
        nz = np.flatnonzero(d != 0.0)
        if nz.size:
            first = min(first, float(common[nz[0]]))
    worst = max(per, key=lambda k: per[k]) if per else ""
    return GraphDiff(int(common.size), per.get(worst, math.nan), worst, first, per)


def batch_against_graph(scenario: str | Path, bag: str | Path, duration_s: float | None = None) -> GraphDiff:
    """Run the batch stack on ``scenario`` (a shipped name or YAML) for as long as the graph
    ran and compare with the ``sim/truth`` of ``bag``."""
    from avalon_sim.core.scenario import config_path

    path = Path(scenario) if Path(scenario).exists() else config_path(str(scenario))
    sc = load_scenario(path)
    truth = read_truth(bag)
    dur = float(truth["t"][-1]) if duration_s is None else duration_s
    res = run(sc, duration_s=dur, stop_when_done=False)
    return compare_truth(truth, res.trajectory)
