"""Environment: true wind with gusts and scripted shifts, current and regular waves.

Wind gusts are two independent Ornstein-Uhlenbeck processes, one on the speed offset (m/s)
and one on the direction offset (rad), each with a stationary standard deviation and a
correlation time. They are advanced by the exact OU transition on a fixed time grid
(``grid_dt_s``, default 0.1 s) and linearly interpolated in between, so the wind a seed
produces does not depend on the physics step or on how often it is queried.

Scripted shifts add a speed and/or direction change from a given time, either as a step
(``ramp_s`` = 0) or as a linear ramp over ``ramp_s``. Shifts accumulate.

Current (speed, compass direction it flows TOWARDS) and waves (height, period, compass
direction they travel TOWARDS) are constant. The model's ``Environment`` carries them to
the force computation; :meth:`EnvironmentModel.wave_slope` gives the local sea-surface
slope the IMU model uses for wave-induced roll and pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from avalon_common.core.angles import wrap_2pi
from avalon_common.core.model import Environment
from avalon_common.core.weather import WeatherField

from ._rng import NormalBuffer
from .errors import EnvironmentConfigError

G = 9.81  # m/s^2, as the model uses for the wave dispersion relation


@dataclass(frozen=True)
class GustConfig:
    """Ornstein-Uhlenbeck gusts. ``speed_std`` m/s and ``dir_std`` rad are the stationary
    standard deviations; ``speed_tau_s`` / ``dir_tau_s`` the correlation times (s).
    A std of 0 disables that process."""

    speed_std: float = 0.0
    speed_tau_s: float = 10.0
    dir_std: float = 0.0
    dir_tau_s: float = 30.0


@dataclass(frozen=True)
class WindShift:
    """A scripted change from time ``t_s``: ``speed_delta`` m/s and ``dir_delta`` rad
    (+ = veer, clockwise), as a step (``ramp_s`` = 0) or a linear ramp over ``ramp_s``."""

    t_s: float
    speed_delta: float = 0.0
    dir_delta: float = 0.0
    ramp_s: float = 0.0


@dataclass(frozen=True)
class WindConfig:
    """Mean true wind: ``speed`` m/s, ``dir`` compass rad the wind comes FROM."""

    speed: float = 0.0
    dir: float = 0.0
    gusts: GustConfig = field(default_factory=GustConfig)
    shifts: tuple[WindShift, ...] = ()


@dataclass(frozen=True)
class CurrentConfig:
    """Homogeneous current: ``speed`` m/s, ``dir`` compass rad it flows TOWARDS."""

    speed: float = 0.0
    dir: float = 0.0


@dataclass(frozen=True)
class WaveConfig:
    """Regular waves: ``height`` m (crest to trough), ``period`` s (0 = no waves), ``dir``
    compass rad they travel TOWARDS."""

    height: float = 0.0
    period: float = 0.0
    dir: float = 0.0


@dataclass(frozen=True)
class FieldSource:
    """A weather field (``avalon_common.core.weather.WeatherField``: GRIB or analytic) as
    the mean wind or current, sampled at the boat's position at POSIX time
    ``start_time_s`` + sim time, at most every ``update_s`` of sim time (a forecast
    changes over hours and kilometres; between updates the value is held)."""

    field: WeatherField
    start_time_s: float
    update_s: float = 1.0


@dataclass(frozen=True)
class EnvironmentConfig:
    """Everything the environment needs; ``grid_dt_s`` is the gust process time step.
    ``wind_field`` / ``current_field``: a weather field replaces the constant mean wind /
    current (gusts, shifts and waves stay on top)."""

    wind: WindConfig = field(default_factory=WindConfig)
    current: CurrentConfig = field(default_factory=CurrentConfig)
    waves: WaveConfig = field(default_factory=WaveConfig)
    grid_dt_s: float = 0.1
    wind_field: FieldSource | None = None
    current_field: FieldSource | None = None


@dataclass(frozen=True)
class EnvironmentSnapshot:
    """The environment at time ``t`` (s). Field names match the model's ``Environment``;
    ``gust_speed`` (m/s) and ``gust_dir`` (rad) are the stochastic parts already included
    in ``true_wind_speed`` / ``true_wind_dir``."""

    t: float
    true_wind_speed: float
    true_wind_dir: float
    current_speed: float
    current_dir: float
    wave_height: float
    wave_period: float
    wave_dir: float
    gust_speed: float
    gust_dir: float

    def to_model(self) -> Environment:
        """The same values as an ``avalon_common.core.model.Environment``."""
        return Environment(
            true_wind_speed=self.true_wind_speed,
            true_wind_dir=self.true_wind_dir,
            current_speed=self.current_speed,
            current_dir=self.current_dir,
            wave_height=self.wave_height,
            wave_period=self.wave_period,
            wave_dir=self.wave_dir,
        )


def _check(cfg: EnvironmentConfig) -> None:
    g = cfg.wind.gusts
    checks = [
        (cfg.wind.speed >= 0.0, "wind speed must be >= 0"),
        (g.speed_std >= 0.0 and g.dir_std >= 0.0, "gust std must be >= 0"),
        (g.speed_tau_s > 0.0 and g.dir_tau_s > 0.0, "gust correlation time must be > 0"),
        (cfg.current.speed >= 0.0, "current speed must be >= 0"),
        (cfg.waves.height >= 0.0 and cfg.waves.period >= 0.0, "wave height/period must be >= 0"),
        (cfg.grid_dt_s > 0.0, "grid_dt_s must be > 0"),
    ]
    for ok, msg in checks:
        if not ok:
            raise EnvironmentConfigError(msg)
    for s in cfg.wind.shifts:
        if s.ramp_s < 0.0:
            raise EnvironmentConfigError(f"wind shift at t={s.t_s} s: ramp_s must be >= 0")


class _OU:
    """Exact discretisation of dx = -x/tau dt + sigma*sqrt(2/tau) dW on a fixed grid."""

    __slots__ = ("a", "b", "x")

    def __init__(self, std: float, tau: float, dt: float, x0: float) -> None:
        self.a = math.exp(-dt / tau)
        self.b = std * math.sqrt(1.0 - self.a * self.a)
        self.x = x0

    def advance(self, z: float) -> float:
        self.x = self.a * self.x + self.b * z
        return self.x


class EnvironmentModel:
    """Time-varying environment driven by a seeded generator.

    Query with non-decreasing times (the simulation does); a time earlier than the current
    gust grid interval raises :class:`EnvironmentConfigError`. The gust processes start from a
    draw of their stationary distribution, so statistics hold from t = 0.
    """

    def __init__(self, cfg: EnvironmentConfig, rng: np.random.Generator) -> None:
        _check(cfg)
        self.cfg = cfg
        g = cfg.wind.gusts
        self._dt = cfg.grid_dt_s
        # separate buffers so speed and direction draws never interleave differently
        self._zs = NormalBuffer(np.random.Generator(np.random.PCG64(rng.integers(2**63))))
        self._zd = NormalBuffer(np.random.Generator(np.random.PCG64(rng.integers(2**63))))
        self._ou_s = _OU(g.speed_std, g.speed_tau_s, self._dt, g.speed_std * self._zs.next())
        self._ou_d = _OU(g.dir_std, g.dir_tau_s, self._dt, g.dir_std * self._zd.next())
        self._k = 0  # grid index of the left end of the current interval
        self._s0, self._d0 = self._ou_s.x, self._ou_d.x
        self._s1, self._d1 = self._ou_s.advance(self._zs.next()), self._ou_d.advance(self._zd.next())
        self._shifts = tuple(sorted(cfg.wind.shifts, key=lambda s: s.t_s))
        w = cfg.waves
        self._wave_k = (4.0 * math.pi**2 / (G * w.period**2)) if w.period > 0.0 else 0.0
        self._wave_w = (2.0 * math.pi / w.period) if w.period > 0.0 else 0.0
        self._init_fields()

    # --- weather fields (wind and current at the boat's position and time) ---------------

    def _init_fields(self) -> None:
        self.has_field = self.cfg.wind_field is not None or self.cfg.current_field is not None
        self._lat = self._lon = math.nan
        self._next_field_t = -math.inf
        self._field_wind = (self.cfg.wind.speed, self.cfg.wind.dir)
        self._field_current = (self.cfg.current.speed, self.cfg.current.dir)

    def needs_position(self, t: float) -> bool:
        """True when a weather field will be sampled at ``t``: call :meth:`set_position` first."""
        return self.has_field and t >= self._next_field_t

    def set_position(self, lat_deg: float, lon_deg: float) -> None:
        """The boat's WGS84 position (degrees), where the weather fields are sampled."""
        self._lat, self._lon = float(lat_deg), float(lon_deg)

    def _update_fields(self, t: float) -> None:
        from avalon_common.core.weather import speed_dir_from, speed_dir_towards

        if math.isnan(self._lat):
            raise EnvironmentConfigError("a weather field needs the boat's position (set_position)")
        wf, cf = self.cfg.wind_field, self.cfg.current_field
        for src in (wf, cf):
            if src is not None:
                self._next_field_t = t + src.update_s
        if wf is not None:
            s, d = speed_dir_from(*wf.field.wind(self._lat, self._lon, wf.start_time_s + t))
            self._field_wind = (float(s), float(d))
        if cf is not None:
            s, d = speed_dir_towards(*cf.field.current(self._lat, self._lon, cf.start_time_s + t))
            self._field_current = (float(s), float(d))

    def gusts(self, t: float) -> tuple[float, float]:
        """(speed offset m/s, direction offset rad) of the gust processes at ``t`` s."""
        if t < self._k * self._dt - 1e-9:
            raise EnvironmentConfigError(
                f"environment queried at t={t} s, before its state at {self._k * self._dt} s"
            )
        while t > (self._k + 1) * self._dt:
            self._k += 1
            self._s0, self._d0 = self._s1, self._d1
            self._s1 = self._ou_s.advance(self._zs.next())
            self._d1 = self._ou_d.advance(self._zd.next())
        f = t / self._dt - self._k
        f = 0.0 if f < 0.0 else f
        return self._s0 + f * (self._s1 - self._s0), self._d0 + f * (self._d1 - self._d0)

    def shift(self, t: float) -> tuple[float, float]:
        """Summed scripted (speed m/s, direction rad) change in effect at ``t`` s."""
        ds = dd = 0.0
        for s in self._shifts:
            if t < s.t_s:
                break
            frac = 1.0 if s.ramp_s <= 0.0 else min(1.0, (t - s.t_s) / s.ramp_s)
            ds += frac * s.speed_delta
            dd += frac * s.dir_delta
        return ds, dd

    def wind_at(self, t: float) -> tuple[float, float, float, float]:
        """True wind at ``t`` s: (speed m/s, compass direction FROM rad, gust speed part
        m/s, gust direction part rad) -- the hot-path form of :meth:`at`."""
        gs, gd = self.gusts(t)
        ds = dd = 0.0
        if self._shifts and t >= self._shifts[0].t_s:
            ds, dd = self.shift(t)
        if self.has_field and t >= self._next_field_t:
            self._update_fields(t)
        mean_speed, mean_dir = self._field_wind
        speed = mean_speed + ds + gs
        return (speed if speed > 0.0 else 0.0), wrap_2pi(mean_dir + dd + gd), gs, gd

    def snapshot(self, t: float, wind: tuple[float, float, float, float]) -> EnvironmentSnapshot:
        """An :class:`EnvironmentSnapshot` at ``t`` from a :meth:`wind_at` result."""
        (c_speed, c_dir), wv = self._field_current, self.cfg.waves
        return EnvironmentSnapshot(
            t=t,
            true_wind_speed=wind[0],
            true_wind_dir=wind[1],
            current_speed=c_speed,
            current_dir=c_dir,
            wave_height=wv.height,
            wave_period=wv.period,
            wave_dir=wv.dir,
            gust_speed=wind[2],
            gust_dir=wind[3],
        )

    def at(self, t: float) -> EnvironmentSnapshot:
        """The environment at time ``t`` s (see :class:`EnvironmentSnapshot`)."""
        return self.snapshot(t, self.wind_at(t))

    def model_environment(self, wind: tuple[float, float, float, float]) -> Environment:
        """An ``avalon_common.core.model.Environment`` for a :meth:`wind_at` result."""
        from avalon_common.core.model import Environment

        (c_speed, c_dir), wv = self._field_current, self.cfg.waves
        return Environment(wind[0], wind[1], c_speed, c_dir, wv.height, wv.period, wv.dir)

    def current_ned(self) -> tuple[float, float]:
        """Current velocity over ground, (north, east) m/s (a field's: at the last sample)."""
        c_speed, c_dir = self._field_current
        return c_speed * math.cos(c_dir), c_speed * math.sin(c_dir)

    def wave_elevation(self, x: float, y: float, t: float) -> float:
        """Sea surface height above mean level (m, up) at NED (x, y) m, time t s (eq. 11)."""
        wv = self.cfg.waves
        if self._wave_k == 0.0 or wv.height == 0.0:
            return 0.0
        x0 = x * math.cos(wv.dir) + y * math.sin(wv.dir)
        return 0.5 * wv.height * math.cos(self._wave_k * x0 - self._wave_w * t)

    def wave_slope(self, x: float, y: float, t: float) -> tuple[float, float]:
        """Gradient of the sea surface height (dimensionless, rise per metre) towards
        (north, east) at NED (x, y), time t (eq. 12 resolved along the wave direction)."""
        wv = self.cfg.waves
        if self._wave_k == 0.0 or wv.height == 0.0:
            return 0.0, 0.0
        x0 = x * math.cos(wv.dir) + y * math.sin(wv.dir)
        s = -0.5 * self._wave_k * wv.height * math.sin(self._wave_k * x0 - self._wave_w * t)
        return s * math.cos(wv.dir), s * math.sin(wv.dir)
