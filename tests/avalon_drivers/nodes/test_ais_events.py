"""`ais/report` is an event stream: every report of a real capture arrives, under load.

Each AIS report is one ship's update; a lost one is a ship the tracker does not see. The
driver publishes reports with the EVENTS profile (reliable, deep history) and the stack
subscribes with it. Replayed at 300 lines/s (four times a VHF channel's maximum) with a CPU
hog on one of the two cores, a subscriber as the avoidance node's gets every report.
"""

from __future__ import annotations

import subprocess

from avalon_common.ros.qos import EVENTS
from avalon_drivers.core.ais import AisDecoder
from avalon_msgs.msg import AisReport
from datafiles import DATA
from rosutil import ROOT, Processes, ros_node, spin_until

LOG = DATA / "ais" / "signalk-nais400-merrimac.log"


def test_every_report_of_a_real_capture_arrives_at_300_lines_per_s_beside_a_cpu_hog(tmp_path) -> None:
    expected = [r for r in AisDecoder().feed(LOG.read_bytes(), 0.0) if not r.own_ship]
    positions = [r for r in expected if r.has_position]
    names = [r for r in expected if r.msg_type in (5, 24) and r.name]
    assert len(positions) > 500 and len(names) > 30  # the capture's 531 position reports, 33 names
    procs = Processes()
    hog = subprocess.Popen(["yes"], stdout=subprocess.DEVNULL)  # one core busy
    try:
        with ros_node("ais_events_listener") as (node, ex):
            got: list[AisReport] = []
            node.create_subscription(AisReport, "ais/report", got.append, EVENTS)
            argv = [str(ROOT / "scripts" / "avalon"), "run", "avalon_drivers", "ais_driver", "--ros-args"]
            for p in (f"port:=file://{LOG}", "replay_rate_hz:=300.0", "replay_start_delay_s:=5.0"):
                argv += ["-p", p]
            procs.start(argv, log=tmp_path / "ais_driver.log")
            assert spin_until(ex, lambda: len(got) >= len(expected), 60.0), (
                f"received {len(got)} of {len(expected)} reports; "
                + (tmp_path / "ais_driver.log").read_text()[-2000:]
            )
            spin_until(ex, lambda: False, 0.5)  # and no more than that
    finally:
        hog.kill()
        hog.wait()
        procs.close()
    assert [m.mmsi for m in got] == [r.mmsi for r in expected]
    assert sum(m.has_position for m in got) == len(positions)
    assert sum(bool(m.name) and m.msg_type in (5, 24) for m in got) >= len(names)
