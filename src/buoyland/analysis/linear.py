"""Linear analysis of the designed loops: hover model, closed-loop poles, margins (Section 9-8).

Linear analysis: the linearised hover model (Eq. 7-95), the closed-loop poles of the designed
gains, Bode plots and stability margins, the delay margin included (Section 9-8).

Everything goes through python-control: the crossovers come from
:func:`control.stability_margins`, never from a hand-written search. Its phase margin is of
the phase wrapped into (-180, 180] deg, which calls a loop whose phase is -189.8 deg at the
crossover (a long delay) stable with +170.2 deg; the phase margin here is of the unwrapped
phase, continued from its low-frequency asymptote (``-90`` deg per integrator), and the
closed loop's poles say whether the loop is stable. The delay margin is the phase margin
divided by the gain-crossover frequency, the extra loop delay that brings the phase margin
to zero (negative: the delay to take away).

The loops are analysed one axis chain at a time, as they were designed (Section 7-3-2):

=========  ===============================  ========================
chain      states                           loop broken at
=========  ===============================  ========================
lateral    p, phi, v, y                     roll moment M_x
longitud.  q, theta, u, x                   pitch moment M_y
vertical   w, z                             thrust F_z
yaw        r, psi                           yaw moment M_z
=========  ===============================  ========================

With the proportional gains of Eq. 7-101 the cascade is the state feedback
``u = -K x`` with ``K = [K_p, K_p K_phi, K_p K_phi K_v, K_p K_phi K_v K_y]`` (and so on), and
the loop transfer function at the plant input is ``L(s) = K (sI - A)^-1 B``, optionally
through the linearised actuator lag of Eq. 7-123.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from ..config import Config
from ..control.allocation import NominalActuator
from ..control.linear import LinearDesign

__all__ = [
    "Margins",
    "margins",
    "unwrapped_phase_deg",
    "section_9_8_loop",
    "hover_model",
    "axis_chain",
    "axis_loop",
    "closed_loop_poles",
    "velocity_loop",
    "CHAINS",
]

CHAINS = ("lateral", "longitudinal", "vertical", "yaw")


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop transfer function.

    Attributes: gain margin (factor, inf if none), phase margin (deg, of the unwrapped
    phase), gain-crossover and phase-crossover frequencies (rad/s), delay margin (s),
    stability margin (min |1 + L|), and whether the closed loop is stable (its poles).
    """

    gain_margin: float
    phase_margin_deg: float
    crossover_rad_s: float
    phase_crossover_rad_s: float
    delay_margin_s: float
    stability_margin: float
    stable: bool = True

    def as_dict(self) -> dict[str, float | bool]:
        return {k: v if isinstance(v, bool) else float(v) for k, v in self.__dict__.items()}


def unwrapped_phase_deg(loop: ct.LTI, w: float, points: int = 4000) -> float:
    """The phase (deg) of ``loop`` at ``w`` (rad/s), unwrapped along frequency from four
    decades below, where it starts on its asymptote: ``-90`` deg per integrator (poles at 0
    less zeros at 0) plus the angle of the remaining low-frequency gain."""
    grid = np.geomspace(w * 1e-4, w, points)
    phase = np.unwrap(np.angle(np.asarray(loop(1j * grid), dtype=complex).ravel()))
    n_int = int(np.sum(np.abs(ct.poles(loop)) < 1e-9) - np.sum(np.abs(ct.zeros(loop)) < 1e-9))
    low = complex(np.asarray(loop(1j * grid[0])).ravel()[0]) * (1j * grid[0]) ** n_int
    expected = math.atan2(low.imag, low.real) - n_int * math.pi / 2
    phase += 2 * math.pi * round((expected - phase[0]) / (2 * math.pi))
    return math.degrees(float(phase[-1]))


def margins(loop: ct.LTI) -> Margins:
    """Stability margins of the loop transfer function ``loop`` (negative feedback).

    Parameters
    ----------
    loop : control.LTI
        Open-loop transfer function L(s).
    """
    gm, pm, sm, wpc, wgc, _wms = ct.stability_margins(loop)
    crossing = bool(wgc and np.isfinite(wgc) and wgc > 0)
    if crossing:  # python-control's is of the wrapped phase (module docstring)
        pm = 180.0 + unwrapped_phase_deg(loop, float(wgc))
    delay = math.radians(pm) / wgc if crossing else math.inf
    closed = ct.poles(ct.feedback(loop, 1))
    return Margins(
        gain_margin=float(gm),
        phase_margin_deg=float(pm),
        crossover_rad_s=float(wgc),
        phase_crossover_rad_s=float(wpc),
        delay_margin_s=float(delay),
        stability_margin=float(sm),
        stable=bool(np.all(closed.real < 0.0)),
    )


def section_9_8_loop(
    wn: float = 3.0, zeta: float = 0.7, gain: float = -0.2, g: float = 9.81
) -> ct.TransferFunction:
    """The example of Section 9-8: an inner roll loop ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` and
    an outer proportional gain on lateral velocity (v_dot = g phi).

    Parameters
    ----------
    wn : float
        Inner-loop natural frequency (rad/s).
    zeta : float
        Inner-loop damping.
    gain : float
        Outer gain (rad/(m/s)); the reference's -0.2 is a negative-feedback gain.
    g : float
        Gravity (m/s^2).

    Returns
    -------
    control.TransferFunction
        The open loop ``|gain| g wn^2 / (s (s^2 + 2 zeta wn s + wn^2))``.
    """
    return ct.tf([abs(gain) * g * wn**2], [1.0, 2 * zeta * wn, wn**2, 0.0])


def hover_model(cfg: Config) -> ct.StateSpace:
    """Eq. 7-95: the linearised hover model, nominal mass and inertia.

    States ``[p, q, r, phi, theta, psi, u, v, w, x, y, z]``; inputs
    ``[M_x, M_y, M_z, dF_z]`` (thrust deviation from the weight); outputs the states.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    """
    v, g = cfg.vehicle, cfg.environment.atmosphere.g0
    a = np.zeros((12, 12))
    b = np.zeros((12, 4))
    b[0, 0], b[1, 1], b[2, 2] = 1 / v.ixx, 1 / v.iyy, 1 / v.izz
    a[3, 0] = a[4, 1] = a[5, 2] = 1.0  # Euler rates = body rates
    a[6, 4] = -g  # u_dot = -g theta
    a[7, 3] = g  # v_dot = g phi
    b[8, 3] = -1 / v.mass  # w_dot = -dF_z / m
    a[9, 6] = a[10, 7] = a[11, 8] = 1.0
    return ct.ss(a, b, np.eye(12), np.zeros((12, 4)))


def axis_chain(cfg: Config, chain: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, K)`` of one axis chain of Eq. 7-95 and its cascade gain (module docstring).

    Parameters
    ----------
    cfg : Config
        Parameter set.
    chain : str
        One of :data:`CHAINS`.
    """
    v, g = cfg.vehicle, cfg.environment.atmosphere.g0
    k = LinearDesign.from_config(cfg).as_dict()
    if chain == "lateral":
        a = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, g, 0, 0], [0, 0, 1, 0]], float)
        b = np.array([[1 / v.ixx], [0], [0], [0]])
        kk = [k["K_p"], k["K_p"] * k["K_phi"], k["K_p"] * k["K_phi"] * k["K_v"]]
        kk.append(kk[-1] * k["K_y"])
    elif chain == "longitudinal":
        a = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, -g, 0, 0], [0, 0, 1, 0]], float)
        b = np.array([[1 / v.iyy], [0], [0], [0]])
        kk = [k["K_q"], k["K_q"] * k["K_theta"], k["K_q"] * k["K_theta"] * k["K_u"]]
        kk.append(kk[-1] * k["K_x"])
    elif chain == "vertical":
        a = np.array([[0, 0], [1, 0]], float)
        b = np.array([[-1 / v.mass], [0]])
        kk = [-k["K_w"], -k["K_w"] * k["K_z"]]  # dF_z = K_w (w_ref - w), w_ref = K_z (z_ref - z)
        kk = [-x for x in kk]
    elif chain == "yaw":
        a = np.array([[0, 0], [1, 0]], float)
        b = np.array([[1 / v.izz], [0]])
        kk = [k["K_r"], k["K_r"] * k["K_psi"]]
    else:
        raise ValueError(f"unknown chain {chain!r}; known: {', '.join(CHAINS)}")
    return a, b, np.array([kk], float)


def _motor_lag(cfg: Config) -> ct.TransferFunction:
    """The linearised motor at hover, 1 / (tau s + 1) with tau of Eq. 7-123."""
    nom = NominalActuator.from_config(cfg)
    tau = nom.linear_time_constant(
        nom.hover_speed(cfg.vehicle.mass * cfg.environment.atmosphere.g0)
    )
    return ct.tf([1.0], [tau, 1.0])


def _with_delay(loop: ct.LTI, delay: float) -> ct.LTI:
    """``loop`` times a pure delay as a 5th-order Pade approximation (unchanged for 0)."""
    if delay <= 0:
        return loop
    num, den = ct.pade(delay, 5)
    return loop * ct.tf(num, den)


def axis_loop(cfg: Config, chain: str, actuator: bool = True, delay: float = 0.0) -> ct.LTI:
    """The loop transfer function at the plant input of one axis chain.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    chain : str
        One of :data:`CHAINS`.
    actuator : bool
        Include the linearised motor lag of Eq. 7-123 at hover.
    delay : float
        A pure delay (s), as a 5th-order Pade approximation (e.g. a camera delay).
    """
    a, b, k = axis_chain(cfg, chain)
    loop: ct.LTI = ct.ss(a, b, k, np.zeros((1, 1)))
    loop = ct.tf(loop)
    if actuator:
        loop = loop * _motor_lag(cfg)
    return _with_delay(loop, delay)


def velocity_loop(
    cfg: Config, chain: str = "lateral", actuator: bool = True, delay: float = 0.0
) -> ct.LTI:
    """The horizontal loop broken at the velocity measurement (where vision enters, as in
    Section 9-8): inner attitude and rate loops closed, outer PI-like path
    ``K_v (1 + K_y / s)`` (position through velocity), ``v_dot = +-g theta/phi``.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    chain : str
        ``"lateral"`` or ``"longitudinal"``.
    actuator : bool
        Include the linearised motor lag of Eq. 7-123 in the inner loop.
    delay : float
        A pure delay (s) on the velocity measurement (5th-order Pade).
    """
    v, g = cfg.vehicle, cfg.environment.atmosphere.g0
    k = LinearDesign.from_config(cfg).as_dict()
    if chain == "lateral":
        inertia, kr, ka, kv, kp, sign = v.ixx, k["K_p"], k["K_phi"], k["K_v"], k["K_y"], 1.0
    elif chain == "longitudinal":
        inertia, kr, ka, kv, kp, sign = v.iyy, k["K_q"], k["K_theta"], k["K_u"], k["K_x"], -1.0
    else:
        raise ValueError("velocity loops exist for the lateral and longitudinal chains only")
    s_ = ct.tf("s")
    act = _motor_lag(cfg) if actuator else 1
    rate_cl = ct.feedback(kr * act / (inertia * s_), 1)  # p / p_ref
    att_cl = ct.feedback(ka * rate_cl / s_, 1)  # phi / phi_ref
    loop = kv * (1 + kp / s_) * att_cl * sign * g / s_  # K_u < 0 with u_dot = -g theta
    return ct.minreal(_with_delay(loop, delay), verbose=False)


def closed_loop_poles(cfg: Config, chain: str, actuator: bool = False) -> np.ndarray:
    """Closed-loop poles of one axis chain under the designed proportional gains.

    Parameters
    ----------
    cfg : Config
        Parameter set.
    chain : str
        One of :data:`CHAINS`.
    actuator : bool
        Include the linearised motor lag of Eq. 7-123.
    """
    loop = axis_loop(cfg, chain, actuator=actuator)
    return np.sort_complex(ct.poles(ct.feedback(loop, 1)))
