"""Line framer: chunking, terminators, garbage, overlong lines, checksums, comments."""

from __future__ import annotations

import binascii
import random
from functools import reduce

import pytest

from avalon_drivers.core.framing import (
    Counters,
    FramingError,
    LineFramer,
    add_checksum,
    nmea_checksum,
    vectornav_crc16,
)

GGA = b"$GPGGA,085411.000,5222.3215,N,00454.5778,E,1,4,2.95,16.0,M,47.0,M,,*61"
RMC = b"$GPRMC,085411.000,A,5222.3215,N,00454.5778,E,0.58,251.34,030414,,,A*63"
AIS = b"!AIVDM,1,1,,B,13aGra0P00PHid>NK9<2FOw`R61p,0*50"


def test_checksum_matches_per_byte_xor_for_many_lengths() -> None:
    rng = random.Random(1)
    for n in range(0, 300):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert nmea_checksum(data) == reduce(lambda a, b: a ^ b, data, 0)


def test_known_sentences_have_valid_checksums() -> None:
    for line in (GGA, RMC, AIS):
        assert nmea_checksum(line[1:-3]) == int(line[-2:], 16)
        assert add_checksum(line[1:-3], line[:1]) == line


def _vn_reference_crc(data: bytes) -> int:
    """VectorNav's published CRC-16 routine, written out byte by byte."""
    crc = 0
    for c in data:
        crc = ((crc >> 8) | (crc << 8)) & 0xFFFF
        crc ^= c
        crc ^= (crc & 0xFF) >> 4
        crc ^= (crc << 12) & 0xFFFF
        crc ^= ((crc & 0xFF) << 5) & 0xFFFF
    return crc


def test_vectornav_crc16_equals_reference_algorithm() -> None:
    rng = random.Random(2)
    for n in range(0, 120, 7):
        data = bytes(rng.randrange(32, 127) for _ in range(n))
        assert vectornav_crc16(data) == _vn_reference_crc(data) == binascii.crc_hqx(data, 0)


@pytest.mark.parametrize("terminator", [b"\r\n", b"\n", b"\r", b"\n\r"])
def test_terminator_variants(terminator: bytes) -> None:
    framer = LineFramer()
    stream = terminator.join([GGA, RMC, AIS]) + terminator
    assert framer.feed(stream) == [GGA, RMC, AIS]
    assert framer.counters.lines == 3
    assert framer.counters.garbage_bytes == 0


def test_arbitrary_chunking_gives_same_sentences() -> None:
    stream = b"\r\n".join([GGA, RMC, AIS] * 20) + b"\r\n"
    rng = random.Random(3)
    for _ in range(50):
        framer = LineFramer()
        out: list[bytes] = []
        pos = 0
        while pos < len(stream):
            step = rng.randint(1, 40)
            out += framer.feed(stream[pos : pos + step])
            pos += step
        assert out == [GGA, RMC, AIS] * 20


def test_partial_line_waits_for_terminator_and_flush_completes_it() -> None:
    framer = LineFramer()
    assert framer.feed(GGA[:30]) == []
    assert framer.feed(GGA[30:]) == []  # no terminator yet
    assert framer.flush() == [GGA]


def test_garbage_and_binary_between_sentences_are_skipped_and_counted() -> None:
    noise = bytes([0xB5, 0x62, 0x01, 0x07, 0x00, 0xFF, 0x10]) + b"hello"
    framer = LineFramer()
    out = framer.feed(noise + GGA + b"\r\n" + noise + RMC + b"\r\n")
    assert out == [GGA, RMC]
    assert framer.counters.garbage_bytes == 2 * len(noise)


def test_binary_byte_inside_sentence_aborts_it() -> None:
    broken = GGA[:20] + b"\x00" + GGA[20:]
    framer = LineFramer()
    assert framer.feed(broken + b"\r\n" + RMC + b"\r\n") == [RMC]
    assert framer.counters.lines == 1


def test_new_start_char_aborts_truncated_sentence() -> None:
    framer = LineFramer()
    assert framer.feed(GGA[:25] + RMC + b"\r\n") == [RMC]
    assert framer.counters.garbage_bytes == 25


def test_glued_sentences_without_terminator_are_both_accepted() -> None:
    framer = LineFramer()
    assert framer.feed(GGA + RMC + b"\r\n") == [GGA, RMC]


def test_overlong_line_dropped_counted_and_memory_bounded() -> None:
    framer = LineFramer(max_line_len=100)
    long_line = b"$GPXXX," + b"1," * 200
    out = framer.feed(long_line[:150])
    out += framer.feed(long_line[150:] + b"*00\r\n" + GGA + b"\r\n")
    assert out == [GGA]
    assert framer.counters.overlong == 1
    assert framer.counters.garbage_bytes == 0  # the dropped line is counted once, as overlong
    # A line exactly at the cap passes.
    body = b"GPTXT," + b"A" * (100 - 1 - 6 - 3)
    exact = add_checksum(body)
    assert len(exact) == 100
    assert framer.feed(exact + b"\n") == [exact]


def test_bad_checksum_dropped_and_counted() -> None:
    bad = GGA[:-2] + b"62"
    framer = LineFramer()
    assert framer.feed(bad + b"\r\n" + GGA + b"\r\n") == [GGA]
    assert framer.counters.bad_checksum == 1
    assert framer.counters.lines == 2


def test_non_hex_checksum_counts_as_bad() -> None:
    framer = LineFramer()
    assert framer.feed(GGA[:-2] + b"G1\r\n") == []
    assert framer.counters.bad_checksum == 1


def test_lowercase_checksum_accepted_and_normalised() -> None:
    line = add_checksum(b"GPHDT,12.5,T")
    lower = line[:-2] + line[-2:].lower()
    assert LineFramer().feed(lower + b"\r\n") == [line]


def test_missing_checksum_rejected_unless_accepted() -> None:
    no_cs = GGA[:-3]
    strict = LineFramer()
    assert strict.feed(no_cs + b"\r\n") == []
    assert strict.counters.missing_checksum == 1
    lax = LineFramer(accept_missing_checksum=True)
    assert lax.feed(no_cs + b"\r\n" + no_cs + b"*\r\n") == [GGA, GGA]
    assert lax.counters.missing_checksum == 2


def test_trailer_after_checksum_is_cut() -> None:
    line = b"!AIVDM,2,2,6,A,3OLc=UCRp,0*4A"
    assert LineFramer().feed(line + b",b003660465\r\n" + line + b"   \r\n") == [line, line]


def test_comment_lines_skipped_only_when_enabled() -> None:
    stream = b"# comment with " + AIS + b"\n" + GGA + b"\n#\n" + RMC + b"\n"
    replay = LineFramer(comment_prefix=b"#")
    assert replay.feed(stream) == [GGA, RMC]
    assert replay.counters.comment_lines == 2
    live = LineFramer()
    assert live.feed(stream) == [AIS, GGA, RMC]


def test_comment_split_across_chunks() -> None:
    framer = LineFramer(comment_prefix=b"#")
    out = framer.feed(GGA + b"\n")
    out += framer.feed(b"# a comment " + RMC[:10])
    out += framer.feed(RMC[10:] + b" still comment\n" + RMC + b"\n")
    assert out == [GGA, RMC]
    # '#' inside a line is not a comment start.
    assert framer.feed(b"xx#" + GGA + b"\n") == [GGA]


def test_vectornav_checksums() -> None:
    body = b"VNYPR,+010.000,-002.000,+001.500"
    crc_line = b"$%s*%04X" % (body, vectornav_crc16(body))
    xx_line = b"$" + body + b"*XX"
    xor_line = add_checksum(body)
    vn = LineFramer(vectornav=True)
    assert vn.feed(b"\r\n".join([crc_line, xx_line, xor_line]) + b"\r\n") == [crc_line, xx_line, xor_line]
    bad_crc = crc_line[:-1] + (b"0" if crc_line[-1:] != b"0" else b"1")
    assert vn.feed(bad_crc + b"\r\n") == []
    assert vn.counters.bad_checksum == 1
    plain = LineFramer()
    assert plain.feed(xx_line + b"\r\n") == []


def test_shared_counters_and_reset() -> None:
    counters = Counters()
    framer = LineFramer(counters=counters)
    framer.feed(GGA[:30])
    framer.reset()
    assert framer.feed(GGA[30:] + b"\r\n") == []
    assert counters is framer.counters
    assert counters.as_dict()["lines"] == 0


def test_bad_configuration_raises() -> None:
    with pytest.raises(FramingError, match="max_line_len"):
        LineFramer(max_line_len=3)
    with pytest.raises(FramingError, match="comment_prefix"):
        LineFramer(comment_prefix=b"//")
