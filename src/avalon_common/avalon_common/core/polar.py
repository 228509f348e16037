"""Boat polar from the model: steady speed against true wind angle and speed.

For every true wind speed and every heading angle to the true wind, :func:`steady_state`
solves the model's steady straight-line equilibrium (yaw rate 0, surge, sway and yaw forces
balanced, both rudders at the angle that balances the yaw moment, heel quasi-static) with
``scipy.optimize.root``, and the boom angle is chosen to maximise the speed (coarse scan and
a bounded Brent refinement). The result is then expressed against the angle between the
true wind and the COURSE THROUGH THE WATER (heading plus leeway), which is what the
navigator plans with (the controller adds the leeway back, eq. 17), and the speed is the
speed through the water, ``hypot(u, v)``. Leeway at low speed is what closes the no-go zone.

Polars are cached on disk as ``polar-<params.digest()>-<grid>.npz`` in ``cache_dir``
(default ``$AVALON_CACHE_DIR`` or ``~/.cache/avalon``).
"""

from __future__ import annotations

import bisect
import hashlib
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar, root

from avalon_common.core.angles import wrap_pi, wrap_pi_array
from avalon_common.core.model import BoatParams, Environment, _eval

DEFAULT_TWS_GRID = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 17.0, 20.0)
DEFAULT_TWA_GRID_DEG_STEP = 5.0
_HEADING_ANGLES_DEG = tuple(range(10, 181, 5))
_SAIL_SCAN_DEG = tuple(range(-180, 1, 20))


class PolarError(ValueError):
    """Bad polar input or an unreadable cache file."""


@dataclass(frozen=True)
class SteadyState:
    """A steady straight-line sailing state, wind from starboard.

    u, v: m/s through the water (body frame); rudder: rad, both rudders; heel: rad;
    sail: rad boom angle; twa_heading: rad, true wind angle off the bow;
    twa_course: rad, true wind angle off the course through the water.
    """

    u: float
    v: float
    rudder: float
    heel: float
    sail: float
    twa_heading: float
    twa_course: float

    @property
    def speed(self) -> float:
        """Speed through the water, m/s."""
        return math.hypot(self.u, self.v)


def steady_state(
    params: BoatParams,
    tws: float,
    twa_heading: float,
    sail: float,
    guess: tuple[float, float, float, float] | None = None,
) -> SteadyState | None:
    """Steady state at true wind speed ``tws`` (m/s) from ``twa_heading`` rad off the bow
    (+ = from starboard) with boom angle ``sail`` (rad); None if there is no forward-moving
    equilibrium within the rudder limits.

    ``guess`` = (u, v, rudder, heel) starts the root finder (warm start).
    """
    k = params._k
    e = Environment(tws, twa_heading)._k
    scale = 1.0 / max(1.0, 0.5 * params.rho_air * params.sail_area_m2 * tws * tws)

    def resid(z: np.ndarray) -> list[float]:
        u, v, d, h = float(z[0]), float(z[1]), float(z[2]), float(z[3])
        xh, yh, n, heel_t, _, _ = _eval(k, e, 0.0, 0.0, 0.0, u, v, 0.0, h, d, d, sail, 0.0, False)
        return [xh * scale, yh * scale, n * scale, heel_t - h]

    x0 = guess if guess is not None else (0.3 * tws * max(0.2, math.sin(abs(twa_heading))), 0.0, 0.0, 0.0)
    sol = root(resid, np.asarray(x0, dtype=float), method="hybr", options={"xtol": 1e-8})
    u, v, d, h = (float(a) for a in sol.x)
    if not sol.success or u <= 1e-3 or abs(d) > params.rudder_limit_rad or abs(h) > 1.4:
        return None
    if max(abs(r) for r in resid(sol.x)) > 1e-6:
        return None
    twa_c = abs(wrap_pi(twa_heading - math.atan2(v, u)))
    return SteadyState(u, v, d, h, sail, twa_heading, twa_c)


def best_steady_state(
    params: BoatParams, tws: float, twa_heading: float, start: SteadyState | None = None
) -> SteadyState | None:
    """The steady state of maximum speed at this heading over all boom angles (wind from
    starboard, so the boom is in [-pi, 0]); None if nothing sails forward."""
    cache: dict[float, SteadyState | None] = {}
    last: list[SteadyState | None] = [start]

    def solve(s: float) -> SteadyState | None:
        key = round(s, 9)
        if key not in cache:
            prev = last[0]
            guess = (prev.u, prev.v, prev.rudder, prev.heel) if prev is not None else None
            st = steady_state(params, tws, twa_heading, s, guess)
            if st is None and guess is not None:
                st = steady_state(params, tws, twa_heading, s, None)
            cache[key] = st
            if st is not None:
                last[0] = st
        return cache[key]

    best: SteadyState | None = None
    for s_deg in _SAIL_SCAN_DEG:
        st = solve(math.radians(s_deg))
        if st is not None and (best is None or st.speed > best.speed):
            best = st
    if best is None:
        return None

    def neg_speed(s: float) -> float:
        st = solve(s)
        return -st.speed if st is not None else 0.0

    # Refine around the best scanned angle and, when it is elsewhere, around the previous
    # heading's optimum: the optimum moves smoothly with the heading except where the sail
    # switches between lift and drag modes, and the coarse scan alone can miss that basin.
    centres = [best.sail]
    if start is not None and abs(start.sail - best.sail) > math.radians(10.0):
        centres.append(start.sail)
    for centre in centres:
        lo = max(-math.pi, centre - math.radians(20.0))
        hi = min(0.0, centre + math.radians(20.0))
        last[0] = best
        res = minimize_scalar(
            neg_speed, bounds=(lo, hi), method="bounded", options={"xatol": math.radians(0.5)}
        )
        st = solve(float(res.x))
        if st is not None and st.speed > best.speed:
            best = st
    return best


def _upper_envelope(x_pts: np.ndarray, y_pts: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Max over the piecewise-linear segments (x_i, y_i)-(x_i+1, y_i+1) at each grid x; 0
    where no segment covers x. Handles a non-monotonic x sequence."""
    out = np.zeros_like(grid)
    for i in range(len(x_pts) - 1):
        xa, xb, ya, yb = x_pts[i], x_pts[i + 1], y_pts[i], y_pts[i + 1]
        if xb < xa:
            xa, xb, ya, yb = xb, xa, yb, ya
        sel = (grid >= xa - 1e-12) & (grid <= xb + 1e-12)
        if not np.any(sel):
            continue
        w = (grid[sel] - xa) / (xb - xa) if xb > xa else np.zeros(int(sel.sum()))
        out[sel] = np.maximum(out[sel], ya + w * (yb - ya))
    return out


@dataclass(frozen=True)
class Polar:
    """Steady boat speed through the water against true wind angle and speed.

    twa_grid: rad in [0, pi], angle between the true wind (from) and the course through the
    water. tws_grid: m/s, ascending. speeds: m/s, shape (len(tws_grid), len(twa_grid)).
    sails: optimal boom angle (rad) for wind from starboard (negate for port), NaN where the
    boat does not sail; leeways: heading minus course (rad, wind from starboard) likewise.
    """

    twa_grid: np.ndarray
    tws_grid: np.ndarray
    speeds: np.ndarray
    sails: np.ndarray
    leeways: np.ndarray
    digest: str = ""

    def __post_init__(self) -> None:
        if self.speeds.shape != (len(self.tws_grid), len(self.twa_grid)):
            raise PolarError(f"polar speeds shape {self.speeds.shape} does not match the grids")
        # Plain lists for the scalar fast path (bisect on floats beats numpy on scalars).
        object.__setattr__(self, "_twa", [float(a) for a in self.twa_grid])
        object.__setattr__(self, "_tws", [0.0] + [float(a) for a in self.tws_grid])
        rows = [[0.0] * len(self.twa_grid)] + [[float(v) for v in row] for row in self.speeds]
        object.__setattr__(self, "_rows", rows)

    def speed(self, twa: float, tws: float) -> float:
        """Steady speed (m/s) at true wind angle ``twa`` rad (either side, folded to
        [0, pi]) and true wind speed ``tws`` m/s (bilinear; 0 at tws 0, held at the
        grid's top speed beyond it)."""
        a = abs(wrap_pi(float(twa)))
        w = float(tws)
        if not (math.isfinite(a) and math.isfinite(w)):
            return math.nan
        if w <= 0.0:
            return 0.0
        ga, gw, rows = self._twa, self._tws, self._rows  # type: ignore[attr-defined]
        ia = min(max(bisect.bisect_right(ga, a) - 1, 0), len(ga) - 2)
        fa = (a - ga[ia]) / (ga[ia + 1] - ga[ia])
        fa = 0.0 if fa < 0.0 else (1.0 if fa > 1.0 else fa)
        if w >= gw[-1]:
            iw, fw = len(gw) - 2, 1.0
        else:
            iw = bisect.bisect_right(gw, w) - 1
            fw = (w - gw[iw]) / (gw[iw + 1] - gw[iw])
        r0, r1 = rows[iw], rows[iw + 1]
        s0 = r0[ia] + fa * (r0[ia + 1] - r0[ia])
        s1 = r1[ia] + fa * (r1[ia + 1] - r1[ia])
        return s0 + fw * (s1 - s0)

    def speed_array(self, twa: np.ndarray, tws: np.ndarray) -> np.ndarray:
        """:meth:`speed` over arrays (broadcast) of true wind angles (rad) and speeds (m/s):
        the same bilinear interpolation, folding and limits, in numpy (for routing)."""
        a = np.abs(np.mod(np.asarray(twa, dtype=float) + math.pi, 2.0 * math.pi) - math.pi)
        w = np.asarray(tws, dtype=float)
        a, w = np.broadcast_arrays(a, w)
        ga = self.twa_grid
        gw = np.concatenate([[0.0], self.tws_grid])
        rows = np.vstack([np.zeros(len(ga)), self.speeds])
        ia = np.clip(np.searchsorted(ga, a, side="right") - 1, 0, len(ga) - 2)
        fa = np.clip((a - ga[ia]) / (ga[ia + 1] - ga[ia]), 0.0, 1.0)
        wc = np.clip(w, 0.0, gw[-1])
        iw = np.clip(np.searchsorted(gw, wc, side="right") - 1, 0, len(gw) - 2)
        fw = np.clip((wc - gw[iw]) / (gw[iw + 1] - gw[iw]), 0.0, 1.0)
        s0 = rows[iw, ia] + fa * (rows[iw, ia + 1] - rows[iw, ia])
        s1 = rows[iw + 1, ia] + fa * (rows[iw + 1, ia + 1] - rows[iw + 1, ia])
        out = s0 + fw * (s1 - s0)
        return np.where(np.isfinite(a) & np.isfinite(w), out, np.nan)

    def speeds_at(self, tws: float, twa: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`speed` over an array of true wind angles (rad): the same
        operations in the same order, so every element equals :meth:`speed` bit for bit
        (the best-VMG searches call it with ~400 angles; the scalar loop was 30 % of a
        batch run)."""
        shape = np.shape(twa)
        a = np.abs(wrap_pi_array(np.ravel(np.asarray(twa, dtype=float))))
        w = float(tws)
        if not math.isfinite(w):
            return np.full(shape, math.nan)
        if w <= 0.0:
            return np.where(np.isfinite(a), 0.0, math.nan).reshape(shape)
        ga, gw, rows = self._twa, self._tws, self._rows  # type: ignore[attr-defined]
        g = np.asarray(ga)
        ia = np.clip(np.searchsorted(g, a, side="right") - 1, 0, len(ga) - 2)
        fa = np.clip((a - g[ia]) / (g[ia + 1] - g[ia]), 0.0, 1.0)
        if w >= gw[-1]:
            iw, fw = len(gw) - 2, 1.0
        else:
            iw = bisect.bisect_right(gw, w) - 1
            fw = (w - gw[iw]) / (gw[iw + 1] - gw[iw])
        r0, r1 = np.asarray(rows[iw]), np.asarray(rows[iw + 1])
        s0 = r0[ia] + fa * (r0[ia + 1] - r0[ia])
        s1 = r1[ia] + fa * (r1[ia + 1] - r1[ia])
        out = s0 + fw * (s1 - s0)
        return np.where(np.isfinite(a), out, math.nan).reshape(shape)

    def _best_vmg(self, tws: float, lo: float, hi: float, sign: float) -> tuple[float, float]:
        angles = np.linspace(lo, hi, int(round(math.degrees(hi - lo) * 4)) + 1)
        vmg = sign * self.speeds_at(tws, angles) * np.cos(angles)
        i = int(np.argmax(vmg))
        return float(angles[i]), float(vmg[i])

    def best_upwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s > 0) of the best velocity made good towards the wind."""
        return self._best_vmg(tws, 0.0, math.pi / 2, 1.0)

    def best_downwind(self, tws: float) -> tuple[float, float]:
        """(twa rad, vmg m/s > 0) of the best velocity made good away from the wind."""
        return self._best_vmg(tws, math.pi / 2, math.pi, -1.0)

    def no_go_angle(self, tws: float) -> float:
        """Half-angle (rad) of the no-go zone: the best upwind VMG angle. Sailing closer to
        the wind than this makes less progress to windward than beating at it."""
        return self.best_upwind(tws)[0]

    def scaled(self, factor: tuple[float, ...], twa_deg: tuple[float, ...] = ()) -> Polar:
        """This polar with every speed multiplied by ``factor``: one value for all angles, or
        values at the true wind angles ``twa_deg`` (|TWA| degrees, ascending; linear between
        them, held beyond). What a navigator's polar percentage does (the boat as sailed
        against its polar); the no-go angle and best VMGs follow from the scaled speeds."""
        f = np.asarray(factor, dtype=float)
        a = np.asarray(twa_deg, dtype=float)
        if f.ndim != 1 or len(f) == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0.0):
            raise PolarError("polar speed factors must be positive numbers")
        if len(f) > 1 and (len(a) != len(f) or np.any(np.diff(a) <= 0.0)):
            raise PolarError("polar speed factors need as many ascending wind angles (deg)")
        if len(f) == 1 and float(f[0]) == 1.0:
            return self
        k = (
            np.full(len(self.twa_grid), float(f[0]))
            if len(f) == 1
            else np.interp(np.degrees(self.twa_grid), a, f)
        )
        tag = hashlib.sha256(np.concatenate([f, a]).tobytes()).hexdigest()[:8]
        return Polar(
            self.twa_grid,
            self.tws_grid,
            self.speeds * k[None, :],
            self.sails,
            self.leeways,
            f"{self.digest}*{tag}",
        )

    def max_speed(self, tws: float) -> tuple[float, float]:
        """(twa rad, speed m/s) of the fastest point of sail at ``tws``."""
        angles = np.linspace(0.0, math.pi, 721)
        sp = self.speeds_at(tws, angles)
        i = int(np.argmax(sp))
        return float(angles[i]), float(sp[i])


def compute_polar(
    params: BoatParams,
    twa_grid: np.ndarray | None = None,
    tws_grid: np.ndarray | tuple[float, ...] | None = None,
) -> Polar:
    """Polar of ``params`` on ``twa_grid`` (rad in [0, pi], default every 5 deg) and
    ``tws_grid`` (m/s, default DEFAULT_TWS_GRID). Takes a few seconds on the defaults."""
    twa_g, tws_g = _grids(twa_grid, tws_grid)
    speeds = np.zeros((len(tws_g), len(twa_g)))
    sails = np.full_like(speeds, np.nan)
    leeways = np.full_like(speeds, np.nan)
    for i, tws in enumerate(tws_g):
        pts: list[SteadyState] = []
        prev: SteadyState | None = None
        for hdeg in _HEADING_ANGLES_DEG:
            st = best_steady_state(params, float(tws), math.radians(hdeg), prev)
            if st is not None:
                pts.append(st)
                prev = st
        if len(pts) < 2:
            continue
        xc = np.array([p.twa_course for p in pts])
        sp = np.array([p.speed for p in pts])
        # Mirror the sweep about dead downwind so the curve continues through twa = pi.
        speeds[i] = _upper_envelope(
            np.concatenate([xc, 2.0 * math.pi - xc[::-1]]), np.concatenate([sp, sp[::-1]]), twa_g
        )
        # Sail and leeway of the nearest solved point in course angle, where it sails.
        for j, a in enumerate(twa_g):
            if speeds[i, j] > 0.0:
                nearest = pts[int(np.argmin(np.abs(xc - a)))]
                sails[i, j] = nearest.sail
                leeways[i, j] = nearest.twa_course - nearest.twa_heading
    return Polar(twa_g, tws_g, speeds, sails, leeways, params.digest())


def _grids(
    twa_grid: np.ndarray | None, tws_grid: np.ndarray | tuple[float, ...] | None
) -> tuple[np.ndarray, np.ndarray]:
    if twa_grid is None:
        twa_g = np.radians(np.arange(0.0, 180.0 + 1e-9, DEFAULT_TWA_GRID_DEG_STEP))
    else:
        twa_g = np.asarray(twa_grid, dtype=float)
    tws_g = np.asarray(DEFAULT_TWS_GRID if tws_grid is None else tws_grid, dtype=float)
    if (
        twa_g.ndim != 1
        or len(twa_g) < 2
        or np.any(np.diff(twa_g) <= 0)
        or twa_g[0] < 0.0
        or twa_g[-1] > math.pi + 1e-12
    ):
        raise PolarError("twa_grid must be ascending angles in [0, pi] (rad), at least 2")
    if tws_g.ndim != 1 or len(tws_g) < 1 or np.any(np.diff(tws_g) <= 0) or tws_g[0] <= 0.0:
        raise PolarError("tws_grid must be ascending positive wind speeds (m/s)")
    return twa_g, tws_g


def default_cache_dir() -> Path:
    """``$AVALON_CACHE_DIR`` or ``~/.cache/avalon``."""
    env = os.environ.get("AVALON_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "avalon"


def polar_cache_path(
    params: BoatParams,
    cache_dir: str | Path | None = None,
    twa_grid: np.ndarray | None = None,
    tws_grid: np.ndarray | tuple[float, ...] | None = None,
) -> Path:
    """Cache file of this parameter set and grid."""
    twa_g, tws_g = _grids(twa_grid, tws_grid)
    grid_key = hashlib.sha256(np.concatenate([twa_g, [-1.0], tws_g]).tobytes()).hexdigest()[:8]
    base = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return base / f"polar-{params.digest()}-{grid_key}.npz"


def load_polar(
    params: BoatParams,
    cache_dir: str | Path | None = None,
    twa_grid: np.ndarray | None = None,
    tws_grid: np.ndarray | tuple[float, ...] | None = None,
) -> Polar:
    """The polar of ``params`` from the disk cache, computing and storing it on a miss."""
    path = polar_cache_path(params, cache_dir, twa_grid, tws_grid)
    if path.exists():
        try:
            with np.load(path) as z:
                return Polar(
                    z["twa_grid"], z["tws_grid"], z["speeds"], z["sails"], z["leeways"], str(z["digest"])
                )
        except (OSError, KeyError, ValueError) as exc:
            raise PolarError(f"polar cache file {path} is unreadable ({exc}); delete it") from None
    polar = compute_polar(params, twa_grid, tws_grid)
    path.parent.mkdir(parents=True, exist_ok=True)
    # Write to a temp file and rename, so a concurrent reader never sees half a file.
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez(
            tmp,
            twa_grid=polar.twa_grid,
            tws_grid=polar.tws_grid,
            speeds=polar.speeds,
            sails=polar.sails,
            leeways=polar.leeways,
            digest=np.array(polar.digest),
        )
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return polar


# ------------------------------------------------------------------ polar tables (qtVlm CSV)

KNOT_MPS = 1852.0 / 3600.0
_CSV_CORNER = ("twa\\tws", "twa/tws")


def read_polar_csv(path: str | Path, fallback: Polar | None = None) -> Polar:
    """A polar from a qtVlm / OpenCPN weather-routing CSV (what ``avalon polar --from-log``
    writes): semicolon-separated, first cell ``TWA\\TWS``, true wind speeds in knots across
    the first line, one row per true wind angle in degrees [0, 180] (ascending), boat speed
    through the water in knots in the cells.

    Empty cells (too few readings in a measured polar) take ``fallback``'s speed there
    scaled by the median measured/fallback ratio over the filled cells; without
    ``fallback`` they are 0 (not sailed, so never routed through). Rows are added at 0 deg
    (speed 0) and 180 deg (the last row's speeds) when the table stops short, so nothing is
    held outside it. The result has speeds only (``sails`` and ``leeways`` NaN): what routing
    needs. Raises :class:`PolarError` with a one-line message naming the problem.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise PolarError(f"polar file {p}: cannot read it ({exc})") from None
    twa_deg, tws_kn, kn = _parse_polar_table(text, str(p))
    filled = np.isfinite(kn)
    if fallback is not None and not filled.all():
        model = fallback.speed_array(np.radians(twa_deg)[:, None], (tws_kn * KNOT_MPS)[None, :]) / KNOT_MPS
        both = filled & (model > 0.0)
        ratio = float(np.median(kn[both] / model[both])) if np.any(both) else 1.0
        kn = np.where(filled, kn, ratio * model)
    kn = np.nan_to_num(kn, nan=0.0)
    if twa_deg[0] > 0.0:
        twa_deg, kn = np.concatenate([[0.0], twa_deg]), np.vstack([np.zeros(len(tws_kn)), kn])
    if twa_deg[-1] < 180.0:
        twa_deg, kn = np.concatenate([twa_deg, [180.0]]), np.vstack([kn, kn[-1]])
    speeds = (kn * KNOT_MPS).T  # Polar: rows are wind speeds
    nan = np.full(speeds.shape, np.nan)
    digest = "csv-" + hashlib.sha256(text.encode()).hexdigest()[:12]
    return Polar(np.radians(twa_deg), tws_kn * KNOT_MPS, speeds, nan, nan.copy(), digest)


def _parse_polar_table(text: str, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(twa deg, tws kn, speeds kn (rows twa, NaN = empty)) of a qtVlm table, checked."""
    lines = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines()) if ln.strip()]
    if not lines:
        raise PolarError(f"polar file {name}: empty")
    head_no, head = lines[0]
    cells = [c.strip() for c in head.split(";")]
    if len(cells) < 2:
        raise PolarError(f"polar file {name} line {head_no}: not semicolon-separated")
    if cells[0].lower() not in _CSV_CORNER:
        raise PolarError(f"polar file {name} line {head_no}: first cell must be TWA\\TWS, got {cells[0]!r}")
    tws = _numbers(cells[1:], name, head_no, "wind speed")
    if np.any(tws <= 0.0) or np.any(np.diff(tws) <= 0.0):
        raise PolarError(f"polar file {name} line {head_no}: wind speeds must be positive and ascending")
    twa: list[float] = []
    rows: list[np.ndarray] = []
    for no, ln in lines[1:]:
        row = [c.strip() for c in ln.split(";")]
        if len(row) != len(cells):
            raise PolarError(f"polar file {name} line {no}: {len(row)} cells, the header has {len(cells)}")
        twa.append(float(_numbers(row[:1], name, no, "wind angle")[0]))
        rows.append(_numbers(row[1:], name, no, "boat speed", empty_ok=True))
    a = np.asarray(twa)
    if len(a) < 2 or np.any(np.diff(a) <= 0.0) or a[0] < 0.0 or a[-1] > 180.0:
        raise PolarError(f"polar file {name}: wind angles must be at least 2, ascending, in [0, 180] deg")
    kn = np.vstack(rows)
    if np.any(kn < 0.0):
        raise PolarError(f"polar file {name}: negative boat speed")
    if not np.any(np.isfinite(kn)):
        raise PolarError(f"polar file {name}: no boat speed in any cell")
    return a, tws, kn


def _numbers(cells: list[str], name: str, line: int, what: str, empty_ok: bool = False) -> np.ndarray:
    out = np.full(len(cells), np.nan)
    for i, c in enumerate(cells):
        if c == "" and empty_ok:
            continue
        try:
            out[i] = float(c)
        except ValueError:
            raise PolarError(f"polar file {name} line {line}: {what} {c!r} is not a number") from None
        if not math.isfinite(out[i]):
            raise PolarError(f"polar file {name} line {line}: {what} {c!r} is not finite")
    return out
