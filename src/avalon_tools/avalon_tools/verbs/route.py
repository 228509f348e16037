"""`avalon route --grib FILE... --from LAT,LON --to LAT,LON --start ISO8601 [--json] [-o chart.png]`:
the fastest route over a GRIB forecast for the boat's polar, keeping off land."""

from __future__ import annotations

import argparse
import json
import math
from datetime import datetime, timezone
from pathlib import Path

from ..core.errors import CliError

TYPICAL_SPEED_MPS = 2.5  # sets the automatic time step: about 40 isochrones on the direct line


def _latlon(text: str) -> tuple[float, float]:
    try:
        lat_s, lon_s = text.split(",")
        lat, lon = float(lat_s), float(lon_s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not LAT,LON in degrees") from None
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 360.0):
        raise argparse.ArgumentTypeError(f"'{text}' is outside latitude (-90, 90) / longitude [-180, 360]")
    return lat, lon


def _start_time(text: str) -> float:
    try:
        t = datetime.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an ISO 8601 time") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=timezone.utc)
    return t.timestamp()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--grib", type=Path, nargs="+", required=True, help="GRIB 1/2 forecast file(s)")
    parser.add_argument("--from", dest="start", type=_latlon, required=True, help="start LAT,LON (deg)")
    parser.add_argument("--to", dest="dest", type=_latlon, required=True, help="destination LAT,LON (deg)")
    parser.add_argument(
        "--start",
        dest="t0",
        type=_start_time,
        required=True,
        help="departure time, ISO 8601 (UTC if no zone)",
    )
    parser.add_argument("--json", action="store_true", help="print the route as JSON on stdout")
    parser.add_argument("-o", "--output", type=Path, default=None, help="chart file .png/.svg/.pdf")
    parser.add_argument("--persist", action="store_true", help="hold a single-step forecast constant in time")
    parser.add_argument("--level-hpa", type=float, default=None, help="wind on this pressure level, not 10 m")
    parser.add_argument(
        "--step-min", type=float, default=None, help="isochrone step in minutes (default: auto)"
    )
    parser.add_argument("--clearance-m", type=float, default=500.0, help="closest approach to land (m)")
    parser.add_argument("--tack-penalty-s", type=float, default=60.0, help="time lost per tack or gybe (s)")
    parser.add_argument("--max-tws", type=float, default=math.inf, help="highest true wind to sail in (m/s)")
    parser.add_argument("--max-wave", type=float, default=math.inf, help="highest wave height to sail in (m)")
    parser.add_argument("--no-land", action="store_true", help="ignore land (open-ocean test routes)")
    parser.add_argument("--params", type=Path, default=None, help="boat parameter YAML (default: packaged)")
    parser.add_argument(
        "--polar",
        type=Path,
        default=None,
        help="polar CSV (qtVlm layout, e.g. from avalon polar --from-log) instead of the model's; "
        "empty cells take the model's speed scaled by the measured/model ratio",
    )


def _iso(t_s: float) -> str:
    return datetime.fromtimestamp(t_s, tz=timezone.utc).strftime("%Y-%m-%dT%H:%MZ")


def main(args: argparse.Namespace) -> int:
    from avalon_common.core.geodesy import gc_distance_m
    from avalon_common.core.model import ModelParamsError, load_params
    from avalon_common.core.polar import PolarError, load_polar, read_polar_csv
    from avalon_common.core.weather import WeatherError, read_grib
    from avalon_nav.core.landmask import LandMask, LandMaskError
    from avalon_nav.core.routing import RouteOptions, RoutingError, compute_route, land_box

    try:
        field = read_grib(args.grib, persist=args.persist, level_hpa=args.level_hpa)
        polar = load_polar(load_params(args.params))
        if args.polar is not None:
            polar = read_polar_csv(args.polar, fallback=polar)
        direct_m = float(gc_distance_m(*args.start, *args.dest))
        step_s = (
            args.step_min * 60.0
            if args.step_min is not None
            else min(3 * 3600.0, max(300.0, round(direct_m / (40.0 * TYPICAL_SPEED_MPS) / 60.0) * 60.0))
        )
        opts = RouteOptions(
            step_s=step_s,
            tack_penalty_s=args.tack_penalty_s,
            gybe_penalty_s=args.tack_penalty_s,
            max_tws_mps=args.max_tws,
            max_wave_m=args.max_wave,
        )
        box = land_box(args.start, args.dest)
        land = None if args.no_land else LandMask.for_box(*box, clearance_m=args.clearance_m)
        route = compute_route(polar, field, args.start, args.dest, args.t0, opts, land)
    except (WeatherError, RoutingError, LandMaskError, ModelParamsError, PolarError) as exc:
        raise CliError(str(exc)) from None
    chart = None
    if args.output is not None:
        from ..core.plotting import PlotError
        from ..core.route_chart import plot_route

        (la0, lo0), (la1, lo1) = args.start, args.dest
        title = f"{la0:.3f}, {lo0:.3f} to {la1:.3f}, {lo1:.3f}, departing {_iso(args.t0)}"
        try:
            chart = plot_route(route, field, land, box, args.output, title)
        except PlotError as exc:
            raise CliError(str(exc)) from None
    if args.json:
        print(json.dumps(route.to_json()))
        return 0
    _print_route(route, field.describe(), direct_m, land is not None, args.clearance_m)
    if chart is not None:
        print(f"wrote {chart}")
    return 0


def _print_route(route, weather: str, direct_m: float, with_land: bool, clearance_m: float) -> None:  # type: ignore[no-untyped-def]
    print(f"weather: {weather}")
    land = f"keeps {clearance_m:.0f} m off land" if with_land else "land ignored"
    print(
        f"route: {route.distance_m / 1852.0:.1f} NM (direct {direct_m / 1852.0:.1f} NM), "
        f"{route.eta_s / 3600.0:.2f} h, ETA {_iso(route.start_time_s + route.eta_s)}; {land}"
    )
    print(f"{'#':>3} {'lat':>9} {'lon':>10} {'eta h':>7} {'hdg':>5} {'SOG kn':>7} {'TWS kn':>7} {'TWD':>5}")
    for k, w in enumerate(route.waypoints):
        cols = [f"{k:3d}", f"{w.lat_deg:9.4f}", f"{w.lon_deg:10.4f}", f"{w.eta_s / 3600.0:7.2f}"]
        if math.isfinite(w.heading_rad):
            cols += [
                f"{math.degrees(w.heading_rad):5.0f}",
                f"{w.sog_mps * 3600 / 1852:7.1f}",
                f"{w.tws_mps * 3600 / 1852:7.1f}",
                f"{math.degrees(w.twd_rad):5.0f}",
            ]
        print(" ".join(cols))
