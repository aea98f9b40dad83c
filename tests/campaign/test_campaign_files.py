"""Nothing lost, nothing mixed (issue 18, items 1, 3 and 4): one campaign per folder at a
time, no write through a link, and only this campaign's chunks in its table."""

from __future__ import annotations

import shutil
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from buoyland.campaign import CampaignSpec, run_campaign
from buoyland.campaign.core import campaign_lock
from buoyland.cli import main
from buoyland.cli.campaign import default_workers
from buoyland.core.files import write_text_atomic


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("camp")
    spec = CampaignSpec(samples=2, controllers=("bks",), chunk_size=1, seed=3)
    return out, spec, run_campaign(spec, out)


@pytest.mark.slow
def test_a_second_campaign_into_a_folder_in_use_is_refused(done, tmp_path):
    """While one campaign holds the folder, another into it fails at once, naming the
    holder, and writes nothing; after the first ends the folder is free again."""
    out = tmp_path / "busy"
    spec = CampaignSpec(samples=2, controllers=("bks",), chunk_size=1, seed=4)
    with campaign_lock(out):
        with pytest.raises(ValueError, match=r"a campaign is writing here already \(pid \d+"):
            run_campaign(spec, out)
        assert not (out / "campaign.json").exists() and not (out / "chunks").exists()
        r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--controllers", "bks",
                                      "--no-report", "--out", str(out)])  # fmt: skip
        assert r.exit_code == 2 and "a campaign is writing here already" in r.output
    with campaign_lock(out):  # released
        pass


def test_write_replaces_a_link_and_leaves_its_target(tmp_path):
    """A result file that is a symbolic link to a file elsewhere is replaced by a file; the
    link's target keeps its content."""
    target = tmp_path / "elsewhere.json"
    target.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    (out / "stats.json").symlink_to(target)
    write_text_atomic(out / "stats.json", "{}")
    assert target.read_text() == "precious"
    assert not (out / "stats.json").is_symlink() and (out / "stats.json").read_text() == "{}"
    assert sorted(p.name for p in out.iterdir()) == ["stats.json"]  # no temporary left


@pytest.mark.slow
def test_resume_does_not_write_through_linked_outputs(done, tmp_path):
    """`montecarlo --resume` into a folder whose stats.json and stats.csv link to files
    elsewhere replaces the links and leaves the files they pointed to alone."""
    src, spec, _ = done
    out = tmp_path / "linked"
    shutil.copytree(src, out)
    for name in ("stats.json", "stats.csv"):
        (tmp_path / f"victim-{name}").write_text("keep me")
        (out / name).unlink(missing_ok=True)
        (out / name).symlink_to(tmp_path / f"victim-{name}")
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--controllers", "bks",
                                  "--chunk-size", "1", "--seed", "3", "--no-report",
                                  "--resume", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    for name in ("stats.json", "stats.csv"):
        assert (tmp_path / f"victim-{name}").read_text() == "keep me"
        assert not (out / name).is_symlink()


@pytest.mark.slow
def test_resume_keeps_the_campaigns_own_chunk_size(done, tmp_path):
    """`montecarlo --resume` without --chunk-size completes a campaign made in chunks of 1
    (not the default 250, which would make it another campaign): the missing chunk is flown
    and the table equals the uninterrupted one."""
    src, spec, runs = done
    out = tmp_path / "resumed"
    shutil.copytree(src, out)
    (out / "chunks" / "bks-000001.parquet").unlink()
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--controllers", "bks",
                                  "--seed", "3", "--no-report", "--resume", "--workers", "1",
                                  "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert (out / "chunks" / "bks-000001.parquet").exists()
    again = pq.read_table(out / "runs.parquet")
    assert again.equals(runs.drop_columns(["chunk_wall_s"]))


def test_default_workers_one_per_core_and_chunk():
    """`--workers` left out: as many processes as cores, but none without a chunk to fly."""
    spec = CampaignSpec()  # 200 samples, BKS and IBKS, chunks of 250: two chunks
    assert spec.chunk_size == 250
    assert default_workers(spec, 2) == 2
    assert default_workers(spec, 16) == 2
    assert default_workers(CampaignSpec(samples=1000, controllers=("ibks",)), 16) == 4
    assert default_workers(CampaignSpec(samples=1000, controllers=("ibks",)), 2) == 2
    assert default_workers(CampaignSpec(samples=3, controllers=("lin",)), 8) == 1


@pytest.mark.slow
def test_foreign_chunks_are_never_merged(done, tmp_path):
    """An extra Parquet file in chunks/ is not part of the table; a chunk of another campaign
    in place of one of this campaign's is refused on resume, with the way out."""
    src, spec, runs = done
    out = tmp_path / "foreign"
    shutil.copytree(src, out)
    shutil.copy(out / "chunks" / "bks-000000.parquet", out / "chunks" / "ibks-000000.parquet")
    again = run_campaign(spec, out, resume=True)
    assert again.num_rows == runs.num_rows
    assert set(again.column("controller").to_pylist()) == {"bks"}
    # a chunk of a seed-4 campaign dropped in for chunk 1
    other = tmp_path / "other"
    run_campaign(CampaignSpec(samples=2, controllers=("bks",), chunk_size=1, seed=4), other)
    shutil.copy(other / "chunks" / "bks-000001.parquet", out / "chunks" / "bks-000001.parquet")
    with pytest.raises(ValueError, match="belongs to another campaign.*delete it"):
        run_campaign(spec, out, resume=True)
    # and a chunk without campaign.json beside it is checked just the same
    (out / "campaign.json").unlink()
    with pytest.raises(ValueError, match="belongs to another campaign"):
        run_campaign(spec, out)
    assert pq.read_table(other / "runs.parquet").num_rows == 2


def test_distributions_outside_the_physical_range_stop_before_any_flight(tmp_path):
    """A normal wind with mean 4 and std 3 draws negative speeds: refused before the first
    chunk with the condition, the sample and the rule (it aborted mid-run with
    'speed_ref: must be >= 0', leaving campaign.json and chunks/)."""
    from buoyland.campaign.definition import Distribution
    from buoyland.config import ConfigError

    spec = CampaignSpec(samples=200, controllers=("bks",), seed=1,
                        distributions={"wind_mps": Distribution("normal", 4.0, 3.0)})  # fmt: skip
    out = tmp_path / "wind"
    with pytest.raises(ConfigError, match=r"distributions.wind_mps.*sample \d+.*>= 0"):
        run_campaign(spec, out)
    assert not out.exists()
    args = ["montecarlo", "--samples", "1", "--uncertainty", "mass=inf"]
    r = CliRunner().invoke(main, [*args, "--out", str(tmp_path / "u")])
    assert r.exit_code == 2 and "mass" in r.output and not (tmp_path / "u").exists()


@pytest.mark.slow
def test_the_lock_is_held_to_the_last_file(tmp_path, monkeypatch):
    """Issue 39: `montecarlo` released the folder's lock before stats.json, summary.json and
    the report were written, and a `--resume` started then ran beside it. Now the lock is
    held while each of them is written: a campaign started at that moment is refused."""
    import buoyland.cli.campaign as cli_campaign

    out = tmp_path / "c"
    seen = []
    real = cli_campaign.write_text_atomic

    def write(path, text):
        spec = CampaignSpec(samples=1, controllers=("bks",), chunk_size=1, seed=5)
        with pytest.raises(ValueError, match="a campaign is writing here already"):
            run_campaign(spec, out)
        seen.append(Path(path).name)
        return real(path, text)

    monkeypatch.setattr(cli_campaign, "write_text_atomic", write)
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--controllers", "bks",
                                  "--no-report", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert seen == ["stats.json", "summary.json"]


@pytest.mark.slow
def test_a_chunk_under_another_chunks_name_is_refused(done, tmp_path):
    """Issue 39: a chunk of the same campaign copied under another chunk's name was merged
    (samples 0, 0, 1, 1). A resume now reads each kept chunk's own samples and refuses one
    that does not hold those of its name, naming both."""
    out, spec, _ = done
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    shutil.copy(copy / "chunks" / "bks-000000.parquet", copy / "chunks" / "bks-000001.parquet")
    with pytest.raises(ValueError, match=r"bks-000001.parquet: holds bks 0..0, not bks 1..1"):
        run_campaign(spec, copy, resume=True)


@pytest.mark.slow
def test_resume_reads_the_campaign_from_its_folder(done, tmp_path):
    """`montecarlo --resume --out DIR` with no other option (it needed every option repeated,
    and then advised another --out): the campaign and config stored in DIR/campaign.json are
    resumed, the missing chunk flown and the table the uninterrupted one's; an option that
    differs is refused naming it."""
    src, spec, runs = done
    out = tmp_path / "bare"
    shutil.copytree(src, out)
    (out / "chunks" / "bks-000001.parquet").unlink()
    r = CliRunner().invoke(main, ["montecarlo", "--no-report", "--resume", "--workers", "1",
                                  "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert pq.read_table(out / "runs.parquet").equals(runs.drop_columns(["chunk_wall_s"]))
    r = CliRunner().invoke(main, ["montecarlo", "--no-report", "--resume", "--samples", "3",
                                  "--out", str(out)])  # fmt: skip
    assert r.exit_code == 2 and "spec.samples 2 there, 3 here" in r.output, r.output
