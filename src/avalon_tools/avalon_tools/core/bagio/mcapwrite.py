"""A lean MCAP writer for the recorder's hot path (pure Python, stdlib + optional zstd/lz4).

The `mcap` library's Writer builds a record object, a record builder and index objects per
message. This writer appends each message record to the current chunk with one
``struct.pack`` and keeps the message index as flat integer lists, and writes exactly the
records the MCAP specification (https://mcap.dev/spec) defines: header; chunks (schemas,
channels, messages) each followed by its message indexes; then data end, a summary
(schemas, channels, chunk indexes, metadata index, statistics), summary offsets and the
footer. What that saves per message is measured against the library's Writer on the same
messages by the benchmarks ``bags.mcap_write_us_per_msg``, ``bags.mcap_lib_write_us_per_msg``
and ``bags.mcap_lib_write_ratio`` (bench/bags_bench.py). Reading, repair and validation use
the `mcap` library and rosbags.

:meth:`McapStream.flush` closes the current chunk and flushes the file, so a killed
writer leaves only whole chunks behind (plus at most one torn record).
"""

from __future__ import annotations

import queue
import struct
import threading
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import BinaryIO, cast

from mcap.opcode import Opcode

MAGIC = b"\x89MCAP0\r\n"
# Opcodes are the `mcap` library's (the specification's names); the message opcode as a plain
# int too, for the one pack per message.
_OP_MESSAGE = Opcode.MESSAGE.value

_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log time, publish time
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


def _s(text: str) -> bytes:
    b = text.encode()
    return _U32.pack(len(b)) + b


def _map_ss(m: Mapping[str, str]) -> bytes:
    body = b"".join(_s(k) + _s(v) for k, v in sorted(m.items()))
    return _U32.pack(len(body)) + body


def _record(op: int, body: bytes) -> bytes:
    return bytes([op]) + _U64.pack(len(body)) + body


class _BackgroundFile:
    """Writes and flushes of one file, done in order by a thread of its own, so the caller
    never waits on the disk (a write can block for hundreds of ms when the machine's disk
    is busy). A write error is raised by the next call after it happened, and by close()."""

    _FLUSH = object()
    _CLOSE = object()

    def __init__(self, f: BinaryIO) -> None:
        self._f = f
        self._q: queue.SimpleQueue[object] = queue.SimpleQueue()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=f"mcap-io {f.name}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._q.get()
            try:
                if item is self._CLOSE:
                    self._f.close()
                    return
                if self._error is not None:
                    continue  # after an error, only the close still matters
                if item is self._FLUSH:
                    self._f.flush()
                else:
                    self._f.write(cast(bytes, item))  # every other item is bytes
            except BaseException as exc:  # noqa: BLE001 - handed to the writer's thread
                self._error = exc

    def _check(self) -> None:
        if self._error is not None:
            raise OSError(f"writing {self._f.name} failed: {self._error}")

    def write(self, data: bytes) -> None:
        self._check()
        self._q.put(data)

    def flush(self) -> None:
        self._check()
        self._q.put(self._FLUSH)

    def close(self) -> None:
        self._q.put(self._CLOSE)
        self._thread.join()
        self._check()


class McapStream:
    """Writes one MCAP file with the ``ros2`` profile; not thread-safe (callers serialise).

    With ``background_io`` the file is written by a thread (:class:`_BackgroundFile`):
    :meth:`flush` then hands the closed chunk to that thread instead of waiting for the
    disk; :meth:`close` waits until everything is written.
    """

    def __init__(
        self,
        path: Path,
        chunk_size: int = 768 * 1024,
        compression: str = "",
        library: str = "avalon_tools",
        background_io: bool = False,
    ) -> None:
        if compression not in ("", "zstd", "lz4"):
            raise ValueError(f"unknown MCAP compression '{compression}' (none, zstd, lz4)")
        f: BinaryIO = open(path, "xb")
        head = MAGIC + _record(Opcode.HEADER, _s("ros2") + _s(library))
        f.write(head)
        self._f: BinaryIO | _BackgroundFile = _BackgroundFile(f) if background_io else f
        self._pos = len(head)
        self.chunk_size = chunk_size
        self.compression = compression
        self._schemas: dict[int, bytes] = {}
        self._channels: dict[int, bytes] = {}
        self._chunk = bytearray()
        self._index: dict[int, list[int]] = {}  # channel -> [log_time, offset, log_time, offset, ...]
        self._c_start = 2**64 - 1
        self._c_end = 0
        self._chunk_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}
        self._start = 2**64 - 1
        self._end = 0
        self._metadata: list[tuple[int, int, str]] = []  # (offset, length, name)
        self.bytes_written = self._pos

    # --- definitions ---------------------------------------------------------------------------
    def add_schema(self, schema_id: int, name: str, encoding: str, data: bytes) -> None:
        rec = _record(
            Opcode.SCHEMA, _U16.pack(schema_id) + _s(name) + _s(encoding) + _U32.pack(len(data)) + data
        )
        self._schemas[schema_id] = rec
        self._chunk += rec

    def add_channel(
        self, channel_id: int, schema_id: int, topic: str, message_encoding: str, metadata: Mapping[str, str]
    ) -> None:
        rec = _record(
            Opcode.CHANNEL,
            _U16.pack(channel_id)
            + _U16.pack(schema_id)
            + _s(topic)
            + _s(message_encoding)
            + _map_ss(metadata),
        )
        self._channels[channel_id] = rec
        self._counts.setdefault(channel_id, 0)
        self._index.setdefault(channel_id, [])
        self._chunk += rec

    # --- messages ------------------------------------------------------------------------------
    def write(self, channel_id: int, log_time: int, data: bytes, sequence: int = 0) -> None:
        """Append one message (``log_time`` = publish time, ns) to the current chunk."""
        chunk = self._chunk
        idx = self._index[channel_id]
        idx.append(log_time)
        idx.append(len(chunk))
        chunk += _MSG_HEAD.pack(
            _OP_MESSAGE, 22 + len(data), channel_id, sequence & 0xFFFFFFFF, log_time, log_time
        )
        chunk += data
        self._counts[channel_id] += 1
        if log_time < self._c_start:
            self._c_start = log_time
        if log_time > self._c_end:
            self._c_end = log_time
        self.bytes_written += 31 + len(data) + 16
        if len(chunk) >= self.chunk_size:
            self._close_chunk()

    def write_many(self, items: Sequence[tuple[int, int, bytes]], sequences: dict[int, int]) -> None:
        """Append ``(channel id, log_time ns, data)`` messages in the given order, as
        :meth:`write` would one by one. ``sequences`` maps a channel to its last sequence
        number and is advanced in place. One loop without per-message calls: the recorder
        hands over everything it took in one go."""
        chunk = self._chunk
        index = self._index
        counts = self._counts
        pack = _MSG_HEAD.pack
        lo, hi = self._c_start, self._c_end
        nbytes = 0
        for cid, log_time, data in items:
            seq = sequences[cid] = sequences[cid] + 1
            idx = index[cid]
            idx.append(log_time)
            idx.append(len(chunk))
            chunk += pack(_OP_MESSAGE, 22 + len(data), cid, seq & 0xFFFFFFFF, log_time, log_time)
            chunk += data
            counts[cid] += 1
            nbytes += 47 + len(data)
            if log_time < lo:
                lo = log_time
            if log_time > hi:
                hi = log_time
        self._c_start, self._c_end = lo, hi
        self.bytes_written += nbytes
        if len(chunk) >= self.chunk_size:
            self._close_chunk()

    def _close_chunk(self, force: bool = False) -> None:
        if not any(self._index.values()) and not (force and self._chunk):
            return
        records = bytes(self._chunk)
        if self.compression == "zstd":
            import zstandard

            payload = zstandard.ZstdCompressor().compress(records)
        elif self.compression == "lz4":
            import lz4.frame

            payload = lz4.frame.compress(records)
        else:
            payload = records
        start, end = (self._c_start, self._c_end) if self._c_end else (0, 0)
        body = (
            _U64.pack(start)
            + _U64.pack(end)
            + _U64.pack(len(records))
            + _U32.pack(zlib.crc32(records))
            + _s(self.compression)
            + _U64.pack(len(payload))
            + payload
        )
        chunk_start = self._pos
        chunk_rec = _record(Opcode.CHUNK, body)
        out = [chunk_rec]
        pos = chunk_start + len(chunk_rec)
        index_start = pos
        offsets = bytearray()
        for cid, entries in self._index.items():
            if not entries:
                continue
            pairs = struct.pack(f"<{len(entries)}Q", *entries)
            rec = _record(Opcode.MESSAGE_INDEX, _U16.pack(cid) + _U32.pack(len(pairs)) + pairs)
            offsets += _U16.pack(cid) + _U64.pack(pos)
            out.append(rec)
            pos += len(rec)
        self._chunk_indexes.append(
            _record(
                Opcode.CHUNK_INDEX,
                (
                    _U64.pack(start)
                    + _U64.pack(end)
                    + _U64.pack(chunk_start)
                    + _U64.pack(len(chunk_rec))
                    + _U32.pack(len(offsets))
                    + bytes(offsets)
                    + _U64.pack(pos - index_start)
                    + _s(self.compression)
                    + _U64.pack(len(payload))
                    + _U64.pack(len(records))
                ),
            )
        )
        self._f.write(b"".join(out))
        self._pos = pos
        if self._c_end:
            self._start = min(self._start, start)
            self._end = max(self._end, end)
        self._chunk = bytearray()
        for entries in self._index.values():
            entries.clear()
        self._c_start, self._c_end = 2**64 - 1, 0

    def flush(self) -> None:
        """Close the current chunk and hand everything to the OS (survives a kill of this process)."""
        self._close_chunk()
        self._f.flush()

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """A metadata record in the data section (rosbag2 stores its metadata like this)."""
        self._close_chunk(force=True)
        rec = _record(Opcode.METADATA, _s(name) + _map_ss(values))
        self._metadata.append((self._pos, len(rec), name))
        self._f.write(rec)
        self._pos += len(rec)

    def close(self) -> None:
        """Write the last chunk, the summary and the footer, then close the file."""
        self._close_chunk(force=True)
        f = self._f
        f.write(_record(Opcode.DATA_END, _U32.pack(0)))
        pos = self._pos + 9 + 4
        summary_start = pos
        groups: list[tuple[int, int, int]] = []

        def group(op: int, records: list[bytes]) -> None:
            nonlocal pos
            if not records:
                return
            blob = b"".join(records)
            f.write(blob)
            groups.append((op, pos, len(blob)))
            pos += len(blob)

        group(Opcode.SCHEMA, list(self._schemas.values()))
        group(Opcode.CHANNEL, list(self._channels.values()))
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(
            Opcode.METADATA_INDEX,
            [
                _record(Opcode.METADATA_INDEX, _U64.pack(o) + _U64.pack(n) + _s(name))
                for o, n, name in self._metadata
            ],
        )
        counts = b"".join(_U16.pack(c) + _U64.pack(n) for c, n in sorted(self._counts.items()))
        total = sum(self._counts.values())
        group(
            Opcode.STATISTICS,
            [
                _record(
                    Opcode.STATISTICS,
                    (
                        _U64.pack(total)
                        + _U16.pack(len(self._schemas))
                        + _U32.pack(len(self._channels))
                        + _U32.pack(0)
                        + _U32.pack(len(self._metadata))
                        + _U32.pack(len(self._chunk_indexes))
                        + _U64.pack(self._start if total else 0)
                        + _U64.pack(self._end if total else 0)
                        + _U32.pack(len(counts))
                        + counts
                    ),
                )
            ],
        )
        offsets_start = pos
        f.write(
            b"".join(
                _record(Opcode.SUMMARY_OFFSET, bytes([op]) + _U64.pack(start) + _U64.pack(length))
                for op, start, length in groups
            )
        )
        f.write(
            _record(Opcode.FOOTER, _U64.pack(summary_start) + _U64.pack(offsets_start) + _U32.pack(0)) + MAGIC
        )
        f.close()
