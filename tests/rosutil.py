"""For tests that talk ROS: private context, waiting on conditions, node processes.

Every wait has a timeout; every started process is killed (whole process group) at teardown.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

ROOT = Path(__file__).resolve().parents[1]


@contextmanager
def ros_node(name: str) -> Iterator[tuple[Node, SingleThreadedExecutor]]:
    """A node in its own rclpy context and executor, torn down on exit."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(name, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        yield node, ex
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def spin_until(executor: SingleThreadedExecutor, cond: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """Spin until ``cond()`` is true or ``timeout_s`` wall seconds passed; return cond()."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True


def wait_until(cond: Callable[[], bool], timeout_s: float, poll_s: float = 0.05) -> bool:
    """Poll ``cond()`` (no ROS) until true or timeout."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(poll_s)
    return True


def run_avalon(args: Sequence[str], timeout_s: float = 300.0) -> str:
    """Run ``scripts/avalon ARGS`` to the end in its own process group; its output (stdout and
    stderr). A run that outlives ``timeout_s`` is killed and fails the test with its tail."""
    p = subprocess.Popen(
        [str(ROOT / "scripts" / "avalon"), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired as err:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        raise AssertionError(f"avalon {' '.join(args)} did not finish:\n" + out[-3000:]) from err
    return out


def stop_group(proc: subprocess.Popen, timeout_s: float = 20.0) -> None:
    """SIGINT the process group of ``proc`` (started with ``start_new_session``), SIGKILL it
    if it has not ended within ``timeout_s``."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout_s)
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(5.0)


class Processes:
    """Starts commands in their own process groups and kills them all at ``close()``."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen] = []

    def start(
        self, argv: Sequence[str], log: Path | None = None, env: dict | None = None
    ) -> subprocess.Popen:
        out = open(log, "wb") if log else subprocess.DEVNULL
        p = subprocess.Popen(
            list(argv),
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env={**os.environ, **(env or {})},
        )
        self.procs.append(p)
        return p

    def run_node(self, pkg: str, exe: str, *ros_args: str, log: Path | None = None) -> subprocess.Popen:
        """Start an installed node like `ros2 run pkg exe --ros-args ...`."""
        argv = [str(ROOT / "scripts" / "avalon"), "run", pkg, exe]
        if ros_args:
            argv += ["--ros-args", *ros_args]
        return self.start(argv, log=log)

    def close(self, timeout_s: float = 5.0) -> None:
        for p in self.procs:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + timeout_s
        for p in self.procs:
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(2.0)


def start_short_sim_graph(procs: Processes, logs: Path, health_monitor: bool = False) -> None:
    """The small live graph the CLI tests inspect: the sailor and a simulator sailing the short
    scenario in real time for up to 600 s (and, if asked, a health monitor on sim time)."""
    procs.run_node("avalon_control", "sailor", log=logs / "sailor.log")
    procs.run_node(
        "avalon_sim",
        "simulator",
        "-p",
        "scenario:=short",
        "-p",
        "mode:=realtime",
        "-p",
        "duration_s:=600.0",
        log=logs / "sim.log",
    )
    if health_monitor:
        procs.run_node("avalon_health", "health_monitor", "-p", "use_sim_time:=true", log=logs / "health.log")
