"""Monte-Carlo campaigns: per-sample seeding, storage, resume, workers, statistics."""

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from buoyland.campaign import CampaignSpec, campaign_statistics, run_campaign, sample_conditions
from buoyland.cli import main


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


def test_two_workers_give_identical_results(serial, tmp_path):
    """Determinism: the same campaign with 2 worker processes gives the same runs table."""
    out, spec, runs = serial
    par = run_campaign(spec, tmp_path / "par", workers=2)
    assert par.drop_columns(["chunk_wall_s"]).equals(runs.drop_columns(["chunk_wall_s"]))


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
