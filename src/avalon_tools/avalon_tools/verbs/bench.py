"""`avalon bench [NAME...] [--json FILE] [--list]`: run the registered benchmarks (bench/*_bench.py)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
from pathlib import Path

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "names", nargs="*", help="benchmark names or prefixes (default: all), e.g. sim. control."
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="FILE",
        help='write [{"name", "value", "unit", "goal"}] to FILE',
    )
    parser.add_argument("--list", action="store_true", help="list benchmarks with their goals, run nothing")


def _registry():
    root = Path(os.environ.get("AVALON_ROOT", Path(__file__).resolve().parents[4]))
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from bench.registry import discover

    return discover()


def main(args: argparse.Namespace) -> int:
    reg = _registry()
    chosen = [b for name, b in reg.items() if not args.names or any(name.startswith(n) for n in args.names)]
    if not chosen:
        raise CliError(f"no benchmark matches {' '.join(args.names)} (have: {', '.join(reg)})")
    if args.list:
        for b in chosen:
            print(f"{b.name:40s} {b.unit:10s} goal {b.goal or '-'}")
        return 0
    results = []
    print(f"{'benchmark':40s} {'value':>12s} {'unit':10s} goal")
    for b in chosen:
        t0 = time.monotonic()
        try:
            value = float(b.fn())
        except Exception:  # a broken benchmark must not hide the others
            traceback.print_exc()
            value = math.nan
        results.append({"name": b.name, "value": value, "unit": b.unit, "goal": b.goal})
        print(
            f"{b.name:40s} {value:12.4g} {b.unit:10s} {b.goal or '-'}   ({time.monotonic() - t0:.1f} s)",
            flush=True,
        )
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0 if all(math.isfinite(r["value"]) for r in results) else 1
