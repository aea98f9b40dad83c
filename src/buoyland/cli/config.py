"""``buoyland config``: show and check parameter files."""

from __future__ import annotations

from pathlib import Path

import click

from ..config import Config, ConfigError, dumps, load_config
from ._common import (
    _fail,
)
from ._main import main


@main.group()
def config() -> None:
    """Show or check parameter files."""


@config.command("show", short_help="Print the default parameter set as TOML.")
@click.option("--plain", is_flag=True, help="Values only, without the comments.")
def config_show(plain: bool) -> None:
    """Print the default parameter set as TOML (a starting point for --config), each value
    with its unit, meaning and admissible range as a comment."""
    from ..config.io import dumps_commented

    click.echo(dumps(Config()) if plain else dumps_commented(Config()), nl=False)


@config.command("check", short_help="Validate a TOML parameter file.")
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
