"""``buoyland compile``: compile the numba kernels now, as the set-up's last step.

``buoyland compile``: compile the numba kernels now, as the last step of the set-up, so
that the first ``buoyland simulate`` starts at once.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from ..config import ConfigError, load_config
from ._common import _fail, config_option
from ._main import main

#: the controllers whose kernels the set-up compiles: the thesis's three (the real-time hover
#: loop of Section 9-6 compiles in its first run)
SETUP_CONTROLLERS = ("lin", "bks", "ibks")


@main.command("compile", short_help="Compile the numba kernels now (the set-up's last step).")
@click.option(
    "--controller",
    "controllers",
    type=click.Choice(SETUP_CONTROLLERS),
    multiple=True,
    help="Controller whose kernels to compile, repeatable [default: all three].",
)
@config_option
@click.option(
    "--workers",
    type=click.IntRange(min=1, max=8),
    default=None,
    help="Compiling processes [default: the cores, at most 4].",
)
@click.option("--force", is_flag=True, help="Compile even when the cache is already warm.")
def compile_command(
    controllers: tuple[str, ...], config_path: Path | None, workers: int | None, force: bool
) -> None:
    """Compile the kernels of the autoland mission (the estimators in the loop, every heave
    filter the configuration uses) into numba's on-disk cache, in parallel processes, so that
    later runs load them in seconds. The README's set-up ends with it; without it the first
    run compiles them itself (a minute or two, with a message at once).

    A cache that already holds this version's kernels is left as it is unless --force; the
    cache folder is keyed by a hash of buoyland's sources, so an edit compiles again."""
    from ..core.jitcache import cache_is_cold, configure_cache, mark_complete
    from ..sim.warmup import compile_kernels, default_workers

    try:
        cfg = load_config(config_path)
    except ConfigError as exc:
        _fail(str(exc))
    folder = configure_cache()
    if not force and not cache_is_cold():
        click.echo(f"buoyland: the kernels of this version are already compiled ({folder})")
        return
    names = controllers or SETUP_CONTROLLERS
    workers = workers or default_workers()
    click.echo(f"buoyland: compiling the kernels of the mission with {', '.join(names)} in "
               f"{workers} processes into {folder} (about a minute on two cores)...")  # fmt: skip
    t0 = time.perf_counter()
    errors: list[str] = []
    try:
        took = compile_kernels(cfg, "mission", names, "ekf", workers=workers, say=click.echo,
                               errors=errors)  # fmt: skip
    except KeyboardInterrupt:
        click.echo("buoyland: stopped; the cache is not complete: the next `buoyland "
                   "compile` (or run) compiles the rest", err=True)  # fmt: skip
        sys.exit(130)
    if errors:
        click.echo(f"buoyland: {len(errors)} groups stopped short; the cache is not complete "
                   "and the next run compiles the rest", err=True)  # fmt: skip
        return
    n = mark_complete(folder)
    click.echo(f"buoyland: {len(took)} groups ({n} kernels) compiled in "
               f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
