"""SQLite3 storage files of a bag: rosbag2's schema (version 4) in WAL mode, committed on every
flush, so a ``kill -9`` loses at most what came since the last flush; finished-file check,
statistics and message counts for repair and for counting a live bag."""

from __future__ import annotations

import sqlite3
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from rosbags.rosbag2.metadata import parse_qos

from avalon_common.core.typestore import TypeDefinition

from .errors import BagError
from .metadata import METADATA_VERSION, FileStats, TopicStats
from .qos import qos_yaml

# rosbag2's SQLite schema version 4 (what rosbags and Jazzy's sqlite3 plugin write).
SQLITE_SCHEMA = """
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


def _insert_metadata(db: sqlite3.Connection, metadata: dict[str, Any]) -> None:
    """The metadata row a clean close writes last (what tells a finished file)."""
    db.execute(
        "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
        (METADATA_VERSION, yaml.safe_dump(metadata["rosbag2_bagfile_information"], sort_keys=False)),
    )


class SqliteFile:
    """One rosbag2 SQLite3 file in WAL mode: a commit per flush survives ``kill -9``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        if path.exists():
            raise BagError(f"{path} exists already, not overwriting")
        self._db = sqlite3.connect(str(path), check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(SQLITE_SCHEMA)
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
        _insert_metadata(self._db, metadata)
        self._db.commit()
        self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        self._db.execute("PRAGMA journal_mode=DELETE")
        self._db.close()


def sqlite_complete(path: Path) -> bool:
    """True when the SQLite file got its metadata row at close."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            return db.execute("SELECT count(*) FROM metadata").fetchone()[0] > 0
        finally:
            db.close()
    except sqlite3.Error:
        return False


def sqlite_stats(path: Path, bag: Path) -> tuple[FileStats, list[TopicStats]]:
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


def mark_closed(path: Path, metadata: dict[str, Any]) -> None:
    """Give a recovered file the metadata row a clean close would have written."""
    db = sqlite3.connect(str(path))
    try:
        _insert_metadata(db, metadata)
        db.commit()
        db.execute("PRAGMA journal_mode=DELETE")
    finally:
        db.close()


def sqlite_counts(path: Path) -> dict[str, int]:
    """Topic -> committed messages of a file, also while it is being written ({} if unreadable)."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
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
