"""AIS decoding (!AIVDM contacts, !AIVDO own ship) on top of pyais.

`AisParser.parse(sentence, t_s)` takes one framed, checksum-checked sentence and the
receive time ``t_s`` (seconds, any monotonic clock supplied by the caller: the node's
clock, simulated time in tests; never the wall clock). Multipart messages are reassembled
per (talker, VDM/VDO, sequence id, channel, fragment count); fragment 1 (re)starts a group,
later fragments must arrive in order, and a group not completed within ``timeout_s`` of
its first fragment is discarded (``fragments_expired``).

Message types 1/2/3 (class A position), 5 (class A static), 18 (class B position),
19 (class B extended) and 24 (class B static, parts A and B) become `AisReport`; any other
type is counted per type in ``AisCounters.other_types`` and otherwise ignored.

"Not available" codes become NaN: latitude 91, longitude 181, speed 102.3 kn, course 360,
heading 511, rate of turn -128 (and +-127, "turning, no rate indicator": magnitude
unknown); dimensions bow+stern = 0 or port+starboard = 0. Fields a message type does not
carry are NaN / ``""`` / ITU "not available" integers (nav_status 15, ship_type 0).

Sentences from VDO (own ship) carry ``own_ship=True``; `split_own_ship` separates them so
the node never publishes the own ship as a contact.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from pyais.constants import TurnRate
from pyais.messages import ANY_MESSAGE, AISSentence, NMEASentenceFactory

from avalon_common.core.ais import NAV_STATUS_UNDEFINED, AisReport, ais_class_of
from avalon_common.core.angles import wrap_2pi

from .framing import Counters, LineFramer

KNOT_MPS = 1852.0 / 3600.0
_NAN = math.nan
_DEG = math.pi / 180.0
#: Message types decoded into reports; their AIS class.
REPORT_TYPES: dict[int, str] = {t: ais_class_of(t) for t in (1, 2, 3, 5, 18, 19, 24)}
_CLASS_TYPE = re.compile(r"MessageType(\d+)")


#: An incomplete multipart message is dropped after this long, s (the driver's default).
DEFAULT_MULTIPART_TIMEOUT_S = 2.0


@dataclass
class AisCounters(Counters):
    """`Counters` plus AIS specifics.

    ``fragments_expired``: incomplete multipart groups dropped on timeout;
    ``fragments_dropped``: out-of-order or orphan fragments; ``fragments``: fragments
    buffered into a multipart group; ``own_ship``: reports from VDO; ``other_types``:
    message type -> count for types not turned into reports. ``parsed`` counts complete
    (reassembled) messages decoded by pyais.
    """

    fragments: int = 0
    fragments_expired: int = 0
    fragments_dropped: int = 0
    own_ship: int = 0
    other_types: dict[int, int] = field(default_factory=dict)


def split_own_ship(reports: list[AisReport]) -> tuple[list[AisReport], list[AisReport]]:
    """(contacts, own_ship) from a list of reports."""
    contacts = [r for r in reports if not r.own_ship]
    own = [r for r in reports if r.own_ship]
    return contacts, own


# --- field conversions (pyais values -> SI / NaN) -------------------------------------


def ais_lat(value: object) -> float:
    """Latitude deg; NaN for 91 (not available), out of range or missing."""
    if not isinstance(value, (int, float)) or not -90.0 <= value <= 90.0:
        return _NAN
    return float(value)


def ais_lon(value: object) -> float:
    """Longitude deg; NaN for 181 (not available), out of range or missing."""
    if not isinstance(value, (int, float)) or not -180.0 <= value <= 180.0:
        return _NAN
    return float(value)


def ais_sog(value: object) -> float:
    """Speed over ground m/s from knots; NaN for 102.3 (not available) or missing."""
    if not isinstance(value, (int, float)) or not 0.0 <= value < 102.25:
        return _NAN
    return float(value) * KNOT_MPS


def ais_cog(value: object) -> float:
    """Course over ground, compass rad, from degrees; NaN for 360 (not available)."""
    if not isinstance(value, (int, float)) or not 0.0 <= value < 360.0:
        return _NAN
    return wrap_2pi(float(value) * _DEG)


def ais_heading(value: object) -> float:
    """True heading, compass rad, from integer degrees; NaN for 511 (not available)."""
    if not isinstance(value, (int, float)) or not 0 <= value <= 359:
        return _NAN
    return wrap_2pi(float(value) * _DEG)


def ais_rot(value: object) -> float:
    """Rate of turn rad/s (+ starboard) from pyais deg/min; NaN if not available or no TI."""
    if isinstance(value, TurnRate) or not isinstance(value, (int, float)):
        return _NAN
    if not math.isfinite(value) or abs(value) > 720.0:
        return _NAN
    return float(value) * _DEG / 60.0


def ais_text(value: object) -> str:
    """AIS 6-bit text without the '@' padding and blanks."""
    if not isinstance(value, str):
        return ""
    return value.replace("@", " ").strip()


def _f(msg: ANY_MESSAGE, name: str) -> Any:
    """Field of a pyais message, None when absent (truncated or unexpected class)."""
    return getattr(msg, name, None)


def _int(value: Any, default: int) -> int:
    try:
        return int(value) if value is not None else default
    except (TypeError, ValueError):
        return default


def _dims(msg: ANY_MESSAGE) -> dict[str, float]:
    """Dimension fields of types 5/19/24B; a zero pair means not available."""
    bow, stern = getattr(msg, "to_bow", None), getattr(msg, "to_stern", None)
    port, stbd = getattr(msg, "to_port", None), getattr(msg, "to_starboard", None)
    out: dict[str, float] = {}
    if isinstance(bow, int) and isinstance(stern, int) and bow + stern > 0:
        out.update(dim_to_bow_m=float(bow), dim_to_stern_m=float(stern), length_m=float(bow + stern))
    if isinstance(port, int) and isinstance(stbd, int) and port + stbd > 0:
        out.update(dim_to_port_m=float(port), dim_to_starboard_m=float(stbd), beam_m=float(port + stbd))
    return out


_CLASS_TYPES: dict[type, int] = {}
#: Types whose report carries only position fields (the fast path of `report_from_message`).
_POSITION_ONLY = frozenset((1, 2, 3, 18))


def _class_type(cls: type) -> int:
    """Message type number in a pyais class name (MessageType18 -> 18), -1 if none; cached."""
    number = _CLASS_TYPES.get(cls)
    if number is None:
        match = _CLASS_TYPE.match(cls.__name__)
        number = _CLASS_TYPES[cls] = int(match.group(1)) if match else -1
    return number


def report_from_message(
    msg: ANY_MESSAGE, own_ship: bool, channel: str, t_s: float = _NAN
) -> AisReport | None:
    """Build an `AisReport` from a decoded pyais message; None for unsupported types.

    Raises ValueError for a message truncated before its MMSI. Fields a truncated payload
    lacks (pyais gives None) become NaN / defaults.
    """
    msg_type = _int(getattr(msg, "msg_type", None), -1)
    if msg_type not in REPORT_TYPES:
        return None
    if _class_type(type(msg)) != msg_type:
        # pyais picks the class from the first fragment: a corrupt group can disagree.
        raise ValueError(f"AIS type field {msg_type} disagrees with {type(msg).__name__}")
    mmsi = getattr(msg, "mmsi", None)
    if not isinstance(mmsi, int):
        raise ValueError(f"AIS type {msg_type} message too short to carry an MMSI")
    if msg_type in _POSITION_ONLY:
        # The bulk of the traffic: one call, no intermediate dict (same fields as below).
        g = getattr
        class_a = msg_type != 18
        return AisReport(
            mmsi=mmsi,
            msg_type=msg_type,
            own_ship=own_ship,
            channel=channel,
            lat_deg=ais_lat(g(msg, "lat", None)),
            lon_deg=ais_lon(g(msg, "lon", None)),
            sog_mps=ais_sog(g(msg, "speed", None)),
            cog_rad=ais_cog(g(msg, "course", None)),
            heading_rad=ais_heading(g(msg, "heading", None)),
            rot_rad_s=ais_rot(g(msg, "turn", None)) if class_a else _NAN,
            nav_status=(
                _int(g(msg, "status", None), NAV_STATUS_UNDEFINED) if class_a else NAV_STATUS_UNDEFINED
            ),
            position_accuracy=bool(g(msg, "accuracy", None)),
            stamp=t_s,
        )
    common: dict[str, Any] = dict(
        mmsi=_f(msg, "mmsi"),
        msg_type=msg_type,
        own_ship=own_ship,
        channel=channel,
        stamp=t_s,
    )
    if msg_type in (1, 2, 3, 18, 19):
        common.update(
            lat_deg=ais_lat(_f(msg, "lat")),
            lon_deg=ais_lon(_f(msg, "lon")),
            sog_mps=ais_sog(_f(msg, "speed")),
            cog_rad=ais_cog(_f(msg, "course")),
            heading_rad=ais_heading(_f(msg, "heading")),
            position_accuracy=bool(_f(msg, "accuracy")),
        )
    if msg_type in (1, 2, 3):
        common.update(
            rot_rad_s=ais_rot(_f(msg, "turn")), nav_status=_int(_f(msg, "status"), NAV_STATUS_UNDEFINED)
        )
    if msg_type in (5, 19):
        common.update(
            name=ais_text(_f(msg, "shipname")), ship_type=_int(_f(msg, "ship_type"), 0), **_dims(msg)
        )
    if msg_type == 5:
        common.update(callsign=ais_text(_f(msg, "callsign")))
    if msg_type == 24:
        part = _int(_f(msg, "partno"), -1)
        common.update(part=part)
        if part == 0:
            common.update(name=ais_text(_f(msg, "shipname")))
        elif part == 1:
            common.update(
                callsign=ais_text(_f(msg, "callsign")), ship_type=_int(_f(msg, "ship_type"), 0), **_dims(msg)
            )
    return AisReport(**common)


@dataclass
class _Group:
    t_first: float
    parts: list[AISSentence]


class AisParser:
    """Framed !AIVDM/!AIVDO sentences -> `AisReport` s, with multipart reassembly.

    Args:
        timeout_s: an incomplete multipart group older than this is dropped.
        max_groups: cap on simultaneously pending groups (oldest dropped first).
    """

    def __init__(
        self,
        counters: AisCounters | None = None,
        timeout_s: float = DEFAULT_MULTIPART_TIMEOUT_S,
        max_groups: int = 64,
    ) -> None:
        if not timeout_s > 0.0:
            raise ValueError(f"AIS multipart timeout_s must be > 0, got {timeout_s}")
        self.counters = counters if counters is not None else AisCounters()
        self.timeout_s = float(timeout_s)
        self.max_groups = int(max_groups)
        self._groups: dict[tuple[str, str, int, str, int], _Group] = {}

    @property
    def pending_groups(self) -> int:
        """Number of incomplete multipart messages waiting for fragments."""
        return len(self._groups)

    def expire(self, t_s: float) -> None:
        """Drop multipart groups whose first fragment is older than ``timeout_s``."""
        if not self._groups:
            return
        stale = [k for k, g in self._groups.items() if t_s - g.t_first > self.timeout_s]
        for key in stale:
            del self._groups[key]
            self.counters.fragments_expired += 1

    def parse(self, sentence: bytes, t_s: float) -> list[AisReport]:
        """Decode one framed sentence received at ``t_s`` s; never raises on bad content."""
        counters = self.counters
        self.expire(t_s)
        kind = sentence[3:6]
        if sentence[:1] != b"!" or kind not in (b"VDM", b"VDO"):
            counters.unknown += 1
            return []
        try:
            part = NMEASentenceFactory.produce(sentence)
            if not isinstance(part, AISSentence):
                counters.unknown += 1
                return []
            whole = self._assemble(part, t_s)
            if whole is None:
                return []
            msg = whole.decode()
            own = whole.type == "VDO"
            report = report_from_message(msg, own, whole.channel, t_s)
        except Exception:  # noqa: BLE001 - a driver must survive any input
            counters.errors += 1
            return []
        counters.parsed += 1
        if report is None:
            msg_type = _int(getattr(msg, "msg_type", None), -1)
            counters.other_types[msg_type] = counters.other_types.get(msg_type, 0) + 1
            return []
        counters.outputs += 1
        if own:
            counters.own_ship += 1
        return [report]

    def _assemble(self, part: AISSentence, t_s: float) -> AISSentence | None:
        if part.frag_cnt == 1:
            return part
        seq = part.seq_id if part.seq_id is not None else -1
        key = (part.talker_id, part.type, seq, part.channel, part.frag_cnt)
        groups = self._groups
        if part.frag_num == 1:
            if key not in groups and len(groups) >= self.max_groups:
                oldest = min(groups, key=lambda k: groups[k].t_first)
                del groups[oldest]
                self.counters.fragments_expired += 1
            groups[key] = _Group(t_s, [part])
            self.counters.fragments += 1
            return None
        group = groups.get(key)
        if group is None or part.frag_num != len(group.parts) + 1:
            self.counters.fragments_dropped += 1
            return None
        group.parts.append(part)
        self.counters.fragments += 1
        if len(group.parts) < part.frag_cnt:
            return None
        del groups[key]
        return AISSentence.assemble_from_iterable(group.parts)


class AisDecoder:
    """Framer + `AisParser` for raw bytes, sharing one `AisCounters`."""

    def __init__(
        self,
        counters: AisCounters | None = None,
        timeout_s: float = DEFAULT_MULTIPART_TIMEOUT_S,
        **framer_kwargs: Any,
    ) -> None:
        self.counters = counters if counters is not None else AisCounters()
        self.framer = LineFramer(counters=self.counters, **framer_kwargs)
        self.parser = AisParser(self.counters, timeout_s)

    def feed(self, chunk: bytes, t_s: float) -> list[AisReport]:
        """Frame ``chunk`` received at ``t_s`` and decode every completed sentence."""
        out: list[AisReport] = []
        for sentence in self.framer.feed(chunk):
            out.extend(self.parser.parse(sentence, t_s))
        return out
