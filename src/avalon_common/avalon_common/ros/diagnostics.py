"""A diagnostic_updater for rclpy nodes: named tasks published on ``/diagnostics`` about 1 Hz.

Each task returns DiagnosticStatus messages whose ``name`` is the task (``serial``, ``gps``);
the updater names them ``"<node>: <task>"`` and fills an empty ``hardware_id`` with the
updater's. Every :class:`avalon_common.ros.node.AvalonNode` has one (``node.diagnostics``)
with the ``inputs`` task: WARN when a subscribed topic has more than one publisher.
The period runs on the steady clock, so it is wall time under ``use_sim_time`` too.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ..core.diagnostics import (
    duplicate_inputs,
    format_value,
    inputs_status,
    many_publishers_expected,
    node_fqn,
    status_name,
)
from .qos import COMMAND

DIAGNOSTICS_TOPIC = "/diagnostics"
DIAGNOSTICS_PERIOD_S = 1.0

Task = Callable[[], DiagnosticStatus | Iterable[DiagnosticStatus]]


def key_values(values: dict[str, object]) -> list[KeyValue]:
    """``{key: value}`` -> diagnostic_msgs/KeyValue list (see :func:`format_value`)."""
    return [KeyValue(key=str(k), value=format_value(v)) for k, v in values.items()]


def status(
    task: str,
    level: int | bytes,
    message: str,
    values: dict[str, object] | None = None,
    hardware_id: str = "",
) -> DiagnosticStatus:
    """A DiagnosticStatus for ``task`` (named by the updater); ``level`` an int (core levels)
    or a DiagnosticStatus constant (bytes)."""
    return DiagnosticStatus(
        level=level if isinstance(level, bytes) else bytes([level]),
        name=task,
        message=message,
        hardware_id=hardware_id,
        values=key_values(values or {}),
    )


class DiagnosticUpdater:
    """Publishes the node's tasks on ``/diagnostics`` every ``period_s`` wall seconds."""

    def __init__(self, node: Node, period_s: float = DIAGNOSTICS_PERIOD_S, hardware_id: str = "") -> None:
        self._node = node
        self.hardware_id = hardware_id or socket.gethostname()
        self._tasks: list[Task] = []
        #: topics besides :data:`~avalon_common.core.diagnostics.MANY_PUBLISHER_TOPICS` this
        #: node hears from many publishers (relative names are taken in the node's namespace)
        self.many_publisher_topics: set[str] = set()
        #: False turns the inputs check off (a bridge that subscribes to every topic)
        self.check_inputs = True
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, COMMAND)
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(period_s, self.update, clock=self._clock)
        self.add(self._inputs)

    def add(self, task: Task) -> None:
        """Add a task: a callable returning one DiagnosticStatus or several (``name`` = task)."""
        self._tasks.append(task)

    def set_period(self, period_s: float) -> None:
        """Publish every ``period_s`` wall seconds from now on."""
        self._node.destroy_timer(self._timer)
        self._timer = self._node.create_timer(period_s, self.update, clock=self._clock)

    def statuses(self) -> list[DiagnosticStatus]:
        """Every task's statuses now, named ``"<node>: <task>"``, hardware_id filled."""
        out: list[DiagnosticStatus] = []
        name = self._node.get_name()
        for task in self._tasks:
            result = task()
            for st in [result] if isinstance(result, DiagnosticStatus) else result:
                st.name = status_name(name, st.name)
                if not st.hardware_id:
                    st.hardware_id = self.hardware_id
                out.append(st)
        return out

    def update(self) -> None:
        """Publish every task's statuses now."""
        msg = DiagnosticArray(status=self.statuses())
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)

    def _inputs(self) -> DiagnosticStatus:
        """WARN when a subscribed topic (one publisher expected) has two or more."""
        if not self.check_inputs:
            return status("inputs", 0, "not checked")
        ns = self._node.get_namespace()
        topics = sorted(
            {
                s.topic_name
                for s in self._node.subscriptions
                if not many_publishers_expected(s.topic_name, ns, self.many_publisher_topics)
            }
        )
        publishers = {
            t: [node_fqn(i.node_namespace, i.node_name) for i in self._node.get_publishers_info_by_topic(t)]
            for t in topics
        }
        dups = duplicate_inputs(publishers)
        level, message = inputs_status(dups, len(topics))
        values: dict[str, object] = {t: ", ".join(sorted(p)) or "none" for t, p in publishers.items()}
        return status("inputs", level, message, values)
