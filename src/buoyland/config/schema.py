"""Typed parameter sets with the defaults of the reference (``PARAMETERS.md``).

Every number the physics needs lives here, as a field of a frozen dataclass with its unit
and the rule it must obey. The core reads these objects only; validation happens once, at
the boundary (:mod:`buoyland.config.io`), and constructing a dataclass directly also checks
its rules in ``__post_init__``.

Values and their sources:

* :class:`Vehicle` -- Table A-1.
* :class:`Actuator` -- Table A-2 as read in ``PARAMETERS.md``; ``efficiency`` and
  ``reduction_ratio`` lost their values in the extraction and are *inferred* (0.9 and 4, the
  model the thesis inherits from Bouabdallah 2007); ``omega_max`` is not in the reference.
* :class:`Atmosphere` -- Eq. 3-51..3-53.
* :class:`Wind` -- Eq. 3-54.
* :class:`Platform` -- Eq. 3-55.
* :class:`Uncertainty` -- Section 3-11, Eq. 3-56..3-60.
* :class:`LinearGains` -- Table E-1, gains from Eq. 7-101.
* :class:`Sensors` -- Appendix A-1.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "Rule",
    "MissionThresholds",
    "ConfigError",
    "Vehicle",
    "LandingGear",
    "DeckMotion",
    "Actuator",
    "Atmosphere",
    "Wind",
    "Wave",
    "Platform",
    "Disturbance",
    "Turbulence",
    "Sea",
    "Environment",
    "Uncertainty",
    "LinearGains",
    "ControlLimits",
    "CommandFilters",
    "Incremental",
    "HoverLoop",
    "ALLOCATIONS",
    "Controller",
    "SensorSpec",
    "Sensors",
    "SensorFaults",
    "Estimation",
    "Simulation",
    "Config",
    "UNCERTAINTY_FIELDS",
    "Tune",
    "tunable_fields",
]


class ConfigError(ValueError):
    """A parameter broke its rule. ``field`` is the dotted path, e.g. ``vehicle.mass``."""

    def __init__(self, field_path: str, message: str) -> None:
        self.field = field_path
        self.message = message
        super().__init__(f"{field_path}: {message}")


#: the magnitudes a nonzero numeric parameter may have (SI units)
MIN_MAGNITUDE, MAX_MAGNITUDE = 1e-9, 1e9


#: mission.deck_strategy -> (the deck model of the relative descent, the landing rule)
DECK_STRATEGIES = ("thesis", "ar", "components", "lull", "deck-state")
#: the named presets: "world" = the preset of the world flown (thesis or sea)
PRESETS = ("world", "thesis", "sea")

@dataclass(frozen=True)
class Rule:
    """The admissible range of a number. ``gt``/``lt`` are exclusive, ``ge``/``le`` inclusive."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None

    def check(self, path: str, value: float) -> None:
        if not math.isfinite(value):
            raise ConfigError(path, f"must be a finite number, got {value!r}")
        if abs(value) > MAX_MAGNITUDE or 0.0 < abs(value) < MIN_MAGNITUDE:
            # no quantity of this vehicle and its world comes near these in SI units; beyond
            # them the model's powers, products and quotients overflow
            raise ConfigError(
                path,
                f"must be 0 or within {MIN_MAGNITUDE:g}..{MAX_MAGNITUDE:g} in magnitude, "
                f"got {value:g}",
            )
        if self.gt is not None and not value > self.gt:
            raise ConfigError(path, f"must be > {self.gt:g}, got {value:g}")
        if self.ge is not None and not value >= self.ge:
            raise ConfigError(path, f"must be >= {self.ge:g}, got {value:g}")
        if self.lt is not None and not value < self.lt:
            raise ConfigError(path, f"must be < {self.lt:g}, got {value:g}")
        if self.le is not None and not value <= self.le:
            raise ConfigError(path, f"must be <= {self.le:g}, got {value:g}")

    def describe(self) -> str:
        parts = []
        for sym, val in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le)):
            if val is not None:
                parts.append(f"{sym} {val:g}")
        return ", ".join(parts) or "any finite value"


POSITIVE = Rule(gt=0.0)
NONNEG = Rule(ge=0.0)


@dataclass(frozen=True)
class Tune:
    """What ``buoyland tune`` may do with a field: search it over ``low..high``
    (log-uniform: the gains are time constants and natural frequencies, whose effect goes
    with their ratio), for the ``controllers`` that read it, setting the fields of
    ``moves_with`` (in the same section) to the same value (the lateral and longitudinal
    loops of the symmetric vehicle stay one design)."""

    low: float
    high: float
    controllers: tuple[str, ...] = ("lin", "bks", "ibks")
    moves_with: tuple[str, ...] = ()
    #: a field whose 0 means "as that field" (in the same section): the search starts there
    zero_means: str = ""


def num(default: float, unit: str, doc: str, rule: Rule = POSITIVE, tune: Tune | None = None
        ) -> Any:  # fmt: skip
    """A numeric field with its unit, description and admissible range, and (``tune``) the
    range over which the tuner may search it."""
    meta = {"unit": unit, "doc": doc, "rule": rule}
    if tune is not None:
        meta["tune"] = tune
    return field(default=default, metadata=meta)


def choice(default: str, choices: tuple[str, ...], doc: str) -> Any:
    """A field that takes one of ``choices`` (checked where the file is read, naming it)."""
    return field(default=default, metadata={"choices": choices, "doc": doc})


def _check_numbers(obj: Any, prefix: str = "") -> None:
    for f in dataclasses.fields(obj):
        rule = f.metadata.get("rule")
        if rule is not None:
            rule.check(prefix + f.name, float(getattr(obj, f.name)))


class _Checked:
    """Mixin: frozen dataclasses that validate their own numeric fields."""

    def __post_init__(self) -> None:
        _check_numbers(self, getattr(self, "_prefix", ""))


@dataclass(frozen=True)
class LandingGear(_Checked):
    """Touchdown contact (not in the reference, where touchdown is the underside crossing the
    deck and ends the run). ``feet``: four feet under the rotor arms meet the deck with a
    spring-damper normal force and regularised Coulomb friction; the motors are cut at the
    first contact and the run goes on for ``settle_time`` to see whether the vehicle stays,
    bounces, tips over or slides off (:mod:`buoyland.plant.contact`)."""

    model: str = choice(
        "point",
        ("point", "feet"),
        "touchdown: 'point' (the thesis: the underside crossing ends the run) or "
        "'feet' (four feet in contact with the deck)",
    )
    stiffness: float = num(800.0, "N/m", "normal stiffness of each foot (1.5 mm under weight)")
    damping: float = num(10.0, "N s/m", "normal damping of each foot (ratio 0.5 at a quarter mass)")
    friction: float = num(0.5, "-", "foot-deck friction coefficient", NONNEG)
    settle_time: float = num(2.0, "s", "contact phase judged for its outcome", Rule(gt=0, le=30))
    foot_radius: float = num(
        0.0, "m", "feet distance from the centre, under the rotor arms; 0 = the arm length", NONNEG
    )


@dataclass(frozen=True)
class Vehicle(_Checked):
    """Quadrotor airframe and rotors (Table A-1). Rotor layout: see :mod:`buoyland.plant.rotors`."""

    mass: float = num(0.5, "kg", "mass m")
    ixx: float = num(0.0050, "kg m^2", "moment of inertia about body x")
    iyy: float = num(0.0050, "kg m^2", "moment of inertia about body y")
    izz: float = num(0.0095, "kg m^2", "moment of inertia about body z")
    rotor_inertia: float = num(6e-7, "kg m^2", "inertia J_r of one rotor (Eq. 3-30)")
    drag_coefficient: float = num(0.5, "-", "structural drag coefficient C_D (Eq. 3-29)", NONNEG)
    drag_area: float = num(0.0025, "m^2", "structural drag area A_D (Eq. 3-29)", NONNEG)
    thrust_coefficient: float = num(0.08, "-", "rotor thrust coefficient C_T (Eq. 3-20)")
    moment_coefficient: float = num(0.02, "-", "rotor drag-moment coefficient C_MQ (Eq. 3-24)")
    rotor_radius: float = num(0.1, "m", "propeller radius R")
    arm_length: float = num(0.15, "m", "distance l from the centre of mass to each rotor")
    gear_height: float = num(
        0.10, "m", "height of the centre of mass above the underside (not in the reference)"
    )
    gyro_residual: str = choice(
        "physical",
        ("physical", "as_printed"),
        "rotor pairing of the gyro residual rate: 'physical' pairs the rotors of "
        "equal spin (-O1 - O2 + O3 + O4, buoyland numbering); 'as_printed' is Eq. 3-31 "
        "with the labels of Eq. 7-109 (-O1 + O2 - O3 + O4), which pairs rotors of opposite "
        "spin and is kept only to reproduce the thesis's gyro experiments",
    )
    rotor_plane_height: float = num(
        0.05,
        "m",
        "height of the rotor plane above the centre of mass (not in the reference)",
        Rule(),
    )
    landing_gear: LandingGear = field(default_factory=LandingGear)


@dataclass(frozen=True)
class Actuator(_Checked):
    """DC motor model, Eq. 3-39/3-40, values of Table A-2 as read in PARAMETERS.md."""

    time_constant: float = num(0.12, "s", "motor time constant tau (Eq. 3-40)")
    torque_constant: float = num(7.2e-4, "N m/A", "motor torque constant k_m")
    resistance: float = num(0.1, "Ohm", "motor internal resistance R_m")
    total_inertia: float = num(6e-7, "kg m^2", "total rotor inertia J_t seen by the motor")
    efficiency: float = num(0.9, "-", "motor efficiency eta (inferred, see docs)", Rule(gt=0, le=1))
    reduction_ratio: float = num(4.0, "-", "reduction ratio r (inferred, see docs)")
    omega_max: float = num(
        300.0, "rad/s", "rotor speed at full input; sets the input saturation via Eq. 7-111"
    )


@dataclass(frozen=True)
class Atmosphere(_Checked):
    """International Standard Atmosphere, Eq. 3-51..3-53."""

    rho0: float = num(1.225, "kg/m^3", "ISA sea-level density at the ISA temperature")
    isa_temperature: float = num(288.15, "K", "ISA sea-level temperature T0")
    lapse_rate: float = num(-0.0065, "K/m", "tropospheric lapse rate lambda_trop", Rule(lt=0))
    gas_constant: float = num(287.05, "J/(kg K)", "specific gas constant of air R")
    g0: float = num(9.80665, "m/s^2", "gravity at mean sea level")
    earth_radius: float = num(6367434.0, "m", "mean Earth radius R_e (Eq. 3-53)")
    msl_temperature_c: float = num(
        15.0, "degC", "actual MSL temperature (sampled in Monte-Carlo)", Rule(gt=-80, lt=60)
    )


@dataclass(frozen=True)
class Wind(_Checked):
    """Power-law wind profile over open sea, Eq. 3-54. No turbulence (as the reference)."""

    speed_ref: float = num(0.0, "m/s", "wind speed at the reference height", NONNEG)
    height_ref: float = num(100.0, "m", "reference height h_wind,ref")
    exponent: float = num(0.10, "-", "power-law exponent P (0.10 over open sea)", NONNEG)
    direction_deg: float = num(
        0.0, "deg", "direction the wind blows FROM, clockwise from North", Rule(ge=-360, le=360)
    )
    min_height: float = num(0.1, "m", "heights below this use the speed at this height")


@dataclass(frozen=True)
class Wave(_Checked):
    """One heave component A cos(2 pi t / T + phase) of Eq. 3-55."""

    amplitude: float = num(0.0, "m", "heave amplitude A_i", NONNEG)
    period: float = num(10.0, "s", "heave period T_i")
    phase_deg: float = num(0.0, "deg", "phase phi_i", Rule(ge=-360, le=360))


@dataclass(frozen=True)
class DeckMotion(_Checked):
    """How the deck moves besides its heave (not in the reference, whose deck only heaves):
    ``slope`` rolls and pitches it with the slope of a long-crested sea through a buoy's
    second-order response (:func:`buoyland.plant.environment.deck_slope_p`). The defaults are
    a small discus buoy, about 2 m across: it follows the wave slope at wave periods well
    above its own pitch period (chosen here: 1.5 s, damping 0.15; NDBC's 3 m discus buoys are
    treated as slope followers the same way, Steele, Teng and Wang 1992)."""

    model: str = choice(
        "heave",
        ("heave", "slope"),
        "deck motion: 'heave' (the thesis) or 'slope' (also rolls and pitches)",
    )
    wave_direction_deg: float = num(
        0.0, "deg", "direction the waves come FROM, clockwise from North", Rule(ge=-360, le=360)
    )
    natural_period: float = num(1.5, "s", "the buoy's natural roll/pitch period")
    damping: float = num(0.15, "-", "the buoy's roll/pitch damping ratio", Rule(gt=0, le=2))


@dataclass(frozen=True)
class Platform(_Checked):
    """Anchored floating platform: heave (Eq. 3-55, and ``environment.sea``), no horizontal
    motion; roll and pitch only with ``motion.model = 'slope'``."""

    north: float = num(0.0, "m", "platform centre, North coordinate", Rule())
    east: float = num(0.0, "m", "platform centre, East coordinate", Rule())
    deck_height: float = num(0.0, "m", "mean deck height above MSL", Rule())
    radius: float = num(1.0, "m", "deck radius; outside it the vehicle is over the sea")
    waves: tuple[Wave, ...] = ()
    motion: DeckMotion = field(default_factory=DeckMotion)


@dataclass(frozen=True)
class Disturbance(_Checked):
    """A constant external moment on the body (not in the reference; for rejection tests)."""

    moment_x: float = num(0.0, "N m", "body-x disturbance moment", Rule())
    moment_y: float = num(0.0, "N m", "body-y disturbance moment", Rule())
    moment_z: float = num(0.0, "N m", "body-z disturbance moment", Rule())


@dataclass(frozen=True)
class Turbulence(_Checked):
    """Atmospheric turbulence (not in the reference, Section 3-10-2 leaves it to further work):
    the Dryden model of MIL-F-8785C at low altitude (:mod:`buoyland.plant.turbulence`).

    The gusts act on the structural drag's airflow (Eq. 3-29) and, through a blade-element
    inflow model, on each rotor's thrust: the vertical gust and the angular gusts, which make
    the axial airflow differ from rotor to rotor.
    """

    model: str = choice(
        "none",
        ("none", "dryden"),
        "turbulence model: 'none' (the thesis) or 'dryden' (MIL-F-8785C low altitude)",
    )
    intensity: str = choice(
        "wind",
        ("wind", "light", "moderate", "severe"),
        "what sets the gust intensities: 'wind' = the wind profile's speed at 6.1 m "
        "(20 ft); light / moderate / severe = 15 / 30 / 45 kt at 20 ft (MIL-F-8785C)",
    )
    min_airspeed: float = num(
        1.0, "m/s", "least speed at which the frozen turbulence is carried past the vehicle"
    )
    span: float = num(
        0.0, "m", "span b of the angular-gust filters; 0 = rotor to rotor (2 x arm)", NONNEG
    )
    blade_solidity: float = num(0.1, "-", "rotor solidity sigma of the inflow model", NONNEG)
    blade_lift_slope: float = num(5.7, "1/rad", "blade lift-curve slope a of the inflow model")


@dataclass(frozen=True)
class Sea(_Checked):
    """A sea drawn from a wave spectrum for the deck's heave (not in the reference, which uses
    the sinusoids of ``platform.waves``; both may be set and add up). See
    :mod:`buoyland.plant.sea`."""

    spectrum: str = choice(
        "none",
        ("none", "pm", "jonswap"),
        "wave spectrum: 'none', 'pm' (Pierson-Moskowitz) or 'jonswap'",
    )
    significant_height: float = num(1.0, "m", "significant wave height H_s", NONNEG)
    peak_period: float = num(5.0, "s", "spectral peak period T_p")
    gamma: float = num(3.3, "-", "JONSWAP peak enhancement factor", Rule(ge=1, le=7))
    components: int = num(32, "-", "sinusoids of the realisation", Rule(ge=1, le=60))
    seed: int = num(0, "-", "seed of the phases and frequencies", Rule(ge=0, le=999_999_999))


@dataclass(frozen=True)
class Environment(_Checked):
    """Atmosphere, wind, turbulence, the platform, its sea and external disturbances."""

    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    wind: Wind = field(default_factory=Wind)
    turbulence: Turbulence = field(default_factory=Turbulence)
    platform: Platform = field(default_factory=Platform)
    sea: Sea = field(default_factory=Sea)
    disturbance: Disturbance = field(default_factory=Disturbance)


UNCERTAINTY_FIELDS = ("mass", "inertia", "motor_torque_constant", "motor_time_constant", "gyro")


@dataclass(frozen=True)
class Uncertainty(_Checked):
    """Multiplicative model uncertainties epsilon (Section 3-11). 1 means no uncertainty.

    They change the *plant* only; every controller keeps the nominal model.
    """

    mass: float = num(1.0, "-", "m = m0 eps (Eq. 3-56)")
    inertia: float = num(1.0, "-", "J = J0 eps (Eq. 3-57)")
    motor_torque_constant: float = num(1.0, "-", "k_m = k_m0 eps (Eq. 3-58)")
    motor_time_constant: float = num(1.0, "-", "tau = tau0 eps (Eq. 3-59)")
    gyro: float = num(1.0, "-", "M_ge = M_ge0 eps (Eq. 3-60)")


@dataclass(frozen=True)
class LinearGains(_Checked):
    """Closed-loop time constants of Table E-1; the gains follow from Eq. 7-101.

    Integral gains (Eq. 7-97..7-100) are zero in the reference; they are kept as parameters.
    """

    tau_p: float = num(0.05, "s", "roll-rate loop time constant",
                        tune=Tune(0.025, 0.1, moves_with=("tau_q",)))
    tau_q: float = num(0.05, "s", "pitch-rate loop time constant")
    tau_r: float = num(0.5, "s", "yaw-rate loop time constant")
    tau_phi: float = num(0.2, "s", "roll loop time constant",
                          tune=Tune(0.1, 0.4, moves_with=("tau_theta",)))
    tau_theta: float = num(0.2, "s", "pitch loop time constant")
    tau_psi: float = num(4.0, "s", "yaw loop time constant")
    tau_u: float = num(0.5, "s", "forward-velocity loop time constant",
                        tune=Tune(0.25, 1.0, moves_with=("tau_v",)))
    tau_v: float = num(0.5, "s", "lateral-velocity loop time constant")
    tau_w: float = num(0.2, "s", "vertical-velocity loop time constant", tune=Tune(0.1, 0.4))
    tau_x: float = num(1.0, "s", "North-position loop time constant",
                        tune=Tune(0.5, 2.0, moves_with=("tau_y",)))
    tau_y: float = num(1.0, "s", "East-position loop time constant")
    tau_z: float = num(1.0, "s", "vertical-position loop time constant", tune=Tune(0.5, 2.0))
    ki_rate: float = num(0.0, "1/s", "integral gain ratio K_i/K_p of the rate loops", NONNEG)
    ki_attitude: float = num(
        0.0, "1/s", "integral gain ratio K_i/K_p of the attitude loops", NONNEG
    )
    ki_velocity: float = num(
        0.0, "1/s", "integral gain ratio K_i/K_p of the velocity loops", NONNEG
    )
    ki_position: float = num(
        0.0, "1/s", "integral gain ratio K_i/K_p of the position loops", NONNEG
    )


@dataclass(frozen=True)
class ControlLimits(_Checked):
    """Command limits (not in the reference; they keep large set-point steps physical)."""

    max_horizontal_speed: float = num(3.0, "m/s", "bound on the commanded horizontal speed")
    max_vertical_speed: float = num(2.0, "m/s", "bound on the commanded vertical speed")
    max_tilt_deg: float = num(25.0, "deg", "bound on commanded roll and pitch", Rule(gt=0, lt=80))
    max_integrator: float = num(1.0, "-", "bound on each integrator state (anti-windup)")


@dataclass(frozen=True)
class CommandFilters(_Checked):
    """Command filters of the backstepping controllers (Appendix D; not given in the reference).

    Each desired signal passes through a filter that supplies it and its derivative to the next
    loop (command-filtered backstepping). The limits follow from the plant (docs/design.md,
    "Command filters from the plant"): at hover each rotor has 50 % speed headroom, about
    46 rad/s^2 of roll or pitch acceleration; the attitude command may move only as fast as
    half of that can stop it within 5 deg (``R^2 / 23 rad/s^2 <= 5 deg``), and the velocity
    command's acceleration uses at most half the tilt limit, the other half left to the
    feedback.
    """

    velocity_wn: float = num(10.0, "rad/s", "natural frequency of the velocity command filter",
                              tune=Tune(5.0, 30.0, controllers=("bks", "ibks")))
    vertical_velocity_wn: float = num(
        0.0, "rad/s",
        "natural frequency of the vertical velocity command filter (not in the reference: "
        "the sink-rate command lags through it at touchdown, the horizontal ones shape the "
        "tilt); 0 = velocity_wn", NONNEG, tune=Tune(5.0, 30.0, controllers=("bks", "ibks"),
                             zero_means="velocity_wn"))
    velocity_zeta: float = num(1.0, "-", "damping of the velocity command filter")
    max_acceleration: float = num(
        2.0,
        "m/s^2",
        "rate limit of the velocity command filter (g tan 11.5 deg: half the tilt limit)",
    )
    attitude_wn: float = num(40.0, "rad/s", "natural frequency of the attitude command filter",
                              tune=Tune(20.0, 80.0, controllers=("bks", "ibks")))
    attitude_zeta: float = num(1.0, "-", "damping of the attitude command filter")
    max_attitude_rate_deg: float = num(
        120.0, "deg/s", "rate limit of the attitude command filter (stops within 5 deg)"
    )
    rate_tau: float = num(
        0.01, "s", "time constant of the body-rate command filter (docs/design.md)"
    )


@dataclass(frozen=True)
class Incremental(_Checked):
    """Incremental backstepping (Section 7-2) measurement processing."""

    accel_filter_tau: float = num(
        0.02,
        "s",
        "first-order low-pass on the gyro rates whose derivative gives the angular "
        "acceleration (Appendix D)",
        tune=Tune(0.01, 0.04, controllers=("ibks",)),
    )
    synchronize: bool = True
    actuator_substeps: int = num(
        2, "-", "RK4 steps of the nominal actuator model per control step", Rule(ge=1, le=100)
    )
    vertical_law: str = choice(
        "inertial",
        ("inertial", "as_printed"),
        "incremental thrust law: 'inertial' compares body-z components of the "
        "inertial accelerations, without the p z_v - q z_u rate-velocity products of the "
        "body-axis form (not in the reference); 'as_printed' is Eq. 7-87/7-89",
    )


@dataclass(frozen=True)
class HoverLoop(_Checked):
    """The real-time hover loop (Section 9-6): reference filters and error bounds."""

    reference_wn: float = num(8.0, "rad/s", "natural frequency of the position reference filters")
    reference_zeta: float = num(1.0, "-", "damping of the position reference filters")
    attitude_reference_wn: float = num(
        30.0, "rad/s", "natural frequency of the attitude reference filters"
    )
    attitude_reference_zeta: float = num(0.85, "-", "damping of the attitude reference filters")
    max_position_error: float = num(3.0, "m", "bound on each position error before the gains")
    max_attitude_error_deg: float = num(
        30.0, "deg", "bound on each attitude error before the gains"
    )


ALLOCATIONS = ("auto", "nonlinear", "linear", "supervision")


@dataclass(frozen=True)
class Controller(_Checked):
    """Controller design: gains (shared by all controllers, Table E-1), limits, filters."""

    gains: LinearGains = field(default_factory=LinearGains)
    limits: ControlLimits = field(default_factory=ControlLimits)
    filters: CommandFilters = field(default_factory=CommandFilters)
    incremental: Incremental = field(default_factory=Incremental)
    hover: HoverLoop = field(default_factory=HoverLoop)
    tilt_compensation: bool = True
    saturation: str = choice(
        "priority",
        ("priority", "clip"),
        "what the allocation gives up when the rotors cannot deliver the command: "
        "'priority' keeps roll and pitch, then yaw, then thrust (not in the reference); "
        "'clip' saturates each rotor on its own (the reference)",
    )
    allocation: str = choice(
        "auto",
        ALLOCATIONS,
        "control allocation: nonlinear (Section 7-5-1), linear (7-5-2), supervision "
        "(Eq. 9-1); auto = supervision for the hover loop, nonlinear otherwise",
    )


@dataclass(frozen=True)
class SensorSpec(_Checked):
    """Constant bias and white-noise standard deviation of one sensor, and its rate."""

    bias: float = num(0.0, "SI", "constant bias", Rule())
    noise_std: float = num(0.0, "SI", "white-noise standard deviation", NONNEG)
    rate_hz: float = num(
        100.0,
        "Hz",
        "output rate: the camera's own; the IMU, magnetometer and barometer are sampled every "
        "control step, so theirs must equal simulation.control_rate_hz",
    )


def _spec(bias: float, noise: float, rate: float) -> Any:
    return field(default_factory=lambda: SensorSpec(bias=bias, noise_std=noise, rate_hz=rate))


@dataclass(frozen=True)
class SensorFaults(_Checked):
    """Sensor errors beyond Appendix A-1's constant bias and white noise (not in the reference;
    all off by default; :mod:`buoyland.sensors.models`)."""

    accelerometer_bias_walk: float = num(
        0.0, "m/s^2/sqrt(s)", "random walk of each accelerometer bias", NONNEG
    )
    gyroscope_bias_walk: float = num(0.0, "rad/s/sqrt(s)", "random walk of each gyro bias", NONNEG)
    scale_factor_std: float = num(
        0.0, "-", "spread of each IMU axis's scale-factor error, drawn per vehicle", NONNEG
    )
    misalignment_std: float = num(
        0.0, "rad", "spread of each IMU triad's misalignment angles, drawn per vehicle", NONNEG
    )
    baro_ground_effect: float = num(
        0.0,
        "-",
        "barometer error near the surface: the height reads low by this times the ground-effect "
        "thrust excess (Eq. 3-28) times the rotor downwash head v_h^2 / 2g",
        NONNEG,
    )
    baro_wind_coefficient: float = num(
        0.0,
        "-",
        "static-pressure error over the dynamic pressure of the airflow (ArduPilot's BARO_WCF_): "
        "the height reads low by this times V^2 / 2g",
        Rule(ge=-1, le=1),
    )
    magnetometer_disturbance: float = num(
        0.0, "rad", "heading error at the deck from its steel, fading over 2 m of height", Rule()
    )


@dataclass(frozen=True)
class DeckLink(_Checked):
    """The buoy's own attitude sensor, sent to the vehicle over a telemetry link (not in the
    reference): the deck's roll and pitch about North and East, and its heave (``heave``),
    with white noise, a rate, a delay and lost packets (:mod:`buoyland.sensors.deck_link`).
    The defaults are a MEMS attitude unit on the buoy (0.2 deg, as small AHRS units state for
    roll and pitch) over a 10 Hz radio link, and the heave of a heave-pitch-roll wave buoy (a
    few cm)."""

    model: str = choice(
        "none",
        ("none", "telemetry"),
        "the deck's attitude sent to the vehicle: 'none' (the thesis) or 'telemetry'",
    )
    rate_hz: float = num(10.0, "Hz", "packets per second", Rule(gt=0, le=100))
    delay: float = num(0.1, "s", "age of a packet when it arrives", Rule(ge=0, le=2))
    noise_deg: float = num(0.2, "deg", "white noise of each angle", NONNEG)
    dropout: float = num(0.05, "-", "probability that a packet is lost", Rule(ge=0, lt=1))
    heave: bool = True
    heave_noise_m: float = num(
        0.02, "m", "white noise of the buoy's heave in each packet, with heave = true: the "
        "wave height a heave-pitch-roll buoy integrates from its own accelerometer; with the "
        "angles it feeds the tilt's direct forecast (docs/design.md, 'Landing on a rolling "
        "deck')", NONNEG,
    )  # fmt: skip


@dataclass(frozen=True)
class Sensors(_Checked):
    """Sensor errors of Appendix A-1, in SI units (deg/s and deg converted to rad)."""

    accelerometer: SensorSpec = _spec(0.01, 0.025, 100.0)
    gyroscope: SensorSpec = _spec(math.radians(0.001), math.radians(0.5), 100.0)
    magnetometer: SensorSpec = _spec(0.0, math.radians(0.1), 100.0)
    barometer: SensorSpec = _spec(0.0, 0.01, 100.0)
    camera: SensorSpec = _spec(0.0, 0.0, 10.0)
    camera_delay: float = num(0.1, "s", "camera measurement delay", NONNEG)
    camera_delay_max: float = num(
        0.0,
        "s",
        "longest camera delay: above camera_delay, each vehicle's delay is drawn uniformly "
        "between the two (the thesis's 0.06-0.2 s, Section 9-3); 0 = fixed",
        NONNEG,
    )
    camera_fov_x_deg: float = num(
        60.0, "deg", "camera field of view about body x", Rule(gt=0, lt=180)
    )
    camera_fov_y_deg: float = num(
        80.0, "deg", "camera field of view about body y", Rule(gt=0, lt=180)
    )
    imu_lever_x: float = num(0.0, "m", "IMU position from the centre of mass, body x (D_x)", Rule())
    imu_lever_y: float = num(0.0, "m", "IMU position from the centre of mass, body y (D_y)", Rule())
    imu_lever_z: float = num(0.0, "m", "IMU position from the centre of mass, body z (D_z)", Rule())
    gps_noise_std: float = num(0.5, "m", "GPS white noise per axis (not in the reference)", NONNEG)
    gps_bias_std: float = num(1.5, "m", "spread of the constant GPS error per vehicle", NONNEG)
    faults: SensorFaults = field(default_factory=SensorFaults)
    camera_model: str = choice(
        "model",
        ("model", "image"),
        "camera: 'model' = the measurement model (Eq. 3-50); 'image' = render each "
        "frame and run the vision pipeline on it (ring-with-disc target; much slower)",
    )
    deck_link: DeckLink = field(default_factory=DeckLink)


@dataclass(frozen=True)
class Estimation(_Checked):
    """Tuning of the in-loop estimators (Appendix C, Section 6-3; not given in the reference)."""

    cf_time_constant: float = num(
        30.0, "s", "complementary-filter time constant tau_cf (Eq. C-1; docs/design.md)"
    )
    yaw_time_constant: float = num(2.0, "s", "complementary-filter time constant for yaw")
    attitude_error_deg: float = num(
        0.5, "deg", "attitude-estimate error the EKF allows for in the accelerations", NONNEG
    )
    camera_attitude_error_deg: float = num(
        0.3, "deg", "attitude error in the camera's attitude compensation (Eq. 5-13)", NONNEG
    )
    camera_noise_floor: float = num(0.02, "m", "smallest camera position noise the EKF assumes")
    filter: str = choice(
        "thesis",
        ("thesis", "error-state"),
        "the navigation filter: 'thesis' = the nine-state EKF of Section 6-3 (Eq. 6-56); "
        "'error-state' = that EKF with the complementary filter's roll, pitch and heading "
        "error, the GPS's constant error as states, trapezoid integration of the "
        "accelerometer and of the Euler rates, and the gyro noise in the velocity's rate: "
        "every NEES and NIS inside its bounds (docs/design.md, 'Consistency of the filters')",
    )
    initial_tilt_error_deg: float = num(
        0.05,
        "deg",
        "initial standard deviation of the EKF's attitude-error states "
        "(filter = 'error-state'; the filters start at the truth unless "
        "initial_error = 'drawn')",
        NONNEG,
    )
    initial_heading_error_deg: float = num(
        0.05,
        "deg",
        "initial standard deviation of the EKF's heading-error state "
        "(filter = 'error-state'; the filters start at the truth unless "
        "initial_error = 'drawn')",
        NONNEG,
    )
    initial_error: str = choice(
        "none",
        ("none", "drawn"),
        "the filters' initial estimate: 'none' = the truth; 'drawn' = the truth plus an "
        "error drawn for each vehicle from the EKF's initial covariance (position, body "
        "velocity, accelerometer biases about their true values, and with the error "
        "states the complementary filter's roll, pitch and heading), as a NEES test "
        "assumes (Bar-Shalom et al. 2001, Section 5.4)",
    )
    bias_walk: float = num(1e-4, "m/s^2/sqrt(s)", "random walk of the accelerometer biases", NONNEG)
    initial_position_std: float = num(1.0, "m", "initial position standard deviation")
    initial_velocity_std: float = num(0.5, "m/s", "initial velocity standard deviation")
    initial_bias_std: float = num(0.05, "m/s^2", "initial accelerometer-bias standard deviation")
    gate_probability: float = num(
        0.9999,
        "-",
        "innovation gate: measurements beyond this chi-square quantile are rejected",
        Rule(gt=0.5, lt=1.0),
    )
    max_rejections: int = num(
        20,
        "-",
        "consecutive rejections of one sensor after which the filter takes it, widened",
        Rule(ge=1, le=100000),
    )


@dataclass(frozen=True)
class Simulation(_Checked):
    """Rates and steps of the closed loop."""

    control_rate_hz: float = num(
        100.0, "Hz", "controller and estimator rate", Rule(ge=1.0, le=10000.0)
    )
    plant_substeps: int = num(
        1, "-",
        "RK4 plant steps per control step (docs/design.md, 'Speed that moves the last bits')",
        Rule(ge=1, le=1000),
    )
    max_time: float = num(
        300.0,
        "s",
        "hard stop of one run: it ends at this time or at its scenario's own end, whichever "
        "comes first (preliminary 40 s, descent 80 s, mission 300 s); at most an hour, which "
        "at 100 Hz logs 360 000 steps a vehicle",
        Rule(gt=0, le=3600.0),
    )


@dataclass(frozen=True)
class MissionThresholds(_Checked):
    """Thresholds of the autoland mission (chapter 2; chosen here, justified in docs/design.md)."""

    drift_radius: float = num(
        3.0, "m", "radius around its anchor within which the platform may be (search area)"
    )
    gps_error_window: float = num(4.0, "m", "P_e of Eq. 2-2: the GPS error the search covers")
    observation_height: float = num(5.0, "m", "height above the mean deck for observation")
    relative_height: float = num(
        2.0, "m", "height above the deck below which the descent follows the deck (Eq. 7-107)"
    )
    sink_rate: float = num(0.5, "m/s", "design touchdown sink rate (Section 8-3)")
    acquire_frames: int = num(
        5, "-", "consecutive camera frames to acquire the target", Rule(ge=1, le=1000)
    )
    lost_frames: int = num(
        10, "-", "consecutive frames without the target to count it lost", Rule(ge=1, le=1000)
    )
    converged_std: float = num(
        0.3, "m", "horizontal standard deviation of the vision filter that counts as converged"
    )
    align_tolerance: float = num(
        0.3, "m", "horizontal and vertical alignment for the observation to start"
    )
    max_observation: float = num(
        120.0, "s", "longest observation: then the vehicle lands on the running heave estimate, "
        "and the run records the landing as forced",
    )  # fmt: skip
    timeout: float = num(300.0, "s", "end of the mission (at most an hour)", Rule(gt=0, le=3600.0))
    reference_speed_horizontal: float = num(2.0, "m/s", "speed limit of the position reference")
    reference_speed_vertical: float = num(1.5, "m/s", "vertical speed limit of the reference")
    reference_accel_horizontal: float = num(
        1.0, "m/s^2", "acceleration limit of the position reference"
    )
    reference_accel_vertical: float = num(
        0.5, "m/s^2", "vertical acceleration limit of the position reference"
    )
    settle_time: float = num(
        1.0, "s", "navigation warm-up: the references hold the estimated position until then",
        NONNEG,
    )  # fmt: skip
    reset_threshold: float = num(
        0.05, "m", "a jump of the position estimate beyond this in one step is a navigation "
        "reset, which the references follow",
    )  # fmt: skip
    deck_measurement: str = choice(
        "arrival",
        ("arrival", "validity"),
        "the deck height measured from a camera fix (Eq. 6-45): 'arrival' = the "
        "barometer and attitude of the step the fix arrives at (as the thesis's mission "
        "forms it); 'validity' = those of the step the image was taken at",
    )
    deck_strategy: str = choice(
        "thesis",
        DECK_STRATEGIES,
        "how the landing uses the deck: 'thesis' = the Section 6-2 filter gives the "
        "permission and the relative descent's deck; 'ar' = an AR(40) model identified on "
        "the last 60 s of deck measurements, once 30 s are in, gives the descent its deck "
        "(the filter before that) and its readiness the permission; 'components' = the same "
        "with a Kalman filter of up to six wave components, its measurement noise kept apart; "
        "'lull' = the component filter, and the vehicle holds at relative_height until it "
        "predicts a quiescent deck for the touchdown (docs/design.md, 'Deck models in the loop'); "
        "'deck-state' = 'lull' on the whole deck state: the deck's roll and pitch from "
        "sensors.deck_link, each a component filter too, must also stay under "
        "tilt_limit_deg over the window (docs/design.md, 'Landing on a rolling deck')",
    )
    tilt_limit_deg: float = num(
        4.0, "deg", "deck roll and pitch (each) a touchdown window stays under, with "
        "'deck-state'", Rule(gt=0, le=30),
    )  # fmt: skip
    deck_tilt_forecast: str = choice(
        "direct",
        ("direct", "components"),
        "with 'deck-state': how the deck's roll and pitch are forecast: 'direct' = a "
        "least-squares regression on the last 6 s of both angles for each lead up to 6 s, "
        "fitted over the whole record (the component filter before it has 30 s of rows, and "
        "beyond 6 s); 'components' = the component filter of each angle alone "
        "(docs/design.md, 'Landing on a rolling deck')",
    )
    deck_match_height: float = num(
        0.0, "m", "with 'deck-state': below this height over the deck, the vehicle's roll and "
        "pitch follow the deck's forecast (it meets the deck level with it); 0 = never",
        Rule(ge=0, le=5),
    )  # fmt: skip
    deck_match_band_deg: float = num(
        4.0, "deg", "the matching holds the velocity loop's roll and pitch commands within "
        "this of the deck's forecast (inside the band the position is still held); a tiny "
        "value replaces the commands", Rule(gt=0, le=30),
    )  # fmt: skip
    deck_match_lead: float = num(
        0.2, "s", "how far ahead of now the deck's attitude is forecast for the matching: "
        "the attitude loop's lag", Rule(ge=0, le=1),
    )  # fmt: skip
    deck_gate_height: float = num(
        0.0, "m", "with 'deck-state': a committed vehicle holds at this height over the deck "
        "until the forecast over its last descent keeps the deck's tilt under "
        "deck_gate_tilt_deg (and its heave rate under deck_gate_rate_limit) with "
        "deck_gate_probability (the tilt forecast has skill there, not at relative_height); "
        "0 = no gate", Rule(ge=0, le=5),
    )  # fmt: skip
    deck_gate_tilt_deg: float = num(
        6.0, "deg", "deck roll and pitch (each) the last descent's touchdown window stays "
        "under, at the gate", Rule(gt=0, le=30),
    )  # fmt: skip
    deck_gate_probability: float = num(
        0.8, "-", "probability with which the deck stays under deck_gate_tilt_deg over the "
        "gate's touchdown window", Rule(gt=0, lt=1),
    )  # fmt: skip
    deck_gate_window: float = num(
        0.2, "s", "half-width of the gate's touchdown window", Rule(ge=0, le=5)
    )
    deck_gate_rate_limit: float = num(
        0.4, "m/s", "the deck's heave rate the gate's touchdown window stays under too, with "
        "the tilt, the probability the product of the two (0 = the tilt alone)",
        Rule(ge=0, le=10),
    )  # fmt: skip
    deck_gate_accel_limit: float = num(
        0.0, "m/s^2", "with deck_gate_rate_limit: the deck's heave acceleration the gate's "
        "window stays under too (0 = not judged)", Rule(ge=0, le=50),
    )  # fmt: skip
    deck_gate_wait: float = num(
        15.0, "s", "hold at the gate for deck_gate_probability; then the bar falls to 0 over "
        "as long again and the first window above it is taken, and the run records it as "
        "forced", Rule(gt=0, le=600),
    )  # fmt: skip
    lull_rate_limit: float = num(
        0.3, "m/s", "deck rate a quiescent period stays under", Rule(gt=0, le=10)
    )
    lull_accel_limit: float = num(
        0.5, "m/s^2", "deck acceleration a quiescent period stays under", Rule(gt=0, le=50)
    )
    lull_probability: float = num(
        0.8, "-", "probability with which the deck must stay inside both limits over the "
        "touchdown window", Rule(gt=0, lt=1),
    )  # fmt: skip
    lull_window: float = num(
        1.0, "s", "half-width of the touchdown window around the predicted touchdown",
        Rule(gt=0, le=10),
    )  # fmt: skip
    lull_wait: float = num(
        30.0, "s", "longest hold for a quiescent period; then the best predicted window is "
        "taken, and the run records it", Rule(gt=0, le=600),
    )  # fmt: skip
    deck_lead: float = num(
        0.0, "s", "how far ahead of its estimate of the deck now the component filter's "
        "forecast is handed to the relative descent (Eq. 7-107): a lead for the vehicle's "
        "own lag; 0 = the estimate itself (needs deck_strategy 'components', 'lull' or "
        "'deck-state'; "
        "docs/design.md)", Rule(ge=0, le=2),
    )  # fmt: skip

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.deck_lead != 0.0 and self.deck_strategy not in ("components", "lull",
                                                                 "deck-state"):  # fmt: skip
            raise ConfigError(
                "deck_lead",
                "a lead needs deck_strategy 'components', 'lull' or 'deck-state' (the "
                "component filter's "
                f"forecast carries the deck ahead), got deck_strategy = {self.deck_strategy!r}",
            )


@dataclass(frozen=True)
class Config(_Checked):
    """The whole parameter set of one run."""

    vehicle: Vehicle = field(default_factory=Vehicle)
    actuator: Actuator = field(default_factory=Actuator)
    environment: Environment = field(default_factory=Environment)
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    controller: Controller = field(default_factory=Controller)
    sensors: Sensors = field(default_factory=Sensors)
    estimation: Estimation = field(default_factory=Estimation)
    simulation: Simulation = field(default_factory=Simulation)
    mission: MissionThresholds = field(default_factory=MissionThresholds)
    preset: str = choice(
        "world",
        PRESETS,
        "the named set of defaults this config starts from (buoyland.config.presets): "
        "'thesis' = the thesis's rules; 'sea' = the best measured landing logic at sea; "
        "'world' = the preset of the world flown (sea for --world sea, thesis otherwise)",
    )
    #: the dotted keys the user set (a file's keys, ``with_overrides``'s): what no draw of a
    #: mission or a campaign may replace, even where the value is the default. Not a
    #: parameter: not written, not compared.
    given: frozenset[str] = field(default=frozenset(), compare=False, repr=False,
                                  metadata={"internal": True})  # fmt: skip

    def sets(self, dotted: str) -> bool:
        """Whether the user set ``dotted`` (``environment.wind.speed_ref``)."""
        return dotted in self.given

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.mission.deck_strategy == "deck-state" and self.sensors.deck_link.model == "none":
            raise ConfigError(
                "mission.deck_strategy",
                "'deck-state' needs the deck's attitude: set sensors.deck_link.model = "
                "'telemetry'",
            )
        rate = self.simulation.control_rate_hz
        for name in ("accelerometer", "gyroscope", "magnetometer", "barometer"):
            given = getattr(self.sensors, name).rate_hz
            if given != rate:  # each is sampled once a control step; its rate was not read
                raise ConfigError(
                    f"sensors.{name}.rate_hz",
                    "the IMU, magnetometer and barometer are sampled every control step: "
                    f"must equal simulation.control_rate_hz ({rate:g} Hz), got {given:g} "
                    "(a faster sensor of the same noise density has a noise_std larger by "
                    "the square root of the rates' ratio)",
                )


def tunable_fields(controller: str, cls: type = Config, prefix: str = ""
                   ) -> dict[str, Tune]:  # fmt: skip
    """The fields ``buoyland tune`` searches for ``controller``, by dotted path, with their
    :class:`Tune` (declared on the field, here in the schema)."""
    out: dict[str, Tune] = {}
    for f in dataclasses.fields(cls):
        tune = f.metadata.get("tune")
        if tune is not None and controller in tune.controllers:
            out[prefix + f.name] = tune
        factory = f.default_factory  # type: ignore[misc]
        if factory is not dataclasses.MISSING and dataclasses.is_dataclass(factory):
            out.update(tunable_fields(controller, factory, f"{prefix}{f.name}."))
    return out
