"""Byte-stream line framing and checksum validation for NMEA 0183-style sentences.

A `LineFramer` is fed arbitrary chunks of bytes (as they come off a serial port, a socket
or a replay file) and returns complete, checksum-validated sentences such as
``b"$GPGGA,...*61"`` (start character through the two checksum digits, no terminator).

Robustness rules (NMEA 0183 reserves ``$``, ``!``, CR and LF as delimiters):

- A sentence starts at ``$`` or ``!`` and runs over printable ASCII (0x20-0x7E) up to CR or
  LF; ``\\r\\n``, ``\\n`` and ``\\r`` all terminate a line.
- A new start character, or any non-printable byte (binary noise, a u-blox UBX frame)
  before the terminator aborts the sentence, unless what came so far already ends in a
  valid ``*HH`` (some devices glue sentences together without CR/LF).
- Bytes outside sentences (other than CR/LF) are counted as ``garbage_bytes``.
- A sentence longer than ``max_line_len`` bytes is dropped and counted as ``overlong``;
  memory stays bounded whatever the input.
- ``*HH`` is the XOR of the bytes between the start character and ``*``. A wrong one is
  counted in ``bad_checksum`` and dropped; a missing one in ``missing_checksum``, dropped
  unless ``accept_missing_checksum`` (then the framer appends the computed checksum so
  downstream parsers always see ``*HH``).
- Anything after ``*HH`` (receiver metadata such as gpsd's ``,b003660465``, trailing
  blanks) is cut off.
- ``vectornav=True`` also accepts VectorNav's 16-bit CRC (``*HHHH``, CRC-16-CCITT as
  computed by `binascii.crc_hqx`) and its literal ``*XX`` "not checked" marker.
- ``comment_prefix=b"#"`` skips lines whose first byte is ``#`` (gpsd test logs); meant for
  file replay, not for live ports.
"""

from __future__ import annotations

import binascii
import re
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from typing import Any

#: Default cap on a sentence, in bytes. NMEA 0183 allows 82; VectorNav ASCII lines and
#: some proprietary sentences are longer, so the default leaves room.
DEFAULT_MAX_LINE_LEN = 256

_CR = 13
_LF = 10
_START = re.compile(rb"[$!]")
_START_OR_COMMENT = re.compile(rb"[$!#]")
_EOL = re.compile(rb"[\r\n]")
# Printable ASCII except the start characters '!' (0x21) and '$' (0x24).
_BODY = re.compile(rb"[\x20\x22\x23\x25-\x7e]*")
_HEX_DIGITS = frozenset(b"0123456789ABCDEFabcdef")


class FramingError(ValueError):
    """Bad framer configuration (the framer never raises on input data)."""


@dataclass
class Counters:
    """Per-driver counters, shared by a framer and its parser, reported in diagnostics.

    Framer side: ``lines`` (complete candidate sentences seen, before checksum checks),
    ``bad_checksum``, ``missing_checksum``, ``overlong``, ``garbage_bytes``,
    ``comment_lines``.
    Parser side: ``parsed`` (sentences decoded by the library without error),
    ``unknown`` (valid sentences of a type this parser does not decode), ``invalid``
    (decoded, but status invalid or fields empty, so no output), ``errors`` (decoding
    raised), ``outputs`` (samples produced).
    """

    lines: int = 0
    parsed: int = 0
    bad_checksum: int = 0
    missing_checksum: int = 0
    unknown: int = 0
    invalid: int = 0
    errors: int = 0
    overlong: int = 0
    garbage_bytes: int = 0
    comment_lines: int = 0
    outputs: int = 0

    def as_dict(self) -> dict[str, Any]:
        """All counters as a plain dict (for diagnostics key/values)."""
        return asdict(self)


def nmea_checksum(data: bytes) -> int:
    """XOR of all bytes of ``data`` (the NMEA 0183 / VectorNav 8-bit checksum).

    ``data`` is the text between ``$``/``!`` and ``*``. Folds the bytes as one big integer,
    which is much faster in CPython than a per-byte loop.
    """
    width = len(data)
    if width == 0:
        return 0
    value = int.from_bytes(data, "little")
    while width > 1:
        half = (width + 1) // 2
        value = (value & ((1 << (8 * half)) - 1)) ^ (value >> (8 * half))
        width = half
    return value


def vectornav_crc16(data: bytes) -> int:
    """VectorNav's 16-bit checksum of ``data`` (CRC-16-CCITT, XMODEM variant, init 0)."""
    return binascii.crc_hqx(data, 0)


def add_checksum(body: bytes, start: bytes = b"$") -> bytes:
    """Return ``start + body + b"*HH"`` with the NMEA checksum of ``body`` (no CR/LF)."""
    return b"%s%s*%02X" % (start, body, nmea_checksum(body))


class LineFramer:
    """Incremental framer: `feed` chunks, get validated sentences back.

    Args:
        max_line_len: longest accepted sentence in bytes, start character to checksum.
        accept_missing_checksum: accept sentences without ``*HH`` (the checksum is added).
        vectornav: also accept VectorNav ``*HHHH`` CRC-16 and ``*XX`` (unchecked).
        comment_prefix: ``b"#"`` to skip comment lines (file replay), or None.
        counters: shared `Counters` to update; a new one is created if None.
    """

    def __init__(
        self,
        max_line_len: int = DEFAULT_MAX_LINE_LEN,
        accept_missing_checksum: bool = False,
        vectornav: bool = False,
        comment_prefix: bytes | None = None,
        counters: Counters | None = None,
    ) -> None:
        if max_line_len < 8:
            raise FramingError(f"max_line_len must be >= 8 bytes, got {max_line_len}")
        if comment_prefix not in (None, b"#"):
            raise FramingError(f"comment_prefix must be None or b'#', got {comment_prefix!r}")
        self.max_line_len = int(max_line_len)
        self.accept_missing_checksum = bool(accept_missing_checksum)
        self.vectornav = bool(vectornav)
        self.comment_prefix = comment_prefix
        self.counters = counters if counters is not None else Counters()
        self._start_re = _START_OR_COMMENT if comment_prefix else _START
        self._pending = b""
        self._at_line_start = True
        self._in_comment = False
        self._skip_overlong = False

    def reset(self) -> None:
        """Forget any partial sentence (e.g. after a reconnect); counters are kept."""
        self._pending = b""
        self._at_line_start = True
        self._in_comment = False
        self._skip_overlong = False

    def feed(self, chunk: bytes) -> list[bytes]:
        """Consume ``chunk`` and return the sentences completed by it, in order."""
        out: list[bytes] = []
        if not chunk:
            return out
        buf = self._pending + chunk if self._pending else bytes(chunk)
        self._pending = b""
        counters = self.counters
        n = len(buf)
        pos = 0
        if self._skip_overlong:
            # Rest of a sentence already dropped as overlong: not garbage, just skip it.
            pos = _BODY.match(buf, 0).end()  # type: ignore[union-attr]
            if pos < n:
                self._skip_overlong = False
        while pos < n:
            if self._in_comment:
                eol = _EOL.search(buf, pos)
                if eol is None:
                    pos = n
                    break
                self._in_comment = False
                pos = eol.start()
                continue
            m = self._start_re.search(buf, pos)
            if m is None:
                self._count_gap(buf, pos, n)
                pos = n
                break
            i = m.start()
            self._count_gap(buf, pos, i)
            if buf[i] == 0x23:  # '#'
                at_start = self._at_line_start if i == 0 else buf[i - 1] in (_CR, _LF)
                if at_start:
                    counters.comment_lines += 1
                    self._in_comment = True
                else:
                    counters.garbage_bytes += 1
                pos = i + 1
                continue
            end = _BODY.match(buf, i + 1).end()  # type: ignore[union-attr]
            length = end - i
            if end == n:
                if length > self.max_line_len:
                    counters.overlong += 1
                    self._skip_overlong = True
                else:
                    self._pending = buf[i:]
                pos = n
                break
            if length > self.max_line_len:
                counters.overlong += 1
                pos = end
                continue
            if buf[end] in (_CR, _LF):
                self._emit(buf[i:end], out)
                pos = end + 1
                continue
            # Aborted by a start character or a binary byte.
            cand = buf[i:end]
            if len(cand) >= 4 and cand[-3] == 0x2A and self._valid_tail(cand):  # '*'
                self._emit(cand, out)
            else:
                counters.garbage_bytes += length
            pos = end
        if not self._pending and n:
            self._at_line_start = buf[n - 1] in (_CR, _LF)
        return out

    def flush(self) -> list[bytes]:
        """End of stream: treat a pending unterminated sentence as a complete line."""
        out: list[bytes] = []
        if self._pending:
            pending, self._pending = self._pending, b""
            self._emit(pending, out)
        self._in_comment = False
        self._skip_overlong = False
        self._at_line_start = True
        return out

    def _count_gap(self, buf: bytes, start: int, stop: int) -> None:
        if stop > start:
            gap = stop - start - buf.count(b"\r", start, stop) - buf.count(b"\n", start, stop)
            self.counters.garbage_bytes += gap

    @staticmethod
    def _valid_tail(cand: bytes) -> bool:
        digits = cand[-2:]
        if digits[0] not in _HEX_DIGITS or digits[1] not in _HEX_DIGITS:
            return False
        return int(digits, 16) == nmea_checksum(cand[1:-3])

    def _emit(self, line: bytes, out: list[bytes]) -> None:
        """Validate one complete line (start char .. before terminator) and append it."""
        counters = self.counters
        counters.lines += 1
        star = line.find(b"*")
        if star < 0:
            counters.missing_checksum += 1
            body = line[1:].rstrip()
            if self.accept_missing_checksum and body:
                out.append(add_checksum(body, line[:1]))
            return
        body = line[1:star]
        digits = line[star + 1 : star + 5].rstrip()
        if self.vectornav:
            if digits[:2] == b"XX":
                out.append(line[: star + 3])
                return
            if len(digits) == 4 and all(c in _HEX_DIGITS for c in digits) and not line[star + 5 :].strip():
                if int(digits, 16) == vectornav_crc16(body):
                    out.append(line[: star + 5].upper() if digits.islower() else line[: star + 5])
                else:
                    counters.bad_checksum += 1
                return
        digits = digits[:2]
        if len(digits) < 2:
            if not digits and not line[star + 1 :].strip():
                # "...*" with nothing after it: a missing checksum, not a wrong one.
                counters.missing_checksum += 1
                if self.accept_missing_checksum and body:
                    out.append(add_checksum(body, line[:1]))
                return
            counters.bad_checksum += 1
            return
        if digits[0] not in _HEX_DIGITS or digits[1] not in _HEX_DIGITS:
            counters.bad_checksum += 1
            return
        if int(digits, 16) != nmea_checksum(body):
            counters.bad_checksum += 1
            return
        out.append(line[: star + 1] + digits.upper())

    def feed_iter(self, chunks: Iterable[bytes]) -> Iterator[bytes]:
        """Feed every chunk of ``chunks`` then flush; yield all sentences in order."""
        for chunk in chunks:
            yield from self.feed(chunk)
        yield from self.flush()


def read_chunks(path: str, chunk_size: int = 4096) -> Iterator[bytes]:
    """Yield the bytes of the file at ``path`` in chunks of ``chunk_size`` (for replay)."""
    with open(path, "rb") as fh:
        while True:
            chunk = fh.read(chunk_size)
            if not chunk:
                return
            yield chunk
