"""Driver core benchmarks (framing + parsing, no ROS, no serial port).

Run: `scripts/avalon bench` or `.venv/bin/python -m bench.drivers_bench` from the repo root.

`drivers.nmea_sentences_per_s` and `drivers.ais_sentences_per_s` measure the pure core
(bytes -> framer -> parser -> dataclasses) on the real captures in ../shared/data. The
issue's definition is end to end (pty -> topic, sustained without loss); the lead may
replace these with that measurement once the nodes exist, keeping the names. The core rate
is an upper bound on the node's rate.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from bench.registry import benchmark

_ROOT = Path(__file__).resolve().parents[1]
_DATA = _ROOT.parent / "shared" / "data"
for _pkg in ("avalon_common", "avalon_drivers"):
    if str(_ROOT / "src" / _pkg) not in sys.path:
        sys.path.insert(0, str(_ROOT / "src" / _pkg))

_CHUNK = 1024  # bytes per feed, like a serial read of a busy port


def _rate(stream: bytes, make_decoder, feed, repeats: int) -> float:
    """Median framed sentences per second over ``repeats`` passes of ``stream``."""
    rates = []
    for _ in range(repeats):
        decoder = make_decoder()
        t0 = time.perf_counter()
        for i in range(0, len(stream), _CHUNK):
            feed(decoder, stream[i:i + _CHUNK], i)
        elapsed = time.perf_counter() - t0
        rates.append(decoder.counters.lines / elapsed)
    return statistics.median(rates)


def nmea_rate(repeats: int = 5) -> float:
    """Sentences/s through `NmeaDecoder` on signalk-gps.log (GGA/GSA/RMC/VTG) + 20k plaka lines.

    About half of these sentences are types the parser only counts (GSA, GSV, ZDA, DBT...),
    as on a real multiplexed bus; decoded ones cost a pynmeagps parse (~50 us) each.
    """
    from avalon_drivers.core.nmea import NmeaDecoder

    plaka = (_DATA / "nmea" / "signalk-plaka.log").read_bytes().split(b"\n")[:20_000]
    stream = (_DATA / "nmea" / "signalk-gps.log").read_bytes() + b"\n".join(plaka) + b"\n"
    return _rate(stream, NmeaDecoder, lambda d, chunk, i: d.feed(chunk), repeats)


def ais_rate(repeats: int = 5, copies: int = 8) -> float:
    """Sentences/s through `AisDecoder` on both SignalK AIS captures (types 1/3/5/8/18/24,
    multipart, own ship, proprietary lines), repeated ``copies`` times (~10k sentences)."""
    from avalon_drivers.core.ais import AisDecoder

    one = b"".join((_DATA / "ais" / name).read_bytes()
                   for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log"))
    stream = one * copies
    return _rate(stream, AisDecoder, lambda d, chunk, i: d.feed(chunk, i * 1e-4), repeats)


def fuzz_count(n_per_parser: int = 100_000) -> int:
    """Run the seeded fuzz inputs through framer+NMEA, framer+AIS and framer+IMU; return how
    many inputs ran (an exception escaping a core would abort the benchmark)."""
    import random

    from avalon_drivers.core.ais import AisParser
    from avalon_drivers.core.encode import encode_hdt, encode_vnymr
    from avalon_drivers.core.framing import LineFramer, read_chunks
    from avalon_drivers.core.fuzz import fuzz_inputs
    from avalon_drivers.core.imu import ImuParser
    from avalon_drivers.core.nmea import NmeaParser

    def framed(path: Path, limit: int) -> list[bytes]:
        framer = LineFramer(comment_prefix=b"#")
        return list(framer.feed_iter(read_chunks(str(path))))[:limit]

    nmea = (framed(_DATA / "nmea" / "signalk-plaka.log", 3000)
            + framed(_DATA / "nmea" / "signalk-gps.log", 2000))
    ais = [s for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log",
                          "gpsd-sample.aivdm") for s in framed(_DATA / "ais" / name, 10_000)]
    rng = random.Random(3)
    imu = []
    for _ in range(200):
        yaw = rng.uniform(0, 6.28)
        imu += [encode_vnymr(yaw, 0.1, -0.1).rstrip(), encode_hdt(yaw).rstrip()]
    ais_parser = AisParser()
    runs = [
        (nmea, LineFramer(), NmeaParser().parse),
        (ais, LineFramer(), lambda s: ais_parser.parse(s, 0.0)),
        (imu, LineFramer(vectornav=True), ImuParser().parse),
    ]
    count = 0
    for seed, (corpus, framer, parse) in enumerate(runs):
        for data, _ in fuzz_inputs(corpus, n_per_parser, seed=1000 + seed):
            for sentence in framer.feed(data):
                parse(sentence)
            count += 1
    return count


@benchmark("drivers.nmea_sentences_per_s", unit="sentences/s")
def nmea_sentences_per_s() -> float:
    """Core NMEA rate (framer + pynmeagps parser), median of 5 passes; see module docstring."""
    return nmea_rate()


@benchmark("drivers.ais_sentences_per_s", unit="sentences/s", goal=">= 7500")
def ais_sentences_per_s() -> float:
    """Core AIS rate (framer + pyais + reassembly), median of 5 passes; see module docstring."""
    return ais_rate()


@benchmark("drivers.fuzz_inputs", unit="inputs", goal=">= 300000")
def fuzz_inputs_run() -> float:
    """Fuzzed inputs run with no exception escaping (100k + pristine per parser, 3 parsers)."""
    return float(fuzz_count())


if __name__ == "__main__":
    print(f"drivers.nmea_sentences_per_s {nmea_rate():.0f}")
    print(f"drivers.ais_sentences_per_s  {ais_rate():.0f}")
    t0 = time.perf_counter()
    n = fuzz_count()
    print(f"drivers.fuzz_inputs          {n} ({time.perf_counter() - t0:.1f} s)")
