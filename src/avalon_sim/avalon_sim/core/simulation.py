"""The simulator core: model integration, environment, servos, sensors, traffic and faults.

:class:`Simulation` is the one place that advances a simulated world; the ROS simulator
node drives exactly this class (one :meth:`Simulation.step_control_period` per lockstep
period) and :func:`run_closed_loop` drives it with a Python callback, so both give the same
trajectory for the same scenario, seed and commands.

One physics step (``scenario.sim.physics_dt_s``) from time t0 to t1 = t0 + dt:

1. the servos follow the command (first-order lag, rate limit, travel limit) unless a
   rudder is blocked;
2. the shared model ``avalon_common.core.model.step`` integrates the boat ("thesis" eq.
   15-16 or "rk4") in the environment at t0;
3. the environment is evaluated at t1; faults starting/ending at t1 take effect (their
   :class:`FaultEvent` records are returned, a blocked rudder is pinned at once);
4. every sensor due at t1 samples the truth, and the fault manager may freeze / offset /
   zero / drop the sample; the AIS traffic advances to t1. Within a tick the IMU sample
   comes last (the lockstep trigger of docs/architecture.md).

Determinism: every random component has its own generator derived from (seed, component
name) (:func:`avalon_sim.core._rng.stream`), time is an integer tick count times dt, and
nothing depends on the wall clock. Same scenario + seed + command sequence -> identical
output, bit for bit.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from avalon_common.core import model
from avalon_common.core.angles import wrap_2pi
from avalon_common.core.model import Actuators, BoatState, Forces

from ._rng import stream
from .environment import EnvironmentModel, EnvironmentSnapshot
from .errors import FaultError, SimError
from .faults import FaultManager
from .samples import ActuatorCommand, FaultEvent, ImuSample, SensorEvent
from .scenario import Scenario, load_scenario
from .sensors import ActuatorSensor, GpsFixSensor, GpsVelSensor, ImuSensor, Servo, WindSensor
from .traffic import ShipTruth, Traffic

__all__ = ["Simulation", "Truth", "Trajectory", "run_closed_loop", "Controller"]

Controller = Callable[[float, list[SensorEvent]], "ActuatorCommand | None"]


@dataclass(frozen=True)
class Truth:
    """Ground truth at time ``t`` (s).

    ``state`` is the model state (NED position m, compass heading rad, water-relative body
    velocities m/s, yaw rate rad/s, heel rad); ``lat``/``lon`` WGS84 deg; ``vel_north``,
    ``vel_east``, ``sog`` (m/s) and ``cog`` (compass rad) over ground; ``actuators`` the
    actual servo angles and ``command`` the command they follow; ``environment`` the wind,
    current and waves; ``forces`` the model's force breakdown (body frame) at this state;
    ``blocked`` the pinned rudders; ``active_faults`` (id, kind, target) of active faults;
    ``ships`` the true AIS ship states.
    """

    t: float
    state: BoatState
    lat: float
    lon: float
    vel_north: float
    vel_east: float
    sog: float
    cog: float
    actuators: Actuators
    command: ActuatorCommand
    environment: EnvironmentSnapshot
    forces: Forces
    blocked: tuple[tuple[str, float], ...] = ()
    active_faults: tuple[tuple[int, str, str], ...] = ()
    ships: tuple[ShipTruth, ...] = ()


def _as_scenario(scenario: Scenario | str | os.PathLike[str] | Mapping[str, Any]) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


class Simulation:
    """A simulated world for ``scenario`` with ``seed`` (None = the scenario's seed).

    ``scenario`` may be a :class:`Scenario`, a YAML path or a dict. Advance with
    :meth:`step` (one physics step) or :meth:`step_control_period`; both take the
    :class:`ActuatorCommand` to follow and return the records produced on the way, in
    time order. :attr:`truth` is the ground truth now.
    """

    def __init__(
        self, scenario: Scenario | str | os.PathLike[str] | Mapping[str, Any], seed: int | None = None
    ) -> None:
        sc = _as_scenario(scenario)
        self.scenario = sc
        self.seed = sc.sim.seed if seed is None else int(seed)
        if self.seed < 0:
            raise SimError(f"seed must be >= 0, got {self.seed}")
        self.params = sc.boat
        self.dt = sc.sim.physics_dt_s
        self.steps_per_control = sc.sim.steps_per_control
        self.control_period = self.dt * self.steps_per_control
        self.method = sc.sim.integrator
        self.frame = sc.frame
        self.route = sc.route
        seed_ = self.seed
        self.environment = EnvironmentModel(sc.environment, stream(seed_, "environment"))
        s = sc.start
        self._state = BoatState(s.x, s.y, s.heading, s.speed, 0.0, 0.0, 0.0)
        self._servo_l = Servo(sc.servos.rudder)
        self._servo_r = Servo(sc.servos.rudder)
        self._servo_s = Servo(sc.servos.sail, s.sail)
        self._cmd = ActuatorCommand(0.0, 0.0, self._servo_s.angle)
        self._gps_fix = GpsFixSensor(sc.sensors.gps, self.frame, stream(seed_, "gps_fix"))
        self._gps_vel = GpsVelSensor(sc.sensors.gps, stream(seed_, "gps_vel"))
        self._imu = ImuSensor(sc.sensors.imu, stream(seed_, "imu"))
        self._wind_sensor = WindSensor(sc.sensors.wind, stream(seed_, "wind"))
        self._act = ActuatorSensor(sc.sensors.actuators, stream(seed_, "actuators"))
        self.traffic = Traffic(
            sc.traffic.ships,
            self.frame,
            stream(seed_, "traffic"),
            sc.traffic.loss_probability,
            sc.traffic.tick_s,
        )
        self.faults = FaultManager(sc.faults, stream(seed_, "faults"))
        self._k = 0
        self._pending: list[SensorEvent] = []  # fault events not yet returned by step()
        self._blocked: dict[str, float] = {}
        self._update_faults()
        if self.environment.has_field:  # wind/current from a weather field at the boat
            self.environment.set_position(*self.frame.to_geodetic(s.x, s.y))
        self._wind = self.environment.wind_at(0.0)
        self._env = self.environment.model_environment(self._wind)
        # kinematics derived from the last step (initial: at rest in the body frame)
        cps, sps = math.cos(s.heading), math.sin(s.heading)
        cn, ce = self.environment.current_ned()
        self._vn = s.speed * cps + cn
        self._ve = s.speed * sps + ce
        self._fx = 0.0
        self._fy = 0.0
        self._truth: Truth | None = None
        self._truth_k = -1

    # ------------------------------------------------------------------ properties

    @property
    def t(self) -> float:
        """Simulation time, s (tick count times the physics step)."""
        return self._k * self.dt

    @property
    def ticks(self) -> int:
        """Physics steps done so far."""
        return self._k

    @property
    def state(self) -> BoatState:
        """Current model state (a copy)."""
        s = self._state
        return BoatState(s.x, s.y, s.heading, s.u, s.v, s.yaw_rate, s.heel)

    @property
    def actuators(self) -> Actuators:
        """Actual servo angles now, rad."""
        return Actuators(self._servo_l.angle, self._servo_r.angle, self._servo_s.angle)

    @property
    def truth(self) -> Truth:
        """Ground truth now (force breakdown computed on demand, cached per tick)."""
        if self._truth_k != self._k or self._truth is None:
            st = self.state
            act = self.actuators
            t = self.t
            lat, lon = self.frame.to_geodetic(st.x, st.y)
            forces = model.compute_forces(self.params, st, self._env, act, t)
            self._truth = Truth(
                t=t,
                state=st,
                lat=lat,
                lon=lon,
                vel_north=self._vn,
                vel_east=self._ve,
                sog=math.hypot(self._vn, self._ve),
                cog=wrap_2pi(math.atan2(self._ve, self._vn)),
                actuators=act,
                command=self._cmd,
                environment=self.environment.snapshot(t, self._wind),
                forces=forces,
                blocked=tuple(sorted(self.faults.blocked(t).items())),
                active_faults=tuple((fid, f.kind, f.target) for fid, f in self.faults.active(t)),
                ships=self.traffic.truth(),
            )
            self._truth_k = self._k
        return self._truth

    # ------------------------------------------------------------------ faults

    def inject_fault(
        self,
        kind: str,
        target: str,
        start: float | None = None,
        duration: float = math.inf,
        params: Mapping[str, Any] | None = None,
    ) -> int:
        """Schedule a fault at run time (what ``sim/inject_fault`` calls); ``start`` is the
        absolute sim time s (None = now, taking effect from the next step), ``duration`` s
        (inf = permanent), ``params`` in SI (see :mod:`avalon_sim.core.faults`). Returns
        the fault id. Raises FaultError for a bad fault or a start in the past."""
        now = self.t
        start_s = now if start is None else start
        if isinstance(start_s, (int, float)) and start_s < now - 1e-9:
            raise FaultError(f"fault {kind}: start {start_s:g} s is before the current time {now:g} s")
        fid = self.faults.inject(kind, target, start_s, duration, params)
        self._update_faults()
        return fid

    def clear_fault(self, fault_id: int) -> None:
        """End a fault now (or drop it if it has not started). Raises FaultError if unknown."""
        self.faults.clear(fault_id, self.t)
        self._update_faults()

    def clear_faults(self, target: str = "") -> list[int]:
        """End every fault on ``target`` ("" = all) now; returns the ids cleared."""
        ids = self.faults.clear_target(target, self.t)
        self._update_faults()
        return ids

    def _update_faults(self) -> None:
        """Start/end faults at the current time: queue their events (returned by the next
        :meth:`step`) and pin blocked rudders at once, so samples stamped at or after a
        fault's start show it."""
        t = self.t
        self._pending.extend(
            self.faults.update(t, {"rudder_left": self._servo_l.angle, "rudder_right": self._servo_r.angle})
        )
        self._blocked = self.faults.blocked(t)
        if "rudder_left" in self._blocked:
            self._servo_l.hold(self._blocked["rudder_left"])
        if "rudder_right" in self._blocked:
            self._servo_r.hold(self._blocked["rudder_right"])

    # ------------------------------------------------------------------ stepping

    def step(self, cmd: ActuatorCommand) -> list[SensorEvent]:
        """Advance one physics step following ``cmd``; returns the records produced: fault
        events (at their start/end time), then the sensor samples and AIS messages stamped
        at the step's end time."""
        dt = self.dt
        t0 = self._k * dt
        self._cmd = cmd
        faults = self.faults
        out: list[SensorEvent] = self._pending
        self._pending = []
        blocked = self._blocked
        sl = (
            self._servo_l.hold(blocked["rudder_left"])
            if "rudder_left" in blocked
            else self._servo_l.update(cmd.rudder_left, dt)
        )
        sr = (
            self._servo_r.hold(blocked["rudder_right"])
            if "rudder_right" in blocked
            else self._servo_r.update(cmd.rudder_right, dt)
        )
        ss = self._servo_s.update(cmd.sail, dt)
        s0 = self._state
        s1 = model.step(self.params, s0, self._env, Actuators(sl, sr, ss), t0, dt, self.method)
        self._state = s1
        self._k += 1
        t1 = self._k * dt
        self._vn = (s1.x - s0.x) / dt
        self._ve = (s1.y - s0.y) / dt
        # specific force, body frame: d(V)/dt in the rotating frame (current is uniform)
        self._fx = (s1.u - s0.u) / dt - s1.v * s1.yaw_rate
        self._fy = (s1.v - s0.v) / dt + s1.u * s1.yaw_rate
        if self.environment.needs_position(t1):
            self.environment.set_position(*self.frame.to_geodetic(s1.x, s1.y))
        wind = self.environment.wind_at(t1)
        # constant wind (and no field current that may change): reuse the model environment
        if wind[0] != self._wind[0] or wind[1] != self._wind[1] or self.environment.has_field:
            self._env = self.environment.model_environment(wind)
        self._wind = wind
        if t1 + 1e-9 >= faults.next_change:
            self._update_faults()
            out.extend(self._pending)
            self._pending = []
        self._sample(t1, out)
        return out

    def step_control_period(self, cmd: ActuatorCommand) -> list[SensorEvent]:
        """Advance one control period (``steps_per_control`` physics steps) following
        ``cmd``; returns all records produced, in time order."""
        out: list[SensorEvent] = []
        for _ in range(self.steps_per_control):
            out.extend(self.step(cmd))
        return out

    def run_until(self, t_end: float, cmd: ActuatorCommand) -> list[SensorEvent]:
        """Step with a constant ``cmd`` until the time reaches ``t_end`` s."""
        out: list[SensorEvent] = []
        n = int(round(t_end / self.dt)) - self._k
        for _ in range(max(n, 0)):
            out.extend(self.step(cmd))
        return out

    def _sample(self, t: float, out: list[SensorEvent]) -> None:
        """Sensor samples due at tick time ``t``, the IMU last: it is the lockstep trigger
        (docs/architecture.md), so within a tick everything else precedes it."""
        s = self._state
        apply = self.faults.apply
        if self._gps_fix.schedule.due(t):
            r = apply(self._gps_fix.measure(t, s.x, s.y))
            if r is not None:
                out.append(r)
        if self._gps_vel.schedule.due(t):
            r = apply(self._gps_vel.measure(t, self._vn, self._ve))
            if r is not None:
                out.append(r)
        if self._wind_sensor.schedule.due(t):
            aws, awa = model.apparent_wind(s, self._env)
            r = apply(self._wind_sensor.measure(t, awa, aws))
            if r is not None:
                out.append(r)
        if self._act.schedule.due(t):
            r = apply(
                self._act.measure(t, self._servo_l.angle, self._servo_r.angle, self._servo_s.angle, self._cmd)
            )
            if r is not None:
                out.append(r)
        ais = self.traffic.advance_to(t)
        if ais:
            for m in ais:
                r = apply(m)
                if r is not None:
                    out.append(r)
        if self._imu.schedule.due(t):
            r = apply(self._imu_sample(t, s))
            if r is not None:
                out.append(r)

    def _imu_sample(self, t: float, s: BoatState) -> ImuSample:
        """IMU at ``t``: roll = heel plus the sea-surface slope across the hull, pitch = the
        slope along it (a small boat follows waves much longer than itself); specific force
        includes gravity resolved in the tilted body frame."""
        gn, ge = self.environment.wave_slope(s.x, s.y, t)
        cps, sps = math.cos(s.heading), math.sin(s.heading)
        pitch = math.atan(gn * cps + ge * sps)  # surface rising ahead -> bow up
        roll = s.heel - math.atan(-gn * sps + ge * cps)  # rising to starboard -> stbd up
        g = self.params.gravity
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        return self._imu.measure(
            t, s.heading, roll, pitch, s.yaw_rate, self._fx + g * sp, self._fy - g * sr * cp, -g * cr * cp
        )


# ---------------------------------------------------------------------------- closed loop


@dataclass
class Trajectory:
    """Record of a closed-loop run, one row per control period boundary (row 0 = start).

    Arrays (numpy, float64): ``t`` s; ``x``, ``y`` NED m; ``heading`` compass rad; ``u``,
    ``v`` m/s (through the water); ``yaw_rate`` rad/s; ``heel`` rad; ``sog`` m/s and
    ``cog`` rad over ground; ``tws`` m/s, ``twd`` rad (from) true wind; ``rudder_left``,
    ``rudder_right``, ``sail`` actual servo angles rad; ``cmd_*`` the command the
    controller returned at that row's time (row 0: the initial command), applied over the
    next period. ``counts`` maps record type name -> number received by the controller;
    ``events`` holds the fault events; ``samples`` every record when requested.
    """

    arrays: dict[str, np.ndarray]
    counts: dict[str, int] = field(default_factory=dict)
    events: list[FaultEvent] = field(default_factory=list)
    samples: list[SensorEvent] | None = None
    seed: int = 0

    COLUMNS = (
        "t",
        "x",
        "y",
        "heading",
        "u",
        "v",
        "yaw_rate",
        "heel",
        "sog",
        "cog",
        "tws",
        "twd",
        "rudder_left",
        "rudder_right",
        "sail",
        "cmd_rudder_left",
        "cmd_rudder_right",
        "cmd_sail",
    )

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return len(self.arrays["t"])

    def identical(self, other: Trajectory) -> bool:
        """True when every array is bit-identical to ``other``'s."""
        return self.arrays.keys() == other.arrays.keys() and all(
            np.array_equal(self.arrays[k], other.arrays[k], equal_nan=True) for k in self.arrays
        )


def _coerce(cmd: Any, last: ActuatorCommand) -> ActuatorCommand:
    if cmd is None:
        return last  # like a lockstep timeout: the servos keep the last command
    if isinstance(cmd, ActuatorCommand):
        return cmd
    try:
        return ActuatorCommand(float(cmd.rudder_left), float(cmd.rudder_right), float(cmd.sail))
    except (AttributeError, TypeError, ValueError):
        raise SimError(
            f"controller must return an ActuatorCommand (or None), got {type(cmd).__name__}"
        ) from None


def run_closed_loop(
    scenario: Scenario | str | os.PathLike[str] | Mapping[str, Any],
    controller: Controller,
    seed: int | None = None,
    duration_s: float | None = None,
    control_period_s: float | None = None,
    initial_command: ActuatorCommand | None = None,
    keep_samples: bool = False,
    until: Callable[[], bool] | None = None,
) -> Trajectory:
    """Run ``scenario`` without ROS with ``controller(t, records) -> ActuatorCommand``.

    The loop is exactly the lockstep protocol of the ROS simulator node: the simulation
    advances one control period with the current command, hands the records of that
    period (sensor samples, AIS messages, fault events) to the controller at the period's
    end time ``t``, and the returned command (None = keep the last one) applies over the
    next period. The first period uses ``initial_command`` (default: rudders 0, sail at
    the scenario's start angle). ``duration_s`` / ``control_period_s`` / ``seed`` default
    to the scenario's. ``until`` (called after each period) ends the run early when it
    returns True. Returns a :class:`Trajectory` (up to the last period run).
    """
    sc = _as_scenario(scenario)
    if control_period_s is not None:
        sc = sc.with_sim(control_period_s=float(control_period_s))
    sim = Simulation(sc, seed)
    duration = sc.sim.duration_s if duration_s is None else float(duration_s)
    if not duration > 0.0:
        raise SimError(f"duration_s must be > 0, got {duration!r}")
    n = int(math.floor(duration / sim.control_period + 1e-9))
    cols = {c: np.empty(n + 1) for c in Trajectory.COLUMNS}
    cmd = initial_command if initial_command is not None else ActuatorCommand(0.0, 0.0, sc.start.sail)
    counts: dict[str, int] = {}
    events: list[FaultEvent] = []
    kept: list[SensorEvent] | None = [] if keep_samples else None
    _record(cols, 0, sim, cmd)
    for i in range(1, n + 1):
        records = sim.step_control_period(cmd)
        for r in records:
            name = type(r).__name__
            counts[name] = counts.get(name, 0) + 1
            if isinstance(r, FaultEvent):
                events.append(r)
        if kept is not None:
            kept.extend(records)
        cmd = _coerce(controller(sim.t, records), cmd)
        _record(cols, i, sim, cmd)
        if until is not None and until():
            cols = {c: v[: i + 1] for c, v in cols.items()}
            break
    return Trajectory(arrays=cols, counts=counts, events=events, samples=kept, seed=sim.seed)


def _record(cols: dict[str, np.ndarray], i: int, sim: Simulation, cmd: ActuatorCommand) -> None:
    s = sim._state
    wind = sim._wind
    row = (
        sim.t,
        s.x,
        s.y,
        s.heading,
        s.u,
        s.v,
        s.yaw_rate,
        s.heel,
        math.hypot(sim._vn, sim._ve),
        wrap_2pi(math.atan2(sim._ve, sim._vn)),
        wind[0],
        wind[1],
        sim._servo_l.angle,
        sim._servo_r.angle,
        sim._servo_s.angle,
        cmd.rudder_left,
        cmd.rudder_right,
        cmd.sail,
    )
    for c, v in zip(Trajectory.COLUMNS, row, strict=False):
        cols[c][i] = v
