"""Course plots and the polar diagram (matplotlib, Agg backend; PNG, SVG or PDF).

The course figure (like the thesis's result figures): a local map with the track,
waypoints, laylines, AIS tracks with closest-approach markers, evasive waypoints and
true-wind arrows; beside it, on one time axis, heading against desired heading, yaw rate
against desired, rudders and sail (measured and commanded), speed against the polar
speed for the true wind, and the health level; health events are vertical marks on every
time panel. A panel whose topics are missing says "no data".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from matplotlib.projections.polar import PolarAxes  # noqa: E402

from .bagdata import LEVELS, CourseData, Series  # noqa: E402

if TYPE_CHECKING:
    from avalon_common.core.polar import Polar

FORMATS = (".png", ".svg", ".pdf")
PANELS = ("track", "heading", "yaw_rate", "actuators", "speed", "health")
_LEVEL_COLOURS = {0: "tab:green", 1: "tab:orange", 2: "tab:red", 3: "tab:gray"}


class PlotError(ValueError):
    """A plot cannot be made (bad output name, no usable data); one line."""


@dataclass
class PlotReport:
    """What was drawn: the file and, per panel, whether it had data."""

    path: Path
    panels: dict[str, bool] = field(default_factory=dict)


def check_output(path: Path) -> Path:
    """Validate the output file name (extension and folder)."""
    if path.suffix.lower() not in FORMATS:
        raise PlotError(f"output '{path}' must end in one of {', '.join(FORMATS)}")
    if not path.parent.exists():
        raise PlotError(f"output folder '{path.parent}' does not exist")
    return path


def _heading_centre(*arrays: np.ndarray) -> float:
    """Circular mean (rad) of all finite headings: the centre of the heading axis."""
    a = np.concatenate([np.asarray(x, dtype=float) for x in arrays]) if arrays else np.array([])
    a = a[np.isfinite(a)]
    if not len(a):
        return math.pi
    return float(np.arctan2(np.mean(np.sin(a)), np.mean(np.cos(a))) % (2 * math.pi))


def _deg_wrapped(a: np.ndarray, centre: float) -> tuple[np.ndarray, np.ndarray]:
    """Compass radians -> (degrees within centre +- 180 with NaN inserted at wrap-arounds,
    jump indices), so a course around north does not jump between 0 and 360."""
    d = np.degrees(centre + (np.asarray(a, dtype=float) - centre + math.pi) % (2 * math.pi) - math.pi)
    jumps = np.where(np.abs(np.diff(d)) > 180.0)[0]
    return np.insert(d, jumps + 1, np.nan), jumps


def _plot_heading(ax: Axes, s: Series, key: str, centre: float, **kw: Any) -> None:
    y, jumps = _deg_wrapped(s[key], centre)
    t = np.insert(s.t.astype(float), jumps + 1, np.nan)
    ax.plot(t, y, **kw)


def _no_data(ax: Axes, what: str) -> None:
    ax.text(
        0.5,
        0.5,
        f"no data ({what})",
        transform=ax.transAxes,
        ha="center",
        va="center",
        color="0.4",
        fontsize=10,
    )


def _mark_events(axes: list[Axes], data: CourseData) -> None:
    for ev in data.health_events:
        for ax in axes:
            ax.axvline(ev.t, color=_LEVEL_COLOURS.get(ev.level, "k"), lw=0.9, ls=":", alpha=0.9)


def _wind_estimate(data: CourseData) -> tuple[float, float] | None:
    """Mean true wind (direction from, speed) over the course, or None."""
    for s, d_key, v_key in ((data.truth, "twd", "tws"), (data.heading_cmd, "twd", "tws")):
        if s is not None and len(s):
            d, v = s[d_key], s[v_key]
            ok = np.isfinite(d) & np.isfinite(v)
            if ok.any():
                return (
                    float(np.arctan2(np.mean(np.sin(d[ok])), np.mean(np.cos(d[ok]))) % (2 * math.pi)),
                    float(np.mean(v[ok])),
                )
    return None


def _draw_track(ax: Axes, data: CourseData, polar: Polar | None) -> bool:
    ax.set_title("Track (local NED frame)")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    own = data.truth if data.truth is not None else data.fix
    if own is not None and not np.isfinite(own["x"]).any():
        own = None  # nothing to draw of it
    # every drawn position (north, east arrays), for the plot's span
    extent: list[tuple[np.ndarray, np.ndarray]] = []
    if own is not None:
        _track_own(ax, data, own, extent)
    if data.truth is not None and data.fix is not None and np.isfinite(data.fix["x"]).any():
        ax.plot(data.fix["y"], data.fix["x"], ".", color="tab:cyan", ms=2, alpha=0.6, label="GPS fixes")
    _track_marks(ax, data, extent)
    _track_contacts(ax, data, extent)
    _track_cpas(ax, data)
    _track_evasive(ax, data)
    wind = _wind_estimate(data)
    if extent:
        allx = np.concatenate([x for x, _ in extent])
        ally = np.concatenate([y for _, y in extent])
        span = max(float(np.ptp(allx)), float(np.ptp(ally)), 50.0)
    else:
        span = 100.0
    if wind is not None and polar is not None:
        _track_laylines(ax, data, own, wind, span, polar)
    if wind is not None and own is not None:
        _track_wind_arrows(ax, data, own, wind, span)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    drawn = bool(extent)
    if drawn:
        ax.legend(loc="best", fontsize=8)
    else:
        _no_data(ax, "sim/truth, gps/fix, mission/route")
    return drawn


def _track_own(ax: Any, data: CourseData, own: Series, extent: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Our track (truth, else GPS) with a dot at its start."""
    label = "track (truth)" if own is data.truth else "track (GPS)"
    ax.plot(own["y"], own["x"], color="tab:blue", lw=1.4, label=label)
    ok = np.isfinite(own["x"])
    ax.plot(own["y"][ok][0], own["x"][ok][0], "o", color="tab:blue", ms=6)
    extent.append((own["x"][ok], own["y"][ok]))


def _track_marks(ax: Any, data: CourseData, extent: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """The route's marks with their radius and name, joined in order."""
    for i, m in enumerate(data.marks):
        if not math.isfinite(m.x):
            continue
        ax.add_patch(Circle((m.y, m.x), m.radius, fill=False, color="tab:red", lw=1.2))
        ax.plot(m.y, m.x, "+", color="tab:red", ms=8, label="waypoints" if i == 0 else None)
        ax.annotate(
            m.name or f"wp{i}", (m.y, m.x), textcoords="offset points", xytext=(6, 6), color="tab:red"
        )
        extent.append((np.array([m.x]), np.array([m.y])))
    if len(data.marks) > 1:
        ax.plot(
            [m.y for m in data.marks], [m.x for m in data.marks], "--", color="tab:red", lw=0.7, alpha=0.6
        )


def _track_contacts(ax: Any, data: CourseData, extent: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Each AIS contact's track, an arrow head at its last position and its name."""
    for mmsi, s in data.ais.items():
        ok = np.isfinite(s["x"])
        if not ok.any():
            continue
        name = data.ais_names.get(mmsi) or str(mmsi)
        ax.plot(s["y"][ok], s["x"][ok], "-", color="tab:purple", lw=1.0, alpha=0.8)
        ax.plot(s["y"][ok][-1], s["x"][ok][-1], ">", color="tab:purple", ms=5)
        ax.annotate(
            name,
            (s["y"][ok][-1], s["x"][ok][-1]),
            textcoords="offset points",
            xytext=(4, -10),
            color="tab:purple",
            fontsize=8,
        )
        extent.append((s["x"][ok], s["y"][ok]))


def _track_cpas(ax: Any, data: CourseData) -> None:
    """A line between us and each contact at the closest approach, labelled with distance and time."""
    for i, c in enumerate(data.cpas):
        (ox, oy), (cx, cy) = c.own_xy, c.contact_xy
        ax.plot([oy, cy], [ox, cx], "-", color="tab:orange", lw=1.2)
        ax.plot([oy, cy], [ox, cx], "x", color="tab:orange", ms=8, label="CPA" if i == 0 else None)
        ax.annotate(
            f"CPA {c.distance:.0f} m @ {c.t:.0f} s",
            ((oy + cy) / 2, (ox + cx) / 2),
            textcoords="offset points",
            xytext=(6, 0),
            color="tab:orange",
            fontsize=8,
        )


def _track_evasive(ax: Any, data: CourseData) -> None:
    """The avoidance's evasive waypoints while it was active."""
    if data.avoidance is None:
        return
    a = data.avoidance
    on = (a["active"] > 0.5) & np.isfinite(a["evasive_x"])
    if on.any():
        ax.plot(
            a["evasive_y"][on],
            a["evasive_x"][on],
            "X",
            color="tab:olive",
            ms=6,
            alpha=0.7,
            label="evasive waypoint",
        )


def _track_laylines(
    ax: Any, data: CourseData, own: Series | None, wind: tuple[float, float], span: float, polar: Any
) -> None:
    """Laylines of every mark that is not fetchable from the previous one (or our start): the
    polar's best beating or running headings on either tack, drawn back from the mark."""
    twd, tws = wind
    beat = polar.best_upwind(tws)[0]
    run = polar.best_downwind(tws)[0]
    start = (
        (float(own["x"][np.isfinite(own["x"])][0]), float(own["y"][np.isfinite(own["x"])][0]))
        if own is not None
        else None
    )
    labelled = False
    for i, m in enumerate(data.marks):
        prev = (data.marks[i - 1].x, data.marks[i - 1].y) if i > 0 else start
        if not math.isfinite(m.x) or prev is None or math.hypot(m.x - prev[0], m.y - prev[1]) < m.radius:
            continue
        leg = math.atan2(m.y - prev[1], m.x - prev[0])
        off = abs((leg - twd + math.pi) % (2 * math.pi) - math.pi)  # 0 = mark dead upwind
        if off < beat:
            headings = (twd + beat, twd - beat)  # beat: close-hauled on either tack
        elif off > run:
            headings = (twd + run, twd - run)  # run: broad reach on either gybe
        else:
            continue  # the mark is fetchable directly
        for h in headings:
            # the line a boat on heading h sails along to fetch the mark
            ax.plot(
                [m.y, m.y - 0.6 * span * math.sin(h)],
                [m.x, m.x - 0.6 * span * math.cos(h)],
                color="0.45",
                lw=0.8,
                ls="-.",
                label=None if labelled else "laylines",
            )
            labelled = True


def _track_wind_arrows(
    ax: Any, data: CourseData, own: Series, wind: tuple[float, float], span: float
) -> None:
    """Up to 12 true-wind arrows along our track (the truth's wind, else the mean estimate)."""
    ok = np.where(np.isfinite(own["x"]))[0]
    idx = ok[np.linspace(0, len(ok) - 1, min(12, len(ok))).astype(int)]
    if data.truth is not None and own is data.truth:
        d, v = own["twd"][idx], own["tws"][idx]
    else:
        d, v = np.full(len(idx), wind[0]), np.full(len(idx), wind[1])
    to = d + math.pi  # arrows point where the wind blows to
    ax.quiver(
        own["y"][idx],
        own["x"][idx],
        np.sin(to) * v,
        np.cos(to) * v,
        color="tab:green",
        angles="xy",
        scale_units="xy",
        scale=max(float(np.nanmax(v)), 0.1) / (0.06 * span),
        width=0.004,
        label=f"true wind (mean {wind[1]:.1f} m/s)",
    )


def _draw_heading(ax: Axes, data: CourseData) -> bool:
    ax.set_title("Heading")
    ax.set_ylabel("deg")
    drawn = False
    parts = [s["heading"] for s in (data.status, data.truth, data.heading_cmd) if s is not None]
    c = _heading_centre(*parts)
    if data.status is not None:
        _plot_heading(ax, data.status, "heading", c, color="tab:blue", lw=1.0, label="heading (sailor)")
        _plot_heading(
            ax,
            data.status,
            "desired_heading",
            c,
            color="tab:red",
            lw=1.0,
            ls="--",
            label="desired heading (after leeway)",
        )
        drawn = True
    elif data.truth is not None:
        _plot_heading(ax, data.truth, "heading", c, color="tab:blue", lw=1.0, label="heading (truth)")
        drawn = True
    if data.heading_cmd is not None:
        _plot_heading(
            ax,
            data.heading_cmd,
            "heading",
            c,
            color="tab:orange",
            lw=0.8,
            alpha=0.8,
            label="heading command (navigator)",
        )
        drawn = True
    if drawn:
        lo = math.degrees(c) - 180.0
        ax.set_ylim(lo, lo + 360.0)
        ticks = np.arange(math.ceil(lo / 90.0) * 90.0, lo + 360.1, 90.0)
        ax.set_yticks(ticks)
        ax.set_yticklabels([f"{t % 360:.0f}" for t in ticks])
        ax.legend(loc="upper right", fontsize=7)
    else:
        _no_data(ax, "control/status, nav/heading_cmd")
    return drawn


def _draw_yaw(ax: Axes, data: CourseData) -> bool:
    ax.set_title("Yaw rate")
    ax.set_ylabel("deg/s")
    if data.status is not None:
        ax.plot(
            data.status.t, np.degrees(data.status["yaw_rate"]), color="tab:blue", lw=1.0, label="yaw rate"
        )
        ax.plot(
            data.status.t,
            np.degrees(data.status["desired_yaw_rate"]),
            color="tab:red",
            lw=1.0,
            ls="--",
            label="desired yaw rate",
        )
        ax.legend(loc="upper right", fontsize=7)
        return True
    if data.truth is not None:
        ax.plot(
            data.truth.t,
            np.degrees(data.truth["yaw_rate"]),
            color="tab:blue",
            lw=1.0,
            label="yaw rate (truth)",
        )
        ax.legend(loc="upper right", fontsize=7)
        return True
    _no_data(ax, "control/status")
    return False


def _draw_actuators(ax: Axes, data: CourseData) -> bool:
    ax.set_title("Rudders and sail")
    ax.set_ylabel("deg")
    drawn = False
    src = data.actuators_state if data.actuators_state is not None else data.truth
    if src is not None:
        what = "measured" if src is data.actuators_state else "truth"
        ax.plot(
            src.t, np.degrees(src["rudder_left"]), color="tab:blue", lw=1.0, label=f"rudder left ({what})"
        )
        ax.plot(
            src.t, np.degrees(src["rudder_right"]), color="tab:cyan", lw=1.0, label=f"rudder right ({what})"
        )
        ax.plot(src.t, np.degrees(src["sail"]), color="tab:green", lw=1.0, label=f"sail ({what})")
        drawn = True
    if data.actuators_cmd is not None:
        c = data.actuators_cmd
        ax.plot(
            c.t, np.degrees(c["rudder_left"]), color="tab:blue", lw=0.8, ls="--", label="rudder left (cmd)"
        )
        ax.plot(
            c.t, np.degrees(c["rudder_right"]), color="tab:cyan", lw=0.8, ls="--", label="rudder right (cmd)"
        )
        ax.plot(c.t, np.degrees(c["sail"]), color="tab:green", lw=0.8, ls="--", label="sail (cmd)")
        drawn = True
    if drawn:
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    else:
        _no_data(ax, "actuators/state, control/actuators")
    return drawn


def _draw_speed(ax: Axes, data: CourseData, polar: Polar | None) -> bool:
    ax.set_title("Speed against the polar")
    ax.set_ylabel("m/s")
    t = data.truth
    if t is None:
        _no_data(ax, "sim/truth")
        return False
    ax.plot(t.t, t["u"], color="tab:blue", lw=1.0, label="speed through water")
    ax.plot(t.t, t["sog"], color="tab:cyan", lw=0.8, alpha=0.8, label="speed over ground")
    if polar is not None:
        twa = np.abs((t["twd"] - t["heading"] + math.pi) % (2 * math.pi) - math.pi)
        target = np.array([polar.speed(a, w) for a, w in zip(twa, t["tws"], strict=False)])
        ax.plot(t.t, target, color="tab:red", lw=1.0, ls="--", label="polar speed (true wind)")
    else:
        ax.text(0.01, 0.9, "polar not available", transform=ax.transAxes, fontsize=8, color="0.4")
    ax.legend(loc="upper right", fontsize=7)
    return True


def _draw_health(ax: Axes, data: CourseData) -> bool:
    ax.set_title("Health")
    ax.set_xlabel("time [s]")
    if data.health is None:
        _no_data(ax, "health/status")
        return False
    h = data.health
    ax.step(h.t, h["level"], where="post", color="tab:red", lw=1.0, label="level")
    ax.step(h.t, h["failsafe"], where="post", color="tab:purple", lw=0.8, ls="--", label="fail-safe")
    ax.set_yticks(list(LEVELS))
    ax.set_yticklabels([LEVELS[k] for k in LEVELS])
    ax.set_ylim(-0.3, 4.3)
    for ev in data.health_events[:30]:
        ax.annotate(
            ev.text[:40], (ev.t, 3.6), rotation=0, fontsize=6, color=_LEVEL_COLOURS.get(ev.level, "k")
        )
    ax.legend(loc="upper right", fontsize=7)
    return True


def plot_course(
    data: CourseData, out: str | Path, polar: Polar | None = None, title: str | None = None
) -> PlotReport:
    """Draw the course figure of ``data`` into ``out`` (format from the extension)."""
    out = check_output(Path(out))
    fig = plt.figure(figsize=(17, 11), constrained_layout=True)
    gs = fig.add_gridspec(5, 2, width_ratios=[1.15, 1.0])
    ax_map = fig.add_subplot(gs[:, 0])
    ax_h = fig.add_subplot(gs[0, 1])
    ax_y = fig.add_subplot(gs[1, 1], sharex=ax_h)
    ax_a = fig.add_subplot(gs[2, 1], sharex=ax_h)
    ax_s = fig.add_subplot(gs[3, 1], sharex=ax_h)
    ax_hl = fig.add_subplot(gs[4, 1], sharex=ax_h)
    report = PlotReport(out)
    report.panels["track"] = _draw_track(ax_map, data, polar)
    report.panels["heading"] = _draw_heading(ax_h, data)
    report.panels["yaw_rate"] = _draw_yaw(ax_y, data)
    report.panels["actuators"] = _draw_actuators(ax_a, data)
    report.panels["speed"] = _draw_speed(ax_s, data, polar)
    report.panels["health"] = _draw_health(ax_hl, data)
    time_axes = [ax_h, ax_y, ax_a, ax_s, ax_hl]
    for ax in time_axes:
        ax.grid(True, alpha=0.3)
    if data.duration_s > 0:
        ax_h.set_xlim(0, data.duration_s)
    _mark_events(time_axes, data)
    fig.suptitle(title or f"{data.bag.name}: {data.duration_s:.0f} s", fontsize=13)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return report


def plot_polar(
    polar: Polar, out: str | Path, tws_list: tuple[float, ...] = (2, 4, 6, 8, 10, 12)
) -> PlotReport:
    """The boat's polar diagram: speed against true wind angle for several wind speeds,
    with the best upwind and downwind VMG angles marked."""
    out = check_output(Path(out))
    fig = plt.figure(figsize=(8, 9), constrained_layout=True)
    ax = fig.add_subplot(111, projection="polar")
    assert isinstance(ax, PolarAxes)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetamin(0)
    ax.set_thetamax(180)
    twa = np.linspace(0, math.pi, 181)
    cmap = plt.get_cmap("viridis")
    for i, tws in enumerate(tws_list):
        sp = polar.speeds_at(float(tws), twa)
        colour = cmap(i / max(1, len(tws_list) - 1))
        ax.plot(twa, sp, color=colour, lw=1.4, label=f"TWS {tws:g} m/s")
        for a, _ in (polar.best_upwind(float(tws)), polar.best_downwind(float(tws))):
            ax.plot([a], [polar.speed(a, float(tws))], "o", color=colour, ms=4)
    ax.set_xlabel("boat speed [m/s] against true wind angle (dots: best VMG)")
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, -0.05), fontsize=8)
    ax.set_title("Polar diagram")
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return PlotReport(out, {"polar": True})
