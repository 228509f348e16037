"""Tests of the PID used by the sailor's cascades."""

from __future__ import annotations

import math

import pytest

from avalon_control.core.errors import ControlConfigError
from avalon_control.core.pid import Pid, PidGains


def test_proportional_and_output_limits() -> None:
    pid = Pid(PidGains(kp=2.0, output_min=-1.0, output_max=1.5))
    assert pid.update(0.3, 0.0, 0.1) == pytest.approx(0.6)
    assert pid.update(10.0, 0.0, 0.1) == 1.5
    assert pid.update(-10.0, 0.0, 0.1) == -1.0
    assert pid.last is not None and pid.last.saturated == -1


def test_integral_accumulates_and_reset_clears() -> None:
    pid = Pid(PidGains(kp=0.0, ki=0.5))
    for _ in range(10):
        out = pid.update(1.0, 0.0, 0.1)
    assert out == pytest.approx(0.5)  # ki * error * t = 0.5 * 1 * 1 s
    pid.reset()
    assert pid.update(1.0, 0.0, 0.1) == pytest.approx(0.05)


@pytest.mark.parametrize("mode", ["clamp", "back_calculation"])
def test_anti_windup_bounds_integrator(mode: str) -> None:
    gains = PidGains(kp=1.0, ki=2.0, output_min=-1.0, output_max=1.0, anti_windup=mode, tracking_time_s=0.5)
    pid = Pid(gains)
    for _ in range(2000):  # a long saturated stretch
        pid.update(5.0, 0.0, 0.05)
    # without anti-windup the integral would be 2 * 5 * 100 s = 1000
    assert pid.integral <= 1.0 + 1e-12
    # once the error reverses, the output leaves saturation quickly (no wound-up integral)
    steps = 0
    while pid.update(-0.5, 0.0, 0.05) > 0.0:
        steps += 1
        assert steps < 40
    naive_integral = 2.0 * 5.0 * 100.0
    assert pid.integral < naive_integral


def test_integral_limit_and_downstream_saturation() -> None:
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_limit=0.3))
    for _ in range(100):
        pid.update(1.0, 0.0, 0.1)
    assert pid.integral == pytest.approx(0.3)
    pid2 = Pid(PidGains(kp=0.0, ki=1.0))
    for _ in range(10):
        pid2.update(1.0, 0.0, 0.1, downstream_saturation=1)
    assert pid2.integral == 0.0  # the rudder cannot give more: no integration
    pid2.update(-1.0, 0.0, 0.1, downstream_saturation=1)
    assert pid2.integral == pytest.approx(-0.1)  # unwinding is still allowed


def test_derivative_on_measurement_has_no_kick_and_uses_rate() -> None:
    pid = Pid(PidGains(kp=0.0, kd=1.0, derivative_on_measurement=True))
    pid.update(0.0, 0.0, 0.1)
    assert pid.update(5.0, 0.0, 0.1) == 0.0  # set-point step, measurement unchanged
    assert pid.update(5.0, 0.2, 0.1) == pytest.approx(-2.0)
    assert pid.update(5.0, 0.2, 0.1, measurement_rate=0.7) == pytest.approx(-0.7)
    on_error = Pid(PidGains(kp=0.0, kd=1.0, derivative_on_measurement=False))
    on_error.update(0.0, 0.0, 0.1)
    assert on_error.update(1.0, 0.0, 0.1) == pytest.approx(10.0)


def test_derivative_filter_smooths() -> None:
    raw = Pid(PidGains(kp=0.0, kd=1.0))
    filt = Pid(PidGains(kp=0.0, kd=1.0, derivative_filter_s=0.5))
    for p in (raw, filt):
        p.update(0.0, 0.0, 0.1)
    r = raw.update(0.0, 1.0, 0.1)
    f = filt.update(0.0, 1.0, 0.1)
    assert r == pytest.approx(-10.0)
    assert f == pytest.approx(-10.0 * 0.1 / 0.6)


def test_angle_error_wraps() -> None:
    pid = Pid(PidGains(kp=1.0, kd=1.0, angle_error=True))
    assert pid.update(math.radians(5), math.radians(355), 0.1) == pytest.approx(math.radians(10))
    # measurement crosses north: the derivative sees +2 deg, not -358 deg
    out = pid.update(math.radians(5), math.radians(357), 0.1)
    assert out == pytest.approx(math.radians(8) - math.radians(2) / 0.1)


def test_live_gain_change_is_bumpless_and_validated() -> None:
    pid = Pid(PidGains(kp=1.0, ki=1.0))
    for _ in range(10):
        pid.update(1.0, 0.5, 0.1)
    before = pid.integral
    pid.set_gains(ki=5.0)
    assert pid.integral == before  # stored as output contribution
    assert pid.gains.ki == 5.0
    out = pid.update(1.0, 0.5, 0.1)
    assert out == pytest.approx(0.5 + before + 5.0 * 0.5 * 0.1)
    pid.set_gains(output_max=0.2)
    assert pid.integral <= 0.2
    with pytest.raises(ControlConfigError, match="unknown PID gain"):
        pid.set_gains(kq=1.0)
    with pytest.raises(ControlConfigError, match="output_min"):
        PidGains(output_min=1.0, output_max=0.0)
    with pytest.raises(ControlConfigError, match="dt"):
        pid.update(0.0, 0.0, 0.0)
