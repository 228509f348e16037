"""Bag round trip of the boat topics: simulator records -> the simulator node's messages ->
bag -> numpy series in the thesis convention (compass heading, NED velocity, + to starboard)."""

from __future__ import annotations

import math

import pytest

from avalon_sim.core.samples import ActuatorStateSample, GpsVel, ImuSample, WindSample
from avalon_tools.core.boatlog import read_boat_log
from avalon_tools.simbag import write_sim_bag


def test_records_come_back_in_the_thesis_convention(tmp_path):
    recs = []
    for i in range(5):
        t = 0.1 * (i + 1)
        recs += [
            ImuSample(t, math.radians(300.0), 0.1, 0.04, -0.05, 0.0, 0.0, -9.81),
            GpsVel(t, 1.5, -2.0, 2.5, math.atan2(-2.0, 1.5) % (2 * math.pi)),
            WindSample(t, -0.7, 6.0),
            ActuatorStateSample(t, 0.1, 0.12, -0.8, 0.11, 0.11, -0.8),
        ]
    write_sim_bag(tmp_path / "b", recs)
    log = read_boat_log(tmp_path / "b")
    assert log.imu is not None and log.vel is not None and log.wind is not None
    assert log.act is not None and log.cmd is not None
    assert list(log.imu.t) == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    assert log.imu["heading"][0] == pytest.approx(math.radians(300.0))
    assert log.imu["roll"][0] == pytest.approx(0.1)
    assert log.imu["pitch"][0] == pytest.approx(0.04)  # + bow up, as the simulator's
    assert log.imu["yaw_rate"][0] == pytest.approx(-0.05)
    assert (log.vel["vel_north"][0], log.vel["vel_east"][0]) == pytest.approx((1.5, -2.0))
    assert (log.wind["angle"][0], log.wind["speed"][0]) == pytest.approx((-0.7, 6.0))
    assert (log.act["rudder_left"][0], log.act["rudder_right"][0], log.act["sail"][0]) == pytest.approx(
        (0.1, 0.12, -0.8)
    )
    assert log.cmd["rudder_left"][0] == pytest.approx(0.11)
