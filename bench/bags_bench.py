"""Bag recorder and player benchmarks (need the built workspace: `source scripts/env.sh`).

Run: `scripts/avalon bench` or `python -m bench.bags_bench` from the repo root.

* ``bags.record_msgs_per_s_lossless``: the recorder and a publisher run as two separate
  processes (as in a launch). The publisher sends small messages (std_msgs/UInt64 carrying
  its own counter 0..N-1; reliable, keep last one second of messages) from a steady 5 ms
  timer in batches, for ``AVALON_BENCH_RECORD_WINDOW_S`` seconds per rate (default 10; the
  issue's full measurement is 60). The recorder is stopped with SIGINT, the bag is read back
  with rosbags and loss is counted exactly: N minus the distinct counters in the bag. The
  value is the highest rate of ``RATES`` with zero loss that the publisher also achieved
  (>= 97 %); one retry per rate against load spikes of the shared machine.
* ``bags.record_cpu_s_per_10k_msgs``: the recorder's CPU seconds (user + system, from
  /proc) per 10,000 messages while recording 1,000 msg/s for 10 s, about the rate of the
  ``sim`` profile.
* ``bags.play_timing_error_ms_p99``: a 10 s bag (100 Hz measured topic, 10 Hz, and 1 kHz
  of 400-byte arrays, about 6 MCAP chunks, like a recorded run) is played by `avalon bag
  play` (separate process); measured at the subscriber: each arrival's DDS reception time
  (``received_timestamp``) of the 100 Hz topic minus its recorded time, less the median of
  that difference (the constant start offset and latency); the value is the 99th
  percentile of |error| in ms, median over 3 plays. The player's own publish-time error is
  printed too.
* ``bags.mcap_write_us_per_msg`` / ``bags.mcap_lib_write_us_per_msg`` /
  ``bags.mcap_lib_write_ratio``: the recorder's MCAP writer (``McapStream``) against the
  `mcap` library's ``Writer`` on the same messages in the same run: ``MCAP_MSGS`` messages
  (a 100 Hz counter, a 10 Hz counter and 400-byte arrays at 1 kHz, as in the playback bag)
  into an uncompressed file with 768 KiB chunks, from open to close (chunks, indexes,
  summary, footer included); CPU µs per message (this process's time, so the load of a
  shared machine counts less than in wall time), median of ``MCAP_REPEATS`` rounds that
  run the two writers alternately; the ratio is the library's time over ours. Measured
  once for the three rows.
"""

from __future__ import annotations

import functools
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import ROOT
from bench.registry import benchmark

RATES = (2000, 5000, 8000, 12000, 16000, 20000, 25000)
BATCH_PERIOD_S = 0.005
TOPIC = "/bench/count"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))  # private: never see a running stack
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT), str(ROOT / "src" / "avalon_tools"), env.get("PYTHONPATH", "")]
    )
    return env


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _stop(p: subprocess.Popen, timeout_s: float = 30.0) -> None:
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)


# --- recording ----------------------------------------------------------------------------------


def publish_main(topic: str, rate: float, window_s: float, recorder_pid: int) -> dict[str, float]:
    """The publisher process: ``rate * window_s`` UInt64 counters on ``topic``, in batches
    every 5 ms on a steady schedule (a late batch catches up). Returns what it sent and the
    recorder's CPU seconds over the window."""
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import UInt64

    rclpy.init()
    node = rclpy.create_node("bag_bench_pub", start_parameter_services=False)
    depth = max(1000, int(rate))  # one second of messages: a reliable writer keeps what is not acked yet
    pub = node.create_publisher(
        UInt64,
        topic,
        QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE),
    )
    deadline = time.monotonic() + 60.0
    while pub.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            raise SystemExit("the recorder never subscribed")
        time.sleep(0.01)
    time.sleep(0.5)
    count = int(rate * window_s)
    msg = UInt64()
    cpu0 = _cpu_s(recorder_pid)
    t0 = time.perf_counter()
    i = k = 0
    while i < count:
        k += 1
        due = min(count, int((time.perf_counter() - t0) * rate) + 1)
        while i < due:
            msg.data = i
            pub.publish(serialize_message(msg))
            i += 1
        d = t0 + k * BATCH_PERIOD_S - time.perf_counter()
        if d > 0:
            time.sleep(d)
    elapsed = time.perf_counter() - t0
    acked = pub.wait_for_all_acked(Duration(seconds=20.0))
    cpu = _cpu_s(recorder_pid) - cpu0
    node.destroy_node()
    rclpy.shutdown()
    return {"count": count, "achieved": count / elapsed, "acked": bool(acked), "recorder_cpu_s": cpu}


def _bag_counters(bag: Path, topic: str) -> list[int]:
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        conns = [c for c in r.connections if c.topic == topic]
        return (
            [int.from_bytes(d[4:12], "little") for _, _, d in r.messages(connections=conns)] if conns else []
        )


def _gaps(seen: set[int], count: int, rate: float, limit: int = 8) -> list[tuple[float, int]]:
    """The first runs of missing counters as (publish time s, length)."""
    out: list[tuple[float, int]] = []
    i = 0
    while i < count and len(out) < limit:
        if i in seen:
            i += 1
            continue
        j = i
        while j < count and j not in seen:
            j += 1
        out.append((round(i / rate, 2), j - i))
        i = j
    return out


def record_run(rate: float, window_s: float) -> dict[str, float]:
    """One recording: fresh recorder and publisher processes; loss counted in the bag."""
    env = _env()
    tmp = Path(tempfile.mkdtemp(prefix="avalon-bag-bench-"))
    bag = tmp / "bag"
    log = tmp / "recorder.log"
    with open(log, "wb") as out_f:
        rec = subprocess.Popen(
            [sys.executable, "-m", "avalon_tools.nodes.recorder", TOPIC, "-o", str(bag)],
            env=env,
            start_new_session=True,
            stdout=out_f,
            stderr=subprocess.STDOUT,
        )
    try:
        pub = subprocess.run(
            [
                sys.executable,
                "-m",
                "bench.bags_bench",
                "--publish",
                TOPIC,
                str(rate),
                str(window_s),
                str(rec.pid),
            ],
            env=env,
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=window_s * 3 + 120,
        )
        if pub.returncode != 0:
            raise RuntimeError(f"bench publisher failed: {pub.stderr.strip()[-500:]}")
        out = json.loads(pub.stdout.strip().splitlines()[-1])
        _stop(rec)
        if rec.returncode != 0:
            raise RuntimeError(f"recorder exited with {rec.returncode}")
        got = _bag_counters(bag, TOPIC)
        count = int(out["count"])
        out["recorded"] = len(got)
        seen = {v for v in got if 0 <= v < count}
        out["lost"] = count - len(seen)
        out["gaps"] = _gaps(seen, count, rate)
        m = re.search(r"Recorded \d+ messages .*\((.*)\)", log.read_text())
        out["loop"] = m.group(1) if m else ""
    finally:
        _stop(rec)
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def record_lossless_rate(window_s: float | None = None, rates: tuple[int, ...] = RATES) -> float:
    """Highest tried rate (msg/s) recorded without loss over ``window_s`` per rate."""
    window = float(window_s if window_s is not None else os.environ.get("AVALON_BENCH_RECORD_WINDOW_S", "10"))
    best = 0.0
    for rate in rates:
        ok = False
        for _attempt in range(2):  # one retry: the shared machine has load spikes of seconds
            r = record_run(rate, window)
            per10k = r["recorder_cpu_s"] / max(1, r["count"]) * 1e4
            print(
                f"  rate {rate}/s for {window:g} s (achieved {r['achieved']:.0f}/s): lost {r['lost']} of "
                f"{r['count']}; recorder CPU {r['recorder_cpu_s']:.2f} s = {per10k:.3f} s/10k msgs; "
                f"load {os.getloadavg()[0]:.1f}"
                + (f"; gaps (s, n) {r['gaps']}; {r['loop']}" if r["lost"] else ""),
                file=sys.stderr,
            )
            ok = r["lost"] == 0 and r["achieved"] >= 0.97 * rate
            if ok:
                break
        if not ok:
            break
        best = float(rate)
    return best


def record_cpu_per_10k(rate: float = 1000.0, window_s: float = 10.0) -> float:
    """Recorder CPU seconds per 10,000 messages at ``rate`` (median of 3 runs)."""
    vals = []
    for _ in range(3):
        r = record_run(rate, window_s)
        if r["lost"]:
            print(f"  warning: {r['lost']} messages lost at {rate}/s", file=sys.stderr)
        vals.append(r["recorder_cpu_s"] / r["count"] * 1e4)
    print(f"  recorder CPU at {rate:g}/s: {', '.join(f'{v:.3f}' for v in vals)} s/10k msgs", file=sys.stderr)
    return statistics.median(vals)


# --- playback -----------------------------------------------------------------------------------

PLAY_S = 10.0
BULK_HZ = 1000
BULK_BYTES = 400


def _play_bag(bag: Path) -> int:
    """PLAY_S s of 100 Hz on /pb/fast (counter i, recorded at i * 10 ms), 10 Hz on /pb/slow and
    BULK_HZ of BULK_BYTES-byte arrays on /pb/bulk: several MCAP chunks, like a recorded run,
    so reading the bag happens during the play. Returns the number of /pb/fast messages."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import UInt8MultiArray, UInt64

    from avalon_common.core.typestore import TypeRegistry, class_type_name
    from avalon_tools.core.bagio import BagWriter, make_qos

    reg = TypeRegistry()
    d = reg.definition(class_type_name(UInt64), cls=UInt64)
    w = BagWriter(bag)
    qos = [make_qos("reliable", "volatile", 10)]
    fast = w.add_topic("/pb/fast", d, qos)
    slow = w.add_topic("/pb/slow", d, qos)
    bulk = w.add_topic("/pb/bulk", reg.definition(class_type_name(UInt8MultiArray), cls=UInt8MultiArray), qos)
    payload = serialize_message(UInt8MultiArray(data=bytes(BULK_BYTES)))
    t0 = 1_800_000_000 * 10**9
    n = int(PLAY_S * 100)
    per_tick = BULK_HZ // 100
    for i in range(n):
        w.write(fast, t0 + i * 10_000_000, serialize_message(UInt64(data=i)))
        if i % 10 == 0:
            w.write(slow, t0 + i * 10_000_000 + 1, serialize_message(UInt64(data=i)))
        for k in range(per_tick):
            w.write(bulk, t0 + i * 10_000_000 + 2 + k * (10_000_000 // per_tick), payload)
    w.close()
    return n


def play_timing_errors_ms(repeats: int = 3) -> tuple[list[float], list[str]]:
    """Per play: p99 |error| (ms) at the subscriber, and the player's publish-time summary."""
    import numpy as np
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import UInt8MultiArray, UInt64

    env = _env()
    tmp = Path(tempfile.mkdtemp(prefix="avalon-play-bench-"))
    bag = tmp / "bag"
    n = _play_bag(bag)
    p99s: list[float] = []
    publish_side: list[str] = []
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = rclpy.create_node("play_bench_sub", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        for _ in range(repeats):
            rx: list[tuple[int, int]] = []
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            # DDS reception stamps: the subscriber's own executor latency is not counted
            subs = [
                node.create_subscription(
                    UInt64,
                    "/pb/fast",
                    lambda m, info, rx=rx: rx.append((int(info["received_timestamp"]), m.data)),
                    qos,
                ),
                node.create_subscription(UInt64, "/pb/slow", lambda m, info: None, qos),
                node.create_subscription(UInt8MultiArray, "/pb/bulk", lambda m: None, qos, raw=True),
            ]
            p = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "avalon_tools.cli",
                    "bag",
                    "play",
                    str(bag),
                    "--wait-for-subscribers",
                    "30",
                ],
                env=env,
                start_new_session=True,
                stdout=subprocess.PIPE,
                text=True,
            )
            try:
                end = time.monotonic() + 90.0
                while p.poll() is None and time.monotonic() < end:
                    ex.spin_once(timeout_sec=0.02)
                grace = time.monotonic() + 2.0  # stragglers after the player exited
                while len(rx) < n and time.monotonic() < grace:
                    ex.spin_once(timeout_sec=0.02)
                out = p.communicate(timeout=30)[0] if p.poll() is not None else ""
            finally:
                _stop(p)
            for s in subs:
                node.destroy_subscription(s)
            if len(rx) < 0.9 * n:
                raise RuntimeError(f"only {len(rx)} of {n} played messages arrived")
            arr = np.array([t for t, _ in rx], dtype=np.float64) * 1e-9
            rec = np.array([v for _, v in rx], dtype=np.float64) * 0.01
            err = (arr - rec) - np.median(arr - rec)
            p99s.append(float(np.percentile(np.abs(err), 99) * 1e3))
            m = re.search(r"timing error at publish: (.*)", out or "")
            publish_side.append(m.group(1) if m else "?")
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        shutil.rmtree(tmp, ignore_errors=True)
    return p99s, publish_side


def play_timing_error_p99_ms(repeats: int = 3) -> float:
    """p99 |arrival - recorded| timing error (ms) of `avalon bag play`, median over plays."""
    p99s, publish_side = play_timing_errors_ms(repeats)
    for v, s in zip(p99s, publish_side, strict=False):
        print(
            f"  play: p99 {v:.2f} ms at the subscriber; at publish {s}; load {os.getloadavg()[0]:.1f}",
            file=sys.stderr,
        )
    return statistics.median(p99s)


# --- MCAP writer cost -------------------------------------------------------------------------------

MCAP_MSGS = 22_000
MCAP_REPEATS = 7
MCAP_CHUNK = 768 * 1024


def _mcap_messages() -> tuple[list[tuple[str, str, bytes]], list[tuple[int, int, bytes]]]:
    """(topic, type, ros2msg definition) per channel 1..3, and (channel, log time ns, CDR) messages:
    the playback bag's mix (counter at 100 Hz and 10 Hz, 400-byte arrays at 1 kHz)."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import UInt8MultiArray, UInt64

    from avalon_common.core.typestore import TypeRegistry, class_type_name

    reg = TypeRegistry()
    defs = [reg.definition(class_type_name(c), cls=c) for c in (UInt64, UInt64, UInt8MultiArray)]
    channels = [
        (t, d.msgtype, d.msgdef) for t, d in zip(("/pb/fast", "/pb/slow", "/pb/bulk"), defs, strict=True)
    ]
    payload = serialize_message(UInt8MultiArray(data=bytes(BULK_BYTES)))
    t0 = 1_800_000_000 * 10**9
    msgs: list[tuple[int, int, bytes]] = []
    i = 0
    while len(msgs) < MCAP_MSGS:
        msgs.append((1, t0 + i * 10_000_000, serialize_message(UInt64(data=i))))
        if i % 10 == 0:
            msgs.append((2, t0 + i * 10_000_000 + 1, serialize_message(UInt64(data=i))))
        msgs += [(3, t0 + i * 10_000_000 + 2 + k * 1_000_000, payload) for k in range(10)]
        i += 1
    return channels, msgs[:MCAP_MSGS]


def _write_ours(
    path: Path, channels: list[tuple[str, str, bytes]], msgs: list[tuple[int, int, bytes]]
) -> float:
    from avalon_tools.core.bagio.mcapwrite import McapStream

    t0 = time.process_time()
    w = McapStream(path, chunk_size=MCAP_CHUNK)
    for cid, (topic, msgtype, msgdef) in enumerate(channels, 1):
        w.add_schema(cid, msgtype, "ros2msg", msgdef.encode())
        w.add_channel(cid, cid, topic, "cdr", {})
    seq = dict.fromkeys(range(1, len(channels) + 1), 0)
    for cid, ts, data in msgs:
        seq[cid] += 1
        w.write(cid, ts, data, seq[cid])
    w.close()
    return time.process_time() - t0


def _write_lib(
    path: Path, channels: list[tuple[str, str, bytes]], msgs: list[tuple[int, int, bytes]]
) -> float:
    from mcap.writer import CompressionType, Writer

    t0 = time.process_time()
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=MCAP_CHUNK, compression=CompressionType.NONE)
        w.start(profile="ros2", library="bench")
        ids = {}
        for cid, (topic, msgtype, msgdef) in enumerate(channels, 1):
            sid = w.register_schema(msgtype, "ros2msg", msgdef.encode())
            ids[cid] = w.register_channel(topic, "cdr", sid, {})
        seq = dict.fromkeys(ids, 0)
        for cid, ts, data in msgs:
            seq[cid] += 1
            w.add_message(ids[cid], ts, data, ts, seq[cid])
        w.finish()
    return time.process_time() - t0


@functools.cache
def mcap_write_cost() -> dict[str, float]:
    """CPU µs per message of our writer and of the mcap library's (medians), and lib / ours; both
    files are read back with the mcap library and must hold every message."""
    from mcap.reader import make_reader

    channels, msgs = _mcap_messages()
    ours: list[float] = []
    lib: list[float] = []
    with tempfile.TemporaryDirectory(prefix="avalon-mcap-bench-") as tmp:
        for r in range(MCAP_REPEATS):
            a, b = Path(tmp) / f"ours{r}.mcap", Path(tmp) / f"lib{r}.mcap"
            ours.append(_write_ours(a, channels, msgs))
            lib.append(_write_lib(b, channels, msgs))
            for p in (a, b):
                with open(p, "rb") as f:
                    stats = make_reader(f).get_summary().statistics
                if stats.message_count != len(msgs):
                    raise RuntimeError(f"{p.name} holds {stats.message_count} of {len(msgs)} messages")
                p.unlink()
    us_ours = statistics.median(ours) / len(msgs) * 1e6
    us_lib = statistics.median(lib) / len(msgs) * 1e6
    print(
        f"  MCAP write: ours {us_ours:.2f} µs/msg, mcap library {us_lib:.2f} µs/msg "
        f"({us_lib / us_ours:.1f}x); {len(msgs)} msgs x {MCAP_REPEATS}; load {os.getloadavg()[0]:.1f}",
        file=sys.stderr,
    )
    return {"ours": us_ours, "lib": us_lib, "ratio": us_lib / us_ours}


@benchmark("bags.mcap_write_us_per_msg", unit="us", goal="(the recorder's writer)")
def mcap_write_us_per_msg() -> float:
    return mcap_write_cost()["ours"]


@benchmark("bags.mcap_lib_write_us_per_msg", unit="us", goal="(peer: the mcap library's Writer)")
def mcap_lib_write_us_per_msg() -> float:
    return mcap_write_cost()["lib"]


@benchmark("bags.mcap_lib_write_ratio", unit="ratio", goal="(library / ours, same run)")
def mcap_lib_write_ratio() -> float:
    return mcap_write_cost()["ratio"]


@benchmark("bags.record_msgs_per_s_lossless", unit="msg/s", goal=">= 5000")
def record_msgs_per_s_lossless() -> float:
    return record_lossless_rate()


@benchmark("bags.record_cpu_s_per_10k_msgs", unit="s", goal="")
def record_cpu_s_per_10k_msgs() -> float:
    return record_cpu_per_10k()


@benchmark("bags.play_timing_error_ms_p99", unit="ms", goal="<= 5")
def play_timing_error_ms_p99() -> float:
    return play_timing_error_p99_ms()


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "--publish":
        print(json.dumps(publish_main(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]))))
        raise SystemExit(0)
    print(f"bags.play_timing_error_ms_p99 = {play_timing_error_ms_p99():.2f} ms")
    print(f"bags.record_cpu_s_per_10k_msgs = {record_cpu_s_per_10k_msgs():.3f} s")
    print(f"bags.record_msgs_per_s_lossless = {record_msgs_per_s_lossless():.0f} msg/s")
