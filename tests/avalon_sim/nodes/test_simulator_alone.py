"""A simulator never talks to another source of sensors or time: it refuses to start beside one."""

from __future__ import annotations

import subprocess

from rosutil import Processes, wait_until


def test_a_second_simulator_in_the_same_domain_refuses_to_start(tmp_path) -> None:
    procs = Processes()
    try:
        first = procs.run_node(
            "avalon_sim",
            "simulator",
            "-p",
            "scenario:=short",
            "-p",
            "mode:=realtime",
            log=tmp_path / "first.log",
        )
        assert wait_until(
            lambda: "simulator: scenario" in (tmp_path / "first.log").read_text(), timeout_s=60.0
        )
        second = procs.run_node(
            "avalon_sim",
            "simulator",
            "-r",
            "__node:=simulator_b",
            "-p",
            "scenario:=short",
            log=tmp_path / "second.log",
        )
        try:
            code = second.wait(60.0)
        except subprocess.TimeoutExpired as err:
            raise AssertionError(
                "the second simulator kept running:\n" + (tmp_path / "second.log").read_text()
            ) from err
        log = (tmp_path / "second.log").read_text()
        assert code == 2, log
        assert "refusing to start: /simulator on /clock already publishes in ROS domain" in log, log
        assert "lockstep: starting" not in log
        assert first.poll() is None, "the first simulator must go on"
    finally:
        procs.close()
