"""NMEA GPS / wind / heading parser against the real logs and pynmeagps called directly."""

from __future__ import annotations

import datetime
import functools
import math
import operator
import random
import re
from functools import reduce
from pathlib import Path

import pytest
from pynmeagps import NMEAReader
from pynmeagps.nmeatypes_core import VALCKSUM

from avalon_drivers.core.framing import Counters, LineFramer, read_chunks
from avalon_drivers.core.nmea import (
    Fix,
    Heading,
    NmeaDecoder,
    NmeaParser,
    PitchRoll,
    RateOfTurn,
    Velocity,
    WaterSpeed,
    Wind,
)
from datafiles import DATA

NMEA_FILES = sorted((DATA / "nmea").glob("*.log"))
KN = 1852.0 / 3600.0
D2R = math.pi / 180.0


@functools.cache
def _framed_and_parsed(path: Path) -> tuple[list[bytes], list[list], Counters]:
    """Framer + parser over a whole log: sentences, samples per sentence, counters.

    Cached: the plaka log is decoded once for the tests that need it.
    """
    framer = LineFramer(comment_prefix=b"#")
    parser = NmeaParser(framer.counters)
    sentences = list(framer.feed_iter(read_chunks(str(path))))
    return sentences, [parser.parse(s) for s in sentences], framer.counters


def _decode_file(path: Path) -> tuple[Counters, list]:
    _, samples, counters = _framed_and_parsed(path)
    return counters, [s for per_sentence in samples for s in per_sentence]


def _independent_lines(path: Path) -> list[bytes]:
    """Lines of a log split naively (no framer), comments dropped, CR/LF stripped."""
    lines = []
    for raw in path.read_bytes().replace(b"\r", b"\n").split(b"\n"):
        raw = raw.strip()
        if raw.startswith(b"$") or raw.startswith(b"!"):
            lines.append(raw)
    return lines


def _library(sentence: bytes):
    """pynmeagps with its own checksum check; None if it refuses the sentence."""
    try:
        return NMEAReader.parse(sentence, validate=VALCKSUM)
    except Exception:  # noqa: BLE001 - 'refused' is all the comparison needs
        return None


def _isnum(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _close(a: float, b: float, tol: float = 1e-9) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


def _ang_close(a: float, b: float, tol: float = 1e-9) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(math.remainder(a - b, 2 * math.pi)) <= tol


def _compass_from(deg) -> float:
    return deg * D2R % (2 * math.pi) if _isnum(deg) else math.nan


def _secs(t) -> float:
    if isinstance(t, datetime.time):
        return t.hour * 3600 + t.minute * 60 + t.second + t.microsecond / 1e6
    return math.nan


def _expected(msg) -> list[tuple[str, dict]]:
    """What the parser must output for one library-decoded message (independent rules)."""
    kind = msg.msgID
    out: list[tuple[str, dict]] = []
    has_pos = _isnum(getattr(msg, "lat", "")) and _isnum(getattr(msg, "lon", ""))
    if kind == "GGA" and _isnum(msg.quality) and msg.quality > 0 and has_pos:
        out.append(
            (
                "Fix",
                dict(
                    lat_deg=msg.lat,
                    lon_deg=msg.lon,
                    alt_m=msg.alt if _isnum(msg.alt) else math.nan,
                    fix_quality=msg.quality,
                    time_utc_s=_secs(msg.time),
                ),
            )
        )
    elif kind == "GLL" and msg.status == "A" and msg.posMode != "N" and has_pos:
        out.append(("Fix", dict(lat_deg=msg.lat, lon_deg=msg.lon, time_utc_s=_secs(msg.time))))
    elif kind == "GNS" and any(c not in "NV" for c in str(msg.posMode)) and has_pos:
        out.append(("Fix", dict(lat_deg=msg.lat, lon_deg=msg.lon, time_utc_s=_secs(msg.time))))
    elif kind == "RMC" and msg.status == "A" and msg.posMode != "N":
        if has_pos:
            out.append(("Fix", dict(lat_deg=msg.lat, lon_deg=msg.lon, time_utc_s=_secs(msg.time))))
        if _isnum(msg.spd):
            out.append(("Velocity", dict(sog_mps=msg.spd * KN, cog_rad=_compass_from(msg.cog))))
    elif kind == "VTG" and msg.posMode != "N":
        sog = msg.sogn * KN if _isnum(msg.sogn) else (msg.sogk / 3.6 if _isnum(msg.sogk) else None)
        if sog is not None:
            out.append(("Velocity", dict(sog_mps=sog, cog_rad=_compass_from(msg.cogt))))
    elif kind == "MWV" and msg.status == "A" and _isnum(msg.angle) and _isnum(msg.speed):
        factor = {"N": KN, "K": 1 / 3.6, "M": 1.0, "S": 1609.344 / 3600}[msg.speedu]
        out.append(
            (
                "Wind",
                dict(
                    angle_rad=math.remainder(msg.angle * D2R, 2 * math.pi),
                    speed_mps=msg.speed * factor,
                    reference=msg.reference,
                ),
            )
        )
    elif kind == "HDT" and _isnum(msg.headingT):
        out.append(("Heading", dict(heading_rad=_compass_from(msg.headingT), reference="T")))
    elif kind == "HDM" and _isnum(msg.headingM):
        out.append(("Heading", dict(heading_rad=_compass_from(msg.headingM), reference="M")))
    elif kind == "VHW" and (_isnum(msg.spdN) or _isnum(msg.spdK)):
        spd = msg.spdN * KN if _isnum(msg.spdN) else msg.spdK / 3.6
        out.append(("WaterSpeed", dict(speed_mps=spd, heading_true_rad=_compass_from(msg.hdgT))))
    return out


ANGLE_FIELDS = {"cog_rad", "angle_rad", "heading_rad", "heading_true_rad"}


COMPARED_TYPES = {b"GGA", b"GLL", b"GNS", b"RMC", b"VTG", b"MWV", b"HDT", b"HDM", b"VHW"}


def _checksum_ok(line: bytes) -> bool:
    """Independent NMEA checksum check (per-byte XOR), for the framing comparison."""
    star = line.find(b"*")
    if star < 0 or len(line) < star + 3:
        return False
    try:
        return int(line[star + 1 : star + 3], 16) == reduce(operator.xor, line[1:star], 0)
    except ValueError:
        return False


@pytest.mark.parametrize("path", NMEA_FILES, ids=lambda p: p.name)
def test_every_log_decodes_and_matches_pynmeagps_sentence_by_sentence(path: Path) -> None:
    sentences, parsed, counters = _framed_and_parsed(path)  # parsing must never raise
    # Framing agrees with a naive line split + an independent checksum check (the framer
    # cuts receiver trailers after *HH, so compare up to the checksum).
    naive = [line[: line.find(b"*") + 3] for line in _independent_lines(path) if _checksum_ok(line)]
    assert sentences == naive
    compared = 0
    for sentence, samples in zip(sentences, parsed, strict=False):
        if sentence[3:6] not in COMPARED_TYPES:
            continue
        msg = _library(sentence)
        if msg is None:
            assert samples == [], sentence
            continue
        expected = _expected(msg)
        assert [type(s).__name__ for s in samples] == [name for name, _ in expected], sentence
        for sample, (_, fields) in zip(samples, expected, strict=False):
            assert sample.talker == msg.talker
            for key, value in fields.items():
                got = getattr(sample, key)
                if isinstance(value, str) or key == "fix_quality":
                    assert got == value, (sentence, key)
                elif key in ANGLE_FIELDS:
                    assert _ang_close(got, value), (sentence, key, got, value)
                else:
                    assert _close(got, float(value)), (sentence, key, got, value)
            compared += 1
    assert counters.errors == 0
    assert counters.parsed + counters.unknown + counters.errors == len(sentences)
    if path.name not in ("gpsd-ublox-neo-m8n.log", "gpsd-bu303-moving.log", "gpsd-trimble-smtx.log"):
        assert compared > 0


def _valid_count(path: Path, kind: str, status_field: str) -> int:
    """Valid sentences counted straight from the file: good checksum, parseable, status A."""
    count = 0
    for line in _independent_lines(path):
        if line[3:6] != kind.encode():
            continue
        msg = _library(line)
        if msg is None or getattr(msg, status_field) != "A":
            continue
        if kind == "GLL" and not (_isnum(msg.lat) and _isnum(msg.lon)):
            continue
        if kind == "MWV" and not (_isnum(msg.angle) and _isnum(msg.speed)):
            continue
        count += 1
    return count


def test_plaka_fixes_and_winds_equal_valid_gll_and_mwv_counts() -> None:
    path = DATA / "nmea" / "signalk-plaka.log"
    counters, out = _decode_file(path)
    fixes = [s for s in out if isinstance(s, Fix)]
    winds = [s for s in out if isinstance(s, Wind)]
    n_gll = _valid_count(path, "GLL", "status")
    n_mwv = _valid_count(path, "MWV", "status")
    assert n_gll > 7000 and n_mwv > 7000
    assert len(fixes) == n_gll
    assert len(winds) == n_mwv
    # Apparent and true wind both come out, told apart by the reference field.
    assert {w.reference for w in winds} == {"R", "T"}
    assert sum(w.is_apparent for w in winds) == sum(1 for w in winds if w.reference == "R")
    # The empty HDT/HDM of this log give no heading and no error.
    assert not any(isinstance(s, Heading) for s in out)
    assert counters.errors == 0
    assert all(-math.pi < w.angle_rad <= math.pi for w in winds)
    assert any(isinstance(s, WaterSpeed) for s in out)


def _nmea_in_bytes(data: bytes) -> list[bytes]:
    """Independent scan: NMEA-looking sentences anywhere in a byte blob."""
    return re.findall(rb"\$[A-Z]{5},[\x20-\x7e]*?\*[0-9A-F]{2}", data)


def test_ublox_binary_log_yields_exactly_its_nmea_fixes() -> None:
    path = DATA / "nmea" / "gpsd-ublox-neo-m8n.log"
    raw = path.read_bytes()
    expected = sum(
        len(_expected(m))
        for m in map(_library, _nmea_in_bytes(raw))
        if m is not None and m.msgID in ("GGA", "GLL", "GNS", "RMC")
    )
    counters, out = _decode_file(path)
    fixes = [s for s in out if isinstance(s, Fix)]
    # This capture turns out to hold UBX binary only (no NMEA text): 0 fixes, all skipped.
    assert len(fixes) == expected
    assert counters.garbage_bytes > 0.8 * len(raw) - 400  # ~400 bytes of comments
    assert counters.errors == 0


def test_nmea_spliced_into_ubx_binary_all_comes_out() -> None:
    """Real u-blox UBX bytes with real NMEA sentences inserted at random byte offsets."""
    ubx = (DATA / "nmea" / "gpsd-ublox-neo-m8n.log").read_bytes()
    ubx = ubx[ubx.index(b"\xb5\x62") :]  # binary part only
    nmea = [s for s in _independent_lines(DATA / "nmea" / "signalk-gps.log")[:300] if _library(s)]
    rng = random.Random(7)
    offsets = sorted(rng.randrange(len(ubx)) for _ in nmea)
    parts, prev = [], 0
    for off, sentence in zip(offsets, nmea, strict=False):
        parts += [ubx[prev:off], sentence + b"\r\n"]
        prev = off
    parts.append(ubx[prev:])
    stream = b"".join(parts)
    decoder = NmeaDecoder()
    out = []
    for i in range(0, len(stream), 64):
        out += decoder.feed(stream[i : i + 64])
    clean = NmeaParser()
    expected = [s for sentence in nmea for s in clean.parse(sentence)]
    assert out == expected
    assert sum(isinstance(s, Fix) for s in out) > 100


def _parse1(line: bytes):
    framed = LineFramer().feed(line + b"\r\n")
    assert len(framed) == 1, line
    return NmeaParser().parse(framed[0])


def _cs(body: str) -> bytes:
    from avalon_drivers.core.framing import add_checksum

    return add_checksum(body.encode())


def test_any_talker_and_units() -> None:
    for talker in ("GP", "GN", "GL", "GA", "BD", "II", "HC", "WI"):
        (wind,) = _parse1(_cs(f"{talker}MWV,90.0,R,10.0,K,A"))
        assert wind.talker == talker
        assert wind.angle_rad == pytest.approx(math.pi / 2)
        assert wind.speed_mps == pytest.approx(10 / 3.6)
    (w,) = _parse1(_cs("WIMWV,270.0,T,5.0,M,A"))
    assert w.angle_rad == pytest.approx(-math.pi / 2) and w.speed_mps == 5.0 and w.reference == "T"
    (w,) = _parse1(_cs("WIMWV,180.0,R,2.0,N,A"))
    assert w.angle_rad == pytest.approx(math.pi) and w.speed_mps == pytest.approx(2 * KN)
    assert _parse1(_cs("WIMWV,10.0,R,2.0,X,A")) == []  # unknown unit
    assert _parse1(_cs("WIMWV,10.0,R,2.0,N,V")) == []  # status invalid


def test_heading_sentences() -> None:
    (h,) = _parse1(_cs("HCHDG,98.3,1.5,E,12.6,W"))
    assert h.reference == "T" and h.heading_rad == pytest.approx((98.3 + 1.5 - 12.6) * D2R)
    (h,) = _parse1(_cs("HCHDG,98.3,,,,"))
    assert h.reference == "M" and h.heading_rad == pytest.approx(98.3 * D2R)
    (h,) = _parse1(_cs("HCHDG,5.0,0.0,E,10.0,W"))
    assert h.heading_rad == pytest.approx((360 - 5.0) * D2R)  # wraps into [0, 2pi)
    (h,) = _parse1(_cs("GPTHS,359.9,A"))
    assert h.reference == "T" and h.heading_rad == pytest.approx(359.9 * D2R)
    assert _parse1(_cs("GPTHS,12.0,V")) == []
    assert _parse1(b"$IIHDT,,T*0C") == []
    assert _parse1(b"$GPHDT,,T*1B") == []


def test_rot_xdr_vhw() -> None:
    (r,) = _parse1(_cs("TIROT,-30.0,A"))
    assert isinstance(r, RateOfTurn) and r.rate_rad_s == pytest.approx(-30 * D2R / 60)
    assert _parse1(_cs("TIROT,12.0,V")) == []
    (pr,) = _parse1(_cs("YXXDR,A,-1.5,D,PTCH,A,2.5,D,ROLL"))
    assert isinstance(pr, PitchRoll)
    assert pr.pitch_rad == pytest.approx(-1.5 * D2R) and pr.roll_rad == pytest.approx(2.5 * D2R)
    (pr,) = _parse1(_cs("YXXDR,A,3.0,D,ROLL,C,20.5,C,AIRTEMP"))
    assert math.isnan(pr.pitch_rad) and pr.roll_rad == pytest.approx(3 * D2R)
    assert _parse1(_cs("YXXDR,C,20.5,C,AIRTEMP")) == []
    (v,) = _parse1(_cs("IIVHW,,T,,M,06.11,N,11.31,K"))
    assert v.speed_mps == pytest.approx(6.11 * KN) and math.isnan(v.heading_true_rad)
    (v,) = _parse1(_cs("IIVHW,10.0,T,8.0,M,,N,3.6,K"))
    assert v.speed_mps == pytest.approx(1.0) and v.heading_mag_rad == pytest.approx(8 * D2R)


def test_fix_validity_rules() -> None:
    assert _parse1(b"$GPGGA,,,,,,0,,,,M,,M,,*66") == []
    assert _parse1(_cs("GPGLL,6005.071,N,02332.346,E,095559,V,N")) == []
    assert _parse1(_cs("GPGLL,6005.071,N,02332.346,E,095559,A,N")) == []  # mode N
    (f,) = _parse1(_cs("GPGLL,6005.071,S,02332.346,W,095559.5,A,D"))
    assert f.lat_deg == pytest.approx(-(60 + 5.071 / 60)) and f.lon_deg == pytest.approx(-(23 + 32.346 / 60))
    assert f.fix_quality == 2 and f.time_utc_s == pytest.approx(9 * 3600 + 55 * 60 + 59.5)
    (f,) = _parse1(_cs("GNGNS,112257.00,3844.24011,N,00908.43828,W,AN,12,1.0,0.3,47.0,,"))
    assert f.fix_quality == 1 and f.num_sats == 12 and f.alt_m == 0.3 and f.geoid_sep_m == 47.0
    assert _parse1(_cs("GNGNS,112257.00,3844.24011,N,00908.43828,W,NN,12,1.0,0.3,47.0,,")) == []
    # RMC void: neither a fix nor a velocity.
    assert _parse1(b"$GPRMC,095255.810,V,2712.6404,S,15303.1201,E,0.00,0.00,080407,,,A*6E") == []
    out = _parse1(b"$GNRMC,081411.000,A,5541.1955,N,03737.2872,E,0.60,301.29,260514,,,A*74")
    assert [type(s) for s in out] == [Fix, Velocity]
    assert out[0].date_utc == datetime.date(2014, 5, 26)
    assert out[1].sog_mps == pytest.approx(0.6 * KN) and out[1].cog_rad == pytest.approx(301.29 * D2R)
    # VTG with empty course: speed only.
    (v,) = _parse1(_cs("GPVTG,,T,,M,0.5,N,0.9,K,A"))
    assert math.isnan(v.cog_rad) and v.sog_mps == pytest.approx(0.5 * KN)


def test_malformed_fields_never_raise() -> None:
    parser = NmeaParser()
    weird = [
        _cs("GPGGA,xx,yy,N,zz,E,q,,,,M,,M,,"),
        _cs("GPGGA"),
        _cs("GPRMC,,A,,,,,,,,,,"),
        _cs("GPXDR,A,1,D"),
        _cs("GPXDR,A,x,D,ROLL,,,,"),
        _cs("GPMWV,abc,R,1,N,A"),
        _cs("GPHDG,1,2,3,4,5,6,7,8"),
        _cs("PGRMZ,246,f,3"),
        _cs("GP"),
        _cs(""),
        b"$*00",
        _cs("GPGLL,9999.999,N,99999.99,E,1,A,A"),
        _cs("GPROT,nan,A"),
        _cs("GPVHW,inf,T,,M,1e400,N,,K"),
    ]
    for line in weird:
        parser.parse(line)
    c = parser.counters
    assert c.parsed + c.unknown + c.errors == len(weird)


def test_type_restriction_and_bad_type_name() -> None:
    parser = NmeaParser(types={"HDT"})
    assert parser.parse(_cs("GPMWV,10,R,1,N,A")) == []
    assert parser.counters.unknown == 1
    with pytest.raises(ValueError, match="cannot decode"):
        NmeaParser(types={"ZZZ"})
