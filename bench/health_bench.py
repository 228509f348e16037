"""Health-monitor benchmarks: detection delays on the pure core, node restarts end to end.

Detection delays are measured on cheap synthetic streams (avalon_health.core.synthetic:
a kinematic boat at 2.5 m/s, GPS 1 Hz with 1.5 m noise, IMU 10 Hz, apparent wind 4 Hz) fed
through a full HealthMonitor ticking at 10 Hz: delay = time of the first report that shows
the fault - fault onset, in seconds, WORST over 10 onsets at random phases and over the
three sensors (so the 1 Hz GPS dominates: "1 sample" = 1.0 s).
``health.delay_dead_node_synthetic_s`` is the heartbeat countdown alone (synthetic 2 Hz
heartbeats, 10 Hz tick). ``health.delay_dead_node_s`` and ``health.restart_s`` are measured
end to end in ROS (:func:`restart_trials`: launcher, health_monitor and a dummy node as
separate processes; the node is SIGSTOPped or SIGKILLed and only the monitor's
``launcher/restart_node`` call brings it back). The 1-hour false-alarm run and the
blocked-rudder course are in bench/eval_bench.py (avalon_tools.core.evaluation).
``health.limit_cycle_delay_s`` runs the whole stack in the batch simulator
(avalon_tools.core.batch) with the old heading PID switched to kp 8 mid-run.
``health.false_alarms_encounters`` counts the flags the whole batch stack raises while it
manoeuvres around traffic: 200 seeded encounters (:func:`encounter_scenarios`), no fault.

Run: `.venv/bin/python -m bench.health_bench` from the repo root (`... restart` for the ROS
trials only, printed one by one), or `scripts/avalon bench`. The ROS part needs
`source scripts/env.sh`.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from bench import ROOT
from bench.registry import benchmark

TICK_S = 0.1
N_ONSETS = 10


def _streams(seed: int):
    from avalon_health.core import synthetic as syn

    track = syn.make_track(45.0, dt=0.05, speed_mps=2.5, seed=seed)
    return {
        "gps": syn.gps_stream(track, sigma_m=1.5, seed=seed + 1),
        "gps_vel": syn.gps_vel_stream(track, seed=seed + 2),
        "imu": syn.imu_stream(track, seed=seed + 3),
        "wind": syn.wind_stream(track, seed=seed + 4),
    }


def _delay(sensor: str, kind: str, onset: float, seed: int) -> float:
    """Seconds from ``onset`` until a report shows ``kind`` on ``sensor``."""
    from avalon_common.core.geodesy import WGS84
    from avalon_health.core import synthetic as syn
    from avalon_health.core.common import FaultKind
    from avalon_health.core.monitor import HealthMonitor

    s = _streams(seed)
    offsets = {"gps": (math.degrees(80.0 / WGS84.mean_radius_m), 0.0), "imu": (0.8, 0.0), "wind": (1.5, 0.0)}
    if kind == "jump":
        # one wild sample: the first one at or after the onset
        t_first = next(t for t, _ in s[sensor] if t >= onset)
        s[sensor] = syn.inject(s[sensor], "jump", onset, t_first + 1e-6, offsets[sensor])
    else:
        s[sensor] = syn.inject(s[sensor], kind, onset)
        if sensor == "gps" and kind == "freeze":  # the receiver freezes as a whole
            s["gps_vel"] = syn.inject(s["gps_vel"], "freeze", onset)
    mon = HealthMonitor()
    for r in syn.drive(mon, syn.merge(**s), TICK_S):
        if r.t >= onset and FaultKind(kind) in r.sensors[sensor].faults:
            return r.t - onset
    return math.inf


def worst_delay_s(kind: str, sensors: tuple[str, ...] = ("gps", "imu", "wind")) -> float:
    """Worst detection delay (s) of ``kind`` over sensors and N_ONSETS random onsets."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for sensor in sensors:
        for i in range(N_ONSETS):
            onset = 30.0 + float(rng.uniform(0.0, 1.0))
            worst = max(worst, _delay(sensor, kind, onset, seed=100 + i))
    return worst


@benchmark("health.delay_zero_s", unit="s", goal="<= 1.0 (one GPS sample at 1 Hz)")
def delay_zero_s() -> float:
    """Zero output: worst delay over GPS/IMU/wind and 10 onsets (synthetic streams)."""
    return worst_delay_s("zero")


@benchmark("health.delay_jump_s", unit="s", goal="<= 1.0 (one GPS sample at 1 Hz)")
def delay_jump_s() -> float:
    """Jump (one wild sample): worst delay over GPS/IMU/wind and 10 onsets."""
    return worst_delay_s("jump")


@benchmark("health.delay_freeze_s", unit="s", goal="<= 3")
def delay_freeze_s() -> float:
    """Freeze while sailing: GPS (fix and velocity frozen) and IMU (bitwise repeats);
    worst over 10 onsets. The wind freeze is left out: with the default (real-log) tuning
    a straight-line wind freeze needs a turn or ~50 s to show (see WindCheckConfig)."""
    return worst_delay_s("freeze", ("gps", "imu"))


@benchmark("health.delay_dead_node_synthetic_s", unit="s", goal="<= 1.5")
def delay_dead_node_synthetic_s() -> float:
    """Dead node on the core only: synthetic 2 Hz heartbeats stop at a random phase; worst
    delay over 20 onsets until the 10 Hz-ticked countdown counter reports it (no process,
    no DDS). The end-to-end value through ROS is ``health.delay_dead_node_s``."""
    from avalon_health.core.heartbeats import HeartbeatMonitor

    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        death = 10.0 + float(rng.uniform(0.0, 0.5))
        mon = HeartbeatMonitor(proc_state=lambda pid: None)
        for k in range(200):
            t = k * TICK_S
            if k % 5 == 0 and t < death:
                mon.heartbeat("sailor", k // 5, t)
            _, events = mon.tick(t)
            if any(e.to_state == "dead" for e in events):
                worst = max(worst, t - death)
                break
    return worst


# ---------------------------------------------------------------------------------------
# End to end through ROS: launcher + health_monitor + a dummy node, real processes and DDS
# ---------------------------------------------------------------------------------------

E2E_TRIALS = {"hung": 4, "dead": 3}  # SIGSTOP (only the monitor can see it), SIGKILL (respawn off)
_E2E_CACHE: dict[str, list[dict[str, float]]] = {}


def _start_time(pid: int) -> float:
    """Start of process ``pid`` on the time.monotonic() clock (both count from boot on
    Linux; /proc resolution 10 ms), s; NaN if unknown."""
    import os

    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        ticks = int(stat[stat.rindex(")") + 2 :].split()[19])
    except (OSError, ValueError, IndexError):
        return math.nan
    return ticks / os.sysconf("SC_CLK_TCK")


def _victim_status(msg, name: str):  # type: ignore[no-untyped-def]
    return next((n for n in msg.nodes if n.name == name), None)


def restart_trials(
    trials: dict[str, int] | None = None, seed: int = 5, timeout_s: float = 30.0
) -> list[dict[str, float]]:
    """Kill or stop a supervised node and time the monitor's detection and the restart.

    A launcher profile (private ROS_DOMAIN_ID, LOCALHOST discovery) runs the health_monitor
    (10 Hz, 1 s heartbeat timeout, no sensor streams, ``restart_stable_s`` 2 s so that the
    trials do not count as a crash loop) and ``victim``, a dummy node heartbeating at 2 Hz
    with respawn off. Per trial, at a random phase after one of its heartbeats the victim
    gets SIGSTOP ("hung": alive but silent, the launcher cannot see it) or SIGKILL ("dead":
    the launcher sees it exit but does not respawn it). Only the monitor's
    ``launcher/restart_node`` call brings it back. Times are wall clock at this observer:

    * ``detect_s``: signal -> first ``health/status`` showing the victim not alive;
    * ``spawn_s``: that status -> start of the new process (/proc; the monitor's service
      call and the launcher's kill and spawn);
    * ``restart_s``: that status -> first heartbeat of the new pid;
    * ``alive_s``: that status -> first ``health/status`` showing the victim alive again.

    Returns one dict per trial (``kind`` 0 = hung, 1 = dead). Every wait has a timeout
    (a missed step gives NaN); the launcher and any process stopped here are killed at
    the end. Needs the built workspace (``source scripts/env.sh``).
    """
    import os
    import random
    import signal
    import subprocess
    import tempfile

    import rclpy
    import yaml
    from rclpy.executors import SingleThreadedExecutor

    from avalon_common.ros.qos import COMMAND
    from avalon_msgs.msg import HealthStatus, Heartbeat

    trials = dict(E2E_TRIALS if trials is None else trials)
    rng = random.Random(seed)
    domain = 200 + os.getpid() % 30  # private: never a running stack or a test session
    results: list[dict[str, float]] = []
    stopped: list[int] = []
    with tempfile.TemporaryDirectory() as tmp:
        profile = Path(tmp) / "restart_bench.yaml"
        profile.write_text(
            yaml.safe_dump(
                {
                    "domain_id": domain,
                    "env": {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
                    "nodes": [
                        {
                            "name": "health_monitor",
                            "package": "avalon_health",
                            "executable": "health_monitor",
                            "parameters": {
                                "rate_hz": 10.0,
                                "heartbeat_timeout_s": 1.0,
                                "sensors": [""],
                                "use_model": False,
                                "expected_nodes": ["victim"],
                                "restart_grace_s": 8.0,
                                "restart_stable_s": 2.0,
                            },
                        },
                        {
                            "name": "victim",
                            "package": "avalon_common",
                            "executable": "dummy_node",
                            "respawn": False,
                        },
                    ],
                }
            )
        )
        env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        launcher = subprocess.Popen(
            [str(ROOT / "scripts" / "avalon"), "launch", str(profile), "--run-dir", str(Path(tmp) / "run")],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        ctx = rclpy.Context()
        rclpy.init(args=[], context=ctx, domain_id=domain)
        node = rclpy.create_node("restart_bench", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        beats: list[tuple[float, int]] = []  # (arrival, pid) of the victim
        statuses: list[tuple[float, bool]] = []  # (arrival, victim alive)

        def on_beat(msg: Heartbeat) -> None:
            if msg.node_name.rstrip("/").split("/")[-1] == "victim":
                beats.append((time.monotonic(), int(msg.pid)))

        def on_status(msg: HealthStatus) -> None:
            v = _victim_status(msg, "victim")
            if v is not None:
                statuses.append((time.monotonic(), bool(v.alive)))

        node.create_subscription(Heartbeat, "heartbeat", on_beat, COMMAND)
        node.create_subscription(HealthStatus, "health/status", on_status, COMMAND)

        def spin_until(cond, limit_s: float) -> bool:  # type: ignore[no-untyped-def]
            end = time.monotonic() + limit_s
            while not cond():
                if time.monotonic() > end:
                    return False
                ex.spin_once(timeout_sec=0.02)
            return True

        def first_after(seq, t0: float, pred):  # type: ignore[no-untyped-def]
            return next((x for x in seq if x[0] > t0 and pred(x)), None)

        try:
            if not spin_until(lambda: beats and statuses and statuses[-1][1], 3 * timeout_s):
                raise RuntimeError("health monitor never reported the victim alive")
            plan = [k for k, n in trials.items() for _ in range(n)]
            rng.shuffle(plan)
            for kind in plan:
                # alive and out of the crash-loop window (restart_stable_s) since the last trial
                t_ok = time.monotonic()
                spin_until(lambda: time.monotonic() > t_ok + 3.0, 3.5)
                n0 = len(beats)
                if not spin_until(lambda: len(beats) > n0, timeout_s):
                    break
                pid = beats[-1][1]
                delay = rng.uniform(0.0, 0.5)  # random phase within the 2 Hz period
                t_phase = time.monotonic()
                spin_until(lambda: time.monotonic() > t_phase + delay, delay + 0.1)
                t_sig = time.monotonic()
                os.kill(pid, signal.SIGSTOP if kind == "hung" else signal.SIGKILL)
                if kind == "hung":
                    stopped.append(pid)
                spin_until(lambda: first_after(statuses, t_sig, lambda s: not s[1]), timeout_s)
                det = first_after(statuses, t_sig, lambda s: not s[1])
                t_det = det[0] if det else math.nan
                spin_until(lambda: first_after(beats, t_sig, lambda b: b[1] != pid), timeout_s)
                back = first_after(beats, t_sig, lambda b: b[1] != pid)
                t_back = back[0] if back else math.nan
                spin_until(lambda: first_after(statuses, t_back, lambda s: s[1]), timeout_s)
                alive = first_after(statuses, t_back, lambda s: s[1]) if back else None
                results.append(
                    {
                        "kind": 0.0 if kind == "hung" else 1.0,
                        "detect_s": t_det - t_sig,
                        "spawn_s": (_start_time(back[1]) - t_det) if back else math.nan,
                        "restart_s": t_back - t_det,
                        "alive_s": (alive[0] - t_det) if alive else math.nan,
                    }
                )
                if not (back and alive):
                    break
        finally:
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            for pid in stopped:  # a stopped victim the launcher never replaced
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            try:
                os.killpg(launcher.pid, signal.SIGINT)
                launcher.wait(20)
            except ProcessLookupError:
                pass
            except subprocess.TimeoutExpired:
                os.killpg(launcher.pid, signal.SIGKILL)
                launcher.wait(5)
    return results


def _e2e() -> list[dict[str, float]]:
    if "trials" not in _E2E_CACHE:
        _E2E_CACHE["trials"] = restart_trials()
    return _E2E_CACHE["trials"]


def _median(key: str) -> float:
    vals = [r[key] for r in _e2e() if math.isfinite(r[key])]
    if len(vals) < sum(E2E_TRIALS.values()):
        return math.nan  # a trial timed out: no number rather than a flattering one
    return statistics.median(vals)


@benchmark("health.delay_dead_node_s", unit="s", goal="<= 1.5")
def delay_dead_node_s() -> float:
    """End to end (see :func:`restart_trials`): SIGSTOP or SIGKILL of a supervised 2 Hz
    node -> health/status reports it not alive; median over 7 trials at random phases."""
    return _median("detect_s")


@benchmark("health.restart_s", unit="s", goal="<= 5")
def restart_s() -> float:
    """End to end (see :func:`restart_trials`): detection on health/status -> first
    heartbeat of the node's new process, restarted through launcher/restart_node; median
    over 7 trials (4 hung via SIGSTOP, 3 dead via SIGKILL with respawn off)."""
    return _median("restart_s")


@benchmark("health.monitor_tick_us", unit="us", goal="<= 1000")
def monitor_tick_us() -> float:
    """Core cost per monitor tick incl. the messages of one 0.1 s tick period (GPS 1 Hz,
    IMU 10 Hz, wind 4 Hz, velocity 1 Hz), no predictor; median of 5 x 600 ticks."""
    from avalon_health.core import synthetic as syn
    from avalon_health.core.monitor import HealthMonitor

    events = syn.merge(**_streams(1))
    events = [e for e in events if e[0] <= 60.0]
    times = []
    for _ in range(5):
        mon = HealthMonitor()
        t0 = time.perf_counter()
        reports = syn.drive(mon, events, TICK_S)
        times.append((time.perf_counter() - t0) / len(reports) * 1e6)
    return statistics.median(times)


@benchmark("health.stability_update_us", unit="us", goal="(per IMU sample; 10 Hz)")
def stability_update_us() -> float:
    """Cost of one stability-residual update with the shared model (quasi-static sway
    root + 10 chained eq. 26 predictions) on a boat weaving on a beam reach; median of
    5 x 600 updates."""
    from avalon_common.core import model as m
    from avalon_health.core.stability import StabilityMonitor, YawInputs, model_yaw_predictor

    params = m.BoatParams()
    tws, twd, sail = 7.0, math.pi / 2, -0.9
    env = m.Environment(tws, twd)
    state = m.BoatState(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    samples = []
    for k in range(600):
        t = 0.1 * k
        cmd = 0.1 * math.sin(2 * math.pi * t / 20.0)
        samples.append(
            (
                t,
                YawInputs(
                    heading=state.heading,
                    u=state.u,
                    v=state.v,
                    yaw_rate=state.yaw_rate,
                    true_wind_speed=tws,
                    true_wind_dir=twd,
                    rudder_left=cmd,
                    rudder_right=cmd,
                    sail=sail,
                    heel=state.heel,
                ),
            )
        )
        state = m.step(params, state, env, m.Actuators(cmd, cmd, sail), t, 0.1)
    times = []
    for _ in range(5):
        mon = StabilityMonitor(model_yaw_predictor(params))
        t0 = time.perf_counter()
        for t, x in samples:
            mon.update(t, x, x.yaw_rate)
        times.append((time.perf_counter() - t0) / len(samples) * 1e6)
    return statistics.median(times)


def limit_cycle_run(
    seed: int = 7, t_switch_s: float = 120.0, duration_s: float = 240.0, kp: float = 8.0, kd: float = 0.0
) -> dict[str, float]:
    """Default mission (0.6 m waves, gusts, current; no traffic or faults; laps) with the
    old heading PID (``rudder_mode: heading_pid``) at its default gains, switched to
    ``kp``/``kd`` at ``t_switch_s`` (the limit cycle at kp 8, kd 0). Returns the
    detection delay after the switch (s, NaN: missed), whether the flag was up before
    the switch, the fraction of ticks flagged after the first detection, and whether
    ``report.unstable`` (what the batch stack counts) followed the flag."""
    from avalon_control.core.sailor import SailorConfig, with_param
    from avalon_sim.core.scenario import load_scenario
    from avalon_sim.core.simulation import run_closed_loop
    from avalon_tools.core.batch import StackController, StackOptions
    from avalon_tools.core.evaluation import load_scenario_dict

    data = load_scenario_dict("default")
    data["traffic"] = {"ships": []}
    data["faults"] = []
    data["route"] = {**data["route"], "loop": True}
    data["sim"] = {**data["sim"], "seed": seed, "duration_s": duration_s}
    sc = load_scenario(data)
    stack = StackController(sc, StackOptions(sailor=with_param(SailorConfig(), "rudder_mode", "heading_pid")))
    ticks: list[tuple[float, bool, bool]] = []

    def controller(t, records):  # type: ignore[no-untyped-def]
        if t >= t_switch_s and stack.sailor.get_param("old_pid.kp") != kp:
            stack.sailor.set_param("old_pid.kp", kp)
            stack.sailor.set_param("old_pid.kd", kd)
        cmd = stack(t, records)
        rep = stack.last_health
        ticks.append((t, rep.limit_cycle.active, rep.unstable))
        return cmd

    run_closed_loop(sc, controller)
    after = [tk for tk in ticks if tk[0] >= t_switch_s and tk[1]]
    first = after[0][0] if after else math.nan
    later = [tk for tk in ticks if tk[0] >= first]
    return {
        "delay_s": first - t_switch_s,
        "flag_before": float(any(tk[1] for tk in ticks if tk[0] < t_switch_s)),
        "flagged_after": sum(tk[1] for tk in later) / len(later) if later else 0.0,
        "counted": float(all(tk[1] <= tk[2] for tk in ticks)),
    }


@benchmark(
    "health.limit_cycle_delay_s",
    unit="s",
    goal="<= 60 (3 periods of the ~15-20 s kp 8 cycle within the rudder travel budget)",
)
def limit_cycle_delay_s() -> float:
    """Old heading PID switched from its default gains to kp 8 / kd 0 at 120 s in the
    default mission (batch stack, sim seconds): switch -> first report with the limit
    cycle flagged; worst over seeds 7, 1, 2 (NaN if one was missed or flagged before). The
    default sailor's rudder travel budget slows the cycle from ~3.5 s (stop to stop) to
    ~15-20 s; the detector needs six half-cycles of it."""
    worst = 0.0
    for seed in (7, 1, 2):
        r = limit_cycle_run(seed)
        if r["flag_before"] or not math.isfinite(r["delay_s"]):
            return math.nan
        worst = max(worst, r["delay_s"])
    return worst


# ---------------------------------------------------------------------------------------
# False alarms while manoeuvring: seeded encounters of the full stack (batch stack)
# ---------------------------------------------------------------------------------------

ENCOUNTER_RUNS = 200  # every kind on every point of sail and tack (7 x 6 x 2) at least twice
ENCOUNTER_SEED = 20
ENCOUNTER_LEAD_S = 40.0  # a contact reaches its closest point this long after the start ...
ENCOUNTER_LEAD_RADII = 1.0  # ... or after closing one safety radius, whichever is later ...
ENCOUNTER_LEAD_MAX_S = 120.0  # ... but no later (a slow overtaker may start inside its radius)
ENCOUNTER_STAGGER_S = 15.0  # between the closest points of a two- or three-ship encounter
ENCOUNTER_SETTLE_S = 20.0  # run on after the last closest point until avoidance is off this long
ENCOUNTER_MAX_TAIL_S = 60.0  # ... but at most this long after it


def encounter_scenarios(n: int = ENCOUNTER_RUNS, seed: int = ENCOUNTER_SEED) -> list[dict]:
    """``n`` scenario mappings, one per encounter of avalon_nav.core.encounter (head-on,
    crossing from port and from starboard, overtaking, being overtaken, two and three
    ships; contact/boat speed 0.5-1.5, so the boat is both the slower and the faster; the
    route on every point of sail on both tacks) in the evaluation's 12 kn westerly with
    gusts and waves (height, direction and seed vary per run), no fault. Each contact is
    re-timed along its straight line (miss distance and geometry kept) to reach its
    closest point ``ENCOUNTER_LEAD_S`` after the start (later for slowly closing ones,
    :data:`ENCOUNTER_LEAD_RADII`, up to :data:`ENCOUNTER_LEAD_MAX_S`), staggered by
    :data:`ENCOUNTER_STAGGER_S`: the avoidance acts at once and the run needs no long
    approach. The route is one mark far
    ahead on the route heading. ``sim.duration_s`` is the longest run allowed; the extra
    key ``encounter`` holds the kind and the last closest-point time (s)."""
    from avalon_common.core.angles import signed_diff
    from avalon_common.core.model import load_params
    from avalon_common.core.polar import load_polar
    from avalon_nav.core.avoidance import AvoidanceParams
    from avalon_nav.core.encounter import generate_encounters, safety_radius
    from avalon_tools.core.evaluation import BASE, KNOT, base_scenario

    wind = BASE["environment"]["wind"]
    twd, tws = math.radians(wind["from_deg"]), wind["speed_kn"] * KNOT
    params = AvoidanceParams()
    rng = np.random.default_rng(seed)
    out = []
    for enc in generate_encounters(n, seed, load_polar(load_params()), twd, tws, params):
        h, v = enc.route_heading, enc.own_speed
        own = v * np.array([math.cos(h), math.sin(h)])
        ships, meets = [], []
        for j, c in enumerate(enc.contacts):
            w = own - np.array([c.vx, c.vy])  # closing velocity: contact - boat moves by -w
            ww = max(float(w @ w), 1e-9)
            start = np.array([c.x0, c.y0])
            t_cpa = float(start @ w) / ww
            closing_s = ENCOUNTER_LEAD_RADII * safety_radius(params, c.radius_m) / math.sqrt(ww)
            lead = min(ENCOUNTER_LEAD_MAX_S, max(ENCOUNTER_LEAD_S, closing_s))
            t_meet = lead + ENCOUNTER_STAGGER_S * j
            x0, y0 = start + w * (t_meet - t_cpa)
            length = 2.0 * c.radius_m
            ships.append(
                {
                    "mmsi": c.mmsi,
                    "name": f"CONTACT {j + 1}",
                    "class": "A",
                    "ship_type": 70,
                    "length_m": length,
                    "beam_m": max(2.0, length / 5.0),
                    "course_deg": math.degrees(math.atan2(c.vy, c.vx)) % 360.0,
                    "speed_mps": math.hypot(c.vx, c.vy),
                    "start": {"x_m": float(x0), "y_m": float(y0)},
                }
            )
            meets.append(t_meet)
        t_last = max(meets)
        duration = t_last + ENCOUNTER_MAX_TAIL_S
        ahead = v * duration + 500.0
        tack = 1.0 if signed_diff(twd, h) > 0.0 else -1.0  # wind over starboard: boom to port
        env = {
            **BASE["environment"],
            "waves": {
                "height_m": float(rng.uniform(0.2, 0.8)),
                "period_s": float(rng.uniform(2.5, 4.5)),
                "towards_deg": float(rng.uniform(0.0, 360.0)),
            },
        }
        data = base_scenario(
            name=f"encounter-{enc.index}-{enc.kind}",
            start={
                "x_m": 0.0,
                "y_m": 0.0,
                "heading_deg": math.degrees(h),
                "speed_mps": v,
                "sail_deg": -60.0 * tack,
            },
            environment=env,
            traffic={"ships": ships},
            route={
                "name": "through",
                "radius_m": 15.0,
                "waypoints": [{"name": "AHEAD", "x_m": ahead * math.cos(h), "y_m": ahead * math.sin(h)}],
            },
            sim={**BASE["sim"], "seed": seed * 1000 + enc.index, "duration_s": duration},
        )
        data["encounter"] = {"kind": enc.kind, "t_last_meet_s": t_last}
        out.append(data)
    return out


def encounter_run(data: dict) -> dict[str, float | str]:
    """Sail one :func:`encounter_scenarios` mapping with the full batch stack until the last
    contact is ENCOUNTER_SETTLE_S past its closest point with the avoidance off for as long
    (or ``sim.duration_s``). Returns the kind, the flags raised (every ``fault_detected``
    event: sensor faults, stability, blocked rudder), what raised them and the sim seconds
    sailed."""
    from avalon_sim.core.scenario import load_scenario
    from avalon_sim.core.simulation import run_closed_loop
    from avalon_tools.core.batch import StackController

    meta = data["encounter"]
    sc = load_scenario({k: v for k, v in data.items() if k != "encounter"})
    stack = StackController(sc)
    t_settle = meta["t_last_meet_s"] + ENCOUNTER_SETTLE_S
    state = {"t": 0.0, "avoid_off_since": 0.0}

    class _SettledError(Exception):
        pass

    def controller(t, records):  # type: ignore[no-untyped-def]
        cmd = stack(t, records)
        state["t"] = t
        d = stack.last_decision
        if d is not None and d.active:
            state["avoid_off_since"] = math.inf
        elif not math.isfinite(state["avoid_off_since"]):
            state["avoid_off_since"] = t
        if t >= t_settle and t - state["avoid_off_since"] >= ENCOUNTER_SETTLE_S:
            raise _SettledError
        return cmd

    try:
        run_closed_loop(sc, controller)
    except _SettledError:
        pass
    flags = [e for e in stack.events if e.kind == "fault_detected"]
    return {
        "kind": meta["kind"],
        "flags": float(len(flags)),
        "what": "; ".join(f"{e.t:.1f} s {e.text}" for e in flags),
        "sim_s": state["t"],
    }


def encounter_false_alarms(
    n: int = ENCOUNTER_RUNS, seed: int = ENCOUNTER_SEED, processes: int = 2
) -> list[dict[str, float | str]]:
    """:func:`encounter_run` over :func:`encounter_scenarios`, on ``processes`` worker
    processes (each run is independent and seeded, so the result does not depend on it)."""
    import multiprocessing

    scenarios = encounter_scenarios(n, seed)
    if processes <= 1:
        return [encounter_run(d) for d in scenarios]
    with multiprocessing.get_context("fork").Pool(processes) as pool:
        return pool.map(encounter_run, scenarios, chunksize=1)


@benchmark("health.false_alarms_encounters", unit="count", goal="0")
def false_alarms_encounters() -> float:
    """Every flag raised (sensor fault, stability, blocked rudder) over 200 seeded
    encounters of the full batch stack (1-3 ships, head-on, crossing from port and
    starboard, overtaking, being overtaken, boat slower and faster, every point of sail,
    gusts and waves, no fault), each sailed until the avoidance has been off for 20 s after
    the last closest point (at most 60 s after it); 2 worker processes."""
    return float(sum(r["flags"] for r in encounter_false_alarms()))


if __name__ == "__main__":
    if sys.argv[1:] == ["restart"]:  # only the end-to-end ROS trials, each printed
        for r in _e2e():
            print({k: round(v, 3) for k, v in r.items()})
        for name, fn in (("health.delay_dead_node_s", delay_dead_node_s), ("health.restart_s", restart_s)):
            print(f"{name} {fn():.3f}")
        raise SystemExit(0)
    for name, fn in (
        ("health.delay_zero_s", delay_zero_s),
        ("health.delay_jump_s", delay_jump_s),
        ("health.delay_freeze_s", delay_freeze_s),
        ("health.delay_dead_node_synthetic_s", delay_dead_node_synthetic_s),
        ("health.monitor_tick_us", monitor_tick_us),
        ("health.stability_update_us", stability_update_us),
        ("health.limit_cycle_delay_s", limit_cycle_delay_s),
        ("health.false_alarms_encounters", false_alarms_encounters),
        ("health.delay_dead_node_s", delay_dead_node_s),
        ("health.restart_s", restart_s),
    ):
        print(f"{name} {fn():.3f}")
