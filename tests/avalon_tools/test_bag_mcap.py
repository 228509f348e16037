"""The lean MCAP writer against the `mcap` library's readers, and type definitions for bags."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader

from avalon_common.core.typestore import TypeRegistry, class_type_name
from avalon_tools.core.bagio import BagWriter, FlushedCounter, make_qos, read_info
from avalon_tools.core.bagio.mcapwrite import McapStream


@pytest.mark.parametrize("compression,background", [("", False), ("zstd", False), ("lz4", False), ("", True)])
def test_mcap_stream_is_valid_mcap(tmp_path: Path, compression: str, background: bool) -> None:
    path = tmp_path / "x.mcap"
    w = McapStream(path, chunk_size=4096, compression=compression, background_io=background)
    w.add_schema(1, "std_msgs/msg/UInt64", "ros2msg", b"uint64 data\n")
    w.add_channel(1, 1, "/a", "cdr", {"offered_qos_profiles": ""})
    w.add_channel(2, 1, "/b", "cdr", {"offered_qos_profiles": ""})
    sent = []
    for i in range(2000):
        data = bytes(4) + i.to_bytes(8, "little")
        w.write(1 + i % 2, 1000 + i, data, sequence=i)
        sent.append((1 + i % 2, 1000 + i, data))
        if i == 700:
            w.flush()
    w.add_metadata("rosbag2", {"serialized_metadata": "x: 1"})
    w.close()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary.statistics.message_count == 2000 and summary.statistics.channel_message_counts == {
            1: 1000,
            2: 1000,
        }
        assert len(summary.chunk_indexes) > 3 and {c.topic for c in summary.channels.values()} == {"/a", "/b"}
        got = [(c.id, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=True)]
        assert got == sent
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2"]
    with open(path, "rb") as f:  # a sequential reader with CRC checks agrees
        n = sum(1 for r in StreamReader(f, validate_crcs=True).records if type(r).__name__ == "Message")
    assert n == 2000


@pytest.mark.parametrize("storage,limit", [("mcap", 0), ("sqlite3", 0), ("mcap", 30_000)])
def test_write_many_equals_write(tmp_path: Path, storage: str, limit: int) -> None:
    """The recorder's batch path stores what per-message writes store: same messages, stamps,
    per-topic counts, MCAP sequence numbers and split points."""
    from std_msgs.msg import UInt64

    d = TypeRegistry().definition(class_type_name(UInt64), cls=UInt64)
    t0 = 10**18
    # two topics, batches of uneven size, /b's batch older than /a's last one
    batches = [
        ("a", [(t0 + i * 1000, serialize_message(UInt64(data=i))) for i in range(0, 700)]),
        ("b", [(t0 + i * 1000 + 1, serialize_message(UInt64(data=10**6 + i))) for i in range(0, 900)]),
        ("a", [(t0 + i * 1000, serialize_message(UInt64(data=i))) for i in range(700, 2000)]),
        ("b", []),
    ]
    bags = {}
    for mode in ("single", "many"):
        bag = tmp_path / mode
        w = BagWriter(bag, storage=storage, max_bag_size=limit, chunk_size=8192)
        ids = {"a": w.add_topic("/a", d, [make_qos()]), "b": w.add_topic("/b", d, [make_qos()])}
        for topic, items in batches:
            if mode == "many":
                w.write_many([(ids[topic], ts, data) for ts, data in items])
            else:
                for ts, data in items:
                    w.write(ids[topic], ts, data)
            w.flush()
        if mode == "many":  # one batch of both topics, interleaved
            w.write_many(
                [
                    (ids["a" if i % 2 else "b"], t0 + 5 * 10**6 + i, serialize_message(UInt64(data=i)))
                    for i in range(100)
                ]
            )
        else:
            for i in range(100):
                w.write(ids["a" if i % 2 else "b"], t0 + 5 * 10**6 + i, serialize_message(UInt64(data=i)))
        w.close()
        bags[mode] = bag
    info = {m: read_info(b) for m, b in bags.items()}
    assert {t.name: t.count for t in info["many"].topics} == {"/a": 2050, "/b": 950}
    assert [(f.count, f.start_ns, f.end_ns) for f in info["many"].files] == [
        (f.count, f.start_ns, f.end_ns) for f in info["single"].files
    ]
    if limit:
        assert len(info["many"].files) > 2, "the size limit splits the batched bag too"
    read = {}
    for m, b in bags.items():
        with Reader(b) as r:
            read[m] = [(c.topic, ts, bytes(data)) for c, ts, data in r.messages()]
    assert read["many"] == read["single"] and len(read["many"]) == 3000
    if storage == "mcap":
        seqs = {}
        for m, b in bags.items():
            seqs[m] = []
            for f in sorted(b.glob("*.mcap")):
                with open(f, "rb") as fh:
                    seqs[m] += sorted(
                        (c.topic, msg.sequence) for _, c, msg in make_reader(fh).iter_messages()
                    )
        assert seqs["many"] == seqs["single"]
        if not limit:  # (sequence numbers count per file)
            assert [s for t, s in sorted(seqs["many"]) if t == "/a"] == list(range(1, 2051))


def test_split_bag_reads_in_order_everywhere(tmp_path: Path) -> None:
    from std_msgs.msg import UInt64

    reg = TypeRegistry()
    d = reg.definition(class_type_name(UInt64), cls=UInt64)
    w = BagWriter(tmp_path / "s", max_bag_size=20_000, compression="zstd")
    a = w.add_topic("/a", d, [make_qos()])
    for i in range(3000):
        w.write(a, 10**18 + i * 1000, serialize_message(UInt64(data=i)))
    w.close()
    info = read_info(tmp_path / "s")
    assert len(info.files) >= 3 and info.message_count == 3000
    with Reader(tmp_path / "s") as r:
        assert [int.from_bytes(d[4:12], "little") for _, _, d in r.messages()] == list(range(3000))
    assert FlushedCounter(tmp_path / "s").counts() == {"/a": 3000}
