"""Pure parts of the HIL serial link: records -> exact sentences, the drivers' parsers read
them back, the Maestro link (targets -> angles, feedback), ptys."""

from __future__ import annotations

import datetime
import functools
import math
import operator

import numpy as np
import pyais
import pytest
import serial
from scipy.spatial.transform import Rotation

from avalon_drivers.core.imu import parse_vectornav
from avalon_drivers.core.maestro import (
    DEFAULT_CALIBRATIONS,
    ServoCalibration,
    decode_position,
    encode_get_position,
    encode_set_target,
)
from avalon_drivers.core.nmea import Fix, NmeaParser, Velocity, Wind
from avalon_sim.core.samples import ActuatorCommand, AisReport, GpsFix, GpsVel, ImuSample, WindSample
from avalon_sim.core.serial_link import (
    GpsEpochs,
    LinkConfig,
    MaestroLink,
    Pty,
    SerialLinkError,
    ais_lines,
    body_field,
    gga_line,
    mwv_line,
    parse_utc,
    vnymr_line,
)

KN = 1852.0 / 3600.0
CFG = LinkConfig(start_utc=datetime.datetime(2024, 6, 1, 12, 0, 0, tzinfo=datetime.timezone.utc), uere_m=3.0)
# One epoch of a sample run: 61.2 s after 12:00:00 UTC.
FIX = GpsFix(stamp=61.2, lat=46.5123456, lon=-4.0123456, alt=1.5, horizontal_std_m=2.4, valid=True)
VEL = GpsVel(stamp=61.2, vel_north=1.0, vel_east=1.0, sog=math.sqrt(2.0), cog=math.pi / 4)


def nmea(body: str) -> bytes:
    """A sentence with its checksum computed here, independently of the encoders."""
    cs = functools.reduce(operator.xor, body.encode("ascii"), 0)
    return f"${body}*{cs:02X}\r\n".encode("ascii")


def test_gps_epoch_is_gga_rmc_vtg_exactly() -> None:
    epochs = GpsEpochs(CFG)
    out = epochs.on_fix(FIX) + epochs.on_vel(VEL)
    # 0.5123456 deg = 30.740736', 0.0123456 deg = 0.740736'; HDOP = 2.4 m / 3 m;
    # sqrt(2) m/s = 2.749 kn = 5.091 km/h, course 45 deg; 1 June 2024.
    assert out == (
        nmea("GPGGA,120101.20,4630.74074,N,00400.74074,W,1,08,0.8,1.5,M,,M,,")
        + nmea("GPRMC,120101.20,A,4630.74074,N,00400.74074,W,2.75,45.0,010624,,,A")
        + nmea("GPVTG,45.0,T,,M,2.75,N,5.09,K,A")
    )


def test_gps_epoch_order_and_missing_partner() -> None:
    epochs = GpsEpochs(CFG)
    # velocity first: VTG at once, then GGA + RMC with the fix
    first = epochs.on_vel(VEL)
    assert first.startswith(b"$GPVTG") and first.count(b"\n") == 1
    second = epochs.on_fix(FIX)
    assert [line[:6] for line in second.splitlines()] == [b"$GPGGA", b"$GPRMC"]
    # a fix whose velocity never comes (dropout): GGA only; a lone velocity: VTG only
    later = GpsFix(stamp=61.4, lat=FIX.lat, lon=FIX.lon, horizontal_std_m=2.4)
    assert epochs.on_fix(later).startswith(b"$GPGGA") and epochs.on_fix(later).count(b"\n") == 1
    lone = GpsVel(stamp=61.6, vel_north=1.0, vel_east=0.0, sog=1.0, cog=0.0)
    assert epochs.on_vel(lone).startswith(b"$GPVTG")
    # no fix: quality 0, RMC status V
    bad = GpsFix(stamp=61.8, lat=FIX.lat, lon=FIX.lon, valid=False)
    lines = (epochs.on_fix(bad) + epochs.on_vel(GpsVel(61.8, 0.0, 1.0, 1.0, math.pi / 2))).splitlines()
    assert lines[0].split(b",")[6] == b"0" and lines[1].split(b",")[2] == b"V"


def test_gps_epoch_reads_back_through_the_driver_parser() -> None:
    epochs = GpsEpochs(CFG)
    parser = NmeaParser()
    samples = []
    for line in (epochs.on_fix(FIX) + epochs.on_vel(VEL)).splitlines():
        samples += parser.parse(line)
    fixes = [s for s in samples if isinstance(s, Fix)]
    vels = [s for s in samples if isinstance(s, Velocity)]
    assert len(fixes) == 2 and len(vels) == 2  # GGA + RMC fixes, RMC + VTG velocities
    for f in fixes:
        assert f.lat_deg == pytest.approx(FIX.lat, abs=1e-7)
        assert f.lon_deg == pytest.approx(FIX.lon, abs=1e-7)
        assert f.time_utc_s == pytest.approx(12 * 3600 + 61.2, abs=1e-6)
    gga = fixes[0]
    assert gga.hdop * CFG.uere_m == pytest.approx(FIX.horizontal_std_m, abs=0.05 * CFG.uere_m)
    for v in vels:
        assert v.sog_mps == pytest.approx(VEL.sog, abs=0.005 * KN)
        assert v.cog_rad == pytest.approx(VEL.cog, abs=math.radians(0.05))


def test_utc_rolls_over_midnight() -> None:
    cfg = LinkConfig(start_utc=parse_utc("2024-12-31T23:59:59Z"))
    line = gga_line(GpsFix(stamp=2.5, lat=0.0, lon=0.0), cfg)
    assert line.split(b",")[1] == b"000001.50"
    tod, date = cfg.utc(2.5)
    assert tod == pytest.approx(1.5) and date == datetime.date(2025, 1, 1)
    assert parse_utc("2024-06-01T12:00:00") == CFG.start_utc  # no zone = UTC
    with pytest.raises(SerialLinkError, match="start_utc"):
        parse_utc("noon")
    with pytest.raises(SerialLinkError, match="uere_m"):
        LinkConfig(uere_m=0.0)


def test_wind_is_mwv_relative_in_knots() -> None:
    line = mwv_line(WindSample(stamp=1.0, angle=-0.5, speed=5.0), CFG)
    # -0.5 rad = 28.65 deg from port = 331.35 deg from the bow; 5 m/s = 9.719 kn
    assert line == nmea("WIMWV,331.4,R,9.72,N,A")
    (wind,) = NmeaParser().parse(line.strip())
    assert isinstance(wind, Wind) and wind.is_apparent
    assert wind.angle_rad == pytest.approx(-0.5, abs=math.radians(0.05))
    assert wind.speed_mps == pytest.approx(5.0, abs=0.005 * KN)


def test_imu_is_vnymr_with_a_consistent_magnetometer() -> None:
    s = ImuSample(
        stamp=3.0, heading=1.0, roll=0.1, pitch=0.02, yaw_rate=0.05, accel_x=0.1, accel_y=0.2, accel_z=-9.8
    )
    line = vnymr_line(s, CFG, roll_rate=0.01, pitch_rate=-0.02)
    # the field in the body frame: NED -> FRD is the inverse of yaw-pitch-roll (ZYX intrinsic)
    mag = Rotation.from_euler("ZYX", [1.0, 0.02, 0.1]).inv().apply(CFG.mag_field_ned_gauss)
    body = (
        "VNYMR,+057.296,+001.146,+005.730,"
        + ",".join(f"{m:+07.4f}" for m in mag)
        + ",+00.100,+00.200,-09.800,+0.010000,-0.020000,+0.050000"
    )
    assert line == nmea(body)
    back = parse_vectornav(line.strip())
    assert back is not None
    assert back.heading_rad == pytest.approx(1.0, abs=1e-5)
    assert back.roll_rad == pytest.approx(0.1, abs=1e-5)
    assert back.pitch_rad == pytest.approx(0.02, abs=1e-5)
    assert back.gyro_rad_s == pytest.approx((0.01, -0.02, 0.05), abs=1e-6)
    assert back.accel_mps2 == pytest.approx((0.1, 0.2, -9.8), abs=1e-3)


def test_body_field_rotations() -> None:
    # heading east: magnetic north is on the port beam (-y); the vertical stays down
    assert body_field(math.pi / 2, 0.0, 0.0, (1.0, 0.0, 0.5)) == pytest.approx((0.0, -1.0, 0.5), abs=1e-12)
    rng = np.random.default_rng(3)
    for h, p, r in rng.uniform([-math.pi, -0.5, -0.8], [math.pi, 0.5, 0.8], size=(20, 3)):
        got = body_field(h, p, r, (0.21, 0.0, 0.42))
        want = Rotation.from_euler("ZYX", [h, p, r]).inv().apply([0.21, 0.0, 0.42])
        assert got == pytest.approx(tuple(want), abs=1e-12)


def test_ais_position_and_static_decode_to_the_record() -> None:
    pos = AisReport(
        stamp=61.2,
        msg_type=1,
        mmsi=227000001,
        lat_deg=46.51,
        lon_deg=-4.02,
        sog_mps=10.0 * KN,
        cog_rad=math.radians(90.0),
        heading_rad=math.radians(91.0),
        rot_rad_s=math.radians(3.0) / 60.0,
        nav_status=0,
    )
    (line,) = ais_lines(pos, CFG)
    assert line.startswith(b"!AIVDM,1,1,,A,") and line.endswith(b"\r\n")
    m = pyais.decode(line.strip()).asdict()
    assert (m["msg_type"], m["mmsi"], m["status"]) == (1, 227000001, 0)
    assert (m["lat"], m["lon"]) == (pytest.approx(46.51, abs=1e-5), pytest.approx(-4.02, abs=1e-5))
    assert (m["speed"], m["course"], m["heading"]) == (pytest.approx(10.0), pytest.approx(90.0), 91)
    assert m["second"] == 1  # 12:01:01.2

    b = AisReport(
        stamp=5.0,
        msg_type=18,
        mmsi=227000002,
        lat_deg=46.5,
        lon_deg=-4.0,
        sog_mps=4.0 * KN,
        cog_rad=math.radians(180.0),
        heading_rad=math.nan,
    )
    m = pyais.decode(ais_lines(b, CFG, channel="B")[0].strip()).asdict()
    assert (m["msg_type"], m["mmsi"], m["heading"]) == (18, 227000002, 511)  # 511 = n/a

    static = AisReport(
        stamp=0.0,
        msg_type=5,
        mmsi=227000001,
        name="TEST SHIP",
        ship_type=70,
        length_m=80.0,
        beam_m=12.0,
    )
    lines = ais_lines(static, CFG, seq_id=3)
    assert len(lines) == 2 and all(line.startswith(b"!AIVDM,2,") for line in lines)
    m = pyais.decode(*[line.strip() for line in lines]).asdict()
    assert (m["msg_type"], m["shipname"], m["ship_type"]) == (5, "TEST SHIP", 70)
    assert (m["to_bow"], m["to_stern"], m["to_port"], m["to_starboard"]) == (40, 40, 6, 6)

    part_a = AisReport(stamp=0.0, msg_type=24, mmsi=227000002, name="DINGHY", part=0)
    part_b = AisReport(stamp=0.0, msg_type=24, mmsi=227000002, ship_type=36, length_m=6.0, beam_m=2.0, part=1)
    (la,), (lb,) = ais_lines(part_a, CFG), ais_lines(part_b, CFG)
    ma, mb = pyais.decode(la.strip()).asdict(), pyais.decode(lb.strip()).asdict()
    assert (ma["partno"], ma["shipname"]) == (0, "DINGHY")
    assert (mb["partno"], mb["ship_type"], mb["to_bow"], mb["to_port"]) == (1, 36, 3, 1)
    with pytest.raises(SerialLinkError, match="type 19"):
        ais_lines(
            AisReport(
                stamp=0.0,
                msg_type=19,
                mmsi=1,
            ),
            CFG,
        )


def _targets(angles: dict[str, float], cal: dict[str, ServoCalibration] = DEFAULT_CALIBRATIONS) -> bytes:
    """What the servo driver sends for ``angles``."""
    return b"".join(encode_set_target(cal[n].channel, cal[n].angle_to_qus(a)) for n, a in angles.items())


def test_maestro_targets_become_the_servo_command() -> None:
    link = MaestroLink()
    assert link.command() == ActuatorCommand(0.0, 0.0, 0.0)  # home: 1500 us on every channel
    assert link.feed(_targets({"rudder_left": 0.2, "rudder_right": -0.1})) == b""
    assert link.command().sail == 0.0  # the sail has no new target yet
    link.feed(_targets({"sail": -0.7}))
    cmd = link.command()
    assert cmd.rudder_left == pytest.approx(0.2, abs=1e-12)  # 1680 us: exact in quarter-us
    assert cmd.rudder_right == pytest.approx(-0.1, abs=1e-12)
    sail_cal = DEFAULT_CALIBRATIONS["sail"]
    # 1500 - 0.7 * 318.31 us = 1277.18 us, sent as 5109 quarter-us
    assert cmd.sail == pytest.approx(sail_cal.qus_to_angle(round((1500.0 - 0.7 * 1000.0 / math.pi) * 4)))
    assert abs(cmd.sail + 0.7) <= 0.125 / sail_cal.us_per_rad
    # target 0 (pulses off) keeps the last angle of that channel
    link.feed(encode_set_target(sail_cal.channel, 0) + _targets({"rudder_left": 0.3}))
    cmd2 = link.command()
    assert cmd2.sail == cmd.sail and cmd2.rudder_left == pytest.approx(0.3)


def test_maestro_reports_the_simulated_angles() -> None:
    link = MaestroLink()
    cal = DEFAULT_CALIBRATIONS
    link.feed(_targets({"rudder_left": 0.4, "rudder_right": 0.4, "sail": 1.0}))
    link.advance(0.05)  # before any simulated angle the emulator slews: 2000 us/s * 0.05 s
    assert link.angles()["rudder_left"] == pytest.approx(100.0 / 900.0)
    link.set_angles(0.1, -0.05, math.nan)  # the sail angle unknown: keep its position
    sail_before = link.angles()["sail"]
    link.advance(1.0)  # no longer moves on its own
    reply = link.feed(
        b"".join(encode_get_position(cal[n].channel) for n in ("rudder_left", "rudder_right", "sail"))
    )
    assert len(reply) == 6 and link.replies == 1
    got = [
        cal[n].qus_to_angle(decode_position(reply[2 * i : 2 * i + 2]))
        for i, n in enumerate(("rudder_left", "rudder_right", "sail"))
    ]
    assert got[0] == pytest.approx(0.1, abs=0.5 / 4 / 900.0)
    assert got[1] == pytest.approx(-0.05, abs=0.5 / 4 / 900.0)
    assert got[2] == pytest.approx(sail_before, abs=1e-9)


def test_maestro_feedback_mode_slews_and_calibrations_apply() -> None:
    cal = dict(DEFAULT_CALIBRATIONS)
    cal["rudder_left"] = ServoCalibration(channel=5, center_us=1400.0, us_per_rad=800.0, reversed=True)
    link = MaestroLink(cal, feedback="maestro", rate_us_per_s=1000.0)
    link.feed(_targets({"rudder_left": 0.25, "rudder_right": 0.0, "sail": 0.0}, cal))
    assert link.command().rudder_left == pytest.approx(0.25)  # channel 5, reversed
    assert link.emulator.target_us(5) == pytest.approx(1400.0 - 0.25 * 800.0)
    link.set_angles(0.5, 0.5, 0.5)  # ignored in this mode
    link.advance(0.1)  # 100 us toward 1200 us from home (1500 us)
    assert link.emulator.position_us(5) == pytest.approx(1400.0)
    link.advance(1.0)
    assert link.angles()["rudder_left"] == pytest.approx(0.25)
    with pytest.raises(SerialLinkError, match="position_feedback"):
        MaestroLink(feedback="potentiometer")
    same = dict(DEFAULT_CALIBRATIONS, sail=ServoCalibration(channel=0))
    with pytest.raises(SerialLinkError, match="channels must differ"):
        MaestroLink(same)


def test_pty_link_connection_and_maestro_round_trip(tmp_path) -> None:
    link_path = tmp_path / "hil" / "gps"
    gps = Pty("gps", link_path)
    try:
        assert link_path.is_symlink() and str(link_path.resolve()) == gps.device
        assert not gps.connected
        assert gps.write(b"$GPXXX*00\r\n") == 0 and gps.stats.unheard_lines == 1
        port = serial.serial_for_url(str(link_path), timeout=1.0)
        try:
            assert gps.connected and gps.stats.connects == 1
            line = gga_line(FIX, CFG)
            assert gps.write(line) == len(line)
            assert port.read(len(line)) == line
            assert gps.stats.lines_out == 1 and gps.stats.bytes_out == len(line)
        finally:
            port.close()
        assert not gps.connected
    finally:
        gps.close()
    assert not link_path.exists() and not link_path.is_symlink()

    maestro, link = Pty("maestro"), MaestroLink()
    try:
        port = serial.serial_for_url(maestro.path, timeout=1.0)
        try:
            link.set_angles(0.1, 0.2, 0.3)
            port.write(
                _targets({"rudder_left": 0.0, "rudder_right": 0.0, "sail": 0.5})
                + encode_get_position(DEFAULT_CALIBRATIONS["sail"].channel)
            )
            data = b""
            for _ in range(50):
                connected, readable = maestro.poll(0.1)
                data += maestro.read() if readable else b""
                if len(data) >= 14:
                    break
            assert connected and len(data) == 14  # 3 set-targets + 1 get-position
            maestro.write(link.feed(data))
            reply = port.read(2)
            assert DEFAULT_CALIBRATIONS["sail"].qus_to_angle(decode_position(reply)) == pytest.approx(
                0.3, abs=1e-3
            )
            assert link.command().sail == pytest.approx(0.5, abs=1e-3)
        finally:
            port.close()
    finally:
        maestro.close()
