"""IMU decoding: VectorNav ASCII ($VNYMR, $VNQMR, $VNYPR) and NMEA attitude sentences.

Output is `ImuSample` in the compass / NED-body convention used inside Avalon:

- ``heading_rad``: compass, [0, 2pi) clockwise from north (VectorNav yaw is magnetic or
  true depending on the sensor's configuration; NMEA HDT/THS are true);
- ``roll_rad``: + starboard side down; ``pitch_rad``: + bow up (both (-pi, pi]);
- ``yaw_rate_rad_s``: + bow turning to starboard;
- body vectors (gyro, acceleration, magnetic field) in the forward-right-down body frame,
  which is VectorNav's own frame. Acceleration is specific force (at rest z ~ -9.8 m/s^2).

The node converts to ROS ENU / FLU (`sensor_msgs/Imu`) through the common conversions.
VectorNav lines are ``$VNYMR,yaw,pitch,roll,magX,magY,magZ,accX,accY,accZ,gyrX,gyrY,gyrZ*HH``
(degrees, gauss, m/s^2, rad/s) and ``$VNQMR,qx,qy,qz,qw,mag...,acc...,gyr...`` (scalar-last
quaternion of the body attitude in NED, the same rotation as yaw-pitch-roll 3-2-1).
Extra trailing fields (time stamps some configurations append) are ignored.

NMEA attitude (`NmeaAttitude`): the latest HDT/THS heading, ROT rate of turn and XDR
pitch/roll are combined; a sample is emitted on every heading sentence, with the other
quantities if they are younger than ``max_age_s`` (NaN otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.frames import rpy_from_quaternion

from .framing import Counters, LineFramer
from .nmea import Heading, NmeaParser, PitchRoll, RateOfTurn

_NAN = math.nan
_DEG = math.pi / 180.0
_NAN3 = (_NAN, _NAN, _NAN)


#: NMEA attitude: pitch/roll/ROT older than this are unknown, s (the driver's default).
DEFAULT_MAX_AGE_S = 1.0


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One attitude / inertial sample (see module docstring for frames and signs).

    ``quat_xyzw`` is the body-in-NED attitude quaternion (scalar last) when the sensor sent
    one ($VNQMR), else NaNs. ``source`` names the sentence type(s). ``t_s`` is the time
    given to the parser (receive time), NaN if none.
    """

    source: str
    heading_rad: float
    pitch_rad: float
    roll_rad: float
    yaw_rate_rad_s: float
    gyro_rad_s: tuple[float, float, float] = _NAN3
    accel_mps2: tuple[float, float, float] = _NAN3
    mag_gauss: tuple[float, float, float] = _NAN3
    quat_xyzw: tuple[float, float, float, float] = (_NAN, _NAN, _NAN, _NAN)
    t_s: float = _NAN


def _floats(fields: list[bytes]) -> list[float]:
    values = [float(f) for f in fields]
    for v in values:
        if not math.isfinite(v):
            raise ValueError("non-finite value")
    return values


def quat_to_euler(qx: float, qy: float, qz: float, qw: float) -> tuple[float, float, float]:
    """(yaw, pitch, roll) in rad, 3-2-1 order, of a body-in-NED quaternion (scalar last).

    The quaternion is normalised first; yaw is returned in [0, 2pi), pitch in
    [-pi/2, pi/2], roll in (-pi, pi]. Its inverse is ``frames.quaternion_from_rpy``.
    """
    roll, pitch, yaw = rpy_from_quaternion(qx, qy, qz, qw, min_norm=1e-9)
    return wrap_2pi(yaw), pitch, wrap_pi(roll)


def parse_vectornav(sentence: bytes, t_s: float = _NAN) -> ImuSample | None:
    """Decode a framed $VNYMR / $VNQMR / $VNYPR line; None for other VectorNav types.

    Raises ValueError (or IndexError) on malformed numbers or too few fields; the
    `ImuParser` turns those into the ``errors`` counter.
    """
    star = sentence.find(b"*")
    fields = sentence[1 : star if star > 0 else len(sentence)].split(b",")
    kind = fields[0]
    if kind == b"VNYMR":
        if len(fields) < 13:
            raise ValueError(f"VNYMR needs 12 values, got {len(fields) - 1}")
        v = _floats(fields[1:13])
        gyro = (v[9], v[10], v[11])
        return ImuSample(
            "VNYMR",
            wrap_2pi(v[0] * _DEG),
            wrap_pi(v[1] * _DEG),
            wrap_pi(v[2] * _DEG),
            gyro[2],
            gyro,
            (v[6], v[7], v[8]),
            (v[3], v[4], v[5]),
            t_s=t_s,
        )
    if kind == b"VNQMR":
        if len(fields) < 14:
            raise ValueError(f"VNQMR needs 13 values, got {len(fields) - 1}")
        v = _floats(fields[1:14])
        quat = (v[0], v[1], v[2], v[3])
        yaw, pitch, roll = quat_to_euler(*quat)
        gyro = (v[10], v[11], v[12])
        return ImuSample(
            "VNQMR", yaw, pitch, roll, gyro[2], gyro, (v[7], v[8], v[9]), (v[4], v[5], v[6]), quat, t_s=t_s
        )
    if kind == b"VNYPR":
        if len(fields) < 4:
            raise ValueError(f"VNYPR needs 3 values, got {len(fields) - 1}")
        v = _floats(fields[1:4])
        return ImuSample(
            "VNYPR", wrap_2pi(v[0] * _DEG), wrap_pi(v[1] * _DEG), wrap_pi(v[2] * _DEG), _NAN, t_s=t_s
        )
    return None


class NmeaAttitude:
    """Combine NMEA heading (HDT/THS, optionally magnetic HDM/HDG), ROT and XDR into samples.

    Args:
        max_age_s: pitch/roll and rate of turn older than this (parser clock) become NaN.
        accept_magnetic: also emit on magnetic headings (HDM, HDG without variation).
    """

    TYPES = frozenset({"HDT", "THS", "HDG", "HDM", "ROT", "XDR"})

    def __init__(
        self,
        counters: Counters | None = None,
        max_age_s: float = DEFAULT_MAX_AGE_S,
        accept_magnetic: bool = False,
    ) -> None:
        self.counters = counters if counters is not None else Counters()
        self.parser = NmeaParser(self.counters, types=self.TYPES)
        self.max_age_s = float(max_age_s)
        self.accept_magnetic = bool(accept_magnetic)
        self._pitch = self._roll = self._rate = _NAN
        self._t_pitch_roll = self._t_rate = -math.inf

    def parse(self, sentence: bytes, t_s: float) -> list[ImuSample]:
        """Decode one framed NMEA sentence received at ``t_s`` (s); emit on headings."""
        out: list[ImuSample] = []
        for sample in self.parser.parse(sentence):
            if isinstance(sample, PitchRoll):
                if not math.isnan(sample.pitch_rad):
                    self._pitch = sample.pitch_rad
                if not math.isnan(sample.roll_rad):
                    self._roll = sample.roll_rad
                self._t_pitch_roll = t_s
            elif isinstance(sample, RateOfTurn):
                self._rate = sample.rate_rad_s
                self._t_rate = t_s
            elif isinstance(sample, Heading):
                if sample.reference != "T" and not self.accept_magnetic:
                    continue
                fresh_att = t_s - self._t_pitch_roll <= self.max_age_s
                fresh_rate = t_s - self._t_rate <= self.max_age_s
                out.append(
                    ImuSample(
                        "NMEA-" + sample.sentence,
                        sample.heading_rad,
                        self._pitch if fresh_att else _NAN,
                        self._roll if fresh_att else _NAN,
                        self._rate if fresh_rate else _NAN,
                        t_s=t_s,
                    )
                )
        return out


class ImuParser:
    """Decode framed VectorNav and NMEA attitude sentences into `ImuSample` s.

    Never raises on input; counts ``parsed``/``unknown``/``errors``/``outputs``.
    """

    def __init__(
        self,
        counters: Counters | None = None,
        max_age_s: float = DEFAULT_MAX_AGE_S,
        accept_magnetic: bool = False,
    ) -> None:
        self.counters = counters if counters is not None else Counters()
        self.nmea = NmeaAttitude(self.counters, max_age_s, accept_magnetic)

    def parse(self, sentence: bytes, t_s: float = _NAN) -> list[ImuSample]:
        """Decode one framed sentence received at ``t_s`` seconds (parser clock)."""
        if sentence[1:3] != b"VN":
            return self.nmea.parse(sentence, t_s)
        counters = self.counters
        try:
            sample = parse_vectornav(sentence, t_s)
        except Exception:  # noqa: BLE001 - a driver must survive any input
            counters.errors += 1
            return []
        if sample is None:
            counters.unknown += 1
            return []
        counters.parsed += 1
        counters.outputs += 1
        return [sample]


class ImuDecoder:
    """VectorNav-aware framer + `ImuParser` for raw bytes, sharing one `Counters`."""

    def __init__(
        self,
        counters: Counters | None = None,
        max_age_s: float = DEFAULT_MAX_AGE_S,
        accept_magnetic: bool = False,
        **framer_kwargs: Any,
    ) -> None:
        self.counters = counters if counters is not None else Counters()
        framer_kwargs.setdefault("vectornav", True)
        self.framer = LineFramer(counters=self.counters, **framer_kwargs)
        self.parser = ImuParser(self.counters, max_age_s, accept_magnetic)

    def feed(self, chunk: bytes, t_s: float = _NAN) -> list[ImuSample]:
        """Frame ``chunk`` (received at ``t_s``) and decode every completed sentence."""
        out: list[ImuSample] = []
        for sentence in self.framer.feed(chunk):
            out.extend(self.parser.parse(sentence, t_s))
        return out
