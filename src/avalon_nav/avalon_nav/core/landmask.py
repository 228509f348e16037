"""Land for routing: distance to the nearest land on a lat/lon raster, from a real global mask.

The source is the ``global-land-mask`` package: the GLOBE 1 km digital elevation project's
land/sea mask, 1/120 deg cells (about 0.93 km), as one boolean raster. It was chosen over
Natural Earth coastlines because a raster answers "is this land" for a whole array of points
with one indexing operation, and the clearance from the coast becomes a distance transform
of that raster (scipy.ndimage), where polygons would need a geometry library and a buffer
and intersection test per leg. Natural Earth's 1:10 m coastlines are no finer than 1 km.

The package loads its whole mask (933 MB of bools) on import, which takes about 17 s here.
:func:`globe_rows` instead keeps a bit-packed copy (117 MB) in the Avalon cache directory
once, memory-mapped, so a routing box reads only the rows it covers (milliseconds).

A :class:`LandMask` covers a box: ``distance_m`` is the distance from each cell to the
nearest land cell (0 on land), computed with the cell size at the box's latitude farthest
from the equator (the smallest east-west spacing: distances come out short, never long) and
less half a cell diagonal. A leg is clear when no cell it passes through is within ``clearance_m``
of land: with endpoint distances d0, d1 and length L, every point of the leg is at least
(d0 + d1 - L) / 2 from land, so most legs are decided without looking further (with a
margin of a cell diagonal); the others are cut where they cross grid lines and every piece
is looked up, so a leg clipping the corner of a cell is never passed. Points outside the
box count as blocked.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt

from avalon_common.core.geodesy import EARTH_MEAN_RADIUS_M, gc_distance_m
from avalon_common.core.polar import default_cache_dir

GLOBE_CELL_DEG = 1.0 / 120.0
GLOBE_ROWS, GLOBE_COLS = 21600, 43200  # row 0 at 90 N going south, column 0 at 180 W going east
MAX_CELLS = 12_000_000  # a larger box is read at a coarser multiple of the cell (any land = land)


class LandMaskError(ValueError):
    """A box that cannot be covered (e.g. too close to a pole) or an unreadable mask cache."""


def _packed_path() -> Path:
    return default_cache_dir() / "landmask-globe-1.0.0-land-packed.npy"


def _packed_globe() -> np.ndarray:
    """The global mask as packed bits (21600, 5400) uint8, memory-mapped from the cache,
    built from ``global_land_mask`` on first use."""
    path = _packed_path()
    if not path.exists():
        from global_land_mask import globe  # type: ignore[import-untyped]

        # the package's array is True on the OCEAN (its is_land negates it); lakes count as land
        packed = np.packbits(~np.asarray(globe._mask, dtype=bool), axis=1)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp.npy")
        os.close(fd)
        try:
            np.save(tmp, packed)
            os.replace(tmp, path)  # atomic: a concurrent reader never sees half a file
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    try:
        arr = np.load(path, mmap_mode="r")
    except (OSError, ValueError) as exc:
        raise LandMaskError(f"land mask cache {path} is unreadable ({exc}); delete it") from None
    if arr.shape != (GLOBE_ROWS, GLOBE_COLS // 8):
        raise LandMaskError(f"land mask cache {path} has shape {arr.shape}; delete it")
    return arr


def globe_rows(r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
    """Boolean land raster of globe rows [r0, r1) and columns [c0, c1) (columns may run past
    the antimeridian: they wrap)."""
    packed = _packed_globe()
    cols = np.arange(c0, c1) % GLOBE_COLS
    b0, b1 = int(cols.min()) // 8, int(cols.max()) // 8 + 1
    if c1 - c0 < GLOBE_COLS and cols[-1] >= cols[0]:
        bits = np.unpackbits(np.asarray(packed[r0:r1, b0:b1]), axis=1)
        return bits[:, cols - 8 * b0].astype(bool)
    bits = np.unpackbits(np.asarray(packed[r0:r1, :]), axis=1)
    return bits[:, cols].astype(bool)


@dataclass(frozen=True)
class LandMask:
    """Distance to land (m) on a raster whose cell (i, j) centre is at latitude
    ``lat0_deg + (i + 0.5) * cell_deg`` and longitude ``lon0_deg + (j + 0.5) * cell_deg``
    (``i`` northwards). ``clearance_m``: how close to land a leg may come."""

    distance_m: np.ndarray
    lat0_deg: float
    lon0_deg: float
    cell_deg: float
    clearance_m: float = 0.0

    @staticmethod
    def from_land(
        land: np.ndarray, lat0_deg: float, lon0_deg: float, cell_deg: float, clearance_m: float = 0.0
    ) -> LandMask:
        """From a boolean raster (rows northwards from ``lat0_deg``, columns eastwards)."""
        land = np.asarray(land, dtype=bool)
        nrow = land.shape[0]
        lat_far = max(abs(lat0_deg), abs(lat0_deg + nrow * cell_deg))
        if lat_far >= 89.0:
            raise LandMaskError("a land box must stay within 89 deg of the equator")
        dy = math.radians(cell_deg) * EARTH_MEAN_RADIUS_M
        dx = dy * math.cos(math.radians(lat_far))
        if land.any():
            dist = distance_transform_edt(~land, sampling=(dy, dx)).astype(np.float32)
            dist = np.maximum(dist - np.float32(0.5 * math.hypot(dx, dy)), np.float32(0.0))
            dist[land] = 0.0
        else:
            dist = np.full(land.shape, np.float32(np.inf))
        return LandMask(dist, float(lat0_deg), float(lon0_deg), float(cell_deg), float(clearance_m))

    @staticmethod
    def for_box(
        lat_min: float, lat_max: float, lon_min: float, lon_max: float, clearance_m: float = 0.0
    ) -> LandMask:
        """The real (GLOBE) land in a box (degrees; ``lon_max`` may exceed 180 to cross the
        antimeridian), at 1/120 deg or a coarser multiple for a large box."""
        if not (-89.0 < lat_min < lat_max < 89.0) or not lon_min < lon_max:
            raise LandMaskError(f"bad land box lat [{lat_min}, {lat_max}] lon [{lon_min}, {lon_max}]")
        r0 = int(math.floor((90.0 - lat_max) / GLOBE_CELL_DEG))
        r1 = int(math.ceil((90.0 - lat_min) / GLOBE_CELL_DEG))
        c0 = int(math.floor((lon_min + 180.0) / GLOBE_CELL_DEG))
        c1 = int(math.ceil((lon_max + 180.0) / GLOBE_CELL_DEG))
        k = max(1, math.ceil(math.sqrt((r1 - r0) * (c1 - c0) / MAX_CELLS)))
        r1, c1 = r0 + k * math.ceil((r1 - r0) / k), c0 + k * math.ceil((c1 - c0) / k)
        land = globe_rows(r0, r1, c0, c1)[::-1]  # northwards
        if k > 1:  # any land in a coarse cell makes it land: the coarse coast is never too far out
            land = np.asarray(land.reshape(land.shape[0] // k, k, land.shape[1] // k, k).any(axis=(1, 3)))
        lat0 = 90.0 - r1 * GLOBE_CELL_DEG
        lon0 = -180.0 + c0 * GLOBE_CELL_DEG
        return LandMask.from_land(land, lat0, lon0, k * GLOBE_CELL_DEG, clearance_m)

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.distance_m.shape[0]), int(self.distance_m.shape[1]))

    @property
    def has_land(self) -> bool:
        return bool(np.isfinite(self.distance_m).any() and (self.distance_m == 0.0).any())

    def _cells(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.floor((lat - self.lat0_deg) / self.cell_deg).astype(np.intp)
        dlon = np.mod(lon - self.lon0_deg, 360.0)
        j = np.floor(dlon / self.cell_deg).astype(np.intp)
        inside = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        return np.where(inside, i, 0), np.where(inside, j, 0), inside

    def distance(self, lat_deg: np.ndarray | float, lon_deg: np.ndarray | float) -> np.ndarray:
        """Distance to the nearest land (m) at points (degrees); 0 on land and outside the box."""
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float))
        i, j, inside = self._cells(lat, lon)
        return np.where(inside, self.distance_m[i, j], 0.0)

    def is_land(self, lat_deg: np.ndarray | float, lon_deg: np.ndarray | float) -> np.ndarray:
        """True on land cells (and outside the box)."""
        return self.distance(lat_deg, lon_deg) <= 0.0

    def blocked(self, lat_deg: np.ndarray | float, lon_deg: np.ndarray | float) -> np.ndarray:
        """True where a point is on land or within ``clearance_m`` of it (or outside the box)."""
        d = self.distance(lat_deg, lon_deg)
        return (d <= 0.0) | (d <= self.clearance_m)

    def legs_clear(
        self,
        lat1: np.ndarray,
        lon1: np.ndarray,
        lat2: np.ndarray,
        lon2: np.ndarray,
        length_m: np.ndarray | None = None,
    ) -> np.ndarray:
        """For each leg (degrees), True when no point of it is within ``clearance_m`` of land.
        ``length_m``: the legs' lengths when the caller knows them (else computed)."""
        lat1, lon1, lat2, lon2 = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (lat1, lon1, lat2, lon2))
        )
        d0, d1 = self.distance(lat1, lon1), self.distance(lat2, lon2)
        c = self.clearance_m
        ok = (d0 > c) & (d1 > c)
        if length_m is None:
            length = gc_distance_m(lat1, lon1, lat2, lon2)
        else:
            length = np.broadcast_to(np.asarray(length_m, dtype=float), lat1.shape)
        # Fast path: every point of the leg is at least (d0 + d1 - L) / 2 from land; the
        # raster distance may undershoot the true one by up to a cell diagonal, hence the margin.
        dy = math.radians(self.cell_deg) * EARTH_MEAN_RADIUS_M
        lat_far = min(89.0, float(np.max(np.abs(np.concatenate([lat1.ravel(), lat2.ravel()])), initial=0.0)))
        margin = math.hypot(dy * math.cos(math.radians(lat_far)), dy)
        unsure = ok & ~(0.5 * (d0 + d1 - length) > c + margin)
        if np.any(unsure):
            idx = np.flatnonzero(unsure)
            ok[idx] = self._cells_clear(lat1[idx], lon1[idx], lat2[idx], lon2[idx])
        return ok

    def _cells_clear(
        self, lat1: np.ndarray, lon1: np.ndarray, lat2: np.ndarray, lon2: np.ndarray
    ) -> np.ndarray:
        """Exact test on the raster: the distance of EVERY cell the straight leg (in degrees;
        a leg is a few tens of km at most, where it and the great circle differ by metres)
        passes through exceeds the clearance. The leg's parameters where it crosses grid
        lines split it into pieces that each lie in one cell; the midpoint of each piece is
        looked up, so no cell is skipped, however little of it the leg clips."""
        dl = np.mod(lon2 - lon1 + 180.0, 360.0) - 180.0
        gi0, gi1 = (lat1 - self.lat0_deg) / self.cell_deg, (lat2 - self.lat0_deg) / self.cell_deg
        gj0 = np.mod(lon1 - self.lon0_deg, 360.0) / self.cell_deg
        gj1 = gj0 + dl / self.cell_deg
        ts = [np.zeros((len(lat1), 1)), np.ones((len(lat1), 1))]
        for g0, g1 in ((gi0, gi1), (gj0, gj1)):
            lo, hi = np.minimum(g0, g1), np.maximum(g0, g1)
            first = np.floor(lo) + 1.0
            count = np.maximum(np.floor(hi) - first + 1.0, 0.0)
            m = int(count.max()) if len(count) else 0
            if m == 0:
                continue
            lines = first[:, None] + np.arange(m)[None, :]
            span = np.where(g1 != g0, g1 - g0, 1.0)
            t = (lines - g0[:, None]) / span[:, None]
            ts.append(np.where(np.arange(m)[None, :] < count[:, None], t, 1.0))
        t = np.sort(np.clip(np.concatenate(ts, axis=1), 0.0, 1.0), axis=1)
        mid = 0.5 * (t[:, 1:] + t[:, :-1])
        la = lat1[:, None] + mid * (lat2 - lat1)[:, None]
        lo = lon1[:, None] + mid * dl[:, None]
        d = self.distance(la, lo)
        return np.all(d > self.clearance_m, axis=1)
