"""Writing a run's results: ``summary.json``, ``timeseries.parquet``, figures.

Everything is written into a staging folder beside the destination and moved into place
only when complete, so an interrupted or failed run never leaves a half-written folder.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pyarrow.parquet as pq

from ..config import dumps
from ..core.files import strict_json
from ..report.figures import flight_figure
from .api import SimulationResult

__all__ = ["write_results", "format_summary", "RESULT_FILES"]

#: the files a run writes into its folder
RESULT_FILES = ("summary.json", "timeseries.parquet", "config.toml", "flight.png", "landing.png")


def write_results(result: SimulationResult, out: str | Path) -> list[Path]:
    """Write ``summary.json``, ``timeseries.parquet``, ``config.toml`` and ``flight.png``.

    Files of the same names already in ``out`` are replaced, and the result files of an
    earlier run that this one does not write (``landing.png`` after a run that did not touch
    down) are removed, so the folder never mixes two runs; other files there are kept. The
    earlier run's files are moved aside first and put back if a move of the new ones fails
    (a full disk, a file made read-only), so a failure leaves the earlier run whole.
    Returns the written paths.
    """
    from ..core.files import about

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        (stage / "summary.json").write_text(strict_json({**result.summary, "buoyland": about()})
                                            + "\n")  # fmt: skip
        pq.write_table(result.to_arrow(), stage / "timeseries.parquet")
        (stage / "config.toml").write_text(dumps(result.config))
        s = result.summary
        flight_figure(
            result.timeseries,
            stage / "flight.png",
            title=f"{s['scenario']} scenario, {s['controller']} controller",
            switches=s["figures"].get("mode_switches"),
        )
        td = s["figures"].get("touchdown_time_s")
        if td is not None:
            from ..report.figures import landing_figure

            landing_figure(result.timeseries, td, stage / "landing.png")
        out.mkdir(exist_ok=True)
        return _swap_in(stage, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _swap_in(stage: Path, out: Path) -> list[Path]:
    """Move the staged files into ``out`` in place of the earlier run's result files (those
    this run has no value for go too), all or none: the earlier ones wait aside until every
    new one is in."""
    aside = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
    kept: list[str] = []
    written: list[Path] = []
    try:
        for name in RESULT_FILES:
            if (out / name).exists() or (out / name).is_symlink():
                (out / name).replace(aside / name)
                kept.append(name)
        for f in sorted(stage.iterdir()):
            f.replace(out / f.name)
            written.append(out / f.name)
    except BaseException:
        for path in written:
            path.unlink(missing_ok=True)
        for name in kept:
            (aside / name).replace(out / name)
        raise
    finally:
        shutil.rmtree(aside, ignore_errors=True)
    return written


def format_summary(summary: dict) -> str:
    """A short human-readable summary of a run."""
    fig = summary["figures"]
    lines = [
        f"scenario {summary['scenario']}, controller {summary['controller']}: "
        f"{summary['outcome']} after {summary['simulated_time_s']:.1f} s simulated "
        f"({summary['wall_time_s']:.2f} s wall)",
    ]
    eps = {k: v for k, v in summary["uncertainty"].items() if v != 1.0}
    if eps:
        lines.append("  uncertainty: " + ", ".join(f"{k}={v:g}" for k, v in eps.items()))
    if "mode_switches" in fig:
        lines.append(
            "  modes: "
            + ", ".join(f"{m['mode']} at {m['t_s']:.1f} s" for m in fig["mode_switches"])
        )
    if "ZDTD_mps" in fig:
        lines.append(
            f"  touchdown at {fig['touchdown_time_s']:.2f} s: ZDTD {fig['ZDTD_mps']:.3f} m/s, "
            f"XTD {fig['XTD_m']:+.3f} m, YTD {fig['YTD_m']:+.3f} m, "
            f"PHITD {fig['PHITD_deg']:+.2f} deg, TTATD {fig['TTATD_deg']:+.2f} deg"
        )
    if "ZDTD_rel_mps" in fig:  # a rolling deck: the touchdown against it
        line = (f"  against the deck: sink {fig['ZDTD_rel_mps']:.3f} m/s, tilt from its normal "
                f"{fig['tilt_from_deck_deg']:.2f} deg (the deck at roll "
                f"{fig['deck_roll_deg']:+.1f}, pitch {fig['deck_pitch_deg']:+.1f} deg)")
        if fig.get("landing_window"):
            hold = fig.get("lull_hold_s")
            line += f"; window: {fig['landing_window']}"
            line += "" if hold is None else f" after a {hold:.1f} s hold"
        lines.append(line)
    if "horizontal_error_max_m" in fig:
        lines += [
            f"  horizontal error in hover   {fig['horizontal_error_max_m'] * 100:8.3f} cm",
            f"  altitude error in hover     {fig['altitude_error_max_m'] * 100:8.3f} cm",
            f"  descent rate                {fig['sink_rate_mean_mps']:8.4f} m/s "
            f"(commanded {fig['sink_rate_commanded_mps']:.3f}, "
            f"error {fig['sink_rate_error_rel'] * 100:.2f} %)",
            f"  overshoot north / east      {fig['overshoot_north_m']:.3f} / "
            f"{fig['overshoot_east_m']:.3f} m",
        ]
    if summary.get("peak_tilt_deg") is not None:
        lines.append(f"  peak tilt {summary['peak_tilt_deg']:.1f} deg")
    est = summary.get("estimation", {})
    if est.get("gate"):
        rej = est["gate"]["rejected"]
        lines.append(
            "  measurements rejected by the innovation gate: "
            + ", ".join(f"{k} {v}" for k, v in rej.items())
        )
    if est.get("errors"):
        e = est["errors"]
        lines.append(
            "  estimate errors (mean / std): "
            + ", ".join(
                f"{k} {e[k]['mean']:+.3f}/{e[k]['std']:.3f}" for k in ("x", "y", "z", "u", "v", "w")
            )
        )
    for name, st in est.get("innovations", {}).items():
        lines.append(
            f"  {name} innovations: mean {st['mean'][0]:+.4f}, std {st['std'][0]:.4f} "
            f"(predicted {st['predicted_std_mean'][0]:.4f}), zero-mean {st['zero_mean']}"
        )
    return "\n".join(lines)
