"""A simulator never talks to another source of sensors or time: beside another /clock
publisher it refuses to start, in one line naming that publisher, with a non-zero exit."""

from __future__ import annotations

import subprocess
from pathlib import Path

from rosgraph_msgs.msg import Clock

from avalon_common.ros.qos import CLOCK
from rosutil import ros_node


def test_the_simulator_refuses_to_start_beside_another_clock(procs, tmp_path: Path) -> None:
    log = tmp_path / "sim.log"
    with ros_node("fake_clock") as (node, _ex):
        node.create_publisher(Clock, "/clock", CLOCK)
        sim = procs.run_node(
            "avalon_sim", "simulator", "-p", "scenario:=short", "-p", "mode:=lockstep", log=log
        )
        try:
            code = sim.wait(60.0)
        except subprocess.TimeoutExpired as err:
            raise AssertionError("the simulator kept running:\n" + log.read_text()) from err
    text = log.read_text()
    refusals = [line for line in text.splitlines() if "refusing to start" in line]
    assert code == 2, text
    assert len(refusals) == 1, text
    assert "refusing to start: /fake_clock already publishes /clock in ROS domain" in refusals[0]
    assert "lockstep: starting" not in text and "Traceback" not in text
