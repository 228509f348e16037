"""Sensor and servo models: realistic rates, white noise, biases; all seeded.

Each sensor samples the ground truth on its own schedule: the first sample at ``phase_s``
(default one period) and then every ``1/rate_hz`` seconds, at the first physics tick at or
after the scheduled time (so the mean rate is exact even when the period is not a multiple
of the physics step; stamps are tick times). Noise is Gaussian and white unless stated;
biases are constant offsets from the configuration. GPS position error also has a
first-order Gauss-Markov component (slowly wandering offset, as real receivers show).

Servos follow their command with a first-order lag (time constant ``tau_s``) whose speed is
limited to ``rate_max`` rad/s, within +-``limit`` rad.

The sample records are defined in :mod:`avalon_sim.core.samples` and re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from avalon_common.core.angles import wrap_2pi, wrap_pi

from ._rng import NormalBuffer
from .errors import SensorConfigError
from .samples import (
    ActuatorCommand,
    ActuatorStateSample,
    AisReport,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    SensorEvent,
    WindSample,
)

__all__ = [
    "ActuatorCommand",
    "ActuatorStateSample",
    "AisReport",
    "FaultEvent",
    "GpsFix",
    "GpsVel",
    "ImuSample",
    "SensorEvent",
    "WindSample",
    "GpsConfig",
    "ImuConfig",
    "WindSensorConfig",
    "ActuatorSensorConfig",
    "SensorsConfig",
    "ServoConfig",
    "ServosConfig",
    "Servo",
    "GpsFixSensor",
    "GpsVelSensor",
    "ImuSensor",
    "WindSensor",
    "ActuatorSensor",
]


class Geodetic(Protocol):
    """What the GPS model needs from the local frame (avalon_common.core.geodesy.LocalFrame)."""

    def to_geodetic(self, x_north_m: float, y_east_m: float) -> tuple[float, float]: ...


# ---------------------------------------------------------------------------- configuration


@dataclass(frozen=True)
class GpsConfig:
    """GPS receiver. Rates Hz; ``pos_noise_m`` white and ``pos_bias_m`` Gauss-Markov
    (correlation ``pos_bias_tau_s``) 1-sigma per horizontal axis, m; ``vel_noise_mps``
    white 1-sigma per NED axis, m/s."""

    fix_rate_hz: float = 5.0
    vel_rate_hz: float = 5.0
    fix_phase_s: float = math.nan  # NaN = one period
    vel_phase_s: float = math.nan
    pos_noise_m: float = 1.0
    pos_bias_m: float = 1.5
    pos_bias_tau_s: float = 300.0
    vel_noise_mps: float = 0.05


@dataclass(frozen=True)
class ImuConfig:
    """IMU/AHRS. 1-sigma white noise and constant biases: angles rad, yaw rate rad/s,
    accelerations m/s^2."""

    rate_hz: float = 10.0
    phase_s: float = math.nan
    heading_noise: float = math.radians(0.5)
    heading_bias: float = 0.0
    roll_noise: float = math.radians(0.3)
    pitch_noise: float = math.radians(0.3)
    yaw_rate_noise: float = math.radians(0.3)
    yaw_rate_bias: float = 0.0
    accel_noise: float = 0.05
    accel_bias: float = 0.0


@dataclass(frozen=True)
class WindSensorConfig:
    """Masthead wind vane/anemometer: angle noise/bias rad, speed noise m/s, speed gain
    (calibration factor, 1 = perfect)."""

    rate_hz: float = 4.0
    phase_s: float = math.nan
    angle_noise: float = math.radians(3.0)
    angle_bias: float = 0.0
    speed_noise: float = 0.2
    speed_gain: float = 1.0


@dataclass(frozen=True)
class ActuatorSensorConfig:
    """Angle feedback of the rudder and sail servos: white noise rad."""

    rate_hz: float = 10.0
    phase_s: float = math.nan
    angle_noise: float = math.radians(0.2)


@dataclass(frozen=True)
class SensorsConfig:
    """All sensor configurations of a run."""

    gps: GpsConfig = field(default_factory=GpsConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)
    wind: WindSensorConfig = field(default_factory=WindSensorConfig)
    actuators: ActuatorSensorConfig = field(default_factory=ActuatorSensorConfig)


@dataclass(frozen=True)
class ServoConfig:
    """One servo: first-order lag ``tau_s`` (s, 0 = none), slew limit ``rate_max`` rad/s,
    travel +-``limit`` rad."""

    tau_s: float = 0.1
    rate_max: float = math.radians(60.0)
    limit: float = math.radians(30.0)


@dataclass(frozen=True)
class ServosConfig:
    """The two rudder servos share ``rudder``; the sail winch/rig motor is ``sail``."""

    rudder: ServoConfig = field(default_factory=ServoConfig)
    sail: ServoConfig = field(
        default_factory=lambda: ServoConfig(tau_s=0.3, rate_max=math.radians(20.0), limit=math.radians(90.0))
    )


def _check_rate(name: str, rate_hz: float) -> None:
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise SensorConfigError(f"{name}: rate must be a positive number of Hz, got {rate_hz!r}")


def _check_nonneg(name: str, **values: float) -> None:
    for k, v in values.items():
        if not (math.isfinite(v) and v >= 0.0):
            raise SensorConfigError(f"{name}.{k}: must be a finite number >= 0, got {v!r}")


# ---------------------------------------------------------------------------- scheduling


class _Schedule:
    """Periodic sample times: first at ``phase`` (NaN = one period), then every period."""

    __slots__ = ("period", "next_t")

    def __init__(self, name: str, rate_hz: float, phase_s: float) -> None:
        _check_rate(name, rate_hz)
        self.period = 1.0 / rate_hz
        self.next_t = self.period if math.isnan(phase_s) else phase_s
        if self.next_t < 0.0:
            raise SensorConfigError(f"{name}: phase must be >= 0 s, got {phase_s!r}")

    def due(self, t: float) -> bool:
        """True (and the schedule moves on) when a sample is due at tick time ``t``."""
        if t + 1e-9 >= self.next_t:
            self.next_t += self.period
            # after a long gap (a paused sim) do not burst: skip missed slots
            if self.next_t < t:
                self.next_t = t + self.period
            return True
        return False


# ---------------------------------------------------------------------------- sensors


class GpsFixSensor:
    """GPS position: truth NED (x, y) m -> noisy WGS84 fix through the local frame."""

    def __init__(self, cfg: GpsConfig, frame: Geodetic, rng: np.random.Generator) -> None:
        _check_nonneg(
            "gps", pos_noise_m=cfg.pos_noise_m, pos_bias_m=cfg.pos_bias_m, vel_noise_mps=cfg.vel_noise_mps
        )
        if not cfg.pos_bias_tau_s > 0.0:
            raise SensorConfigError(f"gps.pos_bias_tau_s: must be > 0, got {cfg.pos_bias_tau_s!r}")
        self.cfg = cfg
        self.schedule = _Schedule("gps.fix", cfg.fix_rate_hz, cfg.fix_phase_s)
        self._frame = frame
        self._z = NormalBuffer(rng)
        self._a = math.exp(-self.schedule.period / cfg.pos_bias_tau_s)
        self._b = cfg.pos_bias_m * math.sqrt(1.0 - self._a * self._a)
        self.bias_n = cfg.pos_bias_m * self._z.next()
        self.bias_e = cfg.pos_bias_m * self._z.next()
        self._std = math.hypot(cfg.pos_noise_m, cfg.pos_bias_m)

    def measure(self, t: float, x: float, y: float) -> GpsFix:
        """A fix at ``t`` for a boat at NED (x, y) m."""
        z = self._z
        self.bias_n = self._a * self.bias_n + self._b * z.next()
        self.bias_e = self._a * self.bias_e + self._b * z.next()
        n = self.cfg.pos_noise_m
        lat, lon = self._frame.to_geodetic(x + self.bias_n + n * z.next(), y + self.bias_e + n * z.next())
        return GpsFix(stamp=t, lat=lat, lon=lon, alt=0.0, horizontal_std_m=self._std, valid=True)


class GpsVelSensor:
    """GPS velocity over ground: truth NED velocity -> noisy components, SOG and COG."""

    def __init__(self, cfg: GpsConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.schedule = _Schedule("gps.vel", cfg.vel_rate_hz, cfg.vel_phase_s)
        self._z = NormalBuffer(rng)

    def measure(self, t: float, vel_north: float, vel_east: float) -> GpsVel:
        """A velocity sample at ``t`` for true ground velocity (north, east) m/s."""
        s = self.cfg.vel_noise_mps
        vn = vel_north + s * self._z.next()
        ve = vel_east + s * self._z.next()
        return GpsVel(
            stamp=t, vel_north=vn, vel_east=ve, sog=math.hypot(vn, ve), cog=wrap_2pi(math.atan2(ve, vn))
        )


class ImuSensor:
    """IMU/AHRS: true attitude, yaw rate and specific force -> noisy, biased sample."""

    def __init__(self, cfg: ImuConfig, rng: np.random.Generator) -> None:
        _check_nonneg(
            "imu",
            heading_noise=cfg.heading_noise,
            roll_noise=cfg.roll_noise,
            pitch_noise=cfg.pitch_noise,
            yaw_rate_noise=cfg.yaw_rate_noise,
            accel_noise=cfg.accel_noise,
        )
        self.cfg = cfg
        self.schedule = _Schedule("imu", cfg.rate_hz, cfg.phase_s)
        self._z = NormalBuffer(rng)

    def measure(
        self,
        t: float,
        heading: float,
        roll: float,
        pitch: float,
        yaw_rate: float,
        fx: float,
        fy: float,
        fz: float,
    ) -> ImuSample:
        """A sample at ``t``: heading compass rad, roll/pitch rad, yaw rate rad/s, specific
        force (fx, fy, fz) m/s^2 in body FRD."""
        c, z = self.cfg, self._z
        return ImuSample(
            stamp=t,
            heading=wrap_2pi(heading + c.heading_bias + c.heading_noise * z.next()),
            roll=roll + c.roll_noise * z.next(),
            pitch=pitch + c.pitch_noise * z.next(),
            yaw_rate=yaw_rate + c.yaw_rate_bias + c.yaw_rate_noise * z.next(),
            accel_x=fx + c.accel_bias + c.accel_noise * z.next(),
            accel_y=fy + c.accel_bias + c.accel_noise * z.next(),
            accel_z=fz + c.accel_bias + c.accel_noise * z.next(),
        )


class WindSensor:
    """Masthead apparent wind: true apparent (angle, speed) -> noisy, biased sample."""

    def __init__(self, cfg: WindSensorConfig, rng: np.random.Generator) -> None:
        _check_nonneg(
            "wind", angle_noise=cfg.angle_noise, speed_noise=cfg.speed_noise, speed_gain=cfg.speed_gain
        )
        self.cfg = cfg
        self.schedule = _Schedule("wind", cfg.rate_hz, cfg.phase_s)
        self._z = NormalBuffer(rng)

    def measure(self, t: float, angle: float, speed: float) -> WindSample:
        """A sample at ``t`` for apparent wind from ``angle`` rad (rel. bow, + starboard)
        at ``speed`` m/s. The measured speed is clipped at 0."""
        c, z = self.cfg, self._z
        s = c.speed_gain * speed + c.speed_noise * z.next()
        return WindSample(
            stamp=t,
            angle=wrap_pi(angle + c.angle_bias + c.angle_noise * z.next()),
            speed=s if s > 0.0 else 0.0,
        )


class ActuatorSensor:
    """Angle feedback of both rudders and the sail."""

    def __init__(self, cfg: ActuatorSensorConfig, rng: np.random.Generator) -> None:
        _check_nonneg("actuators", angle_noise=cfg.angle_noise)
        self.cfg = cfg
        self.schedule = _Schedule("actuators", cfg.rate_hz, cfg.phase_s)
        self._z = NormalBuffer(rng)

    def measure(
        self, t: float, rudder_left: float, rudder_right: float, sail: float, cmd: ActuatorCommand
    ) -> ActuatorStateSample:
        """A sample at ``t`` of the actual angles (rad) plus the commands being followed."""
        n, z = self.cfg.angle_noise, self._z
        return ActuatorStateSample(
            stamp=t,
            rudder_left=rudder_left + n * z.next(),
            rudder_right=rudder_right + n * z.next(),
            sail=wrap_pi(sail + n * z.next()),
            cmd_rudder_left=cmd.rudder_left,
            cmd_rudder_right=cmd.rudder_right,
            cmd_sail=cmd.sail,
        )


# ---------------------------------------------------------------------------- servos


class Servo:
    """First-order lag with a slew-rate limit and travel limits.

    ``update(cmd, dt)`` moves the angle by the exact first-order step towards the clipped
    command, ``(cmd - angle) * (1 - exp(-dt/tau))``, limited to ``rate_max * dt``.
    ``hold(angle)`` pins the output (a blocked rudder) until the next unblocked update.
    """

    __slots__ = ("cfg", "angle", "_gain", "_max_step", "_dt")

    def __init__(self, cfg: ServoConfig, angle0: float = 0.0) -> None:
        _check_nonneg("servo", tau_s=cfg.tau_s, rate_max=cfg.rate_max, limit=cfg.limit)
        self.cfg = cfg
        self.angle = min(max(angle0, -cfg.limit), cfg.limit)
        self._dt = -1.0
        self._gain = 1.0
        self._max_step = 0.0

    def update(self, cmd: float, dt: float) -> float:
        """Advance ``dt`` s following command ``cmd`` rad; returns the new angle (rad).
        A NaN command holds the current angle."""
        if dt != self._dt:  # cache per-dt constants; dt is fixed in a run
            self._dt = dt
            self._gain = 1.0 - math.exp(-dt / self.cfg.tau_s) if self.cfg.tau_s > 0.0 else 1.0
            self._max_step = self.cfg.rate_max * dt
        if cmd != cmd:  # NaN
            return self.angle
        lim = self.cfg.limit
        target = lim if cmd > lim else (-lim if cmd < -lim else cmd)
        step = (target - self.angle) * self._gain
        m = self._max_step
        self.angle += m if step > m else (-m if step < -m else step)
        return self.angle

    def hold(self, angle: float) -> float:
        """Pin the output at ``angle`` rad (not clipped: a net can bend a rudder anywhere)."""
        self.angle = angle
        return angle
