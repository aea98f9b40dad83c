"""A Kalman filter of the deck's heave as a sum of stochastic wave components.

Beyond the thesis, whose Section 6-2 filter fits one sinusoid; the AR forecast of
:mod:`.predict` counts the measurement noise as sea, which this filter separates.

**Model.** The deck height is an offset plus ``K`` components, each a damped oscillator
``c'' + 2 alpha c' + omega_n^2 c = w`` (state ``(c, c')``, poles at ``-alpha +- i omega``)
driven by white noise, so that each is a stationary narrow-band process of variance
``sigma^2`` about its frequency ``omega``, smooth enough to have a rate: the linear Gaussian
form of a sea spectrum. The measurement is the offset plus every ``c``, with the white noise
of the deck measurement kept apart (``R``). Height, rate and acceleration (``c'' = -omega_n^2
c - 2 alpha c'``, the forced part) are linear in the state, so their estimates and forecasts
come with exact variances, and the acceleration band has no noise floor.

**Identification**, per vehicle on its last ``window`` s of deck measurements, every
``refit`` s:

1. a Yule-Walker AR(``order``) model (always stable) of the record's block means (2 Hz);
2. its poles in the sea band (periods ``2..30`` s) give the components' frequencies and
   damping (the radius's);
3. each pole pair's share of the variance is its residue in the model's autocovariance,
   ``gamma(0) = sum_i sigma_e^2 / (p_i A'(p_i) A(1/p_i))``; the ``K`` largest are kept (at
   least 2 mm);
4. the damping is scaled by the factor of :data:`DAMPING_SCALES` whose filter, re-run over
   the window from its stationary covariance, gives the window's innovations the highest
   likelihood (the first :data:`LIKELIHOOD_BURN_IN` s left out), then clipped to time
   constants of ``2..3600`` s. A Yule-Walker fit on a one-minute record widens every peak, by
   how much depends on the record's length, the sea's spectrum and the noise, so no one factor
   fits every sea: the data choose it (a maximum-likelihood fit of the process noise);
5. the filter of that factor is kept, at the window's end.

Between refits the filter runs recursively, one frame at a time (a compiled kernel over the
batch). Its NEES and NIS are measured in ``benchmarks/consistency.py`` (docs/results.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from scipy.linalg import solve_toeplitz

from .predict import DeckForecast, inside_probability, least_in_window, window_slots

__all__ = [
    "SpectralDeckBank",
    "identify_components",
    "component_matrices",
    "forecast_bands",
    "record_forecasts",
]

K_MAX = 6  # components of the model
#: the factors on the poles' damping tried at each identification, 0.005 to 1 in equal ratios:
#: a Yule-Walker fit on a one-minute record widens each spectral peak (its autocovariance is
#: tapered), so the poles' radius overstates the damping, and with it the process noise. The
#: factor of the highest innovation likelihood was 0.27 in the median (0.14-0.52) on JONSWAP
#: seas and 0.036 (0.005-0.14) on Section 8-1's pure sinusoids (measured, docs/design.md); the
#: fixed 0.4 of the first version left Section 8-1 conservative by two (NEES 0.95 of 2)
DAMPING_SCALES = tuple(float(v) for v in np.geomspace(0.005, 1.0, 9))
#: the first seconds of a refit's re-run, left out of its likelihood: the stationary prior's
#: transient
LIKELIHOOD_BURN_IN = 10.0
#: the components' time constants allowed (s): from the sea band's shortest period to an hour
#: (a pure sinusoid's, as the data allow)
TAU_RANGE = (2.0, 3600.0)
NS = 1 + 2 * K_MAX  # offset, then (c, s) per component


def scaled_damping(alpha: np.ndarray, scale: float,
                   tau_range: tuple[float, float] = TAU_RANGE) -> np.ndarray:  # fmt: skip
    """The poles' damping ``alpha`` (1/s) times ``scale``, clipped to time constants in
    ``tau_range`` (s)."""
    return np.clip(alpha * scale, 1.0 / tau_range[1], 1.0 / tau_range[0])


def identify_components(
    z: np.ndarray, dt: float, order: int, k_max: int = K_MAX,
    decimate: int = 5, period_range: tuple[float, float] = (2.0, 30.0),
    tau_range: tuple[float, float] = TAU_RANGE, damping_scale: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The wave components of the record ``z`` (uniform step ``dt``): frequencies ``omega``
    (rad/s), damping ``alpha`` (1/s) and variances ``sigma2`` (m^2), at most ``k_max``, the
    largest first (module docstring, steps 1-3; the damping is the poles' own times
    ``damping_scale``, clipped to ``tau_range``).

    Parameters
    ----------
    z : array
        Deck measurements (m).
    dt : float
        Sample step (s).
    order : int
        AR order of the identification.
    k_max : int
        Most components kept.
    decimate : int
        Block means of this many samples are fitted (at 10 Hz, 5: 2 Hz, so that an order of
        20 spans 10 s and resolves Section 8-1's close periods).
    period_range, tau_range : (float, float)
        The sea band's periods (s) and the components' time constants (s) allowed.
    damping_scale : float
        Factor on the poles' damping (step 4 of the module docstring chooses it).
    """
    z = np.asarray(z, dtype=float)
    m = max(1, decimate)
    z = z[: z.size - z.size % m].reshape(-1, m).mean(axis=1)  # block means: dt * m apart
    dt = dt * m
    y = z - z.mean()
    gam = np.array([np.dot(y[: y.size - k], y[k:]) / y.size for k in range(order + 1)])
    none = np.zeros(0), np.zeros(0), np.zeros(0)
    if gam[0] < (0.002) ** 2:  # a deck that moves less than the smallest component kept
        return none
    try:
        a = solve_toeplitz(gam[:-1], gam[1:])  # Yule-Walker: a stable model
    except np.linalg.LinAlgError:  # a record with no spread to fit
        return none
    sigma2 = float(gam[0] - a @ gam[1:])
    roots = np.roots(np.concatenate([[1.0], -a]))
    w = np.angle(roots) / dt
    r = np.abs(roots)
    lo, hi = 2 * np.pi / period_range[1], 2 * np.pi / period_range[0]
    pick = (w > lo) & (w < hi) & (r > math.exp(-dt / tau_range[0]))
    if not pick.any():
        return none
    p = roots[pick]
    omega = w[pick]
    alpha = scaled_damping(-np.log(r[pick]) / dt, damping_scale, tau_range)
    # each pole pair's share of the variance: the residue of the spectrum's autocovariance,
    # gamma(0) = sum_i sigma^2 / (p_i A'(p_i) A(1/p_i))
    k = np.arange(1, order + 1)
    a_at = 1.0 - (a * p[:, None] ** k).sum(axis=1)
    da = (k * a * p[:, None] ** (-k - 1)).sum(axis=1)
    sigma2_k = 2.0 * np.real(sigma2 / (p * da * a_at))
    keep = np.argsort(sigma2_k)[::-1][:k_max]
    keep = keep[sigma2_k[keep] > (0.002) ** 2]
    return omega[keep], alpha[keep], sigma2_k[keep]


@njit(cache=True)
def component_matrices(
    omega: np.ndarray, alpha: np.ndarray, sigma2: np.ndarray, dt: float, q_offset: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The transition ``F`` and process noise ``Q`` (NS x NS) of one frame for the components,
    and their height, rate and acceleration rows (3, NS); unused slots are inert.

    Each component is the damped oscillator ``c'' + 2 alpha c' + omega_n^2 c = w`` with its
    poles at ``-alpha +- i omega`` (``omega_n^2 = omega^2 + alpha^2``), driven by white ``w`` of
    the intensity ``4 alpha omega_n^2 sigma2`` that gives ``c`` the stationary variance
    ``sigma2`` (and ``c'`` the variance ``omega_n^2 sigma2``, uncorrelated with ``c``). ``F`` and
    ``Q`` are its exact discretisation in closed form: ``F = exp(A dt)`` of the oscillator
    (``omega > 0``), and, the process being stationary at that covariance ``S``, ``Q = S - F S
    F^T`` (the discrete Lyapunov relation; the same as Van Loan's integral, to rounding)."""
    f = np.zeros((NS, NS))
    q = np.zeros((NS, NS))
    rows = np.zeros((3, NS))
    f[0, 0] = 1.0
    q[0, 0] = q_offset * dt
    rows[0, 0] = 1.0
    for i in range(omega.size):
        j = 1 + 2 * i
        w, a = omega[i], alpha[i]
        wn2 = w * w + a * a
        decay = math.exp(-a * dt)
        c, s = math.cos(w * dt), math.sin(w * dt)
        f00, f01 = decay * (c + a / w * s), decay * (s / w)
        f10, f11 = decay * (-wn2 / w * s), decay * (c - a / w * s)
        s0, s1 = sigma2[i], wn2 * sigma2[i]  # the stationary covariance, diagonal
        f[j, j], f[j, j + 1], f[j + 1, j], f[j + 1, j + 1] = f00, f01, f10, f11
        q[j, j] = s0 - (f00 * f00 * s0 + f01 * f01 * s1)
        q[j + 1, j + 1] = s1 - (f10 * f10 * s0 + f11 * f11 * s1)
        q[j, j + 1] = q[j + 1, j] = -(f00 * f10 * s0 + f01 * f11 * s1)
        rows[0, j] = 1.0
        rows[1, j + 1] = 1.0
        rows[2, j], rows[2, j + 1] = -wn2, -2.0 * a
    return f, q, rows


@njit(cache=True, inline="always")
def _kf_predict(x: np.ndarray, p: np.ndarray, f: np.ndarray, q: np.ndarray, m: int) -> None:
    """One frame's prediction of the first ``m`` states and their covariance, ``F`` and ``Q``
    block-diagonal as :func:`component_matrices` makes them (the offset, then one 2 x 2 block
    per component): ``F P F^T`` costs ``4 m^2`` products, not ``2 m^3``."""
    x[0] = f[0, 0] * x[0]
    for c in range(m):  # the rows of F P
        p[0, c] = f[0, 0] * p[0, c]
    for c in range(m):  # and the columns of (F P) F^T
        p[c, 0] = p[c, 0] * f[0, 0]
    for j in range(1, m, 2):
        a, b = x[j], x[j + 1]
        x[j] = f[j, j] * a + f[j, j + 1] * b
        x[j + 1] = f[j + 1, j] * a + f[j + 1, j + 1] * b
        for c in range(m):
            a, b = p[j, c], p[j + 1, c]
            p[j, c] = f[j, j] * a + f[j, j + 1] * b
            p[j + 1, c] = f[j + 1, j] * a + f[j + 1, j + 1] * b
    for j in range(1, m, 2):
        for c in range(m):
            a, b = p[c, j], p[c, j + 1]
            p[c, j] = a * f[j, j] + b * f[j, j + 1]
            p[c, j + 1] = a * f[j + 1, j] + b * f[j + 1, j + 1]
    p[0, 0] += q[0, 0]
    for j in range(1, m, 2):
        p[j, j] += q[j, j]
        p[j, j + 1] += q[j, j + 1]
        p[j + 1, j] += q[j + 1, j]
        p[j + 1, j + 1] += q[j + 1, j + 1]


@njit(cache=True)
def _kf_step(
    x: np.ndarray, p: np.ndarray, f: np.ndarray, q: np.ndarray, h: np.ndarray, y: float,
    measured: bool, r: float, ph: np.ndarray, m: int,
) -> tuple[float, float]:  # fmt: skip
    """One frame: predict with ``f``, ``q``, then fuse ``y`` (if ``measured``) through the
    height row ``h``. Returns the innovation and its variance (NaN when not measured).

    Only the first ``m`` states (the offset and the components in use) are touched
    (:func:`_kf_predict`). ``ph`` is scratch of at least ``m``."""
    _kf_predict(x, p, f, q, m)
    if not measured:
        return np.nan, np.nan
    s = r
    nu = y
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += p[i, j] * h[j]
        ph[i] = acc
        s += h[i] * acc
        nu -= h[i] * x[i]
    for i in range(m):
        x[i] += ph[i] * nu / s
    for i in range(m):
        for j in range(m):
            p[i, j] -= ph[i] * ph[j] / s
    for i in range(m):  # symmetric
        for j in range(i + 1, m):
            mean = 0.5 * (p[i, j] + p[j, i])
            p[i, j] = mean
            p[j, i] = mean
    return nu, s


@njit(cache=True)
def _kf_log_likelihood(y: np.ndarray, measured: np.ndarray, f: np.ndarray, q: np.ndarray,
                       h: np.ndarray, r: float, x: np.ndarray, p: np.ndarray, m: int,
                       burn_in: int) -> float:  # fmt: skip
    """The filter over a whole record (in place on ``x``, ``p``), for a refit; returns the
    log-likelihood of its innovations from frame ``burn_in`` on, ``-sum (log s + nu^2 / s) /
    2`` (the constant left out; ``m`` as :func:`_kf_step`)."""
    ph = np.zeros(x.shape[0])
    ll = 0.0
    for k in range(y.shape[0]):
        nu, s = _kf_step(x, p, f, q, h, y[k], measured[k], r, ph, m)
        if measured[k] and k >= burn_in:
            ll -= 0.5 * (math.log(s) + nu * nu / s)
    return ll


@njit(cache=True, parallel=True)
def spectral_frame_batch(run: np.ndarray, measured: np.ndarray, y: np.ndarray, f: np.ndarray,
                         q: np.ndarray, hrow: np.ndarray, r: float, x: np.ndarray, p: np.ndarray,
                         nu: np.ndarray, s: np.ndarray, work: np.ndarray,
                         components: np.ndarray) -> None:  # fmt: skip
    """One frame for every vehicle where ``run``: predict and fuse its measurement (``work``:
    NS of scratch per vehicle; ``components``: each one's count in use)."""
    for k in prange(x.shape[0]):
        if run[k]:
            nu[k], s[k] = _kf_step(x[k], p[k], f[k], q[k], hrow[k, 0], y[k], measured[k], r,
                                   work[k], 1 + 2 * components[k])  # fmt: skip


@njit(cache=True)
def forecast_bands(x: np.ndarray, p: np.ndarray, f: np.ndarray, q: np.ndarray, rows: np.ndarray,
                   steps: int, m: int = NS) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Forecast of height, rate and acceleration ``1..steps`` frames ahead: means and standard
    deviations, each (steps, 3), over the first ``m`` states (the offset and the components in
    use; :func:`_kf_predict`)."""
    mean = np.empty((steps, 3))
    std = np.empty((steps, 3))
    xs = x.copy()
    ps = p.copy()
    for k in range(steps):
        _kf_predict(xs, ps, f, q, m)
        for i in range(3):
            acc = 0.0
            var = 0.0
            for a in range(m):
                acc += rows[i, a] * xs[a]
                pr = 0.0
                for b in range(m):
                    pr += ps[a, b] * rows[i, b]
                var += rows[i, a] * pr
            mean[k, i] = acc
            std[k, i] = math.sqrt(max(var, 0.0))
    return mean, std


@njit(cache=True)
def _likeliest_damping(y: np.ndarray, measured: np.ndarray, omega: np.ndarray, raw: np.ndarray,
                       sigma2: np.ndarray, scales: np.ndarray, dt: float, q_offset: float,
                       r: float, offset: float, offset_var: float,
                       burn_in: int) -> tuple[int, np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray, np.ndarray]:  # fmt: skip
    """Step 4 of the identification (module docstring): for each factor of ``scales`` on the
    poles' damping ``raw``, the filter re-run over the record ``y`` from its stationary
    covariance; returns the index of the factor of the highest likelihood (-1 if none was
    finite), and that filter's ``F``, ``Q``, rows, and state and covariance at the record's
    end."""
    m = 1 + 2 * omega.size  # the states in use
    lo, hi = 1.0 / TAU_RANGE[1], 1.0 / TAU_RANGE[0]  # (scaled_damping's clip)
    alpha = np.empty(omega.size)
    best, pick = -math.inf, -1
    out = (np.zeros((NS, NS)), np.zeros((NS, NS)), np.zeros((3, NS)), np.zeros(NS),
           np.zeros((NS, NS)))  # fmt: skip
    for i in range(scales.size):
        for c in range(omega.size):  # scaled_damping
            alpha[c] = min(max(raw[c] * scales[i], lo), hi)
        f, q, rows = component_matrices(omega, alpha, sigma2, dt, q_offset)
        x = np.zeros(NS)
        x[0] = offset
        p = np.zeros((NS, NS))  # from the stationary covariance
        p[0, 0] = offset_var
        for c in range(omega.size):
            p[1 + 2 * c, 1 + 2 * c] = sigma2[c]
            p[2 + 2 * c, 2 + 2 * c] = sigma2[c] * (omega[c] ** 2 + alpha[c] ** 2)
        ll = _kf_log_likelihood(y, measured, f, q, rows[0], r, x, p, m, burn_in)
        if ll > best:
            best, pick = ll, i
            out = (f, q, rows, x, p)
    return pick, out[0], out[1], out[2], out[3], out[4]


class SpectralDeckBank:
    """The component Kalman filter in the loop, one per vehicle (the mission's ``deck_strategy =
    "components"``; module docstring).

    Each frame the ``active`` vehicles add their deck measurement (or none) to a ring of the
    last ``window`` s; after ``min_time`` s each vehicle's model is identified, and again every
    ``refit`` s, and its filter runs on every frame. :attr:`z` and :attr:`z_dot` are the
    deck height and rate one frame after the last measurement (the camera's delay), with their
    standard deviations (:attr:`z_std`, :attr:`z_dot_std`) and covariance
    (:attr:`z_z_dot_cov`).

    Parameters
    ----------
    n : int
        Vehicles.
    dt : float
        Frame interval (s).
    noise_std : float
        Standard deviation of the deck measurement (m).
    window, min_time, refit : float
        Ring length, data before the first identification and refit interval (s).
    order : int
        AR order of the identification.
    q_offset : float
        Random-walk intensity of the offset (m^2/s): the barometer's drift.
    lead : float
        :attr:`z_ahead` and :attr:`z_dot_ahead` are the forecast this many seconds (whole
        frames) after :attr:`z` and :attr:`z_dot`; with 0 they are those.
    decimate, period_range
        The identification's block means and sea band (:func:`identify_components`).
    on_demand : bool
        Keep the ring alone, and identify a vehicle's filter only when it is asked for
        (:meth:`identify_now`), at the window's end: for a fallback seldom read (the tilt's,
        beside the direct forecast), where identifying every vehicle every ``refit`` s took a
        fifth of a sea-world mission's time.
    """

    def __init__(self, n: int, dt: float = 0.1, noise_std: float = 0.03, window: float = 60.0,
                 min_time: float = 30.0, refit: float = 10.0, order: int = 20,
                 q_offset: float = 1e-6, lead: float = 0.0, decimate: int = 5,
                 period_range: tuple[float, float] = (2.0, 30.0),
                 on_demand: bool = False) -> None:  # fmt: skip
        self.n, self.dt, self.r = n, dt, noise_std**2
        self.on_demand = on_demand
        self.decimate, self.period_range = decimate, period_range
        self.lead_frames = int(round(lead / dt))
        self.size = int(round(window / dt))
        self.order = order
        self.min_frames = max(int(round(min_time / dt)), 3 * order + 1)
        self.refit_frames = max(1, int(round(refit / dt)))
        self.q_offset = q_offset
        self.ring = np.zeros((n, self.size))
        self.ring_ok = np.zeros((n, self.size), dtype=bool)
        self.count = np.zeros(n, dtype=np.int64)
        self.fitted_at = np.full(n, -(10**9), dtype=np.int64)
        self.ready = np.zeros(n, dtype=bool)
        self.x = np.zeros((n, NS))
        self.p = np.zeros((n, NS, NS))
        self.f = np.zeros((n, NS, NS))
        self.q = np.zeros((n, NS, NS))
        self.rows = np.zeros((n, 3, NS))
        self.work = np.zeros((n, NS))  # the frame kernel's scratch
        self.components = np.zeros(n, dtype=np.int64)
        self.damping_scale = np.full(n, np.nan)  # the factor of the latest identification
        self.nu = np.full(n, np.nan)
        self.s = np.full(n, np.nan)
        self.z = np.zeros(n)
        self.z_dot = np.zeros(n)
        self.z_std = np.zeros(n)
        self.z_dot_std = np.zeros(n)
        self.z_z_dot_cov = np.zeros(n)  # their covariance (m^2/s)
        # each vehicle's longest forecast since its last frame (:meth:`forecast`), with the
        # frame count it was made at: a frame moves the count, a reset drops it
        self._forecasts: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        self.z_ahead = self.z if self.lead_frames == 0 else np.zeros(n)  # the lead's forecast
        self.z_dot_ahead = self.z_dot if self.lead_frames == 0 else np.zeros(n)

    def reset(self, which: np.ndarray) -> None:
        """Forget the vehicles ``which`` (a new observation)."""
        which = np.asarray(which)
        for k in np.flatnonzero(which) if which.dtype == bool else which.ravel():
            self._forecasts.pop(int(k), None)
        self.count[which] = 0
        self.fitted_at[which] = -(10**9)
        self.ready[which] = False

    def _ordered(self, k: int, length: int) -> tuple[np.ndarray, np.ndarray]:
        idx = np.arange(self.count[k] - length, self.count[k]) % self.size
        return self.ring[k, idx], self.ring_ok[k, idx]

    def _identify(self, k: int) -> None:
        length = min(int(self.count[k]), self.size)
        y, ok = self._ordered(k, length)
        filled = np.where(ok, y, np.interp(np.arange(length), np.flatnonzero(ok), y[ok]))
        self.fitted_at[k] = self.count[k]
        # (at most half the record, for a bank built with a short min_time)
        burn_in = min(int(round(LIKELIHOOD_BURN_IN / self.dt)), length // 2)
        # the poles' own damping (unclipped above: the band's test keeps it under 1/2 s^-1)
        omega, raw, sigma2 = identify_components(filled, self.dt, self.order,
                                                 decimate=self.decimate,
                                                 period_range=self.period_range,
                                                 tau_range=(TAU_RANGE[0], math.inf))  # fmt: skip
        if omega.size == 0:
            return
        offset, offset_var = float(np.mean(y[ok])), float(np.var(y[ok])) + self.r
        scales = np.asarray(DAMPING_SCALES, dtype=float)  # step 4: the factor the window's
        pick, f, q, rows, x, p = _likeliest_damping(  # innovations favour
            y, ok, omega, raw, sigma2, scales, self.dt, self.q_offset, self.r, offset,
            offset_var, burn_in)  # fmt: skip
        if pick < 0:  # no finite likelihood: the filter is left as it was
            return
        self.f[k], self.q[k], self.rows[k], self.x[k], self.p[k] = f, q, rows, x, p
        self.damping_scale[k] = scales[pick]
        self.components[k] = omega.size
        self.ready[k] = True

    def frame(self, active: np.ndarray, has_meas: np.ndarray, z: np.ndarray) -> None:
        """One camera frame for the ``active`` vehicles, measured where ``has_meas``."""
        act = np.flatnonzero(active)
        if act.size == 0:
            return
        slot = self.count[act] % self.size
        self.ring[act, slot] = np.where(has_meas[act], z[act], 0.0)
        self.ring_ok[act, slot] = has_meas[act]
        self.count[act] += 1
        if self.on_demand:
            return
        run = active & self.ready
        spectral_frame_batch(run, has_meas, z, self.f, self.q, self.rows, self.r, self.x,
                             self.p, self.nu, self.s, self.work, self.components)  # fmt: skip
        due = act[(self.count[act] >= self.min_frames)
                  & (self.count[act] - self.fitted_at[act] >= self.refit_frames)]  # fmt: skip
        for k in due:  # identified only on a record at least half measured
            _, ok = self._ordered(int(k), min(int(self.count[k]), self.size))
            if ok.mean() > 0.5:
                self._identify(int(k))
        ready = np.flatnonzero(active & self.ready)
        if ready.size == 0:
            return
        # one frame on: the deck at the step the next image is taken, about now
        xn = np.einsum("kij,kj->ki", self.f[ready], self.x[ready])
        pn = self.f[ready] @ self.p[ready] @ np.transpose(self.f[ready], (0, 2, 1)) + self.q[ready]
        rows = self.rows[ready]
        self.z[ready] = np.einsum("kj,kj->k", rows[:, 0], xn)
        self.z_dot[ready] = np.einsum("kj,kj->k", rows[:, 1], xn)
        self.z_std[ready] = np.sqrt(np.einsum("kj,kij,ki->k", rows[:, 0], pn, rows[:, 0]))
        self.z_dot_std[ready] = np.sqrt(np.einsum("kj,kij,ki->k", rows[:, 1], pn, rows[:, 1]))
        self.z_z_dot_cov[ready] = np.einsum("kj,kij,ki->k", rows[:, 0], pn, rows[:, 1])
        if self.lead_frames:  # the deck ``lead`` later, for the relative descent
            for _ in range(self.lead_frames):
                xn = np.einsum("kij,kj->ki", self.f[ready], xn)
            self.z_ahead[ready] = np.einsum("kj,kj->k", rows[:, 0], xn)
            self.z_dot_ahead[ready] = np.einsum("kj,kj->k", rows[:, 1], xn)

    def identify_now(self, k: int) -> None:
        """For a bank made ``on_demand``: identify vehicle ``k``'s filter on its window, up to
        its latest frame, unless that was done at this frame; :attr:`ready` says whether it
        found a component (on a record at least half measured, of ``min_time`` s)."""
        count = int(self.count[k])
        if self.fitted_at[k] == count:
            return
        self.fitted_at[k] = count
        self.ready[k] = False
        self._forecasts.pop(k, None)
        if count < self.min_frames:
            return
        _, ok = self._ordered(k, min(count, self.size))
        if ok.mean() > 0.5:
            self._identify(k)

    def estimate(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle ``k``'s filtered height, rate and acceleration at its last frame: means and
        standard deviations (3,) each (offset included in the height)."""
        rows, p = self.rows[k], self.p[k]
        mean = rows @ self.x[k]
        std = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", rows, p, rows), 0.0))
        return mean, std

    def forecast(self, k: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle ``k``'s forecast ``1..steps`` frames after its last frame (height, rate,
        acceleration): means and standard deviations, (steps, 3) each (read-only: between
        frames every call is served from the longest forecast made since the last, whose first
        ``steps`` rows are the same numbers)."""
        count = int(self.count[k])
        held = self._forecasts.get(k)
        if held is None or held[0] != count or held[1].shape[0] < steps:
            mean, std = forecast_bands(self.x[k], self.p[k], self.f[k], self.q[k], self.rows[k],
                                       steps, 1 + 2 * int(self.components[k]))  # fmt: skip
            mean.flags.writeable = False
            std.flags.writeable = False
            held = count, mean, std
            self._forecasts[k] = held
        return held[1][:steps], held[2][:steps]

    def quiescent_probabilities(self, vehicles: np.ndarray, start: np.ndarray,
                                end: np.ndarray, rate_limit: float, accel_limit: float
                                ) -> np.ndarray:  # fmt: skip
        """:meth:`quiescent_probability` of each of the ``vehicles`` (int array, each
        :attr:`ready`) over its own window ``start..end`` (arrays): the same numbers, the
        normal probabilities of them all at once."""
        first, last = window_slots(start, end, self.dt)
        width = int(last.max()) if vehicles.size else 0
        mean = np.zeros((vehicles.size, width, 2))
        std = np.ones((vehicles.size, width, 2))
        for i, k in enumerate(vehicles):
            m, sd = self.forecast(int(k), int(last[i]))
            mean[i, : last[i]], std[i, : last[i]] = m[:, 1:3], sd[:, 1:3]
        p = inside_probability(mean[:, :, 0], std[:, :, 0], rate_limit) * inside_probability(
            mean[:, :, 1], std[:, :, 1], accel_limit)
        return least_in_window(p, first, last)

    def quiescent_probability(self, k: int, start: float, end: float, rate_limit: float,
                              accel_limit: float) -> float:  # fmt: skip
        """The probability that vehicle ``k``'s deck keeps its rate under ``rate_limit``
        (m/s) and its acceleration under ``accel_limit`` (m/s^2) from ``start`` to ``end`` s
        after its last frame: at each forecast frame the product of the two normal
        probabilities (:func:`.deck_predict.inside_probability`), the least over the window."""
        first = max(1, int(math.floor(start / self.dt)))
        last = max(first, int(math.ceil(end / self.dt)))
        mean, std = self.forecast(k, last)
        win = slice(first - 1, last)
        p_rate = inside_probability(mean[win, 1], std[win, 1], rate_limit)
        p_accel = inside_probability(mean[win, 2], std[win, 2], accel_limit)
        return float(np.min(p_rate * p_accel))


def record_forecasts(
    z: np.ndarray, dt: float, noise_std: float, ahead: float, horizon: float,
    every: float = 1.0, window: float = 60.0,
) -> tuple[dict[str, np.ndarray], DeckForecast | None]:  # fmt: skip
    """The component filter run over a recorded series (``heave predict --model
    components``): its forecasts ``ahead`` s ahead from every ``every`` s once identified
    (the instants as indices into ``z``, the height and rate with their standard deviations,
    as :func:`.deck_predict.rolling_forecasts`), and its forecast over ``horizon`` s from the
    record's end (None if the record never identified a component)."""
    bank = SpectralDeckBank(1, dt, noise_std=noise_std, window=window)
    on = np.ones(1, dtype=bool)
    n_ahead = max(1, int(round(ahead / dt)))
    step = max(1, int(round(every / dt)))
    out: dict[str, list[float]] = {k: [] for k in ("index", "z", "z_std", "z_dot", "z_dot_std")}
    for k in range(len(z)):
        finite = bool(np.isfinite(z[k]))
        bank.frame(on, np.array([finite]), np.array([z[k] if finite else 0.0]))
        if bank.ready[0] and k % step == 0 and k + n_ahead < len(z):
            mean, std = bank.forecast(0, n_ahead)
            for key, v in (("index", k), ("z", mean[-1, 0]), ("z_std", std[-1, 0]),
                           ("z_dot", mean[-1, 1]), ("z_dot_std", std[-1, 1])):  # fmt: skip
                out[key].append(v)
    rolling = {k: np.array(v, dtype=np.int64 if k == "index" else float) for k, v in out.items()}
    if not bank.ready[0]:
        return rolling, None
    steps = max(2, int(round(horizon / dt)))
    mean, std = bank.forecast(0, steps)
    final = DeckForecast(t=np.arange(1, steps + 1) * dt, z=mean[:, 0], z_std=std[:, 0],
                         z_dot=mean[:, 1], z_dot_std=std[:, 1], z_ddot=mean[:, 2],
                         z_ddot_std=std[:, 2])  # fmt: skip
    return rolling, final
