"""The ``buoyland`` command.

Every bad input (a config file, a command-line value) is reported with the field and the
rule it broke, on standard error, with exit status 2, and nothing is written.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from . import __version__
from .config import UNCERTAINTY_FIELDS, Config, ConfigError, dumps, load_config

__all__ = ["main"]


def _fail(message: str) -> None:
    click.echo(f"buoyland: error: {message}", err=True)
    sys.exit(2)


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


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="buoyland")
def main() -> None:
    """buoyland: vision-based automatic landing of a quadrotor on a floating platform.

    Run `buoyland COMMAND --help` for the options of a command.
    """


@main.command()
@click.option(
    "--scenario",
    type=click.Choice(["preliminary"]),
    default="preliminary",
    show_default=True,
    help="Scenario to fly (preliminary: Section 7-6, Fig. 7-2).",
)
@click.option(
    "--controller",
    type=click.Choice(["lin"]),
    default="lin",
    show_default=True,
    help="Controller: lin = linear cascaded (Section 7-3).",
)
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="TOML parameter file (see `buoyland config show`); defaults: the reference values.",
)
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the run."
)
@click.option(
    "--uncertainty",
    multiple=True,
    callback=_parse_uncertainty,
    metavar="NAME=EPS",
    help=f"Plant uncertainty multiplier, repeatable; NAME in {', '.join(UNCERTAINTY_FIELDS)}.",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder [default: buoyland-out/SCENARIO].",
)
@click.option("--quiet", is_flag=True, help="Print nothing but errors.")
def simulate(
    scenario: str,
    controller: str,
    config_path: Path | None,
    seed: int,
    uncertainty: dict[str, float],
    out: Path | None,
    quiet: bool,
) -> None:
    """Fly one scenario in closed loop and write its results.

    Writes summary.json, timeseries.parquet, config.toml and flight.png into the output
    folder and prints a short summary.
    """
    from .sim.api import simulate as run
    from .sim.results import format_summary, write_results

    try:
        cfg = load_config(config_path)
        result = run(scenario, controller, cfg, seed=seed, uncertainty=uncertainty)
    except ConfigError as exc:
        _fail(str(exc))
    out = out or Path("buoyland-out") / scenario
    written = write_results(result, out)
    if not quiet:
        click.echo(format_summary(result.summary))
        click.echo(f"  wrote {', '.join(p.name for p in written)} to {out}/")


@main.group()
def config() -> None:
    """Show or check parameter files."""


@config.command("show")
def config_show() -> None:
    """Print the default parameter set as TOML (a starting point for --config)."""
    click.echo(dumps(Config()), nl=False)


@config.command("check")
@click.argument("path", type=click.Path(dir_okay=False, path_type=Path))
def config_check(path: Path) -> None:
    """Validate a TOML parameter file; exit status 2 and the offending field if invalid."""
    try:
        load_config(path)
    except ConfigError as exc:
        _fail(str(exc))
    click.echo(f"{path}: valid")


if __name__ == "__main__":  # pragma: no cover
    main()
