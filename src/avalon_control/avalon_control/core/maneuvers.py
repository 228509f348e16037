"""Maneuver tests of thesis ch. 4.2-4.3: spiral, reverse spiral and zig-zag.

Pure functions that return data; :func:`plot_spiral`, :func:`plot_reverse_spiral` and
:func:`plot_zigzag` draw PNGs with matplotlib (Agg). ``scripts/avalon maneuver`` runs them.

The boat runs in a small world built on the shared model's public API
(:func:`avalon_common.core.model.derivatives`, classic RK4) with servos like the simulator's
(first-order lag + slew limit + travel), IMU noise from a seeded generator and, for the
spiral tests, the thesis's motor ship: a constant surge force (``thrust_n``) with the sail
neglected (sail area ~0, no wind). The model's ``step`` has no hook for an extra force, so
the world integrates ``derivatives`` itself and adds ``thrust_n / mass`` to the surge
acceleration.

* Spiral (fig. 20), open loop: the rudder is set to +15 deg, the boat settles to a steady
  yaw rate, the rudder is reduced stepwise to -15 deg and back to +15 deg; steady yaw rate
  against rudder angle. A single curve means a directionally stable boat; a loop
  (hysteresis) means instability, the larger the worse.
* Reverse spiral, closed loop: a staircase of desired yaw rates, down and back up; the
  mean rudder each controller needs at each step is recorded. The new controller receives
  the yaw rate directly (PID 1 bypassed, as in the thesis's tuning, sec. 4.3); the old
  heading PID, which has no yaw-rate input, follows the equivalent heading ramp. The loop
  area between the down and up branches (rudder over desired yaw rate) measures how much
  the rudder a controller needs depends on history, i.e. its hysteresis.
* Zig-zag (fig. 27): a square-wave heading profile through the full cascade; desired and
  actual yaw rate and the yaw-rate overshoot per swing.

Units: SI and radians throughout (plots in degrees).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.model import (
    Actuators,
    BoatParams,
    BoatState,
    Environment,
    apparent_wind,
    derivatives,
)

from .errors import ControlError
from .sailor import Sailor, SailorConfig, SailorInputs, thesis_config

DEG = math.pi / 180.0


# --------------------------------------------------------------------------------------
# The world
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WorldSetup:
    """The maneuver world.

    Attributes:
        params: boat parameters (the motor ship replaces the sail area by ~0).
        motor_ship: constant surge force, sail neglected, no wind (thesis 4.2).
        thrust_n: the motor ship's surge force, N.
        start_speed_mps: initial surge speed, m/s.
        start_heading: compass rad.
        true_wind_speed, true_wind_dir: wind when not a motor ship (m/s, compass rad from).
        wave_height_m, wave_period_s, wave_dir: regular waves (0 height = none).
        physics_dt_s: integration step, s. control_period_s: controller period, s.
        servo_tau_s, servo_rate_rps: rudder/sail servo lag (s) and slew limit (rad/s).
        heading_noise, yaw_rate_noise, roll_noise: IMU 1-sigma noise (rad, rad/s, rad).
        vel_noise_mps: GPS velocity 1-sigma noise, m/s.
        wind_angle_noise: wind vane 1-sigma noise, rad.
    """

    params: BoatParams = field(default_factory=BoatParams)
    motor_ship: bool = True
    thrust_n: float = 160.0
    start_speed_mps: float = 2.5
    start_heading: float = 0.0
    true_wind_speed: float = 0.0
    true_wind_dir: float = 0.0
    wave_height_m: float = 0.0
    wave_period_s: float = 3.0
    wave_dir: float = 0.0
    physics_dt_s: float = 0.05
    control_period_s: float = 0.1
    servo_tau_s: float = 0.1
    servo_rate_rps: float = 60.0 * DEG
    sail_servo_rate_rps: float = 20.0 * DEG
    heading_noise: float = 0.5 * DEG
    yaw_rate_noise: float = 0.3 * DEG
    roll_noise: float = 0.3 * DEG
    vel_noise_mps: float = 0.05
    wind_angle_noise: float = 3.0 * DEG

    def __post_init__(self) -> None:
        if not 0.0 < self.physics_dt_s <= self.control_period_s:
            raise ControlError("maneuver physics_dt_s must be > 0 and <= control_period_s")
        ratio = self.control_period_s / self.physics_dt_s
        if abs(ratio - round(ratio)) > 1e-6:
            raise ControlError("maneuver control_period_s must be a multiple of physics_dt_s")
        if self.thrust_n < 0.0:
            raise ControlError("maneuver thrust_n must be >= 0")

    @property
    def boat(self) -> BoatParams:
        """The parameters the world (and the controller's model) use."""
        if self.motor_ship:
            return replace(self.params, sail_area_m2=1e-9)
        return self.params

    @property
    def environment(self) -> Environment:
        """The (constant) environment."""
        tws = 0.0 if self.motor_ship else self.true_wind_speed
        return Environment(
            tws,
            self.true_wind_dir,
            wave_height=self.wave_height_m,
            wave_period=self.wave_period_s if self.wave_height_m > 0 else 0.0,
            wave_dir=self.wave_dir,
        )


class World:
    """The boat in the maneuver world; one :meth:`advance` per control period."""

    def __init__(self, setup: WorldSetup, seed: int = 0) -> None:
        self.setup = setup
        self.params = setup.boat
        self.env = setup.environment
        self.rng = np.random.default_rng(seed)
        self.state = BoatState(0.0, 0.0, setup.start_heading, setup.start_speed_mps, 0.0, 0.0)
        self.rudder = [0.0, 0.0]
        self.sail = 0.0
        self.t = 0.0
        self._n_sub = int(round(setup.control_period_s / setup.physics_dt_s))
        self._thrust_acc = (setup.thrust_n / self.params.mass_kg) if setup.motor_ship else 0.0

    def _servo(self, angle: float, cmd: float, limit: float, rate: float, dt: float) -> float:
        s = self.setup
        target = min(max(cmd, -limit), limit)
        gain = 1.0 - math.exp(-dt / s.servo_tau_s) if s.servo_tau_s > 0 else 1.0
        step = (target - angle) * gain
        m = rate * dt
        return angle + min(max(step, -m), m)

    def _deriv(self, st: tuple, act: Actuators, t: float) -> tuple:
        d = derivatives(self.params, BoatState(*st), self.env, act, t)
        return (d[0], d[1], d[2], d[3] + self._thrust_acc, d[4], d[5], d[6])

    def advance(
        self, rudder_left: float, rudder_right: float, sail: float, blocked: dict[str, float] | None = None
    ) -> None:
        """Follow the command for one control period (RK4 on the model's derivatives)."""
        s = self.setup
        dt = s.physics_dt_s
        lim = self.params.rudder_limit_rad
        blocked = blocked or {}
        for _ in range(self._n_sub):
            for i, (side, cmd) in enumerate((("left", rudder_left), ("right", rudder_right))):
                if side in blocked:
                    self.rudder[i] = blocked[side]
                else:
                    self.rudder[i] = self._servo(self.rudder[i], cmd, lim, s.servo_rate_rps, dt)
            self.sail = self._servo(self.sail, sail, math.pi / 2, s.sail_servo_rate_rps, dt)
            act = Actuators(self.rudder[0], self.rudder[1], self.sail)
            x0 = (
                self.state.x,
                self.state.y,
                self.state.heading,
                self.state.u,
                self.state.v,
                self.state.yaw_rate,
                self.state.heel,
            )
            t = self.t
            h2 = 0.5 * dt
            k1 = self._deriv(x0, act, t)
            k2 = self._deriv(tuple(a + h2 * b for a, b in zip(x0, k1, strict=False)), act, t + h2)
            k3 = self._deriv(tuple(a + h2 * b for a, b in zip(x0, k2, strict=False)), act, t + h2)
            k4 = self._deriv(tuple(a + dt * b for a, b in zip(x0, k3, strict=False)), act, t + dt)
            x1 = [
                a + dt / 6.0 * (b + 2 * c + 2 * d + e)
                for a, b, c, d, e in zip(x0, k1, k2, k3, k4, strict=False)
            ]
            x1[2] = wrap_2pi(x1[2])
            self.state = BoatState(*x1)
            self.t += dt

    def measure(self, heading_cmd: float = math.nan, yaw_rate_cmd: float = math.nan) -> SailorInputs:
        """Noisy sensor view of the state, as the sailor sees it."""
        s = self.setup
        st = self.state
        g = self.rng.standard_normal(6)
        aws, awa = apparent_wind(st, self.env)
        c, sn = math.cos(st.heading), math.sin(st.heading)
        vn = st.u * c - st.v * sn
        ve = st.u * sn + st.v * c
        return SailorInputs(
            heading_cmd=heading_cmd,
            heading=wrap_2pi(st.heading + s.heading_noise * g[0]),
            yaw_rate=st.yaw_rate + s.yaw_rate_noise * g[1],
            heel=st.heel + s.roll_noise * g[2],
            apparent_wind_speed=aws,
            apparent_wind_angle=wrap_pi(awa + s.wind_angle_noise * g[3]),
            vel_north=vn + s.vel_noise_mps * g[4],
            vel_east=ve + s.vel_noise_mps * g[5],
            rudder_left_measured=self.rudder[0],
            rudder_right_measured=self.rudder[1],
            sail_measured=self.sail,
            yaw_rate_cmd=yaw_rate_cmd,
        )


def make_sailor(controller: str, setup: WorldSetup, config: SailorConfig | None = None) -> Sailor:
    """A Sailor for ``controller`` "new" (yaw-rate cascade) or "old" (heading PID) that uses
    the world's boat parameters (leeway correction off: the maneuvers measure steering).
    Without ``config`` the controllers run as in the thesis's trials (figs. 20, 27): on the
    IMU signals, no wave filter, no rudder shaping (:func:`thesis_config`)."""
    if controller not in ("new", "old"):
        raise ControlError(f"controller must be 'new' or 'old', got {controller!r}")
    sailor = Sailor(setup.boat, config or thesis_config())
    sailor.set_param("rudder_mode", "yaw_rate_cascade" if controller == "new" else "heading_pid")
    sailor.set_param("leeway.enabled", False)
    sailor.set_param("control_period_s", setup.control_period_s)
    return sailor


def loop_area(x: ArrayLike, y_down: ArrayLike, y_up: ArrayLike) -> float:
    """Area enclosed by a hysteresis loop given as two branches over a common x grid:
    ``|integral of (y_down - y_up) dx|`` (trapezoid), i.e. the shoelace area of the closed
    curve down-branch-then-up-branch. Units: x unit times y unit; 0 for a single-valued
    curve. Being signed inside the integral, zero-mean measurement noise on the branches
    averages out instead of adding up, while a real loop (one branch consistently above
    the other) accumulates."""
    xa = np.asarray(x, dtype=float)
    gap = np.asarray(y_down, dtype=float) - np.asarray(y_up, dtype=float)
    order = np.argsort(xa)
    xs, gs = xa[order], gap[order]
    return float(abs(np.sum(0.5 * (gs[1:] + gs[:-1]) * np.diff(xs))))


# --------------------------------------------------------------------------------------
# Spiral (open loop)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SpiralResult:
    """Open-loop spiral: rudder grid (rad, from +max down) and steady yaw rates (rad/s) on
    the way down and back up, at the same rudder angles; loop area (rad * rad/s)."""

    rudder: np.ndarray
    yaw_rate_down: np.ndarray
    yaw_rate_up: np.ndarray
    speed_down: np.ndarray
    speed_up: np.ndarray
    loop_area: float


def spiral_test(
    setup: WorldSetup = WorldSetup(),
    *,
    max_rudder: float = 15.0 * DEG,
    step: float = 2.5 * DEG,
    settle_s: float = 25.0,
    average_s: float = 5.0,
    seed: int = 0,
) -> SpiralResult:
    """Thesis 4.2 spiral test: rudder +max -> -max -> +max in ``step`` increments, settling
    ``settle_s`` at each and averaging the true yaw rate over the last ``average_s``."""
    if not 0 < step <= max_rudder or settle_s <= average_s or average_s <= 0:
        raise ControlError("spiral: need 0 < step <= max_rudder and settle_s > average_s > 0")
    n = int(round(2 * max_rudder / step))
    grid = np.linspace(max_rudder, -max_rudder, n + 1)
    world = World(setup, seed)
    per = setup.control_period_s
    n_settle = int(round(settle_s / per))
    n_avg = int(round(average_s / per))

    def hold(delta: float) -> tuple[float, float]:
        r, u = [], []
        for k in range(n_settle):
            world.advance(delta, delta, 0.0)
            if k >= n_settle - n_avg:
                r.append(world.state.yaw_rate)
                u.append(world.state.u)
        return float(np.mean(r)), float(np.mean(u))

    down = [hold(float(d)) for d in grid]
    up_rev = [hold(float(d)) for d in grid[::-1][1:]]
    up = [down[-1]] + up_rev
    up_on_grid = up[::-1]  # back to the grid order (+max first)
    r_down = np.array([d[0] for d in down])
    r_up = np.array([d[0] for d in up_on_grid])
    return SpiralResult(
        grid,
        r_down,
        r_up,
        np.array([d[1] for d in down]),
        np.array([d[1] for d in up_on_grid]),
        loop_area(grid, r_down, r_up),
    )


# --------------------------------------------------------------------------------------
# Reverse spiral (closed loop)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReverseSpiralResult:
    """Closed-loop reverse spiral of one controller.

    yaw_rate_cmd: desired yaw rate grid (rad/s, from +max down); rudder_down/up: mean rudder
    (rad) over the last ``average_s`` of each step; yaw_rate_down/up: mean measured (true)
    yaw rate (rad/s); loop_area: area between the rudder branches (rad * rad/s).
    t, yaw_rate, yaw_rate_desired, rudder: the full time series (s, rad/s, rad/s, rad).
    """

    controller: str
    yaw_rate_cmd: np.ndarray
    rudder_down: np.ndarray
    rudder_up: np.ndarray
    yaw_rate_down: np.ndarray
    yaw_rate_up: np.ndarray
    loop_area: float
    t: np.ndarray
    yaw_rate: np.ndarray
    yaw_rate_desired: np.ndarray
    rudder: np.ndarray


def reverse_spiral_test(
    controller: str,
    setup: WorldSetup = WorldSetup(),
    *,
    max_yaw_rate: float = 10.0 * DEG,
    step: float = 2.5 * DEG,
    settle_s: float = 8.0,
    average_s: float = 3.0,
    seed: int = 0,
    config: SailorConfig | None = None,
) -> ReverseSpiralResult:
    """Closed-loop reverse spiral for ``controller`` "new" or "old" (see module docstring).

    The desired yaw rate steps from +max to -max and back by ``step``, ``settle_s`` per
    step; the mean rudder and yaw rate over the last ``average_s`` of each step are kept.
    """
    if not 0 < step <= max_yaw_rate or settle_s <= average_s or average_s <= 0:
        raise ControlError("reverse spiral: need 0 < step <= max and settle_s > average_s > 0")
    sailor = make_sailor(controller, setup, config)
    n = int(round(2 * max_yaw_rate / step))
    grid = np.linspace(max_yaw_rate, -max_yaw_rate, n + 1)
    schedule = np.concatenate([grid, grid[::-1][1:]])
    world = World(setup, seed)
    per = setup.control_period_s
    n_settle = int(round(settle_s / per))
    n_avg = int(round(average_s / per))
    heading_ref = setup.start_heading
    # lead-in: settle on the first yaw rate before recording
    ts, rs, rds, ds = [], [], [], []
    means: list[tuple[float, float]] = []
    for j, r_cmd in enumerate([schedule[0], *schedule]):
        acc_d, acc_r = [], []
        for k in range(n_settle):
            heading_ref = wrap_2pi(heading_ref + r_cmd * per)
            if controller == "new":
                inp = world.measure(yaw_rate_cmd=float(r_cmd))
            else:
                inp = world.measure(heading_cmd=heading_ref)
            cmd, _ = sailor.update(world.t, inp)
            world.advance(cmd.rudder_left, cmd.rudder_right, cmd.sail)
            if j > 0:
                ts.append(world.t)
                rs.append(world.state.yaw_rate)
                rds.append(float(r_cmd))
                ds.append(0.5 * (world.rudder[0] + world.rudder[1]))
            if k >= n_settle - n_avg:
                acc_d.append(0.5 * (world.rudder[0] + world.rudder[1]))
                acc_r.append(world.state.yaw_rate)
        if j > 0:
            means.append((float(np.mean(acc_d)), float(np.mean(acc_r))))
    m = len(grid)
    down = means[:m]
    up = [down[-1]] + means[m:]
    up_on_grid = up[::-1]
    d_down = np.array([d[0] for d in down])
    d_up = np.array([d[0] for d in up_on_grid])
    return ReverseSpiralResult(
        controller,
        grid,
        d_down,
        d_up,
        np.array([d[1] for d in down]),
        np.array([d[1] for d in up_on_grid]),
        loop_area(grid, d_down, d_up),
        np.array(ts),
        np.array(rs),
        np.array(rds),
        np.array(ds),
    )


# --------------------------------------------------------------------------------------
# Zig-zag
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ZigzagResult:
    """Zig-zag run: time series (s; rad/s; rad) and the yaw-rate overshoot per swing (%)."""

    t: np.ndarray
    heading_cmd: np.ndarray
    heading: np.ndarray
    yaw_rate_desired: np.ndarray
    yaw_rate: np.ndarray
    rudder: np.ndarray
    overshoot_pct: np.ndarray

    @property
    def max_overshoot_pct(self) -> float:
        """Largest yaw-rate overshoot over all swings, %."""
        return float(np.max(self.overshoot_pct)) if self.overshoot_pct.size else 0.0


def yaw_rate_overshoot(
    t: ArrayLike,
    desired: ArrayLike,
    actual: ArrayLike,
    switch_times: Sequence[float],
    min_peak: float = 0.5 * DEG,
) -> np.ndarray:
    """Overshoot (%) of the actual over the desired yaw rate in each swing.

    A swing runs from one heading switch to the next; in it the overshoot is
    ``(peak |actual| - peak |desired|) / peak |desired| * 100`` in the desired direction,
    clipped at 0 (never negative). Swings whose desired peak is below ``min_peak`` rad/s
    are skipped.
    """
    ta = np.asarray(t, dtype=float)
    rd = np.asarray(desired, dtype=float)
    ra = np.asarray(actual, dtype=float)
    edges = [*switch_times, ta[-1] + 1e-9]
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=False):
        sel = (ta >= a) & (ta < b)
        if not np.any(sel):
            continue
        seg_d, seg_a = rd[sel], ra[sel]
        i = int(np.argmax(np.abs(seg_d)))
        peak_d = abs(seg_d[i])
        if peak_d < min_peak:
            continue
        sign = math.copysign(1.0, seg_d[i])
        peak_a = float(np.max(sign * seg_a))
        out.append(max(0.0, (peak_a - peak_d) / peak_d * 100.0))
    return np.array(out)


def zigzag_test(
    setup: WorldSetup | None = None,
    *,
    amplitude: float = 20.0 * DEG,
    half_period_s: float = 15.0,
    swings: int = 4,
    lead_in_s: float = 5.0,
    seed: int = 0,
    config: SailorConfig | None = None,
) -> ZigzagResult:
    """Zig-zag heading profile (fig. 27) through the new controller's full cascade.

    The heading command alternates between start +amplitude and start -amplitude every
    ``half_period_s``, ``swings`` times, after ``lead_in_s`` on the start heading. Default
    world: sailing on a beam reach in 6 m/s wind (not the motor ship).
    """
    if setup is None:
        setup = WorldSetup(
            motor_ship=False,
            true_wind_speed=6.0,
            true_wind_dir=270.0 * DEG,
            start_heading=0.0,
            start_speed_mps=2.0,
        )
    sailor = make_sailor("new", setup, config)
    world = World(setup, seed)
    per = setup.control_period_s
    base = setup.start_heading
    switches = [lead_in_s + i * half_period_s for i in range(swings)]
    total = lead_in_s + swings * half_period_s
    cols: dict[str, list[float]] = {k: [] for k in ("t", "hc", "h", "rd", "r", "d")}
    n = int(round(total / per))
    for _ in range(n):
        t = world.t
        idx = sum(1 for s in switches if t >= s - 1e-9)
        hc = base if idx == 0 else wrap_2pi(base + (amplitude if idx % 2 else -amplitude))
        cmd, status = sailor.update(t, world.measure(heading_cmd=hc))
        world.advance(cmd.rudder_left, cmd.rudder_right, cmd.sail)
        for k, v in (
            ("t", t),
            ("hc", hc),
            ("h", world.state.heading),
            ("rd", status.yaw_rate_desired),
            ("r", world.state.yaw_rate),
            ("d", 0.5 * (world.rudder[0] + world.rudder[1])),
        ):
            cols[k].append(v)
    arr = {k: np.array(v) for k, v in cols.items()}
    over = yaw_rate_overshoot(arr["t"], arr["rd"], arr["r"], switches)
    return ZigzagResult(arr["t"], arr["hc"], arr["h"], arr["rd"], arr["r"], arr["d"], over)


# --------------------------------------------------------------------------------------
# Plots (matplotlib, Agg)
# --------------------------------------------------------------------------------------


def _pyplot() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_spiral(result: SpiralResult, path: str | Path) -> Path:
    """Fig. 20: steady yaw rate (deg/s) over rudder angle (deg), down and up; PNG at path."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    d = np.degrees(result.rudder)
    ax.plot(d, np.degrees(result.yaw_rate_down), "o-", label="rudder decreasing")
    ax.plot(d, np.degrees(result.yaw_rate_up), "s--", label="rudder increasing")
    ax.set_xlabel("rudder angle [deg]")
    ax.set_ylabel("steady yaw rate [deg/s]")
    ax.set_title(f"Spiral test (motor ship), loop area {np.degrees(np.degrees(result.loop_area)):.3g} deg²/s")
    ax.grid(True)
    ax.legend()
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_reverse_spiral(results: Sequence[ReverseSpiralResult], path: str | Path) -> Path:
    """Rudder (deg) each controller needs over the desired yaw rate (deg/s); PNG at path."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for res in results:
        x = np.degrees(res.yaw_rate_cmd)
        area = math.degrees(math.degrees(res.loop_area))
        ax.plot(
            x, np.degrees(res.rudder_down), "o-", label=f"{res.controller}: down (loop {area:.3g} deg²/s)"
        )
        ax.plot(x, np.degrees(res.rudder_up), "s--", label=f"{res.controller}: up")
    ax.set_xlabel("desired yaw rate [deg/s]")
    ax.set_ylabel("mean rudder angle [deg]")
    ax.set_title("Reverse spiral (closed loop)")
    ax.grid(True)
    ax.legend(fontsize=8)
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_zigzag(result: ZigzagResult, path: str | Path) -> Path:
    """Fig. 27: desired and actual yaw rate (deg/s) and heading (deg) over time; PNG."""
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax1.plot(result.t, np.degrees(result.yaw_rate_desired), label="desired yaw rate")
    ax1.plot(result.t, np.degrees(result.yaw_rate), label="actual yaw rate")
    ax1.set_ylabel("yaw rate [deg/s]")
    ax1.set_title(f"Zig-zag: max yaw-rate overshoot {result.max_overshoot_pct:.1f} %")
    ax1.grid(True)
    ax1.legend()
    ax2.plot(result.t, np.degrees(np.unwrap(result.heading_cmd)), label="heading command")
    ax2.plot(result.t, np.degrees(np.unwrap(result.heading)), label="heading")
    ax2.plot(result.t, np.degrees(result.rudder), label="rudder")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("[deg]")
    ax2.grid(True)
    ax2.legend()
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
