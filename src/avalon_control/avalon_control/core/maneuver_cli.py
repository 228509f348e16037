"""`scripts/avalon maneuver spiral|zigzag`: the maneuver tests of thesis ch. 4.2-4.3 as a
command. Verb protocol of avalon_tools.cli: :func:`add_arguments` and :func:`main`.

    avalon maneuver spiral [--controller old|new|both] [--out DIR] [--seed N]
        open-loop spiral of the motor ship (fig. 20) -> spiral.png, then the closed-loop
        reverse spiral of each controller -> reverse_spiral.png; prints the hysteresis-loop
        areas (deg^2/s) and, for both, the ratio new/old.
    avalon maneuver zigzag [--amplitude-deg A] [--half-period-s T] [--swings N] [--seed N]
        desired vs actual yaw rate over a zig-zag heading profile (fig. 27) -> zigzag.png;
        prints the yaw-rate overshoot per swing (%).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from .maneuvers import (
    DEG,
    WorldSetup,
    plot_reverse_spiral,
    plot_spiral,
    plot_zigzag,
    reverse_spiral_test,
    spiral_test,
    zigzag_test,
)

_SQ = (180.0 / math.pi) ** 2  # rad * rad/s -> deg * deg/s


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the sub-commands on ``parser``."""
    sub = parser.add_subparsers(dest="maneuver", metavar="MANEUVER", required=True)
    sp = sub.add_parser("spiral", help="spiral (open loop) and reverse spiral (closed loop)")
    sp.add_argument(
        "--controller",
        choices=("old", "new", "both"),
        default="both",
        help="controller(s) for the reverse spiral (default: both)",
    )
    sp.add_argument("--out", type=Path, default=Path("."), help="directory for the PNGs")
    sp.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    sp.add_argument("--thrust-n", type=float, default=160.0, help="motor ship surge force, N")
    sp.add_argument("--settle-s", type=float, default=25.0, help="open-loop settling time per rudder step, s")
    zz = sub.add_parser("zigzag", help="zig-zag heading profile, desired vs actual yaw rate")
    zz.add_argument("--amplitude-deg", type=float, default=20.0, help="heading amplitude, deg")
    zz.add_argument("--half-period-s", type=float, default=15.0, help="time per swing, s")
    zz.add_argument("--swings", type=int, default=4, help="number of swings")
    zz.add_argument("--wind-mps", type=float, default=6.0, help="true wind speed, m/s")
    zz.add_argument("--out", type=Path, default=Path("."), help="directory for the PNG")
    zz.add_argument("--seed", type=int, default=0, help="sensor-noise seed")


def main(args: argparse.Namespace) -> int:
    """Run the chosen maneuver; returns the exit code."""
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.maneuver == "spiral":
        setup = WorldSetup(thrust_n=args.thrust_n)
        sp = spiral_test(setup, settle_s=args.settle_s, seed=args.seed)
        png = plot_spiral(sp, out / "spiral.png")
        print(
            f"spiral (open loop, motor ship {args.thrust_n:g} N): loop area "
            f"{sp.loop_area * _SQ:.3g} deg²/s -> {png}"
        )
        ctrls = ("new", "old") if args.controller == "both" else (args.controller,)
        results = [reverse_spiral_test(c, setup, seed=args.seed) for c in ctrls]
        png = plot_reverse_spiral(results, out / "reverse_spiral.png")
        for r in results:
            print(f"reverse spiral, {r.controller} controller: loop area {r.loop_area * _SQ:.3g} deg²/s")
        if len(results) == 2 and results[1].loop_area > 0:
            print(f"loop area ratio new/old: {results[0].loop_area / results[1].loop_area:.3f}")
        print(f"-> {png}")
        return 0
    setup = WorldSetup(
        motor_ship=False, true_wind_speed=args.wind_mps, true_wind_dir=270.0 * DEG, start_speed_mps=2.0
    )
    z = zigzag_test(
        setup,
        amplitude=args.amplitude_deg * DEG,
        half_period_s=args.half_period_s,
        swings=args.swings,
        seed=args.seed,
    )
    png = plot_zigzag(z, out / "zigzag.png")
    per = ", ".join(f"{o:.1f}" for o in z.overshoot_pct)
    print(
        f"zig-zag ±{args.amplitude_deg:g} deg: yaw-rate overshoot per swing [{per}] %, "
        f"max {z.max_overshoot_pct:.1f} % -> {png}"
    )
    return 0


def run(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry: ``python -m avalon_control.core.maneuver_cli spiral ...``."""
    parser = argparse.ArgumentParser(prog="avalon maneuver", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main(parser.parse_args(list(sys.argv[1:] if argv is None else argv)))


if __name__ == "__main__":
    raise SystemExit(run())
