"""`avalon param list|get|set|describe|dump|load`: like `ros2 param`, through the parameter services."""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from ..core.errors import CliError
from ..core.ros_text import (
    coerce_to_type,
    dump_yaml,
    format_describe,
    format_get,
    format_list,
    node_name,
    parameters_for_node,
    parse_value,
)


def _add_node(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument("node_name", nargs=None if required else "?", help="node name, e.g. /sailor")
    p.add_argument(
        "--timeout", type=float, default=5.0, metavar="S", help="wait S s for the node (default 5)"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="param_verb", metavar="VERB", required=True)
    p = sub.add_parser("list", help="list a node's parameters (all nodes' without a name)")
    _add_node(p, required=False)
    p.add_argument("--filter", default=None, metavar="REGEX", help="only names matching REGEX")
    p.add_argument("--param-type", action="store_true", help="also print each parameter's type")
    p.add_argument(
        "--spin-time",
        type=float,
        default=1.0,
        metavar="S",
        help="discovery time without a name (default 1 s)",
    )
    p = sub.add_parser("get", help="print a parameter's value")
    _add_node(p)
    p.add_argument("parameter_name")
    p.add_argument("--hide-type", action="store_true", help="print the value only")
    p = sub.add_parser("set", help="set a parameter (value as YAML)")
    _add_node(p)
    p.add_argument("parameter_name")
    p.add_argument("value")
    p = sub.add_parser("describe", help="print parameters' descriptors")
    _add_node(p)
    p.add_argument("parameter_names", nargs="+")
    p = sub.add_parser("dump", help="print a node's parameters as a params file")
    _add_node(p)
    p = sub.add_parser("load", help="set parameters from a params file")
    _add_node(p)
    p.add_argument("parameter_file")


def main(args: argparse.Namespace) -> int:
    from ..nodes.rosio import cli_node

    with cli_node("_avalon_param") as (node, ex):
        verb = {"list": _list, "get": _get, "set": _set, "describe": _describe, "dump": _dump, "load": _load}
        return verb[args.param_verb](node, ex, args)


def _client(node, ex, args):
    from ..nodes.graphio import ParameterClient

    return ParameterClient(node, ex, node_name(args.node_name), args.timeout)


def _list(node, ex, args) -> int:
    import re

    from ..nodes.graphio import ParameterClient, node_names

    targets = (
        [node_name(args.node_name)]
        if args.node_name
        else node_names(node, ex, min_s=args.spin_time, max_s=args.spin_time + 3.0)
    )
    pattern = re.compile(args.filter) if args.filter else None
    names_by_node: dict[str, list[str]] = {}
    for target in targets:
        try:
            client = ParameterClient(node, ex, target, args.timeout)
        except CliError:
            if args.node_name:
                raise
            continue  # a node without parameter services
        names = [n for n in client.list_names() if pattern is None or pattern.search(n)]
        if args.param_type and names:
            from ..core.ros_text import PARAMETER_TYPE_NAMES

            types = [t for t, _ in client.get(names)]
            names = [f"{n} (type: {PARAMETER_TYPE_NAMES[t]})" for n, t in zip(names, types, strict=True)]
        names_by_node[target] = names
    out = format_list(names_by_node, show_header=not args.node_name)
    if out:
        print(out)
    return 0


def _get(node, ex, args) -> int:
    client = _client(node, ex, args)
    (type_id, value) = client.get([args.parameter_name])[0]
    print(format_get(type_id, value, args.hide_type))
    return 0 if type_id else 1


def _set(node, ex, args) -> int:
    client = _client(node, ex, args)
    value = parse_value(args.value)
    described = client.describe([args.parameter_name])
    if described and described[0].type_id:
        value = coerce_to_type(value, described[0].type_id)
    (_, ok, reason) = client.set({args.parameter_name: value})[0]
    print("Set parameter successful" if ok else f"Setting parameter failed: {reason}")
    return 0 if ok else 1


def _describe(node, ex, args) -> int:
    client = _client(node, ex, args)
    known = set(client.list_names())
    missing = [n for n in args.parameter_names if n not in known]
    if missing:
        raise CliError(f"{node_name(args.node_name)} has no parameter {', '.join(missing)}")
    print("\n".join(format_describe(d) for d in client.describe(args.parameter_names)))
    return 0


def _dump(node, ex, args) -> int:
    client = _client(node, ex, args)
    names = client.list_names()
    values = {n: v for n, (_, v) in zip(names, client.get(names), strict=True)}
    print(dump_yaml({node_name(args.node_name): values}), end="")
    return 0


def _load(node, ex, args) -> int:
    path = Path(args.parameter_file)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise CliError(f"{path}: bad YAML: {str(exc).splitlines()[0]}") from None
    target = node_name(args.node_name)
    wanted = parameters_for_node(doc, target, str(path))
    client = _client(node, ex, args)
    types = {d.name: d.type_id for d in client.describe(list(wanted))}
    values = {n: coerce_to_type(v, types.get(n, 0)) for n, v in wanted.items()}
    failed = 0
    for name, ok, reason in client.set(values):
        print(f"Set parameter {name} successful" if ok else f"Set parameter {name} failed: {reason}")
        failed += not ok
    return 1 if failed else 0
