import math

import numpy as np
import pytest

from avalon_common.core.frames import quaternion_from_rpy, rpy_from_quaternion


def _matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_quaternion_is_rz_ry_rx_and_inverts() -> None:
    roll, pitch, yaw = 0.3, -0.4, 2.5
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    q = quaternion_from_rpy(roll, pitch, yaw)
    np.testing.assert_allclose(_matrix(*q), rz @ ry @ rx, atol=1e-12)
    scaled = [3.0 * c for c in q]
    assert rpy_from_quaternion(*scaled) == pytest.approx((roll, pitch, yaw), abs=1e-12)


def test_too_short_a_quaternion_is_refused() -> None:
    with pytest.raises(ValueError, match="zero-length"):
        rpy_from_quaternion(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="zero-length"):
        rpy_from_quaternion(1e-10, 0.0, 0.0, 0.0, min_norm=1e-9)
