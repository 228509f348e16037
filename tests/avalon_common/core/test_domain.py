"""Private DDS domains: probing the RTPS ports a live participant binds."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from avalon_common.core.domain import (
    DomainError,
    domain_in_use,
    free_domain,
    participant_port,
    run_domain,
)
from rosutil import wait_until


def test_port_mapping_follows_rtps() -> None:
    assert participant_port(0, 0) == 7410 and participant_port(0, 1) == 7412
    assert participant_port(1, 0) == 7660 and participant_port(232, 0) == 65410


def test_run_domain_prefers_the_flag_then_the_environment() -> None:
    assert run_domain(7, {"ROS_DOMAIN_ID": "9"}) == (7, "--domain")
    assert run_domain(None, {"ROS_DOMAIN_ID": "9"}) == (9, "ROS_DOMAIN_ID")
    domain, why = run_domain(None, {})
    assert why == "a free domain" and not domain_in_use(domain)
    with pytest.raises(DomainError, match="outside 0-232"):
        run_domain(300, {})
    with pytest.raises(DomainError, match="is not a number"):
        run_domain(None, {"ROS_DOMAIN_ID": "x"})


def test_a_domain_with_a_live_participant_is_never_chosen() -> None:
    domain = free_domain(seed=1)
    other = free_domain([d for d in range(120, 233) if d != domain], seed=3)
    code = (
        "import rclpy, time; rclpy.init(); n = rclpy.create_node('probe_me'); "
        "print('up', flush=True); time.sleep(60)"
    )
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "up"
        assert wait_until(lambda: domain_in_use(domain), timeout_s=10.0)
        assert free_domain([domain, other], seed=2) == other
        with pytest.raises(DomainError, match="no free ROS domain among 1 probed"):
            free_domain([domain])
    finally:
        proc.kill()
        proc.wait()
    assert wait_until(lambda: not domain_in_use(domain), timeout_s=10.0)
