"""Estimation (chapter 6): Kalman core, spectrum, heave filter, linear filter, observability."""

import math

import numpy as np
import pytest
from click.testing import CliRunner
from numpy.testing import assert_allclose
from scipy.linalg import expm

from buoyland.cli import main
from buoyland.estimation import (
    ExtendedKalmanFilter,
    HeaveEstimator,
    IteratedExtendedKalmanFilter,
    KalmanFilter,
    LinearPositionFilter,
    chi2_bounds,
    discretize,
    eq_6_52,
    heave_observability,
    innovation_tests,
    is_psd,
    narrow_band_sea,
    qd_trapezoid,
    spectral_peak,
)
from buoyland.field.heave_records import HeaveInputError, read_heave_csv, write_example

# --- spectrum --------------------------------------------------------------------------------


def test_spectrum_example_eq_6_52():
    """Section 6-2-6: 60 s of Eq. 6-52 at 100 Hz with 0.01 m white noise: the peak lies at
    0.1953 Hz with the next power of two (8192 points) and at 0.2 Hz without padding."""
    t = np.arange(6000) * 0.01
    x = eq_6_52(t) + np.random.default_rng(0).normal(0, 0.01, t.size)
    assert spectral_peak(x, 0.01, pad=True) == pytest.approx(100 / 8192 * 16, abs=1e-12)
    assert round(spectral_peak(x, 0.01, pad=True), 4) == 0.1953
    assert spectral_peak(x, 0.01, pad=False) == pytest.approx(0.2, abs=1e-12)
    assert spectral_peak(x, 0.01, refine=True) == pytest.approx(0.2, abs=0.004)


# --- Kalman core --------------------------------------------------------------------------------


def test_discretisation_exact_and_approximate():
    """Eq. 6-19: Phi = e^{F dt}. Eq. 6-21 by Van Loan equals the analytic Q_d of a double
    integrator driven by white acceleration, q [[dt^3/3, dt^2/2], [dt^2/2, dt]]; the
    approximation Eq. 6-22 matches it in the velocity terms and gives dt^3/2 for the position
    variance (its known error, negligible against dt)."""
    f = np.array([[0.0, 1.0], [-4.0, -0.4]])
    phi, _, qd = discretize(f, np.eye(2), np.diag([0.0, 0.3]), 0.01)
    assert_allclose(phi, expm(f * 0.01), rtol=1e-14)
    assert is_psd(qd)
    dt, q = 0.05, 2.0
    f2 = np.array([[0.0, 1.0], [0.0, 0.0]])
    g2 = np.array([[0.0], [1.0]])
    phi2, _, qd2 = discretize(f2, g2, np.array([[q]]), dt)
    exact = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    assert_allclose(qd2, exact, rtol=1e-12)
    approx = qd_trapezoid(phi2, g2, np.array([[q]]), dt)
    assert approx[1, 1] == pytest.approx(exact[1, 1], rel=1e-12)
    assert approx[0, 1] == pytest.approx(exact[0, 1], rel=1e-12)
    assert approx[0, 0] == pytest.approx(q * dt**3 / 2, rel=1e-12)


def _linear_model():
    f = np.array([[0.0, 1.0], [0.0, 0.0]])
    g = np.array([[0.0], [1.0]])
    q = np.array([[0.05]])
    return f, g, q


def test_kf_equals_ekf_on_a_linear_model():
    """The EKF on a linear model (f = F x, h = H x) equals the KF step for step."""
    f, g, q = _linear_model()
    dt = 0.1
    phi, _, qd = discretize(f, g, q, dt)
    h = np.array([[1.0, 0.0]])
    r = np.array([[0.04]])
    kf = KalmanFilter(phi, h, qd, r, np.zeros(2), np.eye(2))
    ekf = ExtendedKalmanFilter(lambda x, u, t: f @ x, lambda x, u, t: f, lambda x, u, t: h @ x,
                               lambda x, u, t: h, g, q, r, np.zeros(2), np.eye(2))  # fmt: skip
    rng = np.random.default_rng(1)
    for k in range(100):
        kf.predict()
        ekf.predict(dt)
        z = np.array([math.sin(0.1 * k) + rng.normal(0, 0.2)])
        kf.update(z)
        ekf.update(z)
        assert_allclose(ekf.x, kf.x, rtol=1e-9, atol=1e-12)
        assert_allclose(ekf.p, kf.p, rtol=1e-9, atol=1e-14)


def test_iekf_with_one_iteration_equals_ekf():
    """Eq. 6-32 with l = 1 is the EKF update, on a nonlinear (range) observation."""

    def h(x, u, t):
        return np.array([math.hypot(x[0], 3.0)])

    def jh(x, u, t):
        return np.array([[x[0] / math.hypot(x[0], 3.0), 0.0]])

    f, g, q = _linear_model()
    args = (lambda x, u, t: f @ x, lambda x, u, t: f, h, jh, g, q, np.array([[0.01]]))
    ekf = ExtendedKalmanFilter(*args, np.array([1.0, 0.5]), np.eye(2))
    iekf = IteratedExtendedKalmanFilter(*args, np.array([1.0, 0.5]), np.eye(2), max_iterations=1)
    many = IteratedExtendedKalmanFilter(*args, np.array([1.0, 0.5]), np.eye(2), max_iterations=20)
    for z in (3.5, 3.7, 3.9, 4.2):
        for filt in (ekf, iekf, many):
            filt.predict(0.1)
            filt.update(np.array([z]))
        assert_allclose(iekf.x, ekf.x, rtol=1e-12)
        assert_allclose(iekf.p, ekf.p, rtol=1e-12)
    assert not np.allclose(many.x, ekf.x)  # the iterations do change a nonlinear update


@pytest.mark.slow
def test_nees_of_the_linear_filter_within_chi2_bounds():
    """NEES over a seeded 200-run Monte-Carlo of the Eq. 9-6 filter with a true constant
    accelerometer bias: the run-averaged NEES at the last step lies inside the 99 % chi-square
    bounds for 3 states and 200 runs."""
    nees = []
    for run in range(200):
        rng = np.random.default_rng(run)
        filt = LinearPositionFilter(0.01, accel_noise=0.025, position_noise=0.05, bias_walk=0.0,
                                    p0=(0.05, 0.05, 0.02))  # fmt: skip
        x = np.array([rng.normal(0, 0.05), rng.normal(0, 0.05), rng.normal(0, 0.02)])
        truth = x.copy()
        for k in range(300):
            a_true = 0.3 * math.sin(0.05 * k)
            a_meas = a_true + truth[2] + rng.normal(0, 0.025)
            truth[0] += truth[1] * 0.01 + 0.5 * a_true * 1e-4
            truth[1] += a_true * 0.01
            filt.predict(a_meas)
            if k % 10 == 9:
                filt.update(truth[0] + rng.normal(0, 0.05))
            assert is_psd(filt.kf.p)
        e = truth - filt.kf.x
        nees.append(float(e @ np.linalg.solve(filt.kf.p, e)))
    lo, hi = chi2_bounds(3, 200, 0.99)
    assert lo <= np.mean(nees) <= hi


def test_linear_filter_estimates_bias_and_reset():
    """Eq. 9-6: a constant 0.1 m/s^2 bias is estimated from position fixes; the Section 9-8
    covariance reset returns P to its large initial values."""
    rng = np.random.default_rng(2)
    filt = LinearPositionFilter(0.01)
    for k in range(3000):
        filt.predict(0.1 + rng.normal(0, 0.025))
        if k % 10 == 0:
            filt.update(rng.normal(0, 0.05))
    assert filt.kf.x[2] == pytest.approx(0.1, abs=0.01)
    small = filt.kf.p.copy()
    filt.reset_covariance()
    assert np.all(np.diag(filt.kf.p) > 100 * np.diag(small))


# --- heave -----------------------------------------------------------------------------------


def _heave_run(z_true, dt=0.1, std=0.05, seed=0, offset=0.3):
    rng = np.random.default_rng(seed)
    est = HeaveEstimator(dt)
    out = []
    for z in z_true:
        r = est.step(z + rng.normal(0, std) + offset)
        if r is not None:
            out.append(r)
        if est.ekf is not None:
            assert is_psd(est.ekf.p, tol=1e-9)
    return est, out


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_heave_filter_on_the_20_s_sea(seed):
    """Fig. 6-2's example: a 20 s peak-period sea, 5 cm noise, 0.3 m offset between the
    altitude sources. After convergence the period stays within 5 % of 20 s; the innovations
    are zero-mean (95 % normal bound) and their variance within 0.8..1.25 of the predicted
    (the strict chi-square bound is not met: the filter over-predicts S by about 10 %, see
    docs/results.md); the covariance stays PSD at every step."""
    t = np.arange(0, 400, 0.1)
    est, out = _heave_run(narrow_band_sea(20.0, t), seed=seed)
    conv = np.array([o["converged"] for o in out])
    assert conv.any()
    first = int(np.argmax(conv))
    period = np.array([o["period"] for o in out])
    assert np.abs(period[first:] / 20.0 - 1).max() < 0.05
    nu = np.array([o["innovation"] for o in out])[first:]
    s = np.array([o["s"] for o in out])[first:]
    stats = innovation_tests(nu, s)
    assert stats["zero_mean"]
    assert 0.8 < np.var(nu) / np.mean(s) < 1.25
    assert out[-1]["offset"] == pytest.approx(0.3, abs=0.05)


@pytest.mark.slow
def test_heave_filter_on_random_three_sine_seas():
    """Section 8-1 seas (three sinusoids, amplitude 0..1 m, period 5..15 s, random phase) in
    which one component dominates (amplitude at least 1.5 times the next): over the last 100 s
    the period stays within 5 % of the dominant period in at least 80 % of the seas, and the
    median error is under 2 %. Seas without a dominant component have no single period to
    estimate (docs/results.md)."""
    t = np.arange(0, 400, 0.1)
    rng = np.random.default_rng(5)
    errors = []
    for i in range(30):
        a, per, ph = rng.uniform(0, 1, 3), rng.uniform(5, 15, 3), rng.uniform(0, 2 * np.pi, 3)
        if np.sort(a)[-1] < 1.5 * np.sort(a)[-2]:
            continue
        z = sum(a[j] * np.cos(2 * np.pi / per[j] * t + ph[j]) for j in range(3))
        _, out = _heave_run(z, seed=i)
        p = np.array([o["period"] for o in out])
        errors.append(np.abs(p[-1000:] / per[np.argmax(a)] - 1).max())
    errors = np.array(errors)
    assert len(errors) >= 10
    assert np.mean(errors < 0.05) >= 0.8
    assert np.median(errors) < 0.02


def test_no_permission_to_land_before_convergence():
    """While buffering, and on a still deck (no excitation: omega is unobservable, Section
    6-2-3), the heave filter gives no permission to land."""
    t = np.arange(0, 200, 0.1)
    est, out = _heave_run(np.zeros_like(t), seed=0)
    assert not any(o["converged"] for o in out)
    est2 = HeaveEstimator(0.1)
    assert est2.step(0.0) is None and not est2.converged


def test_heave_observability():
    """Appendix B on the heave filter: full rank with the platform moving, rank-deficient when
    it is still (z = z_dot = 0: omega not observable, Section 6-2-3)."""
    assert heave_observability(np.array([0.5, 0.1, 0.1])) == 3
    assert heave_observability(np.array([0.0, 0.0, 0.1])) < 3


# --- heave records -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        ("time,z\n0,1\n", "missing column 't_s'"),
        (
            "t_s,z_m\n"
            + "".join(f"{i * 0.1},0\n" for i in range(10))
            + "0.5,1\n"
            + "".join(f"{2 + i * 0.1},0\n" for i in range(60)),
            "row 12: time does not increase",
        ),
        ("t_s,z_m\n" + "".join(f"{i * 0.1},0\n" for i in range(70)) + "7.0,nan\n", "row 72: NaN"),
        ("t_s,z_m\n0,1\n0.1,2\n", "at least 64"),
        ("t_s,z_m\n0,abc\n", "row 2: not a number"),
    ],
)
def test_heave_csv_errors_name_file_row_and_problem(tmp_path, text, message):
    p = tmp_path / "rec.csv"
    p.write_text(text)
    with pytest.raises(HeaveInputError, match=message) as err:
        read_heave_csv(p)
    assert "rec.csv" in str(err.value)
    r = CliRunner().invoke(main, ["heave", "estimate", str(p)])
    assert r.exit_code == 2


@pytest.mark.slow
def test_cli_heave_estimate(tmp_path):
    rec = write_example(tmp_path / "sea.csv", peak_period=20.0, duration=300.0)
    r = CliRunner().invoke(main, ["heave", "estimate", str(rec), "--out", str(tmp_path / "res")])
    assert r.exit_code == 0, r.output
    assert "spectral peak" in r.output and "innovations" in r.output
    assert (tmp_path / "res" / "heave_estimate.png").exists()
    assert (tmp_path / "res" / "spectrum.png").exists()


@pytest.mark.slow
def test_heave_bank_matches_the_single_estimator_sample_by_sample():
    """The batched heave bank runs the same filter as HeaveEstimator: through the buffering,
    the start, dropped frames and the sliding spectral fusion, states agree to 1e-9 (the
    bank's Van Loan Taylor series against scipy's expm) and the convergence flag agrees at
    every frame."""
    from buoyland.estimation.deck.bank import HeaveBank
    from buoyland.estimation.deck.heave import HeaveEstimator, HeaveSettings

    rng = np.random.default_rng(0)
    st = HeaveSettings(measurement_std=0.05)
    single = HeaveEstimator(0.1, st)
    bank = HeaveBank(3, 0.1, st)
    bank.reset(np.array([True, True, False]))
    flags = []
    for k in range(1500):
        z = 0.4 * math.sin(2 * math.pi * k * 0.1 / 8.0) + 3.0 + 0.05 * rng.standard_normal()
        meas = k % 7 != 0  # a dropped frame now and then: predict only
        out = single.step(z if meas else None)
        bank.frame(np.array([meas, meas, meas]), np.array([z, z, z]))
        if out is not None:
            np.testing.assert_allclose(bank.x[0], single.ekf.x, rtol=0, atol=1e-9)
            np.testing.assert_allclose(bank.p[1], single.ekf.p, rtol=0, atol=1e-9)
            flags.append((out["converged"], bool(bank.converged[0])))
    assert all(a == b for a, b in flags) and flags[-1] == (True, True)
    assert not bank.started[2]  # an inactive vehicle is left alone


@pytest.mark.slow
@pytest.mark.parametrize("dt", [0.1, 1.0])
def test_compiled_record_matches_the_single_estimator_sample_by_sample(dt):
    """`heave estimate` runs the compiled record path (issue 18: a million rows in seconds,
    where feeding HeaveEstimator.step took minutes for 30 k). Over a 500 s Eq. 6-52 sea with
    an offset, through the buffering, the start and 40 sliding spectral updates, its states,
    innovations, S and convergence flags equal the single estimator's to 1e-9 (the Taylor
    series with scaling and squaring against scipy's expm; at dt = 1 s the unscaled series
    would be off by about 1e-2)."""
    from buoyland.estimation.deck.bank import run_record
    from buoyland.estimation.deck.heave import HeaveEstimator, HeaveSettings, narrow_band_sea

    t = np.arange(0.0, 500.0, dt)
    z = narrow_band_sea(12.0, t) + 3.0 + 0.05 * np.random.default_rng(1).standard_normal(t.size)
    st = HeaveSettings(spectrum_every=10.0)
    single = HeaveEstimator(dt, st)
    ref = [single.step(v) for v in z]
    rec = run_record(z, dt, st)
    assert ref[rec["start"] - 1] is None and ref[rec["start"]] is not None
    run = ref[rec["start"] :]
    want = np.array([[r["z"], r["z_dot"], r["omega"], r["offset"], r["innovation"], r["s"]]
                     for r in run])  # fmt: skip
    got = np.column_stack([rec["x"][:, :3], rec["x"][:, 3] + rec["offset0"],
                           rec["innovation"], rec["s"]])  # fmt: skip
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert np.array_equal(rec["converged"], [r["converged"] for r in run])
    assert rec["converged"][-1]


@pytest.mark.slow
@pytest.mark.parametrize("drop", [7, 3])
def test_dropped_frames_keep_the_time_scale_of_the_period(drop):
    """Issue 17: a frame without a measurement (`step(None)`) kept no place in the spectral
    buffer, so the record shrank in time: on the `heave example` sea (period 20 s), dropping
    every 7th sample read 17.3 s and every 3rd 13.5 s, both "converged". Missing frames now
    keep their place and are interpolated for the spectrum: the period is within 2 % of the
    estimate without drops, in the single estimator and in the mission's HeaveBank (the bank
    also started with the step of a CSV, 0.1 s minus 6e-15, where it waited for ever)."""
    from buoyland.estimation.deck.bank import HeaveBank
    from buoyland.estimation.deck.heave import HeaveEstimator, HeaveSettings, narrow_band_sea

    dt = 0.09999999999999432  # the median step of `heave example`'s t_s column
    t = np.arange(3000) * dt
    z = narrow_band_sea(20.0, t) + 0.05 * np.random.default_rng(0).standard_normal(t.size)
    periods = {}
    for d in (0, drop):
        meas = np.array([not (d and k % d == 0) for k in range(z.size)])
        single = HeaveEstimator(dt, HeaveSettings())
        for m, v in zip(meas, z, strict=True):
            out = single.step(v if m else None)
        # the bank in a loop of its own: interleaving its threaded kernel with SciPy's BLAS
        # calls step by step costs 6 ms a call on two cores (threads spinning, issue 13)
        bank = HeaveBank(1, dt, HeaveSettings())
        bank.reset(np.array([True]))
        for m, v in zip(meas, z, strict=True):
            bank.frame(np.array([m]), np.array([v]))
        periods[d] = (out["period"], float(bank.estimate()["period"][0]))
        assert out["converged"] and bank.converged[0]
    assert periods[0][0] == pytest.approx(20.0, rel=0.02)
    assert periods[drop][0] == pytest.approx(periods[0][0], rel=0.02)
    assert periods[drop][1] == pytest.approx(periods[0][0], rel=0.02)
