"""`avalon evaluate [--quick]`: the seeded suites (missions, encounters, faults) in one table.

`avalon evaluate --passage NAME [--direct]` sails a passage (src/avalon_tools/passages/NAME.yaml:
``coastal``, ``offshore``) in the batch stack with the weather router (``--direct``: without it,
the destination as a single mark) and prints the passage time, the router's ETA error, the
distance and the land checks.

`avalon evaluate --campaign FILE|NAME [--workers N | --scheduler tcp://host:8786] [--out DIR]`
runs a campaign (avalon_tools.core.campaign) on Dask distributed: a progress line, the
results table (DIR/results.parquet, one row per run; a rerun skips the runs already there),
the summary printed and written with its plots (DIR/summary.md, DIR/summary.png). NAME is
a campaign shipped in src/avalon_tools/campaigns/ (``quick``, ``robustness``, ``suites``: the
seeded suites above as campaign families, the 4-mark course and the kinematic encounter Monte
Carlo included).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="shorter runs and fewer encounters (for CI)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the rows as JSON")
    parser.add_argument(
        "--campaign", default=None, metavar="FILE", help="run a campaign YAML (or a shipped name) instead"
    )
    parser.add_argument(
        "--passage", default=None, metavar="NAME", help="sail a passage with the weather router instead"
    )
    parser.add_argument(
        "--direct", action="store_true", help="passage: sail it without the router (a single far mark)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="campaign: local worker processes (default: cores)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="campaign: an existing Dask scheduler, tcp://host:8786",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="campaign: results folder (default runs/campaign-NAME)",
    )


def suites(quick: bool) -> list[tuple[str, str, callable]]:
    """(suite, metric, function returning a dict) in the order they print."""
    from ..core import evaluation as ev

    leg = 800.0 if quick else 2000.0
    return [
        ("mission", "upwind leg (polar navigator)", lambda: ev.upwind_leg(length_m=leg)),
        ("mission", "upwind leg (45 deg baseline)", lambda: ev.upwind_leg(length_m=leg, baseline=True)),
        ("mission", "4-mark course vs polar estimate", ev.course_time),
        ("encounters", "avoidance Monte Carlo", lambda: ev.encounter_suite(n=100 if quick else 500)),
        ("faults", "GPS zero output", lambda: {"delay_s": ev.fault_delay("zero", "gps")}),
        ("faults", "GPS random walk", lambda: {"delay_s": ev.fault_delay("random_walk", "gps")}),
        ("faults", "GPS freeze", lambda: {"delay_s": ev.fault_delay("freeze", "gps")}),
        ("faults", "IMU freeze", lambda: {"delay_s": ev.fault_delay("freeze", "imu")}),
        ("faults", "blocked rudder +10 deg, course", ev.blocked_rudder_course),
        (
            "faults",
            "nominal run, false alarms",
            lambda: ev.nominal_false_alarms(duration_s=900.0 if quick else 3600.0),
        ),
    ]


def _fmt(v: float) -> str:
    return "nan" if not math.isfinite(v) else (f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}")


def campaign_path(name: str) -> Path:
    """A campaign file: a path, or the name of one shipped in src/avalon_tools/campaigns/."""
    p = Path(name)
    if p.exists() or name.endswith((".yaml", ".yml")):
        return p
    return Path(__file__).resolve().parents[2] / "campaigns" / f"{name}.yaml"


def run_campaign_verb(args: argparse.Namespace) -> int:
    import os

    from ..campaign_runner import run_campaign, write_summary
    from ..core.campaign import load_campaign
    from ..core.errors import CliError

    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise CliError(f"--scheduler must be an address like tcp://host:8786, got {args.scheduler!r}")
    path = campaign_path(args.campaign)
    camp = load_campaign(path)
    out = args.out or Path(os.environ.get("AVALON_ROOT", ".")) / "runs" / f"campaign-{camp.name}"
    where = args.scheduler or f"LocalCluster, {args.workers or os.cpu_count()} worker processes"
    print(f"avalon evaluate: campaign '{camp.name}' ({path}) on {where}; results in {out}", flush=True)
    try:
        rep = run_campaign(camp, out, workers=args.workers, scheduler=args.scheduler)
    except OSError as exc:
        raise CliError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
    except KeyboardInterrupt:
        print(f"\ninterrupted: the finished runs are in {out}; the same command resumes", flush=True)
        return 130
    print(
        f"{rep.total} runs: {rep.skipped} already done, {rep.ran} run now ({rep.failed} raised) "
        f"in {rep.wall_s:.0f} s; table {rep.results}"
    )
    for line in rep.lost:
        print(f"lost with its workers (not recorded, run again to retry): {line}")
    print(write_summary(rep.rows, out))
    print(f"summary: {out / 'summary.md'}, plots: {out / 'summary.png'}")
    return 0


def run_passage_verb(args: argparse.Namespace) -> int:
    from ..core.passage import describe, load_passage, sail_passage

    p = load_passage(args.passage)
    mode = "direct" if args.direct else "routed"
    print(f"avalon evaluate: passage '{p.name}' ({mode}): {p.description}", flush=True)
    res = sail_passage(p, mode)
    print("\n".join(describe(res)))
    if args.json:
        row = {
            "passage": p.name,
            "mode": mode,
            "completed": res.completed,
            "sailed_s": res.sailed_s,
            "eta_departure_s": res.eta_departure_s,
            "land_violations": res.land_violations,
            "distance_sailed_m": res.distance_sailed_m,
        }
        args.json.write_text(json.dumps(row, indent=2) + "\n")
    return 0 if res.completed and res.land_violations == 0 else 1


def main(args: argparse.Namespace) -> int:
    if args.passage:
        return run_passage_verb(args)
    if args.campaign:
        return run_campaign_verb(args)
    rows = []
    print(f"{'suite':11s} {'case':34s} result")
    for suite, case, fn in suites(args.quick):
        t0 = time.monotonic()
        res = fn()
        rows.append({"suite": suite, "case": case, **res})
        shown = ", ".join(f"{k}={_fmt(float(v))}" for k, v in res.items())
        print(f"{suite:11s} {case:34s} {shown}  [{time.monotonic() - t0:.0f} s]", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0
