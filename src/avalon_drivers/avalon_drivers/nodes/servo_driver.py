"""servo_driver: rudders and sail on a Pololu Maestro (compact or Pololu protocol).

Subscribes ``control/actuators`` (avalon_msgs/ActuatorCommand, COMMAND QoS). Every
``1/rate_hz`` s it sends the three targets (set target 0x84), reads the three positions
(get position 0x90) and publishes ``actuators/state`` (avalon_msgs/ActuatorState, SENSOR)
from that feedback. With no command for ``command_timeout_s`` (node clock) it drives the
safe position instead: rudders centred, sail eased to ``sail_eased_rad`` on the side the
boom was; ``failsafe_active`` is then true.

Calibration per actuator (``rudder_left.*``, ``rudder_right.*``, ``sail.*``): ``channel``,
``center_us``, ``us_per_rad``, ``min_us``, ``max_us``, ``reversed`` (declared from
`core.maestro.CALIBRATION_PARAMS`, defaults `core.maestro.DEFAULT_CALIBRATIONS`). The port
reconnects with back-off; while it is down the measured angles are NaN.

Run: ``ros2 run avalon_drivers servo_driver --ros-args -p port:=/dev/ttyACM0``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus

from avalon_common.ros.conversions import from_stamp, to_stamp
from avalon_common.ros.diagnostics import status
from avalon_common.ros.node import AvalonNode, spin_node
from avalon_common.ros.qos import COMMAND, SENSOR
from avalon_msgs.msg import ActuatorCommand, ActuatorState

from ..core.backoff import DEFAULT_MAX_S, Backoff
from ..core.command_timeout import DEFAULT_SAIL_EASED_RAD, DEFAULT_TIMEOUT_S, CommandTimeout, ServoCommand
from ..core.maestro import (
    ACTUATORS,
    CALIBRATION_PARAMS,
    MaestroError,
    ServoCalibration,
    declare_calibration,
    decode_position,
    encode_get_position,
    encode_set_target,
)
from ..core.port import PortLike, open_port


class ServoDriver(AvalonNode):
    """Maestro servo driver with command timeout (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("servo_driver")
        fixed = "the port is opened at start-up"
        self.port_url = self.declare(
            "port", "/dev/ttyACM0", "pyserial URL of the Maestro command port", read_only=fixed
        )
        self.baudrate = self.declare(
            "baudrate", 115200, "serial baud rate (ignored on USB)", (300, 4_000_000), read_only=fixed
        )
        device = self.declare(
            "device_number",
            -1,
            "Pololu protocol device number, -1 = compact protocol",
            (-1, 127),
            read_only="the protocol is chosen with the port, at start-up",
        )
        self.device: int | None = None if device < 0 else device
        rate_hz = self.declare("rate_hz", 20.0, "command/feedback loop rate, Hz", (1.0, 200.0))
        self.read_timeout_s = self.declare(
            "read_timeout_s", 0.05, "wait for position replies, s", (0.001, 1.0)
        )
        reconnect_max = self.declare(
            "reconnect_max_s", DEFAULT_MAX_S, "longest wait between reconnects, s", (0.05, 60.0)
        )
        timeout_s = self.declare(
            "command_timeout_s",
            DEFAULT_TIMEOUT_S,
            "no command for this long -> safe position, s",
            (0.05, 60.0),
        )
        eased = self.declare(
            "sail_eased_rad",
            DEFAULT_SAIL_EASED_RAD,
            "boom angle of the safe position (magnitude), rad",
            (0.0, math.pi),
        )
        self.timeout = CommandTimeout(timeout_s, eased)
        self.cal: dict[str, ServoCalibration] = {
            name: declare_calibration(name, self.declare) for name in ACTUATORS
        }
        channels = [c.channel for c in self.cal.values()]
        if len(set(channels)) != len(channels):
            raise ValueError(f"actuator channels must differ, got {channels}")
        self.on_parameters(
            self._apply,
            [
                "rate_hz",
                "read_timeout_s",
                "reconnect_max_s",
                "command_timeout_s",
                "sail_eased_rad",
                *(f"{name}.{p.field}" for name in ACTUATORS for p in CALIBRATION_PARAMS),
            ],
        )
        self.backoff = Backoff(initial_s=min(0.1, reconnect_max), max_s=reconnect_max)
        self.port: PortLike | None = None
        self.stats: dict[str, Any] = {
            "connected": False,
            "connects": 0,
            "disconnects": 0,
            "short_replies": 0,
            "commands": 0,
            "last_error": "",
        }
        self.state_pub = self.create_publisher(ActuatorState, "actuators/state", SENSOR)
        self.create_subscription(ActuatorCommand, "control/actuators", self._on_command, COMMAND)
        self.rate_hz = rate_hz
        self.tick_timer = self.create_timer(1.0 / rate_hz, self._tick)
        self.diagnostics.hardware_id = self.port_url
        self.diagnostics.add(self._maestro_status)

    def _apply(self, changed: dict[str, Any]) -> None:
        """Check a calibration change in the core (channels apart, pulse limits), then apply."""
        cal = dict(self.cal)
        for name in ACTUATORS:
            fields = {k.split(".", 1)[1]: v for k, v in changed.items() if k.startswith(f"{name}.")}
            if fields:
                try:
                    cal[name] = dataclasses.replace(cal[name], **fields)
                except MaestroError as exc:
                    raise ValueError(f"{name}: {exc}") from None
        channels = [c.channel for c in cal.values()]
        if len(set(channels)) != len(channels):
            raise ValueError(f"actuator channels must differ, got {channels}")
        self.cal = cal
        if "read_timeout_s" in changed:
            self.read_timeout_s = float(changed["read_timeout_s"])
        if "reconnect_max_s" in changed:
            max_s = float(changed["reconnect_max_s"])
            self.backoff = Backoff(initial_s=min(0.1, max_s), max_s=max_s)
        if "rate_hz" in changed and float(changed["rate_hz"]) != self.rate_hz:
            self.rate_hz = float(changed["rate_hz"])
            self.destroy_timer(self.tick_timer)
            self.tick_timer = self.create_timer(1.0 / self.rate_hz, self._tick)
        if "command_timeout_s" in changed:
            self.timeout.timeout_s = float(changed["command_timeout_s"])
        if "sail_eased_rad" in changed:
            self.timeout.sail_eased_rad = float(changed["sail_eased_rad"])

    def _now_s(self) -> float:
        return from_stamp(self.get_clock().now().to_msg())

    def _on_command(self, msg: ActuatorCommand) -> None:
        self.stats["commands"] += 1
        self.timeout.command(self._now_s(), ServoCommand(msg.rudder_left, msg.rudder_right, msg.sail))

    def _ensure_port(self) -> bool:
        if self.port is not None:
            return True
        now = time.monotonic()
        if not self.backoff.ready(now):
            return False
        try:
            self.port = open_port(self.port_url, self.baudrate, self.read_timeout_s)
        except Exception as exc:  # noqa: BLE001 - OSError, SerialException...
            self.backoff.failure(now)
            if not self.stats["last_error"]:
                self.get_logger().warning(f"cannot open {self.port_url}: {exc}; retrying")
            self.stats["last_error"] = str(exc)
            return False
        self.backoff.success()
        self.stats["connected"] = True
        self.stats["connects"] += 1
        self.stats["last_error"] = ""
        self.get_logger().info(f"connected to {self.port_url}")
        return True

    def _drop(self, reason: str) -> None:
        port, self.port = self.port, None
        if port is not None:
            try:
                port.close()
            except Exception:  # noqa: BLE001 - closing a dead port may fail
                pass
        self.stats["connected"] = False
        self.stats["disconnects"] += 1
        self.stats["last_error"] = reason
        self.backoff.failure(time.monotonic())
        self.get_logger().warning(f"lost {self.port_url} ({reason}); reconnecting")

    def _transact(self, targets_qus: dict[str, int]) -> dict[str, float]:
        """Send targets, read positions; return measured angles (NaN on a missing reply)."""
        assert self.port is not None
        out = b"".join(encode_set_target(self.cal[n].channel, targets_qus[n], self.device) for n in ACTUATORS)
        out += b"".join(encode_get_position(self.cal[n].channel, self.device) for n in ACTUATORS)
        reset = getattr(self.port, "reset_input_buffer", None)
        if reset is not None:
            reset()  # a late reply from a timed-out cycle must not shift this one
        self.port.write(out)
        reply = b""
        deadline = time.monotonic() + self.read_timeout_s
        while len(reply) < 2 * len(ACTUATORS) and time.monotonic() < deadline:
            reply += self.port.read(2 * len(ACTUATORS) - len(reply))
        measured: dict[str, float] = {}
        for i, name in enumerate(ACTUATORS):
            chunk = reply[2 * i : 2 * i + 2]
            measured[name] = (
                self.cal[name].qus_to_angle(decode_position(chunk)) if len(chunk) == 2 else math.nan
            )
        if len(reply) < 2 * len(ACTUATORS):
            self.stats["short_replies"] += 1
        return measured

    def _tick(self) -> None:
        now = self._now_s()
        failsafe = self.timeout.timed_out(now)
        cmd = self.timeout.output(now)
        wanted = {"rudder_left": cmd.rudder_left, "rudder_right": cmd.rudder_right, "sail": cmd.sail}
        targets_qus = {n: self.cal[n].angle_to_qus(wanted[n]) for n in ACTUATORS}
        measured = {n: math.nan for n in ACTUATORS}
        if self._ensure_port():
            try:
                measured = self._transact(targets_qus)
            except Exception as exc:  # noqa: BLE001 - any port failure means reconnect
                self._drop(f"{type(exc).__name__}: {exc}")
        msg = ActuatorState()
        msg.header.stamp = to_stamp(now)
        msg.rudder_left, msg.rudder_right, msg.sail = (measured[n] for n in ACTUATORS)
        msg.rudder_left_target, msg.rudder_right_target, msg.sail_target = (
            self.cal[n].qus_to_angle(targets_qus[n]) for n in ACTUATORS
        )
        msg.failsafe_active = failsafe
        self.state_pub.publish(msg)

    def _maestro_status(self) -> DiagnosticStatus:
        """The ``maestro`` diagnostics task: port, command timeout, counters."""
        now = self._now_s()
        if not self.stats["connected"]:
            level, message = DiagnosticStatus.ERROR, f"disconnected: {self.stats['last_error']}"
        elif self.timeout.timed_out(now):
            level, message = DiagnosticStatus.WARN, "no command: safe position"
        else:
            level, message = DiagnosticStatus.OK, "commanding"
        return status(
            "maestro", level, message, {**self.stats, "failsafe_active": self.timeout.timed_out(now)}
        )

    def destroy_node(self) -> None:
        """Close the port."""
        if self.port is not None:
            try:
                self.port.close()
            except Exception:  # noqa: BLE001
                pass
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Console script entry point."""
    raise SystemExit(spin_node(ServoDriver, args))


if __name__ == "__main__":
    main()
