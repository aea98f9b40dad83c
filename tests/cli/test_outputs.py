"""Outputs and resources (issue 18): every output option is checked before the work, a write
that fails (a full disk) leaves whole files and exit status 2, results keep the user's
permissions, an unreachable scheduler is refused fast, workers end with their parent, and
inputs far beyond reason (a 20000 x 20000 image, a record past the row limit) are refused
before they are read whole."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import struct
import subprocess
import sys
import textwrap
import time
import zlib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from buoyland.cli import main

#: a folder no one can write in, root included (the kernel refuses new files in /proc)
NOWHERE = "/proc/buoyland-nowhere"


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` x ``height`` but carries 100 bytes of pixels."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\0" * 100)) + chunk(b"IEND", b""))  # fmt: skip


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A heave record, an inertia experiment folder and a rendered frame to point commands at."""
    from buoyland.field.heave_records import write_example

    d = tmp_path_factory.mktemp("inputs")
    write_example(d / "heave.csv", peak_period=10.0, seed=0)
    (d / "exp").mkdir()
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(d / "frame.png")])
    assert r.exit_code == 0, r.output
    return d


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--out", NOWHERE],
        ["compare", "--out", NOWHERE],
        ["analysis", "margins", "--out", NOWHERE],
        ["inertia", "simulate-experiment", "--out", NOWHERE],
        ["inertia", "experiment", "{d}/exp", "--out", NOWHERE],
        ["heave", "estimate", "{d}/heave.csv", "--out", NOWHERE],
        ["heave", "example", "--out", f"{NOWHERE}/x.csv"],
        ["vision", "detect", "{d}/frame.png", "--annotate", NOWHERE],
        ["vision", "render", "--out", f"{NOWHERE}/f.png"],
        ["montecarlo", "--samples", "2", "--out", NOWHERE],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_every_output_option_is_checked_before_the_work(inputs, args):
    """Each command whose output folder cannot be written stops at once (well under the
    seconds a flight, an experiment or a campaign takes), with exit status 2 and the
    option named, and prints none of its results."""
    args = [a.replace("{d}", str(inputs)) for a in args]
    started = time.perf_counter()
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2, r.output
    assert "cannot write there" in r.output and ("--out" in r.output or "--annotate" in r.output)
    assert "wrote" not in r.output and "simulated" not in r.output
    assert time.perf_counter() - started < 5.0  # checked first: no flight, no experiment


@pytest.mark.parametrize("out", ["", ".", "..", "{cwd}"])
@pytest.mark.parametrize(
    "command",
    [["simulate", "--scenario", "preliminary"], ["analysis", "margins"],
     ["montecarlo", "--samples", "2"], ["inertia", "simulate-experiment"]],
    ids=lambda a: a[0],
)  # fmt: skip
def test_the_current_folder_is_no_output_folder(tmp_path, monkeypatch, command, out):
    """Issue 39: `simulate --scenario preliminary --out ""` wrote into the current folder,
    replaced the user's own landing.png and summary.json, and exited 0. An empty `--out`, the
    current folder or one above it is refused with exit 2 before any work, and the user's
    files are as they were."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "landing.png").write_bytes(b"the user's own")
    (tmp_path / "summary.json").write_text("{}")
    r = CliRunner().invoke(main, [*command, "--out", out.replace("{cwd}", str(tmp_path))])
    assert r.exit_code == 2, r.output
    assert "the current folder or one above it" in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["landing.png", "summary.json"]
    assert (tmp_path / "landing.png").read_bytes() == b"the user's own"
    assert (tmp_path / "summary.json").read_text() == "{}"


def test_render_to_a_name_opencv_cannot_write_is_refused_first(tmp_path):
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(tmp_path / "x.txt")])
    assert r.exit_code == 2 and "not an image file name OpenCV can write" in r.output
    assert not any(tmp_path.iterdir())


def test_a_full_disk_keeps_whole_files_and_exits_2(tmp_path, monkeypatch):
    """`heave example` on a disk that fills while writing: exit 2 naming the file (not its
    temporary copy), and neither a half-written file nor a temporary one is left."""
    import buoyland.field.heave_records as heave_io

    def full(path, **kw):
        Path(path).write_text("t_s,z_m\n0,0\n")  # part of the record, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(heave_io, "write_example", full)
    out = tmp_path / "x.csv"
    r = CliRunner().invoke(main, ["heave", "example", "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert f"{out}: No space left on device" in r.output and "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_full_disk_during_the_report_keeps_the_earlier_figures(tmp_path, monkeypatch):
    """The campaign report fills figures/ in a temporary folder that replaces the old one
    only when every figure is written: a disk that fills at the second figure leaves the
    earlier report's figures byte for byte, and no temporary folder."""
    import matplotlib.figure

    from buoyland.campaign import CampaignSpec, campaign_statistics, run_campaign
    from buoyland.campaign.report import write_report

    spec = CampaignSpec(samples=2, controllers=("bks",), chunk_size=2, seed=5)
    runs = run_campaign(spec, tmp_path / "c")
    stats = campaign_statistics(runs)
    write_report(runs, stats, tmp_path / "c")
    figs = tmp_path / "c" / "figures"
    before = {p.name: p.read_bytes() for p in figs.iterdir()}
    assert len(before) >= 3
    real, calls = matplotlib.figure.Figure.savefig, []

    def filling(self, *a, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, *a, **kw)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", filling)
    with pytest.raises(OSError, match="No space left"):
        write_report(runs, stats, tmp_path / "c")
    assert {p.name: p.read_bytes() for p in figs.iterdir()} == before
    assert not [p for p in (tmp_path / "c").iterdir() if p.name.startswith(".figures")]


def test_result_files_keep_the_users_permissions(tmp_path):
    """Written through mkstemp (mode 0600), result files are given the mode the umask allows
    (0644 under the usual 022), so a group sharing a cluster folder can read them."""
    from buoyland.core.files import replacing_folder, write_text_atomic

    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "stats.json", "{}")
        with replacing_folder(tmp_path / "figures") as d:
            (d / "a.png").write_bytes(b"")
    finally:
        os.umask(old)
    assert (tmp_path / "stats.json").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "figures").stat().st_mode & 0o777 == 0o755


@pytest.mark.slow
def test_an_unreachable_scheduler_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    """A scheduler that does not answer is refused after SCHEDULER_TIMEOUT_S (Dask's own
    wait is 30 s), naming --scheduler; a malformed address at once; no folder is left."""
    pytest.importorskip("distributed")
    import buoyland.campaign.core as core
    from buoyland.campaign import CampaignSpec, run_campaign
    from buoyland.config import ConfigError

    monkeypatch.setattr(core, "SCHEDULER_TIMEOUT_S", 1)
    spec = CampaignSpec(samples=2, controllers=("bks",), chunk_size=1)
    with pytest.raises(ConfigError, match=r"--scheduler.*cannot reach tcp://127\.0\.0\.1:1"):
        run_campaign(spec, tmp_path / "c", scheduler="tcp://127.0.0.1:1")
    r = CliRunner().invoke(main, ["montecarlo", "--samples", "2", "--scheduler", "no address",
                                  "--out", str(tmp_path / "c")])  # fmt: skip
    assert r.exit_code == 2 and "--scheduler: 'no address' is not 'local' or an address" in r.output
    assert not (tmp_path / "c").exists()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended; only its entry waits for the reaper


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_end_when_the_parent_is_killed(tmp_path):
    """The campaign's worker pool, its parent SIGKILLed while both workers are busy: both
    workers end within 5 s (before, they ran their chunk to the end, orphaned)."""
    script = tmp_path / "parent.py"
    script.write_text(
        textwrap.dedent("""
        import time
        from buoyland.campaign.core import _process_pool
        if __name__ == "__main__":
            pool = _process_pool(2)
            for _ in range(2):
                pool.submit(time.sleep, 120)
            while len(pool._processes) < 2:
                time.sleep(0.05)
            time.sleep(2.0)  # both started and busy
            print(" ".join(str(p) for p in pool._processes), flush=True)
            time.sleep(120)
    """)
    )
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in parent.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 5.0
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(_alive(p) for p in pids)
    finally:
        parent.kill()
        for p in pids if "pids" in locals() else []:
            with __import__("contextlib").suppress(OSError):
                os.kill(p, signal.SIGKILL)


def test_an_image_far_beyond_the_camera_is_refused_from_its_header(tmp_path):
    """A PNG that claims 20000 x 20000 pixels (3.7 GB once decoded by OpenCV) is refused
    from its header, naming its size and the limit; `vision detect` reports it, exit 2."""
    from buoyland.vision import VisionInputError, image_size, read_image

    big = tmp_path / "big.png"
    big.write_bytes(_png_header(20000, 20000))
    assert image_size(big) == (20000, 20000)
    with pytest.raises(VisionInputError, match=r"20000 x 20000 pixels; at most 40,000,000"):
        read_image(big)
    r = CliRunner().invoke(main, ["vision", "detect", str(big)])
    assert r.exit_code == 2 and "20000 x 20000 pixels" in r.output


def test_a_record_past_the_row_limit_is_refused_with_the_limit(tmp_path, monkeypatch):
    import buoyland.field.heave_records as heave_io
    from buoyland.field.heave_records import HeaveInputError, read_heave_csv

    heave_io.write_example(tmp_path / "h.csv", peak_period=10.0, seed=0)
    rows = sum(1 for _ in (tmp_path / "h.csv").open()) - 1
    monkeypatch.setattr(heave_io, "MAX_ROWS", rows - 1)
    with pytest.raises(HeaveInputError, match=rf"{rows:,} rows; at most {rows - 1:,} are read"):
        read_heave_csv(tmp_path / "h.csv")
    monkeypatch.setattr(heave_io, "MAX_BYTES", 1000)
    with pytest.raises(HeaveInputError, match="MiB; records up to 0 MiB"):
        read_heave_csv(tmp_path / "h.csv")


def test_target_design_refuses_nan_and_impossible_rings():
    """The Python API's TargetDesign: a NaN or negative diameter and a ring that does
    not surround the disc are refused by name (a NaN disc gave NaN ranges, exit 0); a zero
    disc renders a scene without the target, and a Detector refuses it."""
    from buoyland.vision import Detector, TargetDesign, VisionInputError

    for kw in ({"disc": float("nan")}, {"disc": -0.1}, {"ring_outer": float("inf")},
               {"ring_outer": 1.0, "ring_inner": 1.2}):  # fmt: skip
        with pytest.raises(VisionInputError, match="target (disc|ring)"):
            TargetDesign(**kw)
    assert TargetDesign.near_far().ring_outer == 1.0
    TargetDesign(disc=0.0)  # a rendered scene without the target
    with pytest.raises(VisionInputError, match="a detector needs a disc diameter > 0"):
        Detector(target=TargetDesign(disc=0.0))


@pytest.mark.slow
def test_a_zero_byte_chunk_on_resume_is_named_with_the_way_to_recompute_it(tmp_path):
    from buoyland.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec(samples=2, controllers=("bks",), chunk_size=1, seed=6)
    out = tmp_path / "c"
    run_campaign(spec, out)
    chunk = out / "chunks" / "bks-000001.parquet"
    chunk.write_bytes(b"")
    with pytest.raises(ValueError, match=r"bks-000001\.parquet: unreadable chunk.*delete it and "
                                         r"--resume to recompute it"):  # fmt: skip
        run_campaign(spec, out, resume=True)
    chunk.unlink()
    runs = run_campaign(spec, out, resume=True)
    assert runs.num_rows == 2 and pq.read_table(chunk).num_rows == 1
    shutil.rmtree(out)
    assert np.isfinite(runs.column("ZDTD_mps").to_numpy()).all()


@pytest.mark.slow
def test_a_run_into_an_older_runs_folder_leaves_none_of_its_files(tmp_path):
    """Issue 17: a run into a folder holding an older run left the old landing.png beside
    the new results. A descent that touches down, then a preliminary run that does not, into
    one folder: the landing figure goes, and summary.json carries the version that wrote it."""
    import json

    import buoyland

    out = tmp_path / "run"
    for scenario in ("descent", "preliminary"):
        r = CliRunner().invoke(main, ["simulate", "--scenario", scenario, "--out", str(out),
                                      "--quiet"])  # fmt: skip
        assert r.exit_code == 0, r.output
        if scenario == "descent":
            assert (out / "landing.png").exists()
    assert not (out / "landing.png").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "preliminary"
    assert summary["buoyland"]["version"] == buoyland.__version__


def test_epoch_timestamps_are_read_as_seconds(tmp_path):
    """Issue 17: a heave CSV with epoch timestamps (1.7e9 s) ended in a TypeError from
    np.polyfit. It is estimated like any record: an 8 s sea reads 8 s within 1 %."""
    import json

    t = 1.7e9 + np.arange(20000) * 0.02
    z = 0.5 * np.sin(2 * np.pi * t / 8.0) + 0.05 * np.random.default_rng(0).standard_normal(t.size)
    path = tmp_path / "epoch.csv"
    np.savetxt(path, np.c_[t, z], delimiter=",", header="t_s,z_m", comments="", fmt="%.6f")
    r = CliRunner().invoke(main, ["heave", "estimate", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    period = json.loads((tmp_path / "o" / "heave.json").read_text())["final_period_s"]
    assert period == pytest.approx(8.0, rel=0.01)


def test_a_cold_kernel_cache_is_announced(tmp_path, monkeypatch):
    """Issue 17: the first run compiled for tens of seconds without a word. An empty cache
    counts as cold (the commands print a notice); so does one holding kernels that no
    finished compile recorded (a compile stopped by Ctrl-C left 60 of 93 and was counted as
    done); one whose compile finished does not, until a kernel it recorded is gone."""
    from buoyland.core import jitcache
    from buoyland.core.jitcache import cache_is_cold, mark_complete, own_subfolders

    monkeypatch.setitem(jitcache._FOLDER, "now", tmp_path)
    assert cache_is_cold()
    sub = own_subfolders(tmp_path)[0]  # where numba files this checkout's kernels
    sub.mkdir()
    for i in range(60):
        (sub / f"k{i}.nbi").write_bytes(b"")
    assert cache_is_cold()  # 60 kernels, no finished compile
    assert mark_complete(tmp_path) == 60
    assert not cache_is_cold()
    (sub / "k7.nbi").unlink()
    assert cache_is_cold()


def test_no_command_summary_is_cut_off():
    """Issue 17: `buoyland heave --help` showed the `example` summary cut off ("..."). The
    command lists of every group's help, as an 80-column terminal shows them, are whole."""
    import click

    groups = [(name, cmd) for name, cmd in main.commands.items() if isinstance(cmd, click.Group)]
    for args in ([], *([name] for name, _ in groups)):
        r = CliRunner().invoke(main, [*args, "--help"], terminal_width=80)
        listing = r.output.split("Commands:", 1)[1]
        cut = [line for line in listing.splitlines() if line.rstrip().endswith("...")]
        assert r.exit_code == 0 and cut == [], (args, cut)
