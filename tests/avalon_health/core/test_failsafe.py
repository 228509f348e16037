"""Fail-safe table, transitions with dwell and logging, dead reckoning."""

from __future__ import annotations

import math

import pytest

from avalon_health.core.common import HealthError
from avalon_health.core.failsafe import (
    DeadReckoner,
    FailsafeConfig,
    FailsafeInputs,
    FailsafeMode,
    FailsafePolicy,
    decide,
)

CFG = FailsafeConfig()


@pytest.mark.parametrize(
    "inputs, moving, mode",
    [
        (FailsafeInputs(), True, FailsafeMode.NORMAL),
        (FailsafeInputs(gps_fault=True), True, FailsafeMode.DEAD_RECKONING),
        (FailsafeInputs(imu_fault=True), True, FailsafeMode.COG_HEADING),
        (FailsafeInputs(imu_fault=True), False, FailsafeMode.SAFE),
        (FailsafeInputs(wind_fault=True), True, FailsafeMode.LAST_GOOD_WIND),
        (FailsafeInputs(gps_fault=True, wind_fault=True), True, FailsafeMode.SAFE),
        (FailsafeInputs(gps_fault=True, imu_fault=True), True, FailsafeMode.SAFE),
        (FailsafeInputs(failed_nodes=("sailor",)), True, FailsafeMode.SAFE),
        (FailsafeInputs(blocked_rudders=1), True, FailsafeMode.NORMAL),
        (FailsafeInputs(blocked_rudders=2), True, FailsafeMode.SAFE),
    ],
)
def test_policy_table(inputs, moving, mode):
    assert decide(inputs, CFG, moving)[0] == mode


def test_only_critical_nodes_force_the_safe_mode():
    cfg = FailsafeConfig(critical_nodes=("sailor", "servo_driver"))
    assert decide(FailsafeInputs(failed_nodes=("ais_driver",)), cfg, True)[0] == FailsafeMode.NORMAL
    mode, why = decide(FailsafeInputs(failed_nodes=("ais_driver", "sailor")), cfg, True)
    assert mode == FailsafeMode.SAFE and "sailor" in why and "ais_driver" not in why


def test_transitions_are_logged_and_stepping_down_waits_for_the_dwell():
    pol = FailsafePolicy(FailsafeConfig(min_dwell_s=3.0))
    d, ev = pol.update(0.0, FailsafeInputs(sog_mps=2.0))
    assert d.mode == FailsafeMode.NORMAL and ev == []
    d, ev = pol.update(1.0, FailsafeInputs(gps_fault=True, sog_mps=2.0))
    assert d.mode == FailsafeMode.DEAD_RECKONING
    assert [(e.t, e.from_state, e.to_state) for e in ev] == [(1.0, "normal", "dead_reckoning")]
    assert d.position_source == "dead_reckoning" and "gps_fault" in d.flags
    d, ev = pol.update(2.0, FailsafeInputs(gps_fault=True, wind_fault=True, sog_mps=2.0))
    assert d.mode == FailsafeMode.SAFE and d.rudder_centred and d.safe_sail
    assert ev[0].reason.startswith("several sensor faults")
    # faults gone: stays safe until the dwell has passed, then straight to normal
    for t in (3.0, 4.0, 5.5):
        d, ev = pol.update(t, FailsafeInputs(sog_mps=2.0))
        assert d.mode == FailsafeMode.SAFE and ev == []
    d, ev = pol.update(6.0, FailsafeInputs(sog_mps=2.0))
    assert d.mode == FailsafeMode.NORMAL and ev[0].from_state == "safe"
    assert [e.to_state for e in pol.log] == ["dead_reckoning", "safe", "normal"]


def test_imu_fault_uses_cog_only_while_moving_with_hysteresis():
    pol = FailsafePolicy(FailsafeConfig(min_dwell_s=0.0))
    d, _ = pol.update(0.0, FailsafeInputs(imu_fault=True, sog_mps=1.0))
    assert d.mode == FailsafeMode.COG_HEADING and d.heading_source == "cog"
    d, _ = pol.update(1.0, FailsafeInputs(imu_fault=True, sog_mps=0.5))  # above hold speed
    assert d.mode == FailsafeMode.COG_HEADING
    d, _ = pol.update(2.0, FailsafeInputs(imu_fault=True, sog_mps=0.3))  # below: no COG
    assert d.mode == FailsafeMode.SAFE and d.heading_source == "none"


def test_wind_fault_widens_tack_margins():
    pol = FailsafePolicy()
    d, _ = pol.update(0.0, FailsafeInputs(wind_fault=True, sog_mps=2.0))
    assert d.mode == FailsafeMode.LAST_GOOD_WIND and d.wind_source == "last_good"
    assert d.tack_margin_extra_rad == pytest.approx(math.radians(10.0))


def test_config_validation():
    with pytest.raises(HealthError, match="cog_hold_speed_mps"):
        FailsafeConfig(cog_min_speed_mps=0.5, cog_hold_speed_mps=0.8)


# ------------------------------------------------------------------ dead reckoning


def test_dead_reckoning_integrates_heading_and_speed():
    dr = DeadReckoner()
    assert math.isnan(dr.position(0.0)[0])
    dr.fix(0.0, 100.0, -50.0)
    for k in range(101):  # 10 s north-east at 2 m/s, then 10 s east
        t = 0.1 * k
        dr.motion(t, math.pi / 4 if t < 10.0 else math.pi / 2, 2.0)
    dr.motion(20.0, math.pi / 2, 2.0)
    x, y = dr.position(20.0)
    assert x == pytest.approx(100.0 + 20.0 / math.sqrt(2), abs=1e-6)
    assert y == pytest.approx(-50.0 + 20.0 / math.sqrt(2) + 20.0, abs=1e-6)
    assert dr.position(21.0)[1] == pytest.approx(y + 2.0)  # extrapolates
    assert dr.since_fix_s(21.0) == pytest.approx(21.0)


def test_dead_reckoning_fix_in_the_past_replays_motion():
    dr = DeadReckoner()
    dr.fix(0.0, 0.0, 0.0)
    for k in range(51):
        dr.motion(0.1 * k, 0.0, 3.0)  # north at 3 m/s for 5 s
    # a freeze found late: the last real fix was at 2 s, 6 m north
    dr.fix(2.0, 6.0, 0.0)
    assert dr.position(5.0)[0] == pytest.approx(15.0, abs=1e-9)
    with pytest.raises(HealthError, match="finite"):
        dr.fix(1.0, math.nan, 0.0)
