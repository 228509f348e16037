"""`avalon plot BAG [-o FILE]` (course figure) and `avalon plot --polar [-o FILE]` (polar diagram)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, nargs="?", default=None, help="bag directory of a recorded course")
    parser.add_argument("--polar", action="store_true", help="plot the boat's polar diagram instead")
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        help="image file, .png/.svg/.pdf (default <bag name>.png or polar.png)",
    )
    parser.add_argument("--params", type=Path, default=None, help="boat parameter YAML (default: packaged)")


def _polar(params: Path | None, required: bool):  # type: ignore[no-untyped-def]
    from avalon_common.core.model import ModelParamsError, load_params
    from avalon_common.core.polar import PolarError, load_polar

    try:
        return load_polar(load_params(params))
    except (ModelParamsError, PolarError, OSError) as exc:
        if required:
            raise CliError(str(exc)) from None
        return None


def main(args: argparse.Namespace) -> int:
    from ..core.bagio import BagError
    from ..core.plotting import PlotError, plot_course, plot_polar

    if args.polar == (args.bag is not None):
        raise CliError("give either a BAG or --polar")
    try:
        if args.polar:
            out = args.output or Path("polar.png")
            plot_polar(_polar(args.params, True), out)
            print(f"wrote {out}")
            return 0
        from ..core.bagdata import read_course

        out = args.output or Path(f"{args.bag.resolve().name}.png")
        from ..core.plotting import check_output

        check_output(out)
        data = read_course(args.bag)
        report = plot_course(data, out, _polar(args.params, False))
    except (BagError, PlotError) as exc:
        raise CliError(str(exc)) from None
    empty = [k for k, v in report.panels.items() if not v]
    print(f"wrote {out}" + (f" (no data for: {', '.join(empty)})" if empty else ""))
    return 0
