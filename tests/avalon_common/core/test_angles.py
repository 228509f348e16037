import math

import numpy as np
import pytest

from avalon_common.core.angles import (
    circular_mean,
    signed_diff,
    signed_diff_array,
    wrap_2pi,
    wrap_2pi_array,
    wrap_pi,
    wrap_pi_array,
)


@pytest.mark.parametrize(
    "a, expected",
    [(0.0, 0.0), (2 * math.pi, 0.0), (-0.1, 2 * math.pi - 0.1), (7.0, 7.0 - 2 * math.pi), (-1e-18, 0.0)],
)
def test_wrap_2pi(a, expected):
    got = wrap_2pi(a)
    assert 0.0 <= got < 2 * math.pi
    assert got == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    "a, expected",
    [
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi / 2, -math.pi / 2),
        (0.2, 0.2),
        (-0.2, -0.2),
        (4 * math.pi + 0.1, 0.1),
    ],
)
def test_wrap_pi(a, expected):
    got = wrap_pi(a)
    assert -math.pi < got <= math.pi
    assert got == pytest.approx(expected, abs=1e-12)


def test_wrap_pi_array_matches_scalar():
    xs = np.linspace(-20, 20, 2001)
    np.testing.assert_allclose(wrap_pi_array(xs), [wrap_pi(x) for x in xs], atol=1e-12)


def test_wrap_pi_returns_in_range_angles_unchanged():
    xs = [1e-300, -1e-12, 0.1, -0.2, 1.0, math.pi, -math.pi + 1e-9]
    assert [wrap_pi(x) for x in xs] == xs
    assert [signed_diff(x, 0.0) for x in xs] == xs


def test_array_forms_match_scalars_and_keep_their_ranges():
    xs = np.concatenate([np.linspace(-20, 20, 2001), [-1e-18, 1e-18, -math.pi, math.pi, 2 * math.pi]])
    w2 = wrap_2pi_array(xs)
    assert np.all((w2 >= 0.0) & (w2 < 2 * math.pi))
    np.testing.assert_allclose(w2, [wrap_2pi(x) for x in xs], atol=1e-12)
    wp = wrap_pi_array(xs)
    assert np.all((wp > -math.pi) & (wp <= math.pi))
    d = signed_diff_array(xs, 0.5)
    np.testing.assert_allclose(d, [signed_diff(x, 0.5) for x in xs], atol=1e-12)


def test_signed_diff_across_north():
    assert signed_diff(math.radians(10), math.radians(350)) == pytest.approx(math.radians(20))
    assert signed_diff(math.radians(350), math.radians(10)) == pytest.approx(math.radians(-20))


def test_circular_mean_across_north_and_weights():
    assert circular_mean([math.radians(350), math.radians(10)]) == pytest.approx(0.0, abs=1e-12)
    m = circular_mean([0.0, math.pi / 2], weights=[3.0, 1.0])
    assert m == pytest.approx(math.atan2(1, 3))
    assert math.isnan(circular_mean([]))
    assert math.isnan(circular_mean([0.0, math.pi]))
    with pytest.raises(ValueError, match="weights shape"):
        circular_mean([0.0, 1.0], weights=[1.0])
