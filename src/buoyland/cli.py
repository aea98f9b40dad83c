"""The ``buoyland`` command.

Every bad input (a config file, a command-line value) is reported with the field and the
rule it broke, on standard error, with exit status 2, and nothing is written.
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

from . import __version__
from ._files import (
    InputFileError,
    about,
    replacing,
    strict_json,
    write_text_atomic,
)
from .config import UNCERTAINTY_FIELDS, Config, ConfigError, dumps, load_config

__all__ = ["main"]


def _fail(message: str) -> None:
    click.echo(f"buoyland: error: {message}", err=True)
    sys.exit(2)


class FiniteRange(click.FloatRange):
    """click's FloatRange that also refuses NaN and infinities (NaN passes every range
    comparison, so ``FloatRange`` lets it through)."""

    name = "finite float"

    def convert(self, value, param, ctx):  # type: ignore[no-untyped-def]
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return rv


#: the largest seed: seeds key 64-bit counter-based streams and NumPy's SeedSequence
MAX_SEED = 2**32 - 1


def _writable_folder(out: Path, option: str = "--out") -> None:
    """Stop with exit 2, before any work, if ``out`` cannot be a folder we can write in. The
    folders this check creates are removed again, so a run that stops later for another
    reason leaves nothing behind."""
    import tempfile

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
    """Stop with exit 2, before any work, if ``out`` cannot be written as a regular file."""
    if out.exists() and not out.is_file():
        _fail(f"{option} {out}: exists and is not a regular file")
    _writable_folder(out.parent if str(out.parent) else Path("."), option)


def _imwrite(path: Path, bgr: np.ndarray) -> None:
    """Write an image, or stop with exit status 2 when OpenCV could not (it returns False
    for a folder it cannot write and raises for an extension it does not know)."""
    import cv2

    try:
        ok = cv2.imwrite(str(path), bgr)
    except cv2.error:
        _fail(f"{path}: not an image file name OpenCV can write (use .png or .jpg)")
    if not ok:
        _fail(f"{path}: could not write the image (is the folder writable?)")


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


def _compile_notice() -> None:
    """Say so when the kernels must be compiled first (a fresh install or a new version):
    tens of seconds in which nothing else would be printed."""
    from ._jitcache import cache_is_cold

    if cache_is_cold():
        click.echo("buoyland: compiling the numba kernels for this version (once; about a "
                   "minute on two cores, later runs start in seconds)...", err=True)  # fmt: skip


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
    from ._jitcache import prune_caches

    prune_caches()  # old compiled-kernel folders of earlier versions (marked ones only)


SCENARIO_HELP = (
    "Scenario: mission (the autoland mission, chapter 2), preliminary (Section 7-6, Fig. 7-2) "
    "or descent (Section 8-5-1)."
)
CONTROLLER_HELP = (
    "Controller: lin = linear cascaded (Section 7-3), bks = backstepping (Eq. 7-72), "
    "ibks = incremental backstepping (Section 7-2), hover = real-time hover loop (Section 9-6)."
)
CONTROLLER_NAMES = ["lin", "bks", "ibks", "hover"]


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
@click.option("--quiet", is_flag=True, help="Print nothing but errors.")
def simulate(
    scenario: str,
    controller: str | None,
    config_path: Path | None,
    seed: int,
    uncertainty: dict[str, float],
    out: Path | None,
    estimator: str | None,
    quiet: bool,
) -> None:
    """Fly one scenario in closed loop and write its results.

    The default is the complete autoland mission (search, tracking, observation, land) with
    incremental backstepping, the estimators in the loop, and a sea and wind drawn from
    Section 8-1 by the seed. Writes summary.json, timeseries.parquet, config.toml, flight.png
    (and landing.png after a touchdown) into the output folder and prints a short summary.
    """
    from .sim.api import simulate as run
    from .sim.results import format_summary, write_results

    out = out or Path("buoyland-out") / scenario  # controller, estimator: simulate()'s defaults
    _writable_folder(out)  # before the flight, not after it
    _compile_notice()
    try:
        cfg = load_config(config_path)
        result = run(
            scenario, controller, cfg, seed=seed, uncertainty=uncertainty, estimator=estimator
        )
    except ConfigError as exc:
        _fail(str(exc))
    written = write_results(result, out)
    if not quiet:
        click.echo(format_summary(result.summary))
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

    from .report.figures import overlay_figure
    from .sim.api import simulate as run

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    bad = [c for c in names if c not in CONTROLLER_NAMES]
    if bad or not names:
        _fail(
            f"--controllers: unknown controller {bad[0] if bad else '(none)'}; "
            f"known: {', '.join(CONTROLLER_NAMES)}"
        )
    out = out or Path("buoyland-out") / f"compare-{scenario}"
    _writable_folder(out)
    _compile_notice()
    try:
        cfg = load_config(config_path)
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


@main.group()
def analysis() -> None:
    """Linear analysis of the designed loops (python-control)."""


@analysis.command("margins", short_help="Stability margins of the designed loops.")
@config_option
@click.option(
    "--camera-delay",
    type=FiniteRange(min=0.0, max=2.0),
    default=None,
    help="Delay (s) on the velocity measurement [default: sensors.camera_delay].",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("buoyland-out/analysis"),
    show_default=True,
    help="Output folder.",
)
def analysis_margins(config_path: Path | None, camera_delay: float | None, out: Path) -> None:
    """Reproduce the Section 9-8 delay-margin example and analyse the project's own loops.

    Prints closed-loop poles and stability margins (gain, phase, delay) of each axis chain
    broken at the plant input, and of the horizontal loops broken at the velocity measurement;
    writes bode_9_8.png (Fig. 9-16), bode_loops.png and margins.json.
    """

    import numpy as np

    from .analysis import (
        CHAINS,
        axis_loop,
        closed_loop_poles,
        margins,
        section_9_8_loop,
        velocity_loop,
    )
    from .report.figures import bode_figure

    try:
        cfg = load_config(config_path)
    except ConfigError as exc:
        _fail(str(exc))
    delay = cfg.sensors.camera_delay if camera_delay is None else camera_delay
    _writable_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    ex = section_9_8_loop()
    m98 = margins(ex)
    click.echo(
        "Section 9-8 example (inner roll loop wn 3 rad/s, zeta 0.7; outer gain -0.2 rad/(m/s)):"
    )
    click.echo(
        f"  phase margin {m98.phase_margin_deg:.2f} deg at {m98.crossover_rad_s:.3f} rad/s, "
        f"delay margin {m98.delay_margin_s:.3f} s (thesis: 0.338 s)"
    )
    bode_figure(
        {"Section 9-8 example": ex},
        out / "bode_9_8.png",
        "Fig. 9-16: open loop of the Section 9-8 example",
    )
    report: dict = {"section_9_8": m98.as_dict(), "input_loops": {}, "velocity_loops": {}}
    click.echo(
        "\nProject loops broken at the plant input "
        "(linear controller gains, motor lag of Eq. 7-123):"
    )
    click.echo(
        f"  {'chain':13} {'GM':>8} {'PM (deg)':>9} {'wc (rad/s)':>11} {'DM (s)':>8}"
        "  closed-loop poles"
    )
    loops = {}
    for ch in CHAINS:
        loop = axis_loop(cfg, ch, actuator=True)
        loops[f"{ch} (input)"] = loop
        m = margins(loop)
        poles = closed_loop_poles(cfg, ch, actuator=True)
        report["input_loops"][ch] = {**m.as_dict(), "poles": [[p.real, p.imag] for p in poles]}
        ptxt = ", ".join(
            f"{p.real:.2f}{p.imag:+.2f}j" if abs(p.imag) > 1e-9 else f"{p.real:.2f}" for p in poles
        )
        click.echo(
            f"  {ch:13} {m.gain_margin:8.3f} {m.phase_margin_deg:9.2f} {m.crossover_rad_s:11.3f} "
            f"{m.delay_margin_s:8.4f}  {ptxt}"
        )
    click.echo(
        "\nHorizontal loops broken at the velocity measurement (vision), "
        f"with and without a {delay:g} s delay:"
    )
    for ch in ("lateral", "longitudinal"):
        m0 = margins(velocity_loop(cfg, ch))
        md = margins(velocity_loop(cfg, ch, delay=delay))
        loops[f"{ch} (velocity)"] = velocity_loop(cfg, ch)
        report["velocity_loops"][ch] = {"no_delay": m0.as_dict(), f"delay_{delay:g}s": md.as_dict()}
        click.echo(
            f"  {ch:13} PM {m0.phase_margin_deg:6.2f} deg, delay margin {m0.delay_margin_s:.3f} s; "
            f"with the delay: PM {md.phase_margin_deg:6.2f} deg, "
            f"delay margin left {md.delay_margin_s:.3f} s"
        )
    bode_figure(loops, out / "bode_loops.png", "Open loops of the linear cascaded controller")
    write_text_atomic(out / "margins.json", strict_json(report) + "\n")
    del np
    click.echo(f"\nwrote bode_9_8.png, bode_loops.png, margins.json to {out}/")


@main.group(short_help="Moments of inertia: analytic and measured.")
def inertia() -> None:
    """Moments of inertia: analytic methods and the turn-table experiment (chapter 4)."""


@inertia.command("analytic", short_help="Centre of mass and inertia of an airframe.")
@click.argument("path", required=False, type=click.Path(dir_okay=False, path_type=Path))
def inertia_analytic(path: Path | None) -> None:
    """Centre of mass and inertia of an airframe described in PATH (TOML [[component]]
    tables); without PATH, the Appendix A-2 quadrotor, with the point-mass method (Eq. 4-11)
    and Table 4-3 beside it."""
    from .inertia import (
        InertiaInputError,
        appendix_a2,
        load_components,
        mass_properties,
        point_masses,
    )

    try:
        comps = load_components(path) if path else appendix_a2()
        mp = mass_properties(comps)
    except InertiaInputError as exc:
        _fail(str(exc))
    name = str(path) if path else "Appendix A-2 quadrotor (geometric shapes)"
    click.echo(f"{name}: {len(comps)} components, mass {mp.mass:.4f} kg")
    cm = mp.center_of_mass
    click.echo(f"  centre of mass (Eq. 4-15): x {cm[0]:.4f}  y {cm[1]:.4f}  z {cm[2]:.4f} m")
    i = mp.principal
    click.echo(f"  inertia about it: I_xx {i[0]:.6f}  I_yy {i[1]:.6f}  I_zz {i[2]:.6f} kg m^2")
    off = mp.inertia - np.diag(i)
    if np.abs(off).max() > 1e-12:
        click.echo(
            f"  products of inertia: I_xy {-off[0, 1]:.3e}  I_xz {-off[0, 2]:.3e}  "
            f"I_yz {-off[1, 2]:.3e}"
        )
    if path is None:
        pm = point_masses(0.061, 0.171)
        click.echo(
            f"  point masses (Eq. 4-11, 0.061 kg at 0.171 m): {pm[0]:.4f} {pm[1]:.4f} {pm[2]:.4f}"
        )
        click.echo(
            "  Table 4-3, geometric shapes: 0.0050 0.0050 0.0095; "
            "point masses: 0.0036 0.0036 0.0071"
        )
        click.echo("  (the difference from Table 4-3 is discussed in docs/results.md)")


@inertia.command("design", short_help="Admissible turn-table amplitudes, frequencies.")
@click.option("--axis", type=click.Choice(["x", "y", "z"]), default="x", show_default=True)
@click.option(
    "--inertia-ub",
    type=FiniteRange(min=0, min_open=True),
    default=0.007,
    show_default=True,
    help="Upper bound on the inertia (kg m^2).",
)
@click.option(
    "--d-ub",
    type=FiniteRange(min=0),
    default=0.03,
    show_default=True,
    help="Upper bound on the centre-of-mass height above the sensor (m).",
)
@click.option(
    "--weight",
    type=FiniteRange(min=0),
    default=round((0.589 + 0.045) * 9.80665, 4),
    show_default=True,
    help="W_T: vehicle plus top plate (N): (0.589 + 0.045) kg x 9.80665 m/s^2.",
)
@click.option(
    "--torque-max",
    type=FiniteRange(min=0, min_open=True),
    default=0.25,
    show_default=True,
    help="Sensor torque limit (N m; ATI Nano17 SI-25-0.25: 0.25).",
)
@click.option(
    "--safety",
    type=FiniteRange(min=0, max=1, min_open=True, max_open=True),
    default=0.8,
    show_default=True,
    help="Safety factor f_s (< 1).",
)
def inertia_design(
    axis: str, inertia_ub: float, d_ub: float, weight: float, torque_max: float, safety: float
) -> None:
    """Admissible (amplitude, frequency) pairs for turn-table test signals (Eq. 4-19..4-21)."""
    from .inertia.design import max_frequency, torque_ratio

    click.echo(
        f"axis {axis}: I_ub {inertia_ub} kg m^2, d_ub {d_ub} m, W_T {weight:.3f} N, "
        f"T_max {torque_max} N m, f_s {safety}"
    )
    click.echo(f"  {'amplitude (deg)':>16} {'max frequency (Hz)':>19}")
    for amp in (5, 10, 15, 20, 30, 45, 60):
        fmax = max_frequency(amp, inertia_ub, torque_max, safety, d_ub, weight, axis)
        click.echo(f"  {amp:16.0f} {fmax:19.3f}")
    click.echo("  the thesis's runs (Section 4-4-4), T_expected / T_max:")
    runs = [(45, 0.6), (45, 0.5), (30, 0.6)] if axis == "z" else [(30, 0.6), (15, 0.9)]
    for amp, f in runs:
        r = float(torque_ratio(amp, f, inertia_ub, torque_max, d_ub, weight, axis))
        click.echo(
            f"    {amp:g} deg, {f:g} Hz: {r:.3f} ({'admissible' if r <= safety else 'too large'})"
        )


@inertia.command("simulate-experiment", short_help="Write a virtual turn-table experiment.")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("buoyland-out/inertia-experiment"),
    show_default=True,
    help="Folder for the logs and runs.toml.",
)
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=0, show_default=True)
@click.option(
    "--duration",
    type=FiniteRange(min=1.0, max=600.0),
    default=10.0,
    show_default=True,
    help="Length of each moving run (s).",
)
def inertia_simulate(out: Path, seed: int, duration: float) -> None:
    """Write the force/torque logs and runs.toml of a virtual turn-table experiment (known
    truth: Table 4-3 inertias, d = 0.023 m, Table 4-1 noise, vibration, misalignment)."""
    import dataclasses

    from .inertia import TurntableSetup, simulate_experiment

    _writable_folder(out)
    setup = dataclasses.replace(TurntableSetup(), duration_s=duration)
    simulate_experiment(out, setup, seed=seed)
    n = len(list(out.glob("*.csv")))
    click.echo(
        f"wrote {n} logs and runs.toml to {out}/ (truth: I = {setup.inertia}, d = {setup.d} m)"
    )


@inertia.command("experiment", short_help="Process a turn-table experiment folder.")
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Results folder [default: FOLDER/results].",
)
def inertia_experiment(folder: Path, out: Path | None) -> None:
    """Process a turn-table experiment: FOLDER holds runs.toml and one CSV per run.

    Prints Table 4-1 (biases, noise), the d estimate and z_CM, Table 4-2 (inertia against d)
    and the results per run and averaged (Tables 4-3, 4-4); writes results.json, fit_*.png
    (raw against fitted, Figs. 4-9..4-11) and inertia_vs_d.png.
    """

    from .inertia import InertiaInputError, process_experiment
    from .report.figures import inertia_fit_figures, inertia_vs_d_figure

    out = out or folder / "results"
    if folder.is_dir():  # a missing FOLDER is the input's error, named below
        _writable_folder(out)
    try:
        res = process_experiment(folder)
    except InertiaInputError as exc:
        _fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    click.echo("Sensor biases and noise from the static runs (Table 4-1):")
    for c, v in res.statistics.items():
        click.echo(f"  {c:7} mean {v['mean']:12.5f}   std {v['std']:.2e}")
    for axis, d in res.d_estimate.items():
        click.echo(f"d estimated from the {axis}-axis runs: {d * 1e3:.2f} mm")
    if res.z_cm is not None:
        click.echo(f"z_CM = d - h_plate = {res.z_cm * 1e3:.2f} mm")
    for axis, rows in res.table_4_2.items():
        click.echo(f"Table 4-2, I_{axis}{axis} (kg m^2) per run for trial d:")
        for d, vals in rows.items():
            click.echo(f"  d = {float(d) * 1e3:4.1f} mm: " + "  ".join(f"{v:.4f}" for v in vals))
    click.echo("Results (plate subtracted; Tables 4-3, 4-4):")
    for axis in ("x", "y", "z"):
        if axis in res.inertia:
            runs = "  ".join(f"{v:.5f}" for v in res.inertia_per_run[axis])
            click.echo(f"  I_{axis}{axis}: runs {runs}   mean {res.inertia[axis]:.5f} kg m^2")
    write_text_atomic(out / "results.json", strict_json(res.summary()) + "\n")
    inertia_fit_figures(res.fits, out)
    if res.table_4_2:
        inertia_vs_d_figure(res.table_4_2, out / "inertia_vs_d.png")
    click.echo(f"wrote results.json and figures to {out}/")


@main.group()
def heave() -> None:
    """Platform heave estimation (Section 6-2) on measured records."""


@heave.command("estimate", short_help="Estimate the heave and its period from a CSV or a log.")
@click.argument("path", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for the figures and heave.json [default: next to the file].",
)
@click.option(
    "--noise",
    type=FiniteRange(min=0, min_open=True),
    default=0.05,
    show_default=True,
    help="Measurement noise standard deviation (m) the filter assumes.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["auto", "csv", "ulog", "dataflash", "tlog"]),
    default="auto",
    show_default=True,
    help="The file's kind; auto reads its first bytes (ULog, DataFlash) or suffix (.tlog).",
)
@click.option(
    "--field",
    default=None,
    metavar="MESSAGE.FIELD",
    help="The logged height: ULog vehicle_air_data.baro_alt_meter, DataFlash BARO.Alt, "
    "tlog VFR_HUD.alt by default.",
)
@click.option("--time-col", default="t_s", show_default=True, help="CSV time column.")
@click.option("--z-col", default="z_m", show_default=True, help="CSV height column.")
@click.option(
    "--time-unit",
    type=click.Choice(["s", "ms", "us", "ns"]),
    default="s",
    show_default=True,
    help="Unit of the CSV time column.",
)
@click.option(
    "--z-unit",
    type=click.Choice(["m", "cm", "mm", "ft"]),
    default="m",
    show_default=True,
    help="Unit of the heights.",
)
@click.option("--z-down", is_flag=True, help="The heights grow downward (a NED z): negate them.")
@click.option(
    "--max-gap",
    type=FiniteRange(min=0, min_open=True),
    default=2.0,
    show_default=True,
    help="Longest gap (s) filled by interpolation when the record is resampled.",
)
def heave_estimate(
    path: Path,
    out: Path | None,
    noise: float,
    fmt: str,
    field: str | None,
    time_col: str,
    z_col: str,
    time_unit: str,
    z_unit: str,
    z_down: bool,
    max_gap: float,
) -> None:
    """Estimate the heave and its period from a platform-height record: a CSV (t_s,z_m by
    default), a PX4 ULog, an ArduPilot DataFlash .bin or a MAVLink .tlog (logs need the logs
    extra: pip install 'buoyland[logs]').

    An irregular record is put on a uniform grid at its median step, and what was filled is
    reported. Prints the spectral peak, the period estimate over time and the innovation
    statistics; writes spectrum.png (Fig. 6-1), heave_estimate.png (Figs. 6-2..6-4) and
    heave.json.
    """
    import dataclasses

    from .estimation import HeaveSettings
    from .estimation.heave_io import HeaveInputError, estimate_record, read_heave_record
    from .report.figures import heave_figures

    out = out or path.parent / f"{path.stem}-heave"
    if path.is_file():  # a missing file is the input's error, named below
        _writable_folder(out)
    try:
        rec = read_heave_record(
            path, field, fmt, time_col=time_col, z_col=z_col, time_unit=time_unit,
            z_unit=z_unit, z_down=z_down, max_gap=max_gap,
        )  # fmt: skip
        t, z = rec.t, rec.z
        res = estimate_record(t, z, dataclasses.replace(HeaveSettings(), measurement_std=noise))
    except HeaveInputError as exc:
        _fail(str(exc))
    click.echo(f"{path}: {rec.format} {rec.field}; {rec.report.describe()}")
    peak = res["spectral_peak_hz"]
    click.echo(f"{path}: {len(t)} samples at {1 / res['dt']:.3g} Hz over {t[-1] - t[0]:.1f} s")
    click.echo(
        f"  spectral peak of the whole record {peak:.4f} Hz (period {1 / peak:.2f} s); "
        f"of the first {res['settings'].init_window:g} s {res['initial_peak_hz']:.4f} Hz"
    )
    h = res["history"]
    click.echo("  period estimate over time:")
    for frac in (0.0, 0.25, 0.5, 0.75, 1.0):
        i = min(int(frac * (len(h["t"]) - 1)), len(h["t"]) - 1)
        click.echo(
            f"    t = {h['t'][i]:7.1f} s: {h['period'][i]:6.2f} +- {h['period_std'][i]:.2f} s"
            f"{'  (converged)' if h['converged'][i] else ''}"
        )
    st = res["innovation_statistics"]
    click.echo(
        f"  innovations: mean {st['mean'][0]:.2e} m, std {st['std'][0]:.4f} m "
        f"(predicted {st['predicted_std_mean'][0]:.4f}); zero-mean {st['zero_mean']}, "
        f"white {st['whiteness_fraction']:.2f} of lags, mean NIS {st['nis_mean']:.3f}"
    )
    out.mkdir(parents=True, exist_ok=True)
    heave_figures(t, z, res, out)
    summary = {
        "source": {"file": str(path), "format": rec.format, "field": rec.field,
                   "resampling": rec.report.as_dict()},
        "spectral_peak_hz": peak, "initial_peak_hz": res["initial_peak_hz"],
        "final_period_s": res["final_period_s"], "converged_at_s": res["converged_at_s"],
        "innovation_statistics": st,
    }  # fmt: skip
    write_text_atomic(out / "heave.json", strict_json(summary) + "\n")
    click.echo(f"  wrote spectrum.png, heave_estimate.png, heave.json to {out}/")


@heave.command("example")
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("buoyland-out/heave_example.csv"),
    show_default=True,
    help="CSV file to write (t_s,z_m).",
)
@click.option(
    "--period",
    type=FiniteRange(min=1, max=60),
    default=20.0,
    show_default=True,
    help="Peak period of the narrow-band sea (s).",
)
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=0, show_default=True)
def heave_example(out: Path, period: float, seed: int) -> None:
    """Write an example heave record to try `heave estimate` on.

    A t_s,z_m record of the Fig. 6-2 sea (Eq. 6-52 stretched to --period) with 5 cm noise.
    """
    from .estimation.heave_io import write_example

    _writable_file(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        write_example(tmp, peak_period=period, seed=seed)
    click.echo(f"wrote {out}")


@main.group(short_help="Red-target vision on frames, synthetic camera.")
def vision() -> None:
    """Red-target vision (chapter 5): detection on frames and a synthetic camera."""


def _triple(text: str | None, name: str) -> tuple[float, float, float] | None:
    if text is None:
        return None
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{name}: {text!r} is not three comma-separated numbers") from None
    if len(vals) != 3:
        raise click.BadParameter(f"{name}: {text!r} needs three values")
    return vals  # type: ignore[return-value]


@vision.command("detect", short_help="Detect the red target in images, videos, a camera.")
@click.argument("sources", nargs=-1, type=click.Path(path_type=Path))
@click.option(
    "--target-diameter",
    type=FiniteRange(min=0, min_open=True),
    default=0.10,
    show_default=True,
    help="Diameter of the red circle (m).",
)
@click.option(
    "--near-far", is_flag=True, help="The ring-with-disc target (1.0 m ring, 0.6 m hole, disc)."
)
@click.option(
    "--camera",
    "camera_arg",
    default=None,
    metavar="N|FILE.toml",
    help="A camera device number to read live, or a TOML with width, height, fx, fy, cx, cy "
    "[, distortion] (the intrinsics); default intrinsics: CASPA VL.",
)
@click.option(
    "--intrinsics",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="The intrinsics TOML when --camera is a device number.",
)
@click.option(
    "--attitude",
    default=None,
    metavar="ROLL,PITCH,YAW",
    help="Vehicle attitude (deg) for the NED compensation of Eq. 5-13.",
)
@click.option(
    "--condition",
    type=click.Choice(["ratio", "sum", "distance", "hsv"]),
    default="ratio",
    show_default=True,
    help="Red condition of Section 5-1-2.",
)
@click.option(
    "--expected-range",
    type=FiniteRange(min=0, min_open=True),
    default=None,
    help="Range to expect (m), e.g. the height above the deck: candidates of another size "
    "are rejected. In a sequence the last accepted range is used after the first fix.",
)
@click.option(
    "--fps",
    type=FiniteRange(min=0, min_open=True, max=10000),
    default=None,
    help="Frame rate of a sequence of still images (gives them times) [default: none].",
)
@click.option(
    "--max-frames",
    type=click.IntRange(min=1),
    default=None,
    help="Stop each video or camera after this many frames.",
)
@click.option("--json", "as_json", is_flag=True, help="One JSON line per frame on stdout.")
@click.option(
    "--jsonl",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write one JSON line per frame to this file.",
)
@click.option(
    "--annotate",
    type=click.Path(path_type=Path),
    default=None,
    help="A folder for annotated copies of the frames, or a video file (.mp4, .avi) to write.",
)
@click.option(
    "--mavlink",
    default=None,
    metavar="URL",
    help="Send LANDING_TARGET for each detection, e.g. udpout:127.0.0.1:14550 (needs the "
    "logs extra: pip install 'buoyland[logs]').",
)
@click.option(
    "--mavlink-frame",
    type=click.Choice(["body", "local_ned"]),
    default="body",
    show_default=True,
    help="body: MAV_FRAME_BODY_FRD (ArduPilot); local_ned: MAV_FRAME_LOCAL_NED (PX4, needs "
    "--attitude and --position).",
)
@click.option(
    "--position",
    default=None,
    metavar="NORTH,EAST,DOWN",
    help="Vehicle local position (m) for --mavlink-frame local_ned.",
)
@click.option(
    "--realtime", is_flag=True, help="Pace a video file at its frame rate (to feed an autopilot)."
)
@click.option(
    "--log",
    "log_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="A flight log (ULog, DataFlash, tlog) giving each frame's attitude (and local "
    "position for local_ned), instead of --attitude.",
)
@click.option(
    "--log-start",
    type=FiniteRange(),
    default=None,
    help="The log time (s) of the first frame [default: the log's first attitude sample].",
)
def vision_detect(
    sources: tuple[Path, ...],
    target_diameter: float,
    near_far: bool,
    camera_arg: str | None,
    intrinsics: Path | None,
    attitude: str | None,
    condition: str,
    expected_range: float | None,
    fps: float | None,
    max_frames: int | None,
    as_json: bool,
    jsonl: Path | None,
    annotate: Path | None,
    mavlink: str | None,
    mavlink_frame: str,
    position: str | None,
    realtime: bool,
    log_path: Path | None,
    log_start: float | None,
) -> None:
    """Detect the red target in each frame of SOURCES (image files, folders of images, video
    files) or of a live camera (--camera N): centre and diameter (px), range and body-axis
    position (m), integrity flags (Section 5-3, with the speed check and target-lost decision
    over a timed sequence). A bad image is reported and the others are processed; the exit
    status is 2 if any failed.

    Frames are handled in RGB order: OpenCV's BGR frames of files, videos and cameras are
    converted as they are read."""
    from .vision.stream import detect_stream

    device = None
    camera_path = intrinsics
    if camera_arg is not None:
        if camera_arg.strip().isdigit():
            device = int(camera_arg)
        elif intrinsics is not None:
            _fail("--camera: give a device number with --intrinsics, or the intrinsics alone")
        else:
            camera_path = Path(camera_arg)
    if not sources and device is None:
        _fail("give SOURCES (images, folders, videos) or --camera N")
    att = _triple(attitude, "--attitude")
    pos = _triple(position, "--position")
    if log_path is not None and (att is not None or pos is not None):
        _fail("--log gives the attitude and position of each frame: leave out --attitude and "
              "--position")  # fmt: skip
    unplaced = log_path is None and (att is None or pos is None)
    if mavlink_frame == "local_ned" and mavlink and unplaced:
        _fail("--mavlink-frame local_ned: needs --attitude and --position, or --log (PX4 "
              "takes the target as a point of its local frame)")  # fmt: skip
    if annotate:
        if annotate.suffix.lower() in (".mp4", ".avi", ".mkv", ".mov"):
            _writable_file(annotate, "--annotate")
        else:
            _writable_folder(annotate, "--annotate")
    if jsonl:
        _writable_file(jsonl, "--jsonl")
    try:
        failed = detect_stream(
            [*sources, *([device] if device is not None else [])],
            camera_path=camera_path, near_far=near_far, target_diameter=target_diameter,
            attitude_deg=att, condition=condition, expected_range=expected_range, fps=fps,
            max_frames=max_frames, as_json=as_json, jsonl=jsonl, annotate=annotate,
            mavlink=mavlink, mavlink_frame=mavlink_frame, position=pos, realtime=realtime,
            log=log_path, log_start=log_start, echo=click.echo,
        )  # fmt: skip
    except (InputFileError, ValueError) as exc:  # VisionInputError, LogInputError included
        _fail(str(exc))
    if failed:
        sys.exit(2)


@vision.command("render", short_help="Write a synthetic downward-camera frame.")
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("buoyland-out/frame.png"),
    show_default=True,
    help="Image file to write (.png or .jpg).",
)
@click.option(
    "--height",
    type=FiniteRange(min=0.05, max=200),
    default=1.0,
    show_default=True,
    help="Camera height above the deck (m).",
)
@click.option(
    "--offset",
    default="0,0",
    show_default=True,
    metavar="NORTH,EAST",
    help="Camera position relative to the target (m).",
)
@click.option(
    "--attitude",
    default="0,0,0",
    show_default=True,
    metavar="ROLL,PITCH,YAW",
    help="Vehicle attitude (deg).",
)
@click.option("--near-far", is_flag=True, help="Render the ring-with-disc target.")
@click.option("--glints", type=click.IntRange(min=0, max=50), default=0, help="Sun-glint spots.")
@click.option(
    "--distractor", default=None, metavar="NORTH,EAST,SIDE", help="A red square on the deck (m)."
)
@click.option("--seed", type=click.IntRange(min=0, max=MAX_SEED), default=0, show_default=True)
def vision_render(
    out: Path,
    height: float,
    offset: str,
    attitude: str,
    near_far: bool,
    glints: int,
    distractor: str | None,
    seed: int,
) -> None:
    """Write a synthetic downward-camera frame (752 x 480, CASPA VL) and print its truth."""
    import math

    import cv2

    from .vision import Scene, TargetDesign, render, true_relative_position

    if not cv2.haveImageWriter(str(out)):
        _fail(f"--out {out}: not an image file name OpenCV can write (use .png or .jpg)")
    _writable_file(out)
    try:
        n, e = (float(v) for v in offset.split(","))
    except ValueError:
        raise click.BadParameter(f"--offset: {offset!r} is not NORTH,EAST") from None
    att = tuple(math.radians(a) for a in _triple(attitude, "--attitude"))  # type: ignore[union-attr]
    dist = _triple(distractor, "--distractor") or (0.0, 0.0, 0.0)
    target = TargetDesign.near_far() if near_far else TargetDesign()
    img = render(n, e, height, att, Scene(target=target, glints=glints, distractor=dist, seed=seed))  # type: ignore[arg-type]
    out.parent.mkdir(parents=True, exist_ok=True)
    _imwrite(out, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    truth = true_relative_position(n, e, height, att)  # type: ignore[arg-type]
    click.echo(
        f"wrote {out}; truth (body axes): x {truth[0]:+.4f} y {truth[1]:+.4f} z {truth[2]:+.4f} m"
    )


@main.command(short_help="Fly the mission over sampled conditions.")
@click.option(
    "--campaign",
    "campaign_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Campaign TOML file (docs/commands/montecarlo.md); the options below override it.",
)
@click.option(
    "--samples", type=click.IntRange(min=1), help="Sampled conditions (Section 8-1). [default: 200]"
)
@click.option("--controllers", help="Comma-separated controllers. [default: bks,ibks]")
@click.option(
    "--estimator",
    type=click.Choice(["perfect", "ekf"]),
    help="State knowledge: perfect, as the thesis's chapter 8 campaigns, or ekf (sensors and "
    "filters in the loop, as `simulate`'s mission). [default: perfect]",
)
@click.option(
    "--seed", type=click.IntRange(min=0, max=MAX_SEED), help="Campaign seed. [default: 0]"
)
@click.option(
    "--sea-state",
    type=click.IntRange(0, 4),
    help="Beaufort preset bounding wind and heave (4: Section 8-1). [default: 4]",
)
@click.option(
    "--chunk-size",
    type=click.IntRange(min=1),
    help="Samples per chunk (one batch of the engine; each chunk is saved when done). "
    "[default: 50]",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Local worker processes (or local Dask workers with --scheduler local).",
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
@click.option("--resume", is_flag=True, help="Complete an interrupted campaign in --out.")
@click.option("--no-report", is_flag=True, help="Skip the figures and report.html.")
def montecarlo(
    campaign_path: Path | None,
    samples: int | None,
    controllers: str | None,
    estimator: str | None,
    seed: int | None,
    sea_state: int | None,
    chunk_size: int | None,
    workers: int,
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
    from .campaign import CampaignSpec, campaign_statistics, load_campaign, run_campaign
    from .campaign.core import iter_table_rows
    from .campaign.report import write_report, write_stats_csv

    try:
        base_spec = load_campaign(campaign_path) if campaign_path else CampaignSpec()
        overrides = {
            "samples": samples, "controllers": controllers, "estimator": estimator,
            "seed": seed, "sea_state": sea_state, "chunk_size": chunk_size,
        }  # fmt: skip
        d = base_spec.as_dict()
        d.update({k: v for k, v in overrides.items() if v is not None})
        if uncertainty:
            d["uncertainty"] = {**d["uncertainty"], **uncertainty}
        spec = CampaignSpec.from_dict(d, "options" if campaign_path is None else str(campaign_path))
        cfg = load_config(config_path)
    except ConfigError as exc:
        _fail(str(exc))
    _writable_folder(out)
    cores = os.cpu_count() or 1
    if workers > cores and not scheduler:
        click.echo(f"--workers {workers}: this machine has {cores} cores; using {cores}", err=True)
        workers = cores
    started = time.perf_counter()
    _compile_notice()
    with _Progress("missions") as bar:
        try:
            runs = run_campaign(spec, out, cfg, workers=workers, resume=resume,
                                progress=bar.update, scheduler=scheduler)  # fmt: skip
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
                spec.sea_state, "uncertainty": spec.uncertainty or "none",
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


def _num(v: float | None) -> str:
    """A probability for the terminal: ``-`` where there is none."""
    return "-" if v is None else f"{v:.2e}"


@main.group()
def config() -> None:
    """Show or check parameter files."""


@config.command("show", short_help="Print the default parameter set as TOML.")
@click.option("--plain", is_flag=True, help="Values only, without the comments.")
def config_show(plain: bool) -> None:
    """Print the default parameter set as TOML (a starting point for --config), each value
    with its unit, meaning and admissible range as a comment."""
    from .config.io import dumps_commented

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
