"""Sailor core records <-> avalon_msgs (ActuatorCommand, ControllerStatus, HeadingCommand,
HealthStatus). The only place the sailor touches message types besides the node."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

from avalon_msgs.msg import ActuatorCommand, ControllerStatus, HeadingCommand, HealthStatus

from ..core.sailor import ActuatorCommand as CoreCommand
from ..core.sailor import ControllerStatus as CoreStatus

SOLVER = {
    "root": ControllerStatus.SOLVER_ROOT,
    "minimum": ControllerStatus.SOLVER_MINIMUM,
    "saturated": ControllerStatus.SOLVER_SATURATED,
    "none": ControllerStatus.SOLVER_NONE,
    "blocked": ControllerStatus.SOLVER_NONE,
}
POINT_OF_SAIL = {
    "in_irons": HeadingCommand.POINT_OF_SAIL_IN_IRONS,
    "close_hauled": HeadingCommand.POINT_OF_SAIL_CLOSE_HAULED,
    "beam_reach": HeadingCommand.POINT_OF_SAIL_BEAM_REACH,
    "broad_reach": HeadingCommand.POINT_OF_SAIL_BROAD_REACH,
    "running": HeadingCommand.POINT_OF_SAIL_RUNNING,
}
RUDDER_SIDE = {HealthStatus.RUDDER_LEFT: "left", HealthStatus.RUDDER_RIGHT: "right"}


def command_to_msg(cmd: CoreCommand, stamp: Time) -> ActuatorCommand:
    """Core actuator command (rad) -> avalon_msgs/ActuatorCommand."""
    msg = ActuatorCommand()
    msg.header.stamp = stamp
    msg.rudder_left, msg.rudder_right, msg.sail = (
        float(cmd.rudder_left),
        float(cmd.rudder_right),
        float(cmd.sail),
    )
    return msg


def status_to_msg(s: CoreStatus, stamp: Time) -> ControllerStatus:
    """Core ControllerStatus -> avalon_msgs/ControllerStatus (solver_residual = model moment
    at the inverted angle minus the desired torque)."""
    msg = ControllerStatus()
    msg.header.stamp = stamp
    msg.rudder_mode = (
        ControllerStatus.RUDDER_MODE_HEADING_PID
        if s.mode == "heading_pid"
        else ControllerStatus.RUDDER_MODE_YAW_RATE_CASCADE
    )
    msg.desired_heading = float(s.heading_cmd_corrected)
    msg.heading = float(s.heading)
    msg.heading_error = float(s.heading_error)
    msg.desired_yaw_rate = float(s.yaw_rate_desired)
    msg.yaw_rate = float(s.yaw_rate_measured)
    msg.desired_torque = float(s.torque_desired)
    msg.solver_case = SOLVER.get(s.solver_case, ControllerStatus.SOLVER_NONE)
    msg.solver_iterations = int(s.solver_iterations)
    msg.solver_evaluations = int(s.solver_calls)
    msg.solver_residual = float(s.solver_residual)
    msg.rudder_left = float(s.rudder_left_cmd)
    msg.rudder_right = float(s.rudder_right_cmd)
    msg.sail = float(s.sail_cmd)
    msg.alpha_sail = float(s.alpha_sail)
    msg.apparent_wind_angle = float(s.apparent_wind_angle)
    msg.leeway_correction = float(s.leeway_correction)
    msg.point_of_sail = POINT_OF_SAIL.get(s.point_of_sail, HeadingCommand.POINT_OF_SAIL_CLOSE_HAULED)
    msg.blocked_rudder_compensation = bool(s.blocked_rudder)
    msg.heading_lf = float(s.heading_lf)
    msg.yaw_rate_lf = float(s.yaw_rate_lf)
    msg.wave_frequency = float(s.wave_frequency)
    return msg


def health_to_inputs(msg: HealthStatus) -> tuple[dict[str, float], bool, bool]:
    """HealthStatus -> (blocked {side: angle rad}, safe_mode, cog_heading)."""
    blocked: dict[str, float] = {}
    if msg.rudder_blocked and math.isfinite(msg.blocked_rudder_angle):
        side = RUDDER_SIDE.get(msg.blocked_rudder)
        if side is not None:
            blocked[side] = float(msg.blocked_rudder_angle)
    return (
        blocked,
        msg.failsafe == HealthStatus.FAILSAFE_SAFE_SAIL,
        msg.failsafe == HealthStatus.FAILSAFE_IMU_COG_HEADING,
    )
