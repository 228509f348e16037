"""`avalon evaluate [--quick]`: the seeded suites (missions, encounters, faults) in one table."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="shorter runs and fewer encounters (for CI)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the rows as JSON")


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


def main(args: argparse.Namespace) -> int:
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
