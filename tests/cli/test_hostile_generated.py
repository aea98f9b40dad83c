"""Every typed option of every command, driven by values its type refuses: NaN, infinities,
numbers beyond float, text for numbers, fractions and huge integers for counts, one past
each bound, unknown choices, empty strings. Each must end in exit status 2 with the option
named, no traceback, and nothing written in the working folder.

The cases are made from the commands themselves (click's declared types and bounds), so a
new option is covered when it is added. The whole list runs here (341 cases, seconds); it
is fixed, not random, so a failure names its case. The path cases (``PATH_CASES``, 118) try
special files and links on every path parameter, read or written: on their first run they
found a written file's link replaced by the file (``heave example --out``, ``vision detect
--jsonl``) and an empty JSONL left by a run whose every input failed.
``BUOYLAND_HOSTILE_REPEAT=N`` runs every case N times in N fresh folders (on demand). The
counts without an upper bound it found (``--samples``, ``--chunk-size``, ``--workers``
took 10^23) are bounded by ``campaign.definition.MAX_SAMPLES``, ``MAX_CHUNK`` and
``cli._common.MAX_WORKERS``.
"""

from __future__ import annotations

import os

import click
import pytest
from click.testing import CliRunner

from buoyland.cli import main


def _commands(cmd: click.Command, path: tuple[str, ...] = ()):
    if isinstance(cmd, click.Group):
        for name, sub in sorted(cmd.commands.items()):
            yield from _commands(sub, (*path, name))
    else:
        yield path, cmd


def _refused(opt: click.Option) -> list[str]:
    """Values of ``opt``'s declared type that the type itself must refuse."""
    t = opt.type
    kind = type(t).__name__
    out: list[str] = []
    if kind in ("FiniteRange", "FloatRange") or t is click.FLOAT:
        out = ["nan", "inf", "-inf", "1e400", "abc", ""]
        lo, hi = getattr(t, "min", None), getattr(t, "max", None)
        if lo is not None:
            out.append(repr(float(lo) - max(1.0, abs(float(lo)))))
        if hi is not None:
            out.append(repr(float(hi) * 10 + 1))
    elif kind == "IntRange" or t is click.INT:
        out = ["1.5", "abc", "", "99999999999999999999999"]
        lo, hi = getattr(t, "min", None), getattr(t, "max", None)
        if lo is not None:
            out.append(str(lo - 1))
        if hi is not None:
            out.append(str(hi + 1))
    elif kind == "Choice":
        out = ["nope", ""]
    return out


CASES = [
    (path, opt.opts[0], value)
    for path, cmd in _commands(main)
    for opt in cmd.params
    if isinstance(opt, click.Option) and not opt.is_flag and opt.opts[0].startswith("--")
    for value in _refused(opt)
]


def test_the_cases_cover_every_command() -> None:
    """Every command with a typed option is in the list; the list is as long as measured."""
    covered = {" ".join(p) for p, _, _ in CASES}
    assert {"simulate", "montecarlo", "envelope", "compare", "compile", "heave estimate",
            "heave predict", "vision detect", "vision render", "analysis margins",
            "inertia design"} <= covered  # fmt: skip
    assert len(CASES) >= 300


@pytest.mark.parametrize("path, flag, value", CASES, ids=lambda x: str(x))
def test_a_refused_value_exits_2_and_writes_nothing(tmp_path, monkeypatch, path, flag, value):
    for k in range(int(os.environ.get("BUOYLAND_HOSTILE_REPEAT", "1"))):
        here = tmp_path / f"cwd{k}"
        here.mkdir()
        monkeypatch.chdir(here)
        r = CliRunner().invoke(main, [*path, flag, value])
        assert r.exit_code == 2, (r.exit_code, r.output[-300:])
        assert "Traceback" not in r.output
        assert flag in r.output or flag.lstrip("-") in r.output, r.output[-300:]
        assert not any(here.iterdir()), sorted(p.name for p in here.iterdir())


#: the path parameters that name what a command writes; every other path is read
_WRITTEN = {"out", "jsonl", "annotate"}
#: special paths: for what is read, a folder, endless and empty devices, a dangling link and a
#: loop of links; for what is written, a device, a name under a regular file, a dangling link
#: and a link to a user's file
_READ_VALUES = ("FOLDER", "/dev/zero", "/dev/null", "DANGLING", "LOOP")
_WRITTEN_VALUES = ("/dev/null", "UNDER_FILE", "DANGLING", "LINK_TO_FILE")

PATH_CASES = [
    (path, p.opts[0] if isinstance(p, click.Option) else None, value)
    for path, cmd in _commands(main)
    for p in cmd.params
    if isinstance(p.type, click.Path)
    for value in (_WRITTEN_VALUES if p.name in _WRITTEN else _READ_VALUES)
    # a folder of results may be reached through a link; a file may not (it is renamed)
    if not (value == "LINK_TO_FILE" and not p.type.file_okay)
]


def test_the_path_cases_cover_every_path() -> None:
    """Every path parameter of every command is in the list (28 when it was written)."""
    params = {(" ".join(p), f) for p, f, _ in PATH_CASES}
    assert {("simulate", "--config"), ("simulate", "--out"), ("vision detect", None),
            ("vision detect", "--jsonl"), ("vision detect", "--log"), ("heave example", "--out"),
            ("config check", None), ("montecarlo", "--campaign")} <= params  # fmt: skip
    assert len(params) >= 28


@pytest.fixture(scope="module")
def valid_inputs(tmp_path_factory):
    """What the commands' required arguments need to be valid, so that the path tried is
    what is refused: a frame, a heave record, an inertia experiment's folder."""
    import cv2

    from buoyland.vision import render

    d = tmp_path_factory.mktemp("valid")
    cv2.imwrite(str(d / "frame.png"), render(0.0, 0.0, 1.5)[:, :, ::-1])
    for args in (["heave", "example", "--out", str(d / "heave.csv")],
                 ["inertia", "simulate-experiment", "--out", str(d / "experiment")]):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 0, r.output
    return {("vision", "detect"): d / "frame.png", ("heave", "estimate"): d / "heave.csv",
            ("heave", "predict"): d / "heave.csv",
            ("inertia", "experiment"): d / "experiment"}  # fmt: skip


@pytest.mark.parametrize("path, flag, value", PATH_CASES, ids=lambda x: str(x))
def test_a_special_path_exits_2_and_touches_nothing(tmp_path, monkeypatch, valid_inputs, path,
                                                    flag, value):  # fmt: skip
    """A folder, a device, a dangling link or a loop of links where a file is read, a device,
    a name under a file or a link where one is written: exit status 2 naming the path, no
    traceback, nothing written in the working folder, the links and the user's file as they
    were."""
    here, spot = tmp_path / "cwd", tmp_path / "spot"
    here.mkdir()
    spot.mkdir()
    (spot / "folder").mkdir()
    mine = spot / "mine.txt"
    mine.write_text("mine")
    (spot / "dangling").symlink_to(spot / "nowhere" / "x")
    (spot / "loop1").symlink_to(spot / "loop2")
    (spot / "loop2").symlink_to(spot / "loop1")
    (spot / "link").symlink_to(mine)
    named = {"FOLDER": spot / "folder", "DANGLING": spot / "dangling", "LOOP": spot / "loop1",
             "UNDER_FILE": mine / "sub", "LINK_TO_FILE": spot / "link"}  # fmt: skip
    target = str(named.get(value, value))
    args = [*path, flag, target] if flag else [*path, target]
    if flag and path in valid_inputs:  # its argument valid: the path tried is what is refused
        args = [*path, str(valid_inputs[path]), flag, target]
    monkeypatch.chdir(here)
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2, (r.exit_code, r.output[-300:])
    assert "Traceback" not in r.output
    shown = target if value != "UNDER_FILE" else str(mine)  # the file in the way is named
    assert shown in r.output or (flag and flag in r.output), r.output[-300:]
    assert not any(here.iterdir()), sorted(p.name for p in here.iterdir())
    assert mine.read_text() == "mine"
    assert (spot / "dangling").is_symlink() and (spot / "link").is_symlink()
    assert sorted(p.name for p in spot.iterdir()) == sorted(
        ["folder", "mine.txt", "dangling", "loop1", "loop2", "link"])


def test_a_detection_run_whose_every_input_fails_writes_no_jsonl(tmp_path) -> None:
    """Found by the path cases: a run whose only input is not an image exits 2 and left an
    empty JSONL where the user's link had been; it writes none."""
    bad = tmp_path / "notes.txt"
    bad.write_text("not an image")
    out = tmp_path / "out.jsonl"
    r = CliRunner().invoke(main, ["vision", "detect", str(bad), "--jsonl", str(out)])
    assert r.exit_code == 2 and "not an image file" in r.output, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize("value", ["nan,0", "0,inf", "1e400,0", "0", "a,b"])
def test_a_rendered_frames_truth_is_never_nan(tmp_path, monkeypatch, value) -> None:
    """`vision render --offset nan,0` wrote an image whose truth was NaN: each offset that is
    not two finite numbers exits 2 naming the option, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "frame.png"
    r = CliRunner().invoke(main, ["vision", "render", "--offset", value, "--out", str(out)])
    assert r.exit_code == 2 and "--offset" in r.output, r.output
    assert not any(tmp_path.iterdir())
