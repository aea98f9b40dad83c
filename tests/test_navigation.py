"""Sensors (Section 3-9) and the in-loop estimators (Appendix C, Section 6-3)."""

import math

import numpy as np
import pytest

import buoyland
from buoyland.config import Config, with_overrides
from buoyland.estimation.core import is_psd
from buoyland.estimation.navigation import Navigator, position_observability
from buoyland.plant.environment import hover_state
from buoyland.plant.layout import NX, pack_plant_params
from buoyland.sensors import CAM_VALID, SensorSuite, normal


def test_counter_rng_is_standard_normal_and_keyed():
    """Counter-based draws: mean 0, std 1 (to 3 standard errors over 200 000 draws), the same
    value for the same key whatever the order, and independent streams (|corr| < 0.01)."""
    a = np.array([normal(7, 3, 0, k) for k in range(200_000)])
    b = np.array([normal(7, 3, 1, k) for k in range(200_000)])
    se = 1 / math.sqrt(a.size)
    assert abs(a.mean()) < 3 * se and abs(a.std() - 1) < 3 * se * math.sqrt(2)
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.01
    assert normal(7, 3, 0, 12345) == a[12345]
    assert normal(8, 3, 0, 12345) != a[12345]


def _suite(cfg, n, seeds, x):
    s = SensorSuite(cfg, n, np.asarray(seeds))
    return s


def test_sensor_values_without_noise():
    """Noise-free sensors: the accelerometer reads the specific force plus its bias (at hover,
    -g along body z), the gyros the rates plus bias, the barometer -z (Eq. 3-44..3-49)."""
    cfg = with_overrides(Config(), {
        "sensors.accelerometer.noise_std": 0.0, "sensors.gyroscope.noise_std": 0.0,
        "sensors.magnetometer.noise_std": 0.0, "sensors.barometer.noise_std": 0.0,
    })  # fmt: skip
    x = hover_state(cfg, 0, 0, 20.0)[None].copy()
    x[0, 9] = 0.2
    p = pack_plant_params(cfg, 1)
    s = SensorSuite(cfg, 1, np.array([1]))
    s.measure(x, np.zeros((1, 4)), p, 0.0, 0, np.zeros((1, 6, NX)))
    assert s.imu[0, 2] == pytest.approx(-9.80659 + 0.01, abs=2e-3)
    assert s.imu[0, 3] == pytest.approx(0.2 + math.radians(0.001), rel=1e-9)
    assert s.baro[0] == pytest.approx(20.0)


def test_accelerometer_lever_arm_eq_3_41():
    """Eq. 3-41: an IMU 0.1 m forward of the centre of mass, body spinning at r = 2 rad/s: the
    centripetal term omega x (omega x D) adds -r^2 D_x = -0.4 m/s^2 along x."""
    base = {"sensors.accelerometer.noise_std": 0.0, "sensors.accelerometer.bias": 0.0}
    cfg0 = with_overrides(Config(), base)
    cfg1 = with_overrides(Config(), {**base, "sensors.imu_lever_x": 0.1})
    x = hover_state(cfg0, 0, 0, 20.0)[None].copy()
    x[0, 11] = 2.0
    p = pack_plant_params(cfg0, 1)
    out = []
    for cfg in (cfg0, cfg1):
        s = SensorSuite(cfg, 1, np.array([1]))
        s.measure(x, np.zeros((1, 4)), p, 0.0, 0, np.zeros((1, 6, NX)))
        out.append(s.imu[0, :3].copy())
    assert out[1][0] - out[0][0] == pytest.approx(-0.4, rel=1e-6)


def test_camera_field_of_view_rate_and_delay():
    """Eq. 3-50 camera: the target below is seen at 10 Hz, each measurement delivered 10 steps
    (0.1 s) later tagged with its time of validity; a target 30 deg off the nadir along body x
    (half FOV 30 deg) is just out of view beyond it."""
    cfg = Config()
    p = pack_plant_params(cfg, 2)
    x = np.vstack(
        [
            hover_state(cfg, 0, 0, 10.0),
            hover_state(cfg, -10.0 * math.tan(math.radians(31)), 0, 10.0),
        ]
    )
    s = SensorSuite(cfg, 2, np.array([1, 2]))
    delivered = []
    for k in range(25):
        s.measure(x, np.zeros((2, 4)), p, k * 0.01, k, np.zeros((2, 6, NX)))
        if s.camera_valid_step >= 0:
            delivered.append(
                (k, s.camera_valid_step, s.camera[0, CAM_VALID], s.camera[1, CAM_VALID])
            )
            assert s.camera[0, 2] == pytest.approx(10.0, abs=1e-9)  # straight below, 10 m
    assert delivered == [(10, 0, 1.0, 0.0), (20, 10, 1.0, 0.0)]


def test_noise_does_not_depend_on_the_batch():
    """A vehicle's sensor noise is keyed by its seed, index and step: the same in a batch of one
    and in a batch of three."""
    cfg = Config()
    x = np.tile(hover_state(cfg, 0, 0, 20.0), (3, 1))
    p = pack_plant_params(cfg, 3)
    s3 = SensorSuite(cfg, 3, np.array([5, 5, 5]))
    s1 = SensorSuite(cfg, 1, np.array([5]))
    s3.measure(x, np.zeros((3, 4)), p, 0.0, 4, np.zeros((3, 6, NX)))
    s1.measure(x[:1], np.zeros((1, 4)), p[:1], 0.0, 4, np.zeros((1, 6, NX)))
    np.testing.assert_array_equal(s3.imu[0], s1.imu[0])
    assert not np.array_equal(s3.imu[0], s3.imu[1])  # vehicles differ


@pytest.fixture(scope="module")
def ekf_runs():
    return {
        c: buoyland.simulate("preliminary", c, estimator="ekf", seed=3)
        for c in ("lin", "bks", "ibks")
    }


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["lin", "bks", "ibks"])
def test_controllers_fly_with_estimators_in_the_loop(ekf_runs, controller):
    """Issue requirement: backstepping and incremental backstepping fly the preliminary scenario
    stably with the estimators; here the linear controller does too (no retuning: the camera
    delay is handled at the time of validity). Horizontal error in hover under 0.2 m (the
    camera attitude compensation leaves a few centimetres), altitude within 2 cm."""
    f = ekf_runs[controller].summary["figures"]
    assert ekf_runs[controller].summary["outcome"] == "flying"
    assert f["horizontal_error_max_m"] < 0.2
    assert f["altitude_error_max_m"] < 0.02
    assert f["sink_rate_error_rel"] < 0.05


@pytest.mark.slow
def test_position_filter_errors_and_innovations(ekf_runs):
    """Table 6-2 territory: position errors of centimetres (std under 5 cm horizontally, 1 cm
    vertically with the 1 cm barometer), velocity errors under 5 cm/s; the innovations are
    zero-mean; the barometer's match their predicted covariance (NIS within the chi-square
    bounds); the camera's are smaller than predicted (a conservative R, docs/results.md)."""
    est = ekf_runs["bks"].summary["estimation"]
    e = est["errors"]
    assert e["x"]["std"] < 0.05 and e["y"]["std"] < 0.05 and e["z"]["std"] < 0.01
    for k in "uvw":
        assert e[k]["std"] < 0.05
    inn = est["innovations"]
    for name in ("camera_x", "camera_y", "barometer"):
        assert inn[name]["zero_mean"], name
    assert inn["barometer"]["consistent"]
    assert inn["camera_x"]["std"][0] < inn["camera_x"]["predicted_std_mean"][0]


def test_ekf_covariance_psd_at_every_step():
    """The navigator's covariance stays symmetric positive semi-definite at every step of a
    flight with camera updates and re-runs."""
    cfg = Config()
    x0 = hover_state(cfg, 0.5, 0.2, 8.0)[None]
    nav = Navigator(cfg, 1, np.array([9]), x0)
    p = pack_plant_params(cfg, 1)
    u = np.zeros((1, 4))
    work = np.zeros((1, 6, NX))
    seen_camera = 0
    for k in range(300):
        nav.estimate(k * 0.01, x0, u, p, work)
        seen_camera += np.isfinite(nav.log_row()[0, 0])
        assert is_psd(nav.covariance()[0], tol=1e-9)
    assert seen_camera >= 25


def test_position_filter_observability():
    """Appendix B on Eq. 6-60: with x, y and z measured all nine states (biases included) are
    observable; with the barometer alone only the vertical channel is (rank 3)."""
    att, rates = np.array([0.05, -0.03, 0.4]), np.array([0.01, 0.02, 0.0])
    assert position_observability(att, rates, (0, 1, 2)) == 9
    assert position_observability(np.zeros(3), np.zeros(3), (2,)) == 3


def test_camera_innovations_consistent_when_r_matches_the_camera():
    """With a 2 cm camera noise (Appendix A's camera is noise-free) and R matched to it, the
    camera innovations of the flight are zero-mean and consistent with their predicted variance
    (mean NIS inside the chi-square bounds for their effective sample count); the barometer's
    too. (With the default noise-free camera R must stay conservative, docs/results.md.)"""
    cfg = with_overrides(Config(), {
        "sensors.camera.noise_std": 0.02, "estimation.camera_attitude_error_deg": 0.0,
        "estimation.camera_noise_floor": 0.02,
    })  # fmt: skip
    r = buoyland.simulate("preliminary", "lin", config=cfg, estimator="ekf", seed=1)
    inn = r.summary["estimation"]["innovations"]
    for name in ("camera_x", "camera_y", "barometer"):
        assert inn[name]["zero_mean"], name
        assert inn[name]["consistent_effective"], (name, inn[name]["nis_mean"])


def test_sparse_covariance_propagation_is_the_dense_one():
    """Eq. 6-60 with Phi's block structure (issue 13): over 200 random states, attitudes,
    rates, specific forces and covariances (a random SPD P), the sparse products equal the
    dense 9 x 9 ones bit for bit (the terms left out are exact zeros; the issue asked for
    1e-9)."""
    from buoyland.estimation.navigation import (
        N_DT,
        N_G,
        N_QACC,
        N_QB,
        NNP,
        _predict,
        _predict_dense,
    )

    rng = np.random.default_rng(6)
    c = np.zeros(NNP)
    c[N_DT], c[N_G], c[N_QACC], c[N_QB] = 0.01, 9.81, 0.02, 1e-6
    for _ in range(200):
        x = rng.normal(0, 2, 9)
        a = rng.normal(0, 1, (9, 9))
        p = a @ a.T + 0.1 * np.eye(9)
        imu = rng.normal(0, 3, 6)
        att = rng.uniform(-0.6, 0.6, 3)
        out = []
        for fn in (_predict, _predict_dense):
            xs, ps = x.copy(), p.copy()
            fn(xs, ps, imu, att, c, np.zeros((9, 9)), np.zeros((2, 9, 9)))
            out.append((xs, ps))
        np.testing.assert_array_equal(out[0][0], out[1][0])
        np.testing.assert_array_equal(out[0][1], out[1][1])


def test_the_camera_tilt_states_propagate_and_update_as_their_model_says() -> None:
    """``camera_attitude_model = "states"`` (issue 15): two more states, the camera fix's tilt
    error in North and East, a Gauss-Markov pair of time constant tau and standard deviation
    sigma. (1) The sparse covariance step equals the dense one bit for bit with 11 states, as
    with 9. (2) Predicted alone for 20 tau, the pair's variance settles at sigma^2 (within
    1 %: the second-order transition's e^{-dt/tau} and the Euler noise differ by
    O(dt/tau) = 3e-4). (3) A fix through ``_tilt_update`` (H = e_j + h e_{9+j}) is the
    Kalman update of that H in Joseph form, to 1e-12 against NumPy."""
    from buoyland.estimation.navigation import (
        N_DT,
        N_G,
        N_NS,
        N_QACC,
        N_QB,
        N_TILT_Q,
        N_TILT_TAU,
        NNP,
        _predict,
        _predict_dense,
        _tilt_update,
    )

    rng = np.random.default_rng(7)
    tau, sigma = 30.0, np.radians(0.3)
    c = np.zeros(NNP)
    c[N_DT], c[N_G], c[N_QACC], c[N_QB] = 0.01, 9.81, 0.02, 1e-6
    c[N_NS], c[N_TILT_TAU], c[N_TILT_Q] = 11, tau, 2 * sigma**2 / tau
    for _ in range(50):
        x = rng.normal(0, 2, 11)
        a = rng.normal(0, 1, (11, 11))
        p = a @ a.T + 0.1 * np.eye(11)
        imu, att = rng.normal(0, 3, 6), rng.uniform(-0.6, 0.6, 3)
        out = []
        for fn in (_predict, _predict_dense):
            xs, ps = x.copy(), p.copy()
            fn(xs, ps, imu, att, c, np.zeros((11, 11)), np.zeros((2, 11, 11)))
            out.append((xs, ps))
        np.testing.assert_array_equal(out[0][0], out[1][0])
        np.testing.assert_array_equal(out[0][1], out[1][1])
    # (2) the pair alone: stationary at sigma^2
    x, p = np.zeros(11), np.zeros((11, 11))
    f, tmp = np.zeros((11, 11)), np.zeros((2, 11, 11))
    for _ in range(int(20 * tau / 0.01)):
        _predict(x, p, np.zeros(6), np.zeros(3), c, f, tmp)
    np.testing.assert_allclose([p[9, 9], p[10, 10]], [sigma**2] * 2, rtol=0.01)
    # (3) the update against NumPy's Kalman update with the same H
    a = rng.normal(0, 1, (11, 11))
    p = a @ a.T + 0.1 * np.eye(11)
    x = rng.normal(0, 1, 11)
    h_row = np.zeros(11)
    h_row[1], h_row[10] = 1.0, 5.0
    r, z = 4e-6, 0.7
    s = h_row @ p @ h_row + r
    k = p @ h_row / s
    x_ref = x + k * (z - h_row @ x)
    i_kh = np.eye(11) - np.outer(k, h_row)
    p_ref = i_kh @ p @ i_kh.T + r * np.outer(k, k)
    nu, s_out = _tilt_update(x, p, 1, 5.0, z, r, 11)
    assert s_out == pytest.approx(s, rel=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(p, p_ref, rtol=1e-10, atol=1e-12)
