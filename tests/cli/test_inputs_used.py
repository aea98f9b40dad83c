"""Every value a user gives is used, and a write that fails says so (issue 18, items 6 and
8)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

import buoyland
from buoyland.cli import main
from buoyland.config import Config, with_overrides
from buoyland.mission.conditions import drawn_conditions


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
    r = buoyland.simulate("mission", "lin", config=short, seed=7, estimator="perfect")
    assert set(r.summary["drawn_conditions"]) == {"waves"}
    assert r.config.environment.wind.speed_ref == 3.5


def test_image_writes_that_fail_exit_2(tmp_path, monkeypatch):
    """`vision render` to a file name OpenCV cannot write, or into a folder where the file
    cannot be created, exits 2 with the path named (it printed "wrote" and exited 0); so
    does an image write that fails after the folder check passed (the folder turned
    read-only, the disk filled), and then nothing is left, not even its temporary file."""
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(tmp_path / "f.jpgx")])
    assert r.exit_code == 2 and "f.jpgx" in r.output and "Traceback" not in r.output
    target = Path("/proc/buoyland-cannot-write.png")  # no file can be created in /proc
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(target)])
    assert r.exit_code == 2 and "cannot write there" in r.output and "wrote" not in r.output
    assert not target.exists()
    def full(self, data):  # noqa: ANN001
        raise OSError(28, "No space left on device", str(self))

    monkeypatch.setattr(Path, "write_bytes", full)
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(tmp_path / "f.png")])
    assert r.exit_code == 2 and "f.png: could not write the image" in r.output, r.output
    assert "No space left on device" in r.output and "wrote" not in r.output
    assert not [p for p in tmp_path.iterdir() if "f.png" in p.name]


def _no_constants(name: str) -> None:
    raise AssertionError(f"non-JSON constant {name} in the output")


def test_json_outputs_are_strict():
    """NaN and infinities become null (issue 18, item 9): the statistics of a campaign in
    which nothing touched down (radius at 1e-6 NaN) serialise to strict JSON, and so do NumPy
    arrays and scalars."""
    import json

    import numpy as np
    import pyarrow as pa

    from buoyland.campaign import campaign_statistics
    from buoyland.core.files import strict_json

    rows = [{"sample": i, "controller": "ibks", "status": "flipped", "outcome": "crashed",
             "peak_tilt_deg": 90.0, "PHITD_deg": float("nan"), "TTATD_deg": float("nan"),
             "XTD_m": float("nan"), "YTD_m": float("nan"), "ZDTD_mps": float("nan")}
            for i in range(3)]  # fmt: skip
    stats = campaign_statistics(pa.Table.from_pylist(rows))
    assert not np.isfinite(stats["ibks"]["radius_at_1e-6_m"])
    back = json.loads(strict_json(stats), parse_constant=_no_constants)
    assert back["ibks"]["radius_at_1e-6_m"] is None
    assert back["ibks"]["loss"]["count"] == 3
    assert json.loads(strict_json({"a": np.array([1.0, np.inf]), "b": np.float64("nan")})) == {
        "a": [1.0, None],
        "b": None,
    }


@pytest.mark.slow
def test_simulate_summary_is_strict_json(tmp_path):
    """`buoyland simulate` writes summary.json that a strict parser reads."""
    import json

    out = tmp_path / "s"
    r = CliRunner().invoke(main, ["simulate", "--scenario", "preliminary", "--out", str(out),
                                  "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    json.loads((out / "summary.json").read_text(), parse_constant=_no_constants)


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        (
            '[[run]]\nfile = "a.csv"\naxis = "z"\nmotion = "static"\nvehicle = "false"\n',
            "vehicle: must be a TOML bool",
        ),
        (
            '[[run]]\nfile = "a.csv"\naxis = "z"\nmotion = "static"\nspeed = 3\n',
            "unknown key 'speed'",
        ),
        (
            'plate_thickness = inf\n[[run]]\nfile = "a.csv"\naxis = "z"\nmotion = "static"\n',
            "plate_thickness: must be a finite number >= 0",
        ),
        (
            'plate_mass = nan\n[[run]]\nfile = "a.csv"\naxis = "z"\nmotion = "static"\n',
            "plate_mass: must be a finite number >= 0",
        ),
        ("run = 5\n", "run: must be [[run]] tables"),
        (
            '[[run]]\nfile = "a.csv"\naxis = "z"\namplitude_deg = 10\nfrequency_hz = inf\n',
            "frequency_hz: must be a finite number",
        ),
        (
            '[[run]]\nfile = "a.csv"\naxis = "z"\namplitude_deg = 10\nfrequency_hz = 1e300\n',
            "0 < frequency_hz <= 50",
        ),
    ],
)
def test_inertia_runs_file_is_checked(tmp_path, toml, message):
    """runs.toml of the inertia experiment (issue 18, item 5): `vehicle = "false"` was read as
    true (plate runs counted as vehicle runs, I_zz 0.00481 instead of 0.0096), and unknown
    keys, an infinite thickness, a NaN mass, `run = 5` and absurd frequencies were accepted or
    ended in a traceback. Each is refused with the field and the rule, exit status 2."""
    (tmp_path / "a.csv").write_text("t_s\n0\n")
    (tmp_path / "runs.toml").write_text(toml)
    r = CliRunner().invoke(main, ["inertia", "experiment", str(tmp_path)])
    assert r.exit_code == 2, r.output
    assert message in r.output and "Traceback" not in r.output


def test_python_api_arguments_are_checked(tmp_path):
    """Python API (issue 18): a bad seed, a config that is neither a Config nor a path,
    controllers given as one string, and a negative worker count are refused naming the
    argument; a config path is read like the command line's --config."""
    from buoyland.campaign import CampaignSpec, run_campaign
    from buoyland.config import ConfigError, save_config

    for seed in ("a", -1, 1.5, 2**70):
        with pytest.raises(TypeError, match="seed"):
            buoyland.simulate("preliminary", seed=seed)
    with pytest.raises(TypeError, match="config: must be a Config"):
        buoyland.simulate("preliminary", config={})
    path = tmp_path / "my.toml"
    save_config(with_overrides(Config(), {"simulation.max_time": 2.0}), path)
    assert buoyland.simulate("preliminary", config=str(path)).summary[
        "simulated_time_s"
    ] == pytest.approx(2.0, abs=0.011)
    with pytest.raises(TypeError, match="controllers: must be a tuple"):
        CampaignSpec(controllers="bks")
    with pytest.raises(ValueError, match="workers: must be an integer >= 1"):
        run_campaign(CampaignSpec(samples=1, controllers=("bks",)), tmp_path / "w", workers=-4)
    with pytest.raises(ConfigError, match="uncertainty.mass"):
        buoyland.simulate("preliminary", uncertainty={"mass": float("inf")})


def test_bad_config_files_and_seeds_exit_2(tmp_path):
    """Non-UTF-8 bytes in a config file, a FIFO as config, a seed beyond 32 bits and an
    absurd control rate: exit 2 with the file or field named, no traceback, nothing run."""
    import os

    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[vehicle]\nmass = 0.5 # \xff\xfe\n")
    r = CliRunner().invoke(main, ["simulate", "--config", str(bad), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "not UTF-8" in r.output and "Traceback" not in r.output
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    r = CliRunner().invoke(main, ["config", "check", str(fifo)])
    assert r.exit_code == 2 and "not a regular file" in r.output
    r = CliRunner().invoke(main, ["montecarlo", "--seed", str(2**70), "--out", str(tmp_path / "m")])
    assert r.exit_code == 2 and not (tmp_path / "m").exists()
    rate = tmp_path / "rate.toml"
    for value in ("1e308", "1e-300"):  # overflowed in simulate; flew 0 s with NaN figures
        rate.write_text(f"[simulation]\ncontrol_rate_hz = {value}\n")
        r = CliRunner().invoke(main, ["config", "check", str(rate)])
        assert r.exit_code == 2 and "simulation.control_rate_hz" in r.output
    # the IMU is sampled every control step: a rate of its own was never read
    rate.write_text("[simulation]\ncontrol_rate_hz = 200.0\n")
    r = CliRunner().invoke(main, ["config", "check", str(rate)])
    assert r.exit_code == 2 and "sensors.accelerometer.rate_hz" in r.output
    assert "must equal simulation.control_rate_hz (200 Hz), got 100" in r.output
    imu = "".join(f"[sensors.{s}]\nrate_hz = 200.0\n" for s in ("accelerometer", "gyroscope",
                  "magnetometer", "barometer"))  # fmt: skip
    rate.write_text("[simulation]\ncontrol_rate_hz = 200.0\n" + imu)
    assert CliRunner().invoke(main, ["config", "check", str(rate)]).exit_code == 0


@pytest.mark.parametrize(
    ("transform", "message"),
    [
        (lambda t, z: (t, 0.0 * z + 0.3), "z_m is constant"),
        (lambda t, z: (t, z * 1e300), "must stay within +-1000 m"),
        (lambda t, z: (t * 1e3, z), "t_s has a median step of 100"),
        (lambda t, z: (t * 1e6 + 1.7e15, z), "the column looks like milliseconds or micro"),
    ],
)
def test_heave_records_outside_the_rules_exit_2(tmp_path, transform, message):
    """`heave estimate` on a constant record, on values near 1e300, and on time in
    milliseconds or epoch microseconds: exit 2 with the file and the rule (they ended in
    ZeroDivisionError, ValueError or TypeError tracebacks, issue 18)."""
    import numpy as np

    from buoyland.field.heave_records import write_example

    ex = write_example(tmp_path / "ex.csv")
    t, z = np.loadtxt(ex, delimiter=",", skiprows=1, unpack=True)
    t, z = transform(t, z)
    bad = tmp_path / "bad.csv"
    np.savetxt(bad, np.column_stack([t, z]), delimiter=",", header="t_s,z_m", comments="",
               fmt=["%.3f", "%.9e"])  # fmt: skip
    r = CliRunner().invoke(main, ["heave", "estimate", str(bad), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and message in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


def test_float_options_refuse_nan(tmp_path):
    """click's float ranges let NaN through (`inertia design --inertia-ub nan`, `heave
    estimate --noise nan`, `vision detect --target-diameter nan|inf` gave NaN positions): every
    float option now refuses a non-finite value, exit 2."""
    for args in (["inertia", "design", "--inertia-ub", "nan"],
                 ["heave", "estimate", "x.csv", "--noise", "nan"],
                 ["heave", "estimate", "x.csv", "--noise", "inf"],
                 ["vision", "detect", "x.png", "--target-diameter", "nan"],
                 ["vision", "detect", "x.png", "--target-diameter", "inf"]):  # fmt: skip
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2 and "not a finite number" in r.output, (args, r.output)


def test_outputs_are_checked_before_the_work(tmp_path):
    """`simulate --out /proc/foo` stops before the flight (it failed after the whole
    mission); `heave example --out newdir/x.csv` creates the folder; `--out /dev/null` is
    refused; a failed check leaves no folder behind (issues 17 and 18)."""
    r = CliRunner().invoke(main, ["simulate", "--out", "/proc/buoyland-x"])
    assert r.exit_code == 2 and "cannot write there" in r.output
    assert "simulated" not in r.output  # nothing flew
    r = CliRunner().invoke(main, ["heave", "example", "--out", str(tmp_path / "new" / "x.csv")])
    assert r.exit_code == 0 and (tmp_path / "new" / "x.csv").read_text().startswith("t_s,z_m")
    r = CliRunner().invoke(main, ["heave", "example", "--out", "/dev/null"])
    assert r.exit_code == 2 and "not a regular file" in r.output
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nmass = -1\n")
    out = tmp_path / "a" / "b"
    r = CliRunner().invoke(main, ["simulate", "--config", str(bad), "--out", str(out)])
    assert r.exit_code == 2 and not (tmp_path / "a").exists()


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    import dataclasses

    from buoyland.inertia import TurntableSetup, simulate_experiment

    d = tmp_path_factory.mktemp("exp")
    simulate_experiment(d, dataclasses.replace(TurntableSetup(), duration_s=2.0), seed=0)
    return d


@pytest.mark.parametrize("kind", ["not UTF-8", "FIFO", "device"])
@pytest.mark.parametrize(
    "reader", ["config", "campaign", "camera", "heave csv", "inertia csv", "runs.toml", "analytic"]
)
def test_every_input_file_is_read_or_refused_by_name(tmp_path, experiment, reader, kind):
    """Each file a command reads (issue 18, the tracebacks): with non-UTF-8 bytes, as a FIFO
    (which blocked for ever) or as /dev/zero (which never ends), it is refused with the file
    named and the rule, exit status 2, no traceback, and nothing written."""
    import os
    import shutil

    frame = tmp_path / "f.png"
    assert CliRunner().invoke(main, ["vision", "render", "--out", str(frame)]).exit_code == 0
    exp = tmp_path / "exp"
    shutil.copytree(experiment, exp)
    target = {"config": tmp_path / "c.toml", "campaign": tmp_path / "m.toml",
              "camera": tmp_path / "cam.toml", "heave csv": tmp_path / "h.csv",
              "inertia csv": exp / sorted(p.name for p in exp.glob("*.csv"))[0],
              "runs.toml": exp / "runs.toml", "analytic": tmp_path / "a.toml"}[reader]  # fmt: skip
    if kind == "not UTF-8":
        with target.open("ab") as fh:
            fh.write(b"\n# \xff\xfe\n")
        rule = "not UTF-8 text"
    elif kind == "FIFO":
        target.unlink(missing_ok=True)
        os.mkfifo(target)
        rule = "not a regular file"
    else:
        target.unlink(missing_ok=True)
        target.symlink_to("/dev/zero")
        rule = "not a regular file"
    out = tmp_path / "out"
    args = {"config": ["simulate", "--config", str(target), "--out", str(out)],
            "campaign": ["montecarlo", "--campaign", str(target), "--out", str(out)],
            "camera": ["vision", "detect", str(frame), "--camera", str(target)],
            "heave csv": ["heave", "estimate", str(target), "--out", str(out)],
            "inertia csv": ["inertia", "experiment", str(exp), "--out", str(out)],
            "runs.toml": ["inertia", "experiment", str(exp), "--out", str(out)],
            "analytic": ["inertia", "analytic", str(target)]}[reader]  # fmt: skip
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2, r.output
    assert f"{target.name}: {rule}" in r.output and "Traceback" not in r.output
    assert not out.exists()
