"""Health report -> avalon_msgs/HealthStatus and diagnostics: the steering limit cycle."""

from __future__ import annotations

import math
from dataclasses import replace

from builtin_interfaces.msg import Time

from avalon_health.core.monitor import HealthMonitor
from avalon_health.core.stability import StabilityStatus
from avalon_health.nodes.convert import report_to_diagnostics, report_to_status

DT = 0.1


def _run(oscillate: bool):
    """Feed 40 s of a slew-limited bang-bang rudder and the yaw rate it drives (the old
    PID's limit cycle), or of a still boat; return the last report."""
    mon = HealthMonitor()
    yaw = heading = 0.0
    rep = None
    for k in range(400):
        t = k * DT
        rudder = max(-0.52, min(0.52, 1.04 * math.sin(2 * math.pi * t / 3.6))) if oscillate else 0.0
        yaw += DT / 0.8 * (rudder - yaw)
        heading = (heading + yaw * DT) % (2 * math.pi)
        mon.feed_command(t, rudder, rudder, 0.0)
        mon.feed("imu", t + 0.05, (heading, yaw))
        rep = mon.tick(t + 0.05)
    return rep


def test_limit_cycle_reaches_the_status_message_and_diagnostics():
    rep = _run(oscillate=True)
    msg = report_to_status(rep, Time(sec=40), "")
    assert msg.unstable and msg.limit_cycle
    diag = report_to_diagnostics(rep)
    lc = next(s for s in diag if s.name == "limit cycle")
    assert "limit cycle" in lc.message and lc.level == b"\x01"  # WARN
    calm = report_to_status(_run(oscillate=False), Time(sec=40), "")
    assert not calm.unstable and not calm.limit_cycle


def test_a_held_stability_residual_says_why_in_diagnostics():
    rep = _run(oscillate=False)
    assert rep.stability is None  # no model: nothing to hold
    for driven, expected in ((True, "stable (residual held: surf riding)"), (False, "stable")):
        st = StabilityStatus(False, 0.1, 0.1, 100, 0.0, math.nan, 0.1, surge_residual=2.4 if driven else 0.0)
        st = replace(st, driven=driven)
        status = next(s for s in report_to_diagnostics(replace(rep, stability=st)) if s.name == "stability")
        values = {kv.key: kv.value for kv in status.values}
        assert status.message == expected and values["driven"] == str(driven)
        assert float(values["surge_residual_mps2"]) == (2.4 if driven else 0.0)
