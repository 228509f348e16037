"""Course plots and the polar diagram (matplotlib, Agg backend; PNG, SVG or PDF).

The course figure (like the thesis's result figures): a local map framed on our own
course and the marks, with the track, waypoints, laylines, AIS tracks (clipped to the frame;
an overview inset shows them whole) with closest-approach markers, evasive waypoints and
true-wind arrows; beside it, on one time axis, heading against desired heading (unwrapped
along the course, so no leg sits on the axis's edge), the measured yaw rate over the desired
one (and the wave-filtered estimate when the controller publishes one), rudders and sail
(measured and commanded) with the rudders' travel per minute, speed against the polar speed
for the true wind, and the health level with its events stacked in rows; health events are
vertical marks on every time panel. Labels are placed once the layout is final, and a label
that would overlap another moves (or, beyond the rows there is room for, is left out and
counted). A panel whose topics are missing says "no data".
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
from matplotlib.backend_bases import RendererBase  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402
from matplotlib.projections.polar import PolarAxes  # noqa: E402
from matplotlib.text import Annotation, Text  # noqa: E402

from . import plot_layout as lay  # noqa: E402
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


def _plot_heading(ax: Axes, t: np.ndarray, unwrapped: np.ndarray, **kw: Any) -> None:
    ax.plot(t, np.degrees(unwrapped), **kw)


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
        ax.plot(
            data.fix["y"], data.fix["x"], ".", color="tab:cyan", ms=2, alpha=0.5, label="GPS fixes", zorder=1
        )
    _track_marks(ax, data, extent)
    # the frame holds our course and the marks; ships' long tracks are clipped to it
    x0, x1, y0, y1 = lay.frame([x for x, _ in extent], [y for _, y in extent])
    span = max(x1 - x0, y1 - y0)
    outside = _track_contacts(ax, data, (x0, x1, y0, y1))
    _track_cpas(ax, data)
    _track_evasive(ax, data)
    wind = _wind_estimate(data)
    if wind is not None and polar is not None:
        _track_laylines(ax, data, own, wind, span, polar)
    if wind is not None and own is not None:
        _track_wind_arrows(ax, data, own, wind, span)
    # auto=None keeps autoscaling on, so the equal aspect may widen the frame without a
    # warning; nothing added after this moves it
    ax.set_xlim(y0, y1, auto=None)
    ax.set_ylim(x0, x1, auto=None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    drawn = bool(extent)
    if drawn:
        ax.legend(loc="lower left", fontsize=8)
        if outside:
            _track_overview(ax, data, own, (x0, x1, y0, y1))
    else:
        _no_data(ax, "sim/truth, gps/fix, mission/route")
    return drawn


def _track_overview(
    ax: Axes, data: CourseData, own: Series | None, frame: tuple[float, float, float, float]
) -> None:
    """An inset with every track whole (ours, the ships') and the main panel's frame."""
    ov = ax.inset_axes((0.69, 0.69, 0.3, 0.3))
    ov.set_title("overview", fontsize=7, pad=2)
    ov.tick_params(labelsize=5, length=2)
    for s in data.ais.values():
        ok = np.isfinite(s["x"])
        ov.plot(s["y"][ok], s["x"][ok], "-", color="tab:purple", lw=0.7)
    if own is not None:
        ov.plot(own["y"], own["x"], color="tab:blue", lw=0.9)
    for m in data.marks:
        ov.plot(m.y, m.x, "+", color="tab:red", ms=4)
    x0, x1, y0, y1 = frame
    ov.add_patch(Rectangle((y0, x0), y1 - y0, x1 - x0, fill=False, color="0.3", lw=0.8, ls="--"))
    ov.set_aspect("equal", adjustable="datalim")
    ov.set_facecolor((1.0, 1.0, 1.0, 0.9))


def _track_own(ax: Any, data: CourseData, own: Series, extent: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Our track (truth, else GPS) with a dot at its start."""
    label = "track (truth)" if own is data.truth else "track (GPS)"
    ax.plot(own["y"], own["x"], color="tab:blue", lw=1.4, label=label, zorder=3)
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


def _track_contacts(ax: Any, data: CourseData, frame: tuple[float, float, float, float]) -> bool:
    """Each AIS contact's track (clipped to the frame by the axes), an arrow head at its last
    position and its name at its last position inside the frame; True when some track
    reaches beyond the frame (the overview then shows it)."""
    x0, x1, y0, y1 = frame
    outside = False
    for mmsi, s in data.ais.items():
        ok = np.isfinite(s["x"])
        if not ok.any():
            continue
        name = data.ais_names.get(mmsi) or str(mmsi)
        xs, ys = s["x"][ok], s["y"][ok]
        ax.plot(ys, xs, "-", color="tab:purple", lw=1.0, alpha=0.8)
        ax.plot(ys[-1], xs[-1], ">", color="tab:purple", ms=5)
        inside = np.flatnonzero((xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1))
        outside = outside or inside.size < xs.size
        if inside.size:
            k = int(inside[-1])
            ax.annotate(
                name,
                (ys[k], xs[k]),
                textcoords="offset points",
                xytext=(4, -10),
                color="tab:purple",
                fontsize=8,
            )
    return outside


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
    ax.set_title("Heading (unwrapped along the course)")
    ax.set_ylabel("deg")
    ref = data.status if data.status is not None else data.truth
    if ref is None and data.heading_cmd is None:
        _no_data(ax, "control/status, nav/heading_cmd")
        return False
    if ref is not None:
        ref_t, ref_h = ref.t.astype(float), lay.unwrap_heading(ref["heading"])
    else:
        assert data.heading_cmd is not None
        ref_t, ref_h = data.heading_cmd.t.astype(float), lay.unwrap_heading(data.heading_cmd["heading"])
    drawn: list[np.ndarray] = []

    def line(s: Series, key: str, **kw: Any) -> None:
        h = ref_h if s is ref and key == "heading" else lay.unwrap_about(ref_t, ref_h, s.t, s[key])
        _plot_heading(ax, s.t, h, **kw)
        drawn.append(h)

    if data.status is not None:
        line(data.status, "heading", color="tab:blue", lw=1.0, label="heading (sailor)", zorder=3)
        line(
            data.status,
            "desired_heading",
            color="tab:red",
            lw=1.0,
            ls="--",
            alpha=0.7,
            label="desired heading (after leeway)",
            zorder=2,
        )
    elif data.truth is not None:
        line(data.truth, "heading", color="tab:blue", lw=1.0, label="heading (truth)", zorder=3)
    if data.heading_cmd is not None:
        line(
            data.heading_cmd,
            "heading",
            color="tab:orange",
            lw=0.8,
            alpha=0.8,
            label="heading command (navigator)",
            zorder=2,
        )
    allh = np.concatenate(drawn)
    allh = allh[np.isfinite(allh)]
    if allh.size:
        lo, hi = float(allh.min()) - math.radians(10.0), float(allh.max()) + math.radians(10.0)
        ax.set_ylim(math.degrees(lo), math.degrees(hi))
        ticks, labels = lay.heading_ticks(lo, hi)
        ax.set_yticks(ticks)
        ax.set_yticklabels(labels)
    ax.legend(loc="upper right", fontsize=7)
    return True


def _draw_yaw(ax: Axes, data: CourseData) -> bool:
    ax.set_title("Yaw rate")
    ax.set_ylabel("deg/s")
    if data.status is not None:
        st = data.status
        # the desired rate underneath, lighter: the measured one must stay readable on top
        ax.plot(
            st.t,
            np.degrees(st["desired_yaw_rate"]),
            color="tab:red",
            lw=0.8,
            alpha=0.45,
            label="desired yaw rate",
            zorder=2,
        )
        ax.plot(st.t, np.degrees(st["yaw_rate"]), color="tab:blue", lw=1.0, label="yaw rate (IMU)", zorder=3)
        est = st.cols.get("yaw_rate_filtered")
        if est is not None and np.isfinite(est).any():
            ax.plot(
                st.t, np.degrees(est), color="tab:green", lw=1.3, label="yaw rate (wave-filtered)", zorder=4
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
    ax.set_title("Rudders and sail; rudder travel per minute", pad=32)  # room for the legend
    ax.set_ylabel("deg")
    drawn = False
    tw: Axes | None = None
    src = data.actuators_state if data.actuators_state is not None else data.truth
    if data.actuators_cmd is not None:
        c = data.actuators_cmd
        for key, colour, name in (("rudder_left", "tab:blue", "left"), ("rudder_right", "tab:cyan", "right")):
            ax.plot(
                c.t,
                np.degrees(c[key]),
                color=colour,
                lw=0.6,
                ls="--",
                alpha=0.6,
                label=f"rudder {name} (cmd)",
            )
        ax.plot(c.t, np.degrees(c["sail"]), color="tab:green", lw=0.8, ls="--", alpha=0.7, label="sail (cmd)")
        drawn = True
    if src is not None:
        what = "measured" if src is data.actuators_state else "truth"
        ax.plot(
            src.t, np.degrees(src["rudder_left"]), color="tab:blue", lw=0.8, label=f"rudder left ({what})"
        )
        ax.plot(
            src.t, np.degrees(src["rudder_right"]), color="tab:cyan", lw=0.8, label=f"rudder right ({what})"
        )
        ax.plot(src.t, np.degrees(src["sail"]), color="tab:green", lw=1.0, label=f"sail ({what})")
        tw = _draw_travel(ax, src, what)
        drawn = True
    elif data.actuators_cmd is not None:
        tw = _draw_travel(ax, data.actuators_cmd, "cmd")
    if drawn:
        # one legend for both axes, above the traces
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = tw.get_legend_handles_labels() if tw is not None else ([], [])
        ax.legend(h1 + h2, l1 + l2, loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=6, ncol=4)
    else:
        _no_data(ax, "actuators/state, control/actuators")
    return drawn


def _draw_travel(ax: Axes, src: Series, what: str) -> Axes:
    """The rudders' travel over the trailing minute, deg/min, on a second axis at the right."""
    tw = ax.twinx()
    tw.set_ylabel("travel [deg/min]", fontsize=8)
    for key, colour, name in (("rudder_left", "tab:purple", "left"), ("rudder_right", "tab:pink", "right")):
        rate = np.degrees(lay.travel_per_minute(src.t, src[key]))
        mean = math.degrees(lay.mean_travel_per_minute(src.t, src[key]))
        tw.plot(
            src.t,
            rate,
            color=colour,
            lw=1.2,
            label=f"rudder {name} travel ({what}; mean {mean:.0f} deg/min)",
        )
    tw.set_ylim(bottom=0.0)
    return tw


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


HEALTH_LABEL_ROWS = 6  # rows of event labels above the level trace
LABEL_OFFSETS_PT = ((6, 6), (6, -12), (-6, 6), (-6, -12), (6, 18), (6, -24), (-6, 18), (-6, -24), (14, 0))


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
    ax.set_ylim(-0.3, 8.0)  # the upper half holds the event labels
    ax.legend(loc="lower right", fontsize=7)
    return True


def _place_health_labels(ax: Axes, data: CourseData, renderer: RendererBase) -> list[Text]:
    """The health events' texts in rows from the top of the panel, each at its time; a text
    goes to the first row where it overlaps nothing; the ones left over are counted in a
    last line. Call once the layout is final (positions are measured on screen)."""
    events = sorted(data.health_events, key=lambda e: e.t)
    if not events:
        return []
    trans = ax.get_xaxis_transform()  # x in data, y in axes fraction
    row_h = 0.075
    texts = [
        ax.text(
            ev.t,
            0.97,
            ev.text[:40],
            transform=trans,
            fontsize=6,
            va="top",
            color=_LEVEL_COLOURS.get(ev.level, "k"),
            clip_on=True,
        )
        for ev in events
    ]
    boxes = [t.get_window_extent(renderer) for t in texts]
    pad = 4.0  # px between two labels of a row
    rows = lay.stack_rows([b.x0 for b in boxes], [b.width for b in boxes], HEALTH_LABEL_ROWS, pad)
    left_out = 0
    for t, row in zip(texts, rows, strict=True):
        if row < 0:
            t.remove()
            left_out += 1
        else:
            t.set_y(0.97 - row * row_h)
    placed = [t for t, row in zip(texts, rows, strict=True) if row >= 0]
    if left_out:
        placed.append(
            ax.text(
                0.01,
                0.97 - HEALTH_LABEL_ROWS * row_h,
                f"+{left_out} more events (see the health log)",
                transform=ax.transAxes,
                fontsize=6,
                va="top",
                color="0.3",
            )
        )
    return placed


def _declutter(texts: list[Annotation], renderer: RendererBase) -> None:
    """Move each annotation (in order) to the first of :data:`LABEL_OFFSETS_PT` where it
    overlaps none placed before it; one that fits nowhere is hidden."""
    placed: list[Any] = []
    for t in texts:
        if not t.get_visible():
            continue
        for off in LABEL_OFFSETS_PT:
            t.set_position(off)
            t.set_horizontalalignment("left" if off[0] >= 0 else "right")
            box = t.get_window_extent(renderer)
            if not any(box.overlaps(b) for b in placed):
                placed.append(box)
                break
        else:
            t.set_visible(False)


def course_figure(
    data: CourseData, polar: Polar | None = None, title: str | None = None
) -> tuple[Figure, dict[str, bool]]:
    """The course figure of ``data`` (not saved) and, per panel, whether it had data. The
    layout is final (fixed) and the labels placed."""
    fig = plt.figure(figsize=(17, 11), constrained_layout=True)
    gs = fig.add_gridspec(5, 2, width_ratios=[1.15, 1.0])
    ax_map = fig.add_subplot(gs[:, 0])
    ax_h = fig.add_subplot(gs[0, 1])
    ax_y = fig.add_subplot(gs[1, 1], sharex=ax_h)
    ax_a = fig.add_subplot(gs[2, 1], sharex=ax_h)
    ax_s = fig.add_subplot(gs[3, 1], sharex=ax_h)
    ax_hl = fig.add_subplot(gs[4, 1], sharex=ax_h)
    panels = {
        "track": _draw_track(ax_map, data, polar),
        "heading": _draw_heading(ax_h, data),
        "yaw_rate": _draw_yaw(ax_y, data),
        "actuators": _draw_actuators(ax_a, data),
        "speed": _draw_speed(ax_s, data, polar),
        "health": _draw_health(ax_hl, data),
    }
    time_axes = [ax_h, ax_y, ax_a, ax_s, ax_hl]
    for ax in time_axes:
        ax.grid(True, alpha=0.3)
    if data.duration_s > 0:
        ax_h.set_xlim(0, data.duration_s)
    _mark_events(time_axes, data)
    fig.suptitle(title or f"{data.bag.name}: {data.duration_s:.0f} s", fontsize=13)
    # labels are placed on the final layout: lay it out once, then keep it
    fig.canvas.draw()
    fig.set_layout_engine("none")
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    if panels["health"]:
        _place_health_labels(ax_hl, data, renderer)
    _declutter([t for t in ax_map.texts if isinstance(t, Annotation)], renderer)
    return fig, panels


def plot_course(
    data: CourseData, out: str | Path, polar: Polar | None = None, title: str | None = None
) -> PlotReport:
    """Draw the course figure of ``data`` into ``out`` (format from the extension)."""
    out = check_output(Path(out))
    fig, panels = course_figure(data, polar, title)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return PlotReport(out, panels)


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
