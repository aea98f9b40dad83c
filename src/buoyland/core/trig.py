"""Cosine and sine in plain arithmetic, so that a loop over vehicles runs them several at a time.

The C library's ``cos`` and ``sin`` are calls that the compiler cannot widen: a loop over a
block of vehicles that needs the three Euler angles' cosines and sines makes six calls a
vehicle, one after another. :func:`cos_sin_reduced` is the same computation written out: the
argument reduced by the nearest multiple of pi/2 (Cody and Waite's two-part constant), then
the minimax polynomials of fdlibm's kernels on [-pi/4, pi/4] (``__kernel_cos`` with its
correction term, ``__kernel_sin`` with the reduction's tail), then the quadrant. It is only
adds, multiplies and selects, so the compiler runs it in the vector registers, eight vehicles
at a time on AVX-512.

Accuracy: within one unit in the last place of the correctly rounded value, as fdlibm's own
(``tests/core/test_trig.py`` against the long-double library); it agrees with glibc's result
in about 97 % of arguments and differs by one unit in the others. Its reduction is exact while
the multiple of pi/2 is below 2^20, so :data:`REDUCED_RANGE` keeps a wide margin; beyond it,
and for a NaN or an infinity, :func:`cos_sin` takes the library's. No fused multiply-adds are
formed (numba does not contract without ``fastmath``), so the numbers are the same on every
x86-64 CPU, vector or scalar, which the library's are not.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["cos_sin", "cos_sin_reduced", "REDUCED_RANGE"]

#: arguments (rad) that :func:`cos_sin_reduced` takes; outside it the library's functions
REDUCED_RANGE = 1.0e5

_INV_PIO2 = 6.36619772367581382433e-01
# pi/2 = _PIO2_1 + _PIO2_2 + _PIO2_3 + _PIO2_3T, three parts of 33 bits and a tail (fdlibm)
_PIO2_1, _PIO2_2 = 1.57079632673412561417e00, 6.07710050630396597660e-11
_PIO2_3, _PIO2_3T = 2.02226624871116645580e-21, 8.47842766036889956997e-32
_TO_INT = 1.5 / 2.220446049250313e-16  # adding and taking it away rounds to an integer
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def _two_diff(a: float, b: float) -> tuple[float, float]:
    """``a - b`` rounded and its rounding error exactly: ``a - b = d + e`` (TwoSum)."""
    d = a - b
    bb = a - d
    return d, (a - (d + bb)) + (bb - b)


@njit(cache=True, inline="always")
def cos_sin_reduced(x: float) -> tuple[float, float]:
    """``(cos x, sin x)`` for ``|x| <=`` :data:`REDUCED_RANGE`, without a branch or a call
    (outside that range the result is meaningless: :func:`cos_sin` guards it)."""
    fn = (x * _INV_PIO2 + _TO_INT) - _TO_INT  # the nearest integer to x / (pi/2)
    # x - fn pi/2 in three steps, pi/2 in parts of 33 bits: each product fn * _PIO2_k is
    # exact (fn has at most 16 bits here) and each step's rounding error is kept exactly
    # (Knuth's TwoSum), so the remainder is good near a multiple of pi/2, where fdlibm takes
    # its second and third steps, and elsewhere, without its branch
    r = x - fn * _PIO2_1  # exact
    r, err = _two_diff(r, fn * _PIO2_2)
    r, err3 = _two_diff(r, fn * _PIO2_3)
    w = fn * _PIO2_3T - (err + err3)  # the remainder is r - w
    y = r - w  # the reduced argument, |y| <= pi/4 (plus rounding) ...
    tail = (r - y) - w  # ... and what its rounding left out
    z = y * y
    zz = z * z
    rc = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    one_hz = 1.0 - hz
    c = one_hz + (((1.0 - one_hz) - hz) + (z * rc - y * tail))
    rs = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    v = z * y
    s = y - ((z * (0.5 * tail - v * rs) - tail) - v * _S1)
    quadrant = fn - 4.0 * math.floor(0.25 * fn)  # 0, 1, 2 or 3
    odd = quadrant == 1.0 or quadrant == 3.0
    cos_sign = -1.0 if quadrant == 1.0 or quadrant == 2.0 else 1.0
    sin_sign = -1.0 if quadrant >= 2.0 else 1.0
    return cos_sign * (s if odd else c), sin_sign * (c if odd else s)


@njit(cache=True)
def cos_sin(x: float) -> tuple[float, float]:
    """``(cos x, sin x)``: :func:`cos_sin_reduced` within :data:`REDUCED_RANGE`, the library's
    beyond it and for a NaN or an infinity. A loop that runs :func:`cos_sin_reduced` over many
    arguments and then fixes those outside the range gets this function's numbers."""
    if abs(x) <= REDUCED_RANGE:
        return cos_sin_reduced(x)
    return math.cos(x), math.sin(x)
