"""NMEA 0183 decoding for the GPS / wind / heading driver, on top of pynmeagps.

`NmeaParser.parse` takes one framed, checksum-checked sentence (see `framing.LineFramer`)
and returns zero or more samples; `NmeaDecoder` chains framer and parser for raw bytes.
Any talker is accepted (GP, GN, GL, GA, BD, II, HC, ...): only the three-letter sentence
type selects the decoder.

| sentence | output |
|---|---|
| GGA, GLL, GNS, RMC | `Fix` |
| VTG, RMC | `Velocity` |
| MWV | `Wind` (reference R = relative/apparent, T = true, kept as a field) |
| HDT, HDM, HDG, THS | `Heading` |
| VHW | `WaterSpeed` |
| ROT | `RateOfTurn` |
| XDR (angular, degrees, PTCH/PITCH/ROLL) | `PitchRoll` |

Validity (a sentence that fails it yields nothing and counts as ``invalid``):

- GGA: fix quality > 0; GLL and RMC: status ``A`` and mode indicator not ``N``;
  GNS: at least one constellation mode character other than ``N``/``V``;
  every fix also needs numeric latitude and longitude.
- VTG / RMC velocity: a numeric speed (course may be NaN, e.g. when stationary);
  VTG mode ``N`` is invalid; RMC velocity requires status ``A``.
- MWV: status ``A``, numeric angle and speed, a known speed unit (N, K, M, S).
- HDT/HDM/HDG: numeric heading; THS: numeric heading and mode not ``V``.
- ROT: status ``A``; VHW: numeric speed; XDR: at least one of pitch or roll.

Empty fields (``$IIHDT,,T``) therefore give no output and never raise. Any exception a
malformed sentence provokes inside the library is caught and counted in ``errors``.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Union

from pynmeagps import NMEAMessage, NMEAReader
from pynmeagps.nmeatypes_core import VALNONE

from avalon_common.core.angles import wrap_2pi, wrap_pi

from .framing import Counters, LineFramer

#: Metres per second in one knot.
KNOT_MPS = 1852.0 / 3600.0
#: Metres per second in one km/h.
KMH_MPS = 1000.0 / 3600.0
#: Metres per second in one statute mile per hour.
MPH_MPS = 1609.344 / 3600.0
_NAN = math.nan
_DEG = math.pi / 180.0

#: Speed units of MWV and similar fields -> factor to m/s.
SPEED_UNITS_MPS: dict[str, float] = {"N": KNOT_MPS, "K": KMH_MPS, "M": 1.0, "S": MPH_MPS}

#: NMEA position mode indicator -> GGA-style fix quality.
MODE_TO_QUALITY: dict[str, int] = {
    "A": 1,
    "D": 2,
    "P": 3,
    "R": 4,
    "F": 5,
    "E": 6,
    "M": 7,
    "S": 8,
    "N": 0,
    "V": 0,
}


@dataclass(frozen=True, slots=True)
class Fix:
    """A valid position fix (WGS84).

    ``alt_m`` is altitude above mean sea level (GGA/GNS, else NaN); ``geoid_sep_m`` the
    geoid separation (ellipsoid height = alt_m + geoid_sep_m). ``fix_quality`` follows
    GGA (1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float, 6 estimated...); for GLL/RMC/GNS it is
    derived from the mode indicator. ``num_sats`` is -1 when unknown. ``time_utc_s`` is
    seconds since UTC midnight (NaN if absent); ``date_utc`` only from RMC.
    """

    talker: str
    sentence: str
    lat_deg: float
    lon_deg: float
    alt_m: float
    geoid_sep_m: float
    fix_quality: int
    hdop: float
    num_sats: int
    time_utc_s: float
    date_utc: datetime.date | None = None


@dataclass(frozen=True, slots=True)
class Velocity:
    """Velocity over ground: course (compass rad, true, [0, 2pi), NaN if unknown), speed m/s."""

    talker: str
    sentence: str
    cog_rad: float
    sog_mps: float
    time_utc_s: float = _NAN


@dataclass(frozen=True, slots=True)
class Wind:
    """Wind from MWV.

    ``angle_rad``: direction the wind comes from relative to the bow, (-pi, pi], positive
    from starboard. ``speed_mps`` in m/s whatever the sentence unit. ``reference`` is
    ``"R"`` (relative = apparent) or ``"T"`` (true/theoretical, still bow-relative).
    """

    talker: str
    sentence: str
    angle_rad: float
    speed_mps: float
    reference: str

    @property
    def is_apparent(self) -> bool:
        """True for relative (apparent) wind, MWV reference R."""
        return self.reference == "R"


@dataclass(frozen=True, slots=True)
class Heading:
    """Heading, compass rad [0, 2pi). ``reference`` ``"T"`` true or ``"M"`` magnetic.

    HDG: magnetic = sensor + deviation, true = magnetic + variation (east positive); the
    result is true only when the variation was present.
    """

    talker: str
    sentence: str
    heading_rad: float
    reference: str


@dataclass(frozen=True, slots=True)
class WaterSpeed:
    """Speed through water (VHW) in m/s, with the headings it carries (NaN if empty)."""

    talker: str
    sentence: str
    speed_mps: float
    heading_true_rad: float
    heading_mag_rad: float


@dataclass(frozen=True, slots=True)
class RateOfTurn:
    """Rate of turn in rad/s, positive = bow turning to starboard (ROT)."""

    talker: str
    sentence: str
    rate_rad_s: float


@dataclass(frozen=True, slots=True)
class PitchRoll:
    """Attitude from XDR: pitch rad, + bow up; roll rad, + starboard side down (NaN if absent).

    The sign convention is the usual one of NMEA attitude sensors (Airmar and similar);
    a sensor mounted otherwise needs the node's sign parameters.
    """

    talker: str
    sentence: str
    pitch_rad: float
    roll_rad: float


NmeaSample = Union[Fix, Velocity, Wind, Heading, WaterSpeed, RateOfTurn, PitchRoll]  # noqa: UP007 (a runtime alias)


def num(value: object) -> float:
    """A pynmeagps field as float; NaN for empty strings, non-numbers and non-finite values."""
    if isinstance(value, bool):
        return _NAN
    if isinstance(value, (int, float)):
        v = float(value)
        return v if math.isfinite(v) else _NAN
    return _NAN


def seconds_of_day(value: object) -> float:
    """A pynmeagps time field (datetime.time) as seconds since midnight; NaN otherwise."""
    if isinstance(value, datetime.time):
        return value.hour * 3600.0 + value.minute * 60.0 + value.second + value.microsecond * 1e-6
    return _NAN


def _get(msg: NMEAMessage, name: str) -> Any:
    """Field ``name`` of a pynmeagps message; "" (empty) when a short sentence lacks it."""
    return getattr(msg, name, "")


def _int_or(value: object, default: int) -> int:
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    return default


def _lat_lon(msg: NMEAMessage) -> tuple[float, float] | None:
    lat = num(_get(msg, "lat"))
    lon = num(_get(msg, "lon"))
    if math.isnan(lat) or math.isnan(lon) or abs(lat) > 90.0 or abs(lon) > 180.0:
        return None
    return lat, lon


def _mode_ok(mode: object) -> bool:
    """A GLL/RMC/VTG mode indicator is fine when absent or anything but N (not valid)."""
    return not (isinstance(mode, str) and mode[:1] == "N")


def sentence_type(sentence: bytes) -> tuple[str, str]:
    """(talker, type) of a framed sentence, e.g. (``"GP"``, ``"GGA"``); proprietary -> ("P", ...)."""
    comma = sentence.find(b",")
    header = sentence[1 : comma if comma > 0 else sentence.find(b"*")]
    text = header.decode("ascii", "replace")
    if text[:1] == "P":
        return "P", text[1:]
    return text[:2], text[2:]


class NmeaParser:
    """Decode framed NMEA sentences into `NmeaSample` dataclasses with pynmeagps.

    Checksums are the framer's job, so pynmeagps is called with ``validate=VALNONE``.
    """

    #: Sentence types this parser decodes; every other type counts as ``unknown``.
    TYPES: frozenset[str] = frozenset(
        {"GGA", "GLL", "GNS", "RMC", "VTG", "MWV", "HDT", "HDM", "HDG", "THS", "VHW", "ROT", "XDR"}
    )

    def __init__(self, counters: Counters | None = None, types: Iterable[str] | None = None) -> None:
        self.counters = counters if counters is not None else Counters()
        self.types = frozenset(types) if types is not None else self.TYPES
        unknown = self.types - self.TYPES
        if unknown:
            raise ValueError(f"NmeaParser cannot decode sentence types {sorted(unknown)}")
        self._handlers: dict[str, Callable[[NMEAMessage, str, str], list[NmeaSample]]] = {
            "GGA": self._gga,
            "GLL": self._gll,
            "GNS": self._gns,
            "RMC": self._rmc,
            "VTG": self._vtg,
            "MWV": self._mwv,
            "HDT": self._hdt,
            "HDM": self._hdm,
            "HDG": self._hdg,
            "THS": self._ths,
            "VHW": self._vhw,
            "ROT": self._rot,
            "XDR": self._xdr,
        }

    def parse(self, sentence: bytes) -> list[NmeaSample]:
        """Decode one framed sentence (``$...*HH``); never raises on bad content."""
        counters = self.counters
        try:
            talker, kind = sentence_type(sentence)
            if talker == "P" or kind not in self.types:
                counters.unknown += 1
                return []
            msg = NMEAReader.parse(sentence, validate=VALNONE)
            if msg is None:
                counters.unknown += 1
                return []
            samples = self._handlers[kind](msg, talker, kind)
        except Exception:  # noqa: BLE001 - a driver must survive any input
            counters.errors += 1
            return []
        counters.parsed += 1
        if samples:
            counters.outputs += len(samples)
        else:
            counters.invalid += 1
        return samples

    # --- positions -------------------------------------------------------------------
    def _gga(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        quality = _int_or(_get(msg, "quality"), 0)
        pos = _lat_lon(msg)
        if quality <= 0 or pos is None:
            return []
        return [_full_fix(msg, talker, kind, pos, quality)]

    def _gll(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        pos = _lat_lon(msg)
        mode = _get(msg, "posMode")
        if _get(msg, "status") != "A" or not _mode_ok(mode) or pos is None:
            return []
        quality = MODE_TO_QUALITY.get(mode[:1] if isinstance(mode, str) else "", 1) or 1
        return [
            Fix(
                talker, kind, pos[0], pos[1], _NAN, _NAN, quality, _NAN, -1, seconds_of_day(_get(msg, "time"))
            )
        ]

    def _gns(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        pos = _lat_lon(msg)
        modes = _get(msg, "posMode")
        good = [c for c in modes if c not in "NV"] if isinstance(modes, str) else []
        if not good or pos is None:
            return []
        quality = max(MODE_TO_QUALITY.get(c, 1) for c in good)
        return [_full_fix(msg, talker, kind, pos, quality)]

    def _rmc(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        mode = _get(msg, "posMode")
        if _get(msg, "status") != "A" or not _mode_ok(mode):
            return []
        out: list[NmeaSample] = []
        t = seconds_of_day(_get(msg, "time"))
        pos = _lat_lon(msg)
        if pos is not None:
            quality = MODE_TO_QUALITY.get(mode[:1] if isinstance(mode, str) else "", 1) or 1
            date = _get(msg, "date")
            date = date if isinstance(date, datetime.date) else None
            out.append(Fix(talker, kind, pos[0], pos[1], _NAN, _NAN, quality, _NAN, -1, t, date))
        sog = num(_get(msg, "spd"))
        if not math.isnan(sog):
            out.append(Velocity(talker, kind, _compass(_get(msg, "cog")), sog * KNOT_MPS, t))
        return out

    # --- motion ----------------------------------------------------------------------
    def _vtg(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        if not _mode_ok(_get(msg, "posMode")):
            return []
        sog = num(_get(msg, "sogn")) * KNOT_MPS
        if math.isnan(sog):
            sog = num(_get(msg, "sogk")) * KMH_MPS
        if math.isnan(sog):
            return []
        return [Velocity(talker, kind, _compass(_get(msg, "cogt")), sog)]

    def _vhw(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        speed = num(_get(msg, "spdN")) * KNOT_MPS
        if math.isnan(speed):
            speed = num(_get(msg, "spdK")) * KMH_MPS
        if math.isnan(speed):
            return []
        return [WaterSpeed(talker, kind, speed, _compass(_get(msg, "hdgT")), _compass(_get(msg, "hdgM")))]

    def _rot(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        rate = num(_get(msg, "rot"))
        if _get(msg, "valid") != "A" or math.isnan(rate):
            return []
        return [RateOfTurn(talker, kind, rate * _DEG / 60.0)]

    # --- wind ------------------------------------------------------------------------
    def _mwv(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        angle = num(_get(msg, "angle"))
        speed = num(_get(msg, "speed"))
        unit = _get(msg, "speedu")
        factor = SPEED_UNITS_MPS.get(unit) if isinstance(unit, str) else None
        reference = _get(msg, "reference")
        if (
            _get(msg, "status") != "A"
            or math.isnan(angle)
            or math.isnan(speed)
            or factor is None
            or reference not in ("R", "T")
            or speed < 0.0
        ):
            return []
        return [Wind(talker, kind, wrap_pi(angle * _DEG), speed * factor, reference)]

    # --- heading and attitude ----------------------------------------------------------
    def _hdt(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        heading = num(_get(msg, "headingT"))
        if math.isnan(heading):
            return []
        return [Heading(talker, kind, wrap_2pi(heading * _DEG), "T")]

    def _hdm(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        heading = num(_get(msg, "headingM"))
        if math.isnan(heading):
            return []
        return [Heading(talker, kind, wrap_2pi(heading * _DEG), "M")]

    def _hdg(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        heading = num(_get(msg, "headingM"))
        if math.isnan(heading):
            return []
        deviation = _signed_ew(_get(msg, "deviation"), _get(msg, "deviationEW"))
        if not math.isnan(deviation):
            heading += deviation
        variation = _signed_ew(_get(msg, "variation"), _get(msg, "variationEW"))
        reference = "M"
        if not math.isnan(variation):
            heading += variation
            reference = "T"
        return [Heading(talker, kind, wrap_2pi(heading * _DEG), reference)]

    def _ths(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        heading = num(_get(msg, "headt"))
        if math.isnan(heading) or _get(msg, "mi") == "V":
            return []
        return [Heading(talker, kind, wrap_2pi(heading * _DEG), "T")]

    def _xdr(self, msg: NMEAMessage, talker: str, kind: str) -> list[NmeaSample]:
        pitch = roll = _NAN
        index = 1
        while hasattr(msg, f"tdrtype_{index:02d}"):
            suffix = f"_{index:02d}"
            index += 1
            if getattr(msg, "tdrtype" + suffix) != "A":
                continue
            unit = getattr(msg, "dataunit" + suffix, "")
            value = num(getattr(msg, "data" + suffix, ""))
            name = getattr(msg, "tdrid" + suffix, "")
            if unit != "D" or math.isnan(value) or not isinstance(name, str):
                continue
            name = name.upper()
            if name in ("PTCH", "PITCH"):
                pitch = wrap_pi(value * _DEG)
            elif name == "ROLL":
                roll = wrap_pi(value * _DEG)
        if math.isnan(pitch) and math.isnan(roll):
            return []
        return [PitchRoll(talker, kind, pitch, roll)]


def _full_fix(msg: NMEAMessage, talker: str, kind: str, pos: tuple[float, float], quality: int) -> Fix:
    """Fix with the GGA/GNS extras: altitude, geoid separation, HDOP, satellites."""
    return Fix(
        talker,
        kind,
        pos[0],
        pos[1],
        num(_get(msg, "alt")),
        num(_get(msg, "sep")),
        quality,
        num(_get(msg, "HDOP")),
        _int_or(_get(msg, "numSV"), -1),
        seconds_of_day(_get(msg, "time")),
    )


def _compass(value_deg: Any) -> float:
    v = num(value_deg)
    return _NAN if math.isnan(v) else wrap_2pi(v * _DEG)


def _signed_ew(value: Any, hemisphere: Any) -> float:
    v = num(value)
    if math.isnan(v) or hemisphere not in ("E", "W"):
        return _NAN
    return -v if hemisphere == "W" else v


class NmeaDecoder:
    """Framer + `NmeaParser` for raw bytes, sharing one `Counters`.

    ``framer_kwargs`` go to `LineFramer` (``max_line_len``, ``accept_missing_checksum``,
    ``comment_prefix``...).
    """

    def __init__(self, counters: Counters | None = None, **framer_kwargs: Any) -> None:
        self.counters = counters if counters is not None else Counters()
        self.framer = LineFramer(counters=self.counters, **framer_kwargs)
        self.parser = NmeaParser(self.counters)

    def feed(self, chunk: bytes) -> list[NmeaSample]:
        """Frame ``chunk`` and decode every completed sentence."""
        out: list[NmeaSample] = []
        for sentence in self.framer.feed(chunk):
            out.extend(self.parser.parse(sentence))
        return out

    def flush(self) -> list[NmeaSample]:
        """Decode a final unterminated sentence, if any (end of a replay file)."""
        out: list[NmeaSample] = []
        for sentence in self.framer.flush():
            out.extend(self.parser.parse(sentence))
        return out
