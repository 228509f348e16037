"""The AVALON 3-DOF sailboat model of thesis ch. 2: the single source of truth.

Used by the simulator (integration), the rudder controller (inversion of
:func:`rudder_moment` / :func:`moment_without_rudders`, eq. 19-24) and the health monitor
(:func:`predict_yaw_rate`, eq. 26).

Frames and signs (docs/architecture.md, "Conventions"): NED local frame, compass heading clockwise from
north; body frame x forward (surge u), y to starboard (sway v), yaw moment N > 0 turns the
bow to starboard. u and v are velocities RELATIVE TO THE WATER; the position moves over
ground with the current added. Heel > 0 = starboard side down.

Force model (all in the body frame, each an (X, Y, N) triple):

* apparent wind (fig. 4) from the true wind and the boat's velocity OVER GROUND;
* sail (eq. 3-6): lift/drag from :mod:`coefficients` curves over +-180 deg, angle of attack
  ``alpha_sail = awa + sail`` (balanced rig, the sail turns through 360 deg). The centre of
  effort (fig. 7) sits ``sail_ce_dist_m`` behind the mast along the boom and moves with the
  sail angle; when heeled it also moves to leeward by ``sail_ce_height_m * sin(heel)``, so
  the drive force makes the heeled boat round up. The projected sail area shrinks with
  ``cos(heel)^2``;
* two rudders (eq. 7-9, fig. 9), each with its own apparent water velocity including the
  rotation (``v_r = v + Omega x r``), lift/drag with stall and, when ``heel_rudder_area``
  is on, the heel-dependent area of eq. 39 per rudder: the windward rudder's area falls
  linearly to zero at ``heel_rudder_out_rad`` (the two together follow eq. 39 exactly);
* damping (eq. 10): ``-(d |v| + d_lin) v`` in surge, sway and yaw (hull and keel; the keel's
  large sway coefficient keeps the drift small). The tiny linear terms only matter at rest.
  An extra ``-d_wave (u - u_hull)^2`` above ``hull_speed_ms`` stands for wave-making
  resistance, so the speed saturates in strong wind instead of growing with it. An optional
  constant engine thrust ``thrust_n`` (default 0) pushes along the body x axis and is
  booked with the surge damping term;
* current: the thesis's X/Y terms ``X_c = -m v_c r``, ``Y_c = m u_c r`` (u_c, v_c = body
  components of the current, flowing towards). With eq. 13 written with the Coriolis term on
  the velocity over ground, ``m (u_dot - (v + v_c) r) = X_tot``, these make the motion
  through the water exactly independent of a uniform current, as it must be;
* hull windage (X/Y/N_wind) with c_X, c_Y, c_N(gamma_R) curves;
* regular waves (eq. 11-12) with the thesis's Froude-Krylov X/Y/N_waves. The wave phase is
  taken at the boat's position, ``k (x cos psi_w + y sin psi_w) - omega t``, whose rate is
  exactly the encounter frequency ``omega_e = omega - k V_ground . e_w``;
* heel: first-order lag (time constant ``heel_tau_s``) towards the quasi-static heel where
  the sail's heeling moment ``Y_sail * sail_ce_height_m`` equals the righting moment
  ``m g GM sin(heel)``; ``heel_tau_s = 0`` makes it quasi-static.

Integration: ``step(..., method="thesis")`` is the discrete update of eq. 15-16 (yaw rate
first, then sway and surge semi-implicitly in the Coriolis terms, then position with the
new velocity); ``method="rk4"`` is classic Runge-Kutta on the same derivatives.

The printed eq. 15 has lost some factors (its sway line is dimensionally inconsistent); the
implementation uses the update it was derived from:
``r' = r + N/Iz dt``, ``v' = v + (Y/m - u' r') dt``, ``u' = u + (X/m + v' r') dt`` solved for
v' and u'.

The hot path (:func:`_eval`) is plain ``math`` on floats with parameters and environment
pre-packed into tuples, so one step costs a few microseconds of CPython.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.coefficients import FoilCoefficients, foil_lift_drag

# Bump when the physics changes so caches keyed by params.digest() (polar) go stale.
MODEL_VERSION = "1"

_sqrt = math.sqrt
_sin = math.sin
_cos = math.cos
_atan2 = math.atan2
_asin = math.asin
_exp = math.exp


class ModelError(ValueError):
    """Bad input to the model (unknown method or rudder side, non-positive time step)."""


class ModelParamsError(ModelError):
    """Bad boat parameters: the message names the offending key; ``key`` is that parameter's
    name when one parameter is at fault (None for a bad file or mapping)."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


Triple = tuple[float, float, float]


@dataclass(frozen=True)
class BoatParams:
    """Physical parameters of the boat (SI units; AVALON-like defaults).

    Geometry is relative to the body-frame reference point (the centre of the vessel, where
    the thesis puts the origin; x forward, y starboard).
    """

    if TYPE_CHECKING:
        # Hot-path constants packed by __post_init__ (an attribute, not a dataclass field).
        _k: ClassVar[tuple[Any, ...]]

    # Hull and mass
    length_m: float = 3.95  # L, hull length (hull windage, waves)
    beam_m: float = 1.0  # B, waterline beam (waves)
    hull_draft_m: float = 0.15  # T, canoe-body draft for the wave pressure integral
    mass_kg: float = 400.0  # m
    inertia_z_kgm2: float = 500.0  # I_z about the vertical axis
    # Sail (balanced rig)
    sail_area_m2: float = 8.0
    mast_x_m: float = 0.25  # mast (rotation axis) ahead of the reference point
    sail_ce_dist_m: float = 0.25  # centre of effort behind the mast along the boom
    sail_ce_height_m: float = 1.8  # CE height above the centre of lateral resistance
    sail_cl_slope: float = 4.5  # 1/rad
    sail_stall_rad: float = 0.38
    sail_stall_width_rad: float = 0.06
    sail_cd0: float = 0.06
    sail_cd_induced: float = 0.10
    sail_cd_flat: float = 1.3
    sail_limit_rad: float = math.pi  # balanced rig: the boom can turn all the way round
    # Twin rudders (left = port at y = -rudder_y_m, right = starboard at +rudder_y_m)
    rudder_area_m2: float = 0.07  # each
    rudder_x_m: float = -1.6  # aft of the reference point (negative)
    rudder_y_m: float = 0.3
    rudder_limit_rad: float = 0.52
    rudder_cl_slope: float = 2.2
    rudder_stall_rad: float = 0.78
    rudder_stall_width_rad: float = 0.07
    rudder_cd0: float = 0.012
    rudder_cd_induced: float = 0.22
    rudder_cd_flat: float = 1.2
    heel_rudder_area: bool = True  # eq. 39 on/off
    heel_rudder_out_rad: float = 0.6  # beta_max: windward rudder fully out of the water
    # Damping (eq. 10): quadratic d and small linear d_lin
    damp_surge: float = 23.0  # N s^2/m^2
    damp_sway: float = 5000.0  # N s^2/m^2 (keel)
    damp_yaw: float = 400.0  # N m s^2/rad^2
    damp_surge_lin: float = 5.0  # N s/m
    damp_sway_lin: float = 50.0  # N s/m
    damp_yaw_lin: float = 20.0  # N m s/rad
    # Wave-making resistance beyond hull speed: -damp_surge_wave (u - hull_speed_ms)^2
    hull_speed_ms: float = 3.0
    damp_surge_wave: float = 300.0  # N s^2/m^2
    # Engine: constant forward thrust along the body x axis (0 = a sailing boat)
    thrust_n: float = 0.0
    # Hull windage coefficient amplitudes (c_X, c_Y, c_N curves)
    wind_cx: float = 0.03
    wind_cy: float = 0.08
    wind_cn: float = 0.01
    # Heel
    metacentric_height_m: float = 0.7  # GM, righting moment m g GM sin(heel)
    heel_tau_s: float = 1.0  # 0 = quasi-static heel
    # Rudder servos (avalon_common.core.servo_power; the dynamics do not use them)
    servo_hinge_arm_m: float = 0.02  # centre of pressure aft of the rudder stock (- = ahead)
    servo_gear_efficiency: float = 0.5  # motor + gearbox, mechanical / electrical power
    servo_idle_w: float = 0.3  # electrical draw of one servo at rest (electronics, holding)
    # Media
    rho_air: float = 1.23
    rho_water: float = 1025.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            val = getattr(self, f.name)
            if f.name == "heel_rudder_area":
                if not isinstance(val, bool):
                    raise ModelParamsError(
                        f"boat parameter '{f.name}' must be true/false, got {val!r}", f.name
                    )
                continue
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
                raise ModelParamsError(
                    f"boat parameter '{f.name}' must be a finite number, got {val!r}", f.name
                )
            object.__setattr__(self, f.name, float(val))
        for name in (
            "length_m",
            "beam_m",
            "hull_draft_m",
            "mass_kg",
            "inertia_z_kgm2",
            "sail_area_m2",
            "rudder_area_m2",
            "rudder_limit_rad",
            "sail_limit_rad",
            "sail_stall_rad",
            "sail_stall_width_rad",
            "rudder_stall_rad",
            "rudder_stall_width_rad",
            "heel_rudder_out_rad",
            "metacentric_height_m",
            "rho_air",
            "rho_water",
            "gravity",
            "sail_cl_slope",
            "rudder_cl_slope",
        ):
            if getattr(self, name) <= 0.0:
                raise ModelParamsError(
                    f"boat parameter '{name}' must be > 0, got {getattr(self, name)!r}", name
                )
        for name in (
            "damp_surge",
            "damp_sway",
            "damp_yaw",
            "damp_surge_lin",
            "damp_sway_lin",
            "damp_yaw_lin",
            "heel_tau_s",
            "sail_cd0",
            "sail_cd_induced",
            "sail_cd_flat",
            "rudder_cd0",
            "rudder_cd_induced",
            "rudder_cd_flat",
            "wind_cx",
            "wind_cy",
            "wind_cn",
            "sail_ce_dist_m",
            "sail_ce_height_m",
            "rudder_y_m",
            "hull_speed_ms",
            "damp_surge_wave",
            "thrust_n",
        ):
            if getattr(self, name) < 0.0:
                raise ModelParamsError(
                    f"boat parameter '{name}' must be >= 0, got {getattr(self, name)!r}", name
                )
        if self.rudder_x_m >= 0.0:
            raise ModelParamsError(
                f"boat parameter 'rudder_x_m' must be < 0 (aft), got {self.rudder_x_m!r}", "rudder_x_m"
            )
        if self.rudder_limit_rad > math.pi / 2:
            raise ModelParamsError("boat parameter 'rudder_limit_rad' must be <= pi/2", "rudder_limit_rad")
        if not 0.0 < self.servo_gear_efficiency <= 1.0:
            raise ModelParamsError(
                "boat parameter 'servo_gear_efficiency' must lie in (0, 1]", "servo_gear_efficiency"
            )
        if self.servo_idle_w < 0.0:
            raise ModelParamsError("boat parameter 'servo_idle_w' must be >= 0", "servo_idle_w")
        if self.sail_limit_rad > math.pi:
            raise ModelParamsError("boat parameter 'sail_limit_rad' must be <= pi", "sail_limit_rad")
        object.__setattr__(self, "_k", self._pack())

    def _pack(self) -> tuple:
        """Constants of the hot path, in the order :func:`_eval` unpacks them."""
        return (
            self.mass_kg,
            self.inertia_z_kgm2,
            0.5 * self.rho_air * self.sail_area_m2,
            self.mast_x_m,
            self.sail_ce_dist_m,
            self.sail_ce_height_m,
            self.sail_cl_slope,
            self.sail_stall_rad,
            self.sail_stall_width_rad,
            self.sail_cd0,
            self.sail_cd_induced,
            self.sail_cd_flat,
            0.5 * self.rho_water * self.rudder_area_m2,
            self.rudder_x_m,
            self.rudder_y_m,
            self.rudder_cl_slope,
            self.rudder_stall_rad,
            self.rudder_stall_width_rad,
            self.rudder_cd0,
            self.rudder_cd_induced,
            self.rudder_cd_flat,
            (1.0 / self.heel_rudder_out_rad) if self.heel_rudder_area else 0.0,
            self.damp_surge,
            self.damp_sway,
            self.damp_yaw,
            self.damp_surge_lin,
            self.damp_sway_lin,
            self.damp_yaw_lin,
            0.5 * self.rho_air * self.length_m**2,
            self.length_m,
            self.wind_cx,
            self.wind_cy,
            self.wind_cn,
            1.0 / (self.mass_kg * self.gravity * self.metacentric_height_m),
            self.heel_tau_s,
            self.rho_water * self.gravity,
            self.beam_m,
            self.hull_draft_m,
            self.hull_speed_ms,
            self.damp_surge_wave,
            self.thrust_n,
        )

    @property
    def sail_foil(self) -> FoilCoefficients:
        """The sail's lift/drag curve parameters."""
        return FoilCoefficients(
            self.sail_cl_slope,
            self.sail_stall_rad,
            self.sail_stall_width_rad,
            self.sail_cd0,
            self.sail_cd_induced,
            self.sail_cd_flat,
        )

    @property
    def rudder_foil(self) -> FoilCoefficients:
        """The rudders' lift/drag curve parameters (both rudders are identical)."""
        return FoilCoefficients(
            self.rudder_cl_slope,
            self.rudder_stall_rad,
            self.rudder_stall_width_rad,
            self.rudder_cd0,
            self.rudder_cd_induced,
            self.rudder_cd_flat,
        )

    def to_dict(self) -> dict[str, Any]:
        """All parameters as a plain dict (YAML/JSON friendly)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> BoatParams:
        """Parameters from a mapping; missing keys keep defaults.

        Raises ModelParamsError naming the first unknown or invalid key.
        """
        if not isinstance(d, Mapping):
            raise ModelParamsError(f"boat parameters must be a mapping, got {type(d).__name__}")
        known = {f.name for f in fields(cls)}
        for key in d:
            if key not in known:
                raise ModelParamsError(f"unknown boat parameter '{key}'", key)
        return cls(**dict(d))

    def digest(self) -> str:
        """Stable hex hash of the parameters the dynamics use and the model version (cache
        key; the servo power model's ``servo_*`` parameters change no polar)."""
        dyn = {k: v for k, v in self.to_dict().items() if not k.startswith("servo_")}
        blob = json.dumps({"model_version": MODEL_VERSION, **dyn}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_params(path: str | Path | None = None) -> BoatParams:
    """Boat parameters from a YAML file (flat mapping of BoatParams fields).

    ``path=None`` loads the packaged default ``config/avalon_boat.yaml``. A top-level
    ``boat:`` section is accepted as well. Raises ModelParamsError naming the bad key.
    """
    import yaml

    p = Path(path) if path is not None else default_params_path()
    try:
        data = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise ModelParamsError(f"cannot read boat parameter file {p}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ModelParamsError(f"boat parameter file {p} is not valid YAML: {exc}") from None
    if data is None:
        data = {}
    if isinstance(data, Mapping) and set(data) == {"boat"}:
        data = data["boat"] or {}
    return BoatParams.from_dict(data)


def default_params_path() -> Path:
    """Path of the packaged default parameter file (source tree or installed share/)."""
    here = Path(__file__).resolve()
    src = here.parents[2] / "config" / "avalon_boat.yaml"
    if src.exists():
        return src
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("avalon_common")) / "config" / "avalon_boat.yaml"
    except Exception:  # noqa: BLE001 - no ament index: fall back to the source path
        return src


@dataclass(slots=True)
class BoatState:
    """Boat state. Treat as an immutable value: :func:`step` returns a new one.

    x, y: m, NED position (north, east) from the scenario origin.
    heading: rad, compass [0, 2pi).
    u, v: m/s, body-frame surge/sway velocity relative to the WATER.
    yaw_rate: rad/s, + = bow turning to starboard.
    heel: rad, + = starboard side down.
    """

    x: float
    y: float
    heading: float
    u: float
    v: float
    yaw_rate: float
    heel: float = 0.0


@dataclass(frozen=True)
class Environment:
    """Wind, current and regular waves (uniform in space).

    true_wind_speed: m/s; true_wind_dir: rad compass, direction the wind comes FROM.
    current_speed: m/s; current_dir: rad compass, direction the current flows TOWARDS.
    wave_height: m crest to trough; wave_period: s (0 = no waves);
    wave_dir: rad compass, direction the waves travel TOWARDS.
    """

    if TYPE_CHECKING:
        # Hot-path constants packed by __post_init__ (an attribute, not a dataclass field).
        _k: ClassVar[tuple[Any, ...]]

    true_wind_speed: float
    true_wind_dir: float
    current_speed: float = 0.0
    current_dir: float = 0.0
    wave_height: float = 0.0
    wave_period: float = 0.0
    wave_dir: float = 0.0

    def __post_init__(self) -> None:
        tws, twd = float(self.true_wind_speed), float(self.true_wind_dir)
        cs, cd = float(self.current_speed), float(self.current_dir)
        if self.wave_period > 0.0 and self.wave_height > 0.0:
            omega = 2.0 * math.pi / self.wave_period
            k_wave = omega * omega / 9.81  # deep-water dispersion, k = 4 pi^2 / (g T^2)
            waves = (
                True,
                float(self.wave_height),
                k_wave,
                omega,
                math.cos(self.wave_dir),
                math.sin(self.wave_dir),
                float(self.wave_dir),
            )
        else:
            waves = (False, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
        # Wind velocity (towards) and current velocity in NED.
        object.__setattr__(
            self,
            "_k",
            (-tws * math.cos(twd), -tws * math.sin(twd), cs * math.cos(cd), cs * math.sin(cd)) + waves,
        )


@dataclass(slots=True)
class Actuators:
    """Actuator angles, rad: rudders (+ turns the bow to starboard) and sail (boom angle from
    the centreline, + = boom to starboard, (-pi, pi])."""

    rudder_left: float
    rudder_right: float
    sail: float


@dataclass(frozen=True)
class Forces:
    """Force breakdown in the body frame; each triple is (X N, Y N, N N·m).

    total includes current (eq. 14); the accelerations then follow eq. 13 with the Coriolis
    term on the velocity over ground: accel = (u_dot, v_dot, r_dot) of the water-relative
    velocities, m/s^2 and rad/s^2. heel is the state's heel, heel_target the quasi-static
    heel the lag relaxes to (rad). alpha_* are angles of attack (rad).
    """

    sail: Triple
    rudder_left: Triple
    rudder_right: Triple
    damping: Triple
    current: Triple
    wind: Triple
    waves: Triple
    total: Triple
    apparent_wind_speed: float
    apparent_wind_angle: float
    alpha_sail: float
    heel: float
    heel_target: float
    alpha_rudder_left: float
    alpha_rudder_right: float
    accel: Triple


# --------------------------------------------------------------------------------------
# Hot path
# --------------------------------------------------------------------------------------


def _rudder(
    kq: float,
    rx: float,
    ry: float,
    slope: float,
    stall: float,
    width: float,
    cd0: float,
    kind: float,
    cdf: float,
    area_f: float,
    u: float,
    v: float,
    r: float,
    delta: float,
) -> tuple[float, float, float, float, float]:
    """One rudder at body position (rx, ry): (X, Y, N, alpha, water_angle).

    Velocity of the rudder through the water (eq. 9): (u - r ry, v + r rx). water_angle is
    the rudder angle aligned with the local flow (eq. 24 in the rudder-angle convention),
    alpha = delta - water_angle. Lift is perpendicular to the flow, positive alpha pushing
    the stern to port (so positive rudder turns the bow to starboard).
    """
    upx = u - r * ry
    upy = v + r * rx
    spd2 = upx * upx + upy * upy
    if spd2 < 1e-18:
        return 0.0, 0.0, 0.0, delta, 0.0
    wa = -_atan2(upy, upx)
    cl, cd = foil_lift_drag(delta - wa, slope, stall, width, cd0, kind, cdf)
    spd = _sqrt(spd2)
    q = kq * area_f * spd  # q * |V| so that q*V_hat = q_area * V
    fx = q * (cl * upy - cd * upx)
    fy = -q * (cd * upy + cl * upx)
    return fx, fy, rx * fy - ry * fx, delta - wa, wa


def _rudder_immersion(heel: float, inv_bmax: float) -> tuple[float, float]:
    """Immersed fraction of the left and right rudder at ``heel`` rad (eq. 39)."""
    if inv_bmax > 0.0:
        fl = 1.0 - heel * inv_bmax if heel > 0.0 else 1.0
        fr = 1.0 + heel * inv_bmax if heel < 0.0 else 1.0
        return (0.0 if fl < 0.0 else fl), (0.0 if fr < 0.0 else fr)
    return 1.0, 1.0


def _wave_forces(
    kk: float,
    wh: float,
    om: float,
    cwd: float,
    swd: float,
    wdir: float,
    length: float,
    beam: float,
    draft: float,
    rho_g: float,
    x: float,
    y: float,
    psi: float,
    t: float,
) -> tuple[float, float, float]:
    """Regular waves (eq. 11-12), the thesis's Froude-Krylov forces (X, Y, N) at the boat's
    position (m) and heading (rad) at time ``t`` s: wave number ``kk``, height ``wh``, angular
    frequency ``om``, travel direction ``wdir`` (its cos/sin ``cwd``/``swd``)."""
    chi = wdir - psi
    b = 0.5 * kk * length * _cos(chi)
    c = 0.5 * kk * beam * _sin(chi)
    phase = kk * (x * cwd + y * swd) - om * t
    slope = -0.5 * kk * wh * _sin(phase)
    xi = 0.5 * wh * _cos(phase)
    a = rho_g * (1.0 - _exp(-kk * draft)) / (kk * kk)
    sb = _sin(b)
    sc = _sin(c)
    if -1e-4 < b < 1e-4:
        sb_b, gb = 1.0 - b * b / 6.0, -b / 3.0
    else:
        sb_b, gb = sb / b, (b * _cos(b) - sb) / (b * b)
    if -1e-4 < c < 1e-4:
        sc_c, gc = 1.0 - c * c / 6.0, -c / 3.0
    else:
        sc_c, gc = sc / c, (c * _cos(c) - sc) / (c * c)
    xwv = 2.0 * a * beam * sb * sc_c * slope
    ywv = -2.0 * a * length * sb_b * sc * slope
    nwv = a * kk * (beam * beam * sb * gc + length * length * sc * gb) * xi
    return xwv, ywv, nwv


def _eval(
    k: tuple,
    e: tuple,
    x: float,
    y: float,
    psi: float,
    u: float,
    v: float,
    r: float,
    heel: float,
    dl: float,
    dr: float,
    sl: float,
    t: float,
    full: bool,
) -> tuple:
    """Forces at one state. Returns (X_hydro, Y_hydro, N_tot, heel_target, uc, vc) where the
    hydro sums exclude the current terms (so u_dot = X/m + v r exactly), or the whole
    breakdown when ``full``."""
    # fmt: off
    (
        m, iz, ksail, mast_x, ce_d, ce_h, s_sl, s_st, s_w, s_cd0, s_ki, s_cdf, krud, rx, ry,
        r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, inv_bmax, du, dv, dyaw, du1, dv1, dyaw1, kwind,
        length, cx, cy, cn, inv_wgm, _tau, rho_g, beam, draft, hull_speed, dwave, thrust,
    ) = k
    # fmt: on
    wn, we, cn_, ce_, has_waves, wh, kk, om, cwd, swd, wdir = e
    cps = _cos(psi)
    sps = _sin(psi)
    # Current in the body frame; the boat's velocity over ground is (u + uc, v + vc).
    uc = cn_ * cps + ce_ * sps
    vc = ce_ * cps - cn_ * sps
    # Apparent wind: air velocity relative to the boat, body frame (fig. 4).
    wx = wn * cps + we * sps - u - uc
    wy = we * cps - wn * sps - v - vc
    aws2 = wx * wx + wy * wy
    if aws2 > 1e-18:
        aws = _sqrt(aws2)
        ca = -wx / aws  # cos/sin of the apparent wind angle (direction it comes from)
        sa = -wy / aws
        awa = _atan2(sa, ca)
    else:
        aws = 0.0
        ca, sa, awa = 1.0, 0.0, 0.0
    # Sail (eq. 3-6): F_R = L sin(awa) - D cos(awa) forward, heeling force to leeward.
    cl, cd = foil_lift_drag(awa + sl, s_sl, s_st, s_w, s_cd0, s_ki, s_cdf)
    ch = _cos(heel)
    sh = _sin(heel)
    qs = ksail * aws2 * ch * ch
    xs = qs * (cl * sa - cd * ca)
    ys = -qs * (cl * ca + cd * sa)
    xce = mast_x - ce_d * _cos(sl)
    yce = ce_d * _sin(sl) + ce_h * sh
    ns = xce * ys - yce * xs
    # Rudders (eq. 7-9, 39): the windward rudder lifts out as the heel grows.
    fl, fr = _rudder_immersion(heel, inv_bmax)
    xl, yl, nl, al, _ = _rudder(krud, rx, -ry, r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, fl, u, v, r, dl)
    xr, yr, nr, ar, _ = _rudder(krud, rx, ry, r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, fr, u, v, r, dr)
    # Damping (eq. 10).
    xd = -(du * (u if u >= 0.0 else -u) + du1) * u
    if u > hull_speed:
        xd -= dwave * (u - hull_speed) * (u - hull_speed)
    xd += thrust  # an engine pushes against the surge damping (0 for a sailing boat)
    yd = -(dv * (v if v >= 0.0 else -v) + dv1) * v
    nd = -(dyaw * (r if r >= 0.0 else -r) + dyaw1) * r  # as in predict_yaw_rates
    # Hull windage.
    qw = kwind * aws2
    xw = -qw * cx * ca
    yw = -qw * cy * sa
    nw = -2.0 * qw * length * cn * sa * ca
    # Regular waves (eq. 11-12), Froude-Krylov forces of the thesis.
    xwv, ywv, nwv = (
        _wave_forces(kk, wh, om, cwd, swd, wdir, length, beam, draft, rho_g, x, y, psi, t)
        if has_waves
        else (0.0, 0.0, 0.0)
    )
    # Quasi-static heel: heeling moment of the sail against the righting moment.
    hm = ys * ce_h * inv_wgm  # Y_sail < 0 (to port) heels to port (heel < 0)
    heel_t = _asin(1.0 if hm > 1.0 else (-1.0 if hm < -1.0 else hm))
    xh = xs + xl + xr + xd + xw + xwv
    yh = ys + yl + yr + yd + yw + ywv
    ntot = ns + nl + nr + nd + nw + nwv
    if not full:
        return xh, yh, ntot, heel_t, uc, vc
    xc = -m * vc * r
    yc = m * uc * r
    return (
        (xs, ys, ns),
        (xl, yl, nl),
        (xr, yr, nr),
        (xd, yd, nd),
        (xc, yc, 0.0),
        (xw, yw, nw),
        (xwv, ywv, nwv),
        (xh + xc, yh + yc, ntot),
        aws,
        awa,
        wrap_pi(awa + sl),
        heel_t,
        wrap_pi(al),
        wrap_pi(ar),
        (xh / m + v * r, yh / m - u * r, ntot / iz),
    )


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------


def apparent_wind(state: BoatState, env: Environment) -> tuple[float, float]:
    """Apparent wind at the boat: (speed m/s, angle rad).

    The angle is the direction the apparent wind comes FROM relative to the bow,
    (-pi, pi], + = from starboard. Uses the boat's velocity over ground (current included).
    """
    wn, we, cn_, ce_ = env._k[:4]
    cps = _cos(state.heading)
    sps = _sin(state.heading)
    uc = cn_ * cps + ce_ * sps
    vc = ce_ * cps - cn_ * sps
    wx = wn * cps + we * sps - state.u - uc
    wy = we * cps - wn * sps - state.v - vc
    aws = math.hypot(wx, wy)
    if aws < 1e-9:
        return 0.0, 0.0
    return aws, wrap_pi(_atan2(-wy, -wx))


def _eval_at(
    params: BoatParams,
    state: BoatState,
    env: Environment,
    rudder_left: float,
    rudder_right: float,
    sail: float,
    t: float,
    full: bool,
) -> Any:
    """:func:`_eval` at ``state`` with these actuator angles (rad) at time t (s)."""
    return _eval(
        params._k,
        env._k,
        state.x,
        state.y,
        state.heading,
        state.u,
        state.v,
        state.yaw_rate,
        state.heel,
        rudder_left,
        rudder_right,
        sail,
        t,
        full,
    )


def compute_forces(
    params: BoatParams, state: BoatState, env: Environment, act: Actuators, t: float = 0.0
) -> Forces:
    """Full force breakdown (body frame) at ``state`` with actuators ``act`` at time t (s)."""
    res = _eval_at(params, state, env, act.rudder_left, act.rudder_right, act.sail, t, True)
    # mypy cannot see the fixed lengths of the slices of the packed result
    return Forces(*res[:11], state.heel, *res[11:])  # type: ignore[call-arg]


def _side_sign(side: str) -> float:
    if side == "left":
        return -1.0
    if side == "right":
        return 1.0
    raise ModelError(f"rudder side must be 'left' or 'right', got {side!r}")


def _area_factor(k: tuple, heel: float, sign: float) -> float:
    inv_bmax = k[21]
    if inv_bmax <= 0.0:
        return 1.0
    # left (sign -1) lifts out when heel > 0; right (sign +1) when heel < 0
    f = 1.0 - abs(heel) * inv_bmax if sign * heel < 0.0 else 1.0
    return 0.0 if f < 0.0 else f


def rudder_forces(params: BoatParams, state: BoatState, rudder_angle: float, side: str) -> Triple:
    """(X, Y, N) of one rudder ("left"|"right") at ``rudder_angle`` rad, eq. 7-9 and 39."""
    k = params._k
    sign = _side_sign(side)
    fx, fy, n, _, _ = _rudder(  # type: ignore[call-arg]  # k[15:21] is six constants
        k[12],
        k[13],
        sign * k[14],
        *k[15:21],
        _area_factor(k, state.heel, sign),
        state.u,
        state.v,
        state.yaw_rate,
        rudder_angle,
    )
    return fx, fy, n


def rudder_moment(
    params: BoatParams, state: BoatState, env: Environment, rudder_angle: float, side: str, t: float = 0.0
) -> float:
    """Yaw moment N (N·m, + bow to starboard) of one rudder ("left"|"right") at
    ``rudder_angle`` (rad), with the heel-dependent area of eq. 39 when enabled.

    ``env`` and ``t`` are accepted for symmetry with :func:`moment_without_rudders`; the
    rudder sees only the water-relative flow.
    """
    return rudder_forces(params, state, rudder_angle, side)[2]


class RudderMomentCurve:
    """Total yaw moment (N·m) of the rudders in ``sides`` as a function of their common
    angle (rad), at a fixed ``state``: the same eq. 7-9 and 39 as :func:`rudder_moment`.

    The flow at each rudder does not depend on the rudder angle, so the speed, water angle
    and moment arms are worked out once here and one call costs two foil evaluations: the
    rudder inversion evaluates the moment many times per control step at one state.
    With ``N = rx Y - ry X`` and the lift/drag split of :func:`_rudder`, the moment of one
    rudder is ``A c_l(a - w) + B c_d(a - w)`` with constants A, B and water angle w.
    """

    __slots__ = ("_terms", "_foil")

    def __init__(
        self, params: BoatParams, state: BoatState, sides: tuple[str, ...] = ("left", "right")
    ) -> None:
        k = params._k
        kq, rx = k[12], k[13]
        self._foil = tuple(k[15:21])
        terms = []
        for side in sides:
            sign = _side_sign(side)
            ry = sign * k[14]
            upx = state.u - state.yaw_rate * ry
            upy = state.v + state.yaw_rate * rx
            spd2 = upx * upx + upy * upy
            if spd2 < 1e-18:
                continue  # a rudder at rest makes no force (as in _rudder)
            q = kq * _area_factor(k, state.heel, sign) * _sqrt(spd2)
            terms.append((-_atan2(upy, upx), -q * (rx * upx + ry * upy), q * (ry * upx - rx * upy)))
        self._terms = tuple(terms)

    def __call__(self, angle: float) -> float:
        """Yaw moment of the rudders at common angle ``angle`` rad, N·m (+ bow to starboard)."""
        slope, stall, width, cd0, kind, cdf = self._foil
        total = 0.0
        for wa, a_cl, b_cd in self._terms:
            cl, cd = foil_lift_drag(angle - wa, slope, stall, width, cd0, kind, cdf)
            total += a_cl * cl + b_cd * cd
        return total


def rudder_water_angle(params: BoatParams, state: BoatState, side: str) -> float:
    """Apparent water angle at one rudder (eq. 24), rad, in the rudder-angle convention:
    the rudder angle at which that rudder is aligned with the local flow (zero angle of
    attack). Includes the rotation term of eq. 9. 0 when the rudder is not moving."""
    sign = _side_sign(side)
    upx = state.u - state.yaw_rate * sign * params.rudder_y_m
    upy = state.v + state.yaw_rate * params.rudder_x_m
    if upx * upx + upy * upy < 1e-18:
        return 0.0
    return wrap_pi(-_atan2(upy, upx))


def moment_without_rudders(
    params: BoatParams, state: BoatState, env: Environment, sail: float, t: float = 0.0
) -> float:
    """n(s) of eq. 20: total yaw moment (N·m) of everything except the two rudders
    (sail, damping, current, hull wind, waves) at boom angle ``sail`` rad, time t s."""
    f = _eval_at(params, state, env, 0.0, 0.0, sail, t, True)
    return f[0][2] + f[3][2] + f[4][2] + f[5][2] + f[6][2]


def derivatives(
    params: BoatParams, state: BoatState, env: Environment, act: Actuators, t: float = 0.0
) -> tuple[float, float, float, float, float, float, float]:
    """Time derivatives (x_dot, y_dot, heading_dot, u_dot, v_dot, r_dot, heel_dot) of eq. 13
    with the NED kinematics over ground (current included)."""
    return _deriv(
        params._k,
        env._k,
        state.x,
        state.y,
        state.heading,
        state.u,
        state.v,
        state.yaw_rate,
        state.heel,
        act.rudder_left,
        act.rudder_right,
        act.sail,
        t,
    )


def _deriv(
    k: tuple,
    e: tuple,
    x: float,
    y: float,
    psi: float,
    u: float,
    v: float,
    r: float,
    heel: float,
    dl: float,
    dr: float,
    sl: float,
    t: float,
) -> tuple:
    xh, yh, n, heel_t, uc, vc = _eval(k, e, x, y, psi, u, v, r, heel, dl, dr, sl, t, False)
    m = k[0]
    tau = k[34]
    cps = _cos(psi)
    sps = _sin(psi)
    return (
        u * cps - v * sps + e[2],
        u * sps + v * cps + e[3],
        r,
        xh / m + v * r,
        yh / m - u * r,
        n / k[1],
        (heel_t - heel) / tau if tau > 0.0 else 0.0,
    )


def step(
    params: BoatParams,
    state: BoatState,
    env: Environment,
    act: Actuators,
    t: float,
    dt: float,
    method: str = "thesis",
) -> BoatState:
    """Advance the state by dt seconds from time t.

    method "thesis": the discrete update of eq. 15-16 (see module docstring);
    method "rk4": classic 4th-order Runge-Kutta on :func:`derivatives`.
    The heel follows its first-order lag (backward Euler in "thesis"), or jumps to the
    quasi-static value when ``heel_tau_s == 0``.
    """
    if not dt > 0.0:  # also catches NaN
        raise ModelError(f"time step dt must be > 0 s, got {dt!r}")
    k = params._k
    e = env._k
    x, y, psi, u, v, r, heel = (state.x, state.y, state.heading, state.u, state.v, state.yaw_rate, state.heel)
    dl, dr, sl = act.rudder_left, act.rudder_right, act.sail
    if method == "thesis":
        xh, yh, n, heel_t, _, _ = _eval(k, e, x, y, psi, u, v, r, heel, dl, dr, sl, t, False)
        m = k[0]
        tau = k[34]
        ax = xh / m
        r1 = r + n / k[1] * dt
        rdt = r1 * dt
        v1 = (v + yh / m * dt - rdt * (u + ax * dt)) / (1.0 + rdt * rdt)
        u1 = u + (ax + v1 * r1) * dt
        cps = _cos(psi)
        sps = _sin(psi)
        x1 = x + (u1 * cps - v1 * sps + e[2]) * dt
        y1 = y + (u1 * sps + v1 * cps + e[3]) * dt
        heel1 = heel + (heel_t - heel) * dt / (tau + dt) if tau > 0.0 else heel_t
        return BoatState(x1, y1, wrap_2pi(psi + rdt), u1, v1, r1, heel1)
    if method == "rk4":
        h2 = 0.5 * dt
        k1 = _deriv(k, e, x, y, psi, u, v, r, heel, dl, dr, sl, t)
        k2 = _deriv(
            k,
            e,
            x + h2 * k1[0],
            y + h2 * k1[1],
            psi + h2 * k1[2],
            u + h2 * k1[3],
            v + h2 * k1[4],
            r + h2 * k1[5],
            heel + h2 * k1[6],
            dl,
            dr,
            sl,
            t + h2,
        )
        k3 = _deriv(
            k,
            e,
            x + h2 * k2[0],
            y + h2 * k2[1],
            psi + h2 * k2[2],
            u + h2 * k2[3],
            v + h2 * k2[4],
            r + h2 * k2[5],
            heel + h2 * k2[6],
            dl,
            dr,
            sl,
            t + h2,
        )
        k4 = _deriv(
            k,
            e,
            x + dt * k3[0],
            y + dt * k3[1],
            psi + dt * k3[2],
            u + dt * k3[3],
            v + dt * k3[4],
            r + dt * k3[5],
            heel + dt * k3[6],
            dl,
            dr,
            sl,
            t + dt,
        )
        d6 = dt / 6.0
        out = [
            s0 + d6 * (a + 2.0 * b + 2.0 * c + d)
            for s0, a, b, c, d in zip((x, y, psi, u, v, r, heel), k1, k2, k3, k4, strict=False)
        ]
        if k[34] <= 0.0:
            out[6] = _eval(k, e, x, y, psi, u, v, r, heel, dl, dr, sl, t, False)[3]
        return BoatState(out[0], out[1], wrap_2pi(out[2]), out[3], out[4], out[5], out[6])
    raise ModelError(f"unknown integration method {method!r} (use 'thesis' or 'rk4')")


def predict_yaw_rate(
    params: BoatParams, state: BoatState, env: Environment, act: Actuators, t: float, dt: float
) -> float:
    """Predicted yaw rate after dt seconds (eq. 26): r + N_tot / I_z * dt, rad/s."""
    n = _eval_at(params, state, env, act.rudder_left, act.rudder_right, act.sail, t, False)[2]
    return state.yaw_rate + n / params.inertia_z_kgm2 * dt


def sway_acceleration_fn(
    params: BoatParams, state: BoatState, env: Environment, act: Actuators, t: float = 0.0
) -> Callable[[float], float]:
    """v (m/s) -> the sway acceleration dv/dt (m/s^2) of :func:`derivatives` with the sway
    velocity of ``state`` replaced by v, everything else as given: the same value bit for
    bit, without building a state and the other six derivatives per call (a root search
    over v calls it many times)."""
    k, e = params._k, env._k
    m = k[0]
    x, y, psi, u, r, heel = state.x, state.y, state.heading, state.u, state.yaw_rate, state.heel
    dl, dr, sl = act.rudder_left, act.rudder_right, act.sail

    def accel(v: float) -> float:
        return _eval(k, e, x, y, psi, u, v, r, heel, dl, dr, sl, t, False)[1] / m - u * r

    return accel


def predict_yaw_rates(
    params: BoatParams,
    state: BoatState,
    env: Environment,
    act: Actuators,
    t: float,
    dt: float,
    yaw_rates: Sequence[float],
) -> list[float]:
    """:func:`predict_yaw_rate` with each of ``yaw_rates`` (rad/s) in place of
    ``state.yaw_rate``, rad/s. The sail, windage and wave moments do not depend on the yaw
    rate and are evaluated once; the rudders and the yaw damping per rate, summed in the
    same order, so each result equals ``predict_yaw_rate`` bit for bit."""
    k = params._k
    krud, rx, ry, r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, inv_bmax = k[12:22]
    dyaw, dyaw1 = k[24], k[27]
    moments = _eval_at(params, state, env, act.rudder_left, act.rudder_right, act.sail, t, True)
    ns, nw, nwv = moments[0][2], moments[5][2], moments[6][2]
    fl, fr = _rudder_immersion(state.heel, inv_bmax)
    u, v, dl, dr = state.u, state.v, act.rudder_left, act.rudder_right
    out = []
    for r in yaw_rates:
        nl = _rudder(krud, rx, -ry, r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, fl, u, v, r, dl)[2]
        nr = _rudder(krud, rx, ry, r_sl, r_st, r_w, r_cd0, r_ki, r_cdf, fr, u, v, r, dr)[2]
        nd = -(dyaw * (r if r >= 0.0 else -r) + dyaw1) * r
        out.append(r + (ns + nl + nr + nd + nw + nwv) / params.inertia_z_kgm2 * dt)
    return out
