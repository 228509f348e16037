"""`avalon polar --from-log LOG_OR_BAG -o polar.csv [--plot polar.png]`: a measured polar.

A bag directory is read with rosbags (imu/data, gps/vel, wind/apparent); anything else is
read as an NMEA 0183 log. The tool prints where the true wind came from, the share of the
steady time it judged sailing, motoring and stopped and the rules that fired, and builds
the polar from sailing segments only. Exit status 1 (and no CSV) when no sailing data is
left: the log is refused.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--from-log",
        type=Path,
        required=True,
        metavar="LOG_OR_BAG",
        help="NMEA 0183 log file or rosbag2 bag directory",
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="polar CSV (qtVlm layout)")
    parser.add_argument("--plot", type=Path, help="also draw the polar over the model's (.png/.svg/.pdf)")
    parser.add_argument("--params", type=Path, help="boat_params YAML of the model polar (default: packaged)")
    parser.add_argument(
        "--true-wind",
        choices=("auto", "mwv", "computed"),
        default="auto",
        help="NMEA: MWV T, computed from MWV R + VHW, or MWV T when present (default)",
    )
    parser.add_argument("--twa-step", type=float, default=10.0, help="TWA bin width, deg (default 10)")
    parser.add_argument("--tws-step", type=float, default=2.0, help="TWS bin width, kn (default 2)")
    parser.add_argument("--min-samples", type=int, default=10, help="readings a cell needs (default 10)")
    parser.add_argument("--segments", type=Path, help="write every steady segment and its verdict as CSV")


def _samples(path: Path, true_wind: str):  # type: ignore[no-untyped-def]
    from ..core.polar_log import samples_from_nmea, samples_from_series

    if path.is_dir():
        from ..core.bagio import BagError
        from ..core.boatlog import read_boat_log

        try:
            lg = read_boat_log(path)
        except BagError as exc:
            raise CliError(str(exc)) from None
        if lg.wind is None or lg.imu is None or lg.vel is None:
            raise CliError(f"bag '{path}' lacks wind/apparent, imu/data or gps/vel")
        return samples_from_series(
            lg.wind.t,
            lg.wind["angle"],
            lg.wind["speed"],
            lg.imu.t,
            lg.imu["heading"],
            lg.vel.t,
            lg.vel["vel_north"],
            lg.vel["vel_east"],
        )
    return samples_from_nmea(path, true_wind)


def _model(params: Path | None):  # type: ignore[no-untyped-def]
    from avalon_common.core.model import ModelParamsError, load_params
    from avalon_common.core.polar import PolarError, load_polar

    try:
        return load_polar(load_params(params))
    except (ModelParamsError, PolarError) as exc:
        raise CliError(str(exc)) from None


def _segments_csv(verdict, path: Path) -> None:  # type: ignore[no-untyped-def]
    from ..core.polar_log import KNOT

    lines = ["t0_s;t1_s;speed_kn;tws_kn;twa_deg;verdict;reason"]
    for g in verdict.segments:
        lines.append(
            f"{g.t0:.1f};{g.t1:.1f};{g.speed / KNOT:.2f};{g.tws / KNOT:.2f};{np.degrees(g.twa):.1f};"
            f"{g.verdict};{g.reason}"
        )
    path.write_text("\n".join(lines) + "\n")


def main(args: argparse.Namespace) -> int:
    from ..core.plotting import PlotError
    from ..core.polar_log import PolarLogError, bin_polar, judge, model_error_kn, polar_csv, sample_mask

    if not args.from_log.exists():
        raise CliError(f"no such log or bag '{args.from_log}'")
    try:
        samples = _samples(args.from_log, args.true_wind)
        verdict = judge(samples)
        mask = sample_mask(len(samples), verdict.segments, "sailing")
        model = _model(args.params)
        model_speed = np.array([model.speed(a, w) for a, w in zip(samples.twa, samples.tws, strict=False)])
        polar = bin_polar(samples, mask, args.twa_step, args.tws_step, args.min_samples, model_speed)
    except PolarLogError as exc:
        raise CliError(str(exc)) from None
    print(verdict.summary())
    if args.segments:
        _segments_csv(verdict, args.segments)
    filled = int(polar.filled.sum())
    if filled == 0:
        print(
            f"avalon polar: refused: no sailing data left for a polar ({int(mask.sum())} sailing readings, "
            f"a cell needs {args.min_samples})",
            file=sys.stderr,
        )
        return 1
    args.output.write_text(polar_csv(polar))
    err = model_error_kn(polar)
    print(
        f"Polar from {int(mask.sum())} sailing readings: {filled} cells filled -> {args.output}; "
        f"median |measured - model| {err:.2f} kn."
    )
    if args.plot:
        from ..core.polar_plot import plot_measured_polar

        try:
            plot_measured_polar(polar, model, args.plot, f"{args.from_log.name}: measured over model")
        except PlotError as exc:
            raise CliError(str(exc)) from None
        print(f"plot -> {args.plot}")
    return 0
