"""The environment at sea: ISA atmosphere, gravity, power-law wind, heaving platform.

Heights ``h`` are metres above mean sea level (``h = -z`` in NED). All functions are numba
kernels, callable from Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.frames import body_to_ned
from .layout import (
    MAX_WAVES,
    P_DECK_TILT,
    P_G0,
    P_LAPSE,
    P_NWAVES,
    P_PH_C,
    P_PH_LEFT,
    P_PH_S,
    P_PH_T,
    P_PLAT_E,
    P_PLAT_H,
    P_PLAT_N,
    P_PLAT_R,
    P_RGAS,
    P_RHO0,
    P_ROT_C,
    P_ROT_H,
    P_ROT_S,
    P_SLOPE_COS,
    P_SLOPE_SIN,
    P_TISA,
    P_TMSL,
    P_WAVE_COS,
    P_WAVE_SIN,
    P_WAVES,
    P_WIND_COS,
    P_WIND_H,
    P_WIND_HMIN,
    P_WIND_P,
    P_WIND_SIN,
    P_WIND_V,
)

__all__ = [
    "deck_slope_p",
    "ned_velocity_p",
    "surface_below",
    "deck_plane_p",
    "deck_planes_p",
    "deck_plane_now",
    "PHASE_CARRY",
    "surface_on",
    "surface_from",
    "over_deck_p",
    "NO_PLANE",
    "isa_density",
    "gravity",
    "wind_ned",
    "platform_height",
    "platform_rate",
    "density_at",
    "density_near",
    "wind_near",
    "wind_series",
    "WIND_SERIES_RANGE",
    "density_series",
    "DENSITY_SERIES_RANGE",
    "platform_height_p",
    "platform_rate_p",
]


@njit(cache=True)
def isa_density(
    h: float, t_msl: float, rho0: float, t_isa: float, lapse: float, r_gas: float, g0: float
) -> float:
    """Eq. 3-51: air density (kg/m^3) at height ``h`` (m) for an MSL temperature ``t_msl`` (K).

    The reference fixes rho0 = 1.225 kg/m^3 at T0 = 288.15 K. With another MSL temperature
    (sampled in Monte-Carlo) the MSL density follows the ideal-gas law at the standard MSL
    pressure, rho_msl = rho0 T0 / T_msl, and Eq. 3-51 is applied with T_msl as T0.
    """
    rho_msl = rho0 * t_isa / t_msl
    return rho_msl * (1.0 + lapse * h / t_msl) ** (-g0 / (r_gas * lapse) - 1.0)


#: the largest relative change of Eq. 3-51's base, ``lapse (h - h0) / (T_msl + lapse h0)``,
#: that :func:`density_series` takes: its first left-out term is then below 2e-16 of the
#: density (a height change of 4.4 m; an RK4 stage moves a vehicle a few centimetres)
DENSITY_SERIES_RANGE = 1.0e-4


@njit(cache=True, inline="always")
def density_series(
    h: float, h0: float, rho_h0: float, t_msl: float, lapse: float, r_gas: float, g0: float
) -> tuple[float, bool]:
    """Eq. 3-51 at height ``h`` from its value ``rho_h0`` at a nearby height ``h0``: the power
    law ``(1 + eps)^n`` of the base's relative change ``eps`` by its Taylor series to the third
    order, and whether ``eps`` is within :data:`DENSITY_SERIES_RANGE` (where the series is the
    power law's to rounding: the fourth-order term, ``n (n-1) (n-2) (n-3) / 24 eps^4`` with
    ``n = 4.26``, is 1.6 eps^4). Only arithmetic, so a loop over vehicles runs it several at a
    time; the caller takes :func:`isa_density` where it is not within range."""
    n = -g0 / (r_gas * lapse) - 1.0
    eps = lapse * (h - h0) / (t_msl + lapse * h0)
    c2 = 0.5 * n * (n - 1.0)
    c3 = c2 * (n - 2.0) / 3.0
    rho = rho_h0 * (1.0 + eps * (n + eps * (c2 + eps * c3)))
    return rho, abs(eps) <= DENSITY_SERIES_RANGE


@njit(cache=True)
def density_near(h: float, h0: float, rho_h0: float, p: np.ndarray) -> float:
    """Eq. 3-51 for parameter row ``p`` at height ``h``, from its value ``rho_h0`` at ``h0``
    (:func:`density_series`, or the power law where ``h`` is not near ``h0``)."""
    rho, near = density_series(h, h0, rho_h0, p[P_TMSL], p[P_LAPSE], p[P_RGAS], p[P_G0])
    return rho if near else density_at(h, p)


@njit(cache=True, inline="always")
def gravity(h: float, g0: float, earth_radius: float) -> float:
    """Eq. 3-53: magnitude of gravity (m/s^2) at height ``h`` (m)."""
    k = earth_radius / (earth_radius + h)
    return g0 * k * k


@njit(cache=True)
def wind_ned(h: float, p: np.ndarray) -> tuple[float, float]:
    """Eq. 3-54: the (North, East) air velocity (m/s) at height ``h`` for parameter row ``p``.

    ``P_WIND_DIR`` is the meteorological direction the wind blows *from*, clockwise from
    North (its cosine and sine are in the row); heights below ``P_WIND_HMIN`` use the speed
    there (the law goes to zero at h=0).
    """
    v_ref = p[P_WIND_V]
    if v_ref == 0.0:
        return 0.0, 0.0
    hh = max(h, p[P_WIND_HMIN])
    speed = v_ref * (hh / p[P_WIND_H]) ** p[P_WIND_P]
    return -speed * p[P_WIND_COS], -speed * p[P_WIND_SIN]


#: the largest relative change of the wind law's height, ``(h - h0) / h0`` (each clipped at
#: ``P_WIND_HMIN``), that :func:`wind_series` takes: its first left-out term, ``C(n, 9) d^9``
#: with ``|C(n, 9)| < 0.014`` for exponents ``n`` up to 1 (0.1 over open sea), is then below
#: 2e-20 of the speed (a change of 1 cm at 1 m: an RK4 stage at 1 m/s moves a vehicle 5 mm)
WIND_SERIES_RANGE = 1.0e-2


@njit(cache=True, inline="always")
def wind_series(
    h: float, h0: float, wn0: float, we0: float, h_min: float, exponent: float
) -> tuple[float, float, bool]:
    """Eq. 3-54 at height ``h`` from its (North, East) value ``wn0, we0`` at a nearby height
    ``h0`` (:func:`wind_ned`'s): the power law ``(1 + d)^n`` of the clipped height's relative
    change ``d`` by its Taylor series to the eighth order, and whether it is the power law's
    to rounding: ``d`` within :data:`WIND_SERIES_RANGE` and ``n`` at most 1, or no wind at
    all. Only arithmetic (the terms written out: a loop over them would keep the compiler
    from widening a loop over vehicles), so a loop over vehicles runs it several at a time;
    the caller takes :func:`wind_ned` where it is not the power law's."""
    hh = max(h, h_min)
    hh0 = max(h0, h_min)
    d = (hh - hh0) / hh0 if hh0 > 0.0 else math.inf
    c1 = exponent
    c2 = c1 * (exponent - 1.0) / 2.0
    c3 = c2 * (exponent - 2.0) / 3.0
    c4 = c3 * (exponent - 3.0) / 4.0
    c5 = c4 * (exponent - 4.0) / 5.0
    c6 = c5 * (exponent - 5.0) / 6.0
    c7 = c6 * (exponent - 6.0) / 7.0
    c8 = c7 * (exponent - 7.0) / 8.0
    f = c6 + d * (c7 + d * c8)
    f = 1.0 + d * (c1 + d * (c2 + d * (c3 + d * (c4 + d * (c5 + d * f)))))
    calm = (wn0 == 0.0) & (we0 == 0.0)  # no wind at any height (and d may not be finite)
    wn = wn0 if calm else wn0 * f
    we = we0 if calm else we0 * f
    return wn, we, ((abs(d) <= WIND_SERIES_RANGE) & (exponent <= 1.0)) | calm


@njit(cache=True)
def wind_near(
    h: float, h0: float, wn0: float, we0: float, p: np.ndarray
) -> tuple[float, float]:  # fmt: skip
    """Eq. 3-54 for parameter row ``p`` at height ``h``, from its value at ``h0``
    (:func:`wind_series`, or :func:`wind_ned` where ``h`` is not near ``h0``)."""
    wn, we, near = wind_series(h, h0, wn0, we0, p[P_WIND_HMIN], p[P_WIND_P])
    if near:
        return wn, we
    return wind_ned(h, p)


@njit(cache=True)
def platform_height_p(t: float, p: np.ndarray) -> float:
    """Eq. 3-55: deck height above MSL (m) at time ``t``, sum of the parameter row's waves."""
    h = p[P_PLAT_H]
    for k in range(int(p[P_NWAVES])):
        a = p[P_WAVES + 3 * k]
        if a != 0.0:
            h += a * math.cos(p[P_WAVES + 3 * k + 1] * t + p[P_WAVES + 3 * k + 2])
    return h


@njit(cache=True)
def platform_rate_p(t: float, p: np.ndarray) -> float:
    """Time derivative of Eq. 3-55 (m/s, positive up)."""
    v = 0.0
    for k in range(int(p[P_NWAVES])):
        a = p[P_WAVES + 3 * k]
        if a != 0.0:
            w = p[P_WAVES + 3 * k + 1]
            v -= a * w * math.sin(w * t + p[P_WAVES + 3 * k + 2])
    return v


@njit(cache=True)
def ned_velocity_p(x: np.ndarray) -> tuple[float, float, float]:
    """The NED velocity (m/s) of plant state ``x``: its body velocity through T^BN (Eq. 3-4)."""
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    cp, sp = math.cos(x[8]), math.sin(x[8])
    u, v, w = x[3], x[4], x[5]
    return body_to_ned(cf, sf, ct, st, cp, sp, u, v, w)


@njit(cache=True)
def deck_slope_p(t: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """The deck's slope (dh/dN, dh/dE, -) and its rate (1/s) at time ``t``: zero unless the
    deck follows the waves (``P_DECK_TILT``).

    Each heave component is a long-crested deep-water wave travelling toward ``P_WAVE_DIR``,
    ``a cos(w t - k s + phase)`` with ``k = w^2 / g`` along the travel ``s``: at the deck
    centre its elevation is the heave term of Eq. 3-55 and its slope ``a k sin(w t + phase)``.
    The buoy follows that slope through ``H(w) = 1 / (1 - r^2 + 2 j zeta r)``, ``r = w / w_n``
    (a second-order roll/pitch response; :class:`buoyland.config.DeckMotion`): the term
    ``g sin(w t + phase - lag)``, ``g = a k |H(w)|`` and ``lag = arg H(w)``, is summed as
    ``g cos(lag) sin(.) - g sin(lag) cos(.)`` of the heave's own angle, the two coefficients
    constants of the row (:func:`buoyland.plant.params.wave_slope_terms`): one sine and one
    cosine a component."""
    if p[P_DECK_TILT] == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    slope = 0.0
    rate = 0.0
    for k in range(int(p[P_NWAVES])):
        if p[P_WAVES + 3 * k] == 0.0:
            continue
        w = p[P_WAVES + 3 * k + 1]
        arg = w * t + p[P_WAVES + 3 * k + 2]
        c, s = math.cos(arg), math.sin(arg)
        cs, cc = p[P_SLOPE_SIN + k], p[P_SLOPE_COS + k]
        slope += cs * s + cc * c
        rate += w * (cs * c - cc * s)
    cb, sb = p[P_WAVE_COS], p[P_WAVE_SIN]
    return slope * cb, slope * sb, rate * cb, rate * sb


#: no deck plane given (:func:`surface_from`): the surface is evaluated where it is needed
NO_PLANE = (math.nan, 0.0, 0.0)


@njit(cache=True)
def deck_plane_p(t: float, p: np.ndarray) -> tuple[float, float, float]:
    """The deck's plane at time ``t``: its centre's height above MSL (Eq. 3-55) and its
    slope (dh/dN, dh/dE; zero unless the deck follows the waves). A function of time only,
    so an integrator can evaluate it once for every stage that shares a time."""
    if p[P_DECK_TILT] == 0.0:
        return platform_height_p(t, p), 0.0, 0.0
    h = p[P_PLAT_H]  # the heave and the slope from each component's one cosine and sine
    slope = 0.0
    for k in range(int(p[P_NWAVES])):
        a = p[P_WAVES + 3 * k]
        if a != 0.0:
            arg = p[P_WAVES + 3 * k + 1] * t + p[P_WAVES + 3 * k + 2]
            c = math.cos(arg)
            h += a * c
            slope += p[P_SLOPE_SIN + k] * math.sin(arg) + p[P_SLOPE_COS + k] * c
    return h, slope * p[P_WAVE_COS], slope * p[P_WAVE_SIN]


#: RK4 steps that take a component's angle carried by rotations from the last step's end
#: (:func:`deck_planes_p`) before one evaluates it afresh: each rotation rounds its cosine
#: and sine by about one unit in the last place, so that the carried ones stay within a few
#: hundred units of the evaluated ones, 4e-14 (``tests/plant/test_world.py``)
PHASE_CARRY = 100
#: how near (s, relative to 1 + |t|) a time must be to a slot's to take its carried angles: the
#: rounding between a step's end and the next step's start, not a different time
PHASE_MATCH = 1e-12


@njit(cache=True, inline="always")
def _phase_slot(t: float, p: np.ndarray) -> int:
    """The slot of the row's carried angles (``P_PH_*``) that holds time ``t``, or -1."""
    tol = PHASE_MATCH * (1.0 + abs(t))
    for i in range(2):
        if p[P_PH_LEFT + i] > 0.0 and abs(t - p[P_PH_T + i]) <= tol:
            return i
    return -1


@njit(cache=True)
def deck_planes_p(
    t: float, h: float, p: np.ndarray
) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
    """The deck's planes (:func:`deck_plane_p`) at an RK4 step's times ``t``, ``t + h / 2``
    and ``t + h``, with no cosine or sine at most steps: each component's angle at ``t`` is
    the one the last step carried to its end (a slot of ``P_PH_*``), or evaluated where no
    slot holds ``t`` (the first step, a vehicle just come over the deck) and after
    :data:`PHASE_CARRY` steps carried; it is turned by ``w h / 2`` twice with the rotation
    kept in the row (``P_ROT_*``, filled at the first step of length ``h``), and the angle at
    ``t + h`` goes to the other slot, so that a step taken again from ``t`` (a touchdown's)
    finds the same angles. The planes are :func:`deck_plane_p`'s to rounding (within 4e-14
    of the terms' sizes: ``tests/plant/test_world.py``). ``h`` not positive:
    :func:`deck_plane_p`'s own."""
    if not h > 0.0:
        return deck_plane_p(t, p), deck_plane_p(t + 0.5 * h, p), deck_plane_p(t + h, p)
    n = int(p[P_NWAVES])
    half = 0.5 * h
    if p[P_ROT_H] != half:
        for k in range(n):
            p[P_ROT_C + k] = math.cos(p[P_WAVES + 3 * k + 1] * half)
            p[P_ROT_S + k] = math.sin(p[P_WAVES + 3 * k + 1] * half)
        p[P_ROT_H] = half
    slot = _phase_slot(t, p)
    new = 1 - slot if slot >= 0 else 0
    held, put = max(slot, 0) * MAX_WAVES, new * MAX_WAVES
    h0 = h1 = h2 = p[P_PLAT_H]
    s0 = s1 = s2 = 0.0
    for k in range(n):
        a = p[P_WAVES + 3 * k]
        if a == 0.0:
            continue
        if slot >= 0:
            c0, n0 = p[P_PH_C + held + k], p[P_PH_S + held + k]
        else:
            arg = p[P_WAVES + 3 * k + 1] * t + p[P_WAVES + 3 * k + 2]
            c0, n0 = math.cos(arg), math.sin(arg)
        rc, rs = p[P_ROT_C + k], p[P_ROT_S + k]
        c1, n1 = c0 * rc - n0 * rs, n0 * rc + c0 * rs
        c2, n2 = c1 * rc - n1 * rs, n1 * rc + c1 * rs
        p[P_PH_C + put + k], p[P_PH_S + put + k] = c2, n2
        ss, sc = p[P_SLOPE_SIN + k], p[P_SLOPE_COS + k]
        h0 += a * c0
        h1 += a * c1
        h2 += a * c2
        s0 += ss * n0 + sc * c0
        s1 += ss * n1 + sc * c1
        s2 += ss * n2 + sc * c2
    p[P_PH_T + new] = t + h
    p[P_PH_LEFT + new] = p[P_PH_LEFT + slot] - 1.0 if slot >= 0 else float(PHASE_CARRY)
    if p[P_DECK_TILT] == 0.0:  # a deck that heaves alone (Section 8-1's three cosines)
        return (h0, 0.0, 0.0), (h1, 0.0, 0.0), (h2, 0.0, 0.0)
    cb, sb = p[P_WAVE_COS], p[P_WAVE_SIN]
    return (h0, s0 * cb, s0 * sb), (h1, s1 * cb, s1 * sb), (h2, s2 * cb, s2 * sb)


@njit(cache=True)
def deck_plane_now(t: float, p: np.ndarray) -> tuple[float, float, float]:
    """:func:`deck_plane_p` from the angles the plant's last step carried to ``t``
    (:func:`deck_planes_p`) where the row holds them (a vehicle over the deck, sensed at the
    step's end), evaluated where it does not: the same plane to rounding, without a cosine
    or sine a component. The row is only read."""
    slot = _phase_slot(t, p)
    if slot < 0:
        return deck_plane_p(t, p)
    held = slot * MAX_WAVES
    h = p[P_PLAT_H]
    slope = 0.0
    for k in range(int(p[P_NWAVES])):
        a = p[P_WAVES + 3 * k]
        if a != 0.0:
            c = p[P_PH_C + held + k]
            h += a * c
            slope += p[P_SLOPE_SIN + k] * p[P_PH_S + held + k] + p[P_SLOPE_COS + k] * c
    if p[P_DECK_TILT] == 0.0:
        return h, 0.0, 0.0
    return h, slope * p[P_WAVE_COS], slope * p[P_WAVE_SIN]


@njit(cache=True)
def surface_on(
    north: float, east: float, p: np.ndarray, plane: tuple[float, float, float]
) -> tuple[float, bool]:
    """:func:`surface_below` with the deck's ``plane`` (:func:`deck_plane_p`) of its time."""
    dn = north - p[P_PLAT_N]
    de = east - p[P_PLAT_E]
    if dn * dn + de * de <= p[P_PLAT_R] * p[P_PLAT_R]:
        h = plane[0]
        if p[P_DECK_TILT] != 0.0:
            h += plane[1] * dn + plane[2] * de
        return h, True
    return 0.0, False


@njit(cache=True)
def over_deck_p(north: float, east: float, p: np.ndarray) -> bool:
    """Whether (north, east) is over the deck (within its radius of the centre)."""
    dn = north - p[P_PLAT_N]
    de = east - p[P_PLAT_E]
    return dn * dn + de * de <= p[P_PLAT_R] * p[P_PLAT_R]


@njit(cache=True)
def surface_from(
    t: float, north: float, east: float, p: np.ndarray, plane: tuple[float, float, float]
) -> tuple[float, bool]:
    """:func:`surface_below` at time ``t``, from the deck's ``plane`` of that time when one
    is given, else (:data:`NO_PLANE`) evaluated here: the same numbers either way."""
    if math.isnan(plane[0]):
        return surface_below(t, north, east, p)
    return surface_on(north, east, p, plane)


@njit(cache=True)
def surface_below(t: float, north: float, east: float, p: np.ndarray) -> tuple[float, bool]:
    """Height above MSL of the surface under (north, east): the deck (a plane through its
    heaving centre, tilted when it follows the waves), or the sea at MSL."""
    if over_deck_p(north, east, p):
        return surface_on(north, east, p, deck_plane_p(t, p))
    return 0.0, False


@njit(cache=True)
def density_at(h: float, p: np.ndarray) -> float:
    """Eq. 3-51 for parameter row ``p``."""
    return isa_density(h, p[P_TMSL], p[P_RHO0], p[P_TISA], p[P_LAPSE], p[P_RGAS], p[P_G0])


def _wave_columns(params: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows' heave components (amplitude, angular frequency, phase), ``(N, K)`` each: the
    first ``K`` of the ``MAX_WAVES`` slots, ``K`` a multiple of 8 that holds every nonzero
    amplitude. NumPy's pairwise sum adds a row's terms in eight running sums, so the slots
    left out (zero terms) would only have added exact zeros to them: the sums are those over
    all ``MAX_WAVES`` slots to the bit, at an eighth of the work for Section 8-1's three."""
    waves = params[:, P_WAVES : P_WAVES + 3 * MAX_WAVES].reshape(-1, MAX_WAVES, 3)
    used = np.flatnonzero(np.any(waves[..., 0] != 0.0, axis=0))
    top = int(used[-1]) + 1 if used.size else 0  # slots up to the last nonzero amplitude
    k = max(8, 8 * math.ceil(top / 8))
    waves = waves[:, : min(k, MAX_WAVES)]
    return waves[..., 0], waves[..., 1], waves[..., 2]


def platform_height(t: np.ndarray | float, params: np.ndarray) -> np.ndarray:
    """Vectorised Eq. 3-55: deck height (m) at times ``t`` for each parameter row.

    ``params`` is ``(N, NP)``; the result has shape ``(N,)`` for scalar ``t`` or
    ``(len(t), N)`` for an array of times.
    """
    t_arr = np.asarray(t, dtype=float)
    amp, omega, phase = _wave_columns(params)
    tt = t_arr[..., None, None]
    return params[:, P_PLAT_H] + np.sum(amp * np.cos(omega * tt + phase), axis=-1)


def platform_rate(t: np.ndarray | float, params: np.ndarray) -> np.ndarray:
    """Vectorised time derivative of Eq. 3-55 (m/s, positive up)."""
    t_arr = np.asarray(t, dtype=float)
    amp, omega, phase = _wave_columns(params)
    tt = t_arr[..., None, None]
    return -np.sum(amp * omega * np.sin(omega * tt + phase), axis=-1)
