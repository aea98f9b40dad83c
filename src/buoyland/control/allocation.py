"""Control allocation (Section 7-5): from forces and moments to motor inputs.

Two options (``controller.allocation``): ``nonlinear`` (Section 7-5-1, the default) and
``linear`` about the hover trim (Section 7-5-2).

The nonlinear allocation inverts Eq. 7-109 (the matrix is built from the rotor geometry of
:mod:`buoyland.plant.rotors`, so its signs are derived, not typed) to get the squared rotor
speeds (Eq. 7-110), then the steady-state motor input of Eq. 7-111. It uses the *nominal*
model of the vehicle: uncertainty multipliers never reach it.

Saturation (``controller.saturation``, an addition to the reference): with ``priority`` (the
default) a command the rotors cannot give is reduced in the order a real autopilot protects
(PX4's mixer, Paparazzi's WLS allocation): the roll and pitch moments are kept whole, scaled
down along their own direction only if even they do not fit; then as much yaw moment as still
fits; the collective thrust is moved last, as little as possible (:func:`prioritized_mix`).
``clip`` saturates each rotor on its own (the thesis), which at saturation loses the moments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..config import Config
from ..plant.rotors import allocation_matrix

__all__ = [
    "prioritized_mix",
    "NominalActuator",
    "NonlinearAllocation",
    "LinearAllocation",
    "allocate_nonlinear_batch",
    "allocate_linear_batch",
]

# allocation parameter row: inverse matrix (16), k_m, tau, d, eta r^3 J_t, omega_max, priority
A_INV, A_KM, A_TAU, A_D, A_ETA, A_OMMAX, A_PRIO = 0, 16, 17, 18, 19, 20, 21
NA = 22
SATURATIONS = ("priority", "clip")


@njit(cache=True)
def _span(a: np.ndarray, y: np.ndarray, k: float) -> tuple[float, float]:
    lo, hi = math.inf, -math.inf
    for i in range(a.shape[0]):
        v = a[i] + k * y[i]
        lo = min(lo, v)
        hi = max(hi, v)
    return lo, hi


@njit(cache=True)
def prioritized_mix(
    a: np.ndarray, y: np.ndarray, s0: float, lo: float, hi: float, out: np.ndarray
) -> None:
    """Per-rotor commands ``out_i = s + k_rp a_i + k_y y_i`` inside ``[lo, hi]``, keeping roll
    and pitch first, then yaw, then the collective.

    ``a`` holds each rotor's share of the roll and pitch moments, ``y`` its share of the yaw
    moment and ``s0`` the collective share (equal for every rotor) in the allocation's own
    units (squared rotor speed, speed deviation or motor input). The roll/pitch part is kept
    whole (``k_rp = 1``) when its spread fits the range, else scaled down along its direction;
    ``k_y`` is the largest yaw fraction in [0, 1] that still fits beside it (the spread is
    convex in ``k_y``, so bisection finds it); the collective ``s`` is ``s0`` moved as little
    as needed to bring every rotor inside the range. A command that fits is returned as is.
    """
    inside = True
    for i in range(a.shape[0]):
        v = (a[i] + y[i]) + s0  # the same rounding as the full path below
        inside &= lo <= v <= hi
    if inside:  # the common case: nothing to give up
        for i in range(a.shape[0]):
            out[i] = (a[i] + y[i]) + s0
        return
    width = hi - lo
    k_rp, k_y = 1.0, 1.0
    amin, amax = _span(a, y, 0.0)
    if amax - amin > width:
        k_rp, k_y = width / (amax - amin), 0.0
    else:
        bmin, bmax = _span(a, y, 1.0)
        if bmax - bmin > width:
            k_lo, k_hi = 0.0, 1.0
            for _ in range(40):
                mid = 0.5 * (k_lo + k_hi)
                bmin, bmax = _span(a, y, mid)
                if bmax - bmin > width:
                    k_hi = mid
                else:
                    k_lo = mid
            k_y = k_lo
    bmin, bmax = math.inf, -math.inf
    for i in range(a.shape[0]):
        out[i] = k_rp * a[i] + k_y * y[i]
        bmin = min(bmin, out[i])
        bmax = max(bmax, out[i])
    s = min(max(s0, lo - bmin), hi - bmax)
    for i in range(a.shape[0]):
        out[i] = min(max(out[i] + s, lo), hi)  # the clip only removes rounding


@dataclass(frozen=True)
class NominalActuator:
    """The nominal hover factors and motor constants a controller designs with.

    ``b`` and ``d`` are Eq. 3-20/3-24 at the ISA sea-level density (Eq. 7-108).
    """

    b: float
    d: float
    arm: float
    km: float
    tau: float
    eta_r3_jt: float
    omega_max: float

    @classmethod
    def from_config(cls, cfg: Config) -> NominalActuator:
        v, a = cfg.vehicle, cfg.actuator
        rho = cfg.environment.atmosphere.rho0
        area = math.pi * v.rotor_radius**2
        return cls(
            b=v.thrust_coefficient * rho * area * v.rotor_radius**2,
            d=v.moment_coefficient * rho * area * v.rotor_radius**3,
            arm=v.arm_length,
            km=a.torque_constant,
            tau=a.time_constant,
            eta_r3_jt=a.efficiency * a.reduction_ratio**3 * a.total_inertia,
            omega_max=a.omega_max,
        )

    def hover_speed(self, weight: float) -> float:
        """Eq. 7-113: Omega_0 = sqrt(W / 4b) (rad/s)."""
        return math.sqrt(weight / (4.0 * self.b))

    def steady_input(self, omega: float) -> float:
        """Eq. 7-111: the motor input that holds ``omega`` in steady state."""
        return self.km * (omega + self.d * self.tau / self.eta_r3_jt * omega * omega)

    def linear_time_constant(self, omega0: float) -> float:
        """Eq. 7-123: time constant (s) of the motor linearised about ``omega0``.

        The reference prints the inverse of the (negative) pole; the time constant is its
        magnitude, 1 / (1/tau + 2 d Omega_0 / (eta r^3 J_t)).
        """
        return 1.0 / (1.0 / self.tau + 2.0 * self.d * omega0 / self.eta_r3_jt)


def _check_batch(rows: np.ndarray, params: np.ndarray) -> None:
    """The kernels index parameter rows by vehicle: a size mismatch must not read past them."""
    if rows.shape[0] != params.shape[0]:
        raise ValueError(
            f"batch of {rows.shape[0]} vehicles given to a stage built for {params.shape[0]}"
        )


@njit(parallel=True, cache=True)
def allocate_nonlinear_batch(fm: np.ndarray, ap: np.ndarray, u_m: np.ndarray) -> None:
    """Eq. 7-110 and 7-111 for each vehicle: ``fm`` rows are [M_x, M_y, M_z, F_z]."""
    scratch = np.empty((fm.shape[0], 3, 4))  # one allocation per call, none per vehicle
    for n in prange(fm.shape[0]):
        a = ap[n]
        om_max2 = a[A_OMMAX] * a[A_OMMAX]
        k = a[A_D] * a[A_TAU] / a[A_ETA]
        rp, yw, om2 = scratch[n, 0], scratch[n, 1], scratch[n, 2]
        for i in range(4):
            rp[i] = a[A_INV + 4 * i] * fm[n, 0] + a[A_INV + 4 * i + 1] * fm[n, 1]
            yw[i] = a[A_INV + 4 * i + 2] * fm[n, 2]
            om2[i] = rp[i] + yw[i] + a[A_INV + 4 * i + 3] * fm[n, 3]
        if a[A_PRIO] > 0.5:
            prioritized_mix(rp, yw, a[A_INV + 3] * fm[n, 3], 0.0, om_max2, om2)
        for i in range(4):
            o2 = min(max(om2[i], 0.0), om_max2)
            om = math.sqrt(o2)
            u_m[n, i] = a[A_KM] * (om + k * o2)


def _collective_column(inv: np.ndarray) -> None:
    """The priority mixing moves one collective for all rotors: the thrust column of the
    inverse allocation must be the same for every rotor (true of the symmetric layouts)."""
    col = inv[:, 3]
    if not np.allclose(col, col[0], rtol=1e-9, atol=0.0):
        raise ValueError("priority allocation needs equal thrust shares for every rotor")


class NonlinearAllocation:
    """Nonlinear control allocation, Eq. 7-109..7-111, for a batch of ``n`` vehicles.

    Parameters
    ----------
    nominal : NominalActuator
        The nominal actuator model.
    n : int
        Batch size.
    saturation : str
        ``priority`` or ``clip`` (module docstring).
    """

    def __init__(self, nominal: NominalActuator, n: int = 1, saturation: str = "priority") -> None:
        if saturation not in SATURATIONS:
            raise ValueError(f"saturation must be one of {SATURATIONS}, not {saturation!r}")
        self.nominal = nominal
        self.matrix = allocation_matrix(nominal.b, nominal.d, nominal.arm)
        inv = np.linalg.inv(self.matrix)
        _collective_column(inv)
        row = np.zeros(NA)
        row[A_INV : A_INV + 16] = inv.ravel()
        row[A_KM], row[A_TAU], row[A_D] = nominal.km, nominal.tau, nominal.d
        row[A_ETA], row[A_OMMAX] = nominal.eta_r3_jt, nominal.omega_max
        row[A_PRIO] = 1.0 if saturation == "priority" else 0.0
        self.params = np.tile(row, (n, 1))

    @classmethod
    def from_config(cls, cfg: Config, n: int = 1) -> NonlinearAllocation:
        """The nonlinear allocation of the nominal vehicle of ``cfg``."""
        return cls(NominalActuator.from_config(cfg), n, cfg.controller.saturation)

    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Motor inputs ``(N, 4)`` for forces and moments ``fm`` ``(N, 4)``, written to ``out``."""
        _check_batch(fm, self.params)
        allocate_nonlinear_batch(fm, self.params, out)
        return out


@njit(parallel=True, cache=True)
def allocate_linear_batch(fm: np.ndarray, lp: np.ndarray, u_m: np.ndarray) -> None:
    """Eq. 7-118, 7-124 and 7-120 for each vehicle: ``u_m = u_0 + k (T_lca^-1 (fm - fm_0))``.

    ``lp`` rows: T_lca^-1 (16), the trim forces ``[0, 0, 0, 4 b Omega_0^2]`` (4), the trim input
    u_0 (Eq. 7-119), the gain ``k_m (1 + 2 Omega_0 d tau / (eta r^3 J_t))`` of Eq. 7-124, the
    saturated input u_max and the priority flag (the range of ``om_c`` is ``u`` in [0, u_max]).
    """
    scratch = np.empty((fm.shape[0], 3, 4))  # one allocation per call, none per vehicle
    for n in prange(fm.shape[0]):
        a = lp[n]
        rp, yw, om_c = scratch[n, 0], scratch[n, 1], scratch[n, 2]
        for i in range(4):
            rp[i] = a[4 * i] * (fm[n, 0] - a[16]) + a[4 * i + 1] * (fm[n, 1] - a[17])
            yw[i] = a[4 * i + 2] * (fm[n, 2] - a[18])
            om_c[i] = rp[i] + yw[i] + a[4 * i + 3] * (fm[n, 3] - a[19])
        if a[23] > 0.5:
            lo, hi = -a[20] / a[21], (a[22] - a[20]) / a[21]
            prioritized_mix(rp, yw, a[3] * (fm[n, 3] - a[19]), lo, hi, om_c)
        for i in range(4):
            u_m[n, i] = a[20] + a[21] * om_c[i]


class LinearAllocation:
    """Linear control allocation about the hover trim (Section 7-5-2, Eq. 7-112..7-124).

    Parameters
    ----------
    nominal : NominalActuator
        The nominal actuator model.
    weight : float
        Nominal weight W (N) that sets the trim Omega_0 = sqrt(W / 4b) (Eq. 7-113).
    n : int
        Batch size.
    saturation : str
        ``priority`` or ``clip`` (module docstring).
    """

    def __init__(
        self, nominal: NominalActuator, weight: float, n: int = 1, saturation: str = "priority"
    ) -> None:
        if saturation not in SATURATIONS:
            raise ValueError(f"saturation must be one of {SATURATIONS}, not {saturation!r}")
        self.nominal = nominal
        om0 = nominal.hover_speed(weight)
        self.omega0 = om0
        # Eq. 7-116: T_lca = d(Eq. 7-109)/d(Omega) at Omega_0 = 2 Omega_0 B
        self.matrix = 2.0 * om0 * allocation_matrix(nominal.b, nominal.d, nominal.arm)
        inv = np.linalg.inv(self.matrix)
        _collective_column(inv)
        row = np.zeros(24)
        row[:16] = inv.ravel()
        row[16:20] = (0.0, 0.0, 0.0, 4.0 * nominal.b * om0**2)
        row[20] = nominal.steady_input(om0)  # Eq. 7-119
        row[21] = nominal.km * (1.0 + 2.0 * om0 * nominal.d * nominal.tau / nominal.eta_r3_jt)
        row[22] = nominal.steady_input(nominal.omega_max)
        row[23] = 1.0 if saturation == "priority" else 0.0
        self.params = np.tile(row, (n, 1))

    @classmethod
    def from_config(cls, cfg: Config, n: int = 1) -> LinearAllocation:
        """The linear allocation of the nominal vehicle of ``cfg``."""
        return cls(
            NominalActuator.from_config(cfg),
            cfg.vehicle.mass * cfg.environment.atmosphere.g0,
            n,
            cfg.controller.saturation,
        )

    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Motor inputs ``(N, 4)`` for forces and moments ``fm`` ``(N, 4)``, written to ``out``."""
        _check_batch(fm, self.params)
        allocate_linear_batch(fm, self.params, out)
        return out
