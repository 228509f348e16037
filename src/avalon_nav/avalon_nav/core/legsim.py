"""Closed-loop route sailing with the navigation cores and any boat step function.

The boat is abstracted as ``step(heading_cmd_rad, dt_s) -> Observation``: a kinematic boat
(:func:`kinematic_step`) for quick checks here, or the full simulator (``avalon_sim``, as
``avalon_tools.core.evaluation`` does). The loop is the one the ROS graph runs: wind estimator -> skipper ->
navigator -> heading command. Frames: local NED m, compass rad, true wind FROM.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from avalon_common.core.angles import signed_diff

from .kinematic import KinematicBoat
from .mission import LocalRoute, LocalWaypoint
from .navigator import Navigator, NavigatorParams, NavInput
from .sailing import PolarLike, cached, course_time
from .skipper import Skipper, SkipperState
from .wind import WindEstimator


@dataclass(frozen=True)
class Observation:
    """What the boat reports each step: time s, NED position m, heading and COG rad, SOG m/s,
    apparent wind angle (rad, + from starboard) and speed (m/s)."""

    t: float
    x: float
    y: float
    heading: float
    cog: float
    sog: float
    awa: float
    aws: float


StepFn = Callable[[float, float], Observation]


def kinematic_step(
    boat: KinematicBoat, twd: float, tws: float, polar: PolarLike, t0: float = 0.0
) -> tuple[StepFn, Observation]:
    """A step function over :class:`KinematicBoat` in a steady true wind, and the first
    observation. The apparent wind is computed from the true wind and the boat velocity."""
    state = {"t": t0}
    polar = cached(polar)

    def observe() -> Observation:
        vx, vy = boat.velocity
        wx, wy = -tws * math.cos(twd), -tws * math.sin(twd)  # true wind air velocity (towards)
        ax, ay = wx - vx, wy - vy  # apparent air velocity over the boat
        aws = math.hypot(ax, ay)
        awa = signed_diff(math.atan2(-ay, -ax), boat.heading) if aws > 1e-9 else 0.0
        return Observation(state["t"], boat.x, boat.y, boat.heading, boat.heading, boat.speed, awa, aws)

    def step(heading_cmd: float, dt: float) -> Observation:
        boat.step(heading_cmd, dt, twd, tws, polar)
        state["t"] += dt
        return observe()

    return step, observe()


@dataclass
class RouteResult:
    """Outcome: elapsed time (s), whether the route was completed, manoeuvre counts, the
    times each waypoint was reached (s), the largest heading turn accumulated near any mark
    (rad; > 2 pi means the boat orbited it), the track (t, x, y, heading) rows and how many
    steps the navigator spent in each mode."""

    time_s: float
    completed: bool
    tacks: int
    jibes: int
    reached_at_s: list[float]
    max_turn_near_mark_rad: float
    track: np.ndarray = field(repr=False)
    mode_steps: dict[str, int] = field(default_factory=dict)

    @property
    def orbited(self) -> bool:
        """True if the boat turned a full circle or more near a mark."""
        return self.max_turn_near_mark_rad >= 2.0 * math.pi


def sail_route(
    route: LocalRoute,
    step: StepFn,
    obs: Observation,
    polar: PolarLike,
    nav_params: NavigatorParams = NavigatorParams(),
    dt: float = 1.0,
    max_time_s: float = 7200.0,
    wind_window_s: float = 20.0,
    orbit_radius_factor: float = 3.0,
) -> RouteResult:
    """Sail ``route`` (no hold, no loop expected) from ``obs`` until done or ``max_time_s``."""
    route = LocalRoute(
        route.waypoints, loop=False, hold=False, hold_radius_m=route.hold_radius_m, name=route.name
    )
    skipper = Skipper(polar)
    skipper.set_route(route, (obs.x, obs.y))
    nav = Navigator(polar, nav_params)
    wind = WindEstimator(window_s=wind_window_s)
    t_start = obs.t
    rows = []
    reached: list[float] = []
    turn_near = 0.0
    max_turn = 0.0
    last_idx = 0
    prev_heading = obs.heading
    modes: dict[str, int] = {}
    while obs.t - t_start < max_time_s:
        wind.add(obs.t, obs.awa, obs.aws, obs.heading, obs.cog, obs.sog)
        est = wind.estimate(obs.t)
        st = skipper.update(obs.x, obs.y, est.twd, est.tws)
        if skipper.index != last_idx or st.state == SkipperState.DONE:
            reached.append(obs.t - t_start)
            max_turn = max(max_turn, turn_near)
            turn_near = 0.0
            last_idx = skipper.index
        if st.state == SkipperState.DONE:
            break
        wp = skipper.current_waypoint()
        cmd = nav.update(
            NavInput(obs.t, obs.x, obs.y, obs.heading, obs.sog, est.twd, est.tws, wp, cog=obs.cog)
        )
        rows.append((obs.t, obs.x, obs.y, obs.heading))
        modes[cmd.mode.value] = modes.get(cmd.mode.value, 0) + 1
        if wp is not None and math.hypot(wp.x - obs.x, wp.y - obs.y) < orbit_radius_factor * wp.radius_m:
            turn_near += abs(signed_diff(obs.heading, prev_heading))
        prev_heading = obs.heading
        obs = step(cmd.heading, dt)
    max_turn = max(max_turn, turn_near)
    done = skipper.state == SkipperState.DONE
    return RouteResult(
        obs.t - t_start, done, nav.tacks, nav.jibes, reached, max_turn, np.asarray(rows), modes
    )


def upwind_leg_vmg(
    step: StepFn,
    obs: Observation,
    polar: PolarLike,
    twd: float,
    tws: float,
    leg_m: float = 2000.0,
    radius_m: float = 10.0,
    nav_params: NavigatorParams = NavigatorParams(),
    dt: float = 1.0,
) -> tuple[float, RouteResult]:
    """Sail a leg of ``leg_m`` straight upwind (mark in the direction ``twd`` from the start)
    and return (achieved VMG / polar-optimal upwind VMG at ``tws``, the route result)."""
    mx = obs.x + leg_m * math.cos(twd)
    my = obs.y + leg_m * math.sin(twd)
    route = LocalRoute((LocalWaypoint(mx, my, radius_m, "upwind"),), hold=False)
    res = sail_route(route, step, obs, polar, nav_params, dt, max_time_s=20.0 * leg_m / max(tws * 0.05, 0.1))
    if not res.completed:
        return 0.0, res
    vmg = (leg_m - radius_m) / res.time_s
    return vmg / polar.best_upwind(tws)[1], res


def course_time_ratio(
    marks: Sequence[tuple[float, float]],
    step: StepFn,
    obs: Observation,
    polar: PolarLike,
    twd: float,
    tws: float,
    radius_m: float = 10.0,
    nav_params: NavigatorParams = NavigatorParams(),
    dt: float = 1.0,
) -> tuple[float, RouteResult]:
    """Sail the marks (NED m) from ``obs``; return (elapsed / polar-optimal estimate, result).
    The estimate is the sum over legs of :func:`~.sailing.course_time` (no manoeuvre losses)."""
    pts = [(obs.x, obs.y)] + list(marks)
    ideal = sum(
        course_time(b[0] - a[0], b[1] - a[1], twd, tws, polar)
        for a, b in zip(pts[:-1], pts[1:], strict=False)
    )
    route = LocalRoute(
        tuple(LocalWaypoint(x, y, radius_m, f"m{i}") for i, (x, y) in enumerate(marks)), hold=False
    )
    res = sail_route(route, step, obs, polar, nav_params, dt, max_time_s=10.0 * ideal)
    return (res.time_s / ideal if res.completed else math.inf), res


__all__ = [
    "Observation",
    "StepFn",
    "kinematic_step",
    "RouteResult",
    "sail_route",
    "upwind_leg_vmg",
    "course_time_ratio",
]
