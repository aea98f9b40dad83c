"""Deck-motion prediction and quiescent windows (issue 15): the AR predictor against its
definition, and on a sea the Section 6-2 filter was not tuned on."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.config import Sea
from buoyland.estimation.deck.predict import (
    DeckForecast,
    fit_ar,
    forecast,
    inside_probability,
    oscillator_forecasts,
    psi_weights,
    quiescent_windows,
    rolling_forecasts,
)
from buoyland.plant.sea import sea_components


def test_ar1_forecast_and_its_variance_follow_the_definition() -> None:
    """AR(1), a = 0.9: the h-step forecast is 0.9^h z_now and its error variance
    sigma^2 (1 - 0.81^h) / (1 - 0.81); the fit recovers a within 0.01 on 20 000 samples."""
    np.testing.assert_allclose(psi_weights(np.array([0.9]), 5), 0.9 ** np.arange(5))
    rng = np.random.default_rng(3)
    z = np.zeros(20000)
    for k in range(1, z.size):
        z[k] = 0.9 * z[k - 1] + rng.normal(0, 0.1)
    a, s2, mean = fit_ar(z, 1)
    assert a[0] == pytest.approx(0.9, abs=0.01)
    assert s2 == pytest.approx(0.01, rel=0.05)
    fc = forecast(z, 0.1, 1.0, np.array([0.9]), 0.01, 0.0)
    h = np.arange(1, 11)
    np.testing.assert_allclose(fc.z, 0.9**h * z[-1], rtol=1e-12)
    np.testing.assert_allclose(fc.z_std**2, 0.01 * (1 - 0.81**h) / (1 - 0.81), rtol=1e-12)


@pytest.fixture(scope="module")
def jonswap_record() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    comps = sea_components(Sea(spectrum="jonswap", significant_height=1.0, peak_period=6.0,
                               seed=5))  # fmt: skip
    t = np.arange(0.0, 900.0, 0.1)
    zt = sum(a * np.cos(w * t + p) for a, w, p in comps)
    vt = sum(-a * w * np.sin(w * t + p) for a, w, p in comps)
    z = zt + np.random.default_rng(1).normal(0.0, 0.02, t.size)
    return t, z, zt, vt


@pytest.mark.slow
def test_two_seconds_ahead_on_a_jonswap_sea(jonswap_record) -> None:
    """A JONSWAP sea (H_s 1 m, T_p 6 s, 32 components; the single-component filter was tuned on
    none like it), 2 cm noise, 15 min at 10 Hz; predictions 2 s ahead, scored against the true
    deck. AR(40) on 120 s: height RMS 0.12 m against 0.23 m for the Section 6-2 filter's own
    oscillator and 0.44 m for persistence; rate 0.23 m/s against 0.29 and 0.55 (measured;
    asserted with margins). Its 95 % band holds 94-97 % of the time."""
    from buoyland.estimation import HeaveSettings
    from buoyland.field.heave_records import estimate_record

    t, z, zt, vt = jonswap_record
    r = rolling_forecasts(z, 0.1, 2.0, 120.0, 40)
    k, later = r["index"], r["index"] + 20
    res = estimate_record(t, z, HeaveSettings(measurement_std=0.02))
    start = len(t) - len(res["history"]["t"])
    oz, ov = oscillator_forecasts(res["history"], start, k, 2.0)

    def rms(e):
        return math.sqrt(float(np.mean(e**2)))

    ar_z, ar_v = rms(r["z"] - zt[later]), rms(r["z_dot"] - vt[later])
    one_z, one_v = rms(oz - zt[later]), rms(ov - vt[later])
    keep_z, keep_v = rms(z[k] - zt[later]), rms(vt[k] - vt[later])
    assert ar_z < 0.6 * one_z and ar_z < 0.35 * keep_z
    assert ar_v < 0.9 * one_v and ar_v < 0.5 * keep_v
    coverage = np.mean(np.abs(r["z"] - zt[later]) < 1.96 * r["z_std"])
    assert 0.92 <= coverage <= 0.99


def test_quiescent_windows_are_where_rate_and_acceleration_are_surely_small() -> None:
    t = np.arange(1, 51) * 0.1
    rate = np.where((t > 1.0) & (t < 2.0), 0.05, 0.6)
    fc = DeckForecast(t=t, z=np.zeros_like(t), z_std=np.ones_like(t), z_dot=rate,
                      z_dot_std=np.full_like(t, 0.05), z_ddot=np.zeros_like(t),
                      z_ddot_std=np.full_like(t, 0.1))  # fmt: skip
    wins = quiescent_windows(fc, rate_limit=0.3, accel_limit=1.0, probability=0.9)
    assert len(wins) == 1
    assert wins[0][0] == pytest.approx(1.05) and wins[0][1] == pytest.approx(1.95)
    assert inside_probability(np.array([0.0]), np.array([1.0]), 1.96)[0] == pytest.approx(
        0.95, abs=1e-3
    )
    assert quiescent_windows(fc, 0.3, 1.0, 0.9, min_length=1.5) == []


@pytest.mark.slow
def test_heave_predict_cli(jonswap_record, tmp_path) -> None:
    t, z, *_ = jonswap_record
    csv = tmp_path / "sea.csv"
    np.savetxt(csv, np.column_stack([t, z]), delimiter=",", header="t_s,z_m", comments="")
    out = tmp_path / "pred"
    r = CliRunner().invoke(main, ["heave", "predict", str(csv), "--horizon", "5", "--noise",
                                  "0.02", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "AR model" in r.output and "persistence" in r.output and "forecast from" in r.output
    assert (out / "deck_prediction.png").stat().st_size > 0
    assert (out / "prediction.json").stat().st_size > 0
    # the component filter's forecast and windows: its rows and its name in the summary
    out2 = tmp_path / "pred2"
    r = CliRunner().invoke(main, ["heave", "predict", str(csv), "--noise", "0.02", "--model",
                                  "components", "--out", str(out2)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "component filter" in r.output and "(components)" in r.output
    summary = json.loads((out2 / "prediction.json").read_text())
    assert summary["model"]["forecast"] == "components"
    assert set(summary["rms_error"]) == {"components", "ar", "single_component", "persistence"}
    assert summary["rms_error"]["components"]["rate_mps"] < summary["rms_error"][
        "persistence"]["rate_mps"]  # fmt: skip
    bad = CliRunner().invoke(main, ["heave", "predict", str(csv), "--horizon", "0"])
    assert bad.exit_code == 2 and "--horizon" in bad.output
    short = tmp_path / "short.csv"
    np.savetxt(short, np.column_stack([t[:600], z[:600]]), delimiter=",", header="t_s,z_m",
               comments="")  # fmt: skip
    r = CliRunner().invoke(main, ["heave", "predict", str(short), "--out", str(tmp_path / "s")])
    assert r.exit_code == 2 and "--window" in r.output
    assert not (tmp_path / "s").exists()


def test_the_in_loop_ar_bank_tracks_a_three_component_sea() -> None:
    """The mission's AR bank (``deck_strategy = "ar"``) fed one frame at a time (10 Hz) a
    Section 8-1 sea (three components of 0.8, 0.6 and 0.5 m at 13, 9 and 6 s) with 2 cm noise
    and one frame in 37 without a measurement (held): ready after 30 s; then its deck rate one
    frame ahead of the last measurement is 0.094 m/s RMS from the truth over the next 90 s
    (measured; asserted under a fifth of the sea's own 0.54 m/s RMS), and its height 0.019 m
    (asserted under 0.03 m, 1.5 noise sigmas). ``reset`` starts it over."""
    from buoyland.estimation.deck.predict import ArDeckBank

    t = np.arange(0.0, 120.0, 0.1)
    waves = ((0.8, 13.0, 0.3), (0.6, 9.0, 2.0), (0.5, 6.0, 4.0))
    zt = sum(a * np.cos(2 * np.pi / p * t + ph) for a, p, ph in waves)
    vt = sum(-a * 2 * np.pi / p * np.sin(2 * np.pi / p * t + ph) for a, p, ph in waves)
    meas = zt + np.random.default_rng(4).normal(0.0, 0.02, t.size)
    bank = ArDeckBank(2, 0.1, order=40)
    on = np.array([True, False])
    ez, ev = [], []
    for k in range(t.size):
        bank.frame(on, np.array([k % 37 != 0, True]), np.array([meas[k], 0.0]))
        assert bank.ready[0] == (k >= 300)  # the first fit at 30 s, its rate one frame later
        if bank.ready[0] and k + 1 < t.size:
            ez.append(bank.z[0] - zt[k + 1])
            ev.append(bank.z_dot[0] - vt[k + 1])
    assert not bank.ready[1]
    assert math.sqrt(np.mean(np.square(ev))) < 0.2 * math.sqrt(np.mean(vt**2))
    assert math.sqrt(np.mean(np.square(ez))) < 0.03
    bank.reset(np.array([True, False]))
    assert not bank.ready.any() and bank.count[0] == 0


def test_each_component_of_the_deck_filter_is_stationary_at_its_variance() -> None:
    """The component model's exact discretisation (Van Loan): the discrete Lyapunov solution
    of one frame's ``F`` and ``Q`` is the stationary covariance of the damped oscillator,
    ``sigma2`` for the height and ``omega_n^2 sigma2`` for the rate (to 1e-9 relative: the
    matrix exponential's rounding), and the transition over one frame matches the continuous
    model's eigenvalues ``-alpha +- i omega``."""
    from scipy.linalg import solve_discrete_lyapunov

    from buoyland.estimation.deck.kalman import component_matrices

    omega, alpha, sigma2 = np.array([0.9, 0.5]), np.array([0.05, 0.2]), np.array([0.3, 0.04])
    f, q, rows = component_matrices(omega, alpha, sigma2, 0.1, 0.0)
    for i in range(2):
        j = 1 + 2 * i
        fi, qi = f[j : j + 2, j : j + 2], q[j : j + 2, j : j + 2]
        p = solve_discrete_lyapunov(fi, qi)
        wn2 = omega[i] ** 2 + alpha[i] ** 2
        np.testing.assert_allclose(np.diag(p), [sigma2[i], wn2 * sigma2[i]], rtol=1e-9)
        assert abs(p[0, 1]) < 1e-9 * sigma2[i]
        ev = np.log(np.linalg.eigvals(fi)) / 0.1
        np.testing.assert_allclose(sorted(ev.imag), [-omega[i], omega[i]], rtol=1e-9)
        np.testing.assert_allclose(ev.real, [-alpha[i]] * 2, rtol=1e-9)
        # height, rate and acceleration rows: c, c' and c'' = -omega_n^2 c - 2 alpha c'
        np.testing.assert_allclose(rows[:, j : j + 2], [[1, 0], [0, 1], [-wn2, -2 * alpha[i]]])
    assert f[0, 0] == 1.0 and not f[5:, 5:].any()  # the offset held, unused slots inert


def test_the_closed_form_discretisation_is_van_loans() -> None:
    """:func:`component_matrices` in closed form (``F = exp(A dt)``, ``Q = S - F S F^T``)
    against Van Loan's matrix exponential of each damped oscillator, from a pure sinusoid's
    hour-long time constant to a 2 s one: equal to 1e-10 of the stationary variance (the
    subtraction's rounding for the slowest damping, Q about 6e-5 of S)."""
    from scipy.linalg import expm

    from buoyland.estimation.deck.kalman import component_matrices

    omega = np.array([0.3, 0.9, 2.5, 6.0])
    alpha = np.array([1 / 3600, 0.05, 0.2, 0.5])
    sigma2 = np.array([0.5, 0.04, 0.01, 0.002])
    dt = 0.1
    f, q, _ = component_matrices(omega, alpha, sigma2, dt, 1e-6)
    for i in range(omega.size):
        j = 1 + 2 * i
        wn2 = omega[i] ** 2 + alpha[i] ** 2
        a = np.array([[0.0, 1.0], [-wn2, -2.0 * alpha[i]]])
        g = np.array([[0.0, 0.0], [0.0, 4.0 * alpha[i] * wn2 * sigma2[i]]])
        m = np.zeros((4, 4))
        m[:2, :2], m[:2, 2:], m[2:, 2:] = -a * dt, g * dt, a.T * dt
        e = expm(m)
        phi = e[2:, 2:].T
        qd = phi @ e[:2, 2:]
        scale = sigma2[i] * max(1.0, wn2)
        np.testing.assert_allclose(f[j : j + 2, j : j + 2], phi, rtol=0, atol=1e-12)
        np.testing.assert_allclose(q[j : j + 2, j : j + 2], 0.5 * (qd + qd.T), rtol=0,
                                   atol=1e-10 * scale)  # fmt: skip


def test_a_held_forecast_is_the_forecast_made_afresh() -> None:
    """Between frames :meth:`SpectralDeckBank.forecast` serves every horizon from the longest
    forecast made since the last frame: its first rows are, bit for bit, the forecast of
    that many frames made afresh; a frame or a reset drops it."""
    from buoyland.estimation.deck.kalman import SpectralDeckBank, forecast_bands

    t = np.arange(0.0, 60.0, 0.1)
    z = 0.4 * np.sin(2 * np.pi * t / 7.0) + 0.1 * np.sin(2 * np.pi * t / 4.3 + 1.0)
    bank = SpectralDeckBank(1, 0.1, noise_std=0.01)
    on = np.ones(1, dtype=bool)
    for v in z:
        bank.frame(on, on, np.array([v]))
    assert bank.ready[0]
    long = bank.forecast(0, 30)
    short = bank.forecast(0, 7)
    fresh = forecast_bands(bank.x[0], bank.p[0], bank.f[0], bank.q[0], bank.rows[0], 7)
    assert np.array_equal(short[0], fresh[0]) and np.array_equal(short[1], fresh[1])
    assert np.array_equal(short[0], long[0][:7])
    bank.frame(on, on, np.array([z[0]]))
    after = bank.forecast(0, 7)
    assert not np.array_equal(after[0], short[0])  # the frame moved the state
    fresh = forecast_bands(bank.x[0], bank.p[0], bank.f[0], bank.q[0], bank.rows[0], 7)
    assert np.array_equal(after[0], fresh[0])


def test_the_component_filters_structured_step_is_the_dense_kalman_step() -> None:
    """One frame of the component filter, which uses the block-diagonal ``F`` and ``Q`` of
    :func:`component_matrices` and only the states in use, against the dense Kalman step
    ``P = F P F^T + Q`` then the update through the height row, in NumPy, on a random
    covariance of three components in a six-slot filter: equal to 1e-12 relative (rounding of
    a different summation order), the unused slots left at zero, and the innovation and its
    variance returned."""
    from buoyland.estimation.deck.kalman import NS, _kf_step, component_matrices

    f, q, rows = component_matrices(np.array([0.6, 0.9, 1.4]), np.array([0.02, 0.1, 0.3]),
                                    np.array([0.2, 0.05, 0.01]), 0.1, 1e-6)  # fmt: skip
    m = 7
    rng = np.random.default_rng(4)
    a = rng.normal(size=(m, m))
    p = np.zeros((NS, NS))
    p[:m, :m] = a @ a.T * 0.01
    x = np.zeros(NS)
    x[:m] = rng.normal(size=m)
    h, r, y = rows[0], 4e-4, 0.3
    pd = f @ p @ f.T + q
    xd = f @ x
    s_ref = h @ pd @ h + r
    nu_ref = y - h @ xd
    k = pd @ h / s_ref
    xd, pd = xd + k * nu_ref, pd - np.outer(k, pd @ h)
    for measured in (True, False):
        xs, ps = x.copy(), p.copy()
        nu, s = _kf_step(xs, ps, f, q, h, y, measured, r, np.zeros(NS), m)
        if not measured:
            assert math.isnan(nu) and math.isnan(s)
            np.testing.assert_allclose(ps, f @ p @ f.T + q, rtol=1e-12, atol=1e-15)
            continue
        assert nu == pytest.approx(nu_ref, rel=1e-12) and s == pytest.approx(s_ref, rel=1e-12)
        np.testing.assert_allclose(xs, xd, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(ps, pd, rtol=1e-12, atol=1e-15)
        assert not xs[m:].any() and not ps[m:].any() and not ps[:, m:].any()


def _component_nees(comps: list, seed: int, seconds: float) -> tuple[float, float]:
    """Mean NEES of the component filter's height and rate one frame ahead (2 degrees of
    freedom, with their covariance) and mean NIS over a record of the sea ``comps`` (amplitude,
    rad/s, phase) with 2 cm of white noise at 10 Hz, from the filter's first identification."""
    from buoyland.estimation.deck.kalman import SpectralDeckBank

    t = np.arange(37.0 * seed, 37.0 * seed + seconds, 0.1)
    zt = sum(a * np.cos(w * t + ph) for a, w, ph in comps)
    vt = sum(-a * w * np.sin(w * t + ph) for a, w, ph in comps)
    meas = zt + np.random.default_rng(seed).normal(0.0, 0.02, t.size)
    bank = SpectralDeckBank(1, 0.1, noise_std=0.02)
    on = np.array([True])
    nees, nis = [], []
    for k in range(t.size - 1):
        bank.frame(on, on, meas[k : k + 1])
        if bank.ready[0]:
            e = np.array([bank.z[0] - zt[k + 1], bank.z_dot[0] - vt[k + 1]])
            cov = np.array([[bank.z_std[0] ** 2, bank.z_z_dot_cov[0]],
                            [bank.z_z_dot_cov[0], bank.z_dot_std[0] ** 2]])  # fmt: skip
            nees.append(float(e @ np.linalg.solve(cov, e)))
            nis.append(bank.nu[0] ** 2 / bank.s[0])
    return float(np.mean(nees)), float(np.nanmean(nis))


@pytest.mark.slow
def test_the_damping_chosen_by_likelihood_makes_pure_sinusoids_consistent(monkeypatch) -> None:
    """Section 8-1's seas are three pure sinusoids (amplitudes 0..1 m, periods 5..15 s), which
    no damped component describes. With the fixed factor 0.4 on the poles' damping of the
    first version, the filter's mean NEES over 90 s records of six such seas was 1.13 of 2
    (0.99-1.26 per sea) and its NIS 0.85: conservative by a factor of two. With the factor
    chosen at each refit by the innovations' likelihood, 2.13 (1.61-2.90) and 1.04 (measured).
    Asserted: 1.55..2.45 with the choice (the per-sea spread, 0.41 in sigma on eight seas,
    makes the mean of six uncertain by 0.17; two and a half of that), 0.9..1.15 for its NIS,
    and under 1.4 with the fixed factor."""
    import buoyland.estimation.deck.kalman as dk

    rng = np.random.default_rng(1000)
    seas = [[(rng.uniform(0.0, 1.0), 2 * np.pi / rng.uniform(5.0, 15.0), rng.uniform(0, 2 * np.pi))
             for _ in range(3)] for _ in range(6)]  # fmt: skip
    chosen = np.array([_component_nees(c, i, 90.0) for i, c in enumerate(seas)])
    monkeypatch.setattr(dk, "DAMPING_SCALES", (0.4,))
    fixed = np.array([_component_nees(c, i, 90.0) for i, c in enumerate(seas)])
    assert 1.55 < chosen[:, 0].mean() < 2.45
    assert 0.9 < chosen[:, 1].mean() < 1.15
    assert fixed[:, 0].mean() < 1.4


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_the_component_filter_is_consistent_on_a_sea_it_was_not_tuned_on(seed: int) -> None:
    """The component Kalman filter (``deck_strategy = "components"``) on a JONSWAP sea of
    T_p 7 s (no parameter of it was chosen on this sea), H_s 1 m, 2 cm white noise, 300 s at
    10 Hz: ready after 30 s; then the mean NEES of height and rate one frame ahead (2 degrees
    of freedom, with their covariance) is 1.75-2.21 on four seeds and the mean NIS 1.01-1.11
    (measured); asserted within 1.0..3.0 and 0.85..1.15 (the spread between realisations, and
    the NIS's own sampling error of about 0.03 for 2700 correlated frames, widened about
    three times). Its rate error is 0.075-0.081 m/s RMS against the AR bank's 0.096-0.101
    (measured); asserted at least 10 % below the AR's."""
    from buoyland.config.schema import Sea
    from buoyland.estimation.deck.kalman import SpectralDeckBank
    from buoyland.estimation.deck.predict import ArDeckBank
    from buoyland.plant.sea import sea_components

    comps = sea_components(Sea(spectrum="jonswap", significant_height=1.0, peak_period=7.0,
                               seed=seed))  # fmt: skip
    t = np.arange(0.0, 300.0, 0.1)
    zt = sum(a * np.cos(w * t + ph) for a, w, ph in comps)
    vt = sum(-a * w * np.sin(w * t + ph) for a, w, ph in comps)
    meas = zt + np.random.default_rng(seed).normal(0.0, 0.02, t.size)
    bank, ar = SpectralDeckBank(1, 0.1, noise_std=0.02), ArDeckBank(1, 0.1, order=40)
    on = np.array([True])
    nees, nis, ev, ea = [], [], [], []
    for k in range(t.size - 1):
        bank.frame(on, on, meas[k : k + 1])
        ar.frame(on, on, meas[k : k + 1])
        assert bank.ready[0] == (k >= 299)
        if bank.ready[0]:
            e = np.array([bank.z[0] - zt[k + 1], bank.z_dot[0] - vt[k + 1]])
            cov = np.array([[bank.z_std[0] ** 2, bank.z_z_dot_cov[0]],
                            [bank.z_z_dot_cov[0], bank.z_dot_std[0] ** 2]])  # fmt: skip
            nees.append(float(e @ np.linalg.solve(cov, e)))
            ez_dot = e[1]
            nis.append(bank.nu[0] ** 2 / bank.s[0])
            ev.append(ez_dot)
            ea.append(ar.z_dot[0] - vt[k + 1])
    assert 1.0 < np.mean(nees) < 3.0
    assert 0.85 < np.nanmean(nis) < 1.15
    assert math.sqrt(np.mean(np.square(ev))) < 0.9 * math.sqrt(np.mean(np.square(ea)))
    mean, std = bank.estimate(0)
    fmean, fstd = bank.forecast(0, 20)
    assert fstd.shape == (20, 3) and np.all(np.diff(fstd[:, 0]) > -1e-12)  # bands widen
    assert np.all(std > 0) and np.all(np.isfinite(fmean))


def test_the_quiescent_probability_finds_the_lull_of_a_wave_group() -> None:
    """A wave group (0.5 m at 8 s and 0.5 m at 9 s: a 72 s beat), 2 cm noise, fed frame by
    frame to the component filter; every 0.5 s from 30 s to 194 s, the probability that the
    deck's rate stays under 0.3 m/s and its acceleration under 0.3 m/s^2 from 3 to 5 s ahead
    (:meth:`SpectralDeckBank.quiescent_probability`) against what the true deck then does.
    Measured: 0.74 on average over the 122 windows that are truly quiescent, 0.08 over the 206
    that are not; 0.98 for the window at the group's node (rate 0.05 m/s, acceleration
    0.06 m/s^2 at most), 2e-9 at its antinode (0.73 m/s); with the component filter's earlier
    fixed damping factor, 0.57, 0.16, 0.72 and 0.09. Asserted: the truly quiescent
    windows score at least twice the others on average, the node over 0.5, the antinode
    under 0.2 (the margins leave room for the noise realisation)."""
    from buoyland.estimation.deck.kalman import SpectralDeckBank

    w1, w2 = 2 * np.pi / 8, 2 * np.pi / 9
    t = np.arange(0.0, 200.0, 0.1)
    vt = -0.5 * w1 * np.sin(w1 * t) - 0.5 * w2 * np.sin(w2 * t + 1.0)
    at = -0.5 * w1**2 * np.cos(w1 * t) - 0.5 * w2**2 * np.cos(w2 * t + 1.0)
    meas = 0.5 * np.cos(w1 * t) + 0.5 * np.cos(w2 * t + 1.0)
    meas += np.random.default_rng(0).normal(0.0, 0.02, t.size)
    bank = SpectralDeckBank(1, 0.1, noise_std=0.02)
    on = np.array([True])
    p, quiet, worst = [], [], []
    for k in range(t.size - 60):
        bank.frame(on, on, meas[k : k + 1])
        if bank.ready[0] and k % 5 == 0:
            p.append(bank.quiescent_probability(0, 3.0, 5.0, 0.3, 0.3))
            win = slice(k + 31, k + 51)  # 3..5 s after the frame's successor
            quiet.append(bool((np.abs(vt[win]) < 0.3).all() and (np.abs(at[win]) < 0.3).all()))
            worst.append(np.abs(vt[win]).max() + np.abs(at[win]).max())
    p_, quiet_ = np.array(p), np.array(quiet)
    assert quiet_.sum() > 50 and (~quiet_).sum() > 50
    assert p_[quiet_].mean() > 2.0 * p_[~quiet_].mean()
    assert p_[int(np.argmin(worst))] > 0.5
    assert p_[int(np.argmax(worst))] < 0.2


def test_the_decimation_keeps_the_mean_and_the_sea() -> None:
    """``decimate_unbiased``: a record at 150 m comes out at 150 m to 1e-9 m (SciPy's default
    IIR decimation by 5 gives 148.28 m: DC gain 0.98855), and a 0.1 Hz swell of 1 m keeps its
    amplitude within 0.1 % (the FIR's pass band)."""
    from buoyland.field.deck_forecast import decimate_unbiased

    t = np.arange(0.0, 200.0, 0.02)
    np.testing.assert_allclose(decimate_unbiased(np.full(t.size, 150.0), 5), 150.0, atol=1e-9)
    swell = np.sin(2 * np.pi * 0.1 * t)
    d = decimate_unbiased(swell, 5)
    assert d.size == t[::5].size
    np.testing.assert_allclose(d, swell[::5], atol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["ar", "components"])
def test_heave_predict_has_no_bias_on_a_record_far_from_zero(model: str) -> None:
    """A JONSWAP deck (H_s 1 m, T_p 6 s) at 150 m, 2 cm noise, 50 Hz (a PX4 log's rate): the
    forecasts 2 s ahead, against the true deck at the record's own rate, have a mean error
    under 1 cm (measured -0.8 mm for the AR model; it was -1.72 m with SciPy's IIR decimation),
    and the scored rows are against the record as given, not its decimation."""
    from buoyland.field.deck_forecast import predict_record
    from buoyland.field.heave_records import HeaveRecord

    comps = sea_components(Sea(spectrum="jonswap", significant_height=1.0, peak_period=6.0,
                               seed=5))  # fmt: skip
    t = np.arange(0.0, 240.0, 0.02)
    zt = 150.0 + sum(a * np.cos(w * t + p) for a, w, p in comps)
    z = zt + np.random.default_rng(1).normal(0.0, 0.02, t.size)
    pred = predict_record(HeaveRecord(t, z, "synthetic", "z", "csv", None), 10.0, 2.0, 4.0,
                          120.0, 0.3, 1.0, 0.9, 0.02, model)  # fmt: skip
    assert pred.dt == pytest.approx(0.1)
    k = pred.rolling["index"]
    err = pred.rolling["z"] - zt[(k + 20) * 5]
    assert abs(float(np.mean(err))) < 0.01
    assert 140.0 < float(np.mean(pred.final.z)) < 160.0


def test_the_quiescent_probabilities_of_many_are_each_one_s() -> None:
    """The lull decision asks every holding vehicle's probability at once
    (:meth:`SpectralDeckBank.quiescent_probabilities`): for four vehicles on four seas, at
    several frames and windows of different lengths (some starting before the first slot),
    the same numbers to the bit as :meth:`~SpectralDeckBank.quiescent_probability` asked a
    vehicle at a time of a second bank fed the same frames."""
    from buoyland.estimation.deck.kalman import SpectralDeckBank

    n, dt = 4, 0.1
    t = np.arange(0.0, 120.0, dt)
    rng = np.random.default_rng(4)
    meas = np.stack([0.4 * np.cos(2 * np.pi / (7.0 + j) * t + j) for j in range(n)], axis=1)
    meas += rng.normal(0.0, 0.02, meas.shape)
    many, one = SpectralDeckBank(n, dt, noise_std=0.02), SpectralDeckBank(n, dt, noise_std=0.02)
    on = np.ones(n, dtype=bool)
    asked = 0
    for k in range(t.size):
        many.frame(on, on, meas[k])
        one.frame(on, on, meas[k])
        ks = np.flatnonzero(many.ready)
        if k % 7 or ks.size == 0:
            continue
        start = rng.uniform(-0.5, 4.0, ks.size)
        end = start + rng.uniform(0.0, 3.0, ks.size)
        got = many.quiescent_probabilities(ks, start, end, 0.3, 0.4)
        want = [one.quiescent_probability(int(v), float(a), float(b), 0.3, 0.4)
                for v, a, b in zip(ks, start, end, strict=True)]  # fmt: skip
        assert got.tolist() == want
        asked += ks.size
    assert asked > 100
    assert many.quiescent_probabilities(np.empty(0, np.int64), np.empty(0), np.empty(0),
                                        0.3, 0.4).shape == (0,)  # fmt: skip
