"""IMU parser: VectorNav YMR/QMR/YPR lines and NMEA attitude assembly."""

from __future__ import annotations

import math
import random

import pytest

from avalon_common.core.frames import quaternion_from_rpy
from avalon_drivers.core.framing import LineFramer, add_checksum
from avalon_drivers.core.imu import (
    ImuDecoder,
    ImuParser,
    parse_vectornav,
    quat_to_euler,
)

D2R = math.pi / 180.0
# Sample lines in the format of the VectorNav VN-100 user manual (checksums recomputed).
YMR = add_checksum(
    b"VNYMR,+006.380,+000.023,-001.953,+1.0640,-0.2531,+3.0614,"
    b"+00.005,+00.344,-09.758,-0.001222,-0.000450,-0.001218"
)
QMR = (
    b"$VNQMR,+0.021375,-0.049923,+0.797361,-0.601055,-0.2354,+0.8029,+1.8875,"
    b"+00.795,-00.412,-09.709,-00.0201,-00.0055,-00.0149*76"
)


def test_vnymr_fields_units_and_frames() -> None:
    (s,) = ImuParser().parse(YMR, 5.0)
    assert s.source == "VNYMR" and s.t_s == 5.0
    assert s.heading_rad == pytest.approx(6.380 * D2R)
    assert s.pitch_rad == pytest.approx(0.023 * D2R)
    assert s.roll_rad == pytest.approx(-1.953 * D2R)
    assert s.mag_gauss == (1.0640, -0.2531, 3.0614)
    assert s.accel_mps2 == (0.005, 0.344, -9.758)
    assert s.gyro_rad_s == (-0.001222, -0.000450, -0.001218)
    assert s.yaw_rate_rad_s == s.gyro_rad_s[2]  # body z (down) rate: + turning to starboard
    assert all(math.isnan(q) for q in s.quat_xyzw)


def test_vnqmr_quaternion_to_euler_consistent() -> None:
    framed = LineFramer(vectornav=True).feed(QMR + b"\r\n")
    assert framed == [QMR]  # a real-manual line: its XOR checksum is valid
    (s,) = ImuParser().parse(QMR)
    assert s.quat_xyzw == (0.021375, -0.049923, 0.797361, -0.601055)
    q = quaternion_from_rpy(s.roll_rad, s.pitch_rad, s.heading_rad)
    # Same rotation up to the quaternion sign.
    dot = sum(a * b for a, b in zip(q, s.quat_xyzw, strict=False)) / math.sqrt(
        sum(v * v for v in s.quat_xyzw)
    )
    assert abs(dot) == pytest.approx(1.0, abs=1e-9)
    assert s.accel_mps2[2] == -9.709 and s.gyro_rad_s == (-0.0201, -0.0055, -0.0149)


def test_euler_quaternion_round_trip_random() -> None:
    rng = random.Random(5)
    for _ in range(500):
        yaw = rng.uniform(0, 2 * math.pi)
        pitch = rng.uniform(-1.5, 1.5)
        roll = rng.uniform(-3.1, 3.1)
        y2, p2, r2 = quat_to_euler(*quaternion_from_rpy(roll, pitch, yaw))
        assert abs(math.remainder(y2 - yaw, 2 * math.pi)) < 1e-9
        assert p2 == pytest.approx(pitch, abs=1e-9)
        assert abs(math.remainder(r2 - roll, 2 * math.pi)) < 1e-9


def test_known_attitudes() -> None:
    # 90 deg heading: east. Bow-up pitch and starboard-down roll keep their signs.
    yaw, pitch, roll = quat_to_euler(*quaternion_from_rpy(0.3, 0.2, math.pi / 2))
    assert (yaw, pitch, roll) == pytest.approx((math.pi / 2, 0.2, 0.3))
    x, y, z, w = quaternion_from_rpy(0.0, 0.0, math.pi / 2)
    assert (x, y, z, w) == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))


def test_vectornav_extra_fields_and_ypr() -> None:
    extra = add_checksum(YMR[1:-3] + b",T0000000543")
    assert ImuParser().parse(extra)[0].heading_rad == pytest.approx(6.38 * D2R)
    (s,) = ImuParser().parse(add_checksum(b"VNYPR,+350.000,-002.000,+001.500"))
    assert s.heading_rad == pytest.approx(350 * D2R) and math.isnan(s.yaw_rate_rad_s)


@pytest.mark.parametrize(
    "body",
    [
        b"VNYMR,+006.380,+000.023",
        b"VNYMR," + b"x," * 12,
        b"VNQMR,0,0,0,0,0,0,0,0,0,0,0,0,0",
        b"VNYMR,nan,0,0,0,0,0,0,0,0,0,0,0",
        b"VNYMR",
        b"VNQMR,1,2,3",
    ],
)
def test_bad_vectornav_lines_counted_as_errors(body: bytes) -> None:
    parser = ImuParser()
    assert parser.parse(add_checksum(body)) == []
    assert parser.counters.errors == 1


def test_other_vectornav_register_is_unknown() -> None:
    parser = ImuParser()
    assert parser.parse(add_checksum(b"VNRRG,08,+001.0,+002.0,+003.0")) == []
    assert parser.counters.unknown == 1
    assert parse_vectornav(add_checksum(b"VNWRG,06,0")) is None


def test_nmea_attitude_combines_heading_rot_and_xdr_with_freshness() -> None:
    parser = ImuParser(max_age_s=1.0)
    assert parser.parse(add_checksum(b"YXXDR,A,-2.0,D,PTCH,A,5.0,D,ROLL"), 10.0) == []
    assert parser.parse(add_checksum(b"TIROT,60.0,A"), 10.2) == []
    (s,) = parser.parse(add_checksum(b"HEHDT,123.4,T"), 10.5)
    assert s.source == "NMEA-HDT"
    assert s.heading_rad == pytest.approx(123.4 * D2R)
    assert s.pitch_rad == pytest.approx(-2 * D2R) and s.roll_rad == pytest.approx(5 * D2R)
    assert s.yaw_rate_rad_s == pytest.approx(D2R)  # 60 deg/min
    (s,) = parser.parse(add_checksum(b"GPTHS,200.0,A"), 11.1)  # XDR now 1.1 s old
    assert math.isnan(s.pitch_rad) and math.isnan(s.roll_rad)
    assert s.yaw_rate_rad_s == pytest.approx(D2R)  # ROT 0.9 s old: still fresh
    # Magnetic heading ignored unless asked for.
    assert parser.parse(add_checksum(b"HCHDM,10.0,M"), 11.2) == []
    assert len(ImuParser(accept_magnetic=True).parse(add_checksum(b"HCHDM,10.0,M"), 0.0)) == 1
    # Empty HDT: nothing, no error.
    assert parser.parse(b"$IIHDT,,T*0C", 12.0) == []
    assert parser.counters.errors == 0


def test_decoder_accepts_vectornav_checksum_styles() -> None:
    decoder = ImuDecoder()
    body = YMR[1:-3]
    from avalon_drivers.core.framing import vectornav_crc16

    stream = YMR + b"\r\n" + b"$" + body + b"*XX\r\n" + b"$%s*%04X\r\n" % (body, vectornav_crc16(body))
    out = decoder.feed(stream, 1.0)
    assert len(out) == 3 and len({s.heading_rad for s in out}) == 1
