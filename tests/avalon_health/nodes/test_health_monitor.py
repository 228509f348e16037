"""health_monitor node: a stale GPS and a silent node show up on health/status and
diagnostics, and the launcher's restart service is called for the silent node."""

from __future__ import annotations

import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import NavSatFix

from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import COMMAND, SENSOR
from avalon_msgs.msg import HealthStatus, Heartbeat, SensorHealth
from avalon_msgs.srv import RestartNode
from rosutil import ROOT, Processes, ros_node, spin_until


@pytest.fixture
def monitor_process(tmp_path):
    procs = Processes()
    try:
        # started like `ros2 run` (scripts/avalon run), as the other node tests do
        procs.start(
            [
                str(ROOT / "scripts" / "avalon"),
                "run",
                "avalon_health",
                "health_monitor",
                "--ros-args",
                "-p",
                "rate_hz:=10.0",
                "-p",
                "restart_grace_s:=2.0",
                "-p",
                "sensors:=['gps']",
                "-p",
                "use_model:=false",
            ],
            log=tmp_path / "health_monitor.log",
        )
        yield tmp_path / "health_monitor.log"
    finally:
        procs.close()


def test_stale_gps_and_silent_node_are_reported_and_restart_is_requested(monitor_process):
    with ros_node("health_test") as (node, ex):
        statuses: list[HealthStatus] = []
        diags: list[DiagnosticArray] = []
        restarts: list[str] = []
        node.create_subscription(HealthStatus, "health/status", statuses.append, COMMAND)
        node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, COMMAND)

        def on_restart(req, resp):
            restarts.append(req.node_name)
            resp.success, resp.message, resp.restarts = True, "restarted (test)", len(restarts)
            return resp

        node.create_service(RestartNode, "launcher/restart_node", on_restart)
        fix_pub = node.create_publisher(NavSatFix, "gps/fix", SENSOR)
        hb_pub = node.create_publisher(Heartbeat, "heartbeat", COMMAND)
        state = {"gps": True, "beat": True, "seq": 0, "k": 0}

        def publish():
            now = time.time()
            stamp = conv.to_stamp(now)
            k = state["k"] = state["k"] + 1
            if state["gps"]:
                # 5 Hz fixes with a little noise, boat at rest
                fix_pub.publish(
                    conv.latlon_to_navsatfix(
                        47.0 + 1e-6 * math.sin(k), 8.4 + 1e-6 * math.cos(1.7 * k), stamp, horizontal_var=1.0
                    )
                )
            if state["beat"] and k % 2 == 0:  # heartbeats at 2.5 Hz
                msg = Heartbeat(node_name="/fake_driver", sequence=state["seq"], pid=0)
                msg.header.stamp = stamp
                hb_pub.publish(msg)
                state["seq"] += 1

        node.create_timer(0.2, publish)

        def last():
            return statuses[-1] if statuses else None

        def gps(st):
            return next((s for s in st.sensors if s.name == "gps"), None)

        def fake(st):
            return next((n for n in st.nodes if n.name == "fake_driver"), None)

        # OK with fixes received (a finite age): during its start-up grace the monitor
        # reports a GPS it has not heard yet as OK too
        assert spin_until(
            ex,
            lambda: (
                last() is not None
                and gps(last()) is not None
                and gps(last()).level == HealthStatus.LEVEL_OK
                and math.isfinite(gps(last()).age)
                and fake(last()) is not None
                and fake(last()).alive
            ),
            30.0,
        ), monitor_process.read_text()
        assert last().failsafe == HealthStatus.FAILSAFE_NONE

        state["gps"] = False
        assert spin_until(ex, lambda: gps(last()).level == HealthStatus.LEVEL_STALE, 15.0), (
            gps(last()),
            monitor_process.read_text(),
        )
        g = gps(last())
        assert g.faults & SensorHealth.FAULT_STALE and g.age > 0.4
        assert last().failsafe == HealthStatus.FAILSAFE_GPS_DEAD_RECKONING

        state["beat"] = False
        assert spin_until(ex, lambda: restarts and not fake(last()).alive, 15.0)
        assert restarts[0] == "fake_driver"
        assert fake(last()).restarts_requested >= 1
        assert fake(last()).level == HealthStatus.LEVEL_ERROR

        # diagnostics (about 1 Hz) carry one task per sensor and per node, diagnostic_updater style
        want = {"health_monitor: gps", "health_monitor: node fake_driver"}
        assert spin_until(ex, lambda: any({s.name for s in d.status} >= want for d in diags), 5.0)
