"""Input latches of the navigation consumers (skipper, navigator, avoidance) and their
step functions, shared by the nodes and the batch stack (``avalon_tools.core.batch``).

Each consumer holds the newest value of every input it takes; the nodes fill a latch from
their subscriptions, the batch stack from the simulator's records and the other cores'
outputs, and both then call the same step function. So every decision about *which* input
a core sees lives here, once:

* the map frame (:class:`FrameKeeper`): local NED at the route origin, frame_id "map", taken
  in this order from ``mission/route`` (its origin, or its first mark), from the node's
  ``origin_latitude`` / ``origin_longitude`` parameters, or reconstructed from a
  ``nav/waypoint`` (which carries both the mark's lat/lon and its map x/y);
* the heading by fail-safe (:meth:`NavigatorLatch.heading`): the GPS course over ground
  under the IMU -> COG fail-safe, else the IMU heading;
* the position (:meth:`NavigatorLatch.position`): the health monitor's dead reckoning while
  the GPS fail-safe is on, else the last fix;
* the true wind (:meth:`NavigatorLatch.true_wind`): the last good true wind in the wind
  fail-safe, else the estimate;
* the evasive point (:meth:`NavigatorLatch.avoid_point`): dropped when the avoidance status
  is older than the timeout;
* the avoidance's heading, preferred heading and manoeuvre hold (:func:`avoidance_step`);
* the skipper's waypoint (:class:`TickedInput`): it takes effect at the first tick after
  its stamp, never at the tick it was stamped for, whichever arrives first.

No ROS here: the nodes convert messages to plain values first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Generic, TypeVar

from avalon_common.core.geodesy import LocalFrame

from .avoidance import Avoidance, AvoidanceDecision
from .navigator import HeadingCommand, Maneuver, Navigator, NavInput, route_heading
from .skipper import NavWaypoint
from .tracker import ContactTracker
from .wind import WindEstimator

NAN = math.nan
T = TypeVar("T")


def origin_from_mark(lat: float, lon: float, x: float, y: float) -> tuple[float, float]:
    """Map origin (deg) of a mark at (lat, lon) deg with map coordinates (x, y) m: the point
    (-x, -y) from the mark in the mark's tangent plane (exact to ~1e-4 of the distance)."""
    return LocalFrame(lat, lon).to_geodetic(-x, -y)


class TickedInput(Generic[T]):
    """An input published on the sim clock's tick grid that a consumer takes at its own ticks:
    a value stamped ``stamp`` s takes effect at the first tick *after* it (``t > stamp``).

    The skipper publishes a new waypoint at its tick; the navigator and the avoidance tick on
    the same grid. Taking a waypoint at the tick it was stamped for would depend on whether
    its message arrived before that tick ran (a race under load); one tick later is what
    every run sees, graph and batch stack alike."""

    def __init__(self) -> None:
        self._pending: list[tuple[float, T]] = []

    def offer(self, stamp: float, value: T) -> None:
        """A value stamped ``stamp`` s (the publisher's tick time) has arrived."""
        self._pending.append((stamp, value))

    def take(self, t: float) -> T | None:
        """The newest value stamped before the tick at ``t`` s (older ones are dropped), or
        None when none is due; later ones wait."""
        due = [v for stamp, v in self._pending if stamp < t - 1e-9]
        if not due:
            return None
        self._pending = [(stamp, v) for stamp, v in self._pending if stamp >= t - 1e-9]
        return due[-1]


class FrameKeeper:
    """The current map frame and where it came from ("route", "parameter", "waypoint")."""

    def __init__(self, origin_lat: float = NAN, origin_lon: float = NAN) -> None:
        self.frame: LocalFrame | None = None
        self.source = ""
        self.origin: tuple[float, float] = (NAN, NAN)
        if math.isfinite(origin_lat) and math.isfinite(origin_lon):
            self._set(origin_lat, origin_lon, "parameter")

    def _set(self, lat: float, lon: float, source: str) -> bool:
        if self.frame is not None and self.origin == (lat, lon):
            self.source = source if source == "route" else self.source
            return False
        self.frame = LocalFrame(lat, lon)
        self.origin = (lat, lon)
        self.source = source
        return True

    def from_route(self, lat: float, lon: float) -> bool:
        """Use a route's origin; returns True if the frame changed."""
        return self._set(lat, lon, "route")

    def from_waypoint(self, lat: float, lon: float, x: float, y: float) -> bool:
        """Reconstruct the origin from a mark, unless a route or parameter already set it."""
        if self.frame is not None and self.source in ("route", "parameter"):
            return False
        if not all(math.isfinite(v) for v in (lat, lon, x, y)):
            return False
        o = origin_from_mark(lat, lon, x, y)
        if self.frame is not None and math.hypot(*self.frame.to_ned(*o)) < 1.0:
            return False  # same map within a metre: keep it (no churn from rounding)
        return self._set(o[0], o[1], "waypoint")

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        """Map (x, y) m of a position, (NaN, NaN) without a frame or position."""
        if self.frame is None or not (math.isfinite(lat) and math.isfinite(lon)):
            return NAN, NAN
        return self.frame.to_ned(lat, lon)

    def to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        """(lat, lon) deg of a map point, NaN without a frame."""
        if self.frame is None or not (math.isfinite(x) and math.isfinite(y)):
            return NAN, NAN
        return self.frame.to_geodetic(x, y)


@dataclass
class OwnShip:
    """Latest own-ship inputs: position (deg), heading (rad), yaw rate (rad/s), COG (rad),
    SOG (m/s) with the times (s) they were received."""

    lat: float = NAN
    lon: float = NAN
    t_fix: float = NAN
    heading: float = NAN
    t_imu: float = NAN
    cog: float = NAN
    sog: float = NAN
    t_vel: float = NAN

    @property
    def has_fix(self) -> bool:
        """True once a position is known."""
        return math.isfinite(self.lat) and math.isfinite(self.lon)

    def course(self) -> float:
        """COG when moving, else the heading (rad; NaN if neither)."""
        if math.isfinite(self.cog) and math.isfinite(self.sog) and self.sog > 0.3:
            return self.cog
        return self.heading

    def velocity(self) -> tuple[float, float]:
        """NED velocity over ground (m/s) from COG/SOG (heading when COG is unknown)."""
        c = self.cog if math.isfinite(self.cog) else self.heading
        s = self.sog if math.isfinite(self.sog) else 0.0
        if not math.isfinite(c):
            return 0.0, 0.0
        return s * math.cos(c), s * math.sin(c)


# --------------------------------------------------------------------------------------
# health fail-safe as the navigation consumers see it
# --------------------------------------------------------------------------------------

# fail-safe modes (avalon_health.core.failsafe.FailsafeMode values; HealthStatus.FAILSAFE_*)
FAILSAFE_NONE = "normal"
FAILSAFE_DEAD_RECKONING = "dead_reckoning"
FAILSAFE_COG_HEADING = "cog_heading"
FAILSAFE_LAST_GOOD_WIND = "last_good_wind"
FAILSAFE_SAFE = "safe"


@dataclass(frozen=True)
class HealthInputs:
    """What ``health/status`` tells navigation: the fail-safe ``mode`` (FAILSAFE_*), the dead
    reckoning position (deg, NaN unless dead reckoning runs) and the last good true wind
    (``twd`` rad FROM, ``tws`` m/s; NaN unless the wind fail-safe holds it)."""

    mode: str = FAILSAFE_NONE
    dr_lat: float = NAN
    dr_lon: float = NAN
    last_good_twd: float = NAN
    last_good_tws: float = NAN


# --------------------------------------------------------------------------------------
# navigator
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AvoidInputs:
    """What ``avoidance/status`` tells the navigator: stamp s, active, evasive point NP (m)."""

    stamp: float
    active: bool
    x: float
    y: float


class NavigatorLatch:
    """The navigator's inputs: own ship, map frame, waypoint, health fail-safe, avoidance."""

    def __init__(self, frame: FrameKeeper, avoid_timeout_s: float = 10.0) -> None:
        self.frame = frame
        self.own = OwnShip()
        self.waypoint: NavWaypoint | None = None
        self.health = HealthInputs()
        self.avoid: AvoidInputs | None = None
        self.avoid_timeout_s = avoid_timeout_s
        self._last_wind_t = -math.inf  # stamp of the newest wind sample taken, s

    def on_fix(self, lat: float, lon: float, stamp: float) -> None:
        """A valid GPS fix (deg) at ``stamp`` s."""
        self.own.lat, self.own.lon, self.own.t_fix = lat, lon, stamp

    def on_vel(self, cog: float, sog: float, stamp: float) -> None:
        """GPS course (rad) and speed (m/s) over ground at ``stamp`` s."""
        self.own.cog, self.own.sog, self.own.t_vel = cog, sog, stamp

    def on_imu(self, heading: float, stamp: float) -> None:
        """IMU heading (compass rad) at ``stamp`` s."""
        self.own.heading, self.own.t_imu = heading, stamp

    def on_wind(self, wind: WindEstimator, stamp: float, angle: float, speed: float) -> None:
        """An apparent wind sample (rad, m/s) into ``wind`` with the present heading and
        course; a duplicate stamp (a re-sent lockstep period) adds nothing."""
        if stamp <= self._last_wind_t:
            return
        self._last_wind_t = stamp
        wind.add(stamp, angle, speed, self.heading(), self.own.cog, self.own.sog)

    def on_true_wind(self, wind: WindEstimator, stamp: float, twd: float, tws: float) -> None:
        """A true wind sample (rad FROM, m/s) into ``wind``."""
        if stamp <= self._last_wind_t:
            return
        self._last_wind_t = stamp
        wind.add_true(stamp, twd, tws)

    def heading(self) -> float:
        """Compass rad: the GPS course under the IMU -> COG fail-safe (when known), else the IMU."""
        if self.health.mode == FAILSAFE_COG_HEADING and math.isfinite(self.own.cog):
            return self.own.cog
        return self.own.heading

    def position(self) -> tuple[float, float]:
        """Map (x, y) m: the dead reckoning in the GPS fail-safe, else the last fix (NaN: none)."""
        h = self.health
        if h.mode == FAILSAFE_DEAD_RECKONING and math.isfinite(h.dr_lat):
            return self.frame.to_ned(h.dr_lat, h.dr_lon)
        return self.frame.to_ned(self.own.lat, self.own.lon)

    def true_wind(self, wind: WindEstimator, t: float) -> tuple[float, float]:
        """(twd rad FROM, tws m/s): the last good wind in the wind fail-safe, else the estimate."""
        h = self.health
        if h.mode == FAILSAFE_LAST_GOOD_WIND and math.isfinite(h.last_good_twd):
            return h.last_good_twd, h.last_good_tws
        est = wind.estimate(t)
        return est.twd, est.tws

    def avoid_point(self, t: float) -> tuple[bool, float, float]:
        """(active, x, y) of the evasive point at ``t`` s; an avoidance status older than the
        timeout is dropped (the avoidance went quiet: back to the route, not an old NP)."""
        a = self.avoid
        if a is None or t - a.stamp > self.avoid_timeout_s:
            return False, NAN, NAN
        if not a.active or not (math.isfinite(a.x) and math.isfinite(a.y)):
            return False, NAN, NAN
        return True, a.x, a.y


def navigator_step(
    latch: NavigatorLatch, navigator: Navigator, wind: WindEstimator, t: float
) -> tuple[HeadingCommand, float, float]:
    """One navigator tick at ``t`` s: (heading command, twd rad, tws m/s it used)."""
    twd, tws = latch.true_wind(wind, t)
    x, y = latch.position()
    active, ax, ay = latch.avoid_point(t)
    inp = NavInput(
        t,
        x,
        y,
        latch.heading(),
        latch.own.sog,
        twd,
        tws,
        latch.waypoint,
        cog=latch.own.cog,
        avoid_active=active,
        avoid_x=ax,
        avoid_y=ay,
    )
    return navigator.update(inp), twd, tws


# --------------------------------------------------------------------------------------
# avoidance
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CommandInputs:
    """What ``nav/heading_cmd`` tells avoidance and skipper: filtered true wind (rad FROM,
    m/s), tack (+1 starboard, -1 port, 0 unknown) and whether a tack or jibe is under way."""

    twd: float = NAN
    tws: float = NAN
    tack: int = 0
    maneuvering: bool = False

    @staticmethod
    def from_command(cmd: HeadingCommand, twd: float, tws: float) -> CommandInputs:
        """The fields of a core heading command (and the wind it was planned with)."""
        tack = 1 if cmd.tack >= 0 else -1  # as HeadingCommand.tack carries it
        return CommandInputs(twd, tws, tack, cmd.maneuver in (Maneuver.TACK, Maneuver.JIBE))


class AvoidanceLatch:
    """The avoidance's inputs: own ship, map frame, waypoint and the navigator's command."""

    def __init__(self, frame: FrameKeeper) -> None:
        self.frame = frame
        self.own = OwnShip()
        self.waypoint: NavWaypoint | None = None
        self.command: CommandInputs | None = None

    def heading(self) -> float:
        """Compass rad: the IMU heading, or the course over ground while there is none."""
        return self.own.heading if math.isfinite(self.own.heading) else self.own.course()


@dataclass(frozen=True)
class AvoidanceStep:
    """One avoidance tick: why it is idle (``idle`` text) or its decision, own position (m)."""

    idle: str = ""
    decision: AvoidanceDecision | None = None
    x: float = NAN
    y: float = NAN


def avoidance_step(
    latch: AvoidanceLatch, tracker: ContactTracker | None, avoidance: Avoidance, t: float
) -> AvoidanceStep:
    """One avoidance tick at ``t`` s: the tracked contacts against the route's heading."""
    if tracker is None or not latch.own.has_fix:
        return AvoidanceStep(idle="no route frame yet" if tracker is None else "no GPS fix yet")
    x, y = latch.frame.to_ned(latch.own.lat, latch.own.lon)
    tracker.set_own_position(x, y, t)
    arrays = tracker.arrays(t)
    hc = latch.command
    twd = hc.twd if hc is not None else NAN
    tws = hc.tws if hc is not None else NAN
    heading = latch.heading()
    if not math.isfinite(heading):
        return AvoidanceStep(idle="no heading yet", x=x, y=y)
    tack = hc.tack if hc is not None and hc.tack != 0 else 1
    preferred = heading
    if latch.waypoint is not None and math.isfinite(twd) and math.isfinite(tws):
        preferred = route_heading(x, y, latch.waypoint, twd, tws, tack, avoidance.polar)
    dec = avoidance.decide(
        (x, y),
        latch.own.velocity(),
        heading,
        preferred,
        twd,
        tws,
        arrays,
        maneuvering=hc is not None and hc.maneuvering,
        now_s=t,
    )
    return AvoidanceStep(decision=dec, x=x, y=y)
