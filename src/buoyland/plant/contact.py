"""Touchdown contact: four landing-gear feet on the deck, spring-damper with friction.

Touchdown contact: four landing-gear feet on the deck (an addition to the reference, whose
touchdown is the underside crossing the deck; :class:`buoyland.config.LandingGear`).

The feet sit ``gear_height`` below the centre of mass, under the rotor arms at ``foot_radius``
from the centre. Where a foot is below the surface beneath it (the deck plane, tilted when the
deck follows the waves) it feels a Kelvin-Voigt normal force along the deck's normal and a
regularised Coulomb friction::

    F_n = max(0, k d + c d_dot),   F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_eps^2)

``d`` the penetration along the normal, ``v_t`` the foot's velocity along the deck relative
to the deck's own (heave and tilt rates; the deck does not move sideways), ``v_eps`` = 0.05
m/s (below it the friction is viscous: a vehicle at rest on a deck tilted 5 deg creeps at
about 1 cm/s). The force acts at the foot, so it also makes a moment.

At the first contact the motors are cut (a land detector disarming them) and the run goes on
for ``settle_time``; the outcome (:func:`contact_phase`) is ``TIPPED`` when the tilt from the
deck passes 60 deg, ``SLID`` when the centre of mass leaves the deck, ``BOUNCED`` when all
four feet rose more than 5 cm off the deck after the first contact, and ``LANDED`` otherwise.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .environment import NO_PLANE, deck_slope_p, platform_rate_p, surface_from
from .layout import (
    P_DECK_TOP,
    P_FOOT_C,
    P_FOOT_K,
    P_FOOT_MU,
    P_FOOT_R,
    P_GEAR,
    P_LIFT,
    P_PLAT_E,
    P_PLAT_N,
    P_PLAT_R,
    P_SETTLE,
)
from .rotors import ROTOR_X, ROTOR_Y

__all__ = [
    "V_EPS",
    "TIP_LIMIT",
    "BOUNCE_HEIGHT",
    "out_of_reach",
    "feet_clearance",
    "feet_clearance_on",
    "contact_wrench",
    "contact_wrench_on",
    "deck_tilt",
    "judge_contact",
    "judge_contact_on",
]

V_EPS = 0.05
TIP_LIMIT = math.radians(60.0)
BOUNCE_HEIGHT = 0.05


@njit(cache=True)
def _foot(x: np.ndarray, i: int, p: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Foot ``i``'s body position (bx, by, bz) and NED position."""
    bx, by, bz = ROTOR_X[i] * p[P_FOOT_R], ROTOR_Y[i] * p[P_FOOT_R], p[P_GEAR]
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    cp, sp = math.cos(x[8]), math.sin(x[8])
    rn = x[0] + cp * ct * bx + (cp * st * sf - sp * cf) * by + (cp * st * cf + sp * sf) * bz
    re = x[1] + sp * ct * bx + (sp * st * sf + cp * cf) * by + (sp * st * cf - cp * sf) * bz
    rd = x[2] - st * bx + ct * sf * by + ct * cf * bz
    return bx, by, bz, rn, re, rd


@njit(cache=True)
def out_of_reach(x: np.ndarray, p: np.ndarray) -> float:
    """How far (m) the feet are at least above anything they could touch: the centre of
    mass's height less the feet's reach less the deck's highest point (``P_DECK_TOP``);
    positive means no foot can touch, so the contact sums can be skipped exactly."""
    reach = math.sqrt(p[P_FOOT_R] * p[P_FOOT_R] + p[P_GEAR] * p[P_GEAR])
    return -x[2] - reach - max(p[P_DECK_TOP], 0.0)


@njit(cache=True)
def feet_clearance(x: np.ndarray, t: float, p: np.ndarray) -> tuple[float, bool]:
    """Height (m) of the lowest foot above the surface beneath it (a lower bound while out of
    reach, :func:`out_of_reach`), and whether the centre of mass is over the deck."""
    return feet_clearance_on(x, t, p, NO_PLANE)


@njit(cache=True)
def feet_clearance_on(
    x: np.ndarray, t: float, p: np.ndarray, plane: tuple[float, float, float]
) -> tuple[float, bool]:
    """:func:`feet_clearance` with the deck's plane of time ``t`` given (or NO_PLANE;
    :func:`buoyland.plant.environment.surface_from`)."""
    dn, de = x[0] - p[P_PLAT_N], x[1] - p[P_PLAT_E]
    over = dn * dn + de * de <= p[P_PLAT_R] * p[P_PLAT_R]
    far = out_of_reach(x, p)
    if far > 0.0:
        return far, over
    low = math.inf
    for i in range(4):
        _, _, _, rn, re, rd = _foot(x, i, p)
        hs, _ = surface_from(t, rn, re, p, plane)
        low = min(low, -rd - hs)
    return low, over


@njit(cache=True)
def contact_wrench(
    x: np.ndarray, t: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """The feet's contact force (body axes, N) and moment about the centre of mass (N m),
    ``(fx, fy, fz, mx, my, mz)``; all zero when no foot touches (module docstring)."""
    return contact_wrench_on(x, t, p, NO_PLANE)


@njit(cache=True)
def contact_wrench_on(
    x: np.ndarray, t: float, p: np.ndarray, plane: tuple[float, float, float]
) -> tuple[float, float, float, float, float, float]:
    """:func:`contact_wrench` with the deck's plane of time ``t`` given (or NO_PLANE); the
    deck's rates, a function of time too, are evaluated once for the feet that touch."""
    fx = fy = fz = mx = my = mz = 0.0
    if out_of_reach(x, p) > 0.0:
        return fx, fy, fz, mx, my, mz
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    cp, sp = math.cos(x[8]), math.sin(x[8])
    r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
    r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
    r20, r21, r22 = -st, ct * sf, ct * cf
    u, v, w = x[3], x[4], x[5]
    pr, qr, rr = x[9], x[10], x[11]
    rates = False  # the deck's slope, its rate and the heave rate of time t, once evaluated
    slope_n = slope_e = slope_n_dot = slope_e_dot = heave_rate = 0.0
    for i in range(4):
        bx, by, bz, rn, re, rd = _foot(x, i, p)
        hs, over_deck = surface_from(t, rn, re, p, plane)
        depth = hs + rd  # surface height minus foot height
        if depth <= 0.0:
            continue
        # the surface's normal (NED, pointing up) and its vertical velocity at the foot
        gn = ge = 0.0
        up_rate = 0.0
        if over_deck:
            if not rates:
                slope_n, slope_e, slope_n_dot, slope_e_dot = deck_slope_p(t, p)
                heave_rate = platform_rate_p(t, p)
                rates = True
            gn, ge = slope_n, slope_e
            up_rate = heave_rate
            up_rate += slope_n_dot * (rn - p[P_PLAT_N]) + slope_e_dot * (re - p[P_PLAT_E])
        norm = math.sqrt(1.0 + gn * gn + ge * ge)
        nn, ne, nd = -gn / norm, -ge / norm, -1.0 / norm
        # foot velocity, body then NED, relative to the surface's
        vbx, vby, vbz = u + qr * bz - rr * by, v + rr * bx - pr * bz, w + pr * by - qr * bx
        vn = r00 * vbx + r01 * vby + r02 * vbz
        ve = r10 * vbx + r11 * vby + r12 * vbz
        vd = r20 * vbx + r21 * vby + r22 * vbz + up_rate
        v_norm = vn * nn + ve * ne + vd * nd  # > 0: separating
        fn = p[P_FOOT_K] * depth / norm - p[P_FOOT_C] * v_norm
        if fn <= 0.0:
            continue
        tn, te, td = vn - v_norm * nn, ve - v_norm * ne, vd - v_norm * nd
        k_t = -p[P_FOOT_MU] * fn / math.sqrt(tn * tn + te * te + td * td + V_EPS * V_EPS)
        fxn, fxe, fxd = fn * nn + k_t * tn, fn * ne + k_t * te, fn * nd + k_t * td
        fbx = r00 * fxn + r10 * fxe + r20 * fxd
        fby = r01 * fxn + r11 * fxe + r21 * fxd
        fbz = r02 * fxn + r12 * fxe + r22 * fxd
        fx += fbx
        fy += fby
        fz += fbz
        mx += by * fbz - bz * fby
        my += bz * fbx - bx * fbz
        mz += bx * fby - by * fbx
    return fx, fy, fz, mx, my, mz


@njit(cache=True)
def deck_tilt(x: np.ndarray, t: float, p: np.ndarray) -> tuple[float, float, float]:
    """The deck's roll and pitch (rad) in the vehicle's heading frame at its position, and
    the angle (rad) between the vehicle's body z and the deck's normal."""
    gn, ge, _, _ = deck_slope_p(t, p)
    cp, sp = math.cos(x[8]), math.sin(x[8])
    gx, gy = cp * gn + sp * ge, -sp * gn + cp * ge
    roll_d, pitch_d = -math.atan(gy), math.atan(gx)
    # body z (down) in NED, against the deck's downward normal
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    zn, ze, zd = cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf
    norm = math.sqrt(1.0 + gn * gn + ge * ge)
    c = (zn * gn + ze * ge + zd) / norm
    return roll_d, pitch_d, math.acos(min(max(c, -1.0), 1.0))


@njit(cache=True)
def judge_contact(x: np.ndarray, t: float, t_event: float, p: np.ndarray) -> int:
    """During the contact phase: 0 while undecided, else the final code (1 LANDED, 6 BOUNCED,
    7 TIPPED, 8 SLID); raises ``P_LIFT`` to the lowest foot's highest clearance so far."""
    return judge_contact_on(x, t, t_event, p, NO_PLANE)


@njit(cache=True)
def judge_contact_on(
    x: np.ndarray, t: float, t_event: float, p: np.ndarray, plane: tuple[float, float, float]
) -> int:
    """:func:`judge_contact` with the deck's plane of time ``t`` given (or NO_PLANE)."""
    low, over_deck = feet_clearance_on(x, t, p, plane)
    if low > p[P_LIFT]:
        p[P_LIFT] = low
    if not over_deck:
        return 8
    _, _, tilt = deck_tilt(x, t, p)
    if tilt > TIP_LIMIT:
        return 7
    if t - t_event >= p[P_SETTLE]:
        return 6 if p[P_LIFT] > BOUNCE_HEIGHT else 1
    return 0
