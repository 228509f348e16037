"""Rudder command shaping: deadband, energy-budget rate limit, travel budget, the response curve."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_control.core.errors import ControlConfigError
from avalon_control.core.shaping import (
    ShapingConfig,
    TravelBudget,
    budget_passthrough,
    budget_rate_limit,
    response_curve,
    sea_factor,
    shape_step,
)

D = math.radians


def test_deadband_holds_small_changes_and_passes_larger_ones() -> None:
    assert shape_step(D(0.4), 0.0, D(0.5), 10.0, 0.1) == 0.0
    assert shape_step(-D(0.4), 0.0, D(0.5), 10.0, 0.1) == 0.0
    assert shape_step(D(0.6), 0.0, D(0.5), 10.0, 0.1) == pytest.approx(D(0.6))


def test_rate_limit_bounds_every_step() -> None:
    prev = 0.0
    for target in (D(20), D(20), -D(20), D(1)):
        out = shape_step(target, prev, 0.0, D(10), 0.1)
        assert abs(out - prev) <= D(1) + 1e-15
        prev = out
    # a command series through the shaper never moves faster than the limit
    rng = np.random.default_rng(3)
    prev = 0.0
    for target in rng.normal(0.0, D(10), 500):
        out = shape_step(float(target), prev, D(0.5), D(15), 0.1)
        assert abs(out - prev) <= D(1.5) + 1e-15
        assert out == prev or abs(out - prev) >= D(0.5) - 1e-15 or abs(out - prev) == pytest.approx(D(1.5))
        prev = out


def test_response_curve_is_monotonic_in_effort() -> None:
    curves = [response_curve(ShapingConfig(response=r)) for r in np.linspace(1.0, 9.0, 17)]
    for lo, hi in zip(curves, curves[1:], strict=False):
        assert hi.deadband_rad < lo.deadband_rad
        assert hi.peak_factor > lo.peak_factor
        assert hi.bandwidth_scale > lo.bandwidth_scale
        assert hi.wave_passthrough > lo.wave_passthrough
    cfg = ShapingConfig()
    assert curves[0].deadband_rad == pytest.approx(cfg.deadband_max_rad)
    assert curves[-1].deadband_rad == pytest.approx(0.0)
    assert curves[0].wave_passthrough == cfg.passthrough_min
    assert curves[-1].wave_passthrough == pytest.approx(cfg.passthrough_max)


def test_budget_rate_limit_follows_the_energy_budget_and_the_hinge_moment() -> None:
    cfg = ShapingConfig(response=1.0, energy_budget_wh_per_day=24.0)  # 1 W for two servos
    # 0.5 W per servo, 50 % efficient: 0.25 W mechanical; at 2 N m a mean 0.125 rad/s, peak x2
    assert budget_rate_limit(cfg, 2.0, 0.5, 2) == pytest.approx(2.0 * 0.25 / 2.0)
    assert budget_rate_limit(cfg, -2.0, 0.5, 2) == budget_rate_limit(cfg, 2.0, 0.5, 2)
    twice = ShapingConfig(response=1.0, energy_budget_wh_per_day=48.0)
    assert budget_rate_limit(twice, 2.0, 0.5, 2) == pytest.approx(2.0 * budget_rate_limit(cfg, 2.0, 0.5, 2))
    # below the floor the moment is the floor (no infinite rate at zero angle of attack)
    assert budget_rate_limit(cfg, 0.0, 0.5, 2) == budget_rate_limit(cfg, cfg.hinge_moment_floor_nm, 0.5, 2)


def test_sea_factor_stops_the_wave_passthrough_in_a_big_sea() -> None:
    cfg = ShapingConfig()
    assert sea_factor(cfg, 0.5 * cfg.sea_rate_lo_rps) == 1.0
    assert sea_factor(cfg, 0.5 * (cfg.sea_rate_lo_rps + cfg.sea_rate_hi_rps)) == pytest.approx(0.5)
    assert sea_factor(cfg, 2.0 * cfg.sea_rate_hi_rps) == 0.0


def test_config_names_the_bad_setting() -> None:
    with pytest.raises(ControlConfigError, match="response"):
        ShapingConfig(response=10.0)
    with pytest.raises(ControlConfigError, match="energy_budget"):
        ShapingConfig(energy_budget_wh_per_day=0.0)


def test_travel_budget_bounds_the_travel_over_every_window() -> None:
    cfg = ShapingConfig()
    rate = response_curve(cfg).travel_budget_rps
    budget = TravelBudget()
    rng = np.random.default_rng(5)
    dt, prev, moves, fills = 0.1, 0.0, [], []
    for target in rng.normal(0.0, D(15), 3000):  # a controller asking far more than the budget
        allowed = budget.allowance(cfg, dt)
        out = shape_step(float(target), prev, 0.0, allowed / dt, dt)
        budget.spend(out - prev)
        moves.append(abs(out - prev))
        fills.append(budget.fill(cfg))
        prev = out
    cum = np.concatenate([[0.0], np.cumsum(moves)])
    for n in (10, 100, 600, 3000):  # windows of 1 s .. 300 s
        worst = float(np.max(cum[n:] - cum[:-n]))
        assert worst <= rate * (n * dt + cfg.travel_burst_s) + 1e-9
    # in the long run it moves at the budget's rate, and the bucket is empty
    assert (cum[-1] - cum[1000]) / (2000 * dt) == pytest.approx(rate, rel=0.02)
    assert fills[-1] < 0.05
    budget.reset()
    assert budget.fill(cfg) == 1.0


def test_travel_budget_grows_with_response_and_cuts_the_wave_passthrough() -> None:
    rates = [response_curve(ShapingConfig(response=r)).travel_budget_rps for r in (1.0, 3.0, 5.0, 7.0, 9.0)]
    assert np.all(np.diff(rates) > 0.0)
    assert math.degrees(rates[2]) * 60.0 == pytest.approx(270.0)  # deg/min at the default response
    assert budget_passthrough(0.8, 1.0) == pytest.approx(0.8)
    assert budget_passthrough(0.8, 0.25) == pytest.approx(0.2)
    assert budget_passthrough(0.8, 0.0) == 0.0
    with pytest.raises(ControlConfigError, match="travel_budget"):
        ShapingConfig(travel_budget_min_rps=0.2, travel_budget_max_rps=0.1)
