"""Simulator node: drives avalon_sim.core.Simulation and speaks the sensor topics.

Publishes (relative names): gps/fix (NavSatFix), gps/vel (TwistStamped, ENU), imu/data (Imu),
wind/apparent (avalon_msgs/Wind), actuators/state (ActuatorState), ais/report (AisReport),
sim/truth (SimTruth, once per control period), mission/route (latched, the scenario's route;
parameter ``publish_route``) and /clock. Subscribes control/actuators (ActuatorCommand: the
servos follow the latest one) and heartbeat (to know node pids for the node_kill fault).
Serves sim/inject_fault (avalon_msgs/srv/InjectFault).

Modes (parameter ``mode``, changeable at run time):

* ``realtime``: one control period per control period of wall time;
* ``time_factor``: ``time_factor`` sim seconds per wall second (catching up in bursts of at
  most ``max_burst_periods`` when a callback was late, never faster on average; a burst
  handles no input, so hardware-in-the-loop keeps it small and runs slower instead);
* ``lockstep`` (docs/architecture.md): at control period k the node publishes every sample with
  stamp <= t_k in time order (the imu/data sample stamped t_k last), sim/truth, then
  /clock = t_k, and advances to t_k+1 once each of ``lockstep_topics`` has answered t_k, or
  after ``lockstep_timeout_s`` wall seconds (counted, SimTruth.lockstep_timeouts). An entry
  ``topic`` answers every period (a message stamped >= t_k); ``topic@P`` belongs to a node
  running every P sim seconds and has answered when its newest stamp is > t_k - P (so a
  1 Hz node is waited for once a second, also when a restart put it off the grid).
  It starts ``lockstep_start_settle_s`` after every endpoint of the lockstep topics and the
  sensors has matched (or after ``lockstep_start_timeout_s``); the first period runs on the initial
  command, exactly as
  :func:`avalon_sim.core.run_closed_loop` does, so a lockstep run with a controller that is a
  function of the published records gives the same trajectory as the closed loop.

It refuses to start (one error line naming the other publisher, exit status 2) when its
domain already has another publisher of /clock or of one of its sensor topics: another
simulation or the boat's drivers. Before it publishes anything it watches the graph for
``FOREIGN_CHECK_S`` wall seconds (in lockstep until its first period).

This node must not use sim time itself (it makes it): its timers run on the steady clock.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import signal
import time
from collections import deque
from pathlib import Path
from typing import Any

from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.core.ais import AisReport
from avalon_common.core.lockstep import lockstep_answered, parse_lockstep_entry
from avalon_common.ros import conversions as conv
from avalon_common.ros.node import AvalonNode, spin_node
from avalon_common.ros.qos import CLOCK, COMMAND, EVENTS, LATCHED, SENSOR
from avalon_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from avalon_msgs.msg import ActuatorState, Heartbeat, Route, SimTruth, Wind
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_msgs.srv import InjectFault
from avalon_sim.core import (
    ActuatorCommand,
    ActuatorStateSample,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    Scenario,
    SimError,
    Simulation,
    WindSample,
    config_path,
    load_scenario,
)

from . import convert

MODES = ("realtime", "time_factor", "lockstep")
ACTUATORS_TOPIC = "control/actuators"


def _resolve_scenario(value: str) -> Path:
    """A path to a YAML file, or the name of a shipped scenario (config/<name>.yaml)."""
    p = Path(value).expanduser()
    if p.suffix in (".yaml", ".yml") or os.sep in value:
        return p
    return config_path(value)


#: Wall seconds the simulator watches the graph for another publisher of its topics before it
#: publishes anything. Discovery is not instant: inside this process a /clock publisher that
#: was already running appeared in the graph 0.25-1.1 s after the node was built (load 8 on
#: 2 cores), so a check at construction sees nothing.
FOREIGN_CHECK_S = 2.0

#: Parameters the simulator applies at run time (the others are read-only).
LIVE_PARAMETERS = (
    "mode",
    "time_factor",
    "max_burst_periods",
    "lockstep_timeout_s",
    "lockstep_start_timeout_s",
    "lockstep_start_settle_s",
    "exit_at_end",
    "duration_s",
)


class SimulatorNode(AvalonNode):
    """The simulator (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("simulator")
        scenario, seed, duration, publish_route = self._declare_parameters()
        sc = load_scenario(_resolve_scenario(scenario))  # ScenarioError is a ValueError
        self.sim = Simulation(sc, None if seed < 0 else seed)
        self.scenario = sc
        self.sim_config_duration_s = sc.sim.duration_s
        self.duration_s = duration if duration > 0.0 else sc.sim.duration_s
        self.cmd = ActuatorCommand(0.0, 0.0, sc.start.sail)  # as run_closed_loop
        self.lockstep_timeouts = 0
        self.periods = 0
        self.finished = False
        self._started = False
        self._start_wall = time.monotonic()
        self._ready_since: float | None = None
        self._last_advance_wall = self._start_wall
        self._rt_base: tuple[float, float] | None = None  # (wall, sim) origin for paced modes
        self._rtf_window: deque[tuple[float, float]] = deque()
        self._rtf = 0.0
        self._last_stamp: dict[str, float] = {}
        self._first_records: list[Any] = []
        self._resent_this_period = False
        self._first_resends = 0
        self._pids: dict[str, int] = {}
        self._cfg = sc.sensors
        self.exit_code = 0  # the process's exit status (spin_node returns it)
        self._alone_since = time.monotonic()
        self._alone = False  # True once the graph showed no other publisher for FOREIGN_CHECK_S
        self._last_foreign_check = -math.inf
        self._unknown_since: float | None = None
        self._route_msg: Route | None = None
        self._create_interfaces(sc, publish_route)
        self.get_logger().info(
            f"simulator: scenario {sc.name!r} ({sc.source}), seed {self.sim.seed}, mode {self.mode}, "
            f"physics {1.0 / sc.sim.physics_dt_s:g} Hz, control {1.0 / self.sim.control_period:g} Hz, "
            f"{self.duration_s:g} s"
        )

    def _declare_parameters(self) -> tuple[str, int, float, bool]:
        """Declare the parameters; keep the run-time ones on ``self`` and return (scenario,
        seed, duration_s, publish_route)."""
        scenario = self.declare(
            "scenario",
            "default",
            "scenario YAML path or shipped name (config/<name>.yaml)",
            read_only="the scenario is loaded at start-up; another scenario is another run",
        )
        seed = self.declare(
            "seed",
            -1,
            "random seed; -1 = the scenario's",
            (-1, 2**31 - 1),
            read_only="the run's random streams are seeded at start-up",
        )
        self.mode = self.declare("mode", "realtime", "realtime | time_factor | lockstep")
        self.time_factor = self.declare(
            "time_factor", 1.0, "sim s per wall s in time_factor mode", (0.01, 100000.0)
        )
        entries = list(
            self.declare(
                "lockstep_topics",
                [ACTUATORS_TOPIC],
                "topics that must answer each period in lockstep; 'topic@P' for a node running every P s",
                read_only="the lockstep subscriptions are made at start-up",
            )
        )
        # topic -> answer period in sim s (None = every control period)
        try:
            self.lockstep_periods: dict[str, float | None] = dict(parse_lockstep_entry(e) for e in entries)
        except ValueError as exc:
            raise ValueError(f"parameter lockstep_topics: {exc}") from None
        self.lockstep_topics: list[str] = list(self.lockstep_periods)
        self.lockstep_timeout_s = self.declare(
            "lockstep_timeout_s", 1.0, "wall s to wait for the lockstep topics", (0.001, 3600.0)
        )
        self.start_timeout_s = self.declare(
            "lockstep_start_timeout_s",
            10.0,
            "wall s to wait for lockstep participants at start",
            (0.0, 3600.0),
        )
        # this side sees an endpoint matched before the other side does; a best-effort sample
        # sent in between (the first actuator state, say) is lost on one run and not another
        self.start_settle_s = self.declare(
            "lockstep_start_settle_s",
            0.5,
            "wall s to keep publishing /clock 0 after every "
            "participant has matched, before the first period "
            "(the remote ends finish matching)",
            (0.0, 60.0),
        )
        duration = self.declare("duration_s", 0.0, "sim s to run; 0 = the scenario's duration", (0.0, 1e8))
        self.exit_at_end = self.declare("exit_at_end", False, "shut the node down when the run ends")
        self.max_burst = self.declare(
            "max_burst_periods",
            50,
            "paced modes: most periods one late callback catches up; "
            "beyond that the pace re-anchors (the run goes slower)",
            (1, 1000),
        )
        publish_route = self.declare(
            "publish_route",
            True,
            "publish the scenario route on mission/route",
            read_only="the route is latched once, at start-up",
        )
        if self.mode not in MODES:
            raise ValueError(f"parameter mode: must be one of {', '.join(MODES)}, got {self.mode!r}")
        self.on_parameters(self._on_params, LIVE_PARAMETERS)
        return scenario, seed, duration, publish_route

    def _create_interfaces(self, sc: Scenario, publish_route: bool) -> None:
        """Publishers (and the latched route), subscriptions, the fault service, the timer."""
        self.pub_fix = self.create_publisher(NavSatFix, "gps/fix", SENSOR)
        self.pub_vel = self.create_publisher(TwistStamped, "gps/vel", SENSOR)
        self.pub_imu = self.create_publisher(Imu, "imu/data", SENSOR)
        self.pub_wind = self.create_publisher(Wind, "wind/apparent", SENSOR)
        self.pub_act = self.create_publisher(ActuatorState, "actuators/state", SENSOR)
        self.pub_ais = self.create_publisher(AisReportMsg, "ais/report", EVENTS)
        self.pub_truth = self.create_publisher(SimTruth, "sim/truth", COMMAND)
        self.pub_clock = self.create_publisher(ClockMsg, "/clock", CLOCK)
        if publish_route:
            self.pub_route = self.create_publisher(Route, "mission/route", LATCHED)
            spec = sc.route.to_spec((sc.origin_lat, sc.origin_lon))
            if not spec.name:
                spec = dataclasses.replace(spec, name=sc.name)
            self._route_msg = conv.route_to_msg(spec, conv.to_stamp(0.0))  # sent once alone

        self._lockstep_subs: dict[str, Any] = {
            ACTUATORS_TOPIC: self.create_subscription(
                ActuatorCommandMsg, ACTUATORS_TOPIC, self._on_command, COMMAND
            )
        }
        self.create_subscription(Heartbeat, "heartbeat", self._on_heartbeat, COMMAND)
        self._pending_topics = [t for t in self.lockstep_topics if t != ACTUATORS_TOPIC]
        self.create_service(InjectFault, "sim/inject_fault", self._on_inject)

        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._tick_timer = self.create_timer(self._tick_period(), self._on_tick, clock=self._steady)

    # ------------------------------------------------------------------ parameters / timing

    def _tick_period(self) -> float:
        """Wall period of the pacing/watchdog timer."""
        if self.mode == "lockstep":
            return 0.005
        factor = 1.0 if self.mode == "realtime" else self.time_factor
        return max(0.002, min(0.05, self.sim.control_period / factor))

    def _on_params(self, changed: dict[str, Any]) -> None:
        if "mode" in changed and changed["mode"] not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}")
        self.mode = changed.get("mode", self.mode)
        self.time_factor = changed.get("time_factor", self.time_factor)
        self.max_burst = changed.get("max_burst_periods", self.max_burst)
        self.lockstep_timeout_s = changed.get("lockstep_timeout_s", self.lockstep_timeout_s)
        self.start_timeout_s = changed.get("lockstep_start_timeout_s", self.start_timeout_s)
        self.start_settle_s = changed.get("lockstep_start_settle_s", self.start_settle_s)
        self.exit_at_end = changed.get("exit_at_end", self.exit_at_end)
        if "duration_s" in changed:
            duration = float(changed["duration_s"])
            self.duration_s = duration if duration > 0.0 else self.sim_config_duration_s
        if set(changed) <= {
            "lockstep_start_timeout_s",
            "lockstep_start_settle_s",
            "exit_at_end",
            "duration_s",
        }:
            return
        self._rt_base = None  # re-anchor the pacing at the new rate
        self._last_advance_wall = time.monotonic()
        self._tick_timer.cancel()
        self._tick_timer = self.create_timer(self._tick_period(), self._on_tick, clock=self._steady)

    # ------------------------------------------------------------------ callbacks

    def _on_command(self, msg: ActuatorCommandMsg) -> None:
        self.cmd = convert.command(msg)
        self._on_lockstep_input(ACTUATORS_TOPIC, msg)

    def _on_lockstep_input(self, topic: str, msg: Any) -> None:
        t = convert.stamp_s(msg.header.stamp)
        if t > self._last_stamp.get(topic, -math.inf):
            self._last_stamp[topic] = t
        if self.mode == "lockstep" and self._started and not self.finished and self._answered():
            self._advance()

    def _answered_topic(self, topic: str) -> bool:
        return lockstep_answered(self._last_stamp.get(topic), self.sim.t, self.lockstep_periods[topic])

    def _answered(self) -> bool:
        return all(self._answered_topic(tp) for tp in self.lockstep_topics)

    def _on_heartbeat(self, msg: Heartbeat) -> None:
        self._pids[msg.node_name] = msg.pid

    def _subscribe_pending_topics(self) -> None:
        """Lockstep topics other than control/actuators: subscribe once their type is known."""
        if not self._pending_topics:
            return
        types = dict(self.get_topic_names_and_types())
        ns = self.get_namespace().rstrip("/")
        for topic in list(self._pending_topics):
            full = topic if topic.startswith("/") else f"{ns}/{topic}"
            if full not in types or not types[full]:
                continue
            pkg, _, name = types[full][0].split("/")
            msg_type = getattr(importlib.import_module(f"{pkg}.msg"), name)
            self._lockstep_subs[topic] = self.create_subscription(
                msg_type, topic, lambda m, tp=topic: self._on_lockstep_input(tp, m), COMMAND
            )
            self._pending_topics.remove(topic)

    def _on_tick(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if not (self._alone and self._started) and self._refused(now):
            return
        if not self._alone:
            if now - self._alone_since < FOREIGN_CHECK_S:
                return  # nothing published until the domain looked free for a while
            self._alone = True
            if self._route_msg is not None:
                self.pub_route.publish(self._route_msg)
            self._publish_clock(self.sim.t)
        if self.mode == "lockstep":
            self._subscribe_pending_topics()
            if not self._started:
                if self._ready_since is None and self._participants_ready():
                    self._ready_since = now
                settled = self._ready_since is not None and now - self._ready_since >= self.start_settle_s
                if settled or now - self._start_wall >= self.start_timeout_s:
                    self._started = True
                    self.get_logger().info("lockstep: starting")
                    self._advance()  # the first period runs on the initial command
                else:
                    self._publish_clock(self.sim.t)
                return
            waited = now - self._last_advance_wall
            if waited >= 0.25 * self.lockstep_timeout_s and not self._resent_this_period:
                self._resent_this_period = True
                self._resend_period()
                return
            if waited >= self.lockstep_timeout_s and self._resend_first_period(now):
                return
            if waited >= self.lockstep_timeout_s:
                self.lockstep_timeouts += 1
                missing = [tp for tp in self.lockstep_topics if not self._answered_topic(tp)]
                self.get_logger().warn(
                    f"lockstep timeout #{self.lockstep_timeouts} at t={self.sim.t:.2f} s "
                    f"waiting for {', '.join(missing)}"
                )
                self._advance()
            return
        # paced modes: advance the periods due by now, at most a burst per callback
        self._started = True
        factor = 1.0 if self.mode == "realtime" else self.time_factor
        if self._rt_base is None:
            self._rt_base = (now, self.sim.t)
        due = self._rt_base[1] + (now - self._rt_base[0]) * factor
        burst = 0
        while (
            self.sim.t + 0.5 * self.sim.control_period <= due and not self.finished and burst < self.max_burst
        ):
            self._advance()
            burst += 1
        if burst == self.max_burst:  # cannot keep up: re-anchor instead of bursting forever
            self._rt_base = (now, self.sim.t)

    def _resend_period(self) -> None:
        """Publish /clock t_k again, and in the first period its samples too.

        A subscriber still finishing discovery drops what it is sent although this side has
        matched it, and a node that missed /clock t_k never ticks t_k. The same time again is
        harmless to everyone else; the nodes drop samples not newer than their last.
        """
        if self.periods == 1:
            for r in self._first_records:
                if not isinstance(r, FaultEvent):
                    self._publish_record(r)
        self._publish_clock(self.sim.t)

    def _resend_first_period(self, now: float) -> bool:
        """At the timeout of the first period, re-send it instead of advancing (up to 3 times):
        advancing would make the first command, and so the run, depend on start-up timing."""
        if self.periods != 1 or self._first_resends >= 3 or not self._first_records:
            return False
        self._first_resends += 1
        self.get_logger().info(
            f"lockstep: first period not answered; sending it again (try {self._first_resends} of 3)"
        )
        self._resend_period()
        self._last_advance_wall = now
        return True

    def _refused(self, now: float) -> bool:
        """Look (every 0.1 s) for another publisher of /clock or our sensor topics; on one,
        refuse to start and return True. A publisher whose node is not known yet (its
        endpoint is discovered before its node's name) holds the start until it is, for at
        most FOREIGN_CHECK_S, and then counts as it is."""
        if now - self._last_foreign_check < 0.1:
            return self._unknown_since is not None
        self._last_foreign_check = now
        other, known = self._foreign_publisher()
        if not other:
            self._unknown_since = None
            return False
        if not known:
            if self._unknown_since is None:
                self._unknown_since = now
            if now - self._unknown_since < FOREIGN_CHECK_S:
                return True
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        self.get_logger().error(
            f"refusing to start: {other} in ROS domain {domain}; give this simulation a domain "
            "of its own (ROS_DOMAIN_ID, or avalon sim --domain)"
        )
        self.finished = True
        self.exit_code = 2
        self.context.try_shutdown()
        return True

    def _foreign_publisher(self) -> tuple[str, bool]:
        """('/node already publishes /topic', node known) for a publisher of /clock or a
        simulated sensor that is not this node's (('', True) if none): another simulator or
        the boat's drivers. Counted by endpoint, so a second process with this node's name
        is seen too; a known name is preferred."""
        me = (self.get_name(), self.get_namespace())
        pubs = (
            self.pub_clock,
            self.pub_imu,
            self.pub_fix,
            self.pub_vel,
            self.pub_wind,
            self.pub_act,
            self.pub_ais,
        )
        found: list[tuple[str, bool]] = []
        for pub in pubs:
            infos = self.get_publishers_info_by_topic(pub.topic_name)
            if len(infos) < 2:
                continue
            # drop one endpoint of ours; any left over is someone else's
            mine = next((i for i in infos if (i.node_name, i.node_namespace) == me), None)
            for i in infos:
                if i is not mine:
                    known = not i.node_name.startswith("_NODE_NAME_UNKNOWN")
                    who = f"{i.node_namespace.rstrip('/')}/{i.node_name}" if known else "a node not known yet"
                    found.append((f"{who} already publishes {pub.topic_name}", known))
        found.sort(key=lambda f: not f[1])
        return found[0] if found else ("", True)

    def _participants_ready(self) -> bool:
        """Every lockstep publisher and every sensor subscriber known to the graph is matched.

        The graph (count_publishers/count_subscribers) learns of an endpoint before the two
        ends have matched; starting then lost the first sample and cost a lockstep timeout,
        so the first period differed from run to run.
        """
        if self._pending_topics:
            return False
        for topic, sub in self._lockstep_subs.items():
            known = self.count_publishers(topic)
            if known == 0 or sub.get_publisher_count() < known:
                return False
        imu_subs = self.count_subscribers(self.pub_imu.topic_name)
        if imu_subs == 0:
            return False
        sensor_pubs = (self.pub_imu, self.pub_fix, self.pub_vel, self.pub_wind, self.pub_act, self.pub_clock)
        return all(p.get_subscription_count() >= self.count_subscribers(p.topic_name) for p in sensor_pubs)

    # ------------------------------------------------------------------ the step

    def _advance(self) -> None:
        """One control period: step the core, publish its records, truth and /clock."""
        records = self.sim.step_control_period(self.cmd)
        self.periods += 1
        self._resent_this_period = False
        if self.periods == 1:
            self._first_records = list(records)
        for r in records:
            self._publish_record(r)
        now = time.monotonic()
        self._last_advance_wall = now
        t = self.sim.t
        self._rtf_window.append((now, t))
        while len(self._rtf_window) > 2 and now - self._rtf_window[0][0] > 1.0:
            self._rtf_window.popleft()
        w0, s0 = self._rtf_window[0]
        if now > w0:
            self._rtf = (t - s0) / (now - w0)
        self.pub_truth.publish(
            convert.sim_truth(self.sim.truth, self.sim.ticks, self.lockstep_timeouts, self._rtf)
        )
        self._publish_clock(t)
        if t >= self.duration_s - 1e-9:
            self._finish()

    def _publish_record(self, r: Any) -> None:
        if isinstance(r, ImuSample):
            self.pub_imu.publish(convert.imu(r, self._cfg))
        elif isinstance(r, GpsFix):
            self.pub_fix.publish(convert.gps_fix(r, self._cfg))
        elif isinstance(r, GpsVel):
            self.pub_vel.publish(convert.gps_vel(r))
        elif isinstance(r, WindSample):
            self.pub_wind.publish(convert.wind(r))
        elif isinstance(r, ActuatorStateSample):
            self.pub_act.publish(convert.actuator_state(r))
        elif isinstance(r, AisReport):
            self.pub_ais.publish(convert.ais_report(r))
        elif isinstance(r, FaultEvent):
            self._on_fault_event(r)

    def _publish_clock(self, t: float) -> None:
        msg = ClockMsg()
        msg.clock = conv.to_stamp(t)
        self.pub_clock.publish(msg)

    def _finish(self) -> None:
        self.finished = True
        self.get_logger().info(
            f"run complete at t={self.sim.t:.2f} s: {self.periods} periods, "
            f"{self.lockstep_timeouts} lockstep timeouts"
        )
        if self.exit_at_end:
            # the acks below can take seconds (Fast DDS solicits them with its periodic
            # heartbeat), so say first that the silence is the end of the run, not a crash
            self.heartbeat.finish()
            # let reliable subscribers receive the last truth and /clock before going away
            for pub in (self.pub_truth, self.pub_clock):
                pub.wait_for_all_acked(Duration(seconds=2.0))
            self.context.try_shutdown()

    # ------------------------------------------------------------------ faults

    def _on_fault_event(self, ev: FaultEvent) -> None:
        params = ", ".join(f"{k}={v}" for k, v in ev.params)
        self.get_logger().warn(
            f"fault #{ev.fault_id} {ev.kind} on {ev.target} {ev.phase} at "
            f"t={ev.stamp:.2f} s{(' (' + params + ')') if params else ''}"
        )
        if ev.kind == "node_kill" and ev.phase == "start":
            self._kill(ev.target)

    def _kill(self, target: str) -> None:
        """SIGKILL the process of node ``target`` (a name or fully qualified name), found from
        its heartbeat's pid. The launcher is expected to notice and restart it."""
        me = self.get_fully_qualified_name()
        matches = {
            name: pid
            for name, pid in self._pids.items()
            if name == target or name.rsplit("/", 1)[-1] == target.rsplit("/", 1)[-1]
        }
        if not matches:
            self.get_logger().error(f"node_kill: no heartbeat seen from a node named {target!r}")
            return
        for name, pid in matches.items():
            if name == me or pid == os.getpid():
                self.get_logger().error("node_kill: refusing to kill the simulator itself")
                continue
            try:
                os.kill(pid, signal.SIGKILL)
                self.get_logger().warn(f"node_kill: killed {name} (pid {pid})")
            except ProcessLookupError:
                self.get_logger().warn(f"node_kill: {name} (pid {pid}) is already gone")
            except PermissionError:
                self.get_logger().error(f"node_kill: not allowed to kill {name} (pid {pid})")
            self._pids.pop(name, None)

    def _on_inject(self, req: InjectFault.Request, resp: InjectFault.Response) -> InjectFault.Response:
        try:
            if req.kind == InjectFault.Request.KIND_CLEAR:
                ids = self.sim.clear_faults(req.target)
                resp.success, resp.fault_id = True, 0
                resp.message = f"cleared {len(ids)} fault(s) on {req.target or 'every target'}"
                return resp
            kind = convert.KIND_NAMES.get(req.kind)
            if kind is None:
                raise SimError(f"unknown fault kind {req.kind}")
            if math.isfinite(req.duration) and req.duration < 0.0:
                raise SimError(f"duration must be > 0 s (0 or NaN = until cleared), got {req.duration:g}")
            duration = math.inf if (not math.isfinite(req.duration) or req.duration == 0.0) else req.duration
            params: dict[str, float] = {}
            if kind == "rudder_blocked" and math.isfinite(req.value):
                params["angle"] = req.value
            if kind == "random_walk" and math.isfinite(req.value) and req.value > 0.0:
                params["step"] = req.value
            start = None if math.isnan(req.start) else req.start
            fid = self.sim.inject_fault(kind, req.target, start, duration, params)
        except SimError as exc:
            resp.success, resp.message, resp.fault_id = False, str(exc), 0
            return resp
        resp.success, resp.fault_id = True, fid
        when = "now" if start is None else f"at t={start:g} s"
        resp.message = (
            f"fault #{fid}: {kind} on {req.target} {when}, "
            f"{'until cleared' if math.isinf(duration) else f'for {duration:g} s'}"
        )
        self.get_logger().info(resp.message)
        return resp


def main(args: list[str] | None = None) -> None:
    raise SystemExit(spin_node(SimulatorNode, args))


if __name__ == "__main__":
    main()
