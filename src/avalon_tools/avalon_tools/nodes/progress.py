"""Progress monitor of `avalon sim`: watches the graph and prints what a skipper wants to see.

Subscribes to sim/truth, mission/status, health/status, avoidance/status and nav/heading_cmd;
prints a progress line every ``every_s`` sim seconds and events as they happen (mark, tack,
avoidance, fault detected/cleared); collects what the final summary needs.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import IO

import numpy as np
from rclpy.context import Context
from rclpy.node import Node

from avalon_common.ros.conversions import from_stamp
from avalon_common.ros.qos import COMMAND, LATCHED
from avalon_msgs.msg import (
    AvoidanceStatus,
    HeadingCommand,
    HealthStatus,
    MissionStatus,
    SensorHealth,
    SimTruth,
)

from ..core.maneuvers import Track

KNOT = 1852.0 / 3600.0
FAULT_NAMES = {
    SensorHealth.FAULT_JUMP: "jump",
    SensorHealth.FAULT_FREEZE: "freeze",
    SensorHealth.FAULT_ZERO: "zero",
    SensorHealth.FAULT_STALE: "stale",
    SensorHealth.FAULT_INVALID: "invalid",
}
STATE_NAMES = {
    MissionStatus.STATE_IDLE: "idle",
    MissionStatus.STATE_SAILING: "sailing",
    MissionStatus.STATE_HOLDING: "holding",
    MissionStatus.STATE_DONE: "done",
}


def fault_text(bits: int) -> str:
    return "+".join(name for bit, name in FAULT_NAMES.items() if bits & bit) or "fault"


@dataclass
class RunSummary:
    """What the final report prints."""

    completed: bool = False
    t_complete: float = math.nan
    t_last: float = 0.0
    distance_m: float = 0.0
    tacks: int = 0
    jibes: int = 0
    marks: int = 0
    mark_count: int = 0
    min_dist_m: dict[int, float] = field(default_factory=dict)
    detected: dict[str, float] = field(default_factory=dict)  # sensor -> first detection (sim s)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    lockstep_timeouts: int = 0
    truth_count: int = 0
    # the boat's true state each period, for the manoeuvre report: (t, x, y, heading, speed
    # through water, true wind from, true wind speed); one row per simulator step
    states: list[tuple[float, float, float, float, float, float, float]] = field(default_factory=list)
    mark_times: list[float] = field(default_factory=list)  # sim s of each mark rounded

    def track(self) -> Track:
        """The recorded states as a :class:`~avalon_tools.core.maneuvers.Track`."""
        a = np.array(self.states, dtype=float).reshape(-1, 7)
        return Track(*(a[:, k] for k in range(7)))


class ProgressMonitor(Node):
    """A plain rclpy node (in the launcher's context) feeding a :class:`RunSummary`."""

    def __init__(self, context: Context, every_s: float = 60.0, out: IO[str] | None = None) -> None:
        super().__init__("sim_progress", context=context)
        self.out = out or sys.stdout
        self.every_s = every_s
        self.summary = RunSummary()
        self._last_print = -math.inf
        self._last_xy: tuple[float, float] | None = None
        self._status: MissionStatus | None = None
        self._speed = 0.0
        self._rtf = math.nan
        self._maneuver = HeadingCommand.MANEUVER_NONE
        self._avoid = False
        self._faults: dict[str, int] = {}
        self._wall0 = time.monotonic()
        self.finished = False
        self.create_subscription(SimTruth, "sim/truth", self._on_truth, COMMAND)
        self.create_subscription(MissionStatus, "mission/status", self._on_mission, LATCHED)
        self.create_subscription(HealthStatus, "health/status", self._on_health, COMMAND)
        self.create_subscription(AvoidanceStatus, "avoidance/status", self._on_avoid, COMMAND)
        self.create_subscription(HeadingCommand, "nav/heading_cmd", self._on_heading, COMMAND)

    # ----------------------------------------------------------------------------------
    def event(self, t: float, kind: str, text: str) -> None:
        self.summary.events.append((t, kind, text))
        print(f"  {clock(t)}  {kind:15s} {text}", file=self.out, flush=True)

    def _on_truth(self, msg: SimTruth) -> None:
        s = self.summary
        t = from_stamp(msg.header.stamp)
        s.t_last = t
        s.truth_count += 1
        s.lockstep_timeouts = msg.lockstep_timeouts
        if self._last_xy is not None:
            s.distance_m += math.hypot(msg.x - self._last_xy[0], msg.y - self._last_xy[1])
        self._last_xy = (msg.x, msg.y)
        self._speed = math.hypot(msg.u, msg.v)
        if not s.states or t > s.states[-1][0]:  # a period re-sent by the simulator counts once
            s.states.append(
                (t, msg.x, msg.y, msg.heading, self._speed, msg.true_wind_direction, msg.true_wind_speed)
            )
        self._rtf = msg.real_time_factor
        for mmsi, x, y in zip(msg.ship_mmsi, msg.ship_x, msg.ship_y, strict=False):
            d = math.hypot(x - msg.x, y - msg.y)
            s.min_dist_m[int(mmsi)] = min(d, s.min_dist_m.get(int(mmsi), math.inf))
        if t - self._last_print >= self.every_s:
            self._last_print = t
            rtf = f"x{self._rtf:.1f}" if math.isfinite(self._rtf) else "x?"
            print(
                f"[{clock(t)} {rtf:>6s}] {progress_text(self._status)}  {self._speed / KNOT:4.1f} kn  "
                f"wall {time.monotonic() - self._wall0:5.1f} s",
                file=self.out,
                flush=True,
            )

    def _on_mission(self, msg: MissionStatus) -> None:
        t = from_stamp(msg.header.stamp)
        s = self.summary
        s.mark_count = msg.waypoint_count
        if msg.marks_reached > s.marks:
            s.marks = msg.marks_reached
            s.mark_times.append(t)
            self.event(t, "mark", f"mark {msg.marks_reached}/{msg.waypoint_count} reached")
        if (
            msg.state in (MissionStatus.STATE_HOLDING, MissionStatus.STATE_DONE)
            and not s.completed
            and msg.waypoint_count > 0
            and msg.marks_reached >= msg.waypoint_count
        ):
            s.completed = True
            s.t_complete = t
            self.event(t, "mission", f"completed ({STATE_NAMES[msg.state]})")
            self.finished = True
        self._status = msg

    def _on_health(self, msg: HealthStatus) -> None:
        t = from_stamp(msg.header.stamp)
        for sh in msg.sensors:
            before = self._faults.get(sh.name, 0)
            if sh.faults and not before:
                self.summary.detected.setdefault(sh.name, t)
                self.event(t, "fault detected", f"{sh.name}: {fault_text(sh.faults)}")
            elif before and not sh.faults:
                self.event(t, "fault cleared", f"{sh.name} healthy again")
            self._faults[sh.name] = sh.faults

    def _on_avoid(self, msg: AvoidanceStatus) -> None:
        if msg.active != self._avoid:
            self._avoid = msg.active
            self.event(
                from_stamp(msg.header.stamp), "avoidance", ("ON: " if msg.active else "off: ") + msg.reason
            )

    def _on_heading(self, msg: HeadingCommand) -> None:
        if msg.maneuver != self._maneuver:
            t = from_stamp(msg.header.stamp)
            if msg.maneuver == HeadingCommand.MANEUVER_TACK:
                self.summary.tacks += 1
                self.event(t, "tack", f"tack {self.summary.tacks}")
            elif msg.maneuver == HeadingCommand.MANEUVER_JIBE:
                self.summary.jibes += 1
                self.event(t, "jibe", f"jibe {self.summary.jibes}")
            self._maneuver = msg.maneuver


def _metres(d: float) -> str:
    return f"{d:.0f} m" if math.isfinite(d) else "? m"


def progress_text(st: MissionStatus | None) -> str:
    """'mark 2/4 M2: 312 m, finish 1480 m': the current mark (number, name) and the distance
    to it, and the distance to the finish along the remaining legs."""
    if st is None or st.waypoint_count == 0:
        return "no route yet"
    if st.state in (MissionStatus.STATE_HOLDING, MissionStatus.STATE_DONE):
        return f"finished ({STATE_NAMES[st.state]}), {st.marks_reached} marks"
    n = min(st.waypoint_index + 1, st.waypoint_count)
    name = f" {st.waypoint_name}" if st.waypoint_name else ""
    return f"mark {n}/{st.waypoint_count}{name}: {_metres(st.distance)}, finish {_metres(st.distance_to_go)}"


def clock(t: float) -> str:
    """Sim seconds as h:mm:ss."""
    t = max(0.0, t)
    return f"{int(t // 3600)}:{int(t % 3600 // 60):02d}:{int(t % 60):02d}"
