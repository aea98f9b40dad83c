"""Configuration at the boundary, and the command line."""

import json
import math

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.config import Config, ConfigError, dumps, from_dict, load_config, save_config


@pytest.mark.parametrize(
    "data, field, rule",
    [
        ({"vehicle": {"mass": -0.5}}, "vehicle.mass", "> 0"),
        ({"vehicle": {"mas": 0.5}}, "vehicle.mas", "unknown key"),
        ({"vehicel": {}}, "vehicel", "unknown key"),
        ({"vehicle": {"mass": "heavy"}}, "vehicle.mass", "must be a number"),
        ({"vehicle": {"mass": True}}, "vehicle.mass", "must be a number"),
        ({"uncertainty": {"mass": 0.0}}, "uncertainty.mass", "> 0"),
        ({"uncertainty": {"gyro": -1}}, "uncertainty.gyro", "> 0"),
        ({"sensors": {"camera_fov_x_deg": 180}}, "sensors.camera_fov_x_deg", "< 180"),
        ({"sensors": {"camera_fov_y_deg": 200.0}}, "sensors.camera_fov_y_deg", "< 180"),
        ({"simulation": {"plant_substeps": 1.5}}, "simulation.plant_substeps", "integer"),
        ({"actuator": {"efficiency": 1.5}}, "actuator.efficiency", "<= 1"),
        (
            {"environment": {"platform": {"waves": [{"period": 0}]}}},
            "environment.platform.waves[0].period",
            "> 0",
        ),
        ({"environment": {"wind": "strong"}}, "environment.wind", "must be a table"),
        ({"vehicle": {"mass": math.nan}}, "vehicle.mass", "finite"),
    ],
)
def test_bad_values_name_the_field_and_rule(data, field, rule):
    with pytest.raises(ConfigError) as err:
        from_dict(Config, data)
    assert err.value.field == field
    assert rule in err.value.message


def test_toml_round_trip(tmp_path):
    """Saving and loading gives the same parameter set, waves included."""
    cfg = from_dict(
        Config,
        {
            "uncertainty": {"mass": 1.25},
            "environment": {"platform": {"waves": [{"amplitude": 0.4, "period": 7.0}]}},
        },
    )
    path = tmp_path / "c.toml"
    save_config(cfg, path)
    assert load_config(path) == cfg
    assert load_config(None) == Config()


def test_a_partial_sensor_table_keeps_that_sensors_other_defaults(tmp_path):
    """A table that sets one key of a sensor keeps the sensor's own defaults for the others
    (Appendix A-1's values, the camera's 10 Hz), not the bare SensorSpec's zeros: before, a
    file setting the accelerometer's bias alone silently made it noise-free."""
    path = tmp_path / "partial.toml"
    path.write_text("[sensors.accelerometer]\nbias = 0.0\n[sensors.camera]\nnoise_std = 0.001\n")
    cfg = load_config(path)
    default = Config().sensors
    assert cfg.sensors.accelerometer.bias == 0.0
    assert cfg.sensors.accelerometer.noise_std == default.accelerometer.noise_std == 0.025
    assert cfg.sensors.camera.noise_std == 0.001
    assert cfg.sensors.camera.rate_hz == default.camera.rate_hz == 10.0
    assert cfg.sensors.gyroscope == default.gyroscope
    assert from_dict(Config, {}) == Config()


def test_load_config_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle\nmass = 1")
    with pytest.raises(ConfigError, match="bad.toml: not valid TOML"):
        load_config(bad)
    with pytest.raises(ConfigError, match=r"missing\.toml: no such file"):
        load_config(tmp_path / "missing.toml")


def test_cli_help():
    r = CliRunner().invoke(main, ["--help"])
    assert r.exit_code == 0 and "simulate" in r.output
    r = CliRunner().invoke(main, ["simulate", "--help"])
    for opt in ("--scenario", "--controller", "--config", "--seed", "--out", "--uncertainty"):
        assert opt in r.output


@pytest.mark.slow
def test_cli_simulate_writes_results(tmp_path):
    out = tmp_path / "run"
    r = CliRunner().invoke(
        main,
        [
            "simulate",
            "--scenario",
            "preliminary",
            "--controller",
            "lin",
            "--out",
            str(out),
            "--seed",
            "3",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "descent rate" in r.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 3 and summary["outcome"] == "flying"
    table = pq.read_table(out / "timeseries.parquet")
    assert {"t", "x", "altitude", "platform_height", "F1"} <= set(table.column_names)
    assert (out / "flight.png").stat().st_size > 10_000
    # what flew: the defaults under the preset the thesis world resolved them to
    assert load_config(out / "config.toml") == Config(preset="thesis")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".run.")]  # no staging left


@pytest.mark.parametrize(
    "args, message",
    [
        (["--uncertainty", "mass=-1"], "epsilon must be > 0"),
        (["--uncertainty", "mass"], "NAME=VALUE"),
        (["--uncertainty", "weight=1.2"], "unknown uncertainty"),
        (["--seed", "-4"], "--seed"),
        (["--controller", "pid"], "--controller"),
    ],
)
def test_cli_bad_values_exit_2_and_write_nothing(tmp_path, args, message):
    out = tmp_path / "never"
    r = CliRunner().invoke(main, ["simulate", "--out", str(out), *args])
    assert r.exit_code == 2
    assert message in r.output
    assert not out.exists()


def test_cli_bad_config_file_exit_2(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[vehicle]\nmass = -0.5\n")
    out = tmp_path / "never"
    r = CliRunner().invoke(main, ["simulate", "--config", str(cfg), "--out", str(out)])
    assert r.exit_code == 2
    assert "vehicle.mass: must be > 0" in r.output
    assert not out.exists()
    r = CliRunner().invoke(main, ["config", "check", str(cfg)])
    assert r.exit_code == 2 and "vehicle.mass" in r.output


def test_cli_config_show_is_valid_toml(tmp_path):
    """`config show` prints every value with its unit, meaning and range as a comment
    (issue 17: it printed none) and reads back to the defaults; `--plain` prints the values
    only."""
    r = CliRunner().invoke(main, ["config", "show"])
    assert r.exit_code == 0
    path = tmp_path / "d.toml"
    path.write_text(r.output)
    assert load_config(path) == Config()
    assert "mass = 0.5  # kg; mass m (> 0)" in r.output.splitlines()
    assert "[environment.wind]" in r.output
    plain = CliRunner().invoke(main, ["config", "show", "--plain"])
    assert plain.exit_code == 0 and plain.output == dumps(Config())


def test_mission_thresholds_come_from_the_config(tmp_path):
    """Issue 17: the mission thresholds could not be set from TOML. A `[mission]` section
    sets them (the defaults are the thresholds flown so far, so every documented run is
    unchanged), a broken one is refused by field, and campaigns take them too."""
    from buoyland.campaign import CampaignSpec
    from buoyland.campaign.core import build_chunk
    from buoyland.mission.autoland import Mission, MissionSettings

    assert MissionSettings.from_config(Config()) == MissionSettings()
    path = tmp_path / "m.toml"
    path.write_text("[mission]\nsink_rate = 0.3\nacquire_frames = 8\n")
    cfg = load_config(path)
    m = Mission(cfg)
    assert m.s.sink_rate == 0.3 and m.s.acquire_frames == 8 and m.s.start == (-12.0, 9.0, 20.0)
    chunk, _ = build_chunk(CampaignSpec(samples=1, controllers=("bks",)), cfg, "bks", [0])
    assert chunk.scenario.s.sink_rate == 0.3 and chunk.scenario.s.start == (0.0, 0.0, 30.0)
    path.write_text("[mission]\nacquire_frames = 0\n")
    r = CliRunner().invoke(main, ["config", "check", str(path)])
    assert r.exit_code == 2 and "mission.acquire_frames" in r.output


def test_the_retired_filter_switches_are_refused_naming_the_named_filter(tmp_path):
    """The seven navigation switches of earlier versions are one named filter now: a file or an
    override that still sets one is refused with exit 2, naming the key and
    ``estimation.filter``; the named filter ``error-state`` carries every part."""
    from buoyland.config import ConfigError, with_overrides
    from buoyland.estimation.navigation_model import FILTERS

    with pytest.raises(ConfigError, match=r"estimation.rate_integration.*estimation.filter"):
        with_overrides(Config(), {"estimation.rate_integration": "trapezoid"})
    path = tmp_path / "old.toml"
    path.write_text('[estimation]\ncamera_attitude_model = "states"\n')
    r = CliRunner().invoke(main, ["config", "check", str(path)])
    assert r.exit_code == 2
    assert "estimation.camera_attitude_model" in r.output and "estimation.filter" in r.output
    cfg = with_overrides(Config(), {"estimation.filter": "error-state"})
    model = FILTERS[cfg.estimation.filter]
    assert model.n_states == 14 and model.rate_trapezoid and model.gyro_velocity_noise
