"""The operability envelope: the probability of a safe landing over the sea states.

What ship-helicopter operators draw as a SHOL chart (ship-helicopter operating limits), for a
buoy: ``buoyland envelope`` flies a sea-world campaign at each Beaufort level, per
controller, and gives the probability of a safe landing with its Wilson 95 % interval, the
highest level up to which it stays at or above the target (99 %), and the mean wait for a
touchdown window.

A landing is **safe** (:func:`safe_landings`) when the vehicle is not lost and did not tip
(over the Section 8-6 attitude limit), tip over, bounce or slide off, its sink rate relative
to the deck is under :data:`SAFE_SINK` m/s, its tilt from the deck's normal under
:data:`SAFE_TILT` deg, and it is inside the landing area (the Section 8-6 outcomes).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .core import LOSS_KINDS, wilson

__all__ = ["SAFE_SINK", "SAFE_TILT", "TARGET", "safe_landings", "envelope_table",
           "operable_limit", "landing_summary", "wilson"]  # fmt: skip

#: a safe landing's largest relative sink rate (m/s) and tilt from the deck's normal (deg)
SAFE_SINK, SAFE_TILT = 1.0, 10.0
#: the probability of a safe landing a sea state must keep to be inside the envelope
TARGET = 0.99


def safe_landings(runs: Any) -> np.ndarray:
    """Whether each row of a campaign's runs table (pandas) is a safe landing (module
    docstring). The deck-relative columns are used where the deck moves, the thesis's
    otherwise."""
    landed = (runs["outcome"] == "landed").to_numpy()
    sink_col = "ZDTD_rel_mps" if "ZDTD_rel_mps" in runs else "ZDTD_mps"
    sink = runs[sink_col].to_numpy(float)
    if "tilt_from_deck_deg" in runs:
        tilt = runs["tilt_from_deck_deg"].to_numpy(float)
    else:
        tilt = np.hypot(runs["PHITD_deg"].to_numpy(float), runs["TTATD_deg"].to_numpy(float))
    with np.errstate(invalid="ignore"):
        return landed & (sink < SAFE_SINK) & (tilt < SAFE_TILT)


def _waits(runs: Any) -> np.ndarray:
    """Each mission's wait for its window (s): the hold for the lull plus the hold at the
    gate (where there is one), of the missions that held."""
    if "lull_hold_s" not in runs:
        return np.zeros(0)
    wait = runs["lull_hold_s"].to_numpy(float)
    if "gate_hold_s" in runs:
        wait = wait + np.nan_to_num(runs["gate_hold_s"].to_numpy(float))
    return wait[np.isfinite(wait)]


def landing_summary(runs: Any) -> dict[str, Any]:
    """The sea-landing figures of one controller's runs (pandas): missions, losses (the
    campaign's kinds: flipped, diverged, sea, timed out, slid off) and contact outcomes,
    forced landings, the counts over 0.8 and 1.0 m/s of relative sink and over 10 deg of
    tilt from the deck's normal, the safe landings, their means and the mean wait for a
    window (s; None without a window rule)."""
    n = len(runs)
    sink = runs["ZDTD_rel_mps"].to_numpy(float)
    tilt = runs["tilt_from_deck_deg"].to_numpy(float)
    status = runs["status"].astype(str)
    waited = _waits(runs)
    with np.errstate(invalid="ignore"):
        return {
            "missions": n, "lost": int(status.isin(list(LOSS_KINDS)).sum()),
            "tipped_over": int((status == "tipped over").sum()),
            "bounced": int((status == "bounced").sum()),
            "slid_off": int((status == "slid off").sum()),
            "forced": int(runs["landing_forced"].sum()),
            "sink_over_0.8": int((sink > 0.8).sum()), "sink_over_1.0": int((sink > 1.0).sum()),
            "tilt_over_10": int((tilt > 10.0).sum()), "safe": int(safe_landings(runs).sum()),
            "sink_mean": float(np.nanmean(sink)), "tilt_mean": float(np.nanmean(tilt)),
            "mean_wait_s": float(waited.mean()) if waited.size else None,
        }  # fmt: skip


def envelope_table(campaigns: dict[int, Any]) -> list[dict[str, Any]]:
    """One row per Beaufort level and controller of ``campaigns`` (level -> runs table,
    pandas): missions, safe landings, their probability and interval, the mean wait for a
    window (s) and the outcomes."""
    rows = []
    for level in sorted(campaigns):
        runs = campaigns[level]
        for ctrl, g in runs.groupby("controller", sort=False):
            n = len(g)
            k = int(safe_landings(g).sum())
            lo, hi = wilson(k, n)
            waited = _waits(g)
            rows.append({
                "beaufort": level, "controller": str(ctrl), "missions": n, "safe": k,
                "p_safe": k / n, "p_safe_ci95": [lo, hi],
                "mean_wait_s": float(waited.mean()) if waited.size else None,
                "outcomes": {str(o): int(c) for o, c in g["outcome"].value_counts().items()},
            })  # fmt: skip
    return rows


def operable_limit(rows: list[dict[str, Any]], controller: str, target: float = TARGET,
                   key: str = "p_safe") -> int | None:  # fmt: skip
    """The highest Beaufort level up to which ``controller``'s probability of a safe landing
    (``key``: the estimate, or ``"lower"`` for its interval's lower bound) stays at or above
    ``target`` at every level flown; None if the lowest level already falls short."""
    limit = None
    for r in sorted((r for r in rows if r["controller"] == controller),
                    key=lambda r: r["beaufort"]):  # fmt: skip
        p = r["p_safe_ci95"][0] if key == "lower" else r["p_safe"]
        if not p >= target or math.isnan(p):
            break
        limit = r["beaufort"]
    return limit


def run_envelope(
    levels: tuple[int, ...], controllers: tuple[str, ...], samples: int, out: Any,
    base: Any = None, estimator: str = "ekf", seed: int = 0, workers: int = 1,
    progress: Any = None, resume: bool = False,
) -> dict[int, Any]:  # fmt: skip
    """Fly the sea-world campaign of each Beaufort level of ``levels`` into
    ``out/beaufort-L`` (each an ordinary campaign folder, resumable with ``resume``), and
    return level -> its runs table (pandas). ``progress`` is called with (missions ended,
    missions in all) over the whole envelope."""
    from pathlib import Path

    from .core import run_campaign
    from .definition import CampaignSpec

    out = Path(out)
    per_level = samples * len(controllers)
    total = per_level * len(levels)
    campaigns = {}
    for i, level in enumerate(levels):
        spec = CampaignSpec(samples=samples, controllers=tuple(controllers), estimator=estimator,
                            seed=seed, sea_state=level, world="sea")  # fmt: skip

        def report(done: int, _all: int, before: int = i * per_level) -> None:
            if progress is not None:
                progress(before + done, total)

        folder = out / f"beaufort-{level}"
        keep = resume and (folder / "campaign.json").exists()
        runs = run_campaign(spec, folder, base, workers=workers, resume=keep, progress=report)
        campaigns[level] = runs.to_pandas()
    return campaigns


def envelope_figure(rows: list[dict[str, Any]], path: Any, target: float = TARGET) -> None:
    """The chart: the probability of a safe landing per Beaufort level and controller with
    its 95 % interval and the target line, and the mean wait for a window below it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    fig, (ax, aw) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True,
                                 gridspec_kw={"height_ratios": [2, 1]})  # fmt: skip
    width = 0.8 / max(len(ctrls), 1)
    for j, c in enumerate(ctrls):
        rs = [r for r in rows if r["controller"] == c]
        x = np.array([r["beaufort"] for r in rs]) + (j - (len(ctrls) - 1) / 2) * width
        p = np.array([r["p_safe"] for r in rs])
        lo = p - np.array([r["p_safe_ci95"][0] for r in rs])
        hi = np.array([r["p_safe_ci95"][1] for r in rs]) - p
        ax.errorbar(x, 100 * p, yerr=100 * np.vstack([lo, hi]), fmt="o-", capsize=3,
                    label=c.upper())  # fmt: skip
        wait = [np.nan if r["mean_wait_s"] is None else r["mean_wait_s"] for r in rs]
        aw.bar(x, wait, width=width, label=c.upper())
    ax.axhline(100 * target, color="k", ls="--", lw=0.8, label=f"{100 * target:g} %")
    ax.set_ylabel("safe landings (%), 95 % interval")
    ax.set_title("Operability envelope: sea world, estimators in the loop")
    ax.legend(loc="lower left")
    ax.grid(alpha=0.3)
    aw.set_ylabel("mean wait for a\nwindow (s)")
    aw.set_xlabel("Beaufort level")
    aw.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def envelope_html(rows: list[dict[str, Any]], limits: dict[str, Any], png_b64: str,
                  meta: dict[str, Any]) -> str:  # fmt: skip
    """The envelope's section of report.html (a whole page)."""
    import html

    head = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                   for k, v in meta.items())  # fmt: skip
    body = "".join(
        f"<tr><td>{r['beaufort']}</td><td>{r['controller'].upper()}</td><td>{r['missions']}</td>"
        f"<td>{r['safe']}</td><td>{100 * r['p_safe']:.1f} ({100 * r['p_safe_ci95'][0]:.1f}.."
        f"{100 * r['p_safe_ci95'][1]:.1f})</td><td>"
        f"{'-' if r['mean_wait_s'] is None else format(r['mean_wait_s'], '.1f')}</td>"
        f"<td><a href='beaufort-{r['beaufort']}/report.html'>campaign</a></td></tr>"
        for r in rows
    )
    lim = "".join(
        f"<li>{html.escape(c.upper())}: at or above {100 * TARGET:g} % up to Beaufort "
        f"{v['estimate'] if v['estimate'] is not None else 'none'} (estimate); its 95 % "
        f"interval's lower bound up to {v['lower'] if v['lower'] is not None else 'none'}</li>"
        for c, v in limits.items()
    )
    return (
        "<!doctype html><meta charset='utf-8'><title>buoyland envelope</title>"
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}"
        "td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}</style>"
        "<h1>Operability envelope</h1><table>" + head + "</table>"
        "<h2>Safe landings by sea state</h2>"
        f"<p>A safe landing: not lost, not tipped, bounced or slid, relative sink under "
        f"{SAFE_SINK:g} m/s, tilt from the deck's normal under {SAFE_TILT:g} deg, inside the "
        "landing area.</p>"
        f"<img src='data:image/png;base64,{png_b64}' style='max-width:100%'>"
        f"<ul>{lim}</ul><table><tr><th>Beaufort</th><th>controller</th><th>missions</th>"
        "<th>safe</th><th>safe % (95 %)</th><th>mean wait (s)</th><th></th></tr>"
        + body + "</table>"
    )
