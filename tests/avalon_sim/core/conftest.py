"""Shared fixtures for the simulator core tests: small scenario dicts."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import pytest

BASE: dict[str, Any] = {
    "name": "unit",
    "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
    "start": {"heading_deg": 0.0, "speed_kn": 2.0, "sail_deg": 70.0},
    "environment": {"wind": {"speed_kn": 10.0, "from_deg": 270.0}},
    "route": {"waypoints": [{"x_m": 300.0, "y_m": 0.0}]},
    "sim": {"physics_dt_s": 0.02, "control_period_s": 0.1, "seed": 3, "duration_s": 20.0},
}


@pytest.fixture
def scenario_dict() -> Callable[..., dict[str, Any]]:
    """Factory: a deep copy of a minimal valid scenario, top-level sections replaced by kwargs."""

    def make(**sections: Any) -> dict[str, Any]:
        d = copy.deepcopy(BASE)
        for k, v in sections.items():
            if v is None:
                d.pop(k, None)
            else:
                d[k] = copy.deepcopy(v)
        return d

    return make
