"""Blocked-rudder detection and location (thesis 4.4, used by eq. 29).

Each rudder's measured angle is compared with what a healthy servo would show: a reference
servo model (first-order lag ``servo_tau_s`` with slew limit ``servo_rate_rad_s``) driven by
the command (clipped to the mechanical limit ``max_angle_rad``), so a servo that is still
slewing after a command change, or resting at its end stop, is not an error. A rudder is
blocked when

* the tracking error |measured - reference| exceeds ``tolerance_rad`` for at least
  ``window_s`` (and ``min_samples`` samples), and
* the measured angle stays put meanwhile (every sample of the last ``window_s`` within
  ``stuck_tolerance_rad`` of their median): a blocked rudder sits at a constant position
  (thesis 4.4).

The blocked angle is the median of the measured angle while stuck; ``since`` is when it
last moved (the start of the steady stretch). It clears once the rudder tracks again
(|error| <= tolerance while it has left the stuck angle) for ``clear_s``.

Angles rad, + = bow to starboard; times s.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .common import HealthError, HealthEvent, require_non_negative, require_positive

SIDES = ("left", "right")


@dataclass(frozen=True)
class BlockedRudderConfig:
    """Reference servo model and detection thresholds (rad, rad/s, s)."""

    servo_rate_rad_s: float = 1.0
    servo_tau_s: float = 0.15
    max_angle_rad: float = 0.52  # mechanical limit: a command beyond it is not an error
    tolerance_rad: float = 0.05
    stuck_tolerance_rad: float = 0.025
    window_s: float = 1.0
    min_samples: int = 5
    clear_s: float = 1.0
    history_s: float = 20.0
    max_dt_s: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "servo_rate_rad_s",
            "tolerance_rad",
            "stuck_tolerance_rad",
            "window_s",
            "history_s",
            "max_dt_s",
            "max_angle_rad",
        ):
            require_positive(name, getattr(self, name))
        require_non_negative("servo_tau_s", self.servo_tau_s)
        require_non_negative("clear_s", self.clear_s)
        if not isinstance(self.min_samples, int) or self.min_samples < 1:
            raise HealthError(f"min_samples must be an integer >= 1, got {self.min_samples!r}")


@dataclass(frozen=True)
class RudderStatus:
    """One rudder: ``blocked`` flag, estimated ``angle`` rad (NaN if not blocked), ``since``
    s when it stopped moving, ``detected_at`` s, last ``tracking_error`` rad (measured -
    reference) and the reference-model angle ``expected`` rad."""

    side: str
    blocked: bool
    angle: float
    since: float
    detected_at: float
    tracking_error: float
    expected: float


@dataclass(frozen=True)
class BlockedRudderStatus:
    """Both rudders; ``blocked`` lists ``(side, angle rad, since s)`` of the blocked ones."""

    left: RudderStatus
    right: RudderStatus

    @property
    def blocked(self) -> list[tuple[str, float, float]]:
        """(side, angle, since) for each blocked rudder."""
        return [(r.side, r.angle, r.since) for r in (self.left, self.right) if r.blocked]


class RudderTracker:
    """Blocked detection for one rudder (see the module docstring)."""

    def __init__(self, side: str, config: BlockedRudderConfig | None = None) -> None:
        if side not in SIDES:
            raise HealthError(f"rudder side must be 'left' or 'right', got {side!r}")
        self.side = side
        self.config = config or BlockedRudderConfig()
        self.prev_t = math.nan
        self.expected = math.nan
        self.error = math.nan
        self.history: deque[tuple[float, float]] = deque()  # (t, measured)
        self.run_start = math.nan
        self.run: deque[tuple[float, float]] = deque()
        self.stuck: deque[float] = deque(maxlen=200)
        self.blocked = False
        self.angle = math.nan
        self.since = math.nan
        self.detected_at = math.nan
        self.good_since = math.nan

    def update(self, t: float, commanded: float, measured: float) -> list[HealthEvent]:
        """One actuator-state sample: the command the servo follows and its measured angle."""
        c = self.config
        events: list[HealthEvent] = []
        if not (math.isfinite(commanded) and math.isfinite(measured)):
            return events
        dt = t - self.prev_t
        if not math.isfinite(self.expected) or not (0.0 <= dt <= c.max_dt_s):
            self.expected = measured  # (re)start the reference where the rudder is
            self.run_start = math.nan
            self.run.clear()
        else:
            gain = 1.0 if c.servo_tau_s == 0 else 1.0 - math.exp(-dt / c.servo_tau_s)
            target = min(max(commanded, -c.max_angle_rad), c.max_angle_rad)
            step = (target - self.expected) * gain
            lim = c.servo_rate_rad_s * dt
            self.expected += min(max(step, -lim), lim)
        self.prev_t = t
        self.error = measured - self.expected
        self.history.append((t, measured))
        while self.history and self.history[0][0] < t - c.history_s:
            self.history.popleft()

        if abs(self.error) > c.tolerance_rad:
            if not math.isfinite(self.run_start):
                self.run_start = t
                self.run.clear()
            self.run.append((t, measured))
            while self.run and self.run[0][0] < t - c.window_s:
                self.run.popleft()  # steadiness is judged on the last window only
        else:
            self.run_start = math.nan
            self.run.clear()

        if not self.blocked:
            if (
                math.isfinite(self.run_start)
                and t - self.run_start >= c.window_s
                and len(self.run) >= c.min_samples
            ):
                recent = np.asarray([m for _, m in self.run])
                med = float(np.median(recent))
                if float(np.max(np.abs(recent - med))) <= c.stuck_tolerance_rad:
                    self.blocked = True
                    self.angle = med
                    self.detected_at = t
                    self.since = self._steady_since(med)
                    self.good_since = math.nan
                    self.stuck.clear()
                    self.stuck.extend(recent.tolist())
                    events.append(
                        HealthEvent(
                            t,
                            f"rudder/{self.side}",
                            "ok",
                            "blocked",
                            f"blocked at {math.degrees(med):.1f} deg since {self.since:.2f} s "
                            f"(command {math.degrees(commanded):.1f} deg)",
                        )
                    )
        else:
            if abs(measured - self.angle) <= c.stuck_tolerance_rad:
                # still stuck: refine the estimate over the recent samples
                self.stuck.append(measured)
                self.angle = float(np.median(self.stuck))
            moved = abs(measured - self.angle) > c.stuck_tolerance_rad
            tracking = abs(self.error) <= c.tolerance_rad
            if moved and tracking:
                if not math.isfinite(self.good_since):
                    self.good_since = t
                if t - self.good_since >= c.clear_s:
                    events.append(
                        HealthEvent(
                            t, f"rudder/{self.side}", "blocked", "ok", "rudder follows its command again"
                        )
                    )
                    self.blocked = False
                    self.angle = self.since = self.detected_at = math.nan
            else:
                self.good_since = math.nan
        return events

    def _steady_since(self, angle: float) -> float:
        """Earliest time from which every measured sample stayed near ``angle``."""
        tol = self.config.stuck_tolerance_rad
        since = self.prev_t
        for t, m in reversed(self.history):
            if abs(m - angle) > tol:
                break
            since = t
        return since

    def status(self) -> RudderStatus:
        """Snapshot."""
        return RudderStatus(
            self.side,
            self.blocked,
            self.angle if self.blocked else math.nan,
            self.since,
            self.detected_at,
            self.error,
            self.expected,
        )


class BlockedRudderDetector:
    """Both rudders. ``update(t, cmd_left, cmd_right, meas_left, meas_right)`` per
    actuator-state sample; ``status()`` for the report."""

    def __init__(self, config: BlockedRudderConfig | None = None) -> None:
        self.config = config or BlockedRudderConfig()
        self.left = RudderTracker("left", self.config)
        self.right = RudderTracker("right", self.config)

    def update(
        self, t: float, cmd_left: float, cmd_right: float, meas_left: float, meas_right: float
    ) -> list[HealthEvent]:
        """Feed one sample (rad, s); returns blocked/unblocked events."""
        return self.left.update(t, cmd_left, meas_left) + self.right.update(t, cmd_right, meas_right)

    def status(self) -> BlockedRudderStatus:
        """Snapshot of both rudders."""
        return BlockedRudderStatus(self.left.status(), self.right.status())
