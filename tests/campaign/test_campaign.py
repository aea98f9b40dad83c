"""Monte-Carlo campaigns: definition, per-sample seeding, storage, resume, workers, Dask,
statistics, risk analysis and the report."""

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from buoyland.campaign import (
    CampaignSpec,
    Distribution,
    campaign_statistics,
    load_campaign,
    run_campaign,
    sample_conditions,
)
from buoyland.campaign.definition import sea_state_distributions
from buoyland.campaign.risk import exceedance, radius_at_risk
from buoyland.cli import main
from buoyland.config import Config, ConfigError


def test_conditions_follow_section_8_1_and_the_sample_index():
    """Each sample's conditions depend on (seed, index) only, and lie in the Section 8-1 ranges."""
    a = sample_conditions(3, 17)
    assert a == sample_conditions(3, 17)
    assert a != sample_conditions(3, 18) and a != sample_conditions(4, 17)
    draws = [sample_conditions(0, i) for i in range(400)]
    ranges = (
        ("x0_m", -2.5, 2.5), ("h0_m", 30, 31), ("wind_mps", 0, 8), ("temperature_c", 0, 30),
        ("wave0_amp_m", 0, 1), ("wave1_period_s", 5, 15), ("wave2_phase_deg", 0, 360),
    )  # fmt: skip
    for key, lo, hi in ranges:
        x = np.array([d[key] for d in draws])
        assert x.min() >= lo and x.max() <= hi
        assert x.min() < lo + 0.1 * (hi - lo) and x.max() > hi - 0.1 * (hi - lo)  # uniform, spread


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    spec = CampaignSpec(samples=2, controllers=("ibks",), chunk_size=1, seed=5)
    return out, spec, run_campaign(spec, out)


@pytest.mark.slow
def test_campaign_rows_and_statistics(serial):
    """One row per sample and controller with conditions, outcome and criteria; Table 8-1-style
    statistics with a success rate and its interval."""
    out, spec, runs = serial
    assert runs.num_rows == 2
    rows = runs.to_pylist()
    assert [r["sample"] for r in rows] == [0, 1]
    assert {"outcome", "ZDTD_mps", "XTD_m", "wave0_amp_m", "t_land_relative_s", "seed"} <= set(
        rows[0]
    )
    st = campaign_statistics(runs)["ibks"]
    assert st["samples"] == 2 and 0.0 <= st["success_rate"] <= 1.0
    lo, hi = st["success_ci95"]
    assert lo <= st["success_rate"] <= hi
    assert pq.read_table(out / "runs.parquet").num_rows == 2


@pytest.mark.slow
def test_two_workers_give_identical_results(serial, tmp_path):
    """Determinism: the same campaign with 2 worker processes gives the same runs table."""
    out, spec, runs = serial
    par = run_campaign(spec, tmp_path / "par", workers=2)
    assert par.drop_columns(["chunk_wall_s"]).equals(runs.drop_columns(["chunk_wall_s"]))


@pytest.mark.slow
def test_interrupted_campaign_resumes_to_the_same_table(serial, tmp_path):
    """A campaign whose second chunk is missing (killed part-way) resumes: the finished chunk is
    kept, not recomputed, and the result equals the uninterrupted run."""
    import shutil

    out, spec, runs = serial
    part = tmp_path / "part"
    shutil.copytree(out, part)
    (part / "chunks" / "ibks-000001.parquet").unlink()
    (part / "runs.parquet").unlink()
    kept = (part / "chunks" / "ibks-000000.parquet").stat().st_mtime_ns
    with pytest.raises(ValueError, match="--resume"):
        run_campaign(spec, part)
    resumed = run_campaign(spec, part, resume=True)
    assert (part / "chunks" / "ibks-000000.parquet").stat().st_mtime_ns == kept
    assert resumed.drop_columns(["chunk_wall_s"]).equals(runs.drop_columns(["chunk_wall_s"]))


def test_cli_montecarlo_rejects_bad_values(tmp_path):
    r = CliRunner().invoke(
        main, ["montecarlo", "--controllers", "pid", "--out", str(tmp_path / "x")]
    )
    assert r.exit_code == 2 and "unknown controller" in r.output
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "0"])
    assert r.exit_code == 2


def test_changing_one_distribution_leaves_the_other_draws():
    """One uniform variate per condition in a fixed order: overriding the wind's distribution
    changes the wind only; a fixed condition takes its value; a normal one its quantile."""
    base = sample_conditions(2, 5)
    d = {**sea_state_distributions(4), "wind_mps": Distribution("fixed", 3.0),
         "temperature_c": Distribution("normal", 15.0, 0.0)}  # fmt: skip
    other = sample_conditions(2, 5, d)
    assert other["wind_mps"] == 3.0 and other["temperature_c"] == 15.0
    assert {k: v for k, v in other.items() if k not in ("wind_mps", "temperature_c")} == {
        k: v for k, v in base.items() if k not in ("wind_mps", "temperature_c")
    }


def test_sea_state_presets_bound_wind_and_heave():
    """Beaufort presets: level 4 is Section 8-1 (8 m/s, 1 m); level 2 caps the wind at 3.3 m/s
    and each heave amplitude at 0.2 m; level 0 has a still deck."""
    d4 = sea_state_distributions(4)
    assert (d4["wind_mps"].b, d4["wave_amp_m"].b) == (8.0, 1.0)
    draws = [sample_conditions(0, i, sea_state_distributions(2)) for i in range(200)]
    assert max(c["wind_mps"] for c in draws) <= 3.3
    assert max(c["wave1_amp_m"] for c in draws) <= 0.2
    still = [sample_conditions(0, i, sea_state_distributions(0)) for i in range(20)]
    assert all(c["wave0_amp_m"] == 0.0 for c in still)
    d6 = sea_state_distributions(6)  # WMO: 13.8 m/s, probable wave height 3 m
    assert (d6["wind_mps"].b, d6["wave_amp_m"].b) == (13.8, 3.0)
    with pytest.raises(ValueError, match="sea_state"):
        sea_state_distributions(7)


def test_the_sea_world_sets_wind_turbulence_sea_and_camera_from_the_level():
    """World ``sea`` at Beaufort 4: the wind at 10 m inside the WMO band 5.5..7.9 m/s (drawn
    at 100 m through the 0.10 power law), Dryden turbulence, a JONSWAP sea of the
    Pierson-Moskowitz H_s = 0.21 U19.5^2 / g for that wind, no sinusoids, a moving deck,
    landing-gear feet, camera noise."""
    from buoyland.campaign.core import build_chunk
    from buoyland.plant.layout import P_CONTACT, P_DECK_TILT, P_NWAVES, P_TURB
    from buoyland.sensors.models import SP_CAM_S

    spec = CampaignSpec(samples=8, controllers=("bks",), world="sea", sea_state=4)
    b, conds = build_chunk(spec, Config(), "bks", list(range(8)))
    for c in conds:
        u10 = c["wind_mps"] * (10.0 / 100.0) ** 0.10
        assert 5.5 <= u10 <= 7.9
        u195 = c["wind_mps"] * (19.5 / 100.0) ** 0.10
        assert c["sea_hs_m"] == pytest.approx(0.21 * u195**2 / 9.80665)
        assert 0.7 < c["sea_hs_m"] < 1.6 and 4.2 < c["sea_tp_s"] < 6.3
        assert all(c[f"wave{k}_amp_m"] == 0.0 for k in range(3))
    assert (b.params[:, P_TURB] == 1.0).all() and (b.params[:, P_NWAVES] == 32).all()
    assert (b.params[:, P_DECK_TILT] == 1.0).all() and (b.params[:, P_CONTACT] == 1.0).all()
    assert b.estimator.sensors.params[0, SP_CAM_S] == 0.02
    delays = b.estimator.sensors.delays
    assert delays.min() >= 6 and delays.max() <= 20 and len(set(delays)) > 2
    thesis, _ = build_chunk(CampaignSpec(samples=8, controllers=("bks",)), Config(), "bks", [0])
    assert thesis.params[0, P_TURB] == 0.0 and thesis.params[0, P_NWAVES] == 3


def test_campaign_toml_is_read_and_bad_fields_are_named(tmp_path):
    good = tmp_path / "c.toml"
    good.write_text(
        'samples = 30\ncontrollers = ["lin", "ibks"]\nestimator = "ekf"\nsea_state = 3\n'
        "[uncertainty]\nmass = 1.25\n"
        '[distributions.wind_dir_deg]\nkind = "fixed"\nvalue = 90.0\n'
    )
    spec = load_campaign(good)
    assert spec.samples == 30 and spec.controllers == ("lin", "ibks")
    assert spec.uncertainty == {"mass": 1.25} and spec.conditions()["wind_mps"].b == 5.4
    assert spec.conditions()["wind_dir_deg"] == Distribution("fixed", 90.0)
    cases = [
        ("samples = 0", "samples"),
        ('controllers = ["pid"]', "controllers"),
        ('estimator = "ukf"', "estimator"),
        ("sea_state = 7", "sea_state"),
        ('world = "mars"', "world"),
        ("[uncertainty]\nmass = -1", "uncertainty.mass"),
        ('[distributions.wind_mps]\nkind = "uniform"\nlow = 5\nhigh = 1', "wind_mps.high"),
        ('[distributions.gusts]\nkind = "fixed"\nvalue = 1', "distributions.gusts"),
        ("colour = 1", "colour"),
    ]
    for text, field in cases:
        bad = tmp_path / "bad.toml"
        bad.write_text(text + "\n")
        with pytest.raises(ConfigError, match=field):
            load_campaign(bad)
        r = CliRunner().invoke(main, ["montecarlo", "--campaign", str(bad), "--out",
                                      str(tmp_path / "never")])  # fmt: skip
        assert r.exit_code == 2 and field.split(".")[-1] in r.output
        assert not (tmp_path / "never").exists()  # nothing half-written


TABLE_8_7 = {  # means and stds of PHITD, TTATD, XTD, YTD, ZDTD
    "bks": ((-0.1409, -0.0950, 0.0409, -0.0443, 0.7705), (2.0923, 1.8025, 0.0550, 0.0847, 0.2563)),
    "ibks": ((-0.1660, 0.0085, 0.0064, -0.0849, 0.7009), (1.9672, 1.8131, 0.0579, 0.0914, 0.2493)),
}
TABLE_8_13 = {
    "bks": (1.8534e-6, 3.0203e-8, 1.0101e-24, 9.7684e-9, 8.0484e-7),
    "ibks": (4.0663e-7, 3.4808e-8, 4.8824e-20, 9.5568e-7, 9.3917e-8),
}


def test_risk_reproduces_table_8_13_from_table_8_7():
    """Section 8-6: the fitted-normal exceedance of Table 8-7's means and stds gives Table 8-13.
    Tolerance: Table 8-7 prints 4 decimals, so each Table 8-13 value must lie within the range
    the risk takes when each printed mean and std moves by its rounding, +-0.5e-4.

    XTD is the exception, and the docs say so: Table 8-13's 1.0e-24 (BKS) and 4.9e-20 (IBKS)
    are not what Table 8-7's XTD fits give (1.5e-18, 4.1e-19, 8.7 and 8.9 standard
    deviations out) for any rounding of them; they would need stds of 0.047 and 0.056."""
    keys = ("PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m", "ZDTD_mps")
    for c, (means, stds) in TABLE_8_7.items():
        for i, key in enumerate(keys):
            if key == "XTD_m":
                assert exceedance(key, means[i], stds[i]) > 5 * TABLE_8_13[c][i]
                continue
            vals = [exceedance(key, means[i] + dm, stds[i] + ds)
                    for dm in (-5e-5, 0, 5e-5) for ds in (-5e-5, 0, 5e-5)]  # fmt: skip
            assert min(vals) * 0.9999 <= TABLE_8_13[c][i] <= max(vals) * 1.0001, (c, key)


def test_landing_radius_at_1e6_is_the_thesis_0_52_m():
    """Fig. 8-27: the worst axis of the worst controller of Table 8-7 (IBKS's YTD) reaches a
    risk of 1e-6 at R = 0.52 m (Section 8-6); to the printed two decimals."""
    fits = [(m[2 + a], s[2 + a]) for m, s in TABLE_8_7.values() for a in (0, 1)]
    assert radius_at_risk(fits, 1e-6) == pytest.approx(0.52, abs=0.005)
    r = radius_at_risk(fits, 1e-6)
    assert max(exceedance("YTD_m", m, s, r) for m, s in fits) == pytest.approx(1e-6, rel=1e-6)


@pytest.mark.slow
def test_chunking_does_not_change_a_sample(serial, tmp_path):
    """A sample's conditions and noise are keyed by its index: one chunk of two equals two
    chunks of one."""
    out, spec, runs = serial
    import dataclasses

    whole = run_campaign(dataclasses.replace(spec, chunk_size=2), tmp_path / "whole")
    assert whole.drop_columns(["chunk_wall_s"]).equals(runs.drop_columns(["chunk_wall_s"]))


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_results(serial, tmp_path):
    """The Dask executor (a local cluster of two worker processes) gives the same table."""
    pytest.importorskip("distributed")
    out, spec, runs = serial
    dk = run_campaign(spec, tmp_path / "dask", workers=2, scheduler="local")
    assert dk.drop_columns(["chunk_wall_s"]).equals(runs.drop_columns(["chunk_wall_s"]))


@pytest.mark.slow
def test_report_and_cli_outputs(tmp_path):
    """`buoyland montecarlo` writes the runs, the statistics and one HTML report with every
    figure embedded; the radius at 1e-6 is reported, and the losses with the combined risk
    (printed, in summary.json and in the report)."""
    out = tmp_path / "mc"
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--controllers", "ibks",
                                  "--chunk-size", "2", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "radius at 1e-6" in r.output
    for name in ("runs.parquet", "stats.json", "stats.csv", "summary.json", "report.html"):
        assert (out / name).exists()
    assert "ibks: lost 0 of 2" in r.output
    summary = json.loads((out / "summary.json").read_text())["ibks"]
    assert summary["loss"]["count"] == 0
    assert summary["loss"]["ci95"][1] == pytest.approx(0.658, abs=1e-3)  # Wilson, 0 of 2
    assert summary["unsafe"]["combined_upper95"] >= summary["loss"]["ci95"][1]
    assert summary["peak_tilt_deg"]["max"] < 30.0
    page = (out / "report.html").read_text()
    assert "Vehicles lost and the combined risk" in page
    assert page.count("data:image/png;base64,") == 4  # boxplots, conditions, ECDF, risk
    assert "Table 8-13" in page
    assert math.isfinite(campaign_statistics(pq.read_table(out / "runs.parquet"))["ibks"]
                         ["ZDTD_mps"]["mean"])  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_progress_counts_missions_as_they_end(tmp_path, workers):
    """Issue 17: progress moved once per chunk. It now counts missions (a sample flown by one
    controller) as each ends, in this process and from worker processes (through the queue
    they get at start): a chunk of 3 missions reports more than once, the count never goes
    back, and it ends at the total. A resumed campaign starts from the missions it kept."""
    spec = CampaignSpec(samples=3, controllers=("bks",), chunk_size=3, seed=2)
    calls: list[tuple[int, int]] = []
    run_campaign(spec, tmp_path / "p", workers=workers, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    assert calls[0] == (0, 3) and calls[-1] == (3, 3)
    assert done == sorted(done) and len(set(done)) >= 3  # 0, some missions, all
    calls.clear()
    run_campaign(spec, tmp_path / "p", resume=True, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(3, 3)]


def test_progress_lines_off_a_terminal_come_at_most_every_ten_seconds(monkeypatch, capsys):
    """Piped to a file, the campaign printed `chunks` and then nothing until the end; now a
    line on standard error at most every 10 s of progress, and one at the end."""
    import buoyland.cli as cli

    clock = iter([0.0, 0.0, 3.0, 9.0, 11.0, 15.0, 26.0, 27.0])
    monkeypatch.setattr(cli.time, "perf_counter", lambda: next(clock))
    monkeypatch.setattr(cli.sys.stderr, "isatty", lambda: False, raising=False)
    with cli._Progress("missions") as bar:
        for done in (0, 10, 20, 30, 40, 50, 60):
            bar.update(done, 60)
    lines = capsys.readouterr().err.splitlines()
    # the rate is measured from the first mission (10 at 3 s), not the start (the compile):
    # at 11 s, 20 more in 8 s leave 30 for 12 s; at 26 s, 40 in 23 s leave 10 for 5.75 s
    assert lines == ["missions 30 of 60 (50 %) after 11 s; about 12 s left",
                     "missions 50 of 60 (83 %) after 26 s; about 6 s left",
                     "missions 60 of 60 (100 %) after 27 s"]  # fmt: skip
