"""Array layouts of the batched plant: the state vector and the per-vehicle parameter row.

The engine steps ``N`` vehicles at once. Their states live in one ``(N, NX)`` array and their
(true, uncertain) parameters in one ``(N, NP)`` array, so the compiled kernels read plain
floats and never touch Python objects. The index names below are the only place the layout
is written down; everything else uses them.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Config

__all__ = [
    "CONTACT_PHASE",
    "NX",
    "X_POS",
    "X_VEL",
    "X_EUL",
    "X_RATE",
    "X_OMEGA",
    "STATE_NAMES",
    "MAX_WAVES",
    "NP",
    "pack_plant_params",
]

# --- state: NED position, body velocity, Euler angles 3-2-1, body rates, rotor speeds -------
X_POS = 0  # x, y, z (NED, m)
X_VEL = 3  # u, v, w (body, m/s)
X_EUL = 6  # phi, theta, psi (rad)
X_RATE = 9  # p, q, r (body, rad/s)
X_OMEGA = 12  # Omega_1..4 (rad/s), rotor order of buoyland.plant.rotors
NX = 16
STATE_NAMES = (
    "x", "y", "z", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r",
    "omega1", "omega2", "omega3", "omega4",
)  # fmt: skip

# --- parameters --------------------------------------------------------------------------
#: heave components a parameter row holds: the thesis's three sinusoids, or the components of a
#: sea spectrum (:mod:`buoyland.plant.sea`)
MAX_WAVES = 64
(
    P_MASS, P_IXX, P_IYY, P_IZZ, P_JR, P_CDAD, P_CT, P_CMQ, P_R, P_ARM, P_GEAR, P_ROTOR_H,
    P_TAU, P_KM, P_ETA_R3_JT, P_UMAX, P_GYRO,
    P_RHO0, P_TISA, P_LAPSE, P_RGAS, P_G0, P_RE, P_TMSL,
    P_WIND_V, P_WIND_H, P_WIND_P, P_WIND_DIR, P_WIND_HMIN,
    P_PLAT_N, P_PLAT_E, P_PLAT_H, P_PLAT_R,
    P_GSIGN,
) = range(34)  # fmt: skip
# P_GSIGN: four coefficients c_i of the gyro residual rate Omega_r = sum c_i Omega_i (Eq. 3-31)
P_MDIST = P_GSIGN + 4  # three constant body disturbance moments (N m)
# turbulence (:mod:`buoyland.plant.turbulence`): the current gust, held over a control step --
# linear (N, E, D, m/s) and angular about the wind axes (p, q, r, rad/s), the bearing the mean
# wind blows toward (rad), and the rotor-inflow thrust factor; then the filter's settings
P_GUST = P_MDIST + 3
P_GUST_CHI = P_GUST + 6
P_INFLOW = P_GUST + 7
P_TURB = P_GUST + 8  # 0: no turbulence, 1: Dryden
P_TURB_W20 = P_GUST + 9  # wind at 6.1 m (20 ft) setting the intensity; < 0: from the wind profile
P_TURB_VMIN = P_GUST + 10  # least convection speed (m/s)
P_TURB_SPAN = P_GUST + 11  # rotor span b (m)
P_NOISE_SEED = P_GUST + 12  # the vehicle's noise key (seed, vehicle number), as the sensors'
P_NOISE_ID = P_GUST + 13
# deck motion (:func:`buoyland.plant.environment.deck_slope_p`): 1 when the deck rolls and
# pitches with the wave slope, the bearing the waves travel toward (rad), the buoy's natural
# frequency (rad/s) and damping ratio
P_DECK_TILT = P_GUST + 14
P_WAVE_DIR = P_GUST + 15
P_DECK_WN = P_GUST + 16
P_DECK_ZETA = P_GUST + 17
# touchdown contact (:mod:`buoyland.plant.contact`): 1 when the feet meet the deck (in
# flight: the first touch ends the flight, so no contact force acts before it), 2 once a
# vehicle is in the contact phase (the feet's forces act); their stiffness (N/m per foot),
# damping (N s/m), friction coefficient, the time the contact phase lasts before the outcome
# is judged (s); then the phase's bookkeeping for each vehicle
P_CONTACT = P_GUST + 18
#: :data:`P_CONTACT` of a vehicle on its feet: the contact forces act
CONTACT_PHASE = 2.0
P_FOOT_K = P_GUST + 19
P_FOOT_C = P_GUST + 20
P_FOOT_MU = P_GUST + 21
P_SETTLE = P_GUST + 22
P_FOOT_R = P_GUST + 23  # feet radius from the centre, under the rotor arms (m)
P_LIFT = P_GUST + 24  # highest lowest-foot clearance since the first contact (m)
P_DECK_TOP = P_GUST + 25  # the highest the deck can reach anywhere (m above MSL): no foot
# can touch while the centre of mass is higher than this plus the feet's reach
P_NWAVES = P_GUST + 26  # heave components in use
P_WAVES = P_GUST + 27
# waves: amplitude, angular frequency, phase for each of MAX_WAVES components
# then, with the deck following the waves, each component's slope gain a k |H(w)| and the
# phase lag of H(w) (:func:`wave_slope_terms`): constants of the row, not of the time
P_WAVE_GAIN = P_WAVES + 3 * MAX_WAVES
P_WAVE_LAG = P_WAVE_GAIN + MAX_WAVES
# the cosine and sine of the wind's direction (P_WIND_DIR), constants of the row
P_WIND_COS = P_WAVE_LAG + MAX_WAVES
P_WIND_SIN = P_WIND_COS + 1
NP = P_WIND_SIN + 1
#: gravity of the deep-water dispersion relation k = w^2 / g (m/s^2)
G_WAVE = 9.80665


def wave_slope_terms(a: float, w: float, wn: float, zeta: float) -> tuple[float, float]:
    """The slope gain ``a k |H(w)|`` (k = w^2 / g) and the phase lag ``arg H(w)`` of one heave
    component ``a cos(w t + phase)`` on a buoy of natural frequency ``wn`` (rad/s) and damping
    ratio ``zeta``, ``H(w) = 1 / (1 - r^2 + 2 j zeta r)``, ``r = w / wn``
    (:func:`buoyland.plant.environment.deck_slope_p`)."""
    r = w / wn
    re, im = 1.0 - r * r, 2.0 * zeta * r
    return a * (w * w / G_WAVE) / math.sqrt(re * re + im * im), math.atan2(im, re)


def steady_input(omega: float, km: float, tau: float, d: float, eta_r3_jt: float) -> float:
    """Eq. 7-111: the motor input that holds rotor speed ``omega`` in steady state."""
    return km * (omega + d * tau / eta_r3_jt * omega * omega)


def pack_plant_params(cfg: Config, n: int = 1) -> np.ndarray:
    """The ``(n, NP)`` true-plant parameter rows for ``n`` copies of ``cfg``.

    The uncertainty multipliers of ``cfg.uncertainty`` are applied here (Eq. 3-56..3-60):
    this array is the *plant*; controllers build their own nominal parameters from the
    config without them.
    """
    v, a, env, eps = cfg.vehicle, cfg.actuator, cfg.environment, cfg.uncertainty
    atm, wind, plat = env.atmosphere, env.wind, env.platform
    row = np.zeros(NP)
    row[P_MASS] = v.mass * eps.mass
    row[P_IXX] = v.ixx * eps.inertia
    row[P_IYY] = v.iyy * eps.inertia
    row[P_IZZ] = v.izz * eps.inertia
    row[P_JR] = v.rotor_inertia
    row[P_CDAD] = v.drag_coefficient * v.drag_area
    row[P_CT] = v.thrust_coefficient
    row[P_CMQ] = v.moment_coefficient
    row[P_R] = v.rotor_radius
    row[P_ARM] = v.arm_length
    row[P_GEAR] = v.gear_height
    row[P_ROTOR_H] = v.rotor_plane_height
    row[P_TAU] = a.time_constant * eps.motor_time_constant
    row[P_KM] = a.torque_constant * eps.motor_torque_constant
    row[P_ETA_R3_JT] = a.efficiency * a.reduction_ratio**3 * a.total_inertia
    # The saturation is a property of the electronics: the input that holds omega_max on the
    # *nominal* motor at ISA density (Eq. 7-111); uncertain motors then reach another speed.
    d_nom = v.moment_coefficient * atm.rho0 * math.pi * v.rotor_radius**5
    row[P_UMAX] = steady_input(
        a.omega_max, a.torque_constant, a.time_constant, d_nom, row[P_ETA_R3_JT]
    )
    row[P_GYRO] = eps.gyro
    row[P_GSIGN : P_GSIGN + 4] = (
        (-1.0, -1.0, 1.0, 1.0) if v.gyro_residual == "physical" else (-1.0, 1.0, -1.0, 1.0)
    )
    dist = env.disturbance
    row[P_MDIST : P_MDIST + 3] = (dist.moment_x, dist.moment_y, dist.moment_z)
    row[P_RHO0] = atm.rho0
    row[P_TISA] = atm.isa_temperature
    row[P_LAPSE] = atm.lapse_rate
    row[P_RGAS] = atm.gas_constant
    row[P_G0] = atm.g0
    row[P_RE] = atm.earth_radius
    row[P_TMSL] = atm.msl_temperature_c + 273.15
    row[P_WIND_V] = wind.speed_ref
    row[P_WIND_H] = wind.height_ref
    row[P_WIND_P] = wind.exponent
    row[P_WIND_DIR] = math.radians(wind.direction_deg)
    row[P_WIND_COS], row[P_WIND_SIN] = math.cos(row[P_WIND_DIR]), math.sin(row[P_WIND_DIR])
    row[P_WIND_HMIN] = wind.min_height
    row[P_PLAT_N] = plat.north
    row[P_PLAT_E] = plat.east
    row[P_PLAT_H] = plat.deck_height
    row[P_PLAT_R] = plat.radius
    waves = [(w.amplitude, 2.0 * math.pi / w.period, math.radians(w.phase_deg)) for w in plat.waves]
    if env.sea.spectrum != "none":
        from .sea import sea_components

        waves += sea_components(env.sea)
    if len(waves) > MAX_WAVES:
        raise ValueError(
            f"environment: {len(waves)} heave components (platform.waves and sea.components); "
            f"at most {MAX_WAVES} are supported"
        )
    row[P_NWAVES] = len(waves)
    for i, (a, w, ph) in enumerate(waves):
        row[P_WAVES + 3 * i] = a
        row[P_WAVES + 3 * i + 1] = w
        row[P_WAVES + 3 * i + 2] = ph
    motion = plat.motion
    if motion.model == "slope":
        row[P_DECK_TILT] = 1.0
        row[P_WAVE_DIR] = math.radians(motion.wave_direction_deg) + math.pi  # from -> toward
        row[P_DECK_WN] = 2.0 * math.pi / motion.natural_period
        row[P_DECK_ZETA] = motion.damping
        for i, (a, w, _) in enumerate(waves):
            gain, lag = wave_slope_terms(a, w, row[P_DECK_WN], row[P_DECK_ZETA])
            row[P_WAVE_GAIN + i], row[P_WAVE_LAG + i] = gain, lag
    # the deck's highest point: every heave component at its crest and every slope term at
    # its largest (a k |H(w)|, buoyland.plant.environment.deck_slope_p) across the radius
    top = plat.deck_height + sum(abs(a) for a, _, _ in waves)
    if motion.model == "slope":
        top += plat.radius * float(np.abs(row[P_WAVE_GAIN : P_WAVE_GAIN + len(waves)]).sum())
    row[P_DECK_TOP] = top
    gear = v.landing_gear
    if gear.model == "feet":
        row[P_CONTACT] = 1.0
        row[P_FOOT_K] = gear.stiffness
        row[P_FOOT_C] = gear.damping
        row[P_FOOT_MU] = gear.friction
        row[P_SETTLE] = gear.settle_time
        row[P_FOOT_R] = gear.foot_radius if gear.foot_radius > 0 else v.arm_length
    turb = env.turbulence
    if turb.model != "none":
        from .turbulence import INTENSITY_W20, inflow_factor

        row[P_TURB] = 1.0
        row[P_TURB_W20] = INTENSITY_W20.get(turb.intensity, -1.0)
        row[P_TURB_VMIN] = turb.min_airspeed
        row[P_TURB_SPAN] = turb.span if turb.span > 0 else 2.0 * v.arm_length
        row[P_INFLOW] = inflow_factor(turb.blade_solidity, turb.blade_lift_slope,
                                      v.thrust_coefficient, v.rotor_radius)  # fmt: skip
        row[P_GUST_CHI] = math.radians(wind.direction_deg) + math.pi
    return np.tile(row, (n, 1))
