"""``buoyland heave``: the platform-heave estimator on recorded series."""

from __future__ import annotations

from pathlib import Path

import click

from .._files import (
    replacing,
    strict_json,
    write_text_atomic,
)
from ._common import (
    MAX_SEED,
    FiniteRange,
    _fail,
    _writable_file,
    _writable_folder,
)
from ._main import main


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

    from ..estimation import HeaveSettings
    from ..estimation.heave_io import HeaveInputError, estimate_record, read_heave_record
    from ..report.figures import heave_figures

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
    from ..estimation.heave_io import write_example

    _writable_file(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        write_example(tmp, peak_period=period, seed=seed)
    click.echo(f"wrote {out}")


