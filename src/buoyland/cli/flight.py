"""``buoyland simulate`` and ``buoyland compare``: one scenario flown."""

from __future__ import annotations

from pathlib import Path

import click

from ..config import ConfigError, load_config
from ..core.files import (
    strict_json,
    write_text_atomic,
)
from ._common import (
    CONTROLLER_HELP,
    CONTROLLER_NAMES,
    MAX_SEED,
    SCENARIO_HELP,
    _compile_first,
    _fail,
    _writable_folder,
    config_option,
    uncertainty_option,
)
from ._main import main


@main.command()
@click.option(
    "--scenario",
    type=click.Choice(["mission", "preliminary", "descent"]),
    default="mission",
    show_default=True,
    help=SCENARIO_HELP,
)
@click.option(
    "--controller",
    type=click.Choice(CONTROLLER_NAMES),
    default=None,
    help=CONTROLLER_HELP + " [default: ibks for the mission, lin otherwise]",
)
@config_option
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=MAX_SEED),
    default=0,
    show_default=True,
    help="Seed of the run.",
)
@uncertainty_option
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder [default: buoyland-out/SCENARIO].",
)
@click.option(
    "--estimator",
    type=click.Choice(["perfect", "ekf"]),
    default=None,
    help="perfect = perfect state knowledge; ekf = Appendix A sensors, complementary filter "
    "and position/velocity EKF in the loop (Section 6-3) [default: ekf for the mission, "
    "perfect otherwise].",
)
@click.option(
    "--world",
    type=click.Choice(["thesis", "sea"]),
    default="thesis",
    show_default=True,
    help="The mission's world: thesis (Section 8-1's sea and wind, the thesis's rules) or sea "
    "(the Beaufort level's wind and turbulence, a spectral sea, a rolling deck, and the sea "
    "preset's landing logic).",
)
@click.option(
    "--sea-state",
    type=click.IntRange(0, 6),
    default=4,
    show_default=True,
    help="Beaufort level of the sea world, 0..6.",
)
@click.option("--quiet", is_flag=True, help="Print nothing but errors.")
def simulate(
    scenario: str,
    controller: str | None,
    config_path: Path | None,
    seed: int,
    uncertainty: dict[str, float],
    out: Path | None,
    estimator: str | None,
    world: str,
    sea_state: int,
    quiet: bool,
) -> None:
    """Fly one scenario in closed loop and write its results.

    The default is the complete autoland mission (search, tracking, observation, land) with
    incremental backstepping, the estimators in the loop, and a sea and wind drawn from
    Section 8-1 by the seed. Writes summary.json, timeseries.parquet, config.toml, flight.png
    (and landing.png after a touchdown) into the output folder and prints a short summary.
    """
    from ..sim.api import simulate as run
    from ..sim.results import format_summary, write_results

    if world == "sea" and scenario != "mission":
        _fail(f"--world sea: the sea world is the mission's; --scenario {scenario} has its own")
    out = out or Path("buoyland-out") / scenario  # controller, estimator: simulate()'s defaults
    _writable_folder(out)  # before the flight, not after it
    try:
        cfg = load_config(config_path)
        _compile_first(cfg, scenario, (controller,), estimator, quiet=quiet)
        if not quiet:  # at once: loading the kernels and the flight take a few seconds
            click.echo(f"buoyland: flying the {scenario} (seed {seed})...", err=True)
        result = run(scenario, controller, cfg, seed=seed, uncertainty=uncertainty,
                     estimator=estimator, world=world, sea_state=sea_state)  # fmt: skip
    except ConfigError as exc:
        _fail(str(exc))
    if not quiet:  # before the figures, which take longer than the flight
        click.echo(format_summary(result.summary))
    written = write_results(result, out)
    if not quiet:
        click.echo(f"  wrote {', '.join(p.name for p in written)} to {out}/")


@main.command(short_help="Fly one scenario with several controllers.")
@click.option(
    "--scenario",
    type=click.Choice(["preliminary", "descent"]),
    default="preliminary",
    show_default=True,
    help="Scenario: preliminary (Section 7-6, Fig. 7-2) or descent (Section 8-5-1). The "
    "mission is compared over many seas by `buoyland montecarlo`.",
)
@click.option(
    "--controllers",
    default="lin,bks,ibks,hover",
    show_default=True,
    help="Comma-separated controllers to compare.",
)
@config_option
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=MAX_SEED),
    default=0,
    show_default=True,
    help="Seed of the runs (the sensor noise with --estimator ekf).",
)
@click.option(
    "--estimator",
    type=click.Choice(["perfect", "ekf"]),
    default="perfect",
    show_default=True,
    help="perfect = perfect state knowledge; ekf = Appendix A sensors, complementary filter "
    "and position/velocity EKF in the loop (Section 6-3).",
)
@uncertainty_option
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder [default: buoyland-out/compare-SCENARIO].",
)
def compare(
    scenario: str,
    controllers: str,
    config_path: Path | None,
    seed: int,
    estimator: str,
    uncertainty: dict[str, float],
    out: Path | None,
) -> None:
    """Fly one scenario with several controllers; overlay figure and a figures table.

    Every controller flies the same scenario, seed and estimator. Writes overlay.png and
    compare.json into the output folder.
    """

    from ..report.figures import overlay_figure
    from ..sim.api import simulate as run

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    bad = [c for c in names if c not in CONTROLLER_NAMES]
    if bad or not names:
        _fail(
            f"--controllers: unknown controller {bad[0] if bad else '(none)'}; "
            f"known: {', '.join(CONTROLLER_NAMES)}"
        )
    out = out or Path("buoyland-out") / f"compare-{scenario}"
    _writable_folder(out)
    try:
        cfg = load_config(config_path)
        _compile_first(cfg, scenario, tuple(names), estimator)
        results = {c: run(scenario, c, cfg, seed=seed, uncertainty=uncertainty,
                          estimator=estimator) for c in names}  # fmt: skip
    except ConfigError as exc:
        _fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    eps = ", ".join(f"{k}={v:g}" for k, v in uncertainty.items())
    overlay_figure(
        {c: r.timeseries for c, r in results.items()},
        out / "overlay.png",
        title=f"{scenario} scenario" + (f", {eps}" if eps else ""),
    )
    table = {
        c: {"outcome": r.summary["outcome"], **r.summary["figures"]} for c, r in results.items()
    }
    write_text_atomic(out / "compare.json", strict_json(table) + "\n")
    keys = [k for k in next(iter(table.values())) if k != "outcome"]
    click.echo(f"{'figure':32}" + "".join(f"{c:>12}" for c in names))
    click.echo(f"{'outcome':32}" + "".join(f"{table[c]['outcome']:>12}" for c in names))
    for k in keys:
        vals = [table[c].get(k) for c in names]
        click.echo(
            f"{k:32}"
            + "".join(f"{v:12.4f}" if isinstance(v, float) else f"{'-':>12}" for v in vals)
        )
    click.echo(f"wrote overlay.png, compare.json to {out}/")


