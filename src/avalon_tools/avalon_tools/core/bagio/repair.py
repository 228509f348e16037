"""Repairing what a killed recorder left: unfinished MCAP files are rewritten from their complete
records, SQLite files are recovered by SQLite itself (WAL), and ``metadata.yaml`` is rebuilt from
every storage file."""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass, replace
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from .errors import BagError
from .mcapwrite import McapStream
from .metadata import FileStats, TopicStats, build_metadata, storage_files, write_metadata
from .storage_mcap import mcap_complete, mcap_stats
from .storage_sqlite3 import mark_closed, sqlite_complete, sqlite_stats


@dataclass
class RepairReport:
    """What :func:`repair_bag` did."""

    rewritten: list[str]  # files whose index/footer was rebuilt
    messages: int  # messages in the repaired bag
    dropped_bytes: int  # trailing bytes of unfinished records that were cut off
    last_message_ns: int  # timestamp of the last message kept


def salvage_mcap(path: Path) -> tuple[Path, int]:
    """Rewrite an unfinished MCAP from its complete records; returns (tmp path, bytes dropped)."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    good_end = 0
    with open(path, "rb") as f:
        reader = StreamReader(f, emit_chunks=False, validate_crcs=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    messages.append(rec)
                good_end = f.tell()
        except (McapError, EOFError, ValueError, OSError, IndexError, struct.error):
            pass  # the first torn record: everything before it is kept
        size = f.seek(0, os.SEEK_END)
    tmp = path.with_name(path.name + ".repair")
    if tmp.exists():
        tmp.unlink()
    w = McapStream(tmp, library="avalon_tools repair")
    for sid, sc in schemas.items():
        w.add_schema(sid, sc.name, sc.encoding, sc.data)
    for cid, ch in channels.items():
        w.add_channel(cid, ch.schema_id, ch.topic, ch.message_encoding, ch.metadata)
    for m in sorted(messages, key=lambda r: r.log_time):
        if m.channel_id in channels:
            w.write(m.channel_id, m.log_time, m.data, m.sequence)
    w.close()
    return tmp, max(0, size - good_end)


def repair_bag(path: str | os.PathLike[str]) -> RepairReport:
    """Rebuild what a killed recorder left: unfinished MCAP files and ``metadata.yaml``.

    Unfinished MCAP files are rewritten from their complete records (chunks that reached
    the disk); a torn record at the end is dropped. SQLite files are recovered by SQLite
    itself (WAL). Then metadata.yaml is written anew from every storage file.
    """
    bag = Path(path)
    if not bag.exists():
        raise BagError(f"bag '{bag}' does not exist")
    if not bag.is_dir():
        raise BagError(f"'{bag}' is not a bag directory")
    files = storage_files(bag)
    if not files:
        raise BagError(f"'{bag}' is not a bag directory (no .mcap or .db3 files to repair)")
    kinds = {p.suffix for p in files}
    if len(kinds) > 1:
        raise BagError(f"'{bag}' mixes .mcap and .db3 files; cannot tell which storage it is")
    rewritten: list[str] = []
    dropped = 0
    for p in files:
        if p.suffix == ".mcap" and not mcap_complete(p):
            tmp, cut = salvage_mcap(p)
            os.replace(tmp, p)
            rewritten.append(p.name)
            dropped += cut
        elif p.suffix == ".db3" and not sqlite_complete(p):
            rewritten.append(p.name)
    all_files: list[FileStats] = []
    merged: dict[tuple[str, str], TopicStats] = {}
    for p in files:
        fs, topics = mcap_stats(p, bag) if p.suffix == ".mcap" else sqlite_stats(p, bag)
        all_files.append(fs)
        for t in topics:
            key = (t.name, t.msgtype)
            if key in merged:
                merged[key].count += t.count
            else:
                merged[key] = replace(t)
    storage = "mcap" if ".mcap" in kinds else "sqlite3"
    meta = build_metadata(storage, all_files, list(merged.values()))
    for p in files:
        if p.suffix == ".db3" and p.name in rewritten:
            mark_closed(p, meta)
    write_metadata(bag, meta)
    last = max((f.end_ns for f in all_files if f.count), default=0)
    return RepairReport(
        rewritten=rewritten,
        messages=sum(f.count for f in all_files),
        dropped_bytes=dropped,
        last_message_ns=last,
    )
