"""Ticks on a fixed time grid, for nodes driven by a clock that moves in steps (sim time)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Generic, TypeVar

T = TypeVar("T")


def grid_time(t: float, rate_hz: float) -> float:
    """The latest grid point k / rate_hz at or before ``t`` (s); 1 us tolerance for float steps."""
    return math.floor(t * rate_hz + 1e-6) / rate_hz


class GridTicker:
    """Decides when a node running at ``rate_hz`` ticks, on the grid t_k = k / rate_hz (s).

    Under a lockstep simulator, time only moves when /clock says so, in control-period steps.
    A tick is due at the first time at or after the next grid point, and is reported as that
    grid point, so every run ticks at the same sim times whatever the machine's load.
    """

    def __init__(self, rate_hz: float) -> None:
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz must be > 0, got {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.last: float | None = None

    def grid(self, t: float) -> float:
        """The latest grid point k / rate_hz at or before ``t`` (s)."""
        return grid_time(t, self.rate_hz)

    def due(self, t: float) -> float | None:
        """The grid tick to run now that the clock reads ``t`` (s), or None if it already ran."""
        tick = self.grid(t)
        if self.last is not None and tick <= self.last + 0.5 / self.rate_hz:
            return None
        self.last = tick
        return tick


# --------------------------------------------------------------------------------------
# The lockstep barrier, seen from the simulator and from a node
# --------------------------------------------------------------------------------------


def parse_lockstep_entry(entry: str) -> tuple[str, float | None]:
    """'topic' -> (topic, None): answers every control period; 'topic@P' -> (topic, P s):
    a node ticking every P s. ValueError names a bad entry."""
    topic, sep, period = entry.partition("@")
    topic = topic.strip()
    if not topic:
        raise ValueError(f"lockstep entry {entry!r}: empty topic")
    if not sep:
        return topic, None
    try:
        p = float(period)
    except ValueError:
        raise ValueError(
            f"lockstep entry {entry!r}: period after '@' must be seconds, got {period!r}"
        ) from None
    if not (p > 0.0 and math.isfinite(p)):
        raise ValueError(f"lockstep entry {entry!r}: period must be > 0 s")
    return topic, p


def lockstep_answered(last_stamp: float | None, t: float, period_s: float | None) -> bool:
    """Has a producer answered for the barrier at sim time ``t`` (s)?

    ``last_stamp``: its newest message stamp, s (None = nothing yet). Every period
    (``period_s`` None): a stamp at or after t. Every P s: a stamp after t - P (its latest
    grid tick), and a node that has not reached its first grid tick yet counts as answered.
    The simulator advances past t only when this holds for each of its lockstep topics.
    """
    if period_s is None:
        return last_stamp is not None and last_stamp >= t - 1e-6
    return (0.0 if last_stamp is None else last_stamp) > t - period_s + 1e-6


class InputGate(Generic[T]):
    """Makes a lockstep node see the same inputs from the other nodes in every run.

    The simulator advances from t_{k-1} to t_k only after every lockstep producer answered
    for t_{k-1} (:func:`lockstep_answered`), but that answer reaches the simulator and this
    node along different paths: under load the simulator's samples for t_k can arrive here
    before a producer's message for t_{k-1}. So a node's tick at t_k takes from each gated
    input exactly the messages stamped at or before t_{k-1} (newer ones wait for a later
    tick), and waits until the producer's answer for t_{k-1} is here.

    ``entries``: "topic" or "topic@P" (as the simulator's ``lockstep_topics``). Messages are
    offered with their stamp; :meth:`release` hands back, in stamp order, what a tick may
    use. Ungated topics are not handled here. Times in s.
    """

    def __init__(self, entries: Sequence[str], history: int = 64) -> None:
        self.periods: dict[str, float | None] = dict(parse_lockstep_entry(e) for e in entries)
        self._pending: dict[str, deque[tuple[float, T]]] = {tp: deque(maxlen=history) for tp in self.periods}
        self._newest: dict[str, float] = {}

    def gated(self, topic: str) -> bool:
        """True if ``topic`` goes through the gate."""
        return topic in self.periods

    def offer(self, topic: str, stamp: float, payload: T) -> None:
        """A message on a gated topic, stamped ``stamp`` s (kept until a tick releases it)."""
        self._pending[topic].append((stamp, payload))
        if stamp > self._newest.get(topic, -math.inf):
            self._newest[topic] = stamp

    @staticmethod
    def _enforced(barrier_t: float, period_s: float | None) -> bool:
        """Did the simulator wait for this producer at ``barrier_t``? Not at t = 0 (the run
        starts without waiting for answers), and not for a P-s node before its first grid
        tick after the start (:func:`lockstep_answered` holds without a message there)."""
        return barrier_t >= (period_s if period_s is not None else 0.0) - 1e-6 and barrier_t > 1e-6

    def missing(self, barrier_t: float | None) -> list[str]:
        """Gated topics whose answer for the barrier at ``barrier_t`` (t_{k-1}, s) has not
        arrived; none before the first barrier (None)."""
        if barrier_t is None:
            return []
        return [
            tp
            for tp, p in self.periods.items()
            if self._enforced(barrier_t, p) and not lockstep_answered(self._newest.get(tp), barrier_t, p)
        ]

    def release(self, barrier_t: float | None) -> list[tuple[str, float, T]]:
        """(topic, stamp, payload) of the held messages a tick after the barrier at
        ``barrier_t`` (s) may use, in stamp order; they leave the gate.

        Per topic that is every message stamped <= barrier_t once the simulator waited for
        that producer at barrier_t (its messages come in order, so all earlier ones are here
        too), and nothing while it did not (they wait for a later barrier). None releases
        everything (no lockstep).
        """
        out: list[tuple[str, float, T]] = []
        for topic, held in self._pending.items():
            if barrier_t is None:
                cutoff = math.inf
            elif self._enforced(barrier_t, self.periods[topic]):
                cutoff = barrier_t + 1e-6
            else:
                continue
            if any(s <= cutoff for s, _ in held):
                out.extend((topic, s, p) for s, p in held if s <= cutoff)
                self._pending[topic] = deque(((s, p) for s, p in held if s > cutoff), maxlen=held.maxlen)
        out.sort(key=lambda x: x[1])
        return out
