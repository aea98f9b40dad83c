"""The plant, chapter 3: each test cites the equation it checks."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from buoyland.config import Config, Platform, Vehicle, Wave, Wind, with_overrides
from buoyland.control.allocation import NominalActuator
from buoyland.plant.dynamics import FLYING, LANDED, SEA, clearance, derivative
from buoyland.plant.environment import (
    density_at,
    gravity,
    isa_density,
    platform_height,
)
from buoyland.plant.layout import (
    NX,
    P_CONTACT,
    P_CT,
    P_GUST,
    P_GUST_CHI,
    P_MASS,
    P_R,
    P_TURB,
    P_UMAX,
    X_OMEGA,
)  # fmt: skip
from buoyland.plant.params import hover_state, pack_plant_params
from buoyland.plant.rotors import ROTOR_X, ROTOR_Y, SPIN, allocation_matrix, ground_effect_ratio
from helpers import OpenLoop, steady_motor_input

G0 = 9.80665


def xdot(cfg: Config, x: np.ndarray, u_m: np.ndarray, t: float = 0.0) -> np.ndarray:
    out = np.zeros(NX)
    derivative(x, np.asarray(u_m, float), pack_plant_params(cfg, 1)[0], t, out)
    return out


# --- hover factors and atmosphere ----------------------------------------------------------


def test_hover_factors_from_coefficients(cfg):
    """b = C_T rho A R^2 (Eq. 3-20) and d = C_MQ rho A R^3 (Eq. 3-24) at 1.225 kg/m^3: the
    values of PARAMETERS.md (3.08e-5, 7.70e-7 = Table A-2's drag factor), and the hover speed
    sqrt(m g / 4 b) = 199.5 rad/s (Eq. 7-113). Tolerances: the three printed digits."""
    nom = NominalActuator.from_config(cfg)
    assert nom.b == pytest.approx(3.08e-5, abs=0.005e-5)
    assert nom.d == pytest.approx(7.70e-7, abs=0.005e-7)
    assert nom.hover_speed(0.5 * G0) == pytest.approx(199.5, abs=0.05)


def test_isa_density():
    """Eq. 3-51: 1.225 kg/m^3 at 15 C and 0 m; at 1000 m the ISA table's pressure 89874.6 Pa and
    temperature 281.65 K give rho = p / (R T) = 1.11166 kg/m^3 (tolerance 3e-5 relative: the
    table uses R = 287.0528 and geopotential height, Eq. 3-52 rounds R to 287.05); at 30 C MSL
    the ideal gas at standard pressure gives 1.225 * 288.15 / 303.15."""
    args = (1.225, 288.15, -0.0065, 287.05, G0)
    assert isa_density(0.0, 288.15, *args) == pytest.approx(1.225, rel=1e-12)
    assert isa_density(1000.0, 288.15, *args) == pytest.approx(
        89874.6 / (287.05 * 281.65), rel=3e-5
    )
    assert isa_density(0.0, 303.15, *args) == pytest.approx(1.225 * 288.15 / 303.15, rel=1e-12)


def test_gravity_versus_height():
    """Eq. 3-53: g0 at MSL, g0 (Re/(Re+h))^2 above, with Re = 6367434 m."""
    assert gravity(0.0, G0, 6367434.0) == G0
    assert gravity(10_000.0, G0, 6367434.0) == pytest.approx(
        G0 * (6367434 / 6377434) ** 2, rel=1e-14
    )
    assert gravity(10_000.0, G0, 6367434.0) < G0 * 0.997  # a real, visible decrease


# --- trim, free fall, terminal velocity ----------------------------------------------------


def test_hover_trim_holds_position(cfg):
    """Every rotor at sqrt(W/4b) (b, W at the local density and gravity), inputs from Eq. 7-111,
    no wind, out of ground effect (100 m): position held within 1 mm over 10 s."""
    x0 = hover_state(cfg, 3.0, -2.0, 100.0)
    p = pack_plant_params(cfg, 1)[0]
    u = steady_motor_input(p, x0[X_OMEGA], 100.0)
    sim = OpenLoop(cfg, x0, [u] * 4)
    x = sim.run(10.0)
    assert np.abs(x[:3] - x0[:3]).max() < 1e-3
    assert_allclose(x[X_OMEGA:], x0[X_OMEGA:], rtol=1e-9)


def test_free_fall_follows_g_of_h():
    """Rotors stopped and no drag: the body accelerates at exactly g(h) of Eq. 3-53, and the
    fall from rest over 3 s is g(h0) t^2 / 2 (g varies by 1.4e-5 over the 44 m fallen)."""
    cfg = with_overrides(Config(), {"vehicle.drag_coefficient": 0.0})
    for h in (10.0, 5000.0, 10000.0):
        x = np.zeros(NX)
        x[2] = -h
        xd = xdot(cfg, x, [0.0] * 4)
        assert xd[5] == pytest.approx(gravity(h, G0, 6367434.0), rel=1e-14)
    x0 = np.zeros(NX)
    x0[2] = -5000.0
    x = OpenLoop(cfg, x0, [0.0] * 4).run(3.0)
    g = gravity(5000.0, G0, 6367434.0)
    assert (x[2] - x0[2]) == pytest.approx(0.5 * g * 9.0, rel=5e-5)
    assert (x[2] - x0[2]) < 0.5 * G0 * 9.0 * (1 - 1e-3)  # distinguishable from constant g0


def test_terminal_velocity_from_drag_model(cfg):
    """Eq. 3-37: with the rotors stopped, falling at v_t = sqrt(2 m g / (rho C_D A_D)) gives no
    acceleration; from rest, the plant's fall equals an independent 1-D integration of
    dw/dt = g(h) - rho(h) C_D A_D w^2 / 2m (scipy, rtol 1e-10) to 1e-6, and after 20 s
    (2.5 time constants v_t/g) is within 2 % of the local v_t, approaching from below."""
    from scipy.integrate import solve_ivp

    h0 = 3000.0
    p = pack_plant_params(cfg, 1)[0]
    rho, g = density_at(h0, p), gravity(h0, G0, 6367434.0)
    vt = math.sqrt(2 * 0.5 * g / (rho * 0.5 * 0.0025))
    x = np.zeros(NX)
    x[2], x[5] = -h0, vt
    assert abs(xdot(cfg, x, [0.0] * 4)[5]) < 1e-12

    def fall(t, y):
        h, w = y
        return [-w, gravity(h, G0, 6367434.0) - 0.5 * density_at(h, p) * 0.5 * 0.0025 * w * w / 0.5]

    ref = solve_ivp(fall, (0.0, 20.0), [h0, 0.0], rtol=1e-10, atol=1e-10)
    x0 = np.zeros(NX)
    x0[2] = -h0
    x = OpenLoop(cfg, x0, [0.0] * 4).run(20.0)
    assert -x[2] == pytest.approx(ref.y[0, -1], rel=1e-6)
    assert x[5] == pytest.approx(ref.y[1, -1], rel=1e-6)
    hf = -x[2]
    vt_local = math.sqrt(2 * 0.5 * gravity(hf, G0, 6367434.0) / (density_at(hf, p) * 0.5 * 0.0025))
    assert 0.98 * vt_local < x[5] < vt_local


# --- ground effect -------------------------------------------------------------------------


def test_ground_effect_ratio_is_eq_3_28():
    """Eq. 3-28 exactly for heights >= R/2; held at the R/2 value (4/3) below, so bounded."""
    r = 0.1
    for z in (0.05, 0.1, 0.2, 0.5, 1.0):
        assert ground_effect_ratio(z, r) == pytest.approx(
            1.0 / (1.0 - (r / (4 * z)) ** 2), rel=1e-14
        )
    assert ground_effect_ratio(0.05, r) == pytest.approx(4.0 / 3.0)
    for z in (0.0, 0.01, 0.025, -1.0):
        assert ground_effect_ratio(z, r) == pytest.approx(4.0 / 3.0)


def test_ground_effect_uses_height_above_surface_beneath():
    """Thrust over the deck (centre of mass 0.3 m above it, rotor plane higher by
    ``rotor_plane_height``) is Eq. 3-28 x the OGE thrust; beside the deck the same vehicle is
    0.8 m above the sea."""
    plat = Platform(deck_height=0.5, radius=1.0)
    cfg = dataclasses.replace(
        Config(), environment=dataclasses.replace(Config().environment, platform=plat)
    )
    p = pack_plant_params(cfg, 1)[0]
    rph = cfg.vehicle.rotor_plane_height
    for north, height in ((0.0, 0.3 + rph), (5.0, 0.8 + rph)):
        x = np.zeros(NX)
        x[0], x[2] = north, -0.8
        om = 200.0
        x[X_OMEGA:] = om
        xd = xdot(cfg, x, [steady_motor_input(p, om, 0.8)] * 4)
        b = p[P_CT] * density_at(0.8, p) * math.pi * p[P_R] ** 4
        thrust = 4 * b * om**2 * ground_effect_ratio(height, 0.1)
        assert xd[5] == pytest.approx(gravity(0.8, G0, 6367434.0) - thrust / p[P_MASS], rel=1e-12)


# --- motors --------------------------------------------------------------------------------


def test_motor_step_shows_eq_7_123_time_constant(cfg):
    """A 1 % input step around hover: the rotor speed reaches 63.2 % of its change after the
    linearised time constant of Eq. 7-123 (0.058 s with the inferred eta = 0.9, r = 4).
    Tolerance 1 %: the step is 1 % of the input, so the quadratic drag term makes the
    response differ from the linear one by about that much."""
    nom = NominalActuator.from_config(cfg)
    om0 = nom.hover_speed(0.5 * G0)
    assert nom.linear_time_constant(om0) == pytest.approx(0.058, abs=0.0005)
    h = 200.0
    p = pack_plant_params(cfg, 1)[0]
    x0 = hover_state(cfg, 0, 0, h)
    om0 = x0[X_OMEGA]
    u0 = steady_motor_input(p, om0, h)
    sim = OpenLoop(cfg, x0, [1.01 * u0] * 4, nsub=1)
    t, om = [0.0], [om0]
    for _ in range(400):
        sim.run(0.001, dt=0.001)
        t.append(sim.t)
        om.append(sim.x[0, X_OMEGA])
    t, om = np.array(t), np.array(om)
    frac = (om - om0) / (om[-1] - om0)
    t63 = np.interp(1 - math.exp(-1), frac, t)
    d_local = 0.02 * density_at(h, p) * math.pi * 0.1**5  # Eq. 3-24 at the local density
    tau_lin = 1.0 / (1 / 0.12 + 2 * d_local * om0 / (0.9 * 64 * 6e-7))
    assert t63 == pytest.approx(tau_lin, rel=0.01)


def test_motor_input_saturates(cfg):
    """Inputs above u_max act as u_max. u_max is the Eq. 7-111 input of omega_max = 300 rad/s
    for the nominal motor at ISA sea-level density; at 500 m the rotor drag is smaller, so the
    rotor settles where Eq. 7-111 with the local d gives u_max. Tolerance 1e-4: the vehicle
    climbs at full thrust, so the density (and the settled speed) drifts by about 2e-5 per
    motor time constant and the rotor lags that drift."""
    x0 = hover_state(cfg, 0, 0, 500.0)
    p = pack_plant_params(cfg, 1)[0]
    sim = OpenLoop(cfg, x0, [10.0] * 4, nsub=1)
    x = sim.run(1.5)
    d = 0.02 * density_at(-x[2], p) * math.pi * 0.1**5
    k = d * 0.12 / (0.9 * 64 * 6e-7)  # u = k_m (Om + k Om^2)
    om_sat = (-1 + math.sqrt(1 + 4 * k * p[P_UMAX] / 7.2e-4)) / (2 * k)
    assert x[X_OMEGA] == pytest.approx(om_sat, rel=1e-4)
    assert om_sat > 300.0


# --- moment signs, from geometry -----------------------------------------------------------


def _moments_from_geometry(thrusts: np.ndarray, arm: float) -> np.ndarray:
    """r x F for each rotor, thrust along body -z at the rotor position."""
    total = np.zeros(3)
    for i in range(4):
        r = np.array([ROTOR_X[i] * arm, ROTOR_Y[i] * arm, 0.0])
        total += np.cross(r, [0.0, 0.0, -thrusts[i]])
    return total


@pytest.mark.parametrize(
    "rotor, axis, sign",
    [
        (0, 1, +1),  # front rotor faster: nose up (positive pitch)
        (1, 1, -1),  # back rotor faster: nose down
        (2, 0, -1),  # right rotor faster: right side up, negative roll
        (3, 0, +1),  # left rotor faster: positive roll (right side down)
    ],
)
def test_thrust_moment_signs(rotor, axis, sign):
    """Each rotor's extra thrust makes the moment r x F of its position (Eq. 7-109)."""
    cfg = Config()
    p = pack_plant_params(cfg, 1)[0]
    x = hover_state(cfg, 0, 0, 100.0)
    x[X_OMEGA + rotor] *= 1.05
    xd = xdot(cfg, x, [0.0] * 4)
    inertia = (cfg.vehicle.ixx, cfg.vehicle.iyy, cfg.vehicle.izz)
    b = p[P_CT] * density_at(100.0, p) * math.pi * 0.1**4
    thrusts = b * x[X_OMEGA:] ** 2 * ground_effect_ratio(100.0, 0.1)
    expected = _moments_from_geometry(thrusts, 0.15)
    assert np.sign(xd[9 + axis]) == sign
    assert xd[9 + axis] * inertia[axis] == pytest.approx(expected[axis], rel=1e-9)


def test_yaw_moment_sign_and_gyro_reaction(cfg):
    """Rotors 1 and 2 spin clockwise seen from above (+z body): their drag reaction yaws the
    body the other way. With the rotors at constant speed the yaw moment is -sum s_i d Om_i^2
    (Eq. 7-109 third row), and accelerating rotors add J_r dOmega_r/dt (Eq. 3-38)."""
    p = pack_plant_params(cfg, 1)[0]
    x = hover_state(cfg, 0, 0, 100.0)
    x[X_OMEGA : X_OMEGA + 2] *= 1.05  # front and back faster
    u_m = [steady_motor_input(p, om, 100.0) for om in x[X_OMEGA:]]
    xd = xdot(cfg, x, u_m)
    assert np.abs(xd[X_OMEGA:]).max() < 1e-9  # motors in steady state
    d = 0.02 * density_at(100.0, p) * math.pi * 0.1**5
    mz = -np.sum(SPIN * d * x[X_OMEGA:] ** 2)
    assert mz < 0 and xd[11] < 0
    assert xd[11] * cfg.vehicle.izz == pytest.approx(mz, rel=1e-9)
    # now accelerate rotor 3 (counter-clockwise): the reaction of dOmega/dt yaws positive
    u_m2 = list(u_m)
    u_m2[2] *= 1.2
    xd2 = xdot(cfg, x, u_m2)
    om_r_dot = -np.sum(SPIN * xd2[X_OMEGA:])
    assert om_r_dot > 0
    assert (xd2[11] - xd[11]) * cfg.vehicle.izz == pytest.approx(6e-7 * om_r_dot, rel=1e-9)


@pytest.mark.parametrize("eps", [1.0, 6500.0])
def test_gyro_moments_match_angular_momentum(eps):
    """Eq. 3-38 with Omega_r of Eq. 3-31 (buoyland numbering: -O1 - O2 + O3 + O4) equals the
    gyroscopic moment -omega x h of the rotors' angular momentum h = J_r sum(s_i O_i) z_b,
    scaled by the gyro uncertainty epsilon (Eq. 3-60)."""
    cfg = with_overrides(Config(), {"uncertainty.gyro": eps})
    p = pack_plant_params(cfg, 1)[0]
    x = hover_state(cfg, 0, 0, 100.0)
    x[X_OMEGA + 2 :] *= 1.1  # rotors 3, 4 faster: no roll/pitch thrust moment
    x[9], x[10] = 0.7, -0.4  # p, q
    u_m = [steady_motor_input(p, om, 100.0) for om in x[X_OMEGA:]]
    xd = xdot(cfg, x, u_m)
    h = np.array([0.0, 0.0, eps * 6e-7 * np.sum(SPIN * x[X_OMEGA:])])
    m_gyro = -np.cross(x[9:12], h)
    om_r = -x[X_OMEGA] - x[X_OMEGA + 1] + x[X_OMEGA + 2] + x[X_OMEGA + 3]
    assert_allclose(m_gyro[:2], eps * 6e-7 * np.array([x[10] * om_r, -x[9] * om_r]), rtol=1e-12)
    ixx, iyy = 0.005, 0.005
    assert xd[9] * ixx == pytest.approx(m_gyro[0], rel=1e-9)
    assert x[11] == 0.0  # r = 0: no (Izz - Ixx) r p coupling at this instant
    assert xd[10] * iyy == pytest.approx(m_gyro[1], rel=1e-9)


def test_allocation_matrix_is_eq_7_109():
    """The matrix built from the geometry equals Eq. 7-109 as printed, and Eq. 7-110 is its
    inverse as printed."""
    b, d, l = 3.0e-5, 7.7e-7, 0.15
    printed = np.array([[0, 0, -l * b, l * b], [l * b, -l * b, 0, 0], [-d, -d, d, d], [b, b, b, b]])
    assert_allclose(allocation_matrix(b, d, l), printed, rtol=1e-15)
    inv_printed = np.array(
        [
            [0, 1 / (2 * b * l), -1 / (4 * d), 1 / (4 * b)],
            [0, -1 / (2 * b * l), -1 / (4 * d), 1 / (4 * b)],
            [-1 / (2 * b * l), 0, 1 / (4 * d), 1 / (4 * b)],
            [1 / (2 * b * l), 0, 1 / (4 * d), 1 / (4 * b)],
        ]
    )
    assert_allclose(
        np.linalg.inv(printed), inv_printed, rtol=1e-12, atol=1e-12 * np.abs(inv_printed).max()
    )


# --- drag, wind ----------------------------------------------------------------------------


def test_wind_drag_on_a_hovering_vehicle():
    """Eq. 3-54 and 3-37: a wind from the North at 5 m/s at 100 m reaches 5 (50/100)^0.1 m/s at
    50 m and pushes a hovering vehicle South with 0.5 rho C_D A_D V^2 / m."""
    cfg = dataclasses.replace(
        Config(), environment=dataclasses.replace(Config().environment, wind=Wind(speed_ref=5.0))
    )
    p = pack_plant_params(cfg, 1)[0]
    x = hover_state(cfg, 0, 0, 50.0)
    u_m = [steady_motor_input(p, om, 50.0) for om in x[X_OMEGA:]]
    xd = xdot(cfg, x, u_m)
    v = 5.0 * 0.5**0.1
    expected = -0.5 * density_at(50.0, p) * 0.5 * 0.0025 * v**2 / 0.5
    assert xd[3] == pytest.approx(expected, rel=1e-12)
    assert abs(xd[4]) < 1e-15


# --- platform and touchdown ----------------------------------------------------------------


def heaving_config(amplitude=0.5, period=6.0) -> Config:
    plat = Platform(deck_height=0.5, radius=1.0, waves=(Wave(amplitude=amplitude, period=period),))
    return dataclasses.replace(
        Config(), environment=dataclasses.replace(Config().environment, platform=plat)
    )


def test_platform_heave_is_eq_3_55():
    cfg = heaving_config()
    p = pack_plant_params(cfg, 2)
    t = np.array([0.0, 1.5, 3.0])
    assert_allclose(
        platform_height(t, p)[:, 0], 0.5 + 0.5 * np.cos(2 * np.pi / 6.0 * t), atol=1e-15
    )


def test_the_logged_deck_and_thrusts_are_the_full_sums_to_the_bit():
    """The logged deck height and rate sum only the first multiple of 8 of the 64 heave slots
    that holds every nonzero component (issue 13: a 200-mission log summed 64 slots for 3
    components, 5.8 s of 22); over 300 random seas of 1 to 64 components they equal the sum
    over all 64 slots bit for bit. The logged rotor thrusts, now one compiled loop, equal
    the Python loop they replaced, term for term, bit for bit."""
    from buoyland.plant.dynamics import logged_rotor_thrusts
    from buoyland.plant.environment import density_at, platform_rate, surface_below
    from buoyland.plant.layout import MAX_WAVES, P_CT, P_PLAT_H, P_R, P_ROTOR_H, P_WAVES

    rng = np.random.default_rng(13)
    base = pack_plant_params(heaving_config(), 4)
    for _ in range(300):
        p = base.copy()
        p[:, P_WAVES : P_WAVES + 3 * MAX_WAVES] = 0.0
        m = int(rng.integers(1, MAX_WAVES + 1))
        w = p[:, P_WAVES : P_WAVES + 3 * m].reshape(4, m, 3)
        w[..., 0] = rng.uniform(0.0, 1.0, (4, m))
        w[..., 1] = rng.uniform(0.3, 2.0, (4, m))
        w[..., 2] = rng.uniform(0.0, 6.3, (4, m))
        t = rng.uniform(0.0, 300.0, 20)
        waves = p[:, P_WAVES : P_WAVES + 3 * MAX_WAVES].reshape(4, MAX_WAVES, 3)
        arg = waves[..., 1] * t[:, None, None] + waves[..., 2]
        full_h = p[:, P_PLAT_H] + np.sum(waves[..., 0] * np.cos(arg), axis=-1)
        full_r = -np.sum(waves[..., 0] * waves[..., 1] * np.sin(arg), axis=-1)
        np.testing.assert_array_equal(platform_height(t, p), full_h)
        np.testing.assert_array_equal(platform_rate(t, p), full_r)
    row = base[0]
    states = np.zeros((50, NX))
    states[:, 0:2] = rng.uniform(-1.5, 1.5, (50, 2))  # over the deck and off it
    states[:, 2] = -rng.uniform(0.3, 3.0, 50)
    states[:, 6:8] = rng.uniform(-0.2, 0.2, (50, 2))
    states[:, 12:16] = rng.uniform(300.0, 600.0, (50, 4))
    t = np.linspace(0.0, 4.9, 50)
    expected = np.empty((50, 4))
    for i in range(50):
        s = states[i]
        h = -s[2]
        b = row[P_CT] * density_at(h, row) * math.pi * row[P_R] ** 4
        surface, _ = surface_below(float(t[i]), s[0], s[1], row)
        rotor = h + row[P_ROTOR_H] * math.cos(s[7]) * math.cos(s[6])
        expected[i] = b * s[12:16] ** 2 * ground_effect_ratio(rotor - surface, row[P_R])
    np.testing.assert_array_equal(logged_rotor_thrusts(t, states, row), expected)


@pytest.mark.parametrize("north, outcome", [(0.2, LANDED), (3.0, SEA)])
def test_touchdown_found_within_the_step(north, outcome):
    """Descending onto the heaving deck (or beside it, onto the sea): the event is found inside
    the RK4 step, the underside is on the surface to 1e-9 m at the reported instant, and the
    vehicle is frozen there."""
    cfg = heaving_config()
    p = pack_plant_params(cfg, 1)[0]
    x0 = hover_state(cfg, north, 0, 3.0)
    u = steady_motor_input(p, x0[X_OMEGA], 3.0)
    sim = OpenLoop(cfg, x0, [0.9 * u] * 4)
    sim.run(10.0)
    assert sim.status[0] == outcome
    te = sim.event_t[0]
    c, over_deck = clearance(sim.event_x[0], te, p)
    assert abs(c) < 1e-9
    assert over_deck == (outcome == LANDED)
    plant_step = 0.005
    assert abs(te / plant_step - round(te / plant_step)) > 1e-6  # not rounded to a step
    frozen = sim.x.copy()
    sim.status[0] = LANDED
    sim.run(0.1)
    assert_allclose(sim.x, frozen)


def test_touchdown_state_is_the_integrated_state():
    """The touchdown state is the RK4 integration to the touchdown instant, not an
    interpolation: it equals RK4 over the same full steps followed by one step of the
    remaining length (to round-off)."""
    from buoyland.plant.dynamics import rk4

    cfg = heaving_config(amplitude=0.0)
    p = pack_plant_params(cfg, 1)[0]
    x0 = hover_state(cfg, 0, 0, 2.0)
    u = np.full(4, 0.8 * steady_motor_input(p, x0[X_OMEGA], 2.0))
    sim = OpenLoop(cfg, x0, u, nsub=1)
    sim.run(10.0)
    te = sim.event_t[0]
    x = x0.copy()
    work, out = np.zeros((6, NX)), np.zeros(NX)
    k = int(te // 0.01)
    for i in range(k):
        rk4(x, u, p, i * 0.01, 0.01, work, out)
        x = out.copy()
    rk4(x, u, p, k * 0.01, te - k * 0.01, work, out)
    assert_allclose(sim.event_x[0], out, rtol=1e-9, atol=1e-12)
    assert sim.event_x[0, 5] > 1.0  # it really was falling: a sink rate at touchdown


# --- batch = one at a time; epsilon ----------------------------------------------------------


def test_batch_equals_one_at_a_time():
    """Vehicles of different masses and inertias in one batch follow exactly the trajectories
    they follow alone (no cross-talk through the batch)."""
    cfgs = [
        with_overrides(Config(), {"uncertainty.mass": m, "uncertainty.inertia": i})
        for m, i in ((1.0, 1.0), (1.25, 1.0), (0.9, 2.0))
    ]
    x0 = hover_state(Config(), 0, 0, 20.0)
    p0 = pack_plant_params(Config(), 1)[0]
    u = [steady_motor_input(p0, x0[X_OMEGA], 20.0) * f for f in (1.0, 1.002, 0.998, 1.0)]
    batch = OpenLoop(cfgs[0], x0, u)
    batch.params = np.vstack([pack_plant_params(c, 1) for c in cfgs])
    batch.x = np.tile(x0, (3, 1))
    batch.u = np.tile(u, (3, 1))
    batch.status = np.zeros(3, dtype=np.int64)
    batch.event_t = np.full(3, np.nan)
    batch.event_x = np.full((3, NX), np.nan)
    batch.work = np.zeros((3, 6, NX))
    batch.run(2.0)
    for n, c in enumerate(cfgs):
        alone = OpenLoop(c, x0, u).run(2.0)
        np.testing.assert_array_equal(batch.x[n], alone)
    assert not np.allclose(batch.x[0], batch.x[1])
    assert (batch.status == FLYING).all()


def test_vehicle_defaults_table_a1():
    v = Vehicle()
    assert (v.mass, v.ixx, v.iyy, v.izz) == (0.5, 0.005, 0.005, 0.0095)
    assert (v.drag_coefficient, v.drag_area, v.thrust_coefficient, v.moment_coefficient) == (
        0.5, 0.0025, 0.08, 0.02)  # fmt: skip
    assert (v.rotor_radius, v.arm_length, v.rotor_inertia) == (0.1, 0.15, 6e-7)


def _scattered_batch(
    n: int, seed: int, sea: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """``n`` vehicles in a 4 m/s wind about a heaving deck: some over it and sinking
    onto it, some beside it, some tumbling toward the flip limit; their rows, states and
    motor inputs. With ``sea``, every other vehicle has turbulence (gusts of about 1 m/s
    and 1 rad/s, drawn) and landing-gear feet, as the sea world's have."""
    cfg = with_overrides(heaving_config(amplitude=0.3, period=5.0), {
        "environment.wind.speed_ref": 4.0, "uncertainty.mass": 1.1,
    })  # fmt: skip
    rng = np.random.default_rng(seed)
    params = pack_plant_params(cfg, n)
    if sea:
        rough = with_overrides(cfg, {"environment.turbulence.model": "dryden",
                                     "vehicle.landing_gear.model": "feet"})  # fmt: skip
        params[1::2] = pack_plant_params(rough, n)[1::2]
        params[1::2, P_GUST : P_GUST + 5] = rng.normal(0.0, 1.0, (len(params[1::2]), 5))
        params[1::2, P_GUST_CHI] = rng.uniform(-math.pi, math.pi, len(params[1::2]))
    params[:, P_MASS] *= 1.0 + 0.05 * rng.standard_normal(n)
    x = np.tile(hover_state(cfg, 0.0, 0.0, 1.5), (n, 1))
    x[:, 0:2] = rng.uniform(-1.6, 1.6, (n, 2))  # the deck's radius is 1 m
    x[:, 2] = -rng.uniform(0.7, 3.0, n)
    x[:, 3:6] = rng.normal(0.0, 0.8, (n, 3))
    x[:, 6:9] = rng.normal(0.0, 0.3, (n, 3))
    x[:, 9:12] = rng.normal(0.0, 1.0, (n, 3))
    x[: n // 8, 9] = 25.0  # rolling hard: these flip within the run
    x[:, 12:16] *= rng.uniform(0.9, 1.05, (n, 4))
    u = np.full((n, 4), steady_motor_input(params[0], x[0, X_OMEGA], 1.5))
    u *= rng.uniform(0.85, 1.05, (n, 4))
    return params, x, u


@pytest.mark.parametrize("sea", [False, True])
def test_rk4_with_the_vehicles_innermost_is_the_scalar_one_to_the_bit(sea):
    """An RK4 step of a block of vehicles stored with the vehicles innermost (the batch
    step's fast path, its arithmetic run several vehicles at a time) gives rk4_on's numbers
    exactly, over the deck (its planes given, as step_one gives them) and beside it; with a
    few angles past the range of the widened cosine and sine (the library's then)."""
    from buoyland.core.trig import REDUCED_RANGE
    from buoyland.plant.dynamics import (
        BLOCK,
        W_PL,
        W_ROWS,
        W_XN,
        _load_block,
        _rk4_block,
        _stage_planes,
        rk4_on,
    )  # fmt: skip
    from buoyland.plant.environment import over_deck_p

    params, x, u = _scattered_batch(BLOCK, 3, sea)
    assert (params[:, P_TURB] != 0).sum() == (BLOCK // 2 if sea else 0)
    x[:3, 8] += 2.0 * REDUCED_RANGE  # a yaw far past the range
    t, h = 1.37, 0.005
    near = np.array([over_deck_p(r[0], r[1], p) for r, p in zip(x, params, strict=True)])
    assert 10 < near.sum() < 54  # both kinds in the block
    want = np.zeros((BLOCK, NX))
    w = np.zeros(W_ROWS * BLOCK)
    _load_block(w, x, u, params, np.arange(BLOCK), BLOCK)
    for n in range(BLOCK):
        planes = _stage_planes(t, h, params[n], near[n])
        if near[n]:
            for k in range(3):
                for i in range(3):
                    w[(W_PL + 3 * k + i) * BLOCK + n] = planes[k][i]
        rk4_on(x[n], u[n], params[n], t, h, np.zeros((5, NX)), want[n], *planes)
    _rk4_block(w, params, np.arange(BLOCK), BLOCK, t, h, sea)
    got = w[W_XN * BLOCK : (W_XN + NX) * BLOCK].reshape(NX, BLOCK).T
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("sea", [False, True])
def test_batch_step_is_the_one_at_a_time_step_to_the_bit(sea):
    """150 vehicles (three blocks, the last part full) stepped as a batch, the vehicles
    innermost, end as each does stepped alone by step_one: the same states, outcomes, event
    times and event states to the bit, through touchdowns on the deck and in the sea, and
    flips, found inside a control step; at sea, half with turbulence and feet, which go on
    on the deck one at a time."""
    from buoyland.plant.dynamics import (
        CONTACT,
        CONTACT_REFINE,
        FLIPPED,
        ON_DECK,
        contact_phase,
        step_batch,
        step_one,
    )  # fmt: skip

    n, dt, nsub = 150, 0.01, 2
    params, x0, u = _scattered_batch(n, 4, sea)
    assert (params[:, P_CONTACT] != 0).sum() == (n // 2 if sea else 0)
    x = x0.copy()
    status = np.zeros(n, dtype=np.int64)
    ev_t, ev_x = np.full(n, np.nan), np.full((n, NX), np.nan)
    work = np.zeros((n, 6, NX))
    ref_x, ref_status = x0.copy(), np.zeros(n, dtype=np.int64)
    ref_t, ref_ev = np.full(n, np.nan), np.full((n, NX), np.nan)
    w1 = np.zeros((6, NX))
    ref_params = params.copy()  # a touchdown on feet marks its row
    for k in range(150):
        step_batch(x, u, params, k * dt, dt, nsub, status, ev_t, ev_x, work)
        for i in range(n):
            if ref_status[i] == CONTACT:
                ref_status[i] = contact_phase(ref_x[i], ref_params[i], k * dt, dt,
                                              nsub * CONTACT_REFINE, w1, ref_t[i])  # fmt: skip
            elif ref_status[i] == FLYING:
                ref_status[i], te = step_one(ref_x[i], u[i], ref_params[i], k * dt, dt, nsub,
                                             w1, ref_ev[i])  # fmt: skip
                if ref_status[i] != FLYING:
                    ref_t[i] = te
    np.testing.assert_array_equal(status, ref_status)
    np.testing.assert_array_equal(x, ref_x)
    np.testing.assert_array_equal(ev_t, ref_t)
    np.testing.assert_array_equal(ev_x, ref_ev)
    outcomes = {int(c): int((status == c).sum()) for c in np.unique(status)}
    on_deck = sum(outcomes.get(c, 0) for c in ON_DECK)
    assert on_deck > 10 and outcomes.get(SEA, 0) > 10, outcomes
    assert outcomes.get(FLIPPED, 0) > 5 and outcomes.get(FLYING, 0) > 0, outcomes
    if sea:  # feet on the deck: the contact phase, one at a time, and its outcomes
        assert sum(outcomes.get(c, 0) for c in ON_DECK if c != LANDED) >= 3, outcomes
