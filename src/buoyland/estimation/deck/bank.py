"""The heave estimator of Section 6-2 for a whole batch of vehicles at once.

:class:`HeaveBank` runs one :class:`~.heave.HeaveEstimator` per vehicle, with the same
equations, saturations, sliding spectral omega fusion and convergence indicator, but the
per-frame work (prediction, update, saturation, NIS history) is one compiled kernel over the
batch. What remains in Python is rare: the start of a filter after its buffer is full and the
sliding spectral re-estimate every ``spectrum_every`` seconds, both needing an FFT.

The prediction matches ``ExtendedKalmanFilter.predict``: RK4 on Eq. 6-42 (two sub-steps), Phi
and Q_d from the Van Loan exponential of the Jacobian at x(k|k), here summed as a Taylor
series over the matrix's ten nonzeros (its norm is below 0.5 for any saturated state at
10 Hz, so 14 terms leave an error below 1e-16), with no array made and no library product
in a frame. ``tests/estimation/test_estimation.py`` checks the bank against the
single-vehicle estimator sample by sample.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..core import chi2_bounds
from .heave import (
    MIN_MEASURED_FRACTION,
    HeaveSettings,
    _initial_state,
    _omega_bounds,
    _spectral_omega,
    buffer_length,
)

__all__ = ["HeaveBank", "run_record"]

# constants row of the kernel
C_DT, C_QRATE, C_QOM, C_QOFF, C_R, C_ZMAX, C_RMAX, C_OMLO, C_OMHI = range(9)
_TAYLOR_TERMS = 14


@njit(cache=True)
def _product(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a b`` for the filter's small matrices, each sum in the order of its index (no
    library call: BLAS's kernels sum in their own order, differently on different CPUs)."""
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc


@njit(cache=True)
def _predict(x: np.ndarray, p: np.ndarray, c: np.ndarray) -> None:
    """Eq. 6-24..6-26 over one frame: RK4 state, Van Loan Phi and Q_d at x(k|k)."""
    _predict_into(x, p, c, np.empty((3, 8, 8)))


@njit(cache=True)
def _predict_into(x: np.ndarray, p: np.ndarray, c: np.ndarray, w: np.ndarray) -> None:
    """:func:`_predict` with ``w`` (3, 8, 8) scratch: no array made, no library product."""
    dt = c[C_DT]
    # Van Loan: M = [[-F, Q], [0, F^T]] dt, E = exp(M); Phi = E22^T, Q_d = Phi E12, with F of
    # Eq. 6-44 ([[0, 1, 0, 0], [-omega^2, 0, -z, 0], 0, 0]): ten nonzeros of 64
    m, e, term = w[0], w[1], w[2]
    for i in range(8):
        for j in range(8):
            m[i, j] = 0.0
    m[0, 1], m[1, 0], m[1, 2] = -dt, x[2] * dt, x[0] * dt
    m[5, 4], m[4, 5], m[6, 5] = dt, -x[2] * dt, -x[0] * dt
    q = (1e-8, c[C_QRATE], c[C_QOM], c[C_QOFF])
    for i in range(4):
        m[i, 4 + i] = q[i] * dt
    # scaling and squaring: exp(M) = exp(M / 2^sq)^(2^sq) with the scaled norm below 0.5,
    # so the Taylor series stays exact for long steps (sq = 0, the plain series, at 10 Hz)
    norm = 0.0
    for i in range(8):
        row = 0.0
        for j in range(8):
            row += abs(m[i, j])
        norm = max(norm, row)
    sq = 0
    while norm > 0.5:
        norm *= 0.5
        sq += 1
    if sq:
        for i in range(8):
            for j in range(8):
                m[i, j] *= 0.5**sq
    for i in range(8):
        for j in range(8):
            e[i, j] = 1.0 if i == j else 0.0
            term[i, j] = e[i, j]
    # term_k = term_(k-1) M / k over M's nonzeros alone (a row of term needs only its own)
    for k in range(1, _TAYLOR_TERMS):
        inv = 1.0 / k
        for i in range(8):
            t = term[i]
            n0 = t[1] * m[1, 0] * inv
            n1 = t[0] * m[0, 1] * inv
            n2 = t[1] * m[1, 2] * inv
            n4 = (t[0] * m[0, 4] + t[5] * m[5, 4]) * inv
            n5 = (t[1] * m[1, 5] + t[4] * m[4, 5] + t[6] * m[6, 5]) * inv
            n6 = t[2] * m[2, 6] * inv
            n7 = t[3] * m[3, 7] * inv
            t[0], t[1], t[2], t[3], t[4], t[5], t[6], t[7] = n0, n1, n2, 0.0, n4, n5, n6, n7
            for j in range(8):
                e[i, j] += t[j]
    for _ in range(sq):  # E = E E, through term
        _product(e, e, term)
        e[:, :] = term
    phi, qd, a = m[:4, :4], m[4:, :4], m[:4, 4:]  # M is no longer needed
    phi[:, :] = e[4:, 4:].T
    _product(phi, e[:4, 4:], qd)
    # RK4 on Eq. 6-42, two sub-steps (omega and the offset do not move)
    h = dt / 2.0
    z, zd, om2 = x[0], x[1], x[2]
    for _ in range(2):
        k1z, k1v = zd, -om2 * z
        k2z, k2v = zd + 0.5 * h * k1v, -om2 * (z + 0.5 * h * k1z)
        k3z, k3v = zd + 0.5 * h * k2v, -om2 * (z + 0.5 * h * k2z)
        k4z, k4v = zd + h * k3v, -om2 * (z + h * k3z)
        z += h / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z)
        zd += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
    x[0], x[1] = z, zd
    # P = Phi P Phi^T + Q_d, made symmetric: A = Phi P into a, then A Phi^T
    _product(phi, p, a)
    pn = e[:4, :4]  # E is no longer needed
    _product(a, phi.T, pn)
    for i in range(4):
        for j in range(4):
            p[i, j] = 0.5 * (pn[i, j] + pn[j, i]) + 0.5 * (qd[i, j] + qd[j, i])


@njit(cache=True)
def _update(x: np.ndarray, p: np.ndarray, hv: np.ndarray, nu: float, r: float) -> float:
    """Scalar update with row ``hv`` and innovation ``nu``, Joseph form; returns S."""
    w = np.empty((4, 4))  # P (I - K H)^T
    ph = (
        p[0, 0] * hv[0] + p[0, 1] * hv[1] + p[0, 2] * hv[2] + p[0, 3] * hv[3],
        p[1, 0] * hv[0] + p[1, 1] * hv[1] + p[1, 2] * hv[2] + p[1, 3] * hv[3],
        p[2, 0] * hv[0] + p[2, 1] * hv[1] + p[2, 2] * hv[2] + p[2, 3] * hv[3],
        p[3, 0] * hv[0] + p[3, 1] * hv[1] + p[3, 2] * hv[2] + p[3, 3] * hv[3],
    )
    s = hv[0] * ph[0] + hv[1] * ph[1] + hv[2] * ph[2] + hv[3] * ph[3] + r
    k = (ph[0] / s, ph[1] / s, ph[2] / s, ph[3] / s)
    for i in range(4):
        x[i] += k[i] * nu
    for i in range(4):  # (I - K H) P (I - K H)^T + K K^T R, with (I - K H)_ij = d_ij - k_i h_j
        for j in range(4):
            acc = 0.0
            for l in range(4):
                acc += p[i, l] * ((1.0 if j == l else 0.0) - k[j] * hv[l])
            w[i, j] = acc
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for l in range(4):
                acc += ((1.0 if i == l else 0.0) - k[i] * hv[l]) * w[l, j]
            p[i, j] = acc + k[i] * k[j] * r
    return s


@njit(cache=True)
def _saturate(x: np.ndarray, c: np.ndarray) -> None:
    x[0] = min(max(x[0], -c[C_ZMAX]), c[C_ZMAX])
    x[1] = min(max(x[1], -c[C_RMAX]), c[C_RMAX])
    x[2] = min(max(x[2], c[C_OMLO]), c[C_OMHI])


@njit(parallel=True, cache=True)
def heave_frame_batch(
    run: np.ndarray,
    has_meas: np.ndarray,
    z: np.ndarray,
    offset: np.ndarray,
    x: np.ndarray,
    p: np.ndarray,
    nis: np.ndarray,
    nis_count: np.ndarray,
    c: np.ndarray,
) -> None:
    """One frame for every vehicle where ``run``: predict, update with ``z - offset`` where
    ``has_meas`` (recording the NIS in the ring ``nis``), saturate."""
    hv = np.array([1.0, 0.0, 0.0, 1.0])  # Eq. 6-46 with the offset state
    w = nis.shape[1]
    for n in prange(x.shape[0]):
        if not run[n]:
            continue
        _predict_into(x[n], p[n], c, np.empty((3, 8, 8)))
        if has_meas[n]:
            nu = z[n] - offset[n] - x[n, 0] - x[n, 3]
            s = _update(x[n], p[n], hv, nu, c[C_R])
            nis[n, nis_count[n] % w] = nu * nu / s
            nis_count[n] += 1
        _saturate(x[n], c)


def _fuse_omega(x: np.ndarray, p: np.ndarray, om: float, r: float, const: np.ndarray) -> None:
    """Fuse the sliding spectral peak ``om`` (variance ``r``) as a measurement of omega, in
    place: a scalar update of state 2 in Joseph form, then the saturations."""
    gain = p[:, 2] / (p[2, 2] + r)
    x += gain * (om - x[2])
    a = np.eye(4)
    a[:, 2] -= gain
    p[:, :] = a @ p @ a.T + np.outer(gain, gain) * r
    _saturate(x, const)


class HeaveBank:
    """One heave estimator per vehicle of a batch (module docstring).

    Parameters
    ----------
    n : int
        Batch size.
    dt : float
        Frame interval (s).
    settings : HeaveSettings, optional
        Tuning, shared by the batch.
    """

    def __init__(self, n: int, dt: float, settings: HeaveSettings | None = None) -> None:
        s = settings or HeaveSettings()
        self.n, self.dt, self.settings = n, dt, s
        self.n_init = buffer_length(dt, s)
        self.n_keep = int(round(s.max_window / dt))
        self.active = np.zeros(n, dtype=bool)
        self.started = np.zeros(n, dtype=bool)
        self.buffer = np.zeros((n, self.n_init))
        self.n_buffer = np.zeros(n, dtype=np.int64)
        self.recent = np.zeros((n, self.n_keep))  # ring of the measurements after the start
        self.n_recent = np.zeros(n, dtype=np.int64)
        self.since_spectrum = np.zeros(n, dtype=np.int64)
        self.offset = np.zeros(n)
        self.x = np.zeros((n, 4))
        self.p = np.zeros((n, 4, 4))
        self.nis = np.zeros((n, s.nis_window))
        self.nis_count = np.zeros(n, dtype=np.int64)
        self.initial_peak_hz = np.full(n, np.nan)
        lo, hi = _omega_bounds(s)
        self.const = np.array([dt, s.q_rate, s.q_omega, s.q_offset, s.measurement_std**2,
                               s.max_amplitude, s.max_rate, lo, hi])  # fmt: skip
        self._nis_hi = chi2_bounds(1, s.nis_window, 0.99)[1]
        self._converged: np.ndarray | None = None

    def reset(self, which: np.ndarray) -> None:
        """Start afresh (empty buffer) for the vehicles where ``which``: entering observation."""
        self._converged = None
        self.active[which] = True
        self.started[which] = False
        self.n_buffer[which] = 0
        self.n_recent[which] = 0
        self.since_spectrum[which] = 0
        self.nis_count[which] = 0

    def stop(self, which: np.ndarray) -> None:
        """Stop the estimators of the vehicles where ``which`` (leaving observation for search)."""
        self._converged = None
        self.active[which] = False
        self.started[which] = False

    def frame(self, has_meas: np.ndarray, z: np.ndarray) -> None:
        """Process one frame for every active vehicle: a measurement ``z`` where ``has_meas``,
        a prediction only elsewhere (the single estimator's ``step``)."""
        self._converged = None
        s = self.settings
        buffering = self.active & ~self.started
        add = np.flatnonzero(buffering & (self.n_buffer < self.n_init))  # NaN: no measurement
        self.buffer[add, self.n_buffer[add]] = np.where(has_meas[add], z[add], np.nan)
        self.n_buffer[add] += 1
        running = self.active & self.started
        if running.any():
            heave_frame_batch(running, has_meas, z, self.offset, self.x, self.p, self.nis,
                              self.nis_count, self.const)  # fmt: skip
            got = np.flatnonzero(running)  # a frame without a measurement keeps its place
            self.recent[got, self.n_recent[got] % self.n_keep] = np.where(has_meas[got], z[got],
                                                                          np.nan)  # fmt: skip
            self.n_recent[got] += 1
            if s.spectrum_every > 0:
                self.since_spectrum[running] += 1
                due = running & (self.since_spectrum * self.dt >= s.spectrum_every)
                for k in np.flatnonzero(due):
                    self._spectrum_update(int(k))
        for k in np.flatnonzero(buffering & (self.n_buffer >= self.n_init)):
            if np.isfinite(self.buffer[k]).mean() < MIN_MEASURED_FRACTION:
                self.n_buffer[k] = 0  # too little seen to start from: refill
            else:
                self._start(int(k))

    def _start(self, k: int) -> None:
        off, peak, x0, p0 = _initial_state(self.buffer[k], self.dt, self.settings)
        self.offset[k], self.initial_peak_hz[k] = off, peak
        self.x[k], self.p[k] = x0, p0
        self.started[k] = True

    def history(self, k: int) -> np.ndarray:
        """Vehicle ``k``'s buffer followed by its recent measurements, oldest first."""
        m = self.n_recent[k]
        if m <= self.n_keep:
            recent = self.recent[k, :m]
        else:
            recent = np.roll(self.recent[k], -(m % self.n_keep))
        return np.concatenate([self.buffer[k, : self.n_buffer[k]], recent])

    def _spectrum_update(self, k: int) -> None:
        self.since_spectrum[k] = 0
        meas = _spectral_omega(self.history(k), self.x[k, 2], self.dt, self.settings)
        if meas is None:
            return
        _fuse_omega(self.x[k], self.p[k], *meas, self.const)

    @property
    def converged(self) -> np.ndarray:
        """Permission to land per vehicle (:attr:`.heave.HeaveEstimator.converged`); kept
        until the next frame, reset or stop, the only calls that change it (the mission asks
        every control step, ten times a frame)."""
        if self._converged is None:
            self._converged = self._convergence()
        return self._converged

    def _convergence(self) -> np.ndarray:
        s = self.settings
        om = np.maximum(self.x[:, 2], 1e-12)
        rel = np.sqrt(np.maximum(self.p[:, 2, 2], 0.0)) / (2 * om)
        mean_nis = self.nis.mean(axis=1)
        amplitude = np.sqrt(self.x[:, 0] ** 2 + self.x[:, 1] ** 2 / om)
        return (
            self.active
            & self.started
            & (self.nis_count >= s.nis_window)
            & (rel < s.period_tolerance)
            & (mean_nis <= self._nis_hi)
            & (amplitude > 3.0 * s.measurement_std)
        )

    def estimate(self) -> dict[str, np.ndarray]:
        """Per vehicle: ``z``, ``z_dot``, ``omega``, ``offset`` (total) and ``period`` (s)."""
        om = np.maximum(self.x[:, 2], 1e-12)
        return {
            "z": self.x[:, 0].copy(),
            "z_dot": self.x[:, 1].copy(),
            "omega": self.x[:, 2].copy(),
            "offset": self.x[:, 3] + self.offset,
            "period": 2 * np.pi / np.sqrt(om),
        }


@njit(cache=True)
def _record_segment(
    z: np.ndarray,
    offset: float,
    x: np.ndarray,
    p: np.ndarray,
    c: np.ndarray,
    out_x: np.ndarray,
    out_p: np.ndarray,
    out_nu: np.ndarray,
    out_s: np.ndarray,
) -> None:
    """The running filter over consecutive measurements ``z`` (every sample measured):
    predict, update, saturate, as :func:`heave_frame_batch` for one vehicle; the state, the
    covariance diagonal, the innovation and its S after each sample go to ``out_*``."""
    hv = np.array([1.0, 0.0, 0.0, 1.0])
    w = np.empty((3, 8, 8))
    for k in range(z.shape[0]):
        _predict_into(x, p, c, w)
        nu = z[k] - offset - x[0] - x[3]
        out_s[k] = _update(x, p, hv, nu, c[C_R])
        out_nu[k] = nu
        _saturate(x, c)
        out_x[k] = x
        for i in range(4):
            out_p[k, i] = p[i, i]


def run_record(z: np.ndarray, dt: float, settings: HeaveSettings | None = None) -> dict:
    """The heave estimator over a whole uniformly sampled record, compiled: the same
    estimates, sample by sample, as feeding :meth:`.heave.HeaveEstimator.step` each sample
    (``tests/estimation/test_estimation.py`` checks it to 1e-9), about 25 times faster
    (``benchmarks/bench_heave.py``), so a record of a million samples takes seconds.

    Parameters
    ----------
    z : (n,) array
        Measured platform heights (m), one per ``dt``.
    dt : float
        Sample interval (s).
    settings : HeaveSettings, optional
        Tuning.

    Returns
    -------
    dict
        ``start`` (the first sample with an estimate: the buffer is the samples before it),
        ``initial_peak_hz``, ``offset0`` (the buffer's mean), and per estimated sample the
        arrays ``x`` (n, 4: z, z_dot, omega, offset state), ``p_diag`` (n, 4), ``innovation``,
        ``s`` and ``converged``.
    """
    st = settings or HeaveSettings()
    z = np.ascontiguousarray(z, dtype=float)
    n_init = buffer_length(dt, st)  # the estimator starts once its buffer spans init_window
    if n_init >= z.size:
        raise ValueError(f"the record has {z.size} samples; {n_init + 1} are needed")
    offset, peak, x, p = _initial_state(z[:n_init], dt, st)
    lo, hi = _omega_bounds(st)
    const = np.array([dt, st.q_rate, st.q_omega, st.q_offset, st.measurement_std**2,
                      st.max_amplitude, st.max_rate, lo, hi])  # fmt: skip
    m = z.size - n_init
    out_x, out_p = np.empty((m, 4)), np.empty((m, 4))
    out_nu, out_s = np.empty(m), np.empty(m)
    every = 0
    if st.spectrum_every > 0:
        every = 1
        while every * dt < st.spectrum_every:
            every += 1
    n_keep = int(round(st.max_window / dt))
    k = 0
    while k < m:
        end = min(m, k + every) if every else m
        _record_segment(z[n_init + k : n_init + end], offset, x, p, const,
                        out_x[k:end], out_p[k:end], out_nu[k:end], out_s[k:end])  # fmt: skip
        if every and end - k == every:  # the sliding spectral update after sample end - 1
            j = n_init + end  # samples 0..j-1 measured so far
            history = np.concatenate([z[:n_init], z[max(n_init, j - n_keep) : j]])
            meas = _spectral_omega(history, x[2], dt, st)
            if meas is not None:
                _fuse_omega(x, p, *meas, const)
                out_x[end - 1] = x
                out_p[end - 1] = np.diag(p)
        k = end
    w = st.nis_window
    nis = out_nu**2 / out_s
    csum = np.concatenate([[0.0], np.cumsum(nis)])
    idx = np.arange(m)
    mean_nis = np.where(idx >= w - 1, (csum[idx + 1] - csum[np.maximum(idx + 1 - w, 0)]) / w,
                        np.inf)  # fmt: skip
    om = np.maximum(out_x[:, 2], 1e-12)
    rel = np.sqrt(np.maximum(out_p[:, 2], 0.0)) / (2 * om)
    amplitude = np.sqrt(out_x[:, 0] ** 2 + out_x[:, 1] ** 2 / om)
    converged = ((idx >= w - 1) & (rel < st.period_tolerance)
                 & (mean_nis <= chi2_bounds(1, w, 0.99)[1])
                 & (amplitude > 3.0 * st.measurement_std))  # fmt: skip
    return {
        "start": n_init,
        "initial_peak_hz": peak,
        "offset0": offset,
        "x": out_x,
        "p_diag": out_p,
        "innovation": out_nu,
        "s": out_s,
        "converged": converged,
    }
