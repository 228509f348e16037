"""Fixtures for the navigation core tests: a small fake polar and a stub geodesy frame."""

from __future__ import annotations

import math

import pytest


class FakePolar:
    """Piecewise polar with hand-checkable optima (speeds m/s, angles rad).

    speed = 0 below ``no_go`` deg, ramps to ``v0`` at ``up`` deg, ``v0`` up to 150 deg,
    then falls linearly to v0/2 at 180 deg. So the best upwind VMG angle is ``up`` (VMG
    v0 cos(up)) and the best downwind VMG angle is 150 deg (VMG v0 cos 30 deg)."""

    def __init__(self, v0: float = 2.0, up_deg: float = 45.0, no_go_deg: float = 40.0) -> None:
        self.v0 = v0
        self.up = math.radians(up_deg)
        self.ng = math.radians(no_go_deg)

    def speed(self, twa: float, tws: float) -> float:
        a = abs(float(twa))
        if tws <= 0.0 or a < self.ng:
            return 0.0
        if a < self.up:
            return self.v0 * (a - self.ng) / (self.up - self.ng)
        if a <= math.radians(150.0):
            return self.v0
        return self.v0 * (1.0 - 0.5 * (a - math.radians(150.0)) / math.radians(30.0))

    def best_upwind(self, tws: float):
        return self.up, self.v0 * math.cos(self.up)

    def best_downwind(self, tws: float):
        return math.radians(150.0), self.v0 * math.cos(math.radians(30.0))

    def no_go_angle(self, tws: float) -> float:
        return self.ng


class StubFrame:
    """Equirectangular local frame with the LocalFrame signature (good to << 1 m over km)."""

    M_PER_DEG = 111_320.0

    def __init__(self, origin_lat: float, origin_lon: float) -> None:
        self.lat0 = origin_lat
        self.lon0 = origin_lon
        self.k = math.cos(math.radians(origin_lat))

    def to_ned(self, lat: float, lon: float):
        return (lat - self.lat0) * self.M_PER_DEG, (lon - self.lon0) * self.M_PER_DEG * self.k

    def to_geodetic(self, x: float, y: float):
        return self.lat0 + x / self.M_PER_DEG, self.lon0 + y / (self.M_PER_DEG * self.k)


@pytest.fixture
def polar() -> FakePolar:
    return FakePolar()


@pytest.fixture
def make_polar():
    return FakePolar


@pytest.fixture
def frame() -> StubFrame:
    return StubFrame(47.0, 8.0)


@pytest.fixture
def make_frame():
    return StubFrame
