"""Programs not running (thesis 4.4): heartbeat countdown counters and the restart policy.

As with the thesis's DDX store counter, every node has a counter that each heartbeat resets
to ``initial_count`` and each monitor tick decrements; at zero the node is not running.
Dead (process gone) and hung (process alive but silent, e.g. SIGSTOP or a deadlock) both
stop heartbeating, so both are caught; with a known pid the /proc state tells them apart
(missing/zombie = dead, anything else = hung; 'T' = stopped). The /proc read is injectable.

Restart policy: a silent node gets a :class:`RestartRequest` at once (the ROS node turns it
into a ``launcher/restart_node`` call). If no heartbeat follows within ``restart_grace_s``,
or the service reports failure, or the node dies again within ``stable_s`` of coming back,
that counts as a failure; the next request waits ``backoff_initial_s * backoff_factor**(k-1)``
(capped at ``backoff_max_s``). After ``max_failures`` consecutive failures the node is
FAILED: level ERROR and the fail-safe takes over; requests continue at the capped back-off
so a node that comes back is used again. A heartbeat whose sequence number goes backwards
means the node was restarted (by us or by the launcher).

Node states and levels:

=========== ===== ==========================================================
state       level meaning
=========== ===== ==========================================================
unknown     STALE expected but never heard (after ``startup_grace_ticks``)
alive       OK    heartbeating
dead        ERROR silent, process missing (or pid unknown); restart requested
hung        ERROR silent, process present (stopped 'T' or not responding); restart
            requested (the launcher kills and relaunches it)
failed      ERROR escalated after ``max_failures`` failures; fail-safe
finished    OK    its last heartbeat said it ends on purpose (the simulator at the end
            of its run); its silence is not a fault, so no restart
=========== ===== ==========================================================

A heartbeat from a finished node that is not itself marked finished (the node started
again) makes it alive again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum

from .common import HealthError, HealthEvent, Level, require_non_negative, require_positive

ProcStateFn = Callable[[int], "str | None"]


def read_proc_state(pid: int) -> str | None:
    """Process state letter from ``/proc/<pid>/stat`` ('R', 'S', 'D', 'T', 'Z', ...), or
    None when the process does not exist (or /proc is unavailable)."""
    try:
        with open(f"/proc/{int(pid)}/stat", encoding="ascii", errors="replace") as f:
            stat = f.read()
    except (OSError, ValueError):
        return None
    # the command name is in parentheses and may contain spaces: state follows the last ')'
    close = stat.rfind(")")
    if close < 0 or close + 2 >= len(stat):
        return None
    return stat[close + 2]


class NodeState(str, Enum):
    """Liveness state of one node (see the module table)."""

    UNKNOWN = "unknown"
    ALIVE = "alive"
    DEAD = "dead"
    HUNG = "hung"
    FAILED = "failed"
    FINISHED = "finished"


_LEVEL = {
    NodeState.UNKNOWN: Level.STALE,
    NodeState.ALIVE: Level.OK,
    NodeState.DEAD: Level.ERROR,
    NodeState.HUNG: Level.ERROR,
    NodeState.FAILED: Level.ERROR,
    NodeState.FINISHED: Level.OK,
}


@dataclass(frozen=True)
class HeartbeatConfig:
    """Counter and restart-policy parameters.

    ``initial_count`` ticks until a silent node is declared not running (with a 10 Hz tick
    and 2 Hz heartbeats, 10 ticks = 1 s = two missed heartbeats). Times in seconds.
    """

    initial_count: int = 10
    startup_grace_ticks: int = 50
    restart_grace_s: float = 5.0
    backoff_initial_s: float = 1.0
    backoff_factor: float = 2.0
    backoff_max_s: float = 30.0
    max_failures: int = 3
    stable_s: float = 30.0
    restart_enabled: bool = True

    def __post_init__(self) -> None:
        for name in ("initial_count", "startup_grace_ticks", "max_failures"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise HealthError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("restart_grace_s", "backoff_initial_s", "backoff_max_s"):
            require_positive(name, getattr(self, name))
        require_non_negative("stable_s", self.stable_s)
        if not (math.isfinite(self.backoff_factor) and self.backoff_factor >= 1.0):
            raise HealthError(f"backoff_factor must be >= 1, got {self.backoff_factor!r}")

    @staticmethod
    def for_timeout(timeout_s: float, tick_period_s: float, **kw: object) -> HeartbeatConfig:
        """Config whose counter runs out ``timeout_s`` after the last heartbeat."""
        require_positive("timeout_s", timeout_s)
        require_positive("tick_period_s", tick_period_s)
        return HeartbeatConfig(initial_count=max(1, math.ceil(timeout_s / tick_period_s - 1e-9)), **kw)  # type: ignore[arg-type]


@dataclass(frozen=True)
class RestartRequest:
    """Ask the launcher to restart ``node`` (``launcher/restart_node``); ``attempt`` counts
    from 1 since the node was last healthy; ``reason`` one line; ``t`` s."""

    node: str
    t: float
    attempt: int
    reason: str


@dataclass(frozen=True)
class NodeStatus:
    """Snapshot of one node: state, level, counter, last heartbeat time/seq, pid and /proc
    state, restart bookkeeping, ``detected_at`` s when it was found silent (NaN if alive)."""

    name: str
    state: NodeState
    level: Level
    counter: int
    last_heartbeat_t: float
    last_seq: int
    pid: int | None
    proc_state: str | None
    restarts_requested: int
    restarts_observed: int
    failures: int
    detected_at: float
    recovered_at: float
    restart_pending: bool


@dataclass
class _Node:
    name: str
    counter: int
    state: NodeState = NodeState.UNKNOWN
    last_heartbeat_t: float = math.nan
    last_seq: int = -1
    pid: int | None = None
    proc_state: str | None = None
    restarts_requested: int = 0
    restarts_observed: int = 0
    failures: int = 0
    attempt: int = 0
    detected_at: float = math.nan
    recovered_at: float = math.nan
    restart_deadline: float = math.nan
    next_attempt_t: float = math.nan
    unknown_ticks: int = 0


class HeartbeatMonitor:
    """Countdown counters for every node plus the restart/escalation policy.

    ``proc_state`` maps a pid to its /proc state letter (None = no such process); inject a
    fake in tests. Nodes are added by their first heartbeat or listed in ``expected``.
    """

    def __init__(
        self,
        config: HeartbeatConfig | None = None,
        expected: Iterable[str] = (),
        proc_state: ProcStateFn = read_proc_state,
    ) -> None:
        self.config = config or HeartbeatConfig()
        self.proc_state = proc_state
        self.nodes: dict[str, _Node] = {}
        for name in expected:
            self.nodes[name] = _Node(name, self.config.initial_count)

    def set_config(self, config: HeartbeatConfig) -> None:
        """New limits at run time: an alive node's running countdown moves by the change of
        ``initial_count`` (a longer timeout extends the silence it tolerates now)."""
        shift = config.initial_count - self.config.initial_count
        for n in self.nodes.values():
            if n.state == NodeState.ALIVE:
                n.counter = max(1, n.counter + shift) if n.counter > 0 else 0
        self.config = config

    # ------------------------------------------------------------------ inputs
    def heartbeat(
        self, node: str, seq: int, t: float, pid: int | None = None, finished: bool = False
    ) -> list[HealthEvent]:
        """A heartbeat from ``node`` with sequence number ``seq`` at ``t`` s; ``finished``:
        the node says it ends on purpose (no restart when it falls silent)."""
        if not node:
            raise HealthError("heartbeat node name is empty")
        n = self.nodes.get(node)
        if n is None:
            n = self.nodes[node] = _Node(node, self.config.initial_count)
        events: list[HealthEvent] = []
        if n.last_seq >= 0 and seq < n.last_seq:
            n.restarts_observed += 1
            events.append(
                HealthEvent(
                    t,
                    f"node/{node}",
                    "running",
                    "restarted",
                    f"heartbeat sequence went back {n.last_seq} -> {seq}",
                )
            )
            if (
                n.state == NodeState.ALIVE
                and math.isfinite(n.recovered_at)
                and t - n.recovered_at < self.config.stable_s
            ):
                n.failures += 1  # came back and went down again: a crash loop
            if n.state == NodeState.ALIVE:
                n.recovered_at = t
        n.counter = self.config.initial_count
        n.last_heartbeat_t = t
        n.last_seq = seq
        if pid is not None:
            n.pid = pid
        if finished:
            if n.state != NodeState.FINISHED:
                events.append(
                    HealthEvent(
                        t,
                        f"node/{node}",
                        n.state.value,
                        NodeState.FINISHED.value,
                        "node says it has finished",
                    )
                )
                n.state = NodeState.FINISHED
                n.restart_deadline = math.nan
                n.next_attempt_t = math.nan
            return events
        if n.state != NodeState.ALIVE:
            was = n.state
            n.state = NodeState.ALIVE
            if was != NodeState.UNKNOWN:
                n.recovered_at = t  # failures stay counted until it proves stable
            n.restart_deadline = math.nan
            n.next_attempt_t = math.nan
            events.append(
                HealthEvent(t, f"node/{node}", was.value, NodeState.ALIVE.value, "heartbeat received")
            )
        if n.failures and math.isfinite(n.recovered_at) and t - n.recovered_at >= self.config.stable_s:
            n.failures = 0
            n.attempt = 0
        return events

    def restart_result(self, node: str, t: float, ok: bool, message: str = "") -> list[HealthEvent]:
        """The launcher's answer to a restart request; a refusal counts as a failure."""
        n = self.nodes.get(node)
        if n is None:
            raise HealthError(f"restart result for unknown node {node!r}")
        if ok or n.state == NodeState.ALIVE:
            return []
        return self._fail(n, t, f"restart refused: {message}" if message else "restart refused")

    # ------------------------------------------------------------------ tick
    def _backoff(self, failures: int) -> float:
        c = self.config
        return min(c.backoff_max_s, c.backoff_initial_s * c.backoff_factor ** max(failures - 1, 0))

    def _fail(self, n: _Node, t: float, why: str) -> list[HealthEvent]:
        n.failures += 1
        n.restart_deadline = math.nan
        n.next_attempt_t = t + self._backoff(n.failures)
        if n.failures >= self.config.max_failures and n.state != NodeState.FAILED:
            was = n.state
            n.state = NodeState.FAILED
            return [
                HealthEvent(
                    t,
                    f"node/{n.name}",
                    was.value,
                    NodeState.FAILED.value,
                    f"{why}; {n.failures} failures, escalating",
                )
            ]
        return [
            HealthEvent(
                t,
                f"node/{n.name}",
                n.state.value,
                n.state.value,
                f"{why}; failure {n.failures}, next attempt in {n.next_attempt_t - t:.3g} s",
            )
        ]

    def _classify(self, n: _Node) -> NodeState:
        if n.pid is None:
            n.proc_state = None
            return NodeState.DEAD
        n.proc_state = self.proc_state(n.pid)
        if n.proc_state is None or n.proc_state in ("Z", "X", "x"):
            return NodeState.DEAD
        return NodeState.HUNG

    def _request(self, n: _Node, t: float, why: str) -> RestartRequest:
        n.attempt += 1
        n.restarts_requested += 1
        n.restart_deadline = t + self.config.restart_grace_s
        n.next_attempt_t = math.nan
        return RestartRequest(n.name, t, n.attempt, why)

    def tick(self, t: float) -> tuple[list[RestartRequest], list[HealthEvent]]:
        """Decrement every counter; returns the restart requests to execute and events."""
        c = self.config
        requests: list[RestartRequest] = []
        events: list[HealthEvent] = []
        for n in self.nodes.values():
            if n.state == NodeState.UNKNOWN:
                n.unknown_ticks += 1
                continue
            if n.state == NodeState.FINISHED:
                continue
            if n.state == NodeState.ALIVE:
                n.counter = max(n.counter - 1, 0)
                if n.counter > 0:
                    continue
                # counter ran out: the program is not running (dead) or not stepping (hung)
                new = self._classify(n)
                n.detected_at = t
                if math.isfinite(n.recovered_at) and t - n.recovered_at < c.stable_s:
                    n.failures += 1  # died again soon after coming back: crash loop
                why = f"no heartbeat for {c.initial_count} ticks (last at {n.last_heartbeat_t:.3f} s)" + (
                    f", /proc state {n.proc_state!r}" if n.pid is not None else ", pid unknown"
                )
                if n.failures >= c.max_failures:
                    new = NodeState.FAILED
                    why += f"; {n.failures} failures, escalating"
                events.append(HealthEvent(t, f"node/{n.name}", NodeState.ALIVE.value, new.value, why))
                n.state = new
                if c.restart_enabled:
                    if n.failures == 0:
                        requests.append(self._request(n, t, why))
                    else:
                        n.next_attempt_t = t + self._backoff(n.failures)
                continue
            if not c.restart_enabled:
                continue
            if math.isfinite(n.restart_deadline) and t >= n.restart_deadline:
                events += self._fail(n, t, f"no heartbeat {c.restart_grace_s:.3g} s after restart")
            if math.isfinite(n.next_attempt_t) and t >= n.next_attempt_t:
                requests.append(self._request(n, t, f"retry after {n.failures} failures"))
        return requests, events

    # ------------------------------------------------------------------ output
    def status(self) -> dict[str, NodeStatus]:
        """Snapshot of every node."""
        out = {}
        for n in self.nodes.values():
            state = n.state
            level = _LEVEL[state]
            if state == NodeState.UNKNOWN and n.unknown_ticks < self.config.startup_grace_ticks:
                level = Level.OK  # still starting up
            out[n.name] = NodeStatus(
                n.name,
                state,
                level,
                n.counter,
                n.last_heartbeat_t,
                n.last_seq,
                n.pid,
                n.proc_state,
                n.restarts_requested,
                n.restarts_observed,
                n.failures,
                n.detected_at,
                n.recovered_at,
                math.isfinite(n.restart_deadline),
            )
        return out

    def failed_nodes(self) -> list[str]:
        """Names of nodes escalated to FAILED."""
        return [n.name for n in self.nodes.values() if n.state == NodeState.FAILED]


__all__ = [
    "HeartbeatConfig",
    "HeartbeatMonitor",
    "NodeState",
    "NodeStatus",
    "RestartRequest",
    "read_proc_state",
]
