"""Shared pieces of the health core: levels, fault kinds, event records, hysteresis latch.

Levels are numbered like ``diagnostic_msgs/DiagnosticStatus`` (OK=0, WARN=1, ERROR=2,
STALE=3) so the ROS node can copy them straight into a status message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum, IntEnum


class HealthError(ValueError):
    """Bad input or configuration of the health core; the message names the problem."""


class Level(IntEnum):
    """Health level, numbered as ``diagnostic_msgs/DiagnosticStatus`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class FaultKind(str, Enum):
    """Kinds of sensor-signal fault (thesis 4.4 plus the stale/invalid housekeeping)."""

    ZERO = "zero"  # exact zeros on every field: the link delivers nothing
    JUMP = "jump"  # outside the reachable region (fig. 28): random walk / wild point
    FREEZE = "freeze"  # inside a small circle (fig. 29) while evidence says it must change
    STALE = "stale"  # no message for k expected periods (or never)
    INVALID = "invalid"  # messages arrive but carry NaN (no fix / sensor says invalid)
    DRIFT = "drift"  # random walk seen as inconsistency between two fields (IMU
    # heading change vs integrated yaw rate)


@dataclass(frozen=True)
class HealthEvent:
    """One logged transition.

    ``t`` s (the caller's clock, sim or wall time); ``source`` what changed, e.g.
    ``"gps/freeze"``, ``"node/sailor"``, ``"failsafe"``; ``from_state``/``to_state`` the
    states either side; ``reason`` one human-readable line.
    """

    t: float
    source: str
    from_state: str
    to_state: str
    reason: str = ""


@dataclass
class Latch:
    """Set-at-once, clear-with-hysteresis flag for one residual.

    ``update(t, bad)`` sets the flag on the first bad evaluation (so a fault is reported
    on the sample that shows it) and clears it only after ``clear_samples`` consecutive
    good evaluations spanning at least ``clear_s`` seconds since the last bad one.
    ``detected_at`` is the time of the evaluation that set the flag (NaN when clear).
    """

    clear_samples: int = 3
    clear_s: float = 1.0
    active: bool = False
    detected_at: float = math.nan
    cleared_at: float = math.nan
    last_bad_t: float = math.nan
    good_run: int = 0
    n_detections: int = 0

    def update(self, t: float, bad: bool) -> str | None:
        """Feed one evaluation at time ``t`` (s); returns ``"set"``, ``"clear"`` or None."""
        if bad:
            self.good_run = 0
            self.last_bad_t = t
            if not self.active:
                self.active = True
                self.detected_at = t
                self.n_detections += 1
                return "set"
            return None
        if not self.active:
            return None
        self.good_run += 1
        if self.good_run >= self.clear_samples and t - self.last_bad_t >= self.clear_s:
            self.active = False
            self.cleared_at = t
            self.detected_at = math.nan
            self.good_run = 0
            return "clear"
        return None

    def reset(self) -> None:
        """Forget everything (used when the input stream restarts)."""
        self.active = False
        self.detected_at = math.nan
        self.cleared_at = math.nan
        self.last_bad_t = math.nan
        self.good_run = 0


@dataclass(frozen=True)
class CheckResult:
    """State of one residual after an evaluation.

    ``active`` is the latched fault flag; ``detected_at`` s when it was set (NaN if clear);
    ``residual`` the normalised instantaneous residual (1.0 = at the threshold; NaN when
    not evaluated); ``bad`` whether this very evaluation exceeded the threshold.
    """

    kind: FaultKind
    active: bool
    detected_at: float
    residual: float
    bad: bool = False
    info: dict[str, float] = field(default_factory=dict)


def require_positive(name: str, value: float) -> None:
    """Raise :class:`HealthError` unless ``value`` is a finite number > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise HealthError(f"{name} must be a finite number > 0, got {value!r}")


def require_non_negative(name: str, value: float) -> None:
    """Raise :class:`HealthError` unless ``value`` is a finite number >= 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise HealthError(f"{name} must be a finite number >= 0, got {value!r}")
