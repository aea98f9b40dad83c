"""Every value a user gives is used, and a write that fails says so (issue 18, items 6 and
8)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

import buoyland
from buoyland.cli import main
from buoyland.config import Config, with_overrides
from buoyland.sim.mission import drawn_conditions


def test_max_time_stops_the_run():
    """`simulation.max_time = 5` ends the 40 s preliminary scenario after 5 s (it was never
    read and the run flew 40 s)."""
    cfg = with_overrides(Config(), {"simulation.max_time": 5.0})
    r = buoyland.simulate("preliminary", "lin", config=cfg)
    assert r.summary["simulated_time_s"] == pytest.approx(5.0, abs=0.011)  # one control step
    assert buoyland.simulate("preliminary", "lin").summary["simulated_time_s"] == pytest.approx(
        40.0, abs=0.011
    )


def test_mission_keeps_the_configured_wind_and_temperature():
    """A configured wind and MSL temperature survive the mission's draw; the seed then draws
    only the sea, the same sea as without them, and the summary lists what was drawn."""
    base_cfg, base_drawn = drawn_conditions(Config(), 7)
    assert set(base_drawn) == {"waves", "wind_mps", "wind_dir_deg", "temperature_c"}
    cfg = with_overrides(
        Config(),
        {"environment.wind.speed_ref": 3.5, "environment.atmosphere.msl_temperature_c": 25.0},
    )
    new, drawn = drawn_conditions(cfg, 7)
    assert new.environment.wind.speed_ref == 3.5
    assert new.environment.atmosphere.msl_temperature_c == 25.0
    assert set(drawn) == {"waves"}
    assert new.environment.platform.waves == base_cfg.environment.platform.waves
    short = with_overrides(cfg, {"simulation.max_time": 0.5})
    r = buoyland.simulate("mission", "lin", config=short, seed=7)
    assert set(r.summary["drawn_conditions"]) == {"waves"}
    assert r.config.environment.wind.speed_ref == 3.5


def test_image_writes_that_fail_exit_2(tmp_path):
    """`vision render` to a file name OpenCV cannot write, or into a folder where the file
    cannot be created, exits 2 with the path named (it printed "wrote" and exited 0)."""
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(tmp_path / "f.jpgx")])
    assert r.exit_code == 2 and "f.jpgx" in r.output and "Traceback" not in r.output
    target = Path("/proc/buoyland-cannot-write.png")  # no file can be created in /proc
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(target)])
    assert r.exit_code == 2 and "could not write the image" in r.output
    assert not target.exists()
