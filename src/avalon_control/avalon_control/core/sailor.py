"""The Sailor: sail trim plus rudder control behind one ``update`` call (thesis ch. 3.2, 4.3).

``Sailor.update(t, inputs)`` takes what the sensors and the navigator give (IMU heading, yaw
rate and roll; apparent wind; GPS velocity over ground; measured actuator angles; the
health monitor's blocked rudder) and returns the actuator command and a status record with
everything a tuner needs.

All gains and limits live in :class:`SailorConfig`; :data:`PARAM_SPECS` names each one as a
flat parameter (the ROS node declares exactly these, with their ranges and descriptions),
and :meth:`Sailor.set_param` changes one at run time with immediate effect.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Any, Union

from avalon_common.core.angles import wrap_2pi
from avalon_common.core.model import Actuators, BoatParams, BoatState, Environment, derivatives

from .errors import ControlConfigError, ControlError
from .observer import VelocityObserver
from .rudder import DEG, RUDDER_MODES, RudderConfig, RudderController, RudderDecision, RudderInputs
from .sail import SailConfig, SailController, SailDecision
from .shaping import RESPONSE_MAX, RESPONSE_MIN, budget_passthrough, response_curve, sea_factor
from .wave_filter import WAVE_FILTER_MODES, WaveEstimate, WaveFilter, WaveFilterConfig

# --------------------------------------------------------------------------------------
# Configuration and its flat parameter view
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SailorConfig:
    """Every gain and limit of the sailor.

    Attributes:
        control_period_s: nominal control period, s (the node's timer; 10 Hz default).
        velocity_filter_s: correction time constant of the surge/sway observer the model
            inversion uses, s (0 = raw GPS); see :mod:`observer`.
        rudder: rudder controller parameters.
        sail: sail trim parameters.
        wave_filter: the wave filter between the IMU and the rudder controller
            (:mod:`wave_filter`); "none" hands the IMU heading and yaw rate straight on.
    """

    control_period_s: float = 0.1
    velocity_filter_s: float = 1.0
    rudder: RudderConfig = field(default_factory=RudderConfig)
    sail: SailConfig = field(default_factory=SailConfig)
    wave_filter: WaveFilterConfig = field(default_factory=WaveFilterConfig)

    def __post_init__(self) -> None:
        if not 0.001 <= self.control_period_s <= 2.0:
            raise ControlConfigError("control_period_s must lie in [0.001, 2] s")
        if not 0.0 <= self.velocity_filter_s <= 60.0:
            raise ControlConfigError("velocity_filter_s must lie in [0, 60] s")


#: A flat parameter's value as reported (arrays as lists) and as accepted.
ParamValue = Union[bool, int, float, str, list[float], tuple[float, ...]]  # noqa: UP007 (a runtime alias)


@dataclass(frozen=True)
class ParamSpec:
    """One flat parameter: ``name`` as the node declares it, ``path`` into SailorConfig,
    ``kind`` one of "float", "int", "bool", "str", "float_array", allowed range (floats /
    ints / each array element) or choices (str), and a description with the unit."""

    name: str
    path: str
    kind: str
    lo: float = -math.inf
    hi: float = math.inf
    description: str = ""
    choices: tuple[str, ...] = ()


def _pid_specs(
    prefix: str,
    path: str,
    what: str,
    kp_hi: float,
    ki_hi: float,
    kd_hi: float,
    unit_out: str,
    unit_in: str,
    i_hi: float,
) -> list[ParamSpec]:
    return [
        ParamSpec(
            f"{prefix}.kp",
            f"{path}.kp",
            "float",
            0.0,
            kp_hi,
            f"{what} proportional gain, {unit_out} per {unit_in}",
        ),
        ParamSpec(
            f"{prefix}.ki",
            f"{path}.ki",
            "float",
            0.0,
            ki_hi,
            f"{what} integral gain, {unit_out} per ({unit_in} s)",
        ),
        ParamSpec(
            f"{prefix}.kd",
            f"{path}.kd",
            "float",
            0.0,
            kd_hi,
            f"{what} derivative gain, {unit_out} per ({unit_in}/s)",
        ),
        ParamSpec(
            f"{prefix}.integral_limit",
            f"{path}.integral_limit",
            "float",
            0.0,
            i_hi,
            f"{what} bound on |integral term|, {unit_out}",
        ),
        ParamSpec(
            f"{prefix}.derivative_filter_s",
            f"{path}.derivative_filter_s",
            "float",
            0.0,
            10.0,
            f"{what} derivative low-pass time constant, s (0 = none)",
        ),
        ParamSpec(
            f"{prefix}.anti_windup",
            f"{path}.anti_windup",
            "str",
            description=f"{what} anti-windup: clamp (conditional integration) or back_calculation",
            choices=("clamp", "back_calculation"),
        ),
        ParamSpec(
            f"{prefix}.tracking_time_s",
            f"{path}.tracking_time_s",
            "float",
            0.01,
            100.0,
            f"{what} back-calculation time constant, s",
        ),
    ]


def _wave_filter_specs() -> list[ParamSpec]:
    def f(name: str, lo: float, hi: float, text: str) -> ParamSpec:
        return ParamSpec(f"wave_filter.{name}", f"wave_filter.{name}", "float", lo, hi, text)

    return [
        ParamSpec(
            "wave_filter.mode",
            "wave_filter.mode",
            "str",
            description="wave filter between the IMU and the rudder loops: none (steer the IMU "
            "heading and yaw rate) or kalman (steer the low-frequency estimate)",
            choices=WAVE_FILTER_MODES,
        ),
        f(
            "lf_accel_std_rps2",
            1e-5,
            10.0,
            "process noise of the low-frequency yaw acceleration, rad/s^2 per sqrt(s) (its bandwidth)",
        ),
        f("bias_std_rps2", 1e-6, 1.0, "random walk of the yaw-acceleration bias, rad/s^2 per sqrt(s)"),
        f("wave_yaw_rate_std_rps", 1e-4, 2.0, "expected standard deviation of the wave yaw rate, rad/s"),
        f("wave_damping", 0.01, 0.99, "relative damping of the 2nd-order wave model"),
        f("heading_noise_rad", 1e-4, 0.5, "IMU heading noise (standard deviation), rad"),
        f("yaw_rate_noise_rps", 1e-5, 0.5, "IMU yaw-rate noise (standard deviation), rad/s"),
        f("omega_initial_rps", 0.05, 20.0, "wave encounter frequency before the first estimate, rad/s"),
        f("omega_min_rps", 0.05, 20.0, "lowest wave encounter frequency accepted, rad/s"),
        f("omega_max_rps", 0.05, 20.0, "highest wave encounter frequency accepted, rad/s"),
        f("omega_filter_s", 0.1, 600.0, "time constant of the encounter-frequency estimate, s"),
        f(
            "omega_hysteresis_rps",
            0.0,
            1.0,
            "the wave yaw rate must swing past +-this for a zero crossing (frequency estimate), rad/s",
        ),
    ]


def _shaping_specs() -> list[ParamSpec]:
    def f(name: str, lo: float, hi: float, text: str) -> ParamSpec:
        return ParamSpec(f"shaping.{name}", f"rudder.shaping.{name}", "float", lo, hi, text)

    return [
        ParamSpec(
            "shaping.enabled",
            "rudder.shaping.enabled",
            "bool",
            description="shape the rudder command: deadband, energy-budget rate limit, travel budget, "
            "response",
        ),
        ParamSpec(
            "response",
            "rudder.shaping.response",
            "float",
            RESPONSE_MIN,
            RESPONSE_MAX,
            "autopilot response, 1 (calm: least rudder effort) .. 9 (tight: most accurate); sets "
            "the wave passthrough, the deadband, the rate-limit factor, the wave filter's bandwidth and "
            "the rudder travel budget (docs: the tuning section of the README)",
        ),
        f("deadband_max_rad", 0.0, 0.2, "deadband on the rudder change at response 1 (0 at 9), rad"),
        f(
            "energy_budget_wh_per_day",
            0.01,
            1e4,
            "steering work above the servos' idle draw afforded, all servos, Wh per day",
        ),
        f("peak_factor_min", 0.01, 1e3, "rate limit over the budget's mean rudder speed at response 1"),
        f("peak_factor_max", 0.01, 1e3, "rate limit over the budget's mean rudder speed at response 9"),
        f(
            "passthrough_min",
            0.0,
            1.0,
            "share of the estimated wave motion the rudder loops see at response 1 (0 = low-frequency "
            "motion only)",
        ),
        f(
            "passthrough_max",
            0.0,
            1.0,
            "share of the estimated wave motion the rudder loops see at response 9 (1 = all of it, "
            "sensor noise removed)",
        ),
        f("sea_rate_lo_rps", 1e-4, 2.0, "wave yaw-rate RMS where the wave passthrough starts to fall, rad/s"),
        f("sea_rate_hi_rps", 1e-4, 2.0, "wave yaw-rate RMS where the wave passthrough reaches 0, rad/s"),
        f("bandwidth_scale_min", 0.01, 100.0, "factor on the wave filter's LF bandwidth at response 1"),
        f("bandwidth_scale_max", 0.01, 100.0, "factor on the wave filter's LF bandwidth at response 9"),
        f(
            "hinge_moment_floor_nm",
            1e-3,
            1e3,
            "least hinge moment the energy-budget rate limit assumes, N m",
        ),
        f(
            "travel_budget_min_rps",
            1e-4,
            100.0,
            "mean rudder travel afforded each servo at response 1 (leaky bucket), rad/s",
        ),
        f(
            "travel_budget_max_rps",
            1e-4,
            100.0,
            "mean rudder travel afforded each servo at response 9 (leaky bucket), rad/s",
        ),
        f("travel_burst_s", 0.1, 3600.0, "reserve of the rudder travel budget, seconds of budget"),
    ]


PARAM_SPECS: tuple[ParamSpec, ...] = tuple(
    [
        ParamSpec(
            "control_period_s", "control_period_s", "float", 0.001, 2.0, "control period, s (10 Hz = 0.1)"
        ),
        ParamSpec(
            "velocity_filter_s",
            "velocity_filter_s",
            "float",
            0.0,
            60.0,
            "time constant of the surge/sway observer (GPS correction) for the inversion, s",
        ),
        ParamSpec(
            "rudder_mode",
            "rudder.mode",
            "str",
            description="rudder controller: yaw_rate_cascade (ch. 4.3) or heading_pid (old, ch. 3.2)",
            choices=RUDDER_MODES,
        ),
        *_pid_specs(
            "heading_pid",
            "rudder.heading_pid",
            "PID 1 heading -> yaw rate",
            10.0,
            1.0,
            20.0,
            "rad/s",
            "rad",
            1.0,
        ),
        *_pid_specs(
            "yaw_rate_pid",
            "rudder.yaw_rate_pid",
            "PID 2 yaw rate -> torque",
            2e4,
            2e4,
            2e3,
            "N m",
            "rad/s",
            1e4,
        ),
        *_pid_specs(
            "old_pid", "rudder.old_pid", "old heading PID -> rudder", 10.0, 5.0, 20.0, "rad", "rad", 1.0
        ),
        ParamSpec(
            "yaw_rate_max_rps",
            "rudder.yaw_rate_max_rps",
            "float",
            0.01,
            2.0,
            "limit of the desired yaw rate (PID 1 output), rad/s",
        ),
        ParamSpec(
            "yaw_accel_max_rps2",
            "rudder.yaw_accel_max_rps2",
            "float",
            0.001,
            20.0,
            "slew limit of the desired yaw rate, rad/s^2",
        ),
        ParamSpec(
            "yaw_accel_feedforward",
            "rudder.yaw_accel_feedforward",
            "bool",
            description="add I_z * d(desired yaw rate)/dt to the desired torque",
        ),
        ParamSpec(
            "servo_lag_tolerance_rad",
            "rudder.servo_lag_tolerance_rad",
            "float",
            0.001,
            0.5,
            "rudder feedback this far behind its command counts as saturated (anti-windup), rad",
        ),
        ParamSpec(
            "yaw_rate_prediction",
            "rudder.yaw_rate_prediction",
            "bool",
            description="PID 2 uses the yaw rate predicted one period ahead (eq. 26) from "
            "the measured rudders",
        ),
        ParamSpec(
            "torque_max_nm",
            "rudder.torque_max_nm",
            "float",
            1.0,
            1e5,
            "limit of the desired torque (PID 2 output), N m",
        ),
        ParamSpec(
            "rudder_limit_rad",
            "rudder.limit_rad",
            "float",
            0.01,
            math.pi / 2,
            "rudder angle limit, rad (also capped by the model's rudder_limit_rad)",
        ),
        ParamSpec(
            "rudder_rate_max_rps",
            "rudder.rate_max_rps",
            "float",
            0.01,
            10.0,
            "rudder servo slew limit, rad/s",
        ),
        ParamSpec(
            "inversion.bracket_halfwidth_rad",
            "rudder.inversion.bracket_halfwidth_rad",
            "float",
            0.001,
            math.pi / 2,
            "initial root bracket half-width around the rudder water angle (eq. 23), rad",
        ),
        ParamSpec(
            "inversion.widen_factor",
            "rudder.inversion.widen_factor",
            "float",
            1.01,
            10.0,
            "bracket widening factor per step until the rudder limits",
        ),
        ParamSpec(
            "inversion.monotone_samples",
            "rudder.inversion.monotone_samples",
            "int",
            1,
            50,
            "interior samples for the monotonicity check of the torque function",
        ),
        ParamSpec(
            "inversion.low_speed_mps",
            "rudder.inversion.low_speed_mps",
            "float",
            0.0,
            5.0,
            "below this water speed at the rudders take the minimum of |f| (fig. 24), m/s",
        ),
        ParamSpec(
            "leeway.enabled",
            "rudder.leeway_enabled",
            "bool",
            description="correct the heading command for leeway (eq. 17-18)",
        ),
        ParamSpec(
            "leeway.max_rad",
            "rudder.leeway_max_rad",
            "float",
            0.0,
            math.pi / 4,
            "limit of the leeway correction, rad",
        ),
        ParamSpec(
            "leeway.min_speed_mps",
            "rudder.leeway_min_speed_mps",
            "float",
            0.0,
            5.0,
            "no leeway correction below this surge speed, m/s",
        ),
        ParamSpec(
            "leeway.filter_s",
            "rudder.leeway_filter_s",
            "float",
            0.0,
            120.0,
            "low-pass time constant of the leeway correction, s",
        ),
        ParamSpec(
            "heel_rudder_area",
            "rudder.heel_rudder_area",
            "bool",
            description="heel-dependent rudder area in the inversion (eq. 39, the model's "
            "heel_rudder_area flag)",
        ),
        ParamSpec(
            "sail.alpha_source",
            "sail.alpha_source",
            "str",
            description="sail angle of attack: model (drive optimum of the boat's sail foil, "
            "the polar's trim) or table (sail.alpha_table_*)",
            choices=("model", "table"),
        ),
        ParamSpec(
            "sail.alpha_table_awa",
            "sail.alpha_table_awa",
            "float_array",
            0.0,
            math.pi,
            "|apparent wind angle| grid of the angle-of-attack table, rad, increasing",
        ),
        ParamSpec(
            "sail.alpha_table_alpha",
            "sail.alpha_table_alpha",
            "float_array",
            0.0,
            math.pi / 2,
            "sail angle of attack at each grid point (alpha_source table), rad",
        ),
        ParamSpec(
            "sail.depower_start_mps",
            "sail.depower_start_mps",
            "float",
            0.0,
            60.0,
            "apparent wind speed where depowering starts, m/s",
        ),
        ParamSpec(
            "sail.depower_full_mps",
            "sail.depower_full_mps",
            "float",
            0.1,
            80.0,
            "apparent wind speed where alpha_sail reaches zero, m/s",
        ),
        ParamSpec(
            "sail.heel_limit_enabled",
            "sail.heel_limit_enabled",
            "bool",
            description="ease the sail when the heel exceeds sail.heel_max_rad",
        ),
        ParamSpec(
            "sail.heel_max_rad",
            "sail.heel_max_rad",
            "float",
            0.01,
            1.5,
            "heel beyond which the sail is eased, rad",
        ),
        ParamSpec(
            "sail.heel_ease_band_rad",
            "sail.heel_ease_band_rad",
            "float",
            0.01,
            1.5,
            "heel over sail.heel_max_rad at which the sail is fully eased, rad",
        ),
        ParamSpec(
            "sail.limit_rad", "sail.sail_limit_rad", "float", 0.01, math.pi, "largest |boom angle|, rad"
        ),
        ParamSpec(
            "sail.rate_max_rps", "sail.sail_rate_max_rps", "float", 0.01, 10.0, "sail servo slew limit, rad/s"
        ),
        ParamSpec(
            "sail.pos_boundaries_rad",
            "sail.pos_boundaries_rad",
            "float_array",
            0.0,
            math.pi,
            "|awa| boundaries in irons|close hauled|beam|broad|running, rad",
        ),
        ParamSpec(
            "sail.pos_hysteresis_rad",
            "sail.pos_hysteresis_rad",
            "float",
            0.0,
            0.5,
            "point-of-sail hysteresis margin, rad",
        ),
        ParamSpec(
            "sail.tack_hysteresis_rad",
            "sail.tack_hysteresis_rad",
            "float",
            0.0,
            0.7,
            "tack hysteresis margin around 0 and pi, rad",
        ),
        *_wave_filter_specs(),
        *_shaping_specs(),
    ]
)

_SPEC_BY_NAME = {s.name: s for s in PARAM_SPECS}


def _get_path(obj: Any, path: str) -> Any:
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def _set_path(obj: Any, path: str, value: Any) -> Any:
    head, _, rest = path.partition(".")
    if not rest:
        return replace(obj, **{head: value})
    return replace(obj, **{head: _set_path(getattr(obj, head), rest, value)})


def _coerce(spec: ParamSpec, value: Any) -> ParamValue:
    """Check type and range of one parameter value; returns the value as the config holds it."""
    name = spec.name
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise ControlConfigError(f"parameter {name} must be true/false, got {value!r}")
        return value
    if spec.kind == "str":
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise ControlConfigError(f"parameter {name} must be one of {spec.choices}, got {value!r}")
        return value
    if spec.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ControlConfigError(f"parameter {name} must be an integer, got {value!r}")
        if not spec.lo <= value <= spec.hi:
            raise ControlConfigError(f"parameter {name}={value} outside [{spec.lo}, {spec.hi}]")
        return value
    if spec.kind == "float_array":
        try:
            vals = tuple(float(v) for v in value)
        except TypeError:
            raise ControlConfigError(f"parameter {name} must be a list of numbers") from None
        for v in vals:
            if math.isnan(v) or not spec.lo <= v <= spec.hi:
                raise ControlConfigError(f"parameter {name} element {v} outside [{spec.lo}, {spec.hi}]")
        return vals
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ControlConfigError(f"parameter {name} must be a number, got {value!r}")
    value = float(value)
    if math.isnan(value) or not spec.lo <= value <= spec.hi:
        raise ControlConfigError(f"parameter {name}={value} outside [{spec.lo}, {spec.hi}]")
    return value


def config_to_params(cfg: SailorConfig) -> dict[str, ParamValue]:
    """Flat {name: value} of every parameter in :data:`PARAM_SPECS` (tuples as lists)."""
    out: dict[str, ParamValue] = {}
    for spec in PARAM_SPECS:
        v = _get_path(cfg, spec.path)
        out[spec.name] = list(v) if isinstance(v, tuple) else v
    return out


def with_param(cfg: SailorConfig, name: str, value: ParamValue) -> SailorConfig:
    """A copy of ``cfg`` with one flat parameter changed (range- and consistency-checked).

    Raises ControlConfigError naming the parameter for unknown names or bad values.
    """
    spec = _SPEC_BY_NAME.get(name)
    if spec is None:
        raise ControlConfigError(f"unknown sailor parameter {name!r}")
    return _set_path(cfg, spec.path, _coerce(spec, value))


def config_from_params(params: Mapping[str, ParamValue], base: SailorConfig | None = None) -> SailorConfig:
    """SailorConfig from a flat mapping (e.g. a ROS parameter YAML); missing keys keep
    ``base`` (default config). Paired array parameters are applied together."""
    cfg = base or SailorConfig()
    pending = dict(params)
    # the two halves of the sail table must change together to stay the same length
    table = {k: pending.pop(k) for k in ("sail.alpha_table_awa", "sail.alpha_table_alpha") if k in pending}
    if table:
        changes = {
            _SPEC_BY_NAME[k].path.split(".")[-1]: _coerce(_SPEC_BY_NAME[k], v) for k, v in table.items()
        }
        # the field names come from the specs at run time; mypy checks replace() per field
        new_sail = replace(cfg.sail, **changes)  # type: ignore[arg-type]
        cfg = replace(cfg, sail=new_sail)
    for name, value in pending.items():
        cfg = with_param(cfg, name, value)
    return cfg


def thesis_config(base: SailorConfig | None = None) -> SailorConfig:
    """``base`` (default config) with the wave filter and the rudder shaping off: the
    controllers as the thesis runs them (ch. 3.2 PID, ch. 4.3 cascade on the IMU signals)."""
    return config_from_params({"wave_filter.mode": "none", "shaping.enabled": False}, base)


def _check_specs_cover_config() -> None:
    """Every scalar leaf of SailorConfig (except fixed internals) has a ParamSpec."""
    covered = {s.path for s in PARAM_SPECS}
    internal = {
        "rudder.heading_pid.output_min",
        "rudder.heading_pid.output_max",
        "rudder.heading_pid.angle_error",
        "rudder.heading_pid.derivative_on_measurement",
        "rudder.yaw_rate_pid.output_min",
        "rudder.yaw_rate_pid.output_max",
        "rudder.yaw_rate_pid.angle_error",
        "rudder.yaw_rate_pid.derivative_on_measurement",
        "rudder.old_pid.output_min",
        "rudder.old_pid.output_max",
        "rudder.old_pid.angle_error",
        "rudder.old_pid.derivative_on_measurement",
        "rudder.inversion.xtol_rad",
    }

    def walk(obj: Any, prefix: str) -> list[str]:
        out = []
        for f in fields(obj):
            v = getattr(obj, f.name)
            p = f"{prefix}{f.name}"
            out.extend(walk(v, p + ".") if is_dataclass(v) else [p])
        return out

    missing = [p for p in walk(SailorConfig(), "") if p not in covered and p not in internal]
    if missing:
        raise ControlConfigError(f"sailor parameters without a spec: {missing}")


_check_specs_cover_config()

# --------------------------------------------------------------------------------------
# Inputs, outputs
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ActuatorCommand:
    """Actuator command, rad: rudders (+ turns the bow to starboard) and sail (boom angle,
    + = to starboard). Same fields as avalon_sim's ActuatorCommand."""

    rudder_left: float
    rudder_right: float
    sail: float


@dataclass(frozen=True)
class SailorInputs:
    """One control step's inputs (NaN = unknown).

    heading_cmd: desired heading from the navigator, compass rad (NaN = hold current).
    heading: IMU heading, compass rad. yaw_rate: IMU yaw rate, rad/s (+ = to starboard).
    heel: IMU roll, rad (+ = starboard side down).
    apparent_wind_speed: m/s; apparent_wind_angle: rad, (-pi, pi], + = from starboard.
    vel_north, vel_east: GPS velocity over ground, m/s (NED).
    rudder_left_measured, rudder_right_measured, sail_measured: actuator angles, rad.
    blocked: {"left"|"right": stuck angle rad} reported by the health monitor.
    yaw_rate_cmd: direct yaw-rate command, rad/s, bypassing PID 1 (tuning/reverse spiral).
    safe_mode: fail-safe (health FAILSAFE_SAFE_SAIL): rudders centred, sail luffing.
    """

    heading_cmd: float
    heading: float
    yaw_rate: float
    heel: float
    apparent_wind_speed: float
    apparent_wind_angle: float
    vel_north: float
    vel_east: float
    rudder_left_measured: float = math.nan
    rudder_right_measured: float = math.nan
    sail_measured: float = math.nan
    blocked: dict[str, float] = field(default_factory=dict)
    yaw_rate_cmd: float = math.nan
    safe_mode: bool = False


@dataclass(frozen=True)
class ControllerStatus:
    """What a tuner needs from one step (rad, rad/s, N·m, m/s).

    mode: the rudder mode, or "safe" in the fail-safe.
    solver_case: "root" | "minimum" | "saturated" | "blocked" (cascade), "none" (old PID,
    safe mode). solver_iterations: iterations of brentq / minimize_scalar; solver_calls:
    evaluations of the torque function (sampling included); solver_residual: model moment
    at the inverted angle minus the desired torque, N·m (torque_achieved is the moment at
    the command actually sent, after the rudder slew limit).
    heading_lf, yaw_rate_lf: the wave filter's low-frequency heading (compass rad) and yaw
    rate (rad/s) the rudder loops steered by; wave_frequency: its encounter-frequency
    estimate, rad/s (all NaN with the wave filter off). heading and yaw_rate_measured stay
    the IMU's.
    """

    stamp: float
    mode: str
    heading_cmd: float
    heading_cmd_corrected: float
    heading: float
    heading_error: float
    yaw_rate_desired: float
    yaw_rate_measured: float
    torque_desired: float
    torque_achieved: float
    solver_case: str
    solver_iterations: int
    solver_calls: int
    solver_residual: float
    rudder_target: float
    rudder_left_cmd: float
    rudder_right_cmd: float
    sail_cmd: float
    alpha_sail: float
    apparent_wind_angle: float
    leeway_correction: float
    point_of_sail: str
    tack: str
    true_wind_speed: float
    true_wind_dir: float
    blocked_rudder: str
    heading_lf: float = math.nan
    yaw_rate_lf: float = math.nan
    wave_frequency: float = math.nan


def true_wind_from_apparent(
    aws: float, awa: float, heading: float, vel_north: float, vel_east: float
) -> tuple[float, float]:
    """True wind (speed m/s, compass direction it comes FROM rad) over ground.

    The apparent wind is the air velocity relative to the boat, coming from ``awa``
    relative to the bow; adding the boat's velocity over ground gives the true wind. This
    is the inverse of the model's ``apparent_wind`` (without current).
    """
    towards = heading + awa + math.pi  # compass direction the apparent wind blows towards
    wn = aws * math.cos(towards) + vel_north
    we = aws * math.sin(towards) + vel_east
    tws = math.hypot(wn, we)
    if tws < 1e-9:
        return 0.0, 0.0
    return tws, wrap_2pi(math.atan2(we, wn) + math.pi)


class Sailor:
    """Sail trim + rudder control (see module docstring)."""

    def __init__(self, params: BoatParams | None = None, config: SailorConfig | None = None) -> None:
        self.params = params or BoatParams()
        self.config = config or SailorConfig()
        self.rudder = RudderController(self.params, self.config.rudder)
        self.sail = SailController(self.config.sail, self.params.sail_foil)
        self._last_t: float | None = None
        self._env = Environment(0.0, 0.0)
        self.observer = VelocityObserver(self.config.velocity_filter_s)
        self.wave_filter = WaveFilter(self.config.wave_filter)
        self.last_status: ControllerStatus | None = None
        self.last_command: ActuatorCommand | None = None
        # (t, inputs, rudder decision, sail decision) of the last step, for status()
        self._step: (
            tuple[float, SailorInputs, RudderDecision, SailDecision, Environment, str, WaveEstimate | None]
            | None
        ) = None

    # -- configuration -----------------------------------------------------------------
    def set_config(self, config: SailorConfig) -> None:
        """Apply a whole new configuration at once (controller state kept)."""
        if config.wave_filter.mode != self.config.wave_filter.mode:
            self.wave_filter.reset()
        self.config = config
        self.rudder.set_config(config.rudder)
        self.sail.set_config(config.sail)
        self.wave_filter.set_config(config.wave_filter)

    def set_param(self, name: str, value: ParamValue) -> None:
        """Change one flat parameter (see :data:`PARAM_SPECS`); effective next update.

        Raises ControlConfigError (naming the parameter) and leaves the config unchanged
        when the value is out of range or inconsistent.
        """
        self.set_config(with_param(self.config, name, value))

    def get_param(self, name: str) -> ParamValue:
        """Current value of one flat parameter."""
        spec = _SPEC_BY_NAME.get(name)
        if spec is None:
            raise ControlConfigError(f"unknown sailor parameter {name!r}")
        v = _get_path(self.config, spec.path)
        return list(v) if isinstance(v, tuple) else v

    def reset(self) -> None:
        """Forget controller history (integrators, rate limiters, state machine)."""
        self.rudder.reset()
        self.sail.reset()
        self._last_t = None
        self.observer.reset()
        self.wave_filter.reset()

    # -- control step ------------------------------------------------------------------
    def update(self, t: float, inp: SailorInputs) -> tuple[ActuatorCommand, ControllerStatus]:
        """One control step at time ``t`` (s): :meth:`command` then :meth:`status`.

        Raises ControlError when heading or yaw rate is NaN (nothing sensible to steer by).
        """
        cmd = self.command(t, inp)
        return cmd, self.status()

    def command(self, t: float, inp: SailorInputs) -> ActuatorCommand:
        """One control step at time ``t`` (s); returns the actuator command (rad).

        dt is the time since the previous call (the nominal period on the first call); time
        running backwards resets the controller. The tuning record of the step is built
        only when :meth:`status` asks for it, so a node can send the command first.

        Raises ControlError when heading or yaw rate is NaN (nothing sensible to steer by).
        """
        if math.isnan(inp.heading) or math.isnan(inp.yaw_rate):
            raise ControlError("sailor needs the IMU heading and yaw rate (got NaN)")
        if self._last_t is not None and t < self._last_t:
            self.reset()
        if self._last_t is None:
            dt = self.config.control_period_s
            if not math.isnan(inp.rudder_left_measured) or not math.isnan(inp.rudder_right_measured):
                self.rudder.reset(inp.rudder_left_measured, inp.rudder_right_measured)
            self.sail.reset(None if math.isnan(inp.sail_measured) else inp.sail_measured)
        else:
            dt = t - self._last_t
            if dt <= 0.0:
                dt = 1e-3  # same stamp twice: treat as a tiny step rather than divide by 0
        self._last_t = t

        h = inp.heading
        have_vel = not (math.isnan(inp.vel_north) or math.isnan(inp.vel_east))
        vn = inp.vel_north if have_vel else 0.0
        ve = inp.vel_east if have_vel else 0.0
        # no GPS velocity yet: the observer predicts (or stays unset) instead of taking 0
        surge_raw = vn * math.cos(h) + ve * math.sin(h) if have_vel else math.nan
        sway_raw = -vn * math.sin(h) + ve * math.cos(h) if have_vel else math.nan
        if not (math.isnan(inp.apparent_wind_speed) or math.isnan(inp.apparent_wind_angle)):
            # true wind from the raw GPS velocity (what the vane saw relative to)
            tws, twd = true_wind_from_apparent(inp.apparent_wind_speed, inp.apparent_wind_angle, h, vn, ve)
            self._env = Environment(tws, twd)
        prev = self.last_command
        rl = (
            inp.rudder_left_measured
            if not math.isnan(inp.rudder_left_measured)
            else (prev.rudder_left if prev else 0.0)
        )
        rr = (
            inp.rudder_right_measured
            if not math.isnan(inp.rudder_right_measured)
            else (prev.rudder_right if prev else 0.0)
        )
        sl = inp.sail_measured if not math.isnan(inp.sail_measured) else (prev.sail if prev else 0.0)
        self.observer.tau_s = self.config.velocity_filter_s
        surge, sway = self.observer.update(
            self.rudder.params,
            self._env,
            dt,
            surge_raw,
            sway_raw,
            h,
            inp.yaw_rate,
            inp.heel,
            Actuators(rl, rr, sl),
            t,
        )
        act = Actuators(rl, rr, sl)
        wave = self._wave_estimate(dt, inp, surge, sway, act, t)
        heading_ctl, rate_ctl = (h, inp.yaw_rate) if wave is None else wave.steered(self._passthrough(wave))

        sd = self.sail.update(
            inp.apparent_wind_angle,
            inp.apparent_wind_speed,
            inp.heel,
            dt,
            measured_sail=inp.sail_measured,
            force_luff=inp.safe_mode,
        )
        sail_now = inp.sail_measured if not math.isnan(inp.sail_measured) else sd.command
        if inp.safe_mode:
            rd = self.rudder.safe(heading_ctl, dt)
        else:
            rd = self.rudder.update(
                RudderInputs(
                    heading_cmd=inp.heading_cmd,
                    heading=heading_ctl,
                    yaw_rate=rate_ctl,
                    heel=inp.heel,
                    surge=surge,
                    sway=sway,
                    sail=sail_now,
                    env=self._env,
                    yaw_rate_cmd=inp.yaw_rate_cmd,
                    blocked=inp.blocked,
                    rudder_left_measured=inp.rudder_left_measured,
                    rudder_right_measured=inp.rudder_right_measured,
                ),
                dt,
                t,
            )
        cmd = ActuatorCommand(rd.rudder_left, rd.rudder_right, sd.command)
        self.last_command = cmd
        self.last_status = None
        self._step = (t, inp, rd, sd, self._env, self.config.rudder.mode, wave)
        return cmd

    def _passthrough(self, wave: WaveEstimate) -> float:
        """Share of the estimated wave motion the rudder loops see: the response curve's
        times the sea factor, falling with the travel budget's fill, with the shaping on;
        none (LF motion only) with it off."""
        shaping = self.config.rudder.shaping
        if not shaping.enabled:
            return 0.0
        share = response_curve(shaping).wave_passthrough * sea_factor(shaping, wave.wave_yaw_rate_rms)
        return budget_passthrough(share, self.rudder.budget_fill())

    def _wave_estimate(
        self, dt: float, inp: SailorInputs, surge: float, sway: float, act: Actuators, t: float
    ) -> WaveEstimate | None:
        """The wave filter's LF estimate for this step (None when it is off). Its model input
        is the shared model's yaw acceleration at the previous LF estimate with the measured
        actuators and the estimated wind."""
        if self.config.wave_filter.mode == "none":
            return None
        last = self.wave_filter.last
        heading, rate = (inp.heading, inp.yaw_rate) if last is None else (last.heading, last.yaw_rate)
        heel = 0.0 if math.isnan(inp.heel) else inp.heel
        state = BoatState(0.0, 0.0, heading, surge, sway, rate, heel)
        shaping = self.config.rudder.shaping
        self.wave_filter.bandwidth_scale = response_curve(shaping).bandwidth_scale if shaping.enabled else 1.0
        accel = derivatives(self.rudder.params, state, self._env, act, t)[5]
        return self.wave_filter.update(dt, inp.heading, inp.yaw_rate, accel)

    def status(self) -> ControllerStatus:
        """The tuning record of the last :meth:`command` step (built once, then cached).

        Raises ControlError before the first step.
        """
        if self.last_status is not None:
            return self.last_status
        if self._step is None:
            raise ControlError("sailor status asked for before the first control step")
        t, inp, rd, sd, env, mode, wave = self._step
        blocked_names = ",".join(sorted(s for s, a in inp.blocked.items() if not math.isnan(a)))
        status = ControllerStatus(
            stamp=t,
            mode="safe" if inp.safe_mode else mode,
            heading_cmd=inp.heading_cmd,
            heading_cmd_corrected=rd.heading_cmd_corrected,
            heading=inp.heading,
            heading_error=rd.heading_error,
            yaw_rate_desired=rd.yaw_rate_desired,
            yaw_rate_measured=inp.yaw_rate,
            torque_desired=rd.torque_desired,
            torque_achieved=rd.torque_achieved,
            solver_case=rd.solver_case,
            solver_iterations=rd.solver_iterations,
            solver_calls=rd.solver_calls,
            solver_residual=rd.solver_residual,
            rudder_target=rd.rudder_target,
            rudder_left_cmd=rd.rudder_left,
            rudder_right_cmd=rd.rudder_right,
            sail_cmd=sd.command,
            alpha_sail=sd.alpha_sail,
            apparent_wind_angle=inp.apparent_wind_angle,
            leeway_correction=rd.leeway_correction,
            point_of_sail=sd.point_of_sail.value,
            tack=sd.tack.value,
            true_wind_speed=env.true_wind_speed,
            true_wind_dir=env.true_wind_dir,
            blocked_rudder=blocked_names,
            heading_lf=math.nan if wave is None else wave.heading,
            yaw_rate_lf=math.nan if wave is None else wave.yaw_rate,
            wave_frequency=math.nan if wave is None else wave.omega_e,
        )
        self.last_status = status
        return status


__all__ = [
    "ActuatorCommand",
    "ControllerStatus",
    "PARAM_SPECS",
    "ParamSpec",
    "Sailor",
    "SailorConfig",
    "SailorInputs",
    "config_from_params",
    "config_to_params",
    "thesis_config",
    "true_wind_from_apparent",
    "with_param",
    "DEG",
]
