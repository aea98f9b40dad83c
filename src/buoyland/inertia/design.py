"""Test-signal design for the turn-table experiment (Section 4-4-4, Eq. 4-19..4-21).

The largest torque a run (theta_max, f) produces must stay below a safety fraction f_s of the
sensor's limit::

    x, y:  (theta_max (2 pi f)^2 I_ub + d_ub W_T sin(theta_max)) / T_max_sensor <= f_s   (Eq. 4-20)
    z:     theta_max (2 pi f)^2 I_ub / T_max_sensor <= f_s                               (Eq. 4-21)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["torque_ratio", "max_frequency", "admissible_grid"]


def torque_ratio(
    amplitude_deg: float | np.ndarray,
    frequency_hz: float | np.ndarray,
    inertia_ub: float,
    torque_max: float,
    d_ub: float = 0.0,
    weight: float = 0.0,
    axis: str = "x",
) -> np.ndarray:
    """T_max_expected / T_max_sensor of Eq. 4-20 (x, y) or Eq. 4-21 (z).

    Parameters
    ----------
    amplitude_deg, frequency_hz : float or array
        Test-signal amplitude theta_max (deg) and frequency f (Hz).
    inertia_ub : float
        Upper bound on the moment of inertia (kg m^2).
    torque_max : float
        Sensor torque limit (N m).
    d_ub : float
        Upper bound on the centre-of-mass height above the sensor (m); x and y only.
    weight : float
        W_T, vehicle plus top plate (N); x and y only.
    axis : str
        ``x``, ``y`` or ``z``.
    """
    th = np.radians(amplitude_deg)
    t = th * (2 * math.pi * np.asarray(frequency_hz)) ** 2 * inertia_ub
    if axis != "z":
        t = t + d_ub * weight * np.sin(th)
    return np.asarray(t / torque_max)


def max_frequency(
    amplitude_deg: float,
    inertia_ub: float,
    torque_max: float,
    safety: float,
    d_ub: float = 0.0,
    weight: float = 0.0,
    axis: str = "x",
) -> float:
    """The largest frequency (Hz) admissible at ``amplitude_deg`` (Eq. 4-20/4-21 solved for f);
    0 if even a static tilt exceeds the limit.

    Parameters
    ----------
    amplitude_deg : float
        theta_max (deg).
    inertia_ub, torque_max, safety, d_ub, weight, axis
        As in :func:`torque_ratio`; ``safety`` is f_s (< 1).
    """
    th = math.radians(amplitude_deg)
    static = d_ub * weight * math.sin(th) if axis != "z" else 0.0
    room = safety * torque_max - static
    if room <= 0:
        return 0.0
    return math.sqrt(room / (th * inertia_ub)) / (2 * math.pi)


def admissible_grid(
    amplitudes_deg: np.ndarray,
    frequencies_hz: np.ndarray,
    inertia_ub: float,
    torque_max: float,
    safety: float,
    d_ub: float = 0.0,
    weight: float = 0.0,
    axis: str = "x",
) -> np.ndarray:
    """Boolean grid ``[amplitude, frequency]`` of the admissible pairs.

    Parameters
    ----------
    amplitudes_deg, frequencies_hz : array
        Grid axes.
    inertia_ub, torque_max, safety, d_ub, weight, axis
        As in :func:`max_frequency`.
    """
    a, f = np.meshgrid(amplitudes_deg, frequencies_hz, indexing="ij")
    return torque_ratio(a, f, inertia_ub, torque_max, d_ub, weight, axis) <= safety
