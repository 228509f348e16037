"""``avalon bag info``: a bag's summary laid out like ``ros2 bag info`` (Jazzy)."""

from __future__ import annotations

import time

from .metadata import BagInfo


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
