"""The vectorisable cosine and sine (buoyland.core.trig) against the long-double library."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from buoyland.core.trig import REDUCED_RANGE, cos_sin, cos_sin_reduced


@njit
def _one_by_one(x: np.ndarray, c: np.ndarray, s: np.ndarray) -> None:
    for j in range(x.shape[0]):
        c[j], s[j] = cos_sin(x[j])


@njit
def _widened(x: np.ndarray, c: np.ndarray, s: np.ndarray) -> None:
    for j in range(x.shape[0]):  # no call in the loop: the compiler widens it
        c[j], s[j] = cos_sin_reduced(x[j])


def _ulps(got: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """The error in units of the last place of the correctly rounded value."""
    return np.abs((got - exact) / np.spacing(np.abs(exact).astype(float))).astype(float)


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-17, reason="long double is a double here")
@pytest.mark.parametrize("span", [0.8, 4.0, 100.0, REDUCED_RANGE])
def test_within_one_unit_in_the_last_place(span):
    """fdlibm's kernels are good to under one ulp (their own bound, measured 0.79 here), the
    reduction by pi/2 adding nothing that shows at these arguments: 400 000 draws a span, the
    reference the long-double library (64-bit mantissa, eleven bits more than a double)."""
    x = np.random.default_rng(7).uniform(-span, span, 400_000)
    c, s = np.empty_like(x), np.empty_like(x)
    _one_by_one(x, c, s)
    wide = x.astype(np.longdouble)
    assert _ulps(c, np.cos(wide)).max() < 1.0
    assert _ulps(s, np.sin(wide)).max() < 1.0
    # and it is the C library's own result in most places (glibc's is correctly rounded in
    # nearly all): under 1 in 20 differ, and by one unit
    assert np.mean(c != np.cos(x)) < 0.05 and np.mean(s != np.sin(x)) < 0.05


def test_special_arguments_and_beyond_the_range_take_the_library():
    """Zero keeps its sign in the sine; quarter turns land on the library's numbers; NaN,
    infinity and arguments past REDUCED_RANGE are the library's to the bit."""
    x = np.array([0.0, -0.0, 1e-300, math.pi / 2, math.pi, -math.pi, 2.0 * REDUCED_RANGE,
                  -3e7, math.nan, math.inf])  # fmt: skip
    c, s = np.empty_like(x), np.empty_like(x)
    _one_by_one(x, c, s)
    assert math.copysign(1.0, s[1]) == -1.0 and s[2] == 1e-300
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(c, np.cos(x))
        np.testing.assert_array_equal(s, np.sin(x))


def test_the_widened_loop_gives_the_scalar_numbers_to_the_bit():
    """A loop the compiler runs in vector registers gives each argument the numbers the
    scalar call gives it: what lets a block of vehicles equal one vehicle alone."""
    x = np.random.default_rng(3).normal(0.0, 2.0, 1003)  # not a multiple of the width
    c1, s1, c2, s2 = (np.empty_like(x) for _ in range(4))
    _one_by_one(x, c1, s1)
    _widened(x, c2, s2)
    np.testing.assert_array_equal(c2, c1)
    np.testing.assert_array_equal(s2, s1)
