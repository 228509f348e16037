"""The whole stack without ROS: skipper, navigator, avoidance, sailor and health monitor
cores wired like their nodes, as the controller callback of
:func:`avalon_sim.core.simulation.run_closed_loop`. Used for Monte Carlo, tuning and the
evaluation suites; the ROS graph runs the very same cores.

It is the `sim` profile's graph played in one process: every node keeps its own input
latch (``avalon_nav.core.inputs``, ``avalon_control.core.inputs.InputLatch``) and calls the
same step function as the node; the sensor records reach each latch as the simulator's
messages would (through the same pure conversions, stamps rounded to the nanosecond);
each node ticks on its own grid (health and sailor every control period, skipper and
navigator at 5 Hz, avoidance at 1 Hz) and sees the other nodes' outputs through the same
:class:`~avalon_common.core.lockstep.InputGate` as its ``lockstep_inputs`` (a tick at t_k
takes what was published up to t_k-1). The stack itself decides nothing.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from avalon_common.core.ais import AisReport
from avalon_common.core.frames import (
    compass_to_enu_yaw,
    enu_yaw_to_compass,
    quaternion_from_rpy,
    rpy_from_quaternion,
    velocity_to_cog_sog,
)
from avalon_common.core.lockstep import GridTicker, InputGate, grid_time
from avalon_common.core.model import BoatParams
from avalon_common.core.polar import Polar, load_polar
from avalon_control.core.inputs import InputLatch
from avalon_control.core.sailor import Sailor, SailorConfig
from avalon_health.core.monitor import HealthMonitor, HealthReport, MonitorConfig
from avalon_health.core.stability import model_yaw_predictor
from avalon_nav.core.avoidance import Avoidance, AvoidanceDecision, AvoidanceParams
from avalon_nav.core.inputs import (
    AvoidanceLatch,
    AvoidInputs,
    CommandInputs,
    FrameKeeper,
    HealthInputs,
    NavigatorLatch,
    avoidance_step,
    navigator_step,
)
from avalon_nav.core.mission import GeoWaypoint, Mission
from avalon_nav.core.navigator import HeadingCommand, Navigator, NavigatorParams
from avalon_nav.core.skipper import NavWaypoint, Skipper, SkipperState, SkipperStatus
from avalon_nav.core.tracker import AisFields, ContactTracker, tracker_report
from avalon_nav.core.wind import WindEstimator
from avalon_sim.core.samples import ActuatorCommand as SimCommand
from avalon_sim.core.samples import (
    ActuatorStateSample,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    WindSample,
)
from avalon_sim.core.scenario import Scenario

NAN = math.nan


@dataclass
class StackEvent:
    """Something a person at the helm wants to see: time s, kind, text."""

    t: float
    kind: str  # mark | tack | jibe | avoidance | fault_injected | fault_detected | fault_cleared | failsafe
    text: str


@dataclass
class StackOptions:
    """Which parts run and how: ``avoidance`` and ``health`` can be switched off for
    baselines; ``navigator`` params select the polar or the ArduPilot-style baseline."""

    avoidance: bool = True
    health: bool = True
    navigator: NavigatorParams = field(default_factory=NavigatorParams.tuned)
    avoidance_params: AvoidanceParams = field(default_factory=AvoidanceParams)
    sailor: SailorConfig = field(default_factory=SailorConfig)
    health_config: MonitorConfig | None = None
    model: BoatParams | None = None  # the boat the stack believes in (None: the scenario's)
    solver_stats: bool = False  # count the sailor's rudder solver cases (builds its status each step)


# the `sim` profile's rates (Hz, the nodes' defaults where it sets none) and lockstep_inputs
SKIPPER_RATE_HZ = 5.0
NAVIGATOR_RATE_HZ = 5.0
AVOIDANCE_RATE_HZ = 1.0
SAILOR_RATE_HZ = 10.0
HEALTH_RATE_HZ = 10.0
SKIPPER_INPUTS = ("nav/heading_cmd@0.2",)
NAVIGATOR_INPUTS = ("avoidance/status@1.0", "health/status")
AVOIDANCE_INPUTS = ("nav/heading_cmd@0.2",)
SAILOR_INPUTS = ("nav/heading_cmd@0.2", "health/status")


# --- what a value looks like after its trip through a ROS message (pure, the same arithmetic
# as avalon_common.ros.conversions), so every core sees bit for bit what its node sees --------
def wire_time(t: float) -> float:
    """``from_stamp(to_stamp(t))``: seconds rounded to the nanosecond of a message stamp."""
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return int(sec) + nsec * 1e-9


def wire_imu(r: ImuSample) -> tuple[float, float, float]:
    """(heading, yaw rate, roll) of an IMU sample after sensor_msgs/Imu (ENU quaternion)."""
    q = quaternion_from_rpy(r.roll, -r.pitch, compass_to_enu_yaw(r.heading))
    roll, _pitch, yaw = rpy_from_quaternion(*q)
    return enu_yaw_to_compass(yaw), r.yaw_rate, roll


def wire_vel(r: GpsVel) -> tuple[float, float]:
    """(COG rad, SOG m/s) of a GPS velocity after geometry_msgs/TwistStamped (ENU)."""
    return velocity_to_cog_sog(r.vel_east, r.vel_north)


def health_inputs(rep: HealthReport) -> HealthInputs:
    """What navigation reads from a report's HealthStatus (as ``report_to_status`` fills it)."""
    dr = rep.dead_reckoning
    wind_faulty = rep.failsafe.wind_source == "last_good"
    tws, twd, _ = rep.last_good_true_wind
    return HealthInputs(
        rep.failsafe.mode.value,
        float(dr.lat) if dr.active else NAN,
        float(dr.lon) if dr.active else NAN,
        float(twd) if wind_faulty else NAN,
        float(tws) if wind_faulty else NAN,
    )


def sailor_health(rep: HealthReport) -> tuple[dict[str, float], bool, bool]:
    """(blocked {side: rad}, safe mode, COG heading) the sailor reads from a HealthStatus
    (one blocked rudder: the message carries one)."""
    blocked = rep.rudders.blocked
    out = {blocked[0][0]: float(blocked[0][1])} if blocked and math.isfinite(blocked[0][1]) else {}
    mode = rep.failsafe.mode.value
    return out, mode == "safe", mode == "cog_heading"


def wire_waypoint(wp: NavWaypoint) -> NavWaypoint:
    """The skipper's waypoint as ``msg_to_waypoint`` rebuilds it from nav/waypoint."""
    sx = wp.leg_start_x if math.isfinite(wp.leg_start_x) else wp.x
    sy = wp.leg_start_y if math.isfinite(wp.leg_start_y) else wp.y
    return NavWaypoint(wp.x, wp.y, wp.radius_m, wp.name, int(wp.index), sx, sy, bool(wp.hold))


class _Gate:
    """A consumer's lockstep inputs: :class:`InputGate` with the /clock barrier of the node."""

    def __init__(self, entries: Iterable[str]) -> None:
        self.gate: InputGate[Any] = InputGate(list(entries))

    def release(self, barrier: float | None) -> list[tuple[str, float, Any]]:
        return self.gate.release(barrier if barrier is not None else -math.inf)


class StackController:
    """Callable ``(t, records) -> ActuatorCommand`` running the full stack's cores."""

    def __init__(
        self, scenario: Scenario, options: StackOptions | None = None, polar: Polar | None = None
    ) -> None:
        self.scenario = scenario
        self.options = opts = options or StackOptions()
        # the model the stack plans and steers with: the scenario's boat, or the nominal boat
        # when a campaign perturbs the simulated one (model error, as on the water)
        params: BoatParams = opts.model if opts.model is not None else scenario.boat
        self.frame = scenario.frame
        self.polar = polar if polar is not None else load_polar(params)
        # skipper node
        self.skipper = Skipper(polar=self.polar)
        route = scenario.route
        if route.waypoints:
            mission = Mission(
                tuple(GeoWaypoint(w.lat, w.lon, w.radius_m, w.name) for w in route.waypoints),
                loop=route.loop,
                hold=True,
                name=route.name,
            )
            # the route reaches the node before the first fix: the first leg starts there
            self.skipper.set_route(mission.to_local(self.frame))
        self._skip_wind = (NAN, NAN)
        self._skip_tick = GridTicker(SKIPPER_RATE_HZ)
        self._skip_gate = _Gate(SKIPPER_INPUTS)
        # navigator node
        origin = (self.frame.origin_lat, self.frame.origin_lon)
        self.navigator = Navigator(self.polar, opts.navigator)
        self.wind = WindEstimator()
        self.nav = NavigatorLatch(FrameKeeper(*origin))
        self._nav_tick = GridTicker(NAVIGATOR_RATE_HZ)
        self._nav_gate = _Gate(NAVIGATOR_INPUTS)
        # avoidance node
        self.tracker = ContactTracker(self.frame)
        self.avoidance = Avoidance(self.polar, opts.avoidance_params)
        self.avoid = AvoidanceLatch(FrameKeeper(*origin))
        self._avoid_tick = GridTicker(AVOIDANCE_RATE_HZ)
        self._avoid_gate = _Gate(AVOIDANCE_INPUTS)
        # sailor node
        self.sailor = Sailor(params, opts.sailor)
        self.latch = InputLatch()
        self._sail_tick = GridTicker(SAILOR_RATE_HZ)
        self._sail_gate = _Gate(SAILOR_INPUTS)
        # health monitor node
        self.monitor = (
            HealthMonitor(
                opts.health_config or MonitorConfig(expected_nodes=()), predictor=model_yaw_predictor(params)
            )
            if opts.health
            else None
        )
        self._health_tick = GridTicker(HEALTH_RATE_HZ)
        self._health_data_t = -math.inf
        self._health_seen: dict[str, float] = {}
        self._clock: float | None = None  # the previous period's time (the lockstep barrier)
        # what the evaluation reads
        self.events: list[StackEvent] = []
        self.last_heading_cmd: HeadingCommand | None = None
        self.last_decision: AvoidanceDecision | None = None
        self.last_health: HealthReport | None = None
        self._tacks = self._jibes = 0
        self._marks = 0
        self._avoid_active = False
        self._alarms: dict[str, tuple] = {}
        self._unstable = False
        self._blocked: dict[str, float] = {}
        self._failsafe = "normal"
        self._waypoint: NavWaypoint | None = None
        self._prev_waypoint: NavWaypoint | None = None
        self._skip_xy = (NAN, NAN)
        self.fault_detect_times: dict[str, float] = {}
        self.fault_inject_times: dict[str, float] = {}
        self.avoidance_decisions = 0  # avoidance ticks with an evasive decision
        self.solver_cases: dict[str, int] = {}  # sailor steps per rudder solver case
        self.solver_iterations = 0

    # --- the sensor records, as every node's subscriptions take them ---------------------
    def _absorb(self, records: Iterable[Any]) -> None:
        for r in records:
            if isinstance(r, GpsFix):
                self._on_fix(r)
            elif isinstance(r, GpsVel):
                stamp = wire_time(r.stamp)
                cog, sog = wire_vel(r)
                self.nav.on_vel(cog, sog, stamp)
                self.avoid.own.cog, self.avoid.own.sog = cog, sog
                self.latch.on_gps_vel(r.vel_north, r.vel_east, stamp)
                self._feed("gps_vel", stamp, (sog, cog))
            elif isinstance(r, ImuSample):
                stamp = wire_time(r.stamp)
                heading, yaw_rate, roll = wire_imu(r)
                self.nav.on_imu(heading, stamp)
                self.avoid.own.heading = heading
                self.latch.on_imu(heading, yaw_rate, roll, stamp)
                self._feed("imu", stamp, (heading, yaw_rate, roll))
            elif isinstance(r, WindSample):
                stamp = wire_time(r.stamp)
                self.nav.on_wind(self.wind, stamp, r.angle, r.speed)
                self.latch.on_wind(r.angle, r.speed)
                self._feed("wind", stamp, (r.angle, r.speed))
            elif isinstance(r, ActuatorStateSample):
                self.latch.on_actuators(r.rudder_left, r.rudder_right, r.sail)
                stamp = wire_time(r.stamp)
                if self.monitor is not None and self._fresh("actuators", stamp):
                    self.monitor.feed_actuator_state(
                        stamp, r.rudder_left, r.rudder_right, r.sail, r.cmd_rudder_left, r.cmd_rudder_right
                    )
            elif isinstance(r, AisReport):
                self._on_ais(r)
            elif isinstance(r, FaultEvent):
                if r.phase == "start":
                    self.fault_inject_times.setdefault(r.target, r.stamp)
                    self.events.append(StackEvent(r.stamp, "fault_injected", f"{r.kind} on {r.target}"))
                elif r.phase == "end":
                    self.events.append(StackEvent(r.stamp, "fault_cleared", f"{r.kind} on {r.target} ended"))

    def _on_fix(self, r: GpsFix) -> None:
        stamp = wire_time(r.stamp)
        valid = r.valid and math.isfinite(r.lat) and math.isfinite(r.lon)
        std = r.horizontal_std_m if math.isfinite(r.horizontal_std_m) and r.horizontal_std_m > 0 else NAN
        if valid:
            self.nav.on_fix(r.lat, r.lon, stamp)
            self.avoid.own.lat, self.avoid.own.lon, self.avoid.own.t_fix = r.lat, r.lon, stamp
            # skipper node: every fix advances the route (its status, with the ETAs from the
            # navigator's last wind, reaches no other node: last_status builds it)
            x, y = self.frame.to_ned(r.lat, r.lon)
            self.skipper.advance(x, y)
            self._skip_xy = (x, y)
        lat, lon = (r.lat, r.lon) if valid else (NAN, NAN)
        self._feed("gps", stamp, (lat, lon, math.sqrt(std**2) if math.isfinite(std) else NAN))

    def _on_ais(self, r: AisReport) -> None:
        # the simulator node's message (avalon_sim.nodes.convert.ais_report: a position for
        # the position types, nav status clipped to 0-15, the antenna amidships) as the
        # avoidance node reads it (msg_to_ais: the same tracker_report)
        fields = AisFields(
            mmsi=r.mmsi,
            msg_type=r.msg_type,
            class_b=r.ais_class == "B",
            has_position=r.msg_type in (1, 2, 3, 18, 19),
            lat_deg=r.lat_deg,
            lon_deg=r.lon_deg,
            sog_mps=r.sog_mps,
            cog_rad=r.cog_rad,
            heading_rad=r.heading_rad,
            nav_status=r.nav_status if 0 <= r.nav_status <= 15 else 15,
            length_m=r.length_m,
            beam_m=r.beam_m,
            dim_to_bow_m=r.length_m / 2.0,
            dim_to_stern_m=r.length_m / 2.0,
            dim_to_port_m=r.beam_m / 2.0,
            dim_to_starboard_m=r.beam_m / 2.0,
            name=r.name,
        )
        self.tracker.update(tracker_report(fields, wire_time(r.stamp)))

    def _fresh(self, stream: str, t: float) -> bool:
        if t <= self._health_seen.get(stream, -math.inf):
            return False
        self._health_seen[stream] = t
        return True

    def _feed(self, sensor: str, t: float, value: tuple[float, ...]) -> None:
        if self.monitor is None or not self._fresh(sensor, t):
            return
        if not t <= self._health_data_t:
            self._health_data_t = t
        self.monitor.feed(sensor, t, value)

    # --- the nodes' ticks ---------------------------------------------------------------
    def _health(self, clock: float) -> None:
        if self.monitor is None or self._health_tick.due(clock) is None:
            return
        now = self._health_tick.last
        assert now is not None
        t = min(now, self._health_data_t) if math.isfinite(self._health_data_t) else now
        rep = self.monitor.tick(t, heartbeats=False)
        self.last_health = rep
        stamp = wire_time(now)
        self._nav_gate.gate.offer("health/status", stamp, health_inputs(rep))
        self._sail_gate.gate.offer("health/status", stamp, sailor_health(rep))
        self._health_events(now, rep)

    def _skipper(self, clock: float) -> None:
        if self._skip_tick.due(clock) is None:
            return
        for _topic, _stamp, cmd in self._skip_gate.release(self._clock):
            self._skip_wind = (cmd.twd, cmd.tws)
        # the node publishes its status too; only the waypoint (none when done: the last one
        # stays latched) reaches the other nodes, so the ETA is left to last_status
        wp = self.skipper.current_waypoint()
        if wp is not None:
            self._waypoint = wire_waypoint(wp)
        marks = self.skipper.marks_reached
        if marks > self._marks:
            n = len(self.scenario.route.waypoints)
            self.events.append(StackEvent(clock, "mark", f"mark {marks}/{n} reached"))
            self._marks = marks

    def _avoidance(self, clock: float) -> None:
        tick = self._avoid_tick.due(clock)
        if tick is None:
            return
        for _topic, _stamp, cmd in self._avoid_gate.release(self._clock):
            self.avoid.command = cmd
        self.avoid.waypoint = self._prev_waypoint
        if not self.options.avoidance:
            return
        step = avoidance_step(self.avoid, self.tracker, self.avoidance, tick)
        dec = step.decision
        self.last_decision = dec
        if dec is not None:
            active = bool(dec.active) and math.isfinite(dec.np_x) and math.isfinite(dec.np_y)
            out = AvoidInputs(
                wire_time(tick), active, dec.np_x if active else NAN, dec.np_y if active else NAN
            )
            self.avoidance_decisions += int(bool(dec.active))
            if dec.active != self._avoid_active:
                text = ("ON: " if dec.active else "off: ") + dec.reason
                self.events.append(StackEvent(tick, "avoidance", text))
                self._avoid_active = dec.active
        else:
            out = AvoidInputs(wire_time(tick), False, NAN, NAN)
        self._nav_gate.gate.offer("avoidance/status", out.stamp, out)

    def _navigator(self, imu_t: float) -> None:
        tick = grid_time(imu_t, NAVIGATOR_RATE_HZ)
        last = self._nav_tick.last
        if last is not None and tick <= last + 0.5 / NAVIGATOR_RATE_HZ:
            return
        self._nav_tick.last = tick
        for topic, _stamp, msg in self._nav_gate.release(self._clock):
            if topic == "health/status":
                self.nav.health = msg
            else:
                self.nav.avoid = msg
        self.nav.waypoint = self._prev_waypoint
        cmd, twd, tws = navigator_step(self.nav, self.navigator, self.wind, tick)
        self.last_heading_cmd = cmd
        stamp = wire_time(tick)
        out = CommandInputs.from_command(cmd, twd, tws)
        self._skip_gate.gate.offer("nav/heading_cmd", stamp, out)
        self._avoid_gate.gate.offer("nav/heading_cmd", stamp, out)
        self._sail_gate.gate.offer("nav/heading_cmd", stamp, cmd.heading % (2 * math.pi))
        if cmd.tacks > self._tacks:
            self.events.append(StackEvent(tick, "tack", f"tack {cmd.tacks}"))
        if cmd.jibes > self._jibes:
            self.events.append(StackEvent(tick, "jibe", f"jibe {cmd.jibes}"))
        self._tacks, self._jibes = cmd.tacks, cmd.jibes

    def _sailor(self, imu_t: float) -> SimCommand | None:
        rate = self._sail_tick.rate_hz
        tick = grid_time(imu_t, rate)
        last = self._sail_tick.last
        if last is not None and tick <= last + 0.5 / rate:
            return None
        for topic, _stamp, msg in self._sail_gate.release(self._clock):
            if topic == "health/status":
                blocked, safe, cog = msg
                self.latch.on_blocked(blocked)
                self.latch.on_failsafe(safe, cog)
            else:
                self.latch.on_heading_cmd(msg)
        if not self.latch.ready:
            return None
        self._sail_tick.last = tick
        act = self.sailor.command(tick, self.latch.inputs())
        if self.options.solver_stats:
            st = self.sailor.status()
            self.solver_cases[st.solver_case] = self.solver_cases.get(st.solver_case, 0) + 1
            self.solver_iterations += st.solver_iterations
        if self.monitor is not None:
            self.monitor.feed_command(wire_time(tick), act.rudder_left, act.rudder_right, act.sail)
        return SimCommand(act.rudder_left, act.rudder_right, act.sail)

    # --- bookkeeping for the evaluation -------------------------------------------------
    def _health_events(self, t: float, rep: HealthReport) -> None:
        alarms = rep.alarms()
        for name, kinds in alarms.items():
            if name not in self._alarms:
                self.fault_detect_times.setdefault(name, t)
                self.events.append(
                    StackEvent(t, "fault_detected", f"{name}: {', '.join(k.value for k in kinds)}")
                )
        for name in self._alarms:
            if name not in alarms:
                self.events.append(StackEvent(t, "fault_cleared", f"{name} healthy again"))
        self._alarms = alarms
        # the stability flag (eq. 26-28 residual or a steering limit cycle) is an alarm too:
        # a false one counts in the nominal runs
        unstable = rep.unstable
        if unstable and not self._unstable:
            self.fault_detect_times.setdefault("stability", t)
            self.events.append(StackEvent(t, "fault_detected", f"stability: {rep.unstable_reason}"))
        self._unstable = unstable
        mode = rep.failsafe.mode.value
        if mode != self._failsafe:
            self.events.append(
                StackEvent(t, "failsafe", f"{self._failsafe} -> {mode}: {rep.failsafe.reason}")
            )
            self._failsafe = mode
        blocked = {side: angle for side, angle, _since in rep.rudders.blocked}
        for side, angle in blocked.items():
            if side not in self._blocked:
                name = f"rudder_{side}"
                self.fault_detect_times.setdefault(name, t)
                self.events.append(
                    StackEvent(t, "fault_detected", f"{name} blocked at {math.degrees(angle):.1f} deg")
                )
        self._blocked = blocked

    # --- the control period -------------------------------------------------------------
    def __call__(self, t: float, records: list[Any]) -> SimCommand | None:
        """One lockstep period at ``t`` s: the records stamped up to ``t`` (the IMU sample
        stamped ``t`` last), then every node whose tick is due, in the order the graph runs
        them (each sees only the others' outputs up to the previous period)."""
        self._prev_waypoint = self._waypoint
        self._absorb(records)
        imu_t = self.latch.stamp if math.isfinite(self.latch.stamp) else wire_time(t)
        clock = wire_time(t)
        # IMU-triggered nodes compute before /clock reaches the periodic ones
        self._navigator(imu_t)
        cmd = self._sailor(imu_t)
        self._health(clock)
        self._skipper(clock)
        self._avoidance(clock)
        self._clock = clock
        return cmd  # None: the simulator keeps the last command

    @property
    def last_status(self) -> SkipperStatus:
        """The skipper's status at its last fix (with its ETA)."""
        return self.skipper.status(*self._skip_xy, *self._skip_wind)

    @property
    def completed(self) -> bool:
        """All marks of the route reached (holding or done)."""
        return self.skipper.route is not None and self.skipper.state in (
            SkipperState.HOLDING,
            SkipperState.DONE,
        )

    @property
    def tacks(self) -> int:
        return self._tacks

    @property
    def jibes(self) -> int:
        return self._jibes
