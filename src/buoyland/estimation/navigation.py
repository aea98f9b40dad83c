"""The in-loop estimators, batched over vehicles: attitude complementary filter (Appendix C) and
the position/velocity EKF with accelerometer biases (Section 6-3).

Each control step, for each vehicle:

1. **Attitude** (Appendix C): Euler rates from the gyros through Eq. 3-7, complemented by the
   accelerometer's tilt for roll and pitch (time constant ``cf_time_constant``) and by the
   magnetometer for yaw. (A quadrotor's accelerometer mostly reads thrust along body z, so its
   tilt is a weak reference in manoeuvres: hence the long time constant.)
2. **Prediction** of the nine states ``[x, y, z, u, v, w, lambda_Ax, lambda_Ay, lambda_Az]``
   with Eq. 6-56 (accelerometer minus bias, gravity, estimated attitude, measured rates), the
   Jacobian Eq. 6-60, ``Phi = I + F dt + (F dt)^2 / 2`` and ``Q_d = G Q G^T dt`` (accelerometer
   noise plus the acceleration error of the attitude estimate, and a small bias random walk).
3. **Barometer** update of z (Eq. 6-61, every step).
4. **Camera** update of x and y at its **time of validity**: the measurement of step ``j``
   arrives ``D`` steps later; the filter returns to its stored state of step ``j``, fuses it
   there (horizontal position from Eq. 5-13: the known target position minus the
   attitude-compensated relative position), and re-runs the stored predictions and barometer
   updates up to now. The thesis left the delay unhandled.

Updates are scalar and sequential, in the Joseph form. Innovations and their predicted
variances are kept for the reliability tests (camera x, y and barometer).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..sensors.models import CAM_VALID, SensorSuite

__all__ = ["Navigator", "navigate_batch", "NAV_LOG", "position_observability"]

# parameter row
(N_TCF, N_TPSI, N_QACC, N_QB, N_RBARO, N_RCAM, N_CATT, N_G, N_DT, N_DELAY, N_RGPS, N_GPSON,
 N_TGT_N, N_TGT_E) = range(14)  # fmt: skip
NNP = 14
# state row: attitude (3), x (9), P (81), innovations [cam x, cam y, baro] (3) and S (3)
O_ATT, O_X, O_P, O_NU, O_S = 0, 3, 12, 93, 96
NNS = 99
# history per step: x (9), P (81), imu (6), attitude (3), baro (1)
H_X, H_P, H_IMU, H_ATT, H_BARO = 0, 9, 90, 96, 99
NH = 100
NAV_LOG = ("nu_cam_x", "nu_cam_y", "nu_baro", "s_cam_x", "s_cam_y", "s_baro")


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
    """Eq. 6-56 state propagation and Eq. 6-60 covariance propagation over one step."""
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
    # F of Eq. 6-60
    for i in range(81):
        f[i // 9, i % 9] = 0.0
    for i in range(3):
        for j in range(3):
            f[i, 3 + j] = t[i][j]
        f[3 + i, 6 + i] = -1.0
    f[3, 4], f[3, 5] = rr, -qr
    f[4, 3], f[4, 5] = -rr, pr
    f[5, 3], f[5, 4] = qr, -pr
    # Phi = I + F dt + (F dt)^2 / 2, into tmp[0]
    phi_m = tmp[0]
    for i in range(9):
        for j in range(9):
            acc = 0.0
            for k in range(9):
                acc += f[i, k] * f[k, j]
            phi_m[i, j] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt
    # P = Phi P Phi^T + Q_d
    a = tmp[1]
    for i in range(9):
        for j in range(9):
            acc = 0.0
            for k in range(9):
                acc += phi_m[i, k] * p[k, j]
            a[i, j] = acc
    for i in range(9):
        for j in range(9):
            acc = 0.0
            for k in range(9):
                acc += a[i, k] * phi_m[j, k]
            p[i, j] = acc
    q_acc = c[N_QACC] * dt
    for i in range(3):
        p[3 + i, 3 + i] += q_acc
        p[i, i] += q_acc * dt * dt / 3.0
        p[i, 3 + i] += q_acc * dt / 2.0
        p[3 + i, i] += q_acc * dt / 2.0
        p[6 + i, 6 + i] += c[N_QB] * dt
    for i in range(9):
        for j in range(i + 1, 9):
            m = 0.5 * (p[i, j] + p[j, i])
            p[i, j] = m
            p[j, i] = m


@njit(cache=True)
def _scalar_update(x: np.ndarray, p: np.ndarray, j: int, z: float, r: float) -> tuple[float, float]:
    """Update with a measurement of state ``j`` (H = e_j), Joseph form; returns (nu, S)."""
    s = p[j, j] + r
    nu = z - x[j]
    pj = p[:, j].copy()
    for i in range(9):
        x[i] += pj[i] / s * nu
    for i in range(9):
        for k in range(9):
            ki, kk = pj[i] / s, pj[k] / s
            # (I - K e_j^T) P (I - e_j K^T) + K R K^T
            p[i, k] = p[i, k] - ki * pj[k] - pj[i] * kk + ki * kk * s
    return nu, s


@njit(cache=True)
def _attitude(att: np.ndarray, imu: np.ndarray, mag: float, c: np.ndarray) -> None:
    """Appendix C complementary filter, one step."""
    dt = c[N_DT]
    phi, th = att[0], att[1]
    p, q, r = imu[3], imu[4], imu[5]
    sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(th), math.cos(th)
    phid = p + sf * tt * q + cf * tt * r  # Eq. 3-7
    thd = cf * q - sf * r
    psid = (sf * q + cf * r) / ct
    ax, ay, az = imu[0], imu[1], imu[2]
    phi_acc = math.atan2(-ay, -az)
    th_acc = math.atan2(ax, math.sqrt(ay * ay + az * az))
    att[0] += dt * (phid + (phi_acc - phi) / c[N_TCF])
    att[1] += dt * (thd + (th_acc - th) / c[N_TCF])
    epsi = (mag - att[2] + math.pi) % (2.0 * math.pi) - math.pi
    att[2] += dt * (psid + epsi / c[N_TPSI])
    att[2] = (att[2] + math.pi) % (2.0 * math.pi) - math.pi


@njit(parallel=True, cache=True)
def navigate_batch(
    ns: np.ndarray,
    hist: np.ndarray,
    npar: np.ndarray,
    imu: np.ndarray,
    mag: np.ndarray,
    baro: np.ndarray,
    cam: np.ndarray,
    cam_step: int,
    step: int,
    gps: np.ndarray,
    gps_sample: bool,
    xh: np.ndarray,
    work: np.ndarray,
) -> None:
    """One step of the attitude filter and the position EKF for each vehicle (module doc).

    ``ns`` (N, NNS) filter states, ``hist`` (N, L, NH) the last L steps, ``cam`` the camera
    measurement delivered now and valid at ``cam_step`` (-1: none), ``gps`` (N, 3) the GPS
    position, fused in x and y when ``gps_sample`` and the vehicle's ``N_GPSON`` flag is set,
    ``xh`` (N, 12) the output in the plant layout. The camera fix is referred to the believed
    target position ``N_TGT_N``, ``N_TGT_E`` (the anchor), never to the true platform.
    ``work`` is (N, 3, 9, 9) scratch.
    """
    L = hist.shape[1]
    for n in prange(ns.shape[0]):
        c = npar[n]
        st = ns[n]
        att = st[O_ATT : O_ATT + 3]
        x = st[O_X : O_X + 9]
        p = st[O_P : O_P + 81].reshape(9, 9)
        f, tmp = work[n, 0], work[n, 1:3]
        _attitude(att, imu[n], mag[n], c)
        _predict(x, p, imu[n], att, c, f, tmp)
        nu, s = _scalar_update(x, p, 2, -baro[n], c[N_RBARO])
        st[O_NU + 2], st[O_S + 2] = nu, s
        if gps_sample and c[N_GPSON] > 0.5:
            _scalar_update(x, p, 0, gps[n, 0], c[N_RGPS])
            _scalar_update(x, p, 1, gps[n, 1], c[N_RGPS])
        st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = np.nan, np.nan, np.nan, np.nan
        h = hist[n, step % L]
        h[H_X : H_X + 9] = x
        h[H_P : H_P + 81] = p.ravel()
        h[H_IMU : H_IMU + 6] = imu[n]
        h[H_ATT : H_ATT + 3] = att
        h[H_BARO] = baro[n]
        if cam_step >= 0 and cam[n, CAM_VALID] > 0.5 and step - cam_step < L:
            hj = hist[n, cam_step % L]
            xj = hj[H_X : H_X + 9].copy()
            pj = hj[H_P : H_P + 81].copy().reshape(9, 9)
            a = hj[H_ATT : H_ATT + 3]
            cf_, sf_ = math.cos(a[0]), math.sin(a[0])
            ct_, st_ = math.cos(a[1]), math.sin(a[1])
            cp_, sp_ = math.cos(a[2]), math.sin(a[2])
            bx, by, bz = cam[n, 0], cam[n, 1], cam[n, 2]
            # Eq. 5-13: the relative position rotated to NED with the attitude at validity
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
            r_cam = c[N_RCAM] + (c[N_CATT] * rng) ** 2
            nu_x, s_x = _scalar_update(xj, pj, 0, c[N_TGT_N] - rn, r_cam)
            nu_y, s_y = _scalar_update(xj, pj, 1, c[N_TGT_E] - re, r_cam)
            st[O_NU], st[O_NU + 1], st[O_S], st[O_S + 1] = nu_x, nu_y, s_x, s_y
            hj[H_X : H_X + 9] = xj
            hj[H_P : H_P + 81] = pj.ravel()
            # re-run the stored steps from validity to now
            for k in range(cam_step + 1, step + 1):
                hk = hist[n, k % L]
                _predict(xj, pj, hk[H_IMU : H_IMU + 6], hk[H_ATT : H_ATT + 3], c, f, tmp)
                _scalar_update(xj, pj, 2, -hk[H_BARO], c[N_RBARO])
                hk[H_X : H_X + 9] = xj
                hk[H_P : H_P + 81] = pj.ravel()
            x[:] = xj
            p[:, :] = pj
        out = xh[n]
        out[0], out[1], out[2] = x[0], x[1], x[2]
        out[3], out[4], out[5] = x[3], x[4], x[5]
        out[6], out[7], out[8] = att[0], att[1], att[2]
        out[9], out[10], out[11] = imu[n, 3], imu[n, 4], imu[n, 5]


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
        self.params = np.tile(row, (n, 1))
        self.gps_every = max(1, int(round(0.2 / dt)))  # 5 Hz
        self.state = np.zeros((n, NNS))
        self.state[:, O_ATT : O_ATT + 3] = x0[:, 6:9]
        self.state[:, O_X : O_X + 6] = x0[:, 0:6]
        p0 = np.diag(
            [e.initial_position_std**2] * 3
            + [e.initial_velocity_std**2] * 3
            + [e.initial_bias_std**2] * 3
        )
        self.state[:, O_P : O_P + 81] = p0.ravel()
        self.history = np.zeros((n, self.sensors.camera_delay + 2, NH))
        self.xh = np.zeros((n, 12))
        self.work = np.zeros((n, 3, 9, 9))
        self.step_index = 0

    def estimate(
        self, t: float, truth: np.ndarray, u_m: np.ndarray, params: np.ndarray, work: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sample the sensors on the true state and run the filters; returns the estimate
        (N, 12, plant layout) and the measured IMU (N, 6)."""
        k = self.step_index
        sen = self.sensors
        sen.measure(truth, u_m, params, t, k, work)
        navigate_batch(
            self.state, self.history, self.params, sen.imu, sen.mag, sen.baro, sen.camera,
            sen.camera_valid_step, k, sen.gps, k % self.gps_every == 0, self.xh, self.work,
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
        """The EKF covariances (N, 9, 9)."""
        return self.state[:, O_P : O_P + 81].reshape(-1, 9, 9)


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
