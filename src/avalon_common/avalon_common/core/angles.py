"""Angle wrapping and differences. Radians everywhere.

Compass angles (heading, course, bearing) live in [0, 2*pi); relative angles
(apparent wind, rudder, sail, differences) live in (-pi, pi].
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

TWO_PI = 2.0 * math.pi


def wrap_2pi(angle: float) -> float:
    """Wrap an angle in radians to the compass range [0, 2*pi)."""
    wrapped = math.fmod(angle, TWO_PI)
    if wrapped < 0.0:
        wrapped += TWO_PI
    # fmod of a tiny negative number can round up to exactly 2*pi
    return 0.0 if wrapped >= TWO_PI else wrapped


def wrap_pi(angle: float) -> float:
    """Wrap an angle in radians to the relative range (-pi, pi].

    ``math.remainder`` is exact, so an angle already in range comes back unchanged (a
    shift by pi and back would round small angles).
    """
    wrapped = math.remainder(angle, TWO_PI)
    return math.pi if wrapped <= -math.pi else wrapped


def signed_diff(a: float, b: float) -> float:
    """Shortest signed rotation from ``b`` to ``a`` in radians, (-pi, pi].

    Positive means ``a`` lies clockwise (to starboard) of ``b``. Inlined :func:`wrap_pi`:
    the navigation and avoidance loops call this many times per period.
    """
    wrapped = math.remainder(a - b, TWO_PI)
    return math.pi if wrapped <= -math.pi else wrapped


def circular_mean(
    angles: Sequence[float] | Iterable[float] | np.ndarray,
    weights: Sequence[float] | np.ndarray | None = None,
) -> float:
    """Mean direction of ``angles`` (radians) in [0, 2*pi), optionally weighted.

    Returns NaN for an empty input or when the resultant vector vanishes
    (e.g. two opposite angles), because no direction is meaningful then.
    """
    a = np.asarray(list(angles) if not isinstance(angles, np.ndarray) else angles, dtype=float)
    if a.size == 0:
        return math.nan
    if weights is None:  # unit weights: the same sums as 1.0 * x, without the products
        s, c, total = float(np.sum(np.sin(a))), float(np.sum(np.cos(a))), float(a.size)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != a.shape:
            raise ValueError(f"weights shape {w.shape} does not match angles shape {a.shape}")
        s = float(np.sum(w * np.sin(a)))
        c = float(np.sum(w * np.cos(a)))
        total = float(np.sum(np.abs(w)))
    if math.hypot(s, c) <= 1e-12 * max(1.0, total):
        return math.nan
    return wrap_2pi(math.atan2(s, c))


def wrap_2pi_array(angles: npt.ArrayLike) -> np.ndarray:
    """Vectorised :func:`wrap_2pi` for numpy arrays (and anything array-like), [0, 2*pi) rad."""
    wrapped = np.mod(np.asarray(angles, dtype=float), TWO_PI)
    # np.mod of a tiny negative rounds up to exactly 2*pi
    return np.where(wrapped >= TWO_PI, 0.0, wrapped)


def wrap_pi_array(angles: npt.ArrayLike) -> np.ndarray:
    """Vectorised :func:`wrap_pi` for numpy arrays (and anything array-like), (-pi, pi] rad.

    Equal to :func:`wrap_pi` element by element, bit for bit: angles already in range come
    back unchanged and the others go through ``math.remainder`` (numpy has no exact IEEE
    remainder; ``pi - mod(pi - a, 2 pi)`` rounds in the last bit, so a vectorised search and
    its scalar check would disagree).
    """
    a = np.array(angles, dtype=float)
    outside = ~((a > -math.pi) & (a <= math.pi))  # NaN too: wrap_pi gives NaN back
    if outside.any():
        a[outside] = [wrap_pi(float(v)) for v in a[outside]]
    return a


def signed_diff_array(a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """Vectorised :func:`signed_diff`: ``a - b`` wrapped to (-pi, pi] rad, broadcasting."""
    return wrap_pi_array(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
