"""Encoders for hardware-in-the-loop: plain SI values -> real protocol sentences.

The simulator writes these to ptys so the real drivers can read them. Each function returns
complete lines (``bytes`` ending in CR LF; AIS encoders a list of lines).

NMEA sentences are formatted here rather than with pynmeagps' `NMEAMessage`: pynmeagps
1.1.8 does not carry rounded minutes into degrees (89.99999999 deg comes out as
``8960.00000``) and writes floats with all their digits, so lines could exceed 82 chars.
Formatting uses integer arithmetic so minutes are always < 60 and seconds < 60. The
round trips in the tests parse these lines with pynmeagps.

AIS uses ``pyais.encode_dict``. NaN inputs become the AIS "not available" codes. pyais
truncates speed and course to tenths, so the values passed are centred in their quantum
(the receiver then gets the nearest tenth).

Quantisation: latitude/longitude 1e-5 arc-minutes (NMEA), 1/10000 arc-minute (AIS);
time 0.01 s; course/heading/wind angle 0.1 deg (AIS heading 1 deg); speeds 0.01 kn
(NMEA), 0.1 kn (AIS).
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Sequence
from typing import Any

import pyais

from avalon_common.core.angles import wrap_2pi, wrap_pi

from .framing import add_checksum

KNOT_MPS = 1852.0 / 3600.0
_RAD = 180.0 / math.pi
_NAN = math.nan


class EncodeError(ValueError):
    """A value cannot be encoded (wrong range or type)."""


def _line(body: str, start: str = "$") -> bytes:
    return add_checksum(body.encode("ascii"), start.encode("ascii")) + b"\r\n"


def _check_talker(talker: str) -> None:
    if len(talker) != 2 or not talker.isalnum() or not talker.isupper():
        raise EncodeError(f"talker id must be two upper-case characters, got {talker!r}")


def _fmt_time(time_utc_s: float) -> str:
    """hhmmss.ss of seconds since UTC midnight (wrapped into one day); empty if NaN."""
    if math.isnan(time_utc_s):
        return ""
    centis = int(round(time_utc_s * 100.0)) % 8_640_000
    hours, rem = divmod(centis, 360_000)
    minutes, rem = divmod(rem, 6_000)
    seconds, hundredths = divmod(rem, 100)
    return f"{hours:02d}{minutes:02d}{seconds:02d}.{hundredths:02d}"


def _fmt_angle_dm(value_deg: float, deg_digits: int, hemispheres: str) -> tuple[str, str]:
    """(dddmm.mmmmm, hemisphere) of a latitude or longitude in degrees; ("", "") if NaN."""
    if math.isnan(value_deg):
        return "", ""
    units = int(round(abs(value_deg) * 60.0 * 100_000))  # 1e-5 arc-minutes
    degrees, rem = divmod(units, 60 * 100_000)
    minutes, frac = divmod(rem, 100_000)
    hemi = hemispheres[1] if value_deg < 0.0 else hemispheres[0]
    return f"{degrees:0{deg_digits}d}{minutes:02d}.{frac:05d}", hemi


def _fmt(value: float, decimals: int) -> str:
    return "" if math.isnan(value) else f"{value:.{decimals}f}"


def _deg(angle_rad: float) -> float:
    """Compass degrees [0, 360) rounded to 0.1 so 359.96 does not print as 360.0."""
    if math.isnan(angle_rad):
        return _NAN
    deg = round(wrap_2pi(angle_rad) * _RAD, 1)
    return 0.0 if deg >= 360.0 else deg


def encode_gga(
    lat_deg: float,
    lon_deg: float,
    alt_m: float = 0.0,
    time_utc_s: float = 0.0,
    fix_quality: int = 1,
    num_sats: int = 8,
    hdop: float = 1.0,
    talker: str = "GP",
) -> bytes:
    """$--GGA fix. NaN latitude or longitude gives an empty position with quality 0."""
    _check_talker(talker)
    lat, ns = _fmt_angle_dm(lat_deg, 2, "NS")
    lon, ew = _fmt_angle_dm(lon_deg, 3, "EW")
    quality = fix_quality if lat and lon else 0
    if not 0 <= quality <= 9:
        raise EncodeError(f"GGA fix quality must be 0..9, got {fix_quality}")
    body = (
        f"{talker}GGA,{_fmt_time(time_utc_s)},{lat},{ns},{lon},{ew},{quality},"
        f"{max(0, int(num_sats)):02d},{_fmt(hdop, 1)},{_fmt(alt_m, 1)},M,,M,,"
    )
    return _line(body)


def encode_rmc(
    lat_deg: float,
    lon_deg: float,
    sog_mps: float,
    cog_rad: float,
    time_utc_s: float = 0.0,
    date: datetime.date = datetime.date(2000, 1, 1),
    valid: bool = True,
    talker: str = "GP",
) -> bytes:
    """$--RMC recommended minimum: position, speed (m/s -> kn), course (compass rad -> deg).

    Status is ``A`` when ``valid`` and the position is known, ``V`` otherwise.
    """
    _check_talker(talker)
    lat, ns = _fmt_angle_dm(lat_deg, 2, "NS")
    lon, ew = _fmt_angle_dm(lon_deg, 3, "EW")
    ok = valid and bool(lat) and bool(lon)
    status, mode = ("A", "A") if ok else ("V", "N")
    body = (
        f"{talker}RMC,{_fmt_time(time_utc_s)},{status},{lat},{ns},{lon},{ew},"
        f"{_fmt(sog_mps / KNOT_MPS, 2)},{_fmt(_deg(cog_rad), 1)},{date:%d%m%y},,,{mode}"
    )
    return _line(body)


def encode_vtg(cog_rad: float, sog_mps: float, talker: str = "GP") -> bytes:
    """$--VTG course (true, compass rad -> deg) and speed over ground (m/s -> kn and km/h)."""
    _check_talker(talker)
    mode = "N" if math.isnan(sog_mps) else "A"
    body = (
        f"{talker}VTG,{_fmt(_deg(cog_rad), 1)},T,,M,{_fmt(sog_mps / KNOT_MPS, 2)},N,"
        f"{_fmt(sog_mps * 3.6, 2)},K,{mode}"
    )
    return _line(body)


_MWV_UNITS = {"N": KNOT_MPS, "K": 1.0 / 3.6, "M": 1.0}


def encode_mwv(
    angle_rad: float, speed_mps: float, reference: str = "R", unit: str = "N", talker: str = "WI"
) -> bytes:
    """$--MWV wind: angle (rad, (-pi, pi], + from starboard) -> 0..360 deg from the bow.

    ``reference`` R (relative/apparent) or T (true); ``unit`` N (kn), K (km/h), M (m/s).
    NaN angle or speed gives status V with empty fields.
    """
    _check_talker(talker)
    if reference not in ("R", "T"):
        raise EncodeError(f"MWV reference must be 'R' or 'T', got {reference!r}")
    if unit not in _MWV_UNITS:
        raise EncodeError(f"MWV unit must be one of {sorted(_MWV_UNITS)}, got {unit!r}")
    if math.isnan(angle_rad) or math.isnan(speed_mps):
        return _line(f"{talker}MWV,,{reference},,{unit},V")
    angle = _deg(wrap_pi(angle_rad))
    speed = speed_mps / _MWV_UNITS[unit]
    return _line(f"{talker}MWV,{angle:.1f},{reference},{speed:.2f},{unit},A")


def encode_hdt(heading_rad: float, talker: str = "HE") -> bytes:
    """$--HDT true heading (compass rad -> deg); NaN gives an empty field."""
    _check_talker(talker)
    return _line(f"{talker}HDT,{_fmt(_deg(heading_rad), 1)},T")


def _vec3(values: Sequence[float], name: str) -> tuple[float, float, float]:
    if len(values) != 3:
        raise EncodeError(f"{name} must have 3 components, got {len(values)}")
    return float(values[0]), float(values[1]), float(values[2])


def encode_vnymr(
    heading_rad: float,
    pitch_rad: float,
    roll_rad: float,
    mag_gauss: Sequence[float] = (0.0, 0.0, 0.0),
    accel_mps2: Sequence[float] = (0.0, 0.0, -9.80665),
    gyro_rad_s: Sequence[float] = (0.0, 0.0, 0.0),
) -> bytes:
    """VectorNav $VNYMR line in the sensor's number formats (degrees, gauss, m/s^2, rad/s).

    Frames as in `imu.ImuSample`: heading compass, pitch + bow up, roll + starboard down,
    body vectors forward-right-down (accelerometer at rest reads z = -g).
    """
    values = [
        heading_rad,
        pitch_rad,
        roll_rad,
        *_vec3(mag_gauss, "mag"),
        *_vec3(accel_mps2, "accel"),
        *_vec3(gyro_rad_s, "gyro"),
    ]
    if any(not math.isfinite(v) for v in values):
        raise EncodeError("VNYMR values must be finite")
    yaw = wrap_2pi(heading_rad) * _RAD
    yaw = 0.0 if round(yaw, 3) >= 360.0 else yaw
    m, a, g = values[3:6], values[6:9], values[9:12]
    body = (
        f"VNYMR,{yaw:+08.3f},{wrap_pi(pitch_rad) * _RAD:+08.3f},{wrap_pi(roll_rad) * _RAD:+08.3f},"
        f"{m[0]:+07.4f},{m[1]:+07.4f},{m[2]:+07.4f},"
        f"{a[0]:+07.3f},{a[1]:+07.3f},{a[2]:+07.3f},"
        f"{g[0]:+09.6f},{g[1]:+09.6f},{g[2]:+09.6f}"
    )
    return _line(body)


def encode_vnqmr(
    quat_xyzw: Sequence[float],
    mag_gauss: Sequence[float] = (0.0, 0.0, 0.0),
    accel_mps2: Sequence[float] = (0.0, 0.0, -9.80665),
    gyro_rad_s: Sequence[float] = (0.0, 0.0, 0.0),
) -> bytes:
    """VectorNav $VNQMR line: body-in-NED quaternion (x, y, z, w), mag, accel, gyro."""
    if len(quat_xyzw) != 4:
        raise EncodeError(f"quaternion must have 4 components, got {len(quat_xyzw)}")
    q = [float(v) for v in quat_xyzw]
    m, a, g = _vec3(mag_gauss, "mag"), _vec3(accel_mps2, "accel"), _vec3(gyro_rad_s, "gyro")
    if any(not math.isfinite(v) for v in (*q, *m, *a, *g)):
        raise EncodeError("VNQMR values must be finite")
    body = (
        "VNQMR,"
        + ",".join(f"{v:+09.6f}" for v in q)
        + ","
        + ",".join(f"{v:+07.4f}" for v in m)
        + ","
        + ",".join(f"{v:+07.3f}" for v in a)
        + ","
        + ",".join(f"{v:+09.6f}" for v in g)
    )
    return _line(body)


# --- AIS --------------------------------------------------------------------------------


def _tenths(value: float, not_available: float, limit_tenths: int) -> float:
    """Value for a pyais tenths field: centred in its quantum, NA code when NaN."""
    if math.isnan(value):
        return not_available
    k = min(limit_tenths, max(0, int(round(value * 10.0))))
    return (k + 0.5) / 10.0


def _ais_lines(data: dict[str, Any], own_ship: bool, channel: str, seq_id: int | None) -> list[bytes]:
    try:
        lines = pyais.encode_dict(
            data,
            talker_id="AI",
            sentence_type="VDO" if own_ship else "VDM",
            radio_channel=channel,
            seq_id=seq_id,
        )
    except Exception as err:  # pyais raises several types for bad values
        raise EncodeError(f"AIS type {data.get('type')} cannot be encoded: {err}") from err
    return [line.encode("ascii") + b"\r\n" for line in lines]


def _check_mmsi(mmsi: int) -> int:
    if not 0 <= int(mmsi) <= 999_999_999:
        raise EncodeError(f"MMSI must be 0..999999999, got {mmsi}")
    return int(mmsi)


def encode_ais_position(
    mmsi: int,
    lat_deg: float,
    lon_deg: float,
    sog_mps: float,
    cog_rad: float,
    heading_rad: float = _NAN,
    rot_rad_s: float = _NAN,
    nav_status: int = 0,
    msg_type: int = 1,
    second: int = 60,
    own_ship: bool = False,
    channel: str = "A",
) -> list[bytes]:
    """AIS position report, type 1 (class A) or 18 (class B), as !AIVDM (!AIVDO if own ship).

    SI inputs (deg, m/s, compass rad, rad/s + starboard); NaN -> "not available".
    ``second`` is the UTC second of the fix (60 = not available).
    """
    if msg_type not in (1, 18):
        raise EncodeError(f"position reports are type 1 or 18, got {msg_type}")
    data: dict[str, Any] = {
        "type": msg_type,
        "mmsi": _check_mmsi(mmsi),
        "lat": 91.0 if math.isnan(lat_deg) else float(lat_deg),
        "lon": 181.0 if math.isnan(lon_deg) else float(lon_deg),
        "speed": _tenths(sog_mps / KNOT_MPS, 102.3, 1022),
        "course": _tenths(_deg(cog_rad), 360.0, 3599),
        "heading": 511 if math.isnan(heading_rad) else int(round(wrap_2pi(heading_rad) * _RAD)) % 360,
        "second": int(second),
        "accuracy": False,
    }
    if msg_type == 1:
        data["status"] = int(nav_status)
        if math.isnan(rot_rad_s):
            data["turn"] = -128
        else:
            # pyais takes deg/min; the 8-bit field saturates at +-126 (about 708 deg/min).
            data["turn"] = max(-708.0, min(708.0, rot_rad_s * _RAD * 60.0))
    else:
        data["cs"] = True
    return _ais_lines(data, own_ship, channel, None)


def _dim(value: float, limit: int) -> int:
    return 0 if math.isnan(value) else min(limit, max(0, int(round(value))))


def encode_ais_static(
    mmsi: int,
    name: str = "",
    callsign: str = "",
    ship_type: int = 0,
    dim_to_bow_m: float = _NAN,
    dim_to_stern_m: float = _NAN,
    dim_to_port_m: float = _NAN,
    dim_to_starboard_m: float = _NAN,
    msg_type: int = 5,
    own_ship: bool = False,
    channel: str = "A",
    seq_id: int = 0,
) -> list[bytes]:
    """AIS static data: type 5 (class A, two sentences) or 24 (class B: part A then part B).

    Dimensions in metres from the GNSS antenna (NaN -> 0 = not available).
    """
    mmsi = _check_mmsi(mmsi)
    dims = {
        "to_bow": _dim(dim_to_bow_m, 511),
        "to_stern": _dim(dim_to_stern_m, 511),
        "to_port": _dim(dim_to_port_m, 63),
        "to_starboard": _dim(dim_to_starboard_m, 63),
    }
    name, callsign = name.upper()[:20], callsign.upper()[:7]
    if msg_type == 5:
        data = {
            "type": 5,
            "mmsi": mmsi,
            "callsign": callsign,
            "shipname": name,
            "ship_type": int(ship_type),
            **dims,
        }
        return _ais_lines(data, own_ship, channel, seq_id)
    if msg_type == 24:
        part_a = {"type": 24, "mmsi": mmsi, "partno": 0, "shipname": name}
        part_b = {
            "type": 24,
            "mmsi": mmsi,
            "partno": 1,
            "callsign": callsign,
            "ship_type": int(ship_type),
            **dims,
        }
        return _ais_lines(part_a, own_ship, channel, None) + _ais_lines(part_b, own_ship, channel, None)
    raise EncodeError(f"static reports are type 5 or 24, got {msg_type}")
