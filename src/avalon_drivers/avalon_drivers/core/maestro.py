"""Pololu Maestro servo controller: compact protocol, calibration and a pure emulator.

Protocol (Pololu Maestro user's guide, "Serial servo commands"), targets and positions in
quarter-microseconds (qus, 6000 = 1500 us):

- set target (compact): ``0x84, channel, target & 0x7F, (target >> 7) & 0x7F``;
- get position (compact): ``0x90, channel`` -> 2 bytes, little endian, qus;
- set speed ``0x87`` / set acceleration ``0x89`` (same 7-bit low/high data layout),
  get moving state ``0x93`` -> 1 byte, get errors ``0xA1`` -> 2 bytes, go home ``0xA2``;
- Pololu protocol: ``0xAA, device, command & 0x7F, data...`` (same commands).

A target of 0 means "stop sending pulses" on a real Maestro.

`ServoCalibration` maps servo angle (rad, the actuator convention of the contracts:
positive rudder turns the bow to starboard, positive sail = boom to starboard) to pulse
width: ``us = center_us + s * angle * us_per_rad`` with ``s = -1`` if reversed, clamped to
``[min_us, max_us]``.

`MaestroEmulator` is bytes in -> bytes out (no I/O, no clock of its own): the simulator
puts it behind a pty for hardware-in-the-loop and calls `advance` with its own time step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

CMD_SET_TARGET = 0x84
CMD_SET_SPEED = 0x87
CMD_SET_ACCELERATION = 0x89
CMD_GET_POSITION = 0x90
CMD_GET_MOVING_STATE = 0x93
CMD_GET_ERRORS = 0xA1
CMD_GO_HOME = 0xA2
POLOLU_START = 0xAA
#: Default Pololu protocol device number.
DEFAULT_DEVICE = 12
#: Largest channel number of the biggest Maestro (Mini Maestro 24).
MAX_CHANNEL = 23
#: Largest 14-bit value the protocol can carry.
MAX_VALUE = 0x3FFF
#: Maestro serial protocol error bit (as returned by get errors).
ERROR_SERIAL_PROTOCOL = 1 << 4
#: Data bytes following each command byte.
COMMAND_DATA_LEN: dict[int, int] = {
    CMD_SET_TARGET: 3,
    CMD_SET_SPEED: 3,
    CMD_SET_ACCELERATION: 3,
    CMD_GET_POSITION: 1,
    CMD_GET_MOVING_STATE: 0,
    CMD_GET_ERRORS: 0,
    CMD_GO_HOME: 0,
}


class MaestroError(ValueError):
    """Invalid Maestro command argument, calibration or response."""


def us_to_qus(us: float) -> int:
    """Pulse width in microseconds -> protocol quarter-microseconds (rounded)."""
    return int(round(us * 4.0))


def qus_to_us(qus: int) -> float:
    """Protocol quarter-microseconds -> microseconds."""
    return qus / 4.0


def _check_channel(channel: int) -> None:
    if not 0 <= channel <= MAX_CHANNEL:
        raise MaestroError(f"Maestro channel {channel} out of range 0..{MAX_CHANNEL}")


def _frame(command: int, data: bytes, device: int | None) -> bytes:
    if device is None:
        return bytes([command]) + data
    if not 0 <= device <= 127:
        raise MaestroError(f"Maestro device number {device} out of range 0..127")
    return bytes([POLOLU_START, device, command & 0x7F]) + data


def _value_cmd(command: int, channel: int, value: int, device: int | None) -> bytes:
    _check_channel(channel)
    value = int(value)
    if not 0 <= value <= MAX_VALUE:
        raise MaestroError(f"Maestro value {value} out of 14-bit range 0..{MAX_VALUE}")
    return _frame(command, bytes([channel, value & 0x7F, (value >> 7) & 0x7F]), device)


def encode_set_target(channel: int, target_qus: int, device: int | None = None) -> bytes:
    """Set-target command for ``channel`` to ``target_qus`` quarter-us (0 = pulses off).

    ``device`` None gives the compact protocol, else the Pololu protocol for that device.
    """
    return _value_cmd(CMD_SET_TARGET, channel, target_qus, device)


def encode_set_speed(channel: int, speed: int, device: int | None = None) -> bytes:
    """Set-speed command: ``speed`` in (0.25 us)/(10 ms) units, 0 = unlimited."""
    return _value_cmd(CMD_SET_SPEED, channel, speed, device)


def encode_set_acceleration(channel: int, accel: int, device: int | None = None) -> bytes:
    """Set-acceleration command (0.25 us)/(10 ms)/(80 ms) units, 0..255, 0 = unlimited."""
    return _value_cmd(CMD_SET_ACCELERATION, channel, accel, device)


def encode_get_position(channel: int, device: int | None = None) -> bytes:
    """Get-position command for ``channel``; the reply is 2 bytes (`decode_position`)."""
    _check_channel(channel)
    return _frame(CMD_GET_POSITION, bytes([channel]), device)


def encode_get_errors(device: int | None = None) -> bytes:
    """Get-errors command; the reply is 2 bytes, little endian error bits."""
    return _frame(CMD_GET_ERRORS, b"", device)


def decode_position(reply: bytes) -> int:
    """Quarter-microseconds from a 2-byte get-position reply (little endian)."""
    if len(reply) != 2:
        raise MaestroError(f"Maestro position reply must be 2 bytes, got {len(reply)}")
    return reply[0] | (reply[1] << 8)


@dataclass(frozen=True)
class ServoCalibration:
    """Linear angle <-> pulse-width map of one channel.

    Args:
        channel: Maestro channel 0..23.
        center_us: pulse width at angle 0, us.
        us_per_rad: pulse-width change per radian, us/rad (> 0).
        min_us, max_us: hard limits of the pulse width, us.
        reversed: True if increasing pulse width gives a negative angle.
    """

    channel: int
    center_us: float = 1500.0
    us_per_rad: float = 1000.0 / math.pi * 2.0  # +-500 us for +-pi/4
    min_us: float = 1000.0
    max_us: float = 2000.0
    reversed: bool = False

    def __post_init__(self) -> None:
        _check_channel(self.channel)
        if not self.us_per_rad > 0.0:
            raise MaestroError(f"us_per_rad must be > 0, got {self.us_per_rad}")
        if not 0.0 < self.min_us < self.max_us <= MAX_VALUE / 4.0:
            raise MaestroError(
                f"need 0 < min_us < max_us <= {MAX_VALUE / 4.0}, got {self.min_us}, {self.max_us}"
            )
        if not self.min_us <= self.center_us <= self.max_us:
            raise MaestroError(f"center_us {self.center_us} outside [{self.min_us}, {self.max_us}]")

    @property
    def sign(self) -> float:
        """-1.0 if reversed else 1.0."""
        return -1.0 if self.reversed else 1.0

    def angle_to_us(self, angle_rad: float) -> float:
        """Pulse width in us for ``angle_rad``, clamped to the limits (NaN -> center)."""
        if math.isnan(angle_rad):
            return self.center_us
        us = self.center_us + self.sign * angle_rad * self.us_per_rad
        return min(self.max_us, max(self.min_us, us))

    def us_to_angle(self, us: float) -> float:
        """Angle in rad for a pulse width in us (not clamped: reports what the servo does)."""
        return self.sign * (us - self.center_us) / self.us_per_rad

    def angle_to_qus(self, angle_rad: float) -> int:
        """Protocol target (quarter-us) for ``angle_rad``, clamped."""
        return us_to_qus(self.angle_to_us(angle_rad))

    def qus_to_angle(self, qus: int) -> float:
        """Angle in rad for a protocol position in quarter-us."""
        return self.us_to_angle(qus_to_us(qus))

    @property
    def angle_limits(self) -> tuple[float, float]:
        """(lowest, highest) reachable angle, rad."""
        a, b = self.us_to_angle(self.min_us), self.us_to_angle(self.max_us)
        return (min(a, b), max(a, b))


#: Default channels and calibrations of the servo driver (and of the simulator's emulated
#: Maestro in HIL): rudders +-0.55 rad over 1000..2000 us, sail (boom) +-pi/2.
DEFAULT_CALIBRATIONS: dict[str, ServoCalibration] = {
    "rudder_left": ServoCalibration(channel=0, center_us=1500.0, us_per_rad=900.0),
    "rudder_right": ServoCalibration(channel=1, center_us=1500.0, us_per_rad=900.0),
    "sail": ServoCalibration(channel=2, center_us=1500.0, us_per_rad=1000.0 / math.pi),
}
#: The actuators, in the order of the ActuatorCommand/ActuatorState fields.
ACTUATORS: tuple[str, ...] = tuple(DEFAULT_CALIBRATIONS)

ParamValue = int | float | bool
#: ``declare(name, default, description, value_range)`` -> the value in force (a node's
#: parameter declaration, or anything else that supplies values).
Declare = Callable[[str, ParamValue, str, tuple[float, float] | None], ParamValue]


@dataclass(frozen=True)
class CalibrationParam:
    """One calibration parameter ``<actuator>.<field>``: its ServoCalibration field, a
    description (unit included) and its allowed range (None for the bool)."""

    field: str
    description: str
    value_range: tuple[float, float] | None


_PULSE_RANGE_US = (100.0, 4000.0)
#: The calibration parameters of each actuator, as the servo driver and the simulator's
#: emulated Maestro both declare them.
CALIBRATION_PARAMS: tuple[CalibrationParam, ...] = (
    CalibrationParam("channel", "Maestro channel", (0, MAX_CHANNEL)),
    CalibrationParam("center_us", "pulse at 0 rad, us", _PULSE_RANGE_US),
    CalibrationParam("us_per_rad", "us per rad", (1.0, 10000.0)),
    CalibrationParam("min_us", "lowest pulse, us", _PULSE_RANGE_US),
    CalibrationParam("max_us", "highest pulse, us", _PULSE_RANGE_US),
    CalibrationParam("reversed", "angle sign reversed", None),
)


def declare_calibration(name: str, declare: Declare) -> ServoCalibration:
    """``name``'s calibration from the parameters of :data:`CALIBRATION_PARAMS`, declared
    through ``declare`` with the defaults of :data:`DEFAULT_CALIBRATIONS`.

    Raises MaestroError naming the actuator for an inconsistent calibration.
    """
    default = DEFAULT_CALIBRATIONS[name]
    v = {
        p.field: declare(
            f"{name}.{p.field}", getattr(default, p.field), f"{name}: {p.description}", p.value_range
        )
        for p in CALIBRATION_PARAMS
    }
    try:
        return ServoCalibration(
            channel=int(v["channel"]),
            center_us=float(v["center_us"]),
            us_per_rad=float(v["us_per_rad"]),
            min_us=float(v["min_us"]),
            max_us=float(v["max_us"]),
            reversed=bool(v["reversed"]),
        )
    except MaestroError as exc:
        raise MaestroError(f"{name}: {exc}") from None


@dataclass
class _Channel:
    position_qus: float
    target_qus: int
    speed: int = 0  # (0.25 us)/(10 ms); 0 = use the emulator's default rate


@dataclass
class MaestroEmulator:
    """A Maestro on the far end of a serial line, as a pure state machine.

    `feed` parses command bytes (compact and Pololu protocol) and returns the reply bytes;
    `advance` moves every position toward its target at the channel's speed (set-speed
    command) or ``rate_us_per_s`` when that is 0. Targets are clamped to
    ``[min_us, max_us]`` like a Maestro's channel limits (0 = off stays 0, position kept).
    A command byte interrupting an incomplete command, or a data byte with no command,
    sets the serial-protocol error bit and is otherwise dropped, like the real device.
    """

    channels: int = 6
    rate_us_per_s: float = 2000.0
    home_us: float = 1500.0
    min_us: float = 500.0
    max_us: float = 2500.0
    device: int = DEFAULT_DEVICE
    errors: int = 0
    _state: list[_Channel] = field(default_factory=list, repr=False)
    _buf: bytearray = field(default_factory=bytearray, repr=False)
    _pololu: int = field(default=0, repr=False)  # 1: 0xAA seen, 2: device number seen
    _other_device: bool = field(default=False, repr=False)
    _ignore: bool = field(default=False, repr=False)
    _command: int | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not 1 <= self.channels <= MAX_CHANNEL + 1:
            raise MaestroError(f"emulator channels must be 1..{MAX_CHANNEL + 1}, got {self.channels}")
        home = us_to_qus(self.home_us)
        self._state = [_Channel(float(home), home) for _ in range(self.channels)]

    # --- inspection -----------------------------------------------------------------
    def target_us(self, channel: int) -> float:
        """Current target of ``channel`` in us (0 = off)."""
        return qus_to_us(self._state[channel].target_qus)

    def position_us(self, channel: int) -> float:
        """Current (emulated) position of ``channel`` in us."""
        return self._state[channel].position_qus / 4.0

    def set_position_us(self, channel: int, us: float) -> None:
        """Set the position ``channel`` reports (us), e.g. the angle a simulated servo
        really has in hardware-in-the-loop; `advance` moves on from there."""
        _check_channel(channel)
        if channel >= self.channels:
            raise MaestroError(f"emulator has {self.channels} channels, got channel {channel}")
        self._state[channel].position_qus = float(min(MAX_VALUE, max(0.0, us * 4.0)))

    # --- dynamics -------------------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        """Move positions toward targets for ``dt_s`` seconds (rate limited)."""
        if dt_s <= 0.0:
            return
        for ch in self._state:
            if ch.target_qus == 0:
                continue
            rate_qus_s = ch.speed * 100.0 if ch.speed else self.rate_us_per_s * 4.0
            step = rate_qus_s * dt_s
            delta = ch.target_qus - ch.position_qus
            if abs(delta) <= step:
                ch.position_qus = float(ch.target_qus)
            else:
                ch.position_qus += math.copysign(step, delta)

    # --- protocol -------------------------------------------------------------------
    def feed(self, data: bytes) -> bytes:
        """Consume command bytes, return the replies they ask for (possibly empty)."""
        reply = bytearray()
        for byte in data:
            if self._pololu == 1:  # expecting the device number
                self._pololu = 0
                if not byte & 0x80:
                    self._other_device = byte != self.device
                    self._pololu = 2
                    continue
                self.errors |= ERROR_SERIAL_PROTOCOL
            elif self._pololu == 2:  # expecting the command with its top bit cleared
                self._pololu = 0
                if not byte & 0x80:
                    self._start(byte | 0x80, self._other_device, reply)
                    continue
                self.errors |= ERROR_SERIAL_PROTOCOL
            if byte & 0x80:
                if self._command is not None:
                    self.errors |= ERROR_SERIAL_PROTOCOL  # previous command cut short
                    self._command = None
                if byte == POLOLU_START:
                    self._pololu = 1
                else:
                    self._start(byte, False, reply)
                continue
            if self._command is None:
                self.errors |= ERROR_SERIAL_PROTOCOL  # data byte without a command
                continue
            self._buf.append(byte)
            self._maybe_execute(reply)
        return bytes(reply)

    def _start(self, command: int, ignore: bool, reply: bytearray) -> None:
        if command not in COMMAND_DATA_LEN:
            self.errors |= ERROR_SERIAL_PROTOCOL
            self._command = None
            return
        self._command, self._ignore, self._buf = command, ignore, bytearray()
        self._maybe_execute(reply)

    def _maybe_execute(self, reply: bytearray) -> None:
        command = self._command
        if command is None or len(self._buf) < COMMAND_DATA_LEN[command]:
            return
        if not self._ignore:  # Pololu-protocol commands for another device are skipped
            reply += self._execute(command, bytes(self._buf))
        self._command, self._buf = None, bytearray()

    def _execute(self, command: int, data: bytes) -> bytes:
        if command == CMD_GET_ERRORS:
            errors, self.errors = self.errors, 0
            return bytes([errors & 0xFF, (errors >> 8) & 0xFF])
        if command == CMD_GET_MOVING_STATE:
            moving = any(ch.target_qus and ch.position_qus != ch.target_qus for ch in self._state)
            return b"\x01" if moving else b"\x00"
        if command == CMD_GO_HOME:
            home = us_to_qus(self.home_us)
            for ch in self._state:
                ch.target_qus = home
            return b""
        channel = data[0]
        if channel >= self.channels:
            self.errors |= ERROR_SERIAL_PROTOCOL
            return b""
        ch = self._state[channel]
        if command == CMD_GET_POSITION:
            pos = int(round(ch.position_qus))
            return bytes([pos & 0xFF, (pos >> 8) & 0xFF])
        value = data[1] | (data[2] << 7)
        if command == CMD_SET_TARGET:
            if value != 0:
                value = min(us_to_qus(self.max_us), max(us_to_qus(self.min_us), value))
            ch.target_qus = value
        elif command == CMD_SET_SPEED:
            ch.speed = value
        return b""
