"""Command timeout for the servo driver: fall back to a safe position when commands stop.

Pure logic with a caller-supplied clock (ROS time in the node, plain numbers in tests).
The safe position is rudders centred (0 rad) and the sail eased to ``sail_eased_rad``
(boom out, |angle| in rad). The boom stays on the side it was on: the sign follows the
last commanded sail angle (starboard, i.e. positive, if none or zero), so a timeout does not
gybe the boom across.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: The servo driver's defaults: no command for this long -> safe position, s; its boom angle, rad.
DEFAULT_TIMEOUT_S = 1.0
DEFAULT_SAIL_EASED_RAD = 1.2


class CommandTimeoutError(ValueError):
    """Invalid command-timeout configuration."""


@dataclass(frozen=True, slots=True)
class ServoCommand:
    """Actuator angles in rad: rudders (+ turns the bow to starboard), sail (+ boom to starboard)."""

    rudder_left: float
    rudder_right: float
    sail: float


class CommandTimeout:
    """Pass commands through while fresh; return the safe position after ``timeout_s``.

    Args:
        timeout_s: seconds without a command before the safe position is used (> 0).
        sail_eased_rad: boom angle magnitude of the safe position, rad, in [0, pi].
    """

    def __init__(
        self, timeout_s: float = DEFAULT_TIMEOUT_S, sail_eased_rad: float = DEFAULT_SAIL_EASED_RAD
    ) -> None:
        if not timeout_s > 0.0:
            raise CommandTimeoutError(f"timeout_s must be > 0, got {timeout_s}")
        if not 0.0 <= sail_eased_rad <= math.pi:
            raise CommandTimeoutError(f"sail_eased_rad must be in [0, pi], got {sail_eased_rad}")
        self.timeout_s = float(timeout_s)
        self.sail_eased_rad = float(sail_eased_rad)
        self._last: ServoCommand | None = None
        self._t_last = -math.inf

    def command(self, t_s: float, cmd: ServoCommand) -> None:
        """Record ``cmd`` received at ``t_s`` (commands with NaN angles are ignored)."""
        if math.isnan(cmd.rudder_left) or math.isnan(cmd.rudder_right) or math.isnan(cmd.sail):
            return
        self._last = cmd
        self._t_last = float(t_s)

    @property
    def last_command_time(self) -> float:
        """Time of the last accepted command, -inf if none."""
        return self._t_last

    def timed_out(self, t_s: float) -> bool:
        """True if no command arrived within ``timeout_s`` before ``t_s`` (or none ever)."""
        return self._last is None or t_s - self._t_last > self.timeout_s

    def safe_command(self) -> ServoCommand:
        """The safe position (rudders centred, sail eased on the last side)."""
        side = -1.0 if self._last is not None and self._last.sail < 0.0 else 1.0
        return ServoCommand(0.0, 0.0, side * self.sail_eased_rad)

    def output(self, t_s: float) -> ServoCommand:
        """Command to send to the servos at time ``t_s``."""
        if self.timed_out(t_s):
            return self.safe_command()
        assert self._last is not None
        return self._last
