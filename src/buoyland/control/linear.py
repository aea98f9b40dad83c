"""The linear cascaded controller (Section 7-3, Eq. 7-97..7-101).

Four cascaded SISO loops, slowest outside: position -> velocity -> attitude -> rate. The
proportional gains are computed from the closed-loop time constants of Table E-1 through
Eq. 7-101 with the *nominal* mass and inertia; integral gains are ``K_i = k_i K_p`` with the
ratios of :class:`~buoyland.config.LinearGains` (zero in the reference).

Implementation choices beyond the reference (stated so a reader can check them):

* horizontal velocity errors are formed in the heading frame (NED velocity rotated by psi),
  which equals the body-axis form of Eq. 7-99 at small roll and pitch and stays right at any
  heading; the vertical loop uses the NED vertical speed;
* the commanded speeds and tilt are bounded (:class:`~buoyland.config.ControlLimits`);
* the collective thrust is divided by cos(phi) cos(theta) when ``tilt_compensation`` is on.

References come as rows ``[x, y, z, vn_ff, ve_ff, vd_ff, z_mode, psi]``: a position set-point
(NED), a velocity feed-forward, and ``z_mode`` = 1 for vertical position control or 0 for
vertical velocity control (``K_z = 0``, Eq. 7-104); in velocity mode the vertical command is
the feed-forward alone (Eq. 7-105/7-107).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..config import Config
from ..core.frames import body_to_ned, wrap_angle
from .base import R_ATT, R_ATT_ON, R_PSI, R_ZMODE, BatchController
from .filters import near

__all__ = [
    "LinearDesign",
    "LinearController",
    "linear_control_batch",
]

# controller parameter row
(C_KP, C_KI) = (0, 12)  # 12 each: p q r phi theta psi u v w x y z
C_MASS, C_G, C_VH, C_VV, C_TILT, C_IMAX, C_TCOMP = 24, 25, 26, 27, 28, 29, 30
NC = 31
LOOPS = ("p", "q", "r", "phi", "theta", "psi", "u", "v", "w", "x", "y", "z")


@dataclass(frozen=True)
class LinearDesign:
    """Proportional gains of Eq. 7-101, in loop order ``LOOPS``."""

    kp: tuple[float, ...]
    ki: tuple[float, ...]

    @classmethod
    def from_config(cls, cfg: Config) -> LinearDesign:
        """Eq. 7-101 with the nominal (not uncertain) mass and inertia."""
        g, v = cfg.controller.gains, cfg.vehicle
        g0 = cfg.environment.atmosphere.g0
        kp = (
            v.ixx / g.tau_p,
            v.iyy / g.tau_q,
            v.izz / g.tau_r,
            1.0 / g.tau_phi,
            1.0 / g.tau_theta,
            1.0 / g.tau_psi,
            -1.0 / (g0 * g.tau_u),
            1.0 / (g0 * g.tau_v),
            -v.mass / g.tau_w,
            1.0 / g.tau_x,
            1.0 / g.tau_y,
            1.0 / g.tau_z,
        )
        ratios = (g.ki_rate,) * 3 + (g.ki_attitude,) * 3 + (g.ki_velocity,) * 3
        ratios += (g.ki_position,) * 3
        return cls(kp=kp, ki=tuple(k * r for k, r in zip(kp, ratios, strict=True)))

    def as_dict(self) -> dict[str, float]:
        return {f"K_{name}": k for name, k in zip(LOOPS, self.kp, strict=True)}


@njit(cache=True)
def _clip(a: float, lim: float) -> float:
    return min(max(a, -lim), lim)


@njit(cache=True)
def _loop(
    e: float, kp: float, ki: float, integ: np.ndarray, k: int, dt: float, imax: float
) -> float:
    """Proportional-integral term of one SISO loop (Eq. 7-97..7-100)."""
    if ki != 0.0:
        integ[k] = _clip(integ[k] + e * dt, imax)
        return kp * e + ki * integ[k]
    return kp * e


@njit(parallel=True, cache=True)
def linear_control_batch(
    xh: np.ndarray, ref: np.ndarray, cp: np.ndarray, integ: np.ndarray, dt: float, out: np.ndarray,
    active: np.ndarray,
) -> None:  # fmt: skip
    """Eq. 7-97..7-100 for each vehicle where ``active``; writes ``[M_x, M_y, M_z, F_z]`` rows
    into ``out``.

    ``xh`` rows hold the estimated (or true) state in the plant layout (first 12 entries).
    """
    for n in prange(xh.shape[0]):
        if not active[n]:
            continue
        s = xh[n]
        c = cp[n]
        r = ref[n]
        ig = integ[n]
        imax = c[C_IMAX]
        cf, sf = math.cos(s[6]), math.sin(s[6])
        ct, st = math.cos(s[7]), math.sin(s[7])
        cps, sps = math.cos(s[8]), math.sin(s[8])
        u, v, w = s[3], s[4], s[5]
        vn, ve, vd = body_to_ned(cf, sf, ct, st, cps, sps, u, v, w)

        # position loop, Eq. 7-100 (+ feed-forward; K_z = 0 in velocity mode, Eq. 7-104)
        vn_ref = _loop(r[0] - s[0], c[C_KP + 9], c[C_KI + 9], ig, 9, dt, imax) + r[3]
        ve_ref = _loop(r[1] - s[1], c[C_KP + 10], c[C_KI + 10], ig, 10, dt, imax) + r[4]
        if r[R_ZMODE] > 0.5:
            vd_ref = _loop(r[2] - s[2], c[C_KP + 11], c[C_KI + 11], ig, 11, dt, imax) + r[5]
        else:
            ig[11] = 0.0
            vd_ref = r[5]
        vh = math.sqrt(vn_ref * vn_ref + ve_ref * ve_ref)
        if vh > c[C_VH]:
            vn_ref *= c[C_VH] / vh
            ve_ref *= c[C_VH] / vh
        vd_ref = _clip(vd_ref, c[C_VV])

        # velocity loop, Eq. 7-99, horizontal errors in the heading frame
        eu = cps * (vn_ref - vn) + sps * (ve_ref - ve)
        ev = -sps * (vn_ref - vn) + cps * (ve_ref - ve)
        theta_ref = _clip(_loop(eu, c[C_KP + 6], c[C_KI + 6], ig, 6, dt, imax), c[C_TILT])
        phi_ref = _clip(_loop(ev, c[C_KP + 7], c[C_KI + 7], ig, 7, dt, imax), c[C_TILT])
        if r[R_ATT_ON] > 0.0:  # the attitude band holds the commands near the deck's
            phi_ref = _clip(near(phi_ref, r[R_ATT], r[R_ATT_ON]), c[C_TILT])
            theta_ref = _clip(near(theta_ref, r[R_ATT + 1], r[R_ATT_ON]), c[C_TILT])
        fz = _loop(vd_ref - vd, c[C_KP + 8], c[C_KI + 8], ig, 8, dt, imax) + c[C_MASS] * c[C_G]
        if c[C_TCOMP] > 0.5:
            fz /= max(cf * ct, 0.5)

        # attitude loop, Eq. 7-98
        epsi = wrap_angle(r[R_PSI] - s[8])
        p_ref = _loop(phi_ref - s[6], c[C_KP + 3], c[C_KI + 3], ig, 3, dt, imax)
        q_ref = _loop(theta_ref - s[7], c[C_KP + 4], c[C_KI + 4], ig, 4, dt, imax)
        r_ref = _loop(epsi, c[C_KP + 5], c[C_KI + 5], ig, 5, dt, imax)

        # rate loop, Eq. 7-97
        out[n, 0] = _loop(p_ref - s[9], c[C_KP + 0], c[C_KI + 0], ig, 0, dt, imax)
        out[n, 1] = _loop(q_ref - s[10], c[C_KP + 1], c[C_KI + 1], ig, 1, dt, imax)
        out[n, 2] = _loop(r_ref - s[11], c[C_KP + 2], c[C_KI + 2], ig, 2, dt, imax)
        out[n, 3] = fz


class LinearController(BatchController):
    """The cascaded linear controller for a batch of ``n`` vehicles (nominal model only)."""

    name = "lin"

    def __init__(self, cfg: Config, n: int = 1) -> None:
        self.design = LinearDesign.from_config(cfg)
        lim = cfg.controller.limits
        row = np.zeros(NC)
        row[C_KP : C_KP + 12] = self.design.kp
        row[C_KI : C_KI + 12] = self.design.ki
        row[C_MASS] = cfg.vehicle.mass  # nominal: no uncertainty multiplier
        row[C_G] = cfg.environment.atmosphere.g0
        row[C_VH] = lim.max_horizontal_speed
        row[C_VV] = lim.max_vertical_speed
        row[C_TILT] = math.radians(lim.max_tilt_deg)
        row[C_IMAX] = lim.max_integrator
        row[C_TCOMP] = 1.0 if cfg.controller.tilt_compensation else 0.0
        self.params = np.tile(row, (n, 1))
        self.integrators = np.zeros((n, 12))

    needs_imu = False

    def _command(self, xh, ref, dt, out, imu, u_prev, active) -> None:  # type: ignore[no-untyped-def]
        linear_control_batch(xh, ref, self.params, self.integrators, dt, out, active)
