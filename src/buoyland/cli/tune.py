"""``buoyland tune``: the controller's gains designed by Monte-Carlo (Section 10-4)."""

from __future__ import annotations

import csv
import io
import math
import multiprocessing
import os
import shutil
import time
from pathlib import Path
from typing import Any

import click

from ..campaign.definition import MAX_SAMPLES
from ..config import ConfigError, load_config, to_dict
from ..core.files import strict_json, write_text_atomic
from ._common import (
    MAX_SEED,
    MAX_WORKERS,
    FiniteRange,
    _compile_first,
    _fail,
    _Progress,
    _writable_folder,
    config_option,
)
from ._main import main


def _work_process(storage: str, name: str, settings: Any, base: dict[str, Any],
                  out: str, parent: int) -> None:  # fmt: skip
    """A local worker process: the same loop as the command's own, on the same study; it
    ends when the command that started it is gone (a killed run leaves no orphan flying)."""
    from ..campaign.core import _end_with_parent
    from ..campaign.tune import _engine_kwargs, _quiet_optuna, work
    from ..config import Config, from_dict

    _end_with_parent(parent)

    optuna = _quiet_optuna()
    rdb = optuna.storages.RDBStorage(storage, engine_kwargs=_engine_kwargs(storage))
    study = optuna.load_study(study_name=name, storage=rdb)
    work(study, settings, from_dict(Config, base), Path(out),
         progress=lambda line: click.echo(line))  # fmt: skip


@main.command(short_help="Design the gains by Monte-Carlo (NSGA-II over campaigns).")
@click.option("--controller", type=click.Choice(["lin", "bks", "ibks"]), default="ibks",
              show_default=True, help="The controller whose gains are searched.")  # fmt: skip
@click.option("--world", type=click.Choice(["thesis", "sea"]), default="thesis",
              show_default=True, help="The world each candidate's campaign flies.")  # fmt: skip
@click.option("--sea-state", type=click.IntRange(0, 6), default=4, show_default=True,
              help="Beaufort level of the campaigns (0..6).")  # fmt: skip
@click.option("--trials", type=click.IntRange(min=2, max=100000), default=100,
              show_default=True,
              help="Candidates in all (whole generations of --population).")  # fmt: skip
@click.option("--population", type=click.IntRange(min=2, max=10000), default=20,
              show_default=True, help="Candidates per NSGA-II generation.")  # fmt: skip
@click.option("--samples", type=click.IntRange(min=2, max=MAX_SAMPLES), default=100,
              show_default=True, help="Missions flown by each candidate.")  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=1, show_default=True,
              help="Seed of the search and of every candidate's campaign (the same "
                   "conditions for all: common random numbers).")  # fmt: skip
@click.option("--estimator", type=click.Choice(["ekf", "perfect"]), default="ekf",
              show_default=True, help="State knowledge (ekf: the estimators in the loop).")
@click.option("--storage", default=None,
              help="Optuna storage URL shared by the workers [default: sqlite:///OUT/tune.db].")
@click.option("--study", "study_name", default=None,
              help="Study name [default: CONTROLLER-WORLD, with -bN at sea].")
@click.option("--resume", is_flag=True,
              help="Go on with the study in --storage (also: join it as one more worker).")
@click.option("--workers", type=click.IntRange(min=1, max=MAX_WORKERS), default=1,
              show_default=True,
              help="Local worker processes on the study (more can join from other "
                   "machines with --resume on the same --storage).")  # fmt: skip
@click.option("--min-phase-margin", type=FiniteRange(min=0, max=90), default=25.0,
              show_default=True, help="Least phase margin of every loop (deg).")  # fmt: skip
@click.option("--min-gain-margin", type=FiniteRange(min=0, max=40), default=6.0,
              show_default=True, help="Least gain margin of every loop, both ways (dB).")
@click.option("--min-delay-margin", type=FiniteRange(min=0, max=1), default=0.02,
              show_default=True, help="Least delay margin of the axis loops (s).")  # fmt: skip
@click.option("--min-vision-delay-margin", type=FiniteRange(min=0, max=2), default=0.1,
              show_default=True,
              help="Least delay margin of the velocity loops beside the camera's delay (s).")
@click.option("--verify-samples", type=click.IntRange(min=0, max=MAX_SAMPLES), default=1000,
              show_default=True,
              help="Missions of the held-out verification of the chosen design and the "
                   "baseline (0: none).")  # fmt: skip
@click.option("--verify-seed", type=click.IntRange(min=0, max=MAX_SEED), default=2,
              show_default=True, help="Campaign seed of the verification (not --seed).")
@config_option
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("buoyland-out/tune"), show_default=True,
              help="Output folder: tune.db, trials/, front.json, front.csv, front.png, "
                   "tuned.toml, verify/.")  # fmt: skip
def tune(controller: str, world: str, sea_state: int, trials: int, population: int,
         samples: int, seed: int, estimator: str, storage: str | None, study_name: str | None,
         resume: bool, workers: int, min_phase_margin: float, min_gain_margin: float,
         min_delay_margin: float, min_vision_delay_margin: float, verify_samples: int,
         verify_seed: int, config_path: Path | None, out: Path) -> None:  # fmt: skip
    """Search the controller's gains and command filters (the fields the config schema
    declares tunable, `buoyland config show`) with NSGA-II: every candidate is checked
    against the margins of the linear analysis first and never flown when short of one,
    then scored by a campaign on the same sampled conditions as every other; the front,
    the chosen design (tuned.toml, for `simulate` and `montecarlo --config`) and a
    verification beside the baseline on held-out seeds are written to --out
    (docs/commands/tune.md)."""
    try:
        import optuna  # noqa: F401
    except ImportError:
        _fail("tune needs Optuna: pip install 'buoyland[tune]'")
    from ..campaign.tune import (
        MarginLimits,
        TuneSettings,
        base_params,
        choose,
        front,
        margin_check,
        open_study,
        records,
        work,
    )
    from ..config import resolve_preset

    if verify_samples and verify_seed == seed:
        _fail(f"--verify-seed: must differ from --seed {seed} (a held-out campaign)")
    try:
        cfg = load_config(config_path)
        base_params(cfg, controller)
    except ConfigError as exc:
        _fail(str(exc))
    limits = MarginLimits(min_phase_margin, min_gain_margin, min_delay_margin,
                          min_vision_delay_margin)  # fmt: skip
    check = margin_check(resolve_preset(cfg, world), limits)
    if check["violation"] > 0:
        short = [k for k, v in check["loops"].items() if v["violation"] > 0]
        _fail(f"the starting design breaks the margins in {', '.join(short)}; give a "
              "--config that keeps them, or lower the --min-* margins")  # fmt: skip
    settings = TuneSettings(controller=controller, world=world, sea_state=sea_state,
                            samples=samples, seed=seed, population=population,
                            generations=math.ceil(trials / population), estimator=estimator,
                            limits=limits)  # fmt: skip
    _writable_folder(out)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    storage = storage or f"sqlite:///{(out / 'tune.db').resolve()}"
    name = study_name or (f"{controller}-{world}" + (f"-b{sea_state}" if world == "sea" else ""))
    try:
        study = open_study(storage, name, settings, cfg, resume)
    except Exception as exc:  # ConfigError, or a storage that does not open (SQLAlchemy's)
        if created:  # nothing of this run is left behind
            shutil.rmtree(out, ignore_errors=True)
        _fail(str(exc) if isinstance(exc, ConfigError) else f"--storage {storage!r}: {exc}")
    _compile_first(cfg, "mission", (controller,), estimator)
    click.echo(f"tuning {controller.upper()} in the {world} world: {settings.generations} "
               f"generations x {population} candidates x {samples} missions, study {name!r} "
               f"in {storage}", err=True)  # fmt: skip
    started = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_work_process,
                         args=(storage, name, settings, to_dict(cfg), str(out), os.getpid()))
             for _ in range(workers - 1)]  # fmt: skip
    for p in procs:
        p.start()
    try:
        work(study, settings, cfg, out, progress=lambda line: click.echo(line))
        for p in procs:
            p.join()
    finally:
        for p in procs:
            if p.is_alive():
                p.terminate()
    bad = [p.exitcode for p in procs if p.exitcode]
    if bad:
        _fail(f"a worker process ended with status {bad[0]}; the finished trials are kept in "
              f"{storage}: run again with --resume")  # fmt: skip
    wall = time.perf_counter() - started
    rows = records(study, settings)
    baseline = next(r for r in rows if r["baseline"])
    front_rows = front(rows)
    if not front_rows:
        _fail("no feasible candidate: every one broke a margin or lost a vehicle")
    chosen = choose(front_rows, baseline)
    _write_front(out, settings, rows, front_rows, chosen, baseline, name, wall)
    click.echo(f"{len(rows)} candidates in {wall:.0f} s; front of {len(front_rows)}; chosen: "
               f"trial {chosen['trial']}; wrote front.json, front.csv, front.png, tuned.toml "
               f"to {out}/")  # fmt: skip
    if verify_samples:
        _verify(out, settings, cfg, chosen, verify_samples, verify_seed,
                max(workers, min(os.cpu_count() or 1, 2)))


def _write_front(out: Path, settings: Any, rows: list[dict[str, Any]],
                 front_rows: list[dict[str, Any]], chosen: dict[str, Any],
                 baseline: dict[str, Any], name: str, wall: float) -> None:  # fmt: skip
    from ..campaign.tune import OBJECTIVES, front_figure, tuned_toml
    from ..core.version import __version__

    doc = {"study": name, "settings": settings.as_dict(), "objectives": list(OBJECTIVES),
           "baseline": baseline, "chosen": chosen, "front": front_rows, "candidates": rows,
           "wall_s": wall, "buoyland": __version__}  # fmt: skip
    write_text_atomic(out / "front.json", strict_json(doc) + "\n")
    params = list(baseline["params"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial", "generation", "role", *OBJECTIVES, *params])
    for r in [baseline, *front_rows]:
        role = "baseline" if r is baseline else "chosen" if r is chosen else "front"
        if r is not baseline and r["baseline"]:
            role = "baseline (on the front)"
        w.writerow([r["trial"], r["generation"], role,
                    *(f"{r['values'][k]:.6g}" for k in OBJECTIVES),
                    *(f"{r['params'][p]:.6g}" for p in params)])  # fmt: skip
    write_text_atomic(out / "front.csv", buf.getvalue())
    title = (f"{settings.controller.upper()}, {settings.world} world, "
             f"{len(rows)} candidates x {settings.samples} missions")  # fmt: skip
    front_figure(rows, front_rows, chosen, baseline, out / "front.png", title)
    note = (f"trial {chosen['trial']} of study {name!r}: "
            + ", ".join(f"{k} {chosen['values'][k]:.4g} (baseline {baseline['values'][k]:.4g})"
                        for k in OBJECTIVES))  # fmt: skip
    write_text_atomic(out / "tuned.toml", tuned_toml(chosen["params"], settings, note))
    for k in OBJECTIVES:
        click.echo(f"  {k:>18}: baseline {baseline['values'][k]:.4g}, chosen "
                   f"{chosen['values'][k]:.4g}")  # fmt: skip


def _verify(out: Path, settings: Any, cfg: Any, chosen: dict[str, Any], samples: int,
            seed: int, workers: int) -> None:  # fmt: skip
    """The held-out verification, in ``workers`` local processes (the tuning's, at least
    two where the machine has them: two campaigns of many missions each)."""
    from ..campaign.tune import verify

    started = time.perf_counter()
    with _Progress("verification missions") as bar:
        result = verify(settings, cfg, chosen["params"], samples, seed, out / "verify",
                        workers=workers, progress=bar.update,
                        name=f"trial-{chosen['trial']:05d}")  # fmt: skip
    result["wall_s"] = time.perf_counter() - started
    write_text_atomic(out / "verify.json", strict_json(result) + "\n")
    click.echo(f"verification on seed {seed}, {samples} missions each (lost: baseline "
               f"{result['lost']['baseline']}, tuned {result['lost']['tuned']}; margins met: "
               f"{result['margins_met']}):")  # fmt: skip
    for r in result["rows"]:
        lo, hi = r["ci95"]
        click.echo(f"  {r['criterion']:>18}: baseline {r['baseline']:.4g}, tuned "
                   f"{r['tuned']:.4g}, difference {r['difference']:+.4g} (95 % {lo:+.3g}.."
                   f"{hi:+.3g}): {r['verdict']}")  # fmt: skip
