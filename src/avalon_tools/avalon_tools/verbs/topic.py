"""`avalon topic list|echo|hz|pub`: like `ros2 topic`, for every message type (generic printer)."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ..core.echo import (
    MessageFieldError,
    csv_header,
    get_field,
    is_message,
    message_to_csv,
    message_to_yaml,
    parse_yaml_values,
    set_message_fields,
    to_yaml,
)
from ..core.errors import CliError
from ..core.rates import RateMeter

QOS_RELIABILITY = ("reliable", "best_effort")
QOS_DURABILITY = ("volatile", "transient_local")


def _add_qos(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--qos-reliability",
        choices=QOS_RELIABILITY,
        default=None,
        help="override the reliability matched to the publishers",
    )
    p.add_argument(
        "--qos-durability",
        choices=QOS_DURABILITY,
        default=None,
        help="override the durability matched to the publishers",
    )
    p.add_argument("--qos-depth", type=int, default=10, help="queue depth (default 10)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="topic_verb", metavar="VERB", required=True)
    p = sub.add_parser("list", help="list topics", description="list the topics in the graph")
    p.add_argument("-t", "--show-types", action="store_true", help="also print each topic's type")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")

    p = sub.add_parser(
        "echo", help="print messages as YAML", description="print the messages of a topic as YAML"
    )
    p.add_argument("topic", help="topic name, e.g. nav/heading_cmd")
    p.add_argument("type", nargs="?", default=None, help="message type (default: from the graph)")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--count", type=int, default=0, metavar="N", help="exit after N messages")
    p.add_argument("--field", default=None, metavar="A.B", help="print only this field, e.g. header.stamp")
    p.add_argument("--csv", action="store_true", help="one comma-separated line per message")
    p.add_argument("--csv-header", action="store_true", help="with --csv, print the column names first")
    p.add_argument("--flow-style", action="store_true", help="YAML flow style")
    p.add_argument(
        "--truncate-length", type=int, default=None, metavar="N", help="cut arrays/strings longer than N"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="give up if no publisher appears within S s (default 5)",
    )
    _add_qos(p)

    p = sub.add_parser(
        "info", help="print a topic's type and endpoints", description="type, publishers, subscriptions"
    )
    p.add_argument("topic", help="topic name")
    p.add_argument("-v", "--verbose", action="store_true", help="each endpoint's node, GID and QoS")
    p.add_argument("--spin-time", type=float, default=1.0, metavar="S", help="discovery time (default 1 s)")

    p = sub.add_parser("hz", help="print the publishing rate", description="print the rate of a topic")
    p.add_argument("topic", help="topic name")
    p.add_argument("--window", "-w", type=int, default=10000, help="messages in the window (default 10000)")
    p.add_argument(
        "--duration", type=float, default=0.0, metavar="S", help="exit after S seconds (default: never)"
    )
    p.add_argument(
        "--timeout", type=float, default=5.0, metavar="S", help="wait S s for a publisher (default 5)"
    )
    _add_qos(p)

    p = sub.add_parser("pub", help="publish a message", description="publish a message given as YAML")
    p.add_argument("topic", help="topic name")
    p.add_argument("type", help="message type, e.g. avalon_msgs/msg/HeadingCommand")
    p.add_argument(
        "values", nargs="?", default="{}", help="YAML mapping of field values (default all defaults)"
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    g.add_argument("-t", "--times", type=int, default=0, metavar="N", help="publish N messages and exit")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="publishing rate in Hz (default 1)")
    p.add_argument(
        "-w",
        "--wait-matching-subscriptions",
        type=int,
        default=None,
        metavar="N",
        help="wait for N subscribers before publishing (default 1 with --once/--times, else 0)",
    )
    p.add_argument(
        "--timeout", type=float, default=10.0, metavar="S", help="how long to wait for subscribers"
    )
    p.add_argument("--qos-reliability", choices=QOS_RELIABILITY, default="reliable")
    p.add_argument("--qos-durability", choices=QOS_DURABILITY, default="volatile")
    p.add_argument("--qos-depth", type=int, default=10)


def main(args: argparse.Namespace) -> int:
    return {"list": _list, "info": _info, "echo": _echo, "hz": _hz, "pub": _pub}[args.topic_verb](args)


def _info(args: argparse.Namespace) -> int:
    from ..core.ros_text import format_topic_info
    from ..nodes.graphio import endpoints
    from ..nodes.rosio import absolute, cli_node, discover

    topic = absolute(args.topic)
    with cli_node("_avalon_topic_info") as (node, ex):
        topics = discover(node, ex, settle_s=0.5, min_s=args.spin_time, max_s=args.spin_time + 5.0)
        if topic not in topics:
            raise CliError(f"unknown topic '{topic}'")
        pubs = [e for e in endpoints(node, topic, publishers=True) if not e.node_name.startswith("_avalon")]
        subs = [e for e in endpoints(node, topic, publishers=False) if not e.node_name.startswith("_avalon")]
        print(format_topic_info(", ".join(topics[topic]), pubs, subs, args.verbose))
    return 0


def _list(args: argparse.Namespace) -> int:
    from ..nodes.rosio import cli_node, discover

    with cli_node("_avalon_topic_list") as (node, ex):
        # like `ros2 topic list --spin-time`: listen that long, then until the graph settles
        topics = discover(node, ex, settle_s=0.5, min_s=args.spin_time, max_s=args.spin_time + 5.0)
    for name in sorted(topics):
        print(f"{name} [{', '.join(topics[name])}]" if args.show_types else name)
    return 0


def _printer(args: argparse.Namespace) -> Any:
    state = {"header_done": False}

    def show(msg: Any) -> None:
        value = msg
        if args.field:
            try:
                value = get_field(msg, args.field)
            except MessageFieldError as exc:
                raise CliError(str(exc)) from None
        if args.csv:
            if args.csv_header and not state["header_done"]:
                print(",".join(csv_header(value)) if is_message(value) else args.field or "value")
                state["header_done"] = True
            print(message_to_csv(value) if is_message(value) else str(value), flush=True)
            return
        if is_message(value):
            text = message_to_yaml(value, args.truncate_length, args.flow_style)
        elif isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
            text = to_yaml(value, args.flow_style)
        else:
            text = f"{value}\n"
        sys.stdout.write(text + "---\n")
        sys.stdout.flush()

    return show


def _echo(args: argparse.Namespace) -> int:
    from ..nodes.rosio import absolute, cli_node, matched_qos, message_class, wait_for_topic

    topic = absolute(args.topic)
    limit = 1 if args.once else max(0, args.count)
    with cli_node("_avalon_topic_echo") as (node, ex):
        type_name = args.type or wait_for_topic(node, ex, topic, args.timeout)
        cls = message_class(type_name)
        qos = matched_qos(node, topic, args.qos_depth, args.qos_reliability, args.qos_durability)
        show = _printer(args)
        got = [0]
        errors: list[CliError] = []

        def on_msg(msg: Any) -> None:
            if limit and got[0] >= limit:
                return
            try:
                show(msg)
            except CliError as exc:
                errors.append(exc)
            got[0] += 1

        node.create_subscription(cls, topic, on_msg, qos)
        try:
            while not errors and not (limit and got[0] >= limit):
                ex.spin_once(timeout_sec=0.1)
        except BrokenPipeError:
            return 0
        if errors:
            raise errors[0]
    return 0


def _hz(args: argparse.Namespace) -> int:
    from ..nodes.rosio import absolute, cli_node, matched_qos, message_class, wait_for_topic

    topic = absolute(args.topic)
    try:
        meter = RateMeter(args.window)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    with cli_node("_avalon_topic_hz") as (node, ex):
        cls = message_class(wait_for_topic(node, ex, topic, args.timeout))
        qos = matched_qos(node, topic, args.qos_depth, args.qos_reliability, args.qos_durability)
        node.create_subscription(cls, topic, lambda _raw: meter.add(time.monotonic()), qos, raw=True)
        start = time.monotonic()
        next_print = start + 1.0
        while not args.duration or time.monotonic() - start < args.duration:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_print:
                next_print += 1.0
                stats = meter.stats()
                print(stats.format() if stats else "no new messages", flush=True)
    return 0


def _pub(args: argparse.Namespace) -> int:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from ..nodes.rosio import absolute, cli_node, message_class

    topic = absolute(args.topic)
    cls = message_class(args.type)
    if not args.rate > 0:
        raise CliError(f"--rate must be > 0, got {args.rate}")
    try:
        values = parse_yaml_values(args.values)
        set_message_fields(cls(), values, now_ns=time.time_ns)  # validate before touching the graph
    except MessageFieldError as exc:
        raise CliError(str(exc)) from None
    qos = QoSProfile(
        depth=max(1, args.qos_depth),
        reliability=ReliabilityPolicy.RELIABLE
        if args.qos_reliability == "reliable"
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if args.qos_durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )
    times = 1 if args.once else args.times
    wait_n = (
        args.wait_matching_subscriptions
        if args.wait_matching_subscriptions is not None
        else (1 if times else 0)
    )
    with cli_node("_avalon_topic_pub") as (node, ex):
        pub = node.create_publisher(cls, topic, qos)
        deadline = time.monotonic() + args.timeout
        while pub.get_subscription_count() < wait_n:
            if time.monotonic() > deadline:
                raise CliError(
                    f"no subscriber on '{topic}' within {args.timeout:g} s "
                    f"(wanted {wait_n}; use -w 0 to publish anyway)"
                )
            ex.spin_once(timeout_sec=0.05)
        sent = 0
        next_t = time.monotonic()
        while not times or sent < times:
            msg = set_message_fields(cls(), values, now_ns=lambda: node.get_clock().now().nanoseconds)
            pub.publish(msg)
            sent += 1
            print(f"publishing #{sent}: {message_to_yaml(msg, flow_style=True).strip()}", flush=True)
            next_t += 1.0 / args.rate
            while (not times or sent < times) and time.monotonic() < next_t:
                ex.spin_once(timeout_sec=max(0.0, min(0.05, next_t - time.monotonic())))
        if qos.reliability == ReliabilityPolicy.RELIABLE:
            from rclpy.duration import Duration

            pub.wait_for_all_acked(Duration(seconds=2.0))
    return 0
