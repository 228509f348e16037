"""Fail-safe policy (thesis 4.4) and the dead reckoning it relies on.

The policy is a table, evaluated top to bottom; the first matching row wins:

=== ================================================= ================= ==================================================
row condition                                         mode              what the sailor / navigator do
=== ================================================= ================= ==================================================
1   a critical node is FAILED (cannot be restarted)   ``safe``          heave-to / safe sail, rudders centred
2   both rudders blocked                              ``safe``          heave-to / safe sail, rudders centred
3   two or more of GPS, IMU, wind faulted             ``safe``          heave-to / safe sail, rudders centred
4   IMU fault while too slow for a course over ground ``safe``          heave-to / safe sail, rudders centred
5   GPS fault                                         ``dead_reckoning`` hold the last good course to the waypoint from
                                                                        the dead-reckoned position (flagged)
6   IMU fault (moving)                                ``cog_heading``   heading from GPS course over ground
7   wind fault                                        ``last_good_wind`` steer by the last good true wind, tack margins
                                                                        widened by ``tack_margin_extra_rad``
8   none of the above                                 ``normal``        normal operation
=== ================================================= ================= ==================================================

A blocked single rudder does not change the mode: it is flagged (``rudder_blocked``) and the
sailor compensates with the other rudder (eq. 29). A sensor counts as faulted at level
ERROR or STALE. "Moving" has hysteresis: it starts at ``cog_min_speed_mps`` and ends below
``cog_hold_speed_mps`` (speed over ground). Stepping up to a more severe mode is immediate;
stepping down waits until the less severe mode has been wanted for ``min_dwell_s``. Every
transition is returned as a :class:`~.common.HealthEvent` (t, from, to, reason).
The servo driver has its own command timeout for when nothing commands it at all.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from enum import Enum

from .common import HealthError, HealthEvent, require_non_negative, require_positive


class FailsafeMode(str, Enum):
    """Operating modes of the fail-safe table."""

    NORMAL = "normal"
    DEAD_RECKONING = "dead_reckoning"
    COG_HEADING = "cog_heading"
    LAST_GOOD_WIND = "last_good_wind"
    SAFE = "safe"


SEVERITY = {
    FailsafeMode.NORMAL: 0,
    FailsafeMode.DEAD_RECKONING: 1,
    FailsafeMode.COG_HEADING: 1,
    FailsafeMode.LAST_GOOD_WIND: 1,
    FailsafeMode.SAFE: 2,
}


@dataclass(frozen=True)
class FailsafeConfig:
    """Policy parameters: dwell before stepping down (s), moving thresholds over ground
    (m/s), extra tack margin in wind-fault mode (rad), the nodes whose loss forces the safe
    mode (None = every node)."""

    min_dwell_s: float = 3.0
    cog_min_speed_mps: float = 0.7
    cog_hold_speed_mps: float = 0.4
    tack_margin_extra_rad: float = math.radians(10.0)
    critical_nodes: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        require_non_negative("min_dwell_s", self.min_dwell_s)
        require_positive("cog_min_speed_mps", self.cog_min_speed_mps)
        require_non_negative("cog_hold_speed_mps", self.cog_hold_speed_mps)
        require_non_negative("tack_margin_extra_rad", self.tack_margin_extra_rad)
        if self.cog_hold_speed_mps > self.cog_min_speed_mps:
            raise HealthError("cog_hold_speed_mps must not exceed cog_min_speed_mps")


@dataclass(frozen=True)
class FailsafeInputs:
    """What the policy looks at: sensor faults, speed over ground (m/s, NaN unknown),
    FAILED node names and the number of blocked rudders."""

    gps_fault: bool = False
    imu_fault: bool = False
    wind_fault: bool = False
    sog_mps: float = math.nan
    failed_nodes: tuple[str, ...] = ()
    blocked_rudders: int = 0


@dataclass(frozen=True)
class FailsafeDecision:
    """The mode and what it implies for the consumers.

    ``position_source`` "gps" | "dead_reckoning"; ``heading_source`` "imu" | "cog" | "none";
    ``wind_source`` "sensor" | "last_good"; ``rudder_centred`` / ``safe_sail`` for the safe
    mode; ``tack_margin_extra_rad`` to add to the no-go margin; ``flags`` short names of
    everything abnormal; ``since`` s when this mode was entered.
    """

    mode: FailsafeMode
    reason: str
    since: float
    flags: tuple[str, ...] = ()
    position_source: str = "gps"
    heading_source: str = "imu"
    wind_source: str = "sensor"
    rudder_centred: bool = False
    safe_sail: bool = False
    tack_margin_extra_rad: float = 0.0


def decide(inputs: FailsafeInputs, config: FailsafeConfig, moving: bool) -> tuple[FailsafeMode, str]:
    """The policy table (module docstring) as code: first matching row wins."""
    critical = [n for n in inputs.failed_nodes if config.critical_nodes is None or n in config.critical_nodes]
    if critical:
        return FailsafeMode.SAFE, f"node(s) {', '.join(sorted(critical))} cannot be restarted"
    if inputs.blocked_rudders >= 2:
        return FailsafeMode.SAFE, "both rudders blocked"
    faulted = [
        name
        for name, f in (("gps", inputs.gps_fault), ("imu", inputs.imu_fault), ("wind", inputs.wind_fault))
        if f
    ]
    if len(faulted) >= 2:
        return FailsafeMode.SAFE, f"several sensor faults: {', '.join(faulted)}"
    if inputs.imu_fault and not moving:
        return FailsafeMode.SAFE, "IMU fault and too slow for a course over ground"
    if inputs.gps_fault:
        return FailsafeMode.DEAD_RECKONING, "GPS fault: dead reckoning from the last good fix"
    if inputs.imu_fault:
        return FailsafeMode.COG_HEADING, "IMU fault: heading from GPS course over ground"
    if inputs.wind_fault:
        return FailsafeMode.LAST_GOOD_WIND, "wind fault: last good true wind, wider tack margins"
    return FailsafeMode.NORMAL, "no faults"


class FailsafePolicy:
    """Stateful wrapper of :func:`decide`: moving hysteresis, dwell, transition events."""

    def __init__(self, config: FailsafeConfig | None = None) -> None:
        self.config = config or FailsafeConfig()
        self.mode = FailsafeMode.NORMAL
        self.reason = "no faults"
        self.since = math.nan
        self.moving = False
        self.candidate: FailsafeMode | None = None
        self.candidate_since = math.nan
        self.log: list[HealthEvent] = []

    def _moving(self, sog: float) -> bool:
        c = self.config
        if not math.isfinite(sog):
            return self.moving
        if self.moving:
            self.moving = sog >= c.cog_hold_speed_mps
        else:
            self.moving = sog >= c.cog_min_speed_mps
        return self.moving

    def update(self, t: float, inputs: FailsafeInputs) -> tuple[FailsafeDecision, list[HealthEvent]]:
        """Evaluate the table at ``t`` s; returns the decision and any transition events."""
        if not math.isfinite(self.since):
            self.since = t
        want, why = decide(inputs, self.config, self._moving(inputs.sog_mps))
        events: list[HealthEvent] = []
        switch = False
        if want == self.mode:
            self.candidate = None
            self.reason = why
        elif SEVERITY[want] >= SEVERITY[self.mode]:
            switch = True
        else:
            if self.candidate != want:
                self.candidate, self.candidate_since = want, t
            if t - self.candidate_since >= self.config.min_dwell_s:
                switch = True
        if switch:
            ev = HealthEvent(t, "failsafe", self.mode.value, want.value, why)
            events.append(ev)
            self.log.append(ev)
            self.mode, self.reason, self.since = want, why, t
            self.candidate = None
        return self._decision(inputs), events

    def _decision(self, inputs: FailsafeInputs) -> FailsafeDecision:
        m = self.mode
        flags = [
            name
            for name, f in (
                ("gps_fault", inputs.gps_fault),
                ("imu_fault", inputs.imu_fault),
                ("wind_fault", inputs.wind_fault),
            )
            if f
        ]
        if inputs.blocked_rudders == 1:
            flags.append("rudder_blocked")
        elif inputs.blocked_rudders >= 2:
            flags.append("rudders_blocked")
        flags += [f"node_failed:{n}" for n in inputs.failed_nodes]
        safe = m == FailsafeMode.SAFE
        return FailsafeDecision(
            mode=m,
            reason=self.reason,
            since=self.since,
            flags=tuple(flags),
            position_source="dead_reckoning" if inputs.gps_fault else "gps",
            heading_source=(
                "none" if inputs.imu_fault and not self.moving else "cog" if inputs.imu_fault else "imu"
            ),
            wind_source="last_good" if inputs.wind_fault else "sensor",
            rudder_centred=safe,
            safe_sail=safe,
            tack_margin_extra_rad=self.config.tack_margin_extra_rad if inputs.wind_fault else 0.0,
        )


# ------------------------------------------------------------------ dead reckoning


@dataclass
class DeadReckoner:
    """Position from the last good fix plus integrated heading / speed through water.

    Local NED metres (x north, y east). ``motion(t, heading, speed)`` records the heading
    (compass rad) and speed (m/s) holding from ``t`` until the next sample; ``fix(t, x, y)``
    re-anchors at a trusted fix at ``t`` - which may lie in the past (e.g. the start of a
    GPS freeze found later): the recorded motion since then is replayed. Without a water
    speed the caller may pass the last good speed over ground. Current and leeway are not
    modelled: the error grows with them and with time (see ``since_fix_s``).
    """

    history_s: float = 300.0
    anchor_t: float = math.nan
    anchor_x: float = math.nan
    anchor_y: float = math.nan
    dx: float = 0.0
    dy: float = 0.0
    _hist: deque[tuple[float, float, float]] = field(default_factory=deque)

    @property
    def anchored(self) -> bool:
        """True once a fix was given."""
        return math.isfinite(self.anchor_t)

    def motion(self, t: float, heading: float, speed_mps: float) -> None:
        """Record heading (compass rad) and speed through water (m/s) valid from ``t`` s."""
        if not (math.isfinite(heading) and math.isfinite(speed_mps)):
            return
        if self._hist and t < self._hist[-1][0]:
            self._hist.clear()  # time went backwards: start over
        if self._hist and self.anchored:
            t0, h0, s0 = self._hist[-1]
            seg = t - max(t0, self.anchor_t)
            if seg > 0:
                self.dx += s0 * math.cos(h0) * seg
                self.dy += s0 * math.sin(h0) * seg
        self._hist.append((t, heading, speed_mps))
        while len(self._hist) > 2 and self._hist[1][0] < t - self.history_s:
            self._hist.popleft()

    def fix(self, t: float, x: float, y: float) -> None:
        """Anchor at a trusted fix (NED m) taken at ``t`` s; replays motion after ``t``."""
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(t)):
            raise HealthError("dead-reckoning fix needs finite t, x, y")
        self.anchor_t, self.anchor_x, self.anchor_y = t, x, y
        self.dx = self.dy = 0.0
        # walk back from the newest motion sample to the one in force at t
        h = self._hist
        for i in range(len(h) - 2, -1, -1):
            ti, hi, si = h[i]
            a, b = max(ti, t), h[i + 1][0]
            if b > a:
                self.dx += si * math.cos(hi) * (b - a)
                self.dy += si * math.sin(hi) * (b - a)
            if ti <= t:
                break

    def position(self, t: float) -> tuple[float, float]:
        """Dead-reckoned (x, y) NED m at ``t`` s (NaN before the first fix)."""
        if not self.anchored:
            return math.nan, math.nan
        x, y = self.anchor_x + self.dx, self.anchor_y + self.dy
        if self._hist:
            tl, hl, sl = self._hist[-1]
            seg = t - max(tl, self.anchor_t)
            if seg > 0:
                x += sl * math.cos(hl) * seg
                y += sl * math.sin(hl) * seg
        return x, y

    def since_fix_s(self, t: float) -> float:
        """Seconds since the anchoring fix (NaN before the first fix)."""
        return t - self.anchor_t if self.anchored else math.nan
