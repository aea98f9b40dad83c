"""The campaign report: statistics tables, boxplots, histograms and risk curves in HTML.

The campaign report: Table 8-1-style statistics, boxplots (Fig. 8-1), histograms of the
conditions (Figs. F-1/F-5), empirical CDFs with fitted normals (Figs. F-2..F-7), the risk
analysis (Table 8-13, Fig. 8-27), all in one self-contained ``report.html`` (figures embedded)
beside the PNG files and ``stats.csv``.
"""

from __future__ import annotations

import base64
import csv
import html
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from ..core.files import replacing_folder, save_figure, write_text_atomic
from .core import CRITERIA
from .risk import LIMITS, ONE_SIDED, axis_risk, empirical_radius_risk

__all__ = ["write_report", "write_stats_csv", "verdict", "upper_bound"]

LABELS = {
    "PHITD_deg": "PHITD (deg)",
    "TTATD_deg": "TTATD (deg)",
    "XTD_m": "XTD (m)",
    "YTD_m": "YTD (m)",
    "ZDTD_mps": "ZDTD (m/s)",
    # relative to a moving deck (the sea world)
    "PHITD_rel_deg": "PHITD rel. deck (deg)",
    "TTATD_rel_deg": "TTATD rel. deck (deg)",
    "ZDTD_rel_mps": "ZDTD rel. deck (m/s)",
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
    plt.rcParams.update({"font.size": 11, "axes.titlesize": 11, "legend.fontsize": 9})

    # two rows of three panels: a row of five is shrunk to half size in the page
    fig, grid = plt.subplots(2, 3, figsize=(11, 7))
    grid[-1, -1].axis("off")
    axes = grid.ravel()[: len(CRITERIA)]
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
        fig, grid = plt.subplots(2, 3, figsize=(11, 7))
        axes = grid.ravel()[: len(CRITERIA)]
        for ax, key in zip(axes, CRITERIA, strict=True):
            x = np.sort(data[c][key])
            if x.size >= 2:
                ax.step(x, np.arange(1, x.size + 1) / x.size, where="post", label="empirical")
                mu, sd = stats[c][key]["mean"], stats[c][key]["std"]
                xs = np.linspace(x[0] - sd, x[-1] + sd, 200)
                ax.plot(xs, norm.cdf(xs, mu, max(sd, 1e-12)), "--", label="fitted normal")
            ax.set_title(LABELS[key])
            ax.grid(alpha=0.3)
        for ax in grid[:, 0]:
            ax.set_ylabel("cumulative probability")
        grid[-1, -1].axis("off")
        handles, labels = axes[0].get_legend_handles_labels()
        grid[-1, -1].legend(handles, labels, loc="center")
        fig.suptitle(f"{c.upper()}: empirical CDFs with fitted normals (Figs. F-2..F-7)")
        fig.tight_layout()
        name = f"ecdf_{c}.png"
        save_figure(fig, out / name)
        figs.append((name, f"{c.upper()}: empirical CDFs and fitted normals (Figs. F-2..F-7)"))

    from .risk import radius_at_risk

    limit = LIMITS["XTD_m"]
    fits_by = {c: [(stats[c][k]["mean"], stats[c][k]["std"]) for k in ("XTD_m", "YTD_m")
                   if k in stats[c]] for c in controllers}  # fmt: skip
    fits_all = [f for c in controllers for f in fits_by[c]]
    # the axis spans the curves (to a risk of 1e-12, or the widest touchdown), not a fixed
    # metre: the radius at 1e-6 is a few centimetres where the limit is 0.52 m
    reach = [radius_at_risk(fits_all, 1e-12)] if fits_all else []
    reach += [float(np.max(np.hypot(d["XTD_m"], d["YTD_m"]))) for d in data.values()
              if d["XTD_m"].size]  # fmt: skip
    r_max = min(1.3 * max(reach), 1.2 * limit) if reach else 1.2 * limit
    radius = np.linspace(0.0, r_max, 301)
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    for i, c in enumerate(controllers):
        if not fits_by[c]:
            continue
        risk = np.maximum(axis_risk(radius, fits_by[c]), 1e-30)
        ax.semilogy(radius, risk, color=f"C{i}", label=f"{c.upper()}, fitted normals")
        emp = empirical_radius_risk(data[c]["XTD_m"], data[c]["YTD_m"], radius)
        ax.semilogy(radius, np.where(emp > 0, emp, np.nan), ":", color=f"C{i}",
                    label=f"{c.upper()}, observed")  # fmt: skip
    ax.axhline(1e-6, color="k", lw=0.8, label="risk 1e-6")
    title = "Risk of landing outside the area (Fig. 8-27)"
    if fits_all:
        r6 = radius_at_risk(fits_all, 1e-6)
        ax.axvline(r6, color="tab:red", lw=0.8, label=f"R at 1e-6 = {r6:.3f} m")
    if limit <= r_max:
        ax.axvline(limit, color="k", ls="--", lw=1.0, label=f"limit {limit:g} m (Section 8-6)")
    else:
        title += f"\nthe {limit:g} m limit (Section 8-6) lies beyond the right edge"
    ax.set_title(title)
    ax.set_xlim(0.0, r_max)
    ax.set_ylim(1e-12, 1.5)
    ax.set_xlabel("landing-area radius (m)")
    ax.set_ylabel("probability of landing outside")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper right")
    fig.tight_layout()
    save_figure(fig, out / "risk_radius.png")
    figs.append(("risk_radius.png", "Risk against landing-area radius (Fig. 8-27)"))
    return figs


def _fmt(v: Any, exp: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if exp:
        return "0" if v == 0 else f"{v:.2e}"
    return f"{v:.4f}"


#: the row titles of the report's tables
ROW_TITLES = {
    "mean": "mean",
    "std": "standard deviation",
    "p_exceed_fit": "probability of exceeding the limit, fitted normal (Table 8-13)",
    "p_exceed_empirical": "observed: runs over the limit, with the one-sided 95 % upper bound",
}


def upper_bound(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound of a rate observed ``k`` times in ``n``: an
    observed 0 of 100 is not a probability of 0 but one below 3.0e-2 at 95 %."""
    from scipy.stats import beta

    if n == 0:
        return 1.0
    return 1.0 if k >= n else float(beta.ppf(confidence, k + 1, n - k))


def _observed(st: dict[str, Any], key: str) -> str:
    p, n = st.get(key, {}).get("p_exceed_empirical"), st.get("touched_down", 0)
    if p is None or not n:
        return "-"
    k = int(round(p * n))
    return f"{k} of {n} (&lt; {upper_bound(k, n):.1e})"


def _table(stats: dict[str, Any], labels: tuple[str, ...], exp: bool = False) -> str:
    # the thesis's criteria, and those relative to a moving deck when the campaign has them
    keys = [*CRITERIA, *(k for k in LABELS if k not in CRITERIA
                         and any(k in st for st in stats.values()))]  # fmt: skip
    head = "".join(f"<th>{LABELS[k]}</th>" for k in keys)
    rows = []
    for label in labels:
        title = html.escape(ROW_TITLES.get(label, label))
        rows.append(f'<tr><th colspan="{len(keys) + 1}" class="sub">{title}</th></tr>')
        for c, st in stats.items():
            if label == "p_exceed_empirical":
                cells = "".join(f"<td>{_observed(st, k)}</td>" for k in keys)
            else:
                cells = "".join(f"<td>{_fmt(st.get(k, {}).get(label), exp)}</td>" for k in keys)
            rows.append(f"<tr><th>{c.upper()}</th>{cells}</tr>")
    return f"<table><tr><th></th>{head}</tr>{''.join(rows)}</table>"


def verdict(stats: dict[str, Any]) -> list[str]:
    """One line per controller: how many missions landed safely, how many vehicles were
    lost (with the upper 95 % bound of the loss rate) and the combined risk to quote."""
    lines = []
    for c, st in stats.items():
        n = st["samples"]
        ok = st["outcomes"].get("landed", 0)
        lo, hi = st["success_ci95"]
        line = f"{c.upper()}: {ok} of {n} missions landed ({100 * ok / n:.1f} %, 95 % interval "
        line += f"{100 * lo:.1f}..{100 * hi:.1f} %)"
        if "loss" in st:
            ls, us = st["loss"], st["unsafe"]
            line += (f"; {ls['count']} vehicles lost (rate below {ls['ci95'][1]:.1e} at 95 %); "
                     f"probability of no safe landing, upper 95 %: "
                     f"{_fmt(us['combined_upper95'], True)}")  # fmt: skip
        lines.append(line)
    return lines


def write_report(
    runs: pa.Table, stats: dict[str, Any], out: Path, meta: dict[str, Any] | None = None
) -> Path:
    """Write the figures, ``stats.csv`` and ``report.html`` into ``out``; returns the HTML path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_stats_csv(stats, out / "stats.csv")
    images = []
    # a failed write keeps the old set; a file of the user's in it (not a PNG) is kept
    with replacing_folder(out / "figures", owns=lambda name: name.endswith(".png")) as fig_dir:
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
        f"{'' if k in ONE_SIDED else '|'}{LABELS[k]}{'' if k in ONE_SIDED else '|'} > {v:g}"
        for k, v in LIMITS.items()
        if k in CRITERIA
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
p.verdict {{ font-size: 1.1em; background: #f3f7ee; padding: 0.6em 1em; }}
img {{ max-width: 100%; }} figure {{ margin: 1.5em 0; }}
</style></head><body>
<h1>Monte-Carlo campaign</h1>
<p class="verdict">{"<br>".join(html.escape(v) for v in verdict(stats))}</p>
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
<p>Probability of exceeding {html.escape(limits)}: from the fitted normal, and observed
over the runs that touched down, with the one-sided 95 % upper bound (Clopper-Pearson) that an
observed count supports: 0 of 100 is a rate below 3.0e-2, not 0.</p>
{_table(stats, ("p_exceed_fit", "p_exceed_empirical"), exp=True)}
<h2>Figures</h2>
{"".join(images)}
</body></html>
"""
    path = out / "report.html"
    write_text_atomic(path, page)
    return path
