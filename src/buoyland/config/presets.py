"""Named presets: the thesis's rules, and the landing logic measured best at sea.

A preset is a set of values a config starts from. ``thesis`` is the reference's own
(every default of :class:`~buoyland.config.schema.Config`); ``sea`` lands on a rolling,
pitching deck with the deck's whole state: the component filter of the heave, the deck's roll
and pitch from the buoy's telemetry (:class:`~buoyland.config.schema.DeckLink`), and a
touchdown window in which the forecast heave rate, acceleration and tilt stay inside their
limits (docs/design.md, "Landing on a rolling deck", where each value is measured).

A config file names its preset with a top-level ``preset = "sea"``; the file's own keys
override it (:func:`buoyland.config.io.load_config`). A config that names none
(``preset = "world"``, the default) takes the preset of the world it flies in, on every
value it leaves at the default (:func:`resolve_preset`): ``--world sea`` flies the sea
preset with no config file, and the thesis world the thesis's rules.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .schema import Config

__all__ = ["PRESET_VALUES", "preset_config", "resolve_preset"]

#: each preset's values, by dotted field (the rest: the defaults)
PRESET_VALUES: dict[str, dict[str, Any]] = {
    "thesis": {},
    "sea": {
        "mission.deck_strategy": "deck-state",
        "mission.deck_measurement": "validity",
        "mission.deck_lead": 0.35,
        "mission.relative_height": 1.0,
        "mission.lull_window": 0.5,
        "mission.lull_wait": 10.0,
        "mission.sink_rate": 0.35,
        "mission.tilt_limit_deg": 8.0,
        "mission.deck_match_height": 0.3,
        "mission.deck_gate_height": 0.6,
        "mission.deck_gate_probability": 0.7,
        "mission.deck_gate_window": 0.3,
        "sensors.deck_link.model": "telemetry",
    },
}


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _replace(obj: Any, dotted: str, value: Any) -> Any:
    head, _, rest = dotted.partition(".")
    if not rest:
        return dataclasses.replace(obj, **{head: value})
    return dataclasses.replace(obj, **{head: _replace(getattr(obj, head), rest, value)})


def _apply(cfg: Config, name: str, only_defaults: bool) -> Config:
    default = Config()
    values = PRESET_VALUES[name]
    # the fields that check one another (deck_strategy and deck_link) change together
    kwargs: dict[str, Any] = {}
    out = cfg
    for dotted, value in values.items():
        if only_defaults and (_get(cfg, dotted) != _get(default, dotted) or cfg.sets(dotted)):
            continue  # a value the user set, even to the default, is the user's
        section = dotted.split(".")[0]
        kwargs.setdefault(section, getattr(out, section))
        kwargs[section] = _replace(kwargs[section], dotted.partition(".")[2], value)
    return dataclasses.replace(out, **kwargs, preset=name)


def preset_config(name: str) -> Config:
    """The config of preset ``name`` (``thesis`` or ``sea``)."""
    if name not in PRESET_VALUES:
        raise ValueError(f"preset: must be one of {', '.join(PRESET_VALUES)}, got {name!r}")
    return _apply(Config(), name, only_defaults=False)


def resolve_preset(cfg: Config, world: str = "thesis") -> Config:
    """``cfg`` with its preset resolved: a config that names none (``preset = "world"``)
    takes ``world``'s preset on every value it leaves at the default; a config that names
    one is returned as it is (its preset was applied where it was read)."""
    if cfg.preset != "world":
        return cfg
    return _apply(cfg, world if world in PRESET_VALUES else "thesis", only_defaults=True)
