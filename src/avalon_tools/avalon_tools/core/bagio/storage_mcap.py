"""MCAP storage files of a bag: writing one (:class:`McapFile`), telling a finished file from
one a killed recorder left, its statistics from the summary, and counting the messages on disk
while it is still being written (:class:`McapCounter`).

Files are written by :mod:`.mcapwrite` (a lean writer; the `mcap` library reads, validates and
repairs them): ``ros2`` profile, ``ros2msg`` schemas (text from
:mod:`avalon_common.core.typestore`), ``cdr`` channels whose metadata carries
``offered_qos_profiles`` and ``topic_type_hash`` like rosbag2's MCAP plugin."""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from mcap.opcode import Opcode
from mcap.reader import make_reader
from rosbags.rosbag2.metadata import parse_qos

from avalon_common.core.typestore import TypeDefinition

from .errors import BagError
from .mcapwrite import MAGIC, McapStream
from .metadata import FileStats, TopicStats
from .qos import qos_yaml


class McapFile:
    """One MCAP file (lean writer); ``flush`` closes the chunk and flushes the file."""

    def __init__(self, path: Path, chunk_size: int, compression: str, background_io: bool = False) -> None:
        self.path = path
        self._w = McapStream(
            path, chunk_size=chunk_size, compression=compression, background_io=background_io
        )
        self._schemas: dict[str, int] = {}
        self._seq: dict[int, int] = {}

    def add_topic(self, topic_id: int, topic: TopicStats, typedef: TypeDefinition) -> None:
        sid = self._schemas.get(typedef.msgtype)
        if sid is None:
            sid = len(self._schemas) + 1
            self._w.add_schema(sid, typedef.msgtype, "ros2msg", typedef.msgdef.encode())
            self._schemas[typedef.msgtype] = sid
        self._w.add_channel(
            topic_id,
            sid,
            topic.name,
            "cdr",
            {"offered_qos_profiles": qos_yaml(topic.qos), "topic_type_hash": typedef.rihs01},
        )
        self._seq[topic_id] = 0

    def write(self, topic_id: int, timestamp_ns: int, data: bytes) -> None:
        seq = self._seq[topic_id] = self._seq[topic_id] + 1
        self._w.write(topic_id, timestamp_ns, data, seq)

    def write_many(self, items: Sequence[tuple[int, int, bytes]]) -> None:
        self._w.write_many(items, self._seq)

    def size(self) -> int:
        return self._w.bytes_written

    def flush(self) -> None:
        self._w.flush()

    def close(self, metadata: dict[str, Any]) -> None:
        self._w.add_metadata(
            "rosbag2",
            {"serialized_metadata": yaml.safe_dump(metadata["rosbag2_bagfile_information"], sort_keys=False)},
        )
        self._w.close()


def mcap_complete(path: Path) -> bool:
    """True when the MCAP file ends with its footer magic (a clean close)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() < 8 + 37:
                return False
            f.seek(-8, os.SEEK_END)
            return f.read(8) == MAGIC
    except OSError:
        return False


def mcap_stats(path: Path, bag: Path) -> tuple[FileStats, list[TopicStats]]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        raise BagError(f"'{path}' has no MCAP summary even after repair")
    st = summary.statistics
    fs = FileStats(
        path=str(path.relative_to(bag)),
        start_ns=st.message_start_time,
        end_ns=st.message_end_time,
        count=st.message_count,
    )
    topics = []
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        topics.append(
            TopicStats(
                name=ch.topic,
                msgtype=schema.name if schema else "",
                qos=parse_qos(ch.metadata.get("offered_qos_profiles", "") or []),
                rihs01=ch.metadata.get("topic_type_hash", ""),
                count=st.channel_message_counts.get(cid, 0),
                serialization_format=ch.message_encoding,
            )
        )
    return fs, topics


class McapCounter:
    """Messages per topic in the MCAP files of one bag that reached the disk, also while a
    recorder is still writing them.

    Incremental: each :meth:`scan` reads only what was appended to the file since the last
    one (record headers; message payloads are skipped), so a caller can poll a large live bag.
    """

    def __init__(self) -> None:
        self._state: dict[Path, tuple[int, bool]] = {}  # file -> (next record offset, complete)
        self._channels: dict[tuple[Path, int], str] = {}
        self.counts: dict[str, int] = {}  # topic -> messages seen in every scanned file

    def _records(self, p: Path, buf: memoryview, start: int, top: bool) -> int:
        """Walk records in ``buf`` from ``start``; returns where the first incomplete one starts."""
        pos, end = start, len(buf)
        unpack = struct.unpack_from
        while pos + 9 <= end:
            op = buf[pos]
            (length,) = unpack("<Q", buf, pos + 1)
            body = pos + 9
            if body + length > end:
                break
            if op == Opcode.CHANNEL:  # channel: id u16, schema id u16, topic string
                (cid,) = unpack("<H", buf, body)
                (n,) = unpack("<I", buf, body + 4)
                topic = bytes(buf[body + 8 : body + 8 + n]).decode()
                self._channels[(p, cid)] = topic
                self.counts.setdefault(topic, 0)
            elif op == Opcode.MESSAGE:  # message: channel id u16 first
                (cid,) = unpack("<H", buf, body)
                known = self._channels.get((p, cid))
                if known is not None:
                    self.counts[known] += 1
            elif op == Opcode.CHUNK and top:  # chunk: times, sizes, crc, compression, records
                (clen,) = unpack("<I", buf, body + 28)
                comp = bytes(buf[body + 32 : body + 32 + clen]).decode()
                rec_off = body + 32 + clen
                (rlen,) = unpack("<Q", buf, rec_off)
                data = buf[rec_off + 8 : rec_off + 8 + rlen]
                if comp:
                    (usize,) = unpack("<Q", buf, body + 16)
                    data = memoryview(_decompress(comp, bytes(data), usize))
                self._records(p, data, 0, False)
            elif op == Opcode.FOOTER and top:  # footer: the file is complete
                self._state[p] = (body + length, True)
                return body + length
            pos = body + length
        return pos

    def scan(self, p: Path) -> None:
        """Count what was appended to MCAP file ``p`` since the last scan (a torn record: next time)."""
        offset, done = self._state.get(p, (len(MAGIC), False))
        if done:
            return
        try:
            with open(p, "rb") as f:
                f.seek(offset)
                buf = memoryview(f.read())
        except OSError:
            return
        try:
            used = self._records(p, buf, 0, True)
        except (struct.error, UnicodeDecodeError, ValueError):
            return  # a torn record: try again next time
        if not self._state.get(p, (0, False))[1]:
            self._state[p] = (offset + used, False)


def _decompress(kind: str, data: bytes, size: int) -> bytes:
    if kind == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if kind == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    raise BagError(f"unknown MCAP chunk compression '{kind}'")
