"""`scripts/avalon`: the ros2-like CLI for machines without the ros2 tools.

Each verb lives in its own module and registers a sub-parser; modules are imported only
when their verb runs, so `avalon --help` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from avalon_tools.core.errors import CliError

# verb -> (module, one-line help). The module has `add_arguments(parser)` and `main(args) -> int`.
VERBS: dict[str, tuple[str, str]] = {
    "run": ("avalon_tools.verbs.run", "run one node executable, like `ros2 run`"),
    "launch": ("avalon_tools.verbs.launch", "start a launch profile: one process per node, restarts"),
    "topic": ("avalon_tools.verbs.topic", "list, info, echo, hz, pub topics, like `ros2 topic`"),
    "node": ("avalon_tools.verbs.node", "list nodes and show their interfaces, like `ros2 node`"),
    "param": (
        "avalon_tools.verbs.param",
        "list, get, set, describe, dump, load parameters, like `ros2 param`",
    ),
    "service": (
        "avalon_tools.verbs.service",
        "list services, show their type, call one, like `ros2 service`",
    ),
    "interface": ("avalon_tools.verbs.interface", "list and show message and service types"),
    "bag": ("avalon_tools.verbs.bag", "record, play, info, repair rosbag2 bags"),
    "mission": ("avalon_tools.verbs.mission", "send a mission file to the skipper"),
    "sim": ("avalon_tools.verbs.sim", "sail the default mission in the simulator and report"),
    "plot": ("avalon_tools.verbs.plot", "plot a recorded bag, or the boat's polar"),
    "polar": ("avalon_tools.verbs.polar", "a measured polar from a real log (NMEA or bag), motoring refused"),
    "sysid": ("avalon_tools.verbs.sysid", "fit the boat model to a recorded run (boat_params YAML + report)"),
    "dashboard": ("avalon_tools.verbs.dashboard", "serve the live web dashboard"),
    "foxglove": ("avalon_tools.verbs.foxglove", "serve the live graph to Foxglove (WebSocket, port 8765)"),
    "maneuver": ("avalon_tools.verbs.maneuver", "spiral and zig-zag maneuver tests"),
    "evaluate": ("avalon_tools.verbs.evaluate", "run the seeded evaluation suites"),
    "bench": ("avalon_tools.verbs.bench", "run the registered benchmarks"),
    "route": ("avalon_tools.verbs.route", "weather-route a passage over GRIB forecasts, with a chart"),
}

# Verbs that hand everything after them over untouched: `run` to the node after PKG EXE (like
# ros2 run), `bench` to `python -m bench`. Their module has `run_passthrough(argv) -> int`.
PASSTHROUGH = ("run", "bench")


def available_verbs() -> dict[str, tuple[str, str]]:
    """Verbs whose module exists in this checkout."""
    out = {}
    for verb, (mod, helptext) in VERBS.items():
        if importlib.util.find_spec(mod) is not None:
            out[verb] = (mod, helptext)
    return out


def build_parser(verb: str | None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="avalon", description="Avalon sailboat stack tools.")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    for name, (mod, helptext) in available_verbs().items():
        p = sub.add_parser(name, help=helptext, description=helptext)
        if name == verb:  # only import the module of the verb being run
            importlib.import_module(mod).add_arguments(p)
            p.set_defaults(_module=mod)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    verb = next((a for a in argv if not a.startswith("-")), None)
    if verb in PASSTHROUGH:
        try:
            return int(importlib.import_module(VERBS[verb][0]).run_passthrough(argv[argv.index(verb) + 1 :]))
        except CliError as exc:
            print(f"avalon {verb}: error: {exc}", file=sys.stderr)
            return 2
    parser = build_parser(verb)
    args = parser.parse_args(argv)
    if not getattr(args, "_module", None):
        parser.print_help()
        return 0 if verb is None else 2
    try:
        return int(importlib.import_module(args._module).main(args) or 0)
    except CliError as exc:
        print(f"avalon {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
