"""`avalon maneuver spiral|zigzag`: thesis 4.2-4.3 maneuver tests (implemented in avalon_control);
`avalon maneuver excite`: the excitation run for system identification (`avalon sysid`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from avalon_control.core.maneuver_cli import add_arguments as _control_arguments
from avalon_control.core.maneuver_cli import main as _control_main

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    _control_arguments(parser)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    ex = sub.add_parser(
        "excite",
        help="excitation run for `avalon sysid`: the schedule; -o sails it in the simulator into a bag",
    )
    ex.add_argument("-o", "--output", type=Path, help="record the simulated run into this bag directory")
    ex.add_argument("--params", type=Path, help="boat_params YAML of the simulated boat (default: packaged)")
    ex.add_argument("--wind-kn", type=float, default=10.0, help="true wind speed, kn (default 10)")
    ex.add_argument("--gusts-kn", type=float, default=1.0, help="gust speed std, kn (default 1)")
    ex.add_argument("--waves-m", type=float, default=0.0, help="regular wave height, m (default 0)")
    ex.add_argument("--wave-period", type=float, default=3.5, help="wave period, s (default 3.5)")
    ex.add_argument("--seed", type=int, default=1)


def _schedule() -> str:
    from ..core.simruns import ExcitationPlan

    p = ExcitationPlan()
    lines = [
        f"Excitation run: {p.duration_s() / 60:.0f} min ({p.duration_s():.0f} s). On each point of sail "
        f"({', '.join(f'{a:g}' for a in p.twa_deg)} deg true wind angle), both tacks, with the sail at "
        f"{', '.join(f'{f:.0%}' for f in p.sail_fractions)} of its best trim (two speeds), "
        f"{p.leg_s():.0f} s each:",
        f"  {p.settle_s:g} s straight; rudder steps +{p.step_deg:g} deg, back to holding, "
        f"-{p.step_deg:g} deg, "
        f"holding ({p.step_s:g} s each);",
        f"  zig-zag {p.zigzag_rudder_deg:g} deg rudder / {p.zigzag_deg:g} deg heading for {p.zigzag_s:g} s;",
        "  the next leg's sail setting is the sail step.",
        "Record imu/data, gps/vel, wind/apparent, actuators/state (and control/actuators), then "
        "`avalon sysid BAG -o boat.yaml --report DIR`.",
    ]
    return "\n".join(lines)


def _excite(args: argparse.Namespace) -> int:
    print(_schedule())
    if args.output is None:
        return 0
    if args.output.exists():
        raise CliError(f"output '{args.output}' exists already, not overwriting")
    from avalon_common.core.model import ModelParamsError, load_params
    from avalon_common.core.polar import load_polar

    from ..core.simruns import KNOT, excitation_run
    from ..simbag import write_sim_bag

    try:
        params = load_params(args.params)
    except ModelParamsError as exc:
        raise CliError(str(exc)) from None
    records = excitation_run(
        params,
        load_polar(params),
        args.wind_kn * KNOT,
        gust_std=args.gusts_kn * KNOT,
        wave_height_m=args.waves_m,
        wave_period_s=args.wave_period,
        seed=args.seed,
    )
    n = write_sim_bag(args.output, records)
    print(f"simulated run recorded: {n} messages -> {args.output}")
    return 0


def main(args: argparse.Namespace) -> int:
    if args.maneuver == "excite":
        return _excite(args)
    return _control_main(args)
