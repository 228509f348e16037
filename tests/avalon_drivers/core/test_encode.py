"""Encoders (HIL): encode -> frame -> parse gives the values back within quantisation."""

from __future__ import annotations

import datetime
import math
import random

import pyais
import pytest
from pynmeagps import NMEAReader

from avalon_common.core.frames import quaternion_from_rpy
from avalon_drivers.core.ais import AisParser
from avalon_drivers.core.encode import (
    EncodeError,
    encode_ais_position,
    encode_ais_static,
    encode_gga,
    encode_hdt,
    encode_mwv,
    encode_rmc,
    encode_vnqmr,
    encode_vnymr,
    encode_vtg,
)
from avalon_drivers.core.framing import LineFramer
from avalon_drivers.core.imu import ImuParser
from avalon_drivers.core.nmea import Fix, NmeaParser, Velocity

KN = 1852.0 / 3600.0
D2R = math.pi / 180.0
LATLON_TOL_DEG = 1e-5 / 60 * 0.51  # half a 1e-5 arc-minute


def _angle_err(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def _nmea(line: bytes) -> list:
    assert line.endswith(b"\r\n") and len(line) <= 82 + 2, line
    framed = LineFramer().feed(line)
    assert len(framed) == 1, line
    assert NMEAReader.parse(framed[0]) is not None  # pynmeagps checks the checksum itself
    return NmeaParser().parse(framed[0])


def test_gga_rmc_vtg_round_trip_random() -> None:
    rng = random.Random(11)
    for _ in range(400):
        lat, lon = rng.uniform(-89.999999, 89.999999), rng.uniform(-179.999999, 179.999999)
        alt, t = rng.uniform(-50, 3000), rng.uniform(0, 86399.99)
        sog, cog = rng.uniform(0, 15), rng.uniform(0, 2 * math.pi)
        (fix,) = _nmea(encode_gga(lat, lon, alt, t, fix_quality=2, num_sats=11, hdop=0.87))
        assert isinstance(fix, Fix) and fix.sentence == "GGA"
        assert abs(fix.lat_deg - lat) < LATLON_TOL_DEG and abs(fix.lon_deg - lon) < LATLON_TOL_DEG
        assert fix.alt_m == pytest.approx(alt, abs=0.051)
        assert fix.fix_quality == 2 and fix.num_sats == 11 and fix.hdop == pytest.approx(0.9)
        assert abs(fix.time_utc_s - t) < 0.0051
        fix2, vel = _nmea(encode_rmc(lat, lon, sog, cog, t, datetime.date(2024, 6, 30)))
        assert abs(fix2.lat_deg - lat) < LATLON_TOL_DEG and fix2.date_utc == datetime.date(2024, 6, 30)
        assert isinstance(vel, Velocity)
        assert vel.sog_mps == pytest.approx(sog, abs=0.0051 * KN)
        assert _angle_err(vel.cog_rad, cog) < 0.051 * D2R
        (vel2,) = _nmea(encode_vtg(cog, sog))
        assert vel2.sog_mps == pytest.approx(sog, abs=0.0051 * KN)
        assert _angle_err(vel2.cog_rad, cog) < 0.051 * D2R


def test_edge_values_stay_well_formed() -> None:
    # Rounding to 1e-5 minutes carries into degrees: never "8960.00000".
    line = encode_gga(89.9999999999, -179.99999999999, 0.0, 86399.999)
    assert b"9000.00000,N" in line and b"18000.00000,W" in line and b",000000.00," in line
    (fix,) = _nmea(line)
    assert fix.lat_deg == 90.0 and fix.lon_deg == -180.0
    assert b",0.0,T" in encode_hdt(2 * math.pi - 1e-9)  # 359.99999 deg prints as 0.0
    assert b"HDT,,T" in encode_hdt(math.nan)


def test_invalid_inputs_give_invalid_sentences() -> None:
    assert _nmea(encode_gga(math.nan, 8.0)) == []  # quality 0
    assert _nmea(encode_rmc(47.0, 8.0, 1.0, 0.0, valid=False)) == []
    assert _nmea(encode_mwv(math.nan, 3.0)) == []
    assert _nmea(encode_vtg(1.0, math.nan)) == []


def test_mwv_and_hdt_round_trip() -> None:
    rng = random.Random(12)
    for unit in ("N", "K", "M"):
        for ref in ("R", "T"):
            for _ in range(100):
                angle, speed = rng.uniform(-math.pi, math.pi), rng.uniform(0, 30)
                (w,) = _nmea(encode_mwv(angle, speed, ref, unit))
                assert w.reference == ref
                assert _angle_err(w.angle_rad, angle) < 0.051 * D2R
                assert -math.pi < w.angle_rad <= math.pi
                factor = {"N": KN, "K": 1 / 3.6, "M": 1.0}[unit]
                assert w.speed_mps == pytest.approx(speed, abs=0.0051 * factor)
    for _ in range(100):
        h = rng.uniform(0, 2 * math.pi)
        (hd,) = _nmea(encode_hdt(h))
        assert _angle_err(hd.heading_rad, h) < 0.051 * D2R


def test_vnymr_and_vnqmr_round_trip() -> None:
    rng = random.Random(13)
    framer = LineFramer(vectornav=True)
    parser = ImuParser()
    for _ in range(200):
        yaw, pitch, roll = rng.uniform(0, 2 * math.pi), rng.uniform(-1.4, 1.4), rng.uniform(-3, 3)
        mag = tuple(rng.uniform(-2, 2) for _ in range(3))
        acc = tuple(rng.uniform(-30, 30) for _ in range(3))
        gyr = tuple(rng.uniform(-3, 3) for _ in range(3))
        (line,) = framer.feed(encode_vnymr(yaw, pitch, roll, mag, acc, gyr))
        (s,) = parser.parse(line)
        assert _angle_err(s.heading_rad, yaw) < 0.00051 * D2R
        assert s.pitch_rad == pytest.approx(pitch, abs=0.00051 * D2R)
        assert _angle_err(s.roll_rad, roll) < 0.00051 * D2R
        assert s.mag_gauss == pytest.approx(mag, abs=0.000051)
        assert s.accel_mps2 == pytest.approx(acc, abs=0.00051)
        assert s.gyro_rad_s == pytest.approx(gyr, abs=0.00000051)
        q = quaternion_from_rpy(roll, pitch, yaw)
        (line,) = framer.feed(encode_vnqmr(q, mag, acc, gyr))
        (s,) = parser.parse(line)
        assert _angle_err(s.heading_rad, yaw) < 1e-5 and s.pitch_rad == pytest.approx(pitch, abs=1e-5)
    with pytest.raises(EncodeError, match="finite"):
        encode_vnymr(math.nan, 0.0, 0.0)
    with pytest.raises(EncodeError, match="3 components"):
        encode_vnymr(0.0, 0.0, 0.0, mag_gauss=(1.0, 2.0))


def _ais(lines: list[bytes], parser: AisParser | None = None) -> list:
    parser = parser or AisParser()
    framer = LineFramer()
    out = []
    for line in lines:
        for s in framer.feed(line):
            out += parser.parse(s, 0.0)
    return out


def test_ais_position_round_trip_types_1_and_18() -> None:
    rng = random.Random(14)
    for msg_type in (1, 18):
        for _ in range(200):
            lat, lon = rng.uniform(-89, 89), rng.uniform(-179, 179)
            sog, cog, hdg = rng.uniform(0, 25), rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi)
            rot = rng.uniform(-0.1, 0.1)
            lines = encode_ais_position(
                211234567, lat, lon, sog, cog, hdg, rot, nav_status=8, msg_type=msg_type, channel="B"
            )
            assert pyais.decode(*lines).msg_type == msg_type  # the library reads it too
            (r,) = _ais(lines)
            assert r.mmsi == 211234567 and r.msg_type == msg_type and r.channel == "B"
            assert r.lat_deg == pytest.approx(lat, abs=1 / 600000) and r.lon_deg == pytest.approx(
                lon, abs=1 / 600000
            )
            assert r.sog_mps == pytest.approx(sog, abs=0.051 * KN)
            assert _angle_err(r.cog_rad, cog) < 0.051 * D2R
            assert _angle_err(r.heading_rad, hdg) < 0.51 * D2R
            assert not r.own_ship
            if msg_type == 1:
                assert r.nav_status == 8
                # ROT_AIS = 4.733 sqrt(deg/min), rounded: quantisation grows with the rate.
                deg_min = abs(rot) * 60 / D2R
                tol = (2 * 4.733 * math.sqrt(deg_min) + 1) / 4.733**2 * D2R / 60 + 1e-9
                assert r.rot_rad_s == pytest.approx(rot, abs=tol)


def test_ais_position_not_available_and_own_ship() -> None:
    lines = encode_ais_position(211000009, math.nan, math.nan, math.nan, math.nan, own_ship=True)
    assert lines[0].startswith(b"!AIVDO")
    (r,) = _ais(lines)
    assert r.own_ship
    assert all(
        math.isnan(v) for v in (r.lat_deg, r.lon_deg, r.sog_mps, r.cog_rad, r.heading_rad, r.rot_rad_s)
    )
    with pytest.raises(EncodeError, match="type 1 or 18"):
        encode_ais_position(1, 0, 0, 0, 0, msg_type=3)
    with pytest.raises(EncodeError, match="MMSI"):
        encode_ais_position(10**10, 0, 0, 0, 0)


def test_ais_static_round_trip_types_5_and_24() -> None:
    lines = encode_ais_static(244123456, "Avalon", "hb1234", 36, 3.2, 0.8, 0.9, 1.1, msg_type=5, seq_id=4)
    assert len(lines) == 2 and lines[0].startswith(b"!AIVDM,2,1,4,")
    (r,) = _ais(lines)
    assert (r.msg_type, r.name, r.callsign, r.ship_type) == (5, "AVALON", "HB1234", 36)
    assert (r.dim_to_bow_m, r.dim_to_stern_m, r.dim_to_port_m, r.dim_to_starboard_m) == (3, 1, 1, 1)
    assert r.length_m == 4 and r.beam_m == 2
    part_a, part_b = _ais(encode_ais_static(244123457, "small boat", "ab12", 37, 2, 2, 1, 1, msg_type=24))
    assert (part_a.part, part_a.name) == (0, "SMALL BOAT")
    assert (part_b.part, part_b.callsign, part_b.ship_type, part_b.length_m) == (1, "AB12", 37, 4)
    (nodim,) = _ais(encode_ais_static(244123458, "X", msg_type=5))
    assert math.isnan(nodim.length_m)
    with pytest.raises(EncodeError, match="type 5 or 24"):
        encode_ais_static(1, msg_type=19)


def test_bad_talker_and_mwv_arguments() -> None:
    with pytest.raises(EncodeError, match="talker"):
        encode_hdt(0.0, talker="h")
    with pytest.raises(EncodeError, match="reference"):
        encode_mwv(0.0, 1.0, reference="X")
    with pytest.raises(EncodeError, match="unit"):
        encode_mwv(0.0, 1.0, unit="Q")
