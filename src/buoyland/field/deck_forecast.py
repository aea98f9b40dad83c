"""The deck forecast of a recorded heave series: predictors scored, the last forecast, lulls.

What ``buoyland heave predict`` computes: an AR model and the wave-component Kalman filter
fitted on the record at about 10 Hz, each scored ``ahead`` seconds ahead against the record
itself beside persistence and the Section 6-2 filter's own oscillator, and the forecast from
the record's end with its 95 % bands and the quiescent windows in it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import decimate, savgol_filter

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

__all__ = ["DeckPrediction", "DeckPredictionError", "predict_record"]

#: the predictors' rate (Hz): a faster record is decimated to about this
PREDICTOR_RATE_HZ = 10.0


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
    t, z = rec.t, rec.z
    dt = float(t[1] - t[0])
    factor = max(1, int(round(1.0 / PREDICTOR_RATE_HZ / dt)))
    if factor > 1:
        z = decimate(z, factor, zero_phase=True)
        t = t[::factor][: len(z)]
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
    win = max(5, int(round(1.0 / dt)) | 1)  # a 1 s Savitzky-Golay window for the record's rate
    rate = savgol_filter(z, win, 3, deriv=1, delta=dt)
    truth_z, truth_v = z[k + n_ahead], rate[k + n_ahead]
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
        "persistence": (rms(z[k] - truth_z), rms(rate[k] - truth_v)),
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
