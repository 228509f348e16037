"""AIS parser against the real captures and pyais called directly; multipart, NaN, own ship."""

from __future__ import annotations

import math
from pathlib import Path

import pyais
import pytest
from pyais.constants import TurnRate
from pyais.stream import IterMessages

from avalon_drivers.core.ais import (
    REPORT_TYPES,
    AisCounters,
    AisDecoder,
    AisParser,
    split_own_ship,
)
from avalon_drivers.core.framing import LineFramer, read_chunks
from datafiles import DATA

AIS_FILES = sorted(p for p in (DATA / "ais").iterdir() if p.suffix != ".md")
KN = 1852.0 / 3600.0
D2R = math.pi / 180.0


def _naive_lines(path: Path) -> list[bytes]:
    """File lines split without the framer, comments dropped."""
    out = []
    for raw in path.read_bytes().splitlines():
        raw = raw.strip()
        if raw and not raw.startswith(b"#"):
            out.append(raw)
    return out


def _nan_eq(a: float, b: float, tol: float = 1e-9) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


def _expected_fields(msg) -> dict:
    """Independent mapping of a pyais message to report fields (SI, NaN for n/a)."""
    t = msg.msg_type
    f: dict = {"mmsi": msg.mmsi, "msg_type": t}
    if t in (1, 2, 3, 18, 19):
        f["lat_deg"] = math.nan if msg.lat == 91 else msg.lat
        f["lon_deg"] = math.nan if msg.lon == 181 else msg.lon
        f["sog_mps"] = math.nan if msg.speed >= 102.3 else msg.speed * KN
        f["cog_rad"] = math.nan if msg.course >= 360 else msg.course * D2R
        f["heading_rad"] = math.nan if msg.heading >= 360 else msg.heading * D2R
    if t in (1, 2, 3):
        f["nav_status"] = int(msg.status)
        f["rot_rad_s"] = math.nan if isinstance(msg.turn, TurnRate) else msg.turn * D2R / 60
    if t in (5, 19):
        f["name"] = msg.shipname.strip("@ ")
        f["ship_type"] = int(msg.ship_type)
        if msg.to_bow + msg.to_stern:
            f["length_m"] = float(msg.to_bow + msg.to_stern)
            f["dim_to_bow_m"] = float(msg.to_bow)
        if msg.to_port + msg.to_starboard:
            f["beam_m"] = float(msg.to_port + msg.to_starboard)
    if t == 5:
        f["callsign"] = msg.callsign.strip("@ ")
    if t == 24 and msg.partno == 0:
        f["name"] = msg.shipname.strip("@ ")
    if t == 24 and msg.partno == 1:
        f["callsign"] = msg.callsign.strip("@ ")
        f["ship_type"] = int(msg.ship_type)
    return f


@pytest.mark.parametrize("path", AIS_FILES, ids=lambda p: p.name)
def test_every_capture_decodes_and_matches_pyais_message_by_message(path: Path) -> None:
    decoder = AisDecoder(comment_prefix=b"#")
    reports = []
    for i, chunk in enumerate(read_chunks(str(path), 300)):
        reports += decoder.feed(chunk, 0.01 * i)  # must never raise
    assert decoder.counters.errors == 0
    # pyais' own stream reassembly over the naively split lines is the reference.
    reference = []
    for nmea in IterMessages(_naive_lines(path)):
        if not nmea.is_valid:
            continue
        try:
            msg = nmea.decode()
        except Exception:  # noqa: BLE001 - unsupported by pyais: also not a report
            continue
        if msg.msg_type in REPORT_TYPES:
            reference.append((nmea.type == "VDO", msg))
    assert len(reports) == len(reference) > 0
    for report, (own, msg) in zip(reports, reference, strict=False):
        assert report.own_ship is own
        assert report.ais_class == REPORT_TYPES[msg.msg_type]
        for key, value in _expected_fields(msg).items():
            got = getattr(report, key)
            if isinstance(value, float):
                assert _nan_eq(got, value), (key, got, value, msg)
            else:
                assert got == value, (key, got, value, msg)


def test_nais_capture_own_ship_kept_apart() -> None:
    path = DATA / "ais" / "signalk-nais300-merrimac.log"
    vdo_lines = sum(1 for line in _naive_lines(path) if line.startswith(b"!AIVDO"))
    decoder = AisDecoder()
    reports = decoder.feed(path.read_bytes(), 0.0)
    contacts, own = split_own_ship(reports)
    assert len(own) == vdo_lines == decoder.counters.own_ship > 0
    assert all(r.own_ship for r in own) and not any(r.own_ship for r in contacts)
    own_mmsi = {r.mmsi for r in own}
    assert not own_mmsi & {r.mmsi for r in contacts}
    assert decoder.counters.unknown > 0  # $AISSD/$AIVSD/$GPxxx lines counted, not decoded
    assert decoder.counters.other_types.get(8, 0) > 0  # type 8 counted, not reported


def test_gpsd_sample_other_types_counted() -> None:
    decoder = AisDecoder(comment_prefix=b"#")
    decoder.feed((DATA / "ais" / "gpsd-sample.aivdm").read_bytes(), 0.0)
    other = decoder.counters.other_types
    assert {4, 6, 8, 21, 27} <= set(other)
    assert not set(other) & set(REPORT_TYPES)


def _framed(lines: list[str]) -> list[bytes]:
    framer = LineFramer()
    return framer.feed("".join(line + "\r\n" for line in lines).encode())


TYPE5 = [
    "!AIVDM,2,1,0,A,53brRt4000010SG;700iE@LE8@Tp4000000000153P615t0Ht0SCkjH4jC1C,0*1E",
    "!AIVDM,2,2,0,A,`0000000001,2*75",
]


def test_multipart_reassembled() -> None:
    parser = AisParser()
    p1, p2 = _framed(TYPE5)
    assert parser.parse(p1, 0.0) == []
    assert parser.pending_groups == 1
    (report,) = parser.parse(p2, 0.1)
    ref = pyais.decode(*TYPE5)
    assert report.msg_type == 5 and report.mmsi == ref.mmsi
    assert report.name == ref.shipname.strip() and report.callsign == ref.callsign.strip()
    assert parser.pending_groups == 0


def test_multipart_timeout_uses_supplied_clock() -> None:
    parser = AisParser(timeout_s=2.0)
    p1, p2 = _framed(TYPE5)
    parser.parse(p1, 100.0)
    assert parser.parse(p2, 102.5) == []  # group expired before part 2 arrived
    assert parser.counters.fragments_expired == 1
    assert parser.counters.fragments_dropped == 1  # part 2 became an orphan
    parser.parse(p1, 200.0)
    assert len(parser.parse(p2, 201.9)) == 1  # within the timeout
    parser.parse(p1, 300.0)
    parser.expire(302.01)
    assert parser.pending_groups == 0


def test_multipart_keyed_by_channel_and_sequence() -> None:
    parser = AisParser()
    a1, a2 = _framed(TYPE5)
    b1, b2 = _framed_fix([line.replace(",0,A,", ",0,B,") for line in TYPE5])
    parser.parse(a1, 0.0)
    parser.parse(b1, 0.0)
    assert parser.pending_groups == 2
    assert parser.parse(b2, 0.1)[0].channel == "B"
    assert parser.parse(a2, 0.1)[0].channel == "A"
    # Out-of-order fragment 2 without 1: dropped, no crash.
    assert parser.parse(a2, 0.2) == []
    assert parser.counters.fragments_dropped == 1


def _framed_fix(lines: list[str]) -> list[bytes]:
    """Re-checksum edited sentences, then frame them."""
    from avalon_drivers.core.framing import add_checksum

    fixed = [add_checksum(line[1 : line.index("*")].encode(), b"!").decode() for line in lines]
    return _framed(fixed)


def test_not_available_values_become_nan() -> None:
    # pyais-encoded type 1 / 18 with every "not available" code.
    lines = (
        pyais.encode_dict(
            {
                "type": 1,
                "mmsi": 211000001,
                "lat": 91,
                "lon": 181,
                "speed": 102.3,
                "course": 360,
                "heading": 511,
                "turn": -128,
            },
            sentence_type="VDM",
        )
        + pyais.encode_dict(
            {
                "type": 18,
                "mmsi": 211000002,
                "lat": 91,
                "lon": 181,
                "speed": 102.3,
                "course": 360,
                "heading": 511,
            },
            sentence_type="VDM",
        )
        + pyais.encode_dict(
            {
                "type": 1,
                "mmsi": 211000003,
                "lat": 10,
                "lon": 20,
                "speed": 3,
                "course": 90,
                "heading": 91,
                "turn": 127,
            },
            sentence_type="VDM",
        )
    )
    parser = AisParser()
    reports = [r for s in _framed(lines) for r in parser.parse(s, 0.0)]
    assert len(reports) == 3
    for r in reports[:2]:
        for key in ("lat_deg", "lon_deg", "sog_mps", "cog_rad", "heading_rad", "rot_rad_s"):
            assert math.isnan(getattr(r, key)), key
        assert not r.has_position
    r = reports[2]
    assert r.has_position and math.isnan(r.rot_rad_s)  # +127: turning, rate unknown
    assert r.cog_rad == pytest.approx(math.pi / 2) and r.heading_rad == pytest.approx(91 * D2R)
    assert r.sog_mps == pytest.approx(3 * KN)
    # Zero dimensions = not available.
    static = pyais.encode_dict({"type": 5, "mmsi": 211000004, "shipname": "X"}, sentence_type="VDM", seq_id=1)
    (s,) = [r for line in _framed(static) for r in parser.parse(line, 0.0)]
    assert math.isnan(s.length_m) and math.isnan(s.beam_m) and math.isnan(s.dim_to_bow_m)


def test_garbage_sentences_counted_never_raise() -> None:
    parser = AisParser()
    bad = [
        b"!AIVDM*00",
        b"!AIVDM,1,1,,A,,0*00",
        b"!AIVDM,9,1,,A,13aE,0*00",
        b"!AIVDM,1,1,,A,1,0*00",
        b"!AIVDM,1,1,,A,13aENmgP1CPH`N`NJ2L0Mwwb2@Nj,7*00",
        b"!AIVDM,x,y,z,A,1,0*00",
        b"!AIVDM,1,1,,A," + b"w" * 200 + b",0*00",
        b"$GPGGA,1*00",
        b"!AIALR,1*00",
    ]
    for line in bad:
        parser.parse(line, 0.0)
    c = parser.counters
    # One line is fragment 1 of 9: buffered, waiting; every other line is accounted for.
    assert c.fragments == 1 and parser.pending_groups == 1
    assert c.errors + c.unknown + c.parsed + c.fragments == len(bad)
    assert c.unknown == 2
    assert c.outputs == 0  # the 6-bit "type 1" stub has no MMSI: an error, not a contact


def test_bad_timeout_raises() -> None:
    with pytest.raises(ValueError, match="timeout_s"):
        AisParser(timeout_s=0.0)


def test_counters_type() -> None:
    assert isinstance(AisDecoder().counters, AisCounters)
    assert "other_types" in AisCounters().as_dict()
