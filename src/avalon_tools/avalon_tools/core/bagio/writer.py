"""Writing a rosbag2 bag directory (:class:`BagWriter`): split into files like ``ros2 bag record``,
crash-safe on every flush.

``metadata.yaml`` is written at open, on every split and at close; after a crash it is stale
and :func:`.repair.repair_bag` rewrites it from the files."""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rosbags.interfaces import Qos

from avalon_common.core.typestore import TypeDefinition

from .errors import BagError
from .metadata import FileStats, TopicStats, build_metadata, write_metadata
from .storage_mcap import McapFile
from .storage_sqlite3 import SqliteFile

STORAGES = ("mcap", "sqlite3")


_EXT = {"mcap": ".mcap", "sqlite3": ".db3"}


class BagWriter:
    """Writes one rosbag2 bag directory; thread-compatible (callers serialise access).

    ``max_bag_size`` bytes / ``max_bag_duration_s`` seconds (0 = no limit) split the bag into
    ``<name>_0``, ``<name>_1``, ... files like ``ros2 bag record``. Every file declares
    every topic known when it is opened or later. ``background_io`` (MCAP only; the
    recorder uses it): a thread writes the files, so :meth:`write`/:meth:`flush` never wait
    on the disk; :meth:`close` (and a split) waits until the file is complete.

    As a context manager (``with BagWriter(path) as bag: ...``) the bag is closed at the end
    of the block, also when the block raises, so what was written stays a finished bag.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        storage: str = "mcap",
        max_bag_size: int = 0,
        max_bag_duration_s: float = 0.0,
        chunk_size: int = 768 * 1024,
        compression: str = "none",
        background_io: bool = False,
    ) -> None:
        self.path = Path(path)
        if storage not in STORAGES:
            raise BagError(f"unknown storage '{storage}' (choose from: {', '.join(STORAGES)})")
        if self.path.exists():
            raise BagError(f"output '{self.path}' exists already, not overwriting (choose another -o)")
        if max_bag_size < 0 or max_bag_duration_s < 0:
            raise BagError("max bag size and duration must be >= 0 (0 = no splitting)")
        try:
            self.path.mkdir(parents=True)
        except OSError as exc:
            raise BagError(f"cannot create bag directory '{self.path}': {exc.strerror}") from None
        self.storage = storage
        self._background_io = background_io
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration_s * 1e9)
        self._chunk_size = chunk_size
        if compression not in ("none", "zstd", "lz4"):
            raise BagError(f"unknown compression '{compression}' (choose from: none, zstd, lz4)")
        self._compression = "" if compression == "none" else compression
        self.topics: list[TopicStats] = []
        self._typedefs: list[TypeDefinition] = []
        self.files: list[FileStats] = []
        self._file: McapFile | SqliteFile | None = None
        self._open_file()

    def _file_name(self, index: int) -> str:
        return f"{self.path.name}_{index}{_EXT[self.storage]}"

    def _open_file(self) -> None:
        name = self._file_name(len(self.files))
        path = self.path / name
        self._file = (
            McapFile(path, self._chunk_size, self._compression, self._background_io)
            if self.storage == "mcap"
            else SqliteFile(path)
        )
        self.files.append(FileStats(name))
        for i, (topic, typedef) in enumerate(zip(self.topics, self._typedefs, strict=False)):
            self._file.add_topic(i + 1, topic, typedef)
        self._file.flush()
        write_metadata(self.path, self.metadata())

    def metadata(self) -> dict[str, Any]:
        """The metadata of what was written so far."""
        return build_metadata(self.storage, self.files, self.topics)

    def add_topic(self, name: str, typedef: TypeDefinition, offered_qos: Sequence[Qos] = ()) -> int:
        """Declare a topic; returns its id for :meth:`write`. Names are stored as given ('/a/b')."""
        if self._file is None:
            raise BagError(f"bag '{self.path}' is closed")
        topic = TopicStats(name=name, msgtype=typedef.msgtype, qos=list(offered_qos), rihs01=typedef.rihs01)
        self.topics.append(topic)
        self._typedefs.append(typedef)
        topic_id = len(self.topics)
        self._file.add_topic(topic_id, topic, typedef)
        return topic_id

    def write(self, topic_id: int, timestamp_ns: int, data: bytes) -> None:
        """Append one serialized (CDR) message, splitting the bag first if a limit is reached."""
        f = self._file
        if f is None:
            raise BagError(f"bag '{self.path}' is closed")
        cur = self.files[-1]
        if cur.count and (
            (self.max_bag_size and f.size() >= self.max_bag_size)
            or (self.max_bag_duration_ns and timestamp_ns - cur.start_ns >= self.max_bag_duration_ns)
        ):
            self._split()
            f = self._file
            cur = self.files[-1]
        f.write(topic_id, timestamp_ns, data)  # type: ignore[union-attr]
        cur.add(timestamp_ns)
        self.topics[topic_id - 1].count += 1

    def write_many(self, items: Sequence[tuple[int, int, bytes]]) -> None:
        """Append ``(topic id, timestamp ns, CDR bytes)`` messages in the given order (the
        recorder's batch path); the same result as :meth:`write` per item. With a size or
        duration limit it is exactly that, so a split falls between the right two messages."""
        if not items:
            return
        if self.max_bag_size or self.max_bag_duration_ns:
            for tid, ts, data in items:
                self.write(tid, ts, data)
            return
        f = self._file
        if f is None:
            raise BagError(f"bag '{self.path}' is closed")
        f.write_many(items)
        stamps = [ts for _, ts, _ in items]
        self.files[-1].add_many(min(stamps), max(stamps), len(items))
        topics = self.topics
        for tid, n in Counter(tid for tid, _, _ in items).items():
            topics[tid - 1].count += n

    def _split(self) -> None:
        assert self._file is not None
        self._file.close(self.metadata())
        self._open_file()

    def flush(self) -> None:
        """Make everything written so far survive a kill of this process."""
        if self._file is not None:
            self._file.flush()

    def close(self) -> dict[str, Any]:
        """Finish the last file and write the final metadata.yaml; returns the metadata."""
        meta = self.metadata()
        if self._file is not None:
            self._file.close(meta)
            self._file = None
            write_metadata(self.path, meta)
        return meta

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)
