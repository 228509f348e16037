"""The health monitor's parameters: one table (name, default, description, range) that the
ROS node declares, and the builder that turns their values into a :class:`MonitorConfig`.

The defaults are those of the core's configuration classes (the table names them, it does
not retype them), so the defaults build ``MonitorConfig()``. Every parameter applies at run
time (:meth:`~.monitor.HealthMonitor.reconfigure`).

The string-list parameters (``sensors``, ``expected_nodes``, ``critical_nodes``) are not in
the table: they are arrays, passed to :func:`monitor_config` as sequences.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .blocked_rudder import BlockedRudderConfig
from .common import HealthError
from .failsafe import FailsafeConfig
from .heartbeats import HeartbeatConfig
from .limit_cycle import LimitCycleConfig
from .monitor import MonitorConfig
from .sensor_checks import GpsCheckConfig, ImuCheckConfig, WindCheckConfig
from .stability import SWAY_SOURCES, StabilityConfig

ParamValue = bool | int | float | str


@dataclass(frozen=True)
class ParamSpec:
    """One flat parameter: its name, default (its type is the parameter's), a description
    with the unit, and the allowed range for numbers (None: no range)."""

    name: str
    default: ParamValue
    description: str
    value_range: tuple[float, float] | None = None


# the defaults are the core's: one place each
_S = StabilityConfig()
_L = LimitCycleConfig()
_H = HeartbeatConfig()
_G = GpsCheckConfig()
_I = ImuCheckConfig()
_W = WindCheckConfig()
_R = BlockedRudderConfig()
_F = FailsafeConfig()
#: The heartbeat timeout the default counter gives at the default tick rate, s.
_DEFAULT_RATE_HZ = 10.0
_HEARTBEAT_TIMEOUT_S = _H.initial_count / _DEFAULT_RATE_HZ

#: Every scalar parameter of the health monitor node, in declaration order.
PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "rate_hz", _DEFAULT_RATE_HZ, "monitor tick rate, Hz (heartbeat counters count ticks)", (0.5, 100.0)
    ),
    # heartbeats and restarts
    ParamSpec(
        "heartbeat_timeout_s",
        _HEARTBEAT_TIMEOUT_S,
        "silence after which a node is not running, s (2 missed 2 Hz beats)",
        (0.1, 60.0),
    ),
    ParamSpec("restart_enabled", _H.restart_enabled, "ask the launcher to restart dead nodes"),
    ParamSpec(
        "restart_grace_s", _H.restart_grace_s, "wait for a heartbeat after a restart request, s", (0.1, 600.0)
    ),
    ParamSpec(
        "restart_backoff_s", _H.backoff_initial_s, "first back-off after a failed restart, s", (0.01, 600.0)
    ),
    ParamSpec("restart_backoff_max_s", _H.backoff_max_s, "largest back-off, s", (0.01, 3600.0)),
    ParamSpec("max_restart_failures", _H.max_failures, "failures before escalating to ERROR", (1, 1000)),
    ParamSpec(
        "restart_stable_s", _H.stable_s, "alive this long after a restart = recovered, s", (0.0, 3600.0)
    ),
    # sensor checks
    ParamSpec("gps_max_speed_mps", _G.max_speed_mps, "fastest the boat can move, m/s", (0.1, 100.0)),
    ParamSpec(
        "gps_assumed_std_m",
        _G.assumed_std_m,
        "fix 1-sigma when NavSatFix carries no covariance, m",
        (0.01, 100.0),
    ),
    ParamSpec(
        "gps_identical_is_fault",
        _G.identical_is_fault,
        "bitwise repeated fixes are a freeze (receiver always noisy)",
    ),
    ParamSpec("imu_max_yaw_rate_rad_s", _I.max_yaw_rate_rad_s, "fastest yaw, rad/s", (0.01, 20.0)),
    ParamSpec(
        "imu_identical_is_fault",
        _I.identical_is_fault,
        "bitwise repeated IMU samples are a freeze (gyro always noisy)",
    ),
    ParamSpec(
        "wind_identical_is_fault",
        _W.identical_is_fault,
        "bitwise repeated wind samples are a freeze (false for real, damped instruments)",
    ),
    ParamSpec("freeze_window_s", _G.freeze_window_s, "freeze window, s", (0.1, 600.0)),
    ParamSpec("stale_periods", _G.stale_periods, "stale after this many expected periods", (1.0, 100.0)),
    # yaw-rate stability (eq. 26-28)
    ParamSpec(
        "stability_threshold_rad_s",
        _S.threshold_rad_s,
        "e_SI threshold, rad/s (nominal 0.6 m sea: max 0.056 over 3 h)",
        (1e-4, 10.0),
    ),
    ParamSpec("stability_window_s", _S.window_s, "e_SI window, s", (0.1, 600.0)),
    ParamSpec(
        "stability_surge_gate_mps2",
        _S.surge_gate_mps2,
        "the flag is held while the measured surge acceleration exceeds the model's by this "
        "much (surf riding), m/s^2",
        (1e-3, 100.0),
    ),
    ParamSpec(
        "stability_hold_s",
        _S.hold_s,
        "e_SI must stay above the threshold this long before the flag goes up, s",
        (0.0, 600.0),
    ),
    ParamSpec(
        "stability_statistic",
        _S.statistic,
        "e_SI over the window: bias = |mean error| (wave yaw averages out), "
        "mean_abs = mean |error| (eq. 28 as printed)",
    ),
    ParamSpec(
        "stability_horizon_steps",
        _S.horizon_steps,
        "eq. 26 chained over this many IMU steps (1 = one step)",
        (1, 1000),
    ),
    # steering limit cycle
    ParamSpec(
        "limit_cycle_enabled",
        _L.enabled,
        "flag a steering limit cycle (rudder feeding a yaw oscillation) as unstable",
    ),
    ParamSpec(
        "limit_cycle_window_s",
        _L.window_s,
        "limit-cycle window, s (holds min_half_cycles of the slowest cycle)",
        (1.0, 600.0),
    ),
    ParamSpec(
        "limit_cycle_rudder_amplitude_rad",
        _L.rudder_amplitude_rad,
        "a large rudder swing reaches this far from zero, rad (kp 8: 0.52 stop to stop, 0.25-0.5 "
        "within the rudder travel budget)",
        (0.01, 1.6),
    ),
    ParamSpec(
        "limit_cycle_yaw_amplitude_rad_s",
        _L.yaw_amplitude_rad_s,
        "a large yaw-rate swing reaches this far from its slow mean, rad/s",
        (0.01, 5.0),
    ),
    ParamSpec(
        "limit_cycle_min_half_cycles",
        _L.min_half_cycles,
        "large rudder and yaw half-cycles in the window to flag",
        (2, 1000),
    ),
    ParamSpec(
        "limit_cycle_clear_half_cycles",
        _L.clear_half_cycles,
        "clear at this many large half-cycles or fewer (hysteresis)",
        (0, 999),
    ),
    ParamSpec(
        "limit_cycle_max_half_period_s",
        _L.max_half_period_s,
        "longest half-cycle counted as oscillation, s",
        (0.1, 600.0),
    ),
    ParamSpec(
        "limit_cycle_period_ratio_max",
        _L.period_ratio_max,
        "rudder and yaw-rate half-periods agree within this ratio",
        (1.0, 10.0),
    ),
    ParamSpec(
        "limit_cycle_min_correlation",
        _L.min_correlation,
        "rudder-yaw rate correlation to flag (> 0: the rudder feeds the "
        "oscillation; a stable controller in waves is < 0)",
        (-1.0, 1.0),
    ),
    ParamSpec(
        "limit_cycle_clear_correlation",
        _L.clear_correlation,
        "clear below this correlation (hysteresis)",
        (-1.0, 1.0),
    ),
    ParamSpec(
        "limit_cycle_highpass_s",
        _L.highpass_s,
        "high-pass time constant before the correlation (removes turns), s",
        (0.1, 600.0),
    ),
    ParamSpec(
        "stability_sway",
        "model",
        "sway velocity for eq. 26: model = quasi-static drift of the boat model "
        "(immune to current and compass bias), gps = from course/speed over ground",
    ),
    # blocked rudder
    ParamSpec("rudder_tolerance_rad", _R.tolerance_rad, "tracking error tolerance, rad", (0.001, 1.0)),
    ParamSpec("rudder_window_s", _R.window_s, "error must persist this long, s", (0.05, 60.0)),
    ParamSpec(
        "servo_rate_rad_s", _R.servo_rate_rad_s, "servo slew rate of the reference, rad/s", (0.01, 100.0)
    ),
    ParamSpec("rudder_max_angle_rad", _R.max_angle_rad, "rudder end stop, rad", (0.01, 1.6)),
    # fail-safe and the boat model
    ParamSpec(
        "failsafe_dwell_s", _F.min_dwell_s, "wait before stepping down to a milder mode, s", (0.0, 600.0)
    ),
    ParamSpec("use_model", True, "yaw-rate residual with the shared boat model"),
    ParamSpec("boat_params", "", "boat parameter YAML ('' = defaults)"),
)


def _float(values: Mapping[str, ParamValue], name: str) -> float:
    return float(values[name])


def _int(values: Mapping[str, ParamValue], name: str) -> int:
    return int(values[name])


def _bool(values: Mapping[str, ParamValue], name: str) -> bool:
    return bool(values[name])


def _heartbeat(v: Mapping[str, ParamValue]) -> HeartbeatConfig:
    return HeartbeatConfig.for_timeout(
        _float(v, "heartbeat_timeout_s"),
        1.0 / _float(v, "rate_hz"),
        restart_enabled=_bool(v, "restart_enabled"),
        restart_grace_s=_float(v, "restart_grace_s"),
        backoff_initial_s=_float(v, "restart_backoff_s"),
        backoff_max_s=_float(v, "restart_backoff_max_s"),
        max_failures=_int(v, "max_restart_failures"),
        stable_s=_float(v, "restart_stable_s"),
    )


def _sensor_checks(v: Mapping[str, ParamValue]) -> tuple[GpsCheckConfig, ImuCheckConfig, WindCheckConfig]:
    window, stale = _float(v, "freeze_window_s"), _float(v, "stale_periods")
    gps = GpsCheckConfig(
        max_speed_mps=_float(v, "gps_max_speed_mps"),
        assumed_std_m=_float(v, "gps_assumed_std_m"),
        identical_is_fault=_bool(v, "gps_identical_is_fault"),
        freeze_window_s=window,
        stale_periods=stale,
    )
    imu = ImuCheckConfig(
        max_yaw_rate_rad_s=_float(v, "imu_max_yaw_rate_rad_s"),
        identical_is_fault=_bool(v, "imu_identical_is_fault"),
        freeze_window_s=window,
        stale_periods=stale,
    )
    wind = WindCheckConfig(
        identical_is_fault=_bool(v, "wind_identical_is_fault"), freeze_window_s=window, stale_periods=stale
    )
    return gps, imu, wind


def _stability(v: Mapping[str, ParamValue]) -> StabilityConfig:
    return StabilityConfig(
        threshold_rad_s=_float(v, "stability_threshold_rad_s"),
        window_s=_float(v, "stability_window_s"),
        hold_s=_float(v, "stability_hold_s"),
        surge_gate_mps2=_float(v, "stability_surge_gate_mps2"),
        statistic=str(v["stability_statistic"]),
        horizon_steps=_int(v, "stability_horizon_steps"),
    )


def _limit_cycle(v: Mapping[str, ParamValue]) -> LimitCycleConfig:
    return LimitCycleConfig(
        enabled=_bool(v, "limit_cycle_enabled"),
        window_s=_float(v, "limit_cycle_window_s"),
        rudder_amplitude_rad=_float(v, "limit_cycle_rudder_amplitude_rad"),
        yaw_amplitude_rad_s=_float(v, "limit_cycle_yaw_amplitude_rad_s"),
        min_half_cycles=_int(v, "limit_cycle_min_half_cycles"),
        clear_half_cycles=_int(v, "limit_cycle_clear_half_cycles"),
        max_half_period_s=_float(v, "limit_cycle_max_half_period_s"),
        period_ratio_max=_float(v, "limit_cycle_period_ratio_max"),
        min_correlation=_float(v, "limit_cycle_min_correlation"),
        clear_correlation=_float(v, "limit_cycle_clear_correlation"),
        highpass_s=_float(v, "limit_cycle_highpass_s"),
    )


def _rudder(v: Mapping[str, ParamValue]) -> BlockedRudderConfig:
    return BlockedRudderConfig(
        tolerance_rad=_float(v, "rudder_tolerance_rad"),
        window_s=_float(v, "rudder_window_s"),
        servo_rate_rad_s=_float(v, "servo_rate_rad_s"),
        max_angle_rad=_float(v, "rudder_max_angle_rad"),
    )


def monitor_config(
    values: Mapping[str, ParamValue],
    sensors: Sequence[str],
    expected_nodes: Sequence[str] = (),
    critical_nodes: Sequence[str] = (),
) -> MonitorConfig:
    """The monitor's configuration from the values of :data:`PARAM_SPECS` (by name) and the
    string lists; ``critical_nodes`` empty = every node is critical.

    Raises HealthError for an inconsistent configuration.
    """
    sway = str(values["stability_sway"])
    if sway not in SWAY_SOURCES:  # checked even while the model is off: it may be turned on
        raise HealthError(f"stability_sway must be one of {', '.join(SWAY_SOURCES)}, got {sway!r}")
    gps, imu, wind = _sensor_checks(values)
    return MonitorConfig(
        sensors=tuple(sensors),
        gps=gps,
        imu=imu,
        wind=wind,
        heartbeat=_heartbeat(values),
        expected_nodes=tuple(expected_nodes),
        stability=_stability(values),
        limit_cycle=_limit_cycle(values),
        rudder=_rudder(values),
        failsafe=FailsafeConfig(
            critical_nodes=tuple(critical_nodes) or None, min_dwell_s=_float(values, "failsafe_dwell_s")
        ),
    )
