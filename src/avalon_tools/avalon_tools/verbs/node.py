"""`avalon node list|info`: like `ros2 node`."""

from __future__ import annotations

import argparse

from ..core.errors import CliError
from ..core.ros_text import format_node_info, node_name


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="node_verb", metavar="VERB", required=True)
    p = sub.add_parser("list", help="list the running nodes")
    p.add_argument("-c", "--count-nodes", action="store_true", help="print only the number of nodes")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")
    p = sub.add_parser("info", help="a node's subscribers, publishers, services and actions")
    p.add_argument("node_name", help="node name, e.g. /sailor")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")


def main(args: argparse.Namespace) -> int:
    from ..nodes.graphio import node_interfaces, node_names
    from ..nodes.rosio import cli_node

    with cli_node("_avalon_node") as (node, ex):
        names = node_names(node, ex, min_s=args.spin_time, max_s=args.spin_time + 3.0)
        if args.node_verb == "list":
            print(len(names) if args.count_nodes else "\n".join(names))
            return 0
        target = node_name(args.node_name)
        if target not in names:
            raise CliError(f"unable to find node '{target}' (running: {', '.join(names) or 'none'})")
        print(format_node_info(target, node_interfaces(node, target)))
    return 0
