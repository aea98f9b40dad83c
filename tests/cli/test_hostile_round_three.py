"""The rest of issue 39's list, each reproduced and then fixed: numba's own environment,
links and shared temporary names, a user's file among the figures, frames in the wrong
order or of another size, misleading messages, an interrupted stream, unbounded sizes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from buoyland.cli import main
from buoyland.vision import Scene, render


@pytest.mark.parametrize("env", [{"NUMBA_NUM_THREADS": "0"}, {"NUMBA_NUM_THREADS": "abc"},
                                 {"NUMBA_NUM_THREADS": "99999"},
                                 {"NUMBA_THREADING_LAYER": "bogus"}])  # fmt: skip
def test_numbas_environment_is_checked_before_numba_reads_it(env) -> None:
    """NUMBA_NUM_THREADS=0 was a bare ValueError at import, =99999 started that many threads,
    NUMBA_THREADING_LAYER=bogus a ValueError at the first parallel kernel: now the command
    exits 2 naming the variable and its rule, and `import buoyland` raises ImportError."""
    full = {**os.environ, **env}
    cmd = subprocess.run([sys.executable, "-m", "buoyland", "--version"], env=full,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    name = next(iter(env))
    assert cmd.returncode == 2 and f"buoyland: error: {name}=" in cmd.stderr
    assert "Traceback" not in cmd.stderr
    lib = subprocess.run([sys.executable, "-c", "import buoyland"], env=full,
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert lib.returncode == 1 and f"ImportError: {name}=" in lib.stderr


def _png(path: Path, seed: int = 0, size: tuple[int, int] | None = None) -> Path:
    img = render(0.0, 0.0, 1.5, scene=Scene(seed=seed))
    if size is not None:
        img = cv2.resize(img, size)
    cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return path


def test_frames_in_natural_order_and_annotations_of_one_name(tmp_path) -> None:
    """A folder of frame1, frame2, frame10 is read in that order (it was 1, 10, 2); two
    inputs both called x.png are annotated as x_annotated.png and x_2_annotated.png (the
    second overwrote the first)."""
    from buoyland.vision.video import frames

    seq = tmp_path / "seq"
    seq.mkdir()
    for k in (10, 1, 2):
        _png(seq / f"frame{k}.png", seed=k)
    assert [Path(f.source).name for f in frames([seq])] == ["frame1.png", "frame2.png",
                                                            "frame10.png"]  # fmt: skip
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        _png(tmp_path / d / "x.png")
    out = tmp_path / "ann"
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "a" / "x.png"),
                                  str(tmp_path / "b" / "x.png"), "--annotate", str(out)])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == ["x_2_annotated.png", "x_annotated.png"]


def test_an_annotated_video_keeps_frames_of_another_size(tmp_path) -> None:
    """Frames of 752 x 480 and 376 x 240 into one annotated MP4: both frames are in it (the
    second was dropped with only OpenCV's warning), resized, and the command says so."""
    _png(tmp_path / "a.png")
    _png(tmp_path / "b.png", size=(376, 240))
    video = tmp_path / "ann.mp4"
    r = CliRunner().invoke(main, ["vision", "detect", str(tmp_path / "a.png"),
                                  str(tmp_path / "b.png"), "--annotate", str(video)])
    assert r.exit_code == 0, r.output
    assert "1 frames of another size than the first were resized to 752 x 480" in r.output
    cap = cv2.VideoCapture(str(video))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 2
    cap.release()
    assert not [p for p in tmp_path.iterdir() if "partial" in p.name]


def test_two_streams_into_one_jsonl_do_not_mix(tmp_path) -> None:
    """Two detection runs writing one --jsonl at once each write their own temporary file
    (they shared `.NAME.jsonl.partial`: 250 + 3 lines and NUL bytes); the file is then one
    whole run."""
    from buoyland.field.stream import detect_stream

    src = tmp_path / "frames"
    src.mkdir()
    for k in range(6):
        _png(src / f"f{k}.png", seed=k)
    out = tmp_path / "both.jsonl"
    runs = [threading.Thread(target=detect_stream, args=([src],),
                             kwargs={"jsonl": out, "echo": lambda *a, **k: None})
            for _ in range(2)]  # fmt: skip
    for th in runs:
        th.start()
    for th in runs:
        th.join()
    lines = out.read_text().splitlines()
    assert len(lines) == 6 and all(json.loads(line)["detected"] for line in lines)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["both.jsonl", "frames"]


def test_an_interrupted_stream_keeps_its_frames_and_says_so(tmp_path, monkeypatch) -> None:
    """Ctrl-C in the third frame: the two frames done are in the JSONL, and the exit status
    is 130 (it was 0, as if the stream had ended)."""
    from buoyland.vision import Detector

    src = tmp_path / "frames"
    src.mkdir()
    for k in range(5):
        _png(src / f"f{k}.png", seed=k)
    real, calls = Detector.detect, []

    def stop_third(self, *a, **k):  # noqa: ANN001, ANN002, ANN003
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(Detector, "detect", stop_third)
    out = tmp_path / "d.jsonl"
    r = CliRunner().invoke(main, ["vision", "detect", str(src), "--jsonl", str(out)])
    assert r.exit_code == 130 and "stopped after 2 frames" in r.output
    assert len(out.read_text().splitlines()) == 2


def test_images_are_written_by_rename_never_through_a_link(tmp_path) -> None:
    """`vision render --out LINK` overwrote the file the link pointed at; then it replaced
    the link with the image (by rename); now a link is refused, exit 2, the link and its file
    as they were. A plain name is written by rename."""
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    link = tmp_path / "frame.png"
    link.symlink_to(victim)
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(link)])
    assert r.exit_code == 2 and "a link" in r.output, r.output
    assert victim.read_text() == "mine" and link.is_symlink()
    plain = tmp_path / "plain.png"
    r = CliRunner().invoke(main, ["vision", "render", "--out", str(plain)])
    assert r.exit_code == 0, r.output
    assert cv2.imread(str(plain)) is not None


def test_a_users_file_among_the_figures_is_kept(tmp_path) -> None:
    """The figures folder is replaced as a whole (a failed write keeps the old set), but a
    file that is not a figure (a user's notes.txt) moves into the new set; it was deleted."""
    from buoyland.core.files import replacing_folder

    figs = tmp_path / "figures"
    figs.mkdir()
    (figs / "old.png").write_bytes(b"png")
    (figs / "notes.txt").write_text("mine")
    with replacing_folder(figs, owns=lambda name: name.endswith(".png")) as new:
        (new / "new.png").write_bytes(b"png")
    assert sorted(p.name for p in figs.iterdir()) == ["new.png", "notes.txt"]
    assert (figs / "notes.txt").read_text() == "mine"


def test_a_campaigns_chunks_never_go_through_a_link_and_resume_says_what_differs(
    tmp_path,
) -> None:
    """`chunks -> elsewhere` is refused before anything is flown (it wrote into elsewhere);
    a --resume with other options names the differences and does not advise a new folder
    only (it said "use another --out")."""
    from buoyland.campaign.core import run_campaign
    from buoyland.campaign.definition import CampaignSpec
    from buoyland.config import Config, to_dict

    out, elsewhere = tmp_path / "c", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "chunks").symlink_to(elsewhere)
    with pytest.raises(ValueError, match="chunks: is a link"):
        run_campaign(CampaignSpec(samples=1, controllers=("lin",)), out)
    assert not any(elsewhere.iterdir())
    (out / "chunks").unlink()
    first = CampaignSpec(samples=2, controllers=("lin",))
    (out / "campaign.json").write_text(json.dumps({"spec": first.as_dict(),
                                                   "config": to_dict(Config())}))  # fmt: skip
    with pytest.raises(ValueError, match=r"spec.samples 2 there, 3 here.*resume it with the "
                                         r"options it was started with"):  # fmt: skip
        run_campaign(CampaignSpec(samples=3, controllers=("lin",)), out, resume=True)


@pytest.mark.parametrize("args, message", [
    (["vision", "detect", "--camera", "-1"], "--camera -1: a camera device number is 0..1023"),
    (["vision", "detect", "/dev/zero"], "/dev/zero: not a regular file"),
    (["vision", "detect", "{png}", "--log", "{tmp}/missing.ulg"], "missing.ulg: no such file"),
    (["vision", "detect", "{png}", "--mavlink", "nonsense://x"], "--mavlink nonsense://x: not a "
                                                                 "link"),
    (["vision", "detect", "{png}", "--mavlink", "udpout:999.1.1.1:1"],
     "the host '999.1.1.1' does not resolve"),
    (["vision", "detect", "{png}", "--mavlink", "udpout:127.0.0.1:0"], "a port 1..65535"),
], ids=lambda a: " ".join(a) if isinstance(a, list) else None)  # fmt: skip
def test_messages_say_what_is_wrong(tmp_path, args, message) -> None:
    """The issue's misleading messages: "give SOURCES" for --camera -1, "no such file" for
    /dev/zero, "not a ULog" for a missing log, "invalid literal for int()" for a nonsense
    link, and "sent 1 LANDING_TARGET" to an address that does not exist."""
    png = _png(tmp_path / "f.png")
    args = [a.replace("{png}", str(png)).replace("{tmp}", str(tmp_path)) for a in args]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and message in r.output, r.output
    assert "Traceback" not in r.output and "sent" not in r.output


def test_simulate_names_every_scenario_and_sizes_are_bounded(monkeypatch) -> None:
    """simulate("nope") lists the mission too; a 1 kHz record is read (its 0.999 ms median
    step read as a contradiction against a 1 ms floor); a resampling grid larger than its
    bound and a run longer than an hour are refused before anything is allocated."""
    import buoyland
    import buoyland.io.logs as logs
    from buoyland.config import Config, ConfigError, with_overrides
    from buoyland.field.heave_records import read_heave_record

    with pytest.raises(ValueError, match="known: mission, preliminary, descent"):
        buoyland.simulate("nope")
    t = np.arange(0.0, 120.0, 0.001)
    z = 0.5 * np.sin(2 * np.pi * t / 8)
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"khz-{os.getpid()}.csv"
    np.savetxt(path, np.column_stack([t, z]), delimiter=",", header="t_s,z_m", comments="",
               fmt="%.6f")  # fmt: skip
    try:
        rec = read_heave_record(path)
        assert rec.t.size == t.size
    finally:
        path.unlink()
    monkeypatch.setattr(logs, "MAX_GRID", 100)
    jitter = np.arange(200) * 0.1 + np.random.default_rng(0).uniform(0, 0.01, 200)
    with pytest.raises(logs.LogInputError, match="at most 100 are made"):
        logs.resample_uniform(jitter, np.zeros(200))
    with pytest.raises(ConfigError, match="simulation.max_time: must be <= 3600"):
        with_overrides(Config(), {"simulation.max_time": 1e9})


def test_a_value_the_user_set_is_never_drawn_over(tmp_path) -> None:
    """`speed_ref = 0.0`, `waves = []` and `msl_temperature_c = 15.0` in a file were drawn
    over by the mission (a 6.2 m/s wind, three waves, 15.19 C): the defaults' values, set on
    purpose, are now kept and nothing is drawn for them; so is a value set to the default
    that the world's preset would change (`mission.sink_rate = 0.5` under the sea world)."""
    import buoyland
    from buoyland.config import load_config, resolve_preset
    from buoyland.mission.conditions import drawn_conditions

    path = tmp_path / "calm.toml"
    path.write_text("[environment.wind]\nspeed_ref = 0.0\n[environment.atmosphere]\n"
                    "msl_temperature_c = 15.0\n[environment.platform]\nwaves = []\n"
                    "[mission]\nsink_rate = 0.5\n")  # fmt: skip
    cfg = load_config(path)
    new, drawn = drawn_conditions(cfg, 3)
    assert drawn == {}
    env = new.environment
    assert env.wind.speed_ref == 0.0 and env.atmosphere.msl_temperature_c == 15.0
    assert env.platform.waves == ()
    assert resolve_preset(cfg, "sea").mission.sink_rate == 0.5  # the sea preset's is 0.35
    assert resolve_preset(load_config(None), "sea").mission.sink_rate == 0.35
    r = buoyland.simulate(config=path, seed=3, estimator="perfect", controller="lin")
    assert r.summary["drawn_conditions"] == {}
    assert r.config.environment.wind.speed_ref == 0.0


def test_the_mission_refuses_a_platform_position_it_would_not_use(tmp_path) -> None:
    """`[environment.platform] north = 40, east = -30` was reset to 0, 0 in the mission's own
    config.toml: the mission puts the deck at its anchor, so the value is refused (exit 2
    naming it); the preliminary scenario, which uses it, takes it."""
    path = tmp_path / "moved.toml"
    path.write_text("[environment.platform]\nnorth = 40.0\neast = -30.0\n")
    r = CliRunner().invoke(main, ["simulate", "--config", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "environment.platform.north" in r.output, r.output
    assert "anchor" in r.output and not (tmp_path / "o").exists()
    import buoyland

    r = buoyland.simulate("preliminary", config=path)
    assert r.config.environment.platform.north == 40.0


def test_a_campaign_keeps_the_configured_wind(tmp_path) -> None:
    """`montecarlo --config windy.toml` drew 0.13 and 7.65 m/s over a configured 5 m/s: the
    chunk's conditions now carry the configured wind and temperature for every sample (the
    sea is still drawn)."""
    from buoyland.campaign.core import build_chunk
    from buoyland.campaign.definition import CampaignSpec
    from buoyland.config import load_config

    path = tmp_path / "windy.toml"
    path.write_text("[environment.wind]\nspeed_ref = 5.0\ndirection_deg = 90.0\n"
                    "[environment.atmosphere]\nmsl_temperature_c = 20.0\n")  # fmt: skip
    _, conds = build_chunk(CampaignSpec(samples=4, controllers=("lin",)), load_config(path),
                           "lin", [0, 1, 2, 3])  # fmt: skip
    assert [c["wind_mps"] for c in conds] == [5.0] * 4
    assert [c["wind_dir_deg"] for c in conds] == [90.0] * 4
    assert [c["temperature_c"] for c in conds] == [20.0] * 4
    assert len({c["wave0_amp_m"] for c in conds}) == 4


def test_a_failed_move_leaves_the_earlier_run_whole(tmp_path, monkeypatch) -> None:
    """A run into a folder holding an earlier run, whose third file fails to move into place
    (a full disk): the folder holds the earlier run's files, each as it was, and none of the
    new ones (it mixed the two runs); no staging folder is left beside it."""
    import buoyland
    from buoyland.sim.results import write_results

    out = tmp_path / "run"
    first = buoyland.simulate("preliminary", "lin")
    write_results(first, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    second = buoyland.simulate("preliminary", "bks")
    real, moves = Path.replace, []

    def third_fails(self, target):  # noqa: ANN001
        if self.parent.name.startswith(".run.") and not self.parent.name.endswith(".old"):
            moves.append(self.name)  # a staged file going in
            if len(moves) == 3:
                raise OSError(28, "No space left on device", str(target))
        return real(self, target)

    monkeypatch.setattr(Path, "replace", third_fails)
    with pytest.raises(OSError, match="No space left"):
        write_results(second, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
