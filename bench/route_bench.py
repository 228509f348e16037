"""Weather-routing benchmarks (avalon_nav.core.routing) and the side-by-side against the
pure-Python ``weatherrouting`` library (dakk/libweatherrouting, pinned in requirements.txt).

Run: `scripts/avalon bench route.` from the repo root.

The field: an analytic moving low (``MovingLowField``: 15 m/s vortex over a 12 m/s
southerly background, with a front) and a uniform 1 m/s eastward current, sampled on a
0.25 deg grid (lat 25..55 N, lon 70..30 W) every hour for 5 days, written to GRIB 2
through eccodes and read back with ``read_grib`` — the router reads what a real forecast
would give it. The current makes 1,000 NM in 5 days possible for this small boat.

Times are CPU seconds of this process (``time.process_time``; numpy runs these on one
core), so a loaded shared machine does not inflate them; wall times are printed beside.

* ``route.compute_s_1000nm``: one route of about 1,040 NM (38 N 62 W to 38 N 40 W; hourly
  isochrones, 5 deg headings, 1 deg sectors, the real land mask of the box), median of 3.
* ``route.eta_vs_reference`` and ``route.speedup_vs_reference``: the same polar (the
  model's, written in the library's polar format, knots), the same GRIB field (the library
  asks our field for wind through its ``Grib`` interface), the same start and destination
  (about 250 NM, 38 N 62 W to 40 N 57 W), hourly steps, and wind only (the library has no
  current), no land. Values: Avalon's ETA / the library's, and the library's compute time /
  Avalon's (Avalon: median of 3; the library: one run).

How the methods differ: both expand every isochrone point along headings every 5 deg and
prune in 1 deg sectors seen from the start. ``weatherrouting``'s LinearBestIsoRouter drops
every candidate that is not closer to the destination than its parent and keeps, per
sector, the one nearest the destination; it declares arrival at the first whole step
where a point is within ``min_increase`` (10 NM) and one hour's run of the destination,
so its ETA is a whole number of steps and its route ends up to 10 NM short. Avalon keeps
per sector the farthest candidate from the start (the isochrone's edge) and the nearest
to the destination among those that progressed; it applies the polar's no-go zone,
tack/gybe penalties (0 here, as the library has none), and finishes with an exact direct
leg inside the step. Avalon is vectorised numpy over (points x headings); the library
runs per point in Python with ``latlon3`` objects.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.registry import benchmark

_SRC = Path(__file__).resolve().parents[1] / "src"
for _pkg in ("avalon_common", "avalon_nav"):
    if str(_SRC / _pkg) not in sys.path:
        sys.path.insert(0, str(_SRC / _pkg))

T0 = 1_704_067_200.0  # 2024-01-01 00:00 UTC
START_1000 = (38.0, -62.0)
DEST_1000 = (38.0, -40.0)
START_REF = (38.0, -62.0)
DEST_REF = (40.0, -57.0)
_CACHE: dict[str, object] = {}


def _polar():  # type: ignore[no-untyped-def]
    from avalon_common.core.model import BoatParams
    from avalon_common.core.polar import load_polar

    return load_polar(BoatParams())


def _field():  # type: ignore[no-untyped-def]
    """The 5-day hourly 0.25 deg field, through a GRIB 2 file (built once per process)."""
    if "field" not in _CACHE:
        from avalon_common.core.weather import MovingLowField, read_grib, write_grib

        low = MovingLowField(
            lat0_deg=44.0,
            lon0_deg=-62.0,
            t0_s=T0,
            move_east_mps=7.0,
            move_north_mps=1.0,
            vmax_mps=15.0,
            rmax_m=250e3,
            bg_u=0.0,
            bg_v=12.0,
            current_u=1.0,
        )
        lat = np.arange(25.0, 55.0 + 1e-9, 0.25)
        lon = np.arange(-70.0, -30.0 + 1e-9, 0.25)
        times = T0 + 3600.0 * np.arange(0, 121)
        tmp = Path(tempfile.mkdtemp(prefix="avalon-route-bench-"))
        t = time.perf_counter()
        path = write_grib(tmp / "low-5d-0p25-hourly.grib2", low, lat, lon, times, edition=2)
        fld = read_grib([path])
        print(
            f"  field: {len(lat)}x{len(lon)} x {len(times)} steps, "
            f"{path.stat().st_size / 1e6:.0f} MB GRIB 2, "
            f"written and read in {time.perf_counter() - t:.1f} s"
        )
        _CACHE["field"], _CACHE["grib"] = fld, path
    return _CACHE["field"]


@benchmark("route.compute_s_1000nm", unit="s", goal="<= 5")
def compute_s_1000nm() -> float:
    """One ~1,040 NM route over the 5-day hourly 0.25 deg field, median of 3 runs."""
    from avalon_common.core.geodesy import gc_distance_m
    from avalon_nav.core.landmask import LandMask
    from avalon_nav.core.routing import RouteOptions, compute_route, land_box

    polar, fld = _polar(), _field()
    land = LandMask.for_box(*land_box(START_1000, DEST_1000), clearance_m=1000.0)
    opts = RouteOptions(step_s=3600.0)
    times, walls = [], []
    route = None
    for _ in range(3):
        t, w = time.process_time(), time.perf_counter()
        route = compute_route(polar, fld, START_1000, DEST_1000, T0, opts, land)
        times.append(time.process_time() - t)
        walls.append(time.perf_counter() - w)
    assert route is not None
    d = float(gc_distance_m(*START_1000, *DEST_1000)) / 1852.0
    print(
        f"  direct {d:.0f} NM, route {route.distance_m / 1852.0:.0f} NM, ETA {route.eta_s / 3600.0:.1f} h, "
        f"{len(route.isochrones)} isochrones; CPU {', '.join(f'{x:.2f}' for x in times)} s, "
        f"wall {', '.join(f'{x:.2f}' for x in walls)} s"
    )
    return statistics.median(times)


def _reference_polar_file(polar, path: Path) -> Path:  # type: ignore[no-untyped-def]
    """The polar in weatherrouting's format: TWS (kn) across, TWA (deg) down, speed (kn)."""
    kn = 3600.0 / 1852.0
    lines = ["TWA\\TWS\t" + "\t".join(f"{w * kn:.2f}" for w in polar.tws_grid)]
    for j, a in enumerate(polar.twa_grid):
        lines.append(
            f"{math.degrees(a):.0f}\t"
            + "\t".join(f"{polar.speeds[i, j] * kn:.4f}" for i in range(len(polar.tws_grid)))
        )
    path.write_text("\n".join(lines) + "\n")
    return path


def _compare() -> dict[str, float]:
    """Run Avalon and the reference on the same problem once per process."""
    if "compare" in _CACHE:
        return _CACHE["compare"]  # type: ignore[return-value]
    import weatherrouting  # type: ignore[import-untyped]
    from weatherrouting.grib import Grib  # type: ignore[import-untyped]
    from weatherrouting.routers.linearbestisorouter import LinearBestIsoRouter  # type: ignore[import-untyped]

    from avalon_common.core.weather import speed_dir_from
    from avalon_nav.core.routing import RouteOptions, compute_route

    polar = _polar()
    fld = dataclasses.replace(_field(), current_u=None, current_v=None)  # wind only, as the library

    class FieldGrib(Grib):  # type: ignore[misc]
        def get_wind_at(self, t: dt.datetime, lat: float, lon: float):  # type: ignore[no-untyped-def]
            ts = t.replace(tzinfo=dt.timezone.utc).timestamp()
            if not (fld.t_start_s <= ts <= fld.t_end_s) or not bool(fld.covers(lat, lon)):
                return None
            s, d = speed_dir_from(*fld.wind(lat, lon, ts))
            return (math.degrees(float(d)), float(s))

    tmp = Path(tempfile.mkdtemp(prefix="avalon-route-ref-"))
    ref_polar = weatherrouting.Polar(str(_reference_polar_file(polar, tmp / "avalon.pol")))
    start_dt = dt.datetime.fromtimestamp(T0, tz=dt.timezone.utc).replace(tzinfo=None)
    t, w = time.process_time(), time.perf_counter()
    routing = weatherrouting.Routing(
        LinearBestIsoRouter, ref_polar, [START_REF, DEST_REF], FieldGrib(), start_dt, START_REF
    )
    res = None
    while not routing.end:
        res = routing.step()
    ref_s, ref_wall = time.process_time() - t, time.perf_counter() - w
    assert res is not None
    ref_eta = (res.time - start_dt).total_seconds()
    ours = []
    route = None
    opts = RouteOptions(step_s=3600.0, tack_penalty_s=0.0, gybe_penalty_s=0.0)
    for _ in range(3):
        t = time.process_time()
        route = compute_route(polar, fld, START_REF, DEST_REF, T0, opts)
        ours.append(time.process_time() - t)
    assert route is not None
    ours_s = statistics.median(ours)
    print(
        f"  reference: ETA {ref_eta / 3600.0:.1f} h in {ref_s:.1f} s CPU ({ref_wall:.1f} s wall, "
        f"{len(res.path)} points); avalon: ETA {route.eta_s / 3600.0:.2f} h in {ours_s:.3f} s CPU"
    )
    out = {"eta_ratio": route.eta_s / ref_eta, "speedup": ref_s / ours_s}
    _CACHE["compare"] = out
    return out


@benchmark("route.eta_vs_reference", unit="ratio", goal="<= 1.0")
def eta_vs_reference() -> float:
    """Avalon's ETA / weatherrouting's on the same ~250 NM problem."""
    return _compare()["eta_ratio"]


@benchmark("route.speedup_vs_reference", unit="x", goal=">= 10")
def speedup_vs_reference() -> float:
    """weatherrouting's compute time / Avalon's on the same ~250 NM problem."""
    return _compare()["speedup"]


if __name__ == "__main__":
    for fn in (compute_s_1000nm, eta_vs_reference, speedup_vs_reference):
        print(fn.__name__, fn())


# --- land: a campaign of random coastal passages -------------------------------------------------

LAND_BOX = (47.0, 50.5, -6.0, -1.0)  # Brittany, the Channel Islands and the Cotentin: coast everywhere
LAND_PAIRS = 50
LAND_SEED = 20240117
CLEARANCE_M = 500.0


def _coastal_pairs(
    land, rng: np.random.Generator, n: int
) -> list[tuple[tuple[float, float], tuple[float, float]]]:  # type: ignore[no-untyped-def]
    """``n`` (start, destination) pairs of sea points 1-10 km off the coast, 10-40 NM apart."""
    from avalon_common.core.geodesy import gc_distance_m

    lat = rng.uniform(LAND_BOX[0] + 0.2, LAND_BOX[1] - 0.2, 200_000)
    lon = rng.uniform(LAND_BOX[2] + 0.2, LAND_BOX[3] - 0.2, 200_000)
    d = land.distance(lat, lon)
    sel = (d > 1000.0) & (d < 10_000.0)
    pts = np.column_stack([lat[sel], lon[sel]])
    pairs = []
    i = 0
    while len(pairs) < n and i + 1 < len(pts):
        a, b = pts[i], pts[i + 1]
        i += 2
        if 10.0 * 1852.0 <= float(gc_distance_m(a[0], a[1], b[0], b[1])) <= 40.0 * 1852.0:
            pairs.append(((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    return pairs


@benchmark("route.land_violations", unit="legs", goal="= 0")
def land_violations() -> float:
    """Legs that come within the clearance (500 m) of land, checked every 1/100 of each leg,
    over 50 seeded random coastal passages (1-10 km off the coast, 10-40 NM apart) routed on
    the real GFS forecast (tests/data, persisted) with the GLOBE land mask; plus, for the two
    sailed passages (coastal, offshore), every planned leg within the passage's clearance
    and every track sample (10 s) on land."""
    from avalon_common.core.weather import read_grib
    from avalon_nav.core.landmask import LandMask
    from avalon_nav.core.routing import RouteOptions, RoutingError, compute_route

    root = Path(__file__).resolve().parents[1]
    fld = read_grib(
        [root / "tests" / "data" / "grib" / "gfs-2011-01-10-t12z-120h-10m-wind-2p5deg.grib2"], persist=True
    )
    t0 = float(fld.wind_u.times_s[0])
    land = LandMask.for_box(*LAND_BOX, clearance_m=CLEARANCE_M)
    pairs = _coastal_pairs(land, np.random.default_rng(LAND_SEED), LAND_PAIRS)
    polar = _polar()
    opts = RouteOptions(step_s=600.0, max_steps=400)
    violations = failed = legs = 0
    f = np.linspace(0.0, 1.0, 101)[None, :]
    t = time.process_time()
    for start, dest in pairs:
        try:
            r = compute_route(polar, fld, start, dest, t0, opts, land)
        except RoutingError:
            failed += 1  # e.g. a destination in a closed bay: no route, no violation
            continue
        la = np.array([w.lat_deg for w in r.waypoints])
        lo = np.array([w.lon_deg for w in r.waypoints])
        d = land.distance(la[:-1, None] + f * np.diff(la)[:, None], lo[:-1, None] + f * np.diff(lo)[:, None])
        violations += int(np.sum(np.any(d <= CLEARANCE_M, axis=1)))
        legs += len(la) - 1
    print(
        f"  {len(pairs)} passages: {len(pairs) - failed} routed ({legs} legs), {failed} without a route; "
        f"{time.process_time() - t:.0f} s CPU"
    )
    for key in ("coastal/routed", "offshore/routed"):
        res = _sailed()[key]
        print(
            f"  {key}: {res.plan_legs_near_land} planned legs near land, {res.track_on_land} track samples "
            f"on land, closest {res.min_land_distance_m:.0f} m"
        )
        violations += res.land_violations
    return float(violations)


# --- the passages sailed in the batch stack (avalon_tools.core.passage) -------------------------


def _sail(key: str):  # type: ignore[no-untyped-def]
    from avalon_tools.core.passage import load_passage, sail_passage

    name, mode = key.split("/")
    return sail_passage(load_passage(name), mode)


def _sailed() -> dict:  # type: ignore[type-arg]
    """coastal routed, offshore routed and offshore direct, sailed once per process, the
    three in parallel worker processes (each is minutes of CPU)."""
    if "sailed" not in _CACHE:
        from concurrent.futures import ProcessPoolExecutor

        from avalon_tools.core.passage import describe, load_passage, passage_grib

        keys = ["offshore/direct", "offshore/routed", "coastal/routed"]
        for name in ("coastal", "offshore"):
            passage_grib(load_passage(name))  # written once, before the workers read it
        with ProcessPoolExecutor(max_workers=3) as pool:
            out = dict(zip(keys, pool.map(_sail, keys), strict=True))
        for key in keys:
            print("\n".join("  " + line for line in describe(out[key])))
        _CACHE["sailed"] = out
    return _CACHE["sailed"]  # type: ignore[return-value]


@benchmark("route.eta_error_pct", unit="%", goal="|e| <= 5 on both passages")
def eta_error_pct() -> float:
    """The router's ETA at departure against the time the batch stack took to sail the
    passage with the router in the loop: (sailed - planned) / planned, the larger in
    magnitude of the coastal and the offshore passage (sign kept)."""
    errs = [_sailed()[k].eta_error_pct for k in ("coastal/routed", "offshore/routed")]
    print(f"  coastal {errs[0]:+.2f} %, offshore {errs[1]:+.2f} %")
    return max(errs, key=abs)


@benchmark("route.gain_vs_direct_pct", unit="%", goal=">= 10")
def gain_vs_direct_pct() -> float:
    """Offshore passage: (direct - routed) / direct sailed time, same stack, weather and seed;
    direct = the destination as a single mark, the navigator's VMG tactics only."""
    s = _sailed()
    direct, routed = s["offshore/direct"], s["offshore/routed"]
    return 100.0 * (direct.sailed_s - routed.sailed_s) / direct.sailed_s
