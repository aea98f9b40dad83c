"""Command filters (Appendix D): first and second order, with magnitude and rate limits.

They give the filtered signal and its time derivative, and serve as reference generators and
as the source of the desired signals' derivatives in command-filtered backstepping (Farrell et
al. 2009, cited in Section 7-1-4).

* First order, Eq. D-1/D-2: ``x_dot = sat_R((sat_M(x0) - x) / tau)``.
* Second order, Eq. D-3/D-4, in Farrell's limited form::

      x1_dot = x2
      x2_dot = 2 zeta wn (sat_R(wn / (2 zeta) (sat_M(x0) - x1)) - x2)

  which, without limits, is exactly ``x'' = -2 zeta wn x' + wn^2 (x0 - x)`` (Eq. D-4): a
  rate limit R bounds the output rate, a magnitude limit M the output.

The first-order filter without a rate limit uses the exact solution over the step; otherwise
the kernels integrate one control step with RK4 sub-steps short enough (``wn h <= 0.1`` or
``h / tau <= 0.1``) that the step response matches the continuous transfer function to about
1e-6 of the step. Limits of ``inf`` mean no limit. The magnitude limit is hard: the output is
also held inside it (an underdamped filter would otherwise overshoot it by its step overshoot).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "first_order_step",
    "second_order_step",
    "near",
    "FirstOrderFilter",
    "SecondOrderFilter",
]


@njit(cache=True)
def _sat(x: float, lim: float) -> float:
    return min(max(x, -lim), lim)


@njit(cache=True)
def near(x: float, centre: float, half: float) -> float:
    """``x`` held within ``half`` of ``centre`` (the attitude band of the deck matching)."""
    return min(max(x, centre - half), centre + half)


#: a filter state below this in magnitude is zero: a state that decays towards a zero command
#: otherwise goes subnormal (about 1e-322 after 20 s of held yaw) and every operation on it
#: takes the slow path, tripling the backstepping kernel's time (measured in
#: docs/design.md). No physical signal of this vehicle comes within 190 decades of it.
TINY = 1e-200


@njit(cache=True)
def _flush(v: float) -> float:
    return 0.0 if abs(v) < TINY else v


@njit(cache=True)
def first_order_step(
    x: float, x0: float, tau: float, dt: float, mag: float, rate: float
) -> tuple[float, float]:
    """Advance the first-order filter (Eq. D-2) by ``dt``; returns (x, x_dot) at the end.

    Parameters
    ----------
    x : float
        Filter state (the filtered signal).
    x0 : float
        Raw command, held over the step.
    tau : float
        Time constant (s).
    dt : float
        Step (s).
    mag, rate : float
        Magnitude and rate limits (``inf`` for none).
    """
    target = _sat(x0, mag)
    if rate == math.inf:  # linear: the exact solution of Eq. D-2 over the step
        x = _flush(target + (x - target) * math.exp(-dt / tau))
        return x, _flush((target - x) / tau)
    n = max(1, int(math.ceil(dt / (0.1 * tau))))
    h = dt / n
    for _ in range(n):
        k1 = _sat((target - x) / tau, rate)
        k2 = _sat((target - (x + 0.5 * h * k1)) / tau, rate)
        k3 = _sat((target - (x + 0.5 * h * k2)) / tau, rate)
        k4 = _sat((target - (x + h * k3)) / tau, rate)
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    x = _flush(x)
    return x, _flush(_sat((target - x) / tau, rate))


@njit(cache=True, inline="always")
def first_order_decay(x: float, x0: float, decay: float, tau: float) -> tuple[float, float]:
    """:func:`first_order_step` without limits, given ``decay = exp(-dt / tau)``: a caller
    that steps several filters of one time constant takes the exponential once (the same
    numbers, to the bit). Returns (x, x_dot) at the end of the step."""
    target = _sat(x0, math.inf)
    x = _flush(target + (x - target) * decay)
    return x, _flush((target - x) / tau)


@njit(cache=True)
def _f2(x1: float, x2: float, target: float, g1: float, g2: float, rate: float) -> float:
    """Eq. D-4's rate of ``x2``, with its gains ``g1 = 2 zeta wn`` and ``g2 = wn / 2 zeta``
    taken once by the caller."""
    return g1 * (_sat(g2 * (target - x1), rate) - x2)


@njit(cache=True)
def second_order_step(
    x1: float, x2: float, x0: float, wn: float, zeta: float, dt: float, mag: float, rate: float
) -> tuple[float, float, float]:
    """Advance the second-order filter (Eq. D-4) by ``dt``.

    Returns the filtered signal, its first and its second derivative at the end of the step.

    Parameters
    ----------
    x1, x2 : float
        Filter state: the filtered signal and its rate.
    x0 : float
        Raw command, held over the step.
    wn, zeta : float
        Natural frequency (rad/s) and damping ratio.
    dt : float
        Step (s).
    mag, rate : float
        Magnitude and rate limits (``inf`` for none).
    """
    target = _sat(x0, mag)
    n = max(1, int(math.ceil(dt * wn / 0.1)))
    h = dt / n
    h6 = h / 6.0
    g1 = 2.0 * zeta * wn
    g2 = wn / (2.0 * zeta)
    for _ in range(n):
        a1 = x2
        b1 = _f2(x1, x2, target, g1, g2, rate)
        a2 = x2 + 0.5 * h * b1
        b2 = _f2(x1 + 0.5 * h * a1, a2, target, g1, g2, rate)
        a3 = x2 + 0.5 * h * b2
        b3 = _f2(x1 + 0.5 * h * a2, a3, target, g1, g2, rate)
        a4 = x2 + h * b3
        b4 = _f2(x1 + h * a3, a4, target, g1, g2, rate)
        x1 += h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        x2 += h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        if abs(x1) > mag:
            x1 = mag if x1 > 0 else -mag
            if x1 * x2 > 0.0:
                x2 = 0.0
    x1, x2 = _flush(x1), _flush(x2)
    return x1, x2, _flush(_f2(x1, x2, target, g1, g2, rate))


class FirstOrderFilter:
    """A vector of first-order command filters (Eq. D-1) for use from Python.

    Parameters
    ----------
    tau : float
        Time constant (s).
    initial : array_like
        Initial output, which also fixes the shape.
    magnitude, rate : float
        Limits (``inf`` for none).
    """

    def __init__(
        self,
        tau: float,
        initial: np.ndarray | float,
        magnitude: float = math.inf,
        rate: float = math.inf,
    ) -> None:
        if not tau > 0:
            raise ValueError("tau must be > 0")
        self.tau, self.magnitude, self.rate = tau, magnitude, rate
        self.x = np.array(initial, dtype=float, ndmin=1)
        self.xdot = np.zeros_like(self.x)

    def step(self, command: np.ndarray | float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance by ``dt`` with ``command`` held; returns (output, its derivative)."""
        cmd = np.broadcast_to(np.asarray(command, dtype=float), self.x.shape)
        for i in range(self.x.size):
            self.x[i], self.xdot[i] = first_order_step(
                self.x[i], cmd[i], self.tau, dt, self.magnitude, self.rate
            )
        return self.x.copy(), self.xdot.copy()


class SecondOrderFilter:
    """A vector of second-order command filters (Eq. D-3) for use from Python.

    Parameters
    ----------
    wn : float
        Natural frequency (rad/s).
    zeta : float
        Damping ratio.
    initial : array_like
        Initial output, which also fixes the shape.
    magnitude, rate : float
        Limits on the output and its rate (``inf`` for none).
    """

    def __init__(
        self,
        wn: float,
        zeta: float,
        initial: np.ndarray | float,
        magnitude: float = math.inf,
        rate: float = math.inf,
    ) -> None:
        if not (wn > 0 and zeta > 0):
            raise ValueError("wn and zeta must be > 0")
        self.wn, self.zeta, self.magnitude, self.rate = wn, zeta, magnitude, rate
        self.x = np.array(initial, dtype=float, ndmin=1)
        self.xdot = np.zeros_like(self.x)
        self.xddot = np.zeros_like(self.x)

    def step(
        self, command: np.ndarray | float, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance by ``dt``; returns (output, first derivative, second derivative)."""
        cmd = np.broadcast_to(np.asarray(command, dtype=float), self.x.shape)
        for i in range(self.x.size):
            self.x[i], self.xdot[i], self.xddot[i] = second_order_step(
                self.x[i], self.xdot[i], cmd[i], self.wn, self.zeta, dt, self.magnitude, self.rate
            )
        return self.x.copy(), self.xdot.copy(), self.xddot.copy()
