"""The direct least-squares forecast of the deck's tilt: exact where the process is linear,
calibrated, and per vehicle."""

from __future__ import annotations

import math

import numpy as np

from buoyland.estimation.deck.direct import DirectForecast
from buoyland.estimation.deck.predict import psi_weights


def _ar2(n: int, rng: np.random.Generator, a: tuple[float, float], sigma: float) -> np.ndarray:
    y = np.zeros(n)
    e = sigma * rng.standard_normal(n)
    for k in range(2, n):
        y[k] = a[0] * y[k - 1] + a[1] * y[k - 2] + e[k]
    return y


def test_a_sum_of_sinusoids_is_forecast_to_its_noise() -> None:
    """Two sinusoids (1.7 s and 2.9 s, 0.1 rad each) obey a linear recurrence of order four,
    so a regression on six seconds of packets forecasts them exactly but for the noise: 2 s
    ahead, with 0.2 deg of noise a packet and 5 % of the packets lost, the error's RMS is
    under 0.3 deg (measured 0.10: the regression averages the noise), where persistence's is
    over 4 deg (measured 8.0)."""
    dt, noise = 0.1, math.radians(0.2)
    rng = np.random.default_rng(1)
    t = np.arange(1200) * dt
    truth = 0.1 * np.sin(2 * math.pi * t / 1.7) + 0.1 * np.cos(2 * math.pi * t / 2.9 + 1.0)
    meas = truth + noise * rng.standard_normal(t.size)
    arrived = rng.random(t.size) >= 0.05
    f = DirectForecast(1, 1, 1)
    on = np.ones(1, dtype=bool)
    err, pers = [], []
    for k in range(t.size - 20):
        f.frame(on, arrived[k : k + 1], meas[k : k + 1, None])
        if k % 5 or not f.ready[0] or not arrived[k]:
            continue
        mean, _ = f.forecast(0, 20)
        err.append(mean[-1, 0] - truth[k + 20])
        pers.append(meas[k] - truth[k + 20])
    assert len(err) > 100
    assert math.degrees(np.sqrt(np.mean(np.square(err)))) < 0.3
    assert math.degrees(np.sqrt(np.mean(np.square(pers)))) > 4.0


def test_the_spread_is_the_processs_own_forecast_error() -> None:
    """On an AR(2) process (a narrow band at 2.5 s, as a buoy's tilt) the best h-step
    forecast's error has the standard deviation ``sigma * sqrt(sum psi_j^2, j < h)``. After
    6000 rows, the forecast's spread is that within 5 % at 1, 10 and 20 steps (measured
    +2.3, -1.4 and -2.9 %; the sampling error of a standard deviation from 6000 correlated
    rows is a few per cent), and the squared errors on 970 new forecasts over their variance
    average 1 within 0.1 (measured 1.05; their own sampling error is about 0.05-0.1)."""
    rng = np.random.default_rng(2)
    r, w = 0.97, 2 * math.pi * 0.1 / 2.5
    a = (2 * r * math.cos(w), -r * r)
    sigma = 0.01
    y = _ar2(9000, rng, a, sigma)
    f = DirectForecast(1, 1, 1, lags=10, decimate=1, horizon=20)
    on = np.ones(1, dtype=bool)
    for k in range(6000):
        f.frame(on, on, y[k : k + 1, None])
    _, std = f.forecast(0, 20)
    psi = psi_weights(np.array(a), 20)
    for h in (1, 10, 20):
        expect = sigma * math.sqrt(float(np.sum(psi[:h] ** 2)))
        assert abs(std[h - 1, 0] / expect - 1.0) < 0.05
    z = []
    for k in range(6000, 8900):
        f.frame(on, on, y[k : k + 1, None])
        if k % 3 == 0:
            mean, std = f.forecast(0, 10)
            z.append((mean[-1, 0] - y[k + 10]) / std[-1, 0])
    assert abs(np.mean(np.square(z)) - 1.0) < 0.1


def test_a_vehicle_alone_is_the_same_in_a_batch() -> None:
    """Each vehicle's sums and solve are its own: one vehicle flown alone forecasts the same
    numbers, to the bit, as in a batch of three whose others see other seas and losses."""
    rng = np.random.default_rng(4)
    y = np.stack([_ar2(900, rng, (1.8, -0.9), 0.01) for _ in range(3)], axis=1)
    lost = rng.random((900, 3)) < 0.05
    alone, batch = DirectForecast(1, 1, 1), DirectForecast(3, 1, 1)
    for k in range(900):
        batch.frame(np.ones(3, dtype=bool), ~lost[k], y[k][:, None])
        alone.frame(np.ones(1, dtype=bool), ~lost[k, 1:2], y[k, 1:2, None])
    assert alone.ready[0] and batch.ready[1]
    m1, s1 = alone.forecast(0, 30)
    m3, s3 = batch.forecast(1, 30)
    assert np.array_equal(m1, m3) and np.array_equal(s1, s3)


def test_reset_forgets_the_record() -> None:
    """A reset vehicle is not ready until it has its rows again; the others keep theirs."""
    rng = np.random.default_rng(6)
    f = DirectForecast(2, 1, 1)
    on = np.ones(2, dtype=bool)
    for _ in range(500):
        f.frame(on, on, rng.standard_normal((2, 1)))
    assert f.ready.all()
    f.reset(np.array([True, False]))
    assert not f.ready[0] and f.ready[1] and f.rows[0] == 0
