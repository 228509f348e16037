"""Bags: writer/reader round trips, split, repair after kill -9, recording live publishers,
playback timing, QoS, /clock, remapping, and one-line errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from avalon_common.core.typestore import TypeRegistry, class_type_name, deserialize_lenient
from avalon_common.ros.qos import COMMAND, LATCHED, SENSOR
from avalon_tools.core.bagio import (
    BagError,
    BagWriter,
    check_bag_dir,
    flushed_counts,
    format_info,
    make_qos,
    open_reader,
    read_info,
    repair_bag,
    unfinished_files,
)
from rosutil import Processes, ros_node, spin_until, wait_until

CLI = [sys.executable, "-m", "avalon_tools.cli"]
REG = TypeRegistry()


def _defn(cls: type):
    return REG.definition(class_type_name(cls), cls=cls)


def _run(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout)


# --- pure: writer, reader, info, repair ------------------------------------------------------------


def _write_bag(path: Path, storage: str, n: int = 300, **kw) -> dict[str, int]:
    from std_msgs.msg import UInt64

    from avalon_msgs.msg import Heartbeat, Route

    w = BagWriter(path, storage=storage, **kw)
    a = w.add_topic("/a", _defn(UInt64), [make_qos("reliable", "volatile", 10)])
    b = w.add_topic("/hb", _defn(Heartbeat), [make_qos("best_effort", "volatile", 5)])
    r = w.add_topic("/route", _defn(Route), [make_qos("reliable", "transient_local", 1)])
    t0 = 1_700_000_000_000_000_000
    w.write(r, t0, serialize_message(Route(name="r")))
    for i in range(n):
        w.write(a, t0 + i * 10_000_000, serialize_message(UInt64(data=i)))
        if i % 3 == 0:
            w.write(b, t0 + i * 10_000_000 + 1, serialize_message(Heartbeat(sequence=i // 3, node_name="x")))
    w.close()
    return {"/a": n, "/hb": (n + 2) // 3, "/route": 1}


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip_split_and_info(tmp_path: Path, storage: str) -> None:
    bag = tmp_path / "bag"
    want = _write_bag(bag, storage, max_bag_size=6000)
    info = read_info(bag)
    assert len(info.files) > 2, "the size limit must split the bag"
    assert {t.name: t.count for t in info.topics} == want
    assert info.message_count == sum(want.values()) and info.version == 9
    qos = {t.name: t.qos[0] for t in info.topics}
    assert qos["/hb"].reliability == QosReliability.BEST_EFFORT
    assert qos["/route"].durability == QosDurability.TRANSIENT_LOCAL
    text = format_info(info)
    assert text.splitlines()[0].startswith("Files:             bag_0")
    assert f"Storage id:        {storage}" in text and f"Messages:          {sum(want.values())}" in text
    assert "Topic: /a " in text and "Count: 300" in text
    # rosbags reads every message back, in time order, with the definitions stored in the bag
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as r:
        vals = [
            deserialize_lenient(r.typestore, d, c.msgtype).data for c, _, d in r.messages() if c.topic == "/a"
        ]
        stamps = [t for _, t, _ in r.messages()]
    assert vals == list(range(300)) and stamps == sorted(stamps)
    if storage == "mcap":  # the mcap library's own reader agrees
        n = 0
        for f in sorted(bag.glob("*.mcap")):
            with open(f, "rb") as fh:
                reader = make_reader(fh)
                n += sum(1 for _ in reader.iter_messages())
                for ch in reader.get_summary().channels.values():
                    assert "offered_qos_profiles" in ch.metadata and ch.metadata[
                        "topic_type_hash"
                    ].startswith("RIHS01_")
        assert n == sum(want.values())


def test_duration_split(tmp_path: Path) -> None:
    bag = tmp_path / "dur"
    _write_bag(bag, "mcap", n=300, max_bag_duration_s=1.0)  # 3 s of data
    info = read_info(bag)
    assert len(info.files) == 3 and sum(f.count for f in info.files) == info.message_count


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_writer_as_context_manager_closes_the_bag_also_on_error(tmp_path: Path, storage: str) -> None:
    from std_msgs.msg import UInt64

    with BagWriter(tmp_path / "ok", storage=storage) as w:
        a = w.add_topic("/a", _defn(UInt64))
        for i in range(5):
            w.write(a, 1_000 + i, serialize_message(UInt64(data=i)))
    with pytest.raises(BagError, match="is closed"):
        w.write(a, 2_000, serialize_message(UInt64(data=9)))  # the block's end closed it
    with pytest.raises(RuntimeError, match="stop"), BagWriter(tmp_path / "raised", storage=storage) as w:
        a = w.add_topic("/a", _defn(UInt64))
        w.write(a, 1_000, serialize_message(UInt64(data=7)))
        raise RuntimeError("stop")
    for name, want in (("ok", [0, 1, 2, 3, 4]), ("raised", [7])):
        assert unfinished_files(tmp_path / name) == []  # closed: footer / metadata row written
        assert read_info(tmp_path / name).message_count == len(want)
        reader = open_reader(tmp_path / name)
        try:
            got = [deserialize_message(d, UInt64).data for _, _, d in reader.messages()]
        finally:
            reader.close()
        assert got == want


def test_truncated_mcap_is_repaired(tmp_path: Path) -> None:
    """A recorder killed mid-write leaves chunks on disk and no summary: repair keeps them all."""
    from std_msgs.msg import UInt64

    bag = tmp_path / "cut"
    w = BagWriter(bag)
    a = w.add_topic("/a", _defn(UInt64))
    for i in range(1000):
        w.write(a, 10**18 + i * 1000, serialize_message(UInt64(data=i)))
        if i % 100 == 99:
            w.flush()  # what the recorder does twice a second
    # simulate the kill: copy the file as it is now (no footer), plus a torn half record
    src = bag / "cut_0.mcap"
    data = src.read_bytes()
    w.close()
    src.write_bytes(data + b"\x06\xff\xff")
    with pytest.raises(BagError, match="avalon bag repair"):
        open_reader(bag)
    report = repair_bag(bag)
    assert report.rewritten == ["cut_0.mcap"] and report.messages == 1000
    with Reader(bag) as r:
        assert r.message_count == 1000
        assert [int.from_bytes(d[4:12], "little") for _, _, d in r.messages()] == list(range(1000))
    assert read_info(bag).topics[0].count == 1000


def test_errors_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="does not exist"):
        check_bag_dir(tmp_path / "nope")
    with pytest.raises(BagError, match="not a bag directory"):
        check_bag_dir(tmp_path)
    _write_bag(tmp_path / "b", "mcap", n=3)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "b")
    with pytest.raises(BagError, match="storage file"):
        check_bag_dir(tmp_path / "b" / "b_0.mcap")
    with pytest.raises(BagError, match="unknown storage"):
        BagWriter(tmp_path / "c", storage="bag1")
    for args, needle in (
        (("bag", "info", str(tmp_path / "nope")), "does not exist"),
        (("bag", "info", str(tmp_path)), "not a bag directory"),
        (("bag", "play", str(tmp_path / "b"), "--topics", "/zzz"), "no topic '/zzz'"),
        (("bag", "repair", str(tmp_path / "nope")), "does not exist"),
    ):
        res = _run(*args)
        assert res.returncode == 2, res
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("avalon bag: error:")
    ok = _run("bag", "info", str(tmp_path / "b"))
    assert ok.returncode == 0 and "Topic: /a" in ok.stdout


# --- live recording -------------------------------------------------------------------------------


def _start_recorder(procs: Processes, out: Path, log: Path, *extra: str) -> subprocess.Popen:
    return procs.start([sys.executable, "-m", "avalon_tools.nodes.recorder", "-o", str(out), *extra], log=log)


def _stop(p: subprocess.Popen, timeout_s: float = 20.0) -> int:
    os.killpg(p.pid, signal.SIGINT)
    return p.wait(timeout_s)


def test_record_counts_types_qos_and_late_topics(tmp_path: Path) -> None:
    from sensor_msgs.msg import Imu

    from avalon_msgs.msg import Heartbeat, Route, SimTruth, Wind

    procs = Processes()
    bag, log = tmp_path / "rec", tmp_path / "rec.log"
    try:
        with ros_node("bag_test_pub") as (node, ex):
            route = node.create_publisher(Route, "t/route", LATCHED)
            route.publish(Route(name="latched before the recorder started"))
            pubs = {
                "/t/heartbeat": (node.create_publisher(Heartbeat, "t/heartbeat", COMMAND), Heartbeat),
                "/t/truth": (node.create_publisher(SimTruth, "t/truth", SENSOR), SimTruth),
                "/t/imu": (node.create_publisher(Imu, "t/imu", SENSOR), Imu),
            }
            # -e records like -a (topics that appear later too) but only ours: other test sessions
            # may share the host
            rec = _start_recorder(procs, bag, log, "-e", "^/t/", "--exclude", "^/t/ignored$")
            assert spin_until(
                ex,
                lambda: (
                    all(p.get_subscription_count() for p, _ in pubs.values())
                    and route.get_subscription_count()
                ),
                30.0,
            ), log.read_text()
            ignored = node.create_publisher(Heartbeat, "t/ignored", COMMAND)
            warm = 10**6  # counters of warm-up messages

            def publish(i: int) -> None:
                for _topic, (pub, cls) in pubs.items():
                    msg = cls()
                    if cls is Heartbeat:
                        msg.sequence = i
                    elif cls is SimTruth:
                        msg.step = i
                    else:
                        msg.header.frame_id = str(i)
                    pub.publish(msg)
                ignored.publish(Heartbeat())

            # A writer can see the reader before the reader knows the writer; best-effort data
            # sent in between is dropped by DDS. Warm up until each topic reached the bag.
            k = 0

            def warmed() -> bool:
                nonlocal k
                publish(warm + k)
                k += 1
                ex.spin_once(timeout_sec=0.05)
                return all(flushed_counts(bag).get(t, 0) > 0 for t in pubs)

            assert wait_until(warmed, 30.0, poll_s=0.0), flushed_counts(bag)
            base = flushed_counts(bag)
            for i in range(60):
                publish(i)
                ex.spin_once(timeout_sec=0.004)
            # a topic that appears after the recording started is picked up too
            late = node.create_publisher(Wind, "t/late", COMMAND)
            assert spin_until(ex, lambda: late.get_subscription_count() > 0, 30.0), log.read_text()
            for i in range(20):
                late.publish(Wind(speed=float(i)))
            want = {t: 60 for t in pubs}
            want.update({"/t/late": 20, "/t/route": 1})
            need = {t: (base.get(t, 0) if t in pubs else 0) + n for t, n in want.items()}
            assert wait_until(
                lambda: all(flushed_counts(bag).get(t, 0) >= n for t, n in need.items()), 30.0
            ), (flushed_counts(bag), need)
            infos = {t: node.get_publishers_info_by_topic(t)[0] for t in want}
            assert _stop(rec) == 0, log.read_text()
    finally:
        procs.close()
    info = read_info(bag)
    for t in info.topics:  # type hashes equal what the publishers announced; QoS as offered
        assert t.rihs01 == str(infos[t.name].topic_type_hash)
        offered = infos[t.name].qos_profile
        assert (t.qos[0].reliability == QosReliability.RELIABLE) == (
            offered.reliability == ReliabilityPolicy.RELIABLE
        )
        assert (t.qos[0].durability == QosDurability.TRANSIENT_LOCAL) == (
            offered.durability == DurabilityPolicy.TRANSIENT_LOCAL
        )
    # the bag describes itself: readable with only its own definitions (no typestore given)
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as r:
        msgs = {}
        for c, _, d in r.messages():
            msgs.setdefault(c.topic, []).append(deserialize_lenient(r.typestore, d, c.msgtype))
    assert {t.name: t.count for t in info.topics} == {t: len(v) for t, v in msgs.items()}, (
        "info counts the bag"
    )
    assert set(msgs) == set(want), "no /t/ignored, nothing else"
    # every message each publisher sent after the warm-up is there, in order (their own counters)
    assert [m.sequence for m in msgs["/t/heartbeat"] if m.sequence < warm] == list(range(60))
    assert [m.step for m in msgs["/t/truth"] if m.step < warm] == list(range(60))
    assert [m.header.frame_id for m in msgs["/t/imu"] if int(m.header.frame_id) < warm] == [
        str(i) for i in range(60)
    ]
    assert [m.speed for m in msgs["/t/late"]] == [float(i) for i in range(20)]
    assert msgs["/t/route"][0].name == "latched before the recorder started" and len(msgs["/t/route"]) == 1
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        assert sum(1 for _ in make_reader(fh).iter_messages()) == info.message_count
    res = _run("bag", "info", str(bag))
    assert res.returncode == 0 and f"Messages:          {info.message_count}" in res.stdout


def test_burst_is_recorded_without_loss(tmp_path: Path) -> None:
    """Bursts on two reliable topics, published much faster than the recorder takes them (but
    within its queue depth), are in the bag completely and in order, also when the recorder
    is stopped right after the publishers saw every message acknowledged."""
    from rclpy.duration import Duration
    from rclpy.qos import HistoryPolicy
    from std_msgs.msg import UInt64

    # per topic; the publishers keep all n until acknowledged, and the recorder's reader
    # (depth 10000, Fast DDS holds at most 5000 unread) only acknowledges what it holds
    n = 5000
    topics = ("/burst_test/one", "/burst_test/two")
    procs = Processes()
    bag, log = tmp_path / "burst", tmp_path / "burst.log"
    try:
        with ros_node("bag_burst_pub") as (node, ex):
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=n, reliability=ReliabilityPolicy.RELIABLE)
            pubs = [node.create_publisher(UInt64, t, qos) for t in topics]
            rec = _start_recorder(procs, bag, log, *topics)
            assert spin_until(ex, lambda: all(p.get_subscription_count() for p in pubs), 30.0), (
                log.read_text()
            )
            for i in range(n):
                for p in pubs:
                    p.publish(serialize_message(UInt64(data=i)))
            assert all(p.wait_for_all_acked(Duration(seconds=60.0)) for p in pubs)
            assert _stop(rec) == 0, log.read_text()
    finally:
        procs.close()
    got: dict[str, list[int]] = {t: [] for t in topics}
    with Reader(bag) as r:
        for c, _, d in r.messages():
            got[c.topic].append(int.from_bytes(d[4:12], "little"))
    for t in topics:
        assert got[t] == list(range(n)), f"{t}: {n - len(set(got[t]))} of {n} missing"
    assert {t.name: t.count for t in read_info(bag).topics} == {t: n for t in topics}
    assert f"Recorded {2 * n} messages on 2 topics" in log.read_text()


@pytest.mark.parametrize("record_clock", [False, True])
def test_sim_time_stamps_are_the_clock_at_reception(tmp_path: Path, record_clock: bool) -> None:
    """With --use-sim-time a message is stamped with the last /clock received before it,
    whether /clock is recorded too (then each /clock is stamped with itself) or only read."""
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import UInt64

    from avalon_common.ros.qos import CLOCK

    pattern = "^/simstamp_test/" + ("|^/clock$" if record_clock else "")
    procs = Processes()
    bag, log = tmp_path / "simstamp", tmp_path / "simstamp.log"

    def clock(sec: int) -> Clock:
        m = Clock()
        m.clock.sec = sec
        return m

    try:
        with ros_node("bag_simstamp_pub") as (node, ex):
            cpub = node.create_publisher(Clock, "/clock", CLOCK)
            dpub = node.create_publisher(UInt64, "/simstamp_test/data", COMMAND)
            rec = _start_recorder(procs, bag, log, "--use-sim-time", "-e", pattern)
            # the recorder reads /clock for stamps; a recorded /clock replaces that subscription
            assert spin_until(
                ex,
                lambda: (
                    dpub.get_subscription_count() > 0
                    and cpub.get_subscription_count() > 0
                    and (not record_clock or "topic '/clock'" in log.read_text())
                ),
                30.0,
            ), log.read_text()
            for _ in range(50):  # warm-up: best-effort /clock readers may miss the first samples
                cpub.publish(clock(500))
                ex.spin_once(timeout_sec=0.01)
            for k in range(1, 21):
                cpub.publish(clock(1000 + k))
                ex.spin_once(timeout_sec=0.02)
                dpub.publish(UInt64(data=k))
                ex.spin_once(timeout_sec=0.02)
            assert wait_until(lambda: flushed_counts(bag).get("/simstamp_test/data", 0) >= 20, 30.0)
            assert _stop(rec) == 0, log.read_text()
    finally:
        procs.close()
    data, clocks = {}, []
    with Reader(bag) as r:
        for c, ts, d in r.messages():
            if c.topic == "/clock":
                clocks.append((ts, int.from_bytes(d[4:8], "little", signed=True) * 10**9))
            else:
                data[int.from_bytes(d[4:12], "little")] = ts
    assert data == {k: (1000 + k) * 10**9 for k in range(1, 21)}
    if record_clock:
        assert clocks and all(ts == sim for ts, sim in clocks), "a recorded /clock is stamped with itself"
        assert [sim for _, sim in clocks][-20:] == [(1000 + k) * 10**9 for k in range(1, 21)]
    else:
        assert not clocks


def test_kill_9_then_repair_loses_at_most_one_second(tmp_path: Path) -> None:
    from std_msgs.msg import UInt64

    procs = Processes()
    bag, log = tmp_path / "killed", tmp_path / "killed.log"
    try:
        with ros_node("bag_kill_pub") as (node, ex):
            pub = node.create_publisher(UInt64, "k/count", COMMAND)
            rec = _start_recorder(procs, bag, log, "k/count")
            assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 30.0), log.read_text()
            i = 0

            def publish_until_flushed() -> bool:
                nonlocal i
                for _ in range(20):
                    pub.publish(UInt64(data=i))
                    i += 1
                ex.spin_once(timeout_sec=0.01)
                return flushed_counts(bag).get("/k/count", 0) > 300

            assert wait_until(publish_until_flushed, 60.0, poll_s=0.0)
            for _ in range(20):  # still publishing when the recorder dies
                publish_until_flushed()
            t_kill = time.time_ns()
            os.killpg(rec.pid, signal.SIGKILL)
            rec.wait(10)
    finally:
        procs.close()
    res = _run("bag", "info", str(bag))
    assert res.returncode == 0 and "unfinished" in res.stdout
    res = _run("bag", "repair", str(bag))
    assert res.returncode == 0, res.stderr
    info = read_info(bag)
    last_ns = info.start_ns + info.duration_ns
    assert t_kill - last_ns <= 1_000_000_000, f"lost {(t_kill - last_ns) / 1e9:.2f} s"
    with Reader(bag) as r:
        vals = [int.from_bytes(d[4:12], "little") for _, _, d in r.messages()]
    assert len(vals) == info.message_count and vals == list(range(vals[0], vals[0] + len(vals)))
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        assert sum(1 for _ in make_reader(fh).iter_messages()) == len(vals)


# --- playback --------------------------------------------------------------------------------------


def test_play_timing_qos_clock_remap_offset(tmp_path: Path) -> None:
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import UInt64

    from avalon_msgs.msg import Route

    bag = tmp_path / "play"
    w = BagWriter(bag)
    fast = w.add_topic("/p/fast", _defn(UInt64), [make_qos("reliable", "volatile", 10)])
    slow = w.add_topic("/p/slow", _defn(UInt64), [make_qos("best_effort", "volatile", 5)])
    latched = w.add_topic("/p/latched", _defn(Route), [make_qos("reliable", "transient_local", 1)])
    t0 = 1_800_000_000 * 10**9
    for i in range(150):  # 50 Hz for 3 s
        w.write(fast, t0 + i * 20_000_000, serialize_message(UInt64(data=i)))
        if i % 5 == 0:
            w.write(slow, t0 + i * 20_000_000 + 1000, serialize_message(UInt64(data=i // 5)))
        if i == 75:
            w.write(latched, t0 + i * 20_000_000 + 2000, serialize_message(Route(name="late mark")))
    w.close()

    procs = Processes()
    got: dict[str, list] = {"fast": [], "slow": [], "latched": [], "clock": []}
    try:
        with ros_node("bag_play_sub") as (node, ex):
            node.create_subscription(
                UInt64,
                "p/fast2",
                lambda m: got["fast"].append((time.monotonic(), m.data)),
                QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE),
            )
            node.create_subscription(
                UInt64,
                "p/slow",
                lambda m: got["slow"].append((time.monotonic(), m.data)),
                QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT),
            )
            # transient local only matches a transient local publisher: the offered QoS is replayed
            node.create_subscription(Route, "p/latched", lambda m: got["latched"].append(m.name), LATCHED)
            node.create_subscription(
                Clock,
                "/clock",
                lambda m: got["clock"].append(m.clock.sec * 10**9 + m.clock.nanosec),
                QoSProfile(depth=200),
            )
            # --delay: our best-effort reader must also have matched the player's writer
            p = procs.start(
                [
                    *CLI,
                    "bag",
                    "play",
                    str(bag),
                    "--remap",
                    "/p/fast:=/p/fast2",
                    "--clock",
                    "50",
                    "--start-offset",
                    "1.0",
                    "--wait-for-subscribers",
                    "30",
                    "--delay",
                    "1.0",
                ],
                log=tmp_path / "play.log",
            )
            assert spin_until(ex, lambda: p.poll() is not None, 60.0), (tmp_path / "play.log").read_text()
            assert p.returncode == 0, (tmp_path / "play.log").read_text()
            assert spin_until(ex, lambda: len(got["fast"]) >= 100 and len(got["slow"]) >= 20, 10.0)
            spin_until(ex, lambda: False, 0.3)  # late duplicates would show up here
    finally:
        procs.close()
    assert [v for _, v in got["fast"]] == list(range(50, 150)), "start offset 1 s skips the first 50"
    assert len(got["slow"]) == 20 and got["latched"] == ["late mark"]
    span = got["fast"][-1][0] - got["fast"][0][0]
    assert 99 / span == pytest.approx(50.0, rel=0.2), "recorded rate kept"
    span_slow = got["slow"][-1][0] - got["slow"][0][0]
    assert 19 / span_slow == pytest.approx(10.0, rel=0.2)
    clock = got["clock"]
    assert len(clock) >= 50 and clock == sorted(clock)
    assert t0 + 10**9 <= clock[0] and clock[-1] <= t0 + 3 * 10**9


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_play_stopped_by_a_signal_reports_what_it_published(tmp_path: Path, sig: int) -> None:
    """Ctrl-C (or SIGTERM) in the middle of a long bag: the player stops between messages
    and its last line counts every message a reliable subscriber received."""
    import re

    from std_msgs.msg import UInt64

    bag = tmp_path / "long"
    w = BagWriter(bag)
    topic = w.add_topic("/s/n", _defn(UInt64), [make_qos("reliable", "volatile", 10)])
    t0 = 1_800_000_000 * 10**9
    total = 6000  # 100 Hz for 60 s
    for i in range(total):
        w.write(topic, t0 + i * 10_000_000, serialize_message(UInt64(data=i)))
    w.close()
    procs = Processes()
    got: list[int] = []
    log = tmp_path / "play.log"
    try:
        with ros_node("bag_play_stop_sub") as (node, ex):
            node.create_subscription(
                UInt64,
                "s/n",
                lambda m: got.append(m.data),
                QoSProfile(depth=total, reliability=ReliabilityPolicy.RELIABLE),
            )
            p = procs.start([*CLI, "bag", "play", str(bag), "--wait-for-subscribers", "30"], log=log)
            assert spin_until(ex, lambda: len(got) >= 150, 60.0), log.read_text()
            os.killpg(p.pid, sig)
            assert spin_until(ex, lambda: p.poll() is not None, 20.0), log.read_text()
            spin_until(ex, lambda: False, 0.5)  # the last acknowledged samples
    finally:
        procs.close()
    text = log.read_text()
    assert p.returncode == 0, text
    m = re.search(r"Published (\d+) messages \(stopped at ([\d.]+) s of ([\d.]+) s", text)
    assert m, text
    published = int(m.group(1))
    assert 150 <= published < total and got == list(range(published)), (published, len(got))
    assert float(m.group(2)) == pytest.approx((published - 1) * 0.01, abs=0.051)
    assert float(m.group(3)) == pytest.approx(59.99, abs=0.01)
