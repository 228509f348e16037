"""AIS traffic: scenario ships moving on scripted courses, reported like real transponders.

Ships are kinematic points in the local NED frame that steer towards a target course at a
turn rate and towards a target speed at an acceleration; course/speed changes are scripted
at given times. They are advanced on a fixed grid (``tick_s``, default 0.1 s) independent
of the physics step.

Reporting follows ITU-R M.1371-5, Table 1 (class A) and the class B "CS" rules:

====================================================  =====================
class A, at anchor / moored, SOG <= 3 kn              180 s
class A, at anchor / moored, SOG > 3 kn               10 s
class A, 0-14 kn                                      10 s
class A, 0-14 kn and changing course                  3 1/3 s
class A, 14-23 kn                                     6 s
class A, 14-23 kn and changing course                 2 s
class A, > 23 kn                                      2 s
class B (msg 18), SOG > 2 kn                          30 s
class B (msg 18), SOG <= 2 kn                         180 s
static data (class A msg 5; class B msg 24 A + B)     360 s
====================================================  =====================

The interval is re-evaluated at every tick from the last report, so a ship that starts
turning reports sooner at once. Each ship's first position and static reports come at a
seeded random phase within their interval. Each message is independently lost with
``loss_probability``. Values are quantised to the AIS resolutions (position 1/10000 min,
SOG 0.1 kn, COG 0.1 deg, heading 1 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypedDict

import numpy as np

from avalon_common.core.ais import NAV_STATUS_UNDEFINED, AisReport
from avalon_common.core.angles import signed_diff, wrap_2pi

from .errors import TrafficError
from .sensors import Geodetic

KNOT = 1852.0 / 3600.0  # m/s
STATIC_INTERVAL_S = 360.0
NAV_UNDER_WAY_ENGINE = 0
NAV_AT_ANCHOR = 1
NAV_MOORED = 5
NAV_UNDER_WAY_SAILING = 8


class _AisHeader(TypedDict):
    """The fields every AIS report of one ship shares."""

    stamp: float
    mmsi: int


@dataclass(frozen=True)
class ShipChange:
    """From ``t_s`` steer to ``course`` (compass rad; None = keep) at ``turn_rate`` rad/s
    (shortest way) and change to ``speed`` m/s (None = keep) at ``accel`` m/s^2;
    ``nav_status`` (None = keep) switches at once."""

    t_s: float
    course: float | None = None
    speed: float | None = None
    turn_rate: float = math.radians(2.0)
    accel: float = 0.1
    nav_status: int | None = None


@dataclass(frozen=True)
class ShipSpec:
    """A scenario ship. Start position (x0, y0) NED m, ``course`` compass rad, ``speed``
    m/s; ``ais_class`` "A" or "B"; ``ship_type`` the AIS type code (e.g. 70 cargo, 36
    sailing); ``nav_status`` the AIS navigational status code."""

    mmsi: int
    name: str
    x0: float
    y0: float
    course: float
    speed: float
    ais_class: str = "A"
    ship_type: int = 70
    length_m: float = 100.0
    beam_m: float = 16.0
    nav_status: int = NAV_UNDER_WAY_ENGINE
    changes: tuple[ShipChange, ...] = ()


@dataclass(frozen=True)
class ShipTruth:
    """True ship state at a time: NED position m, course compass rad, speed m/s, rate of
    turn rad/s (+ = to starboard)."""

    mmsi: int
    x: float
    y: float
    course: float
    speed: float
    rot: float
    nav_status: int


def class_a_interval(sog_mps: float, turning: bool, nav_status: int) -> float:
    """Class A position report interval (s), ITU-R M.1371-5 Table 1."""
    kn = sog_mps / KNOT
    if nav_status in (NAV_AT_ANCHOR, NAV_MOORED):
        return 180.0 if kn <= 3.0 else 10.0
    if kn > 23.0:
        return 2.0
    if kn > 14.0:
        return 2.0 if turning else 6.0
    return 10.0 / 3.0 if turning else 10.0


def class_b_interval(sog_mps: float) -> float:
    """Class B (CS) position report interval (s): 30 s above 2 kn, else 3 min."""
    return 30.0 if sog_mps / KNOT > 2.0 else 180.0


def _check_ship(s: ShipSpec) -> None:
    where = f"ship {s.mmsi}"
    if not (0 < s.mmsi < 1_000_000_000):
        raise TrafficError(f"ship {s.mmsi}: mmsi must have at most 9 digits and be > 0")
    if s.ais_class not in ("A", "B"):
        raise TrafficError(f"{where}: ais_class must be 'A' or 'B', got {s.ais_class!r}")
    if not (s.speed >= 0.0 and s.length_m > 0.0 and s.beam_m > 0.0):
        raise TrafficError(f"{where}: speed must be >= 0 and length/beam > 0")
    if not (0 <= s.ship_type <= 99):
        raise TrafficError(f"{where}: ship_type must be an AIS type code 0..99, got {s.ship_type}")
    for c in s.changes:
        if not (c.turn_rate > 0.0 and c.accel > 0.0):
            raise TrafficError(f"{where}: change at t={c.t_s} s needs turn_rate > 0 and accel > 0")
        if c.speed is not None and c.speed < 0.0:
            raise TrafficError(f"{where}: change at t={c.t_s} s has negative speed")


class _Ship:
    """Mutable kinematic state of one ship plus its reporting schedule."""

    __slots__ = (
        "spec",
        "x",
        "y",
        "course",
        "speed",
        "rot",
        "nav_status",
        "target_course",
        "target_speed",
        "turn_rate",
        "accel",
        "changes",
        "last_pos",
        "next_static",
        "first_pos",
    )

    def __init__(self, spec: ShipSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.x, self.y = spec.x0, spec.y0
        self.course, self.speed = wrap_2pi(spec.course), spec.speed
        self.rot = 0.0
        self.nav_status = spec.nav_status
        self.target_course, self.target_speed = self.course, self.speed
        self.turn_rate, self.accel = math.radians(2.0), 0.1
        self.changes = sorted(spec.changes, key=lambda c: c.t_s)
        # random phases so several ships do not report in lock-step
        interval = (
            class_a_interval(self.speed, False, self.nav_status)
            if spec.ais_class == "A"
            else class_b_interval(self.speed)
        )
        self.first_pos = float(rng.uniform(0.0, interval))
        self.last_pos = -math.inf
        self.next_static = float(rng.uniform(0.0, STATIC_INTERVAL_S))

    def advance(self, t: float, dt: float) -> None:
        """Apply due changes at ``t`` and integrate one tick of ``dt`` s."""
        while self.changes and self.changes[0].t_s <= t + 1e-9:
            c = self.changes.pop(0)
            if c.course is not None:
                self.target_course = wrap_2pi(c.course)
            if c.speed is not None:
                self.target_speed = c.speed
            if c.nav_status is not None:
                self.nav_status = c.nav_status
            self.turn_rate, self.accel = c.turn_rate, c.accel
        err = signed_diff(self.target_course, self.course)
        step = self.turn_rate * dt
        if abs(err) <= step:
            self.course, self.rot = self.target_course, err / dt
        else:
            self.course = wrap_2pi(self.course + math.copysign(step, err))
            self.rot = math.copysign(self.turn_rate, err)
        dv = self.target_speed - self.speed
        self.speed += max(-self.accel * dt, min(self.accel * dt, dv))
        self.x += self.speed * math.cos(self.course) * dt
        self.y += self.speed * math.sin(self.course) * dt

    @property
    def turning(self) -> bool:
        """Changing course (AIS "changing course" rule): any commanded rate of turn."""
        return abs(self.rot) > 1e-6

    def position_interval(self) -> float:
        if self.spec.ais_class == "A":
            return class_a_interval(self.speed, self.turning, self.nav_status)
        return class_b_interval(self.speed)


def _q(value: float, resolution: float) -> float:
    return round(value / resolution) * resolution


class Traffic:
    """All scenario ships; :meth:`advance_to` returns the AIS messages produced."""

    def __init__(
        self,
        ships: tuple[ShipSpec, ...] | list[ShipSpec],
        frame: Geodetic,
        rng: np.random.Generator,
        loss_probability: float = 0.0,
        tick_s: float = 0.1,
    ) -> None:
        if not (0.0 <= loss_probability <= 1.0):
            raise TrafficError(f"loss_probability must be in [0, 1], got {loss_probability!r}")
        if not tick_s > 0.0:
            raise TrafficError(f"tick_s must be > 0, got {tick_s!r}")
        mmsis = [s.mmsi for s in ships]
        if len(set(mmsis)) != len(mmsis):
            raise TrafficError(f"duplicate mmsi in traffic: {sorted(mmsis)}")
        for s in ships:
            _check_ship(s)
        self._frame = frame
        self._loss = loss_probability
        self._tick = tick_s
        self._k = 0  # ticks integrated so far; ship time = k * tick
        phase_rng, self._loss_rng = (
            np.random.Generator(np.random.PCG64(r)) for r in rng.integers(2**63, size=2)
        )
        self._ships = [_Ship(s, phase_rng) for s in ships]
        self.sent = 0  # messages generated (before loss)
        self.lost = 0

    @property
    def t(self) -> float:
        """Time (s) the ships have been integrated to."""
        return self._k * self._tick

    def truth(self) -> tuple[ShipTruth, ...]:
        """True state of every ship at :attr:`t`."""
        return tuple(
            ShipTruth(s.spec.mmsi, s.x, s.y, s.course, s.speed, s.rot, s.nav_status) for s in self._ships
        )

    def advance_to(self, t: float) -> list[AisReport]:
        """Integrate the ships up to time ``t`` s (whole ticks) and return the AIS messages
        due on the way, stamped at their tick times, lost ones removed."""
        out: list[AisReport] = []
        while (self._k + 1) * self._tick <= t + 1e-9:
            t0 = self._k * self._tick
            self._k += 1
            t1 = self._k * self._tick
            for ship in self._ships:
                ship.advance(t0, self._tick)
                self._report(ship, t1, out)
        return out

    def _emit(self, sample: AisReport, out: list[AisReport]) -> None:
        self.sent += 1
        if self._loss > 0.0 and self._loss_rng.random() < self._loss:
            self.lost += 1
            return
        out.append(sample)

    def _report(self, ship: _Ship, t: float, out: list[AisReport]) -> None:
        spec = ship.spec
        due_t = ship.first_pos if ship.last_pos == -math.inf else (ship.last_pos + ship.position_interval())
        if t + 1e-9 >= due_t:
            # keep the nominal slot time so tick quantisation does not stretch intervals;
            # a slot already missed (the interval just shrank) restarts from now
            ship.last_pos = due_t if t - due_t < self._tick else t
            lat, lon = self._frame.to_geodetic(ship.x, ship.y)
            res = 1.0 / 600000.0
            cog = wrap_2pi(_q(ship.course, math.radians(0.1)))
            self._emit(
                AisReport(
                    stamp=t,
                    msg_type=1 if spec.ais_class == "A" else 18,
                    mmsi=spec.mmsi,
                    lat_deg=_q(lat, res),
                    lon_deg=_q(lon, res),
                    sog_mps=_q(ship.speed / KNOT, 0.1) * KNOT,
                    cog_rad=cog,
                    heading_rad=wrap_2pi(_q(ship.course, math.radians(1.0))),
                    rot_rad_s=ship.rot if spec.ais_class == "A" else math.nan,
                    nav_status=ship.nav_status if spec.ais_class == "A" else NAV_STATUS_UNDEFINED,
                ),
                out,
            )
        if t + 1e-9 >= ship.next_static:
            ship.next_static += STATIC_INTERVAL_S
            common = _AisHeader(stamp=t, mmsi=spec.mmsi)
            if spec.ais_class == "A":
                self._emit(
                    AisReport(
                        msg_type=5,
                        name=spec.name,
                        ship_type=spec.ship_type,
                        length_m=spec.length_m,
                        beam_m=spec.beam_m,
                        **common,
                    ),
                    out,
                )
            else:
                self._emit(AisReport(msg_type=24, part=0, name=spec.name, **common), out)
                self._emit(
                    AisReport(
                        msg_type=24,
                        part=1,
                        ship_type=spec.ship_type,
                        length_m=spec.length_m,
                        beam_m=spec.beam_m,
                        **common,
                    ),
                    out,
                )
