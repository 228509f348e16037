"""``python -m bench [NAME...] [--json FILE] [--list]``: run the registered benchmarks (``bench/*_bench.py``).

Run from the workspace; ``scripts/avalon bench`` runs this with the same arguments.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path

from bench.registry import Benchmark, discover

PROG = "python -m bench"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description="run the registered benchmarks")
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
    return parser


def run(chosen: Sequence[Benchmark], json_path: Path | None) -> int:
    """Run ``chosen`` one after the other, print a row each; 1 if any value is not finite."""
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
    if json_path is not None:
        json_path.write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {json_path}")
    return 0 if all(math.isfinite(r["value"]) for r in results) else 1


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    reg = discover()
    chosen = [b for name, b in reg.items() if not args.names or any(name.startswith(n) for n in args.names)]
    if not chosen:
        print(
            f"{PROG}: error: no benchmark matches {' '.join(args.names)} (have: {', '.join(reg)})",
            file=sys.stderr,
        )
        return 2
    if args.list:
        for b in chosen:
            print(f"{b.name:40s} {b.unit:10s} goal {b.goal or '-'}")
        return 0
    try:
        return run(chosen, args.json)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
