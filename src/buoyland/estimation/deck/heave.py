"""Platform heave estimation (Section 6-2) and the linear three-state filter (Section 9-5).

:class:`HeaveEstimator` is the augmented EKF of Eq. 6-41..6-46, states
``[z_plat, z_plat_dot, omega_plat]`` with ``z'' = -omega z``, plus (an addition the reference
names as the better option in Section 6-2-5) a fourth state for the constant offset between the
two altitude sources, ``h = z_plat + b`` (omega the *square* of the angular
frequency, Eq. 6-40), measurement ``z_plat`` (Eq. 6-45: barometric altitude minus the camera's
relative height, formed by the caller). Around it (Section 6-2-4, 6-2-5):

* the first ``init_window`` seconds are buffered; the mean of the buffer is removed (Section
  6-2-5) and what it leaves of the offset is the fourth state; the initial omega is the
  spectral peak of the buffer (:mod:`.spectrum`); then the filter starts;
* after every update the states are saturated: |z| <= max_amplitude, |z_dot| <= max_rate and
  omega within the squared angular frequencies of the longest and shortest expected periods;
* a convergence indicator, :attr:`HeaveEstimator.converged`: the period's one-sigma
  uncertainty is below ``period_tolerance`` of the period, the mean NIS of the last
  ``nis_window`` updates is not above its 99 % chi-square bound (innovations no larger than
  Eq. 6-35 predicts), and the heave amplitude stands clear of the noise (on a still deck
  omega is unobservable). The mission uses it as the permission to land.

:class:`LinearPositionFilter` is Eq. 9-6: ``[x, x_dot, lambda_a]`` driven by a measured
acceleration, corrected by a position measurement, with the covariance reset of Section 9-8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core import ExtendedKalmanFilter, KalmanFilter, chi2_bounds, discretize, joseph_update
from ..spectrum import spectral_peak

__all__ = [
    "HeaveSettings",
    "HeaveEstimator",
    "heave_observability",
    "LinearPositionFilter",
    "narrow_band_sea",
]


@dataclass(frozen=True)
class HeaveSettings:
    """Tuning of the heave estimator (not given in the reference; chosen and tested here).

    Parameters
    ----------
    measurement_std : float
        Standard deviation of the z_plat measurement (m).
    q_rate : float
        Process-noise intensity on z_dot (m^2/s^3): the wave forcing the oscillator omits.
    q_omega : float
        Process-noise intensity on omega (rad^2/s^4 per s): lets omega follow the sea.
    q_offset : float
        Process-noise intensity on the altitude offset (m^2/s).
    init_window : float
        Buffered time before the filter starts (s).
    min_period, max_period : float
        Expected range of wave periods (s), for the omega saturation.
    max_amplitude, max_rate : float
        State saturations (m, m/s).
    period_tolerance : float
        Relative one-sigma period uncertainty below which the estimate counts as converged.
    nis_window : int
        Updates over which the NIS consistency is checked.
    refine_peak : bool
        Locate the initial spectral peak between bins (:func:`.spectrum.spectral_peak`).
    omega_init_rel_std : float
        Initial relative standard deviation of omega around the spectral estimate.
    spectrum_every : float
        Interval (s) of the sliding spectral re-estimate of the peak over the last
        ``init_window`` seconds, fused as a measurement of omega (0 turns it off).
    spectrum_rel_std : float
        Smallest relative standard deviation of that period measurement; it grows with the
        spectral resolution, ``0.1 T / window``.
    spectrum_periods : float
        The sliding window spans this many estimated periods (at least ``init_window``).
    max_window : float
        Longest sliding window (s).
    """

    measurement_std: float = 0.05
    q_rate: float = 1e-2
    q_omega: float = 1e-8
    q_offset: float = 1e-8
    init_window: float = 60.0
    min_period: float = 3.0
    max_period: float = 30.0
    max_amplitude: float = 4.0
    max_rate: float = 4.0
    period_tolerance: float = 0.03
    nis_window: int = 100
    refine_peak: bool = True
    omega_init_rel_std: float = 0.1
    spectrum_every: float = 10.0
    spectrum_rel_std: float = 0.02
    spectrum_periods: float = 8.0
    max_window: float = 240.0


def _f(x: np.ndarray, u: object, t: float) -> np.ndarray:
    return np.array([x[1], -x[2] * x[0], 0.0, 0.0])  # Eq. 6-42, plus a constant offset


def _jf(x: np.ndarray, u: object, t: float) -> np.ndarray:
    return np.array(
        [[0.0, 1.0, 0.0, 0.0], [-x[2], 0.0, -x[0], 0.0], [0.0, 0.0, 0.0, 0.0], [0.0] * 4]
    )  # Eq. 6-44


def _h(x: np.ndarray, u: object, t: float) -> np.ndarray:
    return np.array([x[0] + x[3]])  # Eq. 6-45 with the altitude offset


def _jh(x: np.ndarray, u: object, t: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0, 1.0]])  # Eq. 6-46


def _omega_bounds(s: HeaveSettings) -> tuple[float, float]:
    """omega's saturation: the squared angular frequencies of the longest and shortest periods."""
    return (2 * math.pi / s.max_period) ** 2, (2 * math.pi / s.min_period) ** 2


def buffer_length(dt: float, s: HeaveSettings) -> int:
    """Samples in the start buffer: the fewest that span ``init_window`` (``n dt >=
    init_window``, the same float comparison as :meth:`HeaveEstimator.step`)."""
    n = 1
    while n * dt < s.init_window:
        n += 1
    return n


#: a start buffer measured on less than this fraction of its frames is discarded and refilled
MIN_MEASURED_FRACTION = 0.5


def fill_gaps(x: np.ndarray) -> np.ndarray:
    """``x`` with its missing samples (NaN, a frame without a measurement) filled by linear
    interpolation in time (the ends by the nearest measurement), so that a spectrum of the
    record keeps its time scale: dropping a frame must not compress the record (skipping
    every 3rd sample read a 20 s sea as 13.5 s)."""
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x)
    if ok.all() or not ok.any():
        return x
    i = np.arange(x.size)
    return np.interp(i, i[ok], x[ok])


def _initial_state(
    buffer: np.ndarray, dt: float, s: HeaveSettings
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Start of the filter from the buffered record (Section 6-2-4/6-2-5): the offset (the
    buffer's mean), the spectral peak (Hz), the initial state and covariance. Missing
    samples (NaN) are filled by :func:`fill_gaps` first."""
    buffer = fill_gaps(buffer)
    offset = float(buffer.mean())
    peak = spectral_peak(buffer, dt, pad=True, refine=s.refine_peak)
    lo, hi = _omega_bounds(s)
    omega0 = min(max((2 * math.pi * peak) ** 2, lo), hi)
    z = buffer - offset
    n = max(3, int(round(1.0 / dt)))
    slope = np.polyfit(np.arange(n) * dt, z[-n:], 1)[0]
    x0 = np.array([z[-1], slope, omega0, 0.0])
    p0 = np.diag([0.1**2, 0.25, (s.omega_init_rel_std * omega0) ** 2, 0.1**2])
    return offset, peak, x0, p0


def _spectral_omega(
    history: np.ndarray, omega: float, dt: float, s: HeaveSettings
) -> tuple[float, float] | None:
    """The sliding spectral peak as a measurement of omega and its variance (None when it lies
    outside the expected periods). The window spans ``spectrum_periods`` periods of the current
    ``omega``, and the variance follows the spectral resolution."""
    period = 2 * math.pi / math.sqrt(max(omega, 1e-12))
    window = min(max(s.init_window, s.spectrum_periods * period), s.max_window)
    n_keep = min(int(round(window / dt)), len(history))
    window = n_keep * dt  # while the history is shorter, use all of it
    peak = spectral_peak(fill_gaps(history[-n_keep:]), dt, pad=True, refine=s.refine_peak)
    om = (2 * math.pi * peak) ** 2
    lo, hi = _omega_bounds(s)
    if not lo <= om <= hi:
        return None
    rel = max(s.spectrum_rel_std, 0.1 * (1.0 / peak) / window)
    return om, (2 * rel * om) ** 2  # a relative error in period is twice that in omega


def heave_observability(x: np.ndarray) -> int:
    """Rank of the observability matrix (Eq. B-3) of the heave filter linearised at ``x``:
    3 when the platform moves (z or z_dot not zero), less when it is still (Section 6-2-3).

    Parameters
    ----------
    x : (3,) array
        ``[z_plat, z_plat_dot, omega_plat]``.
    """
    a = _jf(np.append(np.asarray(x, float), 0.0), None, 0.0)[:3, :3]
    c = _jh(x, None, 0.0)[:, :3]
    w = np.vstack([c, c @ a, c @ a @ a])
    # the linearisation hides the z_dot excitation of omega: use the local (Lie) observability
    # of the nonlinear model, h, L_f h, L_f^2 h = [z, z_dot, -omega z], and L_f^3 h = -omega z_dot
    z, zd, om = x
    lie = np.array([[1, 0, 0], [0, 1, 0], [-om, 0, -z], [0, -om, -zd]], float)
    return int(max(np.linalg.matrix_rank(w), np.linalg.matrix_rank(lie)))


@dataclass
class HeaveEstimator:
    """Augmented EKF of the platform heave (Section 6-2), fed one measurement at a time.

    Parameters
    ----------
    dt : float
        Measurement interval (s).
    settings : HeaveSettings
        Tuning.
    """

    dt: float
    settings: HeaveSettings = field(default_factory=HeaveSettings)
    buffer: list[float] = field(default_factory=list, init=False)
    recent: list[float] = field(default_factory=list, init=False)
    steps_since_spectrum: int = field(default=0, init=False)
    offset: float = field(default=0.0, init=False)
    ekf: ExtendedKalmanFilter | None = field(default=None, init=False)
    nis_history: list[float] = field(default_factory=list, init=False)
    initial_peak_hz: float | None = field(default=None, init=False)
    _nis_hi: float | None = field(default=None, init=False, repr=False)

    @property
    def started(self) -> bool:
        return self.ekf is not None

    def _omega_bounds(self) -> tuple[float, float]:
        return _omega_bounds(self.settings)

    def _start(self) -> None:
        s = self.settings
        self.offset, self.initial_peak_hz, x0, p0 = _initial_state(
            np.array(self.buffer), self.dt, s
        )
        self.ekf = ExtendedKalmanFilter(
            _f, _jf, _h, _jh, np.eye(4), np.diag([1e-8, s.q_rate, s.q_omega, s.q_offset]),
            np.array([[s.measurement_std**2]]), x0, p0, substeps=2,
        )  # fmt: skip

    def _saturate(self) -> None:
        s, e = self.settings, self.ekf
        assert e is not None
        lo, hi = self._omega_bounds()
        e.x[0] = min(max(e.x[0], -s.max_amplitude), s.max_amplitude)
        e.x[1] = min(max(e.x[1], -s.max_rate), s.max_rate)
        e.x[2] = min(max(e.x[2], lo), hi)

    def step(self, z_meas: float | None) -> dict[str, float] | None:
        """Process one measurement (``None`` when there is none: predict only).

        Returns the estimate once the filter runs (None while buffering): ``z``, ``z_dot``,
        ``omega``, ``period`` (s), their standard deviations, ``innovation``, ``s`` and
        ``converged``.
        """
        if self.ekf is None:  # a frame without a measurement keeps its place (NaN)
            self.buffer.append(float("nan") if z_meas is None else float(z_meas))
            if len(self.buffer) * self.dt >= self.settings.init_window:
                if np.isfinite(self.buffer).mean() < MIN_MEASURED_FRACTION:
                    self.buffer.clear()  # too little seen to start from: refill
                else:
                    self._start()
            return None
        e = self.ekf
        e.predict(self.dt)
        nu = s_val = float("nan")
        if z_meas is not None:
            rec = e.update(np.array([z_meas - self.offset]))
            nu, s_val = float(rec.innovation[0]), float(rec.s[0, 0])  # type: ignore[index]
            self.nis_history.append(nu * nu / s_val)
        self.recent.append(float("nan") if z_meas is None else float(z_meas))
        n_keep = int(round(self.settings.max_window / self.dt))
        if len(self.recent) > n_keep:
            del self.recent[: len(self.recent) - n_keep]
        self._saturate()
        self._spectrum_update()
        om = max(e.x[2], 1e-12)
        period = 2 * math.pi / math.sqrt(om)
        period_std = (
            period / (2 * om) * math.sqrt(max(e.p[2, 2], 0.0))
        )  # dT/domega = -T / (2 omega)
        return {
            "z": float(e.x[0]),
            "offset": float(e.x[3]) + self.offset,
            "z_dot": float(e.x[1]),
            "omega": float(e.x[2]),
            "period": period,
            "z_std": math.sqrt(max(e.p[0, 0], 0.0)),
            "z_dot_std": math.sqrt(max(e.p[1, 1], 0.0)),
            "period_std": period_std,
            "innovation": nu,
            "s": s_val,
            "converged": self.converged,
        }

    def _spectrum_update(self) -> None:
        """Fuse the sliding spectral peak as a measurement of omega (an addition: a single
        oscillator's own frequency state drifts with the local frequency of a multi-component
        sea, while the peak of the recent spectrum stays on the dominant component). The
        window spans ``spectrum_periods`` estimated periods, and the measurement's uncertainty
        follows the spectral resolution."""
        st = self.settings
        if st.spectrum_every <= 0 or self.ekf is None:
            return
        self.steps_since_spectrum += 1
        if self.steps_since_spectrum * self.dt < st.spectrum_every:
            return
        self.steps_since_spectrum = 0
        meas = _spectral_omega(np.array(self.buffer + self.recent), self.ekf.x[2], self.dt, st)
        if meas is None:
            return
        om, r_om = meas
        h = np.array([[0.0, 0.0, 1.0, 0.0]])
        r = np.array([[r_om]])
        e = self.ekf
        s_ = h @ e.p @ h.T + r
        k = e.p @ h.T @ np.linalg.inv(s_)
        e.x, e.p = joseph_update(e.x, e.p, k, h, r, np.array([om - e.x[2]]))
        self._saturate()

    @property
    def converged(self) -> bool:
        """Permission to land: a certain period and consistent innovations (module docstring)."""
        if self.ekf is None or len(self.nis_history) < self.settings.nis_window:
            return False
        om = max(self.ekf.x[2], 1e-12)
        rel = math.sqrt(max(self.ekf.p[2, 2], 0.0)) / (2 * om)
        hi = self._nis_upper()
        mean_nis = float(np.mean(self.nis_history[-self.settings.nis_window :]))
        # innovations larger than predicted (a wrong model) forbid landing; smaller ones (a
        # conservative filter) do not
        return rel < self.settings.period_tolerance and mean_nis <= hi and self._excited()

    def _nis_upper(self) -> float:
        """The 99 % chi-square upper bound on the mean NIS of ``nis_window`` updates (cached:
        the quantile is costly and constant)."""
        if self._nis_hi is None:
            self._nis_hi = chi2_bounds(1, self.settings.nis_window, 0.99)[1]
        return self._nis_hi

    def _excited(self) -> bool:
        """The platform moves: the estimated heave amplitude stands clear of the noise
        (omega is unobservable on a still deck, Section 6-2-3)."""
        e = self.ekf
        assert e is not None
        om = max(e.x[2], 1e-12)
        amplitude = math.sqrt(e.x[0] ** 2 + e.x[1] ** 2 / om)
        return amplitude > 3.0 * self.settings.measurement_std


def narrow_band_sea(peak_period: float, t: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The five-sinusoid sea of Eq. 6-52 stretched to a peak period ``peak_period`` (s): the
    sea of the Fig. 6-2 example with 20 s.

    Parameters
    ----------
    peak_period : float
        Period of the spectral peak (s); Eq. 6-52 has 5 s.
    t : array
        Times (s).
    scale : float
        Amplitude factor.
    """
    from ..spectrum import eq_6_52

    return scale * eq_6_52(np.asarray(t) * 5.0 / peak_period)


@dataclass
class LinearPositionFilter:
    """The linear three-state filter of Section 9-5 (Eq. 9-6) for one axis, and the covariance
    reset of Section 9-8.

    States ``[x, x_dot, lambda_a]``: ``x_dot_dot = a_m - lambda_a - w_a``, a position measured.

    Parameters
    ----------
    dt : float
        Prediction step (s).
    accel_noise : float
        Accelerometer noise standard deviation (m/s^2), w_a.
    position_noise : float
        Position-measurement noise standard deviation (m), R = position_noise^2.
    bias_walk : float
        Small random walk on the bias (m/s^2 per sqrt(s)), keeps it adaptable.
    p0 : tuple of float
        Initial standard deviations of the three states; :meth:`reset_covariance` returns to them.
    """

    dt: float
    accel_noise: float = 0.025
    position_noise: float = 0.05
    bias_walk: float = 1e-4
    p0: tuple[float, float, float] = (1.0, 1.0, 0.5)
    kf: KalmanFilter = field(init=False)

    def __post_init__(self) -> None:
        f = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0]])
        b = np.array([[0.0], [1.0], [0.0]])
        g = np.array([[0.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
        q = np.diag([self.accel_noise**2 * self.dt, self.bias_walk**2])
        # accelerometer white noise of std sigma at rate 1/dt is a continuous intensity sigma^2 dt
        phi, psi, qd = discretize(f, g, q, self.dt, b)
        self.kf = KalmanFilter(
            phi, np.array([[1.0, 0.0, 0.0]]), qd, np.array([[self.position_noise**2]]),
            np.zeros(3), np.diag(np.square(self.p0)), psi,
        )  # fmt: skip

    def predict(self, accel: float) -> None:
        """Propagate with a measured acceleration (m/s^2)."""
        self.kf.predict(np.array([accel]))

    def update(self, position: float) -> None:
        """Correct with a measured position (m)."""
        self.kf.update(np.array([position]))

    def reset_covariance(self) -> None:
        """Section 9-8: re-initialise the covariance to its large initial values, so the biases
        converge fast again (e.g. at take-off, when the attitude changes from the ground's)."""
        self.kf.p = np.diag(np.square(self.p0))
