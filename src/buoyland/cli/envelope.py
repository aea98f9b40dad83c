"""``buoyland envelope``: the probability of a safe landing over the sea states, charted."""

from __future__ import annotations

import base64
import os
import time
from pathlib import Path

import click

from ..campaign.definition import MAX_SAMPLES
from ..config import ConfigError, load_config
from ..core.files import strict_json, write_text_atomic
from ._common import (
    MAX_SEED,
    MAX_WORKERS,
    _compile_first,
    _fail,
    _Progress,
    _writable_folder,
    config_option,
)
from ._main import main


def _levels(text: str) -> tuple[int, ...]:
    """``0-6`` or ``3,4,5``: Beaufort levels, each 0..6."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            levels = tuple(range(lo, hi + 1))
        else:
            levels = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{text!r}: give a range 0-6 or a list 3,4,5") from None
    if not levels or any(not 0 <= v <= 6 for v in levels):
        raise click.BadParameter(f"{text!r}: Beaufort levels are 0..6, at least one")
    return tuple(sorted(set(levels)))


@main.command(short_help="Safe landings over the sea states (a SHOL chart).")
@click.option("--samples", type=click.IntRange(min=1, max=MAX_SAMPLES), default=200,
              show_default=True, help="Missions per Beaufort level and controller.")  # fmt: skip
@click.option("--controllers", default="lin,bks,ibks", show_default=True,
              help="Comma-separated controllers.")  # fmt: skip
@click.option("--levels", default="0-6", show_default=True,
              help="Beaufort levels: a range (0-6) or a list (3,4,5).")  # fmt: skip
@click.option("--estimator", type=click.Choice(["ekf", "perfect"]), default="ekf",
              show_default=True, help="State knowledge (ekf: the estimators in the loop).")
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=0, show_default=True,
              help="Seed of every level's campaign.")  # fmt: skip
@click.option("--workers", type=click.IntRange(min=1, max=MAX_WORKERS), default=None,
              help="Local worker processes [default: one per core].")
@config_option
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("buoyland-out/envelope"), show_default=True,
              help="Output folder: one campaign folder per level, envelope.json, envelope.png, "
                   "report.html.")  # fmt: skip
@click.option("--resume", is_flag=True, help="Keep the levels already flown in --out.")
def envelope(samples: int, controllers: str, levels: str, estimator: str, seed: int,
             workers: int | None, config_path: Path | None, out: Path, resume: bool) -> None:
    """Fly the sea world at each Beaufort level with each controller and chart the probability
    of a safe landing with its 95 % interval, the highest level where it stays at or above
    99 %, and the mean wait for a touchdown window (docs/commands/envelope.md).

    A safe landing: not lost, not tipped, bounced or slid, relative sink under 1.0 m/s, tilt
    from the deck's normal under 10 deg, inside the landing area. Each level is an ordinary
    campaign folder (beaufort-L/, as `buoyland montecarlo --world sea` writes it)."""
    from ..campaign.envelope import (
        envelope_figure,
        envelope_html,
        envelope_table,
        operable_limit,
        run_envelope,
    )
    from ..control.registry import CONTROLLERS
    from ..core.version import __version__

    try:
        level_list = _levels(levels)
    except click.BadParameter as exc:
        _fail(f"--levels {exc.message}")
    ctrls = tuple(c.strip() for c in controllers.split(",") if c.strip())
    bad = [c for c in ctrls if c not in CONTROLLERS]
    if not ctrls or bad:
        _fail(f"--controllers: each must be one of {', '.join(CONTROLLERS)}, got {controllers!r}")
    try:
        cfg = load_config(config_path)
    except ConfigError as exc:
        _fail(str(exc))
    _writable_folder(out)
    workers = workers or max(1, min(os.cpu_count() or 1, len(ctrls)))
    _compile_first(cfg, "mission", ctrls, estimator)
    started = time.perf_counter()
    with _Progress("missions") as bar:
        try:
            campaigns = run_envelope(level_list, ctrls, samples, out, cfg, estimator, seed,
                                     workers, bar.update, resume)  # fmt: skip
        except (ValueError, OSError) as exc:
            _fail(str(exc))
    wall = time.perf_counter() - started
    rows = envelope_table(campaigns)
    limits = {c: {"estimate": operable_limit(rows, c),
                  "lower": operable_limit(rows, c, key="lower")} for c in ctrls}  # fmt: skip
    for r in rows:
        lo, hi = r["p_safe_ci95"]
        wait = "-" if r["mean_wait_s"] is None else f"{r['mean_wait_s']:.1f} s"
        click.echo(f"Beaufort {r['beaufort']} {r['controller']}: safe {r['safe']} of "
                   f"{r['missions']} ({100 * r['p_safe']:.1f} %, 95 % {100 * lo:.1f}.."
                   f"{100 * hi:.1f}), mean wait {wait}")  # fmt: skip
    for c, v in limits.items():
        click.echo(f"{c}: safe landings at or above 99 % up to Beaufort {v['estimate']} "
                   f"(the interval's lower bound: up to {v['lower']})")  # fmt: skip
    png = out / "envelope.png"
    envelope_figure(rows, png)
    doc = {"samples": samples, "controllers": list(ctrls), "levels": list(level_list),
           "estimator": estimator, "seed": seed, "target": 0.99, "rows": rows,
           "limits": limits, "buoyland": __version__, "wall_s": wall}  # fmt: skip
    write_text_atomic(out / "envelope.json", strict_json(doc) + "\n")
    meta = {"missions per level and controller": samples, "estimator": estimator,
            "seed": seed, "wall time": f"{wall:.1f} s", "buoyland version": __version__}
    b64 = base64.b64encode(png.read_bytes()).decode()
    write_text_atomic(out / "report.html", envelope_html(rows, limits, b64, meta))
    click.echo(f"{len(level_list)} levels x {len(ctrls)} controllers x {samples} missions in "
               f"{wall:.1f} s; wrote envelope.json, envelope.png, report.html to {out}/")
