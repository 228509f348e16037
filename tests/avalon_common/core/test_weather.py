"""WeatherField: GRIB reading (real GFS/ECMWF files and eccodes-written fixtures),
bilinear/linear interpolation, wrap, refusals, analytic fields."""

from __future__ import annotations

import math

import eccodes
import numpy as np
import pytest

from avalon_common.core.weather import (
    GriddedField,
    MovingLowField,
    UniformField,
    WeatherError,
    read_grib,
    speed_dir_from,
    write_grib,
)
from datafiles import DATA

GFS2 = DATA / "grib" / "gfs-2011-01-10-t12z-120h-10m-wind-2p5deg.grib2"
GFS_B = DATA / "grib" / "gfs-2011-10-08-72h-10m-wind-2p5deg.grib1"
ERA = DATA / "grib" / "era-uv-1000-500hPa-2steps-5deg.grib"
T0 = 1_700_000_000.0 - 1_700_000_000.0 % 3600.0  # a whole hour, POSIX s


def _nearest4(path, short_name: str, lat: float, lon: float) -> list[dict]:
    """eccodes' own four nearest grid points of the message ``short_name`` in ``path``."""
    eccodes.codes_grib_multi_support_on()  # the GFS messages carry u and v in one message
    try:
        with open(path, "rb") as fh:
            while True:
                h = eccodes.codes_grib_new_from_file(fh)
                if h is None:
                    raise AssertionError(f"no {short_name} in {path}")
                try:
                    if eccodes.codes_get(h, "shortName") == short_name:
                        return list(eccodes.codes_grib_find_nearest(h, lat, lon, npoints=4))
                finally:
                    eccodes.codes_release(h)
    finally:
        eccodes.codes_grib_multi_support_off()


@pytest.fixture(scope="module")
def gfs() -> GriddedField:
    return read_grib([GFS2], persist=True)


@pytest.mark.parametrize("path", [GFS2, GFS_B])
def test_gfs_matches_eccodes_nearest_at_grid_points(path) -> None:
    fld = read_grib([path], persist=True)
    t = float(fld.wind_u.times_s[0])
    for lat, lon in [(50.0, 340.0), (-35.0, 17.5), (0.0, 0.0), (45.0, -30.0), (10.0, 357.5)]:
        u, v = fld.wind(lat, lon, t)
        for comp, got in (("10u", u), ("10v", v)):
            near = _nearest4(path, comp, lat, lon)
            best = min(near, key=lambda p: p["distance"])
            assert best["distance"] < 1e-3  # the query is a grid point
            assert float(got) == pytest.approx(best["value"], abs=1e-4)


def test_gfs_between_grid_points_is_bilinear_of_eccodes_values(gfs: GriddedField) -> None:
    t = float(gfs.wind_u.times_s[0])
    for lat, lon in [(51.3, -21.7), (-12.6, 101.1), (33.9, 358.9), (60.1, 1.2)]:
        near = _nearest4(GFS2, "10u", lat, lon)
        lats = sorted({round(p["lat"], 6) for p in near})
        lons = sorted({round(p["lon"] % 360.0, 6) for p in near})
        assert len(lats) == 2 and len(lons) == 2
        if lons[1] - lons[0] > 180.0:  # the cell spans the 0/360 seam: its west column is the last
            lons = [lons[1], lons[0]]
        val = {(round(p["lat"], 6), round(p["lon"] % 360.0, 6)): p["value"] for p in near}
        fy = (lat - lats[0]) / (lats[1] - lats[0])
        x = lon % 360.0
        span = (lons[1] - lons[0]) % 360.0
        fx = ((x - lons[0]) % 360.0) / span
        lo = val[(lats[0], lons[0])] + fx * (val[(lats[0], lons[1])] - val[(lats[0], lons[0])])
        hi = val[(lats[1], lons[0])] + fx * (val[(lats[1], lons[1])] - val[(lats[1], lons[0])])
        want = lo + fy * (hi - lo)
        assert float(gfs.wind(lat, lon, t)[0]) == pytest.approx(want, abs=1e-4)


def test_longitude_wraps_on_a_global_grid(gfs: GriddedField) -> None:
    t = float(gfs.wind_u.times_s[0])
    a = np.array(gfs.wind(40.0, 359.0, t))
    b = np.array(gfs.wind(40.0, -1.0, t))
    np.testing.assert_allclose(a, b)
    # between the last column (357.5) and the first (0 = 360) it interpolates across the seam
    u_last, u_first = gfs.wind(40.0, 357.5, t)[0], gfs.wind(40.0, 0.0, t)[0]
    assert float(gfs.wind(40.0, 358.75, t)[0]) == pytest.approx(0.5 * (u_last + u_first), abs=1e-5)


def test_poles_refused(gfs: GriddedField) -> None:
    t = float(gfs.wind_u.times_s[0])
    gfs.wind(87.5, 10.0, t)  # the last row below the pole is fine
    with pytest.raises(WeatherError, match="pole"):
        gfs.wind(88.0, 10.0, t)
    with pytest.raises(WeatherError, match="pole"):
        gfs.wind(-89.9, 10.0, t)


def test_single_step_needs_persist() -> None:
    fld = read_grib([GFS2])
    t = float(fld.wind_u.times_s[0])
    fld.wind(10.0, 10.0, t)  # at its own time
    with pytest.raises(WeatherError, match="persist"):
        fld.wind(10.0, 10.0, t + 3600.0)
    held = read_grib([GFS2], persist=True)
    assert held.persisted and "held constant" in held.describe()
    np.testing.assert_array_equal(held.wind(10.0, 10.0, t + 86400.0), fld.wind(10.0, 10.0, t))


def test_era_grib1_pressure_level_two_steps_linear_in_time() -> None:
    fld = read_grib([ERA], level_hpa=1000.0)
    t0, t1 = (float(x) for x in fld.wind_u.times_s)
    assert t1 - t0 == 6 * 3600.0
    a, b = np.array(fld.wind(45.0, 10.0, t0)), np.array(fld.wind(45.0, 10.0, t1))
    mid = np.array(fld.wind(45.0, 10.0, 0.25 * t1 + 0.75 * t0))
    np.testing.assert_allclose(mid, 0.75 * a + 0.25 * b, atol=1e-9)
    near = _nearest4(ERA, "u", 45.0, 10.0)  # first u message: 1000 hPa, first step
    assert float(a[0]) == pytest.approx(min(near, key=lambda p: p["distance"])["value"], abs=1e-4)
    with pytest.raises(WeatherError, match="outside the forecast"):
        fld.wind(45.0, 10.0, t1 + 60.0)


def test_missing_components_and_levels_are_named() -> None:
    with pytest.raises(WeatherError, match="no 10 m u wind"):
        read_grib([ERA])
    with pytest.raises(WeatherError, match="no 850 hPa level"):
        read_grib([ERA], level_hpa=850.0)
    with pytest.raises(WeatherError, match="no such GRIB file"):
        read_grib([DATA / "grib" / "missing.grib2"])


def test_not_a_grib_file(tmp_path) -> None:
    bad = tmp_path / "x.grib"
    bad.write_text("not grib at all\n")
    with pytest.raises(WeatherError):
        read_grib([bad])


@pytest.mark.parametrize("edition", [1, 2])
def test_written_multi_step_files_read_back(tmp_path, edition: int) -> None:
    low = MovingLowField(lat0_deg=48.0, lon0_deg=-15.0, t0_s=T0, current_u=0.3, current_v=-0.1)
    lat, lon = np.arange(40.0, 56.1, 1.0), np.arange(-25.0, -4.9, 1.0)
    # two files of three hourly steps each: several files join along time
    f1 = write_grib(tmp_path / "a.grib", low, lat, lon, T0 + 3600.0 * np.arange(3), edition=edition)
    f2 = write_grib(tmp_path / "b.grib", low, lat, lon, T0 + 3600.0 * np.arange(3, 6), edition=edition)
    fld = read_grib([f2, f1])
    assert fld.t_start_s == T0 and fld.t_end_s == T0 + 5 * 3600.0 and fld.has_current
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    for k in range(6):  # at the nodes: the field's own values, to the 16-bit packing
        np.testing.assert_allclose(
            fld.wind(la, lo, T0 + 3600.0 * k), low.wind(la, lo, T0 + 3600.0 * k), atol=2e-3
        )
    np.testing.assert_allclose(fld.current(47.3, -12.2, T0 + 4000.0), (0.3, -0.1), atol=1e-3)
    # in between: bilinear/linear interpolation of a smooth field stays close to it
    rng = np.random.default_rng(3)
    q = (rng.uniform(41, 55, 500), rng.uniform(-24, -6, 500), T0 + rng.uniform(0, 5 * 3600.0, 500))
    err = np.hypot(*(np.array(fld.wind(*q)) - np.array(low.wind(*q))))
    assert np.median(err) < 0.2
    with pytest.raises(WeatherError, match="longitude"):
        fld.wind(47.0, -26.0, T0)
    with pytest.raises(WeatherError, match="latitude"):
        fld.wind(39.5, -10.0, T0)


def test_overlapping_files_refused(tmp_path) -> None:
    u = UniformField(3.0, 1.0)
    lat, lon = np.arange(0.0, 3.0), np.arange(0.0, 3.0)
    a = write_grib(tmp_path / "a.grib", u, lat, lon, T0 + 3600.0 * np.arange(2))
    b = write_grib(tmp_path / "b.grib", u, lat, lon, T0 + 3600.0 * np.arange(1, 3))
    with pytest.raises(WeatherError, match="two files give the time"):
        read_grib([a, b])


def test_uniform_field_directions() -> None:
    f = UniformField.from_speed_dir(10.0, math.radians(270.0), 0.5, math.radians(90.0))
    u, v = f.wind([1.0, 2.0], 3.0, 0.0)
    s, d = speed_dir_from(u, v)
    np.testing.assert_allclose(s, 10.0)
    np.testing.assert_allclose(np.degrees(d), 270.0)  # a westerly blows towards the east: u > 0
    assert u[0] == pytest.approx(10.0)
    np.testing.assert_allclose(np.array(f.current(0.0, 0.0, 0.0)), (0.5, 0.0), atol=1e-12)


def test_moving_low_is_cyclonic_moves_and_has_a_front() -> None:
    low = MovingLowField(lat0_deg=50.0, lon0_deg=-20.0, t0_s=0.0, move_east_mps=10.0, move_north_mps=0.0)
    _, d_east = speed_dir_from(*low.wind(50.0, -15.0, 0.0))
    _, d_west = speed_dir_from(*low.wind(50.0, -25.0, 0.0))
    assert 135.0 < math.degrees(float(d_east)) < 225.0  # southerly east of the low
    assert math.degrees(float(d_west)) > 300.0 or math.degrees(float(d_west)) < 20.0  # northerly west of it
    clat, clon = low.centre(86400.0)
    assert float(clat) == pytest.approx(50.0)
    assert float(clon) > -20.0 + 10.0  # 864 km east in a day
    # across the trailing front (south-west of the centre) the wind veers
    _, warm = speed_dir_from(*low.wind(45.0, -18.0, 0.0))
    _, cold = speed_dir_from(*low.wind(45.0, -25.0, 0.0))
    assert math.degrees(float(cold - warm)) > 20.0
