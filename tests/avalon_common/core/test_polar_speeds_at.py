"""Polar.speeds_at is Polar.speed over an array, bit for bit (the best-VMG searches use it)."""

from __future__ import annotations

import math

import numpy as np

from avalon_common.core.model import BoatParams
from avalon_common.core.polar import load_polar


def test_speeds_at_equals_speed_element_by_element():
    polar = load_polar(BoatParams())
    rng = np.random.default_rng(0)
    angles = np.concatenate([rng.uniform(-10.0, 10.0, 200), [math.nan, math.pi, -math.pi, 0.0]])
    for tws in [*rng.uniform(-1.0, 20.0, 40), 0.0, float(polar.tws_grid[-1]), 40.0, math.nan]:
        vec = polar.speeds_at(tws, angles)
        ref = np.array([polar.speed(a, tws) for a in angles])
        assert np.array_equal(vec, ref, equal_nan=True), tws
    assert polar.speeds_at(5.0, angles.reshape(2, -1)).shape == (2, 102)
