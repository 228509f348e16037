"""Chart of a weather route (matplotlib, Agg): the coast from the land mask, wind barbs at
the start time, the isochrones and the route with time ticks, on a plate carree map
(longitude scaled by the cosine of the mid latitude so shapes are true at the centre)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from avalon_common.core.weather import WeatherField  # noqa: E402
from avalon_nav.core.landmask import LandMask  # noqa: E402
from avalon_nav.core.routing import Route  # noqa: E402

from .plotting import check_output  # noqa: E402

MS_TO_KN = 3600.0 / 1852.0


def _tick_hours(eta_s: float) -> float:
    """A round tick interval giving 5-15 time ticks along the route (hours)."""
    for h in (0.25, 0.5, 1.0, 2.0, 3.0, 6.0, 12.0, 24.0, 48.0):
        if eta_s / 3600.0 / h <= 15.0:
            return h
    return 96.0


def _route_at(route: Route, t_s: float) -> tuple[float, float]:
    w = route.waypoints
    eta = np.array([p.eta_s for p in w])
    return (
        float(np.interp(t_s, eta, [p.lat_deg for p in w])),
        float(np.interp(t_s, eta, [p.lon_deg for p in w])),
    )


def plot_route(
    route: Route,
    field: WeatherField,
    land: LandMask | None,
    box: tuple[float, float, float, float],
    out: Path,
    title: str = "",
) -> Path:
    """Draw ``route`` over ``field`` and ``land`` in ``box`` (lat_min, lat_max, lon_min,
    lon_max degrees) to ``out`` (.png/.svg/.pdf)."""
    check_output(out)
    lat_min, lat_max, lon_min, lon_max = box
    fig, ax = plt.subplots(figsize=(9, 8))
    ax.set_aspect(1.0 / math.cos(math.radians(0.5 * (lat_min + lat_max))))
    if land is not None and land.has_land:
        nr, nc = land.shape
        la = land.lat0_deg + (np.arange(nr) + 0.5) * land.cell_deg
        lo = land.lon0_deg + (np.arange(nc) + 0.5) * land.cell_deg
        step = max(1, int(max(nr, nc) / 1500))  # plenty for a figure
        is_land = (land.distance_m[::step, ::step] <= 0.0).astype(float)
        ax.contourf(lo[::step], la[::step], is_land, levels=[0.5, 1.5], colors=["#d9c9a3"])
        ax.contour(lo[::step], la[::step], is_land, levels=[0.5], colors=["#6b5a33"], linewidths=0.6)
    _barbs(ax, field, box, route.start_time_s)
    every = max(1, math.ceil(len(route.isochrones) / 40))  # at most about 40 drawn
    for iso in route.isochrones[every - 1 :: every]:
        if len(iso) > 1:
            # close the ring when it surrounds the start (it is ordered by bearing from it)
            ring = np.vstack([iso, iso[:1]]) if len(iso) > 300 else iso
            ax.plot(ring[:, 1], ring[:, 0], color="tab:blue", lw=0.6, alpha=0.6)
    lat = [p.lat_deg for p in route.waypoints]
    lon = [p.lon_deg for p in route.waypoints]
    ax.plot(lon, lat, color="tab:red", lw=2.0, label=f"route, ETA {route.eta_s / 3600.0:.1f} h")
    h = _tick_hours(route.eta_s)
    for t in np.arange(h * 3600.0, route.eta_s, h * 3600.0):
        y, x = _route_at(route, float(t))
        ax.plot(x, y, "o", color="tab:red", ms=3)
        ax.annotate(f"{t / 3600.0:g} h", (x, y), xytext=(4, 4), textcoords="offset points", fontsize=7)
    ax.plot(lon[0], lat[0], "s", color="k", label="start")
    ax.plot(lon[-1], lat[-1], "*", color="k", ms=12, label="destination")
    ax.set_xlim(lon_min, lon_max)
    ax.set_ylim(lat_min, lat_max)
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_title(title or "weather route")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _barbs(ax, field: WeatherField, box: tuple[float, float, float, float], t_s: float) -> None:  # type: ignore[no-untyped-def]
    """Wind barbs (knots) on a 12 x 12 grid at ``t_s``, where the field covers the box."""
    lat_min, lat_max, lon_min, lon_max = box
    la, lo = np.meshgrid(np.linspace(lat_min, lat_max, 12), np.linspace(lon_min, lon_max, 12), indexing="ij")
    ok = field.covers(la, lo)
    if not np.any(ok):
        return
    u, v = field.wind(la[ok], lo[ok], t_s)
    ax.barbs(lo[ok], la[ok], u * MS_TO_KN, v * MS_TO_KN, length=5, color="0.35", linewidth=0.6)
