"""`avalon sim`: sail a scenario (default: the embedded 4-mark mission) with the whole stack.

Runs the bundled `sim` profile through the launcher (one process per node) with the
simulator in accelerated lockstep, records a bag into runs/<timestamp>/, prints progress
and events, plots the run and prints a summary. Exit 0 only when the mission completed
with no collision.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from pathlib import Path

import yaml

from ..core.errors import CliError
from ..core.profile import ProfileError, load_profile, profile_path, with_recorder

COLLISION_MARGIN_M = 3.0  # our own half-length (~2 m) plus a little


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default="default",
        help="scenario YAML, or a shipped name (default: the embedded 4-mark mission)",
    )
    parser.add_argument(
        "--passage",
        default=None,
        metavar="NAME",
        help="sail a passage (src/avalon_tools/passages/NAME.yaml) with the weather router instead",
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--realtime", action="store_true", help="run in real time instead of lockstep")
    mode.add_argument(
        "--time-factor",
        type=float,
        default=None,
        metavar="F",
        help="run at F times real time instead of lockstep",
    )
    parser.add_argument("--no-record", action="store_true", help="do not record a bag (and so no plot)")
    parser.add_argument("--dashboard", action="store_true", help="also serve the live dashboard on :8080")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="sim seconds to run at most (default: the scenario's)",
    )
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's)")
    parser.add_argument(
        "--domain",
        type=int,
        default=None,
        metavar="N",
        help="ROS domain of the run (default: ROS_DOMAIN_ID if set, else a free one, so runs never meet)",
    )
    parser.add_argument("--run-dir", type=Path, default=None, help="output folder (default runs/<timestamp>)")
    parser.add_argument(
        "--wall-timeout",
        type=float,
        default=900.0,
        metavar="S",
        help="give up after S wall seconds (default 900)",
    )


def _scenario(name: str):
    from avalon_sim.core.errors import ScenarioError
    from avalon_sim.core.scenario import config_path, load_scenario

    try:
        path = Path(name) if Path(name).exists() or name.endswith((".yaml", ".yml")) else config_path(name)
        return path, load_scenario(path)
    except (ScenarioError, OSError) as exc:
        raise CliError(str(exc)) from None


def private_domain(requested: int | None) -> tuple[int, str]:
    """Put this run (and every node it starts) in its own DDS domain; (domain, why it was chosen)."""
    from avalon_common.core.domain import DomainError, run_domain

    try:
        domain, why = run_domain(requested, dict(os.environ))
    except DomainError as exc:
        raise CliError(str(exc)) from None
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    return domain, why


def passage_setup(name: str, run_dir: Path) -> tuple[Path, dict]:
    """A passage's scenario file (written into ``run_dir``, its forecast as GRIB beside the
    cache) and the router node's parameters for it."""
    from datetime import datetime, timezone

    from ..core.passage import load_passage, passage_grib, passage_scenario

    p = load_passage(name)
    grib = passage_grib(p)
    path = run_dir / f"passage-{p.name}.yaml"
    path.write_text(yaml.safe_dump(passage_scenario(p, grib), sort_keys=False))
    d = p.destination
    params = {
        "forecast_files": [str(grib)],
        "destination_latitude": d.lat_deg,
        "destination_longitude": d.lon_deg,
        "destination_radius_m": d.radius_m,
        "destination_name": d.name,
        "clock_epoch": datetime.fromtimestamp(p.start_time_s, tz=timezone.utc).isoformat(),
        "check_period_s": 10.0,
        **{k: list(v) if isinstance(v, tuple) else v for k, v in p.router.items()},
    }
    return path, params


def _router_node(profile, router_params: dict):
    """The weather router of a passage, started as the profile's skipper is (sim time,
    restarts), with the passage's parameters."""
    from ..core.resolve import ResolveError, resolve_executable

    try:
        exe = resolve_executable("avalon_nav", "router")
    except ResolveError as exc:
        raise CliError(str(exc)) from None
    skipper = next(n for n in profile.nodes if n.executable == "skipper")
    return dataclasses.replace(
        skipper, name="router", executable="router", executable_path=exe, parameters=dict(router_params)
    )


def build_profile(
    args: argparse.Namespace, scenario_path: Path, run_dir: Path, router_params: dict | None = None
):
    try:
        profile = load_profile(profile_path("sim"))
    except ProfileError as exc:
        raise CliError(str(exc)) from None
    mode = "realtime" if args.realtime else ("time_factor" if args.time_factor else "lockstep")
    sim_params = {"scenario": str(scenario_path.resolve()), "mode": mode, "exit_at_end": True}
    if args.time_factor:
        sim_params["time_factor"] = float(args.time_factor)
    if args.duration:
        sim_params["duration_s"] = float(args.duration)
    if args.seed is not None:
        sim_params["seed"] = int(args.seed)
    if router_params is not None:
        sim_params["publish_route"] = False  # the router publishes mission/route
        # the simulator waits for the router's status every check (its plan comes before the
        # next period), however long the routing takes on a loaded machine
        sim = next(n for n in profile.nodes if n.executable == "simulator")
        check = float(router_params.get("check_period_s", 10.0))
        sim_params["lockstep_topics"] = [
            *sim.parameters.get("lockstep_topics", []),
            f"router/status@{check:g}",
        ]
        sim_params["lockstep_timeout_s"] = 120.0
    nodes = []
    for n in profile.nodes:
        if n.package == "avalon_sim" and n.executable == "simulator":
            n = dataclasses.replace(n, parameters={**n.parameters, **sim_params}, respawn=False)
        nodes.append(n)
        if n.executable == "simulator" and router_params is not None:
            nodes.append(_router_node(profile, router_params))
    if args.dashboard:
        from ..core.resolve import ResolveError, resolve_executable

        try:
            exe = resolve_executable("avalon_tools", "dashboard")
        except ResolveError as exc:
            raise CliError(str(exc)) from None
        from ..core.profile import NodeSpec

        nodes.append(
            NodeSpec(
                name="dashboard",
                package="avalon_tools",
                executable="dashboard",
                executable_path=exe,
                use_sim_time=True,
            )
        )
    profile = dataclasses.replace(profile, nodes=tuple(nodes))
    if not args.no_record:
        try:
            profile = with_recorder(profile, run_dir / "bag")
        except ProfileError as exc:
            raise CliError(str(exc)) from None
    return profile


def main(args: argparse.Namespace) -> int:
    from avalon_common.core.polar import load_polar

    from ..core.evaluation import course_estimate

    root = Path(os.environ.get("AVALON_ROOT", "."))
    run_dir = (args.run_dir or root / "runs" / time.strftime("%Y%m%d-%H%M%S")).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    router_params = None
    if args.passage:
        path, router_params = passage_setup(args.passage, run_dir)
        args.scenario = str(path)
    scenario_path, sc = _scenario(args.scenario)
    domain, why = private_domain(args.domain)
    profile = build_profile(args, scenario_path, run_dir, router_params)
    # a passage's course is the router's (and its wind a forecast): no straight-leg estimate
    estimate = (
        course_estimate(sc, load_polar(sc.boat)) if sc.route.waypoints and not args.passage else math.nan
    )
    print(
        f"avalon sim: scenario '{sc.name}' ({scenario_path}), {len(sc.route.waypoints)} marks, "
        f"{len(sc.traffic.ships)} AIS ships, {len(sc.faults)} fault(s); run folder {run_dir}",
        flush=True,
    )
    print(
        f"avalon sim: ROS domain {domain} ({why}); watch it with "
        f"ROS_DOMAIN_ID={domain} scripts/avalon topic echo health/status",
        flush=True,
    )
    code, s, wall = _run(profile, run_dir, args.wall_timeout)
    plot_path = _plot(run_dir, sc) if not args.no_record and (run_dir / "bag").exists() else None
    collisions = _print_summary(s, sc, estimate, wall, run_dir, args.no_record, plot_path)
    ok = s.completed and not collisions
    return 0 if ok and code == 0 else 1


def _run(profile, run_dir: Path, wall_timeout_s: float):
    """Run the profile under the launcher with a progress monitor (printed and written to
    progress.txt) until the course is finished, the simulator stops, a node gives up or
    ``wall_timeout_s`` passes. Returns (launcher exit code, run summary, wall seconds)."""
    from ..nodes.launcher import run_launcher
    from ..nodes.progress import ProgressMonitor

    monitors: list[ProgressMonitor] = []
    logfile = open(run_dir / "progress.txt", "w", buffering=1)

    class Tee:
        def write(self, s: str) -> None:
            import sys

            sys.stdout.write(s)
            logfile.write(s)

        def flush(self) -> None:
            import sys

            sys.stdout.flush()

    def make_monitor(ctx):
        m = ProgressMonitor(ctx, every_s=60.0, out=Tee())
        monitors.append(m)
        return m

    wall0 = time.monotonic()

    def should_stop(sup) -> bool:
        sim_nodes = [n for n in sup.nodes.values() if n.spec.executable == "simulator"]
        sim_gone = any(n.state in ("stopped", "failed") for n in sim_nodes)
        gave_up = any(n.state == "failed" for n in sup.nodes.values())  # the launcher said why
        return (
            (monitors and monitors[0].finished)
            or sim_gone
            or gave_up
            or time.monotonic() - wall0 > wall_timeout_s
        )

    # node output goes to the run folder; the console shows progress and events only
    launcher_out = open(run_dir / "launcher-console.log", "w", buffering=1)
    try:
        code = run_launcher(
            profile, run_dir / "logs", should_stop=should_stop, extra_node=make_monitor, console=launcher_out
        )
    finally:
        launcher_out.close()
    wall = time.monotonic() - wall0
    s = monitors[0].summary if monitors else None
    if s is None:
        raise CliError("the launcher did not start")
    return code, s, wall


def _plot(run_dir: Path, sc) -> Path | None:
    """The course plot of the recorded bag as run_dir/course.png; None (and a warning) if it fails."""
    from avalon_common.core.polar import load_polar

    try:
        from ..core.bagdata import read_course
        from ..core.plotting import plot_course

        plot_path = run_dir / "course.png"
        plot_course(
            read_course(run_dir / "bag"), plot_path, load_polar(sc.boat), title=f"avalon sim: {sc.name}"
        )
    except Exception as exc:  # the summary must still print
        print(f"warning: plot failed: {exc}")
        return None
    return plot_path


def _print_summary(
    s, sc, estimate: float, wall: float, run_dir: Path, no_record: bool, plot_path: Path | None
) -> list[int]:
    """Print the run's summary; returns the MMSIs of the ships we came closer to than their
    half length plus ``COLLISION_MARGIN_M``."""
    from ..nodes.progress import clock

    ship_len = {sh.mmsi: sh.length_m for sh in sc.traffic.ships}
    collisions = [
        m for m, d in s.min_dist_m.items() if d < 0.5 * (ship_len.get(m) or 0.0) + COLLISION_MARGIN_M
    ]
    print("\n=== summary ===")
    print(
        f"mission      : {'COMPLETED' if s.completed else 'NOT completed'} ({s.marks}/{s.mark_count} marks)"
    )
    t_run = s.t_complete if s.completed else s.t_last
    print(
        f"sim time     : {clock(t_run)} ({t_run:.0f} s); polar-optimal estimate {estimate:.0f} s"
        + (f" (ratio {t_run / estimate:.2f})" if math.isfinite(estimate) and estimate > 0 else "")
    )
    print(
        f"wall time    : {wall:.0f} s (x{t_run / wall:.1f} real time); "
        f"lockstep timeouts {s.lockstep_timeouts}"
    )
    print(f"sailed       : {s.distance_m:.0f} m, {s.tacks} tacks, {s.jibes} jibes")
    _print_maneuvers(s, sc)
    for mmsi, d in sorted(s.min_dist_m.items()):
        name = next((sh.name for sh in sc.traffic.ships if sh.mmsi == mmsi), "")
        print(f"min distance : {mmsi} {name}: {d:.0f} m" + ("  COLLISION" if mmsi in collisions else ""))
    for f in sc.faults:
        det = s.detected.get(f.target)
        delay = (
            f"detected after {det - f.start:.1f} s" if det is not None and det >= f.start else "NOT detected"
        )
        print(f"fault        : {f.kind} on {f.target} at {f.start:.0f} s: {delay}")
    print(f"bag          : {run_dir / 'bag' if not no_record else '(not recorded)'}")
    print(f"plot         : {plot_path or '(none)'}")
    print(f"logs         : {run_dir / 'logs'}")
    return collisions


def _print_maneuvers(s, sc) -> None:
    """Each tack and gybe the boat made (from the simulator's truth): duration to the new
    course, minimum speed, distance lost against the polar's best VMG; failed ones flagged."""
    from avalon_common.core.polar import load_polar

    from ..core import maneuvers as mv

    if len(s.states) < 2:
        return
    ms = mv.detect(s.track(), load_polar(sc.boat), leg_change_times=s.mark_times)
    if not ms:
        print("manoeuvres   : none")
        return
    sm = mv.summarize(ms)
    print(
        f"manoeuvres   : {sm.tacks} tacks (median {sm.tack_duration_s:.1f} s, {sm.tack_loss_m:.1f} m lost, "
        f"{sm.failed_tacks} failed), {sm.gybes} gybes (median {sm.gybe_duration_s:.1f} s, "
        f"{sm.gybe_loss_m:.1f} m lost, {sm.failed_gybes} failed); duration to the new course, "
        "minimum speed, distance lost against the best VMG:"
    )
    for line in mv.format_table(ms):
        print(f"               {line}")
