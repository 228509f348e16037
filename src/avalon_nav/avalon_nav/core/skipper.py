"""Skipper: route -> current waypoint in the local NED frame, passage detection, status.

A waypoint counts as reached when the boat is inside its radius, or once the boat is past
the line through the waypoint perpendicular to the leg (the leg runs from the previous
waypoint, or from where the boat was when the leg became active). With the line rule a tack
or a gust that makes the boat miss the circle never makes it orbit the mark. A position
beyond the line but farther from the mark than the leg is long (and than
``LINE_REACH_RADII`` radii) passes nothing: a GPS reporting 0 N 0 E, thousands of km away
and beyond every line, ended a mission at the fault's first fix.

After the last waypoint the skipper either starts over (loop), holds at the last waypoint
(state ``holding``: the navigator station-keeps within the hold radius) or is ``done``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .mission import FrameLike, LocalRoute, Mission, MissionError, mission_from_source
from .sailing import PolarLike, bearing_to, cached, course_time

LINE_REACH_RADII = 10.0
"""A line passage counts within max(leg length, this many mark radii) of the mark."""


class SkipperState(str, enum.Enum):
    """Mission state published in ``mission/status``."""

    IDLE = "idle"
    SAILING = "sailing"
    HOLDING = "holding"
    DONE = "done"


@dataclass(frozen=True)
class NavWaypoint:
    """The current target for the navigator (``nav/waypoint``), local NED metres.

    ``leg_start_x/y`` is where the current leg starts (the corridor and passage line are
    defined by it); ``hold`` asks the navigator to station-keep inside ``radius_m``.
    """

    x: float
    y: float
    radius_m: float
    name: str
    index: int
    leg_start_x: float
    leg_start_y: float
    hold: bool = False


@dataclass(frozen=True)
class SkipperStatus:
    """``mission/status``: index of the current waypoint, distance (m) and bearing (rad,
    compass) to it, ETA (s, polar at the current true wind; NaN if unknown or no progress
    possible), ETA to the end of the route/lap (s), state, laps completed, how the last
    waypoint was reached ("radius" / "line" / ""), the distance to go along the remaining
    legs of the route/lap (m) and the number of marks reached so far (counting laps)."""

    state: SkipperState
    index: int
    waypoint: NavWaypoint | None
    distance_m: float
    bearing_rad: float
    eta_s: float
    eta_route_s: float
    laps: int
    last_reached_by: str
    distance_to_go_m: float = math.nan
    marks_reached: int = 0


@dataclass
class _Leg:
    start: tuple[float, float]


@dataclass
class Skipper:
    """Route follower. Call :meth:`update` with the boat position at every GPS fix.

    ``polar`` (optional) gives ETAs. All positions are local NED metres.
    """

    polar: PolarLike | None = None
    route: LocalRoute | None = None
    index: int = 0
    laps: int = 0
    state: SkipperState = SkipperState.IDLE
    last_reached_by: str = ""
    marks_reached: int = 0
    _leg: _Leg | None = field(default=None, repr=False)
    _loop_override: bool | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.polar is not None:
            self.polar = cached(self.polar)

    # ---- route management -------------------------------------------------------------
    def set_route(self, route: LocalRoute, position: tuple[float, float] | None = None) -> None:
        """Activate ``route`` from its first waypoint. The first leg starts at ``position``
        (NED m) or, if None, at the boat position of the next :meth:`update`."""
        if not isinstance(route, LocalRoute):
            raise MissionError(f"route: expected a LocalRoute, got {type(route).__name__}")
        self.route = route
        self.index = 0
        self.laps = 0
        self.marks_reached = 0
        self.last_reached_by = ""
        self._loop_override = None
        self.state = SkipperState.SAILING
        self._leg = _Leg(position) if position is not None else None

    def load_mission(
        self,
        source: str | Path | Mapping[str, Any] | Mission,
        frame: FrameLike,
        position: tuple[float, float] | None = None,
    ) -> LocalRoute:
        """Parse, convert and activate a mission (file path, mapping or :class:`Mission`).

        On any :class:`MissionError` the previously active route stays active and the
        error is re-raised for the caller to report.
        """
        route = mission_from_source(source).to_local(frame)  # raises before touching state
        self.set_route(route, position)
        return route

    def clear(self) -> None:
        """Forget the route (state idle)."""
        self.route = None
        self._leg = None
        self.state = SkipperState.IDLE

    @property
    def loop(self) -> bool:
        """Whether the route starts over after its last waypoint (file flag unless overridden)."""
        if self._loop_override is not None:
            return self._loop_override
        return bool(self.route.loop) if self.route is not None else False

    def set_loop(self, loop: bool) -> None:
        """Loop on request. Requesting a loop while holding/done restarts from waypoint 0."""
        self._loop_override = bool(loop)
        if loop and self.route is not None and self.state in (SkipperState.HOLDING, SkipperState.DONE):
            last = self.route.waypoints[-1]
            self.index = 0
            self.laps += 1
            self.state = SkipperState.SAILING
            self._leg = _Leg((last.x, last.y))

    # ---- per-fix update ---------------------------------------------------------------
    def _target(self) -> tuple[float, float, float]:
        assert self.route is not None
        wp = self.route.waypoints[self.index]
        return wp.x, wp.y, wp.radius_m

    def _past_line(self, x: float, y: float) -> bool:
        """True if (x, y) lies beyond the line through the target perpendicular to the leg,
        within reach of the mark (module docstring)."""
        assert self._leg is not None
        wx, wy, r = self._target()
        lx, ly = wx - self._leg.start[0], wy - self._leg.start[1]
        norm = math.hypot(lx, ly)
        if norm < 1e-6 or math.hypot(x - wx, y - wy) > max(norm, LINE_REACH_RADII * r):
            return False
        return (x - wx) * lx + (y - wy) * ly >= 0.0

    def _activate_leg(self, start: tuple[float, float], x: float, y: float) -> None:
        """Start the leg to ``self.index`` from ``start``; if the boat is already beyond its
        passage line, measure the leg from the boat instead so the mark is not skipped."""
        self._leg = _Leg(start)
        wx, wy, r = self._target()
        if math.hypot(x - wx, y - wy) > r and self._past_line(x, y):
            self._leg = _Leg((x, y))

    def update(self, x: float, y: float, twd: float = math.nan, tws: float = math.nan) -> SkipperStatus:
        """Advance on the boat position (x, y) NED m; ``twd``/``tws`` (rad / m/s) for ETAs."""
        self.advance(x, y)
        return self._status(x, y, twd, tws)

    def advance(self, x: float, y: float) -> None:
        """:meth:`update` without the status (its ETAs cost two polar solves per leg)."""
        if self.route is None or not (math.isfinite(x) and math.isfinite(y)):
            return
        if self._leg is None:
            self._activate_leg((x, y), x, y)
        # At most one mark per fix: overlapping circles must not spin through a looped route.
        if self.state == SkipperState.SAILING:
            wx, wy, r = self._target()
            how = ""
            if math.hypot(x - wx, y - wy) <= r:
                how = "radius"
            elif self._past_line(x, y):
                how = "line"
            if how:
                self.last_reached_by = how
                self.marks_reached += 1
                self._advance(x, y)

    def _advance(self, x: float, y: float) -> None:
        assert self.route is not None
        n = len(self.route.waypoints)
        prev = self.route.waypoints[self.index]
        if self.index + 1 < n:
            self.index += 1
            self._activate_leg((prev.x, prev.y), x, y)
        elif self.loop:
            self.index = 0
            self.laps += 1
            self._activate_leg((prev.x, prev.y), x, y)
        elif self.route.hold:
            self.state = SkipperState.HOLDING
        else:
            self.state = SkipperState.DONE

    # ---- outputs ----------------------------------------------------------------------
    def current_waypoint(self) -> NavWaypoint | None:
        """The navigator's target, or None when idle or done."""
        if self.route is None or self.state in (SkipperState.IDLE, SkipperState.DONE):
            return None
        wp = self.route.waypoints[self.index]
        start = self._leg.start if self._leg is not None else (wp.x, wp.y)
        if self.state == SkipperState.HOLDING:
            return NavWaypoint(
                wp.x, wp.y, self.route.hold_radius_m, wp.name, self.index, start[0], start[1], True
            )
        return NavWaypoint(wp.x, wp.y, wp.radius_m, wp.name, self.index, start[0], start[1], False)

    def status(
        self, x: float = math.nan, y: float = math.nan, twd: float = math.nan, tws: float = math.nan
    ) -> SkipperStatus:
        """The status at boat position (x, y) NED m without advancing the route."""
        return self._status(x, y, twd, tws)

    def _eta(self, dx: float, dy: float, twd: float, tws: float) -> float:
        if self.polar is None or not (math.isfinite(twd) and math.isfinite(tws)):
            return math.nan
        t = course_time(dx, dy, twd, tws, self.polar)
        return t if math.isfinite(t) else math.nan

    def _status(self, x: float, y: float, twd: float, tws: float) -> SkipperStatus:
        wp = self.current_waypoint()
        if wp is None or not (math.isfinite(x) and math.isfinite(y)):
            togo = 0.0 if self.state == SkipperState.DONE else math.nan
            return SkipperStatus(
                self.state,
                self.index,
                wp,
                math.nan,
                math.nan,
                math.nan,
                math.nan,
                self.laps,
                self.last_reached_by,
                togo,
                self.marks_reached,
            )
        dist = math.hypot(wp.x - x, wp.y - y)
        brg = bearing_to(x, y, wp.x, wp.y)
        if self.state == SkipperState.HOLDING:
            eta = 0.0 if dist <= wp.radius_m else self._eta(wp.x - x, wp.y - y, twd, tws)
            return SkipperStatus(
                self.state,
                self.index,
                wp,
                dist,
                brg,
                eta,
                eta,
                self.laps,
                self.last_reached_by,
                dist,
                self.marks_reached,
            )
        eta = self._eta(wp.x - x, wp.y - y, twd, tws)
        total = eta
        togo = dist
        assert self.route is not None
        wps = self.route.waypoints
        for i in range(self.index, len(wps) - 1):
            dx, dy = wps[i + 1].x - wps[i].x, wps[i + 1].y - wps[i].y
            total += self._eta(dx, dy, twd, tws)
            togo += math.hypot(dx, dy)
        return SkipperStatus(
            self.state,
            self.index,
            wp,
            dist,
            brg,
            eta,
            total,
            self.laps,
            self.last_reached_by,
            togo,
            self.marks_reached,
        )


__all__ = ["Skipper", "SkipperState", "SkipperStatus", "NavWaypoint"]
