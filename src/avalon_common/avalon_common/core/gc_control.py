"""Python garbage collection moved off a node's latency path.

CPython collects when allocations cross a threshold, i.e. in the middle of whatever code
happens to allocate then. In the sailor that is the IMU -> command path, and a generation-1
collection there was measured at up to 1 ms (a quarter of the whole latency budget). A
control node instead disables the automatic collector and calls :meth:`DeferredGc.collect`
right after it has published, when the next sample is a whole period away. Reference
counting still frees everything that is not in a cycle at once; only cycles wait for the
next call.
"""

from __future__ import annotations

import gc
import time


class DeferredGc:
    """Explicit, generational garbage collection at points the caller chooses.

    Each :meth:`collect` runs a generation-0 collection (the objects allocated since the
    last call), every ``young_every``-th call a generation-1 collection and every
    ``full_every``-th call a full one. :meth:`start` freezes everything allocated so far
    (imports, the node itself) into the permanent generation, so full collections do not
    walk it again.
    """

    def __init__(self, young_every: int = 10, full_every: int = 1000) -> None:
        if young_every < 1 or full_every < young_every:
            raise ValueError("DeferredGc needs 1 <= young_every <= full_every")
        self.young_every = young_every
        self.full_every = full_every
        self.calls = 0
        self.active = False
        self.last_collect_s = time.monotonic()
        self.last_pause_s = 0.0
        self.max_pause_s = 0.0

    def start(self) -> None:
        """Freeze the objects alive now and switch the automatic collector off."""
        gc.collect()
        gc.freeze()
        gc.disable()
        self.active = True
        self.last_collect_s = time.monotonic()

    def stop(self) -> None:
        """Give collection back to CPython (thresholds as before)."""
        if self.active:
            gc.unfreeze()
            gc.enable()
            self.active = False

    def collect(self) -> int:
        """Collect now (see the class docstring); returns the number of objects freed.
        A no-op unless started."""
        if not self.active:
            return 0
        self.calls += 1
        if self.calls % self.full_every == 0:
            generation = 2
        elif self.calls % self.young_every == 0:
            generation = 1
        else:
            generation = 0
        t0 = time.perf_counter()
        freed = gc.collect(generation)
        now = time.perf_counter()
        self.last_pause_s = now - t0
        self.max_pause_s = max(self.max_pause_s, self.last_pause_s)
        self.last_collect_s = time.monotonic()
        return freed

    def collect_if_idle(self, idle_s: float) -> int:
        """Collect if nothing has called :meth:`collect` for ``idle_s`` seconds (a node
        whose trigger stopped still gets its cycles freed)."""
        if self.active and time.monotonic() - self.last_collect_s >= idle_s:
            return self.collect()
        return 0
