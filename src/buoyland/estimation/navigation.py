"""The in-loop estimators, batched over vehicles: attitude complementary filter (Appendix C) and
the position/velocity EKF with accelerometer biases (Section 6-3).

Each control step ``k``, for each vehicle (the state held between steps is the prediction
for ``t_k``; the output is the estimate *at* ``t_k``, from the measurements of ``t_k``):

1. **Measurement updates** at ``t_k``: barometer (Eq. 6-61) and, in search mode, GPS x and y,
   each through an innovation gate (below).
2. **Camera** update of x and y at its **time of validity** ``t_j``: the measurement taken at
   step ``j`` arrives ``D`` steps later; the filter returns to its stored prediction for
   ``t_j``, applies that step's stored barometer and GPS decisions, fuses the fix there
   (horizontal position from Eq. 5-13: the known target position minus the relative position
   rotated to NED with the **attitude estimate of t_j**), and re-runs the stored predictions
   and updates up to now. The thesis left the delay unhandled.
3. **Output** the estimate at ``t_k``: position and velocity, the attitude of ``t_k``, and the
   measured body rates.
4. **Prediction** to ``t_{k+1}``: Eq. 6-56 for the nine states ``[x, y, z, u, v, w,
   lambda_Ax, lambda_Ay, lambda_Az]`` (accelerometer minus bias, gravity, estimated attitude,
   measured rates), the Jacobian Eq. 6-60, ``Phi = I + F dt + (F dt)^2 / 2`` and ``Q_d = G Q
   G^T dt``; and the attitude complementary filter (Appendix C): Euler rates from the gyros
   through Eq. 3-7, complemented by the accelerometer's tilt for roll and pitch (time constant
   ``cf_time_constant``) and by the magnetometer for yaw.

**Innovation gating** (an addition to the reference): each measurement whose normalised
innovation squared exceeds the chi-square quantile of ``estimation.gate_probability`` (1
degree of freedom for the barometer, 2 for the camera's and the GPS's x-y pair) is rejected
and counted. After ``estimation.max_rejections`` consecutive rejections of one sensor the
filter takes the measurement after all, with its covariance widened by the innovation (a
filter that has drifted must not lock itself out); such recoveries are counted too.

Updates are scalar and sequential, in the Joseph form. Innovations and their predicted
variances are kept for the reliability tests (camera x, y and barometer).

The attitude and the prediction were one step ahead before (the state after step ``k`` was
the prediction for ``t_{k+1}``, and a delayed fix was rotated with it): at 7 rad/s that put
0.07 rad, 2 m at 30 m, into a camera fix.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..sensors.models import CAM_VALID, SensorSuite

__all__ = [
    "Navigator",
    "navigate_batch",
    "NAV_LOG",
    "GATED",
    "position_observability",
]

# parameter row
(N_TCF, N_TPSI, N_QACC, N_QB, N_RBARO, N_RCAM, N_CATT, N_G, N_DT, N_DELAY, N_RGPS, N_GPSON,
 N_TGT_N, N_TGT_E, N_GATE1, N_GATE2, N_MAXREJ, N_NS, N_TILT_TAU, N_TILT_Q) = range(20)  # fmt: skip
NNP = 20
#: states held: the nine of Eq. 6-56, then (``camera_attitude_model = "states"``) the camera
#: fix's tilt error in North and East (rad), a first-order Gauss-Markov pair
NX_MAX = 11
NP_MAX = NX_MAX * NX_MAX
# state row: attitude (3), x (11), P (121), innovations [cam x, cam y, baro] (3) and S (3),
# per gated sensor [camera, gps, baro]: rejections (3), consecutive rejections (3),
# recoveries (3); the last camera fix (North, East) and its step (3); the previous step's Euler
# rates and a flag (4)
O_ATT, O_X, O_P, O_NU, O_S = 0, 3, 14, 135, 138
O_REJ, O_CONS, O_REC, O_FIX, O_PREV = 141, 144, 147, 150, 153
NNS = 157
# history per step: predicted x (11) and P (121) for that step, imu (6), attitude (3), baro
# (1), gps x-y (2), whether baro and gps were fused (2) and the covariance widening of a
# recovery (baro 1, gps 2)
H_X, H_P, H_IMU, H_ATT, H_BARO, H_GPS, H_BUSE, H_GUSE, H_BINF, H_GINF = (
    0, 11, 132, 138, 141, 142, 144, 145, 146, 147
)  # fmt: skip
NH = 149
NAV_LOG = ("nu_cam_x", "nu_cam_y", "nu_baro", "s_cam_x", "s_cam_y", "s_baro")
#: the gated sensors, in the order of the rejection counters
GATED = ("camera", "gps", "baro")
G_CAM, G_GPS, G_BARO = 0, 1, 2


@njit(cache=True)
def _states(c: np.ndarray) -> int:
    """The states a parameter row runs: 9, or 11 with the camera's tilt pair (a row without
    the field, as the tests build, runs 9)."""
    return 11 if c[N_NS] > 10.5 else 9


@njit(cache=True)
def _tilt_update(
    x: np.ndarray, p: np.ndarray, j: int, h: float, z: float, r: float, ns: int
) -> tuple[float, float]:
    """Update with a camera fix of position ``j`` (0 North, 1 East) whose error includes the
    tilt state ``9 + j`` times the height ``h`` (H = e_j + h e_{9+j}), Joseph form (as
    :func:`_scalar_update`, whose ``p[:, j]`` is here ``P H^T``); returns (nu, S)."""
    t = 9 + j
    ph = p[:, j] + h * p[:, t]
    s = ph[j] + h * ph[t] + r
    nu = z - x[j] - h * x[t]
    _joseph(x, p, ph, s, nu, ns)
    return nu, s


@njit(cache=True)
def _joseph(x: np.ndarray, p: np.ndarray, ph: np.ndarray, s: float, nu: float, ns: int) -> None:
    """A scalar update in Joseph form over the first ``ns`` states, given ``P H^T``, the
    innovation's variance ``S`` and the innovation: ``x += K nu``, ``P = (I - K H) P (I - K
    H)^T + K R K^T`` with ``K = P H^T / S`` (so that ``K R K^T = K S K^T - K H P H^T K^T``)."""
    for i in range(ns):
        x[i] += ph[i] / s * nu
    for i in range(ns):
        for k in range(ns):
            ki, kk = ph[i] / s, ph[k] / s
            p[i, k] = p[i, k] - ki * ph[k] - ph[i] * kk + ki * kk * s


@njit(cache=True)
def _tilt_pair_nis(p: np.ndarray, h: float, nu_x: float, nu_y: float, r: float) -> float:
    """NIS of a camera fix pair under the tilt model (H rows e_0 + h e_9, e_1 + h e_10)."""
    a = p[0, 0] + 2.0 * h * p[0, 9] + h * h * p[9, 9] + r
    b = p[0, 1] + h * (p[0, 10] + p[9, 1]) + h * h * p[9, 10]
    d = p[1, 1] + 2.0 * h * p[1, 10] + h * h * p[10, 10] + r
    det = a * d - b * b
    return (d * nu_x * nu_x - 2.0 * b * nu_x * nu_y + a * nu_y * nu_y) / det


@njit(cache=True)
def _propagate(
    x: np.ndarray, imu: np.ndarray, att: np.ndarray, c: np.ndarray, f: np.ndarray
) -> None:
    """Eq. 6-56 state propagation over one step, and F of Eq. 6-60 into ``f``."""
    dt, g = c[N_DT], c[N_G]
    phi, th, psi = att[0], att[1], att[2]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    pr, qr, rr = imu[3], imu[4], imu[5]
    u, v, w = x[3], x[4], x[5]
    ax, ay, az = imu[0] - x[6], imu[1] - x[7], imu[2] - x[8]
    t = (
        (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
        (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
        (-st, ct * sf, ct * cf),
    )  # fmt: skip  T^BN
    du = ax - g * st - qr * w + rr * v
    dv = ay + g * ct * sf - rr * u + pr * w
    dw = az + g * ct * cf - pr * v + qr * u
    for i in range(3):
        x[i] += dt * (
            t[i][0] * (u + 0.5 * dt * du)
            + t[i][1] * (v + 0.5 * dt * dv)
            + t[i][2] * (w + 0.5 * dt * dw)
        )
    x[3] += dt * du
    x[4] += dt * dv
    x[5] += dt * dw
    # F of Eq. 6-60 (and the tilt pair's decay)
    for i in range(f.shape[0]):
        for j in range(f.shape[1]):
            f[i, j] = 0.0
    for i in range(9, _states(c)):
        f[i, i] = -1.0 / c[N_TILT_TAU]
    for i in range(3):
        for j in range(3):
            f[i, 3 + j] = t[i][j]
        f[3 + i, 6 + i] = -1.0
    f[3, 4], f[3, 5] = rr, -qr
    f[4, 3], f[4, 5] = -rr, pr
    f[5, 3], f[5, 4] = qr, -pr


@njit(cache=True)
def _add_process_noise(p: np.ndarray, c: np.ndarray) -> None:
    """Q_d of Eq. 6-60 added to the propagated covariance, which is then made symmetric."""
    dt = c[N_DT]
    q_acc = c[N_QACC] * dt
    for i in range(3):
        p[3 + i, 3 + i] += q_acc
        p[i, i] += q_acc * dt * dt / 3.0
        p[i, 3 + i] += q_acc * dt / 2.0
        p[3 + i, i] += q_acc * dt / 2.0
        p[6 + i, 6 + i] += c[N_QB] * dt
    ns = _states(c)
    for i in range(9, ns):
        p[i, i] += c[N_TILT_Q] * dt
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
) -> None:
    """Eq. 6-56 state propagation and Eq. 6-60 covariance propagation over one step.

    F is sparse in 3 x 3 blocks, ``[[0, T, 0], [0, W, -I], [0, 0, 0]]`` (T the body-to-NED
    rotation, W the rates' cross-product matrix), so Phi's first and last block columns hold
    the identity only. The products below visit the terms that can be nonzero, in the order
    of the dense products of :func:`_predict_dense`; the terms left out are exact zeros, so the
    result is the dense one bit for bit (``tests/test_navigation.py``), at about a third of
    the multiplications (3 x 81 + 2 x 378 + ... against 3 x 729)."""
    _propagate(x, imu, att, c, f)
    dt = c[N_DT]
    ns = _states(c)
    # Phi = I + F dt + (F dt)^2 / 2, into tmp[0]: F's columns 0..2 and rows 6..8 are zero,
    # so (F F)[i, j] sums over k = 3..5 only, but for the tilt pair's own diagonal
    phi_m = tmp[0]
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(3, 6):
                acc += f[i, k] * f[k, j]
            if i >= 9 and i == j:
                acc += f[i, i] * f[i, i]
            phi_m[i, j] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt
    # P = Phi P Phi^T + Q_d; row i of Phi can be nonzero at i itself (rows 0..2 and 6..)
    # and at 3..8 (rows 0..5)
    a = tmp[1]
    for i in range(ns):
        lo = 3 if i < 6 else 9
        for j in range(ns):
            acc = 0.0
            if i < 3 or i >= 6:
                acc += phi_m[i, i] * p[i, j]
            for k in range(lo, 9):
                acc += phi_m[i, k] * p[k, j]
            a[i, j] = acc
    for i in range(ns):
        for j in range(ns):
            lo = 3 if j < 6 else 9
            acc = 0.0
            if j < 3 or j >= 6:
                acc += a[i, j] * phi_m[j, j]
            for k in range(lo, 9):
                acc += a[i, k] * phi_m[j, k]
            p[i, j] = acc
    _add_process_noise(p, c)


@njit(cache=True)
def _predict_dense(
    x: np.ndarray,
    p: np.ndarray,
    imu: np.ndarray,
    att: np.ndarray,
    c: np.ndarray,
    f: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """:func:`_predict` with dense 9 x 9 products: the reference its sparse products are
    tested against."""
    _propagate(x, imu, att, c, f)
    dt = c[N_DT]
    ns = _states(c)
    # Phi = I + F dt + (F dt)^2 / 2, into tmp[0]
    phi_m = tmp[0]
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += f[i, k] * f[k, j]
            phi_m[i, j] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt
    # P = Phi P Phi^T + Q_d
    a = tmp[1]
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += phi_m[i, k] * p[k, j]
            a[i, j] = acc
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += a[i, k] * phi_m[j, k]
            p[i, j] = acc
    _add_process_noise(p, c)


@njit(cache=True)
def _scalar_update(
    x: np.ndarray, p: np.ndarray, j: int, z: float, r: float, ns: int = 9
) -> tuple[float, float]:
    """Update with a measurement of state ``j`` (H = e_j), Joseph form, over the first ``ns``
    states; returns (nu, S)."""
    s = p[j, j] + r
    nu = z - x[j]
    _joseph(x, p, p[:, j].copy(), s, nu, ns)  # (I - K e_j^T) P (I - e_j K^T) + K R K^T
    return nu, s


@njit(cache=True)
def _attitude(
    att: np.ndarray, prev: np.ndarray, imu: np.ndarray, mag: float, c: np.ndarray
) -> None:
    """Appendix C complementary filter, one step from ``t_k`` to ``t_{k+1}``.

    The Euler rates (Eq. 3-7) are integrated with the two-step Adams-Bashforth rule, ``(3 e_k -
    e_{k-1}) / 2``, from this step's and the previous step's (``prev``, updated); forward Euler
    lags half a step, 0.035 rad at 7 rad/s and 100 Hz.
    """
    dt = c[N_DT]
    phi, th = att[0], att[1]
    p, q, r = imu[3], imu[4], imu[5]
    sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(th), math.cos(th)
    phid = p + sf * tt * q + cf * tt * r  # Eq. 3-7
    thd = cf * q - sf * r
    psid = (sf * q + cf * r) / ct
    if prev[3] < 0.5:  # the first step: Euler
        prev[0], prev[1], prev[2], prev[3] = phid, thd, psid, 1.0
    rates = (1.5 * phid - 0.5 * prev[0], 1.5 * thd - 0.5 * prev[1], 1.5 * psid - 0.5 * prev[2])
    prev[0], prev[1], prev[2] = phid, thd, psid
    ax, ay, az = imu[0], imu[1], imu[2]
    phi_acc = math.atan2(-ay, -az)
    th_acc = math.atan2(ax, math.sqrt(ay * ay + az * az))
    att[0] += dt * (rates[0] + (phi_acc - phi) / c[N_TCF])
    att[1] += dt * (rates[1] + (th_acc - th) / c[N_TCF])
    epsi = (mag - att[2] + math.pi) % (2.0 * math.pi) - math.pi
    att[2] += dt * (rates[2] + epsi / c[N_TPSI])
    att[2] = (att[2] + math.pi) % (2.0 * math.pi) - math.pi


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
def _stored_updates(x: np.ndarray, p: np.ndarray, h: np.ndarray, c: np.ndarray) -> None:
    """The barometer and GPS updates of one stored step, as decided when it was live."""
    ns = _states(c)
    if h[H_BUSE] > 0.5:
        p[2, 2] += h[H_BINF]
        _scalar_update(x, p, 2, -h[H_BARO], c[N_RBARO], ns)
    if h[H_GUSE] > 0.5:
        p[0, 0] += h[H_GINF]
        p[1, 1] += h[H_GINF + 1]
        _scalar_update(x, p, 0, h[H_GPS], c[N_RGPS], ns)
        _scalar_update(x, p, 1, h[H_GPS + 1], c[N_RGPS], ns)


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
    """One step of the position EKF and the attitude filter for each vehicle where
    ``active`` (module doc); the others are left as they are.

    ``ns`` (N, NNS) filter states, ``hist`` (N, L, NH) the last L steps, ``cam`` the camera
    measurement delivered now and valid at each vehicle's ``cam_steps`` (-1: none), ``gps``
    (N, 3) the GPS
    position, fused in x and y when ``gps_sample`` and the vehicle's ``N_GPSON`` flag is set,
    ``xh`` (N, 12) the output (the estimate at this step) in the plant layout. The camera fix
    is referred to the believed target position ``N_TGT_N``, ``N_TGT_E`` (the anchor), never to
    the true platform. ``work`` is (N, 3, 11, 11) scratch.
    """
    L = hist.shape[1]
    for n in prange(ns.shape[0]):
        if not active[n]:
            continue
        c = npar[n]
        st = ns[n]
        att = st[O_ATT : O_ATT + 3]
        x = st[O_X : O_X + NX_MAX]
        p = st[O_P : O_P + NP_MAX].reshape(NX_MAX, NX_MAX)
        nst = _states(c)
        f, tmp = work[n, 0], work[n, 1:3]
        gate1, gate2, max_rej = c[N_GATE1], c[N_GATE2], c[N_MAXREJ]
        # the record of this step: the prediction for t_k and its measurements
        h = hist[n, step % L]
        h[H_X : H_X + NX_MAX] = x
        h[H_P : H_P + NP_MAX] = p.ravel()
        h[H_IMU : H_IMU + 6] = imu[n]
        h[H_ATT : H_ATT + 3] = att
        h[H_BARO] = baro[n]
        h[H_GPS], h[H_GPS + 1] = gps[n, 0], gps[n, 1]
        h[H_BINF], h[H_GINF], h[H_GINF + 1] = 0.0, 0.0, 0.0
        # barometer, gated (1 degree of freedom)
        s_b = p[2, 2] + c[N_RBARO]
        nu_b = -baro[n] - x[2]
        use = _gate(st, G_BARO, nu_b * nu_b / s_b, gate1, max_rej)
        h[H_BUSE] = 1.0 if use > 0 else 0.0
        if use == 2:
            h[H_BINF] = nu_b * nu_b
        st[O_NU + 2], st[O_S + 2] = nu_b, s_b + h[H_BINF]
        # GPS x-y pair, gated (2 degrees of freedom)
        h[H_GUSE] = 0.0
        if gps_sample and c[N_GPSON] > 0.5:
            gx, gy = gps[n, 0] - x[0], gps[n, 1] - x[1]
            use = _gate(st, G_GPS, _pair_nis(p, gx, gy, c[N_RGPS]), gate2, max_rej)
            h[H_GUSE] = 1.0 if use > 0 else 0.0
            if use == 2:
                h[H_GINF], h[H_GINF + 1] = gx * gx, gy * gy
        _stored_updates(x, p, h, c)
        st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = np.nan, np.nan, np.nan, np.nan
        cam_step = cam_steps[n]
        if cam_step >= 0 and cam[n, CAM_VALID] > 0.5 and step - cam_step < L:
            hj = hist[n, cam_step % L]
            xj = hj[H_X : H_X + NX_MAX].copy()
            pj = hj[H_P : H_P + NP_MAX].copy().reshape(NX_MAX, NX_MAX)
            a = hj[H_ATT : H_ATT + 3]
            cf_, sf_ = math.cos(a[0]), math.sin(a[0])
            ct_, st_ = math.cos(a[1]), math.sin(a[1])
            cp_, sp_ = math.cos(a[2]), math.sin(a[2])
            bx, by, bz = cam[n, 0], cam[n, 1], cam[n, 2]
            # Eq. 5-13: the relative position rotated to NED with the attitude of t_j
            rn = (
                cp_ * ct_ * bx
                + (cp_ * st_ * sf_ - sp_ * cf_) * by
                + (cp_ * st_ * cf_ + sp_ * sf_) * bz
            )
            re = (
                sp_ * ct_ * bx
                + (sp_ * st_ * sf_ + cp_ * cf_) * by
                + (sp_ * st_ * cf_ - cp_ * sf_) * bz
            )
            rng = math.sqrt(bx * bx + by * by + bz * bz)
            # the attitude error as white noise of the fix, or as the tilt states' own
            r_cam = c[N_RCAM] + (c[N_CATT] * rng) ** 2 if nst == 9 else c[N_RCAM]
            zx, zy = c[N_TGT_N] - rn, c[N_TGT_E] - re
            st[O_FIX], st[O_FIX + 1], st[O_FIX + 2] = zx, zy, float(cam_step)
            # replay from t_j to t_k: stored updates, the fix at t_j, stored predictions
            for k in range(cam_step, step + 1):
                hk = hist[n, k % L]
                if k > cam_step:
                    hk[H_X : H_X + NX_MAX] = xj
                    hk[H_P : H_P + NP_MAX] = pj.ravel()
                _stored_updates(xj, pj, hk, c)
                if k == cam_step:
                    if nst == 9:
                        nu_x, nu_y = zx - xj[0], zy - xj[1]
                        nis = _pair_nis(pj, nu_x, nu_y, r_cam)
                    else:  # the fix's error: its tilt states times the height
                        nu_x, nu_y = zx - xj[0] - bz * xj[9], zy - xj[1] - bz * xj[10]
                        nis = _tilt_pair_nis(pj, bz, nu_x, nu_y, r_cam)
                    use = _gate(st, G_CAM, nis, gate2, max_rej)
                    if use == 2:
                        pj[0, 0] += nu_x * nu_x
                        pj[1, 1] += nu_y * nu_y
                    if use > 0 and nst == 9:
                        nu_x, s_x = _scalar_update(xj, pj, 0, zx, r_cam)
                        nu_y, s_y = _scalar_update(xj, pj, 1, zy, r_cam)
                    elif use > 0:
                        nu_x, s_x = _tilt_update(xj, pj, 0, bz, zx, r_cam, nst)
                        nu_y, s_y = _tilt_update(xj, pj, 1, bz, zy, r_cam, nst)
                    elif nst == 9:
                        s_x, s_y = pj[0, 0] + r_cam, pj[1, 1] + r_cam
                    else:
                        s_x = pj[0, 0] + 2.0 * bz * pj[0, 9] + bz * bz * pj[9, 9] + r_cam
                        s_y = pj[1, 1] + 2.0 * bz * pj[1, 10] + bz * bz * pj[10, 10] + r_cam
                    st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = nu_x, nu_y, s_x, s_y
                if k < step:
                    _predict(xj, pj, hk[H_IMU : H_IMU + 6], hk[H_ATT : H_ATT + 3], c, f, tmp)
            x[:] = xj
            p[:, :] = pj
        out = xh[n]
        out[0], out[1], out[2] = x[0], x[1], x[2]
        out[3], out[4], out[5] = x[3], x[4], x[5]
        out[6], out[7], out[8] = att[0], att[1], att[2]
        out[9], out[10], out[11] = imu[n, 3], imu[n, 4], imu[n, 5]
        # prediction to the next step, with this step's attitude and measurements
        _predict(x, p, imu[n], att, c, f, tmp)
        _attitude(att, st[O_PREV : O_PREV + 4], imu[n], mag[n], c)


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
        Initial true states: the filters start at the truth plus nothing (position and
        velocity uncertain by their initial standard deviations).
    ids : array of int, optional
        Vehicle numbers of the sensor-noise key (:class:`~..sensors.models.SensorSuite`).
    """

    def __init__(
        self,
        cfg: Config,
        n: int,
        seeds: np.ndarray,
        x0: np.ndarray,
        ids: np.ndarray | None = None,
    ) -> None:
        e, s = cfg.estimation, cfg.sensors
        dt = 1.0 / cfg.simulation.control_rate_hz
        self.sensors = SensorSuite(cfg, n, seeds, ids)
        row = np.zeros(NNP)
        row[N_TCF], row[N_TPSI] = e.cf_time_constant, e.yaw_time_constant
        g0 = cfg.environment.atmosphere.g0
        acc_std = s.accelerometer.noise_std
        # continuous intensity (m^2/s^3): white noise of std sigma sampled every dt is sigma^2 dt;
        # the attitude error's acceleration g sigma_theta is slow, given a 1 s correlation time
        row[N_QACC] = acc_std**2 * dt + (g0 * math.radians(e.attitude_error_deg)) ** 2 * 1.0
        row[N_QB] = e.bias_walk**2
        row[N_RBARO] = max(s.barometer.noise_std, 1e-4) ** 2
        row[N_RCAM] = max(s.camera.noise_std, e.camera_noise_floor) ** 2
        row[N_CATT] = math.radians(e.camera_attitude_error_deg)
        row[N_G], row[N_DT] = g0, dt
        row[N_DELAY] = self.sensors.camera_delay
        row[N_RGPS] = s.gps_noise_std**2 + s.gps_bias_std**2
        row[N_GPSON] = 0.0
        row[N_TGT_N] = cfg.environment.platform.north
        row[N_TGT_E] = cfg.environment.platform.east
        from scipy.stats import chi2

        row[N_GATE1] = float(chi2.ppf(e.gate_probability, 1))
        row[N_GATE2] = float(chi2.ppf(e.gate_probability, 2))
        row[N_MAXREJ] = e.max_rejections
        tilt = e.camera_attitude_model == "states"
        sigma_tilt = math.radians(e.camera_attitude_error_deg)
        row[N_NS] = 11 if tilt else 9
        row[N_TILT_TAU] = e.cf_time_constant  # the complementary filter's own
        row[N_TILT_Q] = 2.0 * sigma_tilt**2 / e.cf_time_constant  # stationary at sigma
        self.n_states = 11 if tilt else 9
        self.params = np.tile(row, (n, 1))
        self.gps_every = max(1, int(round(0.2 / dt)))  # 5 Hz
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
        self.state[:, O_P : O_P + NP_MAX] = p0.ravel()
        self.state[:, O_FIX : O_FIX + 3] = np.nan
        self.history = np.zeros((n, int(self.sensors.delays.max()) + 2, NH))
        self.xh = np.zeros((n, 12))
        self.work = np.zeros((n, 3, NX_MAX, NX_MAX))
        self.step_index = 0

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Sample the sensors on the true state and run the filters of the vehicles where
        ``active`` (default: all; the others' estimates are held); returns the estimate
        (N, 12, plant layout) and the measured IMU (N, 6)."""
        k = self.step_index
        sen = self.sensors
        active = sen._all if active is None else active
        sen.measure(truth, u_m, params, t, k, work, active)
        navigate_batch(
            self.state, self.history, self.params, sen.imu, sen.mag, sen.baro, sen.camera,
            sen.camera_valid_steps, k, sen.gps, k % self.gps_every == 0, self.xh, self.work,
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
        """The EKF covariances (N, 9, 9), or (N, 11, 11) with the camera's tilt states: the
        prediction for the next step."""
        p = self.state[:, O_P : O_P + NP_MAX].reshape(-1, NX_MAX, NX_MAX)
        return p[:, : self.n_states, : self.n_states]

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
    from ..frames import t_nb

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
