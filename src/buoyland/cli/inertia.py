"""``buoyland inertia``: the analytic inertia methods and the turn-table experiment."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ..core.files import (
    strict_json,
    write_text_atomic,
)
from ._common import (
    MAX_SEED,
    FiniteRange,
    _fail,
    _writable_folder,
)
from ._main import main


@main.group(short_help="Moments of inertia: analytic and measured.")
def inertia() -> None:
    """Moments of inertia: analytic methods and the turn-table experiment (chapter 4)."""


@inertia.command("analytic", short_help="Centre of mass and inertia of an airframe.")
@click.argument("path", required=False, type=click.Path(dir_okay=False, path_type=Path))
def inertia_analytic(path: Path | None) -> None:
    """Centre of mass and inertia of an airframe described in PATH (TOML [[component]]
    tables); without PATH, the Appendix A-2 quadrotor, with the point-mass method (Eq. 4-11)
    and Table 4-3 beside it."""
    from ..inertia import (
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
    from ..inertia.design import max_frequency, torque_ratio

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

    from ..inertia import TurntableSetup, simulate_experiment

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

    from ..inertia import InertiaInputError, process_experiment
    from ..report.figures import inertia_fit_figures, inertia_vs_d_figure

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


