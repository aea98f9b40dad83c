"""The deck forecast of a recorded heave series: predictors scored, the last forecast, lulls.

What ``buoyland heave predict`` computes: an AR model and the wave-component Kalman filter
fitted on the record at about 10 Hz, each scored ``ahead`` seconds ahead against the record
as it was given (not its decimation) beside persistence and the Section 6-2 filter's own
oscillator, and the forecast from the record's end with its 95 % bands and the quiescent
windows in it.

A faster record is decimated by a linear-phase FIR filter with unit gain at 0 Hz, about the
record's mean: SciPy's default IIR decimation has a DC gain of 0.98855 at factor 5, which
moved every forecast of a record at 150 m down by 1.7 m.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import firwin, savgol_filter, upfirdn

from ..estimation.deck.heave import HeaveSettings
from ..estimation.deck.kalman import record_forecasts
from ..estimation.deck.predict import (
    fit_ar,
    forecast,
    oscillator_forecasts,
    quiescent_windows,
    rolling_forecasts,
)
from .heave_records import HeaveRecord, estimate_record

__all__ = ["DeckPrediction", "DeckPredictionError", "decimate_unbiased", "predict_record"]

#: the predictors' rate (Hz): a faster record is decimated to about this
PREDICTOR_RATE_HZ = 10.0
#: taps of the decimation filter per unit of the factor (a Hamming-window FIR)
TAPS_PER_FACTOR = 20


def decimate_unbiased(z: np.ndarray, factor: int) -> np.ndarray:
    """``z[::factor]`` low-passed first: zero phase, unit DC gain, no step at the ends.

    The mean is taken out before the filter and put back after, and the record is mirrored
    about its ends so that the filter's edges see a continued sea, not a step to zero.
    """
    if factor == 1:
        return np.asarray(z, dtype=float).copy()
    taps = firwin(TAPS_PER_FACTOR * factor + 1, 1.0 / factor)  # scale=True: DC gain 1
    taps /= taps.sum()
    half = len(taps) // 2
    mean = float(np.mean(z))
    x = np.asarray(z, dtype=float) - mean
    pad = min(half, len(x) - 1)
    x = np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2 : -pad - 2 : -1]])
    y = upfirdn(taps, x)[half + pad : half + pad + len(z)]
    return y[::factor] + mean


class DeckPredictionError(ValueError):
    """The record cannot be predicted with these settings; the message says why."""


@dataclass
class DeckPrediction:
    """What :func:`predict_record` found.

    ``t``, ``z``: the record at the predictors' rate; ``order``: the AR order; ``scored``:
    the instants at which every predictor ran; ``rms``: predictor -> (height, rate) RMS error
    ``ahead`` seconds ahead; ``coverage``: predictor -> the fraction of those instants inside
    its 95 % height band; ``rolling``: the forecasts of the chosen model over the record;
    ``final``: its forecast from the record's end; ``windows``: the quiescent windows in it
    (s after the end).
    """

    t: np.ndarray
    z: np.ndarray
    dt: float
    order: int
    scored: int
    rms: dict[str, tuple[float, float]]
    coverage: dict[str, float]
    rolling: Any
    final: Any
    windows: list[tuple[float, float]]


def predict_record(
    rec: HeaveRecord,
    horizon: float,
    ahead: float,
    memory: float,
    window: float,
    rate_limit: float,
    accel_limit: float,
    probability: float,
    noise: float,
    model: str,
) -> DeckPrediction:
    """Score the predictors on ``rec`` and forecast the deck from its end.

    Parameters
    ----------
    rec : HeaveRecord
        A uniform heave record (:func:`~.heave_records.read_heave_record`).
    horizon : float
        The forecast's length from the record's end (s).
    ahead : float
        The lead at which the predictors are scored (s).
    memory, window : float
        The AR model's memory (its order times the step) and fitting window (s).
    rate_limit, accel_limit, probability : float
        A quiescent window's limits (m/s, m/s^2) and the probability they hold with.
    noise : float
        The measurement noise (m) the filters assume.
    model : str
        The forecast shown: ``ar`` or ``components``.

    Raises
    ------
    DeckPredictionError
        A record too short for the window, a window too short for the memory, no instant
        where every predictor runs, or no wave component for ``components``.
    """
    dt = float(rec.t[1] - rec.t[0])
    factor = max(1, int(round(1.0 / PREDICTOR_RATE_HZ / dt)))
    z = decimate_unbiased(rec.z, factor)
    t = rec.t[::factor][: len(z)]
    dt *= factor
    order = max(2, int(round(memory / dt)))
    if t[-1] - t[0] < window + ahead + 1.0:
        raise DeckPredictionError(
            f"{rec.source}: the record lasts {t[-1] - t[0]:.1f} s; prediction needs --window "
            f"{window:g} s plus --ahead {ahead:g} s"
        )
    if window / dt <= 3 * order:
        raise DeckPredictionError(
            f"--window {window:g} s: must hold more than three times --memory {memory:g} s"
        )
    rolling = rolling_forecasts(z, dt, ahead, window, order)
    k = rolling["index"]
    n_ahead = int(round(ahead / dt))
    # the truth is the record as given, at its own rate; its rate from a 1 s Savitzky-Golay
    dt0 = dt / factor
    rate0 = savgol_filter(rec.z, max(5, int(round(1.0 / dt0)) | 1), 3, deriv=1, delta=dt0)
    now, later = k * factor, (k + n_ahead) * factor
    truth_z, truth_v = rec.z[later], rate0[later]
    res = estimate_record(t, z, dataclasses.replace(HeaveSettings(), measurement_std=noise))
    start = len(t) - len(res["history"]["t"])
    osc_z, osc_v = oscillator_forecasts(res["history"], start, k, ahead)
    scored = np.isfinite(osc_z)
    kf_rolling, kf_final = record_forecasts(z, dt, noise, ahead, horizon)
    at = {int(i): j for j, i in enumerate(kf_rolling["index"])}  # the filter's instants
    kf_on = np.array([int(i) in at for i in k], dtype=bool)
    scored &= kf_on
    take = [at[int(i)] for i in k[kf_on]]
    kf_z, kf_v, kf_std = (np.full(len(k), np.nan) for _ in range(3))
    kf_z[kf_on] = kf_rolling["z"][take]
    kf_v[kf_on] = kf_rolling["z_dot"][take]
    kf_std[kf_on] = kf_rolling["z_std"][take]
    if not scored.any():
        raise DeckPredictionError(
            f"{rec.source}: no instant where every predictor runs; a longer record is needed"
        )

    def rms(e: np.ndarray) -> float:
        return float(np.sqrt(np.mean(e[scored] ** 2)))

    table = {
        "components": (rms(kf_z - truth_z), rms(kf_v - truth_v)),
        "ar": (rms(rolling["z"] - truth_z), rms(rolling["z_dot"] - truth_v)),
        "single_component": (rms(osc_z - truth_z), rms(osc_v - truth_v)),
        "persistence": (rms(rec.z[now] - truth_z), rms(rate0[now] - truth_v)),
    }
    coverage = {
        "components": float(np.mean(np.abs(kf_z - truth_z)[scored] < 1.96 * kf_std[scored])),
        "ar": float(np.mean(np.abs(rolling["z"] - truth_z)[scored]
                            < 1.96 * rolling["z_std"][scored])),
    }  # fmt: skip
    final = forecast(z, dt, horizon, *fit_ar(z[-int(round(window / dt)) :], order))
    if model == "components":
        if kf_final is None:
            raise DeckPredictionError(
                f"{rec.source}: the component filter identified no wave component in the record"
            )
        final = kf_final
    windows = quiescent_windows(final, rate_limit, accel_limit, probability)
    shown = kf_rolling if model == "components" else rolling
    return DeckPrediction(t, z, dt, order, int(scored.sum()), table, coverage, shown, final,
                          windows)  # fmt: skip
