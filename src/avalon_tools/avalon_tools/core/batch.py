"""The whole stack without ROS: skipper, navigator, avoidance, sailor and health monitor
cores wired like their nodes, as the controller callback of
:func:`avalon_sim.core.simulation.run_closed_loop`. Used for Monte Carlo, tuning and the
evaluation suites; the ROS graph runs the very same cores.

Per control period (the lockstep protocol): absorb the period's sensor records, tick the
health monitor, update the skipper with the (possibly dead-reckoned) position, run
avoidance on the tracked AIS contacts, plan the heading, and compute the sailor's command.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from avalon_common.core.ais import AisReport
from avalon_common.core.angles import wrap_2pi
from avalon_common.core.model import BoatParams
from avalon_common.core.polar import Polar, load_polar
from avalon_control.core.inputs import InputLatch
from avalon_control.core.sailor import Sailor, SailorConfig
from avalon_health.core.monitor import HealthMonitor, MonitorConfig
from avalon_health.core.stability import model_yaw_predictor
from avalon_nav.core.avoidance import Avoidance, AvoidanceParams
from avalon_nav.core.mission import GeoWaypoint, Mission
from avalon_nav.core.navigator import Maneuver, Navigator, NavigatorParams, NavInput
from avalon_nav.core.skipper import Skipper, SkipperState
from avalon_nav.core.tracker import ContactTracker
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


class StackController:
    """Callable ``(t, records) -> ActuatorCommand`` running the full stack's cores."""

    def __init__(
        self, scenario: Scenario, options: StackOptions | None = None, polar: Polar | None = None
    ) -> None:
        self.scenario = scenario
        self.options = opts = options or StackOptions()
        params: BoatParams = scenario.boat
        self.frame = scenario.frame
        self.polar = polar if polar is not None else load_polar(params)
        self.skipper = Skipper(polar=self.polar)
        route = scenario.route
        if route.waypoints:
            mission = Mission(
                tuple(GeoWaypoint(w.lat, w.lon, w.radius_m, w.name) for w in route.waypoints),
                loop=route.loop,
                hold=True,
                name=route.name,
            )
            self.skipper.set_route(mission.to_local(self.frame), (scenario.start.x, scenario.start.y))
        self.navigator = Navigator(self.polar, opts.navigator)
        self.wind = WindEstimator()
        self.tracker = ContactTracker(self.frame)
        self.avoidance = Avoidance(self.polar, opts.avoidance_params)
        self.sailor = Sailor(params, opts.sailor)
        self.latch = InputLatch()
        self.monitor = (
            HealthMonitor(
                opts.health_config or MonitorConfig(expected_nodes=()), predictor=model_yaw_predictor(params)
            )
            if opts.health
            else None
        )
        self.events: list[StackEvent] = []
        self.last_status: Any = None
        self.last_heading_cmd: Any = None
        self.last_decision: Any = None
        self.last_health: Any = None
        self.position: tuple[float, float] = (scenario.start.x, scenario.start.y)
        self.fix_time = NAN
        self.cog, self.sog = NAN, 0.0
        self._tacks = self._jibes = 0
        self._avoid_active = False
        self._alarms: dict[str, tuple] = {}
        self._unstable = False
        self._blocked: dict[str, float] = {}
        self._failsafe = "normal"
        self.fault_detect_times: dict[str, float] = {}
        self.fault_inject_times: dict[str, float] = {}

    # --- inputs -----------------------------------------------------------------------
    def _absorb(self, t: float, records: Iterable[Any]) -> None:
        mon = self.monitor
        for r in records:
            if isinstance(r, GpsFix):
                if r.valid and math.isfinite(r.lat):
                    self.position = self.frame.to_ned(r.lat, r.lon)
                    self.fix_time = r.stamp
                    self.tracker.set_own_position(*self.position, r.stamp)
                if mon:
                    mon.feed("gps", r.stamp, (r.lat, r.lon, r.horizontal_std_m))
            elif isinstance(r, GpsVel):
                self.cog, self.sog = r.cog, r.sog
                self.latch.on_gps_vel(r.vel_north, r.vel_east, r.stamp)
                if mon:
                    mon.feed("gps_vel", r.stamp, (r.sog, r.cog))
            elif isinstance(r, ImuSample):
                self.latch.on_imu(r.heading, r.yaw_rate, r.roll, r.stamp)
                if mon:
                    mon.feed("imu", r.stamp, (r.heading, r.yaw_rate, r.roll))
            elif isinstance(r, WindSample):
                self.latch.on_wind(r.angle, r.speed)
                if math.isfinite(self.latch.heading):
                    self.wind.add(r.stamp, r.angle, r.speed, self.latch.heading, self.cog, self.sog)
                if mon:
                    mon.feed("wind", r.stamp, (r.angle, r.speed))
            elif isinstance(r, ActuatorStateSample):
                self.latch.on_actuators(r.rudder_left, r.rudder_right, r.sail)
                if mon:
                    mon.feed_actuator_state(
                        r.stamp, r.rudder_left, r.rudder_right, r.sail, r.cmd_rudder_left, r.cmd_rudder_right
                    )
            elif isinstance(r, AisReport):
                self.tracker.update(r)  # the simulator's record is the tracker's
            elif isinstance(r, FaultEvent):
                if r.phase == "start":
                    self.fault_inject_times.setdefault(r.target, r.stamp)
                    self.events.append(StackEvent(r.stamp, "fault_injected", f"{r.kind} on {r.target}"))
                elif r.phase == "end":
                    self.events.append(StackEvent(r.stamp, "fault_cleared", f"{r.kind} on {r.target} ended"))

    # --- health -------------------------------------------------------------------------
    def _health(self, t: float) -> None:
        if self.monitor is None:
            return
        rep = self.monitor.tick(t)
        self.last_health = rep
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
        self.latch.on_failsafe(rep.failsafe.rudder_centred, rep.failsafe.heading_source == "cog")
        blocked = {side: angle for side, angle, _since in rep.rudders.blocked}
        for side, angle in blocked.items():
            if side not in self._blocked:
                name = f"rudder_{side}"
                self.fault_detect_times.setdefault(name, t)
                self.events.append(
                    StackEvent(t, "fault_detected", f"{name} blocked at {math.degrees(angle):.1f} deg")
                )
        self._blocked = blocked
        self.latch.on_blocked(blocked)

    def _nav_position(self) -> tuple[float, float]:
        """GPS position, or the health monitor's dead reckoning while the GPS is faulty."""
        rep = self.last_health
        if rep is not None and rep.failsafe.position_source == "dead_reckoning" and rep.dead_reckoning.active:
            return self.frame.to_ned(rep.dead_reckoning.lat, rep.dead_reckoning.lon)
        return self.position

    # --- the control period -------------------------------------------------------------
    def __call__(self, t: float, records: list[Any]) -> SimCommand:
        self._absorb(t, records)
        self._health(t)
        est = self.wind.estimate(t)
        twd, tws = (est.twd, est.tws) if est.valid else (NAN, NAN)
        if self.last_health is not None and self.last_health.failsafe.wind_source == "last_good":
            tws, twd, _ = self.last_health.last_good_true_wind
        x, y = self._nav_position()
        prev_marks = self.skipper.marks_reached
        status = self.skipper.update(x, y, twd, tws)
        if status.marks_reached > prev_marks:
            self.events.append(
                StackEvent(
                    t, "mark", f"mark {status.marks_reached}/{len(self.scenario.route.waypoints)} reached"
                )
            )
        self.last_status = status
        heading = self.latch.heading
        vel = (self.latch.vel_north, self.latch.vel_east)
        decision = None
        prev = self.last_heading_cmd
        if self.options.avoidance and math.isfinite(tws) and math.isfinite(heading):
            contacts = self.tracker.arrays(t)
            route_heading = prev.route_heading if prev is not None else heading
            maneuvering = prev is not None and prev.maneuver in (Maneuver.TACK, Maneuver.JIBE)
            decision = self.avoidance.decide(
                (x, y),
                vel if all(map(math.isfinite, vel)) else (0.0, 0.0),
                heading,
                route_heading,
                twd,
                tws,
                contacts,
                maneuvering=maneuvering,
                now_s=t,
            )
            if decision.active != self._avoid_active:
                self.events.append(
                    StackEvent(t, "avoidance", ("ON: " if decision.active else "off: ") + decision.reason)
                )
                self._avoid_active = decision.active
        self.last_decision = decision
        cmd = self.navigator.update(
            NavInput(
                t=t,
                x=x,
                y=y,
                heading=heading,
                sog=self.sog,
                twd=twd,
                tws=tws,
                waypoint=status.waypoint,
                cog=self.cog,
                avoid_active=bool(decision and decision.active),
                avoid_x=decision.np_x if decision else NAN,
                avoid_y=decision.np_y if decision else NAN,
            )
        )
        if cmd.tacks > self._tacks:
            self.events.append(StackEvent(t, "tack", f"tack {cmd.tacks}"))
        if cmd.jibes > self._jibes:
            self.events.append(StackEvent(t, "jibe", f"jibe {cmd.jibes}"))
        self._tacks, self._jibes = cmd.tacks, cmd.jibes
        self.last_heading_cmd = cmd
        self.latch.on_heading_cmd(wrap_2pi(cmd.heading))
        act, _status = self.sailor.update(t, self.latch.inputs())
        if self.monitor is not None:
            self.monitor.feed_command(t, act.rudder_left, act.rudder_right, act.sail)
        return SimCommand(act.rudder_left, act.rudder_right, act.sail)

    @property
    def completed(self) -> bool:
        """All marks of the route reached (holding or done)."""
        st = self.last_status
        return st is not None and st.state in (SkipperState.HOLDING, SkipperState.DONE)

    @property
    def tacks(self) -> int:
        return self._tacks

    @property
    def jibes(self) -> int:
        return self._jibes
