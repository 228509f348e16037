"""Reconnect back-off policy: exponential delays with a cap, reset on success.

Pure, with a caller-supplied clock. Typical use in a driver loop::

    if backoff.ready(now):
        try: open port; backoff.success()
        except OSError: backoff.failure(now)
"""

from __future__ import annotations

import math


class BackoffError(ValueError):
    """Invalid back-off configuration."""


#: Longest wait between reconnects by default, s (a replugged device is back within ~1 s).
DEFAULT_MAX_S = 1.0


class Backoff:
    """Delay after the n-th consecutive failure: ``min(max_s, initial_s * factor**(n-1))``.

    Args:
        initial_s: delay after the first failure, s (> 0).
        factor: growth per further failure (>= 1).
        max_s: cap on the delay, s (>= initial_s). Keep it small (default 1 s) so a
            replugged device is back within about a second.
    """

    def __init__(self, initial_s: float = 0.1, factor: float = 2.0, max_s: float = DEFAULT_MAX_S) -> None:
        if not initial_s > 0.0:
            raise BackoffError(f"initial_s must be > 0, got {initial_s}")
        if not factor >= 1.0:
            raise BackoffError(f"factor must be >= 1, got {factor}")
        if not max_s >= initial_s:
            raise BackoffError(f"max_s must be >= initial_s, got {max_s} < {initial_s}")
        self.initial_s = float(initial_s)
        self.factor = float(factor)
        self.max_s = float(max_s)
        self.failures = 0
        self._next_attempt_s = -math.inf

    def delay_s(self, failures: int | None = None) -> float:
        """Delay after ``failures`` consecutive failures (default: the current count)."""
        n = self.failures if failures is None else failures
        if n <= 0:
            return 0.0
        if self.factor == 1.0:
            return self.initial_s
        # Past this exponent the cap applies anyway; limiting it avoids float overflow.
        saturating = int(math.log(self.max_s / self.initial_s) / math.log(self.factor)) + 1
        return min(self.max_s, self.initial_s * self.factor ** min(n - 1, saturating))

    def failure(self, t_s: float) -> float:
        """Record a failed attempt at ``t_s``; return the time of the next attempt."""
        self.failures += 1
        self._next_attempt_s = t_s + self.delay_s()
        return self._next_attempt_s

    def success(self) -> None:
        """Record a successful (re)connection: the next failure starts from ``initial_s``."""
        self.failures = 0
        self._next_attempt_s = -math.inf

    def ready(self, t_s: float) -> bool:
        """True if an attempt may be made at ``t_s``."""
        return t_s >= self._next_attempt_s

    @property
    def next_attempt_s(self) -> float:
        """Time of the next allowed attempt (-inf when not backing off)."""
        return self._next_attempt_s
