"""The run plot a tuner can read: headings unwrapped along the course, rudder travel per
minute, the track framed on our course with the ships clipped (and an overview), labels
that do not overlap on the rendered figure."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from avalon_tools.core import plot_layout as lay
from avalon_tools.core.bagdata import CourseData, HealthEvent, Mark, Series
from avalon_tools.core.plotting import course_figure


def test_unwrap_keeps_a_southerly_leg_and_a_course_through_north_continuous():
    rng = np.random.default_rng(1)
    south = math.pi + np.radians(8.0) * rng.standard_normal(500)  # 180 deg +- 8
    u = lay.unwrap_heading(np.mod(south, 2 * math.pi))
    assert np.ptp(u) < math.radians(80.0) and np.all(np.abs(np.diff(u)) < math.pi)
    north = np.radians([350.0, 355.0, 0.0, 5.0, math.nan, 10.0])
    u = np.degrees(lay.unwrap_heading(north))
    assert u[:4] == pytest.approx([350.0, 355.0, 360.0, 365.0]) and math.isnan(u[4])
    assert u[5] == pytest.approx(370.0)
    # a command near the heading lands on the heading's turn, whatever its 2 pi
    ref_t, ref = np.array([0.0, 1.0]), np.radians([365.0, 365.0])
    assert np.degrees(lay.unwrap_about(ref_t, ref, np.array([0.5]), np.radians([10.0]))) == pytest.approx(
        [370.0]
    )


def test_four_legs_round_a_course_unwrap_without_a_jump():
    legs = np.concatenate([np.full(100, h) for h in np.radians([0.0, 270.0, 180.0, 90.0])])
    u = np.degrees(lay.unwrap_heading(legs))
    assert list(np.unique(np.round(u))) == [-270.0, -180.0, -90.0, 0.0]  # turning to port all round
    ticks, labels = lay.heading_ticks(math.radians(u.min()), math.radians(u.max()))
    assert labels[0] == "90" and labels[-1] == "0" and np.all(np.diff(ticks) == 45.0)


def test_rudder_travel_per_minute():
    t = np.arange(0.0, 180.0, 0.1)
    ramp = 0.01 * t  # 0.01 rad/s one way
    rate = lay.travel_per_minute(t, ramp)
    assert rate[t >= 60.0] == pytest.approx(0.6) and rate[300] == pytest.approx(0.6)
    assert math.isnan(rate[0])
    a, f = 0.1, 0.5  # 0.1 rad at 0.5 Hz: 4 a f rad per second
    wave = a * np.sin(2 * math.pi * f * t)
    assert np.median(lay.travel_per_minute(t, wave)[t > 60]) == pytest.approx(4 * a * f * 60, rel=0.02)
    assert lay.mean_travel_per_minute(t, ramp) == pytest.approx(0.6, rel=1e-3)


def test_frame_holds_the_points_with_a_margin():
    x0, x1, y0, y1 = lay.frame([np.array([0.0, 100.0, math.nan])], [np.array([0.0, 40.0, 5.0])])
    assert x0 < 0.0 and x1 > 100.0 and y0 < 0.0 and y1 > 40.0
    assert x1 - x0 == pytest.approx(116.0)  # 8 % of the larger span on each side
    x0, x1, y0, y1 = lay.frame([np.array([5.0])], [np.array([5.0])], min_span=50.0)
    assert x1 - x0 >= 50.0 and y1 - y0 >= 50.0


def test_stack_rows_first_fit_without_overlap():
    lefts, widths = [0.0, 5.0, 12.0, 13.0, 14.0, 30.0], [10.0, 10.0, 10.0, 10.0, 10.0, 5.0]
    rows = lay.stack_rows(lefts, widths, rows=3, pad=1.0)
    assert rows == [0, 1, 0, 2, -1, 0]
    for (li, wi, ri), (lj, wj, rj) in itertools.combinations(zip(lefts, widths, rows, strict=True), 2):
        if ri == rj >= 0:
            assert li + wi + 1.0 <= lj or lj + wj + 1.0 <= li


def _series(t: np.ndarray, **cols: np.ndarray) -> Series:
    return Series(t, {k: np.asarray(v, dtype=float) for k, v in cols.items()})


def busy_course() -> CourseData:
    """A 600 s run: a beat north then a run south (the southerly leg), a ship passing 5 km
    away, marks with names close together, and 14 health events within two minutes."""
    t = np.arange(0.0, 600.0, 0.5)
    heading = np.where(t < 300.0, np.radians(20.0), np.radians(185.0))
    speed = np.full(t.size, 2.0)
    x = np.concatenate([[0.0], np.cumsum(speed[:-1] * np.cos(heading[:-1]) * 0.5)])
    y = np.concatenate([[0.0], np.cumsum(speed[:-1] * np.sin(heading[:-1]) * 0.5)])
    zeros = np.zeros(t.size)
    truth = _series(
        t,
        x=x,
        y=y,
        heading=heading,
        yaw_rate=0.02 * np.sin(t),
        u=speed,
        sog=speed,
        cog=heading,
        rudder_left=0.1 * np.sin(t),
        rudder_right=0.1 * np.sin(t),
        sail=zeros + 0.3,
        tws=zeros + 5.0,
        twd=zeros,
        aws=zeros + 6.0,
        awa=zeros,
    )
    status = _series(
        t,
        heading=heading,
        desired_heading=heading,
        yaw_rate=0.02 * np.sin(t),
        desired_yaw_rate=0.03 * np.sin(t),
        yaw_rate_filtered=0.01 * np.sin(t),
        rudder_left=zeros,
        rudder_right=zeros,
        sail=zeros,
    )
    ship_t = np.arange(0.0, 600.0, 10.0)
    ship = _series(ship_t, x=5000.0 - 0.0 * ship_t, y=-3000.0 + 10.0 * ship_t, sog=ship_t * 0, cog=ship_t * 0)
    events = [
        HealthEvent(100.0 + 8.0 * k, k % 3, f"event number {k}: gps freeze detected") for k in range(14)
    ]
    health = _series(t, level=np.where((t > 100) & (t < 220), 1.0, 0.0), failsafe=zeros)
    return CourseData(
        bag=Path("busy"),
        origin=(46.5, -4.0),
        duration_s=600.0,
        truth=truth,
        status=status,
        health=health,
        ais={1: ship},
        ais_names={1: "FAR AWAY CARGO"},
        marks=[Mark("M1", 590.0, 215.0, 15.0), Mark("M1bis", 594.0, 219.0, 15.0), Mark("M2", 0.0, 0.0, 15.0)],
        health_events=events,
    )


@pytest.fixture(scope="module")
def figure():
    fig, panels = course_figure(busy_course())
    yield fig, panels
    plt.close(fig)


def _visible_text_boxes(ax, renderer):
    return [t.get_window_extent(renderer) for t in ax.texts if t.get_visible() and t.get_text().strip()]


def test_labels_do_not_overlap_on_the_rendered_figure(figure):
    fig, panels = figure
    assert all(panels.values())
    renderer = fig.canvas.get_renderer()
    ax_map, ax_health = fig.axes[0], fig.axes[5]
    assert ax_health.get_title() == "Health"
    health = _visible_text_boxes(ax_health, renderer)
    assert len(health) >= 6  # rows of labels (and the count of the rest)
    track = _visible_text_boxes(ax_map, renderer)
    assert len(track) >= 2
    for boxes in (health, track):
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b), (a, b)
    panel = ax_health.get_window_extent(renderer)
    assert all(panel.x0 - 1 <= b.x0 and b.y1 <= panel.y1 + 1 for b in health)


def test_track_frames_our_course_with_an_overview_of_the_ships(figure):
    fig, _ = figure
    ax_map = fig.axes[0]
    (e0, e1), (n0, n1) = ax_map.get_xlim(), ax_map.get_ylim()
    data = busy_course()
    assert e0 <= np.min(data.truth["y"]) and np.max(data.truth["y"]) <= e1
    assert n0 <= np.min(data.truth["x"]) and np.max(data.truth["x"]) <= n1
    assert n1 < 2000.0  # the ship 5 km north is clipped, not framed
    (overview,) = ax_map.child_axes
    assert overview.get_ylim()[1] >= 5000.0 - 1.0  # ...and shown whole in the overview


def test_heading_panel_keeps_the_southerly_leg_on_the_axis_and_yaw_rate_layers(figure):
    fig, _ = figure
    ax_h, ax_y = fig.axes[1], fig.axes[2]
    sailed = ax_h.lines[0].get_ydata()
    lo, hi = ax_h.get_ylim()
    assert np.all(np.abs(np.diff(sailed)) < 180.0) and lo <= sailed.min() and sailed.max() <= hi
    assert np.ptp(sailed[len(sailed) // 2 + 10 :]) < 1.0  # the southerly leg: one flat line
    lines = {ln.get_label(): ln for ln in ax_y.lines}
    assert lines["yaw rate (IMU)"].get_zorder() > lines["desired yaw rate"].get_zorder()
    assert lines["desired yaw rate"].get_alpha() < 1.0
    assert "yaw rate (wave-filtered)" in lines
