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
from .contact import contact_wrench_on, feet_clearance_on, judge_contact_on, out_of_reach
from .environment import (
    NO_PLANE,
    deck_plane_p,
    deck_planes_p,
    density_at,
    gravity,
    over_deck_p,
    surface_below,
    surface_from,
    surface_on,
    wind_ned,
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
    P_LIFT,
    P_MASS,
    P_MDIST,
    P_R,
    P_RE,
    P_ROTOR_H,
    P_TAU,
    P_TURB,
    P_UMAX,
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
    :data:`NO_PLANE` to evaluate it here: the same numbers either way."""
    cf, sf = math.cos(x[6]), math.sin(x[6])
    ct, st = math.cos(x[7]), math.sin(x[7])
    cp, sp = math.cos(x[8]), math.sin(x[8])
    _derivative_t(x, u_m, p, t, xd, plane, cf, sf, ct, st, cp, sp)


@njit(cache=True, inline="always")
def _derivative_t(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, xd: np.ndarray,
    plane: tuple[float, float, float], cf: float, sf: float, ct: float, st: float, cp: float,
    sp: float,
) -> None:  # fmt: skip
    """:func:`derivative_on` with the attitude's cosines and sines given."""
    psi = x[8]
    u, v, w = x[3], x[4], x[5]
    pr, qr, rr = x[9], x[10], x[11]

    h = -x[2]
    rho = density_at(h, p)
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
        delta = p[P_GUST_CHI] - psi
        gp = math.cos(delta) * p[P_GUST + 3] - math.sin(delta) * p[P_GUST + 4]
        gq = math.sin(delta) * p[P_GUST + 3] + math.cos(delta) * p[P_GUST + 4]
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
    wn, we = wind_ned(h, p)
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
    _derivative_t(x, u_m, p, t, xd, plane, cf, sf, ct, st, math.cos(x[8]), math.sin(x[8]))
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


@njit(cache=True)
def rk4_on(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t: float, h: float, work: np.ndarray,
    out: np.ndarray, plane0: tuple[float, float, float], plane_mid: tuple[float, float, float],
    plane1: tuple[float, float, float],
) -> None:  # fmt: skip
    """:func:`rk4` with the deck's planes at ``t``, ``t + h / 2`` and ``t + h`` given (or
    :data:`NO_PLANE`): the stages k2 and k3 share a time, and k4's is the next step's k1."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    derivative_on(x, u_m, p, t, k1, plane0)
    for j in range(NX):
        xs[j] = x[j] + 0.5 * h * k1[j]
    derivative_on(xs, u_m, p, t + 0.5 * h, k2, plane_mid)
    for j in range(NX):
        xs[j] = x[j] + 0.5 * h * k2[j]
    derivative_on(xs, u_m, p, t + 0.5 * h, k3, plane_mid)
    for j in range(NX):
        xs[j] = x[j] + h * k3[j]
    derivative_on(xs, u_m, p, t + h, k4, plane1)
    for j in range(NX):
        out[j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True)
def _stage_planes(
    t: float, h: float, p: np.ndarray, near: bool, plane_t: tuple[float, float, float]
) -> tuple[
    tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
]:  # fmt: skip
    """The deck's planes at an RK4 step's times ``t`` (k1), ``t + h / 2`` (k2 and k3) and
    ``t + h`` (k4, the clearance test, the next step's k1), or NO_PLANE when not ``near`` the
    deck: a rolling deck's all three from one cosine and sine a component
    (:func:`deck_planes_p`); another's the start as carried in ``plane_t`` (the last step's
    end, the same time) and the two later ones evaluated."""
    if not near:
        return NO_PLANE, NO_PLANE, NO_PLANE
    if p[P_DECK_TILT] != 0.0:
        return deck_planes_p(t, h, p)
    return plane_t, deck_plane_p(t + 0.5 * h, p), deck_plane_p(t + h, p)


@njit(cache=True)
def _first_plane(t: float, p: np.ndarray, near: bool) -> tuple[float, float, float]:
    """The plane a step starts from for :func:`_stage_planes` (a rolling deck's is made
    there)."""
    return deck_plane_p(t, p) if near and p[P_DECK_TILT] == 0.0 else NO_PLANE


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
    return _substeps(x, u_m, p, t0, dt / nsub, nsub, work, event_x)


@njit(cache=True)
def _substeps(
    x: np.ndarray, u_m: np.ndarray, p: np.ndarray, t0: float, h: float, nsub: int,
    work: np.ndarray, event_x: np.ndarray,
) -> tuple[int, float]:  # fmt: skip
    """:func:`step_one`'s ``nsub`` RK4 steps of length ``h`` from time ``t0``: also the rest
    of a control step that :func:`_step_block` began with the vehicles innermost."""
    t = t0
    xn = work[5]
    # over the deck, its plane (a function of time) is evaluated once for each distinct time
    # of the RK4 stages and the clearance test, not in every one of them; elsewhere the
    # stages evaluate it if they come over the deck
    near = over_deck_p(x[0], x[1], p)
    plane_t = _first_plane(t, p, near)
    for _s in range(nsub):
        plane_t, plane_mid, plane_end = _stage_planes(t, h, p, near, plane_t)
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
        plane_t = plane_end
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
    plane_t = _first_plane(t, p, near)
    for _s in range(nsub):
        plane_t, plane_mid, plane_end = _stage_planes(t, h, p, near, plane_t)
        rk4_on(x, off, p, t, h, work, xn, plane_t, plane_mid, plane_end)
        if not _finite(xn):
            return DIVERGED
        x[:] = xn
        t += h
        plane_t = plane_end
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
    P_MDIST + 2, P_CDAD, P_MASS, P_IXX, P_IYY, P_IZZ,
])  # fmt: skip


def _block_row(col: int) -> int:
    """The row of the gathered block that holds parameter column ``col``."""
    return int(np.flatnonzero(_BLOCK_COLS == col)[0])


Q_RE, Q_G0, Q_R, Q_CT, Q_CMQ = (_block_row(c) for c in (P_RE, P_G0, P_R, P_CT, P_CMQ))
Q_ROTOR_H, Q_TAU, Q_KM, Q_ETA = (_block_row(c) for c in (P_ROTOR_H, P_TAU, P_KM, P_ETA_R3_JT))
Q_ARM, Q_UMAX, Q_GSIGN, Q_GYRO = (_block_row(c) for c in (P_ARM, P_UMAX, P_GSIGN, P_GYRO))
Q_JR, Q_MDIST, Q_CDAD, Q_MASS = (_block_row(c) for c in (P_JR, P_MDIST, P_CDAD, P_MASS))
Q_IXX, Q_IYY, Q_IZZ = (_block_row(c) for c in (P_IXX, P_IYY, P_IZZ))
#: vehicles stepped together with the vehicles innermost (:func:`_step_block`)
BLOCK = 64


@njit(cache=True)
def _derivative_block(
    xs: np.ndarray, um: np.ndarray, q: np.ndarray, params: np.ndarray, idx: np.ndarray,
    m: int, t: float, near: np.ndarray, plane: np.ndarray, tr: np.ndarray, xd: np.ndarray,
) -> None:  # fmt: skip
    """:func:`derivative_on` for ``m`` vehicles at once, stored with the vehicles innermost
    (``xs`` (NX, B) states, ``um`` (4, B) inputs, ``q`` (25, B) their :data:`_BLOCK_COLS`,
    ``idx`` their rows of ``params``; the deck's ``plane`` (3, B) of time ``t`` where ``near``,
    as :func:`step_one` gives it; ``tr`` (10, B) scratch, ``xd`` (NX, B) out), for
    vehicles without turbulence or landing-gear feet. The library calls (the angles' sines
    and cosines, the density's and the wind's power laws, the surface below) come first, a
    vehicle at a time; then the arithmetic, the same expressions as :func:`derivative_on`
    term for term, in a loop over the vehicles that the compiler runs four at a time. The
    numbers are :func:`derivative_on`'s to the bit (``tests/plant/test_plant.py``)."""
    for j in range(m):
        p = params[idx[j]]
        tr[0, j], tr[1, j] = math.cos(xs[6, j]), math.sin(xs[6, j])
        tr[2, j], tr[3, j] = math.cos(xs[7, j]), math.sin(xs[7, j])
        tr[4, j], tr[5, j] = math.cos(xs[8, j]), math.sin(xs[8, j])
        h = -xs[2, j]
        tr[6, j] = density_at(h, p)
        tr[7, j], tr[8, j] = wind_ned(h, p)
        if near[j]:
            tr[9, j], _ = surface_on(xs[0, j], xs[1, j], p, (plane[0, j], plane[1, j], plane[2, j]))
        else:
            tr[9, j], _ = surface_below(t, xs[0, j], xs[1, j], p)
    for j in range(m):
        cf, sf, ct, st, cp, sp = tr[0, j], tr[1, j], tr[2, j], tr[3, j], tr[4, j], tr[5, j]
        rho = tr[6, j]
        u, v, w = xs[3, j], xs[4, j], xs[5, j]
        pr, qr, rr = xs[9, j], xs[10, j], xs[11, j]
        h = -xs[2, j]
        g = gravity(h, q[Q_G0, j], q[Q_RE, j])
        radius = q[Q_R, j]
        area_r2 = math.pi * radius**4
        b = q[Q_CT, j] * rho * area_r2
        d = q[Q_CMQ, j] * rho * area_r2 * radius
        ge = ground_effect_ratio(h + q[Q_ROTOR_H, j] * ct * cf - tr[9, j], radius)
        tau = q[Q_TAU, j]
        km = q[Q_KM, j]
        load = d / q[Q_ETA, j]
        arm = q[Q_ARM, j]
        umax = q[Q_UMAX, j]
        fz = 0.0
        mx = 0.0
        my = 0.0
        mz = 0.0
        om_r = 0.0
        om_r_dot = 0.0
        for i in range(4):
            om = xs[12 + i, j]
            ui = min(max(um[i, j], 0.0), umax)
            omd = -om / tau - load * om * om + ui / (km * tau)
            xd[12 + i, j] = omd
            thrust = b * om * om * ge
            fz += thrust
            mx -= ROTOR_Y[i] * arm * thrust
            my += ROTOR_X[i] * arm * thrust
            mz -= SPIN[i] * d * om * om
            om_r += q[Q_GSIGN + i, j] * om
            om_r_dot += q[Q_GSIGN + i, j] * omd
        jr = q[Q_GYRO, j] * q[Q_JR, j]
        mx += jr * qr * om_r + q[Q_MDIST, j]
        my += -jr * pr * om_r + q[Q_MDIST + 1, j]
        mz += jr * om_r_dot + q[Q_MDIST + 2, j]
        wn, we = tr[7, j], tr[8, j]
        ur = u - (cp * ct * wn + sp * ct * we)
        vr = v - ((cp * st * sf - sp * cf) * wn + (sp * st * sf + cp * cf) * we)
        wr = w - ((cp * st * cf + sp * sf) * wn + (sp * st * cf - cp * sf) * we)
        kd = 0.5 * q[Q_CDAD, j] * rho
        mass = q[Q_MASS, j]
        xd[3, j] = rr * v - qr * w - g * st - kd * ur * abs(ur) / mass
        xd[4, j] = pr * w - rr * u + g * ct * sf - kd * vr * abs(vr) / mass
        xd[5, j] = qr * u - pr * v + g * ct * cf - (fz + kd * wr * abs(wr)) / mass
        xd[0, j], xd[1, j], xd[2, j] = body_to_ned(cf, sf, ct, st, cp, sp, u, v, w)
        xd[6, j] = pr + st / ct * (qr * sf + rr * cf)
        xd[7, j] = qr * cf - rr * sf
        xd[8, j] = (qr * sf + rr * cf) / ct
        ixx, iyy, izz = q[Q_IXX, j], q[Q_IYY, j], q[Q_IZZ, j]
        xd[9, j] = ((iyy - izz) * qr * rr + mx) / ixx
        xd[10, j] = ((izz - ixx) * rr * pr + my) / iyy
        xd[11, j] = ((ixx - iyy) * pr * qr + mz) / izz


@njit(cache=True)
def _rk4_block(
    x: np.ndarray, um: np.ndarray, q: np.ndarray, params: np.ndarray, idx: np.ndarray, m: int,
    t: float, h: float, near: np.ndarray, planes: np.ndarray, k: np.ndarray, xs: np.ndarray,
    tr: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """:func:`rk4_on` for a block (:func:`_derivative_block`), ``k`` (4, NX, B) the stages,
    ``planes`` (3, 3, B) the deck's at ``t``, ``t + h / 2`` and ``t + h`` where ``near``."""
    k1, k2, k3, k4 = k[0], k[1], k[2], k[3]
    _derivative_block(x, um, q, params, idx, m, t, near, planes[0], tr, k1)
    for i in range(NX):
        for j in range(m):
            xs[i, j] = x[i, j] + 0.5 * h * k1[i, j]
    _derivative_block(xs, um, q, params, idx, m, t + 0.5 * h, near, planes[1], tr, k2)
    for i in range(NX):
        for j in range(m):
            xs[i, j] = x[i, j] + 0.5 * h * k2[i, j]
    _derivative_block(xs, um, q, params, idx, m, t + 0.5 * h, near, planes[1], tr, k3)
    for i in range(NX):
        for j in range(m):
            xs[i, j] = x[i, j] + h * k3[i, j]
    _derivative_block(xs, um, q, params, idx, m, t + h, near, planes[2], tr, k4)
    for i in range(NX):
        for j in range(m):
            out[i, j] = x[i, j] + h / 6.0 * (k1[i, j] + 2.0 * k2[i, j] + 2.0 * k3[i, j] + k4[i, j])


@njit(cache=True)
def _step_block(
    x: np.ndarray, u_m: np.ndarray, params: np.ndarray, t0: float, dt: float, nsub: int,
    status: np.ndarray, event_t: np.ndarray, event_x: np.ndarray, work: np.ndarray,
    lo: int, hi: int,
) -> None:  # fmt: skip
    """:func:`step_batch` for the vehicles ``lo..hi``: those flying without turbulence or
    feet together, with the vehicles innermost (:func:`_rk4_block`), the others one at a
    time. A vehicle of the block whose RK4 step ends at or below the surface, or not
    finite, goes on from that step's start through :func:`_substeps`, which takes the same
    step again (the same numbers) and finds the touchdown; one whose attitude passes the
    flip limit ends there, as in :func:`_substeps`."""
    b = hi - lo
    idx = np.empty(b, dtype=np.int64)
    m = 0
    for n in range(lo, hi):
        if status[n] == CONTACT:
            status[n] = contact_phase(x[n], params[n], t0, dt, nsub * CONTACT_REFINE, work[n],
                                      event_t[n])  # fmt: skip
        elif status[n] == FLYING:
            if params[n, P_TURB] == 0.0 and params[n, P_CONTACT] == 0.0:
                idx[m] = n
                m += 1
            else:
                code, te = step_one(x[n], u_m[n], params[n], t0, dt, nsub, work[n], event_x[n])
                if code != FLYING:
                    status[n] = code
                    event_t[n] = te
    if m == 0:
        return
    xb = np.empty((NX, b))
    xn = np.empty((NX, b))
    xs = np.empty((NX, b))
    k = np.empty((4, NX, b))
    um = np.empty((4, b))
    q = np.empty((_BLOCK_COLS.shape[0], b))
    tr = np.empty((10, b))
    near = np.empty(b, dtype=np.bool_)
    planes = np.empty((3, 3, b))  # the deck's at a step's start, middle and end
    for j in range(m):
        n = idx[j]
        # over the deck, its plane once for each distinct time of the stages (step_one)
        near[j] = over_deck_p(x[n, 0], x[n, 1], params[n])
        if near[j]:
            planes[0, 0, j], planes[0, 1, j], planes[0, 2, j] = _first_plane(t0, params[n], True)
        for i in range(NX):
            xb[i, j] = x[n, i]
        for i in range(4):
            um[i, j] = u_m[n, i]
        for c in range(_BLOCK_COLS.shape[0]):
            q[c, j] = params[n, _BLOCK_COLS[c]]
    h = dt / nsub
    t = t0
    for s in range(nsub):
        for j in range(m):
            if near[j]:
                start = (planes[0, 0, j], planes[0, 1, j], planes[0, 2, j])
                p0, p1, p2 = _stage_planes(t, h, params[idx[j]], True, start)
                planes[0, 0, j], planes[0, 1, j], planes[0, 2, j] = p0
                planes[1, 0, j], planes[1, 1, j], planes[1, 2, j] = p1
                planes[2, 0, j], planes[2, 1, j], planes[2, 2, j] = p2
        _rk4_block(xb, um, q, params, idx, m, t, h, near, planes, k, xs, tr, xn)
        keep = 0
        for j in range(m):  # the vehicles that go on together
            n = idx[j]
            ok = _finite(xn[:, j])
            if ok:  # the underside above the surface, the deck's plane as step_one has it
                end = (planes[2, 0, j], planes[2, 1, j], planes[2, 2, j]) if near[j] else NO_PLANE
                c1, _ = clearance_on(xn[:, j], t + h, params[n], end)
                ok = c1 > 0.0
            if not ok:  # from this step's start, one vehicle at a time
                for i in range(NX):
                    x[n, i] = xb[i, j]
                code, te = _substeps(x[n], u_m[n], params[n], t, h, nsub - s, work[n],
                                     event_x[n])  # fmt: skip
                if code != FLYING:
                    status[n] = code
                    event_t[n] = te
                continue
            if abs(xn[6, j]) > FLIP_LIMIT or abs(xn[7, j]) > FLIP_LIMIT:
                for i in range(NX):
                    x[n, i] = xn[i, j]
                    event_x[n, i] = xn[i, j]
                status[n] = FLIPPED
                event_t[n] = t + h
                continue
            idx[keep] = n
            for i in range(NX):
                xb[i, keep] = xn[i, j]
            for i in range(4):
                um[i, keep] = um[i, j]
            for c in range(q.shape[0]):
                q[c, keep] = q[c, j]
            near[keep] = near[j]
            for i in range(3):  # the end's plane is the next step's start's
                planes[0, i, keep] = planes[2, i, j]
            keep += 1
        m = keep
        t += h
    for j in range(m):
        n = idx[j]
        for i in range(NX):
            x[n, i] = xb[i, j]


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
