"""Rotor geometry, thrust, drag moment and ground effect (Sections 3-6-1, 3-6-2, 7-5).

One rotor numbering is used everywhere in buoyland (body x forward, y right, z down)::

              x (forward)
              ^
              1  (front, spins +z: clockwise seen from above)
              |
    4 --------+-------- 3  -> y (right)
  (left, -z)  |       (right, -z: counter-clockwise seen from above)
              2  (back, +z)

This is the labelling under which the signs of Eq. 7-109 follow from ``r x F``: the thesis's
text calls rotor 3 "left", but the sign of M_x in Eq. 7-109 puts it on the right (see
PARAMETERS.md). Every moment below is derived from the geometry, not typed in:

* thrust ``T_i`` acts along body -z at ``r_i = (x_i, y_i, 0)``, so ``M = r x F`` gives
  ``M_x = -y_i T_i`` and ``M_y = x_i T_i``;
* the drag reaction on the body is opposite to the spin: ``M_z = -s_i d Omega_i^2``;
* the rotors' angular momentum is ``h = J_r sum(s_i Omega_i) z_b``; the gyroscopic moment on
  the body, ``-omega x h - dh/dt``, equals Eq. 3-30/3-38 with the residual rotor rate
  ``Omega_r = -sum(s_i Omega_i) = -Omega_1 - Omega_2 + Omega_3 + Omega_4`` (Eq. 3-31 with this
  numbering: the pairs of equal spin carry equal signs).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "ROTOR_X",
    "ROTOR_Y",
    "SPIN",
    "ground_effect_ratio",
    "allocation_matrix",
]

#: rotor positions in units of the arm length, and spin sign about body z
ROTOR_X = np.array([1.0, -1.0, 0.0, 0.0])
ROTOR_Y = np.array([0.0, 0.0, 1.0, -1.0])
SPIN = np.array([1.0, 1.0, -1.0, -1.0])


@njit(cache=True, inline="always")
def ground_effect_ratio(height: float, rotor_radius: float) -> float:
    """Eq. 3-28: F_IGE / F_OGE = 1 / (1 - (R / 4 Z)^2) at rotor-plane height ``height`` (m).

    The law is singular at Z = R/4. Cheeseman and Bennett's model is used down to Z = R/2
    (where the ratio is 4/3); below that the ratio is held at its Z = R/2 value, so the
    thrust stays bounded as the height goes to zero.
    """
    z = max(height, 0.5 * rotor_radius)
    k = rotor_radius / (4.0 * z)
    return 1.0 / (1.0 - k * k)


def allocation_matrix(b: float, d: float, arm: float) -> np.ndarray:
    """Eq. 7-109: ``[M_x, M_y, M_z, F_z] = B @ Omega^2``, built from the rotor geometry.

    Parameters
    ----------
    b : float
        Thrust factor (N s^2), F = b Omega^2.
    d : float
        Drag-moment factor (N m s^2), M = d Omega^2.
    arm : float
        Arm length l (m).
    """
    return np.vstack([-ROTOR_Y * arm * b, ROTOR_X * arm * b, -SPIN * d, np.ones(4) * b])
