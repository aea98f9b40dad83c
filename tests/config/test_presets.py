"""Named presets: the thesis's rules stay the default; the sea world flies the sea preset."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from buoyland.config import Config, ConfigError, load_config, resolve_preset
from buoyland.config.presets import PRESET_VALUES, preset_config


def test_the_thesis_world_keeps_the_thesis_rules() -> None:
    cfg = resolve_preset(Config(), "thesis")
    assert cfg.preset == "thesis"
    assert dataclasses.replace(cfg, preset="world") == Config()


def test_the_sea_world_takes_the_sea_preset_with_no_file() -> None:
    cfg = resolve_preset(Config(), "sea")
    assert cfg.preset == "sea"
    assert cfg.mission.deck_strategy == "deck-state"
    assert cfg.sensors.deck_link.model == "telemetry"
    assert cfg == preset_config("sea")


def test_a_configured_value_is_kept_over_the_world_preset() -> None:
    """A value the config sets itself is never replaced by the world's preset."""
    mine = dataclasses.replace(Config(), mission=dataclasses.replace(
        Config().mission, deck_strategy="components"))  # fmt: skip
    cfg = resolve_preset(mine, "sea")
    assert cfg.mission.deck_strategy == "components"
    assert cfg.mission.deck_lead == PRESET_VALUES["sea"]["mission.deck_lead"]


def test_a_file_names_its_preset_and_overrides_it(tmp_path: Path) -> None:
    f = tmp_path / "c.toml"
    f.write_text('preset = "sea"\n[mission]\ndeck_lead = 0.0\n')
    cfg = load_config(f)
    assert cfg.preset == "sea"
    assert cfg.mission.deck_strategy == "deck-state"
    assert cfg.mission.deck_lead == 0.0  # the file's own key
    assert resolve_preset(cfg, "thesis") == cfg  # a named preset is what flies, in any world
    f.write_text('preset = "thesis"\n')
    assert resolve_preset(load_config(f), "sea").mission.deck_strategy == "thesis"


def test_bad_presets_are_refused(tmp_path: Path) -> None:
    f = tmp_path / "c.toml"
    f.write_text('preset = "storm"\n')
    with pytest.raises(ConfigError, match="preset: must be one of"):
        load_config(f)
    f.write_text('[mission]\ndeck_strategy = "deck-state"\n')
    with pytest.raises(ConfigError, match="deck_link.model = 'telemetry'"):
        load_config(f)
