"""Dynamic obstacle avoidance with velocity obstacles (thesis ch. 5.3-5.4), vectorised.

Geometry (local NED, metres, m/s). For own boat A at ``p_A`` and contact B at ``p_B`` with
velocity ``v_B``, the enlarged radius is ``R = own radius + safety margin + contact radius``
(thesis: "to gain more safety the radius of B can be increased").

* Collision cone (eq. 30-31): relative velocities ``w = v_A - v_B`` whose ray from A hits
  the disc of radius R around B: ``d . w > 0`` and ``|d x w| < R |w|`` with ``d = p_B - p_A``.
  Its half angle is ``asin(R / |d|)`` around the line of sight.
* Velocity obstacle (eq. 32): ``VO = CC (+) v_B``, i.e. ``v_A`` is in VO iff ``v_A - v_B`` is
  in CC. Union over contacts (eq. 34): blocked if blocked by any.
* Time horizon (eq. 35): ``VO_h = {v_A in VO : |v_A - v_B| <= d_m / T_h}`` with ``d_m = |d| - R``
  the shortest distance to the enlarged disc; those collide only after ``T_h`` and are
  removed. ``T_h`` comes from the dynamics (:func:`derive_horizon`) unless given.
* Already inside the disc: every closing relative velocity (``d . w > 0``) is blocked.

Choice of the evasive velocity (5.4), improved where the thesis simplified:

* candidates are headings on a grid, each at the POLAR speed for its true wind angle;
  headings inside the no-go zone are not candidates ("speed remains" is not assumed);
* a candidate must be outside the union VO (with a selection margin on R for the lag of
  the boat's dynamics); among free candidates the cost is the deviation from the preferred
  heading plus penalties for: turning to port when a COLREG give-way/stand-on situation
  applies, passing through the front semicircle of a moving contact (prefer astern, fig. 36),
  needing a tack or jibe, and changing an evasive heading already chosen (hysteresis);
* when every sailable heading is blocked, the heading with the largest minimum distance
  within the horizon is chosen and flagged (``all_blocked``);
* the evasive waypoint NP (fig. 38): the collision point is where the most urgent contact
  would meet the boat on its preferred course, ``t_s`` the time it needs to get there, and
  NP the point the boat reaches on the evasive velocity after ``t_s``.

COLREG policy (documented choice; sailing vessels have their own rules, 12 and 18, which a
small unmanned boat should not rely on): we always act when a contact blocks the preferred
velocity within the horizon (CPA below the safety radius within T_h), whoever is give-way
by the rules. The manoeuvre prefers a starboard turn in head-on and crossing situations
(Rules 14/15; Rule 17c for stand-on: no port turn for a vessel on our port side) and keeps
clear on either side when overtaking (Rule 13). No new decision is taken while the boat is
tacking or jibing (input flag): the previous decision is held (5.4).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike

from avalon_common.core.angles import TWO_PI, signed_diff, signed_diff_array, wrap_2pi

from .sailing import PolarLike, cached
from .tracker import ContactArrays


class Situation(str, enum.Enum):
    """COLREG encounter situation of a contact, seen from our boat."""

    HEAD_ON = "head-on"
    CROSSING_GIVE_WAY = "crossing-give-way"  # contact on our starboard side
    CROSSING_STAND_ON = "crossing-stand-on"  # contact on our port side
    OVERTAKING = "overtaking"  # we overtake the contact
    BEING_OVERTAKEN = "being-overtaken"
    NONE = "none"  # not closing, stationary, or no risk


@dataclass(frozen=True)
class AvoidanceParams:
    """Avoidance tuning. Distances m, speeds m/s, angles rad, times s.

    ``horizon_s`` NaN = derive T_h from the dynamics (:func:`derive_horizon`). Penalties are
    in radians of equivalent heading deviation.
    """

    own_radius_m: float = 3.0
    safety_margin_m: float = 30.0
    selection_margin: float = 1.25  # evasive velocity should clear R * this (dynamics lag)
    clear_margin: float = 1.4  # preferred velocity must clear R * this to end avoidance
    horizon_s: float = math.nan
    turn_rate_rad_s: float = 0.15
    speed_time_constant_s: float = 8.0
    horizon_factor: float = 1.5
    lateral_speed_fraction: float = 0.5
    horizon_min_s: float = 45.0
    horizon_max_s: float = 600.0
    heading_step_rad: float = math.radians(3.0)
    no_go_margin_rad: float = 0.0  # candidates need twa >= polar.no_go_angle + this
    min_speed_mps: float = 0.2
    stationary_speed_mps: float = 0.3
    head_on_sector_rad: float = math.radians(22.5)
    abaft_beam_rad: float = math.radians(112.5)
    w_port_turn: float = math.radians(90.0)
    w_ahead: float = math.radians(60.0)
    w_maneuver: float = math.radians(60.0)
    w_change: float = 1.0
    tight_fraction: float = 1.0  # tight spot: accept headings with >= this share of the best clearance
    w_slow: float = math.radians(20.0)
    max_hold_s: float = 20.0
    np_min_time_s: float = 20.0
    np_max_time_s: float = 300.0


class ContactAssessment(NamedTuple):
    """Per-contact result: NED position (m) and velocity (m/s) at decision time, CPA (m)
    and TCPA (s, negative = diverging) on the present own velocity, threat level 0-3
    (3 imminent on the present course, 2 collision course beyond the horizon or on the
    preferred course, 1 close pass under 2 R, 0 none), situation, and the enlarged radius R."""

    mmsi: int
    x: float
    y: float
    vx: float
    vy: float
    cpa_m: float
    tcpa_s: float
    threat: int
    situation: Situation
    radius_m: float


@dataclass(frozen=True)
class AvoidanceDecision:
    """``avoidance/status``: whether avoidance is active, the evasive heading (compass rad;
    the preferred heading when inactive), the evasive waypoint NP (NED m, NaN when
    inactive), a one-line reason, the all-blocked flag, whether the decision was held during
    a manoeuvre, the horizon T_h (s), the per-contact assessments, and the smallest CPA (m)
    over all contacts if the boat steers ``heading`` at its polar speed (NaN: no contacts)."""

    active: bool
    heading: float
    np_x: float
    np_y: float
    reason: str
    all_blocked: bool = False
    held: bool = False
    horizon_s: float = math.nan
    threat_mmsi: int = 0
    contacts: tuple[ContactAssessment, ...] = ()
    min_cpa_m: float = math.nan


# ---------------------------------------------------------------------------------------
# Geometry (pure functions, vectorised; public for tests and reuse)
# ---------------------------------------------------------------------------------------
@overload
def derive_horizon(
    params: AvoidanceParams, boat_speed_mps: float, contact_radius_m: float = 0.0
) -> float: ...


@overload
def derive_horizon(
    params: AvoidanceParams, boat_speed_mps: float, contact_radius_m: np.ndarray
) -> np.ndarray: ...


def derive_horizon(
    params: AvoidanceParams, boat_speed_mps: float, contact_radius_m: float | np.ndarray = 0.0
) -> float | np.ndarray:
    """Time horizon T_h (s) from the dynamics, per contact: time to turn half a circle at
    the maximum turn rate, plus the speed time constant, plus the time to move one enlarged
    radius (own + margin + contact) sideways at ``lateral_speed_fraction`` of the boat speed,
    times ``horizon_factor``; clipped to [horizon_min_s, horizon_max_s].

    This sizes T_h for the hard case the thesis names (slow boat and obstacle moving in
    almost the same direction, e.g. being overtaken): a big, slowly closing ship must be
    seen early enough to get out of its way. A fixed ``params.horizon_s`` overrides it.
    Returns a float for a scalar radius, else an array shaped like ``contact_radius_m``.
    """
    v = max(boat_speed_mps, 0.5) if math.isfinite(boat_speed_mps) else 0.5
    base = math.pi / params.turn_rate_rad_s + params.speed_time_constant_s
    lateral = params.lateral_speed_fraction * v
    if isinstance(contact_radius_m, (int, float)):
        if math.isfinite(params.horizon_s):
            return float(params.horizon_s)
        t = params.horizon_factor * (
            base + (params.own_radius_m + params.safety_margin_m + contact_radius_m) / lateral
        )
        return min(max(t, params.horizon_min_s), params.horizon_max_s)
    r = np.asarray(contact_radius_m, dtype=float)
    if math.isfinite(params.horizon_s):
        return np.full(r.shape, float(params.horizon_s))
    ts = params.horizon_factor * (base + (params.own_radius_m + params.safety_margin_m + r) / lateral)
    return np.minimum(np.maximum(ts, params.horizon_min_s), params.horizon_max_s)


def cone_half_angle(distance_m: float, radius_m: float) -> float:
    """Half opening angle (rad) of the collision cone of a disc of ``radius_m`` at
    ``distance_m``; pi/2 when inside (every closing direction collides)."""
    if distance_m <= radius_m:
        return math.pi / 2
    return math.asin(radius_m / distance_m)


def cpa_tcpa(rel_pos: np.ndarray, rel_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CPA distance (m) and TCPA (s) of contacts at ``rel_pos = p_B - p_A`` (..., 2) m with
    relative velocity ``rel_vel = v_A - v_B`` (..., 2) m/s (broadcast). TCPA < 0 means the
    closest point is past: the CPA is then the present distance. Zero relative velocity
    gives TCPA 0 and the present distance."""
    d = np.asarray(rel_pos, dtype=float)
    w = np.asarray(rel_vel, dtype=float)
    dw = d[..., 0] * w[..., 0] + d[..., 1] * w[..., 1]
    ww = w[..., 0] ** 2 + w[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        tcpa = np.where(ww > 1e-12, dw / np.where(ww > 1e-12, ww, 1.0), 0.0)
    t = np.maximum(tcpa, 0.0)
    px = d[..., 0] - w[..., 0] * t
    py = d[..., 1] - w[..., 1] * t
    return np.hypot(px, py), tcpa


def collision_cone_mask(rel_pos: np.ndarray, rel_vel: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """True where the relative velocity ``v_A - v_B`` (..., n, 2) lies in CC (eq. 30) of the
    disc ``radius`` (n,) m at ``rel_pos = p_B - p_A`` (n, 2) m. Boundary (grazing) = False.
    Inside the disc every closing relative velocity counts as colliding."""
    d = np.asarray(rel_pos, dtype=float)
    w = np.asarray(rel_vel, dtype=float)
    r2 = np.asarray(radius, dtype=float) ** 2
    dw = w[..., 0] * d[:, 0] + w[..., 1] * d[:, 1]
    ww = w[..., 0] ** 2 + w[..., 1] ** 2
    cross = d[:, 0] * w[..., 1] - d[:, 1] * w[..., 0]
    dd = d[:, 0] ** 2 + d[:, 1] ** 2
    in_cc = (dw > 0.0) & (cross * cross < r2 * ww)
    return np.where(dd <= r2, dw > 0.0, in_cc)


def velocity_obstacle_mask(
    own_vel: np.ndarray,
    rel_pos: np.ndarray,
    contact_vel: np.ndarray,
    radius: np.ndarray,
    horizon_s: float | np.ndarray = math.inf,
) -> np.ndarray:
    """Per candidate own velocity (m, 2) and contact (n): True if ``v_A`` is in
    ``VO \\ VO_h`` (eq. 32 and 35) -- a collision within ``horizon_s``. Shape (m, n).

    ``rel_pos = p_B - p_A`` (n, 2) m, ``contact_vel`` (n, 2) m/s, ``radius`` (n,) m,
    ``horizon_s`` a float or one T_h per contact (n,)."""
    va = np.asarray(own_vel, dtype=float).reshape(-1, 2)
    d = np.asarray(rel_pos, dtype=float).reshape(-1, 2)
    vb = np.asarray(contact_vel, dtype=float).reshape(-1, 2)
    r = np.asarray(radius, dtype=float).reshape(-1)
    w = va[:, None, :] - vb[None, :, :]  # VO = CC (+) v_B  <=>  v_A - v_B in CC
    in_vo = collision_cone_mask(d, w, r)
    th = np.broadcast_to(np.asarray(horizon_s, dtype=float), r.shape)
    dm = np.hypot(d[:, 0], d[:, 1]) - r  # shortest distance to the enlarged disc
    ww = w[..., 0] ** 2 + w[..., 1] ** 2
    finite = np.isfinite(th)
    th2 = np.where(finite, th, 0.0) ** 2
    in_vo_h = finite & (dm > 0.0) & (ww * th2 <= dm * dm)  # |w| <= d_m / T_h
    return in_vo & ~in_vo_h


_SITUATION_BY_CODE = (
    Situation.NONE,
    Situation.HEAD_ON,
    Situation.CROSSING_GIVE_WAY,
    Situation.CROSSING_STAND_ON,
    Situation.OVERTAKING,
    Situation.BEING_OVERTAKEN,
)


def classify_situations(
    rel_pos: np.ndarray,
    contact_vel: np.ndarray,
    own_course: float,
    params: AvoidanceParams = AvoidanceParams(),
) -> list:
    """COLREG situation of each contact (geometry only, not whether it is closing).

    ``rel_pos = p_B - p_A`` (n, 2) m, ``contact_vel`` (n, 2) m/s, ``own_course`` compass rad.
    Head-on: reciprocal courses within ``head_on_sector_rad`` and the contact within that
    sector of our bow (Rule 14). Overtaking: we are more than 22.5 deg abaft its beam and it
    is ahead of our beam (Rule 13); being overtaken: the reverse. Otherwise crossing (Rule
    15): give-way if the contact is on our starboard side. Stationary contacts: NONE.
    """
    d = np.asarray(rel_pos, dtype=float).reshape(-1, 2)
    vb = np.asarray(contact_vel, dtype=float).reshape(-1, 2)
    sec, aft = params.head_on_sector_rad, params.abaft_beam_rad
    beta: float | np.ndarray  # bearings off the bows: floats per contact, or arrays
    beta_b: float | np.ndarray
    if d.shape[0] <= 8:  # plain floats are faster than numpy for a handful of contacts
        out = []
        for (dx, dy), (vx, vy) in zip(d.tolist(), vb.tolist(), strict=False):
            if math.hypot(vx, vy) < params.stationary_speed_mps:
                out.append(Situation.NONE)
                continue
            brg = math.atan2(dy, dx)
            crs = math.atan2(vy, vx)
            beta = signed_diff(brg, own_course)
            beta_b = signed_diff(brg + math.pi, crs)
            if abs(signed_diff(crs, own_course + math.pi)) < sec and abs(beta) < sec:
                out.append(Situation.HEAD_ON)
            elif abs(beta_b) > aft and abs(beta) < math.pi / 2:
                out.append(Situation.OVERTAKING)
            elif abs(beta) > aft and abs(beta_b) < math.pi / 2:
                out.append(Situation.BEING_OVERTAKEN)
            else:
                out.append(Situation.CROSSING_GIVE_WAY if beta > 0.0 else Situation.CROSSING_STAND_ON)
        return out
    brg_ab = np.arctan2(d[:, 1], d[:, 0])  # bearing from us to the contact
    course_b = np.arctan2(vb[:, 1], vb[:, 0])
    beta = signed_diff_array(brg_ab, own_course)  # contact's bearing from our bow
    beta_b = signed_diff_array(brg_ab + math.pi, course_b)  # our bearing from its bow
    recip = np.abs(signed_diff_array(course_b, own_course + math.pi))
    code = np.where(beta > 0.0, 2, 3)
    code = np.where((np.abs(beta) > aft) & (np.abs(beta_b) < math.pi / 2), 5, code)
    code = np.where((np.abs(beta_b) > aft) & (np.abs(beta) < math.pi / 2), 4, code)
    code = np.where((recip < sec) & (np.abs(beta) < sec), 1, code)
    code = np.where(np.hypot(vb[:, 0], vb[:, 1]) < params.stationary_speed_mps, 0, code)
    return [_SITUATION_BY_CODE[int(c)] for c in np.atleast_1d(code)]


_COLREG_STARBOARD = (Situation.HEAD_ON, Situation.CROSSING_GIVE_WAY, Situation.CROSSING_STAND_ON)


# ---------------------------------------------------------------------------------------
# Decision
# ---------------------------------------------------------------------------------------
class _Geometry:
    """Contacts relative to the boat, split into components for fast broadcasting."""

    __slots__ = ("dx", "dy", "vbx", "vby", "R", "dist", "vb_speed", "horizon")
    dx: np.ndarray
    dy: np.ndarray
    vbx: np.ndarray
    vby: np.ndarray
    R: np.ndarray
    dist: np.ndarray
    vb_speed: np.ndarray
    horizon: np.ndarray

    def __init__(
        self,
        contacts: ContactArrays | None,
        ox: float,
        oy: float,
        base_radius: float,
        horizon: np.ndarray,
    ) -> None:
        if contacts is None:
            return
        self.dx = contacts.pos[:, 0] - ox
        self.dy = contacts.pos[:, 1] - oy
        self.vbx = contacts.vel[:, 0]
        self.vby = contacts.vel[:, 1]
        self.R = base_radius + contacts.radius
        self.dist = np.hypot(self.dx, self.dy)
        self.vb_speed = np.hypot(self.vbx, self.vby)
        self.horizon = horizon

    def subset(self, idx: np.ndarray) -> _Geometry:
        g = _Geometry(None, 0.0, 0.0, 0.0, self.horizon)
        for name in ("dx", "dy", "vbx", "vby", "R", "dist", "vb_speed", "horizon"):
            setattr(g, name, getattr(self, name)[idx])
        return g

    @overload
    def blocked(
        self, vx: np.ndarray, vy: np.ndarray, radius_scale: float | np.ndarray, with_cone: Literal[True]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...

    @overload
    def blocked(
        self,
        vx: np.ndarray,
        vy: np.ndarray,
        radius_scale: float | np.ndarray,
        with_cone: Literal[False] = False,
    ) -> tuple[np.ndarray, None, np.ndarray, np.ndarray]: ...

    def blocked(
        self, vx: np.ndarray, vy: np.ndarray, radius_scale: float | np.ndarray, with_cone: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """(blocked (k, n), in_cc (k, n) or None, d.w (k, n), |w|^2 (k, n)) for own
        velocities (vx, vy) (k,): the same tests as :func:`velocity_obstacle_mask`.
        ``radius_scale`` scales R, a float or one factor per velocity (k,)."""
        wx = vx[:, None] - self.vbx
        wy = vy[:, None] - self.vby
        dw = wx * self.dx + wy * self.dy
        ww = wx * wx + wy * wy
        cross = self.dx * wy - self.dy * wx
        R = self.R * (radius_scale if np.ndim(radius_scale) == 0 else np.asarray(radius_scale)[:, None])
        r2 = R * R
        inside = self.dist <= R
        in_cc = np.where(inside, dw > 0.0, (dw > 0.0) & (cross * cross < r2 * ww))
        dm = self.dist - R
        in_vo_h = (dm > 0.0) & (ww * (self.horizon * self.horizon) <= dm * dm)  # eq. 35
        blk = in_cc & ~in_vo_h
        return blk, (in_cc if with_cone else None), dw, ww


@dataclass(frozen=True, slots=True)
class _Context:
    """The boat's side of one decision: position (NED m), velocity over ground (m/s) and its
    speed, present and preferred heading (rad), true wind, the polar speed and velocity on
    the preferred heading, the point-contact horizon (s), and whether the previous evasive
    heading (at ``commit_speed`` m/s on ``commit_heading`` rad) is a commitment to test."""

    ox: float
    oy: float
    v0x: float
    v0y: float
    speed0: float
    heading: float
    preferred_heading: float
    twd: float
    tws: float
    pref_speed: float
    horizon: float
    vpx: float
    vpy: float
    was_active: bool
    commit: bool
    commit_speed: float
    commit_heading: float


@dataclass(frozen=True, slots=True)
class _Assessment:
    """The contacts' side: geometry, the largest horizon (s), per-contact assessments,
    which contacts block the preferred velocity (with the clear margin) and the committed
    one, TCPA (s) per row and contact, and the rows' velocities (m/s)."""

    g: _Geometry
    horizon: float
    assessments: tuple[ContactAssessment, ...]
    pref_blocked: np.ndarray
    committed_blocked: np.ndarray
    tcpa: np.ndarray
    rows_x: np.ndarray
    rows_y: np.ndarray


@dataclass
class Avoidance:
    """Stateful avoidance decision maker (keeps the previous decision for hysteresis and for
    holding it during manoeuvres). ``polar`` gives candidate speeds and the no-go angle."""

    polar: PolarLike
    params: AvoidanceParams = field(default_factory=AvoidanceParams)
    last: AvoidanceDecision | None = None
    _hold_since: float = field(default=math.nan, repr=False)

    def __post_init__(self) -> None:
        self.polar = cached(self.polar)

    _speed_cache: dict[float, np.ndarray] = field(default_factory=dict, repr=False)
    _cand_cache: dict[tuple[float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = field(
        default_factory=dict, repr=False
    )
    _twa_grid: np.ndarray = field(default_factory=lambda: np.radians(np.arange(0.0, 180.5, 1.0)), repr=False)

    def _speed_table(self, tws: float) -> np.ndarray:
        key = round(float(tws), 2)
        tab = self._speed_cache.get(key)
        if tab is None:
            if len(self._speed_cache) > 256:
                self._speed_cache.clear()
            tab = np.array([self.polar.speed(float(a), key) for a in self._twa_grid])
            self._speed_cache[key] = tab
        return tab

    def candidate_velocities(self, twd: float, tws: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sailable candidate headings (k,) rad, their polar speeds (k,) m/s and velocities
        (k, 2) NED m/s, for the true wind from ``twd`` rad at ``tws`` m/s."""
        key = (round(float(twd), 3), round(float(tws), 2))
        hit = self._cand_cache.get(key)
        if hit is not None:
            return hit
        if len(self._cand_cache) > 64:
            self._cand_cache.clear()
        p = self.params
        m = max(int(round(TWO_PI / p.heading_step_rad)), 8)
        headings = np.arange(m) * (TWO_PI / m)
        twa = np.abs(signed_diff_array(twd, headings))
        speeds = np.interp(twa, self._twa_grid, self._speed_table(tws))
        ok = (twa >= self.polar.no_go_angle(tws) + p.no_go_margin_rad) & (speeds >= p.min_speed_mps)
        h, s = headings[ok], speeds[ok]
        out = (h, s, np.stack([s * np.cos(h), s * np.sin(h)], axis=1))
        self._cand_cache[key] = out
        return out

    def _hold(
        self, assessments: tuple[ContactAssessment, ...], pref: float, horizon: float
    ) -> AvoidanceDecision:
        prev = self.last
        if prev is None or not prev.active:
            return AvoidanceDecision(
                False,
                wrap_2pi(pref),
                math.nan,
                math.nan,
                "manoeuvring: no new decision",
                held=True,
                horizon_s=horizon,
                contacts=assessments,
            )
        reason = (
            prev.reason if prev.reason.startswith("manoeuvring: ") else "manoeuvring: holding " + prev.reason
        )
        return AvoidanceDecision(
            True,
            prev.heading,
            prev.np_x,
            prev.np_y,
            reason,
            prev.all_blocked,
            True,
            horizon,
            prev.threat_mmsi,
            assessments,
        )

    def pref_speed(self, preferred_heading: float, twd: float, tws: float, fallback_mps: float) -> float:
        """Polar speed (m/s) on the preferred heading, or ``fallback_mps`` without wind/way."""
        v = math.nan
        if math.isfinite(tws) and math.isfinite(twd):
            tab = self._speed_table(tws)
            x = math.degrees(abs(signed_diff(twd, preferred_heading)))  # the table is on a 1 deg grid
            i = min(int(x), len(tab) - 2)
            f = x - i
            v = float(tab[i] * (1.0 - f) + tab[i + 1] * f)
        if not v >= self.params.min_speed_mps:
            v = max(fallback_mps, self.params.min_speed_mps)
        return v

    def _finish(
        self, dec: AvoidanceDecision, g: _Geometry | None, twd: float, tws: float, speed0: float
    ) -> AvoidanceDecision:
        """Store ``dec`` as the last decision, with the smallest CPA on its heading."""
        if g is not None and g.dx.size:
            v = self.pref_speed(dec.heading, twd, tws, speed0)
            wx = v * math.cos(dec.heading) - g.vbx
            wy = v * math.sin(dec.heading) - g.vby
            t = np.maximum((wx * g.dx + wy * g.dy) / np.maximum(wx * wx + wy * wy, 1e-12), 0.0)
            dec = replace(dec, min_cpa_m=float(np.min(np.hypot(g.dx - wx * t, g.dy - wy * t))))
        self.last = dec
        return dec

    def decide(
        self,
        own_pos: tuple[float, float],
        own_vel: tuple[float, float],
        heading: float,
        preferred_heading: float,
        twd: float,
        tws: float,
        contacts: ContactArrays,
        maneuvering: bool = False,
        now_s: float = math.nan,
    ) -> AvoidanceDecision:
        """One avoidance decision.

        ``own_pos`` NED m; ``own_vel`` NED m/s over ground (for CPA/TCPA); ``heading`` the
        present compass heading (turn direction, tack side); ``preferred_heading`` the heading
        the navigator would steer without avoidance (rad); true wind ``twd`` rad (FROM) and
        ``tws`` m/s; ``contacts`` dead-reckoned to now; ``maneuvering`` True while tacking or
        jibing (the previous decision is held, for at most ``max_hold_s`` if the time ``now_s``
        s is given: a tack that stalls must not freeze the avoidance).

        Steps: the hold timer; no contacts -> inactive; assess every contact; then hold
        (manoeuvring), stay inactive (preferred course clear), keep the committed evasive
        heading, or select a new one among the sailable candidates.
        """
        maneuvering = self._hold_timer(maneuvering, now_s)
        ctx = self._context(own_pos, own_vel, heading, preferred_heading, twd, tws, maneuvering)
        if len(contacts) == 0:
            dec = AvoidanceDecision(
                False,
                wrap_2pi(preferred_heading),
                math.nan,
                math.nan,
                "no contacts",
                held=maneuvering,
                horizon_s=ctx.horizon,
            )
            return self._finish(dec, None, twd, tws, ctx.speed0)
        a = self._assess(ctx, contacts)
        if maneuvering:
            dec = self._hold(a.assessments, preferred_heading, a.horizon)
        elif not a.pref_blocked.any():
            dec = AvoidanceDecision(
                False,
                wrap_2pi(preferred_heading),
                math.nan,
                math.nan,
                "clear",
                horizon_s=a.horizon,
                contacts=a.assessments,
            )
        else:
            dec = self._keep_commitment(ctx, a) or self._select(ctx, a)
        return self._finish(dec, a.g, twd, tws, ctx.speed0)

    def _hold_timer(self, maneuvering: bool, now_s: float) -> bool:
        """``maneuvering``, cleared once the hold has lasted ``max_hold_s``."""
        if maneuvering and math.isfinite(now_s):
            if math.isnan(self._hold_since):
                self._hold_since = now_s
            if now_s - self._hold_since > self.params.max_hold_s:
                maneuvering = False
        elif not maneuvering:
            self._hold_since = math.nan
        return maneuvering

    def _context(
        self,
        own_pos: tuple[float, float],
        own_vel: tuple[float, float],
        heading: float,
        preferred_heading: float,
        twd: float,
        tws: float,
        maneuvering: bool,
    ) -> _Context:
        """The boat's side of the decision: its state, the preferred velocity, the commitment."""
        p = self.params
        v0x, v0y = float(own_vel[0]), float(own_vel[1])
        speed0 = math.hypot(v0x, v0y)
        pref_speed = self.pref_speed(preferred_heading, twd, tws, speed0)
        last = self.last
        was_active = last is not None and last.active
        commit = was_active and last is not None and not last.all_blocked and not maneuvering
        return _Context(
            ox=float(own_pos[0]),
            oy=float(own_pos[1]),
            v0x=v0x,
            v0y=v0y,
            speed0=speed0,
            heading=heading,
            preferred_heading=preferred_heading,
            twd=twd,
            tws=tws,
            pref_speed=pref_speed,
            horizon=derive_horizon(p, pref_speed),  # for a point contact (reported when there is none)
            vpx=pref_speed * math.cos(preferred_heading),
            vpy=pref_speed * math.sin(preferred_heading),
            was_active=was_active,
            commit=commit,
            commit_speed=self.pref_speed(last.heading, twd, tws, speed0)
            if commit and last is not None
            else 0.0,
            commit_heading=last.heading if commit and last is not None else 0.0,
        )

    def _assess(self, ctx: _Context, contacts: ContactArrays) -> _Assessment:
        """Per-contact assessment on the present and the preferred velocity.

        Rows: present velocity, preferred velocity, preferred with the clear margin (while
        active: hysteresis, the route must clear a larger radius to end avoidance), and the
        evasive velocity already chosen (to commit to it).
        """
        p = self.params
        n = len(contacts)
        horizons = np.asarray(derive_horizon(p, ctx.pref_speed, contacts.radius), dtype=float).reshape(-1)
        g = _Geometry(contacts, ctx.ox, ctx.oy, p.own_radius_m + p.safety_margin_m, horizons)
        ks, kh = ctx.commit_speed, ctx.commit_heading
        rows_x = np.array([ctx.v0x, ctx.vpx, ctx.vpx, ks * math.cos(kh)])
        rows_y = np.array([ctx.v0y, ctx.vpy, ctx.vpy, ks * math.sin(kh)])
        scales = np.array([1.0, 1.0, p.clear_margin if ctx.was_active else 1.0, 1.0])
        blk, in_cc, dw, ww = g.blocked(rows_x, rows_y, scales, with_cone=True)
        assert in_cc is not None
        pref_blocked = blk[2]
        tcpa_all = np.where(ww > 1e-12, dw / np.maximum(ww, 1e-12), 0.0)
        tcpa0 = tcpa_all[0]
        t0 = np.maximum(tcpa0, 0.0)
        cpa0 = np.hypot(g.dx - (ctx.v0x - g.vbx) * t0, g.dy - (ctx.v0y - g.vby) * t0)
        threat = np.where(
            blk[0], 3, np.where(in_cc[0] | blk[1], 2, np.where((cpa0 < 2 * g.R) & (tcpa0 > 0), 1, 0))
        )
        relevant = ((tcpa0 > 0.0) | pref_blocked) & (threat > 0)
        sits = [Situation.NONE] * n
        rel_idx = np.flatnonzero(relevant)
        if rel_idx.size:
            course = math.atan2(ctx.v0y, ctx.v0x) if ctx.speed0 > p.stationary_speed_mps else ctx.heading
            for i, st in zip(
                rel_idx.tolist(),
                classify_situations(
                    np.stack([g.dx[rel_idx], g.dy[rel_idx]], axis=1), contacts.vel[rel_idx], course, p
                ),
                strict=False,
            ):
                sits[i] = st
        assessments = tuple(
            map(
                ContactAssessment,
                contacts.mmsi.tolist(),
                contacts.pos[:, 0].tolist(),
                contacts.pos[:, 1].tolist(),
                g.vbx.tolist(),
                g.vby.tolist(),
                cpa0.tolist(),
                tcpa0.tolist(),
                threat.tolist(),
                sits,
                g.R.tolist(),
            )
        )
        return _Assessment(
            g, float(horizons.max()), assessments, pref_blocked, blk[3], tcpa_all, rows_x, rows_y
        )

    def _threat(self, a: _Assessment) -> tuple[np.ndarray, ContactAssessment, float]:
        """(indices blocking the preferred course, the most urgent of them -- the earliest
        closest approach on the preferred course --, the time s to place NP at)."""
        p = self.params
        thr = np.flatnonzero(a.pref_blocked)
        urgency = np.where(a.tcpa[1, thr] > 0, a.tcpa[1, thr], np.inf)
        j_star = int(thr[int(np.argmin(urgency))])
        t_s = float(urgency.min()) if np.isfinite(urgency.min()) else 0.0
        return thr, a.assessments[j_star], min(max(t_s, p.np_min_time_s), p.np_max_time_s)

    def _keep_commitment(self, ctx: _Context, a: _Assessment) -> AvoidanceDecision | None:
        """The evasive heading already chosen, while it keeps its margin (Rule 8: one
        substantial, readily apparent alteration rather than a succession of small ones);
        None when there is none to keep."""
        last = self.last
        if not ctx.commit or last is None or a.committed_blocked.any():
            return None
        p, g = self.params, a.g
        kx, ky = float(a.rows_x[3]), float(a.rows_y[3])
        kt = np.minimum(np.maximum(a.tcpa[3], 0.0), g.horizon)
        kclear = np.hypot(g.dx - (kx - g.vbx) * kt, g.dy - (ky - g.vby) * kt) - g.R
        if not bool(np.all(kclear >= (p.selection_margin - 1.0) * g.R)):
            return None
        _, a_star, t_s = self._threat(a)
        return AvoidanceDecision(
            True,
            last.heading,
            ctx.ox + kx * t_s,
            ctx.oy + ky * t_s,
            last.reason,
            False,
            False,
            a.horizon,
            a_star.mmsi,
            a.assessments,
        )

    def _candidates(self, ctx: _Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Candidate headings, speeds and velocities: the sailable ones, or without wind
        (we cannot know what is sailable) every heading at the present speed."""
        if math.isfinite(ctx.tws) and math.isfinite(ctx.twd):
            return self.candidate_velocities(ctx.twd, ctx.tws)
        p = self.params
        m = max(int(round(TWO_PI / p.heading_step_rad)), 8)
        cand_h = np.arange(m) * (TWO_PI / m)
        cand_s = np.full(m, max(ctx.speed0, p.min_speed_mps))
        return cand_h, cand_s, np.stack([cand_s * np.cos(cand_h), cand_s * np.sin(cand_h)], axis=1)

    def _select(self, ctx: _Context, a: _Assessment) -> AvoidanceDecision:
        """A new evasive heading: the cheapest free candidate with room, else the one with
        the largest clearance when every candidate is blocked."""
        p, g = self.params, a.g
        thr, a_star, t_s = self._threat(a)
        cand_h, cand_s, cand_v = self._candidates(ctx)
        if cand_h.size == 0:
            return AvoidanceDecision(
                True,
                wrap_2pi(ctx.preferred_heading),
                math.nan,
                math.nan,
                "no sailable heading",
                True,
                horizon_s=a.horizon,
                threat_mmsi=a_star.mmsi,
                contacts=a.assessments,
            )
        # Only contacts that could reach their enlarged disc within the horizon matter here.
        vmax = float(cand_s.max())
        reach = g.dist - g.R * p.selection_margin <= (vmax + g.vb_speed) * g.horizon
        gs = g.subset(np.flatnonzero(reach | a.pref_blocked))
        cvx, cvy = cand_v[:, 0], cand_v[:, 1]
        blocked_k, _, dw, ww = gs.blocked(cvx, cvy, 1.0)
        free = ~blocked_k.any(axis=1)
        all_blocked = not free.any()
        # Minimum distance within the horizon to every relevant contact, minus R, per
        # candidate (>= 0 for a VO-free candidate).
        wx = cvx[:, None] - gs.vbx
        wy = cvy[:, None] - gs.vby
        t = np.minimum(np.maximum(dw / np.maximum(ww, 1e-12), 0.0), gs.horizon)
        clearance = np.hypot(gs.dx - wx * t, gs.dy - wy * t) - gs.R
        clear_min = clearance.min(axis=1)
        if all_blocked:
            # Largest minimum clearance within the horizon over all relevant contacts.
            k = int(np.argmax(clear_min))
            h = float(cand_h[k])
            reason = (
                f"all sailable headings blocked: max-CPA heading {math.degrees(h):.0f} deg "
                f"(clearance {clear_min[k]:.0f} m), threat {a_star.mmsi} ({a_star.situation.value})"
            )
        else:
            colreg = any(a.assessments[j].situation in _COLREG_STARBOARD for j in thr.tolist())
            cost = self._cost(ctx, g, thr, cand_h, cand_s, cand_v, colreg)
            # Tier 1: keep R * selection_margin (room for the boat's lag). Tier 2 (tight):
            # free candidates close to the best clearance available.
            roomy = free & (clearance >= (p.selection_margin - 1.0) * gs.R).all(axis=1)
            tight = not roomy.any()
            if tight:
                best = float(clear_min[free].max())
                roomy = free & (clear_min >= p.tight_fraction * best)
            k = int(np.argmin(np.where(roomy, cost, np.inf)))
            h = float(cand_h[k])
            reason = (
                f"avoiding {a_star.mmsi} ({a_star.situation.value}){' (tight)' if tight else ''}: "
                f"cpa {a_star.cpa_m:.0f} m in {max(a_star.tcpa_s, 0.0):.0f} s, "
                f"steer {math.degrees(h):.0f} deg"
            )
        return AvoidanceDecision(
            True,
            h,
            ctx.ox + float(cand_v[k, 0]) * t_s,
            ctx.oy + float(cand_v[k, 1]) * t_s,
            reason,
            all_blocked,
            False,
            a.horizon,
            a_star.mmsi,
            a.assessments,
        )

    def _cost(
        self,
        ctx: _Context,
        g: _Geometry,
        thr: np.ndarray,
        cand_h: np.ndarray,
        cand_s: np.ndarray,
        cand_v: np.ndarray,
        colreg: bool,
    ) -> np.ndarray:
        """Cost per candidate heading: turn from the preferred heading, a port turn in a
        COLREG starboard situation, a CPA ahead of a moving threat, a tack or jibe, lost
        speed, and a change of an evasive heading already chosen."""
        p = self.params
        heading, twd = ctx.heading, ctx.twd
        cvx, cvy = cand_v[:, 0], cand_v[:, 1]
        cost = np.abs(signed_diff_array(cand_h, ctx.preferred_heading))
        if colreg:
            cost = cost + p.w_port_turn * (signed_diff_array(cand_h, heading) < -1e-6)
        # Prefer the rear semicircle of every moving threat (fig. 36): penalise a CPA on
        # the contact's front side, in proportion to how far forward it is.
        moving = thr[g.vb_speed[thr] >= p.stationary_speed_mps]
        if moving.size:
            dxj, dyj, vxj, vyj = g.dx[moving], g.dy[moving], g.vbx[moving], g.vby[moving]
            mx = cvx[:, None] - vxj
            my = cvy[:, None] - vyj
            tt = np.maximum((mx * dxj + my * dyj) / np.maximum(mx * mx + my * my, 1e-12), 0.0)
            rx, ry = mx * tt - dxj, my * tt - dyj  # A relative to B at the CPA
            sp = g.vb_speed[moving]
            ahead = (rx * (vxj / sp) + ry * (vyj / sp)) / np.maximum(np.hypot(rx, ry), 1e-9)
            cost = cost + p.w_ahead * np.clip(ahead, 0.0, 1.0).max(axis=1)
        if math.isfinite(ctx.tws) and math.isfinite(twd):
            vmax = float(cand_s.max())
            cur_tack = 1.0 if signed_diff(twd, heading) >= 0.0 else -1.0
            cand_tack = np.where(signed_diff_array(twd, cand_h) >= 0.0, 1.0, -1.0)
            cost = cost + p.w_maneuver * (cand_tack != cur_tack)
            cost = cost + p.w_slow * (1.0 - cand_s / max(vmax, 1e-9))
        if ctx.was_active and self.last is not None and not self.last.all_blocked:
            cost = cost + p.w_change * np.abs(signed_diff_array(cand_h, self.last.heading))
        return cost

    def may_matter(
        self, own_pos: tuple[float, float], contacts: ContactArrays, max_own_speed_mps: float
    ) -> bool:
        """False if no contact can come within its enlarged radius (times the clear margin)
        within its horizon whatever either side does at up to ``max_own_speed_mps`` and its
        present speed: a cheap pre-check a caller may use to skip decisions while inactive."""
        if len(contacts) == 0:
            return False
        horizon_s = derive_horizon(self.params, max_own_speed_mps, contacts.radius)
        d = contacts.pos - np.asarray(own_pos, dtype=float)
        R = (
            self.params.own_radius_m + self.params.safety_margin_m + contacts.radius
        ) * self.params.clear_margin
        gap = np.hypot(d[:, 0], d[:, 1]) - R
        closing = (max_own_speed_mps + np.hypot(contacts.vel[:, 0], contacts.vel[:, 1])) * horizon_s
        return bool(np.any(gap <= closing))


def contact_arrays(mmsi: ArrayLike, pos: ArrayLike, vel: ArrayLike, radius: ArrayLike) -> ContactArrays:
    """Build :class:`ContactArrays` from array-likes (mmsi (n,), pos/vel (n, 2), radius (n,))."""
    return ContactArrays(
        np.asarray(mmsi, dtype=np.int64).reshape(-1),
        np.asarray(pos, dtype=float).reshape(-1, 2),
        np.asarray(vel, dtype=float).reshape(-1, 2),
        np.asarray(radius, dtype=float).reshape(-1),
    )


__all__ = [
    "Situation",
    "AvoidanceParams",
    "ContactAssessment",
    "AvoidanceDecision",
    "Avoidance",
    "derive_horizon",
    "cone_half_angle",
    "cpa_tcpa",
    "collision_cone_mask",
    "velocity_obstacle_mask",
    "classify_situations",
    "contact_arrays",
]
