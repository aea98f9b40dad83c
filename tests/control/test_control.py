"""Linear cascaded controller (Eq. 7-97..7-101) and control allocation (Eq. 7-109..7-111)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from buoyland.config import UNCERTAINTY_FIELDS, Config, with_overrides
from buoyland.control.allocation import NominalActuator, NonlinearAllocation
from buoyland.control.base import NR, R_ATT, R_ATT_ON, R_POS, R_ZMODE
from buoyland.control.linear import LinearController, LinearDesign
from buoyland.plant.layout import NX, P_IXX, P_KM, P_MASS, P_TAU
from buoyland.plant.params import hover_state, pack_plant_params
from buoyland.plant.rotors import allocation_matrix


def test_gains_follow_eq_7_101_and_match_table_e1(cfg):
    """Eq. 7-101 from the Table E-1 time constants gives the Table E-1 gains (printed to 4
    significant digits)."""
    k = LinearDesign.from_config(cfg).as_dict()
    table_e1 = {
        "K_p": 0.1, "K_q": 0.1, "K_r": 0.019, "K_phi": 5.0, "K_theta": 5.0, "K_psi": 0.25,
        "K_u": -0.2039, "K_v": 0.2039, "K_w": -2.5, "K_x": 1.0, "K_y": 1.0, "K_z": 1.0,
    }  # fmt: skip
    for name, value in table_e1.items():
        assert k[name] == pytest.approx(value, rel=5e-4), name


def test_gains_are_computed_not_typed():
    """Halving tau_p doubles K_p = I_xx / tau_p; a heavier nominal vehicle raises
    |K_w| = m / tau_w."""
    cfg = with_overrides(Config(), {"controller.gains.tau_p": 0.025, "vehicle.mass": 1.0})
    k = LinearDesign.from_config(cfg).as_dict()
    assert k["K_p"] == pytest.approx(0.2)
    assert k["K_w"] == pytest.approx(-5.0)


def test_allocation_reproduces_forces_and_moments(cfg):
    """Eq. 7-110 then Eq. 7-111 and back through the motor steady state and Eq. 7-109: the
    requested [M_x, M_y, M_z, F_z] is produced exactly (inside the saturation)."""
    nom = NominalActuator.from_config(cfg)
    alloc = NonlinearAllocation(nom, 2)
    fm = np.array([[0.01, -0.02, 0.001, 5.0], [0.0, 0.0, 0.0, 4.9]])
    u = alloc.motor_inputs(fm, np.zeros((2, 4)))
    # invert Eq. 7-111 for the rotor speed
    k = nom.d * nom.tau / nom.eta_r3_jt
    om = (-1 + np.sqrt(1 + 4 * k * u / nom.km)) / (2 * k)
    back = (allocation_matrix(nom.b, nom.d, nom.arm) @ (om**2).T).T
    assert_allclose(back, fm, rtol=1e-10, atol=1e-14)
    # hover: every rotor at sqrt(W/4b), Eq. 7-113
    assert_allclose(om[1], nom.hover_speed(4.9), rtol=1e-12)


def test_allocation_saturates_rotor_speed(cfg):
    """Squared speeds are clipped to [0, omega_max^2]: a huge thrust demand gives omega_max on
    every rotor, a negative one zero."""
    alloc = NonlinearAllocation.from_config(cfg, 2)
    u = alloc.motor_inputs(np.array([[0, 0, 0, 1e3], [0, 0, 0, -1.0]]), np.zeros((2, 4)))
    nom = alloc.nominal
    assert_allclose(u[0], nom.steady_input(300.0))
    assert_allclose(u[1], 0.0)


@pytest.mark.parametrize("name", UNCERTAINTY_FIELDS)
def test_each_epsilon_changes_the_plant_not_the_controller(name):
    """Section 3-11: epsilon = 1.3 changes the true plant's parameter (Eq. 3-56..3-60) and
    leaves the controller's and the allocation's nominal model untouched."""
    base = Config()
    unc = with_overrides(base, {f"uncertainty.{name}": 1.3})
    p0, p1 = pack_plant_params(base)[0], pack_plant_params(unc)[0]
    changed = np.nonzero(p0 != p1)[0]
    from buoyland.plant import layout as L

    expected = {
        "mass": [P_MASS],
        "inertia": [P_IXX, L.P_IYY, L.P_IZZ],
        "motor_torque_constant": [P_KM],
        "motor_time_constant": [P_TAU],
        "gyro": [L.P_GYRO],
    }[name]
    assert sorted(changed.tolist()) == sorted(expected)
    assert_allclose(p1[expected], 1.3 * p0[expected] if name != "gyro" else 1.3)
    assert_allclose(LinearController(unc).params, LinearController(base).params)
    assert_allclose(
        NonlinearAllocation.from_config(unc).params, NonlinearAllocation.from_config(base).params
    )


def test_linear_law_on_hand_computed_values(cfg):
    """One evaluation of the cascade on a state 1 m South of the set-point, at rest, level:
    v_ref(N) = K_x * 1 = 1 m/s, theta_ref = K_u * 1 = -0.2039 rad, q_ref = K_theta * theta_ref,
    M_y = K_q q_ref (Eq. 7-97..7-100); F_z = m g (w error zero, level)."""
    ctrl = LinearController(cfg, 1)
    x = np.zeros((1, NX))
    x[0, 0] = -1.0
    x[0, 2] = -10.0
    ref = np.zeros((1, NR))
    ref[0, R_POS + 2] = -10.0
    ref[0, R_ZMODE] = 1.0
    out = ctrl.command(x, ref, 0.01, np.zeros((1, 4)))
    k = LinearDesign.from_config(cfg).as_dict()
    theta_ref = k["K_u"] * k["K_x"] * 1.0
    assert out[0, 1] == pytest.approx(k["K_q"] * k["K_theta"] * theta_ref, rel=1e-12)
    assert out[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert out[0, 3] == pytest.approx(0.5 * 9.80665, rel=1e-12)
    assert theta_ref < 0  # nose down to fly North


def test_velocity_mode_ignores_vertical_position(cfg):
    """Eq. 7-104: in velocity mode (K_z = 0) the vertical position error does not act; the
    thrust follows the commanded sink rate only."""
    ctrl = LinearController(cfg, 1)
    x = np.zeros((1, NX))
    x[0, 2] = -10.0
    ref = np.zeros((1, NR))
    ref[0, R_POS + 2] = -50.0  # 40 m away, ignored
    ref[0, R_ZMODE] = 0.0
    ref[0, 5] = 0.5  # sink at 0.5 m/s
    out = ctrl.command(x, ref, 0.01, np.zeros((1, 4)))
    k = LinearDesign.from_config(cfg).as_dict()
    assert out[0, 3] == pytest.approx(k["K_w"] * 0.5 + 0.5 * 9.80665, rel=1e-12)


def test_attitude_band_holds_the_velocity_loops_command_near_the_deck(cfg):
    """The deck matching's attitude band (``R_ATT`` its centre, ``R_ATT_ON`` its half-width):
    at the set-point, at rest, level, the velocity loop commands no tilt; with the centre at
    roll 5 deg, pitch -3 deg and a half-width of 2 deg the commands are held at its near edge,
    3 and -1 deg, so M_x = K_p K_phi phi and M_y = K_q K_theta theta (Eq. 7-97/7-98; 1e-9,
    the tiny half-width being 1e-12 rad);
    a tiny half-width replaces the commands by the centre; a zero one (the row's default)
    leaves them alone."""
    x = np.zeros((1, NX))
    x[0, 2] = -10.0
    ref = np.zeros((1, NR))
    ref[0, R_POS + 2] = -10.0
    ref[0, R_ZMODE] = 1.0
    ref[0, R_ATT], ref[0, R_ATT + 1] = math.radians(5.0), math.radians(-3.0)
    off = LinearController(cfg, 1).command(x, ref, 0.01, np.zeros((1, 4))).copy()
    assert off[0, 0] == 0.0 and off[0, 1] == 0.0
    k = LinearDesign.from_config(cfg).as_dict()
    for half, (phi, theta) in ((math.radians(2.0), (3.0, -1.0)), (1e-12, (5.0, -3.0))):
        ref[0, R_ATT_ON] = half
        out = LinearController(cfg, 1).command(x, ref, 0.01, np.zeros((1, 4)))
        assert out[0, 0] == pytest.approx(k["K_p"] * k["K_phi"] * math.radians(phi), rel=1e-9)
        assert out[0, 1] == pytest.approx(k["K_q"] * k["K_theta"] * math.radians(theta),
                                          rel=1e-9)  # fmt: skip


def test_hover_state_trims_allocation(cfg):
    """At the hover state the allocation returns the steady input of the hover speed."""
    x = hover_state(cfg, 0, 0, 0.0)
    nom = NominalActuator.from_config(cfg)
    assert x[12] == pytest.approx(nom.hover_speed(0.5 * 9.80665), rel=1e-12)
    assert math.isfinite(nom.steady_input(x[12]))


def test_command_filter_states_never_go_subnormal():
    """Issue 13: a filter state decaying towards a zero command went subnormal (about 1e-322
    after 20 s of held yaw) and tripled the backstepping kernel's time. Below TINY (1e-200) a
    state is zero: from 0.3 rad, 60 s of both filters at 100 Hz end exactly at 0, and never
    pass through a subnormal; a state above TINY is left as it is."""
    import sys

    from buoyland.control.filters import TINY, first_order_step, second_order_step

    x1, x2, x = 0.3, 0.0, 0.3
    smallest = sys.float_info.min  # the smallest normal double, 2.2e-308
    for _ in range(6000):
        x1, x2, _ = second_order_step(x1, x2, 0.0, 30.0, 0.85, 0.01, math.inf, math.inf)
        x, _ = first_order_step(x, 0.0, 0.05, 0.01, math.inf, math.inf)
        for v in (x1, x2, x):
            assert v == 0.0 or abs(v) >= smallest
    assert x1 == 0.0 and x2 == 0.0 and x == 0.0
    assert first_order_step(2 * TINY, 2 * TINY, 0.05, 0.01, math.inf, math.inf)[0] == 2 * TINY


def test_the_first_order_filter_with_its_decay_given_is_the_step_to_the_bit():
    """``first_order_decay`` (the exponential ``exp(-dt / tau)`` taken once by the caller,
    as the backstepping kernel does for its three filters of one time constant) returns
    ``first_order_step``'s unlimited state and rate bit for bit, over commands, states and
    time constants drawn at random (Eq. D-2's exact solution over the step)."""
    from buoyland.control.filters import first_order_decay, first_order_step

    rng = np.random.default_rng(3)
    for _ in range(500):
        x, x0 = rng.normal(0.0, 5.0, 2)
        tau, dt = rng.uniform(0.005, 0.5), rng.choice([0.01, 0.02, 0.1])
        want = first_order_step(x, x0, tau, dt, math.inf, math.inf)
        got = first_order_decay(x, x0, math.exp(-dt / tau), tau)
        assert got == want
