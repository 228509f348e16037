"""Acceptance on the batch simulator (the full model and every core, no ROS), fixed seeds."""

from __future__ import annotations

import math

import pytest

from avalon_tools.core import evaluation as ev

pytestmark = pytest.mark.heavy


def test_upwind_leg_reaches_95_percent_of_polar_vmg_and_beats_the_45_deg_baseline():
    polar_nav = ev.upwind_leg(seed=1)
    assert polar_nav["completed"] == 1.0
    assert polar_nav["ratio"] >= 0.95, polar_nav
    assert 2 <= polar_nav["tacks"] <= 20, polar_nav  # sane: a beat, no ping-pong
    baseline = ev.upwind_leg(seed=1, baseline=True)  # ArduPilot-style: 45 deg, 10 m corridor
    assert baseline["completed"] == 1.0
    assert baseline["ratio"] < polar_nav["ratio"] - 0.05, (baseline, polar_nav)
    assert baseline["tacks"] > polar_nav["tacks"]


def test_four_mark_course_within_10_percent_of_the_polar_estimate():
    res = ev.course_time(seed=1)
    assert res["completed"] == 1.0
    assert res["ratio"] <= 1.10, res


def test_blocked_rudder_detected_within_2s_and_course_completed_on_the_other():
    res = ev.blocked_rudder_course(seed=3, angle_deg=10.0)
    assert res["completed"] == 1.0, res
    assert 0.0 <= res["detect_delay_s"] <= 2.0, res
    assert math.isclose(res["estimated_angle_deg"], 10.0, abs_tol=1.5), res


def test_gps_fault_delays_in_the_simulator():
    assert ev.fault_delay("zero", "gps") <= 0.2 + 1e-9  # the first zero sample (5 Hz)
    assert ev.fault_delay("freeze", "gps") <= 3.0
    assert ev.fault_delay("random_walk", "gps") <= 1.0


def test_no_false_alarm_in_nominal_sailing_with_gusts_and_waves():
    # 15 min of laps here; `bench health.false_alarms_1h` runs the full hour (0 measured).
    res = ev.nominal_false_alarms(duration_s=900.0, seed=7)
    assert res["false_alarms"] == 0.0, res
    assert res["marks"] >= 3
