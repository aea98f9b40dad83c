"""The campaign report: Table 8-1-style statistics, boxplots (Fig. 8-1), histograms of the
conditions (Figs. F-1/F-5), empirical CDFs with fitted normals (Figs. F-2..F-7), the risk
analysis (Table 8-13, Fig. 8-27), all in one self-contained ``report.html`` (figures embedded)
beside the PNG files and ``stats.csv``."""

from __future__ import annotations

import base64
import csv
import html
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from .._files import replacing_folder, save_figure, write_text_atomic
from .core import CRITERIA
from .risk import LIMITS, axis_risk, empirical_radius_risk

__all__ = ["write_report", "write_stats_csv"]

LABELS = {
    "PHITD_deg": "PHITD (deg)",
    "TTATD_deg": "TTATD (deg)",
    "XTD_m": "XTD (m)",
    "YTD_m": "YTD (m)",
    "ZDTD_mps": "ZDTD (m/s)",
}
CONDITION_COLUMNS = (
    ("x0_m", "initial North offset (m)"),
    ("y0_m", "initial East offset (m)"),
    ("h0_m", "initial altitude (m)"),
    ("wind_mps", "wind speed (m/s)"),
    ("wind_dir_deg", "wind direction (deg)"),
    ("temperature_c", "MSL temperature (C)"),
    ("wave0_amp_m", "heave amplitude 1 (m)"),
    ("wave0_period_s", "heave period 1 (s)"),
    ("wave0_phase_deg", "heave phase 1 (deg)"),
)


def write_stats_csv(stats: dict[str, Any], path: Path) -> None:
    """Mean, std and fitted exceedance of each criterion per controller (Tables 8-1, 8-13)."""

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["controller", "statistic", *CRITERIA])
            for c, st in stats.items():
                for label in ("mean", "std", "p_exceed_fit", "p_exceed_empirical"):
                    w.writerow([c, label, *(st.get(k, {}).get(label, "") for k in CRITERIA)])

    write_text_atomic(path, writer=write)


def _landed(runs: pa.Table, controller: str) -> dict[str, np.ndarray]:
    rows = [r for r in runs.to_pylist() if r["controller"] == controller]
    ok = [r for r in rows if np.isfinite(r["ZDTD_mps"])]
    return {k: np.array([r[k] for r in ok]) for k in CRITERIA}


def _figures(runs: pa.Table, stats: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.stats import norm

    controllers = list(stats)
    data = {c: _landed(runs, c) for c in controllers}
    figs: list[tuple[str, str]] = []

    fig, axes = plt.subplots(1, len(CRITERIA), figsize=(3.0 * len(CRITERIA), 3.6))
    for ax, key in zip(axes, CRITERIA, strict=True):
        vals = [data[c][key] for c in controllers]
        if any(v.size for v in vals):
            ax.boxplot([v if v.size else [np.nan] for v in vals])
            ax.set_xticks(range(1, len(controllers) + 1), [c.upper() for c in controllers])
        ax.set_title(LABELS[key])
        ax.grid(alpha=0.3)
    fig.suptitle("Touchdown criteria (Fig. 8-1)")
    fig.tight_layout()
    save_figure(fig, out / "boxplots.png")
    figs.append(("boxplots.png", "Boxplots of the touchdown criteria per controller (Fig. 8-1)"))

    first = [r for r in runs.to_pylist() if r["controller"] == controllers[0]]
    fig, axes = plt.subplots(3, 3, figsize=(10, 8))
    for ax, (col, label) in zip(axes.ravel(), CONDITION_COLUMNS, strict=True):
        ax.hist([r[col] for r in first], bins=20, color="tab:blue", alpha=0.8)
        ax.set_title(label, fontsize=9)
    fig.suptitle(f"Sampled conditions, {len(first)} samples (Figs. F-1/F-5)")
    fig.tight_layout()
    save_figure(fig, out / "conditions.png")
    figs.append(("conditions.png", "Histograms of the sampled conditions (Figs. F-1, F-5)"))

    for c in controllers:
        fig, axes = plt.subplots(1, len(CRITERIA), figsize=(3.0 * len(CRITERIA), 3.2))
        for ax, key in zip(axes, CRITERIA, strict=True):
            x = np.sort(data[c][key])
            if x.size >= 2:
                ax.step(x, np.arange(1, x.size + 1) / x.size, where="post", label="empirical")
                mu, sd = stats[c][key]["mean"], stats[c][key]["std"]
                grid = np.linspace(x[0] - sd, x[-1] + sd, 200)
                ax.plot(grid, norm.cdf(grid, mu, max(sd, 1e-12)), "--", label="fitted normal")
            ax.set_title(LABELS[key])
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("cumulative probability")
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{c.upper()}: empirical CDFs with fitted normals (Figs. F-2..F-7)")
        fig.tight_layout()
        name = f"ecdf_{c}.png"
        save_figure(fig, out / name)
        figs.append((name, f"{c.upper()}: empirical CDFs and fitted normals (Figs. F-2..F-7)"))

    radius = np.linspace(0.0, 1.0, 201)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    fits_all = []
    for c in controllers:
        fits = [(stats[c][k]["mean"], stats[c][k]["std"]) for k in ("XTD_m", "YTD_m")
                if k in stats[c]]  # fmt: skip
        if not fits:
            continue
        fits_all += fits
        ax.semilogy(radius, np.maximum(axis_risk(radius, fits), 1e-30), label=f"{c.upper()} fit")
        emp = empirical_radius_risk(data[c]["XTD_m"], data[c]["YTD_m"], radius)
        ax.semilogy(radius, np.where(emp > 0, emp, np.nan), ":", label=f"{c.upper()} observed")
    ax.axhline(1e-6, color="k", lw=0.8)
    if fits_all:
        from .risk import radius_at_risk

        r6 = radius_at_risk(fits_all, 1e-6)
        ax.axvline(r6, color="tab:red", lw=0.8)
        ax.set_title(f"Risk of landing outside the area; 1e-6 at R = {r6:.3f} m (Fig. 8-27)")
    ax.set_ylim(1e-12, 1.5)
    ax.set_xlabel("landing-area radius (m)")
    ax.set_ylabel("probability")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "risk_radius.png")
    figs.append(("risk_radius.png", "Risk against landing-area radius (Fig. 8-27)"))
    return figs


def _fmt(v: Any, exp: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.4e}" if exp else f"{v:.4f}"


def _table(stats: dict[str, Any], labels: tuple[str, ...], exp: bool = False) -> str:
    head = "".join(f"<th>{LABELS[k]}</th>" for k in CRITERIA)
    rows = []
    for label in labels:
        rows.append(f'<tr><th colspan="{len(CRITERIA) + 1}" class="sub">{label}</th></tr>')
        for c, st in stats.items():
            cells = "".join(f"<td>{_fmt(st.get(k, {}).get(label), exp)}</td>" for k in CRITERIA)
            rows.append(f"<tr><th>{c.upper()}</th>{cells}</tr>")
    return f"<table><tr><th></th>{head}</tr>{''.join(rows)}</table>"


def write_report(
    runs: pa.Table, stats: dict[str, Any], out: Path, meta: dict[str, Any] | None = None
) -> Path:
    """Write the figures, ``stats.csv`` and ``report.html`` into ``out``; returns the HTML path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_stats_csv(stats, out / "stats.csv")
    images = []
    with replacing_folder(out / "figures") as fig_dir:  # a failed write keeps the old set
        for name, caption in _figures(runs, stats, fig_dir):
            b64 = base64.b64encode((fig_dir / name).read_bytes()).decode()
            images.append(
                f'<figure><img src="data:image/png;base64,{b64}" alt="{html.escape(caption)}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    meta = meta or {}
    outcome_rows = []
    for c, st in stats.items():
        lo, hi = st["success_ci95"]
        outs = ", ".join(f"{k}: {v}" for k, v in sorted(st["outcomes"].items()))
        outcome_rows.append(
            f"<tr><th>{c.upper()}</th><td>{st['samples']}</td>"
            f"<td>{st['success_rate'] * 100:.1f} % ({lo * 100:.1f}..{hi * 100:.1f} %)</td>"
            f"<td>{html.escape(outs)}</td><td>{_fmt(st.get('radius_at_1e-6_m'))}</td></tr>"
        )
    loss_rows = []
    for c, st in stats.items():
        if "loss" not in st:
            continue
        ls, us = st["loss"], st["unsafe"]
        kinds = ", ".join(f"{k}: {v}" for k, v in ls["by_kind"].items() if v) or "none"
        llo, lhi = ls["ci95"]
        loss_rows.append(
            f"<tr><th>{c.upper()}</th><td>{ls['count']} of {st['samples']} ({html.escape(kinds)})"
            f"</td><td>{ls['rate']:.2e} ({llo:.1e}..{lhi:.1e})</td>"
            f"<td>{_fmt(us['fitted_exceedance_any'], True)}</td><td>{us['observed']:.2e}</td>"
            f"<td>{_fmt(us['combined'], True)}</td><td>{_fmt(us['combined_upper95'], True)}</td>"
            f"<td>{_fmt(st.get('peak_tilt_deg', {}).get('max'))}</td></tr>"
        )
    limits = ", ".join(
        f"{'|' if k != 'ZDTD_mps' else ''}{LABELS[k]}{'|' if k != 'ZDTD_mps' else ''} > {v:g}"
        for k, v in LIMITS.items()
    )
    meta_rows = "".join(
        f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
        for k, v in meta.items()
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>buoyland Monte-Carlo report</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
th, td {{ border: 1px solid #bbb; padding: 3px 8px; text-align: right; }}
th.sub {{ text-align: left; background: #eee; }}
img {{ max-width: 100%; }} figure {{ margin: 1.5em 0; }}
</style></head><body>
<h1>Monte-Carlo campaign</h1>
<table>{meta_rows}</table>
<h2>Outcomes</h2>
<table><tr><th></th><th>samples</th><th>landed (95 % interval)</th><th>outcomes</th>
<th>radius at 1e-6 (m)</th></tr>{"".join(outcome_rows)}</table>
<h2>Vehicles lost and the combined risk</h2>
<p>The fitted normals of Table 8-13 describe the runs that touched down; a vehicle lost
(flip, divergence, sea, still flying at the end) is counted here. Combined: the probability
that a mission does not end in a safe landing, P_loss + (1 - P_loss) P_any, with P_any the
probability that any fitted criterion exceeds its limit; "upper 95 %" uses the upper bound of
the loss rate, the figure a safety case can quote.</p>
<table><tr><th></th><th>lost</th><th>loss rate (95 % interval)</th>
<th>P_any (fitted)</th><th>not landed safely (observed)</th><th>combined</th>
<th>combined, upper 95 %</th><th>peak tilt (deg)</th></tr>{"".join(loss_rows)}</table>
<h2>Touchdown criteria (Tables 8-1..8-12)</h2>
<p>Mean and standard deviation over the runs that touched down.</p>
{_table(stats, ("mean", "std"))}
<h2>Risk analysis (Section 8-6, Table 8-13)</h2>
<p>Probability of exceeding {html.escape(limits)}: from the fitted normal and observed.</p>
{_table(stats, ("p_exceed_fit", "p_exceed_empirical"), exp=True)}
<h2>Figures</h2>
{"".join(images)}
</body></html>
"""
    path = out / "report.html"
    write_text_atomic(path, page)
    return path
