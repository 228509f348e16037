"""`avalon bag record|play|info|repair`: rosbag2 bags without the ros2 CLI (like `ros2 bag`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.bagio import BagError, format_info, read_info, repair_bag, unfinished_files
from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..nodes.player import add_play_arguments
    from ..nodes.recorder import add_record_arguments

    sub = parser.add_subparsers(dest="bag_verb", metavar="VERB", required=True)
    add_record_arguments(
        sub.add_parser(
            "record",
            help="record topics into a bag",
            description="record topics into a bag (MCAP by default)",
        )
    )
    add_play_arguments(
        sub.add_parser(
            "play",
            help="play a bag with its recorded timing",
            description="play a bag with its recorded timing",
        )
    )
    p = sub.add_parser(
        "info",
        help="print a bag's summary, like ros2 bag info",
        description="print a bag's summary, like ros2 bag info",
    )
    p.add_argument("bag", type=Path, help="bag directory")
    p = sub.add_parser(
        "repair",
        help="rebuild the index and metadata a killed recorder left",
        description="rebuild unfinished MCAP files and metadata.yaml after a crash",
    )
    p.add_argument("bag", type=Path, help="bag directory")


def main(args: argparse.Namespace) -> int:
    if args.bag_verb == "record":
        from ..nodes.recorder import options_from_args, run_recorder

        return run_recorder(options_from_args(args))
    if args.bag_verb == "play":
        from ..nodes.player import options_from_args as play_options
        from ..nodes.player import run_player

        return run_player(play_options(args))
    if args.bag_verb == "info":
        try:
            info = read_info(args.bag)
            broken = unfinished_files(info.path)
        except BagError as exc:
            raise CliError(str(exc)) from None
        print(format_info(info))
        if broken:
            print(
                f"warning: {broken[0].name} is unfinished (recorder killed?); "
                f"run `avalon bag repair {info.path}`"
            )
        return 0
    if args.bag_verb == "repair":
        try:
            report = repair_bag(args.bag)
        except BagError as exc:
            raise CliError(str(exc)) from None
        what = ", ".join(report.rewritten) if report.rewritten else "no storage file needed it"
        print(f"Repaired '{args.bag}': rebuilt {what}; metadata.yaml rewritten; {report.messages} messages")
        return 0
    raise CliError(f"unknown bag verb '{args.bag_verb}'")
