"""Hardware-in-the-loop serial link: simulator records -> real protocol bytes on ptys, and
an emulated Pololu Maestro whose targets become the simulator's servo command.

Pure (stdlib + the drivers' pure encoders; no rclpy). The ROS node
`avalon_sim.nodes.serial_bridge` feeds it the simulator's sensor records and moves the
bytes; the real drivers read them from the ptys.

What goes where (one pty per device, like the boat's USB-serial adapters):

* GPS pty: per fix ``$GPGGA`` (+ ``$GPRMC`` when the velocity of the same epoch is known),
  per velocity ``$GPVTG``, per apparent-wind sample ``$WIMWV`` (relative, knots): one
  multiplexed NMEA stream as from an instrument bus.
* IMU pty: ``$VNYMR`` per IMU sample (the magnetometer field is synthesised from the
  attitude and `LinkConfig.mag_field_ned_gauss`).
* AIS pty: ``!AIVDM`` type 1/18 position and 5/24 static reports.
* Maestro pty: `MaestroLink` answers the servo driver's compact/Pololu protocol; targets map
  back to angles through the calibrations the servo driver uses
  (`avalon_drivers.core.maestro.DEFAULT_CALIBRATIONS`); the positions it reports are the
  simulated servo angles (``position_feedback="sim"``) or the emulator's own slew
  (``"maestro"``).

Times: sim time ``t`` (s) maps to UTC ``LinkConfig.start_utc + t`` for NMEA time fields
and the AIS time-stamp second.
"""

from __future__ import annotations

import datetime
import errno
import fcntl
import math
import os
import select
import tty
from dataclasses import dataclass, field
from pathlib import Path

from avalon_common.core.ais import AisReport
from avalon_drivers.core.encode import (
    EncodeError,
    encode_ais_position,
    encode_ais_static,
    encode_gga,
    encode_mwv,
    encode_rmc,
    encode_vnymr,
    encode_vtg,
)
from avalon_drivers.core.maestro import ACTUATORS, DEFAULT_CALIBRATIONS, MaestroEmulator, ServoCalibration

from .errors import SimError
from .samples import ActuatorCommand, GpsFix, GpsVel, ImuSample, WindSample

FEEDBACK_MODES = ("sim", "maestro")


class SerialLinkError(SimError):
    """Bad serial-link configuration, or a pty that cannot be created."""


def _utc(value: datetime.datetime) -> datetime.datetime:
    if value.tzinfo is None:
        return value.replace(tzinfo=datetime.timezone.utc)
    return value.astimezone(datetime.timezone.utc)


def parse_utc(text: str) -> datetime.datetime:
    """ISO 8601 date-time (``2024-06-01T12:00:00Z``; no zone = UTC) -> aware UTC datetime."""
    try:
        return _utc(datetime.datetime.fromisoformat(text.strip()))
    except ValueError:
        raise SerialLinkError(f"start_utc: not an ISO 8601 date-time: {text!r}") from None


@dataclass(frozen=True)
class LinkConfig:
    """Encoding choices of the link.

    Args:
        start_utc: UTC date-time at sim time 0.
        uere_m: user equivalent range error, m: HDOP = horizontal sigma / uere_m (the GPS
            driver multiplies back with its own ``uere_m``; keep them equal).
        gps_talker, wind_talker: NMEA talker ids.
        num_sats: satellites reported in GGA.
        mag_field_ned_gauss: Earth field (north, east, down) for the synthetic magnetometer.
    """

    start_utc: datetime.datetime = datetime.datetime(2024, 6, 1, 12, 0, 0, tzinfo=datetime.timezone.utc)
    uere_m: float = 3.0
    gps_talker: str = "GP"
    wind_talker: str = "WI"
    num_sats: int = 8
    mag_field_ned_gauss: tuple[float, float, float] = (0.21, 0.0, 0.42)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_utc", _utc(self.start_utc))
        if not (math.isfinite(self.uere_m) and self.uere_m > 0.0):
            raise SerialLinkError(f"uere_m must be > 0 m, got {self.uere_m}")
        if len(self.mag_field_ned_gauss) != 3:
            raise SerialLinkError("mag_field_ned_gauss must have 3 components")

    def utc(self, t: float) -> tuple[float, datetime.date]:
        """(seconds since UTC midnight, UTC date) at sim time ``t`` s."""
        when = self.start_utc + datetime.timedelta(seconds=t)
        midnight = when.replace(hour=0, minute=0, second=0, microsecond=0)
        return (when - midnight).total_seconds(), when.date()


# --- sensor records -> lines -----------------------------------------------------------


def gga_line(fix: GpsFix, cfg: LinkConfig) -> bytes:
    """``$GPGGA`` of a fix: quality 1 when valid (0 otherwise), HDOP from the accuracy."""
    tod, _ = cfg.utc(fix.stamp)
    hdop = fix.horizontal_std_m / cfg.uere_m if math.isfinite(fix.horizontal_std_m) else math.nan
    return encode_gga(
        fix.lat,
        fix.lon,
        fix.alt,
        tod,
        fix_quality=1 if fix.valid else 0,
        num_sats=cfg.num_sats,
        hdop=hdop,
        talker=cfg.gps_talker,
    )


def rmc_line(fix: GpsFix, vel: GpsVel, cfg: LinkConfig) -> bytes:
    """``$GPRMC`` of a fix and the velocity of the same epoch."""
    tod, date = cfg.utc(fix.stamp)
    return encode_rmc(fix.lat, fix.lon, vel.sog, vel.cog, tod, date, valid=fix.valid, talker=cfg.gps_talker)


def vtg_line(vel: GpsVel, cfg: LinkConfig) -> bytes:
    """``$GPVTG`` of a velocity sample."""
    return encode_vtg(vel.cog, vel.sog, talker=cfg.gps_talker)


def mwv_line(wind: WindSample, cfg: LinkConfig) -> bytes:
    """``$WIMWV`` relative (apparent) wind in knots."""
    return encode_mwv(wind.angle, wind.speed, reference="R", unit="N", talker=cfg.wind_talker)


def body_field(
    heading: float, pitch: float, roll: float, field_ned: tuple[float, float, float]
) -> tuple[float, float, float]:
    """A NED vector seen in the body frame FRD (yaw-pitch-roll, compass heading)."""
    cy, sy = math.cos(heading), math.sin(heading)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    n, e, d = field_ned
    x1, y1 = cy * n + sy * e, -sy * n + cy * e  # yaw
    x2, z2 = cp * x1 - sp * d, sp * x1 + cp * d  # pitch
    y3, z3 = cr * y1 + sr * z2, -sr * y1 + cr * z2  # roll
    return x2, y3, z3


def vnymr_line(imu: ImuSample, cfg: LinkConfig, roll_rate: float = 0.0, pitch_rate: float = 0.0) -> bytes:
    """``$VNYMR`` of an IMU sample (gyro FRD: roll rate, pitch rate, yaw rate)."""
    mag = body_field(imu.heading, imu.pitch, imu.roll, cfg.mag_field_ned_gauss)
    return encode_vnymr(
        imu.heading,
        imu.pitch,
        imu.roll,
        mag,
        (imu.accel_x, imu.accel_y, imu.accel_z),
        (roll_rate, pitch_rate, imu.yaw_rate),
    )


def ais_lines(report: AisReport, cfg: LinkConfig, channel: str = "A", seq_id: int = 0) -> list[bytes]:
    """``!AIVDM`` lines of one AIS record: type 1/18 position, 5 static (two sentences,
    ``seq_id``), 24 static (``part`` 0 = part A, 1 = part B, -1 = both). Dimensions: the
    antenna is taken amidships (half the length to bow and stern, half the beam a side)."""
    if report.msg_type in (1, 18):
        second = int(cfg.utc(report.stamp)[0]) % 60
        return encode_ais_position(
            report.mmsi,
            report.lat_deg,
            report.lon_deg,
            report.sog_mps,
            report.cog_rad,
            report.heading_rad,
            report.rot_rad_s,
            nav_status=report.nav_status if 0 <= report.nav_status <= 15 else 15,
            msg_type=report.msg_type,
            second=second,
            channel=channel,
        )
    if report.msg_type in (5, 24):
        half_l, half_b = report.length_m / 2.0, report.beam_m / 2.0
        lines = encode_ais_static(
            report.mmsi,
            report.name,
            "",
            max(0, report.ship_type),
            half_l,
            half_l,
            half_b,
            half_b,
            msg_type=report.msg_type,
            channel=channel,
            seq_id=seq_id,
        )
        if report.msg_type == 24 and report.part in (0, 1):
            return [lines[report.part]]
        return lines
    raise SerialLinkError(f"AIS type {report.msg_type} is not sent over the link (1, 5, 18, 24)")


class GpsEpochs:
    """Pairs the GPS fix and velocity of an epoch (same stamp) into GGA + RMC + VTG.

    A fix goes out at once as GGA; the velocity as VTG; RMC (which needs both) goes out
    with whichever of the two arrives second. A fix or velocity that never gets its
    partner (a dropout fault) is still sent on its own.
    """

    def __init__(self, cfg: LinkConfig) -> None:
        self.cfg = cfg
        self._fix: GpsFix | None = None
        self._vel: GpsVel | None = None

    def on_fix(self, fix: GpsFix) -> bytes:
        """Lines for a new fix."""
        self._fix = fix
        out = gga_line(fix, self.cfg)
        if self._vel is not None and self._vel.stamp == fix.stamp:
            out += rmc_line(fix, self._vel, self.cfg)
        return out

    def on_vel(self, vel: GpsVel) -> bytes:
        """Lines for a new velocity."""
        self._vel = vel
        out = b""
        if self._fix is not None and self._fix.stamp == vel.stamp:
            out += rmc_line(self._fix, vel, self.cfg)
        return out + vtg_line(vel, self.cfg)


# --- Maestro ---------------------------------------------------------------------------


@dataclass
class MaestroLink:
    """The emulated Maestro of the servo driver, in actuator angles.

    `feed` answers the driver's bytes. `command()` is the servo command the targets stand
    for (home targets at first; a channel switched off, target 0, keeps its last angle).
    With ``feedback="sim"``, `set_angles` makes the positions the
    simulated servo angles (the driver then reads what the simulated servos do, a blocked
    rudder included); with ``"maestro"`` the emulator slews at ``rate_us_per_s`` (as it
    does in ``"sim"`` mode until the first simulated angles came) and `advance` must be
    called with the elapsed time.
    """

    calibrations: dict[str, ServoCalibration] = field(default_factory=lambda: dict(DEFAULT_CALIBRATIONS))
    feedback: str = "sim"
    rate_us_per_s: float = 2000.0
    emulator: MaestroEmulator = field(init=False)
    replies: int = 0
    _sim_seen: bool = field(default=False, repr=False)
    _last: dict[str, float] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.feedback not in FEEDBACK_MODES:
            raise SerialLinkError(
                f"position_feedback must be one of {', '.join(FEEDBACK_MODES)}, got {self.feedback!r}"
            )
        missing = [n for n in ACTUATORS if n not in self.calibrations]
        if missing:
            raise SerialLinkError(f"calibration missing for {', '.join(missing)}")
        channels = [self.calibrations[n].channel for n in ACTUATORS]
        if len(set(channels)) != len(channels):
            raise SerialLinkError(f"actuator channels must differ, got {channels}")
        self.emulator = MaestroEmulator(channels=max(6, max(channels) + 1), rate_us_per_s=self.rate_us_per_s)

    def feed(self, data: bytes) -> bytes:
        """Driver bytes in -> reply bytes out."""
        reply = self.emulator.feed(data)
        if reply:
            self.replies += 1
        return reply

    def advance(self, dt_s: float) -> None:
        """Slew the emulated positions toward the targets (``feedback="maestro"``, or
        ``"sim"`` until the first simulated angles arrived)."""
        if self.feedback == "maestro" or not self._sim_seen:
            self.emulator.advance(dt_s)

    def set_angles(self, rudder_left: float, rudder_right: float, sail: float) -> None:
        """Report these servo angles (rad) from now on (``feedback="sim"``; NaN keeps one)."""
        if self.feedback != "sim":
            return
        self._sim_seen = True
        for name, angle in zip(ACTUATORS, (rudder_left, rudder_right, sail), strict=False):
            if math.isfinite(angle):
                cal = self.calibrations[name]
                self.emulator.set_position_us(cal.channel, cal.angle_to_us(angle))

    def angles(self) -> dict[str, float]:
        """The angles the emulated positions stand for, rad."""
        return {
            n: self.calibrations[n].us_to_angle(self.emulator.position_us(self.calibrations[n].channel))
            for n in ACTUATORS
        }

    def command(self) -> ActuatorCommand:
        """The command the current targets stand for, rad. The emulator starts with every
        target at its home position; a channel switched off (target 0) keeps its last angle."""
        for name in ACTUATORS:
            cal = self.calibrations[name]
            target = self.emulator.target_us(cal.channel)
            if target > 0.0:  # 0 = pulses off: the servo stays where it was
                self._last[name] = cal.us_to_angle(target)
            else:
                self._last.setdefault(name, cal.us_to_angle(self.emulator.home_us))
        return ActuatorCommand(self._last["rudder_left"], self._last["rudder_right"], self._last["sail"])


# --- ptys -------------------------------------------------------------------------------


@dataclass
class PtyStats:
    """Traffic through one pty."""

    bytes_out: int = 0  # written for the driver
    lines_out: int = 0  # sentences (or Maestro replies) written
    bytes_in: int = 0  # read from the driver
    unheard_lines: int = 0  # not written: no driver had the port open
    dropped_bytes: int = 0  # not written: the pty buffer was full (driver not reading)
    connects: int = 0  # times a driver opened the port


class Pty:
    """A raw pseudo-terminal: the bridge owns the master, a driver opens the slave path.

    ``link`` (optional) becomes a symlink to the slave device (e.g. /tmp/avalon-hil/gps ->
    /dev/pts/7), replaced atomically, removed at `close`. The slave is not kept open here,
    so the master reports a hang-up while no driver has the port open: `connected` tells
    whether one does, and what is written meanwhile is counted as unheard and dropped (as
    on a serial line nobody listens to). Writes never block; what the pty buffer (about
    16 KiB) cannot take is dropped and counted.
    """

    def __init__(self, name: str, link: Path | None = None) -> None:
        self.name = name
        self.stats = PtyStats()
        try:
            self.master, slave = os.openpty()
        except OSError as exc:
            raise SerialLinkError(f"{name}: cannot create a pty: {exc}") from None
        try:
            tty.setraw(slave)  # no echo, no CR/LF mapping, no signal characters
            self.device = os.ttyname(slave)
        finally:
            os.close(slave)
        flags = fcntl.fcntl(self.master, fcntl.F_GETFL)
        fcntl.fcntl(self.master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
        self._poll = select.poll()
        self._poll.register(self.master, select.POLLIN)
        self._was_connected = False
        self.link: Path | None = None
        if link is not None:
            self._make_link(Path(link))

    def _make_link(self, link: Path) -> None:
        try:
            link.parent.mkdir(parents=True, exist_ok=True)
            tmp = link.with_name(f".{link.name}.{os.getpid()}")
            if tmp.is_symlink() or tmp.exists():
                tmp.unlink()
            os.symlink(self.device, tmp)
            os.replace(tmp, link)
        except OSError as exc:
            self.close()
            raise SerialLinkError(f"{self.name}: cannot link {link} -> {self.device}: {exc}") from None
        self.link = link

    @property
    def path(self) -> str:
        """What a driver should open: the link if there is one, else the slave device."""
        return str(self.link) if self.link is not None else self.device

    def poll(self, timeout_s: float = 0.0) -> tuple[bool, bool]:
        """(connected, readable): whether a driver has the port open, and whether it wrote
        bytes that wait to be read; waits up to ``timeout_s`` for input."""
        events = self._poll.poll(max(0, int(timeout_s * 1000)))
        flags = events[0][1] if events else 0
        connected = not flags & select.POLLHUP
        if connected and not self._was_connected:
            self.stats.connects += 1
        self._was_connected = connected
        return connected, bool(flags & select.POLLIN) and connected

    @property
    def connected(self) -> bool:
        """True while a driver has the slave open (polls now: call it from the thread
        that uses this pty; `was_connected` is the state at the last poll)."""
        return self.poll(0.0)[0]

    @property
    def was_connected(self) -> bool:
        """The connection state found by the last `poll`/`connected`/`write`."""
        return self._was_connected

    def write(self, data: bytes, lines: int = 1) -> int:
        """Write ``data`` (``lines`` sentences) for the driver; returns bytes written."""
        if not data:
            return 0
        if not self.connected:
            self.stats.unheard_lines += lines
            return 0
        try:
            n = os.write(self.master, data)
        except (BlockingIOError, InterruptedError):
            n = 0
        except OSError as exc:
            if exc.errno != errno.EIO:  # EIO: the driver closed the port just now
                raise
            n = 0
        self.stats.bytes_out += n
        self.stats.dropped_bytes += len(data) - n
        if n == len(data):
            self.stats.lines_out += lines
        return n

    def read(self, size: int = 4096) -> bytes:
        """Bytes the driver wrote (empty if none now, or no driver)."""
        try:
            data = os.read(self.master, size)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:  # no driver has the port open
                return b""
            raise
        self.stats.bytes_in += len(data)
        return data

    def close(self) -> None:
        """Close the master (the driver sees a hang-up) and remove the link if it still
        points here."""
        if self.link is not None:
            try:
                if os.readlink(self.link) == self.device:
                    self.link.unlink()
            except OSError:
                pass
            self.link = None
        if self.master >= 0:
            try:
                self._poll.unregister(self.master)
            except (KeyError, ValueError):
                pass
            os.close(self.master)
            self.master = -1


__all__ = [
    "ACTUATORS",
    "EncodeError",
    "FEEDBACK_MODES",
    "GpsEpochs",
    "LinkConfig",
    "MaestroLink",
    "Pty",
    "PtyStats",
    "SerialLinkError",
    "ais_lines",
    "body_field",
    "gga_line",
    "mwv_line",
    "parse_utc",
    "rmc_line",
    "vnymr_line",
    "vtg_line",
]
