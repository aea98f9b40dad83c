"""The real-time hover loop of Section 9-6 (Eq. 9-7..9-10) and its supervision (Eq. 9-1).

Horizontal loop (Eq. 9-7, 9-8)::

    x_c = K_xp (x - x_ref) + K_xd (x_dot - x_ref_dot) + K_xi int(x - x_ref)
    phi_sp = -sin(psi) x_c + cos(psi) y_c,   theta_sp = -(cos(psi) x_c + sin(psi) y_c)

Attitude loops (Eq. 9-9; the reference prints p in all three damping terms, each axis uses its
own rate here, see PARAMETERS.md)::

    cmd_roll = K_pp (phi - phi_c) + K_pd (p - phi_c_dot) + K_pi int(phi - phi_c) + K_pdd phi_c_ddot

Vertical loop (Eq. 9-10)::

    cmd_thrust = K_zp (z - z_c) + K_zd (z_dot - z_c_dot) + K_zi int(z - z_c) + K_zdd z_c_ddot + trim

References pass through second-order filters (Appendix D) that give the ``_c``, ``_c_dot`` and
``_c_ddot`` signals; every error is bounded before its gain. In vertical velocity mode
(Eq. 7-104) the position term is off and ``z_c_dot`` is the commanded sink rate.

The flight-test gains were tuned by hand in fixed-point units (Section 9-7) and are not in the
reference. Here the commands are physical (N m, N) and the gains are derived from the same
Table E-1 time constants, so that at hover each loop equals the linear cascade:
``K_xp = -K_x/(g tau_u)``, ``K_xd = -1/(g tau_u)``; ``K_pp = -I_xx/(tau_p tau_phi)``,
``K_pd = -I_xx/tau_p``, ``K_pdd = I_xx``; ``K_zp = m K_z/tau_w``, ``K_zd = m/tau_w``,
``K_zdd = -m``, trim ``m g``.

The supervision matrix Eq. 9-1 maps the four commands to motor inputs. With each command scaled
to the linearised actuator (Eq. 7-124), it is exactly the linear allocation of Section 7-5-2
(:class:`SupervisionAllocation`; the test suite checks the two agree).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..config import Config
from ..core.frames import body_to_ned
from .allocation import NominalActuator, prioritized_mix
from .base import R_ATT, R_ATT_ON, R_PSI, R_ZMODE, BatchController
from .filters import near, second_order_step

__all__ = ["HoverLoopController", "SupervisionAllocation", "SUPERVISION", "hover_loop_batch"]

#: Eq. 9-1: [U1..U4] = S [cmd_roll, cmd_pitch, cmd_yaw, cmd_thrust] (buoyland rotor numbering)
SUPERVISION = np.array(
    [[0.0, 1.0, -1.0, 1.0], [0.0, -1.0, -1.0, 1.0], [-1.0, 0.0, 1.0, 1.0], [1.0, 0.0, 1.0, 1.0]]
)

# gain row
(H_XP, H_XD, H_XI, H_YP, H_YD, H_YI) = range(6)
(H_PP, H_PD, H_PI, H_PDD, H_QP, H_QD, H_QI, H_QDD, H_RP, H_RD, H_RI, H_RDD) = range(6, 18)
(H_ZP, H_ZD, H_ZI, H_ZDD, H_TRIM) = range(18, 23)
H_WN, H_ZETA, H_AWN, H_AZETA, H_EPOS, H_EATT, H_TILT, H_TCOMP, H_G, H_IMAX = range(23, 33)
NH = 33
# state row: reference filters x, y, z, phi, theta, psi (value, rate), integrators, init flag
HS_REF, HS_INT, HS_INIT, HS_ZMODE = 0, 12, 18, 19
HS_C, HS_CD, HS_CDD = 20, 23, 26  # scratch: position reference, its rate and acceleration
NHS = 29


@njit(cache=True)
def _clip(a: float, lim: float) -> float:
    return min(max(a, -lim), lim)


@njit(parallel=True, cache=True)
def hover_loop_batch(
    xh: np.ndarray, ref: np.ndarray, hp: np.ndarray, hs: np.ndarray, dt: float, out: np.ndarray,
    active: np.ndarray,
) -> None:  # fmt: skip
    """Eq. 9-7..9-10 for each vehicle where ``active``; writes ``[M_x, M_y, M_z, F_z]``
    (physical commands)."""
    inf = math.inf
    for n in prange(xh.shape[0]):
        if not active[n]:
            continue
        s, r, c, st = xh[n], ref[n], hp[n], hs[n]
        phi, th, psi = s[6], s[7], s[8]
        cf, sf = math.cos(phi), math.sin(phi)
        ct, sth = math.cos(th), math.sin(th)
        cps, sps = math.cos(psi), math.sin(psi)
        u, v, w = s[3], s[4], s[5]
        vn, ve, vd = body_to_ned(cf, sf, ct, sth, cps, sps, u, v, w)
        zmode = r[R_ZMODE] > 0.5
        if st[HS_INIT] < 0.5:
            for i in range(3):
                st[HS_REF + 2 * i] = s[i]
                st[HS_REF + 2 * i + 1] = 0.0
                st[HS_REF + 6 + 2 * i] = s[6 + i]
                st[HS_REF + 6 + 2 * i + 1] = 0.0
            st[HS_ZMODE] = 1.0 if zmode else 0.0
        if zmode and st[HS_ZMODE] < 0.5:  # back to position mode: restart the z reference here
            st[HS_REF + 4], st[HS_REF + 5] = s[2], vd
        st[HS_ZMODE] = 1.0 if zmode else 0.0

        # position reference filters
        cmds = (r[0], r[1], r[2])
        xc = st[HS_C : HS_C + 3]
        xcd = st[HS_CD : HS_CD + 3]
        xcdd = st[HS_CDD : HS_CDD + 3]
        for i in range(2 if not zmode else 3):
            a, b, d2 = second_order_step(
                st[HS_REF + 2 * i],
                st[HS_REF + 2 * i + 1],
                cmds[i],
                c[H_WN],
                c[H_ZETA],
                dt,
                inf,
                inf,
            )
            st[HS_REF + 2 * i], st[HS_REF + 2 * i + 1] = a, b
            xc[i], xcd[i], xcdd[i] = a, b, d2
        # feed-forward velocity (Eq. 7-105/7-107) in velocity mode; in position mode the
        # reference filters already differentiate a moving position reference (the mission's
        # rate-limited references carry their velocity in r[3:6] too: adding it would count
        # it twice)
        if not zmode:
            st[HS_REF + 4] = s[2]
            xc[2], xcd[2], xcdd[2] = s[2], r[5], 0.0

        imax = c[H_IMAX]
        ep = c[H_EPOS]
        ex = _clip(s[0] - xc[0], ep)
        ey = _clip(s[1] - xc[1], ep)
        st[HS_INT] = _clip(st[HS_INT] + ex * dt, imax)
        st[HS_INT + 1] = _clip(st[HS_INT + 1] + ey * dt, imax)
        x_cmd = c[H_XP] * ex + c[H_XD] * (vn - xcd[0]) + c[H_XI] * st[HS_INT]  # Eq. 9-7
        y_cmd = c[H_YP] * ey + c[H_YD] * (ve - xcd[1]) + c[H_YI] * st[HS_INT + 1]
        phi_sp = _clip(-sps * x_cmd + cps * y_cmd, c[H_TILT])  # Eq. 9-8
        theta_sp = _clip(-(cps * x_cmd + sps * y_cmd), c[H_TILT])
        if r[R_ATT_ON] > 0.0:  # the attitude band holds the commands near the deck's
            phi_sp = _clip(near(phi_sp, r[R_ATT], r[R_ATT_ON]), c[H_TILT])
            theta_sp = _clip(near(theta_sp, r[R_ATT + 1], r[R_ATT_ON]), c[H_TILT])
        asp = (phi_sp, theta_sp, r[R_PSI])

        # attitude reference filters and loops (Eq. 9-9)
        rates = (s[9], s[10], s[11])
        ea = c[H_EATT]
        for i in range(3):
            a, b, d2 = second_order_step(
                st[HS_REF + 6 + 2 * i],
                st[HS_REF + 7 + 2 * i],
                asp[i],
                c[H_AWN],
                c[H_AZETA],
                dt,
                inf,
                inf,
            )
            st[HS_REF + 6 + 2 * i], st[HS_REF + 7 + 2 * i] = a, b
            e = s[6 + i] - a
            if i == 2:
                e = (e + math.pi) % (2.0 * math.pi) - math.pi
            e = _clip(e, ea)
            k = H_PP + 4 * i
            st[HS_INT + 2 + i] = _clip(st[HS_INT + 2 + i] + e * dt, imax)
            out[n, i] = (
                c[k] * e + c[k + 1] * (rates[i] - b) + c[k + 2] * st[HS_INT + 2 + i] + c[k + 3] * d2
            )

        # vertical loop (Eq. 9-10)
        ez = _clip(s[2] - xc[2], ep) if zmode else 0.0
        if zmode:
            st[HS_INT + 5] = _clip(st[HS_INT + 5] + ez * dt, imax)
        thrust = (
            c[H_ZP] * ez
            + c[H_ZD] * (vd - xcd[2])
            + c[H_ZI] * st[HS_INT + 5]
            + c[H_ZDD] * xcdd[2]
            + c[H_TRIM]
        )
        if c[H_TCOMP] > 0.5:
            thrust /= max(cf * ct, 0.5)
        out[n, 3] = thrust
        st[HS_INIT] = 1.0


class HoverLoopController(BatchController):
    """The real-time hover loop (Section 9-6) for a batch of ``n`` vehicles.

    Parameters
    ----------
    cfg : Config
        Parameter set (nominal model, Table E-1 time constants, hover-loop filters).
    n : int
        Batch size.
    """

    name = "hover"
    needs_imu = False
    preferred_allocation = "supervision"

    def __init__(self, cfg: Config, n: int = 1) -> None:
        g, lim, h, v = (
            cfg.controller.gains,
            cfg.controller.limits,
            cfg.controller.hover,
            cfg.vehicle,
        )
        g0 = cfg.environment.atmosphere.g0
        row = np.zeros(NH)
        kx, ky, kz = 1 / g.tau_x, 1 / g.tau_y, 1 / g.tau_z
        row[H_XP], row[H_XD] = -kx / (g0 * g.tau_u), -1 / (g0 * g.tau_u)
        row[H_YP], row[H_YD] = -ky / (g0 * g.tau_v), -1 / (g0 * g.tau_v)
        row[H_XI], row[H_YI] = row[H_XP] * g.ki_position, row[H_YP] * g.ki_position
        for i, (inertia, tr, ta) in enumerate(
            (
                (v.ixx, g.tau_p, g.tau_phi),
                (v.iyy, g.tau_q, g.tau_theta),
                (v.izz, g.tau_r, g.tau_psi),
            )
        ):
            k = H_PP + 4 * i
            row[k] = -inertia / (tr * ta)
            row[k + 1] = -inertia / tr
            row[k + 2] = row[k] * g.ki_attitude
            row[k + 3] = inertia
        row[H_ZP], row[H_ZD] = v.mass * kz / g.tau_w, v.mass / g.tau_w
        row[H_ZI] = row[H_ZP] * g.ki_position
        row[H_ZDD], row[H_TRIM] = -v.mass, v.mass * g0
        row[H_WN], row[H_ZETA] = h.reference_wn, h.reference_zeta
        row[H_AWN], row[H_AZETA] = h.attitude_reference_wn, h.attitude_reference_zeta
        row[H_EPOS], row[H_EATT] = h.max_position_error, math.radians(h.max_attitude_error_deg)
        row[H_TILT] = math.radians(lim.max_tilt_deg)
        row[H_TCOMP] = 1.0 if cfg.controller.tilt_compensation else 0.0
        row[H_G], row[H_IMAX] = g0, lim.max_integrator
        self.params = np.tile(row, (n, 1))
        self.state = np.zeros((n, NHS))
        names = (
            "K_xp", "K_xd", "K_xi", "K_yp", "K_yd", "K_yi",
            "K_phi_p", "K_phi_d", "K_phi_i", "K_phi_dd",
            "K_theta_p", "K_theta_d", "K_theta_i", "K_theta_dd",
            "K_psi_p", "K_psi_d", "K_psi_i", "K_psi_dd",
            "K_zp", "K_zd", "K_zi", "K_zdd", "trim",
        )  # fmt: skip
        self.gains = dict(zip(names, row[: len(names)].tolist(), strict=True))

    def _command(self, xh, ref, dt, out, imu, u_prev, active) -> None:  # type: ignore[no-untyped-def]
        hover_loop_batch(xh, ref, self.params, self.state, dt, out, active)


class SupervisionAllocation:
    """Eq. 9-1: motor inputs ``U = u_0 + S [cmd_roll, cmd_pitch, cmd_yaw, cmd_thrust]``.

    The physical commands are scaled into motor-input units with the linearised actuator about
    hover (Eq. 7-113, 7-116, 7-124): ``cmd_roll = k M_x / (2 b l 2 Omega_0)``, likewise for
    pitch, ``cmd_yaw = k M_z / (4 d 2 Omega_0)``, ``cmd_thrust = k (F_z - W) / (4 b 2 Omega_0)``
    with ``k = k_m (1 + 2 Omega_0 d tau / (eta r^3 J_t))``; inputs are then saturated, with
    roll and pitch kept first (``saturation = "priority"``,
    :func:`~.allocation.prioritized_mix`) or each input clipped on its own (``"clip"``).

    Parameters
    ----------
    nominal : NominalActuator
        Nominal actuator model.
    weight : float
        Nominal weight (N).
    n : int
        Batch size.
    saturation : str
        ``priority`` or ``clip``.
    """

    def __init__(
        self, nominal: NominalActuator, weight: float, n: int = 1, saturation: str = "priority"
    ) -> None:
        if saturation not in ("priority", "clip"):
            raise ValueError(f"saturation must be priority or clip, not {saturation!r}")
        self.priority = saturation == "priority"
        om0 = nominal.hover_speed(weight)
        k = nominal.km * (1.0 + 2.0 * om0 * nominal.d * nominal.tau / nominal.eta_r3_jt)
        two_om0 = 2.0 * om0
        self.scale = np.array(
            [
                k / (2 * nominal.b * nominal.arm * two_om0),
                k / (2 * nominal.b * nominal.arm * two_om0),
                k / (4 * nominal.d * two_om0),
                k / (4 * nominal.b * two_om0),
            ]
        )
        self.weight = weight
        self.u0 = nominal.steady_input(om0)
        self.umax = nominal.steady_input(nominal.omega_max)
        self.n = n

    @classmethod
    def from_config(cls, cfg: Config, n: int = 1) -> SupervisionAllocation:
        """The supervision of the nominal vehicle of ``cfg``."""
        return cls(
            NominalActuator.from_config(cfg),
            cfg.vehicle.mass * cfg.environment.atmosphere.g0,
            n,
            cfg.controller.saturation,
        )

    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Motor inputs ``(N, 4)`` for physical commands ``fm`` ``(N, 4)``, written to ``out``."""
        if fm.shape[0] != self.n:
            raise ValueError(f"batch of {fm.shape[0]} vehicles given to a stage built for {self.n}")
        cmd = fm * self.scale
        cmd[:, 3] = (fm[:, 3] - self.weight) * self.scale[3]
        if self.priority:
            _supervision_priority(cmd, self.u0, self.umax, out)
        else:
            np.clip(self.u0 + cmd @ SUPERVISION.T, 0.0, self.umax, out=out)
        return out


@njit(cache=True)
def _supervision_priority(cmd: np.ndarray, u0: float, umax: float, out: np.ndarray) -> None:
    """Eq. 9-1 with the priority saturation: roll/pitch, then yaw, then thrust."""
    rp, yw, du = np.empty(4), np.empty(4), np.empty(4)
    for n in range(cmd.shape[0]):
        for i in range(4):
            rp[i] = SUPERVISION[i, 0] * cmd[n, 0] + SUPERVISION[i, 1] * cmd[n, 1]
            yw[i] = SUPERVISION[i, 2] * cmd[n, 2]
        prioritized_mix(rp, yw, cmd[n, 3], -u0, umax - u0, du)
        for i in range(4):
            out[n, i] = u0 + du[i]
