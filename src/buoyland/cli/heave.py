"""``buoyland heave``: the platform-heave estimator on recorded series."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from ..core.files import (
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


def _record_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """The options that say how to read a platform-height record (shared by the commands)."""
    for option in reversed(_RECORD_OPTIONS):
        f = option(f)
    return f


_RECORD_OPTIONS = [
    click.option(
        "--format",
        "fmt",
        type=click.Choice(["auto", "csv", "ulog", "dataflash", "tlog"]),
        default="auto",
        show_default=True,
        help="The file's kind; auto reads its first bytes (ULog, DataFlash) or suffix (.tlog).",
    ),
    click.option(
        "--field",
        default=None,
        metavar="MESSAGE.FIELD",
        help="The logged height: ULog vehicle_air_data.baro_alt_meter, DataFlash BARO.Alt, "
        "tlog VFR_HUD.alt by default.",
    ),
    click.option("--time-col", default="t_s", show_default=True, help="CSV time column."),
    click.option("--z-col", default="z_m", show_default=True, help="CSV height column."),
    click.option(
        "--time-unit",
        type=click.Choice(["s", "ms", "us", "ns"]),
        default="s",
        show_default=True,
        help="Unit of the CSV time column.",
    ),
    click.option(
        "--z-unit",
        type=click.Choice(["m", "cm", "mm", "ft", "Pa", "hPa"]),
        default="m",
        show_default=True,
        help="Unit of the heights, or of pressures (Pa, hPa: made heights by the ISA); a "
        "logged pressure (SCALED_PRESSURE.press_abs, BARO.Press) is known without it.",
    ),
    click.option(
        "--reference-pressure",
        "reference_hpa",
        type=FiniteRange(min=100.0, max=1100.0),
        default=1013.25,
        show_default=True,
        help="The pressure (hPa) at height zero when the record holds pressures (the local "
        "QNH for heights above the sea).",
    ),
    click.option(
        "--z-down", is_flag=True, help="The heights grow downward (a NED z): negate them."
    ),
    click.option(
        "--max-gap",
        type=FiniteRange(min=0, min_open=True),
        default=2.0,
        show_default=True,
        help="Longest gap (s) filled by interpolation when the record is resampled (gaps may "
    "make up at most a quarter of the record).",
    ),
]


def _describe_record(path: Path, rec: Any) -> None:
    click.echo(f"{path}: {rec.format} {rec.field} (times: {rec.clock}); "
               f"{rec.report.describe()}")  # fmt: skip
    if rec.heights_from:
        click.echo(f"  {rec.heights_from}")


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
    type=FiniteRange(min=1e-6, max=100.0),
    default=0.05,
    show_default=True,
    help="Measurement noise standard deviation (m) the filter assumes.",
)
@_record_options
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
    reference_hpa: float,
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
    from ..field.heave_records import HeaveInputError, estimate_record, read_heave_record
    from ..report.figures import heave_figures

    out = out or path.parent / f"{path.stem}-heave"
    if path.is_file():  # a missing file is the input's error, named below
        _writable_folder(out)
    try:
        rec = read_heave_record(
            path, field, fmt, time_col=time_col, z_col=z_col, time_unit=time_unit,
            z_unit=z_unit, z_down=z_down, max_gap=max_gap, reference_hpa=reference_hpa,
        )  # fmt: skip
        t, z = rec.t, rec.z
        res = estimate_record(t, z, dataclasses.replace(HeaveSettings(), measurement_std=noise))
    except HeaveInputError as exc:
        _fail(str(exc))
    _describe_record(path, rec)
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
                   "clock": rec.clock, "heights_from": rec.heights_from,
                   "resampling": rec.report.as_dict()},
        "spectral_peak_hz": peak, "initial_peak_hz": res["initial_peak_hz"],
        "final_period_s": res["final_period_s"], "converged_at_s": res["converged_at_s"],
        "innovation_statistics": st,
    }  # fmt: skip
    write_text_atomic(out / "heave.json", strict_json(summary) + "\n")
    click.echo(f"  wrote spectrum.png, heave_estimate.png, heave.json to {out}/")


@heave.command("predict", short_help="Predict the deck's height and rate, and its lulls.")
@click.argument("path", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--horizon",
    type=FiniteRange(min=0.5, max=30),
    default=5.0,
    show_default=True,
    help="Forecast horizon (s).",
)
@click.option(
    "--ahead",
    type=FiniteRange(min=0.1, max=10),
    default=2.0,
    show_default=True,
    help="Lead (s) at which the predictions over the record are scored.",
)
@click.option(
    "--memory",
    type=FiniteRange(min=0.5, max=20),
    default=4.0,
    show_default=True,
    help="The AR model's memory (s): its order at 10 Hz.",
)
@click.option(
    "--window",
    type=FiniteRange(min=20, max=3600),
    default=120.0,
    show_default=True,
    help="Record (s) the model is fitted on, refitted every 10 s.",
)
@click.option(
    "--rate-limit",
    type=FiniteRange(min=0, min_open=True),
    default=0.3,
    show_default=True,
    help="Deck rate (m/s) a quiescent window stays under.",
)
@click.option(
    "--accel-limit",
    type=FiniteRange(min=0, min_open=True),
    default=1.0,
    show_default=True,
    help="Deck acceleration (m/s^2) a quiescent window stays under.",
)
@click.option(
    "--probability",
    type=FiniteRange(min=0.5, max=0.9999),
    default=0.9,
    show_default=True,
    help="Probability with which both stay under their limits.",
)
@click.option(
    "--noise",
    type=FiniteRange(min=1e-6, max=100.0),
    default=0.05,
    show_default=True,
    help="Measurement noise (m) the component filter and the Section 6-2 filter assume.",
)
@click.option(
    "--model",
    type=click.Choice(["ar", "components"]),
    default="ar",
    show_default=True,
    help="What gives the forecast from the record's end and its windows: the AR model (the "
    "better forecast 2 s ahead) or the Kalman filter of wave components (its acceleration "
    "band has no noise floor, so windows are found on noisy records).",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for deck_prediction.png and prediction.json [default: next to the file].",
)
@_record_options
def heave_predict(
    path: Path,
    horizon: float,
    ahead: float,
    memory: float,
    window: float,
    rate_limit: float,
    accel_limit: float,
    probability: float,
    noise: float,
    model: str,
    out: Path | None,
    fmt: str,
    field: str | None,
    time_col: str,
    z_col: str,
    time_unit: str,
    z_unit: str,
    reference_hpa: float,
    z_down: bool,
    max_gap: float,
) -> None:
    """Predict the deck's height and rate over the next --horizon seconds from a recorded
    heave series (the inputs of `heave estimate`), with their 95 % bands, and find the
    quiescent windows: where the rate and the acceleration stay under their limits with
    --probability (docs/commands/heave.md).

    Two predictors: an autoregressive model fitted on the last --window seconds at 10 Hz
    (--model ar, the default), and a Kalman filter of up to six wave components identified on
    the last 60 s (--model components). Over the record both are scored --ahead seconds
    ahead against the record itself, beside persistence (the current value held) and the
    Section 6-2 single-component filter's own oscillator. Writes deck_prediction.png and
    prediction.json.
    """
    import numpy as np

    from ..field.deck_forecast import DeckPredictionError, predict_record
    from ..field.heave_records import HeaveInputError, read_heave_record
    from ..report.figures import deck_prediction_figure

    out = out or path.parent / f"{path.stem}-predict"
    if path.is_file():
        _writable_folder(out)
    try:
        rec = read_heave_record(
            path, field, fmt, time_col=time_col, z_col=z_col, time_unit=time_unit,
            z_unit=z_unit, z_down=z_down, max_gap=max_gap, reference_hpa=reference_hpa,
        )  # fmt: skip
        pred = predict_record(rec, horizon, ahead, memory, window, rate_limit, accel_limit,
                              probability, noise, model)  # fmt: skip
    except (HeaveInputError, DeckPredictionError) as exc:
        _fail(str(exc))
    final, windows = pred.final, pred.windows
    _describe_record(path, rec)
    click.echo(
        f"  AR({pred.order}) at {1 / pred.dt:.3g} Hz on the last {window:g} s; scored "
        f"{ahead:g} s ahead at {pred.scored} instants (rate of the record: 1 s Savitzky-Golay)"
    )
    click.echo(f"  {'RMS error':26}{'height (m)':>12}{'rate (m/s)':>12}")
    for name, label in (("components", "component filter"), ("ar", "AR model"),
                        ("single_component", "Section 6-2 filter"),
                        ("persistence", "persistence")):  # fmt: skip
        ez, ev = pred.rms[name]
        click.echo(f"  {label:26}{ez:12.3f}{ev:12.3f}")
    click.echo(f"  95 % height band held: component filter "
               f"{100 * pred.coverage['components']:.1f} %, AR model "
               f"{100 * pred.coverage['ar']:.1f} % of the time")  # fmt: skip
    click.echo(f"  forecast from t = {pred.t[-1]:.1f} s over {horizon:g} s ({model}):")
    for i in np.linspace(0, len(final.t) - 1, 6).astype(int):
        click.echo(
            f"    +{final.t[i]:4.1f} s: height {final.z[i]:+.3f} +- {1.96 * final.z_std[i]:.3f} m,"
            f" rate {final.z_dot[i]:+.3f} +- {1.96 * final.z_dot_std[i]:.3f} m/s"
        )
    if windows:
        spans = ", ".join(f"+{a:.1f}..+{b:.1f} s" for a, b in windows)
        click.echo(f"  quiescent windows (|rate| < {rate_limit:g} m/s, |accel| < {accel_limit:g}"
                   f" m/s^2 with {probability:g}): {spans}")  # fmt: skip
    else:
        click.echo(f"  no quiescent window within {horizon:g} s at probability {probability:g}")
    out.mkdir(parents=True, exist_ok=True)
    deck_prediction_figure(pred.t, pred.z, pred.rolling, ahead, final, windows,
                           out / "deck_prediction.png")  # fmt: skip
    summary = {
        "source": {"file": str(path), "format": rec.format, "field": rec.field,
                   "clock": rec.clock, "heights_from": rec.heights_from},
        "model": {"forecast": model, "order": pred.order, "rate_hz": 1 / pred.dt,
                  "window_s": window},
        "scored_ahead_s": ahead,
        "rms_error": {k_: {"height_m": v[0], "rate_mps": v[1]} for k_, v in pred.rms.items()},
        "band95_coverage": pred.coverage,
        "forecast": {"t_s": final.t, "z_m": final.z, "z_std_m": final.z_std,
                     "z_dot_mps": final.z_dot, "z_dot_std_mps": final.z_dot_std},
        "quiescent_windows_s": windows,
        "limits": {"rate_mps": rate_limit, "accel_mps2": accel_limit,
                   "probability": probability},
    }  # fmt: skip
    write_text_atomic(out / "prediction.json", strict_json(summary) + "\n")
    click.echo(f"  wrote deck_prediction.png, prediction.json to {out}/")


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
    from ..field.heave_records import write_example

    _writable_file(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        write_example(tmp, peak_period=period, seed=seed)
    click.echo(f"wrote {out}")


