"""Bag recorder node: raw subscriptions with matched QoS into a rosbag2 bag (``ros2 bag record``).

`avalon bag record ...` runs it in-process; the ``recorder`` console script runs it as a
node of a launch profile (`avalon launch PROFILE --record DIR`). Messages are never
deserialized: each subscription is ``raw=True`` and its CDR bytes go to the writer in
batches (see :class:`Recorder`), stamped with their reception time (system time, or the
/clock time with ``--use-sim-time``). With ``-a`` the graph is polled five times a second,
so topics that appear later are recorded too. The bag is flushed every ``--flush-period``
(0.5 s), so a ``kill -9`` loses < 1 s.
"""

from __future__ import annotations

import argparse
import bisect
import re
import signal
import struct
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from avalon_common.core.typestore import TypeDefinitionError, TypeRegistry

from ..core.bagio import STORAGES, BagError, BagWriter
from ..core.errors import CliError
from .rosio import absolute, matched_qos, message_class, offered_qos


@dataclass
class RecordOptions:
    """What to record and where."""

    output: Path
    topics: list[str] = field(default_factory=list)  # absolute names; empty with all_topics
    all_topics: bool = False
    exclude: str | None = None  # regex on the absolute name
    regex: str | None = None  # record every topic matching this (like -a)
    storage: str = "mcap"
    max_bag_size: int = 0
    max_bag_duration_s: float = 0.0
    include_hidden: bool = False
    use_sim_time: bool = False
    flush_period_s: float = 0.5
    discovery_period_s: float = 0.2
    batch_period_s: float = 0.02  # nap after a wake that took messages
    depth: int = 10000
    quiet: bool = False
    progress_s: float = 10.0  # wall seconds between progress lines (0 = none)


def add_record_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `avalon bag record` / the recorder node (ros2 bag record names)."""
    p.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    p.add_argument(
        "-a", "--all", action="store_true", help="record every topic, including ones that appear later"
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        help="bag directory to create (default rosbag2_YYYY_MM_DD-HH_MM_SS)",
    )
    p.add_argument("-s", "--storage", choices=STORAGES, default="mcap", help="storage format (default mcap)")
    p.add_argument(
        "-e",
        "--regex",
        default=None,
        metavar="REGEX",
        help="record every topic matching this regex, including ones that appear later",
    )
    p.add_argument(
        "-x",
        "--exclude-regex",
        "--exclude",
        dest="exclude",
        default=None,
        metavar="REGEX",
        help="skip topics matching this regex (Jazzy's --exclude-regex; -x and --exclude are aliases)",
    )
    p.add_argument(
        "-b",
        "--max-bag-size",
        type=int,
        default=0,
        metavar="BYTES",
        help="split the bag when a file reaches this size (0 = never)",
    )
    p.add_argument(
        "-d",
        "--max-bag-duration",
        type=float,
        default=0.0,
        metavar="S",
        help="split the bag every S seconds (0 = never)",
    )
    p.add_argument("--include-hidden-topics", action="store_true", help="also record hidden topics (_name)")
    p.add_argument("--use-sim-time", action="store_true", help="stamp messages with /clock time")
    p.add_argument(
        "--flush-period",
        type=float,
        default=0.5,
        metavar="S",
        help="write buffered data to disk at least this often (default 0.5 s)",
    )
    p.add_argument(
        "--depth",
        type=int,
        default=10000,
        help="subscription queue depth: how many messages per topic may wait to be taken (default "
        "10000; Fast DDS itself keeps at most 5000 unread samples per subscription)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="do not print subscriptions")


def options_from_args(args: argparse.Namespace) -> RecordOptions:
    """Validate parsed arguments; CliError for user mistakes."""
    if sum((bool(args.all), bool(args.topics), bool(args.regex))) > 1:
        raise CliError("give only one of -a, -e REGEX or a list of topics")
    if not args.all and not args.topics and not args.regex:
        raise CliError("nothing to record: give -a, -e REGEX or at least one TOPIC")
    for opt, value in (("--exclude-regex", args.exclude), ("--regex", args.regex)):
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
    return RecordOptions(
        output=out,
        topics=[absolute(t) for t in args.topics],
        all_topics=args.all,
        exclude=args.exclude,
        regex=args.regex,
        storage=args.storage,
        max_bag_size=args.max_bag_size,
        max_bag_duration_s=args.max_bag_duration,
        include_hidden=args.include_hidden_topics,
        use_sim_time=args.use_sim_time,
        flush_period_s=args.flush_period,
        depth=args.depth,
        quiet=args.quiet,
    )


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))


@dataclass
class LoopStats:
    """How the recording loop kept up (printed at the end; a loss points at one of these)."""

    max_batch: int = 0  # most messages taken in one wake
    max_flush_s: float = 0.0  # longest flush (disk write of the open chunk)
    max_away_s: float = 0.0  # longest time not taking after a busy wake (writing, flushing, nap)

    def text(self) -> str:
        return (
            f"largest batch {self.max_batch}, longest flush {self.max_flush_s * 1e3:.1f} ms, "
            f"longest pause in taking {self.max_away_s * 1e3:.1f} ms"
        )


@dataclass
class _Recorded:
    """One subscription of the recorder: a recorded topic and/or the /clock that stamps."""

    topic: str
    topic_id: int  # 0: not recorded (the /clock subscription that only stamps)
    sub: Any
    cls: type
    take: Callable[[type, bool], Any]
    clock: bool = False  # its messages are /clock times for stamping (sim time)


_CLOCK_LE, _CLOCK_BE = struct.Struct("<iI"), struct.Struct(">iI")


def clock_ns(cdr: bytes) -> int:
    """Time (ns) in a serialized rosgraph_msgs/Clock: CDR header, int32 sec, uint32 nanosec."""
    sec, nsec = (_CLOCK_LE if cdr[1] & 1 else _CLOCK_BE).unpack_from(cdr, 4)
    return sec * 1_000_000_000 + nsec


class Recorder:
    """Subscribes raw to the chosen topics of ``node`` and writes everything into ``writer``.

    No executor: :meth:`spin_once` waits on a wait set of the subscriptions, then takes
    *every* message waiting in each ready one and hands them to the writer as one batch
    (:meth:`BagWriter.write_many`), in reception order. An executor calls a Python callback
    per message and looks up the subscription's attributes on every event; taking in a loop
    costs about half the CPU per message. Messages are stamped with their DDS reception time
    (``received_timestamp``), so batching does not blur the stamps; with sim time, with the
    /clock time in effect when they arrived (from the recorder's own raw /clock
    subscription, taken first; the node's time source is switched off). After a wake that
    took messages the loop naps ``batch_period_s``: the DDS reader queues hold the messages
    meanwhile (``depth``, but Fast DDS keeps at most 5000 unread samples per subscription by
    default), so busy topics are drained in batches instead of one wake per message.
    """

    def __init__(
        self, node: Node, writer: BagWriter, opts: RecordOptions, registry: TypeRegistry | None = None
    ) -> None:
        self.node = node
        self.writer = writer
        self.opts = opts
        self.registry = registry or TypeRegistry()
        self.subscriptions: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self._skipped: set[str] = set()
        self._exclude = re.compile(opts.exclude) if opts.exclude else None
        self._regex = re.compile(opts.regex) if opts.regex else None
        self._recorded: dict[int, _Recorded] = {}  # subscription handle pointer -> what it is
        self._wait_set: Any = None
        self._handles: list[Any] = []
        self._n_subs = -1  # subscriptions when the wait set was built
        # (reception ns, sim ns) of recent /clock messages, to stamp by reception time
        self._clock_rx: list[int] = []
        self._clock_sim: list[int] = []
        self._clock_only: _Recorded | None = None
        self._taken_at: float | None = None  # when the last wake that took messages finished taking
        self.stats = LoopStats()
        self.sim_time = opts.use_sim_time or bool(node.get_parameter("use_sim_time").value)
        if self.sim_time:
            if node.get_parameter("use_sim_time").value:
                # stamps come from our raw /clock subscription; the time source's would be a
                # second, deserializing one that nothing here spins
                node.set_parameters([Parameter("use_sim_time", value=False)])
            from rosgraph_msgs.msg import Clock

            qos = QoSProfile(
                depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT
            )  # matches any /clock publisher
            sub = node.create_subscription(Clock, "/clock", _never_called, qos, raw=True)
            self._clock_only = _Recorded("/clock", 0, sub, Clock, sub.handle.take_message, clock=True)
            self._recorded[sub.handle.pointer] = self._clock_only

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
            typedef = self.registry.definition(
                msgtype, expected if expected.startswith("RIHS01_") else None, cls=cls
            )
        except (TypeDefinitionError, CliError) as exc:
            self._skipped.add(topic)
            self._warn(f"not recording {topic}: {exc}")
            return
        qos = matched_qos(self.node, topic, depth=self.opts.depth)
        topic_id = self.writer.add_topic(topic, typedef, offered_qos(self.node, topic))
        self.counts[topic] = 0
        # the callback is never called: spin_once takes the messages itself
        sub = self.node.create_subscription(cls, topic, _never_called, qos, raw=True)
        self.subscriptions[topic] = sub
        clock = self._clock_only is not None and topic == "/clock" and msgtype == "rosgraph_msgs/msg/Clock"
        self._recorded[sub.handle.pointer] = _Recorded(
            topic, topic_id, sub, cls, sub.handle.take_message, clock=clock
        )
        if clock and self._clock_only is not None:  # the recorded /clock stamps from now on
            del self._recorded[self._clock_only.sub.handle.pointer]
            self.node.destroy_subscription(self._clock_only.sub)
            self._clock_only = None
        if not self.opts.quiet:
            print(f"Subscribed to topic '{topic}' ({msgtype})", flush=True)

    def _refresh(self) -> None:
        """(Re)build the wait set when the subscriptions changed; /clock first."""
        ordered = sorted(self._recorded.values(), key=lambda r: not r.clock)
        self._handles = [r.sub.handle for r in ordered]
        self._wait_set = _rclpy.WaitSet(len(ordered), 0, 0, 0, 0, 0, self.node.context.handle)
        self._n_subs = len(self._recorded)

    def spin_once(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for messages, then take and write all of them; returns how many."""
        if self._n_subs != len(self._recorded):
            self._refresh()
        if not self._handles:  # rcl cannot wait on an empty wait set
            time.sleep(max(0.0, timeout_s))
            return 0
        ws = self._wait_set
        ws.clear_entities()
        for h in self._handles:
            ws.add_subscription(h)
        t = time.monotonic()
        if self._taken_at is not None:
            self.stats.max_away_s = max(self.stats.max_away_s, t - self._taken_at)
        ws.wait(int(max(0.0, timeout_s) * 1e9))
        ready = ws.get_ready_entities("subscription")
        if not ready:
            self._taken_at = None
            return 0
        # (ready comes in wait set order: /clock first, before the messages it stamps)
        batch: list[tuple[int, int, bytes]] = []
        runs = 0
        recorded = self._recorded
        for ptr in ready:
            rec = recorded.get(ptr)
            if rec is not None and self._take(rec, batch):
                runs += 1
        self._taken_at = time.monotonic()
        if runs > 1:  # several topics: write in reception order (each topic's run is in order already)
            batch.sort(key=_stamp_of)
        self.writer.write_many(batch)
        self.stats.max_batch = max(self.stats.max_batch, len(batch))
        return len(batch)

    def drain(self) -> int:
        """Take whatever is waiting now, without blocking; returns how many messages."""
        total = 0
        for _ in range(1000):
            n = self.spin_once(0.0)
            total += n
            if n == 0:
                break
        return total

    def _take(self, rec: _Recorded, out: list[tuple[int, int, bytes]], limit: int = 100_000) -> int:
        """Take every waiting message of ``rec``; recorded ones go to ``out`` as (topic id,
        stamp, bytes). Returns how many were recorded."""
        take, cls, tid = rec.take, rec.cls, rec.topic_id
        taken: list[tuple[int, int, bytes]] = []
        append = taken.append
        for _ in range(limit):
            got = take(cls, True)
            if got is None:
                break
            append((tid, got[1]["received_timestamp"], got[0]))
        if not taken:
            return 0
        if rec.clock:
            for _, rx, data in taken:
                self._add_clock(rx, data)
        if not tid:
            return 0
        if self.sim_time:
            taken = [(tid, self._sim_stamp(rx), data) for _, rx, data in taken]
        elif not taken[0][1]:  # an rmw without reception stamps
            now = time.time_ns()
            taken = [(tid, now, data) for _, _, data in taken]
        out += taken
        self.counts[rec.topic] += len(taken)
        return len(taken)

    def _add_clock(self, rx_ns: int, cdr: bytes) -> None:
        try:
            sim_ns = clock_ns(cdr)
        except (struct.error, IndexError):
            return
        rx_ns = rx_ns or time.time_ns()
        if self._clock_rx and rx_ns < self._clock_rx[-1]:
            rx_ns = self._clock_rx[-1]  # keep the reception times sorted for bisect
        self._clock_rx.append(rx_ns)
        self._clock_sim.append(sim_ns)
        if len(self._clock_rx) > 4096:
            del self._clock_rx[:2048], self._clock_sim[:2048]

    def _sim_stamp(self, rx_ns: int) -> int:
        """The /clock time in effect when a message was received (0 before the first /clock)."""
        if not rx_ns:  # an rmw without reception stamps: the latest /clock
            return self._clock_sim[-1] if self._clock_sim else 0
        i = bisect.bisect_right(self._clock_rx, rx_ns) - 1
        return self._clock_sim[i] if i >= 0 else 0

    def spin(self, stop: Callable[[], bool]) -> None:
        """Record until ``stop()`` is true: discover, take, flush on the steady clock."""
        o = self.opts
        now = time.monotonic()
        next_flush = now + o.flush_period_s
        next_discovery = now + o.discovery_period_s
        progress_s = 0.0 if o.quiet else o.progress_s
        next_progress = now + progress_s if progress_s > 0 else float("inf")
        start = now
        st = self.stats
        while not stop():
            n = self.spin_once(min(0.2, max(0.0, min(next_flush, next_discovery) - time.monotonic())))
            now = time.monotonic()
            if now >= next_flush:
                self.writer.flush()
                done = time.monotonic()
                st.max_flush_s = max(st.max_flush_s, done - now)
                next_flush = max(next_flush + o.flush_period_s, now + 0.5 * o.flush_period_s)
            if now >= next_discovery:
                self.discover()
                next_discovery = now + o.discovery_period_s
            if now >= next_progress:
                print(f"  {self.progress(now - start)}", flush=True)
                next_progress = now + progress_s
            if n and o.batch_period_s > 0:
                time.sleep(o.batch_period_s)

    def progress(self, elapsed_s: float) -> str:
        """'12345 messages on 7 topics in 60 s': what has been taken so far (the bag gets
        every one of them, the last ones when it closes)."""
        return (
            f"{sum(self.counts.values())} messages on {len(self.subscriptions)} topics in {elapsed_s:.0f} s"
        )

    def _warn(self, text: str) -> None:
        print(f"recorder: warning: {text}", file=sys.stderr, flush=True)


def _stamp_of(item: tuple[int, int, bytes]) -> int:
    return item[1]


def _never_called(_data: bytes) -> None:
    raise AssertionError("recorded subscriptions are taken by Recorder.spin_once, not by an executor")


def run_recorder(
    opts: RecordOptions, ros_args: Sequence[str] | None = None, node_name: str = "recorder"
) -> int:
    """Record until Ctrl-C/SIGTERM, then close the bag cleanly and print a summary."""
    try:
        # the take loop must not wait on the disk: a blocked write stops taking, and a reader
        # queue that fills up drops messages
        writer = BagWriter(
            opts.output,
            storage=opts.storage,
            max_bag_size=opts.max_bag_size,
            max_bag_duration_s=opts.max_bag_duration_s,
            background_io=True,
        )
    except BagError as exc:
        raise CliError(str(exc)) from None
    ctx = rclpy.Context()
    rclpy.init(
        args=list(ros_args) if ros_args else [], context=ctx, signal_handler_options=SignalHandlerOptions.NO
    )
    # Ctrl-C / SIGTERM only set a flag; the loop looks at it at least every 0.2 s
    stop: list[int] = []
    old = {
        sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    node = rclpy.create_node(node_name, context=ctx, start_parameter_services=False)
    rec = Recorder(node, writer, opts)
    if not opts.quiet:
        print(f"Recording to '{opts.output}' ({opts.storage})", flush=True)
    try:
        rec.discover()
        rec.spin(lambda: bool(stop) or not ctx.ok())
    except KeyboardInterrupt:
        pass
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        try:  # what already arrived goes into the bag before it is closed
            rec.drain()
        except Exception as exc:  # noqa: BLE001 - shutting down; the bag matters more
            rec._warn(f"could not take the last messages: {exc}")
        code = 0
        try:
            writer.close()
        except OSError as exc:  # e.g. the disk filled up; what reached it is kept (repair)
            rec._warn(f"could not finish the bag: {exc}")
            code = 1
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if code:
        return code
    if not opts.quiet:
        print(
            f"Recorded {writer.message_count} messages on {len(rec.subscriptions)} topics to '{opts.output}' "
            f"({rec.stats.text()})",
            flush=True,
        )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``recorder``: same options as `avalon bag record` (plus --ros-args)."""
    argv = list(sys.argv if argv is None else argv)
    cli = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index("--ros-args") :] if "--ros-args" in argv else []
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
