"""The true plant's parameter row and trim state, packed from a config (Eq. 3-56..3-60).

:mod:`buoyland.plant.layout` names the row's columns; this module fills them, applying the
uncertainty multipliers, so the row *is* the plant. Controllers build their own nominal
parameters from the config without them.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Config
from .environment import gravity, isa_density
from .layout import (
    G_WAVE,
    MAX_WAVES,
    NP,
    NX,
    P_ARM,
    P_CDAD,
    P_CMQ,
    P_CONTACT,
    P_CT,
    P_DECK_TILT,
    P_DECK_TOP,
    P_DECK_WN,
    P_DECK_ZETA,
    P_ETA_R3_JT,
    P_FOOT_C,
    P_FOOT_K,
    P_FOOT_MU,
    P_FOOT_R,
    P_G0,
    P_GEAR,
    P_GSIGN,
    P_GUST_CHI,
    P_GYRO,
    P_INFLOW,
    P_IXX,
    P_IYY,
    P_IZZ,
    P_JR,
    P_KM,
    P_LAPSE,
    P_MASS,
    P_MDIST,
    P_NWAVES,
    P_PLAT_E,
    P_PLAT_H,
    P_PLAT_N,
    P_PLAT_R,
    P_R,
    P_RE,
    P_RGAS,
    P_RHO0,
    P_ROTOR_H,
    P_SETTLE,
    P_SLOPE_COS,
    P_SLOPE_SIN,
    P_TAU,
    P_TISA,
    P_TMSL,
    P_TURB,
    P_TURB_SPAN,
    P_TURB_VMIN,
    P_TURB_W20,
    P_UMAX,
    P_WAVE_COS,
    P_WAVE_DIR,
    P_WAVE_SIN,
    P_WAVES,
    P_WIND_COS,
    P_WIND_DIR,
    P_WIND_H,
    P_WIND_HMIN,
    P_WIND_P,
    P_WIND_SIN,
    P_WIND_V,
    X_OMEGA,
    X_POS,
)
from .sea import sea_components
from .turbulence import INTENSITY_W20, inflow_factor

__all__ = ["hover_state", "pack_plant_params", "steady_input", "wave_slope_terms"]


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
    row = np.zeros(NP)  # (P_ROT_H 0: the deck's rotations are filled at the first step)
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
        row[P_WAVE_COS], row[P_WAVE_SIN] = math.cos(row[P_WAVE_DIR]), math.sin(row[P_WAVE_DIR])
        gains = []
        for i, (a, w, _) in enumerate(waves):
            gain, lag = wave_slope_terms(a, w, row[P_DECK_WN], row[P_DECK_ZETA])
            row[P_SLOPE_SIN + i], row[P_SLOPE_COS + i] = gain * math.cos(lag), -gain * math.sin(lag)
            gains.append(abs(gain))
    # the deck's highest point: every heave component at its crest and every slope term at
    # its largest (a k |H(w)|, buoyland.plant.environment.deck_slope_p) across the radius
    top = plat.deck_height + sum(abs(a) for a, _, _ in waves)
    if motion.model == "slope":
        top += plat.radius * sum(gains)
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
        row[P_TURB] = 1.0
        row[P_TURB_W20] = INTENSITY_W20.get(turb.intensity, -1.0)
        row[P_TURB_VMIN] = turb.min_airspeed
        row[P_TURB_SPAN] = turb.span if turb.span > 0 else 2.0 * v.arm_length
        row[P_INFLOW] = inflow_factor(turb.blade_solidity, turb.blade_lift_slope,
                                      v.thrust_coefficient, v.rotor_radius)  # fmt: skip
        row[P_GUST_CHI] = math.radians(wind.direction_deg) + math.pi
    return np.tile(row, (n, 1))


def hover_state(cfg: Config, north: float, east: float, altitude: float) -> np.ndarray:
    """A state at rest at ``altitude`` (m above MSL) with every rotor at the hover speed of
    the *true* plant there, out of ground effect (Eq. 7-113 with b at the local density)."""
    p = pack_plant_params(cfg, 1)[0]
    rho = isa_density(altitude, p[P_TMSL], p[P_RHO0], p[P_TISA], p[P_LAPSE], p[P_RGAS], p[P_G0])
    g = gravity(altitude, p[P_G0], p[P_RE])
    b = p[P_CT] * rho * math.pi * p[P_R] ** 4
    x = np.zeros(NX)
    x[X_POS : X_POS + 3] = (north, east, -altitude)
    x[X_OMEGA : X_OMEGA + 4] = math.sqrt(p[P_MASS] * g / (4.0 * b))
    return x
