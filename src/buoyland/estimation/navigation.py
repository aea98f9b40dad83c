"""The in-loop navigation filters, batched: complementary attitude filter and position EKF.

The in-loop estimators, batched over vehicles: attitude complementary filter (Appendix C) and
the position/velocity EKF with accelerometer biases (Section 6-3).

The EKF runs on a **delayed time horizon** (as PX4's EKF2 does): each vehicle's filter state
is the prediction for ``t_j``, ``j = k - D`` with ``D`` the vehicle's camera delay in steps,
the time of validity of the camera fixes that arrive now; a cheap **output predictor** carries
the state to now. Each control step ``k``, for each vehicle:

1. **Record** step ``k``: the output predictor's state for ``t_k`` and the measurements
   (IMU, attitude estimate, barometer, GPS, magnetometer) in a ring of the last ``D + 2``
   steps; a camera fix delivered now is held in the record of its time of validity.
2. **Measurement updates at the horizon** ``t_j``, with that step's records: barometer (Eq.
   6-61), GPS x and y in search mode (each through an innovation gate, below) and the camera
   fix valid there (horizontal position from Eq. 5-13: the known target position minus the
   relative position rotated to NED with the **attitude estimate of t_j**). The thesis left
   the delay unhandled.
3. **The output predictor follows**: its states for ``t_j`` to now move by the filter's
   state less the output's at ``t_j`` (a full correction, so the output is the filter's
   state carried to now by the same state propagation, less the terms of order ``D dt``
   that a correction's velocity leaves to the next steps' corrections).
4. **Prediction** of the horizon to ``t_{j+1}``: Eq. 6-56 for the nine states ``[x, y, z, u,
   v, w, lambda_Ax, lambda_Ay, lambda_Az]`` (accelerometer minus bias, gravity, estimated
   attitude, measured rates, all of ``t_j``), the Jacobian Eq. 6-60, ``Phi = I + F dt + (F
   dt)^2 / 2`` and ``Q_d = G Q G^T dt``: one covariance prediction a step.
5. **Output** the estimate at ``t_k``: the output predictor's position and velocity, the
   attitude of ``t_k``, and the measured body rates; then the output predictor's state
   propagation to ``t_{k+1}`` (Eq. 6-56 without the covariance) and the attitude
   complementary filter (Appendix C): Euler rates from the gyros through Eq. 3-7,
   complemented by the accelerometer's tilt for roll and pitch (time constant
   ``cf_time_constant``) and by the magnetometer for yaw.

**Innovation gating** (an addition to the reference): each measurement whose normalised
innovation squared exceeds the chi-square quantile of ``estimation.gate_probability`` (1
degree of freedom for the barometer, 2 for the camera's and the GPS's x-y pair) is rejected
and counted. After ``estimation.max_rejections`` consecutive rejections of one sensor the
filter takes the measurement after all, with its covariance widened by the innovation (a
filter that has drifted must not lock itself out); such recoveries are counted too.

Updates are scalar and sequential, in the Joseph form. Innovations and their predicted
variances are kept for the reliability tests (camera x, y and barometer, each of the
horizon's step).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import get_thread_id, njit, prange

from ..config import Config
from ..core.frames import wrap_angle
from ..core.streams import normal
from ..sensors.models import CAM_VALID, SP_ACC_B, SensorSuite
from .navigation_model import FILTERS, FilterModel

__all__ = [
    "Navigator",
    "navigate_batch",
    "NAV_LOG",
    "GATED",
    "position_observability",
]

# parameter row
(N_TCF, N_TPSI, N_QACC, N_QB, N_RBARO, N_RCAM, N_CATT, N_G, N_DT, N_DELAY, N_RGPS, N_GPSON,
 N_TGT_N, N_TGT_E, N_GATE1, N_GATE2, N_MAXREJ, N_NS, N_TILT_Q, N_QACCZ,
 N_TRAP, N_RMAG, N_LEVEL, N_QGYRO, N_CFTRAP) = range(25)  # fmt: skip
NNP = 25
#: states held: the nine of Eq. 6-56, then (``FilterModel.attitude_states``) the
#: complementary filter's roll and pitch error (estimate minus truth, rad), which enters both
#: the accelerations and the camera fixes (:func:`_propagate`), and with them
#: (``FilterModel.gps_states``) the GPS's constant error in North and East (m), and with those
#: (``FilterModel.heading_state``) that filter's heading error (rad), in the position's
#: rate and the fixes, measured by the magnetometer
NX_MAX = 14
NP_MAX = NX_MAX * NX_MAX
# state row: attitude (3), x (14) and P (196) of the delayed horizon, innovations [cam x,
# cam y, baro] (3) and S (3), per gated sensor [camera, gps, baro]: rejections (3),
# consecutive rejections (3), recoveries (3); the last camera fix (North, East) and its step
# (3); the previous step's Euler rates and a flag (4); the body velocity's rate held over the
# horizon's last prediction (3); the Euler rates the complementary filter's last step
# integrated (3); the output predictor's state at now (14), its held rate (3) and the sum of
# the corrections it has taken (14)
O_ATT, O_X = 0, 3
O_P = O_X + NX_MAX
O_NU = O_P + NP_MAX
O_S = O_NU + 3
O_REJ, O_CONS, O_REC, O_FIX, O_PREV = O_S + 3, O_S + 6, O_S + 9, O_S + 12, O_S + 15
O_DV = O_PREV + 4
O_CFR = O_DV + 3
O_XO = O_CFR + 3
O_DVO = O_XO + NX_MAX
O_CORR = O_DVO + 3
NNS = O_CORR + NX_MAX
# history per step: the output predictor's state for that step less the corrections taken
# before it (14; with the sum ``O_CORR`` it is that state with every correction since), imu
# (6), attitude (3), baro (1), gps x-y (2), whether the GPS was sampled and enabled (1), the
# magnetometer's heading (1), the camera fix valid at that step (the relative position, 3)
# with a flag, and the attitude's cosines and sines (roll, pitch, yaw: 6), taken once for
# the output's step and read again when the horizon reaches the record
H_XO = 0
H_IMU = H_XO + NX_MAX
H_ATT, H_BARO, H_GPS = H_IMU + 6, H_IMU + 9, H_IMU + 10
H_GUSE, H_MAG, H_CAM = H_IMU + 12, H_IMU + 13, H_IMU + 14
H_CUSE = H_CAM + 3
H_TRIG = H_CUSE + 1
NH = H_TRIG + 6
NAV_LOG = ("nu_cam_x", "nu_cam_y", "nu_baro", "s_cam_x", "s_cam_y", "s_baro")
#: the gated sensors, in the order of the rejection counters
GATED = ("camera", "gps", "baro")
G_CAM, G_GPS, G_BARO = 0, 1, 2
#: the first of the random streams of ``estimation.initial_error = "drawn"``, one per state
INITIAL_STREAM = 50


@njit(cache=True)
def _states(c: np.ndarray) -> int:
    """The states a parameter row runs: 9, 11 with the attitude-error pair, 13 with the GPS's
    error pair too, 14 with the heading error too (a row without the field, as the tests
    build, runs 9)."""
    if c[N_NS] > 13.5:
        return 14
    return 13 if c[N_NS] > 12.5 else (11 if c[N_NS] > 10.5 else 9)


@njit(cache=True)
def _gps_pair_nis(p: np.ndarray, gx: float, gy: float, r: float, ns: int) -> float:
    """NIS of a GPS x-y pair (H rows ``e_0 + e_11``, ``e_1 + e_12`` with the GPS error
    states, ``e_0``, ``e_1`` without)."""
    if ns < 13:
        return _pair_nis(p, gx, gy, r)
    a = p[0, 0] + 2.0 * p[0, 11] + p[11, 11] + r
    b = p[0, 1] + p[0, 12] + p[11, 1] + p[11, 12]
    d = p[1, 1] + 2.0 * p[1, 12] + p[12, 12] + r
    det = a * d - b * b
    return (d * gx * gx - 2.0 * b * gx * gy + a * gy * gy) / det


@njit(cache=True)
def _gps_update(
    x: np.ndarray, p: np.ndarray, j: int, z: float, r: float, ns: int, sc: np.ndarray
) -> None:
    """A GPS fix of position ``j`` (0 North, 1 East): H = e_j, or e_j + e_{11+j} with the GPS
    error states; Joseph form (``sc``: :func:`_joseph`'s scratch)."""
    if ns < 13:
        _scalar_update(x, p, j, z, r, ns, sc)
        return
    k = 11 + j
    ph = sc[0]
    for i in range(ns):
        ph[i] = p[i, j] + p[i, k]
    _joseph(x, p, ph, ph[j] + ph[k] + r, z - x[j] - x[k], ns, sc[1])


@njit(cache=True)
def _tilt_update(
    x: np.ndarray, p: np.ndarray, j: int, a9: float, a10: float, z: float, r: float, ns: int,
    sc: np.ndarray, a13: float = 0.0,
) -> tuple[float, float]:  # fmt: skip
    """Update with a camera fix of position ``j`` (0 North, 1 East) whose error is the
    attitude-error states times their sensitivities (H = e_j + a9 e_9 + a10 e_10, and + a13
    e_13 with the heading error; :func:`_fix_sensitivity`), Joseph form (as
    :func:`_scalar_update`, whose ``p[:, j]`` is here ``P H^T``; ``sc``: :func:`_joseph`'s
    scratch); returns (nu, S)."""
    ph = sc[0]
    for i in range(ns):
        ph[i] = p[i, j] + a9 * p[i, 9] + a10 * p[i, 10]
    if ns >= 14:
        for i in range(ns):
            ph[i] = ph[i] + a13 * p[i, 13]
        s = ph[j] + a9 * ph[9] + a10 * ph[10] + a13 * ph[13] + r
        nu = z - x[j] - a9 * x[9] - a10 * x[10] - a13 * x[13]
    else:
        s = ph[j] + a9 * ph[9] + a10 * ph[10] + r
        nu = z - x[j] - a9 * x[9] - a10 * x[10]
    _joseph(x, p, ph, s, nu, ns, sc[1])
    return nu, s


@njit(cache=True)
def _heading_update(x: np.ndarray, p: np.ndarray, mag: float, psi: float, r: float,
                    ns: int, sc: np.ndarray) -> None:  # fmt: skip
    """The magnetometer's heading ``mag`` against the complementary filter's ``psi``: their
    difference (wrapped, as :func:`_attitude` takes it) measures minus the heading error
    ``e_13`` with the magnetometer's noise ``r`` (H = -e_13); Joseph form (``sc``:
    :func:`_joseph`'s scratch)."""
    z = wrap_angle(mag - psi)
    ph = sc[0]
    for i in range(ns):
        ph[i] = -p[i, 13]
    _joseph(x, p, ph, p[13, 13] + r, z + x[13], ns, sc[1])


@njit(cache=True)
def _rotation_derivatives(
    cf: float, sf: float, ct: float, st: float, cp: float, sp: float,
    bx: float, by: float, bz: float,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """``dT/dphi b`` and ``dT/dtheta b`` in NED (T = T^BN of the attitude whose cosines and
    sines are given): ``(n_phi, e_phi, d_phi, n_theta, e_theta, d_theta)``."""
    n_phi = (cp * st * cf + sp * sf) * by + (-cp * st * sf + sp * cf) * bz
    e_phi = (sp * st * cf - cp * sf) * by + (-sp * st * sf - cp * cf) * bz
    d_phi = ct * cf * by - ct * sf * bz
    n_th = -cp * st * bx + cp * ct * sf * by + cp * ct * cf * bz
    e_th = -sp * st * bx + sp * ct * sf * by + sp * ct * cf * bz
    d_th = -ct * bx - st * sf * by - st * cf * bz
    return n_phi, e_phi, d_phi, n_th, e_th, d_th


@njit(cache=True)
def _fix_sensitivity(
    a: np.ndarray, bx: float, by: float, bz: float
) -> tuple[float, float, float, float]:
    """How a camera fix (Eq. 5-13, ``target - T^BN(a) b``) moves with the attitude estimate's
    roll and pitch error ``e`` (estimate minus truth): the fix is the position minus
    ``(dT/dphi b) e_phi + (dT/dtheta b) e_theta``; returns the North row's and the East row's
    coefficients of ``(e_phi, e_theta)``, ``(n9, n10, e9, e10)``."""
    n_phi, e_phi, _, n_th, e_th, _ = _rotation_derivatives(
        math.cos(a[0]), math.sin(a[0]), math.cos(a[1]), math.sin(a[1]), math.cos(a[2]),
        math.sin(a[2]), bx, by, bz,
    )  # fmt: skip
    return -n_phi, -n_th, -e_phi, -e_th


@njit(cache=True)
def _level_fix_sensitivity(
    psi: float, bx: float, by: float, bz: float
) -> tuple[float, float, float, float]:
    """:func:`_fix_sensitivity` at the level attitude with heading ``psi``
    (``FilterModel.level_fix``): ``(-sin(psi) bz, -cos(psi) bz, cos(psi) bz,
    -sin(psi) bz)`` for ``(n9, n10, e9, e10)``. The terms of the roll and pitch times the
    target's offset (``bx``, ``by``) are left out, so a North fix does not inform the roll,
    nor an East fix the pitch, at zero heading."""
    n_phi, e_phi, _, n_th, e_th, _ = _rotation_derivatives(
        1.0, 0.0, 1.0, 0.0, math.cos(psi), math.sin(psi), bx, by, bz
    )
    return -n_phi, -n_th, -e_phi, -e_th


@njit(cache=True, inline="always")
def _joseph(
    x: np.ndarray, p: np.ndarray, ph: np.ndarray, s: float, nu: float, ns: int, kv: np.ndarray
) -> None:
    """A scalar update in Joseph form over the first ``ns`` states, given ``P H^T`` (not a view
    of ``p``), the innovation's variance ``S`` and the innovation: ``x += K nu``, ``P = (I - K
    H) P (I - K H)^T + K R K^T`` with ``K = P H^T / S`` (so that ``K R K^T = K S K^T - K H P
    H^T K^T``). ``kv`` is scratch for K, each gain divided once, not once per entry of P."""
    for i in range(ns):
        kv[i] = ph[i] / s
    for i in range(ns):
        x[i] += kv[i] * nu
    for i in range(ns):
        ki, phi = kv[i], ph[i]
        for k in range(ns):
            p[i, k] = p[i, k] - ki * ph[k] - phi * kv[k] + ki * kv[k] * s


@njit(cache=True)
def _tilt_pair_s(
    p: np.ndarray, n9: float, n10: float, e9: float, e10: float, r: float, n13: float = 0.0,
    e13: float = 0.0,
) -> tuple[float, float, float]:  # fmt: skip
    """The innovation covariance ``H P H^T + r I`` of a camera fix pair under the
    attitude-error model (H rows ``e_0 + n9 e_9 + n10 e_10 (+ n13 e_13)`` and ``e_1 + e9 e_9 +
    e10 e_10 (+ e13 e_13)``, the heading's terms where they are not zero): its (North,
    North), (North, East) and (East, East) entries."""
    hn = (1.0, 0.0, n9, n10, n13)  # over the states 0, 1, 9, 10, 13
    he = (0.0, 1.0, e9, e10, e13)
    idx = (0, 1, 9, 10, 13)
    m = 4 if n13 == 0.0 and e13 == 0.0 else 5
    a = b = d = 0.0
    for u in range(m):
        for v in range(m):
            puv = p[idx[u], idx[v]]
            a += hn[u] * puv * hn[v]
            b += hn[u] * puv * he[v]
            d += he[u] * puv * he[v]
    return a + r, b, d + r


@njit(cache=True)
def _tilt_pair_nis(
    p: np.ndarray, n9: float, n10: float, e9: float, e10: float, nu_x: float, nu_y: float,
    r: float, n13: float = 0.0, e13: float = 0.0,
) -> float:  # fmt: skip
    """NIS of a camera fix pair under the attitude-error model (:func:`_tilt_pair_s`)."""
    a, b, d = _tilt_pair_s(p, n9, n10, e9, e10, r, n13, e13)
    det = a * d - b * b
    return (d * nu_x * nu_x - 2.0 * b * nu_x * nu_y + a * nu_y * nu_y) / det


@njit(cache=True)
def _body_acceleration(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray
) -> tuple[float, float, float]:
    """The body-axis velocity's rate of Eq. 6-56 (accelerometer less its bias, gravity through
    the attitude, the rates' cross products) at the state ``x``; with the attitude-error
    states, gravity through the true attitude (the estimate less its error)."""
    cf, sf = math.cos(att[0]), math.sin(att[0])
    ct, st = math.cos(att[1]), math.sin(att[1])
    return _body_acceleration_t(x, imu, cf, sf, ct, st, c)


@njit(cache=True, inline="always")
def _body_acceleration_t(
    x: np.ndarray, imu: np.ndarray, cf: float, sf: float, ct: float, st: float, c: np.ndarray
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_body_acceleration` with the roll's and the pitch's cosine and sine given."""
    g = c[N_G]
    pr, qr, rr = imu[3], imu[4], imu[5]
    u, v, w = x[3], x[4], x[5]
    ax, ay, az = imu[0] - x[6], imu[1] - x[7], imu[2] - x[8]
    du = ax - g * st - qr * w + rr * v
    dv = ay + g * ct * sf - rr * u + pr * w
    dw = az + g * ct * cf - pr * v + qr * u
    if _states(c) >= 11:
        e_phi, e_th = x[9], x[10]
        du += g * ct * e_th
        dv += g * (st * sf * e_th - ct * cf * e_phi)
        dw += g * (st * cf * e_th + ct * sf * e_phi)
    return du, dv, dw


@njit(cache=True)
def _trapezoid(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray, d_prev: np.ndarray
) -> None:
    """``FilterModel.accel_trapezoid``: the velocity predicted over the last step
    with the rate then held (``d_prev``) is corrected to the mean of that rate and this
    step's, from this step's IMU: ``v += dt (d_now - d_prev) / 2``."""
    cf, sf = math.cos(att[0]), math.sin(att[0])
    ct, st = math.cos(att[1]), math.sin(att[1])
    _trapezoid_t(x, imu, cf, sf, ct, st, c, d_prev)


@njit(cache=True, inline="always")
def _trapezoid_t(
    x: np.ndarray, imu: np.ndarray, cf: float, sf: float, ct: float, st: float, c: np.ndarray,
    d_prev: np.ndarray,
) -> None:  # fmt: skip
    """:func:`_trapezoid` with the roll's and the pitch's cosine and sine given."""
    du, dv, dw = _body_acceleration_t(x, imu, cf, sf, ct, st, c)
    half = 0.5 * c[N_DT]
    x[3] += half * (du - d_prev[0])
    x[4] += half * (dv - d_prev[1])
    x[5] += half * (dw - d_prev[2])


@njit(cache=True)
def _propagate(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray, f: np.ndarray,
    mag: float = 0.0,
) -> tuple[float, float, float]:  # fmt: skip
    """Eq. 6-56 state propagation over one step, and F of Eq. 6-60 into ``f``; returns the
    body-axis velocity's rate it held over the step. ``mag``, the magnetometer's heading of
    the step, moves the heading error (14 states)."""
    return _propagate_n(x, imu, att, c, f, mag, _states(c), True)


@njit(cache=True)
def _propagate_output(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray, f: np.ndarray, mag: float
) -> tuple[float, float, float]:  # fmt: skip
    """The output predictor's step: :func:`_propagate`'s state propagation without F."""
    ns = _states(c)
    if ns == 9:
        return _propagate_n(x, imu, att, c, f, mag, 9, False)
    return _propagate_n(x, imu, att, c, f, mag, ns, False)


@njit(cache=True, inline="always")
def _propagate_n(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray, f: np.ndarray, mag: float,
    ns: int, with_f: bool,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_propagate` over ``ns`` states, and F only ``with_f``; inlined into its
    callers, so that the constant count of :func:`_predict9` bounds its loops at compile
    time."""
    return _propagate_t(x, imu, att, _trig(att), c, f, mag, ns, with_f)


@njit(cache=True, inline="always")
def _trig(att: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """The cosines and sines of roll, pitch and yaw: ``(cf, sf, ct, st, cp, sp)``."""
    return (math.cos(att[0]), math.sin(att[0]), math.cos(att[1]), math.sin(att[1]),
            math.cos(att[2]), math.sin(att[2]))  # fmt: skip


@njit(cache=True, inline="always")
def _propagate_t(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray,
    trig: tuple[float, float, float, float, float, float], c: np.ndarray, f: np.ndarray,
    mag: float, ns: int, with_f: bool,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_propagate_n` with the attitude's cosines and sines given (:func:`_trig`)."""
    dt, g = c[N_DT], c[N_G]
    phi, th, psi = att[0], att[1], att[2]
    cf, sf, ct, st, cp, sp = trig
    pr, qr, rr = imu[3], imu[4], imu[5]
    u, v, w = x[3], x[4], x[5]
    t = (
        (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
        (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
        (-st, ct * sf, ct * cf),
    )  # fmt: skip  T^BN
    # the rate of :func:`_body_acceleration`, written out here: called from here, it made the
    # filter 5-20 % slower (measured); tests/estimation/test_navigation.py holds the two equal
    ax, ay, az = imu[0] - x[6], imu[1] - x[7], imu[2] - x[8]
    du = ax - g * st - qr * w + rr * v
    dv = ay + g * ct * sf - rr * u + pr * w
    dw = az + g * ct * cf - pr * v + qr * u
    rot = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    vn_m = ve_m = 0.0
    if ns >= 11:
        e_phi, e_th = x[9], x[10]
        # gravity through the true attitude: the estimate less its error
        du += g * ct * e_th
        dv += g * (st * sf * e_th - ct * cf * e_phi)
        dw += g * (st * cf * e_th + ct * sf * e_phi)
        # the error's own motion: the complementary filter's correction toward the
        # accelerometer's tilt (Appendix C, as :func:`_attitude` applies it) is known, the
        # true attitude does not follow it; the gyro noise is the pair's process noise
        ra, rb, rc = imu[0], imu[1], imu[2]
        x[9] += dt * (math.atan2(-rb, -rc) - phi) / c[N_TCF]
        x[10] += dt * (math.atan2(ra, math.sqrt(rb * rb + rc * rc)) - th) / c[N_TCF]
        # the body velocity turned to NED by the true attitude, not the estimate: the turn's
        # derivatives at the step's mean velocity, for the state and for F alike
        um, vm, wm = u + 0.5 * dt * du, v + 0.5 * dt * dv, w + 0.5 * dt * dw
        rot = _rotation_derivatives(cf, sf, ct, st, cp, sp, um, vm, wm)
        for i in range(3):
            x[i] -= dt * (rot[i] * e_phi + rot[3 + i] * e_th)
        if ns >= 14:
            # the heading error turns the NED velocity: dT/dpsi b = (-b_East, b_North, 0) of
            # the NED velocity T b at the step's mean; the complementary filter's correction
            # toward the magnetometer (Appendix C) moves the error as it moves the estimate
            e_psi = x[13]
            vn_m = t[0][0] * um + t[0][1] * vm + t[0][2] * wm
            ve_m = t[1][0] * um + t[1][1] * vm + t[1][2] * wm
            x[0] += dt * ve_m * e_psi
            x[1] -= dt * vn_m * e_psi
            x[13] += dt * wrap_angle(mag - psi) / c[N_TPSI]
    for i in range(3):
        x[i] += dt * (
            t[i][0] * (u + 0.5 * dt * du)
            + t[i][1] * (v + 0.5 * dt * dv)
            + t[i][2] * (w + 0.5 * dt * dw)
        )
    x[3] += dt * du
    x[4] += dt * dv
    x[5] += dt * dw
    if not with_f:
        return du, dv, dw
    # F of Eq. 6-60 (and the attitude-error pair's gravity terms; the pair's own motion does
    # not depend on it: a random walk with a known input)
    for i in range(ns):  # the states in use: no product reads beyond them
        for j in range(ns):
            f[i, j] = 0.0
    if ns >= 11:
        for i in range(3):
            f[i, 9], f[i, 10] = -rot[i], -rot[3 + i]
        f[3, 10] = g * ct
        f[4, 9], f[4, 10] = -g * ct * cf, g * st * sf
        f[5, 9], f[5, 10] = g * ct * sf, g * st * cf
    if ns >= 14:
        f[0, 13], f[1, 13] = ve_m, -vn_m
    for i in range(3):
        for j in range(3):
            f[i, 3 + j] = t[i][j]
        f[3 + i, 6 + i] = -1.0
    f[3, 4], f[3, 5] = rr, -qr
    f[4, 3], f[4, 5] = -rr, pr
    f[5, 3], f[5, 4] = qr, -pr
    return du, dv, dw


@njit(cache=True)
def _add_process_noise(p: np.ndarray, c: np.ndarray, x: np.ndarray) -> None:
    """:func:`_add_process_noise_n` over the row's states."""
    _add_process_noise_n(p, c, x, _states(c))


@njit(cache=True, inline="always")
def _add_process_noise_n(p: np.ndarray, c: np.ndarray, x: np.ndarray, ns: int) -> None:
    """Q_d of Eq. 6-60 added to the propagated covariance, which is then made symmetric.

    With ``FilterModel.gyro_velocity_noise`` (``N_QGYRO``, the gyro noise's intensity
    sigma_g^2 dt), the body velocity ``x[3:6]`` adds the gyro noise ``n`` that its rate's
    ``-omega x v`` carries: ``dt M n`` with ``M = [v]_x`` (rows u, v, w; columns p, q, r),
    whose covariance is ``M M^T = |v|^2 I - v v^T``. The complementary filter integrates the
    same samples into its roll, pitch and heading: with the error states the velocity's
    error is correlated with theirs, by ``-M`` times the identity of their small-angle noise
    (as the pair's own ``N_TILT_Q``; minus, as the noise moves the true attitude error and
    the states' error is the state less it). The position's share (a step of it is dt / 2 of the
    velocity's) is left out, as the heading's rotation of the accelerometer's is."""
    dt = c[N_DT]
    for i in range(3):
        q_acc = (c[N_QACC] if i < 2 else c[N_QACCZ]) * dt  # the body x-y axes, then z
        p[3 + i, 3 + i] += q_acc
        p[i, i] += q_acc * dt * dt / 3.0
        p[i, 3 + i] += q_acc * dt / 2.0
        p[3 + i, i] += q_acc * dt / 2.0
        p[6 + i, 6 + i] += c[N_QB] * dt
    for i in range(9, min(ns, 11)):  # the attitude-error pair; the GPS's error is constant
        p[i, i] += c[N_TILT_Q] * dt
    if ns >= 14:  # the heading error: the yaw gyro's noise, as the pair's
        p[13, 13] += c[N_TILT_Q] * dt
    if c[N_QGYRO] > 0.0:
        q = c[N_QGYRO] * dt
        u, v, w = x[3], x[4], x[5]
        m = ((0.0, -w, v), (w, 0.0, -u), (-v, u, 0.0))
        for i in range(3):
            for j in range(3):
                p[3 + i, 3 + j] += q * (m[i][0] * m[j][0] + m[i][1] * m[j][1] + m[i][2] * m[j][2])
            # the same samples' noise moves the true attitude errors, so the states' errors
            # (the state less the true error) by minus it: the covariance's sign is minus
            if ns >= 11:
                p[3 + i, 9] -= q * m[i][0]
                p[9, 3 + i] -= q * m[i][0]
                p[3 + i, 10] -= q * m[i][1]
                p[10, 3 + i] -= q * m[i][1]
            if ns >= 14:  # and the heading error
                p[3 + i, 13] -= q * m[i][2]
                p[13, 3 + i] -= q * m[i][2]
    for i in range(ns):
        for j in range(i + 1, ns):
            m = 0.5 * (p[i, j] + p[j, i])
            p[i, j] = m
            p[j, i] = m


@njit(cache=True)
def _predict(
    x: np.ndarray,
    p: np.ndarray,
    imu: np.ndarray,
    att: np.ndarray,
    c: np.ndarray,
    f: np.ndarray,
    tmp: np.ndarray,
    mag: float = 0.0,
) -> tuple[float, float, float]:
    """:func:`_predict_n` over the row's states: the nine-state filter's own compiled copy
    (:func:`_predict9`), or the general one."""
    ns = _states(c)
    if ns == 9:
        return _predict9(x, p, imu, att, c, f, tmp, mag)
    return _predict_n(x, p, imu, att, c, f, tmp, mag, ns)


@njit(cache=True)
def _predict9(
    x: np.ndarray, p: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray,
    f: np.ndarray, tmp: np.ndarray, mag: float,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_predict_n` compiled for nine states (the default filter): with the count a
    constant, every loop's bounds are known at compile time and the products unroll, 30 %
    faster than with the count read from the row (450 against 638 ns a prediction,
    ``benchmarks/bench_filter.py``), with the same numbers to the bit: the bounds change no
    term of a sum, nor its order. It costs about 4 s more compilation (``buoyland compile``)."""
    return _predict_n(x, p, imu, att, c, f, tmp, mag, 9)


@njit(cache=True, inline="always")
def _predict_n(
    x: np.ndarray,
    p: np.ndarray,
    imu: np.ndarray,
    att: np.ndarray,
    c: np.ndarray,
    f: np.ndarray,
    tmp: np.ndarray,
    mag: float,
    ns: int,
) -> tuple[float, float, float]:
    """Eq. 6-56 state propagation and Eq. 6-60 covariance propagation over one step.

    F is sparse in 3 x 3 blocks, ``[[0, T, 0], [0, W, -I], [0, 0, 0]]`` (T the body-to-NED
    rotation, W the rates' cross-product matrix), so Phi's first and last block columns hold
    the identity only; with the error states, rows 0..5 also reach their columns (the
    position's rate through the true attitude, gravity), and their own rows are zero. The
    products below visit the terms that can be nonzero, in the order of the dense products
    (the oracle ``_predict_dense`` of ``tests/estimation/test_navigation.py``); the terms left
    out are exact zeros, so the result is the dense one bit for bit, at about a third of the
    multiplications (3 x 81 + 2 x 378
    + ... against 3 x 729). Returns the body velocity's rate held over the step."""
    d = _propagate_n(x, imu, att, c, f, mag, ns, True)
    dt = c[N_DT]
    # Phi = I + F dt + (F dt)^2 / 2, into tmp[0]: F's columns 0..2 and its rows from 6 on
    # are zero, so Phi is the identity there, and (F F)[i, j] sums over k = 3..5 only (the
    # error states' rows of F are zero too): the terms left out add exact zeros
    phi_m = tmp[0]
    for i in range(ns):
        for j in range(ns):
            phi_m[i, j] = 1.0 if i == j else 0.0
    for i in range(6):
        for j in range(3, ns):
            acc = 0.0
            for k in range(3, 6):
                acc += f[i, k] * f[k, j]
            phi_m[i, j] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt
    # P = Phi P Phi^T + Q_d; row i of Phi can be nonzero at i itself (rows 0..2 and 6..)
    # and at 3..8 and the pair's 9..10 (rows 0..5)
    a = tmp[1]
    for i in range(ns):
        lo = 3 if i < 6 else 9
        hi = ns if i < 6 else 9  # the error states' columns, after the nine
        for j in range(ns):
            acc = 0.0
            if i < 3 or i >= 6:
                acc += phi_m[i, i] * p[i, j]
            for k in range(lo, 9):
                acc += phi_m[i, k] * p[k, j]
            for k in range(9, hi):
                acc += phi_m[i, k] * p[k, j]
            a[i, j] = acc
    for i in range(ns):
        for j in range(ns):
            lo = 3 if j < 6 else 9
            hi = ns if j < 6 else 9
            acc = 0.0
            if j < 3 or j >= 6:
                acc += a[i, j] * phi_m[j, j]
            for k in range(lo, 9):
                acc += a[i, k] * phi_m[j, k]
            for k in range(9, hi):
                acc += a[i, k] * phi_m[j, k]
            p[i, j] = acc
    _add_process_noise_n(p, c, x, ns)
    return d


@njit(cache=True, inline="always")
def _scalar_update(
    x: np.ndarray, p: np.ndarray, j: int, z: float, r: float, ns: int, sc: np.ndarray
) -> tuple[float, float]:
    """Update with a measurement of state ``j`` (H = e_j), Joseph form, over the first ``ns``
    states (``sc``: :func:`_joseph`'s scratch); returns (nu, S)."""
    s = p[j, j] + r
    nu = z - x[j]
    ph = sc[0]
    for i in range(ns):
        ph[i] = p[i, j]
    _joseph(x, p, ph, s, nu, ns, sc[1])  # (I - K e_j^T) P (I - e_j K^T) + K R K^T
    return nu, s


@njit(cache=True, inline="always")
def _euler_rates(
    sf: float, cf: float, tt: float, ct: float, imu: np.ndarray
) -> tuple[float, float, float]:
    """Eq. 3-7: the Euler angles' rates from the IMU's body rates ``imu[3:6]``, at the roll
    whose sine and cosine are ``sf``, ``cf`` and the pitch whose tangent and cosine are
    ``tt``, ``ct``."""
    p, q, r = imu[3], imu[4], imu[5]
    return p + sf * tt * q + cf * tt * r, cf * q - sf * r, (sf * q + cf * r) / ct


@njit(cache=True)
def _attitude(
    att: np.ndarray, prev: np.ndarray, imu: np.ndarray, mag: float, c: np.ndarray
) -> tuple[float, float, float]:
    """Appendix C complementary filter, one step from ``t_k`` to ``t_{k+1}``.

    The Euler rates (Eq. 3-7) are integrated with the two-step Adams-Bashforth rule, ``(3 e_k -
    e_{k-1}) / 2``, from this step's and the previous step's (``prev``, updated); forward Euler
    lags half a step, 0.035 rad at 7 rad/s and 100 Hz. Returns the rates integrated, which
    :func:`_attitude_trapezoid` corrects at the next sample.
    """
    return _attitude_t(att, prev, imu, mag, c, math.sin(att[0]), math.cos(att[0]),
                       math.cos(att[1]))  # fmt: skip


@njit(cache=True, inline="always")
def _attitude_t(
    att: np.ndarray, prev: np.ndarray, imu: np.ndarray, mag: float, c: np.ndarray, sf: float,
    cf: float, ct: float,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_attitude` with the roll's sine and cosine and the pitch's cosine given."""
    dt = c[N_DT]
    phi, th = att[0], att[1]
    phid, thd, psid = _euler_rates(sf, cf, math.tan(th), ct, imu)
    if prev[3] < 0.5:  # the first step: Euler
        prev[0], prev[1], prev[2], prev[3] = phid, thd, psid, 1.0
    rates = (1.5 * phid - 0.5 * prev[0], 1.5 * thd - 0.5 * prev[1], 1.5 * psid - 0.5 * prev[2])
    prev[0], prev[1], prev[2] = phid, thd, psid
    ax, ay, az = imu[0], imu[1], imu[2]
    phi_acc = math.atan2(-ay, -az)
    th_acc = math.atan2(ax, math.sqrt(ay * ay + az * az))
    att[0] += dt * (rates[0] + (phi_acc - phi) / c[N_TCF])
    att[1] += dt * (rates[1] + (th_acc - th) / c[N_TCF])
    att[2] += dt * (rates[2] + wrap_angle(mag - att[2]) / c[N_TPSI])
    att[2] = wrap_angle(att[2])
    return rates


@njit(cache=True, inline="always")
def _attitude_trapezoid(
    att: np.ndarray, prev: np.ndarray, used: np.ndarray, imu: np.ndarray, c: np.ndarray,
    sf: float, cf: float, ct: float,
) -> None:  # fmt: skip
    """``FilterModel.rate_trapezoid``: the complementary filter's last step, taken with the
    Adams-Bashforth rates ``used``, is corrected with this step's sample to the mean of the
    last sample's Euler rates (``prev``) and this one's, evaluated at the attitude so
    predicted (Heun's rule): ``a += dt ((e_k + e_k+1) / 2 - used)``. The rule's error over a
    step is a fifth of Adams-Bashforth's (1/12 against 5/12 of dt^3 times the rates'
    curvature). ``sf``, ``cf``, ``ct``: that attitude's roll sine and cosine and pitch
    cosine, as the accelerometer's trapezoid takes them."""
    dt = c[N_DT]
    now = _euler_rates(sf, cf, math.tan(att[1]), ct, imu)
    for i in range(3):
        att[i] += dt * (0.5 * (prev[i] + now[i]) - used[i])
    att[2] = wrap_angle(att[2])


@njit(cache=True)
def _pair_nis(p: np.ndarray, nu_x: float, nu_y: float, r: float) -> float:
    """NIS of an x-y position pair with measurement variance ``r`` on each axis."""
    a, b, d = p[0, 0] + r, p[0, 1], p[1, 1] + r
    det = a * d - b * b
    return (d * nu_x * nu_x - 2.0 * b * nu_x * nu_y + a * nu_y * nu_y) / det


@njit(cache=True)
def _gate(st: np.ndarray, sensor: int, nis: float, gate: float, max_rej: float) -> int:
    """Gate decision with counting: 0 rejected, 1 accepted, 2 accepted after
    ``max_rej`` consecutive rejections (a recovery, with the covariance widened)."""
    if nis <= gate:
        st[O_CONS + sensor] = 0.0
        return 1
    st[O_REJ + sensor] += 1.0
    st[O_CONS + sensor] += 1.0
    if st[O_CONS + sensor] >= max_rej:
        st[O_CONS + sensor] = 0.0
        st[O_REC + sensor] += 1.0
        return 2
    return 0


@njit(cache=True)
def _updates(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, st: np.ndarray, c: np.ndarray, sc: np.ndarray
) -> None:
    """The barometer, GPS and magnetometer updates of the horizon's step ``h``
    (:func:`_updates_n`); for nine states, compiled with that count a constant (as
    :func:`_predict9`)."""
    ns = _states(c)
    if ns == 9:
        _updates9(x, p, h, st, c, sc)
    else:
        _updates_n(x, p, h, st, c, sc, ns)


@njit(cache=True)
def _updates9(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, st: np.ndarray, c: np.ndarray, sc: np.ndarray
) -> None:
    """:func:`_updates_n` for nine states."""
    _updates_n(x, p, h, st, c, sc, 9)


@njit(cache=True, inline="always")
def _updates_n(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, st: np.ndarray, c: np.ndarray, sc: np.ndarray,
    ns: int,
) -> None:  # fmt: skip
    """The barometer (gated, 1 degree of freedom), the GPS's x-y pair where it was sampled
    and enabled (gated, 2 degrees of freedom) and, with the heading state, the magnetometer,
    over ``ns`` states (``sc``: :func:`_joseph`'s scratch); the barometer's innovation and
    its variance into the state row's log."""
    max_rej = c[N_MAXREJ]
    s_b = p[2, 2] + c[N_RBARO]
    nu_b = -h[H_BARO] - x[2]
    use = _gate(st, G_BARO, nu_b * nu_b / s_b, c[N_GATE1], max_rej)
    widen = nu_b * nu_b if use == 2 else 0.0
    st[O_NU + 2], st[O_S + 2] = nu_b, s_b + widen
    if use > 0:
        p[2, 2] += widen
        _scalar_update(x, p, 2, -h[H_BARO], c[N_RBARO], ns, sc)
    if h[H_GUSE] > 0.5:
        gx, gy = h[H_GPS] - x[0], h[H_GPS + 1] - x[1]
        if ns >= 13:  # less the GPS's own error, as estimated
            gx, gy = gx - x[11], gy - x[12]
        use = _gate(st, G_GPS, _gps_pair_nis(p, gx, gy, c[N_RGPS], ns), c[N_GATE2], max_rej)
        if use > 0:
            if use == 2:
                p[0, 0] += gx * gx
                p[1, 1] += gy * gy
            _gps_update(x, p, 0, h[H_GPS], c[N_RGPS], ns, sc)
            _gps_update(x, p, 1, h[H_GPS + 1], c[N_RGPS], ns, sc)
    if ns >= 14:
        _heading_update(x, p, h[H_MAG], h[H_ATT + 2], c[N_RMAG], ns, sc)


@njit(cache=True)
def _camera_update(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, st: np.ndarray, c: np.ndarray, sc: np.ndarray,
    valid: float,
) -> None:  # fmt: skip
    """The camera fix of the horizon's step ``h`` (taken at step ``valid``), gated (2 degrees
    of freedom): the horizontal position of Eq. 5-13, the believed target position less the
    relative position rotated to NED with the attitude estimate of that step; the fix, its
    innovations and their variances into the state row."""
    nst = _states(c)
    a = h[H_ATT : H_ATT + 3]
    cf_, sf_ = math.cos(a[0]), math.sin(a[0])
    ct_, st_ = math.cos(a[1]), math.sin(a[1])
    cp_, sp_ = math.cos(a[2]), math.sin(a[2])
    bx, by, bz = h[H_CAM], h[H_CAM + 1], h[H_CAM + 2]
    rn = cp_ * ct_ * bx + (cp_ * st_ * sf_ - sp_ * cf_) * by + (cp_ * st_ * cf_ + sp_ * sf_) * bz
    re = sp_ * ct_ * bx + (sp_ * st_ * sf_ + cp_ * cf_) * by + (sp_ * st_ * cf_ - cp_ * sf_) * bz
    rng = math.sqrt(bx * bx + by * by + bz * bz)
    # the attitude error as white noise of the fix, or as the attitude-error states
    r_cam = c[N_RCAM] + (c[N_CATT] * rng) ** 2 if nst == 9 else c[N_RCAM]
    n9 = n10 = e9 = e10 = n13 = e13 = 0.0
    if nst >= 11 and c[N_LEVEL] > 0.5:  # at the level attitude, the heading kept
        n9, n10, e9, e10 = _level_fix_sensitivity(a[2], bx, by, bz)
    elif nst >= 11:
        n9, n10, e9, e10 = _fix_sensitivity(a, bx, by, bz)
    if nst >= 14:  # the heading error turns the relative position: -dT/dpsi b
        n13, e13 = re, -rn
    zx, zy = c[N_TGT_N] - rn, c[N_TGT_E] - re
    st[O_FIX], st[O_FIX + 1], st[O_FIX + 2] = zx, zy, valid
    if nst == 9:
        nu_x, nu_y = zx - x[0], zy - x[1]
        nis = _pair_nis(p, nu_x, nu_y, r_cam)
    else:  # the fix's error: the attitude-error states through the rotation
        nu_x = zx - x[0] - n9 * x[9] - n10 * x[10]
        nu_y = zy - x[1] - e9 * x[9] - e10 * x[10]
        if nst >= 14:
            nu_x -= n13 * x[13]
            nu_y -= e13 * x[13]
        nis = _tilt_pair_nis(p, n9, n10, e9, e10, nu_x, nu_y, r_cam, n13, e13)
    use = _gate(st, G_CAM, nis, c[N_GATE2], c[N_MAXREJ])
    if use == 2:
        p[0, 0] += nu_x * nu_x
        p[1, 1] += nu_y * nu_y
    if use > 0 and nst == 9:
        nu_x, s_x = _scalar_update(x, p, 0, zx, r_cam, 9, sc)
        nu_y, s_y = _scalar_update(x, p, 1, zy, r_cam, 9, sc)
    elif use > 0:
        nu_x, s_x = _tilt_update(x, p, 0, n9, n10, zx, r_cam, nst, sc, n13)
        nu_y, s_y = _tilt_update(x, p, 1, e9, e10, zy, r_cam, nst, sc, e13)
    elif nst == 9:
        s_x, s_y = p[0, 0] + r_cam, p[1, 1] + r_cam
    else:
        s_x, _, s_y = _tilt_pair_s(p, n9, n10, e9, e10, r_cam, n13, e13)
    st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = nu_x, nu_y, s_x, s_y


#: vehicles whose nine-state covariance predictions run together (:func:`_covariance_block`)
NAV_BLOCK = 32


@njit(cache=True)
def _phi_rows(f: np.ndarray, dt: float, phi: np.ndarray, v: int) -> None:
    """Phi's rows 0..5 over columns 3..8 of the nine-state filter, into ``phi[:, :, v]``
    ((6, 6, B)), as :func:`_predict_n` builds them: the rest of Phi is the identity."""
    for i in range(6):
        for j in range(3, 9):
            acc = 0.0
            for k in range(3, 6):
                acc += f[i, k] * f[k, j]
            phi[i, j - 3, v] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt


@njit(cache=True)
def _covariance_block(phi: np.ndarray, pb: np.ndarray, ab: np.ndarray, m: int) -> None:
    """``P = Phi P Phi^T`` of :func:`_predict_n` for ``m`` nine-state filters at once, stored
    with the vehicles innermost (``phi`` (6, 6, B) from :func:`_phi_rows`, ``pb`` (9, 9, B) the
    covariances, overwritten; ``ab`` (9, 9, B) scratch), so that the compiler runs the
    products several vehicles at a time. Each element is the sum of :func:`_predict_n` in its
    order, with the identity's ones (exact products), so the numbers are its to the bit
    (``tests/estimation/test_navigation.py``)."""
    for i in range(9):  # A = Phi P: row i of Phi is its own one (rows 0..2, 6..8), 3..8
        for j in range(9):
            for v in range(m):
                acc = 0.0
                if i < 3 or i >= 6:
                    acc += pb[i, j, v]
                if i < 6:
                    for k in range(3, 9):
                        acc += phi[i, k - 3, v] * pb[k, j, v]
                ab[i, j, v] = acc
    for i in range(9):  # P = A Phi^T
        for j in range(9):
            for v in range(m):
                acc = 0.0
                if j < 3 or j >= 6:
                    acc += ab[i, j, v]
                if j < 6:
                    for k in range(3, 9):
                        acc += ab[i, k, v] * phi[j, k - 3, v]
                pb[i, j, v] = acc


@njit(cache=True)
def _noise_block(pb: np.ndarray, qv: np.ndarray, m: int) -> None:
    """:func:`_add_process_noise_n` for ``m`` nine-state filters at once (``pb`` (9, 9, B) as
    :func:`_covariance_block` leaves it; ``qv`` (8, B) each vehicle's ``N_QACC``,
    ``N_QACCZ``, ``N_QB``, ``N_QGYRO`` and ``N_DT``, then its body velocity ``u, v, w``), the
    same expressions in the same order: the numbers are its to the bit."""
    for i in range(3):
        for v in range(m):
            dt = qv[4, v]
            q_acc = (qv[0, v] if i < 2 else qv[1, v]) * dt
            pb[3 + i, 3 + i, v] += q_acc
            pb[i, i, v] += q_acc * dt * dt / 3.0
            pb[i, 3 + i, v] += q_acc * dt / 2.0
            pb[3 + i, i, v] += q_acc * dt / 2.0
            pb[6 + i, 6 + i, v] += qv[2, v] * dt
    for v in range(m):
        if qv[3, v] > 0.0:
            q = qv[3, v] * qv[4, v]
            u, vv, w = qv[5, v], qv[6, v], qv[7, v]
            mm = ((0.0, -w, vv), (w, 0.0, -u), (-vv, u, 0.0))
            for i in range(3):
                for j in range(3):
                    pb[3 + i, 3 + j, v] += q * (
                        mm[i][0] * mm[j][0] + mm[i][1] * mm[j][1] + mm[i][2] * mm[j][2]
                    )
    for i in range(9):
        for j in range(i + 1, 9):
            for v in range(m):
                h = 0.5 * (pb[i, j, v] + pb[j, i, v])
                pb[i, j, v] = h
                pb[j, i, v] = h


@njit(cache=True, inline="always")
def _predict9_into(
    x: np.ndarray, p: np.ndarray, imu: np.ndarray, att: np.ndarray,
    trig: tuple[float, float, float, float, float, float], c: np.ndarray, f: np.ndarray,
    mag: float, phi: np.ndarray, pb: np.ndarray, qv: np.ndarray, v: int,
) -> tuple[float, float, float]:  # fmt: skip
    """:func:`_predict9` of one vehicle for a block: the state propagated now, and what its
    covariance's prediction needs (Phi's rows, P, the noise's parameters and the propagated
    body velocity) put in the block's slot ``v`` for :func:`_predict_block`."""
    d = _propagate_t(x, imu, att, trig, c, f, mag, 9, True)
    _phi_rows(f, c[N_DT], phi, v)
    for i in range(9):
        for k in range(9):
            pb[i, k, v] = p[i, k]
    qv[0, v], qv[1, v], qv[2, v], qv[3, v] = c[N_QACC], c[N_QACCZ], c[N_QB], c[N_QGYRO]
    qv[4, v], qv[5, v], qv[6, v], qv[7, v] = c[N_DT], x[3], x[4], x[5]
    return d


@njit(cache=True)
def _predict_block(phi: np.ndarray, pb: np.ndarray, ab: np.ndarray, qv: np.ndarray, m: int
                   ) -> None:  # fmt: skip
    """The covariance predictions of the block's ``m`` filters (:func:`_predict9_into`) into
    ``pb``: :func:`_predict9`'s numbers to the bit."""
    _covariance_block(phi, pb, ab, m)
    _noise_block(pb, qv, m)


@njit(parallel=True, cache=True)
def navigate_batch(
    ns: np.ndarray,
    hist: np.ndarray,
    npar: np.ndarray,
    imu: np.ndarray,
    mag: np.ndarray,
    baro: np.ndarray,
    cam: np.ndarray,
    cam_steps: np.ndarray,
    step: int,
    gps: np.ndarray,
    gps_sample: bool,
    xh: np.ndarray,
    work: np.ndarray,
    active: np.ndarray,
) -> None:
    """One step of the position EKF, its output predictor and the attitude filter for each
    vehicle where ``active`` (module doc); the others are left as they are.

    ``ns`` (N, NNS) filter states, ``hist`` (N, L, NH) the last L steps (L at least a
    vehicle's horizon lag ``N_DELAY`` plus one), ``cam`` the camera measurement delivered
    now and valid at each vehicle's ``cam_steps`` (-1: none), ``gps`` (N, 3) the GPS
    position, fused in x and y when ``gps_sample`` and the vehicle's ``N_GPSON`` flag is set,
    ``xh`` (N, 12) the output (the estimate at this step) in the plant layout. The camera fix
    is referred to the believed target position ``N_TGT_N``, ``N_TGT_E`` (the anchor), never to
    the true platform. ``work`` is (T, 5, 14, 14) scratch, one for each thread of numba's
    pool (``numba.config.NUMBA_NUM_THREADS``, as :class:`Navigator` allocates it), indexed
    by :func:`numba.get_thread_id`; it must have that many (no index is checked).
    """
    n_all = ns.shape[0]
    for blk in prange((n_all + NAV_BLOCK - 1) // NAV_BLOCK):
        _navigate_block(ns, hist, npar, imu, mag, baro, cam, cam_steps, step, gps, gps_sample,
                        xh, work, active, blk * NAV_BLOCK, min(n_all, (blk + 1) * NAV_BLOCK))


@njit(cache=True)
def _navigate_block(
    ns: np.ndarray, hist: np.ndarray, npar: np.ndarray, imu: np.ndarray, mag: np.ndarray,
    baro: np.ndarray, cam: np.ndarray, cam_steps: np.ndarray, step: int, gps: np.ndarray,
    gps_sample: bool, xh: np.ndarray, work: np.ndarray, active: np.ndarray, lo: int, hi: int,
) -> None:  # fmt: skip
    """:func:`navigate_batch` for the vehicles ``lo..hi``: each vehicle's step in turn, the
    nine-state filters' covariance predictions together (:func:`_covariance_block`), then
    their process noise (:func:`_noise_block`)."""
    L = hist.shape[1]
    b = hi - lo
    idx = np.empty(b, dtype=np.int64)  # the nine-state filters predicted in the block
    m = 0
    phi = np.empty((6, 6, b))
    pb = np.empty((9, 9, b))
    ab = np.empty((9, 9, b))
    qv = np.empty((8, b))
    for n in range(lo, hi):
        if not active[n]:
            continue
        c = npar[n]
        st = ns[n]
        att = st[O_ATT : O_ATT + 3]
        x = st[O_X : O_X + NX_MAX]
        p = st[O_P : O_P + NP_MAX].reshape(NX_MAX, NX_MAX)
        xo = st[O_XO : O_XO + NX_MAX]
        corr = st[O_CORR : O_CORR + NX_MAX]
        nst = _states(c)
        w = work[get_thread_id()]  # the thread's scratch, warm in its cache
        f, tmp = w[0], w[1:3]
        sc = w[4, 1:3]  # the updates' scratch (P H^T, K)
        started = st[O_PREV + 3] > 0.5  # not on the first step
        trap, cftrap = c[N_TRAP] > 0.5 and started, c[N_CFTRAP] > 0.5 and started
        if trap or cftrap:  # at the attitude predicted last step, for both
            cf0, sf0 = math.cos(att[0]), math.sin(att[0])
            ct0, st0 = math.cos(att[1]), math.sin(att[1])
            if trap:
                _trapezoid_t(xo, imu[n], cf0, sf0, ct0, st0, c, st[O_DVO : O_DVO + 3])
            if cftrap:
                _attitude_trapezoid(att, st[O_PREV : O_PREV + 3], st[O_CFR : O_CFR + 3],
                                    imu[n], c, sf0, cf0, ct0)  # fmt: skip
        # the record of this step: the output's state for t_k and the measurements
        h = hist[n, step % L]
        for i in range(nst):
            h[H_XO + i] = xo[i] - corr[i]
        for i in range(6):
            h[H_IMU + i] = imu[n, i]
        h[H_ATT], h[H_ATT + 1], h[H_ATT + 2] = att[0], att[1], att[2]
        tk = _trig(att)  # for the output's step now and the horizon's when it gets here
        for i in range(6):
            h[H_TRIG + i] = tk[i]
        h[H_BARO] = baro[n]
        h[H_GPS], h[H_GPS + 1] = gps[n, 0], gps[n, 1]
        h[H_GUSE] = 1.0 if gps_sample and c[N_GPSON] > 0.5 else 0.0
        h[H_MAG] = mag[n]
        h[H_CUSE] = 0.0
        lag = int(c[N_DELAY])
        j = step - lag  # the horizon: the time of validity of the fixes arriving now
        cam_step = cam_steps[n]
        if cam_step >= 0 and cam[n, CAM_VALID] > 0.5 and j <= cam_step <= step:
            hc = hist[n, cam_step % L]  # held until the horizon reaches it
            hc[H_CAM], hc[H_CAM + 1], hc[H_CAM + 2] = cam[n, 0], cam[n, 1], cam[n, 2]
            hc[H_CUSE] = 1.0
        st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = np.nan, np.nan, np.nan, np.nan
        st[O_NU + 2], st[O_S + 2] = np.nan, np.nan
        if j >= 0:
            hj = hist[n, j % L]
            tj = (hj[H_TRIG], hj[H_TRIG + 1], hj[H_TRIG + 2], hj[H_TRIG + 3], hj[H_TRIG + 4],
                  hj[H_TRIG + 5])  # fmt: skip
            if c[N_TRAP] > 0.5 and j > 0:
                _trapezoid_t(x, hj[H_IMU : H_IMU + 6], tj[0], tj[1], tj[2], tj[3], c,
                             st[O_DV : O_DV + 3])  # fmt: skip
            _updates(x, p, hj, st, c, sc)
            if hj[H_CUSE] > 0.5:
                _camera_update(x, p, hj, st, c, sc, float(j))
            # the output predictor follows the filter: its states from t_j to now move by
            # the filter's state less the output's of t_j (its record, with the corrections
            # taken since); the later records take it through the sum
            for i in range(nst):
                e = x[i] - (hj[H_XO + i] + corr[i])
                corr[i] += e
                xo[i] += e
            if nst == 9:  # the state now, the covariance with the block's below
                d = _predict9_into(x, p, hj[H_IMU : H_IMU + 6], hj[H_ATT : H_ATT + 3], tj, c,
                                   f, hj[H_MAG], phi, pb, qv, m)  # fmt: skip
                idx[m] = n
                m += 1
            else:
                d = _predict(x, p, hj[H_IMU : H_IMU + 6], hj[H_ATT : H_ATT + 3], c, f, tmp,
                             hj[H_MAG])  # fmt: skip
            st[O_DV], st[O_DV + 1], st[O_DV + 2] = d
        out = xh[n]
        out[0], out[1], out[2] = xo[0], xo[1], xo[2]
        out[3], out[4], out[5] = xo[3], xo[4], xo[5]
        out[6], out[7], out[8] = att[0], att[1], att[2]
        out[9], out[10], out[11] = imu[n, 3], imu[n, 4], imu[n, 5]
        # the output to the next step, with this step's attitude and measurements
        if nst == 9:
            d = _propagate_t(xo, imu[n], att, tk, c, f, mag[n], 9, False)
        else:
            d = _propagate_t(xo, imu[n], att, tk, c, f, mag[n], nst, False)
        st[O_DVO], st[O_DVO + 1], st[O_DVO + 2] = d
        used = _attitude_t(att, st[O_PREV : O_PREV + 4], imu[n], mag[n], c, tk[1], tk[0], tk[2])
        st[O_CFR], st[O_CFR + 1], st[O_CFR + 2] = used
    if m == 0:
        return
    _predict_block(phi, pb, ab, qv, m)
    for v in range(m):
        p = ns[idx[v], O_P : O_P + NP_MAX].reshape(NX_MAX, NX_MAX)
        for i in range(9):
            for k in range(9):
                p[i, k] = pb[i, k, v]


class Navigator:
    """Sensors and in-loop estimators of a batch, behind the engine's estimator interface.

    Parameters
    ----------
    cfg : Config
        Parameter set (``[sensors]``, ``[estimation]``).
    n : int
        Batch size.
    seeds : array of int
        One seed per vehicle.
    x0 : (N, NX) array
        Initial true states: the filters start at the truth (position and velocity
        uncertain by their initial standard deviations), or with ``estimation.initial_error
        = "drawn"`` at the truth plus a draw from that uncertainty
        (:meth:`_draw_initial_error`).
    ids : array of int, optional
        Vehicle numbers of the sensor-noise key (:class:`~..sensors.models.SensorSuite`).
    model : FilterModel, optional
        The filter's parts; default the named filter ``estimation.filter``
        (:data:`~.navigation_model.FILTERS`).
    sensors : SensorSuite, optional
        The sensors the loop samples (:func:`~..sim.assembly.assemble` builds them); default
        a suite of its own, for a filter run outside the loop.
    """

    def __init__(
        self,
        cfg: Config,
        n: int,
        seeds: np.ndarray,
        x0: np.ndarray,
        ids: np.ndarray | None = None,
        model: FilterModel | None = None,
        sensors: SensorSuite | None = None,
    ) -> None:
        e, s = cfg.estimation, cfg.sensors
        m = FILTERS[e.filter] if model is None else model
        self.model = m
        dt = 1.0 / cfg.simulation.control_rate_hz
        self.sensors = SensorSuite(cfg, n, seeds, ids) if sensors is None else sensors
        row = np.zeros(NNP)
        row[N_TCF], row[N_TPSI] = e.cf_time_constant, e.yaw_time_constant
        g0 = cfg.environment.atmosphere.g0
        acc_std = s.accelerometer.noise_std
        # continuous intensity (m^2/s^3): white noise of std sigma sampled every dt is sigma^2 dt;
        # the attitude error's acceleration g sigma_theta is slow, given a 1 s correlation time
        row[N_QACC] = acc_std**2 * dt + (g0 * math.radians(e.attitude_error_deg)) ** 2 * 1.0
        # the attitude error's acceleration is horizontal: with the attitude-error states, the
        # vertical axis keeps the accelerometer's own noise; else all three axes
        # carry the same (the reference filter)
        tilt = m.attitude_states
        row[N_QACCZ] = acc_std**2 * dt if tilt else row[N_QACC]
        row[N_QB] = e.bias_walk**2
        row[N_RBARO] = max(s.barometer.noise_std, 1e-4) ** 2
        row[N_RCAM] = max(s.camera.noise_std, e.camera_noise_floor) ** 2
        row[N_CATT] = math.radians(e.camera_attitude_error_deg)
        row[N_G], row[N_DT] = g0, dt
        gps_states = m.gps_states
        # the GPS's constant error as white noise of each fix, or as two states of its own
        row[N_RGPS] = s.gps_noise_std**2 + (0.0 if gps_states else s.gps_bias_std**2)
        row[N_GPSON] = 0.0
        row[N_TGT_N] = cfg.environment.platform.north
        row[N_TGT_E] = cfg.environment.platform.east
        from scipy.stats import chi2

        row[N_GATE1] = float(chi2.ppf(e.gate_probability, 1))
        row[N_GATE2] = float(chi2.ppf(e.gate_probability, 2))
        row[N_MAXREJ] = e.max_rejections
        row[N_TRAP] = 1.0 if m.accel_trapezoid else 0.0
        sigma_tilt = math.radians(e.initial_tilt_error_deg)
        heading = m.heading_state
        n_states = m.n_states
        row[N_RMAG] = max(s.magnetometer.noise_std, 1e-6) ** 2
        row[N_LEVEL] = 1.0 if m.level_fix else 0.0
        # the gyros' white noise, sampled every dt, integrated by the complementary filter
        gyro_q = s.gyroscope.noise_std**2 * dt
        row[N_TILT_Q] = gyro_q
        row[N_QGYRO] = gyro_q if m.gyro_velocity_noise else 0.0
        row[N_CFTRAP] = 1.0 if m.rate_trapezoid else 0.0
        row[N_NS] = n_states
        self.n_states = n_states
        self.params = np.tile(row, (n, 1))
        # each vehicle's horizon lags now by its camera delay (steps)
        self.params[:, N_DELAY] = self.sensors.delays
        self.state = np.zeros((n, NNS))
        self.state[:, O_ATT : O_ATT + 3] = x0[:, 6:9]
        self.state[:, O_X : O_X + 6] = x0[:, 0:6]
        p0 = np.zeros((NX_MAX, NX_MAX))
        p0[:9, :9] = np.diag(
            [e.initial_position_std**2] * 3
            + [e.initial_velocity_std**2] * 3
            + [e.initial_bias_std**2] * 3
        )
        if tilt:
            p0[9, 9] = p0[10, 10] = sigma_tilt**2
        if gps_states:
            p0[11, 11] = p0[12, 12] = s.gps_bias_std**2
        if heading:
            p0[13, 13] = math.radians(e.initial_heading_error_deg) ** 2
        self.state[:, O_P : O_P + NP_MAX] = p0.ravel()
        if e.initial_error == "drawn":
            self._draw_initial_error(p0)
        self.state[:, O_FIX : O_FIX + 3] = np.nan
        self.state[:, O_XO : O_XO + NX_MAX] = self.state[:, O_X : O_X + NX_MAX]
        self.history = np.zeros((n, int(self.sensors.delays.max()) + 2, NH))
        self.xh = np.zeros((n, 12))
        # scratch for each thread of numba's pool, not each vehicle: every entry is written
        # before it is read within a vehicle's step, and one thread's 8 kB stay in its cache
        # where 500 vehicles' 4 MB did not (the filter 12 % faster in chunks of 500)
        self.work = np.zeros((numba.config.NUMBA_NUM_THREADS, 5, NX_MAX, NX_MAX))
        self.step_index = 0

    def _draw_initial_error(self, p0: np.ndarray) -> None:
        """``estimation.initial_error = "drawn"``: each vehicle's filters start at the truth
        plus an error drawn from the EKF's initial covariance ``p0`` (diagonal), from streams
        of their own (:data:`INITIAL_STREAM`): the position and body velocity, the
        accelerometer biases about the sensor's true ones, and with the error states the
        complementary filter's roll and pitch (and heading), whose error the states then hold
        at their prior mean, zero. The GPS's constant error is drawn by the sensors already."""
        sen = self.sensors
        sd = np.sqrt(np.diag(p0))
        draw = np.array([[normal(int(sen.seeds[k]), int(sen.ids[k]), INITIAL_STREAM + i, 0)
                          for i in range(NX_MAX)] for k in range(len(sen.seeds))])  # fmt: skip
        if draw.size == 0:
            return
        x = self.state[:, O_X : O_X + NX_MAX]
        x[:, :6] += sd[:6] * draw[:, :6]
        x[:, 6:9] = sen.params[:, SP_ACC_B : SP_ACC_B + 3] + sd[6:9] * draw[:, 6:9]
        att = self.state[:, O_ATT : O_ATT + 3]
        if self.n_states >= 11:
            att[:, :2] += sd[9:11] * draw[:, 9:11]
        if self.n_states >= 14:
            att[:, 2] = np.remainder(att[:, 2] + sd[13] * draw[:, 13] + np.pi, 2.0 * np.pi) - np.pi

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Run the filters of the vehicles where ``active`` (default: all; the others'
        estimates are held) on this step's measurements, which the loop has sampled
        (``self.sensors.measure``); returns the estimate (N, 12, plant layout) and the
        measured IMU (N, 6)."""
        k = self.step_index
        sen = self.sensors
        active = sen._all if active is None else active
        navigate_batch(
            self.state, self.history, self.params, sen.imu, sen.mag, sen.baro, sen.camera,
            sen.camera_valid_steps, k, sen.gps, sen.gps_fresh, self.xh, self.work,
            active,
        )  # fmt: skip
        self.step_index += 1
        return self.xh, sen.imu

    def set_gps(self, enabled: np.ndarray) -> None:
        """Fuse GPS (x, y) for the vehicles where ``enabled`` (search mode)."""
        self.params[:, N_GPSON] = np.asarray(enabled, dtype=float)

    def set_target(self, north: np.ndarray, east: np.ndarray) -> None:
        """The believed target position (the chosen anchor) the camera fixes refer to."""
        self.params[:, N_TGT_N] = north
        self.params[:, N_TGT_E] = east

    def log_row(self) -> np.ndarray:
        """Innovations and their predicted variances of this step, (N, 6) in NAV_LOG order."""
        return self.state[:, O_NU : O_NU + 6]

    def covariance(self) -> np.ndarray:
        """The EKF covariances (N, 9, 9), (N, 11, 11) with the attitude-error states,
        (N, 13, 13) with the GPS's error states too, (N, 14, 14) with the heading error too:
        the prediction for the horizon's next step (this step less the camera delay, plus
        one), whose state is :meth:`horizon_state`."""
        p = self.state[:, O_P : O_P + NP_MAX].reshape(-1, NX_MAX, NX_MAX)
        return p[:, : self.n_states, : self.n_states]

    def horizon_state(self) -> np.ndarray:
        """The EKF's state at the delayed horizon (N, 9..14), of :meth:`covariance`'s time."""
        return self.state[:, O_X : O_X + self.n_states]

    def horizon_lag(self) -> np.ndarray:
        """Each vehicle's horizon lag (N,): the steps by which the EKF's state is behind now."""
        return self.params[:, N_DELAY].astype(np.int64)

    def rejections(self) -> np.ndarray:
        """Measurements rejected by the innovation gate so far, (N, 3) in :data:`GATED`
        order (camera fixes, GPS fixes, barometer samples)."""
        return self.state[:, O_REJ : O_REJ + 3].copy()

    def recoveries(self) -> np.ndarray:
        """Measurements taken after ``max_rejections`` consecutive rejections, with the
        covariance widened, (N, 3) in :data:`GATED` order."""
        return self.state[:, O_REC : O_REC + 3].copy()

    def last_camera_fix(self) -> np.ndarray:
        """The latest camera position fix (N, 3): North and East (m) from Eq. 5-13 and the
        step it is valid at (NaN before the first)."""
        return self.state[:, O_FIX : O_FIX + 3].copy()


def position_observability(
    attitude: np.ndarray, rates: np.ndarray, measured: tuple[int, ...] = (0, 1, 2)
) -> int:
    """Rank of the observability matrix (Eq. B-3) of the position/velocity EKF linearised with
    ``F_x`` of Eq. 6-60 and the measured position components ``measured`` (0: x, 1: y, 2: z).

    Parameters
    ----------
    attitude : (3,) array
        Euler angles (rad).
    rates : (3,) array
        Body rates (rad/s).
    measured : tuple of int
        Which of x, y, z are measured: camera and barometer (0, 1, 2); barometer alone (2,).
    """
    from ..core.frames import t_nb

    f = np.zeros((9, 9))
    f[0:3, 3:6] = t_nb(*attitude).T
    p, q, r = rates
    f[3:6, 3:6] = [[0, r, -q], [-r, 0, p], [q, -p, 0]]
    f[3:6, 6:9] = -np.eye(3)
    h = np.zeros((len(measured), 9))
    for i, j in enumerate(measured):
        h[i, j] = 1.0
    blocks = [h]
    for _ in range(8):
        blocks.append(blocks[-1] @ f)
    return int(np.linalg.matrix_rank(np.vstack(blocks)))
