"""Angle helpers for the navigation core.

Uses ``avalon_common.core.angles`` when it exists (the project-wide implementation) and
falls back to identical private versions otherwise, so this package works while the common
module is being written. All angles in radians.
"""
from __future__ import annotations

import math
from typing import Iterable, Optional

import numpy as np

TWO_PI = 2.0 * math.pi

try:  # pragma: no cover - which branch runs depends on the workspace state
    from avalon_common.core.angles import (  # type: ignore[import-not-found]
        circular_mean,
        signed_diff,
        wrap_2pi,
        wrap_pi,
    )
except ImportError:  # pragma: no cover

    def wrap_2pi(a):  # type: ignore[no-redef]
        """Wrap angle(s) to [0, 2pi) rad."""
        r = np.mod(a, TWO_PI)
        # np.mod can return 2pi for tiny negative inputs through rounding.
        r = np.where(r >= TWO_PI, 0.0, r)
        return float(r) if np.ndim(r) == 0 else r

    def wrap_pi(a):  # type: ignore[no-redef]
        """Wrap angle(s) to (-pi, pi] rad."""
        r = np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)
        return float(r) if np.ndim(r) == 0 else r

    def signed_diff(a, b):  # type: ignore[no-redef]
        """``wrap_pi(a - b)``: how far a lies clockwise (to starboard) of b, rad."""
        return wrap_pi(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))

    def circular_mean(angles: Iterable[float], weights: Optional[Iterable[float]] = None) -> float:  # type: ignore[no-redef]
        """Circular mean of angles (rad) in [0, 2pi); NaN for no data or a zero resultant."""
        a = np.asarray(list(angles) if not isinstance(angles, np.ndarray) else angles, dtype=float)
        if a.size == 0:
            return math.nan
        w = np.ones_like(a) if weights is None else np.asarray(list(weights), dtype=float)
        s = float(np.sum(w * np.sin(a)))
        c = float(np.sum(w * np.cos(a)))
        if math.hypot(s, c) < 1e-12 * max(1.0, float(np.sum(np.abs(w)))):
            return math.nan
        return float(wrap_2pi(math.atan2(s, c)))


def wrap_pi_arr(a) -> np.ndarray:
    """Vectorised wrap to (-pi, pi] rad (always numpy, whatever the common module does)."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)


def signed_diff_arr(a, b) -> np.ndarray:
    """Vectorised ``wrap_pi(a - b)`` rad."""
    return wrap_pi_arr(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))


__all__ = ["TWO_PI", "wrap_pi_arr", "signed_diff_arr", "wrap_2pi", "wrap_pi", "signed_diff", "circular_mean"]
