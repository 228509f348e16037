"""Tests of the maneuver tooling: spiral, reverse spiral, zig-zag, their metrics and plots."""

from __future__ import annotations

import numpy as np
import pytest

from avalon_control.core.errors import ControlError
from avalon_control.core.maneuvers import (
    DEG,
    World,
    WorldSetup,
    loop_area,
    plot_reverse_spiral,
    plot_spiral,
    plot_zigzag,
    reverse_spiral_test,
    spiral_test,
    yaw_rate_overshoot,
    zigzag_test,
)


def test_loop_area_of_known_shapes() -> None:
    x = np.linspace(-1.0, 1.0, 11)
    assert loop_area(x, x, x) == 0.0
    assert loop_area(x, x + 0.5, x - 0.5) == pytest.approx(2.0)  # band of height 1, width 2
    assert loop_area(x[::-1], (x + 0.5)[::-1], (x - 0.5)[::-1]) == pytest.approx(2.0)
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 0.01, (2, 11))
    assert loop_area(x, x + noise[0], x + noise[1]) < 0.05


def test_yaw_rate_overshoot_metric() -> None:
    t = np.arange(0.0, 20.0, 0.1)
    desired = np.where(t < 10.0, 0.1, -0.1)
    actual = desired * 1.0
    actual[(t > 2) & (t < 3)] = 0.112  # 12 % over in the first swing
    over = yaw_rate_overshoot(t, desired, actual, [0.0, 10.0])
    assert over == pytest.approx([12.0, 0.0])
    assert yaw_rate_overshoot(t, desired * 0.0, actual, [0.0, 10.0]).size == 0


def test_motor_ship_world_keeps_speed_and_neglects_sail() -> None:
    setup = WorldSetup()
    w = World(setup, seed=0)
    for _ in range(100):
        w.advance(0.0, 0.0, 1.0)  # sail angle has no effect
    assert w.state.u == pytest.approx(2.47, abs=0.1)
    assert abs(w.state.yaw_rate) < 1e-9
    with pytest.raises(ControlError, match="multiple"):
        WorldSetup(physics_dt_s=0.03)


def test_spiral_of_the_stable_motor_ship_is_single_valued(tmp_path) -> None:
    res = spiral_test(WorldSetup(), step=5.0 * DEG, settle_s=15.0, average_s=4.0)
    assert np.degrees(res.rudder[0]) == pytest.approx(15.0)
    assert np.degrees(res.rudder[-1]) == pytest.approx(-15.0)
    # positive rudder turns to starboard, monotone, mirror symmetric
    assert np.all(np.diff(res.yaw_rate_down) < 0)
    assert res.yaw_rate_down[0] > 0.1 and res.yaw_rate_down == pytest.approx(
        -res.yaw_rate_down[::-1], abs=1e-3
    )
    span = float(np.ptp(res.yaw_rate_down) * np.ptp(res.rudder))
    assert res.loop_area < 1e-3 * span
    png = plot_spiral(res, tmp_path / "spiral.png")
    assert png.stat().st_size > 1000


def test_reverse_spiral_loop_of_new_controller_is_a_tenth_of_the_old(tmp_path) -> None:
    setup = WorldSetup()
    new = [reverse_spiral_test("new", setup, seed=s) for s in range(4)]
    old = [reverse_spiral_test("old", setup, seed=s) for s in range(4)]
    ratio = sum(r.loop_area for r in new) / sum(r.loop_area for r in old)
    assert ratio <= 0.10
    for r in new + old:
        # both controllers do turn the boat as asked: the rudder rises with the yaw rate
        assert np.all(np.diff(r.rudder_down) < 0)
    # the new controller reaches the commanded yaw rate in every step
    for r in new:
        assert np.abs(r.yaw_rate_down - r.yaw_rate_cmd).max() < 0.5 * DEG
    png = plot_reverse_spiral([new[0], old[0]], tmp_path / "reverse.png")
    assert png.stat().st_size > 1000
    with pytest.raises(ControlError, match="controller"):
        reverse_spiral_test("newest", setup)


def test_zigzag_follows_desired_yaw_rate(tmp_path) -> None:
    res = zigzag_test(seed=1)
    assert res.overshoot_pct.size == 4
    assert res.max_overshoot_pct <= 10.0
    h = np.degrees(np.unwrap(res.heading))
    assert h.max() > 15.0 and h.min() < -15.0
    png = plot_zigzag(res, tmp_path / "zigzag.png")
    assert png.stat().st_size > 1000


def test_maneuver_cli_zigzag_writes_png_and_prints_overshoot(tmp_path, capsys) -> None:
    from avalon_control.core.maneuver_cli import run

    assert run(["zigzag", "--out", str(tmp_path), "--swings", "2", "--half-period-s", "10"]) == 0
    text = capsys.readouterr().out
    assert "overshoot per swing" in text and (tmp_path / "zigzag.png").stat().st_size > 1000
