"""Tests of sail trim and the point-of-sail state machine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.angles import wrap_pi
from avalon_control.core.errors import ControlConfigError
from avalon_control.core.sail import (
    PointOfSail,
    PointOfSailTracker,
    SailConfig,
    SailController,
    Tack,
    depower_factor,
    interp_clamped,
    sail_angle_for,
    table_alpha,
)

D = math.radians


def test_table_interpolates_symmetrically() -> None:
    cfg = SailConfig(alpha_table_awa=(0.0, D(90), math.pi), alpha_table_alpha=(0.0, D(20), D(90)))
    assert table_alpha(cfg, D(45)) == pytest.approx(D(10))
    assert table_alpha(cfg, -D(45)) == pytest.approx(D(10))
    assert table_alpha(cfg, D(135)) == pytest.approx(D(55))


def test_interp_clamped_is_np_interp() -> None:
    rng = np.random.default_rng(3)
    xs = tuple(np.cumsum(rng.uniform(0.01, 0.5, 12)))
    ys = tuple(rng.uniform(-1.0, 1.0, 12))
    for x in [xs[0] - 1.0, *xs, xs[-1] + 1.0, *rng.uniform(xs[0] - 0.2, xs[-1] + 0.2, 200)]:
        assert interp_clamped(float(x), xs, ys) == pytest.approx(np.interp(x, xs, ys), rel=1e-12, abs=1e-15)


def test_sail_depowers_with_wind() -> None:
    cfg = SailConfig(depower_start_mps=8.0, depower_full_mps=16.0)
    speeds = np.linspace(0.0, 20.0, 41)
    factors = [depower_factor(cfg, s) for s in speeds]
    assert factors[0] == 1.0 and factors[-1] == 0.0
    assert all(b <= a for a, b in zip(factors, factors[1:], strict=False))
    sc = SailController(SailConfig(depower_start_mps=8.0, depower_full_mps=16.0, sail_rate_max_rps=100.0))
    calm = sc.update(D(90), 5.0, 0.0, 0.1).alpha_sail
    mid = sc.update(D(90), 12.0, 0.0, 0.1).alpha_sail
    gale = sc.update(D(90), 18.0, 0.0, 0.1)
    assert calm > mid > 0.0
    assert gale.alpha_sail == 0.0
    assert wrap_pi(D(90) + gale.command) == pytest.approx(0.0, abs=1e-12)  # luffing


@pytest.mark.parametrize("awa", [D(40), D(-40), D(100), D(-100), D(170), D(-170)])
def test_sail_angle_gives_alpha_on_leeward_side(awa: float) -> None:
    tack = Tack.STARBOARD if awa > 0 else Tack.PORT
    alpha = D(15)
    sail = sail_angle_for(awa, alpha, tack)
    assert wrap_pi(awa + sail) == pytest.approx(tack.sign * alpha)
    # boom to leeward: wind from starboard -> boom to port
    assert math.copysign(1.0, sail) == -tack.sign


def test_heel_limit_eases_sail() -> None:
    cfg = SailConfig(heel_max_rad=D(20), heel_ease_band_rad=D(10), sail_rate_max_rps=100.0)
    sc = SailController(cfg)
    upright = sc.update(D(60), 6.0, D(5), 0.1).alpha_sail
    heeled = sc.update(D(60), 6.0, D(25), 0.1).alpha_sail
    flat_out = sc.update(D(60), 6.0, D(31), 0.1).alpha_sail
    assert heeled == pytest.approx(0.5 * upright)
    assert flat_out == 0.0
    off = SailController(SailConfig(heel_limit_enabled=False, sail_rate_max_rps=100.0))
    assert off.update(D(60), 6.0, D(31), 0.1).alpha_sail == pytest.approx(upright)


def test_sail_rate_limit_holds() -> None:
    cfg = SailConfig(sail_rate_max_rps=D(10))
    sc = SailController(cfg)
    sc.reset(sail_angle=0.0)
    cmds = [sc.update(D(-120), 6.0, 0.0, 0.1).command for _ in range(100)]
    steps = np.abs(np.diff([0.0, *cmds]))
    assert np.all(steps <= D(10) * 0.1 + 1e-12)
    final = cmds[-1]
    assert final == pytest.approx(sc.update(D(-120), 6.0, 0.0, 0.1).target)
    assert abs(final) <= cfg.sail_limit_rad


def test_point_of_sail_states_and_hysteresis() -> None:
    cfg = SailConfig(pos_boundaries_rad=(D(30), D(60), D(110), D(150)), pos_hysteresis_rad=D(5))
    tr = PointOfSailTracker(cfg)
    assert tr.update(D(45)) == (PointOfSail.CLOSE_HAULED, Tack.STARBOARD)
    assert tr.update(D(63))[0] is PointOfSail.CLOSE_HAULED  # within the margin
    assert tr.update(D(66))[0] is PointOfSail.BEAM_REACH  # past boundary + margin
    assert tr.update(D(57))[0] is PointOfSail.BEAM_REACH  # back inside the margin
    assert tr.update(D(54))[0] is PointOfSail.CLOSE_HAULED
    assert tr.update(D(10))[0] is PointOfSail.IN_IRONS
    assert tr.update(D(175))[0] is PointOfSail.RUNNING  # big jump goes straight there
    tr.update(D(120))
    assert tr.state is PointOfSail.BROAD_REACH


def test_tack_hysteresis_near_dead_downwind_and_head_to_wind() -> None:
    tr = PointOfSailTracker(SailConfig(tack_hysteresis_rad=D(5)))
    assert tr.update(D(178))[1] is Tack.STARBOARD
    assert tr.update(D(-178))[1] is Tack.STARBOARD  # wind just by the lee: no flip
    assert tr.update(D(-172))[1] is Tack.PORT
    assert tr.update(D(2))[1] is Tack.PORT  # just past head to wind: no flip
    assert tr.update(D(8))[1] is Tack.STARBOARD


def test_config_validation() -> None:
    with pytest.raises(ControlConfigError, match="depower"):
        SailConfig(depower_start_mps=10.0, depower_full_mps=5.0)
    with pytest.raises(ControlConfigError, match="alpha_table_awa"):
        SailConfig(alpha_table_awa=(0.0, 0.0), alpha_table_alpha=(0.0, 0.1))


def test_model_alpha_is_the_polar_trim() -> None:
    """The drive optimum of the sail foil is the trim the polar's speed-maximising boom
    angle implies (close hauled, reaching and running, light and fresh wind)."""
    from avalon_common.core.model import BoatParams, BoatState, Environment, apparent_wind
    from avalon_common.core.polar import best_steady_state
    from avalon_control.core.sail import optimal_alpha

    params = BoatParams()
    for tws, hdg in ((3.0, 44.0), (6.0, 44.0), (6.0, 90.0), (9.0, 40.0), (9.0, 160.0)):
        st = best_steady_state(params, tws, D(hdg))
        assert st is not None
        _aws, awa = apparent_wind(
            BoatState(0.0, 0.0, 0.0, st.u, st.v, 0.0, st.heel), Environment(tws, D(hdg))
        )
        polar_alpha = awa + st.sail  # wind from starboard, boom to port
        assert optimal_alpha(params.sail_foil, awa) == pytest.approx(polar_alpha, abs=D(1.0))


def test_model_alpha_beats_other_angles_of_attack() -> None:
    from avalon_common.core.coefficients import lift_drag
    from avalon_common.core.model import BoatParams
    from avalon_control.core.sail import optimal_alpha

    foil = BoatParams().sail_foil
    for awa in (D(30), D(60), D(110), D(140), D(175)):
        a = optimal_alpha(foil, awa)

        def drive(x, awa=awa):
            return lift_drag(x, foil)[0] * math.sin(awa) - lift_drag(x, foil)[1] * math.cos(awa)

        assert all(drive(a) >= drive(x) - 1e-9 for x in np.linspace(0.0, math.pi / 2, 181))
        assert optimal_alpha(foil, -awa) == pytest.approx(a)


def test_alpha_source_selects_model_or_table() -> None:
    from avalon_common.core.model import BoatParams

    table = SailConfig(
        alpha_source="table",
        alpha_table_awa=(0.0, math.pi),
        alpha_table_alpha=(D(5), D(5)),
        sail_rate_max_rps=100.0,
    )
    assert SailController(table).update(D(35), 5.0, 0.0, 0.1).alpha_sail == pytest.approx(D(5))
    model = SailController(SailConfig(sail_rate_max_rps=100.0))
    d = model.update(D(35), 5.0, 0.0, 0.1)
    # close hauled the sail works just below its stall angle, well above the old 14 deg
    assert D(15) < d.alpha_sail < BoatParams().sail_stall_rad
    assert wrap_pi(D(35) + d.command) == pytest.approx(d.alpha_sail)
    with pytest.raises(ControlConfigError, match="alpha_source"):
        SailConfig(alpha_source="guess")
