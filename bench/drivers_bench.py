"""Driver benchmarks: end to end through a pty and the real driver process, and the pure core.

Run: `scripts/avalon bench` or, after `source scripts/env.sh`, `python -m bench.drivers_bench`
from the repo root (`python -m bench.drivers_bench ais` / `nmea` / `core` for one part).

End to end (the issue's definition; needs the built workspace):

* ``drivers.ais_sentences_per_s``: a raw pty; the installed ``ais_driver`` runs as its own
  process on the pty's slave side; this process writes real single-part AIS position
  reports (types 1/2/3/18 from the two SignalK nAIS captures, cycled) into the master side
  at a fixed offered rate for ``AVALON_BENCH_DRIVERS_WINDOW_S`` seconds (default 10) and
  counts the ``ais/report`` messages that arrive (raw subscription, EventsExecutor). The
  value is the highest offered rate of `RATES` at which every written sentence arrived,
  within 1 s after the last one (a backlog that takes longer means the driver does not
  keep up); one retry per rate against load spikes of the shared machine, and the ladder
  stops at the first rate that fails twice.
* ``drivers.nmea_sentences_per_s``: the same with the ``gps_driver`` and a multiplexed NMEA
  bus (signalk-gps.log GGA/GSA/GSV/RMC/VTG + 20,000 lines of signalk-plaka.log, 15 types,
  about a quarter of them published); every topic's count (gps/fix, gps/vel,
  wind/apparent, gps/water_speed, gps/heading) must equal what the core decodes from the
  written sentences (``one_fix_per_epoch:=false`` so a cycled log counts simply).

Loss is judged like on a real serial line: the device side emits on schedule into a
64 kB FIFO (`_Line`: slack for scheduling hiccups; a pty alone holds only ~20 kB, ~50 ms
of AIS at 7,500/s) that drains into the non-blocking pty master as fast as the pty takes
it; a sentence that does not fit the FIFO is lost (overrun), as on a UART. A driver that falls
behind therefore loses data instead of slowing the device down. When this (writing)
process itself is not scheduled for more than 20 ms, the device pauses for that long
instead of emitting the backlog as one burst (the offered rate holds over the time it
runs; the stalls are reported, and a step stalled for over 10 % of its window does not
count as lossless). The driver publishes reliable with a deep history
(``publisher_qos:=reliable``, the lossless configuration) and the listener subscribes with
the same QoS; ``AVALON_BENCH_DRIVERS_QOS=sensor`` measures the default best-effort
publishers instead (the listener then subscribes best effort, still with a deep queue).
Driver and listener run in a private ROS domain, localhost discovery,
under a private namespace; the driver process is always killed at the end.

Core only (no ROS, no port; an upper bound on the end-to-end rate):
``drivers.nmea_core_sentences_per_s`` and ``drivers.ais_core_sentences_per_s`` push the
real captures through framer -> parser -> dataclasses.
"""

from __future__ import annotations

import bisect
import collections
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from bench import ROOT
from bench.registry import benchmark

_DATA = ROOT / "tests" / "data"

_CHUNK = 1024  # bytes per feed, like a serial read of a busy port


def _rate(stream: bytes, make_decoder, feed, repeats: int) -> float:
    """Median framed sentences per second over ``repeats`` passes of ``stream``."""
    rates = []
    for _ in range(repeats):
        decoder = make_decoder()
        t0 = time.perf_counter()
        for i in range(0, len(stream), _CHUNK):
            feed(decoder, stream[i : i + _CHUNK], i)
        elapsed = time.perf_counter() - t0
        rates.append(decoder.counters.lines / elapsed)
    return statistics.median(rates)


def nmea_rate(repeats: int = 5) -> float:
    """Sentences/s through `NmeaDecoder` on signalk-gps.log (GGA/GSA/RMC/VTG) + 20k plaka lines.

    About half of these sentences are types the parser only counts (GSA, GSV, ZDA, DBT...),
    as on a real multiplexed bus; decoded ones cost a pynmeagps parse (~50 us) each.
    """
    from avalon_drivers.core.nmea import NmeaDecoder

    plaka = (_DATA / "nmea" / "signalk-plaka.log").read_bytes().split(b"\n")[:20_000]
    stream = (_DATA / "nmea" / "signalk-gps.log").read_bytes() + b"\n".join(plaka) + b"\n"
    return _rate(stream, NmeaDecoder, lambda d, chunk, i: d.feed(chunk), repeats)


def ais_rate(repeats: int = 5, copies: int = 8) -> float:
    """Sentences/s through `AisDecoder` on both SignalK AIS captures (types 1/3/5/8/18/24,
    multipart, own ship, proprietary lines), repeated ``copies`` times (~10k sentences)."""
    from avalon_drivers.core.ais import AisDecoder

    one = b"".join(
        (_DATA / "ais" / name).read_bytes()
        for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log")
    )
    stream = one * copies
    return _rate(stream, AisDecoder, lambda d, chunk, i: d.feed(chunk, i * 1e-4), repeats)


def fuzz_count(n_per_parser: int = 100_000) -> int:
    """Run the seeded fuzz inputs through framer+NMEA, framer+AIS and framer+IMU; return how
    many inputs ran (an exception escaping a core would abort the benchmark)."""
    import random

    from avalon_drivers.core.ais import AisParser
    from avalon_drivers.core.encode import encode_hdt, encode_vnymr
    from avalon_drivers.core.framing import LineFramer, read_chunks
    from avalon_drivers.core.fuzz import fuzz_inputs
    from avalon_drivers.core.imu import ImuParser
    from avalon_drivers.core.nmea import NmeaParser

    def framed(path: Path, limit: int) -> list[bytes]:
        framer = LineFramer(comment_prefix=b"#")
        return list(framer.feed_iter(read_chunks(str(path))))[:limit]

    nmea = framed(_DATA / "nmea" / "signalk-plaka.log", 3000) + framed(
        _DATA / "nmea" / "signalk-gps.log", 2000
    )
    ais = [
        s
        for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log", "gpsd-sample.aivdm")
        for s in framed(_DATA / "ais" / name, 10_000)
    ]
    rng = random.Random(3)
    imu = []
    for _ in range(200):
        yaw = rng.uniform(0, 6.28)
        imu += [encode_vnymr(yaw, 0.1, -0.1).rstrip(), encode_hdt(yaw).rstrip()]
    ais_parser = AisParser()
    runs = [
        (nmea, LineFramer(), NmeaParser().parse),
        (ais, LineFramer(), lambda s: ais_parser.parse(s, 0.0)),
        (imu, LineFramer(vectornav=True), ImuParser().parse),
    ]
    count = 0
    for seed, (corpus, framer, parse) in enumerate(runs):
        for data, _ in fuzz_inputs(corpus, n_per_parser, seed=1000 + seed):
            for sentence in framer.feed(data):
                parse(sentence)
            count += 1
    return count


# --- end to end: pty -> driver process -> topics ---------------------------------------

RATES = (2500, 5000, 7500, 10000, 12500, 15000, 20000)
WINDOW_ENV = "AVALON_BENCH_DRIVERS_WINDOW_S"
QOS_ENV = "AVALON_BENCH_DRIVERS_QOS"
_DRAIN_S = 1.0  # everything written must have arrived this long after the last write
_MAX_STALL_FRACTION = 0.1  # a step whose writer was stalled longer than this fraction is void
_TICK_S = 0.002  # writer period: a few sentences per write, like a busy device
LINE_BUFFER_BYTES = 64 * 1024  # see _Line
_STALL_S = 0.02  # a writer tick later than this is a stall of this process (see _offer)
_AIS_TOPICS = ("ais/report",)
_NMEA_TOPICS = ("gps/fix", "gps/vel", "wind/apparent", "gps/water_speed", "gps/heading")


def ais_bench_sentences() -> list[bytes]:
    """Single-part !AIVDM position reports (types 1/2/3/18) of the SignalK captures that the
    core decodes into exactly one contact report each, with CR LF."""
    from avalon_drivers.core.ais import AisDecoder

    out = []
    for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log"):
        for line in (_DATA / "ais" / name).read_bytes().splitlines():
            if not line.startswith(b"!AIVDM,1,1,"):
                continue
            reports = AisDecoder().feed(line + b"\r\n", 0.0)
            if len(reports) == 1 and reports[0].msg_type in (1, 2, 3, 18) and not reports[0].own_ship:
                out.append(line.strip() + b"\r\n")
    return out


def nmea_bench_sentences() -> tuple[list[bytes], list[dict[str, int]]]:
    """Valid sentences of signalk-gps.log + 20k plaka lines (CR LF), and per sentence the
    messages the gps_driver publishes for it, per topic (core decode, node's rules with
    ``one_fix_per_epoch`` off: magnetic-only headings are not published)."""
    from avalon_drivers.core.framing import LineFramer
    from avalon_drivers.core.nmea import Fix, Heading, NmeaParser, Velocity, WaterSpeed, Wind

    plaka = (_DATA / "nmea" / "signalk-plaka.log").read_bytes().split(b"\n")[:20_000]
    stream = (_DATA / "nmea" / "signalk-gps.log").read_bytes() + b"\n".join(plaka) + b"\n"
    framer, parser = LineFramer(), NmeaParser()
    sentences, outputs = [], []
    for s in framer.feed(stream) + framer.flush():
        per: dict[str, int] = {}
        for sample in parser.parse(s):
            topic = {
                Fix: "gps/fix",
                Velocity: "gps/vel",
                Wind: "wind/apparent",
                WaterSpeed: "gps/water_speed",
            }.get(type(sample))
            if isinstance(sample, Heading):
                topic = "gps/heading" if sample.reference == "T" else None
            if topic is not None:
                per[topic] = per.get(topic, 0) + 1
        sentences.append(s + b"\r\n")
        outputs.append(per)
    return sentences, outputs


class _Cycle:
    """The sentence list repeated forever: bytes of sentences [i, j), and expected counts."""

    def __init__(
        self, sentences: list[bytes], outputs: list[dict[str, int]], topics: tuple[str, ...]
    ) -> None:
        self.n = len(sentences)
        self.data = b"".join(sentences)
        self.offsets = [0]
        for s in sentences:
            self.offsets.append(self.offsets[-1] + len(s))
        self.expected_prefix = {t: [0] for t in topics}
        for per in outputs:
            for t in topics:
                self.expected_prefix[t].append(self.expected_prefix[t][-1] + per.get(t, 0))

    def offset(self, i: int) -> int:
        """Byte offset of sentence ``i`` in the endless stream."""
        q, r = divmod(i, self.n)
        return q * len(self.data) + self.offsets[r]

    def chunk(self, i: int, j: int) -> bytes:
        """Bytes of sentences i .. j-1."""
        a, b = self.offset(i), self.offset(j)
        size = len(self.data)
        out = bytearray()
        while a < b:
            start = a % size
            take = min(b - a, size - start)
            out += self.data[start : start + take]
            a += take
        return bytes(out)

    def complete(self, i: int, nbytes: int) -> int:
        """How many whole sentences from ``i`` fit in ``nbytes`` bytes."""
        target = self.offset(i) + nbytes
        q, r = divmod(target, len(self.data))
        k = q * self.n + bisect.bisect_right(self.offsets, r) - 1
        return k - i

    def expected(self, topic: str, i: int) -> int:
        """Messages on ``topic`` for the first ``i`` sentences."""
        q, r = divmod(i, self.n)
        prefix = self.expected_prefix[topic]
        return q * prefix[-1] + prefix[r]


class _Listener:
    """Raw subscriptions counting messages per topic, spun by an EventsExecutor in a thread."""

    def __init__(self, domain_id: int, namespace: str, topics: dict[str, type], reliable: bool) -> None:
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        from avalon_common.ros.qos import SENSOR

        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(args=[], context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node(
            "drivers_bench_listener", namespace=namespace, context=self.ctx, start_parameter_services=False
        )
        # Deep history either way: the listener's queue must not be what loses messages.
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=50_000,
            reliability=ReliabilityPolicy.RELIABLE if reliable else SENSOR.reliability,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.counts = {t: 0 for t in topics}
        self.last_raw: dict[str, bytes] = {}
        self.subs = {
            t: self.node.create_subscription(cls, t, self._counter(t), qos, raw=True)
            for t, cls in topics.items()
        }
        self.ex = EventsExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="bench-listener", daemon=True)
        self._thread.start()

    def _counter(self, topic: str) -> Callable[[bytes], None]:
        counts, last = self.counts, self.last_raw

        def on_message(raw: bytes) -> None:
            counts[topic] += 1
            last[topic] = raw

        return on_message

    def _spin(self) -> None:
        while not self._stop.is_set() and self.ctx.ok():
            self.ex.spin_once(timeout_sec=0.05)

    def matched(self) -> bool:
        """Every subscription sees a publisher."""
        return all(s.get_publisher_count() > 0 for s in self.subs.values())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def _quiesce(listener: _Listener, quiet_s: float = 0.5, timeout_s: float = 30.0) -> None:
    """Wait until no message arrived for ``quiet_s`` (the driver's backlog is out)."""
    end = time.monotonic() + timeout_s
    last = dict(listener.counts)
    quiet_since = time.monotonic()
    while time.monotonic() < end:
        time.sleep(0.05)
        now = dict(listener.counts)
        if now != last:
            last, quiet_since = now, time.monotonic()
        elif time.monotonic() - quiet_since >= quiet_s:
            return


@dataclass
class StepResult:
    """One offered rate: what was written, lost at the pty, expected and received."""

    rate: float
    offered: int
    written: int
    overrun: int
    achieved_per_s: float
    expected: dict[str, int]
    received: dict[str, int]
    drain_s: float
    driver_cpu: float  # CPU seconds per second of the driver process while writing (1 = one core)
    bench_cpu: float  # same for this process (writer + listener)
    writer_stall_s: float  # time this process was not scheduled while writing (schedule shifted)

    @property
    def writer_starved(self) -> bool:
        """This process was not scheduled for too long to judge the driver."""
        return self.writer_stall_s > _MAX_STALL_FRACTION * self.offered / self.rate

    @property
    def lossless(self) -> bool:
        """No overrun, every expected message arrived in time (no more), the rate was kept
        and the writer ran."""
        return (
            self.overrun == 0
            and self.received == self.expected
            and not self.writer_starved
            and self.achieved_per_s >= 0.97 * self.rate
        )


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (Linux /proc), NaN if unknown."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


class _Line:
    """The device side of the serial line: sentences join a bounded FIFO on schedule and go
    into the pty master as fast as it takes them; what does not fit the FIFO is lost.

    The FIFO (`LINE_BUFFER_BYTES`, ~170 ms of AIS at 7,500/s) is slack for the scheduling
    hiccups of a shared machine: a pty alone holds ~20 kB (~50 ms). Whole sentences are
    kept or dropped, so the counts stay exact.
    """

    def __init__(self, master: int, cycle: _Cycle, start: int, topics: list[str]) -> None:
        self.master, self.cycle = master, cycle
        self.next = start  # next sentence to enqueue
        self.runs: collections.deque[list[int]] = collections.deque()  # [first, end) sentence runs
        self.head_bytes = 0  # bytes of runs[0][0] already in the pty
        self.queued_bytes = 0
        self.written = self.overrun = 0
        self.expected = {t: 0 for t in topics}

    def enqueue(self, count: int) -> None:
        """The device emits the next ``count`` sentences."""
        i, cycle = self.next, self.cycle
        room = LINE_BUFFER_BYTES - self.queued_bytes
        size = cycle.offset(i + count) - cycle.offset(i)
        fit = count if size <= room else cycle.complete(i, room)
        if fit:
            if self.runs and self.runs[-1][1] == i:
                self.runs[-1][1] = i + fit
            else:
                self.runs.append([i, i + fit])
            self.queued_bytes += cycle.offset(i + fit) - cycle.offset(i)
            for t in self.expected:
                self.expected[t] += cycle.expected(t, i + fit) - cycle.expected(t, i)
        self.overrun += count - fit
        self.next = i + count

    def pump(self) -> None:
        """Move queued bytes into the pty until it is full or the FIFO empty."""
        cycle = self.cycle
        while self.runs:
            first, end = self.runs[0]
            data = cycle.chunk(first, end)[self.head_bytes :]
            try:
                n = os.write(self.master, data)
            except BlockingIOError:
                return
            self.queued_bytes -= n
            if n == len(data):
                self.written += end - first
                self.runs.popleft()
                self.head_bytes = 0
                continue
            done = cycle.complete(first, self.head_bytes + n)
            self.written += done
            self.runs[0][0] = first + done
            self.head_bytes = self.head_bytes + n - (cycle.offset(first + done) - cycle.offset(first))
            return


def _offer(
    master: int, cycle: _Cycle, start: int, rate: float, window_s: float, listener: _Listener, driver_pid: int
) -> StepResult:
    """Emit ``rate`` sentences/s for ``window_s`` from sentence index ``start``."""
    from rosutil import wait_until  # imports rclpy: only the ROS benchmarks need it

    offered = int(rate * window_s)
    cpu0, own0 = _cpu_s(driver_pid), time.process_time()
    base = dict(listener.counts)
    line = _Line(master, cycle, start, list(listener.counts))
    t0 = last = time.perf_counter()
    done = 0
    stalled = 0.0
    while done < offered:
        now = time.perf_counter()
        if now - last > _STALL_S:
            # This process was not scheduled: the device pauses rather than bursting the
            # backlog at once, so the driver is not blamed for the writer's own stall.
            t0 += now - last - _TICK_S
            stalled += now - last - _TICK_S
        last = now
        due = min(offered, int((now - t0) * rate) + 1)
        if due > done:
            line.enqueue(due - done)
            done = due
        line.pump()
        time.sleep(_TICK_S)
    flush_end = time.perf_counter() + _DRAIN_S
    while line.runs and time.perf_counter() < flush_end:
        line.pump()
        time.sleep(_TICK_S)
    elapsed = time.perf_counter() - t0  # without the writer's stalls
    achieved = line.written / elapsed
    driver_cpu = (_cpu_s(driver_pid) - cpu0) / (elapsed + stalled)
    bench_cpu = (time.process_time() - own0) / (elapsed + stalled)
    t_end = time.monotonic()
    expected = line.expected
    got = lambda: {t: listener.counts[t] - base[t] for t in base}  # noqa: E731
    wait_until(lambda: all(got()[t] >= expected[t] for t in expected), _DRAIN_S, 0.01)
    drain = time.monotonic() - t_end
    time.sleep(0.2)  # anything extra (duplicates) would show now
    overrun = line.overrun + sum(end - first for first, end in line.runs)  # never left the FIFO
    return StepResult(
        rate, offered, line.written, overrun, achieved, expected, got(), drain, driver_cpu, bench_cpu, stalled
    )


def e2e_lossless_rate(
    kind: str,
    rates: tuple[int, ...] = RATES,
    window_s: float | None = None,
    reliable: bool | None = None,
    verbose: bool = True,
) -> tuple[float, list[StepResult]]:
    """Highest offered rate (sentences/s) of ``rates`` that ``kind`` ('ais' or 'nmea') carried
    from a pty to its topics without loss; and every step's result. See module docstring."""
    from rosutil import wait_until

    window = float(window_s if window_s is not None else os.environ.get(WINDOW_ENV, "10"))
    if reliable is None:
        reliable = os.environ.get(QOS_ENV, "reliable") != "sensor"
    if kind == "ais":
        from avalon_msgs.msg import AisReport

        sentences = ais_bench_sentences()
        outputs = [{"ais/report": 1}] * len(sentences)
        topics: dict[str, type] = {"ais/report": AisReport}
        exe, params = "ais_driver", []
    elif kind == "nmea":
        from geometry_msgs.msg import TwistStamped
        from sensor_msgs.msg import Imu, NavSatFix

        from avalon_msgs.msg import Wind

        sentences, outputs = nmea_bench_sentences()
        topics = {
            "gps/fix": NavSatFix,
            "gps/vel": TwistStamped,
            "wind/apparent": Wind,
            "gps/water_speed": TwistStamped,
            "gps/heading": Imu,
        }
        exe, params = "gps_driver", ["one_fix_per_epoch:=false"]
    else:
        raise ValueError(f"kind must be 'ais' or 'nmea', got {kind!r}")
    cycle = _Cycle(sentences, outputs, tuple(topics))
    domain_id = 160 + os.getpid() % 60  # private: never see a running stack or other sessions
    namespace = f"/drivers_bench_{os.getpid()}"
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    os.set_blocking(master, False)
    log = tempfile.NamedTemporaryFile(prefix=f"drivers-bench-{kind}-", suffix=".log", delete=False)
    argv = [
        str(ROOT / "install" / "avalon_drivers" / "lib" / "avalon_drivers" / exe),
        "--ros-args",
        "-r",
        f"__ns:={namespace}",
        "-p",
        f"port:={os.ttyname(slave)}",
        "-p",
        "diagnostics_period_s:=1.0",
    ]
    if reliable:
        argv += ["-p", "publisher_qos:=reliable", "-p", "publisher_depth:=50000"]
    for p in params:
        argv += ["-p", p]
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, env=env)
    listener: _Listener | None = None
    results: list[StepResult] = []
    best = 0.0
    say = (lambda m: print(m, file=sys.stderr, flush=True)) if verbose else (lambda m: None)
    try:
        listener = _Listener(domain_id, namespace, topics, reliable)
        if not wait_until(listener.matched, 30.0, 0.05):
            raise RuntimeError(f"{exe} did not appear on the graph within 30 s (log: {log.name})")
        # Warm up: a sentence that yields a message, until one arrives (port open, data path live).
        first = next(i for i, per in enumerate(outputs) if per)
        probe = next(t for t in topics if outputs[first].get(t))
        before = listener.counts[probe]
        end = time.monotonic() + 20.0
        while listener.counts[probe] == before:
            if time.monotonic() > end or proc.poll() is not None:
                raise RuntimeError(f"no {probe} from {exe} within 20 s (log: {log.name})")
            os.write(master, sentences[first])
            time.sleep(0.1)
        time.sleep(0.5)
        index = 0
        for rate in rates:
            ok = False
            for _attempt in range(2):  # one retry: the shared machine has load spikes of seconds
                r = _offer(master, cycle, index, float(rate), window, listener, proc.pid)
                index += r.offered
                results.append(r)
                say(
                    f"  {kind} {rate}/s (achieved {r.achieved_per_s:.0f}/s, writer stalls "
                    f"{r.writer_stall_s:.2f} s): written {r.written}, "
                    f"overrun {r.overrun}, received {sum(r.received.values())}/{sum(r.expected.values())} "
                    f"{'' if r.lossless else r.received} drain {r.drain_s:.2f} s, cpu driver "
                    f"{r.driver_cpu:.2f} bench {r.bench_cpu:.2f}, load {os.getloadavg()[0]:.1f}: "
                    f"{'ok' if r.lossless else 'writer starved' if r.writer_starved else 'LOSS'}"
                )
                ok = r.lossless
                if ok:
                    break
                _quiesce(listener)  # a backlog must not count in the retry
            if not ok:
                break
            best = float(rate)
    finally:
        if listener is not None:
            listener.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(5.0)
        os.close(master)
        os.close(slave)
        log.close()
        if best > 0.0:
            os.unlink(log.name)
        else:
            say(f"  {exe} log kept: {log.name}")
    return best, results


@benchmark("drivers.ais_sentences_per_s", unit="sentences/s", goal=">= 7500")
def ais_sentences_per_s() -> float:
    """pty -> ais_driver process -> ais/report, highest lossless offered rate; see module docstring."""
    return e2e_lossless_rate("ais")[0]


@benchmark("drivers.nmea_sentences_per_s", unit="sentences/s")
def nmea_sentences_per_s() -> float:
    """pty -> gps_driver process -> gps/fix etc., highest lossless offered rate; see module docstring."""
    return e2e_lossless_rate("nmea")[0]


@benchmark("drivers.nmea_core_sentences_per_s", unit="sentences/s")
def nmea_core_sentences_per_s() -> float:
    """Core NMEA rate (framer + pynmeagps parser), median of 5 passes; see module docstring."""
    return nmea_rate()


@benchmark("drivers.ais_core_sentences_per_s", unit="sentences/s")
def ais_core_sentences_per_s() -> float:
    """Core AIS rate (framer + pyais + reassembly), median of 5 passes; see module docstring."""
    return ais_rate()


@benchmark("drivers.fuzz_inputs", unit="inputs", goal=">= 300000")
def fuzz_inputs_run() -> float:
    """Fuzzed inputs run with no exception escaping (100k + pristine per parser, 3 parsers)."""
    return float(fuzz_count())


if __name__ == "__main__":
    parts = sys.argv[1:] or ["ais", "nmea", "core"]
    if "ais" in parts:
        print(f"drivers.ais_sentences_per_s        {e2e_lossless_rate('ais')[0]:.0f}", flush=True)
    if "nmea" in parts:
        print(f"drivers.nmea_sentences_per_s       {e2e_lossless_rate('nmea')[0]:.0f}", flush=True)
    if "core" in parts:
        print(f"drivers.nmea_core_sentences_per_s  {nmea_rate():.0f}")
        print(f"drivers.ais_core_sentences_per_s   {ais_rate():.0f}")
        t0 = time.perf_counter()
        n = fuzz_count()
        print(f"drivers.fuzz_inputs                {n} ({time.perf_counter() - t0:.1f} s)")
