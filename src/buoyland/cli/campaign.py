"""``buoyland montecarlo``: Monte-Carlo campaigns of the mission."""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import click

from ..campaign.definition import MAX_CHUNK, MAX_SAMPLES
from ..config import ConfigError, load_config
from ..core.files import (
    about,
    strict_json,
    write_text_atomic,
)
from ._common import (
    MAX_SEED,
    MAX_WORKERS,
    _compile_first,
    _fail,
    _Progress,
    _writable_folder,
    config_option,
    uncertainty_option,
)
from ._main import main

if TYPE_CHECKING:
    from ..campaign import CampaignSpec


@main.command(short_help="Fly the mission over sampled conditions.")
@click.option(
    "--campaign",
    "campaign_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Campaign TOML file (docs/commands/montecarlo.md); the options below override it.",
)
@click.option(
    "--samples",
    type=click.IntRange(min=1, max=MAX_SAMPLES),
    help="Sampled conditions (Section 8-1). [default: 200]",
)
@click.option("--controllers", help="Comma-separated controllers. [default: bks,ibks]")
@click.option(
    "--estimator",
    type=click.Choice(["perfect", "ekf", "camera", "deck"]),
    help="State knowledge: perfect, as the thesis's chapter 8 campaigns; ekf (sensors and "
    "filters in the loop, as `simulate`'s mission); two experiments on what the thesis's "
    "perfect case means: camera (the horizontal position from the delayed camera fixes, "
    "held) and deck (the deck's true height and rate too). [default: perfect]",
)
@click.option(
    "--seed", type=click.IntRange(min=0, max=MAX_SEED), help="Campaign seed. [default: 0]"
)
@click.option(
    "--sea-state",
    type=click.IntRange(0, 6),
    help="Beaufort preset bounding wind and heave, 0..6 (4: Section 8-1). [default: 4]",
)
@click.option(
    "--world",
    type=click.Choice(["thesis", "sea"]),
    help="thesis: Section 8-1 (steady wind, three heave sinusoids); sea: the Beaufort level's "
    "wind with Dryden turbulence, a JONSWAP sea for that wind, camera noise. [default: thesis]",
)
@click.option(
    "--chunk-size",
    type=click.IntRange(min=1, max=MAX_CHUNK),
    help="Samples per chunk (one batch of the engine; each chunk is saved when done). "
    "[default: 250; with --resume, the campaign's own]",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1, max=MAX_WORKERS),
    help="Local worker processes (or local Dask workers with --scheduler local). "
    "[default: one per core, at most one per chunk]",
)
@click.option(
    "--scheduler",
    help="Run the chunks on a Dask cluster: its address (tcp://host:8786), or 'local'.",
)
@uncertainty_option
@config_option
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("buoyland-out/montecarlo"),
    show_default=True,
    help="Campaign folder: chunks, tables, report (resumable with --resume).",
)
@click.option("--resume", is_flag=True, help="Complete an interrupted campaign in --out, with "
              "the options and config it was started with (stored in its campaign.json); an "
              "option given that differs is refused, naming it.")
@click.option("--no-report", is_flag=True, help="Skip the figures and report.html.")
def montecarlo(
    campaign_path: Path | None,
    samples: int | None,
    controllers: str | None,
    estimator: str | None,
    seed: int | None,
    sea_state: int | None,
    world: str | None,
    chunk_size: int | None,
    workers: int | None,
    scheduler: str | None,
    uncertainty: dict[str, float],
    config_path: Path | None,
    out: Path,
    resume: bool,
    no_report: bool,
) -> None:
    """Fly the mission over sampled conditions with several controllers (chapter 8).

    Every controller sees the same conditions: Section 8-1's, in which the vehicle starts at
    30-31 m within 2.5 m of the platform (the thesis's campaigns begin there), where
    `simulate`'s mission starts farther off and searches first. Writes chunks/ (one Parquet file
    per finished chunk), runs.parquet (one row per sample and controller: conditions, seed,
    outcome, touchdown criteria, mode times), stats.json and stats.csv (Tables 8-1..8-13: mean,
    std, exceedance of the Section 8-6 limits, success rate with its interval, landing radius at
    1e-6, vehicles lost and the combined risk), summary.json (per controller: success, losses by
    kind with their 95 % interval, the combined probability of no safe landing, peak tilt),
    figures/ and report.html.
    """
    from ..campaign import CampaignSpec, campaign_statistics, load_campaign, run_campaign
    from ..campaign.core import campaign_lock, iter_table_rows, stored_campaign
    from ..campaign.report import write_report, write_stats_csv

    try:
        stored = stored_campaign(out) if resume else None  # --resume starts from the folder's
        base_spec = (load_campaign(campaign_path) if campaign_path
                     else stored[0] if stored else CampaignSpec())  # fmt: skip
        if resume and chunk_size is None and stored is None:  # a folder of chunks only
            chunk_size = _stored_chunk_size(out)
        overrides = {
            "samples": samples, "controllers": controllers, "estimator": estimator,
            "seed": seed, "sea_state": sea_state, "chunk_size": chunk_size, "world": world,
        }  # fmt: skip
        d = base_spec.as_dict()
        d.update({k: v for k, v in overrides.items() if v is not None})
        if uncertainty:
            d["uncertainty"] = {**d["uncertainty"], **uncertainty}
        spec = CampaignSpec.from_dict(d, "options" if campaign_path is None else str(campaign_path))
        cfg = load_config(config_path) if config_path or stored is None else stored[1]
    except (ConfigError, ValueError) as exc:
        _fail(str(exc))
    _writable_folder(out)
    cores = os.cpu_count() or 1
    if workers is None:
        workers = default_workers(spec, cores)
    elif workers > cores and not scheduler:
        click.echo(f"--workers {workers}: this machine has {cores} cores; using {cores}", err=True)
        workers = cores
    started = time.perf_counter()
    with contextlib.ExitStack() as held:  # the lock held to the last file
        try:
            held.enter_context(campaign_lock(out))
        except ValueError as exc:
            _fail(str(exc))
        if scheduler in (None, "local"):  # a cluster's workers keep their own caches
            _compile_first(cfg, "mission", tuple(spec.controllers), spec.estimator)
        with _Progress("missions") as bar:
            try:
                runs = run_campaign(spec, out, cfg, workers=workers, resume=resume,
                                    progress=bar.update, scheduler=scheduler,
                                    lock=False)  # fmt: skip
            except (ValueError, OSError) as exc:
                _fail(str(exc))
        wall = time.perf_counter() - started
        stats = campaign_statistics(runs)
        stamp = about()
        write_text_atomic(out / "stats.json", strict_json({**stats, "buoyland": stamp}) + "\n")
        write_stats_csv(stats, out / "stats.csv")
        for line in iter_table_rows(stats):
            click.echo(line)
        summary = {}
        for c, st in stats.items():
            lo, hi = st["success_ci95"]
            click.echo(
                f"{c}: landed {st['success_rate'] * 100:.1f} % "
                f"(95 % interval {lo * 100:.1f}..{hi * 100:.1f} %), "
                f"outcomes {st['outcomes']}, radius at 1e-6 {st['radius_at_1e-6_m']:.3f} m"
            )
            ls, us = st["loss"], st["unsafe"]
            click.echo(
                f"{c}: lost {ls['count']} of {st['samples']} ({ls['rate']:.2e}, 95 % interval "
                f"{ls['ci95'][0]:.1e}..{ls['ci95'][1]:.1e}); not a safe landing: observed "
                f"{us['observed']:.2e}, combined {_num(us['combined'])}, upper 95 % "
                f"{_num(us['combined_upper95'])}; peak tilt "
                f"{(st.get('peak_tilt_deg') or {}).get('max', math.nan):.1f} deg"
            )
            summary[c] = {k: st[k] for k in ("samples", "success_rate", "success_ci95", "loss",
                                             "unsafe", "radius_at_1e-6_m") if k in st}  # fmt: skip
            summary[c]["peak_tilt_deg"] = st.get("peak_tilt_deg")
        write_text_atomic(out / "summary.json", strict_json({**summary, "buoyland": stamp}) + "\n")
        if not no_report:
            meta = {"samples": spec.samples, "controllers": ", ".join(spec.controllers),
                    "estimator": spec.estimator, "seed": spec.seed, "sea state (Beaufort)":
                    spec.sea_state, "world": spec.world, "uncertainty": spec.uncertainty or "none",
                    "wall time of this run": f"{wall:.1f} s, {bar.total - bar.first} of "
                    f"{bar.total} missions flown ({bar.first} kept from an earlier run)",
                    "buoyland version": stamp["version"],
                    "written (UTC)": stamp["written_utc"]}  # fmt: skip
            write_report(runs, stats, out, meta)
        click.echo(
            f"{spec.samples} samples x {len(spec.controllers)} controllers in {wall:.1f} s; "
            f"wrote runs.parquet, stats.json, stats.csv, summary.json"
            f"{'' if no_report else ', report.html'} to {out}/"
        )


def default_workers(spec: CampaignSpec, cores: int) -> int:
    """``--workers`` left out: one process per core, none idle for want of a chunk (1: the
    campaign runs in this process, on numba's threads)."""
    chunks = len(spec.controllers) * math.ceil(spec.samples / spec.chunk_size)
    return max(1, min(cores, chunks))


def _stored_chunk_size(out: Path) -> int | None:
    """The chunk size of the campaign in ``out`` (its ``campaign.json``), or None."""
    try:
        size = json.loads((out / "campaign.json").read_text())["spec"]["chunk_size"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return size if isinstance(size, int) and not isinstance(size, bool) else None


def _num(v: float | None) -> str:
    """A probability for the terminal: ``-`` where there is none."""
    return "-" if v is None else f"{v:.2e}"


