"""Rotations and Euler kinematics, Eq. 3-1..3-7."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from buoyland.core.frames import (
    body_rates_matrix,
    body_to_ned,
    body_to_ned_rows,
    euler_rates_matrix,
    ned_to_body,
    rot_x,
    rot_y,
    rot_z,
    t_nb,
    wrap_angle,
)

angle = st.floats(-math.pi, math.pi, allow_nan=False)
pitch = st.floats(-1.4, 1.4, allow_nan=False)  # away from the Eq. 3-7 singularity at 90 deg


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(angle, pitch, angle)
def test_t_nb_is_orthonormal_and_the_3_2_1_product(phi, theta, psi):
    """Eq. 3-4 entry by entry equals R_x(phi) R_y(theta) R_z(psi) (Eq. 3-1..3-3), and is a
    proper rotation. Tolerance 1e-12: round-off of a handful of products of unit numbers."""
    t = t_nb(phi, theta, psi)
    assert_allclose(t, rot_x(phi) @ rot_y(theta) @ rot_z(psi), atol=1e-12)
    assert_allclose(t @ t.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(t), 1.0, abs_tol=1e-12)


def test_t_nb_known_rotation():
    """A pure yaw of +90 deg: North in NED is body -y (the nose points East)."""
    t = t_nb(0.0, 0.0, math.pi / 2)
    assert_allclose(t @ np.array([1.0, 0.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-15)
    # a pure pitch-up of 30 deg: gravity (NED +z) has a body x component of -g sin(theta)
    t = t_nb(0.0, math.radians(30), 0.0)
    assert_allclose(
        t @ np.array([0.0, 0.0, 1.0]), [-0.5, 0.0, math.cos(math.radians(30))], atol=1e-15
    )


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(angle, pitch)
def test_eq_3_6_inverts_eq_3_7(phi, theta):
    """Eq. 3-6 (Euler rates -> body rates) times Eq. 3-7 (body rates -> Euler rates) is I."""
    assert_allclose(
        body_rates_matrix(phi, theta) @ euler_rates_matrix(phi, theta), np.eye(3), atol=1e-9
    )


def test_eq_3_6_from_eq_3_5():
    """Eq. 3-6 is Eq. 3-5 written out: [phi_dot,0,0] + R_x(phi)[0,theta_dot,0] +
    R_x(phi)R_y(theta)[0,0,psi_dot]."""
    phi, theta = 0.3, -0.2
    rates = np.array([0.1, -0.4, 0.7])
    eq35 = (
        np.array([rates[0], 0, 0])
        + rot_x(phi) @ np.array([0, rates[1], 0])
        + rot_x(phi) @ rot_y(theta) @ np.array([0, 0, rates[2]])
    )
    assert_allclose(body_rates_matrix(phi, theta) @ rates, eq35, atol=1e-15)


def test_wrap_angle():
    assert math.isclose(wrap_angle(3 * math.pi / 2), -math.pi / 2)
    assert math.isclose(wrap_angle(-3 * math.pi / 2), math.pi / 2)


@settings(max_examples=200, deadline=None)
@given(angle, pitch, angle, st.floats(-50, 50), st.floats(-50, 50), st.floats(-50, 50))
def test_the_one_rotation_is_the_transpose_of_eq_3_4(phi, theta, psi, bx, by, bz):
    """``body_to_ned`` is T^BN = (T^NB)^T of Eq. 3-4 applied to a body vector, ``ned_to_body``
    its inverse, and the batched rows the same per row. Tolerance 1e-12 (relative to the
    vector's size): round-off of a handful of products of unit numbers."""
    cs = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
          math.sin(psi))  # fmt: skip
    b = np.array([bx, by, bz])
    n = np.array(body_to_ned(*cs, bx, by, bz))
    scale = 1.0 + np.abs(b).max()
    assert_allclose(n, t_nb(phi, theta, psi).T @ b, atol=1e-12 * scale)
    assert_allclose(ned_to_body(*cs, *n), b, atol=1e-12 * scale)
    x = np.zeros((1, 16))
    x[0, 6:9] = phi, theta, psi
    assert np.array_equal(body_to_ned_rows(x, b[None, :])[0], n)


def test_wrap_angle_is_the_remainder_form_to_the_bit():
    """``wrap_angle`` skips the remainder when ``a + pi`` is already in ``[0, 2 pi)``; over
    angles spread across several turns, the boundaries (-pi, pi, +-3 pi) and their
    neighbours, signed zeros and NaN it returns ``(a + pi) % 2 pi - pi`` bit for bit, and
    stays in [-pi, pi] (pi itself where ``a + pi`` rounds up to 2 pi's float, as the remainder
    form gives it)."""
    from buoyland.core.frames import wrap_angle

    rng = np.random.default_rng(5)
    edges = [-math.pi, math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 2 * math.pi]
    near = [np.nextafter(e, d) for e in edges for d in (-np.inf, np.inf)]
    angles = [*rng.uniform(-20.0, 20.0, 2000), *rng.uniform(-math.pi, math.pi, 2000),
              *edges, *near]  # fmt: skip
    for a in angles:
        want = (a + math.pi) % (2.0 * math.pi) - math.pi
        got = wrap_angle(float(a))
        assert math.copysign(1.0, got) == math.copysign(1.0, want) and got == want, a
        assert -math.pi <= got <= math.pi
    assert math.isnan(wrap_angle(math.nan))
