"""Servo command timeout and reconnect back-off (pure, supplied clock)."""

from __future__ import annotations

import math

import pytest

from avalon_drivers.core.backoff import Backoff, BackoffError
from avalon_drivers.core.command_timeout import CommandTimeout, CommandTimeoutError, ServoCommand


def test_fresh_command_passes_then_safe_after_timeout() -> None:
    ct = CommandTimeout(timeout_s=1.0, sail_eased_rad=1.1)
    cmd = ServoCommand(0.2, 0.25, -0.4)
    assert ct.timed_out(0.0)  # nothing received yet
    assert ct.output(0.0) == ServoCommand(0.0, 0.0, 1.1)
    ct.command(10.0, cmd)
    assert ct.output(10.5) == cmd
    assert ct.output(11.0) == cmd  # exactly at the limit: still fresh
    safe = ct.output(11.01)
    assert safe.rudder_left == 0.0 and safe.rudder_right == 0.0
    assert safe.sail == -1.1  # eased on the side the boom was (port)
    ct.command(12.0, ServoCommand(0.0, 0.0, 0.3))
    assert ct.output(12.2).sail == 0.3
    assert ct.output(14.0).sail == 1.1
    assert ct.last_command_time == 12.0


def test_default_timeout_is_one_second_and_nan_commands_ignored() -> None:
    ct = CommandTimeout()
    assert ct.timeout_s == 1.0
    ct.command(0.0, ServoCommand(0.1, 0.1, 0.1))
    ct.command(0.9, ServoCommand(math.nan, 0.1, 0.1))
    assert ct.timed_out(1.5)


@pytest.mark.parametrize("kwargs", [dict(timeout_s=0.0), dict(sail_eased_rad=-0.1), dict(sail_eased_rad=4.0)])
def test_bad_timeout_config(kwargs: dict) -> None:
    with pytest.raises(CommandTimeoutError):
        CommandTimeout(**kwargs)


def test_backoff_grows_caps_and_resets() -> None:
    b = Backoff(initial_s=0.1, factor=2.0, max_s=1.0)
    assert b.ready(0.0)
    delays = []
    t = 0.0
    for _ in range(8):
        nxt = b.failure(t)
        delays.append(nxt - t)
        assert not b.ready(nxt - 1e-6) and b.ready(nxt)
        t = nxt
    assert delays == pytest.approx([0.1, 0.2, 0.4, 0.8, 1.0, 1.0, 1.0, 1.0])
    b.success()
    assert b.ready(t) and b.failures == 0
    assert b.failure(t) - t == pytest.approx(0.1)


def test_backoff_long_outage_does_not_overflow() -> None:
    b = Backoff(initial_s=0.5, factor=10.0, max_s=2.0)
    for i in range(5000):
        b.failure(float(i))
    assert b.delay_s() == 2.0
    assert Backoff(initial_s=0.3, factor=1.0, max_s=1.0).delay_s(50) == 0.3


@pytest.mark.parametrize("kwargs", [dict(initial_s=0.0), dict(factor=0.5), dict(initial_s=2.0, max_s=1.0)])
def test_bad_backoff_config(kwargs: dict) -> None:
    with pytest.raises(BackoffError):
        Backoff(**kwargs)
