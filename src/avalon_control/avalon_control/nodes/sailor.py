"""sailor: sail trim and rudder control (thesis ch. 3.2, 4.3), a thin shell around
avalon_control.core.sailor.Sailor.

Subscribes: ``nav/heading_cmd`` (avalon_msgs/HeadingCommand), ``imu/data`` (Imu),
``wind/apparent`` (avalon_msgs/Wind, REFERENCE_APPARENT only), ``gps/vel`` (TwistStamped
ENU), ``actuators/state`` (avalon_msgs/ActuatorState), ``health/status``
(avalon_msgs/HealthStatus: blocked rudder -> eq. 29 compensation, FAILSAFE_SAFE_SAIL ->
rudders centred and sail luffing, FAILSAFE_IMU_COG_HEADING -> steer by the GPS course).
Publishes at ``rate_hz``: ``control/actuators`` (ActuatorCommand) and ``control/status``
(ControllerStatus), both stamped with the tick time.

Every gain and limit of :data:`avalon_control.core.sailor.PARAM_SPECS` is a parameter with
a descriptor (range, description); a change through the parameter services is checked by
the core and applied at once (no restart), or rejected with the reason.

Lockstep (docs/architecture.md): ticks lie on the grid t_k = k / rate_hz. With ``lockstep`` on,
the tick t_k is computed in the ``imu/data`` callback as soon as a sample stamped >= t_k
arrives (the IMU is the trigger input, so the command does not wait for ``/clock`` and the
timer); the timer is only the fallback that steers with the data at hand when the IMU is
more than half a period overdue. The first tick also waits for an ``actuators/state``
message (the servo feedback the controller starts from): a lockstep simulator sends the
period again when it is not answered, and without any feedback the timer steps one period
later. With ``lockstep`` off the timer alone drives the ticks.
``lockstep_inputs`` (the sim profile: ``nav/heading_cmd@0.2``, ``health/status``) makes tick
t_k take the navigator's and the monitor's messages only up to t_k-1, and wait for them,
so every run sees the same inputs (:class:`avalon_common.ros.node.LockstepInputs`).

Latency (imu/data -> control/actuators): each step sends the command before it builds the
tuning record, and with ``gc_after_tick`` (default) Python's garbage collector runs right
after the step instead of at an allocation threshold somewhere inside it
(:class:`avalon_common.core.gc_control.DeferredGc`).

Run: ``ros2 run avalon_control sailor --ros-args -p use_sim_time:=true``.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu

from avalon_common.core.gc_control import DeferredGc
from avalon_common.core.lockstep import grid_time
from avalon_common.ros.conversions import from_stamp, imu_to_attitude, to_stamp, twist_to_ned_velocity
from avalon_common.ros.node import BOAT_PARAMS_FIXED, AvalonNode, declare_lockstep_inputs, spin_node
from avalon_common.ros.qos import COMMAND, COMMAND_DURABLE, SENSOR
from avalon_msgs.msg import (
    ActuatorCommand,
    ActuatorState,
    ControllerStatus,
    HeadingCommand,
    HealthStatus,
    Wind,
)

from ..core.errors import ControlError
from ..core.inputs import InputLatch
from ..core.sailor import PARAM_SPECS, Sailor, config_from_params, config_to_params
from .convert import command_to_msg, health_to_inputs, status_to_msg

# control_period_s follows rate_hz (one source of truth for the node's period)
NODE_SKIPS = {"control_period_s"}


class SailorNode(AvalonNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sailor", **kwargs)
        d = self.declare
        self.rate_hz = d("rate_hz", 10.0, "control rate, Hz", (1.0, 100.0))
        self.lockstep = d(
            "lockstep",
            True,
            "compute tick t when the imu/data sample stamped >= t arrives "
            "(the timer is then only a fallback)",
        )
        gc_after_tick = d(
            "gc_after_tick",
            True,
            "run Python's garbage collector right after each control step "
            "instead of whenever allocations cross its threshold (keeps its "
            "pauses, up to ~1 ms, off the imu/data -> control/actuators path)",
        )
        boat = d(
            "boat_params",
            "",
            "boat parameter YAML for the model inversion ('' = defaults)",
            read_only=BOAT_PARAMS_FIXED,
        )
        from avalon_common.core.model import BoatParams, load_params

        params = load_params(boat) if boat else BoatParams()
        defaults = config_to_params(Sailor().config)
        values: dict[str, Any] = {}
        for spec in PARAM_SPECS:
            if spec.name in NODE_SKIPS:
                continue
            default = defaults[spec.name]
            desc = spec.description
            if spec.kind in ("float", "int"):
                rng = (spec.lo, spec.hi)
                values[spec.name] = d(spec.name, default, desc, rng)
            elif spec.kind == "str":
                values[spec.name] = d(spec.name, default, f"{desc} (one of {', '.join(spec.choices)})")
            else:
                values[spec.name] = d(spec.name, default, desc)
        values["control_period_s"] = 1.0 / self.rate_hz
        try:
            config = config_from_params(values)
        except ControlError as exc:
            raise ValueError(str(exc)) from None
        self.sailor = Sailor(params, config)
        self.latch = InputLatch()
        self.last_t: float | None = None
        self._have_actuators = False  # any actuators/state received (the first tick waits for one)
        self.ticks = 0
        self.act_pub = self.create_publisher(ActuatorCommand, "control/actuators", COMMAND_DURABLE)
        self.status_pub = self.create_publisher(ControllerStatus, "control/status", COMMAND)
        self.inputs = declare_lockstep_inputs(self)
        self.create_subscription(
            HeadingCommand,
            "nav/heading_cmd",
            self.inputs.wrap("nav/heading_cmd", self._on_heading),
            self.inputs.qos("nav/heading_cmd", COMMAND),
        )
        self.create_subscription(Imu, "imu/data", self._on_imu, SENSOR)
        self.create_subscription(Wind, "wind/apparent", self._on_wind, SENSOR)
        self.create_subscription(TwistStamped, "gps/vel", self._on_vel, SENSOR)
        self.create_subscription(ActuatorState, "actuators/state", self._on_actuators, SENSOR)
        self.create_subscription(
            HealthStatus,
            "health/status",
            self.inputs.wrap("health/status", self._on_health),
            self.inputs.qos("health/status", COMMAND),
        )
        self.timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.on_parameters(
            self._apply_parameters,
            [
                "rate_hz",
                "lockstep",
                "gc_after_tick",
                *(s.name for s in PARAM_SPECS if s.name not in NODE_SKIPS),
            ],
        )
        self.gc = DeferredGc()
        if gc_after_tick:
            self.gc.start()
        self.get_logger().info(
            f"sailor at {self.rate_hz:g} Hz, rudder mode "
            f"{config.rudder.mode}, lockstep {'on' if self.lockstep else 'off'}"
        )

    # ------------------------------------------------------------------ parameters
    def _apply_parameters(self, changed: dict[str, Any]) -> None:
        """Check all changed parameters together in the core, then apply at once."""
        values = {
            k: v for k, v in changed.items() if k in {s.name for s in PARAM_SPECS} and k not in NODE_SKIPS
        }
        rate = changed.get("rate_hz")
        if rate is not None:
            values["control_period_s"] = 1.0 / float(rate)
        if "lockstep" in changed:
            self.lockstep = bool(changed["lockstep"])
        if "gc_after_tick" in changed:
            if changed["gc_after_tick"]:
                self.gc.start()
            else:
                self.gc.stop()
        if values:
            try:
                config = config_from_params(values, base=self.sailor.config)
            except ControlError as exc:
                raise ValueError(str(exc)) from None
            self.sailor.set_config(config)
        if rate is not None and float(rate) != self.rate_hz:
            self.rate_hz = float(rate)
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        if values or rate is not None:
            self.get_logger().info(f"parameters applied: {', '.join(sorted(changed))}")

    # ------------------------------------------------------------------ inputs
    def _on_heading(self, msg: HeadingCommand) -> None:
        self.latch.on_heading_cmd(msg.heading)

    def _on_imu(self, msg: Imu) -> None:
        att = imu_to_attitude(msg)
        stamp = from_stamp(msg.header.stamp)
        self.latch.on_imu(att.heading, att.yaw_rate, att.roll, stamp)
        if self.lockstep and self.last_t is None and not self._have_actuators:
            # The first step sets the controller's state from the servo feedback. A lockstep
            # simulator sends the feedback of a period before its IMU sample, but a
            # subscription still matching can drop it: this first tick then waits for the
            # period to be sent again (or, with no feedback at all, for the timer fallback
            # one period later), so the run does not depend on start-up timing.
            return
        if self.lockstep:
            self.inputs.schedule_tick(
                grid_time(stamp, self.rate_hz), self.last_t, 1.0 / self.rate_hz, self._compute
            )

    def _on_wind(self, msg: Wind) -> None:
        if msg.reference == Wind.REFERENCE_APPARENT:
            self.latch.on_wind(msg.angle, msg.speed)

    def _on_vel(self, msg: TwistStamped) -> None:
        self.latch.on_gps_vel(*twist_to_ned_velocity(msg), from_stamp(msg.header.stamp))

    def _on_actuators(self, msg: ActuatorState) -> None:
        self._have_actuators = True
        self.latch.on_actuators(msg.rudder_left, msg.rudder_right, msg.sail)

    def _on_health(self, msg: HealthStatus) -> None:
        blocked, safe, cog = health_to_inputs(msg)
        self.latch.on_blocked(blocked)
        self.latch.on_failsafe(safe, cog)

    # ------------------------------------------------------------------ ticks
    def _on_timer(self) -> None:
        # no control step for a while (no IMU): free reference cycles anyway
        self.gc.collect_if_idle(1.0)
        t = self.get_clock().now().nanoseconds * 1e-9
        # also in the COG fail-safe: a faulty IMU that still sends samples still triggers the
        # ticks (a second, ungated step per period would make runs differ); one that went
        # silent leaves the ticks to this fallback
        if not self.lockstep:
            self._compute(t)
            return
        # fallback: the trigger (IMU) for this tick is more than half a period late
        if self.last_t is None or t - self.last_t > 1.5 / self.rate_hz:
            if self.last_t is not None:
                self.get_logger().warning(
                    "imu/data overdue: steering with the last data", throttle_duration_sec=10.0
                )
            self._compute(t)

    def _compute(self, t: float) -> None:
        if not self.latch.ready:
            self.get_logger().warning("no IMU heading/yaw rate yet: not steering", throttle_duration_sec=10.0)
            return
        try:
            cmd = self.sailor.command(t, self.latch.inputs())
        except ControlError as exc:
            self.get_logger().warning(f"control step skipped: {exc}", throttle_duration_sec=5.0)
            return
        self.last_t = t
        stamp = to_stamp(t)
        # the command first (latency); the tuning record is only built after it is sent
        self.act_pub.publish(command_to_msg(cmd, stamp))
        self.status_pub.publish(status_to_msg(self.sailor.status(), stamp))
        self.ticks += 1
        self.gc.collect()

    def destroy_node(self) -> None:
        """Give garbage collection back to CPython (matters when nodes share a process)."""
        self.gc.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Console entry point ``sailor``."""
    raise SystemExit(spin_node(SailorNode, args))


if __name__ == "__main__":
    main()
