"""serial_bridge: the simulator's serial mode for hardware-in-the-loop.

Creates one pty per emulated device and links it as ``<link_dir>/<device>`` (e.g.
/tmp/avalon-hil/gps -> /dev/pts/7), so the real drivers' ``port`` parameters can point at
fixed paths. Then, with avalon_sim.core.serial_link:

* ``sim/gps/fix`` + ``sim/gps/vel`` -> GGA, RMC, VTG and ``sim/wind/apparent`` -> MWV on
  the ``gps`` pty (one NMEA stream, as from an instrument multiplexer);
* ``sim/imu/data`` -> ``$VNYMR`` on the ``imu`` pty;
* ``sim/ais/report`` -> ``!AIVDM`` (types 1/18 position, 5/24 static) on the ``ais`` pty;
* ``maestro`` pty: an emulated Pololu Maestro. The servo driver's targets, mapped to angles
  through the calibrations it uses, are published on ``sim/servo_command``
  (avalon_msgs/ActuatorCommand, one per servo-driver transaction) for the simulator to
  follow; the positions it reads back are the simulator's servo angles from
  ``sim/actuators/state`` (``position_feedback`` "sim") or the emulator's own slew
  ("maestro").

The ``hil`` profile remaps the simulator's sensor outputs into the ``sim/`` prefix and its
command input to ``sim/servo_command``, so the drivers own the real topic names and the
chain sim -> pty -> driver -> stack -> servo driver -> pty -> sim is closed.

Diagnostics (``/diagnostics`` every ``diagnostics_period_s`` wall seconds): one task per device,
``serial_bridge: gps`` etc. with hardware_id = its pty device, saying whether a driver has the
port open (``connected``), lines and bytes written, bytes read, lines nobody heard (no driver
on the port), bytes dropped (pty buffer full), lines/s; and ``serial_bridge: encoder`` with the
messages received per input topic. Wall-clocked, so they come before sim time runs.

Run: ``ros2 run avalon_sim serial_bridge --ros-args -p link_dir:=/tmp/avalon-hil``.
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from avalon_common.core.ais import AisReport
from avalon_common.ros import conversions as conv
from avalon_common.ros.diagnostics import status
from avalon_common.ros.node import AvalonNode, spin_node
from avalon_common.ros.qos import COMMAND, EVENTS, SENSOR
from avalon_drivers.core.maestro import declare_calibration
from avalon_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from avalon_msgs.msg import ActuatorState, Wind
from avalon_msgs.msg import AisReport as AisReportMsg
from avalon_sim.core.samples import ActuatorCommand, GpsFix, GpsVel, ImuSample, WindSample
from avalon_sim.core.serial_link import (
    ACTUATORS,
    EncodeError,
    GpsEpochs,
    LinkConfig,
    MaestroLink,
    Pty,
    SerialLinkError,
    ais_lines,
    mwv_line,
    parse_utc,
    vnymr_line,
)

DEVICES = ("gps", "imu", "ais", "maestro")


# --- messages -> simulator records (the inverse of avalon_sim.nodes.convert) -----------


def fix_record(msg: NavSatFix) -> GpsFix:
    """NavSatFix -> GpsFix (accuracy from the covariance when known, else NaN)."""
    known = (
        msg.position_covariance_type != NavSatFix.COVARIANCE_TYPE_UNKNOWN and msg.position_covariance[0] > 0.0
    )
    return GpsFix(
        conv.from_stamp(msg.header.stamp),
        msg.latitude,
        msg.longitude,
        msg.altitude if math.isfinite(msg.altitude) else 0.0,
        math.sqrt(msg.position_covariance[0]) if known else math.nan,
        msg.status.status >= NavSatStatus.STATUS_FIX,
    )


def vel_record(msg: TwistStamped) -> GpsVel:
    """TwistStamped (ENU over ground) -> GpsVel."""
    cog, sog = conv.twist_to_cog_sog(msg)
    vel_north, vel_east = conv.twist_to_ned_velocity(msg)
    return GpsVel(conv.from_stamp(msg.header.stamp), vel_north, vel_east, sog, cog)


def imu_record(msg: Imu) -> tuple[ImuSample, float, float]:
    """Imu (ENU/FLU) -> (ImuSample, roll rate, pitch rate) in the thesis convention."""
    a = conv.imu_to_attitude(msg)
    s = ImuSample(
        conv.from_stamp(msg.header.stamp),
        a.heading,
        a.roll,
        a.pitch,
        a.yaw_rate,
        a.accel_x,
        a.accel_y,
        a.accel_z,
    )
    return s, a.roll_rate, a.pitch_rate


def ais_record(msg: AisReportMsg) -> AisReport:
    """avalon_msgs/AisReport -> core AisReport. A type 24 message with a size or ship type is part B, else
    part A (the simulator sends the name in part A, type and size in part B)."""
    part = -1
    if msg.msg_type == 24:
        part = 1 if (math.isfinite(msg.length) or msg.ship_type > 0) else 0
    length = msg.length if math.isfinite(msg.length) else msg.dim_to_bow + msg.dim_to_stern
    beam = msg.beam if math.isfinite(msg.beam) else msg.dim_to_port + msg.dim_to_starboard
    return AisReport(
        stamp=conv.from_stamp(msg.header.stamp),
        msg_type=msg.msg_type,
        mmsi=msg.mmsi,
        lat_deg=msg.latitude,
        lon_deg=msg.longitude,
        sog_mps=msg.sog,
        cog_rad=msg.cog,
        heading_rad=msg.heading,
        rot_rad_s=msg.rot,
        nav_status=msg.nav_status,
        name=msg.name,
        ship_type=msg.ship_type,
        length_m=length,
        beam_m=beam,
        part=part,
    )


class SerialBridge(AvalonNode):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("serial_bridge")
        d = self.declare
        link_dir = d("link_dir", "/tmp/avalon-hil", "folder of the pty links <link_dir>/<device>; '' = none")
        devices = list(
            d("devices", list(DEVICES), f"devices to emulate, of {', '.join(DEVICES)}", read_only=True)
        )
        bad = [x for x in devices if x not in DEVICES]
        if bad:
            raise ValueError(f"parameter devices: unknown device {bad[0]!r} (allowed: {', '.join(DEVICES)})")
        start_utc = d("start_utc", "2024-06-01T12:00:00Z", "UTC date-time at sim time 0 (ISO 8601)")
        uere_m = d("uere_m", 3.0, "GGA HDOP = accuracy / uere_m (keep equal to gps_driver's)", (0.01, 100.0))
        feedback = d(
            "position_feedback",
            "sim",
            "Maestro positions: 'sim' (the simulated servo angles) or 'maestro' (emulator slew)",
        )
        rate = d(
            "maestro_rate_us_per_s", 2000.0, "emulator slew rate when it moves on its own, us/s", (1.0, 1e6)
        )
        self._diag_period = d("diagnostics_period_s", 1.0, "diagnostics period, wall s", (0.1, 60.0))
        calibrations = {name: declare_calibration(name, self.declare) for name in ACTUATORS}
        try:
            self.cfg = LinkConfig(start_utc=parse_utc(start_utc), uere_m=uere_m)
            self.maestro = MaestroLink(calibrations, feedback=feedback, rate_us_per_s=rate)
        except SerialLinkError as exc:
            raise ValueError(str(exc)) from None

        self.ptys: dict[str, Pty] = {}
        try:
            for dev in devices:
                link = Path(link_dir).expanduser() / dev if link_dir else None
                self.ptys[dev] = Pty(dev, link)
        except SerialLinkError as exc:
            self._close_ptys()
            raise ValueError(str(exc)) from None
        for dev, pty in self.ptys.items():
            self.get_logger().info(f"{dev}: {pty.path} -> {pty.device}")

        self.gps = GpsEpochs(self.cfg)
        self.received: dict[str, int] = {k: 0 for k in ("fix", "vel", "wind", "imu", "ais", "actuators")}
        self.encode_errors = 0
        self.commands_published = 0
        self._ais_seq = 0
        self._ais_channel = 0
        self._lock = threading.Lock()
        self._last_cmd: ActuatorCommand | None = None
        self._last_advance: float | None = None
        self._rate_base: tuple[float, dict[str, int]] = (time.monotonic(), self._line_counts())
        self._rates: dict[str, float] = {}

        self.cmd_pub = self.create_publisher(ActuatorCommandMsg, "sim/servo_command", COMMAND)
        if "gps" in self.ptys:
            self.create_subscription(NavSatFix, "sim/gps/fix", self._on_fix, SENSOR)
            self.create_subscription(TwistStamped, "sim/gps/vel", self._on_vel, SENSOR)
            self.create_subscription(Wind, "sim/wind/apparent", self._on_wind, SENSOR)
        if "imu" in self.ptys:
            self.create_subscription(Imu, "sim/imu/data", self._on_imu, SENSOR)
        if "ais" in self.ptys:
            # an event stream like ais/report: a lost report is a ship the drivers never see
            self.create_subscription(AisReportMsg, "sim/ais/report", self._on_ais, EVENTS)
        if "maestro" in self.ptys:
            self.create_subscription(ActuatorState, "sim/actuators/state", self._on_actuators, SENSOR)
        self.diagnostics.set_period(self._diag_period)
        self.diagnostics.add(self._device_statuses)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if "maestro" in self.ptys:
            self._thread = threading.Thread(target=self._maestro_loop, name="maestro", daemon=True)
            self._thread.start()

    # ------------------------------------------------------------------ sensors -> ptys
    def _write(self, dev: str, data: bytes, lines: int) -> None:
        pty = self.ptys.get(dev)
        if pty is not None and data:
            pty.write(data, lines)

    def _encode_failed(self, what: str, exc: Exception) -> None:
        self.encode_errors += 1
        self.get_logger().warning(f"{what} not sent: {exc}", throttle_duration_sec=5.0)

    def _on_fix(self, msg: NavSatFix) -> None:
        self.received["fix"] += 1
        try:
            data = self.gps.on_fix(fix_record(msg))
        except (EncodeError, SerialLinkError, ValueError) as exc:
            self._encode_failed("GPS fix", exc)
            return
        self._write("gps", data, data.count(b"\n"))

    def _on_vel(self, msg: TwistStamped) -> None:
        self.received["vel"] += 1
        try:
            data = self.gps.on_vel(vel_record(msg))
        except (EncodeError, SerialLinkError, ValueError) as exc:
            self._encode_failed("GPS velocity", exc)
            return
        self._write("gps", data, data.count(b"\n"))

    def _on_wind(self, msg: Wind) -> None:
        self.received["wind"] += 1
        if msg.reference != Wind.REFERENCE_APPARENT:
            return
        try:
            data = mwv_line(WindSample(conv.from_stamp(msg.header.stamp), msg.angle, msg.speed), self.cfg)
        except (EncodeError, ValueError) as exc:
            self._encode_failed("wind", exc)
            return
        self._write("gps", data, 1)

    def _on_imu(self, msg: Imu) -> None:
        self.received["imu"] += 1
        try:
            sample, roll_rate, pitch_rate = imu_record(msg)
            data = vnymr_line(sample, self.cfg, roll_rate, pitch_rate)
        except (EncodeError, ValueError) as exc:
            self._encode_failed("IMU sample", exc)
            return
        self._write("imu", data, 1)

    def _on_ais(self, msg: AisReportMsg) -> None:
        self.received["ais"] += 1
        if msg.own_ship:
            return
        channel = "AB"[self._ais_channel]
        self._ais_channel ^= 1
        try:
            lines = ais_lines(ais_record(msg), self.cfg, channel, self._ais_seq)
        except (EncodeError, SerialLinkError, ValueError) as exc:
            self._encode_failed(f"AIS type {msg.msg_type}", exc)
            return
        if len(lines) > 1 and msg.msg_type == 5:
            self._ais_seq = (self._ais_seq + 1) % 10
        self._write("ais", b"".join(lines), len(lines))

    # ------------------------------------------------------------------ Maestro
    def _on_actuators(self, msg: ActuatorState) -> None:
        self.received["actuators"] += 1
        with self._lock:
            self.maestro.set_angles(msg.rudder_left, msg.rudder_right, msg.sail)

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _maestro_loop(self) -> None:
        pty = self.ptys["maestro"]
        while not self._stop.is_set():
            try:
                connected, readable = pty.poll(0.1)
                if not connected:  # no servo driver on the port: poll would not wait
                    self._stop.wait(0.05)
                    continue
                data = pty.read() if readable else b""
            except (OSError, ValueError):
                return  # closed under us at shutdown
            if not data:
                continue
            now = self._now_s()
            with self._lock:
                if self._last_advance is not None:
                    self.maestro.advance(max(0.0, now - self._last_advance))
                self._last_advance = now
                reply = self.maestro.feed(data)
                cmd = self.maestro.command()
            if reply:
                pty.write(reply, 1)
            if reply or cmd != self._last_cmd:  # one command per driver transaction
                self._publish_command(cmd, now)

    def _publish_command(self, cmd: ActuatorCommand, now: float) -> None:
        msg = ActuatorCommandMsg(rudder_left=cmd.rudder_left, rudder_right=cmd.rudder_right, sail=cmd.sail)
        msg.header.stamp = conv.to_stamp(now)
        self.cmd_pub.publish(msg)
        self._last_cmd = cmd
        self.commands_published += 1

    # ------------------------------------------------------------------ diagnostics
    def _line_counts(self) -> dict[str, int]:
        return {dev: p.stats.lines_out for dev, p in self.ptys.items()}

    def _device_statuses(self) -> list[DiagnosticStatus]:
        """The diagnostics tasks: one per device (hardware_id = its pty) and ``encoder``."""
        now = time.monotonic()
        t0, counts0 = self._rate_base
        counts = self._line_counts()
        if now > t0:
            self._rates = {dev: (counts[dev] - counts0.get(dev, 0)) / (now - t0) for dev in counts}
        self._rate_base = (now, counts)
        out = []
        for dev, pty in self.ptys.items():
            s = pty.stats
            # the Maestro thread polls its own pty; elsewhere poll now
            connected = pty.was_connected if dev == "maestro" else pty.connected
            values: dict[str, Any] = {
                "path": pty.path,
                "device": pty.device,
                "connected": connected,
                "connects": s.connects,
                "lines_out": s.lines_out,
                "bytes_out": s.bytes_out,
                "bytes_in": s.bytes_in,
                "unheard_lines": s.unheard_lines,
                "dropped_bytes": s.dropped_bytes,
                "lines_per_s": round(self._rates.get(dev, 0.0), 2),
            }
            if dev == "maestro":
                with self._lock:
                    angles = self.maestro.angles()
                values.update(
                    replies=self.maestro.replies,
                    commands_published=self.commands_published,
                    **{f"position_{n}": round(a, 4) for n, a in angles.items()},
                )
            if not connected:
                level, text = DiagnosticStatus.WARN, "no driver on the port"
            elif not s.lines_out:
                level, text = DiagnosticStatus.WARN, "driver connected, nothing sent yet"
            else:
                level, text = DiagnosticStatus.OK, "flowing"
            out.append(status(dev, level, text, values, hardware_id=str(pty.device)))
        received = {f"received_{k}": v for k, v in self.received.items()}
        out.append(
            status(
                "encoder",
                DiagnosticStatus.OK if not self.encode_errors else DiagnosticStatus.WARN,
                f"{self.encode_errors} encode errors",
                {**received, "encode_errors": self.encode_errors},
            )
        )
        return out

    # ------------------------------------------------------------------ shutdown
    def _close_ptys(self) -> None:
        for pty in self.ptys.values():
            pty.close()

    def destroy_node(self) -> None:
        """Stop the Maestro thread, close the ptys and remove their links."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(1.0)
        self._close_ptys()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Console entry point ``serial_bridge``."""
    raise SystemExit(spin_node(SerialBridge, args))


if __name__ == "__main__":
    main()
