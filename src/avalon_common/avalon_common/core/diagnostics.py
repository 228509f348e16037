"""Diagnostics as ``diagnostic_updater`` names them, and the one-publisher-per-input check (pure).

Every node publishes on the absolute topic ``/diagnostics`` about once a second; each status
is named ``"<node>: <task>"`` (the node's own name, without namespace: what
diagnostic_updater does) and carries a ``hardware_id`` (the port or device, else the host).
Levels are diagnostic_msgs/DiagnosticStatus's: OK=0, WARN=1, ERROR=2, STALE=3.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

OK = 0
WARN = 1
ERROR = 2
STALE = 3

#: Topics a node expects from many publishers: every node beats on ``heartbeat``, and
#: ``/parameter_events``, ``/rosout`` and ``/diagnostics`` have one writer per node.
MANY_PUBLISHER_TOPICS = frozenset({"heartbeat", "/parameter_events", "/rosout", "/diagnostics"})


def status_name(node_name: str, task: str) -> str:
    """``"<node>: <task>"``, the diagnostic_updater convention (``node_name`` without namespace)."""
    return f"{node_name.rstrip('/').rsplit('/', 1)[-1]}: {task}"


def format_value(value: object) -> str:
    """A diagnostics value as text: floats with 6 significant digits, the rest by ``str``."""
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def many_publishers_expected(topic: str, namespace: str, extra: Iterable[str] = ()) -> bool:
    """True when ``topic`` (a resolved name) is one a node hears from many publishers:
    :data:`MANY_PUBLISHER_TOPICS` (a relative entry taken in ``namespace``) or ``extra``."""
    ns = namespace.rstrip("/")
    for name in (*MANY_PUBLISHER_TOPICS, *extra):
        full = name if name.startswith("/") else f"{ns}/{name}"
        if topic == full:
            return True
    return False


@dataclass(frozen=True)
class DuplicateInput:
    """A subscribed topic with more than one publisher: the topic and the publishing nodes."""

    topic: str
    publishers: tuple[str, ...]

    def text(self) -> str:
        """One line: ``imu/data from 2 publishers: /simulator, /fake_imu``."""
        return f"{self.topic} from {len(self.publishers)} publishers: {', '.join(self.publishers)}"


def node_fqn(namespace: str, name: str) -> str:
    """``/ns/name`` from a namespace and a node name."""
    return f"{namespace.rstrip('/')}/{name}"


def duplicate_inputs(publishers: Mapping[str, Sequence[str]]) -> list[DuplicateInput]:
    """The topics of ``publishers`` (topic -> one fully qualified node name per publisher
    endpoint) that have more than one endpoint, sorted by topic. Two endpoints of one
    name count twice: two processes both called /simulator are two sources."""
    return [
        DuplicateInput(topic, tuple(sorted(names)))
        for topic, names in sorted(publishers.items())
        if len(names) > 1
    ]


def inputs_status(duplicates: Sequence[DuplicateInput], n_topics: int) -> tuple[int, str]:
    """(level, message) of the inputs task: WARN naming every topic with two or more publishers."""
    if not duplicates:
        return OK, f"one publisher or none on each of {n_topics} inputs"
    return WARN, "; ".join(d.text() for d in duplicates)
