"""Kalman filtering core (Section 6-1): KF, EKF and iterated EKF, discretisation, reliability.

The filters know nothing of the model: it comes in as functions (FilterPy's style). After every
step they keep the prior and posterior, the innovation and its covariance, so the consistency
statistics of Section 6-1-4 cost nothing:

* :class:`KalmanFilter`: Eq. 6-14..6-18 (Joseph-form covariance update, Eq. 6-18);
* :class:`ExtendedKalmanFilter`: Eq. 6-24..6-30 (prediction by integrating f, Joseph update);
* :class:`IteratedExtendedKalmanFilter`: Eq. 6-31..6-33 (local iterations of the update).

Discretisation (Eq. 6-19..6-22): :func:`discretize` gives Phi = e^{F dt}, Psi and Q_d exactly
through one matrix exponential (Van Loan's method); :func:`qd_trapezoid` is the approximation
Eq. 6-22.

Reliability (Section 6-1-4): :func:`innovation_tests` (zero mean, whiteness, consistency with
Eq. 6-35), :func:`nis` and :func:`nees` with chi-square bounds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm
from scipy.stats import chi2

__all__ = [
    "discretize",
    "qd_trapezoid",
    "joseph_update",
    "KalmanFilter",
    "ExtendedKalmanFilter",
    "IteratedExtendedKalmanFilter",
    "StepRecord",
    "innovation_tests",
    "nis",
    "nees",
    "chi2_bounds",
    "is_psd",
]


def discretize(
    f: np.ndarray, g: np.ndarray, q: np.ndarray, dt: float, b: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 6-19..6-21 exactly: ``(Phi, Psi, Q_d)`` of ``x_dot = F x + B u + G w``, E[w w^T] = Q.

    Van Loan (1978): the exponential of ``[[-F, G Q G^T], [0, F^T]] dt`` holds Q_d, and that of
    ``[[F, B], [0, 0]] dt`` holds Phi and Psi.

    Parameters
    ----------
    f : (n, n) array
        System matrix F.
    g : (n, m) array
        Noise input matrix G.
    q : (m, m) array
        Continuous noise intensity Q.
    dt : float
        Step (s).
    b : (n, l) array, optional
        Input matrix B.
    """
    n = f.shape[0]
    gqg = g @ q @ g.T
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -f
    m[:n, n:] = gqg
    m[n:, n:] = f.T
    e = expm(m * dt)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    qd = 0.5 * (qd + qd.T)
    if b is None:
        return phi, np.zeros((n, 0)), qd
    k = b.shape[1]
    mb = np.zeros((n + k, n + k))
    mb[:n, :n] = f
    mb[:n, n:] = b
    eb = expm(mb * dt)
    return phi, eb[:n, n:], qd


def qd_trapezoid(phi: np.ndarray, g: np.ndarray, q: np.ndarray, dt: float) -> np.ndarray:
    """Eq. 6-22: ``Q_d ~ (Phi G Q G^T Phi^T + G Q G^T) dt / 2`` (time-invariant G, Q).

    Parameters
    ----------
    phi : (n, n) array
        Transition matrix.
    g, q : arrays
        Noise input matrix and intensity.
    dt : float
        Step (s).
    """
    gqg = g @ q @ g.T
    return 0.5 * (phi @ gqg @ phi.T + gqg) * dt


def joseph_update(
    x: np.ndarray,
    p: np.ndarray,
    k: np.ndarray,
    h: np.ndarray,
    r: np.ndarray,
    innovation: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6-17/6-18 (6-29/6-30): state update and Joseph-form covariance update.

    Parameters
    ----------
    x, p : arrays
        Prior state and covariance.
    k, h, r : arrays
        Gain, observation matrix (Jacobian), measurement covariance.
    innovation : array
        z - h(x).
    """
    i_kh = np.eye(p.shape[0]) - k @ h
    p_new = i_kh @ p @ i_kh.T + k @ r @ k.T
    return x + k @ innovation, 0.5 * (p_new + p_new.T)


@dataclass
class StepRecord:
    """What one filter step leaves: prior and posterior, innovation and its covariance."""

    x_prior: np.ndarray
    p_prior: np.ndarray
    x_post: np.ndarray
    p_post: np.ndarray
    innovation: np.ndarray | None = None
    s: np.ndarray | None = None

    @property
    def nis(self) -> float:
        """Normalised innovation squared nu^T S^-1 nu."""
        if self.innovation is None or self.s is None:
            return float("nan")
        return float(self.innovation @ np.linalg.solve(self.s, self.innovation))


@dataclass
class KalmanFilter:
    """The discrete Kalman filter (Eq. 6-14..6-18), constructed whole.

    Parameters
    ----------
    phi : (n, n) array
        Transition matrix Phi.
    h : (p, n) array
        Observation matrix H.
    qd : (n, n) array
        Discrete process-noise covariance Q_d.
    r : (p, p) array
        Measurement-noise covariance R.
    x0 : (n,) array
        Initial state x(0|0).
    p0 : (n, n) array
        Initial covariance P(0|0).
    psi : (n, l) array, optional
        Input distribution matrix Psi.
    """

    phi: np.ndarray
    h: np.ndarray
    qd: np.ndarray
    r: np.ndarray
    x0: np.ndarray
    p0: np.ndarray
    psi: np.ndarray | None = None
    x: np.ndarray = field(init=False)
    p: np.ndarray = field(init=False)
    last: StepRecord | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.x = np.array(self.x0, dtype=float)
        self.p = np.array(self.p0, dtype=float)

    def predict(self, u: np.ndarray | None = None) -> None:
        """Eq. 6-14/6-15."""
        self.x = self.phi @ self.x + (
            self.psi @ u if u is not None and self.psi is not None else 0.0
        )
        self.p = self.phi @ self.p @ self.phi.T + self.qd
        self.p = 0.5 * (self.p + self.p.T)
        self.last = StepRecord(self.x.copy(), self.p.copy(), self.x.copy(), self.p.copy())

    def update(self, z: np.ndarray) -> StepRecord:
        """Eq. 6-16..6-18; returns the step's record (innovation Eq. 6-34, S Eq. 6-35)."""
        x_prior, p_prior = self.x.copy(), self.p.copy()
        nu = np.atleast_1d(z) - self.h @ self.x
        s = self.h @ self.p @ self.h.T + self.r
        k = self.p @ self.h.T @ np.linalg.inv(s)
        self.x, self.p = joseph_update(self.x, self.p, k, self.h, self.r, nu)
        self.last = StepRecord(x_prior, p_prior, self.x.copy(), self.p.copy(), nu, s)
        return self.last


@dataclass
class ExtendedKalmanFilter:
    """The extended Kalman filter of Eq. 6-23..6-30, constructed whole.

    Parameters
    ----------
    f : callable
        ``f(x, u, t) -> x_dot``, the process model.
    jac_f : callable
        ``jac_f(x, u, t) -> F_x`` (Eq. 6-25).
    h : callable
        ``h(x, u, t) -> z``, the observation model.
    jac_h : callable
        ``jac_h(x, u, t) -> H_x`` (Eq. 6-27).
    g : (n, m) array
        Process-noise input matrix G.
    q : (m, m) array
        Continuous process-noise intensity Q.
    r : (p, p) array
        Measurement-noise covariance R.
    x0, p0 : arrays
        Initial state and covariance.
    substeps : int
        RK4 steps of the prediction integral Eq. 6-24 per filter step.
    """

    f: Callable[[np.ndarray, np.ndarray | None, float], np.ndarray]
    jac_f: Callable[[np.ndarray, np.ndarray | None, float], np.ndarray]
    h: Callable[[np.ndarray, np.ndarray | None, float], np.ndarray]
    jac_h: Callable[[np.ndarray, np.ndarray | None, float], np.ndarray]
    g: np.ndarray
    q: np.ndarray
    r: np.ndarray
    x0: np.ndarray
    p0: np.ndarray
    substeps: int = 1
    x: np.ndarray = field(init=False)
    p: np.ndarray = field(init=False)
    t: float = field(init=False, default=0.0)
    last: StepRecord | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.x = np.array(self.x0, dtype=float)
        self.p = np.array(self.p0, dtype=float)

    def predict(self, dt: float, u: np.ndarray | None = None) -> None:
        """Eq. 6-24 (RK4 integration of f) and Eq. 6-25/6-26 (Phi from the Jacobian at x(k|k),
        Q_d by Van Loan)."""
        fx = self.jac_f(self.x, u, self.t)
        phi, _, qd = discretize(fx, self.g, self.q, dt)
        h = dt / self.substeps
        x, t = self.x, self.t
        for _ in range(self.substeps):
            k1 = self.f(x, u, t)
            k2 = self.f(x + 0.5 * h * k1, u, t + 0.5 * h)
            k3 = self.f(x + 0.5 * h * k2, u, t + 0.5 * h)
            k4 = self.f(x + h * k3, u, t + h)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
        self.x, self.t = x, t
        self.p = phi @ self.p @ phi.T + qd
        self.p = 0.5 * (self.p + self.p.T)
        self.last = StepRecord(self.x.copy(), self.p.copy(), self.x.copy(), self.p.copy())

    def update(
        self, z: np.ndarray, u: np.ndarray | None = None, r: np.ndarray | None = None
    ) -> StepRecord:
        """Eq. 6-27..6-30; ``r`` overrides R for this measurement."""
        r = self.r if r is None else r
        x_prior, p_prior = self.x.copy(), self.p.copy()
        hx = np.atleast_2d(self.jac_h(self.x, u, self.t))
        nu = np.atleast_1d(z) - np.atleast_1d(self.h(self.x, u, self.t))
        s = hx @ self.p @ hx.T + r
        k = self.p @ hx.T @ np.linalg.inv(s)
        self.x, self.p = joseph_update(self.x, self.p, k, hx, r, nu)
        self.last = StepRecord(x_prior, p_prior, self.x.copy(), self.p.copy(), nu, s)
        return self.last


@dataclass
class IteratedExtendedKalmanFilter(ExtendedKalmanFilter):
    """The iterated EKF (Eq. 6-31..6-33): the update re-linearises about the improved estimate.

    Parameters
    ----------
    f, jac_f, h, jac_h : callable
        Process and observation models and their Jacobians, as :class:`ExtendedKalmanFilter`.
    g, q, r : arrays
        Noise input matrix, process-noise intensity, measurement covariance.
    x0, p0 : arrays
        Initial state and covariance.
    substeps : int
        RK4 steps of the prediction per filter step.
    max_iterations : int
        Upper bound on the local iterations l.
    epsilon : float
        Relative change that stops the iterations (Eq. 6-33).
    """

    max_iterations: int = 10
    epsilon: float = 1e-10

    def update(
        self, z: np.ndarray, u: np.ndarray | None = None, r: np.ndarray | None = None
    ) -> StepRecord:
        r = self.r if r is None else r
        x_prior, p_prior = self.x.copy(), self.p.copy()
        z = np.atleast_1d(z)
        eta = x_prior.copy()
        for _ in range(self.max_iterations):
            hx = np.atleast_2d(self.jac_h(eta, u, self.t))
            s = hx @ p_prior @ hx.T + r
            k = p_prior @ hx.T @ np.linalg.inv(s)
            nu = z - np.atleast_1d(self.h(eta, u, self.t)) - hx @ (x_prior - eta)
            eta_new = x_prior + k @ nu  # Eq. 6-32
            done = np.linalg.norm(eta_new - eta) <= self.epsilon * max(np.linalg.norm(eta), 1e-300)
            eta = eta_new
            if done:
                break
        # the covariance uses the Jacobian and gain of the last linearisation point, so that
        # one iteration is exactly the EKF
        i_kh = np.eye(p_prior.shape[0]) - k @ hx
        p = i_kh @ p_prior @ i_kh.T + k @ r @ k.T
        self.x, self.p = eta, 0.5 * (p + p.T)
        innov = z - np.atleast_1d(self.h(x_prior, u, self.t))
        s0 = np.atleast_2d(self.jac_h(x_prior, u, self.t))
        self.last = StepRecord(
            x_prior, p_prior, self.x.copy(), self.p.copy(), innov, s0 @ p_prior @ s0.T + r
        )
        return self.last


def is_psd(p: np.ndarray, tol: float = 1e-12) -> bool:
    """Symmetric (to ``tol`` relative) and positive semi-definite."""
    scale = max(float(np.abs(p).max()), 1e-300)
    if np.abs(p - p.T).max() > tol * scale:
        return False
    return bool(np.linalg.eigvalsh(0.5 * (p + p.T)).min() >= -tol * scale)


def chi2_bounds(dof: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided bounds on the mean of ``n`` independent chi-square(dof) values."""
    lo = chi2.ppf((1 - confidence) / 2, dof * n) / n
    hi = chi2.ppf(1 - (1 - confidence) / 2, dof * n) / n
    return float(lo), float(hi)


def nis(innovations: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """Normalised innovation squared per step: ``nu^T S^-1 nu`` for ``(k, p)`` and ``(k, p, p)``."""
    nu = np.atleast_2d(innovations)
    return np.einsum("ki,ki->k", nu, np.linalg.solve(covariances, nu[..., None])[..., 0])


def nees(errors: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """Normalised estimation error squared: ``e^T P^-1 e`` per step (simulation only)."""
    return nis(errors, covariances)


def innovation_tests(
    innovations: np.ndarray, covariances: np.ndarray, max_lag: int = 20, confidence: float = 0.95
) -> dict[str, object]:
    """Section 6-1-4 reliability tests of a scalar or vector innovation sequence.

    * zero mean: each component's mean normalised by its predicted std / sqrt(k) within the
      two-sided normal bound;
    * whiteness: the normalised autocorrelation at lags 1..max_lag within +-z/sqrt(k) for at
      least ``confidence`` of the lags;
    * consistency (Eq. 6-35): mean NIS within the chi-square bounds; and, since a misspecified
      model leaves correlated innovations, within the bounds for the effective number of
      independent samples ``k / (1 + 2 sum rho_j)`` (``consistent_effective``).

    Parameters
    ----------
    innovations : (k,) or (k, p) array
        Innovation sequence.
    covariances : (k,) or (k, p, p) array
        Predicted innovation covariances S.
    max_lag : int
        Largest autocorrelation lag tested.
    confidence : float
        Confidence level of every bound.
    """
    from scipy.stats import norm

    nu = np.asarray(innovations, dtype=float)
    s = np.asarray(covariances, dtype=float)
    if nu.ndim == 1:
        nu, s = nu[:, None], s.reshape(-1, 1, 1)
    k, p = nu.shape
    zq = norm.ppf(1 - (1 - confidence) / 2)
    std = np.sqrt(np.einsum("kii->ki", s))
    normalised = nu / std
    mean_z = normalised.mean(axis=0) * np.sqrt(k)
    acf = []
    for j in range(p):
        x = normalised[:, j] - normalised[:, j].mean()
        denom = float(x @ x)
        acf.append([float(x[:-lag] @ x[lag:]) / denom for lag in range(1, max_lag + 1)])
    acf_arr = np.array(acf)
    bound = zq / np.sqrt(k)
    white_frac = float(np.mean(np.abs(acf_arr) <= bound))
    n_values = nis(nu, s)
    lo, hi = chi2_bounds(p, k, confidence)
    # correlated innovations carry fewer independent samples: n_eff = k / (1 + 2 sum rho_j)
    rho = np.clip(acf_arr.mean(axis=0), 0.0, None)
    n_eff = max(1, int(k / (1.0 + 2.0 * float(rho.sum()))))
    lo_e, hi_e = chi2_bounds(p, n_eff, confidence)
    return {
        "mean": nu.mean(axis=0).tolist(),
        "std": nu.std(axis=0, ddof=1).tolist(),
        "predicted_std_mean": std.mean(axis=0).tolist(),
        "zero_mean": bool(np.all(np.abs(mean_z) <= zq)),
        "whiteness_fraction": white_frac,
        "white": white_frac >= confidence - 1e-12,
        "nis_mean": float(n_values.mean()),
        "nis_bounds": [lo, hi],
        "consistent": bool(lo <= n_values.mean() <= hi),
        "effective_samples": n_eff,
        "nis_bounds_effective": [lo_e, hi_e],
        "consistent_effective": bool(lo_e <= n_values.mean() <= hi_e),
    }
