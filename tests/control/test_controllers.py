"""Command filters (Appendix D), backstepping (Eq. 7-72), incremental backstepping (Section
7-2), the hover loop (Section 9-6), linear allocation (Section 7-5-2) and linear analysis."""

import math

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import buoyland
from buoyland.analysis import (
    CHAINS,
    axis_loop,
    closed_loop_poles,
    hover_model,
    margins,
    section_9_8_loop,
    velocity_loop,
)
from buoyland.config import Config, with_overrides
from buoyland.control.allocation import LinearAllocation, NominalActuator, NonlinearAllocation
from buoyland.control.backstepping import (
    B_KR,
    B_KV,
    S_INIT,
    S_OM,
    S_WF,
    BacksteppingController,
    IncrementalBacksteppingController,
    lyapunov_terms,
)
from buoyland.control.base import NR, R_ZMODE
from buoyland.control.filters import FirstOrderFilter, SecondOrderFilter
from buoyland.control.hover import SupervisionAllocation
from buoyland.control.registry import make_allocation
from buoyland.plant.dynamics import step_batch
from buoyland.plant.layout import NX
from buoyland.plant.params import hover_state, pack_plant_params

# --- command filters ---------------------------------------------------------------------


def test_first_order_filter_step_is_eq_d1():
    """Eq. D-1: a unit step gives 1 - exp(-t/tau) and derivative exp(-t/tau)/tau (RK4
    sub-steps of tau/10: error below 1e-6)."""
    f = FirstOrderFilter(0.2, 0.0)
    for k in range(1, 101):
        x, xd = f.step(1.0, 0.01)
        t = 0.01 * k
        assert x[0] == pytest.approx(1 - math.exp(-t / 0.2), abs=1e-6)
        assert xd[0] == pytest.approx(math.exp(-t / 0.2) / 0.2, rel=1e-5)


@pytest.mark.parametrize("wn, zeta", [(3.0, 0.7), (10.0, 1.0), (40.0, 0.3)])
def test_second_order_filter_step_matches_eq_d3(wn, zeta):
    """Eq. D-3: the step response equals python-control's (exact, matrix-exponential) step
    response of wn^2 / (s^2 + 2 zeta wn s + wn^2) to 3e-6 (the RK4 sub-steps of wn h = 0.1
    accumulate about 1e-6); on a fine grid the overshoot is exp(-pi zeta / sqrt(1 - zeta^2))."""
    t = np.arange(1, 301) * 0.01
    _, y_ref = ct.step_response(ct.tf([wn**2], [1, 2 * zeta * wn, wn**2]), np.concatenate([[0], t]))
    f = SecondOrderFilter(wn, zeta, 0.0)
    y = np.array([f.step(1.0, 0.01)[0][0] for _ in t])
    assert_allclose(y, y_ref[1:], atol=3e-6)
    if zeta < 1:
        fine = SecondOrderFilter(wn, zeta, 0.0)
        period = 2 * math.pi / (wn * math.sqrt(1 - zeta**2))  # the peak is at half of it
        peak = max(fine.step(1.0, 0.0002)[0][0] for _ in range(int(period / 0.0002)))
        overshoot = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
        assert peak - 1 == pytest.approx(overshoot, abs=1e-4)


def test_filters_honour_magnitude_and_rate_limits():
    """The output never exceeds the magnitude limit; its rate never exceeds the rate limit."""
    f1 = FirstOrderFilter(0.05, 0.0, magnitude=0.5, rate=2.0)
    f2 = SecondOrderFilter(20.0, 0.9, 0.0, magnitude=0.5, rate=2.0)
    for _ in range(200):
        x1, xd1 = f1.step(3.0, 0.01)
        x2, xd2, _ = f2.step(3.0, 0.01)
        assert abs(x1[0]) <= 0.5 + 1e-12 and abs(xd1[0]) <= 2.0 + 1e-12
        assert abs(x2[0]) <= 0.5 + 1e-9 and abs(xd2[0]) <= 2.0 + 1e-9
    assert x1[0] == pytest.approx(0.5) and x2[0] == pytest.approx(0.5, abs=1e-6)
    # the rate limit is reached: it is 2 m/s while the unlimited filter would be faster
    f3 = SecondOrderFilter(20.0, 0.9, 0.0, rate=2.0)
    rates = [f3.step(3.0, 0.01)[1][0] for _ in range(50)]
    assert max(rates) == pytest.approx(2.0, rel=1e-3)


# --- backstepping -----------------------------------------------------------------------


def test_backstepping_lyapunov_function_decreases():
    """V_4 = 1/2(|z_p|^2 + |z_V|^2 + |z_Theta|^2 + |z_omega|^2) (Eq. 7-68) along a nominal
    regulation from a 1.1 m offset: after the command filters have caught up with the
    commands (0.5 s), V_4 decreases at every control step until it reaches the floor set by
    the 1 mm steady altitude offset (the nominal model's sea-level density and gravity), and
    falls by more than five orders of magnitude.

    The Lyapunov argument of Eq. 7-44..7-68 assumes the desired signals' exact derivatives,
    which a rate-limited command filter does not give while it is on its limit. The default
    velocity-filter limit (2 m/s^2, sized to the tilt budget, docs/design.md) is reached in
    this regulation, and 7 of its 1450 steps (0.54-0.60 s) then do not decrease; the test
    uses the earlier 3 m/s^2, with which every step after 0.5 s decreases."""
    cfg = with_overrides(Config(), {"controller.filters.max_acceleration": 3.0})
    x = hover_state(cfg, 1.0, -0.5, 10.0)[None].copy()
    x[0, 2] = -9.5
    p = pack_plant_params(cfg, 1)
    ctrl = BacksteppingController(cfg, 1)
    alloc = make_allocation(cfg, 1, "bks")
    ref = np.zeros((1, NR))
    ref[0, 2], ref[0, R_ZMODE] = -10.0, 1.0
    fm, u = np.zeros((1, 4)), np.zeros((1, 4))
    st, et, ex, w = np.zeros(1, np.int64), np.zeros(1), np.zeros((1, NX)), np.zeros((1, 6, NX))
    v = []
    for k in range(1500):
        ctrl.command(x, ref, 0.01, fm)
        alloc.motor_inputs(fm, u)
        v.append(lyapunov_terms(ctrl.state[0])[-1])
        step_batch(x, u, p, k * 0.01, 0.01, 2, st, et, ex, w)
    v = np.array(v)
    tail = v[50:]
    above_floor = tail > 1e-5
    assert np.all(np.diff(tail)[above_floor[:-1]] < 0)
    assert v[-1] < 1e-5 * v.max()
    assert 0.5 * 0.0013**2 > v[-1]  # the floor: under 1.3 mm of error in all


def test_backstepping_gains_are_the_table_e1_bandwidths(cfg):
    """Same gains as the linear controller (Table E-1): K = 1/tau for every loop."""
    g = BacksteppingController(cfg).gains
    assert g["K_p"] == pytest.approx(1 / 0.05) and g["K_r"] == pytest.approx(1 / 0.5)
    assert g["K_phi"] == pytest.approx(5.0) and g["K_psi"] == pytest.approx(0.25)
    assert g["K_u"] == pytest.approx(2.0) and g["K_w"] == pytest.approx(5.0)
    assert g["K_x"] == pytest.approx(1.0)


def test_incremental_law_equals_eq_7_83_on_hand_computed_values(cfg):
    """At the set-point, level, at rest, with roll and pitch rates p, q: z_Theta = 0 and the
    desired rates are 0, so Eq. 7-83/7-84 reduce to M = M_0 + J(-omega_dot_0 - K_omega z_omega)
    and Eq. 7-87/7-88 to F_z = F_z0 - m(-w_dot_0). M_0, F_z0 from the actuator model's speeds
    through Eq. 7-109; omega_dot_0 the derivative of the low-passed gyro; w_dot_0 from
    Eq. 7-89 with A_z measured."""
    c = with_overrides(cfg, {"controller.incremental.synchronize": False})
    ctrl = IncrementalBacksteppingController(c, 1)
    nom = NominalActuator.from_config(c)
    om = np.array([210.0, 190.0, 205.0, 198.0])
    ctrl.state[0, S_OM : S_OM + 4] = om
    u_prev = np.array([[nom.steady_input(o) for o in om]])  # the model stays at om
    gyro_f = np.array([0.05, -0.02, 0.0])
    gyro = np.array([0.10, -0.06, 0.0])
    ctrl.state[0, S_WF : S_WF + 3] = gyro_f
    ctrl.state[0, S_INIT] = 1.0
    ctrl.state[0, 0:15] = 0.0  # command filters at rest at zero
    ctrl.state[0, 6:9] = 0.0
    x = np.zeros((1, NX))
    x[0, 2] = -10.0
    x[0, 9:12] = gyro
    ref = np.zeros((1, NR))
    ref[0, 2], ref[0, R_ZMODE] = -10.0, 1.0
    imu = np.array([[0.0, 0.0, -9.0, *gyro]])
    out = ctrl.command(x, ref, 0.01, np.zeros((1, 4)), imu, u_prev)
    # hand computation
    tau = c.controller.incremental.accel_filter_tau
    wf = gyro + (gyro_f - gyro) * math.exp(-0.01 / tau)
    wdot0 = (gyro - wf) / tau
    b, d, arm = nom.b, nom.d, nom.arm
    m0 = np.array([arm * b * (om[3] ** 2 - om[2] ** 2), arm * b * (om[0] ** 2 - om[1] ** 2),
                   d * (-(om[0] ** 2) - om[1] ** 2 + om[2] ** 2 + om[3] ** 2)])  # fmt: skip
    kw = ctrl.params[0, B_KR : B_KR + 3]
    z_omega = gyro - 0.0  # the rate command is zero (first-order filter from zero, zero input)
    inertia = np.array([0.005, 0.005, 0.0095])
    # the attitude loop: z_Theta = 0, but Theta_dot_c = 0 and the rate filter input is 0
    expected_m = m0 + inertia * (-wdot0 - kw * z_omega)
    assert_allclose(out[0, :3], expected_m, rtol=1e-6, atol=1e-12)
    wdot0_z = -9.0 + 9.80665  # Eq. 7-89, level and at rest
    fz0 = b * np.sum(om**2)
    assert out[0, 3] == pytest.approx(fz0 + 0.5 * wdot0_z, rel=1e-9)
    assert ctrl.params[0, B_KV + 2] == pytest.approx(5.0)


# --- robustness (Section 8-5-1) ---------------------------------------------------------


@pytest.fixture(scope="module")
def descents():
    out = {}
    for unc in ({"mass": 1.25}, {"motor_torque_constant": 1.2}, {"motor_time_constant": 1.3}):
        for c in ("lin", "bks", "ibks"):
            out[(next(iter(unc)), c)] = buoyland.simulate("descent", c, uncertainty=unc).summary[
                "figures"
            ]
    return out


@pytest.mark.slow
@pytest.mark.parametrize(
    "unc, expected",
    [
        # steady thrust deficit over |K_w|: the linearised prediction (first-order in epsilon)
        ("mass", 0.5 + 0.125 * 9.80665 / 2.5),
        ("motor_torque_constant", None),
        ("motor_time_constant", None),
    ],
)
def test_sink_rate_error_without_integral_action(descents, unc, expected):
    """Section 8-5-1: linear and backstepping controllers sink faster (mass 1.25, k_m 1.2) or
    slower (tau 1.3) than the commanded 0.5 m/s, and equally (the same gains); the thesis
    measured about 1.0, 1.13 and 0.83 m/s at touchdown. Incremental backstepping stays
    within 0.05 m/s of 0.5 (its integral-like action)."""
    lin, bks, ibks = (descents[(unc, c)]["sink_rate_mean_mps"] for c in ("lin", "bks", "ibks"))
    thesis = {"mass": 1.0, "motor_torque_constant": 1.13, "motor_time_constant": 0.83}[unc]
    assert lin == pytest.approx(bks, abs=0.01)
    assert lin == pytest.approx(thesis, abs=0.05)
    if expected is not None:
        assert lin == pytest.approx(expected, rel=0.02)
    assert abs(ibks - 0.5) < 0.05
    assert abs(descents[(unc, "ibks")]["ZDTD_mps"] - 0.5) < 0.1


@pytest.mark.slow
def test_incremental_rejects_a_constant_disturbance_torque():
    """Section 8-5-1's claim: incremental backstepping rejects large torque disturbances.
    A constant 0.05 N m roll and pitch moment (27 % of one rotor's hover thrust at the arm):
    the linear and backstepping controllers hold a position offset of about 0.7 m, the
    incremental law none (the disturbance is in the measured angular acceleration)."""
    cfg = with_overrides(Config(), {"environment.disturbance.moment_x": 0.05,
                                    "environment.disturbance.moment_y": -0.05})  # fmt: skip
    err = {
        c: buoyland.simulate("preliminary", config=cfg, controller=c).summary["figures"][
            "horizontal_error_max_m"
        ]
        for c in ("lin", "bks", "ibks")
    }
    assert err["lin"] > 0.5 and err["bks"] > 0.5
    assert err["ibks"] < 0.005


@pytest.mark.parametrize("controller", ["lin", "bks"])
def test_large_inertia_mismatch_is_tolerated_by_lin_and_bks(controller):
    """Section 8-5-1: with inertia epsilon 4 the linear and backstepping controllers still
    meet the preliminary requirements (the rate loops are only slower)."""
    f = buoyland.simulate(
        "preliminary", controller=controller, uncertainty={"inertia": 4.0}
    ).summary["figures"]
    assert f["horizontal_error_max_m"] < 0.05 and f["altitude_error_max_m"] < 0.1


def test_incremental_attitude_oscillates_with_inertia_epsilon_4():
    """Fig. 8-7: with inertia epsilon 4 incremental backstepping shows growing attitude
    oscillations (here they grow until the vehicle flips; see docs/results.md)."""
    r = buoyland.simulate("preliminary", controller="ibks", uncertainty={"inertia": 4.0})
    ts = r.timeseries
    early = ts["t"] < 5.0
    assert np.degrees(np.abs(ts["phi"][early])).max() > 20.0
    sign_changes = np.sum(np.diff(np.sign(ts["p"][early])) != 0)
    assert sign_changes > 10  # oscillation, not a slow drift


@pytest.mark.parametrize("controller", ["lin", "bks", "ibks"])
def test_gyro_epsilon_100_changes_little(controller):
    """Section 8-5-1: 'for the case in which the gyro effect is 100 times stronger, the
    differences are not significant'."""
    f = buoyland.simulate(
        "preliminary", controller=controller, uncertainty={"gyro": 100.0}
    ).summary["figures"]
    assert f["horizontal_error_max_m"] < 0.05 and f["altitude_error_max_m"] < 0.1


# --- all four controllers, allocations ----------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["lin", "bks", "ibks", "hover"])
def test_every_controller_flies_the_preliminary_scenario(controller):
    """Section 7-6: all controllers give similar responses and meet the requirements.

    The hover loop is flown with the allocation it was tuned with on the real vehicle (Section
    9-6: each input clipped on its own). With the default priority saturation it keeps its
    roll and pitch moments through the 2.2 m step of this scenario, turns faster and
    overshoots 0.33 m North (docs/results.md); in the mission its references are rate-limited
    and it does not saturate."""
    cfg = Config()
    if controller == "hover":
        cfg = with_overrides(cfg, {"controller.saturation": "clip"})
    f = buoyland.simulate("preliminary", controller=controller, config=cfg).summary["figures"]
    assert f["horizontal_error_max_m"] < 0.05
    assert f["altitude_error_max_m"] < 0.10
    assert f["sink_rate_error_rel"] < 0.05
    assert f["overshoot_north_m"] < 0.2 and f["overshoot_east_m"] < 0.2


@pytest.mark.slow
def test_linear_allocation_matches_nonlinear_near_hover(cfg):
    """Eq. 7-116..7-124 linearise Eq. 7-110/7-111: equal at the trim, first-order close near it
    (relative difference under 1 % for a 5 % thrust and small moment change)."""
    lin, nl = LinearAllocation.from_config(cfg), NonlinearAllocation.from_config(cfg)
    w = 0.5 * 9.80665
    for fm in ([0, 0, 0, w], [0.002, -0.001, 0.0002, 1.05 * w]):
        a = lin.motor_inputs(np.array([fm]), np.zeros((1, 4)))
        b = nl.motor_inputs(np.array([fm]), np.zeros((1, 4)))
        assert_allclose(a, b, rtol=1e-12 if fm[0] == 0 else 1e-2)


def test_supervision_matrix_is_the_linear_allocation(cfg):
    """Eq. 9-1 with each command scaled by the linearised actuator equals Eq. 7-118/7-124."""
    sup, lin = SupervisionAllocation.from_config(cfg, 3), LinearAllocation.from_config(cfg, 3)
    fm = np.array([[0.003, -0.002, 0.0004, 5.1], [0.0, 0.0, 0.0, 4.9], [-0.01, 0.01, -0.001, 4.5]])
    assert_allclose(
        sup.motor_inputs(fm, np.zeros((3, 4))), lin.motor_inputs(fm, np.zeros((3, 4))), rtol=1e-12
    )


# --- linear analysis -----------------------------------------------------------------------


def test_section_9_8_delay_margin():
    """Section 9-8: inner roll loop wn 3 rad/s, zeta 0.7, outer gain -0.2 rad/(m/s): delay
    margin 0.338 s (tolerance 0.002 s: the thesis's three digits)."""
    m = margins(section_9_8_loop())
    assert m.delay_margin_s == pytest.approx(0.338, abs=0.002)
    # the delay margin is what it says: that delay brings the loop to the stability limit
    num, den = ct.pade(m.delay_margin_s * 0.98, 9)
    stable = ct.feedback(section_9_8_loop() * ct.tf(num, den), 1)
    num, den = ct.pade(m.delay_margin_s * 1.02, 9)
    unstable = ct.feedback(section_9_8_loop() * ct.tf(num, den), 1)
    assert np.all(ct.poles(stable).real < 0)
    assert np.any(ct.poles(unstable).real > 0)


def test_hover_model_is_eq_7_95(cfg):
    """Eq. 7-95: twelve integrators; B holds 1/I and -1/m; gravity couples theta -> u, phi -> v."""
    sys = hover_model(cfg)
    assert_allclose(np.linalg.eigvals(sys.A), 0.0)
    assert sys.A[6, 4] == -9.80665 and sys.A[7, 3] == 9.80665
    assert sys.B[0, 0] == pytest.approx(200.0) and sys.B[8, 3] == pytest.approx(-2.0)


@pytest.mark.parametrize("chain", CHAINS)
def test_designed_gains_are_stable_with_margins(cfg, chain):
    """Every axis chain closed with the Eq. 7-101 gains is stable, with and without the motor
    lag of Eq. 7-123, and keeps a phase margin of at least 25 deg."""
    for act in (False, True):
        assert np.all(closed_loop_poles(cfg, chain, act).real < 0)
        assert margins(axis_loop(cfg, chain, actuator=act)).phase_margin_deg > 25.0


def test_vertical_chain_poles_show_the_reduced_time_scale_separation(cfg):
    """Section 7-6: the loops were designed as first-order (poles -1/tau_w = -5, -1/tau_z = -1)
    but the cascade places them at the roots of s^2 + 5 s + 5: -3.618 and -1.382."""
    poles = np.sort(closed_loop_poles(cfg, "vertical").real)
    assert_allclose(poles, np.sort(np.roots([1, 5, 5])), rtol=1e-9)


def test_velocity_loop_delay_margin_covers_the_camera_delay(cfg):
    """The horizontal loops, broken at the velocity measurement, keep a delay margin above the
    0.1 s camera delay (Appendix A-1), and the margin left with that delay is 0.1 s less."""
    m0 = margins(velocity_loop(cfg, "lateral"))
    md = margins(velocity_loop(cfg, "lateral", delay=0.1))
    assert m0.delay_margin_s > 0.1
    assert md.delay_margin_s == pytest.approx(m0.delay_margin_s - 0.1, abs=0.005)


@pytest.mark.parametrize("delay", [0.2, 0.5, 1.0, 1.8, 1.9])
def test_margins_past_the_delay_margin_say_unstable(cfg, delay):
    """Issue 39: `analysis margins --camera-delay 1.9` reported +170.25 deg and a delay margin
    left of +1.401 s, the phase wrapped past -180 deg. On the unwrapped phase the margin left
    is the no-delay margin less the delay (the delay adds only lag, -w_c tau, at the
    unchanged crossover; 0.02 s: the 5th-order Pade's phase error at w_c tau = 4 rad), so it
    is negative beyond 0.338 s, and the closed loop's poles agree: stable below, unstable
    above."""
    m0 = margins(velocity_loop(cfg, "lateral"))
    md = margins(velocity_loop(cfg, "lateral", delay=delay))
    assert md.delay_margin_s == pytest.approx(m0.delay_margin_s - delay, abs=0.02)
    assert md.stable == (delay < m0.delay_margin_s)
    assert (md.phase_margin_deg > 0) == md.stable


def test_the_vertical_velocity_filter_defaults_to_the_velocity_filter():
    """``vertical_velocity_wn = 0`` means the velocity filter's own frequency: the descent
    flies bit for bit as with the same frequency given, and a different one changes only the
    vertical command's lag (the sink rate at touchdown moves, the flight stays a landing)."""
    same = with_overrides(Config(), {"controller.filters.vertical_velocity_wn": 10.0})
    fast = with_overrides(Config(), {"controller.filters.vertical_velocity_wn": 30.0})
    a = buoyland.simulate("descent", "bks")
    b = buoyland.simulate("descent", "bks", config=same)
    c = buoyland.simulate("descent", "bks", config=fast)
    for key in ("altitude", "w", "vd", "omega1"):
        assert np.array_equal(a.timeseries[key], b.timeseries[key])
    assert a.summary["figures"] == b.summary["figures"]
    assert c.summary["figures"]["ZDTD_mps"] != a.summary["figures"]["ZDTD_mps"]
    assert c.summary["outcome"] == "landed"
