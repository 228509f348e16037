"""Navigator: desired heading from the current waypoint, the true wind and the polar.

Local NED frame (x north, y east, m); compass headings rad; the true wind direction ``twd``
is where the wind comes FROM. Tack sign ``+1`` = starboard tack (see :mod:`.sailing`).

Behaviour (thesis 3.2 "Navigator", improved):

* Straight to the target when that course is sailable and not slower than tacking: the
  target bearing lies between the polar-optimal upwind and downwind VMG angles
  (``Polar.best_upwind`` / ``best_downwind`` at the current true wind speed, not a fixed
  angle).
* Otherwise beat (or run) at those VMG angles on the current tack. Tack (jibe) when the
  target comes onto the other tack's layline (the course becomes sailable on the other tack)
  or the boat leaves the corridor around the leg while heading out. The corridor's
  half-width is ``xtrack_leg_fraction`` of the leg's length, at least ``xtrack_limit_m``:
  each tack costs about 3.5 s of VMG, and a fixed 150 m corridor made a 2 km beat take 8
  tacks (1.7 % of the leg) where 4 do; scaling with the leg keeps the number of tacks per
  beat and the lateral excursion (exposure to a persistent shift) in proportion. Off by
  default (fraction 0: the fixed 150 m corridor); 0.15 is the recommended value.
* Wind shifts: beating, tack when headed, i.e. when the filtered wind has shifted by more
  than ``header_tack_rad`` from its slow mean (time constant ``wind_mean_tau_s``) towards
  the bow on this tack (the other tack is then lifted by as much). Sailing a fixed angle to
  an oscillating wind otherwise leaves the gain or loss from the shifts to chance: with
  5 deg shifts (40 s correlation) it varied a 2 km beat's VMG by +-2 %. Inside the corridor
  only, not in the baseline. Off by default: at 8 deg it gained 0.5 % on average over 5
  seeds of the 2 km gusty beat (within the seed-to-seed spread); 5-6 deg tacked on the
  estimator's noise and lag (19-24 tacks, slower). A header tack needs the board on the
  lifted tack to last at least ``header_min_board_s`` (at polar speed, to the other tack's
  layline or the corridor's edge): with the mark a few degrees inside the layline, or the
  boat near the corridor's edge, a header tack sends the boat off for a few seconds and the
  layline or the corridor calls it back -- a tack and its undoing.
* Hysteresis: a minimum time between manoeuvres, no new decision while a manoeuvre is in
  progress (unless for avoidance), and the wind direction used for those
  decisions only follows the filtered wind once it has shifted by more than
  ``wind_shift_threshold_rad`` (the steered angles follow the filtered wind all the time).
* A manoeuvre (tack / jibe) is reported until the heading is within
  ``maneuver_tolerance_rad`` of the command (or a timeout).
* In irons (speed below ``irons_speed_mps`` -- and below half the close-hauled polar speed,
  so light air does not count -- with the bow more than ``irons_margin_rad`` inside the
  no-go zone for ``irons_time_s``): bear away to a reach (``recovery_reach_rad`` off the
  wind) on the tack the bow already points to, until the boat has way on again.
* Avoidance: while active, steer for its evasive waypoint NP instead of the skipper's;
  the corridor is ignored and the manoeuvre interval does not delay a safety manoeuvre.
* Hold (station keeping at the last waypoint): inside the hold radius, reach back and forth
  across the wind through the mark, sailing higher when the mark is upwind and lower when
  it is downwind, turning when the mark is half a radius behind.
* Baseline (ArduPilot-style, for side-by-side measurement): fixed 45 deg no-go angle as the
  beat angle, 10 m corridor, no downwind VMG tacking (:meth:`NavigatorParams.baseline`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from avalon_common.core.angles import signed_diff, wrap_2pi

from .sailing import (
    PointOfSail,
    PolarLike,
    bearing_to,
    board_times,
    cached,
    heading_on_tack,
    point_of_sail,
    tack_of,
)
from .skipper import NavWaypoint


class NavMode(str, enum.Enum):
    """What the navigator is doing."""

    IDLE = "idle"
    DIRECT = "direct"
    BEAT = "beat"
    RUN = "run"
    HOLD = "hold"
    IRONS_RECOVERY = "irons_recovery"


class Maneuver(str, enum.Enum):
    """Manoeuvre in progress (``nav/heading_cmd``)."""

    NONE = "none"
    TACK = "tack"
    JIBE = "jibe"


@dataclass(frozen=True)
class NavigatorParams:
    """Navigator tuning; angles rad, distances m, times s, speeds m/s."""

    mode: str = "polar"  # "polar" or "baseline"
    xtrack_limit_m: float = 150.0  # minimum corridor half-width
    xtrack_leg_fraction: float = 0.0  # corridor half-width per m of leg length (0 = fixed)
    baseline_no_go_rad: float = math.radians(45.0)
    downwind_vmg: bool = True
    min_maneuver_interval_s: float = 20.0
    wind_shift_threshold_rad: float = math.radians(8.0)
    maneuver_tolerance_rad: float = math.radians(10.0)
    maneuver_timeout_s: float = 40.0
    irons_speed_mps: float = 0.3
    irons_time_s: float = 6.0
    irons_margin_rad: float = math.radians(5.0)
    recovery_reach_rad: float = math.radians(90.0)
    recovery_speed_mps: float = 0.8
    recovery_timeout_s: float = 40.0
    hold_reach_rad: float = math.radians(100.0)
    hold_gain_rad: float = math.radians(40.0)  # per hold radius of up/downwind offset
    hold_turn_fraction: float = 0.5
    header_tack_rad: float = math.inf  # tack when headed by more than this; inf = never
    header_min_board_s: float = 60.0  # a header tack only when the lifted board lasts this long
    wind_mean_tau_s: float = 300.0

    def __post_init__(self) -> None:
        if self.mode not in ("polar", "baseline"):
            raise ValueError(f"navigator mode must be 'polar' or 'baseline', got {self.mode!r}")
        if not self.xtrack_limit_m > 0.0:
            raise ValueError(f"navigator xtrack_limit_m must be > 0, got {self.xtrack_limit_m}")
        if not 0.0 <= self.xtrack_leg_fraction <= 1.0:
            raise ValueError(
                f"navigator xtrack_leg_fraction must lie in [0, 1], got {self.xtrack_leg_fraction}"
            )
        if not self.header_tack_rad > 0.0:
            raise ValueError(f"navigator header_tack_rad must be > 0, got {self.header_tack_rad}")
        if not self.header_min_board_s >= 0.0:
            raise ValueError(f"navigator header_min_board_s must be >= 0, got {self.header_min_board_s}")
        if not self.wind_mean_tau_s > 0.0:
            raise ValueError(f"navigator wind_mean_tau_s must be > 0, got {self.wind_mean_tau_s}")

    @classmethod
    def tuned(cls) -> NavigatorParams:
        """What the stack sails with: the corridor grows with the leg (15 % of its length,
        at least ``xtrack_limit_m``) and the boat tacks on headers of 8 deg or more. On the
        2 km upwind leg this gives 0.951-0.975 of the polar VMG over seeds 1-3 (0.955-0.976
        before header tacks needed a lifted board of ``header_min_board_s``), against
        0.943-0.975 for the fixed 150 m corridor (``avalon_tools.core.evaluation.upwind_leg``)."""
        return cls(xtrack_leg_fraction=0.15, header_tack_rad=math.radians(8.0))

    @classmethod
    def baseline(cls, no_go_rad: float = math.radians(45.0), xtrack_limit_m: float = 10.0) -> NavigatorParams:
        """ArduPilot-style baseline: fixed no-go/beat angle, narrow corridor, runs dead downwind."""
        return cls(
            mode="baseline",
            baseline_no_go_rad=no_go_rad,
            xtrack_limit_m=xtrack_limit_m,
            downwind_vmg=False,
            header_tack_rad=math.inf,
            xtrack_leg_fraction=0.0,
        )


@dataclass(frozen=True)
class NavInput:
    """One navigator update: time ``t`` s, position NED m, heading/COG rad, SOG m/s, filtered
    true wind (``twd`` rad FROM, ``tws`` m/s), the skipper's waypoint (None = idle), and the
    avoidance state with its evasive waypoint NP (NED m)."""

    t: float
    x: float
    y: float
    heading: float
    sog: float
    twd: float
    tws: float
    waypoint: NavWaypoint | None
    cog: float = math.nan
    avoid_active: bool = False
    avoid_x: float = math.nan
    avoid_y: float = math.nan


@dataclass(frozen=True)
class HeadingCommand:
    """``nav/heading_cmd``: desired compass heading (rad), point of sail, manoeuvre in
    progress, avoidance flag, mode, tack (+1 starboard / -1 port), the target steered for
    (NED m), the heading the route alone would ask for, in-irons flag, manoeuvre counts
    and the cross-track error to the leg (m, + = right of the leg)."""

    heading: float
    point_of_sail: PointOfSail
    maneuver: Maneuver
    avoidance_active: bool
    mode: NavMode
    tack: int
    target_x: float
    target_y: float
    route_heading: float
    in_irons: bool
    tacks: int
    jibes: int
    xtrack_m: float


def cross_track(x: float, y: float, sx: float, sy: float, wx: float, wy: float) -> tuple[float, float]:
    """(signed cross-track error m, + = right of the leg; leg bearing rad) of (x, y) to the
    leg from (sx, sy) to (wx, wy); (0, bearing to the mark) for a degenerate leg."""
    lx, ly = wx - sx, wy - sy
    norm = math.hypot(lx, ly)
    if norm < 1e-6:
        return 0.0, bearing_to(x, y, wx, wy)
    ux, uy = lx / norm, ly / norm
    return ux * (y - sy) - uy * (x - sx), wrap_2pi(math.atan2(uy, ux))


def route_heading(
    x: float,
    y: float,
    wp: NavWaypoint,
    twd: float,
    tws: float,
    tack: int,
    polar: PolarLike,
    params: NavigatorParams = NavigatorParams(),
) -> float:
    """Heading (rad) the route alone asks for from (x, y), without any navigator state: the
    bearing to ``wp`` when sailable, else the beat/run VMG angle on ``tack``. The avoidance
    uses it as its preferred heading (what the boat would steer without avoidance)."""
    up = params.baseline_no_go_rad if params.mode == "baseline" else polar.best_upwind(tws)[0]
    down = polar.best_downwind(tws)[0] if params.downwind_vmg else math.pi
    b = bearing_to(x, y, wp.x, wp.y)
    r = signed_diff(b, twd)
    if abs(r) < up:
        return heading_on_tack(twd, up, tack)
    if abs(r) > down:
        return heading_on_tack(twd, down, tack)
    return b


class Navigator:
    """Stateful heading planner. Call :meth:`update` at the control rate."""

    def __init__(self, polar: PolarLike, params: NavigatorParams = NavigatorParams()) -> None:
        self.polar = cached(polar)
        self.params = params
        self.tack: int | None = None
        self.twd_ref = math.nan
        self.twd_mean = math.nan  # slow mean of the filtered wind (shift reference), rad
        self._t_wind = math.nan
        self._shift = 0.0
        self._xtrack_limit = params.xtrack_limit_m  # corridor half-width of the current leg, m
        self.maneuver = Maneuver.NONE
        self.maneuver_start = -math.inf
        self.last_maneuver_t = -math.inf
        self.tacks = 0
        self.jibes = 0
        self.hold_dir = 0
        self.irons_since = math.nan
        self.recovering = False
        self.recovery_start = -math.inf
        self.recovery_tack = 1
        self.last_cmd = math.nan
        self.maneuver_log: list = []  # (t, "tack"/"jibe", reason) of the last 100 manoeuvres
        self._reason = ""
        self._wp_key: tuple[float, float, int] | None = None

    # ---- angles -------------------------------------------------------------------------
    def angles(self, tws: float) -> tuple[float, float]:
        """(beat angle, run angle) rad from the true wind: polar-optimal VMG angles, or the
        baseline's fixed no-go angle and pi (dead downwind)."""
        if self.params.mode == "baseline":
            up = self.params.baseline_no_go_rad
        else:
            up = self.polar.best_upwind(tws)[0]
        down = self.polar.best_downwind(tws)[0] if self.params.downwind_vmg else math.pi
        return up, down

    # ---- internals ----------------------------------------------------------------------
    def _can_maneuver(self, t: float, urgent: bool) -> bool:
        """A new tack/jibe now: always when ``urgent`` (avoidance), else once the last one has
        ended and ``min_maneuver_interval_s`` has passed since it began."""
        if urgent:
            return True
        idle = self.maneuver == Maneuver.NONE
        return idle and t - self.last_maneuver_t >= self.params.min_maneuver_interval_s

    def _start_maneuver(self, t: float, heading_now: float, cmd: float, twd: float) -> None:
        rel0 = abs(signed_diff(heading_now, twd))
        rel1 = abs(signed_diff(cmd, twd))
        kind = Maneuver.TACK if rel0 + rel1 <= math.pi else Maneuver.JIBE
        self.maneuver = kind
        self.maneuver_start = t
        self.last_maneuver_t = t
        if kind == Maneuver.TACK:
            self.tacks += 1
        else:
            self.jibes += 1
        self.maneuver_log.append((t, kind.value, self._reason))
        del self.maneuver_log[:-100]

    def _update_wind_mean(self, t: float, twd: float) -> float:
        """Exponential mean of the wind direction on the unit circle; returns the shift
        (rad, + = veered / clockwise) of ``twd`` from it."""
        if not math.isfinite(self.twd_mean) or not t > self._t_wind:
            if not math.isfinite(self.twd_mean):
                self.twd_mean = twd
            self._t_wind = t if math.isfinite(t) else self._t_wind
            return signed_diff(twd, self.twd_mean)
        k = min(1.0, (t - self._t_wind) / self.params.wind_mean_tau_s)
        self._t_wind = t
        self.twd_mean = wrap_2pi(self.twd_mean + k * signed_diff(twd, self.twd_mean))
        return signed_diff(twd, self.twd_mean)

    def _update_wind_ref(self, twd: float) -> float:
        if (
            not math.isfinite(self.twd_ref)
            or abs(signed_diff(twd, self.twd_ref)) > self.params.wind_shift_threshold_rad
        ):
            self.twd_ref = twd
        return self.twd_ref

    # ---- main ---------------------------------------------------------------------------
    def update(self, inp: NavInput) -> HeadingCommand:
        """Plan the heading for one step; see the module docstring for the rules.

        Steps: idle without waypoint, wind or position; wind references; the target (the
        avoidance's NP or the waypoint) and the leg geometry; in-irons detection and
        recovery; then the course to the target, with tack/jibe decisions.
        """
        p = self.params
        twd, tws = inp.twd, inp.tws
        wp = inp.waypoint
        if wp is None or not (math.isfinite(twd) and math.isfinite(tws) and math.isfinite(inp.x)):
            return self._idle(inp)
        if self.tack is None:
            self.tack = tack_of(inp.heading, twd) if math.isfinite(inp.heading) else 1
        key = (wp.x, wp.y, wp.index)
        if key != self._wp_key:
            self._wp_key = key
            self.hold_dir = 0
        twd_ref = self._update_wind_ref(twd)
        self._shift = self._update_wind_mean(inp.t, twd)
        up, down = self.angles(tws)
        heading_now = (
            inp.heading
            if math.isfinite(inp.heading)
            else (self.last_cmd if math.isfinite(self.last_cmd) else 0.0)
        )
        avoiding = bool(inp.avoid_active and math.isfinite(inp.avoid_x) and math.isfinite(inp.avoid_y))
        tx, ty = (inp.avoid_x, inp.avoid_y) if avoiding else (wp.x, wp.y)
        xte, leg_brg = cross_track(inp.x, inp.y, wp.leg_start_x, wp.leg_start_y, wp.x, wp.y)
        self._xtrack_limit = max(
            p.xtrack_limit_m, p.xtrack_leg_fraction * math.hypot(wp.x - wp.leg_start_x, wp.y - wp.leg_start_y)
        )
        recovery = self._in_irons(inp, heading_now, up, tx, ty)
        if recovery is not None:
            cmd = recovery
            self.maneuver = Maneuver.NONE
            self.last_cmd = cmd
            return HeadingCommand(
                cmd,
                point_of_sail(cmd, twd, self.polar.no_go_angle(tws), up),
                Maneuver.NONE,
                avoiding,
                NavMode.IRONS_RECOVERY,
                self.recovery_tack,
                tx,
                ty,
                cmd,
                True,
                self.tacks,
                self.jibes,
                xte,
            )
        mode, cmd = self._steer(inp, wp, heading_now, avoiding, tx, ty, twd_ref, up, down, xte, leg_brg)
        self.last_cmd = cmd
        route_heading = cmd if not avoiding else self._route_heading(inp, wp, twd, up, down)
        return HeadingCommand(
            cmd,
            point_of_sail(cmd, twd, self.polar.no_go_angle(tws), up),
            self.maneuver,
            avoiding,
            mode,
            int(self.tack),
            tx,
            ty,
            route_heading,
            False,
            self.tacks,
            self.jibes,
            xte,
        )

    def _idle(self, inp: NavInput) -> HeadingCommand:
        """No waypoint, wind or position: keep the present heading, no manoeuvre."""
        twd, tws = inp.twd, inp.tws
        hdg = inp.heading if math.isfinite(inp.heading) else 0.0
        self.maneuver = Maneuver.NONE
        return HeadingCommand(
            wrap_2pi(hdg),
            PointOfSail.BEAM_REACH
            if not math.isfinite(twd)
            else point_of_sail(hdg, twd, self.polar.no_go_angle(tws), self.angles(tws)[0]),
            Maneuver.NONE,
            inp.avoid_active,
            NavMode.IDLE,
            self.tack or 1,
            math.nan,
            math.nan,
            hdg,
            False,
            self.tacks,
            self.jibes,
            math.nan,
        )

    def _in_irons(self, inp: NavInput, heading_now: float, up: float, tx: float, ty: float) -> float | None:
        """In-irons detection and recovery: the heading (rad) that falls off on the recovery
        tack while recovering, else None (also once the recovery has ended)."""
        p = self.params
        t, twd, tws = inp.t, inp.twd, inp.tws
        no_go = self.polar.no_go_angle(tws)
        rel_bow = signed_diff(twd, heading_now)  # wind relative to the bow, + = from starboard
        # Slow compared with what the boat makes close-hauled in this wind (light air is not
        # "in irons"), and the bow inside the no-go zone.
        slow = min(p.irons_speed_mps, 0.5 * self.polar.speed(up, tws))
        irons_angle = min(no_go, up) - p.irons_margin_rad
        stalled = math.isfinite(inp.sog) and inp.sog < slow and abs(rel_bow) < irons_angle
        if stalled and not self.recovering:
            if math.isnan(self.irons_since):
                self.irons_since = t
            if t - self.irons_since >= p.irons_time_s:
                self.recovering = True
                self.recovery_start = t
                if abs(rel_bow) > math.radians(2.0):
                    self.recovery_tack = 1 if rel_bow > 0 else -1  # fall off the way the bow points
                else:
                    r = signed_diff(bearing_to(inp.x, inp.y, tx, ty), twd)
                    self.recovery_tack = -1 if r > 0 else 1  # towards the target's side
        elif not stalled:
            self.irons_since = math.nan
        if not self.recovering:
            return None
        done = inp.sog >= min(
            p.recovery_speed_mps, 0.6 * self.polar.speed(p.recovery_reach_rad, tws)
        ) and abs(rel_bow) >= min(no_go, up)
        if done or t - self.recovery_start > p.recovery_timeout_s:
            self.recovering = False
            self.irons_since = math.nan
            self.tack = self.recovery_tack
            self.last_maneuver_t = t
            return None
        return heading_on_tack(twd, p.recovery_reach_rad, self.recovery_tack)

    def _steer(
        self,
        inp: NavInput,
        wp: NavWaypoint,
        heading_now: float,
        avoiding: bool,
        tx: float,
        ty: float,
        twd_ref: float,
        up: float,
        down: float,
        xte: float,
        leg_brg: float,
    ) -> tuple[NavMode, float]:
        """(mode, heading command rad) towards the target: hold at a hold mark, else the
        course (laylines/corridor); a tack or jibe when allowed, else stay on this tack; the
        manoeuvre ends once the heading is close to the command."""
        p = self.params
        t, twd = inp.t, inp.twd
        dist = math.hypot(tx - inp.x, ty - inp.y)
        self._reason = "avoidance" if avoiding else "layline"
        if wp.hold and not avoiding and dist <= wp.radius_m:
            mode, want_tack, cmd = self._hold(inp, wp, twd, up)
            self._reason = "hold"
        else:
            mode, want_tack, cmd = self._course(
                inp, tx, ty, twd, twd_ref, up, down, xte, leg_brg, corridor=not avoiding and not wp.hold
            )
        if want_tack != self.tack:
            if self._can_maneuver(t, urgent=avoiding):
                self.tack = want_tack
                self._start_maneuver(t, heading_now, cmd, twd)
            else:
                cmd = self._stay_on_tack(inp, tx, ty, twd, up, down)
                mode = NavMode.BEAT if abs(signed_diff(cmd, twd)) < math.pi / 2 else NavMode.RUN
        if self.maneuver != Maneuver.NONE:
            if (
                abs(signed_diff(heading_now, cmd)) < p.maneuver_tolerance_rad
                or t - self.maneuver_start > p.maneuver_timeout_s
            ):
                self.maneuver = Maneuver.NONE
        return mode, cmd

    # ---- pieces -------------------------------------------------------------------------
    def _course(
        self,
        inp: NavInput,
        tx: float,
        ty: float,
        twd: float,
        twd_ref: float,
        up: float,
        down: float,
        xte: float,
        leg_brg: float,
        corridor: bool,
    ) -> tuple[NavMode, int, float]:
        """(mode, wanted tack, heading) towards (tx, ty)."""
        assert self.tack is not None
        b = bearing_to(inp.x, inp.y, tx, ty)
        r_ref = signed_diff(b, twd_ref)  # target direction relative to the wind (decisions)
        r = signed_diff(b, twd)
        if up <= abs(r_ref) <= down:
            want = 1 if r_ref < 0 else -1  # the target lies on this tack's side
            # Steer the bearing unless the actual wind put it inside the VMG angles.
            if abs(r) < up:
                return NavMode.BEAT, want, heading_on_tack(twd, up, want)
            if abs(r) > down:
                return NavMode.RUN, want, heading_on_tack(twd, down, want)
            return NavMode.DIRECT, want, b
        p = self.params
        upwind = abs(r_ref) < up
        angle = up if upwind else down
        mode = NavMode.BEAT if upwind else NavMode.RUN
        want = self.tack
        if corridor and upwind and self.tack * self._shift < -self.params.header_tack_rad:
            # Headed: heading = twd - tack * angle, so a shift against the tack sign turns
            # the bow away from the mean wind on this tack and towards it on the other.
            h = heading_on_tack(twd, angle, -want)
            outward = math.sin(h - leg_brg)
            inward = abs(xte) <= self._xtrack_limit or (xte > 0) != (outward > 0)
            if (
                inward
                and self._lifted_board_s(inp, tx, ty, twd, angle, -want, xte, leg_brg) >= p.header_min_board_s
            ):
                want = -want
                self._reason = "header"
        if corridor and abs(xte) > self._xtrack_limit:
            h = heading_on_tack(twd, angle, want)
            outward = math.sin(h - leg_brg)  # > 0: moving to the right of the leg
            if (xte > 0 and outward > 0) or (xte < 0 and outward < 0):
                want = -want
                self._reason = "corridor"
        return mode, want, heading_on_tack(twd, angle, want)

    def _lifted_board_s(
        self,
        inp: NavInput,
        tx: float,
        ty: float,
        twd: float,
        angle: float,
        tack: int,
        xte: float,
        leg_brg: float,
    ) -> float:
        """Seconds on ``tack`` at ``angle`` off the wind ``twd`` (polar speed) before that
        board ends: the target at (tx, ty) on the other tack's layline, or the corridor's
        edge when the board heads out (cross-track ``xte`` m to the leg of bearing
        ``leg_brg``); 0 when it ends at once."""
        v = self.polar.speed(angle, inp.tws)
        t_starboard, t_port = board_times(tx - inp.x, ty - inp.y, twd, angle, v)
        board = t_starboard if tack == 1 else t_port
        board = max(board, 0.0) if math.isfinite(board) else 0.0
        outward = math.sin(heading_on_tack(twd, angle, tack) - leg_brg)  # > 0: towards the right
        if abs(outward) > 1e-6 and v > 1e-6:
            room = self._xtrack_limit - xte if outward > 0 else self._xtrack_limit + xte
            board = min(board, max(room, 0.0) / (v * abs(outward)))
        return board

    def _stay_on_tack(self, inp: NavInput, tx: float, ty: float, twd: float, up: float, down: float) -> float:
        """Heading on the current tack while a manoeuvre must wait (overstanding briefly)."""
        assert self.tack is not None
        b = bearing_to(inp.x, inp.y, tx, ty)
        r = signed_diff(b, twd)
        if abs(r) < math.pi / 2:
            return heading_on_tack(twd, up, self.tack)
        return heading_on_tack(
            twd, down if self.params.downwind_vmg else max(down, math.radians(150.0)), self.tack
        )

    def _route_heading(self, inp: NavInput, wp: NavWaypoint, twd: float, up: float, down: float) -> float:
        """Heading towards the skipper's waypoint without changing state (for avoidance)."""
        assert self.tack is not None
        return route_heading(inp.x, inp.y, wp, twd, inp.tws, self.tack, self.polar, self.params)

    def _hold(self, inp: NavInput, wp: NavWaypoint, twd: float, up: float) -> tuple[NavMode, int, float]:
        """Station keeping inside the hold radius: reach across the wind through the mark."""
        p = self.params
        ox, oy = wp.x - inp.x, wp.y - inp.y
        along = ox * math.cos(twd) + oy * math.sin(twd)  # > 0: the mark is upwind of us
        cdir = twd + math.pi / 2  # crosswind axis
        cross = ox * math.cos(cdir) + oy * math.sin(cdir)
        if self.hold_dir == 0:
            self.hold_dir = 1 if cross >= 0 else -1
        elif cross * self.hold_dir < -p.hold_turn_fraction * wp.radius_m:
            self.hold_dir = -self.hold_dir  # the mark is well behind: turn back
        theta = p.hold_reach_rad - p.hold_gain_rad * along / wp.radius_m
        theta = min(max(theta, up + math.radians(5.0)), math.radians(150.0))
        cmd = wrap_2pi(twd + self.hold_dir * theta)
        return NavMode.HOLD, tack_of(cmd, twd), cmd


__all__ = [
    "route_heading",
    "Navigator",
    "NavigatorParams",
    "NavInput",
    "HeadingCommand",
    "NavMode",
    "Maneuver",
    "cross_track",
]
