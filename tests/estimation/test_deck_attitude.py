"""The deck's tilt filter: a forecast better than persistence, and consistent innovations."""

from __future__ import annotations

import math

import numpy as np

from buoyland.config import Config
from buoyland.estimation.deck.attitude import TILT_PREDICTORS, DeckAttitudeBank


def _record(n_steps: int, dt: float, rng: np.random.Generator) -> np.ndarray:
    """Two angles, each a sum of two narrow-band components (periods 2.2 s and 5 s, as a
    slope-following buoy's tilt in a Beaufort-4 sea), RMS about 3 deg."""
    t = np.arange(n_steps) * dt
    out = np.zeros((n_steps, 2))
    for j in range(2):
        for period, amp in ((2.2, 0.05), (5.0, 0.03)):
            # a slowly drifting amplitude and phase: a narrow band, not a pure sinusoid
            drift = np.cumsum(rng.standard_normal(n_steps)) * 0.002
            out[:, j] += amp * (1 + 0.2 * np.sin(0.05 * t + j)) * np.cos(
                2 * math.pi * t / period + drift + rng.uniform(0, 6.3))
    return out


def test_forecast_one_second_ahead_beats_persistence() -> None:
    """One second ahead (the touchdown horizon of the sea preset's hold) the filter's RMS
    error is under half persistence's (the issue's goal); the NIS averages 1 within 15 % (the
    filter's noise model is approximate for a drifting band; 1 dof)."""
    dt, noise = 0.1, math.radians(0.2)
    rng = np.random.default_rng(3)
    n = 6
    truth = np.stack([_record(1500, dt, rng) for _ in range(n)], axis=1)  # (steps, n, 2)
    meas = truth + noise * rng.standard_normal(truth.shape)
    bank = DeckAttitudeBank(n, dt, noise)
    on = np.ones(n, dtype=bool)
    err, pers, nis = [], [], []
    for k in range(truth.shape[0] - 10):
        bank.frame(on, on, meas[k], k)
        for ax in bank.axes:
            ok = np.isfinite(ax.nu) & ax.ready
            nis.extend(ax.nu[ok] ** 2 / ax.s[ok])
        if k % 10 or not bank.ready.all():
            continue
        for v in range(n):
            mean, _ = bank.forecast(v, 10)
            err.extend(mean[-1] - truth[k + 10, v])
            pers.extend(bank.last[v] - truth[k + 10, v])
    rms, rms_p = np.sqrt(np.mean(np.square(err))), np.sqrt(np.mean(np.square(pers)))
    assert len(err) > 500
    assert rms < 0.5 * rms_p
    assert abs(np.mean(nis) - 1.0) < 0.15


def test_a_level_deck_is_level_with_certainty() -> None:
    """A deck that does not tilt (noise alone) identifies no component; the probability of
    staying under 4 deg then comes from the record: 1 to 6 digits."""
    dt, noise = 0.1, math.radians(0.2)
    rng = np.random.default_rng(0)
    bank = DeckAttitudeBank(1, dt, noise)
    on = np.ones(1, dtype=bool)
    for k in range(400):
        bank.frame(on, on, noise * rng.standard_normal((1, 2)), k)
    assert not bank.ready[0]
    assert bank.level_probability(0, 1.0, 2.0, math.radians(4.0)) > 1 - 1e-6


def test_an_angle_not_identified_is_its_last_packets() -> None:
    """A deck that rolls (the 2.2 s and 5 s components) but does not pitch: the roll's filter
    is identified and forecasts, the pitch's finds no component, and ``angles_ahead`` gives
    for it the last packet (persistence; the matching then still follows the roll, where it
    waited for both before). The component filter's own forecast (the direct regression,
    once it has its rows, forecasts both angles whatever their filters found)."""
    dt, noise = 0.1, math.radians(0.2)
    rng = np.random.default_rng(5)
    roll = _record(600, dt, rng)[:, 0]
    bank = DeckAttitudeBank(1, dt, noise, predictor="components")
    on = np.ones(1, dtype=bool)
    for k in range(roll.size):
        angles = np.array([[roll[k], 0.0]]) + noise * rng.standard_normal((1, 2))
        bank.frame(on, on, angles, k)
    assert bank.axes[0].ready[0] and not bank.axes[1].ready[0]
    a_roll, a_pitch = bank.angles_ahead(0, 0.5)
    assert a_pitch == bank.last[0, 1]
    mean, _ = bank.forecast(0, 5)
    assert a_roll == mean[-1, 0]  # the roll's own forecast, 5 packets on


def test_the_config_offers_the_banks_predictors() -> None:
    """``mission.deck_tilt_forecast`` (the config's layer, which cannot import the
    estimators) names the same predictors as the bank, the direct one first (the default)."""
    import dataclasses

    field = {f.name: f for f in dataclasses.fields(Config().mission)}["deck_tilt_forecast"]
    assert field.metadata["choices"] == TILT_PREDICTORS
    assert Config().mission.deck_tilt_forecast == TILT_PREDICTORS[0] == "direct"


def test_the_level_probabilities_of_many_are_each_one_s() -> None:
    """The lull decision asks every holding vehicle's level probability at once
    (:meth:`DeckAttitudeBank.level_probabilities`): five vehicles whose records start at
    different times (so some have the direct forecast's rows and some not yet), at several
    frames, windows within and beyond the direct forecast's horizon; the same numbers to
    the bit as :meth:`~DeckAttitudeBank.level_probability` asked a vehicle at a time of a
    second bank fed the same packets."""
    dt, noise = 0.1, math.radians(0.2)
    rng = np.random.default_rng(8)
    n, steps = 5, 900
    truth = np.stack([_record(steps, dt, rng) for _ in range(n)], axis=1)
    meas = truth + noise * rng.standard_normal(truth.shape)
    many, one = DeckAttitudeBank(n, dt, noise), DeckAttitudeBank(n, dt, noise)
    begins = np.array([0, 100, 250, 400, 600])
    horizon = many.direct.horizon * dt
    paths = set()
    for k in range(steps):
        active = k >= begins
        many.frame(active, active, meas[k], k)
        one.frame(active, active, meas[k], k)
        if k % 11:
            continue
        ks = np.flatnonzero(active)
        start = rng.uniform(0.0, 1.5 * horizon, ks.size)
        end = start + rng.uniform(0.0, 1.0, ks.size)
        got = many.level_probabilities(ks, start, end, math.radians(4.0))
        want = [one.level_probability(int(v), float(a), float(b), math.radians(4.0))
                for v, a, b in zip(ks, start, end, strict=True)]  # fmt: skip
        assert got.tolist() == want
        ready = many.direct.ready[ks]
        paths.update(zip(ready.tolist(), (end <= horizon).tolist(), strict=True))
    assert paths == {(True, True), (True, False), (False, True), (False, False)}
