"""Reading a bag: rosbags' Reader for playback and plots (:func:`open_reader`, :func:`iter_raw`),
unfinished files, and the messages that reached the disk of a bag still being written."""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

from rosbags.rosbag2 import Reader, ReaderError

from .errors import BagError
from .metadata import check_bag_dir, storage_files
from .storage_mcap import McapCounter, mcap_complete
from .storage_sqlite3 import sqlite_complete, sqlite_counts


def unfinished_files(bag: Path) -> list[Path]:
    """Storage files a killed recorder left without their index/footer or metadata row."""
    out = []
    for p in storage_files(bag):
        ok = mcap_complete(p) if p.suffix == ".mcap" else sqlite_complete(p)
        if not ok:
            out.append(p)
    return out


def open_reader(path: str | os.PathLike[str]) -> Reader:
    """An open rosbags Reader; BagError for a missing, foreign or unfinished bag."""
    bag = check_bag_dir(path)
    broken = unfinished_files(bag)
    if broken:
        raise BagError(
            f"bag '{bag}' was not closed cleanly ({broken[0].name} is unfinished); "
            f"run `avalon bag repair {bag}`"
        )
    reader = Reader(bag)
    try:
        reader.open()
    except (ReaderError, OSError, KeyError, ValueError) as exc:
        raise BagError(f"cannot read bag '{bag}': {exc}") from None
    return reader


def iter_raw(
    path: str | os.PathLike[str], topics: Sequence[str] | None = None, start_ns: int | None = None
) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, msgtype, timestamp ns, CDR bytes) of a bag in time order, optionally filtered."""
    reader = open_reader(path)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if topics is not None and not conns:
            return
        for conn, ts, data in reader.messages(connections=conns, start=start_ns):
            yield conn.topic, conn.msgtype, ts, data
    finally:
        reader.close()


class FlushedCounter:
    """Messages per topic that reached the disk, also while a recorder is still writing.

    Incremental for MCAP files (:class:`.storage_mcap.McapCounter`), so a caller can poll a
    large live bag; SQLite files are counted with a query on the committed rows.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.bag = Path(path)
        self._mcap = McapCounter()

    def counts(self) -> dict[str, int]:
        """Topic -> messages on disk now."""
        out: dict[str, int] = {}
        if not self.bag.is_dir():
            return out
        for p in storage_files(self.bag):
            if p.suffix == ".mcap":
                self._mcap.scan(p)
            else:
                for name, n in sqlite_counts(p).items():
                    out[name] = out.get(name, 0) + n
        for name, n in self._mcap.counts.items():
            out[name] = out.get(name, 0) + n
        return out


def flushed_counts(path: str | os.PathLike[str]) -> dict[str, int]:
    """Messages per topic that reached the disk so far (see :class:`FlushedCounter`)."""
    return FlushedCounter(path).counts()
