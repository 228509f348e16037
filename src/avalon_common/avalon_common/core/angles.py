"""Angle helpers. Radians everywhere.

Compass angles (heading, course, bearing) live in [0, 2*pi); relative angles
(apparent wind, rudder, sail, differences) live in (-pi, pi].
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_2pi(angle: float) -> float:
    """Wrap an angle in radians to the compass range [0, 2*pi)."""
    wrapped = math.fmod(angle, TWO_PI)
    if wrapped < 0.0:
        wrapped += TWO_PI
    # fmod of a tiny negative number can round up to exactly 2*pi
    return 0.0 if wrapped >= TWO_PI else wrapped


def wrap_pi(angle: float) -> float:
    """Wrap an angle in radians to the relative range (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, TWO_PI)
    if wrapped <= 0.0:
        wrapped += TWO_PI
    return wrapped - math.pi


def signed_diff(a: float, b: float) -> float:
    """Shortest signed rotation from ``b`` to ``a`` in radians, (-pi, pi].

    Positive means ``a`` lies clockwise (to starboard) of ``b``.
    """
    return wrap_pi(a - b)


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
    w = np.ones_like(a) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != a.shape:
        raise ValueError(f"weights shape {w.shape} does not match angles shape {a.shape}")
    s = float(np.sum(w * np.sin(a)))
    c = float(np.sum(w * np.cos(a)))
    if math.hypot(s, c) <= 1e-12 * max(1.0, float(np.sum(np.abs(w)))):
        return math.nan
    return wrap_2pi(math.atan2(s, c))


def wrap_pi_array(angles: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_pi` for numpy arrays, (-pi, pi]."""
    wrapped = np.mod(np.asarray(angles, dtype=float) + np.pi, TWO_PI)
    wrapped = np.where(wrapped <= 0.0, wrapped + TWO_PI, wrapped)
    return wrapped - np.pi
