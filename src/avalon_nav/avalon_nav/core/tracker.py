"""AIS contact tracker: plausibility filter, static-data merge, dead reckoning, timeouts.

Input is `avalon_common.core.ais.AisReport` (one decoded AIS position or static message, SI);
the ROS node converts ``avalon_msgs/AisReport`` into it. Positions are converted to the
local NED frame with a geodesy frame (``avalon_common.core.geodesy.LocalFrame`` signature).

Plausibility filter (every outcome is counted in :attr:`ContactTracker.counters`):

* ``bad_mmsi``: MMSI not in 1..999999999;
* ``not_available``: latitude/longitude NaN or the AIS "not available" codes 91/181 deg;
* ``out_of_range``: latitude outside [-90, 90] or longitude outside [-180, 180];
* ``sog_not_available``: SOG NaN or the 102.3 kn code -- the position is still used, the
  velocity then comes from the last two positions (or is taken as zero);
* ``sog_out_of_range``: SOG above 102.2 kn (impossible in AIS) -> report rejected;
* ``position_jump``: the distance from the last accepted report implies more than
  ``max_speed_mps`` (default 50 kn) -> rejected; a second report consistent with the
  rejected one (and not with the track) re-seeds the track (``track_reset``);
* ``own_echo``: our own MMSI, or a contact within ``own_echo_radius_m`` of our position;
* ``too_far``: farther than ``max_range_m`` (default 100 km, beyond VHF range) from our
  position -- real logs contain bogus positions thousands of km away (a moored ship at
  11N 1W in the Merrimac sample);
* ``stale``: older than the last accepted report of that MMSI.

Timeouts follow the ITU-R M.1371-5 reporting intervals (Class A table 1, Class B table 2):
a contact is dropped after ``timeout_factor`` times its expected interval (at least
``min_timeout_s``), e.g. an anchored ship (3 min interval) after 9 min with the default 3x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from avalon_common.core.ais import CLASS_B_TYPES, AisReport

from .mission import FrameLike

KNOT = 1852.0 / 3600.0  # m/s
SOG_NOT_AVAILABLE_KN = 102.3
SOG_MAX_KN = 102.2

POSITION_TYPES = frozenset({1, 2, 3, 4, 9, 18, 19, 21, 27})
STATIC_TYPES = frozenset({5, 24})

NAV_AT_ANCHOR = 1
NAV_MOORED = 5
NAV_AGROUND = 6

COUNTER_KEYS = (
    "received",
    "accepted",
    "static_merged",
    "bad_mmsi",
    "not_available",
    "out_of_range",
    "sog_not_available",
    "sog_out_of_range",
    "position_jump",
    "track_reset",
    "own_echo",
    "too_far",
    "stale",
    "unknown_type",
    "dropped_timeout",
)


@dataclass
class TrackerParams:
    """Tracker tuning. Speeds m/s, distances m, times s."""

    max_speed_mps: float = 50.0 * KNOT
    jump_slack_m: float = 100.0  # GPS/antenna noise allowed on top of max_speed * dt
    own_echo_radius_m: float = 10.0
    max_range_m: float = 100_000.0
    own_mmsi: int | None = None
    timeout_factor: float = 3.0
    min_timeout_s: float = 30.0
    default_radius_class_a_m: float = 40.0  # unknown size: assume a ship of ~80 m
    default_radius_class_b_m: float = 8.0
    track_velocity_min_dt_s: float = 1.0


@dataclass
class Contact:
    """A tracked vessel. ``x``/``y`` NED m and ``vx``/``vy`` m/s at the last accepted report
    time ``t_last`` (s); the dead-reckoned position is :meth:`position_at`."""

    mmsi: int
    x: float
    y: float
    vx: float
    vy: float
    t_last: float
    lat: float
    lon: float
    sog: float
    cog: float
    heading: float
    nav_status: int
    msg_type: int
    class_b: bool
    velocity_known: bool
    length: float = math.nan
    beam: float = math.nan
    name: str = ""
    n_reports: int = 1

    def position_at(self, t: float, max_dt_s: float = math.inf) -> tuple[float, float]:
        """Dead-reckoned NED position (m) at time ``t`` s, extrapolating at most ``max_dt_s``."""
        dt = min(max(t - self.t_last, 0.0), max_dt_s)
        return self.x + self.vx * dt, self.y + self.vy * dt

    def radius_m(self, params: TrackerParams) -> float:
        """Half the hull diagonal (m) if the size is known, else the class default."""
        if math.isfinite(self.length) and self.length > 0.0:
            b = self.beam if math.isfinite(self.beam) and self.beam > 0.0 else 0.0
            return 0.5 * math.hypot(self.length, b)
        return params.default_radius_class_b_m if self.class_b else params.default_radius_class_a_m


@dataclass(frozen=True)
class ContactArrays:
    """Dead-reckoned contacts as arrays for the vectorised avoidance (n contacts).

    ``pos`` (n, 2) NED m at the query time, ``vel`` (n, 2) m/s, ``radius`` (n,) m,
    ``mmsi`` (n,) int64."""

    mmsi: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    radius: np.ndarray

    def __len__(self) -> int:
        return int(self.mmsi.shape[0])


def expected_interval_s(nav_status: int, sog_mps: float, class_b: bool, msg_type: int = 1) -> float:
    """Nominal AIS reporting interval (s) per ITU-R M.1371-5 (tables 1 and 2).

    Class A: anchored/moored/aground and <= 3 kn: 180 s; 0-14 kn: 10 s; 14-23 kn: 6 s;
    > 23 kn: 2 s. Class B: <= 2 kn: 180 s, else 30 s (class B "CS"). Long-range (type 27)
    and aids to navigation (type 21): 180 s. Unknown SOG counts as slow.
    """
    kn = sog_mps / KNOT if math.isfinite(sog_mps) else 0.0
    if msg_type in (21, 27):
        return 180.0
    if class_b:
        return 180.0 if kn <= 2.0 else 30.0
    if nav_status in (NAV_AT_ANCHOR, NAV_MOORED, NAV_AGROUND) and kn <= 3.0:
        return 180.0
    if kn <= 14.0:
        return 10.0
    if kn <= 23.0:
        return 6.0
    return 2.0


@dataclass(frozen=True)
class AisFields:
    """The fields of an ``avalon_msgs/AisReport`` the tracker reads (SI, NaN = not
    available): dimensions from the antenna (m) stand in for a missing length or beam."""

    mmsi: int
    msg_type: int
    class_b: bool
    has_position: bool
    lat_deg: float
    lon_deg: float
    sog_mps: float
    cog_rad: float
    heading_rad: float
    nav_status: int
    length_m: float
    beam_m: float
    dim_to_bow_m: float
    dim_to_stern_m: float
    dim_to_port_m: float
    dim_to_starboard_m: float
    name: str


def tracker_report(f: AisFields, stamp_s: float) -> AisReport:
    """What the tracker is given of an AIS message received at ``stamp_s`` s: the position
    only when the message has one, a position-less message typed static (5, or 24 for
    class B), length and beam from the antenna dimensions when only those are known."""
    length, beam = f.length_m, f.beam_m
    if not math.isfinite(length) and math.isfinite(f.dim_to_bow_m) and math.isfinite(f.dim_to_stern_m):
        length = f.dim_to_bow_m + f.dim_to_stern_m
    if not math.isfinite(beam) and math.isfinite(f.dim_to_port_m) and math.isfinite(f.dim_to_starboard_m):
        beam = f.dim_to_port_m + f.dim_to_starboard_m
    msg_type = f.msg_type
    if not f.has_position and msg_type not in (5, 24):
        msg_type = 24 if f.class_b else 5  # static-only content
    return AisReport(
        mmsi=f.mmsi,
        stamp=stamp_s,
        msg_type=msg_type,
        lat_deg=f.lat_deg if f.has_position else math.nan,
        lon_deg=f.lon_deg if f.has_position else math.nan,
        sog_mps=f.sog_mps,
        cog_rad=f.cog_rad,
        heading_rad=f.heading_rad,
        nav_status=f.nav_status,
        length_m=length,
        beam_m=beam,
        name=f.name,
    )


@dataclass
class ContactTracker:
    """Contacts keyed by MMSI. Feed :meth:`update` with reports, :meth:`set_own_position`
    with our position, query :meth:`contacts` / :meth:`arrays` (which also prune)."""

    frame: FrameLike
    params: TrackerParams = field(default_factory=TrackerParams)
    counters: dict[str, int] = field(default_factory=lambda: {k: 0 for k in COUNTER_KEYS})
    _contacts: dict[int, Contact] = field(default_factory=dict, repr=False)
    _static: dict[int, tuple[float, float, str]] = field(default_factory=dict, repr=False)
    _pending: dict[int, tuple[float, float, float]] = field(default_factory=dict, repr=False)
    _own: tuple[float, float, float] | None = field(default=None, repr=False)

    # ---- inputs -----------------------------------------------------------------------
    def set_frame(self, frame: FrameLike) -> None:
        """Switch to another local frame (e.g. a new route origin): every contact's position
        is recomputed from its last reported latitude/longitude; velocities are unchanged.
        The own position must be given again in the new frame."""
        self.frame = frame
        for c in self._contacts.values():
            c.x, c.y = (float(v) for v in frame.to_ned(c.lat, c.lon))
        self._pending.clear()
        self._own = None

    def set_own_position(self, x: float, y: float, t: float) -> None:
        """Our NED position (m) at time ``t`` s, for the own-echo filter."""
        if math.isfinite(x) and math.isfinite(y):
            self._own = (x, y, t)

    def _count(self, key: str) -> str:
        self.counters[key] += 1
        return key

    def _merge_static(self, r: AisReport) -> bool:
        length = r.length_m if math.isfinite(r.length_m) and r.length_m > 0.0 else math.nan
        beam = r.beam_m if math.isfinite(r.beam_m) and r.beam_m > 0.0 else math.nan
        name = r.name.strip().rstrip("@").strip() if r.name else ""
        if math.isnan(length) and math.isnan(beam) and not name:
            return False
        old = self._static.get(r.mmsi, (math.nan, math.nan, ""))
        merged = (
            length if math.isfinite(length) else old[0],
            beam if math.isfinite(beam) else old[1],
            name or old[2],
        )
        self._static[r.mmsi] = merged
        c = self._contacts.get(r.mmsi)
        if c is not None:
            c.length, c.beam, c.name = merged
        return True

    def update(self, r: AisReport) -> str:
        """Apply one report; returns ``"accepted"``, ``"static_merged"`` or the counter name
        of the reason it was rejected.

        Steps: MMSI and own-echo checks, the static data merge, the plausibility of the
        position and speed, range and jump checks against the last track, then the
        velocity (reported, or from the track) and the new contact state.
        """
        self.counters["received"] += 1
        p = self.params
        if not (isinstance(r.mmsi, (int, np.integer)) and 0 < int(r.mmsi) <= 999_999_999):
            return self._count("bad_mmsi")
        if p.own_mmsi is not None and int(r.mmsi) == p.own_mmsi:
            return self._count("own_echo")
        has_static = self._merge_static(r)
        if r.msg_type in STATIC_TYPES:
            return self._count("static_merged") if has_static else self._count("not_available")
        if r.msg_type not in POSITION_TYPES:
            return self._count("unknown_type")
        fields = self._plausible(r)
        if isinstance(fields, str):
            return self._count(fields)
        lat, lon, sog, sog_known, cog, heading = fields
        x, y = self.frame.to_ned(lat, lon)
        if self._own is not None:
            rng = math.hypot(x - self._own[0], y - self._own[1])
            if rng <= p.own_echo_radius_m:
                return self._count("own_echo")
            if rng > p.max_range_m:
                return self._count("too_far")
        c = self._contacts.get(r.mmsi)
        if c is not None:
            verdict = self._check_jump(r, c, x, y)
            if verdict == "reset":
                c = None
            elif verdict is not None:
                return self._count(verdict)
        self._pending.pop(r.mmsi, None)
        vx, vy, vknown = self._velocity(c, x, y, r.stamp, sog, sog_known, cog, heading)
        static = self._static.get(r.mmsi, (math.nan, math.nan, ""))
        self._contacts[r.mmsi] = Contact(
            mmsi=int(r.mmsi),
            x=float(x),
            y=float(y),
            vx=vx,
            vy=vy,
            t_last=float(r.stamp),
            lat=lat,
            lon=lon,
            sog=sog if sog_known else math.nan,
            cog=cog,
            heading=heading,
            nav_status=int(r.nav_status),
            msg_type=int(r.msg_type),
            class_b=r.msg_type in CLASS_B_TYPES,
            velocity_known=vknown,
            length=static[0],
            beam=static[1],
            name=static[2],
            n_reports=c.n_reports + 1 if c is not None else 1,
        )
        return self._count("accepted")

    def _plausible(self, r: AisReport) -> tuple[float, float, float, bool, float, float] | str:
        """(lat deg, lon deg, sog m/s, sog known, cog rad, heading rad) of a position report,
        course and heading NaN when out of range; or the counter name of the rejection."""
        lat, lon = float(r.lat_deg), float(r.lon_deg)
        if not (math.isfinite(lat) and math.isfinite(lon)) or lat == 91.0 or lon == 181.0:
            return "not_available"
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            return "out_of_range"
        sog = float(r.sog_mps)
        sog_known = math.isfinite(sog) and abs(sog / KNOT - SOG_NOT_AVAILABLE_KN) > 0.05
        if sog_known and (sog < 0.0 or sog / KNOT > SOG_MAX_KN + 1e-6):
            return "sog_out_of_range"
        cog = float(r.cog_rad) if math.isfinite(r.cog_rad) and 0.0 <= r.cog_rad < 2.0 * math.pi else math.nan
        heading = (
            float(r.heading_rad)
            if math.isfinite(r.heading_rad) and 0.0 <= r.heading_rad < 2.0 * math.pi
            else math.nan
        )
        return lat, lon, sog, sog_known, cog, heading

    def _check_jump(self, r: AisReport, c: Contact, x: float, y: float) -> str | None:
        """None when the report continues ``c``'s track; ``"reset"`` when it and a pending
        report agree against the old track (which was wrong); else the rejection counter."""
        p = self.params
        dt = r.stamp - c.t_last
        if dt < 0.0:
            return "stale"
        if math.hypot(x - c.x, y - c.y) <= p.max_speed_mps * dt + p.jump_slack_m:
            return None
        pend = self._pending.get(r.mmsi)
        if (
            pend is not None
            and r.stamp >= pend[2]
            and (
                math.hypot(x - pend[0], y - pend[1]) <= p.max_speed_mps * (r.stamp - pend[2]) + p.jump_slack_m
            )
        ):
            # Two consistent reports against one old track: the old track was wrong.
            self._count("track_reset")
            del self._contacts[r.mmsi]
            return "reset"
        self._pending[r.mmsi] = (x, y, r.stamp)
        return "position_jump"

    def _velocity(
        self,
        c: Contact | None,
        x: float,
        y: float,
        stamp: float,
        sog: float,
        sog_known: bool,
        cog: float,
        heading: float,
    ) -> tuple[float, float, bool]:
        """(vx, vy) NED m/s and whether it is known: from SOG and course (COG, else heading),
        else from the track since the last report, else the contact's last velocity."""
        p = self.params
        course = cog if math.isfinite(cog) else heading
        if sog_known and (math.isfinite(course) or sog < 0.05):
            vx = sog * math.cos(course) if sog >= 0.05 else 0.0
            vy = sog * math.sin(course) if sog >= 0.05 else 0.0
            return vx, vy, True
        if not sog_known:
            self._count("sog_not_available")
        if c is not None and stamp - c.t_last >= p.track_velocity_min_dt_s:
            dt = stamp - c.t_last
            return (x - c.x) / dt, (y - c.y) / dt, True
        if c is not None:
            return c.vx, c.vy, c.velocity_known
        return 0.0, 0.0, False

    # ---- queries ----------------------------------------------------------------------
    def timeout_s(self, c: Contact) -> float:
        """How long (s) after its last report ``c`` is kept."""
        speed = math.hypot(c.vx, c.vy) if c.velocity_known else c.sog
        interval = expected_interval_s(c.nav_status, speed, c.class_b, c.msg_type)
        return max(self.params.min_timeout_s, self.params.timeout_factor * interval)

    def prune(self, t: float) -> list[int]:
        """Drop contacts not heard for longer than their timeout at time ``t``; returns MMSIs."""
        gone = [m for m, c in self._contacts.items() if t - c.t_last > self.timeout_s(c)]
        for m in gone:
            del self._contacts[m]
            self._pending.pop(m, None)
            self.counters["dropped_timeout"] += 1
        return gone

    def get(self, mmsi: int) -> Contact | None:
        """The stored contact (last report, not dead-reckoned) or None."""
        return self._contacts.get(mmsi)

    def __len__(self) -> int:
        return len(self._contacts)

    def contacts(self, t: float) -> list[Contact]:
        """Live contacts (pruned at ``t``), sorted by MMSI; use ``position_at(t)`` for DR."""
        self.prune(t)
        return [self._contacts[m] for m in sorted(self._contacts)]

    def arrays(self, t: float) -> ContactArrays:
        """Dead-reckoned positions at ``t`` s, velocities and radii of the live contacts."""
        cs = self.contacts(t)
        n = len(cs)
        mmsi = np.fromiter((c.mmsi for c in cs), dtype=np.int64, count=n)
        pos = np.empty((n, 2))
        vel = np.empty((n, 2))
        rad = np.empty(n)
        for i, c in enumerate(cs):
            pos[i] = c.position_at(t, self.timeout_s(c))
            vel[i] = (c.vx, c.vy)
            rad[i] = c.radius_m(self.params)
        return ContactArrays(mmsi, pos, vel, rad)


__all__ = [
    "AisReport",
    "Contact",
    "ContactArrays",
    "ContactTracker",
    "TrackerParams",
    "expected_interval_s",
    "KNOT",
    "COUNTER_KEYS",
]
