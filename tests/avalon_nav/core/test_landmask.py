"""Land mask for routing (avalon_nav.core.landmask): the real GLOBE mask, distances, legs."""

from __future__ import annotations

import numpy as np
import pytest

from avalon_nav.core.landmask import LandMask, LandMaskError


def test_real_mask_knows_brittany() -> None:
    m = LandMask.for_box(47.5, 48.8, -5.5, -3.5)
    assert m.has_land and m.cell_deg == pytest.approx(1.0 / 120.0)
    land = [(48.39, -4.49), (48.0, -4.0), (48.45, -4.2)]  # Brest, inland Finistere
    sea = [(48.3, -5.2), (47.8, -4.8), (48.1, -4.45)]  # Iroise, off Penmarch, Baie de Douarnenez
    assert m.is_land(*np.array(land).T).all()
    assert not m.is_land(*np.array(sea).T).any()


def test_distance_and_clearance_from_a_synthetic_coast() -> None:
    land = np.zeros((50, 50), dtype=bool)
    land[:, :10] = True  # land west of lon0 + 0.1 deg
    m = LandMask.from_land(land, 0.0, 0.0, 0.01, clearance_m=2000.0)
    d = m.distance(np.full(5, 0.25), np.array([0.05, 0.15, 0.2, 0.3, 0.4]))
    assert d[0] == 0.0
    assert np.all(np.diff(d) > 0.0)  # farther from the coast, larger
    # cell centres 0.305 and 0.095 deg: 1.11 km per 0.01 deg at the equator, less half a cell diagonal
    assert d[3] == pytest.approx(0.21 * 111_195.0 - 0.5 * 0.01 * 111_195.0 * np.sqrt(2), rel=0.02)
    assert bool(m.blocked(0.25, 0.11)) and not bool(m.blocked(0.25, 0.3))
    # along the coast outside the clearance: clear; a leg dipping to the coast: not
    assert m.legs_clear(np.array([0.05]), np.array([0.3]), np.array([0.45]), np.array([0.3]))[0]
    assert not m.legs_clear(np.array([0.05]), np.array([0.3]), np.array([0.45]), np.array([0.105]))[0]
    assert bool(m.is_land(1.0, 0.3))  # outside the box counts as blocked


def test_a_leg_clipping_a_corner_between_samples_is_refused() -> None:
    land = np.zeros((40, 40), dtype=bool)
    land[20, 20] = True  # one land cell
    m = LandMask.from_land(land, 0.0, 0.0, 0.01)
    # diagonal legs passing the cell's corner at a few metres, from far on both sides
    lat1, lon1 = np.array([0.05, 0.1]), np.array([0.05, 0.1])
    lat2, lon2 = np.array([0.35, 0.33]), np.array([0.35, 0.33])
    assert not m.legs_clear(lat1, lon1, lat2, lon2).any()
    assert m.legs_clear(np.array([0.05]), np.array([0.35]), np.array([0.35]), np.array([0.35]))[0]


def test_bad_boxes_refused() -> None:
    with pytest.raises(LandMaskError):
        LandMask.for_box(80.0, 89.5, 0.0, 10.0)
    with pytest.raises(LandMaskError):
        LandMask.for_box(10.0, 5.0, 0.0, 10.0)


def test_a_leg_close_along_the_coast_outside_the_clearance_is_clear() -> None:
    land = np.zeros((50, 50), dtype=bool)
    land[:, :10] = True
    m = LandMask.from_land(land, 0.0, 0.0, 0.01, clearance_m=300.0)
    # one cell off the coast (raster distance about 0.35 km): clear of a 300 m clearance, a
    # leg along it is clear too (within a cell diagonal of the clearance, decided cell by cell)
    assert 300.0 < float(m.distance(0.2, 0.105)) < 1000.0
    assert m.legs_clear(np.array([0.05]), np.array([0.105]), np.array([0.45]), np.array([0.107]))[0]
    m2 = LandMask.from_land(land, 0.0, 0.0, 0.01, clearance_m=400.0)
    assert not m2.legs_clear(np.array([0.05]), np.array([0.105]), np.array([0.45]), np.array([0.107]))[0]
