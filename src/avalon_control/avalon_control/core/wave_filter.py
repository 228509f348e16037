"""Wave filter: the low-frequency (LF) heading and yaw rate the autopilot should steer, separated
from the wave-frequency (WF) yaw motion it should not chase.

Follows the Kalman-filter wave filter of Fossen, *Handbook of Marine Craft Hydrodynamics and
Motion Control* (Wiley 2011; 2nd ed. 2021), ch. 11 "State estimators and wave filtering"
(the heading autopilot's Kalman filter with a 2nd-order linear wave model), with two changes:

* the LF yaw acceleration is not a Nomoto model but the shared boat model's yaw acceleration
  (:func:`avalon_common.core.model.derivatives` at the LF estimate with the measured
  actuators and the estimated wind, computed by the caller), plus a slowly varying bias
  state for what the model misses (weather helm, a wrong sail moment);
* the wave encounter frequency is estimated on line from the IMU alone (the sailor knows
  neither the wave period nor its direction): the half-periods between the zero crossings
  (with hysteresis) of the WF yaw rate, i.e. the measured yaw rate minus the predicted LF
  one, low-passed. Half-periods outside ``[omega_min, omega_max]`` (noise crossings, a tack)
  are ignored.

States ``x = [psi, r, b, psi_w, r_w]``: LF heading (rad), LF yaw rate (rad/s), yaw
acceleration bias (rad/s^2), WF heading (rad), WF yaw rate (rad/s)::

    psi' = r,  r' = a_model + b + w_r,  b' = w_b
    psi_w' = r_w,  r_w' = -omega_e^2 psi_w - 2 lambda omega_e r_w + K_w w_w

with ``K_w^2 = 4 lambda omega_e sigma_w^2`` so that the stationary WF yaw-rate standard
deviation is ``sigma_w`` (``wave_yaw_rate_std_rps``). Measurements: IMU heading
``psi + psi_w`` and IMU yaw rate ``r + r_w``. The discrete transition of the wave block is
exact (damped oscillator), the process noise is integrated to first order in dt.

Angles in rad (compass, [0, 2pi) for the heading output), rates in rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avalon_common.core.angles import wrap_2pi, wrap_pi

from .errors import ControlConfigError

DEG = math.pi / 180.0
WAVE_FILTER_MODES = ("none", "kalman")
#: A step longer than this (s) is a gap, not a step: the estimate restarts from the next
#: measurement. The prediction over a long step is meaningless, and one of 1e9 s (a node
#: switching from sim time to wall time) overflowed the covariance.
MAX_STEP_S = 1.0


@dataclass(frozen=True)
class WaveFilterConfig:
    """Wave filter settings (rad, rad/s, rad/s^2, s).

    Attributes:
        mode: "none" (the controller sees the IMU) or "kalman" (not "off": YAML reads that as false).
        lf_accel_std_rps2: process noise of the LF yaw acceleration, rad/s^2 per sqrt(s):
            the LF bandwidth (larger = the LF estimate follows the IMU faster).
        bias_std_rps2: random-walk intensity of the yaw-acceleration bias, rad/s^2 per sqrt(s).
        wave_yaw_rate_std_rps: expected standard deviation of the WF yaw rate, rad/s.
        wave_damping: relative damping lambda of the 2nd-order wave model (0 < lambda < 1).
        heading_noise_rad: IMU heading noise, rad (standard deviation).
        yaw_rate_noise_rps: IMU yaw-rate noise, rad/s (standard deviation).
        omega_initial_rps: encounter frequency before the first estimate, rad/s.
        omega_min_rps, omega_max_rps: range of encounter frequencies accepted, rad/s.
        omega_filter_s: time constant of the encounter-frequency estimate, s.
        omega_hysteresis_rps: WF yaw rate must swing past +-this for a zero crossing, rad/s.
    """

    mode: str = "kalman"
    lf_accel_std_rps2: float = 0.003
    bias_std_rps2: float = 0.002
    wave_yaw_rate_std_rps: float = 5.0 * DEG
    wave_damping: float = 0.1
    heading_noise_rad: float = 0.5 * DEG
    yaw_rate_noise_rps: float = 0.3 * DEG
    omega_initial_rps: float = 1.5
    omega_min_rps: float = 0.3
    omega_max_rps: float = 4.0
    omega_filter_s: float = 20.0
    omega_hysteresis_rps: float = 0.6 * DEG

    def __post_init__(self) -> None:
        if self.mode not in WAVE_FILTER_MODES:
            raise ControlConfigError(f"wave_filter mode {self.mode!r} not one of {WAVE_FILTER_MODES}")
        positive = (
            "lf_accel_std_rps2",
            "bias_std_rps2",
            "wave_yaw_rate_std_rps",
            "heading_noise_rad",
            "yaw_rate_noise_rps",
            "omega_initial_rps",
            "omega_min_rps",
            "omega_max_rps",
            "omega_filter_s",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ControlConfigError(f"wave_filter {name} must be > 0")
        if not 0.0 < self.wave_damping < 1.0:
            raise ControlConfigError("wave_filter wave_damping must lie in (0, 1)")
        if not self.omega_min_rps < self.omega_max_rps:
            raise ControlConfigError("wave_filter omega_min_rps must be < omega_max_rps")
        if self.omega_hysteresis_rps < 0.0:
            raise ControlConfigError("wave_filter omega_hysteresis_rps must be >= 0")


@dataclass(frozen=True)
class WaveEstimate:
    """One step's estimate: LF heading (compass rad), LF yaw rate (rad/s), WF heading (rad),
    WF yaw rate (rad/s), encounter frequency (rad/s), yaw-acceleration bias (rad/s^2), RMS
    of the WF yaw rate over the last ``omega_filter_s`` (rad/s, exponential window)."""

    heading: float
    yaw_rate: float
    wave_heading: float
    wave_yaw_rate: float
    omega_e: float
    bias: float
    wave_yaw_rate_rms: float = 0.0

    def steered(self, passthrough: float) -> tuple[float, float]:
        """(heading compass rad, yaw rate rad/s) the controller steers: the LF motion plus
        ``passthrough`` (0..1) times the WF motion."""
        return (
            wrap_2pi(self.heading + passthrough * self.wave_heading),
            self.yaw_rate + passthrough * self.wave_yaw_rate,
        )


def wave_transition(omega: float, damping: float, dt: float) -> np.ndarray:
    """Exact 2x2 transition over ``dt`` s of ``x'' + 2 damping omega x' + omega^2 x = 0``
    (state [x, x']), for 0 < damping < 1 and omega > 0 rad/s."""
    sigma = damping * omega
    wd = omega * math.sqrt(1.0 - damping * damping)
    e = math.exp(-sigma * dt)
    c, s = math.cos(wd * dt), math.sin(wd * dt)
    return e * np.array([[c + sigma / wd * s, s / wd], [-omega * omega / wd * s, c - sigma / wd * s]])


class EncounterFrequency:
    """On-line wave encounter frequency (rad/s) from the zero crossings of a WF signal.

    A crossing counts when the signal swings from below ``-hysteresis`` to above
    ``+hysteresis`` or back; each half-period between crossings gives ``pi / T_half``, which
    is low-passed with time constant ``tau_s`` when it lies in ``[omega_min, omega_max]``.
    """

    def __init__(self, config: WaveFilterConfig) -> None:
        self.config = config
        self.omega = config.omega_initial_rps
        self._sign = 0
        self._t_cross: float | None = None
        self.crossings = 0

    def reset(self) -> None:
        """Back to the initial frequency, no crossing seen."""
        self.omega = self.config.omega_initial_rps
        self._sign = 0
        self._t_cross = None
        self.crossings = 0

    def update(self, t: float, signal: float) -> float:
        """Feed one sample of the WF signal at time ``t`` s; returns the estimate, rad/s."""
        cfg = self.config
        h = cfg.omega_hysteresis_rps
        sign = 1 if signal > h else (-1 if signal < -h else 0)
        if sign != 0 and sign != self._sign:
            if self._sign != 0 and self._t_cross is not None:
                half = t - self._t_cross
                if half > 0.0:
                    w = math.pi / half
                    if cfg.omega_min_rps <= w <= cfg.omega_max_rps:
                        self.omega += half / (cfg.omega_filter_s + half) * (w - self.omega)
                        self.crossings += 1
            self._sign = sign
            self._t_cross = t
        self.omega = min(max(self.omega, cfg.omega_min_rps), cfg.omega_max_rps)
        return self.omega


class WaveFilter:
    """Kalman wave filter (module docstring); ``update`` once per control step."""

    def __init__(self, config: WaveFilterConfig = WaveFilterConfig()) -> None:
        self.config = config
        self.frequency = EncounterFrequency(config)
        self._x: np.ndarray | None = None
        self._p = np.zeros((5, 5))
        self._t = 0.0
        self.last: WaveEstimate | None = None
        # factor on lf_accel_std_rps2 (the rudder shaping's response sets it)
        self.bandwidth_scale = 1.0
        self._wave_ms = 0.0  # mean square of the WF yaw rate, (rad/s)^2

    def set_config(self, config: WaveFilterConfig) -> None:
        """New settings from the next step on (the estimate is kept)."""
        self.config = config
        self.frequency.config = config

    def reset(self) -> None:
        """Forget the estimate; the next measurement initialises it."""
        self._x = None
        self._t = 0.0
        self._wave_ms = 0.0
        self.frequency.reset()
        self.last = None

    def _initialise(self, heading: float, yaw_rate: float) -> None:
        cfg = self.config
        self._x = np.array([heading, yaw_rate, 0.0, 0.0, 0.0])
        self._p = np.diag(
            [
                cfg.heading_noise_rad**2 + (2.0 * DEG) ** 2,
                cfg.yaw_rate_noise_rps**2 + cfg.wave_yaw_rate_std_rps**2,
                (10.0 * cfg.bias_std_rps2) ** 2,
                (2.0 * DEG) ** 2,
                cfg.wave_yaw_rate_std_rps**2,
            ]
        )

    def update(self, dt: float, heading: float, yaw_rate: float, yaw_accel_model: float) -> WaveEstimate:
        """One step of ``dt`` s with the IMU heading (compass rad) and yaw rate (rad/s) and the
        model's LF yaw acceleration (rad/s^2, NaN = 0): predict, then correct. Returns the
        estimate after the correction."""
        if self._x is not None and not 0.0 < dt <= MAX_STEP_S:
            self.reset()
        if self._x is None:
            self._initialise(heading, yaw_rate)
            self._t = 0.0
        else:
            self._t += dt
            self._predict(dt, 0.0 if math.isnan(yaw_accel_model) else yaw_accel_model)
            assert self._x is not None
            # the WF yaw rate seen by the frequency tracker: IMU minus the predicted LF rate
            self.frequency.update(self._t, yaw_rate - self._x[1])
            self._correct(heading, yaw_rate)
            assert self._x is not None
            a = dt / (self.config.omega_filter_s + dt)
            self._wave_ms += a * (float(self._x[4]) ** 2 - self._wave_ms)
        x = self._x
        assert x is not None
        est = WaveEstimate(
            wrap_2pi(float(x[0])),
            float(x[1]),
            float(x[3]),
            float(x[4]),
            self.frequency.omega,
            float(x[2]),
            math.sqrt(self._wave_ms),
        )
        self.last = est
        return est

    def _predict(self, dt: float, accel: float) -> None:
        cfg = self.config
        x = self._x
        assert x is not None
        omega = self.frequency.omega
        f = np.eye(5)
        f[0, 1] = dt
        f[0, 2] = 0.5 * dt * dt
        f[1, 2] = dt
        f[3:5, 3:5] = wave_transition(omega, cfg.wave_damping, dt)
        x = f @ x
        x[0] += 0.5 * dt * dt * accel
        x[1] += dt * accel
        self._x = x
        lf_std = cfg.lf_accel_std_rps2 * self.bandwidth_scale
        kw2 = 4.0 * cfg.wave_damping * omega * cfg.wave_yaw_rate_std_rps**2
        p = f @ self._p @ f.T
        p[1, 1] += lf_std * lf_std * dt
        p[2, 2] += cfg.bias_std_rps2 * cfg.bias_std_rps2 * dt
        p[4, 4] += kw2 * dt
        self._p = p

    def _correct(self, heading: float, yaw_rate: float) -> None:
        # H = [[1, 0, 0, 1, 0], [0, 1, 0, 0, 1]]: P H^T is two column sums and the
        # innovation covariance a 2x2 inverted in closed form (numpy's solve costs more here
        # than the whole update)
        cfg = self.config
        x = self._x
        assert x is not None
        p = self._p
        c1 = p[:, 0] + p[:, 3]
        c2 = p[:, 1] + p[:, 4]
        s11 = float(c1[0] + c1[3]) + cfg.heading_noise_rad**2
        s12 = float(c2[0] + c2[3])
        s21 = float(c1[1] + c1[4])
        s22 = float(c2[1] + c2[4]) + cfg.yaw_rate_noise_rps**2
        det = s11 * s22 - s12 * s21
        i11, i12, i21, i22 = s22 / det, -s12 / det, -s21 / det, s11 / det
        k1 = c1 * i11 + c2 * i21
        k2 = c1 * i12 + c2 * i22
        e1 = wrap_pi(heading - float(x[0]) - float(x[3]))
        e2 = yaw_rate - float(x[1]) - float(x[4])
        x = x + k1 * e1 + k2 * e2
        x[0] = wrap_2pi(float(x[0]))
        self._x = x
        p = p - np.outer(k1, c1) - np.outer(k2, c2)
        self._p = 0.5 * (p + p.T)
