"""Seeded input mutation for fuzzing the framers and parsers (tests and benchmarks).

`fuzz_inputs` turns a corpus of valid sentences into a reproducible stream of inputs:
mostly mutated lines (byte and bit flips, truncation, insertion, deletion, random binary,
stray delimiters, splices, over-long lines, and field-level edits whose checksum is then
recomputed so the garbage reaches the library decoders), with an untouched corpus line
every ``valid_every`` inputs. A mutated input never equals a corpus line, so a caller can
check that every pristine line still comes out of the framer.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterator, Sequence

from .framing import nmea_checksum

_PRINTABLE = bytes(range(0x20, 0x7F))
_JUNK_FIELDS = (
    b"",
    b"-",
    b"+",
    b".",
    b"..",
    b"1e400",
    b"nan",
    b"-inf",
    b"99999999999999999999",
    b"-0",
    b"0x1F",
    b"A",
    b"V",
    b"\xc3\xa9",
    b"12.34.56",
    b",,,,",
    b"*",
    b"$",
    b"!",
    b"-999.9",
    b"360.0",
    b"511",
    b"181",
    b"91",
    b"N",
    b"W",
)


def _rand_bytes(rng: random.Random, n: int) -> bytes:
    return rng.randbytes(n)


def _rechecksum(line: bytes) -> bytes:
    """Give an edited line a correct checksum again (so it passes the framer)."""
    if len(line) < 2:
        return line
    star = line.find(b"*")
    body = line[1:star] if star > 0 else line[1:]
    return line[:1] + body + b"*%02X" % nmea_checksum(body)


def _edit_fields(line: bytes, rng: random.Random) -> bytes:
    """Field-level edit of a sentence body, checksum recomputed."""
    star = line.find(b"*")
    body = line[1:star] if star > 0 else line[1:]
    fields = body.split(b",")
    op = rng.randrange(6)
    if op == 0 and len(fields) > 1:  # replace a field with junk
        fields[rng.randrange(1, len(fields))] = rng.choice(_JUNK_FIELDS)
    elif op == 1 and len(fields) > 1:  # drop fields
        del fields[rng.randrange(1, len(fields)) :]
    elif op == 2:  # extra fields
        fields += [rng.choice(_JUNK_FIELDS) for _ in range(rng.randint(1, 8))]
    elif op == 3:  # empty every field
        fields = fields[:1] + [b""] * (len(fields) - 1)
    elif op == 4 and len(fields) > 2:  # shuffle fields
        rest = fields[1:]
        rng.shuffle(rest)
        fields = fields[:1] + rest
    else:  # random printable characters inside the body
        raw = bytearray(b",".join(fields))
        for _ in range(rng.randint(1, 4)):
            if raw:
                raw[rng.randrange(len(raw))] = rng.choice(_PRINTABLE)
        fields = [bytes(raw)]
    return _rechecksum(line[:1] + b",".join(fields))


def mutate(line: bytes, rng: random.Random, corpus: Sequence[bytes] = ()) -> bytes:
    """One mutated version of ``line`` (no terminator), chosen at random.

    ``corpus`` supplies lines for splices. The result may contain any byte.
    """
    op = rng.randrange(12)
    data = bytearray(line)
    n = len(data)
    if op == 0 and n:  # byte flips
        for _ in range(rng.randint(1, 3)):
            data[rng.randrange(n)] = rng.randrange(256)
    elif op == 1 and n:  # bit flip
        i = rng.randrange(n)
        data[i] ^= 1 << rng.randrange(8)
    elif op == 2 and n:  # truncation (the terminator is dropped too)
        return bytes(data[: rng.randrange(n)])
    elif op == 3:  # insertion of random bytes
        i = rng.randrange(n + 1)
        data[i:i] = _rand_bytes(rng, rng.randint(1, 20))
    elif op == 4 and n > 1:  # deletion of a span
        i = rng.randrange(n)
        del data[i : i + rng.randint(1, 10)]
    elif op == 5:  # random binary blob, may hold delimiters and line ends
        return _rand_bytes(rng, rng.randint(1, 200)) + rng.choice((b"", b"\r\n", b"\n"))
    elif op == 6:  # stray delimiters
        for _ in range(rng.randint(1, 3)):
            data.insert(rng.randrange(n + 1), rng.choice(b"$!*\r\n,#\\"))
    elif op == 7 and corpus:  # splice two sentences
        other = rng.choice(corpus)
        return bytes(data[: rng.randrange(n + 1)]) + other[rng.randrange(len(other) + 1) :]
    elif op == 8:  # over-long line
        return bytes(data) + bytes(data[1:]) * rng.randint(3, 8)
    else:  # ops 9-11: field edits with a valid checksum, to reach the decoders
        return _edit_fields(line, rng)
    return bytes(data)


def fuzz_inputs(
    corpus: Sequence[bytes],
    n_mutated: int,
    seed: int,
    valid_every: int = 10,
    mutator: Callable[[bytes, random.Random, Sequence[bytes]], bytes] = mutate,
) -> Iterator[tuple[bytes, bool]]:
    """Yield ``(input bytes, is_pristine)``: ``n_mutated`` mutated lines plus, after every
    ``valid_every - 1`` of them, one untouched corpus line with CR LF.

    Mutated inputs get a random terminator (CR LF, LF, CR or none) and are guaranteed to
    differ from every corpus line.
    """
    if not corpus:
        raise ValueError("fuzz corpus is empty")
    if valid_every < 2:
        raise ValueError(f"valid_every must be >= 2, got {valid_every}")
    rng = random.Random(seed)
    known = set(corpus)
    terminators = (b"\r\n", b"\r\n", b"\n", b"\r", b"")
    for i in range(n_mutated):
        if i % (valid_every - 1) == 0 and i:
            yield rng.choice(corpus) + b"\r\n", True
        base = rng.choice(corpus)
        out = mutator(base, rng, corpus)
        while out in known or out.rstrip(b"\r\n") in known:
            out = mutator(base, rng, corpus)
        yield out + rng.choice(terminators), False
