"""Control allocation (Section 7-5): from forces and moments to motor inputs.

Two options (``controller.allocation``): ``nonlinear`` (Section 7-5-1, the default) and
``linear`` about the hover trim (Section 7-5-2).

The nonlinear allocation inverts Eq. 7-109 (the matrix is built from the rotor geometry of
:mod:`buoyland.plant.rotors`, so its signs are derived, not typed) to get the squared rotor
speeds (Eq. 7-110), then the steady-state motor input of Eq. 7-111. It uses the *nominal*
model of the vehicle: uncertainty multipliers never reach it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..config import Config
from ..plant.rotors import allocation_matrix

__all__ = [
    "NominalActuator",
    "NonlinearAllocation",
    "LinearAllocation",
    "allocate_nonlinear_batch",
    "allocate_linear_batch",
]

# allocation parameter row: inverse matrix (16), k_m, tau, d, eta r^3 J_t, omega_max
A_INV, A_KM, A_TAU, A_D, A_ETA, A_OMMAX = 0, 16, 17, 18, 19, 20
NA = 21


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
    for n in prange(fm.shape[0]):
        a = ap[n]
        om_max2 = a[A_OMMAX] * a[A_OMMAX]
        k = a[A_D] * a[A_TAU] / a[A_ETA]
        for i in range(4):
            om2 = 0.0
            for j in range(4):
                om2 += a[A_INV + 4 * i + j] * fm[n, j]
            om2 = min(max(om2, 0.0), om_max2)
            om = math.sqrt(om2)
            u_m[n, i] = a[A_KM] * (om + k * om2)


class NonlinearAllocation:
    """Nonlinear control allocation, Eq. 7-109..7-111, for a batch of ``n`` vehicles."""

    def __init__(self, nominal: NominalActuator, n: int = 1) -> None:
        self.nominal = nominal
        self.matrix = allocation_matrix(nominal.b, nominal.d, nominal.arm)
        row = np.zeros(NA)
        row[A_INV : A_INV + 16] = np.linalg.inv(self.matrix).ravel()
        row[A_KM], row[A_TAU], row[A_D] = nominal.km, nominal.tau, nominal.d
        row[A_ETA], row[A_OMMAX] = nominal.eta_r3_jt, nominal.omega_max
        self.params = np.tile(row, (n, 1))

    @classmethod
    def from_config(cls, cfg: Config, n: int = 1) -> NonlinearAllocation:
        return cls(NominalActuator.from_config(cfg), n)

    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Motor inputs ``(N, 4)`` for forces and moments ``fm`` ``(N, 4)``, written to ``out``."""
        _check_batch(fm, self.params)
        allocate_nonlinear_batch(fm, self.params, out)
        return out


@njit(parallel=True, cache=True)
def allocate_linear_batch(fm: np.ndarray, lp: np.ndarray, u_m: np.ndarray) -> None:
    """Eq. 7-118, 7-124 and 7-120 for each vehicle: ``u_m = u_0 + k (T_lca^-1 (fm - fm_0))``.

    ``lp`` rows: T_lca^-1 (16), the trim forces ``[0, 0, 0, 4 b Omega_0^2]`` (4), the trim input
    u_0 (Eq. 7-119) and the gain ``k_m (1 + 2 Omega_0 d tau / (eta r^3 J_t))`` of Eq. 7-124.
    """
    for n in prange(fm.shape[0]):
        a = lp[n]
        for i in range(4):
            om_c = 0.0
            for j in range(4):
                om_c += a[4 * i + j] * (fm[n, j] - a[16 + j])
            u_m[n, i] = a[20] + a[21] * om_c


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
    """

    def __init__(self, nominal: NominalActuator, weight: float, n: int = 1) -> None:
        self.nominal = nominal
        om0 = nominal.hover_speed(weight)
        self.omega0 = om0
        # Eq. 7-116: T_lca = d(Eq. 7-109)/d(Omega) at Omega_0 = 2 Omega_0 B
        self.matrix = 2.0 * om0 * allocation_matrix(nominal.b, nominal.d, nominal.arm)
        row = np.zeros(22)
        row[:16] = np.linalg.inv(self.matrix).ravel()
        row[16:20] = (0.0, 0.0, 0.0, 4.0 * nominal.b * om0**2)
        row[20] = nominal.steady_input(om0)  # Eq. 7-119
        row[21] = nominal.km * (1.0 + 2.0 * om0 * nominal.d * nominal.tau / nominal.eta_r3_jt)
        self.params = np.tile(row, (n, 1))

    @classmethod
    def from_config(cls, cfg: Config, n: int = 1) -> LinearAllocation:
        """The linear allocation of the nominal vehicle of ``cfg``."""
        return cls(
            NominalActuator.from_config(cfg), cfg.vehicle.mass * cfg.environment.atmosphere.g0, n
        )

    def motor_inputs(self, fm: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Motor inputs ``(N, 4)`` for forces and moments ``fm`` ``(N, 4)``, written to ``out``."""
        _check_batch(fm, self.params)
        allocate_linear_batch(fm, self.params, out)
        return out
