"""serial_bridge node alone: simulator topics in -> protocol bytes on the linked ptys; the
emulated Maestro answers the servo protocol and publishes sim/servo_command; diagnostics.
Plus the node's message -> record conversions."""

from __future__ import annotations

import math
from pathlib import Path

import pyais
import pytest
import serial
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.core.ais import AisReport
from avalon_common.core.frames import Attitude
from avalon_common.ros import conversions as conv
from avalon_common.ros.qos import COMMAND, EVENTS, SENSOR
from avalon_drivers.core.imu import parse_vectornav
from avalon_drivers.core.maestro import (
    DEFAULT_CALIBRATIONS,
    decode_position,
    encode_get_position,
    encode_set_target,
)
from avalon_msgs.msg import ActuatorCommand, ActuatorState, Wind
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_sim.core.samples import GpsFix, GpsVel
from avalon_sim.core.sensors import SensorsConfig
from avalon_sim.core.serial_link import GpsEpochs, LinkConfig
from avalon_sim.nodes import convert as sim_convert
from avalon_sim.nodes.serial_bridge import ais_record, fix_record, imu_record, vel_record
from rosutil import ros_node, spin_until, wait_until

ACT = ("rudder_left", "rudder_right", "sail")


def test_messages_convert_back_to_the_simulator_records() -> None:
    cfg = SensorsConfig()
    fix = GpsFix(stamp=12.4, lat=46.51, lon=-4.02, alt=0.5, horizontal_std_m=2.5, valid=True)
    got_fix = fix_record(sim_convert.gps_fix(fix, cfg))
    assert (got_fix.lat, got_fix.lon, got_fix.alt, got_fix.valid) == (46.51, -4.02, 0.5, True)
    assert (got_fix.stamp, got_fix.horizontal_std_m) == pytest.approx((12.4, 2.5))
    nofix = fix_record(sim_convert.gps_fix(GpsFix(stamp=1.0, lat=46.5, lon=-4.0, valid=False), cfg))
    assert not nofix.valid and math.isnan(nofix.horizontal_std_m)
    vel = GpsVel(
        stamp=12.4,
        vel_north=1.5,
        vel_east=-0.5,
        sog=math.hypot(1.5, 0.5),
        cog=math.atan2(-0.5, 1.5) % (2 * math.pi),
    )
    got = vel_record(sim_convert.gps_vel(vel))
    assert (got.stamp, got.vel_north, got.vel_east) == pytest.approx((12.4, 1.5, -0.5))
    assert got.sog == pytest.approx(vel.sog) and got.cog == pytest.approx(vel.cog)
    att = Attitude(
        heading=5.0,
        roll=-0.2,
        pitch=0.05,
        yaw_rate=-0.1,
        roll_rate=0.02,
        pitch_rate=0.01,
        accel_x=0.3,
        accel_y=-0.1,
        accel_z=-9.7,
    )
    sample, roll_rate, pitch_rate = imu_record(conv.attitude_to_imu(att, conv.to_stamp(3.0)))
    assert (sample.heading, sample.roll, sample.pitch) == pytest.approx((5.0, -0.2, 0.05))
    assert (sample.yaw_rate, roll_rate, pitch_rate) == pytest.approx((-0.1, 0.02, 0.01))
    assert (sample.accel_x, sample.accel_y, sample.accel_z) == pytest.approx((0.3, -0.1, -9.7))
    # AIS: the simulator's two type 24 parts are told apart by what they carry
    common = dict(stamp=0.0, mmsi=227000002)
    a = ais_record(sim_convert.ais_report(AisReport(msg_type=24, part=0, name="DINGHY", **common)))
    b = ais_record(
        sim_convert.ais_report(
            AisReport(msg_type=24, part=1, ship_type=36, length_m=6.0, beam_m=2.0, **common)
        )
    )
    assert (a.part, a.name, b.part, b.ship_type, b.length_m, b.beam_m) == (0, "DINGHY", 1, 36, 6.0, 2.0)
    pos = ais_record(
        sim_convert.ais_report(
            AisReport(
                msg_type=1,
                mmsi=1,
                lat_deg=46.5,
                lon_deg=-4.0,
                sog_mps=5.0,
                cog_rad=1.0,
                heading_rad=1.0,
                rot_rad_s=0.0,
                nav_status=0,
                stamp=2.0,
            )
        )
    )
    assert (pos.msg_type, pos.ais_class, pos.lat_deg, pos.sog_mps, pos.nav_status) == (1, "A", 46.5, 5.0, 0)


def _read_lines(port: serial.Serial, prefix: bytes, n: int, spin) -> list[bytes]:
    """Read until ``n`` lines starting with ``prefix`` came (spinning the test node)."""
    buf, lines = b"", []

    def got() -> bool:
        nonlocal buf
        buf += port.read(port.in_waiting or 1)
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            if line.startswith(prefix):
                lines.append(line + b"\n")
        return len(lines) >= n

    spin(got)
    return lines


def test_bridge_writes_protocol_and_emulates_the_maestro(procs, tmp_path: Path) -> None:
    links = tmp_path / "links"
    procs.run_node(
        "avalon_sim",
        "serial_bridge",
        "-p",
        f"link_dir:={links}",
        "-p",
        "diagnostics_period_s:=0.2",
        log=tmp_path / "bridge.log",
    )
    names = ("gps", "imu", "ais", "maestro")
    assert wait_until(lambda: all((links / n).is_symlink() for n in names), 20.0), "no pty links"
    ports = {n: serial.serial_for_url(str(links / n), timeout=0.05) for n in names}
    try:
        with ros_node("hil_bridge_test") as (node, ex):
            pubs = {
                "fix": node.create_publisher(NavSatFix, "sim/gps/fix", SENSOR),
                "vel": node.create_publisher(TwistStamped, "sim/gps/vel", SENSOR),
                "wind": node.create_publisher(Wind, "sim/wind/apparent", SENSOR),
                "imu": node.create_publisher(Imu, "sim/imu/data", SENSOR),
                "ais": node.create_publisher(AisReportMsg, "sim/ais/report", EVENTS),
                "act": node.create_publisher(ActuatorState, "sim/actuators/state", SENSOR),
            }
            commands: list[ActuatorCommand] = []
            diags: dict[str, dict[str, str]] = {}
            node.create_subscription(ActuatorCommand, "sim/servo_command", commands.append, COMMAND)

            def on_diag(msg: DiagnosticArray) -> None:
                for s in msg.status:
                    diags[s.name] = {kv.key: kv.value for kv in s.values}

            node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, COMMAND)

            def spin(cond, timeout_s: float = 15.0) -> None:
                assert spin_until(ex, cond, timeout_s), "timed out"

            spin(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()))
            spin(lambda: all(diags.get(f"serial_bridge: {n}", {}).get("connected") == "True" for n in names))

            # GPS epoch: the exact sentences of the same records
            fix = GpsFix(stamp=61.2, lat=46.5123456, lon=-4.0123456, alt=1.5, horizontal_std_m=2.4)
            vel = GpsVel(stamp=61.2, vel_north=1.0, vel_east=1.0, sog=math.sqrt(2.0), cog=math.pi / 4)
            epochs = GpsEpochs(LinkConfig())
            want = (epochs.on_fix(fix) + epochs.on_vel(vel)).splitlines(keepends=True)

            def publish_gps() -> bool:
                pubs["fix"].publish(sim_convert.gps_fix(fix, SensorsConfig()))
                pubs["vel"].publish(sim_convert.gps_vel(vel))
                return True

            gps_lines = _read_lines(ports["gps"], b"$GPGGA", 1, lambda c: spin(lambda: publish_gps() and c()))
            # keep publishing: the VTG of the epoch may have come in the same read as the GGA,
            # whose buffer _read_lines drops
            rest = _read_lines(ports["gps"], b"$GPVTG", 1, lambda c: spin(lambda: publish_gps() and c()))
            assert gps_lines[0] == want[0] and want[2] in rest

            wind = Wind(reference=Wind.REFERENCE_APPARENT, angle=-0.5, speed=5.0)
            mwv = _read_lines(
                ports["gps"], b"$WIMWV", 1, lambda c: spin(lambda: pubs["wind"].publish(wind) or c())
            )
            assert mwv[0] == b"$WIMWV,331.4,R,9.72,N,A*1A\r\n"

            att = Attitude(heading=1.0, roll=0.1, pitch=0.02, yaw_rate=0.05, accel_z=-9.8)
            imu = conv.attitude_to_imu(att, conv.to_stamp(3.0))
            # the sample is published until a line comes: on a loaded machine two may come in one read
            vn = _read_lines(
                ports["imu"], b"$VNYMR", 1, lambda c: spin(lambda: pubs["imu"].publish(imu) or c())
            )[0]
            back = parse_vectornav(vn.strip())
            assert back is not None
            assert (back.heading_rad, back.roll_rad, back.pitch_rad) == pytest.approx(
                (1.0, 0.1, 0.02), abs=1e-5
            )
            assert back.yaw_rate_rad_s == pytest.approx(0.05, abs=1e-6)

            ais = sim_convert.ais_report(
                AisReport(
                    stamp=1.0,
                    msg_type=1,
                    mmsi=227000001,
                    lat_deg=46.51,
                    lon_deg=-4.02,
                    sog_mps=5.0,
                    cog_rad=1.5,
                    heading_rad=1.5,
                    rot_rad_s=0.0,
                    nav_status=0,
                )
            )
            vdm = _read_lines(
                ports["ais"], b"!AIVDM", 1, lambda c: spin(lambda: pubs["ais"].publish(ais) or c())
            )[0]
            m = pyais.decode(vdm.strip()).asdict()
            assert (m["mmsi"], m["lat"], m["lon"]) == (227000001, pytest.approx(46.51), pytest.approx(-4.02))

            # Maestro: the servo driver's cycle (3 targets, 3 positions) gets 6 bytes back and
            # becomes one sim/servo_command; positions follow sim/actuators/state.
            cal = DEFAULT_CALIBRATIONS
            wanted = {"rudder_left": 0.2, "rudder_right": 0.15, "sail": -0.6}
            cycle = b"".join(
                encode_set_target(cal[n].channel, cal[n].angle_to_qus(wanted[n])) for n in ACT
            ) + b"".join(encode_get_position(cal[n].channel) for n in ACT)
            sim_angles = ActuatorState(rudder_left=0.1, rudder_right=-0.1, sail=0.4)
            positions: list[float] = []

            def transact() -> bool:
                pubs["act"].publish(sim_angles)
                ports["maestro"].reset_input_buffer()
                ports["maestro"].write(cycle)
                reply = b""
                for _ in range(10):
                    reply += ports["maestro"].read(6 - len(reply))
                    if len(reply) == 6:
                        break
                ex.spin_once(timeout_sec=0.02)
                if len(reply) != 6:
                    return False
                positions[:] = [
                    cal[n].qus_to_angle(decode_position(reply[2 * i : 2 * i + 2])) for i, n in enumerate(ACT)
                ]
                return positions == pytest.approx([0.1, -0.1, 0.4], abs=1e-3) and bool(commands)

            spin(transact)
            cmd = commands[-1]
            for n in ACT:
                assert getattr(cmd, n) == pytest.approx(cal[n].qus_to_angle(cal[n].angle_to_qus(wanted[n])))
            n_cmds = len(commands)
            spin(
                lambda: (
                    int(diags["serial_bridge: maestro"]["commands_published"]) >= n_cmds
                    and int(diags["serial_bridge: maestro"]["replies"]) >= 1
                    and int(diags["serial_bridge: gps"]["lines_out"]) >= 4
                )
            )
            assert diags["serial_bridge: encoder"]["encode_errors"] == "0"
    finally:
        for p in ports.values():
            p.close()
    procs.close()
    assert wait_until(lambda: not any((links / n).is_symlink() for n in names), 10.0), (
        "links left behind at shutdown"
    )
