"""Angle helpers for the navigation core.

The scalar helpers are ``avalon_common.core.angles`` (the project-wide implementation);
this module adds the array forms the vectorised avoidance uses. All angles in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from avalon_common.core.angles import TWO_PI, circular_mean, signed_diff, wrap_2pi, wrap_pi


def wrap_pi_arr(a: ArrayLike) -> np.ndarray:
    """Vectorised wrap to (-pi, pi] rad (always numpy, whatever the common module does)."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)


def signed_diff_arr(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Vectorised ``wrap_pi(a - b)`` rad."""
    return wrap_pi_arr(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))


__all__ = ["TWO_PI", "wrap_pi_arr", "signed_diff_arr", "wrap_2pi", "wrap_pi", "signed_diff", "circular_mean"]
