"""Rotations and Euler kinematics (Sections 3-3 and 3-4).

Frames: NED inertial (x North, y East, z down); body x forward, y right, z down; Euler
angles in the 3-2-1 sequence (yaw psi, then pitch theta, then roll phi).

Eq. 3-4 prints the product as R_x(phi) R_y(theta) R_x(psi); the matrix it shows is the 3-2-1
product R_x(phi) R_y(theta) R_z(psi), which is what is implemented (see PARAMETERS.md).

All functions are compiled with numba and can be called from Python or from other kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "rot_x",
    "rot_y",
    "rot_z",
    "t_nb",
    "euler_rates_matrix",
    "body_rates_matrix",
    "wrap_angle",
    "body_to_ned",
    "ned_to_body",
    "body_to_ned_rows",
]


@njit(cache=True)
def rot_x(a: float) -> np.ndarray:
    """Eq. 3-1: frame rotation about x by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


@njit(cache=True)
def rot_y(a: float) -> np.ndarray:
    """Eq. 3-2: frame rotation about y by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


@njit(cache=True)
def rot_z(a: float) -> np.ndarray:
    """Eq. 3-3: frame rotation about z by ``a`` (rad)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


@njit(cache=True)
def t_nb(phi: float, theta: float, psi: float) -> np.ndarray:
    """Eq. 3-4: the transformation T^NB from NED to body axes, written out entry by entry.

    ``v_body = t_nb(...) @ v_ned``; its transpose T^BN takes body vectors to NED.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, sp * ct, -st],
            [cp * st * sf - sp * cf, sp * st * sf + cp * cf, ct * sf],
            [cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf],
        ]
    )


@njit(cache=True)
def body_rates_matrix(phi: float, theta: float) -> np.ndarray:
    """Eq. 3-6: ``[p, q, r] = W @ [phi_dot, theta_dot, psi_dot]``."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -st], [0.0, cf, sf * ct], [0.0, -sf, cf * ct]])


@njit(cache=True)
def euler_rates_matrix(phi: float, theta: float) -> np.ndarray:
    """Eq. 3-7: ``[phi_dot, theta_dot, psi_dot] = N @ [p, q, r]`` (singular at theta = +-90 deg)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


@njit(cache=True)
def wrap_angle(a: float) -> float:
    """The angle ``a`` wrapped to [-pi, pi): ``(a + pi) % 2 pi - pi``, with the remainder
    taken only when ``a + pi`` is outside ``[0, 2 pi)`` (inside, the remainder is the number
    itself: the same result, without the division)."""
    b = a + math.pi
    if 0.0 <= b < 2.0 * math.pi:
        return b - math.pi
    return b % (2.0 * math.pi) - math.pi


@njit(cache=True, inline="always")
def body_to_ned(
    cf: float, sf: float, ct: float, st: float, cp: float, sp: float,
    bx: float, by: float, bz: float,
) -> tuple[float, float, float]:  # fmt: skip
    """T^BN (the transpose of Eq. 3-4) applied to the body vector ``(bx, by, bz)``, from the
    cosines and sines of phi (``cf, sf``), theta (``ct, st``) and psi (``cp, sp``).

    The one place the rotation is written out: every kernel that turns a body vector to NED
    calls it (numba inlines it, so the arithmetic is the same as written in place).
    """
    n = cp * ct * bx + (cp * st * sf - sp * cf) * by + (cp * st * cf + sp * sf) * bz
    e = sp * ct * bx + (sp * st * sf + cp * cf) * by + (sp * st * cf - cp * sf) * bz
    d = -st * bx + ct * sf * by + ct * cf * bz
    return n, e, d


@njit(cache=True, inline="always")
def ned_to_body(
    cf: float, sf: float, ct: float, st: float, cp: float, sp: float,
    n: float, e: float, d: float,
) -> tuple[float, float, float]:  # fmt: skip
    """T^NB of Eq. 3-4 applied to the NED vector ``(n, e, d)``; arguments as
    :func:`body_to_ned`."""
    bx = cp * ct * n + sp * ct * e - st * d
    by = (cp * st * sf - sp * cf) * n + (sp * st * sf + cp * cf) * e + ct * sf * d
    bz = (cp * st * cf + sp * sf) * n + (sp * st * cf - cp * sf) * e + ct * cf * d
    return bx, by, bz


@njit(cache=True)
def _body_to_ned_rows(x: np.ndarray, vec: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        cf, sf = math.cos(x[i, 6]), math.sin(x[i, 6])
        ct, st = math.cos(x[i, 7]), math.sin(x[i, 7])
        cp, sp = math.cos(x[i, 8]), math.sin(x[i, 8])
        out[i, 0], out[i, 1], out[i, 2] = body_to_ned(
            cf, sf, ct, st, cp, sp, vec[i, 0], vec[i, 1], vec[i, 2]
        )


def body_to_ned_rows(x: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Each row's body vector ``vec[i, :3]`` rotated to NED with the Euler angles
    ``x[i, 6:9]`` of the plant's state layout (T^BN of Eq. 3-4, batched)."""
    out = np.empty((x.shape[0], 3))
    _body_to_ned_rows(x, vec, out)
    return out
