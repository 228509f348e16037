"""rclpy glue shared by the tool nodes and verbs: QoS matching, graph look-ups, CLI nodes.

QoS for subscriptions follows ros2cli (`ros2 topic echo`) and rosbag2: reliable only when
every publisher offers reliable, transient local only when every publisher offers it, so
the subscription matches every publisher and still gets latched samples.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability

from ..core.bagio import adapt_qos, qos_time, qos_time_ns
from ..core.echo import MessageFieldError, import_message_class
from ..core.errors import CliError

_R2B_REL = {
    ReliabilityPolicy.RELIABLE: QosReliability.RELIABLE,
    ReliabilityPolicy.BEST_EFFORT: QosReliability.BEST_EFFORT,
    ReliabilityPolicy.SYSTEM_DEFAULT: QosReliability.SYSTEM_DEFAULT,
}
_R2B_DUR = {
    DurabilityPolicy.VOLATILE: QosDurability.VOLATILE,
    DurabilityPolicy.TRANSIENT_LOCAL: QosDurability.TRANSIENT_LOCAL,
    DurabilityPolicy.SYSTEM_DEFAULT: QosDurability.SYSTEM_DEFAULT,
}
_R2B_HIS = {
    HistoryPolicy.KEEP_LAST: QosHistory.KEEP_LAST,
    HistoryPolicy.KEEP_ALL: QosHistory.KEEP_ALL,
    HistoryPolicy.SYSTEM_DEFAULT: QosHistory.SYSTEM_DEFAULT,
}
_R2B_LIV = {
    LivelinessPolicy.AUTOMATIC: QosLiveliness.AUTOMATIC,
    LivelinessPolicy.MANUAL_BY_TOPIC: QosLiveliness.MANUAL_BY_TOPIC,
    LivelinessPolicy.SYSTEM_DEFAULT: QosLiveliness.SYSTEM_DEFAULT,
}


def to_bag_qos(p: QoSProfile) -> Qos:
    """rclpy QoSProfile (e.g. a publisher's offered profile) -> rosbags Qos for the bag."""
    return Qos(
        _R2B_HIS.get(p.history, QosHistory.UNKNOWN),
        int(p.depth),
        _R2B_REL.get(p.reliability, QosReliability.UNKNOWN),
        _R2B_DUR.get(p.durability, QosDurability.UNKNOWN),
        qos_time(p.deadline.nanoseconds),
        qos_time(p.lifespan.nanoseconds),
        _R2B_LIV.get(p.liveliness, QosLiveliness.UNKNOWN),
        qos_time(p.liveliness_lease_duration.nanoseconds),
        bool(p.avoid_ros_namespace_conventions),
    )


def to_rclpy_qos(q: Qos, depth: int | None = None) -> QoSProfile:
    """rosbags Qos -> rclpy QoSProfile (keep last ``depth`` unless the Qos says keep all)."""
    rel = {v: k for k, v in _R2B_REL.items()}.get(q.reliability, ReliabilityPolicy.RELIABLE)
    dur = {v: k for k, v in _R2B_DUR.items()}.get(q.durability, DurabilityPolicy.VOLATILE)
    keep_all = q.history == QosHistory.KEEP_ALL
    p = QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=max(1, depth if depth is not None else q.depth or 10),
        reliability=rel,
        durability=dur,
    )
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        ns = qos_time_ns(getattr(q, name))
        if 0 < ns < 2**63 - 1:
            setattr(p, name, Duration(nanoseconds=ns))
    return p


def absolute(topic: str) -> str:
    """'gps/fix' -> '/gps/fix' (the tools' nodes live in the root namespace)."""
    topic = topic.strip()
    if not topic:
        raise CliError("empty topic name")
    return topic if topic.startswith("/") else "/" + topic


def offered_qos(node: Node, topic: str) -> list[Qos]:
    """The profiles every current publisher of ``topic`` offers."""
    return [to_bag_qos(i.qos_profile) for i in node.get_publishers_info_by_topic(topic)]


def matched_qos(
    node: Node, topic: str, depth: int = 10, reliability: str | None = None, durability: str | None = None
) -> QoSProfile:
    """Subscription QoS matched to the publishers (ros2cli rule), with optional overrides."""
    q = to_rclpy_qos(adapt_qos(offered_qos(node, topic)), depth)
    if reliability:
        q.reliability = (
            ReliabilityPolicy.RELIABLE if reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT
        )
    if durability:
        q.durability = (
            DurabilityPolicy.TRANSIENT_LOCAL if durability == "transient_local" else DurabilityPolicy.VOLATILE
        )
    return q


def message_class(type_name: str) -> type:
    """Python class of a message type; CliError if it is not installed."""
    try:
        return import_message_class(type_name)
    except MessageFieldError as exc:
        raise CliError(str(exc)) from None


def wait_for_topic(node: Node, executor: Any, topic: str, timeout_s: float) -> str:
    """Type of ``topic`` once a publisher is seen; CliError naming known topics after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        types = dict(node.get_topic_names_and_types())
        if topic in types and node.count_publishers(topic) > 0:
            return types[topic][0]
        if time.monotonic() > deadline:
            known = sorted(t for t in types if t not in ("/rosout", "/parameter_events"))
            hint = f"known topics: {', '.join(known)}" if known else "no topics are published"
            raise CliError(f"topic '{topic}' is not published (waited {timeout_s:g} s; {hint})")
        executor.spin_once(timeout_sec=0.05)


def discover(
    node: Node, executor: Any, settle_s: float = 0.5, max_s: float = 3.0, min_s: float = 0.0
) -> dict[str, list[str]]:
    """Topic -> types once the graph stopped changing for ``settle_s`` after at least
    ``min_s`` (at most ``max_s``). Endpoints of other participants trickle in; on a loaded
    machine a pause of more than ``settle_s`` between them is common, hence ``min_s``."""
    start = last_change = time.monotonic()
    seen = dict(node.get_topic_names_and_types())
    while (
        time.monotonic() - last_change < settle_s or time.monotonic() - start < min_s
    ) and time.monotonic() - start < max_s:
        executor.spin_once(timeout_sec=0.05)
        now = dict(node.get_topic_names_and_types())
        if now != seen:
            seen, last_change = now, time.monotonic()
    return seen


@contextmanager
def cli_node(
    name: str, args: Sequence[str] | None = None, parameter_overrides: list | None = None
) -> Iterator[tuple[Node, SingleThreadedExecutor]]:
    """An rclpy node in its own context for a CLI verb; SIGTERM stops it like Ctrl-C."""
    ctx = rclpy.Context()
    rclpy.init(
        args=list(args) if args is not None else [],
        context=ctx,
        signal_handler_options=SignalHandlerOptions.NO,
    )
    old = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    node = rclpy.create_node(
        name, context=ctx, parameter_overrides=parameter_overrides or [], start_parameter_services=False
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        yield node, ex
    finally:
        signal.signal(signal.SIGTERM, old)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def spin_for(executor: Any, seconds: float) -> None:
    """Spin ``executor`` for ``seconds`` wall seconds."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))
