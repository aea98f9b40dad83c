"""Sensors (Section 3-9) and the in-loop estimators (Appendix C, Section 6-3)."""

import math

import numpy as np
import pytest
from numba import njit

import buoyland
from buoyland.config import Config, with_overrides
from buoyland.estimation import navigation as nav
from buoyland.estimation.core import is_psd
from buoyland.estimation.navigation import Navigator, position_observability
from buoyland.estimation.navigation_model import FilterModel
from buoyland.plant.layout import NX
from buoyland.plant.params import hover_state, pack_plant_params
from buoyland.sensors import CAM_VALID, SensorSuite, normal
from buoyland.sensors.models import SP_GPS_B
from helpers import step_estimator


@njit(cache=False)
def _predict_dense(
    x: np.ndarray,
    p: np.ndarray,
    imu: np.ndarray,
    att: np.ndarray,
    c: np.ndarray,
    f: np.ndarray,
    tmp: np.ndarray,
    mag: float = 0.0,
) -> tuple[float, float, float]:
    """The oracle of the sparse prediction: :func:`~buoyland.estimation.navigation._predict`
    with dense products over every state."""
    d = nav._propagate(x, imu, att, c, f, mag)
    dt = c[nav.N_DT]
    ns = nav._states(c)
    # Phi = I + F dt + (F dt)^2 / 2, into tmp[0]
    phi_m = tmp[0]
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += f[i, k] * f[k, j]
            phi_m[i, j] = (1.0 if i == j else 0.0) + f[i, j] * dt + 0.5 * acc * dt * dt
    # P = Phi P Phi^T + Q_d
    a = tmp[1]
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += phi_m[i, k] * p[k, j]
            a[i, j] = acc
    for i in range(ns):
        for j in range(ns):
            acc = 0.0
            for k in range(ns):
                acc += a[i, k] * phi_m[j, k]
            p[i, j] = acc
    nav._add_process_noise(p, c, x)
    return d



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


def test_gps_fixes_at_5_hz_from_their_streams():
    """The GPS (5 Hz, every 20th step at 100 Hz) is sampled on its own steps only and holds
    its fix between them; each fix is the position plus the vehicle's constant error plus
    ``gps_noise_std`` times the draw of stream 11 + axis at counter 16 k (the key the sensors
    hash once per vehicle is the one of :func:`normal`): the values to the bit."""
    cfg = Config()
    x = np.tile(hover_state(cfg, 3.0, -2.0, 20.0), (2, 1))
    p = pack_plant_params(cfg, 2)
    s = SensorSuite(cfg, 2, np.array([9, 4]), ids=np.array([7, 2]))
    assert s.gps_every == 20
    fixes = []
    for k in range(45):
        x[:, 0] += 0.01  # moving, so a held fix differs from a new one
        s.measure(x, np.zeros((2, 4)), p, k * 0.01, k, np.zeros((2, 6, NX)))
        fixes.append(s.gps.copy())
        assert s.gps_fresh == (k % 20 == 0)  # what the filter reads to fuse a fix
        if k % 20 == 0:
            for v, (seed, vid) in enumerate(((9, 7), (4, 2))):
                for i in range(3):
                    want = x[v, i] + s.params[v, SP_GPS_B + i] + cfg.sensors.gps_noise_std * (
                        normal(seed, vid, 11 + i, 16 * k))  # fmt: skip
                    assert s.gps[v, i] == want
    for k in range(45):
        np.testing.assert_array_equal(fixes[k], fixes[k - k % 20])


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
        step_estimator(nav, k * 0.01, x0, u, p, work)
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


def test_the_block_prediction_is_the_nine_state_one_to_the_bit():
    """``navigate_batch`` predicts the nine-state filters' covariances a block of vehicles at
    once, with the vehicles innermost (``_predict9_into``, ``_predict_block``). Over 45
    random filters (a block and a part block), half with the gyro's noise on the velocity,
    the states and covariances equal ``_predict9``'s one vehicle at a time bit for bit: the
    block sums each element's terms in the same order."""
    n, b = 45, nav.NAV_BLOCK
    rng = np.random.default_rng(11)
    c = np.zeros((n, nav.NNP))
    c[:, nav.N_DT], c[:, nav.N_G], c[:, nav.N_NS] = 0.01, 9.81, 9
    c[:, nav.N_QACC], c[:, nav.N_QACCZ], c[:, nav.N_QB] = 0.02, 0.01, 1e-6
    c[::2, nav.N_QGYRO] = np.radians(0.5) ** 2 * 0.01
    x = rng.normal(0, 2, (n, nav.NX_MAX))
    p = np.zeros((n, nav.NX_MAX, nav.NX_MAX))
    for k in range(n):
        a = rng.normal(0, 1, (9, 9))
        p[k, :9, :9] = a @ a.T + 0.1 * np.eye(9)
    imu = rng.normal(0, 3, (n, 6))
    att = rng.uniform(-0.6, 0.6, (n, 3))
    f, tmp = np.zeros((nav.NX_MAX, nav.NX_MAX)), np.zeros((2, nav.NX_MAX, nav.NX_MAX))
    x1, p1, d1 = x.copy(), p.copy(), np.zeros((n, 3))
    for k in range(n):
        d1[k] = nav._predict9(x1[k], p1[k], imu[k], att[k], c[k], f, tmp, 0.0)
    x2, p2, d2 = x.copy(), p.copy(), np.zeros((n, 3))
    phi, pb, ab = np.empty((6, 6, b)), np.empty((9, 9, b)), np.empty((9, 9, b))
    qv = np.empty((8, b))
    for lo in range(0, n, b):
        hi = min(n, lo + b)
        for k in range(lo, hi):
            d2[k] = nav._predict9_into(x2[k], p2[k], imu[k], att[k], nav._trig(att[k]), c[k], f,
                                       0.0, phi, pb, qv, k - lo)  # fmt: skip
        nav._predict_block(phi, pb, ab, qv, hi - lo)
        p2[lo:hi, :9, :9] = np.moveaxis(pb[:, :, : hi - lo], 2, 0)
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(d1, d2)
    np.testing.assert_array_equal(p1, p2)
    assert not np.array_equal(p1, p)  # the prediction moved them

def _error_state_row(ns: int) -> np.ndarray:
    """A parameter row of the error-state filter with ``ns`` states (11: the attitude-error
    pair; 13: the GPS's error pair too; 14: the heading error too), gyro noise 0.5 deg/s at
    100 Hz (Appendix A-1)."""
    from buoyland.estimation.navigation import (
        N_DT,
        N_G,
        N_NS,
        N_QACC,
        N_QACCZ,
        N_QB,
        N_TCF,
        N_TILT_Q,
        N_TPSI,
        NNP,
    )  # fmt: skip

    c = np.zeros(NNP)
    c[N_TPSI] = 2.0
    c[N_DT], c[N_G], c[N_QACC], c[N_QACCZ], c[N_QB] = 0.01, 9.81, 0.02, 0.01, 1e-6
    c[N_NS], c[N_TCF], c[N_TILT_Q] = ns, 30.0, np.radians(0.5) ** 2 * 0.01
    return c


@pytest.mark.parametrize("ns", [11, 13, 14])
def test_the_error_state_covariance_step_is_the_dense_one(ns: int) -> None:
    """With the attitude-error states (whose gravity and rotation terms reach F's rows 0..5)
    and the GPS's error states, the sparse covariance step still equals the dense one bit for
    bit (the terms it leaves out are exact zeros)."""
    from buoyland.estimation.navigation import _predict

    rng = np.random.default_rng(7)
    c = _error_state_row(ns)
    for _ in range(50):
        x = rng.normal(0, 2, ns)
        a = rng.normal(0, 1, (ns, ns))
        p = a @ a.T + 0.1 * np.eye(ns)
        imu, att = rng.normal(0, 3, 6), rng.uniform(-0.6, 0.6, 3)
        out = []
        for fn in (_predict, _predict_dense):
            xs, ps = x.copy(), p.copy()
            d = fn(xs, ps, imu, att, c, np.zeros((ns, ns)), np.zeros((2, ns, ns)), 0.4)
            out.append((xs, ps, d))
        np.testing.assert_array_equal(out[0][0], out[1][0])
        np.testing.assert_array_equal(out[0][1], out[1][1])
        assert out[0][2] == out[1][2]


def test_the_attitude_error_states_follow_the_complementary_filter() -> None:
    """``FilterModel.attitude_states``: the pair is the complementary
    filter's roll and pitch error (estimate minus truth). (1) Its mean moves by the filter's
    own correction toward the accelerometer's tilt, the term :func:`_attitude` adds (equal to
    1e-15: the same expression), and the true attitude does not. (2) Alone it is a random walk
    of the gyro noise: after K steps its variance is K (sigma_g dt)^2 (to 1e-12). (3) The
    accelerations: gravity through the estimate with the error states equals gravity
    through the true attitude (the estimate less the error) to second order in the error
    (1e-4 rad: g e^2 ~ 1e-7 m/s^2); and so does the position's rate, the body velocity
    turned with the true attitude."""
    from buoyland.estimation.navigation import (
        N_DT,
        N_G,
        N_NS,
        N_TCF,
        _attitude,
        _body_acceleration,
        _predict,
        _propagate,
    )  # fmt: skip

    c = _error_state_row(11)
    dt, g = c[N_DT], c[N_G]
    imu = np.array([0.4, -0.3, -9.7, 0.0, 0.0, 0.0])  # an accelerometer tilt, no rates
    att = np.array([0.05, -0.02, 0.3])
    x = np.zeros(11)
    x[9], x[10] = 2e-3, -1e-3
    _propagate(x, imu, att, c, np.zeros((11, 11)))
    a2, prev = att.copy(), np.zeros(4)
    _attitude(a2, prev, imu, att[2], c)  # zero rates and heading error: the correction alone
    assert x[9] - 2e-3 == pytest.approx(a2[0] - att[0], abs=1e-15)
    assert x[10] + 1e-3 == pytest.approx(a2[1] - att[1], abs=1e-15)
    assert a2[0] - att[0] == pytest.approx(
        dt * (math.atan2(0.3, 9.7) - 0.05) / c[N_TCF], rel=1e-12
    )  # fmt: skip
    # (2) the random walk
    p, x = np.zeros((11, 11)), np.zeros(11)
    level = np.array([0.0, 0.0, -g, 0.0, 0.0, 0.0])  # level, the accelerometer agrees
    for _ in range(3000):
        _predict(x, p, level, np.zeros(3), c, np.zeros((11, 11)), np.zeros((2, 11, 11)))
    sigma_step = np.radians(0.5) * dt
    np.testing.assert_allclose([p[9, 9], p[10, 10]], [3000 * sigma_step**2] * 2, rtol=1e-12)
    # (3) gravity and the rotation through the true attitude
    rng = np.random.default_rng(3)
    c9 = c.copy()
    c9[N_NS] = 9  # the reference filter, which uses the attitude it is given
    for _ in range(20):
        att = rng.uniform(-0.4, 0.4, 3)
        e = rng.normal(0, 1e-4, 2)
        imu = rng.normal(0, 2, 6)
        x11 = rng.normal(0, 1, 11)
        x11[6:9] = rng.normal(0, 0.05, 3)
        x11[9:11] = e
        true_att = att - np.array([e[0], e[1], 0.0])
        ref = _body_acceleration(x11[:9].copy(), imu, true_att, c9)
        got = _body_acceleration(x11, imu, att, c)
        np.testing.assert_allclose(got, ref, atol=2e-6)
        x_ref, x_got = x11[:9].copy(), x11.copy()
        _propagate(x_ref, imu, true_att, c9, np.zeros((9, 9)))
        f = np.zeros((11, 11))
        _propagate(x_got, imu, att, c, f)
        np.testing.assert_allclose(x_got[:3], x_ref[:3], atol=dt * 2e-6)
        # F's error columns are the rates' derivatives (central differences, 1e-6)
        for j in (9, 10):
            hi, lo = x11.copy(), x11.copy()
            hi[j] += 1e-5
            lo[j] -= 1e-5
            dv = (np.array(_body_acceleration(hi, imu, att, c))
                  - np.array(_body_acceleration(lo, imu, att, c))) / 2e-5  # fmt: skip
            np.testing.assert_allclose(f[3:6, j], dv, atol=1e-6)
            x_hi, x_lo = hi.copy(), lo.copy()
            hi[3:6] = lo[3:6] = x11[3:6]
            _propagate(x_hi, imu, att, c, np.zeros((11, 11)))
            _propagate(x_lo, imu, att, c, np.zeros((11, 11)))
            # the position's rate over the step, less its O(dt) share through the velocity
            rate = (x_hi[:3] - x_lo[:3]) / 2e-5 / dt - 0.5 * dt * (f[:3, 3:6] @ dv)
            np.testing.assert_allclose(f[:3, j], rate, atol=1e-4)


def _kalman(
    x: np.ndarray, p: np.ndarray, h_row: np.ndarray, z: float, r: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """NumPy's Kalman update of one scalar measurement ``z = h_row x + v``, ``v ~ N(0, r)``,
    in Joseph form: the reference the compiled updates are tested against."""
    s = h_row @ p @ h_row + r
    k = p @ h_row / s
    i_kh = np.eye(len(x)) - np.outer(k, h_row)
    return x + k * (z - h_row @ x), i_kh @ p @ i_kh.T + r * np.outer(k, k), s


def test_a_camera_fix_under_the_error_states_is_eq_5_13_linearised() -> None:
    """(1) The fix's sensitivity to the attitude error (:func:`_fix_sensitivity`) is the
    derivative of Eq. 5-13, ``target - T^BN(a) b``, against central differences (1e-8;
    the differences' own error is ~1e-10). (2) A fix through ``_tilt_update`` (H = e_j +
    a9 e_9 + a10 e_10) is the Kalman update of that H in Joseph form, to 1e-12 against NumPy;
    so is a GPS fix with the GPS error states (H = e_0 + e_11), and the pair NIS of each is
    ``nu^T S^-1 nu`` with ``S = H P H^T + r I``."""
    from buoyland.estimation.navigation import (
        _fix_sensitivity,
        _gps_pair_nis,
        _gps_update,
        _tilt_pair_nis,
        _tilt_update,
    )  # fmt: skip

    def tbn(a: np.ndarray) -> np.ndarray:
        cf, sf, ct, st = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1])
        cp, sp = np.cos(a[2]), np.sin(a[2])
        return np.array([
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ])  # fmt: skip

    rng = np.random.default_rng(11)
    for _ in range(10):
        a = np.array([*rng.uniform(-0.5, 0.5, 2), rng.uniform(-3, 3)])
        b = rng.normal(0, 3, 3)
        cols = []
        for k in (0, 1):
            da = np.zeros(3)
            da[k] = 1e-6
            cols.append(-(tbn(a + da) @ b - tbn(a - da) @ b)[:2] / 2e-6)
        n9, n10, e9, e10 = _fix_sensitivity(a, *b)
        np.testing.assert_allclose([n9, e9], cols[0], atol=1e-8)
        np.testing.assert_allclose([n10, e10], cols[1], atol=1e-8)

    a_ = rng.normal(0, 1, (13, 13))
    p = a_ @ a_.T + 0.1 * np.eye(13)
    x = rng.normal(0, 1, 13)
    r, z = 4e-6, 0.7
    h_row = np.zeros(13)
    h_row[1], h_row[9], h_row[10] = 1.0, 4.8, -0.3
    x_ref, p_ref, s_ref = _kalman(x, p, h_row, z, r)
    xs, ps = x.copy(), p.copy()
    _, s_out = _tilt_update(xs, ps, 1, 4.8, -0.3, z, r, 13, np.zeros((2, 14)))
    assert s_out == pytest.approx(s_ref, rel=1e-12)
    np.testing.assert_allclose(xs, x_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ps, p_ref, rtol=1e-10, atol=1e-12)
    h_row = np.zeros(13)
    h_row[0], h_row[11] = 1.0, 1.0
    x_ref, p_ref, _ = _kalman(x, p, h_row, z, 0.25)
    xs, ps = x.copy(), p.copy()
    _gps_update(xs, ps, 0, z, 0.25, 13, np.zeros((2, 14)))
    np.testing.assert_allclose(xs, x_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ps, p_ref, rtol=1e-10, atol=1e-12)
    # the pair NIS of a fix and of a GPS pair
    nu = np.array([0.03, -0.02])
    hc = np.zeros((2, 13))
    hc[0, [0, 9, 10]] = 1.0, 0.2, -4.9
    hc[1, [1, 9, 10]] = 1.0, 5.1, 0.1
    s2 = hc @ p @ hc.T + r * np.eye(2)
    nis = _tilt_pair_nis(p, 0.2, -4.9, 5.1, 0.1, nu[0], nu[1], r)
    assert nis == pytest.approx(nu @ np.linalg.solve(s2, nu), rel=1e-10)
    hg = np.zeros((2, 13))
    hg[0, [0, 11]] = 1.0
    hg[1, [1, 12]] = 1.0
    s2 = hg @ p @ hg.T + 0.25 * np.eye(2)
    assert _gps_pair_nis(p, nu[0], nu[1], 0.25, 13) == pytest.approx(
        nu @ np.linalg.solve(s2, nu), rel=1e-10
    )  # fmt: skip


def test_the_heading_error_state() -> None:
    """``FilterModel.heading_state``, the complementary filter's heading error
    (estimate minus truth) as state 13. (1) Its mean moves by that filter's correction toward
    the magnetometer, the term :func:`_attitude` adds (1e-15), and alone it is the yaw
    gyro's random walk (1e-12). (2) The position's rate is the body velocity turned with the
    true heading (the estimate less the error), to second order in the error, and F's column
    13 is its derivative (central differences). (3) A camera fix's sensitivity to it is the
    derivative of Eq. 5-13 in the heading, ``(r_East, -r_North)``; the fix update with that
    column and the magnetometer's update (H = -e_13, the wrapped heading difference) are the
    Kalman updates of their H in Joseph form, to 1e-12 against NumPy, and the pair NIS is
    ``nu^T S^-1 nu``."""
    from buoyland.estimation.navigation import (
        N_DT,
        N_NS,
        N_TPSI,
        _attitude,
        _heading_update,
        _predict,
        _propagate,
        _tilt_pair_nis,
        _tilt_update,
    )  # fmt: skip

    c = _error_state_row(14)
    dt = c[N_DT]
    # (1) the CF's yaw correction; zero rates, the accelerometer level
    imu = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
    att, mag = np.array([0.0, 0.0, 3.1]), -3.1  # across the wrap: the difference is 0.083
    x = np.zeros(14)
    x[13] = 1e-3
    _propagate(x, imu, att, c, np.zeros((14, 14)), mag)
    a2 = att.copy()
    _attitude(a2, np.zeros(4), imu, mag, c)
    turn = (a2[2] - att[2] + np.pi) % (2 * np.pi) - np.pi
    assert x[13] - 1e-3 == pytest.approx(turn, abs=1e-15)
    assert turn == pytest.approx(dt * (2 * np.pi - 6.2) / c[N_TPSI], rel=1e-9)
    p, x = np.zeros((14, 14)), np.zeros(14)
    for _ in range(2000):
        _predict(x, p, imu, np.zeros(3), c, np.zeros((14, 14)), np.zeros((2, 14, 14)), 0.0)
    assert p[13, 13] == pytest.approx(2000 * (np.radians(0.5) * dt) ** 2, rel=1e-12)
    # (2) the position's rate through the true heading, and F's column 13
    rng = np.random.default_rng(5)
    c13 = c.copy()
    c13[N_NS] = 13
    for _ in range(20):
        att = rng.uniform(-0.4, 0.4, 3)
        imu = rng.normal(0, 2, 6)
        x14 = rng.normal(0, 1, 14)
        x14[9:11] = 0.0
        x14[13] = rng.normal(0, 1e-4)
        x_ref, x_got = x14[:13].copy(), x14.copy()
        _propagate(x_ref, imu, att - np.array([0.0, 0.0, x14[13]]), c13, np.zeros((13, 13)))
        f = np.zeros((14, 14))
        _propagate(x_got, imu, att, c, f, att[2])
        np.testing.assert_allclose(x_got[:3], x_ref[:3], atol=dt * 1e-6)
        hi, lo = x14.copy(), x14.copy()
        hi[13] += 1e-5
        lo[13] -= 1e-5
        _propagate(hi, imu, att, c, np.zeros((14, 14)), att[2])
        _propagate(lo, imu, att, c, np.zeros((14, 14)), att[2])
        np.testing.assert_allclose(f[:3, 13], (hi[:3] - lo[:3]) / 2e-5 / dt, atol=1e-6)
    # (3) the fix's heading column against Eq. 5-13, and the two updates
    a = np.array([0.1, -0.2, 1.0])
    b = np.array([2.0, -1.5, 8.0])

    def fix(psi_err: float) -> np.ndarray:  # target - T^BN(a - e) b, its North-East part
        cf, sf, ct, st = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1])
        cp, sp = np.cos(a[2] - psi_err), np.sin(a[2] - psi_err)
        t = np.array([[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
                      [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf]])  # fmt: skip
        return -(t @ b)

    r_ned = -fix(0.0)
    # the fix taken with the estimate errs by -dT/dpsi b e: its derivative in the truth's
    # heading error e, as the EKF's H column has it (fix = position + H_13 e)
    col = -(fix(1e-6) - fix(-1e-6)) / 2e-6
    np.testing.assert_allclose(col, [r_ned[1], -r_ned[0]], atol=1e-8)

    a_ = rng.normal(0, 1, (14, 14))
    p = a_ @ a_.T + 0.1 * np.eye(14)
    x = rng.normal(0, 1, 14)
    h_row = np.zeros(14)
    h_row[0], h_row[9], h_row[10], h_row[13] = 1.0, 0.3, -4.1, r_ned[1]
    x_ref, p_ref, s_ref = _kalman(x, p, h_row, 0.6, 4e-6)
    xs, ps = x.copy(), p.copy()
    _, s_out = _tilt_update(xs, ps, 0, 0.3, -4.1, 0.6, 4e-6, 14, np.zeros((2, 14)), r_ned[1])
    assert s_out == pytest.approx(s_ref, rel=1e-12)
    np.testing.assert_allclose(xs, x_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ps, p_ref, rtol=1e-10, atol=1e-12)
    h_row = np.zeros(14)
    h_row[13] = -1.0
    r_mag = np.radians(0.1) ** 2
    x_ref, p_ref, _ = _kalman(x, p, h_row, 0.002, r_mag)  # z: the wrapped mag - psi
    xs, ps = x.copy(), p.copy()
    _heading_update(xs, ps, -np.pi + 0.001, np.pi - 0.001, r_mag, 14, np.zeros((2, 14)))
    np.testing.assert_allclose(xs, x_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ps, p_ref, rtol=1e-10, atol=1e-12)
    nu = np.array([0.03, -0.02])
    hc = np.zeros((2, 14))
    hc[0, [0, 9, 10, 13]] = 1.0, 0.2, -4.9, r_ned[1]
    hc[1, [1, 9, 10, 13]] = 1.0, 5.1, 0.1, -r_ned[0]
    s2 = hc @ p @ hc.T + 4e-6 * np.eye(2)
    nis = _tilt_pair_nis(p, 0.2, -4.9, 5.1, 0.1, nu[0], nu[1], 4e-6, r_ned[1], -r_ned[0])
    assert nis == pytest.approx(nu @ np.linalg.solve(s2, nu), rel=1e-10)


def test_trapezoid_integration_of_the_accelerometer() -> None:
    """``FilterModel.accel_trapezoid``: a step predicted with the rate of its
    start held, then corrected at the next sample, moves the velocity by the trapezoid rule,
    ``dt (d_k + d_k+1) / 2``: exact for an accelerometer ramp (to 1e-15); a constant reading
    is left as it was."""
    from buoyland.estimation.navigation import _body_acceleration, _predict, _trapezoid

    c = _error_state_row(11)
    x = np.zeros(11)
    x[3:6] = 0.2, -0.1, 0.05
    att = np.zeros(3)
    imu0 = np.array([0.10, 0.0, -9.81, 0.0, 0.0, 0.0])
    imu1 = np.array([0.13, -0.02, -9.70, 0.0, 0.0, 0.0])  # a ramp over the step
    d0 = np.array(_body_acceleration(x, imu0, att, c))
    p = np.eye(11) * 1e-4
    held = _predict(x, p, imu0, att, c, np.zeros((11, 11)), np.zeros((2, 11, 11)))
    np.testing.assert_array_equal(held, d0)
    v_held = x[3:6].copy()
    _trapezoid(x, imu1, att, c, np.array(held))
    d1 = np.array(_body_acceleration(x, imu1, att, c))
    np.testing.assert_allclose(x[3:6], np.array([0.2, -0.1, 0.05]) + 0.01 * (d0 + d1) / 2,
                               atol=1e-15)  # fmt: skip
    before = x.copy()
    _trapezoid(x, imu1, att, c, d1)  # the same reading again: nothing to correct
    np.testing.assert_array_equal(x, before)
    assert not np.allclose(v_held, x[3:6])


def test_the_gps_error_states_need_the_attitude_error_states() -> None:
    """The GPS's error states sit after the attitude-error pair: asked for alone they are
    refused, naming the part; the heading state sits after the GPS's pair."""
    with pytest.raises(ValueError, match="gps_states needs attitude_states"):
        FilterModel(gps_states=True)
    cfg = Config()
    model = FilterModel(attitude_states=True, gps_states=True)
    nav = Navigator(cfg, 2, np.array([1, 2]), np.zeros((2, NX)), model=model)
    assert nav.covariance().shape == (2, 13, 13)
    assert nav.covariance()[0, 11, 11] == pytest.approx(cfg.sensors.gps_bias_std**2)
    with pytest.raises(ValueError, match="heading_state needs gps_states"):
        FilterModel(attitude_states=True, heading_state=True)
    model = FilterModel(attitude_states=True, gps_states=True, heading_state=True)
    nav = Navigator(cfg, 2, np.array([1, 2]), np.zeros((2, NX)), model=model)
    assert nav.covariance().shape == (2, 14, 14)
    assert nav.covariance()[0, 13, 13] == pytest.approx(np.radians(0.05) ** 2)


def test_the_shipped_consistent_tuning_loads_and_runs_the_error_state_filter() -> None:
    """``docs/configs/consistent-ekf.toml`` (the tuning of docs/results.md's consistency
    table) is a valid parameter file that runs 14 states with the trapezoid rule, its filters
    started at an error drawn from their initial covariance, the gyro noise in the velocity,
    no extra acceleration noise and the complementary filter's rates by the trapezoid, in
    the thesis's loop (100 Hz, Appendix A-1's sensors)."""
    from pathlib import Path

    from buoyland.config import load_config
    from buoyland.estimation.navigation import N_CFTRAP, N_DT, N_QACC, N_QGYRO, N_TRAP

    path = Path(__file__).parents[2] / "docs" / "configs" / "consistent-ekf.toml"
    cfg = load_config(path)
    nav = Navigator(cfg, 1, np.array([3]), np.zeros((1, NX)))
    assert nav.n_states == 14 and nav.params[0, N_TRAP] == 1.0
    assert cfg.estimation.initial_error == "drawn"
    assert cfg.estimation.initial_position_std == 0.1
    assert nav.params[0, N_DT] == 0.01 and nav.params[0, N_CFTRAP] == 1.0
    assert cfg.sensors == Config().sensors and cfg.simulation == Config().simulation
    # the accelerometer's noise alone, and the gyro's through -omega x v
    assert nav.params[0, N_QACC] == pytest.approx(cfg.sensors.accelerometer.noise_std**2 * 0.01)
    assert nav.params[0, N_QGYRO] == pytest.approx(cfg.sensors.gyroscope.noise_std**2 * 0.01)


@pytest.mark.parametrize("heading", ["none", "state"])
def test_the_gps_gate_takes_the_estimated_gps_error_away(heading: str) -> None:
    """With the GPS's error states (13 states, and 14 with the heading error), the gate tests
    the GPS pair's innovation less the estimated GPS error: a vehicle whose filter holds that
    error (3 m North, -2 m East, known to 1 cm) and receives a fix 3 m and -2 m off its
    position estimate is not rejected (the 14-state filter's gate once left the error in,
    and rejected it), and its position does not move by more than the fix's noise."""
    from buoyland.estimation.navigation import NP_MAX, NX_MAX, O_P, O_X, navigate_batch

    cfg = Config()
    model = FilterModel(attitude_states=True, gps_states=True, heading_state=heading == "state")
    x0 = np.zeros((1, NX))
    x0[0, 2] = -10.0
    nav = Navigator(cfg, 1, np.array([1]), x0, model=model)
    nav.set_gps(np.array([True]))
    st = nav.state[0]
    st[O_X + 11], st[O_X + 12] = 3.0, -2.0
    p = st[O_P : O_P + NP_MAX].reshape(NX_MAX, NX_MAX)
    p[11, 11] = p[12, 12] = 1e-4
    imu = np.array([[0.0, 0.0, -9.80665, 0.0, 0.0, 0.0]])
    gps = np.array([[3.0, -2.0, -10.0]])
    lag = int(nav.horizon_lag()[0])  # the filter's horizon reaches the first fix then
    for k in range(lag + 5):
        navigate_batch(nav.state, nav.history, nav.params, imu, np.zeros(1), np.array([10.0]),
                       np.zeros((1, 4)), np.array([-1]), k, gps, True, nav.xh, nav.work,
                       np.array([True]))  # fmt: skip
    assert nav.rejections()[0, 1] == 0
    assert abs(nav.xh[0, 0]) < 0.05 and abs(nav.xh[0, 1]) < 0.05
    # the five fixes were taken: the covariance of North shrank from its initial 0.1 m
    assert nav.covariance()[0, 0, 0] < 0.5 * cfg.estimation.initial_position_std**2


@pytest.mark.parametrize("filt", ["thesis", "error-state"])
def test_the_delayed_horizon_is_the_undelayed_filter_later(filt: str) -> None:
    """The EKF on a delayed horizon (module doc) is the same filter as one without delay, fed
    each camera fix at its time of validity, only ``D`` steps later: with the same
    measurements of a hover (the IMU, the barometer, GPS fixes at 5 Hz and camera fixes at 10
    Hz, each with its sensor's noise), the horizon's state and covariance after step ``k + D``
    are those of the undelayed filter after step ``k``, bit for bit, and so are the gate
    counts; one covariance prediction a step in both. Its output predictor carries the
    horizon to now in one state propagation a step: against the horizon's state carried
    through the ``D`` recorded steps by the filter's own propagation (what a replay gives),
    within 1 cm and 3 mm/s once the first second's corrections are in. The output moves by a
    correction at once, where a replay would carry it through the ``D`` steps, so it misses
    about the correction's rate times ``D dt``: a fix's velocity correction (here up to 8
    cm/s, the undelayed filter's jumps) times 0.1 s is 8 mm of position, and its bias
    correction (up to 0.02 m/s^2) times 0.1 s is 2 mm/s of velocity (measured: 6 mm and 2
    mm/s at most)."""
    from buoyland.estimation.navigation import (
        H_ATT,
        H_IMU,
        N_DELAY,
        NX_MAX,
        O_XO,
        _propagate_output,
        navigate_batch,
    )
    from buoyland.estimation.navigation_model import FILTERS

    cfg = Config()
    sen = cfg.sensors
    x0 = np.zeros((1, NX))
    x0[0, 2] = -10.0
    lag, steps = 10, 400
    navs = [Navigator(cfg, 1, np.array([1]), x0, model=FILTERS[filt]) for _ in range(2)]
    navs[0].params[:, N_DELAY] = 0.0
    navs[1].params[:, N_DELAY] = lag
    for n in navs:
        n.set_gps(np.array([True]))
        n.set_target(np.array([0.2]), np.array([-0.1]))  # seen straight down from (0, 0)
    rng = np.random.default_rng(3)
    size = steps + lag
    imu = np.zeros((size, 1, 6))
    imu[:, 0, :3] = [0.0, 0.0, -9.80665] + sen.accelerometer.noise_std * rng.standard_normal(
        (size, 3))
    imu[:, 0, 3:] = sen.gyroscope.noise_std * rng.standard_normal((size, 3))
    baro = 10.0 + sen.barometer.noise_std * rng.standard_normal(size)
    gps = sen.gps_noise_std * rng.standard_normal((size, 1, 3))
    mag = np.zeros((size, 1))
    cams = np.zeros((size, 1, 4))
    cams[:, 0, :3] = [0.2, -0.1, 10.0] + 0.02 * rng.standard_normal((size, 3))
    cams[:, 0, CAM_VALID] = 1.0
    held = {}
    for k in range(size):
        for n, d in zip(navs, (0, lag), strict=True):
            valid = k - d  # the frame taken at ``valid`` arrives now
            frame = valid >= 0 and valid % 10 == 0
            cam = cams[valid] if frame else np.zeros((1, 4))
            navigate_batch(n.state, n.history, n.params, imu[k], mag[k], baro[k:k + 1], cam,
                           np.array([valid if frame else -1]), k, gps[k], k % 20 == 0, n.xh,
                           n.work, np.array([True]))  # fmt: skip
        held[k] = (navs[0].horizon_state().copy(), navs[0].covariance().copy(),
                   navs[0].xh.copy(), navs[0].rejections())  # fmt: skip
        if k >= lag:
            x_then, p_then, _, rej = held[k - lag]
            assert np.array_equal(navs[1].horizon_state(), x_then), k
            assert np.array_equal(navs[1].covariance(), p_then), k
            assert np.array_equal(navs[1].rejections(), rej), k
        if k >= 100:  # the replay: from the horizon's next step to the next step's
            hist, c = navs[1].history[0], navs[1].params[0]
            x = navs[1].horizon_state()[0].copy()
            for i in range(k - lag + 1, k + 1):
                rec = hist[i % hist.shape[0]]
                _propagate_output(x, rec[H_IMU : H_IMU + 6].copy(), rec[H_ATT : H_ATT + 3].copy(),
                                  c, np.zeros((NX_MAX, NX_MAX)), 0.0)  # fmt: skip
            out = navs[1].state[0, O_XO : O_XO + 6]  # the output's prediction for t_k+1
            assert np.abs(out[:3] - x[:3]).max() < 0.01, k
            assert np.abs(out[3:6] - x[3:6]).max() < 3e-3, k
    assert navs[0].rejections().sum() < 0.05 * size  # the measurements were fused
    assert navs[0].covariance()[0, 0, 0] < 0.1 * cfg.estimation.initial_position_std**2


def test_drawn_initial_errors_follow_the_initial_covariance() -> None:
    """``estimation.initial_error = "drawn"``: over 4000 vehicles the filters' initial errors
    have the standard deviations of the EKF's initial covariance (position 0.1 m, velocity
    0.05 m/s, accelerometer biases 0.05 m/s^2 about the sensor's true 0.01, the complementary
    filter's roll, pitch and heading 0.05 deg), to 5 % (the sample standard deviation's own
    is 1.1 % at this count: 4.5 of them), with means within 4 standard errors of zero (of
    the true bias); the error states start at their prior mean, zero. A vehicle draws the same
    error alone as in a batch (its seed and vehicle number), and ``"none"`` starts every
    filter at the truth."""
    from buoyland.estimation.navigation import O_ATT, O_X

    n = 4000
    cfg = with_overrides(Config(), {
        "estimation.filter": "error-state", "estimation.initial_error": "drawn",
        "estimation.initial_position_std": 0.1, "estimation.initial_velocity_std": 0.05,
    })  # fmt: skip
    x0 = np.zeros((n, NX))
    x0[:, 2], x0[:, 3], x0[:, 8] = -10.0, 1.0, 0.3
    nav = Navigator(cfg, n, np.arange(n) + 100, x0)
    x, att = nav.state[:, O_X : O_X + 14], nav.state[:, O_ATT : O_ATT + 3]
    errors = np.column_stack([x[:, :6] - x0[:, :6], x[:, 6:9] - 0.01, att - x0[:, 6:9]])
    expected = np.array([0.1] * 3 + [0.05] * 3 + [0.05] * 3 + [math.radians(0.05)] * 3)
    np.testing.assert_allclose(errors.std(axis=0), expected, rtol=0.05)
    assert np.all(np.abs(errors.mean(axis=0)) < 4 * expected / math.sqrt(n))
    assert np.all(x[:, 9:14] == 0.0)
    alone = Navigator(cfg, 1, np.array([100 + 17]), x0[17:18], ids=np.array([17]))
    np.testing.assert_array_equal(alone.state[0], nav.state[17])
    plain = Navigator(with_overrides(cfg, {"estimation.initial_error": "none"}), n,
                      np.arange(n) + 100, x0)  # fmt: skip
    assert np.all(plain.state[:, O_X : O_X + 6] == x0[:, :6])
    assert np.all(plain.state[:, O_X + 6 : O_X + 9] == 0.0)
    assert np.all(plain.state[:, O_ATT : O_ATT + 3] == x0[:, 6:9])


def test_the_level_fix_linearisation() -> None:
    """``FilterModel.level_fix``: the fix's sensitivities are those of
    :func:`_fix_sensitivity` at the level attitude with the estimated heading, exactly; at zero
    heading the North fix's roll term and the East fix's pitch term are zero and the direct
    ones are the target's depth below the camera (-b_z for the North fix's pitch, +b_z for the
    East fix's roll), where the full linearisation at 5 deg of pitch and a target 4 m to the
    side gives the North fix a roll term of about -pitch x offset (-0.35 m here, to 1 %). The
    option reaches the filter's row, and without the attitude-error states it is refused,
    naming the field."""
    from buoyland.estimation.navigation import N_LEVEL, _fix_sensitivity, _level_fix_sensitivity

    rng = np.random.default_rng(12)
    for _ in range(10):
        psi, b = rng.uniform(-3, 3), rng.normal(0, 3, 3)
        assert _level_fix_sensitivity(psi, *b) == _fix_sensitivity(np.array([0.0, 0.0, psi]), *b)
    n9, n10, e9, e10 = _level_fix_sensitivity(0.0, 1.0, 4.0, 20.0)
    assert (n9, e10) == (0.0, 0.0) and (n10, e9) == (-20.0, 20.0)
    full = _fix_sensitivity(np.array([0.0, math.radians(5.0), 0.0]), 1.0, 4.0, 20.0)
    assert full[0] == pytest.approx(-math.sin(math.radians(5.0)) * 4.0, rel=0.01)
    level = FilterModel(attitude_states=True, level_fix=True)
    assert Navigator(Config(), 1, np.array([1]), np.zeros((1, NX)),
                     model=level).params[0, N_LEVEL] == 1.0  # fmt: skip
    assert Navigator(Config(), 1, np.array([1]), np.zeros((1, NX))).params[0, N_LEVEL] == 0.0
    with pytest.raises(ValueError, match="level_fix needs attitude_states"):
        FilterModel(level_fix=True)


def test_the_gyro_noise_in_the_velocity_is_its_sampled_covariance() -> None:
    """``FilterModel.gyro_velocity_noise``: Eq. 6-56 turns the body velocity by the
    measured rates (``-omega x v``), so the gyro's noise reaches the velocity. Over 40000
    draws of one step's gyro noise (0.5 deg/s, Appendix A-1) at a body velocity of (2, -1,
    0.5) m/s, the velocity the filter propagates, less the noise-free one, has the covariance
    the option adds, ``sigma^2 dt^2 (|v|^2 I - v v^T)``; and the complementary filter's step
    with the same samples moves the true attitude error by the noise, so the error states'
    errors (minus that move) have the covariance with it that the option adds. Each entry is
    held to 5 standard errors of its sample estimate (about 1e-8 m^2/s^2 at this draw count;
    a sign or a factor of 2 in the model is 10-30 of them)."""
    from buoyland.estimation.navigation import N_QGYRO, _add_process_noise, _attitude, _propagate

    c = _error_state_row(14)
    dt = 0.01
    sigma = math.radians(0.5)
    c[N_QGYRO] = sigma**2 * dt
    x = np.zeros(14)
    x[3:6] = (2.0, -1.0, 0.5)
    q_on = np.zeros((14, 14))
    _add_process_noise(q_on, c, x)
    c_off = c.copy()
    c_off[N_QGYRO] = 0.0
    q_off = np.zeros((14, 14))
    _add_process_noise(q_off, c_off, x)
    added = q_on - q_off
    imu = np.array([0.0, 0.0, -9.81, 0.1, -0.2, 0.05])
    rng = np.random.default_rng(15)
    f = np.zeros((14, 14))

    def step(rates: np.ndarray) -> np.ndarray:
        xs, att, prev = x.copy(), np.zeros(3), np.zeros(4)
        m = imu.copy()
        m[3:] = rates
        _propagate(xs, m, att, c, f, 0.0)
        _attitude(att, prev, m, 0.0, c)  # the first step: forward Euler
        return np.concatenate([xs[3:6], att])

    clean = step(imu[3:])
    draws = np.array([step(imu[3:] + rng.normal(0.0, sigma, 3)) - clean for _ in range(40000)])
    draws[:, 3:] *= -1.0  # the error states' error: the state less the moved true error
    sampled = draws.T @ draws / len(draws)
    idx = [3, 4, 5, 9, 10, 13]
    model = added[np.ix_(idx, idx)]
    model[3:, 3:] = np.diag(np.diag(q_on)[[9, 10, 13]])  # the error states' own noise
    sd = np.sqrt(np.diag(sampled))
    se = np.sqrt((np.outer(sd, sd) ** 2 + sampled**2) / len(draws))
    assert np.all(np.abs(sampled - model) <= 5.0 * se), (sampled - model) / se
    assert added[3, 3] == pytest.approx(sigma**2 * dt * dt * (1.0 + 0.25))
    assert Navigator(Config(), 1, np.array([1]), np.zeros((1, NX))).params[0, N_QGYRO] == 0.0
    cfg = Config()
    row = Navigator(cfg, 1, np.array([1]), np.zeros((1, NX)),
                    model=FilterModel(gyro_velocity_noise=True)).params[0]  # fmt: skip
    assert row[N_QGYRO] == pytest.approx(sigma**2 * dt)


def test_the_trapezoid_rate_integration_is_a_fifth_of_adams_bashforth_error() -> None:
    """``FilterModel.rate_trapezoid``: the complementary filter's roll through
    a fast rocking, ``phi = 0.2 sin(2 pi 2 t)`` (the IBKS turns at up to a few rad/s), sampled
    at 100 Hz with the accelerometer's pull switched off, against the exact angle: the
    Adams-Bashforth rule's error over 1 s, 5/12 dt^3 of the rates' curvature a step, is
    about five times Heun's 1/12 (the ratio measured is held under 0.3, and the
    Adams-Bashforth error over 1e-4 rad, so the comparison is not between two roundings)."""
    from buoyland.estimation.navigation import N_TCF, N_TPSI, navigate_batch

    amp, w, dt, steps = 0.2, 2.0 * math.pi * 2.0, 0.01, 101

    def errors(rule: str) -> np.ndarray:
        x0 = np.zeros((1, NX))
        x0[0, 2] = -10.0
        model = FilterModel(rate_trapezoid=rule == "trapezoid")
        nav = Navigator(Config(), 1, np.array([1]), x0, model=model)
        nav.params[:, N_TCF] = nav.params[:, N_TPSI] = 1e12  # the rates alone
        out = []
        for k in range(steps):
            t = k * dt
            imu = np.array([[0.0, 0.0, -9.80665, amp * w * math.cos(w * t), 0.0, 0.0]])
            navigate_batch(nav.state, nav.history, nav.params, imu, np.zeros(1),
                           np.array([10.0]), np.zeros((1, 4)), np.array([-1]), k,
                           np.zeros((1, 3)), False, nav.xh, nav.work,
                           np.array([True]))  # fmt: skip
            out.append(nav.xh[0, 6] - amp * math.sin(w * t))
        return np.abs(np.array(out))

    ab2, trap = errors("adams_bashforth"), errors("trapezoid")
    assert ab2.max() > 1e-4
    assert trap.max() < 0.3 * ab2.max()
    from buoyland.estimation.navigation import N_CFTRAP

    trap = FilterModel(rate_trapezoid=True)
    assert Navigator(Config(), 1, np.array([1]), np.zeros((1, NX)),
                     model=trap).params[0, N_CFTRAP] == 1.0  # fmt: skip
    assert Navigator(Config(), 1, np.array([1]), np.zeros((1, NX))).params[0, N_CFTRAP] == 0.0
