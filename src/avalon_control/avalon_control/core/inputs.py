"""Latest-value latch that turns a stream of sensor readings into :class:`SailorInputs`.

The sailor node calls the ``on_*`` methods from its subscriptions; the simulator's
closed-loop runner hands its records (``avalon_sim.core.samples``: IMU, wind, GPS velocity
and actuator state are used, the others ignored) to :meth:`InputLatch.feed`. Either way
:meth:`InputLatch.inputs` assembles the newest values; anything never received is NaN.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

from avalon_common.core.angles import wrap_2pi, wrap_pi

from .sailor import SailorInputs

if TYPE_CHECKING:
    from avalon_sim.core.samples import SensorEvent

NAN = math.nan


class InputLatch:
    """Holds the newest value of every sailor input (rad, rad/s, m/s)."""

    def __init__(self) -> None:
        self.heading_cmd = NAN
        self.heading = NAN
        self.yaw_rate = NAN
        self.heel = NAN
        self.aws = NAN
        self.awa = NAN
        self.vel_north = NAN
        self.vel_east = NAN
        self.rudder_left = NAN
        self.rudder_right = NAN
        self.sail = NAN
        self.blocked: dict[str, float] = {}
        self.yaw_rate_cmd = NAN
        self.stamp = NAN
        self.safe_mode = False
        self.cog_heading = False
        self.cog_min_speed_mps = 0.3
        self.cog_rate_filter_s = 2.0
        self._cog: tuple[float, float] | None = None  # (stamp, cog) of the last GPS velocity
        self._cog_rate = 0.0

    def on_heading_cmd(self, heading: float) -> None:
        """Desired heading, compass rad (NaN = hold)."""
        self.heading_cmd = heading

    def on_imu(self, heading: float, yaw_rate: float, roll: float, stamp: float = NAN) -> None:
        """IMU heading (compass rad), yaw rate (rad/s, + to starboard), roll (rad, + stbd down)."""
        self.heading, self.yaw_rate, self.heel = heading, yaw_rate, roll
        self.stamp = stamp

    def on_wind(self, angle: float, speed: float) -> None:
        """Apparent wind angle (rad, + from starboard) and speed (m/s)."""
        self.awa, self.aws = angle, speed

    def on_gps_vel(self, vel_north: float, vel_east: float, stamp: float = NAN) -> None:
        """Velocity over ground, NED m/s, at ``stamp`` s (for the COG-rate fallback)."""
        self.vel_north, self.vel_east = vel_north, vel_east
        if math.isnan(stamp) or math.hypot(vel_north, vel_east) < self.cog_min_speed_mps:
            self._cog = None
            return
        cog = wrap_2pi(math.atan2(vel_east, vel_north))
        if self._cog is not None and stamp > self._cog[0]:
            dt = stamp - self._cog[0]
            rate = wrap_pi(cog - self._cog[1]) / dt
            a = dt / (self.cog_rate_filter_s + dt) if self.cog_rate_filter_s > 0 else 1.0
            self._cog_rate += a * (rate - self._cog_rate)
        self._cog = (stamp, cog)

    def on_failsafe(self, safe_mode: bool, cog_heading: bool = False) -> None:
        """Health fail-safe: ``safe_mode`` (rudders centred, sail luffing) and
        ``cog_heading`` (IMU faulty: steer by the GPS course over ground and its rate)."""
        self.safe_mode = bool(safe_mode)
        self.cog_heading = bool(cog_heading)

    def on_actuators(self, rudder_left: float, rudder_right: float, sail: float) -> None:
        """Measured actuator angles, rad."""
        self.rudder_left, self.rudder_right, self.sail = rudder_left, rudder_right, sail

    def on_blocked(self, blocked: dict[str, float]) -> None:
        """Blocked rudders {"left"|"right": stuck angle rad} (empty = none blocked)."""
        self.blocked = dict(blocked)

    def feed(self, records: Iterable[SensorEvent]) -> None:
        """Absorb simulator records in order (GPS fixes, AIS and fault events are ignored)."""
        # Only closed-loop runs with the simulator feed records: its package is needed then.
        from avalon_sim.core.samples import ActuatorStateSample, GpsVel, ImuSample, WindSample

        for r in records:
            if isinstance(r, ImuSample):
                self.on_imu(r.heading, r.yaw_rate, r.roll, r.stamp)
            elif isinstance(r, WindSample):
                self.on_wind(r.angle, r.speed)
            elif isinstance(r, GpsVel):
                self.on_gps_vel(r.vel_north, r.vel_east, r.stamp)
            elif isinstance(r, ActuatorStateSample):
                self.on_actuators(r.rudder_left, r.rudder_right, r.sail)

    def inputs(self) -> SailorInputs:
        """The newest values as one SailorInputs (heading and yaw rate from the GPS course
        in the COG fail-safe, while the boat moves fast enough for a course)."""
        heading, yaw_rate = self.heading, self.yaw_rate
        if self.cog_heading and self._cog is not None:
            heading, yaw_rate = self._cog[1], self._cog_rate
        return SailorInputs(
            heading_cmd=self.heading_cmd,
            heading=heading,
            yaw_rate=yaw_rate,
            heel=self.heel,
            apparent_wind_speed=self.aws,
            apparent_wind_angle=self.awa,
            vel_north=self.vel_north,
            vel_east=self.vel_east,
            rudder_left_measured=self.rudder_left,
            rudder_right_measured=self.rudder_right,
            sail_measured=self.sail,
            blocked=dict(self.blocked),
            yaw_rate_cmd=self.yaw_rate_cmd,
            safe_mode=self.safe_mode,
        )

    @property
    def ready(self) -> bool:
        """True once heading and yaw rate are available (the minimum to steer)."""
        if self.cog_heading and self._cog is not None:
            return True
        return not (math.isnan(self.heading) or math.isnan(self.yaw_rate))
