"""Atmospheric turbulence: the Dryden model of MIL-F-8785C at low altitude.

Atmospheric turbulence: the Dryden model of MIL-F-8785C at low altitude (an addition to the
reference, whose Section 3-10-2 leaves gusts to further research).

Intensities and scale lengths at height ``h`` (ft, clamped to 10..1000 ft; MIL-F-8785C
Section 3.7.2.3, the same as MIL-HDBK-1797's low-altitude model with its ``L_w = h/2``
convention folded in)::

    L_w = h,   L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    sigma_w = 0.1 W20,   sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4

``W20`` is the wind at 20 ft (6.1 m): the wind profile's own speed there (Eq. 3-54), or the
specification's light / moderate / severe 15 / 30 / 45 kt. The components lie along the mean
wind (u), across it (v) and down (w). One-sided temporal spectra at the convection speed ``V``::

    Phi_u(w) = sigma_u^2 2 L_u / (pi V) / (1 + (L_u w / V)^2)
    Phi_v(w) = sigma_v^2 L_v / (pi V) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2  (w alike)
    Phi_p(w) = sigma_w^2 / (V L_w) 0.8 (pi L_w / (4 b))^(1/3) / (1 + (4 b w / (pi V))^2)
    q_g = (s / V) / (1 + 4 b s / (pi V)) w_g,   r_g = -(s / V) / (1 + 3 b s / (pi V)) v_g

A hovering vehicle has no airspeed of its own, so the frozen turbulence is carried past it by
the mean wind: ``V`` is the speed relative to the mean wind, at least ``min_airspeed``. Each
filter is discretised exactly for the control step (the gust is held over the step), its
white noise drawn from the vehicle's own counter-based streams (:mod:`buoyland.core.streams`,
streams 40-45), so a result does not depend on batch, chunk or thread.

How the gusts act (:func:`buoyland.plant.dynamics.derivative`): the linear gust adds to the
air velocity of the structural drag (Eq. 3-29); the vertical and angular gusts change each
rotor's axial airflow, ``w_i = w_g + p_g y_i - q_g x_i`` in body axes, and with it the thrust
by the blade-element-momentum sensitivity of a hovering rotor at fixed pitch and speed
(Leishman, *Principles of Helicopter Aerodynamics*, 2nd ed., Sections 3-3 and 3-4)::

    dC_T / d lambda_c = -(sigma a / 4) / (1 + sigma a / (16 lambda_h)),  lambda_h = sqrt(C_T / 2)
    dT_i = dC_T / d lambda_c  rho A Omega_i R  w_i

With the thesis's rotor and ``sigma a = 0.57`` it is -0.093 N per m/s at hover, 7.6 % of the
hover thrust per m/s of vertical gust.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..core.streams import normal
from .environment import ned_velocity_p, wind_ned
from .layout import (
    P_GUST,
    P_GUST_CHI,
    P_NOISE_ID,
    P_NOISE_SEED,
    P_TURB,
    P_TURB_SPAN,
    P_TURB_VMIN,
    P_TURB_W20,
    P_WIND_H,
    P_WIND_HMIN,
    P_WIND_P,
    P_WIND_V,
)

__all__ = [
    "INTENSITY_W20",
    "NT",
    "STREAM",
    "dryden_scales",
    "inflow_factor",
    "dryden_psd",
    "gust_step",
]

FT = 0.3048
KT = 0.514444
#: W20 of MIL-F-8785C's low-altitude intensity levels (m/s)
INTENSITY_W20 = {"light": 15.0 * KT, "moderate": 30.0 * KT, "severe": 45.0 * KT}
#: filter states per vehicle: u; v (two); w (two); p; the q and r lags
NT = 8
#: first noise stream of the turbulence (six: u, v1, v2, w1, w2, p)
STREAM = 40


@njit(cache=True)
def dryden_scales(h: float, w20: float) -> tuple[float, float, float, float]:
    """``(sigma_u, sigma_w, L_u, L_w)`` (m/s, m) at height ``h`` (m) for the wind ``w20`` (m/s)
    at 20 ft; ``sigma_v = sigma_u`` and ``L_v = L_u``. Heights are clamped to 10..1000 ft,
    the low-altitude model's range."""
    hf = min(max(h / FT, 10.0), 1000.0)
    k = 0.177 + 0.000823 * hf
    sigma_w = 0.1 * w20
    return sigma_w / k**0.4, sigma_w, hf / k**1.2 * FT, hf * FT


def inflow_factor(solidity: float, lift_slope: float, ct: float, radius: float) -> float:
    """``(dC_T / d lambda_c) R`` (m): a rotor's thrust changes by this times ``rho A Omega w``
    for an axial airflow ``w`` (m/s, down through the disc positive) (module docstring)."""
    sa = solidity * lift_slope
    lam = math.sqrt(ct / 2.0)
    return -(sa / 4.0) / (1.0 + sa / (16.0 * lam)) * radius


def dryden_psd(
    component: str, omega: np.ndarray, sigma: float, length: float, v: float, span: float = 0.3
) -> np.ndarray:
    """One-sided temporal spectrum (unit^2 per rad/s) of a Dryden component at the angular
    frequencies ``omega``: ``u``, ``v``/``w`` (``sigma``, ``length`` of that component) or
    ``p`` (``sigma`` = sigma_w, ``length`` = L_w, ``span`` = b)."""
    om = np.asarray(omega, dtype=float)
    x = length * om / v
    if component == "u":
        return sigma**2 * 2.0 * length / (math.pi * v) / (1.0 + x**2)
    if component in ("v", "w"):
        return sigma**2 * length / (math.pi * v) * (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2
    if component == "p":
        k = 0.8 * (math.pi * length / (4.0 * span)) ** (1.0 / 3.0)
        return sigma**2 / (v * length) * k / (1.0 + (4.0 * span * om / (math.pi * v)) ** 2)
    raise ValueError(f"component: must be u, v, w or p, got {component!r}")


@njit(cache=True)
def _second_order(
    y: np.ndarray, j: int, sigma: float, tc: float, dt: float, n1: float, n2: float
) -> float:
    """Advance the two states ``y[j], y[j+1]`` of ``sigma sqrt(L/(pi V)) (1 + sqrt3 T s) /
    (1 + T s)^2`` (``T = L/V``) exactly over ``dt``; returns the output.

    States: y1' = -y1/T + c n, y2' = (y1 - y2)/T with c = sigma / sqrt(T); the output
    sqrt3 y1 + (1 - sqrt3) y2 has variance sigma^2 (the Lyapunov solution). The step is
    Phi = e^(-dt/T) [[1, 0], [dt/T, 1]] and the exact discrete noise covariance."""
    a = 1.0 / tc
    e = math.exp(-a * dt)
    e2 = e * e
    ad = a * dt
    c2 = sigma * sigma * a
    q11 = c2 * (1.0 - e2) / (2.0 * a)
    q12 = c2 * a * (1.0 - e2 * (1.0 + 2.0 * ad)) / (4.0 * a * a)
    q22 = c2 * (2.0 - e2 * (2.0 + 4.0 * ad + 4.0 * ad * ad)) / (8.0 * a)
    l11 = math.sqrt(q11)
    l21 = q12 / l11
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    y1, y2 = y[j], y[j + 1]
    y[j] = e * y1 + l11 * n1
    y[j + 1] = e * (y2 + ad * y1) + l21 * n1 + l22 * n2
    return math.sqrt(3.0) * y[j] + (1.0 - math.sqrt(3.0)) * y[j + 1]


@njit(parallel=True, cache=True)
def gust_step(x: np.ndarray, params: np.ndarray, state: np.ndarray, step: int, dt: float) -> None:
    """Advance the Dryden filters of every vehicle with turbulence by one control step and
    write the gust held over the step into its parameter row (``P_GUST``: North, East, Down
    m/s; p, q, r rad/s about the wind axes).

    Parameters
    ----------
    x : (N, NX) array
        Plant states (height and velocity set the scales and the convection speed).
    params : (N, NP) array
        Plant rows; rows with ``P_TURB == 0`` are left alone.
    state : (N, NT) array
        Filter states, updated.
    step : int
        Control step (the noise counter).
    dt : float
        Control step (s).
    """
    for n in prange(x.shape[0]):
        p = params[n]
        if p[P_TURB] == 0.0:
            continue
        s = x[n]
        h = -s[2]
        w20 = p[P_TURB_W20]
        if w20 < 0.0:  # the wind profile's speed at 20 ft (Eq. 3-54)
            w20 = 0.0
            if p[P_WIND_V] != 0.0:
                w20 = p[P_WIND_V] * (max(6.096, p[P_WIND_HMIN]) / p[P_WIND_H]) ** p[P_WIND_P]
        sig_u, sig_w, len_u, len_w = dryden_scales(h, w20)
        # convection speed: the vehicle's speed relative to the mean wind (NED)
        vn, ve, vd = ned_velocity_p(s)
        wn, we = wind_ned(h, p)
        vc = max(math.sqrt((vn - wn) ** 2 + (ve - we) ** 2 + vd * vd), p[P_TURB_VMIN])
        seed, vid = int(p[P_NOISE_SEED]), int(p[P_NOISE_ID])
        y = state[n]
        if sig_w == 0.0:
            for j in range(NT):
                y[j] = 0.0
            for j in range(6):
                p[P_GUST + j] = 0.0
            continue
        # u: first order, exact (an Ornstein-Uhlenbeck process of variance sigma_u^2)
        e = math.exp(-dt * vc / len_u)
        y[0] = e * y[0] + sig_u * math.sqrt(1.0 - e * e) * normal(seed, vid, STREAM, step)
        ug = y[0]
        n1, n2 = normal(seed, vid, STREAM + 1, step), normal(seed, vid, STREAM + 2, step)
        vg = _second_order(y, 1, sig_u, len_u / vc, dt, n1, n2)
        n1, n2 = normal(seed, vid, STREAM + 3, step), normal(seed, vid, STREAM + 4, step)
        wg = _second_order(y, 3, sig_w, len_w / vc, dt, n1, n2)
        b = p[P_TURB_SPAN]
        tp = 4.0 * b / (math.pi * vc)
        var_p = (
            sig_w * sig_w / (vc * len_w) * 0.8 * (math.pi * len_w / (4.0 * b)) ** (1.0 / 3.0)
            * math.pi / (2.0 * tp)
        )  # fmt: skip
        e = math.exp(-dt / tp)
        y[5] = e * y[5] + math.sqrt(var_p * (1.0 - e * e)) * normal(seed, vid, STREAM + 5, step)
        # q, r: the filtered derivatives (s/V)/(1 + T s) of w_g and -v_g, the lag states held
        tq, tr = 4.0 * b / (math.pi * vc), 3.0 * b / (math.pi * vc)
        lag_q = wg + (y[6] - wg) * math.exp(-dt / tq)
        lag_r = vg + (y[7] - vg) * math.exp(-dt / tr)
        y[6], y[7] = lag_q, lag_r
        qg = (wg - lag_q) / (vc * tq)
        rg = -(vg - lag_r) / (vc * tr)
        chi = p[P_GUST_CHI]
        cc, sc = math.cos(chi), math.sin(chi)
        p[P_GUST] = cc * ug - sc * vg
        p[P_GUST + 1] = sc * ug + cc * vg
        p[P_GUST + 2] = wg
        p[P_GUST + 3] = y[5]
        p[P_GUST + 4] = qg
        p[P_GUST + 5] = rg
