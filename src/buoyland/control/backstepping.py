"""Backstepping (Section 7-1-5) and incremental backstepping (Section 7-2) controllers.

Backstepping (Section 7-1-5, simplified law Eq. 7-72) and incremental backstepping
(Section 7-2, Eq. 7-83/7-84 and 7-87/7-88).

Both share the outer loops of Eq. 7-72::

    V_des  = T^NB (-K_p z_p + p_dot_des)                                   (Eq. 7-47)
    theta_des = asin{-1/g [-K_u z_u + u_dot_des + q w - r v]}
    phi_des   = asin{1/(g cos theta) [-K_v z_v + v_dot_des + r u - p w]}    (Eq. 7-54)
    omega_des = N^-1 (-K_Theta z_Theta + Theta_dot_des)                    (Eq. 7-65)

and differ in the innermost laws:

* backstepping: ``F_z = -m[-K_w z_w + w_dot_des - g cos(theta) cos(phi) + p v - q u]`` and
  ``M = J(-K_w z_w + omega_dot_des - N^T z_Theta) + omega x J omega`` (Eq. 7-55, 7-71);
* incremental: ``dM = J(-omega_dot_0 - K_omega z_omega + omega_dot_des - N^T z_Theta)``,
  ``M = M_0 + dM`` (Eq. 7-83/7-84) and ``dF_z = -m(-w_dot_0 - K_w z_w + w_dot_des)``,
  ``F_z = F_z0 + dF_z`` (Eq. 7-87/7-88).

Desired signals pass through the command filters of Appendix D (:mod:`.filters`), which give
their derivatives: the velocity command in NED (second order, acceleration-limited), the
attitude command (second order, rate-limited) and the rate command (first order).

Gains: "all three controllers use the same gains" (Table E-1). The backstepping gains are the
loop bandwidths 1/tau of the Table E-1 time constants; with them each simplified loop reduces,
at hover, to exactly the linear loop of Eq. 7-97..7-100 (e.g. theta_des ~ -(1/(g tau_u))
(u_des - u), which is K_u of Eq. 7-101). Entering Table E-1's K_u = -0.2039 literally into
Eq. 7-54 would flip the sign of the velocity loop.

Incremental measurements (Section 7-2-3), all from sensors, never from the plant's
derivatives: angular accelerations are the derivative of a first-order low-pass of the gyro
rates (Appendix D); the vertical kinematic acceleration is Eq. 7-89 with g for the misprinted
q, ``w_dot = A_z + g cos(theta) cos(phi) + q u - p v``; M_0 and F_z0 come from the commanded
motor inputs through the nominal actuator model (Eq. 3-39, nominal parameters) and Eq. 7-109.
With ``synchronize`` (on by default, an addition to the reference) M_0 passes through the
same low-pass as the gyro, so that M_0 and omega_dot_0 describe the same instant.

The incremental vertical law departs from Eq. 7-87/7-89 by default
(``controller.incremental.vertical_law = "inertial"``). Written in the rotating body axes, the
measured ``w_dot_0`` carries ``q u - p v`` and the filtered ``w_dot_des`` carries
``-(p v_c - q u_c)``; their difference leaves ``p z_v - q z_u`` in ``F_z``: body rates times
velocity errors, a transport term of the rotating frame and no acceleration the thrust has to
make. At 7-10 rad/s and 1-3 m/s errors it swung ``F_z`` from -7 to +37 N (hover 4.9 N) and
stopped every rotor. The inertial form uses the body-z components of the inertial
accelerations instead, ``w_dot_0 = A_z + g cos(theta) cos(phi)`` and ``w_dot_des = e_z^B .
v_c_dot`` (NED), so ``F_z`` stays bounded by the acceleration command. Near hover (small rates)
the two laws agree; ``"as_printed"`` keeps Eq. 7-87/7-89.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..core.frames import wrap_angle
from ..plant.rotors import ROTOR_X, ROTOR_Y, SPIN
from .allocation import NominalActuator
from .base import R_ATT, R_ATT_ON, R_PSI, R_ZMODE, BatchController
from .filters import first_order_decay, near, second_order_step

__all__ = [
    "BacksteppingController",
    "IncrementalBacksteppingController",
    "backstepping_batch",
    "lyapunov_terms",
]

# parameter row
(B_KP, B_KV, B_KA, B_KR) = (0, 3, 6, 9)  # 3 each: position, velocity, attitude, rate
B_MASS, B_IXX, B_IYY, B_IZZ, B_G = 12, 13, 14, 15, 16
B_VH, B_VV, B_TILT = 17, 18, 19
B_VWN, B_VZ, B_VACC, B_AWN, B_AZ, B_ARATE, B_RTAU = 20, 21, 22, 23, 24, 25, 26
B_INCR, B_ATAU, B_SYNC, B_KM, B_TAU, B_D, B_ETA, B_B, B_ARM, B_UMAX, B_SUB = range(27, 38)
B_VINERT, B_VWNZ = 38, 39
NB = 40
# state row
S_VC, S_VCD, S_AC, S_ACD, S_RC = (
    0,
    3,
    6,
    9,
    12,
)  # velocity cmd + rate, attitude cmd + rate, rate cmd
S_WF, S_OM, S_M0F, S_INIT = 15, 18, 22, 25  # gyro low-pass, actuator model, synced M0, init flag
S_ERR = 26  # last errors z_p(3), z_V(3), z_Theta(3), z_omega(3), for Lyapunov checks
S_RCD, S_WD0, S_M0 = 38, 41, 44  # scratch: rate-command derivative, omega_dot_0, M_0
NBS = 47


@njit(cache=True)
def _clip(a: float, lim: float) -> float:
    return min(max(a, -lim), lim)


@njit(cache=True)
def _actuator_model(om: np.ndarray, u_prev: np.ndarray, c: np.ndarray, dt: float) -> None:
    """Advance the nominal motor model Eq. 3-39 with the commanded inputs (RK4)."""
    n = int(c[B_SUB])
    h = dt / n
    tau, km = c[B_TAU], c[B_KM]
    load = c[B_D] / c[B_ETA]
    h6 = h / 6.0
    for i in range(4):
        ui = min(max(u_prev[i], 0.0), c[B_UMAX])
        drive = ui / (km * tau)
        w = om[i]
        for _ in range(n):
            k1 = -w / tau - load * w * w + drive
            w2 = w + 0.5 * h * k1
            k2 = -w2 / tau - load * w2 * w2 + drive
            w3 = w + 0.5 * h * k2
            k3 = -w3 / tau - load * w3 * w3 + drive
            w4 = w + h * k3
            k4 = -w4 / tau - load * w4 * w4 + drive
            w += h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        om[i] = w


@njit(parallel=True, cache=True)
def backstepping_batch(
    xh: np.ndarray,
    imu: np.ndarray,
    ref: np.ndarray,
    bp: np.ndarray,
    bs: np.ndarray,
    u_prev: np.ndarray,
    dt: float,
    out: np.ndarray,
    active: np.ndarray,
) -> None:
    """Eq. 7-72 (and, where ``B_INCR`` is set, Eq. 7-83/7-87) for each vehicle.

    ``xh``: state estimates (plant layout); ``imu``: ``[A_x, A_y, A_z, p, q, r]`` measured;
    ``ref``: reference rows (:mod:`.linear` layout); ``bp``/``bs``: parameter and state rows;
    ``u_prev``: motor inputs commanded over the last step. Writes ``[M_x, M_y, M_z, F_z]``
    for the vehicles where ``active`` (the others' rows and states are left as they are).
    """
    inf = math.inf
    for n in prange(xh.shape[0]):
        if not active[n]:
            continue
        s = xh[n]
        c = bp[n]
        st_ = bs[n]
        r = ref[n]
        phi, th, psi = s[6], s[7], s[8]
        u, v, w = s[3], s[4], s[5]
        p, q, rr = s[9], s[10], s[11]
        cf, sf = math.cos(phi), math.sin(phi)
        ct, sth = math.cos(th), math.sin(th)
        cps, sps = math.cos(psi), math.sin(psi)
        # T^NB rows (Eq. 3-4)
        a11, a12, a13 = cps * ct, sps * ct, -sth
        a21, a22, a23 = cps * sth * sf - sps * cf, sps * sth * sf + cps * cf, ct * sf
        a31, a32, a33 = cps * sth * cf + sps * sf, sps * sth * cf - cps * sf, ct * cf
        g = c[B_G]
        m = c[B_MASS]

        # position loop (Eq. 7-47 in NED; K_z = 0 in velocity mode, Eq. 7-104)
        zx, zy, zz = s[0] - r[0], s[1] - r[1], s[2] - r[2]
        vdn = -c[B_KP] * zx + r[3]
        vde = -c[B_KP + 1] * zy + r[4]
        vdd = (-c[B_KP + 2] * zz if r[R_ZMODE] > 0.5 else 0.0) + r[5]
        vh = math.sqrt(vdn * vdn + vde * vde)
        if vh > c[B_VH]:
            vdn *= c[B_VH] / vh
            vde *= c[B_VH] / vh
        vdd = _clip(vdd, c[B_VV])

        first = st_[S_INIT] < 0.5
        if first:  # filters start from the current state, so the first commands are smooth
            st_[S_VC] = a11 * u + a21 * v + a31 * w
            st_[S_VC + 1] = a12 * u + a22 * v + a32 * w
            st_[S_VC + 2] = a13 * u + a23 * v + a33 * w
            for i in range(3):
                st_[S_VCD + i] = 0.0
        cmd = (vdn, vde, vdd)
        for i in range(3):
            x1, x2, _x3 = second_order_step(
                st_[S_VC + i], st_[S_VCD + i], cmd[i], c[B_VWN] if i < 2 else c[B_VWNZ],
                c[B_VZ], dt, inf, c[B_VACC],
            )
            st_[S_VC + i], st_[S_VCD + i] = x1, x2
        vc0, vc1, vc2 = st_[S_VC], st_[S_VC + 1], st_[S_VC + 2]
        vd0, vd1, vd2 = st_[S_VCD], st_[S_VCD + 1], st_[S_VCD + 2]
        # to body axes: V_c = T^NB v_c, V_c_dot = T^NB v_c_dot - omega x V_c
        uc = a11 * vc0 + a12 * vc1 + a13 * vc2
        vcb = a21 * vc0 + a22 * vc1 + a23 * vc2
        wc = a31 * vc0 + a32 * vc1 + a33 * vc2
        ucd = a11 * vd0 + a12 * vd1 + a13 * vd2 - (q * wc - rr * vcb)
        vcbd = a21 * vd0 + a22 * vd1 + a23 * vd2 - (rr * uc - p * wc)
        wcd = a31 * vd0 + a32 * vd1 + a33 * vd2 - (p * vcb - q * uc)
        zu, zv, zw = u - uc, v - vcb, w - wc

        # velocity loop (Eq. 7-54 / 7-72)
        smax = math.sin(c[B_TILT])
        th_des = math.asin(_clip(-(-c[B_KV] * zu + ucd + q * w - rr * v) / g, smax))
        ph_des = math.asin(_clip((-c[B_KV + 1] * zv + vcbd + rr * u - p * w) / (g * ct), smax))
        ps_des = r[R_PSI]
        if r[R_ATT_ON] > 0.0:  # the attitude band holds the commands near the deck's
            ph_des = math.asin(_clip(math.sin(near(ph_des, r[R_ATT], r[R_ATT_ON])), smax))
            th_des = math.asin(_clip(math.sin(near(th_des, r[R_ATT + 1], r[R_ATT_ON])), smax))

        # attitude command filter
        if first:
            st_[S_AC], st_[S_AC + 1], st_[S_AC + 2] = phi, th, psi
            for i in range(3):
                st_[S_ACD + i] = 0.0
        acmd = (ph_des, th_des, ps_des)
        for i in range(3):
            x1, x2, _x3 = second_order_step(
                st_[S_AC + i], st_[S_ACD + i], acmd[i], c[B_AWN], c[B_AZ], dt, inf, c[B_ARATE]
            )
            st_[S_AC + i], st_[S_ACD + i] = x1, x2
        zph = phi - st_[S_AC]
        zth = th - st_[S_AC + 1]
        zps = wrap_angle(psi - st_[S_AC + 2])

        # attitude loop (Eq. 7-65): omega_des = N^-1 (-K_Theta z_Theta + Theta_dot_c), N^-1 Eq. 3-6
        ea = -c[B_KA] * zph + st_[S_ACD]
        eb = -c[B_KA + 1] * zth + st_[S_ACD + 1]
        ec = -c[B_KA + 2] * zps + st_[S_ACD + 2]
        rdes = (ea - sth * ec, cf * eb + sf * ct * ec, -sf * eb + cf * ct * ec)
        if first:
            st_[S_RC], st_[S_RC + 1], st_[S_RC + 2] = p, q, rr
        decay = math.exp(-dt / c[B_RTAU])
        for i in range(3):
            x1, x1d = first_order_decay(st_[S_RC + i], rdes[i], decay, c[B_RTAU])
            st_[S_RC + i] = x1
            st_[S_RCD + i] = x1d
        zp, zq, zr = p - st_[S_RC], q - st_[S_RC + 1], rr - st_[S_RC + 2]
        # N^T z_Theta, N of Eq. 3-7
        tt = sth / ct
        nt0 = zph
        nt1 = sf * tt * zph + cf * zth + sf / ct * zps
        nt2 = cf * tt * zph - sf * zth + cf / ct * zps
        ixx, iyy, izz = c[B_IXX], c[B_IYY], c[B_IZZ]
        nu0 = -c[B_KR] * zp + st_[S_RCD] - nt0
        nu1 = -c[B_KR + 1] * zq + st_[S_RCD + 1] - nt1
        nu2 = -c[B_KR + 2] * zr + st_[S_RCD + 2] - nt2

        if c[B_INCR] < 0.5:
            # Eq. 7-71 and 7-55
            out[n, 0] = ixx * nu0 + (izz - iyy) * q * rr
            out[n, 1] = iyy * nu1 + (ixx - izz) * rr * p
            out[n, 2] = izz * nu2 + (iyy - ixx) * p * q
            out[n, 3] = -m * (-c[B_KV + 2] * zw + wcd - g * ct * cf + p * v - q * u)
        else:
            om = st_[S_OM : S_OM + 4]
            if first:
                for i in range(3):
                    st_[S_WF + i] = imu[n, 3 + i]
            else:
                _actuator_model(om, u_prev[n], c, dt)
            # M_0 and F_z0 from the modelled rotor speeds (Eq. 7-109)
            b, d, arm = c[B_B], c[B_D], c[B_ARM]
            m0x = 0.0
            m0y = 0.0
            m0z = 0.0
            fz0 = 0.0
            for i in range(4):
                t_i = b * om[i] * om[i]
                m0x -= ROTOR_Y[i] * arm * t_i
                m0y += ROTOR_X[i] * arm * t_i
                m0z -= SPIN[i] * d * om[i] * om[i]
                fz0 += t_i
            st_[S_M0], st_[S_M0 + 1], st_[S_M0 + 2] = m0x, m0y, m0z
            # angular accelerations: derivative of the low-passed gyro (Appendix D)
            decay = math.exp(-dt / c[B_ATAU])
            for i in range(3):
                x1, x1d = first_order_decay(st_[S_WF + i], imu[n, 3 + i], decay, c[B_ATAU])
                st_[S_WF + i] = x1
                st_[S_WD0 + i] = x1d
                if c[B_SYNC] > 0.5:
                    if first:
                        st_[S_M0F + i] = st_[S_M0 + i]
                    mf, _ = first_order_decay(st_[S_M0F + i], st_[S_M0 + i], decay, c[B_ATAU])
                    st_[S_M0F + i] = mf
                    st_[S_M0 + i] = mf
            # Eq. 7-83/7-84
            out[n, 0] = st_[S_M0] + ixx * (nu0 - st_[S_WD0])
            out[n, 1] = st_[S_M0 + 1] + iyy * (nu1 - st_[S_WD0 + 1])
            out[n, 2] = st_[S_M0 + 2] + izz * (nu2 - st_[S_WD0 + 2])
            if c[B_VINERT] > 0.5:
                # inertial form: the body-z components of the desired and the measured
                # inertial accelerations; Eq. 7-87/7-89 less p z_v - q z_u (module docstring)
                wdot0 = imu[n, 2] + g * ct * cf
                wcd_i = a31 * vd0 + a32 * vd1 + a33 * vd2
                out[n, 3] = fz0 - m * (-wdot0 - c[B_KV + 2] * zw + wcd_i)
            else:
                # Eq. 7-89 (g for the misprinted q) and Eq. 7-87/7-88
                wdot0 = imu[n, 2] + g * ct * cf + q * u - p * v
                out[n, 3] = fz0 - m * (-wdot0 - c[B_KV + 2] * zw + wcd)
        st_[S_INIT] = 1.0
        errs = (zx, zy, zz if r[R_ZMODE] > 0.5 else 0.0, zu, zv, zw, zph, zth, zps, zp, zq, zr)
        for i in range(12):
            st_[S_ERR + i] = errs[i]


def lyapunov_terms(state_rows: np.ndarray) -> np.ndarray:
    """V_1..V_4 (Eq. 7-44, 7-50, 7-58, 7-68) from logged controller states ``(..., NBS)``:
    the cumulative sums of 1/2 |z|^2 of the position, velocity, attitude and rate errors."""
    z = state_rows[..., S_ERR : S_ERR + 12].reshape(*state_rows.shape[:-1], 4, 3)
    return np.cumsum(0.5 * np.sum(z * z, axis=-1), axis=-1)


class BacksteppingController(BatchController):
    """Backstepping position controller, Eq. 7-72, for a batch of ``n`` vehicles.

    Parameters
    ----------
    cfg : Config
        Parameter set; only the nominal model is used.
    n : int
        Batch size.
    """

    name = "bks"
    incremental = False
    needs_imu = False

    def __init__(self, cfg: Config, n: int = 1) -> None:
        g, lim, f = cfg.controller.gains, cfg.controller.limits, cfg.controller.filters
        inc = cfg.controller.incremental
        nom = NominalActuator.from_config(cfg)
        row = np.zeros(NB)
        row[B_KP : B_KP + 3] = (1 / g.tau_x, 1 / g.tau_y, 1 / g.tau_z)
        row[B_KV : B_KV + 3] = (1 / g.tau_u, 1 / g.tau_v, 1 / g.tau_w)
        row[B_KA : B_KA + 3] = (1 / g.tau_phi, 1 / g.tau_theta, 1 / g.tau_psi)
        row[B_KR : B_KR + 3] = (1 / g.tau_p, 1 / g.tau_q, 1 / g.tau_r)
        v = cfg.vehicle
        row[B_MASS], row[B_IXX], row[B_IYY], row[B_IZZ] = v.mass, v.ixx, v.iyy, v.izz
        row[B_G] = cfg.environment.atmosphere.g0
        row[B_VH], row[B_VV] = lim.max_horizontal_speed, lim.max_vertical_speed
        row[B_TILT] = math.radians(lim.max_tilt_deg)
        row[B_VWN], row[B_VZ], row[B_VACC] = f.velocity_wn, f.velocity_zeta, f.max_acceleration
        row[B_VWNZ] = f.vertical_velocity_wn or f.velocity_wn
        row[B_AWN], row[B_AZ] = f.attitude_wn, f.attitude_zeta
        row[B_ARATE] = math.radians(f.max_attitude_rate_deg)
        row[B_RTAU] = f.rate_tau
        row[B_INCR] = 1.0 if self.incremental else 0.0
        row[B_ATAU] = inc.accel_filter_tau
        row[B_SYNC] = 1.0 if inc.synchronize else 0.0
        row[B_KM], row[B_TAU], row[B_D], row[B_ETA] = nom.km, nom.tau, nom.d, nom.eta_r3_jt
        row[B_B], row[B_ARM] = nom.b, nom.arm
        d_nom = nom.d
        row[B_UMAX] = nom.km * (nom.omega_max + d_nom * nom.tau / nom.eta_r3_jt * nom.omega_max**2)
        row[B_SUB] = inc.actuator_substeps
        row[B_VINERT] = 1.0 if inc.vertical_law == "inertial" else 0.0
        self.params = np.tile(row, (n, 1))
        self.state = np.zeros((n, NBS))
        # the actuator model starts in trim (the rotor speeds are not measured)
        self.state[:, S_OM : S_OM + 4] = nom.hover_speed(v.mass * row[B_G])
        self.gains = {
            "K_x": row[B_KP], "K_y": row[B_KP + 1], "K_z": row[B_KP + 2],
            "K_u": row[B_KV], "K_v": row[B_KV + 1], "K_w": row[B_KV + 2],
            "K_phi": row[B_KA], "K_theta": row[B_KA + 1], "K_psi": row[B_KA + 2],
            "K_p": row[B_KR], "K_q": row[B_KR + 1], "K_r": row[B_KR + 2],
        }  # fmt: skip

    def _command(self, xh, ref, dt, out, imu, u_prev, active) -> None:  # type: ignore[no-untyped-def]
        n = xh.shape[0]
        imu = np.zeros((n, 6)) if imu is None else imu
        u_prev = np.zeros((n, 4)) if u_prev is None else u_prev
        backstepping_batch(xh, imu, ref, self.params, self.state, u_prev, dt, out, active)


class IncrementalBacksteppingController(BacksteppingController):
    """Incremental backstepping, Eq. 7-83/7-84 and 7-87/7-88 (Section 7-2)."""

    name = "ibks"
    incremental = True
    needs_imu = True
