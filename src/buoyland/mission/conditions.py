"""The conditions of a mission drawn from Section 8-1: sea, wind and MSL temperature."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..config import Atmosphere, Config, Wave, Wind

__all__ = [
    "draw_conditions",
    "drawn_conditions",
    "BEAUFORT_WIND_10M",
    "SEA_CAMERA_NOISE",
    "SEA_CAMERA_DELAY",
    "sea_world_config",
    "sea_world_sensors",
    "draw_sea_world",
]

#: the smallest significant height of a drawn sea (m): below it the deck is calm
MIN_SEA = 1e-3
#: Beaufort level: the band of the mean wind at 10 m (m/s, WMO), for the ``sea`` world
BEAUFORT_WIND_10M: dict[int, tuple[float, float]] = {
    0: (0.0, 0.2),
    1: (0.3, 1.5),
    2: (1.6, 3.3),
    3: (3.4, 5.4),
    4: (5.5, 7.9),
    5: (8.0, 10.7),
    6: (10.8, 13.8),
}
#: camera noise (m, each axis) of the ``sea`` world: the EKF's assumed floor
#: (``estimation.camera_noise_floor``), where the thesis sets none (Appendix A-1)
SEA_CAMERA_NOISE = 0.02
#: the camera delay of the ``sea`` world, drawn per vehicle: "about 0.06 to 0.2 seconds"
#: (Section 9-3)
SEA_CAMERA_DELAY = (0.06, 0.2)





def draw_conditions(cfg: Config, seed: int) -> Config:
    """A sea, wind and MSL temperature drawn from the uniform distributions of Section 8-1:
    three heave components (amplitude 0..1 m, period 5..15 s, phase 0..360 deg), wind 0..8 m/s
    at 100 m from 0..360 deg, temperature 0..30 C. What ``cfg`` sets itself is kept: its
    platform waves if it has any, its wind and its MSL temperature where they differ from the
    defaults (:func:`drawn_conditions` says which were drawn).

    Parameters
    ----------
    cfg : Config
        Parameter set.
    seed : int
        Seed of the draw.
    """
    return drawn_conditions(cfg, seed)[0]


def refuse_unused_in_mission(cfg: Config) -> None:
    """A ConfigError for a value the mission would not use: the platform's ``north`` and
    ``east`` (the mission places the deck at the anchor nearest the start, plus its drift,
    and its run's config.toml said 0, 0 for a configured 40, -30)."""
    from ..config import ConfigError

    for key in ("environment.platform.north", "environment.platform.east"):
        if cfg.sets(key):
            raise ConfigError(key, "the mission places the platform at the anchor nearest "
                                   "the start, plus its drift (docs/design.md); this value is "
                                   "for the preliminary and descent scenarios")  # fmt: skip


def drawn_conditions(cfg: Config, seed: int) -> tuple[Config, dict[str, Any]]:
    """:func:`draw_conditions` and the values it drew, by name (an empty dict when the config
    gave every condition). The random stream is the same whatever is kept, so a seed draws
    the same sea with or without a configured wind."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 8_1]))
    env = cfg.environment
    sea = tuple(
        Wave(amplitude=float(rng.uniform(0, 1)), period=float(rng.uniform(5, 15)),
             phase_deg=float(rng.uniform(0, 360)))
        for _ in range(3)
    )  # fmt: skip
    speed, direction = float(rng.uniform(0, 8)), float(rng.uniform(0, 360))
    temperature = float(rng.uniform(0, 30))
    drawn: dict[str, Any] = {}
    waves = env.platform.waves
    if not waves and not cfg.sets("environment.platform.waves"):  # waves = [] is a flat sea
        waves = sea
        drawn["waves"] = [dataclasses.asdict(w) for w in sea]
    env = _air(env, speed, direction, temperature, drawn, cfg.given)
    plat = dataclasses.replace(env.platform, waves=waves)
    return dataclasses.replace(cfg, environment=dataclasses.replace(env, platform=plat)), drawn


def _air(env: Any, speed: float, direction: float, temperature: float,
         drawn: dict[str, Any], given: frozenset[str] = frozenset()) -> Any:  # fmt: skip
    """``env`` with the drawn wind (speed at the reference height, m/s; direction, deg) and
    MSL temperature (C) where it leaves them at their defaults and the user did not set them
    (``given``: ``speed_ref = 0.0`` in a file is a calm, not a wind to draw; a wind with any
    of its values set is the user's as a whole), each draw used named in ``drawn``: a
    configured value is never replaced."""
    wind, atm = env.wind, env.atmosphere
    set_wind = any(k.startswith("environment.wind.") for k in given)  # one wind, as a whole
    if wind == Wind() and not set_wind:
        wind = dataclasses.replace(wind, speed_ref=speed, direction_deg=direction)
        drawn["wind_mps"], drawn["wind_dir_deg"] = speed, direction
    if (atm.msl_temperature_c == Atmosphere().msl_temperature_c
            and "environment.atmosphere.msl_temperature_c" not in given):  # fmt: skip
        atm = dataclasses.replace(atm, msl_temperature_c=temperature)
        drawn["temperature_c"] = temperature
    return dataclasses.replace(env, wind=wind, atmosphere=atm)


def sea_world_config(cfg: Any, seed: int, index: int) -> Any:
    """The ``sea`` world for one sample: ``cfg`` (with the sample's wind already set at the
    100 m reference) given Dryden turbulence at the intensity of that wind, a JONSWAP sea
    (gamma 3.3, 32 components) of the Pierson-Moskowitz significant height and peak period
    for the wind at 19.5 m (:func:`buoyland.plant.sea.pm_sea`), its phases drawn from the
    sample's own stream, coming from the wind's direction, no heave sinusoids; the deck
    rolling and pitching with the wave slope (:class:`~buoyland.config.DeckMotion`), the
    vehicle on four feet (:class:`~buoyland.config.LandingGear`), camera noise
    :data:`SEA_CAMERA_NOISE` and a camera delay drawn per vehicle (:data:`SEA_CAMERA_DELAY`)."""
    import numpy as np

    from ..config import DeckMotion, LandingGear, Sea, Turbulence
    from ..plant.sea import pm_sea

    env = cfg.environment
    w = env.wind
    u195 = w.speed_ref * (19.5 / w.height_ref) ** w.exponent
    hs, tp = pm_sea(u195)
    sea_seed = int(np.random.SeedSequence([seed, index, 14]).generate_state(1)[0]) % 10**9
    # a sea under a millimetre is none (a Beaufort-0 calm draws H_s down to 1e-11 m)
    sea = (Sea(spectrum="jonswap", significant_height=hs, peak_period=tp, seed=sea_seed)
           if hs >= MIN_SEA else Sea())  # fmt: skip
    # the waves come from where the wind does; the deck rolls and pitches with their slope
    motion = DeckMotion(model="slope", wave_direction_deg=w.direction_deg)
    plat = dataclasses.replace(env.platform, waves=(), motion=motion)
    env = dataclasses.replace(env, turbulence=Turbulence(model="dryden"), sea=sea, platform=plat)
    veh = dataclasses.replace(cfg.vehicle, landing_gear=LandingGear(model="feet"))
    return dataclasses.replace(cfg, environment=env, vehicle=veh,
                               sensors=sea_world_sensors(cfg.sensors))  # fmt: skip


def sea_world_sensors(sensors: Any) -> Any:
    """The sensors of the ``sea`` world: the camera with :data:`SEA_CAMERA_NOISE` and each
    vehicle's delay drawn from :data:`SEA_CAMERA_DELAY` (the thesis's 0.06-0.2 s)."""
    cam = dataclasses.replace(sensors.camera, noise_std=SEA_CAMERA_NOISE)
    lo, hi = SEA_CAMERA_DELAY
    return dataclasses.replace(sensors, camera=cam, camera_delay=lo, camera_delay_max=hi)


def draw_sea_world(cfg: Config, seed: int, level: int = 4) -> tuple[Config, dict[str, Any]]:
    """The ``sea`` world of one mission at Beaufort ``level`` (``buoyland simulate --world
    sea``): the wind at 10 m uniform in the level's WMO band (given at the reference height
    through the power law) from a uniform direction, the MSL temperature of Section 8-1
    (0..30 C), and the rest of :func:`sea_world_config`; the values drawn, by name. What
    ``cfg`` sets itself (its wind, its temperature) is kept, as :func:`drawn_conditions`
    does."""
    if level not in BEAUFORT_WIND_10M:
        raise ValueError(f"sea_state: Beaufort level must be one of {sorted(BEAUFORT_WIND_10M)}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 8_2, level]))
    lo, hi = BEAUFORT_WIND_10M[level]
    env = cfg.environment
    w = env.wind
    speed = float(rng.uniform(lo, hi)) * (w.height_ref / 10.0) ** w.exponent
    direction, temperature = float(rng.uniform(0, 360)), float(rng.uniform(0, 30))
    drawn: dict[str, Any] = {}
    env = _air(env, speed, direction, temperature, drawn, cfg.given)
    new = sea_world_config(dataclasses.replace(cfg, environment=env), seed, 0)
    sea = new.environment.sea
    calm = sea.spectrum == "none"
    drawn["sea_hs_m"] = 0.0 if calm else sea.significant_height
    drawn["sea_tp_s"] = math.nan if calm else sea.peak_period
    return new, drawn
