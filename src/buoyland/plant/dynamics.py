"""Quadrotor-at-sea dynamics (chapter 3) and the batched fixed-step integrator.

The derivative gathers Eq. 3-36 (rigid body in body axes, Euler kinematics Eq. 3-7, position
via T^BN of Eq. 3-4) with:

* per-rotor thrust F = b Omega^2, b = C_T rho A R^2 at the local density (Eq. 3-20), times the
  ground-effect ratio Eq. 3-28 at the rotor-plane height above the surface beneath;
* rotor drag moments d Omega^2, d = C_MQ rho A R^3 (Eq. 3-24), which make the yaw moment;
* structural drag Eq. 3-29/3-37 on the velocity relative to the air (wind Eq. 3-54, and the
  gusts of :mod:`.turbulence` when it is on, which also change each rotor's thrust);
* rotor gyro moments Eq. 3-38 (times the gyro uncertainty, Eq. 3-60);
* motor dynamics Eq. 3-39 for each rotor with the input saturated to [0, u_max];
* ISA density Eq. 3-51 and gravity Eq. 3-53 at the current height.

:func:`step_batch` advances every vehicle of a batch by one control step with ``nsub`` RK4
steps; it finds the touchdown instant within a step by bisection on the RK4 step length, so
the touchdown state is the integrated state at that instant, not at a step boundary.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..core.frames import body_to_ned
from ..core.trig import REDUCED_RANGE, cos_sin, cos_sin_reduced
from .contact import contact_wrench_on, feet_clearance_on, judge_contact_on, out_of_reach
from .environment import (
    NO_PLANE,
    deck_planes_p,
    density_at,
    density_near,
    density_series,
    gravity,
    over_deck_p,
    surface_below,
    surface_from,
    wind_near,
    wind_ned,
    wind_series,
)
from .layout import (
    CONTACT_PHASE,
    NX,
    P_ARM,
    P_CDAD,
    P_CMQ,
    P_CONTACT,
    P_CT,
    P_DECK_TILT,
    P_ETA_R3_JT,
    P_FOOT_R,
    P_G0,
    P_GEAR,
    P_GSIGN,
    P_GUST,
    P_GUST_CHI,
    P_GYRO,
    P_INFLOW,
    P_IXX,
    P_IYY,
    P_IZZ,
    P_JR,
    P_KM,
    P_LAPSE,
    P_LIFT,
    P_MASS,
    P_MDIST,
    P_PLAT_E,
    P_PLAT_N,
    P_PLAT_R,
    P_R,
    P_RE,
    P_RGAS,
    P_ROTOR_H,
    P_TAU,
    P_TMSL,
    P_TURB,
    P_UMAX,
    P_WIND_HMIN,
    P_WIND_P,
)
from .rotors import ROTOR_X, ROTOR_Y, SPIN, ground_effect_ratio

__all__ = [
    "FLYING",
    "LANDED",
    "SEA",
    "FLIPPED",
    "DIVERGED",
    "CONTACT",
    "BOUNCED",
    "TIPPED",
    "SLID",
    "ON_DECK",
    "STATUS_NAMES",
    "track_peak_tilt",
    "derivative",
    "rk4",
    "clearance",
    "step_batch",
    "specific_force",
    "ideal_imu_batch",
    "logged_rotor_thrusts",
]

FLYING, LANDED, SEA, FLIPPED, DIVERGED = 0, 1, 2, 3, 4
# with landing-gear feet (buoyland.plant.contact): in contact with the deck, then its outcome
CONTACT, BOUNCED, TIPPED, SLID = 5, 6, 7, 8
STATUS_NAMES = (
    "flying", "landed", "sea", "flipped", "diverged", "contact", "bounced", "tipped over",
    "slid off",
)  # fmt: skip
#: the statuses of a vehicle that has touched the deck (its touchdown state is the event's)
ON_DECK = (LANDED, CONTACT, BOUNCED, TIPPED, SLID)
#: attitude beyond which a vehicle is recorded as flipped (the Euler model is singular at 90 deg)
FLIP_LIMIT = math.radians(85.0)
#: RK4 steps of the contact phase per plant step: each foot's touch and lift is a jump in
#: the forces that RK4 steps across, so its error there is of the step's first order; 40
#: Beaufort 4 sea-world landings' peak tilt at 5 ms steps was up to 1.75 deg under that at
#: 0.3 ms, at 1.25 ms within 0.26 deg (docs/design.md, "Touchdown on feet, converged")
CONTACT_REFINE = 4


@njit(cache=True)
def clearance(x: np.ndarray, t: float, p: np.ndarray) -> tuple[float, bool]:
    """Height (m) of the vehicle's underside above the surface beneath, and whether that
    surface is the deck. The underside is the body point ``gear_height`` below the centre of
    mass along body z; with landing-gear feet, the lowest foot
    (:func:`buoyland.plant.contact.feet_clearance`)."""
    return clearance_on(x, t, p, NO_PLANE)


@njit(cache=True)
def clearance_on(
    x: np.ndarray, t: float, p: np.ndarray, plane: tuple[float, float, float]
) -> tuple[float, bool]:
    """:func:`clearance` with the deck's plane of time ``t`` given (or :data:`NO_PLANE`)."""
    if p[P_CONTACT] != 0.0:
        return feet_clearance_on(x, t, p, plane)
    hs, over_deck = surface_from(t, x[0], x[1], p, plane)
    h_under = -x[2] - p[P_GEAR] * math.cos(x[6]) * math.cos(x[7])
    return h_under - hs, over_deck


@njit(cache=True)
def derivative(x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray) -> None:
    """Write dx/dt of the 16-element plant state into ``xd`` (Eq. 3-36 with 3-37..3-39)."""
    derivative_on(x, u_m, p, t, xd, NO_PLANE)


@njit(cache=True)
def derivative_on(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray,
    plane: tuple[float, float, float],
) -> None:  # fmt: skip
    """:func:`derivative` with the deck's ``plane`` of time ``t`` given
    (:func:`buoyland.plant.environment.deck_plane_p`, a function of time alone), or
    :data:`NO_PLANE` to evaluate it here: the same numbers either way. The attitude's
    cosines and sines are :func:`buoyland.core.trig.cos_sin`'s, which a block of vehicles
    computes several at a time (:func:`_derivative_block`)."""
    wn, we = wind_ned(-x[2], p)
    _derivative_air(x, u_m, p, t, xd, plane, density_at(-x[2], p), wn, we)


@njit(cache=True, inline="always")
def _derivative_air(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray,
    plane: tuple[float, float, float], rho: float, wn: float, we: float,
) -> None:  # fmt: skip
    """:func:`derivative_on` with the air's density ``rho`` and mean wind ``wn, we`` at the
    state's height given."""
    cf, sf = cos_sin(x[6])
    ct, st = cos_sin(x[7])
    cp, sp = cos_sin(x[8])
    _derivative_t(x, u_m, p, t, xd, plane, cf, sf, ct, st, cp, sp, rho, wn, we)


@njit(cache=True, inline="always")
def _derivative_t(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray,
    plane: tuple[float, float, float], cf: float, sf: float, ct: float, st: float, cp: float,
    sp: float, rho: float, wn: float, we: float,
) -> None:  # fmt: skip
    """:func:`derivative_on` with the attitude's cosines and sines, the density and the
    mean wind (North, East) given."""
    psi = x[8]
    u, v, w = x[3], x[4], x[5]
    pr, qr, rr = x[9], x[10], x[11]

    h = -x[2]
    g = gravity(h, p[P_G0], p[P_RE])
    radius = p[P_R]
    area_r2 = math.pi * radius**4  # A R^2
    b = p[P_CT] * rho * area_r2  # Eq. 3-20
    d = p[P_CMQ] * rho * area_r2 * radius  # Eq. 3-24
    hs, _ = surface_from(t, x[0], x[1], p, plane)
    ge = ground_effect_ratio(h + p[P_ROTOR_H] * ct * cf - hs, radius)  # Eq. 3-28

    tau = p[P_TAU]
    km = p[P_KM]
    load = d / p[P_ETA_R3_JT]
    arm = p[P_ARM]
    umax = p[P_UMAX]
    fz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    om_r = 0.0
    om_r_dot = 0.0
    turbulent = p[P_TURB] != 0.0
    gz = gp = gq = 0.0
    if turbulent:  # the gust's axial airflow through the discs (buoyland.plant.turbulence)
        gz = (cp * st * cf + sp * sf) * p[P_GUST] + (sp * st * cf - cp * sf) * p[P_GUST + 1]
        gz += ct * cf * p[P_GUST + 2]
        cd, sd = cos_sin(p[P_GUST_CHI] - psi)
        gp = cd * p[P_GUST + 3] - sd * p[P_GUST + 4]
        gq = sd * p[P_GUST + 3] + cd * p[P_GUST + 4]
    inflow = p[P_INFLOW] * rho * math.pi * radius * radius if turbulent else 0.0
    for i in range(4):
        om = x[12 + i]
        ui = min(max(u_m[i], 0.0), umax)
        omd = -om / tau - load * om * om + ui / (km * tau)  # Eq. 3-39
        xd[12 + i] = omd
        thrust = b * om * om * ge
        if turbulent:
            w_i = gz + (gp * ROTOR_Y[i] - gq * ROTOR_X[i]) * arm
            thrust += inflow * om * w_i
        fz += thrust
        mx -= ROTOR_Y[i] * arm * thrust
        my += ROTOR_X[i] * arm * thrust
        mz -= SPIN[i] * d * om * om
        om_r += p[P_GSIGN + i] * om  # Eq. 3-31 (physical: -sum s_i Omega_i)
        om_r_dot += p[P_GSIGN + i] * omd
    jr = p[P_GYRO] * p[P_JR]  # Eq. 3-60
    mx += jr * qr * om_r + p[P_MDIST]  # Eq. 3-38, plus any external moment
    my += -jr * pr * om_r + p[P_MDIST + 1]
    mz += jr * om_r_dot + p[P_MDIST + 2]

    # velocity relative to the air, in body axes (the mean wind is horizontal)
    ur = u - (cp * ct * wn + sp * ct * we)
    vr = v - ((cp * st * sf - sp * cf) * wn + (sp * st * sf + cp * cf) * we)
    wr = w - ((cp * st * cf + sp * sf) * wn + (sp * st * cf - cp * sf) * we)
    if turbulent:  # the linear gust, NED
        gn, ge_, gd = p[P_GUST], p[P_GUST + 1], p[P_GUST + 2]
        ur -= cp * ct * gn + sp * ct * ge_ - st * gd
        vr -= (cp * st * sf - sp * cf) * gn + (sp * st * sf + cp * cf) * ge_ + ct * sf * gd
        wr -= gz
    kd = 0.5 * p[P_CDAD] * rho  # Eq. 3-37
    m = p[P_MASS]
    xd[3] = rr * v - qr * w - g * st - kd * ur * abs(ur) / m
    xd[4] = pr * w - rr * u + g * ct * sf - kd * vr * abs(vr) / m
    xd[5] = qr * u - pr * v + g * ct * cf - (fz + kd * wr * abs(wr)) / m

    xd[0], xd[1], xd[2] = body_to_ned(cf, sf, ct, st, cp, sp, u, v, w)

    xd[6] = pr + st / ct * (qr * sf + rr * cf)  # Eq. 3-7
    xd[7] = qr * cf - rr * sf
    xd[8] = (qr * sf + rr * cf) / ct

    # the landing-gear feet on the deck, in the contact phase only: in flight the first touch
    # is the event that ends the flight (found by bisection), and a stage state past the deck
    # must not feel the spring-damper's force (its damping jumps to c v at zero depth): it
    # moved the state the touch was found at, the sink rate by up to 0.024 m/s in 1000
    # sea-world missions (docs/design.md, "Touchdown on feet, converged")
    if p[P_CONTACT] == CONTACT_PHASE and out_of_reach(x, p) <= 0.0:
        cfx, cfy, cfz, cmx, cmy, cmz = contact_wrench_on(x, t, p, plane)
        xd[3] += cfx / m
        xd[4] += cfy / m
        xd[5] += cfz / m
        mx += cmx
        my += cmy
        mz += cmz
    ixx, iyy, izz = p[P_IXX], p[P_IYY], p[P_IZZ]
    xd[9] = ((iyy - izz) * qr * rr + mx) / ixx
    xd[10] = ((izz - ixx) * rr * pr + my) / iyy
    xd[11] = ((ixx - iyy) * pr * qr + mz) / izz


@njit(cache=True)
def specific_force_into(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray, out: np.ndarray
) -> None:
    """Specific force (m/s^2, body axes) that an ideal accelerometer at the centre of mass
    reads, written to ``out``: the non-gravitational force over the mass, from the same model
    as :func:`derivative` (``xd`` is scratch of length NX)."""
    specific_force_on(x, u_m, p, t, xd, out, NO_PLANE)


@njit(cache=True)
def specific_force_on(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray, out: np.ndarray,
    plane: tuple[float, float, float],
) -> None:  # fmt: skip
    """:func:`specific_force_into` with the deck's plane of time ``t`` given (or
    :data:`NO_PLANE`; :func:`derivative_on`)."""
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    wn, we = wind_ned(-x[2], p)
    _derivative_t(x, u_m, p, t, xd, plane, cf, sf, ct, st, math.cos(x[8]), math.sin(x[8]),
                  density_at(-x[2], p), wn, we)  # fmt: skip
    g = gravity(-x[2], p[P_G0], p[P_RE])
    u, v, w = x[3], x[4], x[5]
    pr, qr, rr = x[9], x[10], x[11]
    out[0] = xd[3] - (rr * v - qr * w) + g * st
    out[1] = xd[4] - (pr * w - rr * u) - g * ct * sf
    out[2] = xd[5] - (qr * u - pr * v) - g * ct * cf


@njit(cache=True)
def specific_force(x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float) -> np.ndarray:
    """Specific force (m/s^2, body axes) of an ideal accelerometer at the centre of mass."""
    out = np.empty(3)
    specific_force_into(x, u_m, p, t, np.empty(NX), out)
    return out


@njit(cache=True)
def logged_rotor_thrusts(t: np.ndarray, states: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Each rotor's true thrust (N) along a logged run, ``(len(t), 4)``: Eq. 3-20 at the local
    density, times the ground effect of Eq. 3-28 at the rotor plane's height over the surface
    below, from the logged states ``(len(t), NX)`` and the vehicle's parameter row; the
    products in the order of the Python loop it replaced, ``b = C_T rho pi R^4`` with
    ``R^4`` by ``pow`` as NumPy's scalar power takes it, so the numbers are its own to the
    bit (``tests/plant/test_plant.py``)."""
    out = np.empty((t.shape[0], 4))
    for i in range(t.shape[0]):
        s = states[i]
        h = -s[2]
        b = p[P_CT] * density_at(h, p) * math.pi * math.pow(p[P_R], 4.0)
        surface, _ = surface_below(t[i], s[0], s[1], p)
        rotor = h + p[P_ROTOR_H] * math.cos(s[7]) * math.cos(s[6])
        ge = ground_effect_ratio(rotor - surface, p[P_R])
        for j in range(4):
            om = s[12 + j]
            out[i, j] = b * (om * om) * ge
    return out


@njit(parallel=True, cache=True)
def ideal_imu_batch(
    x: np.ndarray, u_m: np.ndarray, params: np.ndarray, t: float, out: np.ndarray, work: np.ndarray
) -> None:
    """Ideal IMU at the centre of mass for each vehicle: ``[A_x, A_y, A_z, p, q, r]``.

    The specific force is the non-gravitational force over the mass of the plant model
    (no noise, no bias); the rates are the body rates. Sensor errors are added by the
    sensor models, not here. ``work`` is the ``(N, 6, NX)`` scratch of :func:`step_batch`.
    """
    for n in prange(x.shape[0]):
        specific_force_into(x[n], u_m[n], params[n], t, work[n, 0], out[n, :3])
        out[n, 3], out[n, 4], out[n, 5] = x[n, 9], x[n, 10], x[n, 11]


@njit(cache=True)
def rk4(
    x: np.ndarray,
    u_m: np.ndarray,
    p: np.ndarray,
    t: float,
    h: float,
    work: np.ndarray,
    out: np.ndarray,
) -> None:
    """One classical Runge-Kutta step of length ``h`` from ``x`` into ``out``.

    ``work`` is a ``(5, NX)`` scratch array (k1..k4 and the stage state).
    """
    rk4_on(x, u_m, p, t, h, work, out, NO_PLANE, NO_PLANE, NO_PLANE)


@njit(cache=True, inline="always")
def _stage(
    xs: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, k: np.ndarray,
    plane: tuple[float, float, float], h1: float, rho1: float, wn1: float, we1: float,
) -> None:  # fmt: skip
    """A later RK4 stage of :func:`rk4_on` into ``k``: the air from the first stage's, at
    height ``h1`` (density ``rho1``, wind ``wn1, we1``), by the power laws' series."""
    h = -xs[2]
    wn, we = wind_near(h, h1, wn1, we1, p)
    _derivative_air(xs, u_m, p, t, k, plane, density_near(h, h1, rho1, p), wn, we)


@njit(cache=True)
def rk4_on(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, h: float, work: np.ndarray,
    out: np.ndarray, plane0: tuple[float, float, float], plane_mid: tuple[float, float, float],
    plane1: tuple[float, float, float],
) -> None:  # fmt: skip
    """:func:`rk4` with the deck's planes at ``t``, ``t + h / 2`` and ``t + h`` given (or
    :data:`NO_PLANE`): the stages k2 and k3 share a time, and k4's is the next step's k1.
    The density and the mean wind of the later stages are the first's carried by their
    series (:func:`buoyland.plant.environment.density_near`, :func:`wind_near`): the power
    laws' to a few units in the last place, two powers a step instead of eight."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    h1 = -x[2]
    rho1 = density_at(h1, p)
    wn1, we1 = wind_ned(h1, p)
    _derivative_air(x, u_m, p, t, k1, plane0, rho1, wn1, we1)
    for j in range(NX):
        xs[j] = x[j] + 0.5 * h * k1[j]
    _stage(xs, u_m, p, t + 0.5 * h, k2, plane_mid, h1, rho1, wn1, we1)
    for j in range(NX):
        xs[j] = x[j] + 0.5 * h * k2[j]
    _stage(xs, u_m, p, t + 0.5 * h, k3, plane_mid, h1, rho1, wn1, we1)
    for j in range(NX):
        xs[j] = x[j] + h * k3[j]
    _stage(xs, u_m, p, t + h, k4, plane1, h1, rho1, wn1, we1)
    for j in range(NX):
        out[j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True)
def _stage_planes(
    t: float, h: float, p: np.ndarray, near: bool
) -> tuple[
    tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
]:  # fmt: skip
    """The deck's planes at an RK4 step's times ``t`` (k1), ``t + h / 2`` (k2 and k3) and
    ``t + h`` (k4, the clearance test), with the components' angles carried from the last
    step (:func:`deck_planes_p`), or NO_PLANE when not ``near`` the deck."""
    if not near:
        return NO_PLANE, NO_PLANE, NO_PLANE
    return deck_planes_p(t, h, p)


@njit(cache=True)
def _finite(x: np.ndarray) -> bool:
    for j in range(x.shape[0]):
        if not math.isfinite(x[j]):
            return False
    return True


@njit(cache=True)
def step_one(
    x: np.ndarray,
    u_m: np.ndarray,
    p: np.ndarray,
    t0: float,
    dt: float,
    nsub: int,
    work: np.ndarray,
    event_x: np.ndarray,
) -> tuple[int, float]:
    """Advance one vehicle by ``dt`` in ``nsub`` RK4 steps; returns (status, event time).

    On touchdown (the underside reaches the surface) the crossing inside the RK4 step is
    found by bisection on the step length (to ~1e-12 of the step); ``x`` and ``event_x``
    then hold the state at that instant.
    """
    near = over_deck_p(x[0], x[1], p)  # decided once a control step, as step_batch does
    return _substeps(x, u_m, p, t0, dt / nsub, nsub, work, event_x, near)


@njit(cache=True)
def _substeps(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t0: float, h: float, nsub: int,
    work: np.ndarray, event_x: np.ndarray, near: bool,
) -> tuple[int, float]:  # fmt: skip
    """:func:`step_one`'s ``nsub`` RK4 steps of length ``h`` from time ``t0``: also the rest
    of a control step that :func:`_step_block` began with the vehicles innermost. ``near``:
    whether the vehicle was over the deck at the control step's start; there its plane (a
    function of time) is made once for each distinct time of the RK4 stages and the clearance
    test (:func:`_stage_planes`), not in every one of them; elsewhere the stages evaluate it
    if they come over the deck. Decided once a control step, so that a step the block takes
    again from a later substep has the planes step_one gives it."""
    t = t0
    xn = work[5]
    for _s in range(nsub):
        plane_t, plane_mid, plane_end = _stage_planes(t, h, p, near)
        rk4_on(x, u_m, p, t, h, work, xn, plane_t, plane_mid, plane_end)
        if not _finite(xn):
            return DIVERGED, t
        c1, over_deck = clearance_on(xn, t + h, p, plane_end)
        if c1 <= 0.0:
            lo, hi = 0.0, 1.0
            for _it in range(42):
                mid = 0.5 * (lo + hi)
                rk4(x, u_m, p, t, h * mid, work, xn)
                cm, _ = clearance(xn, t + h * mid, p)
                if cm > 0.0:
                    lo = mid
                else:
                    hi = mid
            rk4(x, u_m, p, t, h * hi, work, xn)
            _, over_deck = clearance(xn, t + h * hi, p)
            x[:] = xn
            event_x[:] = xn
            if over_deck and p[P_CONTACT] != 0.0:
                p[P_LIFT] = 0.0
                p[P_CONTACT] = CONTACT_PHASE
                return CONTACT, t + h * hi
            return (LANDED if over_deck else SEA), t + h * hi
        x[:] = xn
        t += h
        if abs(x[6]) > FLIP_LIMIT or abs(x[7]) > FLIP_LIMIT:
            event_x[:] = x
            return FLIPPED, t
    return FLYING, t


@njit(cache=True)
def contact_phase(
    x: np.ndarray, p: np.ndarray, t0: float, dt: float, nsub: int, work: np.ndarray,
    t_event: float,
) -> int:  # fmt: skip
    """Advance a vehicle on its feet by ``dt``, motors cut, and judge it
    (:func:`buoyland.plant.contact.judge_contact`); returns its status (CONTACT while
    undecided)."""
    h = dt / nsub
    t = t0
    xn = work[5]
    off = np.zeros(4)
    near = over_deck_p(x[0], x[1], p)  # the deck's plane once per distinct time (step_one)
    for _s in range(nsub):
        plane_t, plane_mid, plane_end = _stage_planes(t, h, p, near)
        rk4_on(x, off, p, t, h, work, xn, plane_t, plane_mid, plane_end)
        if not _finite(xn):
            return DIVERGED
        x[:] = xn
        t += h
        code = judge_contact_on(x, t, t_event, p, plane_end)
        if code != 0:
            return code
    return CONTACT


@njit(cache=True)
def track_peak_tilt(x: np.ndarray, t: float, peak: np.ndarray, peak_t: np.ndarray) -> None:
    """Raise ``peak`` (N,) to each vehicle's tilt, the angle between body z and the vertical,
    ``acos(cos(phi) cos(theta))`` (rad), and note its time ``t`` in ``peak_t``. A vehicle's
    state stays at its event (touchdown, flip) once it has ended, so the peak includes it."""
    for n in range(x.shape[0]):
        c = math.cos(x[n, 6]) * math.cos(x[n, 7])
        tilt = math.acos(min(max(c, -1.0), 1.0))
        if tilt > peak[n]:
            peak[n] = tilt
            peak_t[n] = t


#: the parameter columns of :func:`_derivative_block`, gathered with the vehicles innermost
_BLOCK_COLS = np.array([
    P_RE, P_G0, P_R, P_CT, P_CMQ, P_ROTOR_H, P_TAU, P_KM, P_ETA_R3_JT, P_ARM, P_UMAX,
    P_GSIGN, P_GSIGN + 1, P_GSIGN + 2, P_GSIGN + 3, P_GYRO, P_JR, P_MDIST, P_MDIST + 1,
    P_MDIST + 2, P_CDAD, P_MASS, P_IXX, P_IYY, P_IZZ, P_TMSL, P_LAPSE, P_RGAS,
    P_PLAT_N, P_PLAT_E, P_PLAT_R, P_DECK_TILT, P_GEAR, P_WIND_HMIN, P_WIND_P, P_TURB,
    P_GUST, P_GUST + 1, P_GUST + 2, P_GUST + 3, P_GUST + 4, P_GUST_CHI, P_INFLOW, P_CONTACT,
    P_FOOT_R,
])  # fmt: skip


def _block_row(col: int) -> int:
    """The row of the gathered block that holds parameter column ``col``."""
    return int(np.flatnonzero(_BLOCK_COLS == col)[0])


Q_RE, Q_G0, Q_R, Q_CT, Q_CMQ = (_block_row(c) for c in (P_RE, P_G0, P_R, P_CT, P_CMQ))
Q_ROTOR_H, Q_TAU, Q_KM, Q_ETA = (_block_row(c) for c in (P_ROTOR_H, P_TAU, P_KM, P_ETA_R3_JT))
Q_ARM, Q_UMAX, Q_GSIGN, Q_GYRO = (_block_row(c) for c in (P_ARM, P_UMAX, P_GSIGN, P_GYRO))
Q_JR, Q_MDIST, Q_CDAD, Q_MASS = (_block_row(c) for c in (P_JR, P_MDIST, P_CDAD, P_MASS))
Q_IXX, Q_IYY, Q_IZZ = (_block_row(c) for c in (P_IXX, P_IYY, P_IZZ))
Q_TMSL, Q_LAPSE, Q_RGAS = (_block_row(c) for c in (P_TMSL, P_LAPSE, P_RGAS))
Q_PLAT_N, Q_PLAT_E, Q_PLAT_R = (_block_row(c) for c in (P_PLAT_N, P_PLAT_E, P_PLAT_R))
Q_DECK_TILT, Q_GEAR = (_block_row(c) for c in (P_DECK_TILT, P_GEAR))
Q_WIND_HMIN, Q_WIND_P = (_block_row(c) for c in (P_WIND_HMIN, P_WIND_P))
Q_TURB, Q_GUST, Q_GUST_CHI, Q_INFLOW = (_block_row(c) for c in (P_TURB, P_GUST, P_GUST_CHI,
                                                                 P_INFLOW))  # fmt: skip
Q_CONTACT, Q_FOOT_R = (_block_row(c) for c in (P_CONTACT, P_FOOT_R))
#: vehicles stepped together with the vehicles innermost (:func:`_step_block`)
BLOCK = 64
#: rows of the derivative's scratch: the attitude's cosines and sines (0-5), the density (6),
#: the wind (7, 8), the surface below (9), the RK4 step's first height and density (10, 11),
#: a mark on the vehicles the widened pass left for the one at a time (12), the first
#: stage's wind (13, 14), and the gust's angle's cosine and sine (15, 16)
TR_ROWS = 17
# A block's scratch is one array of (W_ROWS, BLOCK) rows, flat, each quantity a row of the
# vehicles: every access in the block's loops is then a constant offset from one base, which
# lets the compiler prove the loops' loads and stores apart and widen them (with an array
# for each quantity, or two-dimensional arrays whose strides it does not know, it cannot,
# and runs them a vehicle at a time)
W_X = 0  # NX rows: the states at an RK4 step's start
W_XS = W_X + NX  # the stage's state
W_K = W_XS + NX  # 4 NX: the stages k1 to k4
W_XN = W_K + 4 * NX  # the step's end
W_UM = W_XN + NX  # the 4 motor inputs
W_Q = W_UM + 4  # the parameters of _BLOCK_COLS
W_TR = W_Q + _BLOCK_COLS.shape[0]  # TR_ROWS of the derivative's scratch
W_PL = W_TR + TR_ROWS  # 9: the deck's plane at a step's start, middle and end
W_NEAR = W_PL + 9  # 1.0 where the vehicle began the control step over the deck
W_BAD = W_NEAR + 1  # the step end's finiteness test
W_KD = W_BAD + 1  # NX rows: the derivative of a stage, before it goes to its row of W_K
W_PLS = W_KD + NX  # 3: the deck's plane at the stage's time
W_ROWS = W_PLS + 3


@njit(cache=True, error_model="numpy")
def _derivative_block(
    w: np.ndarray, params: np.ndarray, idx: np.ndarray, m: int, t: float, first: bool,
    gusts: bool,
) -> None:  # fmt: skip
    """:func:`derivative_on` for the ``m`` vehicles of a block's scratch ``w`` (rows of
    :data:`BLOCK`, the ``W_*`` offsets): the states of rows :data:`W_XS` into the
    derivatives of rows :data:`W_KD`, the deck's plane of time ``t`` in rows :data:`W_PLS`
    where the vehicle is near (:data:`W_NEAR`), as :func:`step_one` gives it; ``idx`` their
    rows of ``params``. For vehicles in flight (not on their feet: no contact forces), at an
    RK4 step's ``first`` stage or a later one, whose density and wind are the first's
    carried by their series, as :func:`rk4_on` takes them; ``gusts`` where some of them have
    turbulence.

    The rows are fixed, not arguments, so that every access is a constant offset from
    ``w``'s start: the compiler then proves the loops' loads and stores apart and widens
    them. Compiled once, not inlined into each stage: four inlined copies of it took
    minutes to compile and ran no faster.

    Four passes. The first two are arithmetic only, which the compiler runs eight vehicles
    at a time: the cosines and sines of the attitude and of the gust's angle
    (:func:`buoyland.core.trig.cos_sin_reduced`); then the later stages' density and wind
    (:func:`buoyland.plant.environment.density_series`,
    :func:`buoyland.plant.environment.wind_series`), the surface below where the deck's
    plane is given or the vehicle is not over the deck, and a mark on what it could not do.
    The third, a vehicle at a time, does that: the first stage's density and wind by their
    power laws, and for the marked the angles out of range, the air's series out of range,
    the surface of a deck not yet evaluated. The fourth is the arithmetic of the
    derivative, the same expressions as :func:`derivative_on` term for term (the gust's
    terms taken where the vehicle has turbulence), again several vehicles at a time. The
    numbers are :func:`rk4_on`'s stages' to the bit (``tests/plant/test_plant.py``)."""
    b = BLOCK
    src, dst, pl = W_XS, W_KD, W_PLS
    tr = W_TR * b
    q = W_Q * b
    for j in range(m):
        w[tr + j], w[tr + b + j] = cos_sin_reduced(w[(src + 6) * b + j])
        w[tr + 2 * b + j], w[tr + 3 * b + j] = cos_sin_reduced(w[(src + 7) * b + j])
        w[tr + 4 * b + j], w[tr + 5 * b + j] = cos_sin_reduced(w[(src + 8) * b + j])
        delta = w[q + Q_GUST_CHI * b + j] - w[(src + 8) * b + j]
        w[tr + 15 * b + j], w[tr + 16 * b + j] = cos_sin_reduced(delta)
    for j in range(m):
        a6, a7, a8 = w[(src + 6) * b + j], w[(src + 7) * b + j], w[(src + 8) * b + j]
        fix = (not abs(a6) <= REDUCED_RANGE) | (not abs(a7) <= REDUCED_RANGE)
        fix = fix | (not abs(a8) <= REDUCED_RANGE)
        delta = w[q + Q_GUST_CHI * b + j] - a8
        fix = fix | ((not abs(delta) <= REDUCED_RANGE) & (w[q + Q_TURB * b + j] != 0.0))
        if not first:
            rho, ok = density_series(
                -w[(src + 2) * b + j], w[tr + 10 * b + j], w[tr + 11 * b + j],
                w[q + Q_TMSL * b + j], w[q + Q_LAPSE * b + j], w[q + Q_RGAS * b + j],
                w[q + Q_G0 * b + j],
            )  # fmt: skip
            w[tr + 6 * b + j] = rho
            wn, we, near_h = wind_series(
                -w[(src + 2) * b + j], w[tr + 10 * b + j], w[tr + 13 * b + j],
                w[tr + 14 * b + j], w[q + Q_WIND_HMIN * b + j], w[q + Q_WIND_P * b + j],
            )  # fmt: skip
            w[tr + 7 * b + j] = wn
            w[tr + 8 * b + j] = we
            fix = fix | (not ok) | (not near_h)
        dn = w[src * b + j] - w[q + Q_PLAT_N * b + j]  # the surface as surface_from takes it
        de = w[(src + 1) * b + j] - w[q + Q_PLAT_E * b + j]
        radius = w[q + Q_PLAT_R * b + j]
        over = dn * dn + de * de <= radius * radius
        near = w[W_NEAR * b + j] != 0.0
        tilt = w[q + Q_DECK_TILT * b + j] != 0.0
        slope = w[(pl + 1) * b + j] * dn + w[(pl + 2) * b + j] * de if tilt else 0.0
        w[tr + 9 * b + j] = w[pl * b + j] + slope if over & near else 0.0
        fix = fix | (over & (not near))
        w[tr + 12 * b + j] = 1.0 if fix else 0.0
    for j in range(m):
        h = -w[(src + 2) * b + j]
        if first:
            p = params[idx[j]]
            w[tr + 10 * b + j] = h
            w[tr + 6 * b + j] = density_at(h, p)
            w[tr + 11 * b + j] = w[tr + 6 * b + j]
            w[tr + 7 * b + j], w[tr + 8 * b + j] = wind_ned(h, p)
            w[tr + 13 * b + j], w[tr + 14 * b + j] = w[tr + 7 * b + j], w[tr + 8 * b + j]
        if w[tr + 12 * b + j] != 0.0:
            p = params[idx[j]]
            north, east = w[src * b + j], w[(src + 1) * b + j]
            w[tr + j], w[tr + b + j] = cos_sin(w[(src + 6) * b + j])
            w[tr + 2 * b + j], w[tr + 3 * b + j] = cos_sin(w[(src + 7) * b + j])
            w[tr + 4 * b + j], w[tr + 5 * b + j] = cos_sin(w[(src + 8) * b + j])
            delta = w[q + Q_GUST_CHI * b + j] - w[(src + 8) * b + j]
            w[tr + 15 * b + j], w[tr + 16 * b + j] = cos_sin(delta)
            if not first:
                h1 = w[tr + 10 * b + j]
                w[tr + 6 * b + j] = density_near(h, h1, w[tr + 11 * b + j], p)
                w[tr + 7 * b + j], w[tr + 8 * b + j] = wind_near(
                    h, h1, w[tr + 13 * b + j], w[tr + 14 * b + j], p)  # fmt: skip
            if w[W_NEAR * b + j] == 0.0:
                w[tr + 9 * b + j], _ = surface_below(t, north, east, p)
    for j in range(m):
        cf, sf = w[tr + j], w[tr + b + j]
        ct, st = w[tr + 2 * b + j], w[tr + 3 * b + j]
        cp, sp = w[tr + 4 * b + j], w[tr + 5 * b + j]
        rho = w[tr + 6 * b + j]
        u, v, vw = w[(src + 3) * b + j], w[(src + 4) * b + j], w[(src + 5) * b + j]
        pr, qr, rr = w[(src + 9) * b + j], w[(src + 10) * b + j], w[(src + 11) * b + j]
        h = -w[(src + 2) * b + j]
        g = gravity(h, w[q + Q_G0 * b + j], w[q + Q_RE * b + j])
        radius = w[q + Q_R * b + j]
        area_r2 = math.pi * radius**4
        thrust_k = w[q + Q_CT * b + j] * rho * area_r2
        d = w[q + Q_CMQ * b + j] * rho * area_r2 * radius
        ge = ground_effect_ratio(h + w[q + Q_ROTOR_H * b + j] * ct * cf - w[tr + 9 * b + j],
                                 radius)  # fmt: skip
        tau = w[q + Q_TAU * b + j]
        km = w[q + Q_KM * b + j]
        load = d / w[q + Q_ETA * b + j]
        arm = w[q + Q_ARM * b + j]
        umax = w[q + Q_UMAX * b + j]
        # the gust's terms, taken where the vehicle has turbulence, as _derivative_t takes them
        turbulent = gusts and w[q + Q_TURB * b + j] != 0.0
        g0, g1, g2 = w[q + Q_GUST * b + j], w[q + (Q_GUST + 1) * b + j], w[q + (Q_GUST + 2) * b + j]
        g3, g4 = w[q + (Q_GUST + 3) * b + j], w[q + (Q_GUST + 4) * b + j]
        gz = (cp * st * cf + sp * sf) * g0 + (sp * st * cf - cp * sf) * g1
        gz = gz + ct * cf * g2
        cd, sd = w[tr + 15 * b + j], w[tr + 16 * b + j]
        gp = cd * g3 - sd * g4
        gq = sd * g3 + cd * g4
        if not turbulent:
            gz = gp = gq = 0.0
        inflow = w[q + Q_INFLOW * b + j] * rho * math.pi * radius * radius if turbulent else 0.0
        # the four rotors written out: a loop over them inside the loop over the vehicles
        # keeps the compiler from widening the outer one
        sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        w[(dst + 12) * b + j], sums = _rotor(
            w[(src + 12) * b + j], w[(W_UM + 0) * b + j], w[q + (Q_GSIGN + 0) * b + j], 0,
            tau, km, load, umax, thrust_k, ge, d, arm, turbulent, inflow, gz, gp, gq, sums,
        )  # fmt: skip
        w[(dst + 13) * b + j], sums = _rotor(
            w[(src + 13) * b + j], w[(W_UM + 1) * b + j], w[q + (Q_GSIGN + 1) * b + j], 1,
            tau, km, load, umax, thrust_k, ge, d, arm, turbulent, inflow, gz, gp, gq, sums,
        )  # fmt: skip
        w[(dst + 14) * b + j], sums = _rotor(
            w[(src + 14) * b + j], w[(W_UM + 2) * b + j], w[q + (Q_GSIGN + 2) * b + j], 2,
            tau, km, load, umax, thrust_k, ge, d, arm, turbulent, inflow, gz, gp, gq, sums,
        )  # fmt: skip
        w[(dst + 15) * b + j], sums = _rotor(
            w[(src + 15) * b + j], w[(W_UM + 3) * b + j], w[q + (Q_GSIGN + 3) * b + j], 3,
            tau, km, load, umax, thrust_k, ge, d, arm, turbulent, inflow, gz, gp, gq, sums,
        )  # fmt: skip
        fz, mx, my, mz, om_r, om_r_dot = sums
        jr = w[q + Q_GYRO * b + j] * w[q + Q_JR * b + j]
        mx += jr * qr * om_r + w[q + Q_MDIST * b + j]
        my += -jr * pr * om_r + w[q + (Q_MDIST + 1) * b + j]
        mz += jr * om_r_dot + w[q + (Q_MDIST + 2) * b + j]
        wn, we = w[tr + 7 * b + j], w[tr + 8 * b + j]
        ur = u - (cp * ct * wn + sp * ct * we)
        vr = v - ((cp * st * sf - sp * cf) * wn + (sp * st * sf + cp * cf) * we)
        wr = vw - ((cp * st * cf + sp * sf) * wn + (sp * st * cf - cp * sf) * we)
        if turbulent:  # the linear gust, NED
            ur -= cp * ct * g0 + sp * ct * g1 - st * g2
            vr -= (cp * st * sf - sp * cf) * g0 + (sp * st * sf + cp * cf) * g1 + ct * sf * g2
            wr -= gz
        kd = 0.5 * w[q + Q_CDAD * b + j] * rho
        mass = w[q + Q_MASS * b + j]
        w[(dst + 3) * b + j] = rr * v - qr * vw - g * st - kd * ur * abs(ur) / mass
        w[(dst + 4) * b + j] = pr * vw - rr * u + g * ct * sf - kd * vr * abs(vr) / mass
        w[(dst + 5) * b + j] = qr * u - pr * v + g * ct * cf - (fz + kd * wr * abs(wr)) / mass
        n_dot, e_dot, d_dot = body_to_ned(cf, sf, ct, st, cp, sp, u, v, vw)
        w[dst * b + j], w[(dst + 1) * b + j], w[(dst + 2) * b + j] = n_dot, e_dot, d_dot
        w[(dst + 6) * b + j] = pr + st / ct * (qr * sf + rr * cf)
        w[(dst + 7) * b + j] = qr * cf - rr * sf
        w[(dst + 8) * b + j] = (qr * sf + rr * cf) / ct
        ixx, iyy, izz = w[q + Q_IXX * b + j], w[q + Q_IYY * b + j], w[q + Q_IZZ * b + j]
        w[(dst + 9) * b + j] = ((iyy - izz) * qr * rr + mx) / ixx
        w[(dst + 10) * b + j] = ((izz - ixx) * rr * pr + my) / iyy
        w[(dst + 11) * b + j] = ((ixx - iyy) * pr * qr + mz) / izz


@njit(cache=True, inline="always")
def _rotor(
    om: float, u_cmd: float, gsign: float, i: int, tau: float, km: float, load: float,
    umax: float, b: float, ge: float, d: float, arm: float, turbulent: bool, inflow: float,
    gz: float, gp: float, gq: float, sums: tuple[float, float, float, float, float, float],
) -> tuple[float, tuple[float, float, float, float, float, float]]:  # fmt: skip
    """Rotor ``i``'s terms of :func:`_derivative_t`'s loop over the rotors: its motor's
    acceleration, and ``sums`` (F_z, M_x, M_y, M_z and the gyro's rotor speed and its rate)
    with its terms added, in that loop's order of operations."""
    fz, mx, my, mz, om_r, om_r_dot = sums
    ui = min(max(u_cmd, 0.0), umax)
    omd = -om / tau - load * om * om + ui / (km * tau)  # Eq. 3-39
    thrust = b * om * om * ge
    if turbulent:
        w_i = gz + (gp * ROTOR_Y[i] - gq * ROTOR_X[i]) * arm
        thrust += inflow * om * w_i
    sums = (
        fz + thrust,
        mx - ROTOR_Y[i] * arm * thrust,
        my + ROTOR_X[i] * arm * thrust,
        mz - SPIN[i] * d * om * om,
        om_r + gsign * om,
        om_r_dot + gsign * omd,
    )
    return omd, sums


#: how far (m) above the highest surface it could be over a vehicle's centre must be, less its
#: gear height, for :func:`_clear_above` to take it as clear: far above the rounding of the
#: clearance (1e-14 m at these heights)
CLEAR_MARGIN = 1.0e-6


@njit(cache=True, inline="always")
def _clear_above(w: np.ndarray, j: int) -> bool:
    """Whether vehicle ``j`` of a block's scratch ``w``, at the end of an RK4 step (rows
    :data:`W_XN`), is above the surface by more than :data:`CLEAR_MARGIN` for certain, so
    that its clearance need not be computed: its underside is at most ``|gear height|``
    below its centre (with feet, ``|gear height| + |foot radius|``, and as far to the side),
    and the surface beneath it is the sea (zero) off the deck, and on the deck at most the
    deck's centre height (the step end's plane, where it began near) plus its slope times
    the radius. A vehicle not near at the step's start that ends over the
    deck is not judged here (the deck's height then is not at hand). The clearance test it
    skips would have found it clear: the outcome is the same, without the test's two
    cosines."""
    b = BLOCK
    q = W_Q * b
    top = 0.0
    radius = w[q + Q_PLAT_R * b + j]
    reach = abs(w[q + Q_GEAR * b + j])  # how far below the centre the underside can be
    if w[q + Q_CONTACT * b + j] != 0.0:  # the feet, and how far to the side
        reach += abs(w[q + Q_FOOT_R * b + j])
        radius += reach
    if w[W_NEAR * b + j] != 0.0:
        slope = abs(w[(W_PL + 7) * b + j]) + abs(w[(W_PL + 8) * b + j])
        top = max(0.0, w[(W_PL + 6) * b + j] + slope * radius)
    else:
        dn = w[W_XN * b + j] - w[q + Q_PLAT_N * b + j]
        de = w[(W_XN + 1) * b + j] - w[q + Q_PLAT_E * b + j]
        if dn * dn + de * de <= radius * radius:
            return False
    height = -w[(W_XN + 2) * b + j]
    return height - reach - top > CLEAR_MARGIN * (1.0 + 1e-6 * abs(height))


@njit(cache=True, inline="always")
def _plane_of_stage(w: np.ndarray, m: int, plane: int) -> None:
    """Copy the deck's plane of rows ``plane`` to the stage's rows :data:`W_PLS`."""
    b = BLOCK
    for i in range(3):
        for j in range(m):
            w[(W_PLS + i) * b + j] = w[(plane + i) * b + j]


@njit(cache=True, inline="always")
def _take_stage(w: np.ndarray, m: int, k: int, step: float) -> None:
    """Keep the stage's derivative (rows :data:`W_KD`) in rows ``k`` and form the next
    stage's state ``x + step k`` in rows :data:`W_XS`."""
    b = BLOCK
    for i in range(NX):
        for j in range(m):
            kd = w[(W_KD + i) * b + j]
            w[(k + i) * b + j] = kd
            w[(W_XS + i) * b + j] = w[(W_X + i) * b + j] + step * kd


@njit(cache=True, error_model="numpy")
def _rk4_block(
    w: np.ndarray, params: np.ndarray, idx: np.ndarray, m: int, t: float, h: float,
    gusts: bool,
) -> None:  # fmt: skip
    """:func:`rk4_on` for the ``m`` vehicles of a block's scratch ``w``
    (:func:`_derivative_block`): from rows :data:`W_X` to rows :data:`W_XN`, the stages in
    rows :data:`W_K`, the deck's planes at ``t``, ``t + h / 2`` and ``t + h`` in rows
    :data:`W_PL` where near; ``gusts`` where some of the vehicles have turbulence. The
    error model is NumPy's: a zero divisor gives an infinity (and the step ends DIVERGED)
    instead of raising, and the divisions have no test, so the compiler can widen the
    loops."""
    b = BLOCK
    k1, k2, k3, k4 = W_K, W_K + NX, W_K + 2 * NX, W_K + 3 * NX
    for i in range(NX):
        for j in range(m):
            w[(W_XS + i) * b + j] = w[(W_X + i) * b + j]
    _plane_of_stage(w, m, W_PL)
    _derivative_block(w, params, idx, m, t, True, gusts)
    _take_stage(w, m, k1, 0.5 * h)
    _plane_of_stage(w, m, W_PL + 3)
    _derivative_block(w, params, idx, m, t + 0.5 * h, False, gusts)
    _take_stage(w, m, k2, 0.5 * h)
    _derivative_block(w, params, idx, m, t + 0.5 * h, False, gusts)
    _take_stage(w, m, k3, h)
    _plane_of_stage(w, m, W_PL + 6)
    _derivative_block(w, params, idx, m, t + h, False, gusts)
    _take_stage(w, m, k4, h)
    for i in range(NX):
        for j in range(m):
            s = w[(k1 + i) * b + j] + 2.0 * w[(k2 + i) * b + j] + 2.0 * w[(k3 + i) * b + j]
            w[(W_XN + i) * b + j] = w[(W_X + i) * b + j] + h / 6.0 * (s + w[(k4 + i) * b + j])


@njit(cache=True)
def _load_block(
    w: np.ndarray, x: np.ndarray, u_m: np.ndarray, params: np.ndarray, idx: np.ndarray, m: int,
) -> None:  # fmt: skip
    """Gather the vehicles ``idx[:m]`` into a block's scratch ``w``: their states (rows
    :data:`W_X`), motor inputs, parameters and whether each is over the deck (its planes are
    :func:`_stage_planes`'s, at each step)."""
    b = BLOCK
    for j in range(m):
        n = idx[j]
        near = over_deck_p(x[n, 0], x[n, 1], params[n])
        w[W_NEAR * b + j] = 1.0 if near else 0.0
        for i in range(NX):
            w[(W_X + i) * b + j] = x[n, i]
        for i in range(4):
            w[(W_UM + i) * b + j] = u_m[n, i]
        for c in range(_BLOCK_COLS.shape[0]):
            w[(W_Q + c) * b + j] = params[n, _BLOCK_COLS[c]]


@njit(cache=True)
def _step_block(
    x: np.ndarray, u_m: np.ndarray, params: np.ndarray, t0: float, dt: float, nsub: int,
    status: np.ndarray, event_t: np.ndarray, event_x: np.ndarray, work: np.ndarray,
    lo: int, hi: int,
) -> None:  # fmt: skip
    """:func:`step_batch` for the vehicles ``lo..hi`` (at most :data:`BLOCK`): those flying
    together, with the vehicles innermost (:func:`_rk4_block`), those on their feet one at a
    time. A vehicle of the block whose RK4 step ends at or below the
    surface, or not finite, goes on from that step's start through :func:`_substeps`, which
    takes the same step again (the same numbers) and finds the touchdown; one whose attitude
    passes the flip limit ends there, as in :func:`_substeps`."""
    b = BLOCK
    idx = np.empty(b, dtype=np.int64)
    m = 0
    for n in range(lo, hi):
        if status[n] == CONTACT:
            status[n] = contact_phase(x[n], params[n], t0, dt, nsub * CONTACT_REFINE, work[n],
                                      event_t[n])  # fmt: skip
        elif status[n] == FLYING:
            idx[m] = n
            m += 1
    if m == 0:
        return
    w = np.empty(W_ROWS * b)
    _load_block(w, x, u_m, params, idx, m)
    gusts = False
    for j in range(m):
        gusts = gusts or params[idx[j], P_TURB] != 0.0
    h = dt / nsub
    t = t0
    for s in range(nsub):
        for j in range(m):
            if w[W_NEAR * b + j] != 0.0:
                planes = _stage_planes(t, h, params[idx[j]], True)
                for k in range(3):
                    for i in range(3):
                        w[(W_PL + 3 * k + i) * b + j] = planes[k][i]
        _rk4_block(w, params, idx, m, t, h, gusts)
        for j in range(m):
            w[W_BAD * b + j] = 0.0
        for i in range(NX):  # x - x is 0 where x is finite, NaN where not
            for j in range(m):
                w[W_BAD * b + j] += w[(W_XN + i) * b + j] - w[(W_XN + i) * b + j]
        keep = 0
        for j in range(m):  # the vehicles that go on together
            n = idx[j]
            ok = w[W_BAD * b + j] == 0.0
            if ok and not _clear_above(w, j):
                # the underside above the surface, the deck's plane as step_one has it
                end = NO_PLANE
                if w[W_NEAR * b + j] != 0.0:
                    end = (w[(W_PL + 6) * b + j], w[(W_PL + 7) * b + j], w[(W_PL + 8) * b + j])
                xn = work[n, 5]
                for i in range(NX):
                    xn[i] = w[(W_XN + i) * b + j]
                c1, _ = clearance_on(xn, t + h, params[n], end)
                ok = c1 > 0.0
            if not ok:  # from this step's start, one vehicle at a time
                for i in range(NX):
                    x[n, i] = w[(W_X + i) * b + j]
                code, te = _substeps(x[n], u_m[n], params[n], t, h, nsub - s, work[n],
                                     event_x[n], w[W_NEAR * b + j] != 0.0)  # fmt: skip
                if code != FLYING:
                    status[n] = code
                    event_t[n] = te
                continue
            if (abs(w[(W_XN + 6) * b + j]) > FLIP_LIMIT
                    or abs(w[(W_XN + 7) * b + j]) > FLIP_LIMIT):  # fmt: skip
                for i in range(NX):
                    x[n, i] = w[(W_XN + i) * b + j]
                    event_x[n, i] = w[(W_XN + i) * b + j]
                status[n] = FLIPPED
                event_t[n] = t + h
                continue
            if keep != j:  # close the gap a vehicle that left made
                idx[keep] = n
                for r in range(W_UM, W_UM + 4 + _BLOCK_COLS.shape[0]):  # inputs, parameters
                    w[r * b + keep] = w[r * b + j]
                w[W_NEAR * b + keep] = w[W_NEAR * b + j]
                for i in range(NX):
                    w[(W_XN + i) * b + keep] = w[(W_XN + i) * b + j]
            for i in range(3):  # the end's plane is the next step's start's
                w[(W_PL + i) * b + keep] = w[(W_PL + 6 + i) * b + j]
            keep += 1
        m = keep
        for i in range(NX):  # the step's end is the next one's start
            for j in range(m):
                w[(W_X + i) * b + j] = w[(W_XN + i) * b + j]
        t += h
    for j in range(m):
        n = idx[j]
        for i in range(NX):
            x[n, i] = w[(W_X + i) * b + j]


@njit(parallel=True, cache=True)
def step_batch(
    x: np.ndarray,
    u_m: np.ndarray,
    params: np.ndarray,
    t0: float,
    dt: float,
    nsub: int,
    status: np.ndarray,
    event_t: np.ndarray,
    event_x: np.ndarray,
    work: np.ndarray,
) -> None:
    """Advance every flying vehicle of the batch by one control step ``dt``.

    Parameters
    ----------
    x : (N, NX) array
        Plant states, updated in place.
    u_m : (N, 4) array
        Motor inputs, held constant over the step (zero-order hold).
    params : (N, NP) array
        True plant parameters (:func:`buoyland.plant.params.pack_plant_params`).
    t0, dt : float
        Time at the start of the step and its length (s).
    nsub : int
        RK4 steps per control step.
    status, event_t, event_x : arrays
        Per-vehicle outcome code, time of the event (touchdown, flip, divergence) and the
        state at that instant; vehicles in CONTACT go on through :func:`contact_phase`, the
        others that are not FLYING are left untouched.
    work : (N, 6, NX) array
        Scratch space.
    """
    n = x.shape[0]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        _step_block(x, u_m, params, t0, dt, nsub, status, event_t, event_x, work,
                    blk * BLOCK, min(n, (blk + 1) * BLOCK))  # fmt: skip
