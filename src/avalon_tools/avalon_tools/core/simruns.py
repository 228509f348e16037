"""Scripted simulator runs that make logs where the truth is known.

* :func:`polar_sweep`: the boat holds a sweep of true wind angles, sail trimmed to the
  model polar's optimum, in several wind speeds: its log must give back the model's polar;
* :func:`motoring_sweep`: the same sweep with the sail eased (boom in the apparent wind,
  no lift) and a constant engine thrust: a log that must be judged motoring;
* :func:`excitation_run`: rudder steps and zig-zags at several speeds and sail steps on
  several points of sail, for system identification.

Each run drives :class:`avalon_sim.core.simulation.Simulation` directly (the helmsman reads
the true state: these are test rigs, not autopilots) and returns the simulator's records
(sensor samples with noise, stamped in sim time) in time order, ready for a bag.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.model import BoatParams
from avalon_common.core.polar import Polar
from avalon_sim.core.samples import ActuatorCommand, SensorEvent
from avalon_sim.core.scenario import Scenario, load_scenario
from avalon_sim.core.simulation import Simulation

KNOT = 1852.0 / 3600.0
_DEG = math.pi / 180.0

#: helmsman(sim, t) -> command, called every control period
Helm = Callable[[Simulation, float], ActuatorCommand]


def base_scenario(
    params: BoatParams,
    tws: float,
    twd: float = 0.0,
    gust_std: float = 0.0,
    wave_height_m: float = 0.0,
    seed: int = 0,
    extra: Mapping[str, Any] | None = None,
    physics_dt_s: float = 0.02,
    wave_period_s: float = 3.0,
) -> Scenario:
    """A scenario for the rigs: open water, true wind ``tws`` m/s from ``twd`` (compass rad),
    optional gusts (speed std m/s) and regular waves (height m, period s, travelling east),
    the simulator's default sensor noise (no biases), boat ``params``."""
    d: dict[str, Any] = {
        "name": "rig",
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"x_m": 0.0, "y_m": 0.0, "heading_deg": 0.0, "speed_kn": 2.0, "sail_deg": 0.0},
        "environment": {"wind": {"speed_mps": float(tws), "from_deg": math.degrees(twd)}},
        "sim": {"seed": int(seed), "duration_s": 60.0, "physics_dt_s": float(physics_dt_s)},
        "route": {"waypoints": [{"name": "far", "x_m": 100000.0, "y_m": 0.0}]},  # unused by the rigs
    }
    if gust_std > 0.0:
        d["environment"]["wind"]["gusts"] = {
            "speed_std_mps": float(gust_std),
            "speed_tau_s": 8.0,
            "dir_std_deg": 4.0,
            "dir_tau_s": 30.0,
        }
    if wave_height_m > 0.0:
        d["environment"]["waves"] = {
            "height_m": float(wave_height_m),
            "period_s": float(wave_period_s),
            "towards_deg": 90.0,
        }
    for k, v in (extra or {}).items():
        d[k] = v
    sc = load_scenario(d)
    return dataclasses.replace(sc, boat=params)


def _start(sc: Scenario, heading: float, speed: float, sail: float) -> Scenario:
    st = dataclasses.replace(sc.start, heading=heading, speed=speed, sail=sail)
    return dataclasses.replace(sc, start=st)


def run(sim: Simulation, helm: Helm, duration_s: float) -> list[SensorEvent]:
    """Step ``sim`` for ``duration_s`` with the helmsman's command each control period."""
    out: list[SensorEvent] = []
    n = int(round(duration_s / sim.control_period))
    for _ in range(n):
        out.extend(sim.step_control_period(helm(sim, sim.t)))
    return out


def heading_helm(
    target: Callable[[float], float],
    sail: Callable[[Simulation, float], float],
    kp: float = 1.2,
    kd: float = 2.0,
) -> Helm:
    """PD helmsman on the true heading towards ``target(t)`` (compass rad), boom from
    ``sail(sim, t)`` (rad); both rudders alike, within +-0.45 rad."""

    def helm(sim: Simulation, t: float) -> ActuatorCommand:
        s = sim.state
        err = wrap_pi(target(t) - s.heading)
        d = max(-0.45, min(0.45, kp * err - kd * s.yaw_rate))
        return ActuatorCommand(d, d, sail(sim, t))

    return helm


def _grid_value(polar: Polar, table: np.ndarray, tws: float, twa: float) -> float:
    """``table`` (polar grid shape) interpolated at ``tws`` m/s and |``twa``| rad; NaN cells
    are skipped along the angle, the nearest finite value is taken beyond them."""
    vals = []
    for row in table:
        ok = np.isfinite(row)
        vals.append(float(np.interp(abs(twa), polar.twa_grid[ok], row[ok])) if np.any(ok) else math.nan)
    v = np.array(vals)
    ok = np.isfinite(v)
    return float(np.interp(tws, polar.tws_grid[ok], v[ok])) if np.any(ok) else math.nan


def _polar_sail(polar: Polar, tws: float, twa_heading: float) -> float:
    """Optimal boom (rad) from ``polar`` for the wind ``twa_heading`` rad off the bow (the
    polar's table is by course angle; near enough for trimming)."""
    s = _grid_value(polar, polar.sails, tws, twa_heading)
    if not math.isfinite(s):
        s = -0.5 * abs(twa_heading)
    return s if twa_heading > 0.0 else -s


def polar_trim(polar: Polar, tws: float, twa_course: float) -> tuple[float, float]:
    """(true wind angle off the bow rad, boom rad) that sail ``twa_course`` rad (+ wind from
    starboard) off the course through the water at the polar's speed: the heading allows
    for the polar's leeway."""
    lee = _grid_value(polar, polar.leeways, tws, twa_course)
    sail = _grid_value(polar, polar.sails, tws, twa_course)
    sgn = 1.0 if twa_course > 0.0 else -1.0
    return sgn * (abs(twa_course) - (lee if math.isfinite(lee) else 0.0)), sgn * sail


def polar_sweep(
    params: BoatParams,
    polar: Polar,
    tws_list: Sequence[float],
    twa_list_deg: Sequence[float],
    hold_s: float = 120.0,
    seed: int = 0,
    physics_dt_s: float = 0.02,
) -> list[SensorEvent]:
    """Sail each true wind angle (deg off the course through the water, alternating tacks)
    for ``hold_s`` in each wind speed (m/s), heading and sail from the polar's trim (leeway
    and optimal boom). Each leg starts at its heading and the polar's speed (no tacks or
    gybes between legs); one log, the legs back to back."""
    legs = []
    for tws in tws_list:
        for i, a in enumerate(twa_list_deg):
            twa, boom = polar_trim(polar, tws, a * _DEG * (1 if i % 2 == 0 else -1))
            legs.append((params, tws, twa, polar.speed(twa, tws), boom, False))
    return _legs(legs, hold_s, seed, physics_dt_s)


def motoring_sweep(
    params: BoatParams,
    thrust_n: float,
    tws_list: Sequence[float],
    twa_list_deg: Sequence[float],
    hold_s: float = 120.0,
    seed: int = 0,
    physics_dt_s: float = 0.02,
) -> list[SensorEvent]:
    """The sweep under engine: constant thrust ``thrust_n`` N, the boom in the apparent wind
    (no lift, the sail only flogs); angles off the bow. The wind speed changes from leg to
    leg (angles outer, wind speeds inner), as it does over a passage."""
    boat = dataclasses.replace(params, thrust_n=float(thrust_n))
    legs = [
        (boat, tws, a * _DEG * (1 if i % 2 == 0 else -1), 2.5, 0.0, True)
        for i, a in enumerate(twa_list_deg)
        for tws in tws_list
    ]
    return _legs(legs, hold_s, seed, physics_dt_s)


def _legs(
    legs: list[tuple[BoatParams, float, float, float, float, bool]],
    hold_s: float,
    seed: int,
    physics_dt_s: float,
) -> list[SensorEvent]:
    """Run each (boat, tws m/s, twa off the bow rad, start speed m/s, boom rad, eased) leg in
    its own simulation, wind from north, and join the records in time."""
    out: list[SensorEvent] = []
    for k, (boat, tws, twa, speed, boom, eased) in enumerate(legs):
        sc = base_scenario(boat, tws, 0.0, seed=seed + k, physics_dt_s=physics_dt_s)
        heading = wrap_2pi(-twa)  # wind from north: heading = twd - twa

        def sail(sim: Simulation, t: float, boom: float = boom, eased: bool = eased) -> float:
            return -sim.truth.forces.apparent_wind_angle if eased else boom  # eased: alpha = 0

        sim = Simulation(_start(sc, heading, speed, boom))

        def hold(t: float, h: float = heading) -> float:
            return h

        helm = heading_helm(hold, sail)
        out.extend(_shift(run(sim, helm, hold_s), k * (hold_s + 2.0)))
    return out


def _shift(records: list[SensorEvent], dt: float) -> list[SensorEvent]:
    if dt == 0.0:
        return records
    return [dataclasses.replace(r, stamp=r.stamp + dt) for r in records]


# ---------------------------------------------------------------------------- excitation


@dataclass(frozen=True)
class ExcitationPlan:
    """The excitation run for identification: on each point of sail (true wind angle off
    the bow, deg) and each sail setting (fraction of the polar's optimal boom angle, giving
    several speeds): ``settle_s`` straight, rudder steps of +-``step_deg`` for ``step_s``
    each, then a zig-zag of +-``zigzag_deg`` heading change with +-``zigzag_rudder_deg``;
    then a sail step. Total duration: :meth:`duration_s`."""

    twa_deg: tuple[float, ...] = (50.0, 90.0, 135.0)
    sail_fractions: tuple[float, ...] = (1.0, 0.6)
    settle_s: float = 20.0
    step_deg: float = 10.0
    step_s: float = 6.0
    zigzag_deg: float = 15.0
    zigzag_rudder_deg: float = 15.0
    zigzag_s: float = 40.0

    def leg_s(self) -> float:
        """Seconds per (point of sail, sail setting)."""
        return self.settle_s + 4 * self.step_s + self.zigzag_s

    def duration_s(self) -> float:
        """Recommended duration of the whole run, s."""
        return self.leg_s() * len(self.twa_deg) * len(self.sail_fractions) * 2


def excitation_helm(plan: ExcitationPlan, polar: Polar, tws: float, twd: float) -> Helm:
    """The excitation schedule as a helmsman: both tacks of every point of sail."""
    legs = [(sgn * a * _DEG, f) for a in plan.twa_deg for sgn in (1.0, -1.0) for f in plan.sail_fractions]
    leg_s = plan.leg_s()
    state = {"zz": 1.0}

    def helm(sim: Simulation, t: float) -> ActuatorCommand:
        i = min(int(t // leg_s), len(legs) - 1)
        twa, frac = legs[i]
        tl = t - i * leg_s
        base = wrap_2pi(twd - twa)
        s = sim.state
        sail = frac * _polar_sail(polar, tws, wrap_pi(twd - s.heading))
        hold = max(-0.45, min(0.45, 1.2 * wrap_pi(base - s.heading) - 2.0 * s.yaw_rate))
        if tl < plan.settle_s:
            d = hold
        elif tl < plan.settle_s + 4 * plan.step_s:
            k = int((tl - plan.settle_s) // plan.step_s)
            d = (1.0, 0.0, -1.0, 0.0)[k] * plan.step_deg * _DEG + (0.0 if k in (0, 2) else hold)
        else:
            err = wrap_pi(s.heading - base)
            if err > plan.zigzag_deg * _DEG:
                state["zz"] = -1.0
            elif err < -plan.zigzag_deg * _DEG:
                state["zz"] = 1.0
            d = state["zz"] * plan.zigzag_rudder_deg * _DEG
        return ActuatorCommand(d, d, sail)

    return helm


def excitation_run(
    params: BoatParams,
    polar: Polar,
    tws: float = 5.0,
    plan: ExcitationPlan = ExcitationPlan(),
    gust_std: float = 0.5,
    wave_height_m: float = 0.2,
    seed: int = 0,
    physics_dt_s: float = 0.02,
    wave_period_s: float = 3.0,
) -> list[SensorEvent]:
    """The excitation run sailed by ``params`` in ``tws`` m/s from north with gusts and
    regular waves (``wave_height_m``, ``wave_period_s``); returns the records."""
    sc = base_scenario(
        params,
        tws,
        0.0,
        gust_std=gust_std,
        wave_height_m=wave_height_m,
        seed=seed,
        physics_dt_s=physics_dt_s,
        wave_period_s=wave_period_s,
    )
    twa0 = plan.twa_deg[0] * _DEG
    sim = Simulation(_start(sc, wrap_2pi(-twa0), polar.speed(twa0, tws), _polar_sail(polar, tws, twa0)))
    return run(sim, excitation_helm(plan, polar, tws, 0.0), plan.duration_s())


# ---------------------------------------------------------------------------- heading tracking


def heading_tracking_rms(
    boat: BoatParams,
    sailor_params: BoatParams,
    tws: float = 5.0,
    headings_deg: Sequence[float] = (90.0, 60.0, 120.0, 80.0, 140.0, 100.0),
    hold_s: float = 30.0,
    gust_std: float = 0.5,
    seed: int = 0,
    wave_height_m: float = 0.0,
    wave_period_s: float = 3.5,
) -> tuple[float, float]:
    """RMS heading error (rad) of the project's sailor (``avalon_control.core.sailor``,
    model-based rudder inversion with ``sailor_params``) steering ``boat`` in the simulator
    through heading steps (deg, wind from north, ``hold_s`` each), with sensor noise and
    gusts and optional regular waves. Same seed, same gusts, waves and noise whatever
    ``sailor_params``. Returns (true heading RMS, low-frequency RMS): the second with the
    error averaged over two wave periods (centred), i.e. without the wave-frequency yaw a
    wave-filtered autopilot deliberately leaves alone; equal to the first in a flat sea."""
    from avalon_control.core.inputs import InputLatch
    from avalon_control.core.sailor import Sailor
    from avalon_sim.core.samples import ActuatorStateSample, GpsVel, ImuSample, WindSample

    sc = base_scenario(
        boat, tws, 0.0, gust_std=gust_std, seed=seed, wave_height_m=wave_height_m, wave_period_s=wave_period_s
    )
    sc = _start(sc, headings_deg[0] * _DEG, 2.0, -0.6)
    sim = Simulation(sc)
    sailor = Sailor(sailor_params)
    latch = InputLatch()
    errors: list[float] = []
    cmd = ActuatorCommand(0.0, 0.0, -0.6)
    n = int(round(hold_s * len(headings_deg) / sim.control_period))
    for _ in range(n):
        records = sim.step_control_period(cmd)
        t = sim.t
        for r in records:
            if isinstance(r, ImuSample):
                latch.on_imu(r.heading, r.yaw_rate, r.roll, r.stamp)
            elif isinstance(r, WindSample):
                latch.on_wind(r.angle, r.speed)
            elif isinstance(r, GpsVel):
                latch.on_gps_vel(r.vel_north, r.vel_east, r.stamp)
            elif isinstance(r, ActuatorStateSample):
                latch.on_actuators(r.rudder_left, r.rudder_right, r.sail)
        target = headings_deg[min(int(t // hold_s), len(headings_deg) - 1)] * _DEG
        latch.on_heading_cmd(target)
        act, _ = sailor.update(t, latch.inputs())
        cmd = ActuatorCommand(act.rudder_left, act.rudder_right, act.sail)
        errors.append(wrap_pi(target - sim.state.heading))
    e = np.array(errors)
    rms = float(np.sqrt(np.mean(e * e)))
    if wave_height_m <= 0.0:
        return rms, rms
    n_avg = max(1, int(round(2.0 * wave_period_s / sim.control_period)))
    e_lf = np.convolve(e, np.ones(n_avg) / n_avg, mode="same")
    return rms, float(np.sqrt(np.mean(e_lf * e_lf)))
