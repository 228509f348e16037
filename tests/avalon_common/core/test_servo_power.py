"""Servo power model: hinge moment from the shared rudder forces, electrical power, Wh/day."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.model import BoatParams, BoatState, ModelParamsError, load_params, rudder_forces
from avalon_common.core.servo_power import (
    energy_wh_per_day,
    hinge_moment,
    servo_power_w,
    steering_power_w,
)

D = math.radians
P = BoatParams()
STATE = BoatState(0.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0)


def test_hinge_moment_is_the_rudder_force_times_the_arm_against_the_angle_of_attack() -> None:
    fx, fy, _ = rudder_forces(P, STATE, D(10), "right")
    assert hinge_moment(P, STATE, D(10), "right") == pytest.approx(math.hypot(fx, fy) * P.servo_hinge_arm_m)
    assert hinge_moment(P, STATE, -D(10), "right") == pytest.approx(-hinge_moment(P, STATE, D(10), "right"))
    assert hinge_moment(P, STATE, 0.0, "left") == 0.0  # aligned with the flow
    # faster water, larger moment
    fast = BoatState(0.0, 0.0, 0.0, 3.5, 0.0, 0.0, 0.0)
    assert hinge_moment(P, fast, D(10), "right") > hinge_moment(P, STATE, D(10), "right")


def test_power_is_idle_plus_mechanical_over_efficiency_both_ways() -> None:
    assert servo_power_w(P, 3.0, 0.0) == P.servo_idle_w
    assert servo_power_w(P, 3.0, 0.5) == pytest.approx(P.servo_idle_w + 1.5 / P.servo_gear_efficiency)
    assert servo_power_w(P, 3.0, -0.5) == servo_power_w(P, 3.0, 0.5)


def test_steering_energy_of_resting_and_moving_rudders() -> None:
    t = np.arange(0.0, 60.0, 0.1)
    n = t.size
    u, zero = np.full(n, 2.5), np.zeros(n)
    rest = {"left": np.full(n, D(5)), "right": np.full(n, D(5))}
    p_rest = steering_power_w(P, t, u, zero, zero, zero, rest)
    assert np.allclose(p_rest, 2.0 * P.servo_idle_w)
    assert energy_wh_per_day(t, p_rest) == pytest.approx(2.0 * P.servo_idle_w * 24.0)
    wiggle = {s: D(5) * np.sin(2.0 * t) for s in ("left", "right")}
    assert energy_wh_per_day(t, steering_power_w(P, t, u, zero, zero, zero, wiggle)) > energy_wh_per_day(
        t, p_rest
    )


def test_boat_yaml_carries_the_servo_parameters() -> None:
    p = load_params()
    assert (p.servo_hinge_arm_m, p.servo_gear_efficiency, p.servo_idle_w) == (0.02, 0.5, 0.3)
    with pytest.raises(ModelParamsError, match="servo_gear_efficiency"):
        BoatParams(servo_gear_efficiency=1.5)
