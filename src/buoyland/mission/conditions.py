"""The conditions of a mission drawn from Section 8-1: sea, wind and MSL temperature."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..config import Atmosphere, Config, Wave, Wind

__all__ = ["draw_conditions", "drawn_conditions"]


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
    if not waves:
        waves = sea
        drawn["waves"] = [dataclasses.asdict(w) for w in sea]
    wind = env.wind
    if wind == Wind():
        wind = dataclasses.replace(wind, speed_ref=speed, direction_deg=direction)
        drawn["wind_mps"], drawn["wind_dir_deg"] = speed, direction
    atm = env.atmosphere
    if atm.msl_temperature_c == Atmosphere().msl_temperature_c:
        atm = dataclasses.replace(atm, msl_temperature_c=temperature)
        drawn["temperature_c"] = temperature
    plat = dataclasses.replace(env.platform, waves=waves)
    new = dataclasses.replace(
        cfg, environment=dataclasses.replace(env, platform=plat, wind=wind, atmosphere=atm)
    )
    return new, drawn
