"""Shared pieces of the ``buoyland`` commands: exit-2 errors, checked options, progress.

Shared pieces of the ``buoyland`` commands: errors with exit status 2, checked
options, output checks, progress.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import click
import numpy as np

from ..config import UNCERTAINTY_FIELDS


def _fail(message: str) -> None:
    click.echo(f"buoyland: error: {message}", err=True)
    sys.exit(2)


class FiniteRange(click.FloatRange):
    """click's FloatRange that also refuses NaN and infinities (NaN passes every range
    comparison, so ``FloatRange`` lets it through)."""

    name = "finite float"

    def convert(self, value, param, ctx):  # type: ignore[no-untyped-def]
        rv = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(rv):  # before the range, which would call inf out of range
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return super().convert(rv, param, ctx)


#: the largest seed: seeds key 64-bit counter-based streams and NumPy's SeedSequence
MAX_SEED = 2**32 - 1
#: the most worker processes the commands start (a campaign's and a chunk's largest sizes are
#: the campaign definition's: MAX_SAMPLES, MAX_CHUNK)
MAX_WORKERS = 1024


def _writable_folder(out: Path, option: str = "--out", own: bool = True) -> None:
    """Stop with exit 2, before any work, if ``out`` cannot be a folder we can write in, or
    (``own``, an output folder) is the current folder or one above it, empty included: a
    run replaces its files there, and ``--out ""`` replaced a user's own landing.png. The
    folders this check creates are removed again, so a run that stops later for another
    reason leaves nothing behind."""
    import tempfile

    if own:
        here, there = Path.cwd().resolve(), out.resolve()
        if there == here or there in here.parents:
            _fail(f"{option} {str(out)!r}: the current folder or one above it; give the run a "
                  "folder of its own (its files there are replaced)")  # fmt: skip
    if out.exists() and not out.is_dir():
        _fail(f"{option} {out}: exists and is not a folder")
    created = [p for p in (out, *out.parents) if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        _fail(f"{option} {out}: cannot write there ({exc.strerror or exc})")
    finally:
        for p in created:  # deepest first
            with contextlib.suppress(OSError):
                p.rmdir()


def _writable_file(out: Path, option: str = "--out") -> None:
    """Stop with exit 2, before any work, if ``out`` cannot be written as a regular file
    (a link is refused: the file is written by a rename, which would replace the link)."""
    if out.is_symlink():
        _fail(f"{option} {out}: a link; buoyland writes a file under a name of its own and "
              "renames it, which would replace the link: give the file's own path")  # fmt: skip
    if out.exists() and not out.is_file():
        _fail(f"{option} {out}: exists and is not a regular file")
    _writable_folder(out.parent if str(out.parent) else Path("."), option, own=False)


def _imwrite(path: Path, bgr: np.ndarray) -> None:
    """Write an image through a temporary name and a rename (never through a link), or stop
    with exit status 2 naming the file and the reason."""
    from ..vision.pipeline import VisionInputError, write_image

    try:
        write_image(path, bgr)
    except VisionInputError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"{path}: could not write the image ({exc.strerror or exc})")


class _Progress:
    """Progress of a long run, as ``update(done, total)`` calls: a bar on a terminal; when the
    output is a file or a pipe, a line on standard error at most every ``every_s`` seconds
    (and at the end), so a log shows the run moving without thousands of lines."""

    def __init__(self, label: str, every_s: float = 10.0) -> None:
        self.label, self.every_s = label, every_s
        self.tty = sys.stderr.isatty()
        self.first, self.done, self.total = -1, 0, 0
        self.started = self.last_line = time.perf_counter()
        self.first_done: tuple[float, int] | None = None
        self.bar: Any = None

    def __enter__(self) -> _Progress:
        if self.tty:
            self.bar = click.progressbar(length=1, label=self.label, show_eta=True,
                                         show_pos=True, file=sys.stderr)  # fmt: skip
            self.bar.__enter__()
        return self

    def update(self, done: int, total: int) -> None:
        if self.first < 0:  # the first call: the work kept from an earlier run
            self.first = done
        if self.bar is not None:
            self.bar.length = total
            self.bar.update(done - self.done)
        now = time.perf_counter()
        if self.first_done is None and done > self.first:
            self.first_done = (now, done)  # the rate is measured from here: not the compile
        finished = done == total and self.done != total
        self.done, self.total = done, total
        if not self.tty and (now - self.last_line >= self.every_s or finished):
            self.last_line = now
            left = ""
            if self.first_done is not None and done > self.first_done[1] and not finished:
                t1, d1 = self.first_done
                left = f"; about {(total - done) * (now - t1) / (done - d1):.0f} s left"
            click.echo(f"{self.label} {done} of {total} ({100 * done / max(total, 1):.0f} %) "
                       f"after {now - self.started:.0f} s{left}", err=True)  # fmt: skip

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)


def _compile_first(
    cfg: Any,
    scenario: str = "mission",
    controllers: tuple[str | None, ...] = (None,),
    estimator: str | None = None,
    quiet: bool = False,
) -> None:
    """When the kernels must be compiled first (a fresh install or a new version), say so at
    once and compile them in parallel processes (:mod:`buoyland.sim.warmup`), each group's time
    printed as it ends; the run then loads them from numba's cache.

    ``BUOYLAND_COMPILE_WORKERS`` sets the processes (default: the cores, at most one per
    group); 0 compiles in the run itself, one kernel after the other."""
    from ..core.jitcache import cache_is_cold, configure_cache, mark_complete
    from ..sim.warmup import compile_kernels, default_workers

    if not cache_is_cold():
        return
    say = None if quiet else (lambda line: click.echo(line, err=True))
    setting = os.environ.get("BUOYLAND_COMPILE_WORKERS", "").strip()
    if setting and not setting.isdigit():
        _fail(f"BUOYLAND_COMPILE_WORKERS: must be a whole number of processes, got {setting!r}")
    workers = int(setting) if setting else default_workers()
    if workers == 0:
        if say:
            say("buoyland: compiling the numba kernels for this version, once, in the run "
                "(about a minute on two cores; later runs start in seconds)...")  # fmt: skip
        return
    if say:
        say(f"buoyland: compiling the numba kernels for this version, once, in {workers} "
            f"processes (about a minute on two cores; later runs start in seconds)...")  # fmt: skip
    t0 = time.perf_counter()
    errors: list[str] = []
    compile_kernels(cfg, scenario, controllers, estimator, workers=workers, say=say,
                    errors=errors)  # fmt: skip
    if not errors:  # the next run loads them, and does not compile first again
        mark_complete(configure_cache())
    if say:
        say(f"buoyland: kernels compiled in {time.perf_counter() - t0:.0f} s")


def _parse_uncertainty(
    ctx: click.Context, param: click.Parameter, values: tuple[str, ...]
) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in values:
        name, sep, value = item.partition("=")
        if not sep:
            raise click.BadParameter(f"{item!r} is not NAME=VALUE (e.g. mass=1.25)")
        if name not in UNCERTAINTY_FIELDS:
            raise click.BadParameter(
                f"unknown uncertainty {name!r}; known: {', '.join(UNCERTAINTY_FIELDS)}"
            )
        try:
            eps = float(value)
        except ValueError:
            raise click.BadParameter(f"{name}: {value!r} is not a number") from None
        if not eps > 0:
            raise click.BadParameter(f"{name}: epsilon must be > 0, got {value}")
        out[name] = eps
    return out


config_option = click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="TOML parameter file (see `buoyland config show`); defaults: the reference values.",
)
uncertainty_option = click.option(
    "--uncertainty",
    multiple=True,
    callback=_parse_uncertainty,
    metavar="NAME=EPS",
    help=f"Plant uncertainty multiplier, repeatable; NAME in {', '.join(UNCERTAINTY_FIELDS)}.",
)



SCENARIO_HELP = (
    "Scenario: mission (the autoland mission, chapter 2), preliminary (Section 7-6, Fig. 7-2) "
    "or descent (Section 8-5-1)."
)
CONTROLLER_HELP = (
    "Controller: lin = linear cascaded (Section 7-3), bks = backstepping (Eq. 7-72), "
    "ibks = incremental backstepping (Section 7-2), hover = real-time hover loop (Section 9-6)."
)
CONTROLLER_NAMES = ["lin", "bks", "ibks", "hover"]


