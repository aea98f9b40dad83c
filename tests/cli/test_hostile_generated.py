"""Every typed option of every command, driven by values its type refuses: NaN, infinities,
numbers beyond float, text for numbers, fractions and huge integers for counts, one past
each bound, unknown choices, empty strings. Each must end in exit status 2 with the option
named, no traceback, and nothing written in the working folder.

The cases are made from the commands themselves (click's declared types and bounds), so a
new option is covered when it is added. The whole list runs here (341 cases, seconds); it
is fixed, not random, so a failure names its case. ``BUOYLAND_HOSTILE_REPEAT=N`` runs every
case N times in N fresh folders (on demand). The counts without an upper bound it found
(``--samples``, ``--chunk-size``, ``--workers`` took 10^23) are bounded by
``campaign.definition.MAX_SAMPLES``, ``MAX_CHUNK`` and ``cli._common.MAX_WORKERS``.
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
