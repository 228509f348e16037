"""Named, independent random streams and block-buffered normal draws.

Each simulator component draws from its own stream keyed by its *name*, not by its position
in a spawn list, so adding a sensor never changes the wind or the traffic of a given seed.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, name: str) -> np.random.Generator:
    """Independent generator for component ``name`` of a run with ``seed``.

    Uses numpy's SeedSequence with a spawn key derived from a CRC32 of the name, so the
    result depends only on (seed, name).
    """
    key = zlib.crc32(name.encode("utf-8"))
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(key,))))


class NormalBuffer:
    """Standard-normal draws taken from ``rng`` in fixed blocks (a per-draw Generator call
    costs ~1 us; a block makes it ~50 ns). The sequence depends only on the generator and
    the block size, never on how the draws are consumed in time."""

    __slots__ = ("_rng", "_block", "_buf", "_i")

    def __init__(self, rng: np.random.Generator, block: int = 1024) -> None:
        self._rng = rng
        self._block = block
        self._buf = rng.standard_normal(block).tolist()
        self._i = 0

    def next(self) -> float:
        """One N(0, 1) draw."""
        if self._i >= self._block:
            self._buf = self._rng.standard_normal(self._block).tolist()
            self._i = 0
        v = self._buf[self._i]
        self._i += 1
        return v
