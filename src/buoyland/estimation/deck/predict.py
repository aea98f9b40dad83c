"""Deck-motion prediction over the next seconds, and the quiescent periods it finds.

Beyond the thesis, whose heave filter of Section 6-2 fits one sinusoid.

A real sea has many components (:mod:`buoyland.plant.sea`), so the predictor is an
autoregressive model identified on the recent record, ``z_k - m = sum_i a_i (z_{k-i} - m) +
e_k`` (least squares over a sliding window), the spectral model of ship-motion prediction. Its
forecast ``h`` steps ahead has the error ``sum_{j<h} psi_j e_{k+h-j}`` with the impulse
response ``psi`` of the model, so the height, the rate and the acceleration (central
differences of the forecast path) each come with their standard deviation.

A **quiescent window** is a stretch of the forecast where the deck's rate and acceleration
stay inside limits with a stated probability, each taken as normal with its forecast mean
and standard deviation: ``P(|x| < L) = Phi((L - mu)/sigma) - Phi((-L - mu)/sigma)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

__all__ = [
    "fit_ar",
    "psi_weights",
    "DeckForecast",
    "forecast",
    "inside_probability",
    "least_in_window",
    "quiescent_windows",
    "rolling_forecasts",
    "oscillator_forecasts",
    "carry_oscillator",
    "ArDeckBank",
    "window_slots",
]


def fit_ar(z: np.ndarray, order: int) -> tuple[np.ndarray, float, float]:
    """Least-squares AR(``order``) fit of the record ``z``: the coefficients ``a`` (a_1 first),
    the residual variance and the mean removed before the fit."""
    z = np.asarray(z, dtype=float)
    if z.size <= 3 * order:
        raise ValueError(f"an AR({order}) fit needs more than {3 * order} samples, got {z.size}")
    mean = float(z.mean())
    y = z - mean
    rows = np.lib.stride_tricks.sliding_window_view(y[:-1], order)[:, ::-1]
    target = y[order:]
    a, *_ = np.linalg.lstsq(rows, target, rcond=None)
    resid = target - rows @ a
    return a, float(resid.var()), mean


def psi_weights(a: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` impulse-response weights of the AR model (psi_0 = 1)."""
    psi = np.zeros(n)
    psi[0] = 1.0
    p = len(a)
    for j in range(1, n):
        k = min(j, p)
        psi[j] = float(np.dot(a[:k], psi[j - 1 :: -1][:k]))
    return psi


@dataclass(frozen=True)
class DeckForecast:
    """A forecast from one instant: ``t`` (s, after it), height ``z`` (m), rate ``z_dot``
    (m/s, up) and acceleration ``z_ddot`` (m/s^2), each with its standard deviation."""

    t: np.ndarray
    z: np.ndarray
    z_std: np.ndarray
    z_dot: np.ndarray
    z_dot_std: np.ndarray
    z_ddot: np.ndarray
    z_ddot_std: np.ndarray


def forecast(
    z: np.ndarray, dt: float, horizon: float, a: np.ndarray, sigma2: float, mean: float
) -> DeckForecast:
    """The AR model's forecast from the end of ``z`` (uniform step ``dt``) over ``horizon`` s.

    Parameters
    ----------
    z : array
        The record up to now (at least ``len(a)`` samples).
    dt, horizon : float
        Sample step and forecast horizon (s).
    a, sigma2, mean
        The model (:func:`fit_ar`).
    """
    p = len(a)
    h = max(2, int(round(horizon / dt)))
    path = np.empty(p + h + 1)
    path[:p] = np.asarray(z[-p:], dtype=float) - mean
    for k in range(h + 1):  # one step past the horizon, for the central differences
        path[p + k] = float(np.dot(a, path[p + k - 1 :: -1][:p]))
    now = float(z[-1]) - mean
    fut = np.concatenate([[now], path[p:]])  # index i: i steps ahead (0 = now)
    psi = psi_weights(a, h + 2)
    # forecast error i steps ahead: sum_{m=1..i} psi_{i-m} e_m (e_m the innovation m ahead)
    coef = np.zeros((h + 2, h + 1))  # [steps ahead, innovation index m-1]
    for i in range(1, h + 2):
        coef[i, :i] = psi[i - 1 :: -1][:i]
    var_z = sigma2 * np.sum(coef**2, axis=1)
    idx = np.arange(1, h + 1)
    d1 = (coef[idx + 1] - coef[idx - 1]) / (2 * dt)
    d2 = (coef[idx + 1] - 2 * coef[idx] + coef[idx - 1]) / dt**2
    return DeckForecast(
        t=idx * dt,
        z=fut[idx] + mean,
        z_std=np.sqrt(var_z[idx]),
        z_dot=(fut[idx + 1] - fut[idx - 1]) / (2 * dt),
        z_dot_std=np.sqrt(sigma2 * np.sum(d1**2, axis=1)),
        z_ddot=(fut[idx + 1] - 2 * fut[idx] + fut[idx - 1]) / dt**2,
        z_ddot_std=np.sqrt(sigma2 * np.sum(d2**2, axis=1)),
    )


def inside_probability(mu: np.ndarray, sigma: np.ndarray, limit: float) -> np.ndarray:
    """``P(|x| < limit)`` for normal ``x`` of mean ``mu`` and standard deviation ``sigma``."""
    s = np.maximum(np.asarray(sigma, dtype=float), 1e-12)
    return ndtr((limit - mu) / s) - ndtr((-limit - mu) / s)


def window_slots(start: np.ndarray, end: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The forecast slots (``dt`` apart, the first 1) of the windows ``start..end`` (s after
    the last frame): the first at or before each start and at least 1, the last at or after
    each end and at least the first, as the filters' ``*_probability`` methods take them."""
    first = np.maximum(1, np.floor(np.asarray(start) / dt).astype(np.int64))
    last = np.maximum(first, np.ceil(np.asarray(end) / dt).astype(np.int64))
    return first, last


def least_in_window(p: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """The least of each row of ``p`` (rows, slots 1..) over its slots ``first..last``."""
    if p.shape[0] == 0:
        return np.empty(0)
    slots = np.arange(1, p.shape[1] + 1)
    inside = (slots >= first[:, None]) & (slots <= last[:, None])
    return np.where(inside, p, np.inf).min(axis=1)


def quiescent_windows(
    fc: DeckForecast, rate_limit: float, accel_limit: float, probability: float,
    min_length: float = 0.0,
) -> list[tuple[float, float]]:  # fmt: skip
    """The stretches ``(start, end)`` (s after the forecast's instant) where the deck's rate
    and acceleration are both inside their limits with at least ``probability``, at least
    ``min_length`` long."""
    ok = (inside_probability(fc.z_dot, fc.z_dot_std, rate_limit) >= probability) & (
        inside_probability(fc.z_ddot, fc.z_ddot_std, accel_limit) >= probability
    )
    dt = float(fc.t[1] - fc.t[0]) if fc.t.size > 1 else 0.0
    out = []
    k = 0
    while k < ok.size:
        if not ok[k]:
            k += 1
            continue
        j = k
        while j + 1 < ok.size and ok[j + 1]:
            j += 1
        if fc.t[j] - fc.t[k] + dt >= min_length:
            out.append((float(fc.t[k] - dt / 2), float(fc.t[j] + dt / 2)))
        k = j + 1
    return out


def rolling_forecasts(
    z: np.ndarray, dt: float, ahead: float, window: float, order: int, every: float = 1.0,
    refit: float = 10.0,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Forecasts ``ahead`` s ahead from every ``every`` s of the record, the model refitted
    every ``refit`` s on the last ``window`` s: the instants (index into ``z``), the predicted
    height and rate with their standard deviations."""
    n_win = int(round(window / dt))
    n_ahead = int(round(ahead / dt))
    step = max(1, int(round(every / dt)))
    n_refit = max(step, int(round(refit / dt)))
    idx, zp, zs, vp, vs = [], [], [], [], []
    model = None
    last_fit = -(10**9)
    for k in range(n_win, len(z) - n_ahead, step):
        if model is None or k - last_fit >= n_refit:
            model = fit_ar(z[k - n_win : k + 1], order)
            last_fit = k
        fc = forecast(z[: k + 1], dt, ahead, *model)
        idx.append(k)
        zp.append(fc.z[n_ahead - 1])
        zs.append(fc.z_std[n_ahead - 1])
        vp.append(fc.z_dot[n_ahead - 1])
        vs.append(fc.z_dot_std[n_ahead - 1])
    return {"index": np.array(idx, dtype=np.int64), "z": np.array(zp), "z_std": np.array(zs),
            "z_dot": np.array(vp), "z_dot_std": np.array(vs)}  # fmt: skip


def oscillator_forecasts(
    history: dict[str, np.ndarray], start: int, index: np.ndarray, ahead: float
) -> tuple[np.ndarray, np.ndarray]:
    """The Section 6-2 filter's own prediction ``ahead`` s ahead from the instants ``index``
    (into the record; ``start`` is the record index of the filter's first output): its
    oscillator carried forward, ``z cos(w h) + z_dot / w sin(w h)`` plus the offset, and the
    rate likewise."""
    j = np.asarray(index) - start
    ok = j >= 0
    jj = np.clip(j, 0, len(history["z"]) - 1)
    w = 2 * np.pi / history["period"][jj]
    z, zd = carry_oscillator(history["z"][jj], history["z_dot"][jj], w, ahead)
    return np.where(ok, z + history["offset"][jj], np.nan), np.where(ok, zd, np.nan)


def carry_oscillator(
    z: np.ndarray, z_dot: np.ndarray, omega: np.ndarray, lag: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """The Section 6-2 oscillator's state (height about its offset, rate) carried ``lag`` s
    on at angular frequency ``omega``: ``z cos(w h) + z_dot / w sin(w h)`` and its rate."""
    c, s = np.cos(omega * lag), np.sin(omega * lag)
    return z * c + z_dot / omega * s, z_dot * c - z * omega * s


class ArDeckBank:
    """AR deck models in the loop, one per vehicle (the mission's ``deck_strategy = "ar"``).

    Each frame the vehicles that are ``active`` add their deck measurement (or hold the last
    one when the frame has none) to a ring of the last ``window`` s; once ``min_time`` s are
    in, each vehicle's AR(``order``) model is refitted every ``refit`` s on its ring, and every
    frame gives the deck height one frame ahead of the last measurement (its forecast) and the
    rate there as the central difference of two forecasts (the one made a frame earlier for
    this frame and the two-frame-ahead one), so no raw, noisy sample enters the rate.

    Parameters
    ----------
    n : int
        Vehicles.
    dt : float
        Frame interval (s).
    window, min_time, refit : float
        Ring length, data before the first fit and refit interval (s).
    order : int
        AR order (frames).
    """

    def __init__(self, n: int, dt: float = 0.1, window: float = 60.0, order: int = 30,
                 min_time: float = 30.0, refit: float = 5.0) -> None:  # fmt: skip
        self.dt = dt
        self.size = int(round(window / dt))
        self.order = order
        self.min_frames = max(int(round(min_time / dt)), 3 * order + 1)
        self.refit_frames = max(1, int(round(refit / dt)))
        self.ring = np.zeros((n, self.size))
        self.count = np.zeros(n, dtype=np.int64)
        self.fitted_at = np.full(n, -(10**9), dtype=np.int64)
        self.coef = np.zeros((n, order))
        self.mean = np.zeros(n)
        self.fit_ok = np.zeros(n, dtype=bool)
        self.prev_f1 = np.full(n, np.nan)
        self.rate_ok = np.zeros(n, dtype=bool)  # a forecast of this frame was made at the last
        self.z = np.zeros(n)
        self.z_dot = np.zeros(n)
        self.z_ahead, self.z_dot_ahead = self.z, self.z_dot  # no lead (the mission reads these)

    @property
    def ready(self) -> np.ndarray:
        """The vehicles whose model gives an estimate this frame."""
        return self.fit_ok & self.rate_ok

    def reset(self, which: np.ndarray) -> None:
        """Forget the vehicles ``which`` (a new observation)."""
        self.count[which] = 0
        self.fitted_at[which] = -(10**9)
        self.fit_ok[which] = False
        self.prev_f1[which] = np.nan
        self.rate_ok[which] = False

    def _ordered(self, k: int, length: int) -> np.ndarray:
        c = int(self.count[k])
        idx = (np.arange(c - length, c)) % self.size
        return self.ring[k, idx]

    def frame(self, active: np.ndarray, has_meas: np.ndarray, z: np.ndarray) -> None:
        """One camera frame for the ``active`` vehicles, measured where ``has_meas``."""
        act = np.flatnonzero(active)
        if act.size == 0:
            return
        last = self.ring[act, (self.count[act] - 1) % self.size]
        value = np.where(has_meas[act] | (self.count[act] == 0), z[act], last)
        self.ring[act, self.count[act] % self.size] = value
        self.count[act] += 1
        for k in act[(self.count[act] >= self.min_frames)
                     & (self.count[act] - self.fitted_at[act] >= self.refit_frames)]:  # fmt: skip
            length = min(int(self.count[k]), self.size)
            a, _, mean = fit_ar(self._ordered(int(k), length), self.order)
            self.coef[k], self.mean[k] = a, mean
            self.fitted_at[k] = self.count[k]
            self.fit_ok[k] = True
        fit = act[self.fit_ok[act]]
        if fit.size == 0:
            return
        p = self.order
        hist = np.stack([self._ordered(int(k), p) for k in fit]) - self.mean[fit, None]
        path = np.concatenate([hist, np.zeros((fit.size, 2))], axis=1)
        for j in range(2):  # forecasts one and two frames ahead
            path[:, p + j] = np.einsum("ij,ij->i", self.coef[fit], path[:, p + j - 1 :: -1][:, :p])
        f1, f2 = path[:, p] + self.mean[fit], path[:, p + 1] + self.mean[fit]
        prev = self.prev_f1[fit]
        self.z[fit] = f1
        self.rate_ok[fit] = np.isfinite(prev)
        self.z_dot[fit] = np.where(self.rate_ok[fit], (f2 - prev) / (2 * self.dt), 0.0)
        self.prev_f1[fit] = f1
