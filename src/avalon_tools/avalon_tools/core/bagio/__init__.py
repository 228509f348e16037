"""rosbag2 bags on disk: write (split, crash-safe), inspect, repair. Pure Python, no rclpy.

Layout is standard rosbag2 (metadata version 9, as ROS 2 Jazzy writes it):
``DIR/metadata.yaml`` plus ``DIR/<name>_<i>.mcap`` (default) or ``.db3`` files. One module
per job, as rosbags lays out its rosbag2 package:

* :mod:`.writer` - :class:`BagWriter`, splitting into files like ``ros2 bag record``;
* :mod:`.storage_mcap` / :mod:`.storage_sqlite3` - one storage each (written, checked,
  counted); MCAP records are written by :mod:`.mcapwrite`. Chunks are closed and the file
  flushed on :meth:`BagWriter.flush` (the recorder calls it twice a second), so a
  ``kill -9`` loses at most the data since the last flush;
* :mod:`.metadata` - the bag directory and ``metadata.yaml``; :mod:`.qos` - QoS profiles as
  rosbag2 stores them;
* :mod:`.repair` - :func:`repair_bag` rebuilds what a killed recorder left;
* :mod:`.info` - :func:`format_info`, laid out like ``ros2 bag info``;
* :mod:`.reader` - reading for playback and plots through rosbags' Reader
  (:func:`open_reader`), and counting what reached the disk of a live bag;
* :mod:`.errors` - :class:`BagError`.
"""

from __future__ import annotations

from .errors import BagError
from .info import format_info
from .metadata import (
    METADATA_VERSION,
    ROS_DISTRO,
    BagInfo,
    FileStats,
    TopicStats,
    build_metadata,
    check_bag_dir,
    read_info,
    write_metadata,
)
from .qos import INFINITE_NS, adapt_qos, make_qos, qos_time, qos_time_ns, qos_yaml
from .reader import FlushedCounter, flushed_counts, iter_raw, open_reader, unfinished_files
from .repair import RepairReport, repair_bag
from .writer import STORAGES, BagWriter

__all__ = [
    "INFINITE_NS",
    "METADATA_VERSION",
    "ROS_DISTRO",
    "STORAGES",
    "BagError",
    "BagInfo",
    "BagWriter",
    "FileStats",
    "FlushedCounter",
    "RepairReport",
    "TopicStats",
    "adapt_qos",
    "build_metadata",
    "check_bag_dir",
    "flushed_counts",
    "format_info",
    "iter_raw",
    "make_qos",
    "open_reader",
    "qos_time",
    "qos_time_ns",
    "qos_yaml",
    "read_info",
    "repair_bag",
    "unfinished_files",
    "write_metadata",
]
