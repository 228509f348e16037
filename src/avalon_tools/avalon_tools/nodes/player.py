"""Bag player node: republishes a rosbag2 bag with its recorded timing (``ros2 bag play``).

Each topic gets a publisher whose QoS follows the profiles offered when it was recorded
(reliable / transient local only if every recorded publisher was). Messages go out raw (CDR
bytes as stored, never deserialized), each at its recorded time on ``time.perf_counter``
(sleep, then a 0.3 ms busy-wait); a thread reads the bag ahead, so the publishing loop never
waits on the disk. At the end it prints how late the publish calls were (p50/p99/max). Ctrl-C
(SIGINT) and SIGTERM stop it between two messages (a long wait is cut into 0.1 s sleeps), so
the count it prints is what went out; a progress line every ``progress_s`` wall seconds says
how far into the bag it is. ``--clock`` publishes ``/clock`` with the bag time at a fixed rate
(and skips a recorded ``/clock``), so a stack with ``use_sim_time`` follows the bag.
"""

from __future__ import annotations

import argparse
import gc
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
import rclpy.duration
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosbags.interfaces import QosDurability

from ..core.bagio import BagError, adapt_qos, open_reader
from ..core.errors import CliError
from .rosio import absolute, message_class, to_rclpy_qos


@dataclass
class PlayOptions:
    """How to play a bag."""

    bag: Path
    rate: float = 1.0
    loop: bool = False
    topics: list[str] = field(default_factory=list)  # absolute names; empty = all
    remap: dict[str, str] = field(default_factory=dict)  # absolute -> absolute
    clock_hz: float = 0.0  # 0 = no /clock
    start_offset_s: float = 0.0
    playback_duration_s: float = 0.0  # 0 = to the end
    wait_for_subscribers_s: float = 0.0
    delay_s: float = 0.0
    quiet: bool = False
    progress_s: float = 10.0  # wall seconds between progress lines (0 = none)


def add_play_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `avalon bag play` (ros2 bag play names)."""
    p.add_argument("bag", type=Path, help="bag directory")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="playback rate factor (default 1.0)")
    p.add_argument("-l", "--loop", action="store_true", help="start again at the end")
    p.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="play only these topics")
    p.add_argument("-m", "--remap", nargs="+", default=[], metavar="FROM:=TO", help="rename topics, a:=b")
    p.add_argument(
        "--clock",
        nargs="?",
        type=float,
        const=40.0,
        default=0.0,
        metavar="HZ",
        help="publish /clock with the bag time at HZ (default 40 Hz when given)",
    )
    p.add_argument("--start-offset", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    p.add_argument(
        "--playback-duration",
        type=float,
        default=0.0,
        metavar="S",
        help="play only S seconds of the bag (default: to the end)",
    )
    p.add_argument(
        "--wait-for-subscribers",
        type=float,
        default=0.0,
        metavar="S",
        help="before playing, wait up to S s until every topic has a subscriber",
    )
    p.add_argument(
        "--delay",
        type=float,
        default=0.0,
        metavar="S",
        help="wait S s before playing (after --wait-for-subscribers), e.g. so best-effort "
        "subscribers have matched the player's publishers",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def options_from_args(args: argparse.Namespace) -> PlayOptions:
    """Validate parsed arguments; CliError for user mistakes."""
    if not args.rate > 0:
        raise CliError(f"--rate must be > 0, got {args.rate}")
    if args.start_offset < 0:
        raise CliError(f"--start-offset must be >= 0, got {args.start_offset}")
    if args.delay < 0:
        raise CliError(f"--delay must be >= 0, got {args.delay}")
    if args.playback_duration < 0:
        raise CliError(f"--playback-duration must be >= 0, got {args.playback_duration}")
    if args.clock < 0:
        raise CliError(f"--clock rate must be > 0 Hz, got {args.clock}")
    remap = {}
    for r in args.remap:
        if ":=" not in r:
            raise CliError(f"bad remap '{r}' (expected FROM:=TO)")
        a, b = r.split(":=", 1)
        remap[absolute(a)] = absolute(b)
    bag = Path(os.path.expandvars(str(args.bag)))  # profiles pass e.g. $AVALON_BAG unexpanded
    if "$" in str(bag):
        raise CliError(f"bag path '{bag}' names an unset environment variable")
    return PlayOptions(
        bag=bag,
        rate=args.rate,
        loop=args.loop,
        topics=[absolute(t) for t in args.topics],
        remap=remap,
        clock_hz=args.clock,
        start_offset_s=args.start_offset,
        playback_duration_s=args.playback_duration,
        wait_for_subscribers_s=args.wait_for_subscribers,
        delay_s=args.delay,
        quiet=args.quiet,
    )


SPIN_S = 0.0003  # the last 0.3 ms before a message is due are busy-waited (sleep overshoots ~0.1 ms)


SLEEP_SLICE_S = 0.1  # a long wait is cut into sleeps this long, to notice a stop request


def _sleep_until(
    t: float,
    now: Callable[[], float] = time.perf_counter,
    spin_s: float = SPIN_S,
    stop: threading.Event | None = None,
) -> bool:
    """Wait until ``now() >= t``: sleeps that end ``spin_s`` early, then a busy-wait. False
    (at once) when ``stop`` is set before or during the wait."""
    while True:
        if stop is not None and stop.is_set():
            return False
        d = t - now() - spin_s
        if d <= 0.0:
            break
        time.sleep(min(d, SLEEP_SLICE_S))
    while now() < t:
        pass
    return True


class _Prefetch:
    """Reads the bag ahead in a thread, so the publishing loop never waits on the disk or on
    parsing a chunk (rosbags parses a whole chunk when its first message is needed).

    Yields lists of ``(connection id, timestamp ns, CDR bytes)`` in time order; a read error
    is raised in the consumer.
    """

    def __init__(
        self,
        reader: Any,
        connections: Sequence[Any],
        start_ns: int,
        stop_ns: int | None,
        batch: int = 256,
        depth: int = 64,
    ) -> None:
        self._q: queue.Queue[Any] = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._args = (reader, list(connections), start_ns, stop_ns, batch)
        self._thread = threading.Thread(target=self._run, name="bag-prefetch", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        reader, conns, start_ns, stop_ns, size = self._args
        try:
            batch: list[tuple[int, int, bytes]] = []
            for conn, ts, data in reader.messages(connections=conns, start=start_ns, stop=stop_ns):
                batch.append((conn.id, ts, bytes(data)))
                if len(batch) >= size:
                    self._put(batch)
                    batch = []
                    if self._stop.is_set():
                        return
            if batch:
                self._put(batch)
        except Exception as exc:  # noqa: BLE001 - handed to the consumer
            self._put(exc)
        finally:
            self._put(None)

    def _put(self, item: Any) -> None:
        while not self._stop.is_set():
            try:
                self._q.put(item, timeout=0.1)
                return
            except queue.Full:
                continue

    def __iter__(self) -> Iterator[list[tuple[int, int, bytes]]]:
        while True:
            item = self._q.get()
            if item is None:
                return
            if isinstance(item, Exception):
                raise item
            yield item

    def warm(self, timeout_s: float = 2.0) -> None:
        """Wait until the queue is full or the whole bag is read (at most ``timeout_s``), so
        the first seconds of the play do not share the interpreter with a reader at full speed."""
        deadline = time.monotonic() + timeout_s
        while not self._q.full() and self._thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.005)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def timing_summary(errors_s: Sequence[float]) -> str:
    """'p50 0.05 ms, p99 0.31 ms, max 1.20 ms' of publish-time errors (late is positive)."""
    if not errors_s:
        return "no messages"
    e = sorted(errors_s)

    def q(p: float) -> float:
        return e[min(len(e) - 1, int(round(p * (len(e) - 1))))] * 1e3

    return f"p50 {q(0.5):.2f} ms, p99 {q(0.99):.2f} ms, max {e[-1] * 1e3:.2f} ms"


class Player:
    """Publishes the messages of one bag through ``node``."""

    def __init__(self, node: Node, opts: PlayOptions) -> None:
        self.node = node
        self.opts = opts
        try:
            self.reader = open_reader(opts.bag)
        except BagError as exc:
            raise CliError(str(exc)) from None
        conns = self.reader.connections
        known = {c.topic for c in conns}
        missing = [t for t in opts.topics if t not in known]
        if missing:
            raise CliError(f"bag '{opts.bag}' has no topic '{missing[0]}' (has: {', '.join(sorted(known))})")
        self.connections = [
            c
            for c in conns
            if (not opts.topics or c.topic in opts.topics) and not (opts.clock_hz and c.topic == "/clock")
        ]
        self.publishers: dict[int, Any] = {}
        by_topic: dict[str, list] = {}
        for c in self.connections:
            by_topic.setdefault(c.topic, []).append(c)
        for topic, cs in by_topic.items():
            offered = [q for c in cs for q in c.ext.offered_qos_profiles]
            adapted = adapt_qos(offered)
            depth = 1 if adapted.durability == QosDurability.TRANSIENT_LOCAL else 100
            try:
                cls = message_class(cs[0].msgtype)
            except CliError as exc:
                self._say(f"warning: not playing {topic}: {exc}")
                continue
            pub = node.create_publisher(cls, opts.remap.get(topic, topic), to_rclpy_qos(adapted, depth))
            for c in cs:
                self.publishers[c.id] = pub
        self.clock_pub = None
        if opts.clock_hz:
            from rosgraph_msgs.msg import Clock as ClockMsg

            from avalon_common.ros.qos import CLOCK

            self._clock_cls = ClockMsg
            self.clock_pub = node.create_publisher(ClockMsg, "/clock", CLOCK)
        self.published = 0
        self.timing_errors_s: list[float] = []
        self.stop_requested = threading.Event()  # set by Ctrl-C/SIGTERM: stop after this message
        self.bag_s = 0.0  # how far into the bag the last published message was, s
        self.bag_duration_s = max(0.0, (self.reader.end_time - self.reader.start_time) * 1e-9)

    def request_stop(self) -> None:
        """Stop playing before the next message (safe from a signal handler)."""
        self.stop_requested.set()

    def progress(self) -> str:
        """'12.3 s of 1380.0 s of the bag, 4512 messages published'."""
        return (
            f"{self.bag_s:.1f} s of {self.bag_duration_s:.1f} s of the bag, "
            f"{self.published} messages published"
        )

    def _say(self, text: str) -> None:
        if not self.opts.quiet:
            print(text, flush=True)

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait until every publisher has at least one subscriber (or the timeout)."""
        deadline = time.monotonic() + timeout_s
        pubs = set(self.publishers.values())
        while time.monotonic() < deadline and not self.stop_requested.is_set():
            if all(p.get_subscription_count() > 0 for p in pubs):
                return True
            time.sleep(0.02)
        return False

    def _publish_clock(self, bag_ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)  # type: ignore[union-attr]

    def play_once(self) -> int:
        """Play the bag one time through; returns the number of messages published.

        Message ``i`` is due at ``t0 + (ts_i - ts_0) / rate`` on ``time.perf_counter``; the
        loop sleeps until shortly before, busy-waits the rest and publishes the stored CDR
        bytes as they are (no deserialization). ``timing_errors_s`` gets, per message, how
        late the publish call started.
        """
        start_ns = self.reader.start_time + int(self.opts.start_offset_s * 1e9)
        bag0 = self.reader.start_time
        rate = self.opts.rate
        stop = self.stop_requested
        progress_s = 0.0 if self.opts.quiet else self.opts.progress_s
        next_progress = time.perf_counter() + progress_s if progress_s > 0 else float("inf")
        t0_wall: float | None = None
        t0_bag = start_ns
        clock_period = 1.0 / self.opts.clock_hz if self.opts.clock_hz else 0.0
        next_clock = 0.0
        stop_ns = (
            start_ns + int(self.opts.playback_duration_s * 1e9) if self.opts.playback_duration_s else None
        )
        publishers = self.publishers
        errors = self.timing_errors_s
        clock = time.perf_counter
        ids = [c.id for c in self.connections if c.id in publishers]
        if not ids:
            return 0
        feed = _Prefetch(self.reader, [c for c in self.connections if c.id in publishers], start_ns, stop_ns)
        feed.warm()
        # the objects alive now never need collecting: a full collection over them would stop
        # the publishing loop for milliseconds
        gc.freeze()
        n0 = self.published
        try:
            for batch in feed:
                for cid, ts, data in batch:
                    pub = publishers[cid]
                    if t0_wall is None:
                        t0_wall = clock()
                        t0_bag = ts
                        next_clock = t0_wall
                    target = t0_wall + (ts - t0_bag) * 1e-9 / rate
                    while self.clock_pub is not None and next_clock <= target:
                        if not _sleep_until(next_clock, stop=stop):
                            return self.published - n0
                        self._publish_clock(t0_bag + int((next_clock - t0_wall) * rate * 1e9))
                        next_clock += clock_period
                    if not _sleep_until(target, stop=stop):
                        return self.published - n0
                    errors.append(clock() - target)
                    pub.publish(data)
                    self.published += 1
                    self.bag_s = (ts - bag0) * 1e-9
                    if target >= next_progress:
                        self._say(f"  {self.progress()}")
                        next_progress = target + progress_s
                if not rclpy.ok(context=self.node.context):
                    break
        finally:
            feed.close()
            gc.unfreeze()
        return self.published - n0

    def play(self) -> int:
        """Play (looping if asked) until done or interrupted; returns messages published."""
        if self.opts.wait_for_subscribers_s > 0 and not self.wait_for_subscribers(
            self.opts.wait_for_subscribers_s
        ):
            self._say("warning: not every topic has a subscriber; playing anyway")
        if self.opts.delay_s > 0 and not _sleep_until(
            time.perf_counter() + self.opts.delay_s, stop=self.stop_requested
        ):
            return self.published
        while not self.stop_requested.is_set():
            self.play_once()
            if not self.opts.loop:
                break
        return self.published

    def close(self) -> None:
        self.reader.close()


def run_player(opts: PlayOptions, ros_args: Sequence[str] | None = None, node_name: str = "player") -> int:
    """Play a bag in this process; Ctrl-C/SIGTERM stops it after the message being sent
    (the counts printed are what was published)."""
    ctx = rclpy.Context()
    rclpy.init(
        args=list(ros_args) if ros_args else [], context=ctx, signal_handler_options=SignalHandlerOptions.NO
    )
    # a signal only asks to stop: raising in the middle of the publishing loop would lose
    # the count (or the message being sent)
    asked: list[int] = []
    player: Player | None = None

    def on_signal(signum: int, frame: Any) -> None:
        asked.append(signum)
        if player is not None:
            player.request_stop()

    old = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    node = rclpy.create_node(node_name, context=ctx, start_parameter_services=False)
    # the prefetch thread parses chunks holding the GIL: let the publishing loop have it
    # back within 0.5 ms instead of the default 5 ms when a message is due
    sys.setswitchinterval(0.0005)
    try:
        player = Player(node, opts)
        if asked:
            player.request_stop()
        player._say(f"Playing '{opts.bag}' at rate {opts.rate:g}" + (" (looping)" if opts.loop else ""))
        player.play()
        # let reliable subscribers acknowledge the last samples before we vanish
        for pub in set(player.publishers.values()):
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=1.0))
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        if player is not None:
            player.close()
            how = "stopped" if player.stop_requested.is_set() else "done"
            player._say(
                f"Published {player.published} messages ({how} at {player.bag_s:.1f} s of "
                f"{player.bag_duration_s:.1f} s of the bag); timing error at publish: "
                f"{timing_summary(player.timing_errors_s)}"
            )
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``player``: same options as `avalon bag play` (plus --ros-args)."""
    argv = list(sys.argv if argv is None else argv)
    cli = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index("--ros-args") :] if "--ros-args" in argv else None
    parser = argparse.ArgumentParser(prog="player", description="play a rosbag2 bag")
    add_play_arguments(parser)
    try:
        return run_player(options_from_args(parser.parse_args(cli)), ros_args)
    except CliError as exc:
        print(f"player: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
