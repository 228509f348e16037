"""QoS profiles as rosbag2 stores them: rosbags' Qos from and to nanoseconds, policy names, YAML."""

from __future__ import annotations

from collections.abc import Sequence

import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9

INFINITE_NS = 2**63 - 1  # rclpy's Infinite duration; rosbag2 writes it as {sec: 9223372036, nsec: 854775807}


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
