"""Plain, frozen records the simulator emits: sensor samples, AIS reports and events.

Every record carries ``stamp``, the simulation time in seconds at which it was produced.
The ROS simulator node converts each record type to its message on one topic; the
closed-loop runner hands the same records straight to the controller callback.

Conventions (docs/architecture.md): SI units, radians; compass angles in [0, 2*pi) clockwise
from north; relative angles in (-pi, pi], positive to starboard; unknown = NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

from avalon_common.core.ais import AisReport

NAN = math.nan


@dataclass(frozen=True)
class ActuatorCommand:
    """What the controller asks for, rad: rudder angles (+ turns bow to starboard) and the
    sail (boom angle from the centreline, + = boom to starboard)."""

    rudder_left: float = 0.0
    rudder_right: float = 0.0
    sail: float = 0.0


@dataclass(frozen=True)
class GpsFix:
    """A GPS position fix: WGS84 degrees, ``horizontal_std_m`` the 1-sigma position
    accuracy the receiver reports; ``valid`` False when the receiver has no fix."""

    stamp: float
    lat: float
    lon: float
    alt: float = 0.0
    horizontal_std_m: float = NAN
    valid: bool = True


@dataclass(frozen=True)
class GpsVel:
    """GPS velocity over ground: NED components (m/s) and the equivalent SOG (m/s) and
    COG (compass rad, [0, 2*pi); NaN below the receiver's speed threshold is not modelled)."""

    stamp: float
    vel_north: float
    vel_east: float
    sog: float
    cog: float


@dataclass(frozen=True)
class ImuSample:
    """IMU/AHRS output. ``heading`` compass rad [0, 2*pi); ``roll`` rad (+ = starboard side
    down, i.e. heel), ``pitch`` rad (+ = bow up); ``yaw_rate`` rad/s (+ = turning to
    starboard); ``accel_*`` specific force in the body frame FRD (x forward, y starboard,
    z down), m/s^2, so a boat at rest reads (0, 0, -9.81)."""

    stamp: float
    heading: float
    roll: float
    pitch: float
    yaw_rate: float
    accel_x: float
    accel_y: float
    accel_z: float


@dataclass(frozen=True)
class WindSample:
    """Apparent wind at the masthead vane: ``angle`` the direction it comes FROM relative
    to the bow, rad (-pi, pi], + = from starboard; ``speed`` m/s."""

    stamp: float
    angle: float
    speed: float


@dataclass(frozen=True)
class ActuatorStateSample:
    """Measured actuator angles (rad; rudders + = bow to starboard, sail = boom angle +
    = to starboard) and the commands the servos were following at ``stamp``."""

    stamp: float
    rudder_left: float
    rudder_right: float
    sail: float
    cmd_rudder_left: float
    cmd_rudder_right: float
    cmd_sail: float


@dataclass(frozen=True)
class FaultEvent:
    """A fault starting (``phase`` = "start") or ending ("end") at ``stamp``.

    For ``kind`` = "node_kill" the simulator cannot act itself: whoever runs it (the ROS
    simulator node / launcher) must kill the process named by ``target`` when it sees the
    "start" event. ``params`` is a read-only copy of the fault's parameters.
    """

    stamp: float
    fault_id: int
    kind: str
    target: str
    phase: str
    params: tuple[tuple[str, object], ...] = field(default_factory=tuple)


SensorEvent = Union[  # noqa: UP007 (a runtime alias)
    GpsFix, GpsVel, ImuSample, WindSample, ActuatorStateSample, AisReport, FaultEvent
]
"""Anything :meth:`Simulation.step` can return."""
