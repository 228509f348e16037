"""Seeded encounter Monte Carlo for the avoidance core (kinematic, no simulator).

:func:`generate_encounters` builds pure-data encounters (start positions and constant
velocities, local NED m and m/s) that WOULD collide if nobody manoeuvred: each contact is
placed so that it meets the boat's straight track, at the boat's polar speed, at a chosen
time with a small miss distance below the safety radius. Kinds: head-on, crossing from port,
crossing from starboard, overtaking, being overtaken, and two-/three-ship combinations of
those; contact/boat speed ratios 0.5-1.5; the boat's route heading spans every point of
sail on both tacks relative to the given wind. The data is reusable by the full simulator.

:func:`simulate_encounter` flies one encounter with :class:`~.kinematic.KinematicBoat`
following the avoidance heading (contacts on straight lines) and returns the minimum
distance to each contact; without avoidance the boat holds its route heading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from avalon_common.core.angles import signed_diff

from .avoidance import Avoidance, AvoidanceParams, contact_arrays, derive_horizon
from .kinematic import KinematicBoat
from .sailing import PolarLike, cached, heading_on_tack, tack_of

SINGLE_KINDS = ("head-on", "crossing-port", "crossing-starboard", "overtaking", "being-overtaken")
ALL_KINDS = SINGLE_KINDS + ("two-ship", "three-ship")


@dataclass(frozen=True)
class ShipTrack:
    """A contact on a straight line: start ``x0``/``y0`` NED m, velocity ``vx``/``vy`` m/s,
    hull radius m, the kind of encounter it was generated for."""

    mmsi: int
    x0: float
    y0: float
    vx: float
    vy: float
    radius_m: float
    kind: str

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """NED position(s) (..., 2) m at time(s) ``t`` s."""
        t = np.asarray(t, dtype=float)
        return np.stack([self.x0 + self.vx * t, self.y0 + self.vy * t], axis=-1)


@dataclass(frozen=True)
class Encounter:
    """Own boat starts at (0, 0) on ``route_heading`` (rad) at its polar ``own_speed`` (m/s)
    in the true wind ``twd`` (rad, FROM) / ``tws`` (m/s); ``twa_rad`` is the route's true
    wind angle; the contacts would meet it around ``t_meet_s``; simulate ``duration_s``."""

    index: int
    kind: str
    route_heading: float
    own_speed: float
    twa_rad: float
    twd: float
    tws: float
    contacts: tuple[ShipTrack, ...]
    t_meet_s: float
    duration_s: float


@dataclass(frozen=True)
class EncounterResult:
    """Minimum distance (m) to each contact, minimum clearance (distance minus the safety
    radius, m; < 0 = collision), collision flag, decisions taken, all-blocked decisions."""

    index: int
    kind: str
    min_dist_m: tuple[float, ...]
    min_clearance_m: float
    collided: bool
    decisions: int = 0
    all_blocked: int = 0
    max_deviation_rad: float = 0.0


def safety_radius(params: AvoidanceParams, contact_radius_m: float) -> float:
    """The distance that must be kept (m): own radius + safety margin + contact radius."""
    return params.own_radius_m + params.safety_margin_m + contact_radius_m


def _points_of_sail(polar: PolarLike, tws: float) -> list[float]:
    up, _ = polar.best_upwind(tws)
    down, _ = polar.best_downwind(tws)
    return [up, math.radians(60), math.radians(90), math.radians(120), math.radians(150), down]


def _contact_course(kind: str, own_heading: float, rng: np.random.Generator) -> tuple[float, float]:
    """(course rad, speed ratio) of a contact for an encounter kind."""
    if kind == "head-on":
        return own_heading + math.pi + rng.uniform(-math.radians(10), math.radians(10)), rng.uniform(0.5, 1.5)
    if kind == "crossing-starboard":  # comes from our starboard side, heading to port of us
        return own_heading - rng.uniform(math.radians(35), math.radians(145)), rng.uniform(0.5, 1.5)
    if kind == "crossing-port":
        return own_heading + rng.uniform(math.radians(35), math.radians(145)), rng.uniform(0.5, 1.5)
    if kind == "overtaking":  # we are faster and come up from astern of it
        return own_heading + rng.uniform(-math.radians(15), math.radians(15)), rng.uniform(0.5, 0.8)
    if kind == "being-overtaken":
        return own_heading + rng.uniform(-math.radians(15), math.radians(15)), rng.uniform(1.2, 1.5)
    raise ValueError(f"unknown encounter kind {kind!r}")


def generate_encounters(
    n: int,
    seed: int,
    polar: PolarLike,
    twd: float = 0.0,
    tws: float = 6.0,
    params: AvoidanceParams = AvoidanceParams(),
    kinds: Sequence[str] = ALL_KINDS,
    start_clear_radii: float = 3.0,
) -> list[Encounter]:
    """``n`` seeded encounters cycling through ``kinds`` and the points of sail (close-hauled
    at the polar's best upwind angle, 60, 90, 120, 150 deg and the best downwind angle) on
    both tacks. Every contact would pass within 60 % of the safety radius of the boat's
    straight track (a collision without avoidance), and starts at least
    ``start_clear_radii`` safety radii away from the boat."""
    rng = np.random.default_rng(seed)
    pos = _points_of_sail(polar, tws)
    out: list[Encounter] = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        twa = pos[(i // len(kinds)) % len(pos)]
        tack = 1 if (i // (len(kinds) * len(pos))) % 2 == 0 else -1
        h = heading_on_tack(twd, twa, tack)
        v = polar.speed(twa, tws)
        if kind == "two-ship":
            sub = list(rng.choice(SINGLE_KINDS, size=2, replace=False))
        elif kind == "three-ship":
            sub = list(rng.choice(SINGLE_KINDS, size=3, replace=False))
        else:
            sub = [kind]
        t0 = rng.uniform(150.0, 300.0)
        ships = []
        t_meets = []
        for j, sk in enumerate(sub):
            course, ratio = _contact_course(str(sk), h, rng)
            slow_closing = sk in ("overtaking", "being-overtaken")
            t_meet = (
                (t0 + rng.uniform(150.0, 300.0)) if slow_closing else t0 + rng.uniform(-40.0, 40.0) * (j > 0)
            )
            radius = float(rng.uniform(3.0, 60.0))
            vb = ratio * v * np.array([math.cos(course), math.sin(course)])
            rel = v * np.array([math.cos(h), math.sin(h)]) - vb
            nrm = np.array([-rel[1], rel[0]]) / max(float(np.hypot(*rel)), 1e-9)
            miss = rng.uniform(-0.6, 0.6) * safety_radius(params, radius)
            # Slowly closing contacts in light air would start inside the safety radius:
            # push the meeting later until the contact starts at least 3 radii away.
            for _ in range(40):
                meet = v * t_meet * np.array([math.cos(h), math.sin(h)])
                start = meet + miss * nrm - vb * t_meet
                if float(np.hypot(*start)) >= start_clear_radii * safety_radius(params, radius):
                    break
                t_meet *= 1.25
            ships.append(
                ShipTrack(
                    200_000_000 + 10 * i + j,
                    float(start[0]),
                    float(start[1]),
                    float(vb[0]),
                    float(vb[1]),
                    radius,
                    str(sk),
                )
            )
            t_meets.append(t_meet)
        t_end = max(t_meets) + 200.0
        out.append(Encounter(i, kind, h, v, twa, twd, tws, tuple(ships), float(min(t_meets)), float(t_end)))
    return out


def straight_line_min_dist(enc: Encounter) -> tuple[float, ...]:
    """Minimum distance (m) to each contact within the encounter's duration if the boat holds
    its route heading at its polar speed (no avoidance; closed form)."""
    va = enc.own_speed * np.array([math.cos(enc.route_heading), math.sin(enc.route_heading)])
    out = []
    for s in enc.contacts:
        d = np.array([s.x0, s.y0])
        w = va - np.array([s.vx, s.vy])
        ww = float(w @ w)
        t = float(np.clip((d @ w) / ww, 0.0, enc.duration_s)) if ww > 1e-12 else 0.0
        out.append(float(np.hypot(*(d - w * t))))
    return tuple(out)


def simulate_encounter(
    enc: Encounter,
    polar: PolarLike,
    params: AvoidanceParams = AvoidanceParams(),
    with_avoidance: bool = True,
    dt: float = 1.0,
    decision_period_s: float = 2.0,
    boat: KinematicBoat | None = None,
    maneuver_tolerance_rad: float = math.radians(10.0),
) -> EncounterResult:
    """Fly one encounter; returns the minimum distance to each contact.

    With avoidance, every ``decision_period_s`` the boat asks :class:`~.avoidance.Avoidance`
    (perfect contact knowledge) and steers its heading, else the route heading; the decision
    is frozen while the boat is tacking or jibing (its heading on the other tack than the
    command and more than ``maneuver_tolerance_rad`` off).
    """
    polar = cached(polar)  # the kinematic boat asks for the no-go angle every step
    radii = [safety_radius(params, s.radius_m) for s in enc.contacts]
    if not with_avoidance:
        md = straight_line_min_dist(enc)
        clear = min(m - r for m, r in zip(md, radii, strict=False))
        return EncounterResult(enc.index, enc.kind, md, clear, clear < 0.0)
    b = boat if boat is not None else KinematicBoat()
    b.x, b.y, b.heading, b.speed = 0.0, 0.0, enc.route_heading, enc.own_speed
    av = Avoidance(polar, params)
    mmsi = np.array([s.mmsi for s in enc.contacts])
    p0 = np.array([[s.x0, s.y0] for s in enc.contacts])
    vel = np.array([[s.vx, s.vy] for s in enc.contacts])
    rad = np.array([s.radius_m for s in enc.contacts])
    radii_arr = np.array(radii)
    cmd = enc.route_heading
    decisions = blocked = 0
    max_dev = 0.0
    every = max(int(round(decision_period_s / dt)), 1)
    pref_speed = av.pref_speed(enc.route_heading, enc.twd, enc.tws, enc.own_speed)
    horizon = derive_horizon(params, pref_speed, rad)
    v_pref = pref_speed * np.array([math.cos(enc.route_heading), math.sin(enc.route_heading)])
    k0, min_d = _fast_forward(enc, b, params, p0, vel, radii_arr, v_pref, pref_speed, horizon, dt, every)
    steps = int(math.ceil(enc.duration_s / dt))
    rel_prev = None
    for k in range(k0, steps + 1):
        t = k * dt
        pos = p0 + vel * t
        rel = pos - (b.x, b.y)
        dist = _fold_min_distance(rel, rel_prev, min_d)
        rel_prev = rel
        if k == steps:
            break
        if (k - k0) % every == 0:
            due = _decision_due(av, b, enc, rel, dist, vel, radii_arr, v_pref, horizon, t)
            if due is None:
                break  # every contact is behind us and opening: nothing more can happen
            if due:
                maneuvering = (tack_of(b.heading, enc.twd) != tack_of(cmd, enc.twd)) and abs(
                    signed_diff(cmd, b.heading)
                ) > maneuver_tolerance_rad
                dec = av.decide(
                    (b.x, b.y),
                    b.velocity,
                    b.heading,
                    enc.route_heading,
                    enc.twd,
                    enc.tws,
                    contact_arrays(mmsi, pos, vel, rad),
                    maneuvering=maneuvering,
                    now_s=t,
                )
                decisions += 1
                blocked += int(dec.active and dec.all_blocked and not dec.held)
                cmd = dec.heading if dec.active else enc.route_heading
                max_dev = max(max_dev, abs(signed_diff(cmd, enc.route_heading)))
            else:
                cmd = enc.route_heading
        b.step(cmd, dt, enc.twd, enc.tws, polar)
    clear = float(np.min(min_d - np.array(radii)))
    return EncounterResult(
        enc.index, enc.kind, tuple(float(m) for m in min_d), clear, clear < 0.0, decisions, blocked, max_dev
    )


def _fast_forward(
    enc: Encounter,
    b: KinematicBoat,
    params: AvoidanceParams,
    p0: np.ndarray,
    vel: np.ndarray,
    radii: np.ndarray,
    v_pref: np.ndarray,
    pref_speed: float,
    horizon: np.ndarray,
    dt: float,
    every: int,
) -> tuple[int, np.ndarray]:
    """Skip the opening stretch where nothing can need a decision yet: the boat sails its
    route at its polar speed, and no gap can shrink faster than the relative speed.

    Moves ``b`` and returns (steps of ``dt`` skipped, a multiple of ``every``; minimum
    distance so far per contact m); (0, inf) when the boat does not start at its polar speed.
    """
    w = np.hypot(v_pref[0] - vel[:, 0], v_pref[1] - vel[:, 1])
    gap0 = np.hypot(p0[:, 0], p0[:, 1]) - radii * params.clear_margin - w * horizon
    t_ff = float(np.min(np.maximum(gap0, 0.0) / np.maximum(w, 1e-9)))
    k0 = int(min(t_ff, enc.duration_s) // (dt * every)) * every
    if not (k0 and abs(b.speed - pref_speed) < 1e-9):
        return 0, np.full(len(enc.contacts), np.inf)
    t0 = k0 * dt
    b.x, b.y = float(v_pref[0] * t0), float(v_pref[1] * t0)
    ww = np.maximum(np.einsum("ij,ij->i", vel - v_pref, vel - v_pref), 1e-12)
    ts = np.clip(-np.einsum("ij,ij->i", p0, vel - v_pref) / ww, 0.0, t0)
    return k0, np.hypot(*(p0 + (vel - v_pref) * ts[:, None]).T)


def _fold_min_distance(rel: np.ndarray, rel_prev: np.ndarray | None, min_d: np.ndarray) -> np.ndarray:
    """Distances (n,) m to the contacts at relative positions ``rel``; folds the exact
    minimum over the step (both move in straight lines within it) into ``min_d``."""
    dist = np.hypot(rel[:, 0], rel[:, 1])
    if rel_prev is None:
        np.minimum(min_d, dist, out=min_d)
        return dist
    dr = rel - rel_prev
    s_ = np.clip(
        -np.einsum("ij,ij->i", rel_prev, dr) / np.maximum(np.einsum("ij,ij->i", dr, dr), 1e-12),
        0.0,
        1.0,
    )
    seg = rel_prev + dr * s_[:, None]
    np.minimum(min_d, np.hypot(seg[:, 0], seg[:, 1]), out=min_d)
    return dist


def _decision_due(
    av: Avoidance,
    b: KinematicBoat,
    enc: Encounter,
    rel: np.ndarray,
    dist: np.ndarray,
    vel: np.ndarray,
    radii: np.ndarray,
    v_pref: np.ndarray,
    horizon: np.ndarray,
    t: float,
) -> bool | None:
    """True when the avoidance must decide; False when it would answer "clear"; None when
    the encounter is over (every contact behind and opening, after the meeting time)."""
    active = av.last is not None and av.last.active
    if not active:
        bv = np.array(b.velocity)
        diverging = np.all((rel @ bv - np.einsum("ij,ij->i", rel, vel)) < 0.0) and np.all(dist > 2 * radii)
        if diverging and t > enc.t_meet_s:
            return None
    # Equivalent shortcut while inactive: eq. 35 removes every contact whose enlarged
    # disc is farther than |v_pref - v_B| * T_h, so the decision would be "clear".
    gap = dist - radii
    closing = np.hypot(v_pref[0] - vel[:, 0], v_pref[1] - vel[:, 1]) * horizon
    return active or bool(np.any(gap <= closing))


@dataclass
class MonteCarloSummary:
    """Aggregate of a Monte Carlo run (with and without avoidance)."""

    encounters: int
    collisions: int
    collisions_without: int
    min_clearance_p01_m: float
    min_cpa_p01_m: float
    all_blocked_decisions: int
    results: list[EncounterResult] = field(default_factory=list, repr=False)
    results_without: list[EncounterResult] = field(default_factory=list, repr=False)


def run_monte_carlo(
    n: int,
    seed: int,
    polar: PolarLike,
    params: AvoidanceParams = AvoidanceParams(),
    twd: float = 0.0,
    tws: float = 6.0,
    **sim_kwargs: Any,
) -> MonteCarloSummary:
    """Generate ``n`` encounters and fly each with and without avoidance.

    ``min_cpa_p01_m`` is the 1st percentile over encounters of the minimum distance to any
    contact with avoidance; ``min_clearance_p01_m`` the same for distance minus safety radius.
    """
    polar = cached(polar)
    encs = generate_encounters(n, seed, polar, twd, tws, params)
    with_av = [simulate_encounter(e, polar, params, True, **sim_kwargs) for e in encs]
    without = [simulate_encounter(e, polar, params, False) for e in encs]
    min_cpa = np.array([min(r.min_dist_m) for r in with_av])
    clear = np.array([r.min_clearance_m for r in with_av])
    return MonteCarloSummary(
        encounters=n,
        collisions=sum(r.collided for r in with_av),
        collisions_without=sum(r.collided for r in without),
        min_clearance_p01_m=float(np.percentile(clear, 1)),
        min_cpa_p01_m=float(np.percentile(min_cpa, 1)),
        all_blocked_decisions=sum(r.all_blocked for r in with_av),
        results=with_av,
        results_without=without,
    )


__all__ = [
    "ShipTrack",
    "Encounter",
    "EncounterResult",
    "MonteCarloSummary",
    "ALL_KINDS",
    "SINGLE_KINDS",
    "generate_encounters",
    "simulate_encounter",
    "straight_line_min_dist",
    "run_monte_carlo",
    "safety_radius",
]
