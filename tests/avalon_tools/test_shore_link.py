"""A shore link: a laptop on another host of the subnet watches and steers the boat.

Two network namespaces joined by a veth pair stand for the boat and the laptop. The boat runs
the sim profile with ``--network subnet``; the shore side, with SUBNET discovery, echoes
``health/status``, sets a sailor gain and injects a fault through the ros2cli-like verbs. With
the default discovery (LOCALHOST) the shore side sees nothing. A machine that cannot make
namespaces fails the test with that reason.
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from avalon_msgs.msg import HealthStatus
from netns import spawn, two_hosts
from rosutil import ROOT, stop_group, wait_until

AVALON = str(ROOT / "scripts" / "avalon")
BOAT_IP, SHORE_IP = "10.99.0.1/24", "10.99.0.2/24"


@pytest.fixture
def netns() -> Iterator[tuple[str, str]]:
    """(boat, shore) network namespaces on one veth pair, multicast routed (DDS discovery)."""
    with two_hosts(("boat", "shore"), (BOAT_IP, SHORE_IP), multicast=True) as hosts:
        yield hosts


def in_ns(ns: str, *argv: str, discovery: str, timeout_s: float = 30.0) -> subprocess.CompletedProcess:
    """An avalon verb run in namespace ``ns`` with ROS_AUTOMATIC_DISCOVERY_RANGE=``discovery``."""
    cmd = ["ip", "netns", "exec", ns, "env", f"ROS_AUTOMATIC_DISCOVERY_RANGE={discovery}", AVALON, *argv]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)


def launch_boat(ns: str, profile: str, run_dir: Path, *extra: str) -> subprocess.Popen:
    """``avalon launch PROFILE`` in the boat namespace (its own process group)."""
    return spawn(
        ns, [AVALON, "launch", profile, "--run-dir", str(run_dir), *extra], run_dir.with_suffix(".out")
    )


def health(ns: str, discovery: str, timeout_s: float = 10.0) -> dict | None:
    """One health/status message echoed in ``ns`` (None when none came within ``timeout_s``)."""
    out = in_ns(
        ns, "topic", "echo", "health/status", "--once", "--timeout", str(timeout_s), discovery=discovery
    )
    return next(yaml.safe_load_all(out.stdout)) if out.returncode == 0 and out.stdout.strip() else None


def imu(status: dict | None) -> dict | None:
    return None if status is None else next((s for s in status["sensors"] if s["name"] == "imu"), None)


def test_shore_sees_and_steers_a_subnet_boat_and_nothing_of_a_localhost_one(netns, tmp_path: Path) -> None:
    boat, shore = netns
    # 1. the launcher's default keeps the boat to itself (a one-node profile, to be quick;
    # its own host sees the node)
    profile = tmp_path / "one.yaml"
    profile.write_text(
        yaml.safe_dump({"nodes": [{"name": "dummy", "package": "avalon_common", "executable": "dummy_node"}]})
    )
    local = launch_boat(boat, str(profile), tmp_path / "local")
    try:

        def listed(ns: str, discovery: str) -> list[str]:
            out = in_ns(ns, "node", "list", "--spin-time", "2", discovery=discovery)
            assert out.returncode == 0, out.stderr
            return out.stdout.split()

        assert wait_until(lambda: "/dummy" in listed(boat, "LOCALHOST"), 30.0), (
            tmp_path / "local.out"
        ).read_text()[-3000:]
        assert listed(shore, "SUBNET") == []
    finally:
        stop_group(local)

    # 2. --network subnet: the shore side watches, sets a gain and injects a fault
    seen = launch_boat(boat, "sim", tmp_path / "subnet", "--network", "subnet")
    try:
        first = health(shore, "SUBNET", 60.0)
        assert first is not None, (tmp_path / "subnet.out").read_text()[-3000:]
        set_gain = in_ns(shore, "param", "set", "/sailor", "heading_pid.kp", "1.5", discovery="SUBNET")
        assert set_gain.stdout.strip() == "Set parameter successful", set_gain.stdout + set_gain.stderr
        got = in_ns(shore, "param", "get", "/sailor", "heading_pid.kp", discovery="SUBNET")
        assert got.stdout.strip() == "Double value is: 1.5", got.stdout + got.stderr
        assert wait_until(lambda: (i := imu(health(shore, "SUBNET"))) is not None and i["faults"] == 0, 40.0)
        call = in_ns(
            shore,
            "service",
            "call",
            "sim/inject_fault",
            "avalon_msgs/srv/InjectFault",
            "{kind: 2, target: imu, start: .nan, duration: 0.0, value: .nan}",
            discovery="SUBNET",
        )
        assert call.returncode == 0 and "success=True" in call.stdout, call.stdout + call.stderr

        def imu_fault_reported() -> bool:
            i = imu(health(shore, "SUBNET"))
            return i is not None and i["faults"] != 0 and i["level"] >= HealthStatus.LEVEL_ERROR

        assert wait_until(imu_fault_reported, 40.0, poll_s=0.2), (tmp_path / "subnet.out").read_text()[-3000:]
    finally:
        stop_group(seen)
