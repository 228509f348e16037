"""Sailing geometry shared by skipper, navigator, avoidance and the encounter simulation.

Frames: local NED (x north, y east, metres). Headings and wind directions are compass
angles in rad, [0, 2pi), clockwise from north; the true wind direction ``twd`` is where the
wind comes FROM. Relative angles are (-pi, pi], positive to starboard.

Tack sign convention used throughout the package: ``+1`` = starboard tack (wind comes over
the starboard side, ``signed_diff(twd, heading) > 0``), ``-1`` = port tack. The heading that
sails at true wind angle ``twa`` on tack ``s`` is ``twd - s * twa``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from avalon_common.core.angles import signed_diff, wrap_2pi


@runtime_checkable
class PolarLike(Protocol):
    """What the navigation core needs of ``avalon_common.core.polar.Polar``."""

    def speed(self, twa: float, tws: float) -> float:
        """Boat speed (m/s) at true wind angle ``twa`` (rad, [0, pi]) and true wind speed ``tws`` (m/s)."""
        ...

    def best_upwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s > 0) of the best upwind VMG."""
        ...

    def best_downwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s > 0) of the best downwind VMG."""
        ...

    def no_go_angle(self, tws: float) -> float:
        """Smallest true wind angle (rad) with usable speed."""
        ...


class PointOfSail(str, enum.Enum):
    """Point of sail of a heading relative to the true wind."""

    IN_IRONS = "in_irons"
    CLOSE_HAULED = "close_hauled"
    CLOSE_REACH = "close_reach"
    BEAM_REACH = "beam_reach"
    BROAD_REACH = "broad_reach"
    RUNNING = "running"


def true_wind_angle(heading: float, twd: float) -> float:
    """Where the true wind comes from relative to the bow, rad (-pi, pi], + = from starboard."""
    return signed_diff(twd, heading)


def tack_of(heading: float, twd: float) -> int:
    """+1 starboard tack (wind from starboard), -1 port tack; dead up/downwind counts as starboard."""
    rel = true_wind_angle(heading, twd)
    if abs(rel) >= math.pi - 1e-12:
        return 1
    return 1 if rel >= 0.0 else -1


def heading_on_tack(twd: float, twa: float, tack: int) -> float:
    """Compass heading (rad) that sails at true wind angle ``twa`` (rad, >= 0) on ``tack`` (+1/-1)."""
    return float(wrap_2pi(twd - tack * twa))


def point_of_sail(heading: float, twd: float, no_go_rad: float, close_hauled_rad: float) -> PointOfSail:
    """Classify ``heading`` against the true wind from ``twd``.

    ``no_go_rad`` and ``close_hauled_rad`` (the best upwind angle) come from the polar; the
    reach/run boundaries are the conventional 75/105/150 degrees.
    """
    a = abs(true_wind_angle(heading, twd))
    if a < no_go_rad - 1e-9:
        return PointOfSail.IN_IRONS
    if a < max(close_hauled_rad, no_go_rad) + math.radians(10.0):
        return PointOfSail.CLOSE_HAULED
    if a < math.radians(75.0):
        return PointOfSail.CLOSE_REACH
    if a < math.radians(105.0):
        return PointOfSail.BEAM_REACH
    if a < math.radians(150.0):
        return PointOfSail.BROAD_REACH
    return PointOfSail.RUNNING


def bearing_to(x0: float, y0: float, x1: float, y1: float) -> float:
    """Compass bearing (rad, [0, 2pi)) from NED point (x0, y0) to (x1, y1); 0 if they coincide."""
    return float(wrap_2pi(math.atan2(y1 - y0, x1 - x0)))


def unit(heading: float) -> tuple[float, float]:
    """NED unit vector (north, east) of a compass heading (rad)."""
    return math.cos(heading), math.sin(heading)


def course_time(dx: float, dy: float, twd: float, tws: float, polar: PolarLike) -> float:
    """Shortest time (s) to cover the NED displacement (dx, dy) m in a steady true wind.

    The best of: the direct course at polar speed, and the two-board beat or run at the
    polar-optimal VMG angles (any split of the two boards, no manoeuvre losses). ``inf`` when
    nothing makes progress (e.g. no wind).
    """
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return 0.0
    if not (math.isfinite(tws) and math.isfinite(twd)):
        return math.inf
    best = math.inf
    brg = math.atan2(dy, dx)
    v_direct = polar.speed(abs(true_wind_angle(brg, twd)), tws)
    if v_direct > 1e-6:
        best = dist / v_direct
    for twa, _vmg in (polar.best_upwind(tws), polar.best_downwind(tws)):
        t1, t2 = board_times(dx, dy, twd, twa, polar.speed(twa, tws))
        if t1 >= -1e-9 and t2 >= -1e-9:
            best = min(best, float(max(t1, 0.0) + max(t2, 0.0)))
    return best


def board_times(dx: float, dy: float, twd: float, twa: float, speed_mps: float) -> tuple[float, float]:
    """(s on starboard tack, s on port tack) that cover the NED displacement (dx, dy) m with
    two boards at true wind angle ``twa`` rad on either tack at ``speed_mps``, wind from
    ``twd``. A negative time means that board would have to be sailed backwards (the target
    lies outside that tack's layline); (inf, inf) when the boards are parallel or the speed
    is zero."""
    if not speed_mps > 1e-6:
        return math.inf, math.inf
    h1 = heading_on_tack(twd, twa, 1)
    h2 = heading_on_tack(twd, twa, -1)
    m = np.array([[math.cos(h1), math.cos(h2)], [math.sin(h1), math.sin(h2)]]) * speed_mps
    if abs(np.linalg.det(m)) < 1e-9:
        return math.inf, math.inf
    t1, t2 = np.linalg.solve(m, np.array([dx, dy]))
    return float(t1), float(t2)


class PolarCache:
    """Wraps a polar and memoises ``best_upwind``/``best_downwind``/``no_go_angle`` per true
    wind speed rounded to ``resolution_mps`` (they search a grid and cost ~1 ms each in
    ``avalon_common.core.polar``; the navigator asks every control tick). ``speed`` passes
    through unchanged."""

    def __init__(self, polar: PolarLike, resolution_mps: float = 0.01, max_entries: int = 4096) -> None:
        self.polar = polar
        self.resolution = resolution_mps
        self.max_entries = max_entries
        self._cache: dict[tuple[str, int], Any] = {}  # a tuple or a float, by method

    def _key(self, name: str, tws: float) -> tuple[str, int]:
        return name, round(float(tws) / self.resolution)

    def _get(self, name: str, tws: float) -> Any:
        key = self._key(name, tws)
        hit = self._cache.get(key)
        if hit is None:
            if len(self._cache) >= self.max_entries:
                self._cache.clear()
            hit = getattr(self.polar, name)(key[1] * self.resolution)
            self._cache[key] = hit
        return hit

    def speed(self, twa: float, tws: float) -> float:
        """Boat speed (m/s) at ``twa`` rad and ``tws`` m/s (not cached)."""
        return self.polar.speed(twa, tws)

    def best_upwind(self, tws: float) -> tuple[float, float]:
        """Cached ``best_upwind``."""
        return self._get("best_upwind", tws)

    def best_downwind(self, tws: float) -> tuple[float, float]:
        """Cached ``best_downwind``."""
        return self._get("best_downwind", tws)

    def no_go_angle(self, tws: float) -> float:
        """Cached ``no_go_angle``."""
        return self._get("no_go_angle", tws)


def cached(polar: PolarLike) -> PolarLike:
    """``polar`` wrapped in a :class:`PolarCache` (unless it already is one)."""
    return polar if isinstance(polar, PolarCache) else PolarCache(polar)


@dataclass(frozen=True)
class AnalyticPolar:
    """A smooth stand-in polar with the AVALON order of magnitude (top speed ~3 m/s = 6 kn).

    Used by this package's tests, the encounter Monte Carlo and benchmarks when the real
    ``avalon_common.core.polar`` is not available. speed = v_max(tws) * f(twa), zero inside
    ``no_go_deg``, peaking on a beam reach and falling to ``run_fraction`` dead downwind.
    """

    no_go_deg: float = 38.0
    speed_per_tws: float = 0.45
    max_speed_mps: float = 3.1
    run_fraction: float = 0.62

    def _f(self, twa: np.ndarray) -> np.ndarray:
        a = np.abs(np.asarray(twa, dtype=float))
        ng = math.radians(self.no_go_deg)
        up = np.clip((a - ng) / (math.pi / 2 - ng), 0.0, 1.0) ** 0.45
        down = 1.0 - (1.0 - self.run_fraction) * np.clip((a - math.pi / 2) / (math.pi / 2), 0.0, 1.0) ** 1.5
        return np.where(a <= math.pi / 2, up, down)

    def _vmax(self, tws: float) -> float:
        return float(min(self.speed_per_tws * max(tws, 0.0), self.max_speed_mps))

    def speed(self, twa: float, tws: float) -> float:
        """Boat speed (m/s) at |twa| rad and tws m/s."""
        a = abs(float(twa))
        ng = math.radians(self.no_go_deg)
        if a <= math.pi / 2:
            f = min(max((a - ng) / (math.pi / 2 - ng), 0.0), 1.0) ** 0.45
        else:
            f = 1.0 - (1.0 - self.run_fraction) * min((a - math.pi / 2) / (math.pi / 2), 1.0) ** 1.5
        return self._vmax(tws) * f

    def _best(self, tws: float, sign: float) -> tuple[float, float]:
        grid = np.radians(np.arange(0.0, 180.01, 0.25))
        vmg = sign * self._vmax(tws) * self._f(grid) * np.cos(grid)
        i = int(np.argmax(vmg))
        return float(grid[i]), float(max(vmg[i], 0.0))

    def best_upwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s) maximising upwind VMG."""
        return self._best(tws, 1.0)

    def best_downwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s) maximising downwind VMG."""
        return self._best(tws, -1.0)

    def no_go_angle(self, tws: float) -> float:
        """No-go half angle, rad."""
        return math.radians(self.no_go_deg)
