"""`avalon sysid BAG [--params START.yaml] [--free NAME...] -o boat.yaml [--report DIR]`.

Fits the boat model's uncertain coefficients to a recorded run (see
avalon_tools.core.sysid for the method) and writes a ``boat_params`` YAML file.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..core.sysid import DEFAULT_FREE, FITTABLE

    parser.add_argument(
        "bag", type=Path, help="rosbag2 bag with imu/data, gps/vel, wind/apparent, actuators/state"
    )
    parser.add_argument("--params", type=Path, help="start boat_params YAML (default: the packaged one)")
    parser.add_argument(
        "--free",
        nargs="+",
        metavar="NAME",
        default=list(DEFAULT_FREE),
        help=f"parameters to fit (default: {' '.join(DEFAULT_FREE)}; any of: {' '.join(FITTABLE)})",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="fitted boat_params YAML")
    parser.add_argument("--report", type=Path, metavar="DIR", help="write plots and report.md here")
    parser.add_argument("--segment", type=float, default=8.0, help="segment length, s (default 8)")
    parser.add_argument(
        "--no-waves", action="store_true", help="fit without waves (default: estimated from the IMU pitch)"
    )


def main(args: argparse.Namespace) -> int:
    import yaml

    from avalon_common.core.model import ModelParamsError, load_params

    from ..core.bagio import BagError
    from ..core.boatlog import read_boat_log
    from ..core.sysid import SysidError, check_free, fit, prepare

    if args.output.exists():
        raise CliError(f"output '{args.output}' exists already, not overwriting")
    try:
        check_free(args.free)  # before the bag is read
        start = load_params(args.params)
        grid = prepare(read_boat_log(args.bag), waves=not args.no_waves)
        res = fit(grid, start, args.free, segment_s=args.segment)
    except (BagError, SysidError, ModelParamsError) as exc:
        raise CliError(str(exc)) from None
    print(res.waves_text())
    print(res.table())
    bad = [n for n, ok in zip(res.names, res.identifiable, strict=False) if not ok]
    if bad:
        print(f"not identifiable from this log (kept as fitted, no better than the start): {', '.join(bad)}")
    b, a = res.before, res.after
    print(
        f"held-out yaw-rate RMS {math.degrees(b.yaw_rate_rms):.2f} -> "
        f"{math.degrees(a.yaw_rate_rms):.2f} deg/s, "
        f"speed RMS {b.speed_rms:.3f} -> {a.speed_rms:.3f} m/s ({len(res.held_out)} segments)"
    )
    header = (
        f"# boat_params fitted by `avalon sysid` to {args.bag.name}: {', '.join(res.names)}.\n"
        "# Flat mapping of BoatParams fields (SI units, radians).\n"
    )
    args.output.write_text(header + yaml.safe_dump(res.params.to_dict(), sort_keys=False))
    print(f"parameters -> {args.output}")
    if args.report:
        from ..core.sysid_report import write_report

        for p in write_report(res, grid, 0.1, args.report, f"{args.bag.name}: held-out prediction"):
            print(f"report -> {p}")
    return 0
