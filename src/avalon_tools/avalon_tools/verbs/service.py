"""`avalon service list|type|call`: like `ros2 service`."""

from __future__ import annotations

import argparse

from ..core.echo import MessageFieldError, parse_yaml_values
from ..core.errors import CliError
from ..core.ros_text import format_names_and_types


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="service_verb", metavar="VERB", required=True)
    p = sub.add_parser("list", help="list the services in the graph")
    p.add_argument("-t", "--show-types", action="store_true", help="also print each service's type")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")
    p = sub.add_parser("type", help="print a service's type")
    p.add_argument("service_name")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")
    p = sub.add_parser("call", help="call a service once with a request given as YAML")
    p.add_argument("service_name", help="e.g. sim/inject_fault")
    p.add_argument("service_type", help="e.g. avalon_msgs/srv/InjectFault")
    p.add_argument("values", nargs="?", default="{}", help="YAML mapping of request fields")
    p.add_argument(
        "--timeout", type=float, default=5.0, metavar="S", help="wait S s for the service (default 5)"
    )


def main(args: argparse.Namespace) -> int:
    from ..nodes.rosio import absolute, cli_node, discover

    with cli_node("_avalon_service") as (node, ex):
        if args.service_verb == "call":
            return _call(node, ex, args)
        discover(node, ex, settle_s=0.5, min_s=args.spin_time, max_s=args.spin_time + 5.0)
        services = [(n, t) for n, t in node.get_service_names_and_types() if "/_avalon" not in n]
        if args.service_verb == "list":
            print(format_names_and_types(services, args.show_types))
            return 0
        wanted = absolute(args.service_name)
        types = dict(services).get(wanted)
        if not types:
            raise CliError(f"service '{wanted}' not found")
        print("\n".join(types))
    return 0


def _call(node, ex, args) -> int:
    from ..nodes.graphio import call_service, service_class
    from ..nodes.rosio import absolute

    srv = service_class(args.service_type)
    try:
        values = parse_yaml_values(args.values)
    except MessageFieldError as exc:
        raise CliError(str(exc)) from None
    request, response = call_service(node, ex, absolute(args.service_name), srv, values, args.timeout)
    print(f"requester: making request: {request!r}\n")
    print("response:")
    print(repr(response))
    return 0
