"""`avalon interface list|show`: like `ros2 interface`, from the installed definitions."""

from __future__ import annotations

import argparse

from ..core.errors import CliError
from ..core.interfaces import expand_definition, installed_interfaces, split_type


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="interface_verb", metavar="VERB", required=True)
    p = sub.add_parser("list", help="list the installed message, service and action types")
    p.add_argument("-m", "--only-msgs", action="store_true", help="messages only")
    p.add_argument("-s", "--only-srvs", action="store_true", help="services only")
    p.add_argument("-a", "--only-actions", action="store_true", help="actions only")
    p = sub.add_parser("show", help="print a type's definition, nested types expanded")
    p.add_argument("type", help="e.g. avalon_msgs/msg/Wind")
    p.add_argument("--no-comments", action="store_true", help="leave the comments out")


def main(args: argparse.Namespace) -> int:
    from ament_index_python.packages import get_package_share_directory, get_packages_with_prefixes

    shares = {pkg: get_package_share_directory(pkg) for pkg in get_packages_with_prefixes()}
    if args.interface_verb == "list":
        found = installed_interfaces(shares)
        only = [
            k
            for k, flag in (("msg", args.only_msgs), ("srv", args.only_srvs), ("action", args.only_actions))
            if flag
        ]
        for kind, title in (("msg", "Messages"), ("srv", "Services"), ("action", "Actions")):
            if only and kind not in only:
                continue
            print(f"{title}:")
            for name in found[kind]:
                print(f"    {name}")
        return 0
    pkg, kind, _ = split_type(args.type)
    if pkg not in shares:
        raise CliError(f"unknown package '{pkg}' (is it built and sourced?)")
    print(expand_definition(args.type, shares, comments=not args.no_comments), end="")
    return 0
