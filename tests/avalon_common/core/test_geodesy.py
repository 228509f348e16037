import math

import numpy as np
import pytest
from geographiclib.geodesic import Geodesic

from avalon_common.core.geodesy import WGS84, GeodesyError, LocalFrame, metres_per_radian

ORIGINS = [(47.37, 8.54), (60.1, 24.9), (-33.9, 151.2), (0.0, -30.0), (78.2, 15.6)]


@pytest.mark.parametrize("lat0, lon0", ORIGINS)
def test_distance_matches_karney_geodesic_to_100km(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    rng = np.random.default_rng(1)
    for dist in (10.0, 1e3, 1e4, 5e4, 1e5):
        for az in rng.uniform(0, 360, 6):
            p = Geodesic.WGS84.Direct(lat0, lon0, az, dist)
            x, y = frame.to_ned(p["lat2"], p["lon2"])
            assert math.hypot(x, y) == pytest.approx(dist, rel=1e-3)
            # bearing in the plane agrees with the geodesic azimuth at the origin
            bearing = math.degrees(math.atan2(y, x)) % 360
            assert abs((bearing - az + 180) % 360 - 180) < 0.1


@pytest.mark.parametrize("lat0, lon0", ORIGINS)
def test_round_trip_below_a_millimetre_within_10km(lat0, lon0):
    frame = LocalFrame(lat0, lon0)
    rng = np.random.default_rng(2)
    for x, y in rng.uniform(-1e4, 1e4, size=(50, 2)):
        lat, lon = frame.to_geodetic(x, y)
        x2, y2 = frame.to_ned(lat, lon)
        assert math.hypot(x2 - x, y2 - y) < 1e-3
        # and the point really is where the plane says: geodesic distance from origin
        g = Geodesic.WGS84.Inverse(lat0, lon0, lat, lon)
        assert g["s12"] == pytest.approx(math.hypot(x, y), rel=1e-4, abs=1e-3)


def test_north_is_x_and_east_is_y():
    frame = LocalFrame(10.0, 20.0)
    x, y = frame.to_ned(10.01, 20.0)
    assert x > 1000 and abs(y) < 1e-6
    x, y = frame.to_ned(10.0, 20.01)
    assert y > 1000 and abs(x) < 5.0


def test_bad_coordinates_raise_named_errors():
    with pytest.raises(GeodesyError, match="latitude"):
        LocalFrame(91.0, 0.0)
    with pytest.raises(GeodesyError, match="longitude"):
        LocalFrame(0.0, 0.0).to_ned(0.0, float("nan"))


@pytest.mark.parametrize("lat0", [0.0, 46.5, -70.0])
def test_metres_per_radian_matches_the_local_frame_for_small_offsets(lat0: float) -> None:
    frame = LocalFrame(lat0, 10.0)
    north_m_per_rad, east_m_per_rad = metres_per_radian(lat0)
    lat, lon = frame.to_geodetic(50.0, 0.0)
    assert math.radians(lat - lat0) * north_m_per_rad == pytest.approx(50.0, abs=1e-3)
    lat, lon = frame.to_geodetic(0.0, 50.0)
    assert math.radians(lon - 10.0) * east_m_per_rad == pytest.approx(50.0, abs=1e-3)


def test_wgs84_mean_radius_is_the_iugg_value() -> None:
    assert WGS84.mean_radius_m == pytest.approx(6371008.8, abs=0.05)
    assert WGS84.b_m == pytest.approx(6356752.314, abs=1e-3)


def test_great_circle_on_the_mean_sphere_within_half_a_percent_of_wgs84():
    from avalon_common.core.geodesy import gc_bearing, gc_destination, gc_distance_m

    rng = np.random.default_rng(5)
    lat1, lon1 = rng.uniform(-70, 70, 200), rng.uniform(-180, 180, 200)
    lat2, lon2 = rng.uniform(-70, 70, 200), rng.uniform(-180, 180, 200)
    d = gc_distance_m(lat1, lon1, lat2, lon2)
    for k in range(0, 200, 20):
        g = Geodesic.WGS84.Inverse(lat1[k], lon1[k], lat2[k], lon2[k])
        assert d[k] == pytest.approx(g["s12"], rel=5e-3)
    # destination inverts distance and bearing
    b = gc_bearing(lat1, lon1, lat2, lon2)
    la, lo = gc_destination(lat1, lon1, b, d)
    np.testing.assert_allclose(la, lat2, atol=1e-7)
    np.testing.assert_allclose(np.mod(lo - lon2 + 180, 360) - 180, 0.0, atol=1e-7)
    # due east along the equator: bearing pi/2, 1 deg of longitude = R1 * pi / 180
    assert float(gc_bearing(0.0, 0.0, 0.0, 1.0)) == pytest.approx(math.pi / 2)
    assert float(gc_distance_m(0.0, 0.0, 0.0, 1.0)) == pytest.approx(6371008.77 * math.pi / 180, rel=1e-6)
