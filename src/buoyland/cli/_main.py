"""The ``buoyland`` command group."""

from __future__ import annotations

import click

from ..core.version import __version__
from ._common import _fail


class _Commands(click.Group):
    """The command group: an operating-system error that escapes a command (a full disk, a
    read-only or vanished output folder) ends with its file and reason and exit status 2,
    never a traceback. Every result file is written to a temporary name and renamed, so such
    an error leaves the earlier file or none, never half of one."""

    def invoke(self, ctx: click.Context):  # type: ignore[no-untyped-def]
        try:
            return super().invoke(ctx)
        except OSError as exc:
            import errno

            if exc.errno == errno.EPIPE:  # a closed pipe (`| head`) is click's to handle
                raise
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"{where}{exc.strerror or exc}; the files written before it are whole, "
                  "the one being written was not kept")  # fmt: skip


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="buoyland")
def main() -> None:
    """buoyland: vision-based automatic landing of a quadrotor on a floating platform.

    Run `buoyland COMMAND --help` for the options of a command.
    """
    from ..core.jitcache import prune_caches
    from ..core.threads import threads_setting

    try:  # an environment variable is input too: exit 2 with its rule, before any work
        threads_setting()
    except ValueError as exc:
        _fail(str(exc))
    prune_caches()  # old compiled-kernel folders of earlier versions (marked ones only)


