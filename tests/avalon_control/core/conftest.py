"""Closed-loop fixture: the Sailor driving the simulator core (lockstep, no ROS)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from avalon_control.core.inputs import InputLatch
from avalon_control.core.sailor import ControllerStatus, Sailor


def scenario(
    *,
    wind_kn: float = 12.0,
    wind_from_deg: float = 300.0,
    waves_m: float = 0.0,
    gust_kn: float = 1.5,
    heading_deg: float = 0.0,
    speed_kn: float = 4.0,
    current_kn: float = 0.0,
    sail_deg: float = 45.0,
) -> dict[str, Any]:
    """A small open-water scenario dict for avalon_sim (default sensors and servos)."""
    return {
        "name": "control-test",
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"heading_deg": heading_deg, "speed_kn": speed_kn, "sail_deg": sail_deg},
        "environment": {
            "wind": {
                "speed_kn": wind_kn,
                "from_deg": wind_from_deg,
                "gusts": {"speed_std_kn": gust_kn, "speed_tau_s": 8.0, "dir_std_deg": 5.0, "dir_tau_s": 30.0},
            },
            "current": {"speed_kn": current_kn, "towards_deg": 180.0},
            "waves": {"height_m": waves_m, "period_s": 3.0, "towards_deg": 90.0},
        },
        "route": {"waypoints": [{"x_m": 1000.0, "y_m": 0.0}]},
        "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 1, "duration_s": 60.0},
    }


def run_sailor(
    sailor: Sailor,
    sc: dict[str, Any],
    heading_cmd: Callable[[float], float],
    duration_s: float,
    seed: int,
    blocked: Callable[[float], dict[str, float]] | None = None,
) -> tuple[Any, list[ControllerStatus]]:
    """Run ``sailor`` in the simulator; returns (Trajectory, statuses)."""
    from avalon_sim.core.simulation import run_closed_loop

    latch = InputLatch()
    log: list[ControllerStatus] = []

    def ctl(t: float, records: list[Any]) -> Any:
        latch.feed(records)
        latch.on_heading_cmd(heading_cmd(t))
        if blocked is not None:
            latch.on_blocked(blocked(t))
        if not latch.ready:
            return None
        cmd, status = sailor.update(t, latch.inputs())
        log.append(status)
        return cmd

    return run_closed_loop(sc, ctl, seed=seed, duration_s=duration_s), log


@pytest.fixture
def closed_loop():
    """(scenario, run_sailor)."""
    return scenario, run_sailor


def heading_deg(traj: Any) -> np.ndarray:
    """True heading of a trajectory, unwrapped, degrees."""
    return np.degrees(np.unwrap(traj.heading))


def deg(x: float) -> float:
    return math.degrees(x)
