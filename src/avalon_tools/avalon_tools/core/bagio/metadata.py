"""A bag directory and its ``metadata.yaml`` (rosbag2 metadata version 9, as ROS 2 Jazzy writes it):
the statistics of topics and storage files, writing the file and reading it back."""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

from .errors import BagError

METADATA_VERSION = 9

ROS_DISTRO = "jazzy"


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


def storage_files(bag: Path) -> list[Path]:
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
        if storage_files(bag):
            raise BagError(f"'{bag}' has no metadata.yaml (recorder killed?); run `avalon bag repair {bag}`")
        raise BagError(f"'{bag}' is not a bag directory (no metadata.yaml, no .mcap or .db3 files)")
    return bag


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
