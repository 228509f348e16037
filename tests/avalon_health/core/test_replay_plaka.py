"""Replay of a real 4-hour sailing log (signalk-plaka.log) through the GPS and wind checks.

The log: a ~6 kn yacht (VHW/VTG), GLL fixes every ~2 s with 3-decimal minutes (1.85 m
quanta), MWV apparent wind every ~4 s (1 deg / ~0.2 kn resolution, damped), a ~20 minute
stop at ~12:10-12:30 with identical fixes, zero water speed, zero wind speed and a spell of
MWV status V. None of that is a sensor fault, so the monitor must stay silent; and the same
thresholds must still catch faults injected into the real data.
"""

from __future__ import annotations

import math

import pytest
from pynmeagps import NMEAReader

from avalon_health.core.common import FaultKind, Level
from avalon_health.core.monitor import HealthMonitor, MonitorConfig
from datafiles import DATA

LOG = DATA / "nmea" / "signalk-plaka.log"
KN = 1852.0 / 3600.0
WANTED = ("GLL", "VTG", "VHW", "MWV", "ZDA")


def _f(v) -> float:
    return math.nan if v == "" or v is None else float(v)


@pytest.fixture(scope="module")
def events():
    """(t, sensor, value) from the log; t from the last ZDA/GLL time (1 s resolution)."""
    out = []
    t = None
    with LOG.open(encoding="ascii", errors="replace") as fh:
        for line in fh:
            if line[3:6] not in WANTED:
                continue
            msg = NMEAReader.parse(line.strip())
            if msg.msgID in ("ZDA", "GLL") and msg.time not in ("", None):
                t = float(msg.time.hour * 3600 + msg.time.minute * 60 + msg.time.second)
            if t is None:
                continue
            if msg.msgID == "GLL":
                ok = msg.status == "A"
                out.append((t, "gps", (_f(msg.lat) if ok else math.nan, _f(msg.lon) if ok else math.nan)))
            elif msg.msgID == "VTG":
                out.append((t, "gps_vel", (_f(msg.sogn) * KN, math.radians(_f(msg.cogt)))))
            elif msg.msgID == "VHW":
                out.append((t, "water_speed", (_f(msg.spdN) * KN,)))
            elif msg.msgID == "MWV" and msg.reference == "R":  # relative = apparent
                ok = msg.status == "A"
                ang = math.remainder(math.radians(_f(msg.angle)), 2 * math.pi) if ok else math.nan
                out.append((t, "wind", (ang, _f(msg.speed) * KN if ok else math.nan)))
    return out


def replay(events, tick_s: float = 1.0):
    """Run the monitor (GPS and wind only: the log has no IMU); returns (alarms, stats)."""
    mon = HealthMonitor(MonitorConfig(sensors=("gps", "wind")))
    alarms = []
    stats = {"gps_jump": 0.0, "wind_jump": 0.0, "gps_freeze_run_s": 0.0, "wind_freeze_run_s": 0.0}
    next_tick = events[0][0]
    for t, name, value in events:
        while next_tick < t:
            r = mon.tick(next_tick)
            alarms += [(r.t, n, s.faults) for n, s in r.sensors.items() if s.level != Level.OK]
            for n in ("gps", "wind"):
                v = r.sensors[n].values
                if math.isfinite(v["jump_ratio"]):
                    stats[f"{n}_jump"] = max(stats[f"{n}_jump"], v["jump_ratio"])
                stats[f"{n}_freeze_run_s"] = max(stats[f"{n}_freeze_run_s"], v["freeze_run_s"])
            next_tick += tick_s
        mon.feed(name, t, value)
    return alarms, stats


def test_log_replay_raises_no_false_alarm(events):
    assert sum(1 for e in events if e[1] == "gps") == 7250
    alarms, stats = replay(events)
    assert alarms == []
    # the checks were exercised, not idle: steps up to a third of the reachable radius
    # (11.3 m in a 2 s stamp step), long runs of identical fixes (moored) and of identical
    # apparent wind (at the stop)
    assert 0.3 < stats["gps_jump"] < 1.0
    assert stats["gps_freeze_run_s"] > 60.0
    assert stats["wind_freeze_run_s"] > 20.0


def test_faults_injected_into_the_log_are_caught(events):
    # at 10:30 the boat makes ~6 kn: freeze the GPS for 60 s from 10:30:00, and add a
    # 150 m wild fix at 11:00:00
    t_freeze, t_jump = 10.5 * 3600, 11.0 * 3600
    frozen = None
    t_wild = math.nan
    injected = []
    for t, name, v in events:
        if name == "gps":
            if t < t_freeze:
                frozen = v
            elif t < t_freeze + 60.0:
                v = frozen
            elif t >= t_jump and math.isnan(t_wild):  # the first fix from 11:00:00
                t_wild = t
                v = (v[0] + math.degrees(150.0 / 6371008.8), v[1])
        injected.append((t, name, v))
    alarms, _ = replay(injected)
    freeze = [a for a in alarms if FaultKind.FREEZE in a[2]]
    jump = [a for a in alarms if FaultKind.JUMP in a[2]]
    # fixes come every ~2 s and the monitor ticks at 1 Hz: the freeze shows within the 3 s
    # window plus one fix period, the wild fix at the first tick after it
    assert freeze and 0.0 < freeze[0][0] - t_freeze <= 3.0 + 2.0
    assert jump and 0.0 <= jump[0][0] - t_wild <= 1.0
    assert {a[1] for a in alarms} == {"gps"}
