"""Sailor benchmarks. Run: `scripts/avalon bench` or `.venv/bin/python -m bench.control_bench`
from the repo root.

* control.heading_rms_deg / control.heading_rms_deg_old: heading-hold RMS error (deg) of the
  default controller (cascade, wave filter, shaped rudder) and the old heading PID (on the
  IMU signals, as in the thesis) in the simulator core (lockstep, no ROS), 0.5 m
  waves, gusts, default sensor noise, seeds 1-3, 60 s each (first 10 s skipped), mean of
  the three RMS values. Leeway correction off: this measures steering only.
* control.heading_rms_deg_response9 / _lf_only: the same runs with the default controller at
  response 9, and steering the LF estimate alone without a travel budget (the reference for
  the wave yaw that is not fought).
* control.loop_area_ratio: reverse-spiral hysteresis-loop area of the new controller over
  the old one's (maneuvers.reverse_spiral_test, motor ship, seeds 0-3, summed).
* control.inversion_us: one torque -> rudder inversion (root case), median of 9 x 200.
* control.latency_p99_ms: the sailor node in its own process (use_sim_time, lockstep) and
  this process driving it like the simulator does: per 0.1 s tick, wind, GPS velocity and
  heading command, then ``imu/data`` stamped t_k, then ``/clock`` = t_k; latency = from the
  ``imu/data`` publish to the arrival of the ``control/actuators`` message stamped t_k,
  99th percentile over 400 ticks (after 20 warm-up ticks). Ticks follow each other at
  once, as in a lockstep run. Needs the built workspace (``scripts/avalon bench`` sources it).
* control.rudder_travel_deg_per_min / control.rudder_energy_wh_per_day (and their ``_cascade``
  and ``_old`` rows, control.effort_heading_rms_deg, control.effort_heading_lf_rms_deg): one
  set of runs, three controllers side by side: the old heading PID, the thesis cascade on the
  IMU (wave filter and shaping off) and the default (wave filter, shaped rudder). Runs: a
  10-minute heading hold on a close reach (60 deg TWA) and on a broad reach (135 deg TWA),
  each in 0.6 m and in 1.5 m waves (3.5 s, travelling downwind) with gusts, leeway
  correction off, seed 1; and the default mission (`default` scenario without traffic and
  faults, the batch stack, to its finish). Travel: the left rudder's simulated angle, sum of
  |change| per minute after the first 10 s; energy: both servos through
  :mod:`avalon_common.core.servo_power` (boat YAML parameters) as Wh/day; heading RMS: the
  true heading against the command (the mission: against the sailor's corrected command,
  without the 20 s after each command change of more than 10 deg); "LF": the same after a
  10 s centred moving average (the wave-frequency yaw taken out), "WF yaw" the RMS of the
  heading minus that LF part (the wave-frequency yaw left in). A fourth controller, the
  default steering the LF estimate alone (wave passthrough 0) without a travel budget, is the
  reference for the wave yaw the sea imposes on a controller that does not fight it: its
  heading RMS is what "LF only" costs in true heading. Each row is the worst
  (travel, heading) or the mean (energy) of the five runs; ``python -m bench.control_bench
  effort`` prints the whole table (about 4 CPU min), ``python -m bench.control_bench
  response`` the default controller's four holds at responses 1, 3, 5, 7, 9.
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


def heading_rms(
    mode: str, seed: int, duration_s: float = 60.0, params: dict[str, Any] | None = None
) -> float:
    """Heading-hold RMS error (deg) of one run of ``mode`` on ``seed``, with the sailor
    parameters ``params`` set after the mode."""
    import numpy as np

    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor, thesis_config
    from avalon_sim.core.simulation import run_closed_loop

    # the old PID as the thesis ran it (on the IMU signals); the cascade as configured by default
    sailor = Sailor(config=thesis_config() if mode == "heading_pid" else None)
    sailor.set_param("rudder_mode", mode)
    sailor.set_param("leeway.enabled", False)
    for name, value in (params or {}).items():
        sailor.set_param(name, value)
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


@benchmark("control.heading_rms_deg_response9", unit="deg", goal="(peer: response 9)")
def heading_rms_deg_response9() -> float:
    """The default controller at response 9 (fights the waves, 810 deg/min travel budget)."""
    return statistics.fmean(heading_rms("yaw_rate_cascade", s, params={"response": 9.0}) for s in RMS_SEEDS)


@benchmark("control.heading_rms_deg_lf_only", unit="deg", goal="(reference: wave yaw not fought)")
def heading_rms_deg_lf_only() -> float:
    """The default controller steering the LF estimate alone (wave passthrough 0) with no
    travel budget: the true-heading RMS a controller that lets the boat yaw with the waves
    cannot beat by much."""
    lf_only = {
        "shaping.passthrough_max": 0.0,
        "shaping.travel_budget_max_rps": 100.0,
        "shaping.travel_budget_min_rps": 100.0,
    }
    return statistics.fmean(heading_rms("yaw_rate_cascade", s, params=lf_only) for s in RMS_SEEDS)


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


# --- rudder effort: three controllers side by side ------------------------------------------

EFFORT_CONTROLLERS = ("old", "cascade", "new", "lf")
EFFORT_SEAS = (
    ("close reach", 330.0, 0.6),
    ("close reach", 330.0, 1.5),
    ("broad reach", 135.0, 0.6),
    ("broad reach", 135.0, 1.5),
)
EFFORT_DURATION_S = 600.0
_EFFORT: dict[str, list[dict[str, Any]]] = {}


def effort_config(controller: str) -> Any:
    """SailorConfig of ``controller``: "old" heading PID and "cascade" as in the thesis (no
    wave filter, no shaping), "new" the default, "lf" the default steering the LF estimate
    alone (wave passthrough 0) with no travel budget: the reference for the wave yaw the sea
    imposes on a controller that does not fight it."""
    from avalon_control.core.sailor import SailorConfig, config_from_params, thesis_config

    if controller == "new":
        return SailorConfig()
    if controller == "lf":
        return config_from_params(
            {
                "shaping.passthrough_max": 0.0,
                "shaping.travel_budget_max_rps": 100.0,
                "shaping.travel_budget_min_rps": 100.0,
            },
            SailorConfig(),
        )
    if controller == "cascade":
        return thesis_config()
    return config_from_params({"rudder_mode": "heading_pid"}, thesis_config())


def _effort_scenario(heading_deg: float, waves_m: float) -> dict[str, Any]:
    return {
        "name": "control-effort",
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {
            "heading_deg": heading_deg,
            "speed_kn": 4.0,
            "sail_deg": 45.0 if heading_deg > 180 else -45.0,
        },
        "environment": {
            "wind": {
                "speed_kn": 12.0,
                "from_deg": 270.0,
                "gusts": {"speed_std_kn": 1.5, "speed_tau_s": 8.0, "dir_std_deg": 5.0, "dir_tau_s": 30.0},
            },
            "waves": {"height_m": waves_m, "period_s": 3.5, "towards_deg": 90.0},
        },
        "route": {"waypoints": [{"x_m": 1000.0, "y_m": 0.0}]},
        "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 1, "duration_s": EFFORT_DURATION_S},
    }


def _effort_figures(traj: Any, cmd: Any, keep: Any, params: Any) -> dict[str, float]:
    """Travel (deg/min), energy (Wh/day), heading RMS and LF heading RMS (deg) of one run;
    ``cmd`` the heading steered (compass rad per period), ``keep`` the periods counted."""
    import numpy as np

    from avalon_common.core.servo_power import energy_wh_per_day, steering_power_w

    t = traj.t
    late = t >= 10.0
    rudder = np.degrees(traj.rudder_left[late])
    minutes = (t[late][-1] - t[late][0]) / 60.0
    power = steering_power_w(
        params,
        t[late],
        traj.u[late],
        traj.v[late],
        traj.yaw_rate[late],
        traj.heel[late],
        {"left": traj.rudder_left[late], "right": traj.rudder_right[late]},
    )
    err = np.degrees(np.angle(np.exp(1j * (traj.heading - cmd))))
    lf = np.convolve(err, np.ones(101) / 101.0, mode="same")
    ok = keep & late
    # the moving average counts only where its whole window is kept (and not at the ends)
    window_ok = np.convolve((~ok).astype(float), np.ones(101), mode="same") == 0.0
    window_ok[:50] = window_ok[-50:] = False
    return {
        "travel": float(np.sum(np.abs(np.diff(rudder))) / minutes),
        "energy": energy_wh_per_day(t[late], power),
        "rms": float(np.sqrt(np.mean(err[ok] ** 2))),
        "lf_rms": float(np.sqrt(np.mean(lf[window_ok] ** 2))),
        # the wave-frequency yaw left in the heading: true heading minus its LF part
        "wf_rms": float(np.sqrt(np.mean((err - lf)[window_ok] ** 2))),
    }


def _effort_hold(
    controller: str, heading_deg: float, waves_m: float, response: float | None = None
) -> dict[str, float]:
    import numpy as np

    from avalon_common.core.model import BoatParams
    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor
    from avalon_sim.core.simulation import run_closed_loop

    sailor = Sailor(config=effort_config(controller))
    sailor.set_param("leeway.enabled", False)
    if response is not None:
        sailor.set_param("response", response)
    latch = InputLatch()
    latch.on_heading_cmd(math.radians(heading_deg))

    def ctl(t: float, records: list[Any]) -> Any:
        latch.feed(records)
        return sailor.command(t, latch.inputs()) if latch.ready else None

    traj = run_closed_loop(_effort_scenario(heading_deg, waves_m), ctl, seed=1)
    n = len(traj.t)
    return _effort_figures(traj, np.full(n, math.radians(heading_deg)), np.ones(n, bool), BoatParams())


def _effort_mission(controller: str) -> dict[str, float]:
    """The default mission (no traffic, no faults) sailed by the batch stack to its finish."""
    import numpy as np

    from avalon_sim.core.scenario import load_scenario
    from avalon_sim.core.simulation import run_closed_loop
    from avalon_tools.core.batch import StackController, StackOptions
    from avalon_tools.core.evaluation import load_scenario_dict

    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = []
    sc = load_scenario(data)
    stack = StackController(sc, StackOptions(sailor=effort_config(controller)))
    steered = [math.nan]

    def ctl(t: float, records: list[Any]) -> Any:
        cmd = stack(t, records)
        last = stack.sailor.rudder.last
        steered.append(last.heading_cmd_corrected if last is not None else math.nan)
        return cmd

    traj = run_closed_loop(sc, ctl, until=lambda: stack.completed)
    cmd = np.array(steered[: len(traj.t)])
    cmd = np.where(np.isnan(cmd), traj.heading, cmd)
    # the 20 s after each change of the steered heading by more than 10 deg in 1 s are a manoeuvre
    jump = np.abs(np.angle(np.exp(1j * (cmd[10:] - cmd[:-10])))) > math.radians(10.0)
    keep = np.ones(len(cmd), bool)
    for i in np.flatnonzero(jump):
        keep[i : i + 10 + 200] = False
    out = _effort_figures(traj, cmd, keep, sc.boat)
    out["completed"] = float(stack.completed)
    out["time_s"] = float(traj.t[-1])
    return out


def effort_runs() -> dict[str, list[dict[str, Any]]]:
    """{controller: [one row per run]} for the three controllers (computed once per process)."""
    if not _EFFORT:
        for c in EFFORT_CONTROLLERS:
            rows = []
            for point, hdg, waves in EFFORT_SEAS:
                rows.append({"run": f"{point}, {waves:g} m", **_effort_hold(c, hdg, waves)})
            rows.append({"run": "default mission", **_effort_mission(c)})
            _EFFORT[c] = rows
    return _EFFORT


def effort_table() -> str:
    """The three controllers' runs as a markdown table."""
    names = {
        "old": "old heading PID",
        "cascade": "thesis cascade (IMU)",
        "new": "default (wave filter, shaping, travel budget)",
        "lf": "reference: LF only, no budget",
    }
    lines = [
        "| run | controller | rudder travel °/min | energy Wh/day | heading RMS ° | LF heading RMS ° "
        "| WF yaw RMS ° |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    runs = effort_runs()
    for i in range(len(runs["new"])):
        for c in EFFORT_CONTROLLERS:
            r = runs[c][i]
            lines.append(
                f"| {r['run']} | {names[c]} | {r['travel']:.0f} | {r['energy']:.1f} | {r['rms']:.2f} | "
                f"{r['lf_rms']:.2f} | {r['wf_rms']:.2f} |"
            )
    for c in EFFORT_CONTROLLERS:
        m = runs[c][-1]
        lines.append(f"\ndefault mission, {names[c]}: completed {m['completed']:.0f}, {m['time_s']:.0f} s")
    return "\n".join(lines)


def response_table(responses: tuple[float, ...] = (1.0, 3.0, 5.0, 7.0, 9.0)) -> str:
    """The default controller's four 10-minute holds at each ``response`` (markdown)."""
    lines = [
        "| response | run | rudder travel °/min | energy Wh/day | heading RMS ° | LF heading RMS ° "
        "| WF yaw RMS ° |",
        "| ---: | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for resp in responses:
        for point, hdg, waves in EFFORT_SEAS:
            r = _effort_hold("new", hdg, waves, resp)
            lines.append(
                f"| {resp:g} | {point}, {waves:g} m | {r['travel']:.0f} | {r['energy']:.1f} | "
                f"{r['rms']:.2f} | {r['lf_rms']:.2f} | {r['wf_rms']:.2f} |"
            )
    return "\n".join(lines)


def _worst(controller: str, key: str) -> float:
    return max(r[key] for r in effort_runs()[controller])


def _mean(controller: str, key: str) -> float:
    return statistics.fmean(r[key] for r in effort_runs()[controller])


@benchmark("control.rudder_travel_deg_per_min", unit="deg/min", goal="<= 300")
def rudder_travel() -> float:
    """Default controller: worst rudder travel of the five effort runs."""
    return _worst("new", "travel")


@benchmark("control.rudder_travel_deg_per_min_cascade", unit="deg/min", goal="(thesis cascade, same runs)")
def rudder_travel_cascade() -> float:
    return _worst("cascade", "travel")


@benchmark("control.rudder_travel_deg_per_min_old", unit="deg/min", goal="(old heading PID, same runs)")
def rudder_travel_old() -> float:
    return _worst("old", "travel")


@benchmark("control.rudder_travel_ratio", unit="ratio", goal="< 1 (default / thesis cascade, mean)")
def rudder_travel_ratio() -> float:
    return _mean("new", "travel") / _mean("cascade", "travel")


@benchmark("control.rudder_energy_wh_per_day", unit="Wh/day", goal="(reported; mean of the runs)")
def rudder_energy() -> float:
    return _mean("new", "energy")


@benchmark("control.rudder_energy_wh_per_day_cascade", unit="Wh/day", goal="(thesis cascade)")
def rudder_energy_cascade() -> float:
    return _mean("cascade", "energy")


@benchmark("control.rudder_energy_wh_per_day_old", unit="Wh/day", goal="(old heading PID)")
def rudder_energy_old() -> float:
    return _mean("old", "energy")


@benchmark("control.effort_heading_rms_deg", unit="deg", goal="<= 2 (worst of the effort runs)")
def effort_heading_rms() -> float:
    return _worst("new", "rms")


@benchmark("control.effort_heading_lf_rms_deg", unit="deg", goal="<= 2 (worst, wave yaw averaged out)")
def effort_heading_lf_rms() -> float:
    return _worst("new", "lf_rms")


if __name__ == "__main__" and sys.argv[1:2] in (["effort"], ["response"]):
    t0 = time.perf_counter()
    print(effort_table() if sys.argv[1] == "effort" else response_table())
    print(f"({time.perf_counter() - t0:.0f} s)")
    raise SystemExit(0)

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
