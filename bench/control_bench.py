"""Sailor benchmarks. Run: `scripts/avalon bench` or `.venv/bin/python -m bench.control_bench`
from the repo root.

* control.heading_rms_deg / control.heading_rms_deg_old: heading-hold RMS error (deg) of the
  new cascade and the old heading PID in the simulator core (lockstep, no ROS), 0.5 m
  waves, gusts, default sensor noise, seeds 1-3, 60 s each (first 10 s skipped), mean of
  the three RMS values. Leeway correction off: this measures steering only.
* control.loop_area_ratio: reverse-spiral hysteresis-loop area of the new controller over
  the old one's (maneuvers.reverse_spiral_test, motor ship, seeds 0-3, summed).
* control.inversion_us: one torque -> rudder inversion (root case), median of 9 x 200.
* control.latency_p99_ms: the sailor node in its own process (use_sim_time, lockstep) and
  this process driving it like the simulator does: per 0.1 s tick, wind, GPS velocity and
  heading command, then ``imu/data`` stamped t_k, then ``/clock`` = t_k; latency = from the
  ``imu/data`` publish to the arrival of the ``control/actuators`` message stamped t_k,
  99th percentile over 400 ticks (after 20 warm-up ticks). Ticks follow each other at
  once, as in a lockstep run. Needs the built workspace (``scripts/avalon bench`` sources it).
* control.latency_floor_p99_ms: the same harness with a null node in place of the sailor
  (bench/echo_node.py: same subscriptions, QoS and executor, answers each IMU sample at
  once): what DDS, rclpy and the machine cost before the sailor does any work. On these
  shared machines the floor itself moves by 3x between hours, so read the sailor's number
  next to the floor measured in the same run.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from typing import Any

from bench import ROOT
from bench.registry import benchmark

RMS_SEEDS = (1, 2, 3)
LOOP_SEEDS = (0, 1, 2, 3)


def _scenario(waves_m: float = 0.5) -> dict[str, Any]:
    return {
        "name": "control-bench",
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"heading_deg": 0.0, "speed_kn": 4.0, "sail_deg": 45.0},
        "environment": {
            "wind": {
                "speed_kn": 12.0,
                "from_deg": 300.0,
                "gusts": {"speed_std_kn": 1.5, "speed_tau_s": 8.0, "dir_std_deg": 5.0, "dir_tau_s": 30.0},
            },
            "waves": {"height_m": waves_m, "period_s": 3.0, "towards_deg": 90.0},
        },
        "route": {"waypoints": [{"x_m": 1000.0, "y_m": 0.0}]},
        "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 1, "duration_s": 60.0},
    }


def heading_rms(mode: str, seed: int, duration_s: float = 60.0) -> float:
    """Heading-hold RMS error (deg) of one run of ``mode`` on ``seed``."""
    import numpy as np

    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor
    from avalon_sim.core.simulation import run_closed_loop

    sailor = Sailor()
    sailor.set_param("rudder_mode", mode)
    sailor.set_param("leeway.enabled", False)
    latch = InputLatch()
    latch.on_heading_cmd(0.0)

    def ctl(t: float, records: list[Any]) -> Any:
        latch.feed(records)
        if not latch.ready:
            return None
        return sailor.update(t, latch.inputs())[0]

    traj = run_closed_loop(_scenario(), ctl, seed=seed, duration_s=duration_s)
    h = np.degrees(np.unwrap(traj.heading))[traj.t >= 10.0]
    return float(np.sqrt(np.mean(h**2)))


@benchmark("control.heading_rms_deg", unit="deg", goal="<= 2")
def heading_rms_deg() -> float:
    """New controller: mean heading RMS over seeds 1-3 (0.5 m waves, gusts)."""
    return statistics.fmean(heading_rms("yaw_rate_cascade", s) for s in RMS_SEEDS)


@benchmark("control.heading_rms_deg_old", unit="deg", goal="> control.heading_rms_deg")
def heading_rms_deg_old() -> float:
    """Old heading PID on the same seeds and scenario."""
    return statistics.fmean(heading_rms("heading_pid", s) for s in RMS_SEEDS)


@benchmark("control.loop_area_ratio", unit="ratio", goal="<= 0.1")
def loop_area_ratio() -> float:
    """Reverse-spiral loop area new / old, seeds 0-3 summed."""
    from avalon_control.core.maneuvers import WorldSetup, reverse_spiral_test

    setup = WorldSetup()
    new = sum(reverse_spiral_test("new", setup, seed=s).loop_area for s in LOOP_SEEDS)
    old = sum(reverse_spiral_test("old", setup, seed=s).loop_area for s in LOOP_SEEDS)
    return new / old


@benchmark("control.inversion_us", unit="us", goal="<= 300")
def inversion_us(repeats: int = 9, n: int = 200) -> float:
    """One torque -> rudder inversion at cruising speed (root found); median of repeats."""
    from avalon_common.core.model import BoatParams, BoatState, Environment
    from avalon_control.core.rudder import invert_rudder_torque

    params = BoatParams()
    env = Environment(6.0, math.radians(300.0))
    state = BoatState(0.0, 0.0, 0.3, 2.3, 0.08, 0.05, 0.12)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n):
            res = invert_rudder_torque(params, state, env, 0.7, -300.0 + 3.0 * i)
        times.append((time.perf_counter() - t0) / n * 1e6)
        if res.case != "root":
            raise RuntimeError(f"benchmark inversion ended in case {res.case}")
    return statistics.median(times)


@benchmark("control.latency_p99_ms", unit="ms", goal="<= 2")
def latency_p99_ms(ticks: int = 400, warmup: int = 20) -> float:
    """imu/data publish -> control/actuators arrival through DDS, two processes, p99."""
    lat = _latency_run(
        [
            str(ROOT / "scripts" / "avalon"),
            "run",
            "avalon_control",
            "sailor",
            "--ros-args",
            "-p",
            "use_sim_time:=true",
            "-p",
            "rate_hz:=10.0",
        ],
        ticks,
        warmup,
    )
    latency_p99_ms.last = lat  # type: ignore[attr-defined]
    return _p99(lat)


@benchmark("control.latency_floor_p99_ms", unit="ms", goal="(reference for control.latency_p99_ms)")
def latency_floor_p99_ms(ticks: int = 400, warmup: int = 20) -> float:
    """The same harness with a null node answering at once: the DDS/rclpy floor, p99."""
    lat = _latency_run([sys.executable, "-m", "bench.echo_node"], ticks, warmup, "echo node")
    latency_floor_p99_ms.last = lat  # type: ignore[attr-defined]
    return _p99(lat)


def _p99(lat: list[float]) -> float:
    import numpy as np

    return float(np.percentile(lat, 99))


def _latency_run(cmd: list[str], ticks: int, warmup: int, name: str = "sailor") -> list[float]:
    """Drive the node started by ``cmd`` like the simulator does (module docstring) and
    return the per-tick latencies, ms."""
    import os
    import signal
    import subprocess

    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    from avalon_common.core.frames import Attitude
    from avalon_common.ros import conversions as conv
    from avalon_common.ros.node import make_executor
    from avalon_common.ros.qos import CLOCK, COMMAND, SENSOR
    from avalon_msgs.msg import ActuatorCommand, HeadingCommand, Wind

    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env=env,
        cwd=str(ROOT),
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("control_latency_bench", context=ctx)
    # the same executor as the nodes (EventsExecutor): the arrival stamp should not carry
    # the Python executor's wait-set rebuild
    ex = make_executor(context=ctx)
    ex.add_node(node)
    got: dict[float, float] = {}
    node.create_subscription(
        ActuatorCommand,
        "control/actuators",
        lambda m: got.setdefault(round(conv.from_stamp(m.header.stamp), 3), time.perf_counter()),
        COMMAND,
    )
    clock_pub = node.create_publisher(Clock, "/clock", CLOCK)
    imu_pub = node.create_publisher(Imu, "imu/data", SENSOR)
    wind_pub = node.create_publisher(Wind, "wind/apparent", SENSOR)
    vel_pub = node.create_publisher(TwistStamped, "gps/vel", SENSOR)
    hdg_pub = node.create_publisher(HeadingCommand, "nav/heading_cmd", COMMAND)
    lat: list[float] = []
    try:
        k = 0
        deadline = time.monotonic() + 60.0
        while len(lat) < ticks:
            k += 1
            t = 1000.0 + 0.1 * k
            stamp = conv.to_stamp(t)
            w = Wind(reference=Wind.REFERENCE_APPARENT, angle=-1.2, speed=6.0)
            w.header.stamp = stamp
            wind_pub.publish(w)
            vel_pub.publish(conv.cog_sog_to_twist(0.0, 2.5, stamp))
            h = HeadingCommand(heading=0.05)
            h.header.stamp = stamp
            hdg_pub.publish(h)
            t0 = time.perf_counter()
            imu_pub.publish(conv.attitude_to_imu(Attitude(heading=0.0, roll=0.05), stamp))
            clock_pub.publish(Clock(clock=stamp))
            key = round(t, 3)
            wait_until = time.monotonic() + (0.5 if lat else 2.0)
            while key not in got and time.monotonic() < wait_until:
                ex.spin_once(timeout_sec=0.002)
            if key in got and k > warmup:
                lat.append((got[key] - t0) * 1e3)
            if time.monotonic() > deadline:
                raise RuntimeError(f"{name} answered only {len(lat)} of {ticks} ticks in 60 s")
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(5.0)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(proc.pid, signal.SIGKILL)
    return lat


if __name__ == "__main__":
    for name, fn in (
        ("control.inversion_us", inversion_us),
        ("control.heading_rms_deg", heading_rms_deg),
        ("control.heading_rms_deg_old", heading_rms_deg_old),
        ("control.loop_area_ratio", loop_area_ratio),
        ("control.latency_p99_ms", latency_p99_ms),
        ("control.latency_floor_p99_ms", latency_floor_p99_ms),
    ):
        t0 = time.perf_counter()
        print(f"{name} {fn():.4g}   ({time.perf_counter() - t0:.1f} s)")
