"""Benchmarks of the tools' view of a running node: a parameter set through the services.

``tools.param_set_ms_p99``: from a set request (rcl_interfaces SetParameters, as `avalon
param set` and `ros2 param set` send it) until the node's output shows the new value. The
node is the servo driver on a pseudo-tty with an emulated Maestro (the drivers' own
:class:`~avalon_drivers.core.maestro.MaestroEmulator`) and no command, so it holds the
safe position; each set changes ``sail_eased_rad`` and the time runs until an
``actuators/state`` with that sail target arrives. It includes the node's loop period
(``rate_hz`` 100 here: up to 10 ms). The peer in the same run is a plain get round trip of
the same parameter (``tools.param_get_ms_p99``); their ratio is ``tools.param_set_get_ratio``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import threading
import time
from functools import cache
from pathlib import Path

from bench import ROOT
from bench.registry import benchmark

SETS = 300
RATE_HZ = 100.0


def _maestro(fd: int) -> None:
    """Answer the servo driver's commands on the pty's far end until the pty closes."""
    from avalon_drivers.core.maestro import MaestroEmulator

    emu = MaestroEmulator()
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            return
        reply = emu.feed(data)
        if reply:
            os.write(fd, reply)


@cache
def _run(n: int = SETS) -> tuple[list[float], list[float]]:
    """(set -> output ms, get round trip ms), n of each."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from avalon_common.ros.qos import SENSOR
    from avalon_msgs.msg import ActuatorState

    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    master, slave = os.openpty()
    threading.Thread(target=_maestro, args=(master,), daemon=True).start()
    with tempfile.TemporaryDirectory() as tmp:
        log = open(Path(tmp) / "servo.log", "wb")  # noqa: SIM115 - closed below
        proc = subprocess.Popen(
            [
                str(ROOT / "scripts" / "avalon"),
                "run",
                "avalon_drivers",
                "servo_driver",
                "--ros-args",
                "-r",
                "__ns:=/param_bench",
                "-p",
                f"port:={os.ttyname(slave)}",
                "-p",
                f"rate_hz:={RATE_HZ}",
                "-p",
                "read_timeout_s:=0.005",
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("param_set_bench", context=ctx)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        seen: list[tuple[float, float]] = []  # (arrival monotonic s, |sail target| rad)
        node.create_subscription(
            ActuatorState,
            "/param_bench/actuators/state",
            lambda m: seen.append((time.monotonic(), abs(m.sail_target))),
            SENSOR,
        )
        client = AsyncParameterClient(node, "/param_bench/servo_driver")
        try:
            deadline = time.monotonic() + 60.0
            while not (client.services_are_ready() and seen):
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise RuntimeError(f"servo driver not up (see {log.name})")
                ex.spin_once(timeout_sec=0.05)
            set_ms, get_ms = [], []
            for k in range(n):
                target = 0.9 if k % 2 == 0 else 1.0
                t0 = time.monotonic()
                future = client.set_parameters([Parameter("sail_eased_rad", value=target)])
                while not any(t >= t0 and abs(v - target) < 0.005 for t, v in seen[-5:]):
                    if time.monotonic() - t0 > 5.0:
                        raise RuntimeError(f"sail target {target} never showed")
                    ex.spin_once(timeout_sec=0.01)
                set_ms.append((time.monotonic() - t0) * 1e3)
                ex.spin_until_future_complete(future, timeout_sec=5.0)
                if not future.result().results[0].successful:
                    raise RuntimeError(f"set refused: {future.result().results[0].reason}")
                t0 = time.monotonic()
                got = client.get_parameters(["sail_eased_rad"])
                ex.spin_until_future_complete(got, timeout_sec=5.0)
                if not got.done():
                    raise RuntimeError("get: no answer")
                get_ms.append((time.monotonic() - t0) * 1e3)
            return set_ms, get_ms
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
            log.close()
            os.close(master)
            os.close(slave)


def _p99(ms: list[float]) -> float:
    import numpy as np

    return float(np.percentile(ms, 99))


@benchmark("tools.param_set_ms_p99", unit="ms", goal="<= 50 (ros2cli users expect well under 100)")
def param_set_ms_p99() -> float:
    """Set through the parameter service until the node's output shows it, p99 of 300 sets."""
    return _p99(_run()[0])


@benchmark("tools.param_get_ms_p99", unit="ms", goal="(peer: a get round trip, same run)")
def param_get_ms_p99() -> float:
    """A get round trip of the same parameter, p99 of 300."""
    return _p99(_run()[1])


@benchmark("tools.param_set_get_ratio", unit="ratio", goal="(set -> behaviour / get, p99)")
def param_set_get_ratio() -> float:
    """tools.param_set_ms_p99 / tools.param_get_ms_p99 of the same run."""
    set_ms, get_ms = _run()
    return _p99(set_ms) / _p99(get_ms)
