"""Bag recorder node: raw subscriptions with matched QoS into a rosbag2 bag (``ros2 bag record``).

`avalon bag record ...` runs it in-process; the ``recorder`` console script runs it as a
node of a launch profile (`avalon launch PROFILE --record DIR`). Messages are never
deserialized: each subscription is ``raw=True`` and hands its CDR bytes to the writer,
stamped with the reception time (system time, or ROS time with ``--use-sim-time``).
With ``-a`` the graph is polled five times a second, so topics that appear later are recorded
too. The bag is flushed every ``--flush-period`` (0.5 s), so a ``kill -9`` loses < 1 s.
"""
from __future__ import annotations

import argparse
import re
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from ..core.bagio import STORAGES, BagError, BagWriter
from ..core.errors import CliError
from ..core.typestore import TypeDefinitionError, TypeRegistry
from .rosio import absolute, matched_qos, message_class, offered_qos

@dataclass
class RecordOptions:
    """What to record and where."""

    output: Path
    topics: list[str] = field(default_factory=list)   # absolute names; empty with all_topics
    all_topics: bool = False
    exclude: str | None = None                         # regex on the absolute name
    regex: str | None = None                           # record every topic matching this (like -a)
    storage: str = "mcap"
    max_bag_size: int = 0
    max_bag_duration_s: float = 0.0
    include_hidden: bool = False
    use_sim_time: bool = False
    flush_period_s: float = 0.5
    discovery_period_s: float = 0.2
    depth: int = 10000
    quiet: bool = False


def add_record_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `avalon bag record` / the recorder node (ros2 bag record names)."""
    p.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    p.add_argument("-a", "--all", action="store_true", help="record every topic, including ones that appear later")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="bag directory to create (default rosbag2_YYYY_MM_DD-HH_MM_SS)")
    p.add_argument("-s", "--storage", choices=STORAGES, default="mcap", help="storage format (default mcap)")
    p.add_argument("-e", "--regex", default=None, metavar="REGEX",
                   help="record every topic matching this regex, including ones that appear later")
    p.add_argument("-x", "--exclude", default=None, metavar="REGEX", help="skip topics matching this regex")
    p.add_argument("-b", "--max-bag-size", type=int, default=0, metavar="BYTES",
                   help="split the bag when a file reaches this size (0 = never)")
    p.add_argument("-d", "--max-bag-duration", type=float, default=0.0, metavar="S",
                   help="split the bag every S seconds (0 = never)")
    p.add_argument("--include-hidden-topics", action="store_true", help="also record hidden topics (_name)")
    p.add_argument("--use-sim-time", action="store_true", help="stamp messages with /clock time")
    p.add_argument("--flush-period", type=float, default=0.5, metavar="S",
                   help="write buffered data to disk at least this often (default 0.5 s)")
    p.add_argument("--depth", type=int, default=10000,
                   help="subscription queue depth: how many messages per topic may wait for the writer (default 10000)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print subscriptions")


def options_from_args(args: argparse.Namespace) -> RecordOptions:
    """Validate parsed arguments; CliError for user mistakes."""
    if sum((bool(args.all), bool(args.topics), bool(args.regex))) > 1:
        raise CliError("give only one of -a, -e REGEX or a list of topics")
    if not args.all and not args.topics and not args.regex:
        raise CliError("nothing to record: give -a, -e REGEX or at least one TOPIC")
    for opt, value in (("--exclude", args.exclude), ("--regex", args.regex)):
        if value:
            try:
                re.compile(value)
            except re.error as exc:
                raise CliError(f"bad {opt} regex: {exc}") from None
    if args.flush_period <= 0 or args.flush_period > 1.0:
        raise CliError("--flush-period must be in (0, 1] s so a crash loses at most 1 s")
    if args.depth < 1:
        raise CliError("--depth must be >= 1")
    out = args.output or Path(time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if out.exists():
        raise CliError(f"output '{out}' exists already, not overwriting")
    return RecordOptions(output=out, topics=[absolute(t) for t in args.topics], all_topics=args.all,
                         exclude=args.exclude, regex=args.regex, storage=args.storage, max_bag_size=args.max_bag_size,
                         max_bag_duration_s=args.max_bag_duration, include_hidden=args.include_hidden_topics,
                         use_sim_time=args.use_sim_time, flush_period_s=args.flush_period, depth=args.depth,
                         quiet=args.quiet)


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))


class Recorder:
    """Subscribes raw to the chosen topics of ``node`` and writes everything into ``writer``."""

    def __init__(self, node: Node, writer: BagWriter, opts: RecordOptions,
                 registry: TypeRegistry | None = None) -> None:
        self.node = node
        self.writer = writer
        self.opts = opts
        self.registry = registry or TypeRegistry()
        self.subscriptions: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self._skipped: set[str] = set()
        self._exclude = re.compile(opts.exclude) if opts.exclude else None
        self._regex = re.compile(opts.regex) if opts.regex else None
        sim_time = opts.use_sim_time or bool(node.get_parameter("use_sim_time").value)
        self._clock = node.get_clock() if sim_time else None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # timers on the steady clock: flushing must not stop when /clock stops
        node.create_timer(opts.flush_period_s, self.writer.flush, clock=steady)
        node.create_timer(opts.discovery_period_s, self.discover, clock=steady)

    def _wanted(self, topic: str) -> bool:
        if topic in self.subscriptions or topic in self._skipped:
            return False
        if self._exclude is not None and self._exclude.search(topic):
            return False
        if self.opts.all_topics or self._regex is not None:
            if self._regex is not None and not self._regex.search(topic):
                return False
            return self.opts.include_hidden or not _hidden(topic)
        return topic in self.opts.topics

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher now."""
        for topic, types in self.node.get_topic_names_and_types():
            if not self._wanted(topic):
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # QoS can only be matched once a publisher is there
            self.subscribe(topic, types[0], infos)

    def subscribe(self, topic: str, msgtype: str, infos: Sequence[Any]) -> None:
        if len({i.topic_type for i in infos}) > 1:
            self._warn(f"topic {topic} has publishers of several types; recording {msgtype}")
        expected = str(infos[0].topic_type_hash) if infos else ""
        try:
            cls = message_class(msgtype)
            typedef = self.registry.definition(msgtype, expected if expected.startswith("RIHS01_") else None,
                                               cls=cls)
        except (TypeDefinitionError, CliError) as exc:
            self._skipped.add(topic)
            self._warn(f"not recording {topic}: {exc}")
            return
        qos = matched_qos(self.node, topic, depth=self.opts.depth)
        topic_id = self.writer.add_topic(topic, typedef, offered_qos(self.node, topic))
        self.counts[topic] = 0
        clock = self._clock
        writer_write = self.writer.write
        counts = self.counts

        if clock is None:
            def on_message(data: bytes, _tid: int = topic_id, _topic: str = topic) -> None:
                writer_write(_tid, time.time_ns(), data)
                counts[_topic] += 1
        else:
            def on_message(data: bytes, _tid: int = topic_id, _topic: str = topic) -> None:
                writer_write(_tid, clock.now().nanoseconds, data)
                counts[_topic] += 1

        self.subscriptions[topic] = self.node.create_subscription(cls, topic, on_message, qos, raw=True)
        if not self.opts.quiet:
            print(f"Subscribed to topic '{topic}' ({msgtype})", flush=True)

    def _warn(self, text: str) -> None:
        print(f"recorder: warning: {text}", file=sys.stderr, flush=True)


def run_recorder(opts: RecordOptions, ros_args: Sequence[str] | None = None,
                 node_name: str = "recorder") -> int:
    """Record until Ctrl-C/SIGTERM, then close the bag cleanly and print a summary."""
    try:
        writer = BagWriter(opts.output, storage=opts.storage, max_bag_size=opts.max_bag_size,
                           max_bag_duration_s=opts.max_bag_duration_s)
    except BagError as exc:
        raise CliError(str(exc)) from None
    ctx = rclpy.Context()
    rclpy.init(args=list(ros_args) if ros_args else [], context=ctx,
               signal_handler_options=SignalHandlerOptions.NO)
    # Ctrl-C / SIGTERM only set a flag: an exception raised inside a callback of the
    # events executor would be reported as fatal instead of ending the spin cleanly.
    stop: list[int] = []
    old = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
           for sig in (signal.SIGINT, signal.SIGTERM)}
    overrides = [Parameter("use_sim_time", value=True)] if opts.use_sim_time else []
    node = rclpy.create_node(node_name, context=ctx, parameter_overrides=overrides,
                             start_parameter_services=False)
    # the events executor delivers about twice the messages per second of the default one
    executor = EventsExecutor(context=ctx)
    executor.add_node(node)
    rec = Recorder(node, writer, opts)
    if not opts.quiet:
        print(f"Recording to '{opts.output}' ({opts.storage})", flush=True)
    try:
        rec.discover()
        while ctx.ok() and not stop:
            executor.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        # drain what already arrived, without blocking, before closing the bag
        try:
            for _ in range(10000):
                before = writer.message_count
                executor.spin_once(timeout_sec=0.0)
                if writer.message_count == before:
                    break
        except Exception:  # noqa: BLE001 - shutting down; the bag matters more
            pass
        writer.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if not opts.quiet:
        print(f"Recorded {writer.message_count} messages on {len(rec.subscriptions)} topics to '{opts.output}'",
              flush=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``recorder``: same options as `avalon bag record` (plus --ros-args)."""
    argv = list(sys.argv if argv is None else argv)
    cli = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    parser = argparse.ArgumentParser(prog="recorder", description="record topics into a rosbag2 bag")
    add_record_arguments(parser)
    args = parser.parse_args(cli)
    try:
        opts = options_from_args(args)
        name = "recorder"
        return run_recorder(opts, ["--ros-args", *ros_args[1:]] if ros_args else None, node_name=name)
    except CliError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
