"""rosbag2 bags on disk: write (split, crash-safe), inspect, repair. Pure Python, no rclpy.

Layout is standard rosbag2 (metadata version 9, as ROS 2 Jazzy writes it):
``DIR/metadata.yaml`` plus ``DIR/<name>_<i>.mcap`` (default) or ``.db3`` files.

* MCAP files are written by :mod:`.mcapwrite` (a lean writer; the `mcap` library reads,
  validates and repairs them): ``ros2`` profile, ``ros2msg`` schemas
  (text from :mod:`.typestore`), ``cdr`` channels whose metadata carries
  ``offered_qos_profiles`` and ``topic_type_hash`` like rosbag2's MCAP plugin. Chunks are
  closed and the file flushed on :meth:`BagWriter.flush` (the recorder calls it twice a
  second), so a ``kill -9`` loses at most the data since the last flush; the file then
  lacks its summary and footer, which :func:`repair_bag` rebuilds.
* SQLite3 files use rosbag2's schema (version 4) in WAL mode, committed on every flush.
* ``metadata.yaml`` is written at open, on every split and at close; after a crash it is
  stale and :func:`repair_bag` rewrites it from the files.

Reading for playback and plots goes through rosbags' Reader/AnyReader (:func:`open_reader`).
"""

from __future__ import annotations

import os
import re
import sqlite3
import struct
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

from avalon_common.core.typestore import TypeDefinition

from .mcapwrite import McapStream

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGES = ("mcap", "sqlite3")
_EXT = {"mcap": ".mcap", "sqlite3": ".db3"}
INFINITE_NS = 2**63 - 1  # rclpy's Infinite duration; rosbag2 writes it as {sec: 9223372036, nsec: 854775807}


class BagError(Exception):
    """A bag problem the user can act on; the message is one line naming the bag and the problem."""


# --- QoS ---------------------------------------------------------------------------------------


def qos_time(ns: int) -> QosTime:
    """A rosbags QosTime from nanoseconds (infinite and 0 stay what they are)."""
    ns = int(min(max(ns, 0), INFINITE_NS))
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def qos_time_ns(t: QosTime) -> int:
    """Nanoseconds of a rosbags QosTime."""
    return min(INFINITE_NS, int(t.sec) * 1_000_000_000 + int(t.nsec))


def make_qos(
    reliability: str = "reliable", durability: str = "volatile", depth: int = 10, history: str = "keep_last"
) -> Qos:
    """A rosbags Qos from policy names (as in ros2cli: reliable/best_effort, volatile/transient_local)."""
    return Qos(
        QosHistory[history.upper()],
        depth,
        QosReliability[reliability.upper()],
        QosDurability[durability.upper()],
        qos_time(INFINITE_NS),
        qos_time(INFINITE_NS),
        QosLiveliness.AUTOMATIC,
        qos_time(INFINITE_NS),
        False,
    )


def qos_yaml(profiles: Sequence[Qos]) -> str:
    """offered_qos_profiles as the YAML string rosbag2 stores in MCAP channels and SQLite topics."""
    return (
        yaml.safe_dump(dump_qos_v9(list(profiles)), sort_keys=False, default_flow_style=False).strip()
        if profiles
        else ""
    )


def adapt_qos(offered: Sequence[Qos], depth: int = 10) -> Qos:
    """QoS that connects to every offered profile and keeps what they promise (rosbag2/ros2cli rule).

    Reliable only if every publisher is reliable; transient local only if every publisher
    is transient local. No offers: reliable, volatile.
    """
    if not offered:
        return make_qos("reliable", "volatile", depth)
    reliable = all(q.reliability == QosReliability.RELIABLE for q in offered)
    latched = all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    return make_qos(
        "reliable" if reliable else "best_effort", "transient_local" if latched else "volatile", depth
    )


# --- metadata ----------------------------------------------------------------------------------


@dataclass
class TopicStats:
    """One topic of a bag."""

    name: str
    msgtype: str
    qos: list[Qos] = field(default_factory=list)
    rihs01: str = ""
    count: int = 0
    serialization_format: str = "cdr"


@dataclass
class FileStats:
    """One storage file of a bag."""

    path: str  # relative to the bag directory
    start_ns: int = 0
    end_ns: int = 0  # timestamp of the last message
    count: int = 0

    def add(self, timestamp_ns: int) -> None:
        if self.count == 0:
            self.start_ns = self.end_ns = timestamp_ns
        else:
            self.start_ns = min(self.start_ns, timestamp_ns)
            self.end_ns = max(self.end_ns, timestamp_ns)
        self.count += 1

    def add_many(self, lo_ns: int, hi_ns: int, n: int) -> None:
        """``n`` messages stamped between ``lo_ns`` and ``hi_ns``."""
        if n <= 0:
            return
        if self.count == 0:
            self.start_ns, self.end_ns = lo_ns, hi_ns
        else:
            self.start_ns = min(self.start_ns, lo_ns)
            self.end_ns = max(self.end_ns, hi_ns)
        self.count += n


def build_metadata(storage: str, files: Sequence[FileStats], topics: Sequence[TopicStats]) -> dict[str, Any]:
    """The ``metadata.yaml`` mapping of rosbag2 version 9."""
    used = [f for f in files if f.count]
    start = min((f.start_ns for f in used), default=0)
    end = max((f.end_ns for f in used), default=0)
    return {
        "rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": storage,
            "duration": {"nanoseconds": max(0, end - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.count for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msgtype,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": dump_qos_v9(t.qos),
                        "type_description_hash": t.rihs01,
                    },
                    "message_count": t.count,
                }
                for t in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in files],
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                    "duration": {"nanoseconds": max(0, f.end_ns - f.start_ns)},
                    "message_count": f.count,
                }
                for f in files
            ],
            "custom_data": None,
            "ros_distro": ROS_DISTRO,
        }
    }


def write_metadata(bag: Path, metadata: dict[str, Any]) -> None:
    """Write ``metadata.yaml`` atomically (tmp + rename)."""
    tmp = bag / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False))
    os.replace(tmp, bag / "metadata.yaml")


# --- storage files -----------------------------------------------------------------------------


class _McapFile:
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


# rosbag2's SQLite schema version 4 (what rosbags and Jazzy's sqlite3 plugin write).
_SQLITE_SCHEMA = """
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
  serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL,
  encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema(schema_version, ros_distro) VALUES (4, 'jazzy');
"""


class _SqliteFile:
    """One rosbag2 SQLite3 file in WAL mode: a commit per flush survives ``kill -9``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        if path.exists():
            raise BagError(f"{path} exists already, not overwriting")
        self._db = sqlite3.connect(str(path), check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SQLITE_SCHEMA)
        self._types: set[str] = set()
        self._bytes = 0

    def add_topic(self, topic_id: int, topic: TopicStats, typedef: TypeDefinition) -> None:
        if typedef.msgtype not in self._types:
            self._db.execute(
                "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, "
                "type_description_hash) VALUES (?, ?, ?, ?)",
                (typedef.msgtype, "ros2msg", typedef.msgdef, typedef.rihs01),
            )
            self._types.add(typedef.msgtype)
        self._db.execute(
            "INSERT INTO topics VALUES (?, ?, ?, ?, ?, ?)",
            (topic_id, topic.name, topic.msgtype, "cdr", qos_yaml(topic.qos), typedef.rihs01),
        )

    def write(self, topic_id: int, timestamp_ns: int, data: bytes) -> None:
        self._db.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
            (topic_id, timestamp_ns, data),
        )
        self._bytes += len(data) + 24

    def write_many(self, items: Sequence[tuple[int, int, bytes]]) -> None:
        self._db.executemany("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", items)
        self._bytes += sum(len(data) for _, _, data in items) + 24 * len(items)

    def size(self) -> int:
        return self._bytes

    def flush(self) -> None:
        self._db.commit()

    def close(self, metadata: dict[str, Any]) -> None:
        self._db.execute(
            "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
            (METADATA_VERSION, yaml.safe_dump(metadata["rosbag2_bagfile_information"], sort_keys=False)),
        )
        self._db.commit()
        self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        self._db.execute("PRAGMA journal_mode=DELETE")
        self._db.close()


# --- writer ------------------------------------------------------------------------------------


class BagWriter:
    """Writes one rosbag2 bag directory; thread-compatible (callers serialise access).

    ``max_bag_size`` bytes / ``max_bag_duration_s`` seconds (0 = no limit) split the bag into
    ``<name>_0``, ``<name>_1``, ... files like ``ros2 bag record``. Every file declares
    every topic known when it is opened or later. ``background_io`` (MCAP only; the
    recorder uses it): a thread writes the files, so :meth:`write`/:meth:`flush` never wait
    on the disk; :meth:`close` (and a split) waits until the file is complete.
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
        self._file: _McapFile | _SqliteFile | None = None
        self._open_file()

    def _file_name(self, index: int) -> str:
        return f"{self.path.name}_{index}{_EXT[self.storage]}"

    def _open_file(self) -> None:
        name = self._file_name(len(self.files))
        path = self.path / name
        self._file = (
            _McapFile(path, self._chunk_size, self._compression, self._background_io)
            if self.storage == "mcap"
            else _SqliteFile(path)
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

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)


# --- reading metadata, info ---------------------------------------------------------------------


@dataclass
class BagInfo:
    """What ``ros2 bag info`` shows."""

    path: Path
    storage: str
    files: list[FileStats]
    topics: list[TopicStats]
    start_ns: int
    duration_ns: int
    message_count: int
    ros_distro: str
    version: int
    size_bytes: int


def _storage_files(bag: Path) -> list[Path]:
    """The .mcap/.db3 files of a bag directory, in split order."""

    def key(p: Path) -> tuple[int, str]:
        m = re.search(r"_(\d+)$", p.stem)
        return (int(m.group(1)) if m else -1, p.name)

    return sorted((p for p in bag.iterdir() if p.suffix in (".mcap", ".db3") and p.is_file()), key=key)


def check_bag_dir(path: str | os.PathLike[str]) -> Path:
    """The bag directory, or BagError: missing path, not a directory, no metadata.yaml."""
    bag = Path(path)
    if not bag.exists():
        raise BagError(f"bag '{bag}' does not exist")
    if not bag.is_dir():
        if bag.suffix in (".mcap", ".db3"):
            raise BagError(f"'{bag}' is a storage file; give its bag directory '{bag.parent}'")
        raise BagError(f"'{bag}' is not a bag directory")
    if not (bag / "metadata.yaml").is_file():
        if _storage_files(bag):
            raise BagError(f"'{bag}' has no metadata.yaml (recorder killed?); run `avalon bag repair {bag}`")
        raise BagError(f"'{bag}' is not a bag directory (no metadata.yaml, no .mcap or .db3 files)")
    return bag


def _mcap_complete(path: Path) -> bool:
    """True when the MCAP file ends with its footer magic (a clean close)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            if f.tell() < 8 + 37:
                return False
            f.seek(-8, os.SEEK_END)
            return f.read(8) == b"\x89MCAP0\r\n"
    except OSError:
        return False


def _sqlite_complete(path: Path) -> bool:
    """True when the SQLite file got its metadata row at close."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            return db.execute("SELECT count(*) FROM metadata").fetchone()[0] > 0
        finally:
            db.close()
    except sqlite3.Error:
        return False


def unfinished_files(bag: Path) -> list[Path]:
    """Storage files a killed recorder left without their index/footer or metadata row."""
    out = []
    for p in _storage_files(bag):
        ok = _mcap_complete(p) if p.suffix == ".mcap" else _sqlite_complete(p)
        if not ok:
            out.append(p)
    return out


def read_info(path: str | os.PathLike[str]) -> BagInfo:
    """Parse ``metadata.yaml`` of a bag; BagError names what is wrong."""
    bag = check_bag_dir(path)
    try:
        raw = yaml.safe_load((bag / "metadata.yaml").read_text())
        m = raw["rosbag2_bagfile_information"]
        topics = [
            TopicStats(
                name=t["topic_metadata"]["name"],
                msgtype=t["topic_metadata"]["type"],
                qos=parse_qos(t["topic_metadata"].get("offered_qos_profiles") or []),
                rihs01=t["topic_metadata"].get("type_description_hash", ""),
                count=int(t["message_count"]),
                serialization_format=t["topic_metadata"].get("serialization_format", "cdr"),
            )
            for t in m.get("topics_with_message_count") or []
        ]
        files = [
            FileStats(
                path=f["path"],
                start_ns=int(f["starting_time"]["nanoseconds_since_epoch"]),
                end_ns=int(f["starting_time"]["nanoseconds_since_epoch"]) + int(f["duration"]["nanoseconds"]),
                count=int(f["message_count"]),
            )
            for f in m.get("files") or []
        ]
        if not files:
            files = [FileStats(path=p) for p in m.get("relative_file_paths") or []]
        size = sum((bag / f.path).stat().st_size for f in files if (bag / f.path).exists())
        return BagInfo(
            path=bag,
            storage=str(m["storage_identifier"]),
            files=files,
            topics=topics,
            start_ns=int(m["starting_time"]["nanoseconds_since_epoch"]),
            duration_ns=int(m["duration"]["nanoseconds"]),
            message_count=int(m["message_count"]),
            ros_distro=str(m.get("ros_distro") or ""),
            version=int(m.get("version", 0)),
            size_bytes=size,
        )
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise BagError(
            f"'{bag}/metadata.yaml' is not rosbag2 metadata ({type(exc).__name__}: {exc})"
        ) from None


def _human_size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} TiB"


def _stamp(ns: int) -> str:
    sec, nsec = divmod(ns, 1_000_000_000)
    return f"{time.strftime('%b %d %Y %H:%M:%S', time.localtime(sec))}.{nsec:09d} ({sec}.{nsec:09d})"


def format_info(info: BagInfo) -> str:
    """Text laid out like ``ros2 bag info`` (Jazzy)."""
    pad = " " * 19
    lines = []
    for i, f in enumerate(info.files):
        lines.append(("Files:             " if i == 0 else pad) + f.path)
    if not info.files:
        lines.append("Files:             ")
    sec, nsec = divmod(info.duration_ns, 1_000_000_000)
    lines += [
        f"Bag size:          {_human_size(info.size_bytes)}",
        f"Storage id:        {info.storage}",
        f"ROS Distro:        {info.ros_distro or 'unknown'}",
        f"Duration:          {sec}.{nsec:09d}s",
        f"Start:             {_stamp(info.start_ns)}" if info.message_count else "Start:             ",
        f"End:               {_stamp(info.start_ns + info.duration_ns)}"
        if info.message_count
        else "End:               ",
        f"Messages:          {info.message_count}",
    ]
    if not info.topics:
        lines.append("Topic information: ")
    width = max((len(t.name) for t in info.topics), default=0)
    for i, t in enumerate(info.topics):
        head = "Topic information: " if i == 0 else pad
        lines.append(
            f"{head}Topic: {t.name:<{width}} | Type: {t.msgtype} | Count: {t.count} | "
            f"Serialization Format: {t.serialization_format}"
        )
    lines += ["Service:           0", "Service information: "]
    return "\n".join(lines)


# --- repair ------------------------------------------------------------------------------------


@dataclass
class RepairReport:
    """What :func:`repair_bag` did."""

    rewritten: list[str]  # files whose index/footer was rebuilt
    messages: int  # messages in the repaired bag
    dropped_bytes: int  # trailing bytes of unfinished records that were cut off
    last_message_ns: int  # timestamp of the last message kept


def _salvage_mcap(path: Path) -> tuple[Path, int]:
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


def _mcap_stats(path: Path, bag: Path) -> tuple[FileStats, list[TopicStats]]:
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


def _sqlite_stats(path: Path, bag: Path) -> tuple[FileStats, list[TopicStats]]:
    db = sqlite3.connect(str(path))  # opening rolls back a torn transaction / replays the WAL
    try:
        rows = db.execute(
            "SELECT id, name, type, serialization_format, offered_qos_profiles, "
            "type_description_hash FROM topics"
        ).fetchall()
        counts = dict(db.execute("SELECT topic_id, count(*) FROM messages GROUP BY topic_id").fetchall())
        lo, hi, n = db.execute("SELECT min(timestamp), max(timestamp), count(*) FROM messages").fetchone()
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    except sqlite3.Error as exc:
        raise BagError(f"'{path}' is not a rosbag2 SQLite file: {exc}") from None
    finally:
        db.close()
    topics = [
        TopicStats(
            name=r[1],
            msgtype=r[2],
            serialization_format=r[3],
            qos=parse_qos(r[4] or []),
            rihs01=r[5],
            count=counts.get(r[0], 0),
        )
        for r in rows
    ]
    return FileStats(path=str(path.relative_to(bag)), start_ns=lo or 0, end_ns=hi or 0, count=n), topics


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
    files = _storage_files(bag)
    if not files:
        raise BagError(f"'{bag}' is not a bag directory (no .mcap or .db3 files to repair)")
    kinds = {p.suffix for p in files}
    if len(kinds) > 1:
        raise BagError(f"'{bag}' mixes .mcap and .db3 files; cannot tell which storage it is")
    rewritten: list[str] = []
    dropped = 0
    for p in files:
        if p.suffix == ".mcap" and not _mcap_complete(p):
            tmp, cut = _salvage_mcap(p)
            os.replace(tmp, p)
            rewritten.append(p.name)
            dropped += cut
        elif p.suffix == ".db3" and not _sqlite_complete(p):
            rewritten.append(p.name)
    all_files: list[FileStats] = []
    merged: dict[tuple[str, str], TopicStats] = {}
    for p in files:
        fs, topics = _mcap_stats(p, bag) if p.suffix == ".mcap" else _sqlite_stats(p, bag)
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
        if p.suffix == ".db3" and p.name in rewritten:  # mark it closed, as a clean close would
            db = sqlite3.connect(str(p))
            try:
                db.execute(
                    "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
                    (METADATA_VERSION, yaml.safe_dump(meta["rosbag2_bagfile_information"], sort_keys=False)),
                )
                db.commit()
                db.execute("PRAGMA journal_mode=DELETE")
            finally:
                db.close()
    write_metadata(bag, meta)
    last = max((f.end_ns for f in all_files if f.count), default=0)
    return RepairReport(
        rewritten=rewritten,
        messages=sum(f.count for f in all_files),
        dropped_bytes=dropped,
        last_message_ns=last,
    )


class FlushedCounter:
    """Messages per topic that reached the disk, also while a recorder is still writing.

    Incremental: each call scans only what was appended since the last one (MCAP record
    headers; message payloads are skipped), so a caller can poll a large live bag. SQLite
    files are counted with a query on the committed rows.
    """

    _MAGIC = b"\x89MCAP0\r\n"

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.bag = Path(path)
        self._state: dict[Path, tuple[int, bool]] = {}  # file -> (next record offset, complete)
        self._channels: dict[tuple[Path, int], str] = {}
        self._mcap_counts: dict[str, int] = {}

    def counts(self) -> dict[str, int]:
        """Topic -> messages on disk now."""
        out: dict[str, int] = {}
        if not self.bag.is_dir():
            return out
        for p in _storage_files(self.bag):
            if p.suffix == ".mcap":
                self._scan_mcap(p)
            else:
                for name, n in self._sqlite_counts(p).items():
                    out[name] = out.get(name, 0) + n
        for name, n in self._mcap_counts.items():
            out[name] = out.get(name, 0) + n
        return out

    @staticmethod
    def _sqlite_counts(p: Path) -> dict[str, int]:
        try:
            db = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
            try:
                rows = db.execute(
                    "SELECT t.name, count(m.id) FROM topics t LEFT JOIN messages m "
                    "ON m.topic_id = t.id GROUP BY t.id"
                ).fetchall()
            finally:
                db.close()
        except sqlite3.Error:
            return {}
        return {name: n for name, n in rows}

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
            if op == 0x04:  # channel: id u16, schema id u16, topic string
                (cid,) = unpack("<H", buf, body)
                (n,) = unpack("<I", buf, body + 4)
                topic = bytes(buf[body + 8 : body + 8 + n]).decode()
                self._channels[(p, cid)] = topic
                self._mcap_counts.setdefault(topic, 0)
            elif op == 0x05:  # message: channel id u16 first
                (cid,) = unpack("<H", buf, body)
                known = self._channels.get((p, cid))
                if known is not None:
                    self._mcap_counts[known] += 1
            elif op == 0x06 and top:  # chunk: times, sizes, crc, compression, records
                (clen,) = unpack("<I", buf, body + 28)
                comp = bytes(buf[body + 32 : body + 32 + clen]).decode()
                rec_off = body + 32 + clen
                (rlen,) = unpack("<Q", buf, rec_off)
                data = buf[rec_off + 8 : rec_off + 8 + rlen]
                if comp:
                    (usize,) = unpack("<Q", buf, body + 16)
                    data = memoryview(_decompress(comp, bytes(data), usize))
                self._records(p, data, 0, False)
            elif op == 0x02 and top:  # footer: the file is complete
                self._state[p] = (body + length, True)
                return body + length
            pos = body + length
        return pos

    def _scan_mcap(self, p: Path) -> None:
        offset, done = self._state.get(p, (len(self._MAGIC), False))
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


def flushed_counts(path: str | os.PathLike[str]) -> dict[str, int]:
    """Messages per topic that reached the disk so far (see :class:`FlushedCounter`)."""
    return FlushedCounter(path).counts()


# --- reading ------------------------------------------------------------------------------------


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
