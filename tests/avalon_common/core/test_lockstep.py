"""GridTicker: ticks on k / rate_hz whatever steps the clock takes."""
import pytest

from avalon_common.core.lockstep import GridTicker


def test_ticks_once_per_grid_point_from_control_period_steps():
    g = GridTicker(1.0)
    ticks = [g.due(0.1 * k) for k in range(0, 35)]  # /clock in 0.1 s steps, 0 .. 3.4 s
    assert [t for t in ticks if t is not None] == pytest.approx([0.0, 1.0, 2.0, 3.0])


def test_float_steps_do_not_lose_or_double_a_tick():
    g = GridTicker(5.0)
    t, got = 0.0, []
    for _ in range(1000):        # accumulated 0.1 steps drift below the grid points
        t += 0.1
        tick = g.due(t)
        if tick is not None:
            got.append(tick)
    # the first call reports the grid point 0.0 it falls after, then every 0.2 s to 100 s
    assert got[0] == 0.0 and len(got) == 501 and got[-1] == pytest.approx(100.0)
    assert all(abs(b - a - 0.2) < 1e-9 for a, b in zip(got, got[1:]))


def test_jump_reports_the_latest_grid_point_only():
    g = GridTicker(5.0)
    assert g.due(0.0) == 0.0
    assert g.due(3.37) == pytest.approx(3.2)   # a restart or a pause: one tick, on the grid
    assert g.due(3.39) is None


def test_bad_rate_is_refused():
    with pytest.raises(ValueError, match="rate_hz"):
        GridTicker(0.0)
