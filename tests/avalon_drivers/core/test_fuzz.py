"""Seeded fuzz: nothing escapes the framers/parsers, valid lines interleaved with garbage survive.

The framer + NMEA path runs 100,000 mutated lines here; AIS and IMU run 30,000 each to keep
the suite short, and the benchmark `drivers.fuzz_inputs` (bench/drivers_bench.py) runs
100,000 per parser.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

from avalon_common.core.frames import quaternion_from_rpy
from avalon_drivers.core.ais import AisParser
from avalon_drivers.core.encode import encode_hdt, encode_vnqmr, encode_vnymr
from avalon_drivers.core.framing import Counters, LineFramer, read_chunks
from avalon_drivers.core.fuzz import fuzz_inputs, mutate
from avalon_drivers.core.imu import ImuParser
from avalon_drivers.core.nmea import NmeaParser, sentence_type
from datafiles import DATA

N_MUTATED = 100_000
N_MUTATED_SHORT = 30_000


def _framed(path: Path, limit: int | None = None) -> list[bytes]:
    framer = LineFramer(comment_prefix=b"#")
    out = list(framer.feed_iter(read_chunks(str(path))))
    return out[:limit] if limit else out


def _nmea_corpus() -> list[bytes]:
    corpus = _framed(DATA / "nmea" / "signalk-plaka.log", 3000) + _framed(
        DATA / "nmea" / "signalk-gps.log", 2000
    )
    for path in sorted((DATA / "nmea").glob("gpsd-*.log")):
        corpus += _framed(path)
    # Mostly sentence types the parser decodes, so the mutations reach pynmeagps and the
    # handlers; a few hundred others (GSV, GSA, ZDA, proprietary...) stay in the mix.
    decodable = [s for s in corpus if sentence_type(s)[1] in NmeaParser.TYPES]
    others = [s for s in corpus if sentence_type(s)[1] not in NmeaParser.TYPES]
    return decodable + others[:300]


def _ais_corpus() -> list[bytes]:
    corpus: list[bytes] = []
    for path in sorted((DATA / "ais").iterdir()):
        if path.suffix != ".md":
            corpus += [s for s in _framed(path) if s[:1] == b"!"]
    return corpus


def _imu_corpus() -> list[bytes]:
    rng = random.Random(99)
    lines = []
    for _ in range(300):
        yaw, pitch, roll = rng.uniform(0, 6.28), rng.uniform(-1, 1), rng.uniform(-1, 1)
        vec = tuple(rng.uniform(-9, 9) for _ in range(3))
        lines.append(encode_vnymr(yaw, pitch, roll, vec, vec, vec).rstrip())
        lines.append(encode_vnqmr(quaternion_from_rpy(roll, pitch, yaw), vec, vec, vec).rstrip())
        lines.append(encode_hdt(yaw).rstrip())
    return lines


def _run(
    corpus: list[bytes],
    framer: LineFramer,
    parse,
    expected: dict[bytes, list],
    seed: int,
    n_mutated: int = N_MUTATED,
) -> tuple[int, int, int, int]:
    """Feed every fuzz input; check each pristine line comes out with its clean decode.

    Returns (pristine inserted, pristine framed back, pristine lines with a reference
    decode in ``expected``, those decoded exactly like the reference).
    """
    inserted = recovered = checkable = decoded_ok = 0
    for data, pristine in fuzz_inputs(corpus, n_mutated, seed):
        sentences = framer.feed(data)
        results = [parse(s) for s in sentences]  # any exception fails the test
        if pristine:
            inserted += 1
            line = data[:-2]
            checkable += line in expected
            if sentences and sentences[-1] == line:
                recovered += 1
                if line in expected and results[-1] == expected[line]:
                    decoded_ok += 1
    return inserted, recovered, checkable, decoded_ok


def test_fuzz_framer_and_nmea_parser() -> None:
    corpus = _nmea_corpus()
    clean = NmeaParser()
    expected = {line: clean.parse(line) for line in set(corpus)}
    counters = Counters()
    framer = LineFramer(counters=counters)
    parser = NmeaParser(counters)
    inserted, recovered, checkable, decoded_ok = _run(corpus, framer, parser.parse, expected, seed=2024)
    assert inserted > N_MUTATED // 10 - 100
    assert recovered == inserted
    assert decoded_ok == checkable == inserted
    # The garbage reached every stage: framer rejections and library decodes of edited fields.
    assert counters.bad_checksum > 10_000 and counters.overlong > 1_000
    assert counters.garbage_bytes > 100_000
    assert counters.parsed + counters.errors > 20_000


def test_fuzz_framer_and_ais_parser() -> None:
    corpus = _ais_corpus()
    # Pristine single-part sentences must decode exactly as on their own (clock never
    # advances, so multipart groups from garbage cannot expire into them).
    expected = {}
    for line in set(corpus):
        if line.split(b",")[1:2] == [b"1"]:
            expected[line] = AisParser().parse(line, 0.0)
    counters = Counters()
    framer = LineFramer(counters=counters)
    parser = AisParser()
    inserted, recovered, checkable, decoded_ok = _run(
        corpus, framer, lambda s: parser.parse(s, 0.0), expected, seed=2025, n_mutated=N_MUTATED_SHORT
    )
    assert recovered == inserted > 3_000
    assert decoded_ok == checkable > 2_500
    assert parser.counters.parsed + parser.counters.errors > 6_000
    assert parser.pending_groups <= parser.max_groups


def test_fuzz_framer_and_imu_parser() -> None:
    corpus = _imu_corpus()
    clean = ImuParser()
    expected = {line: clean.parse(line) for line in corpus if line.startswith(b"$VN")}
    counters = Counters()
    framer = LineFramer(counters=counters, vectornav=True)
    parser = ImuParser(counters)
    inserted, recovered, checkable, decoded_ok = _run(
        corpus, framer, parser.parse, expected, seed=2026, n_mutated=N_MUTATED_SHORT
    )
    assert recovered == inserted > 3_000
    assert decoded_ok == checkable > 2_000
    assert counters.parsed + counters.errors > 6_000


def test_fuzz_random_chunk_boundaries_keep_valid_lines() -> None:
    """The same garbage as one byte stream cut at random places (like a serial port)."""
    corpus = _nmea_corpus()
    rng = random.Random(77)
    inputs = list(fuzz_inputs(corpus, 20_000, seed=31))
    stream = b"".join(data for data, _ in inputs)
    pristine = [data[:-2] for data, p in inputs if p]
    framer = LineFramer()
    parser = NmeaParser(framer.counters)
    out: list[bytes] = []
    pos = 0
    while pos < len(stream):
        step = rng.randint(1, 300)
        for sentence in framer.feed(stream[pos : pos + step]):
            parser.parse(sentence)
            out.append(sentence)
        pos += step
    # Every pristine line appears, in order, as a subsequence of the framed output.
    it = iter(out)
    assert all(any(s == line for s in it) for line in pristine)
    assert len(pristine) > 2_000


def test_mutations_are_reproducible_and_never_pristine() -> None:
    corpus = [b"$GPHDT,12.5,T*3D", b"!AIVDM,1,1,,B,13aGra0P00PHid>NK9<2FOw`R61p,0*50"]
    a = list(fuzz_inputs(corpus, 2_000, seed=5))
    b = list(fuzz_inputs(corpus, 2_000, seed=5))
    assert a == b
    assert all(data.rstrip(b"\r\n") not in corpus for data, pristine in a if not pristine)
    rng = random.Random(1)
    kinds = {len(mutate(corpus[0], rng, corpus)) for _ in range(500)}
    assert len(kinds) > 20 and not math.isnan(sum(kinds))
