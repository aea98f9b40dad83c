"""Reproduce the Monte-Carlo tables of chapter 8 and set them beside the thesis's numbers.

Runs (each a `buoyland montecarlo` campaign, resumable: rerun to complete an interrupted one):

* Table 8-1: 200 samples, perfect state knowledge, no uncertainty, LIN/BKS/IBKS;
* Table 8-2: the same with mass epsilon 1.25;
* Table 8-4: motor torque constant epsilon 1.2;
* Table 8-5: motor time constant epsilon 1.3;
* Table 8-7 and 8-13: 1000 samples, estimators in the loop, BKS/IBKS.

Writes ``OUT/<table>/`` campaigns (runs.parquet, report.html) and ``OUT/chapter8.md``, the
side-by-side table that docs/results.md quotes. Run on demand (tens of minutes on 2 cores):

    python benchmarks/reproduce_chapter8.py [--out buoyland-out/chapter8] [--workers 2]
        [--only 8-1 8-7] [--samples-scale 1.0]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from buoyland.campaign import CampaignSpec, campaign_statistics, run_campaign
from buoyland.campaign.core import CRITERIA
from buoyland.campaign.report import write_report

# thesis values: controller -> (means, stds) in CRITERIA order
THESIS = {
    "8-1": {
        "lin": ((-0.0324, -0.0219, -0.0012, 0.0021, 0.5070),
                (0.7822, 0.7087, 0.0483, 0.0527, 0.0841)),
        "bks": ((-0.0296, -0.0201, -0.0012, 0.0020, 0.5063),
                (0.7847, 0.7090, 0.0457, 0.0502, 0.0839)),
        "ibks": ((-0.0347, -0.0213, -0.0013, 0.0025, 0.5105),
                 (0.8336, 0.7529, 0.0498, 0.0547, 0.0851)),
    },
    "8-2": {
        "lin": ((0.0315, 0.0626, 0.0042, -0.0021, 1.0126),
                (1.3992, 1.2279, 0.0834, 0.0948, 0.1323)),
        "bks": ((0.0323, 0.0628, 0.0042, -0.0021, 1.0102),
                (1.3832, 1.2199, 0.0814, 0.0920, 0.1322)),
        "ibks": ((0.0201, 0.0310, 0.0023, -0.0012, 0.5153),
                 (0.9162, 0.8159, 0.0536, 0.0603, 0.0916)),
    },
    "8-4": {
        "lin": ((0.0959, -0.0170, -0.0014, -0.0072, 1.1285),
                (1.3978, 1.4272, 0.0970, 0.0943, 0.1147)),
        "bks": ((0.0947, -0.0194, -0.0016, -0.0066, 1.1257),
                (1.3813, 1.4146, 0.0957, 0.0932, 0.1154)),
        "ibks": ((0.0677, -0.0179, -0.0011, -0.0044, 0.5211),
                 (0.8913, 0.9171, 0.0602, 0.0584, 0.0801)),
    },
    "8-5": {
        "lin": ((-0.1074, 0.1344, 0.0082, 0.0074, 0.8332),
                (1.2008, 1.2704, 0.0840, 0.0804, 0.1190)),
        "bks": ((-0.1076, 0.1335, 0.0084, 0.0070, 0.8311),
                (1.1869, 1.2553, 0.0811, 0.0771, 0.1189)),
        "ibks": ((-0.0954, 0.0949, 0.0062, 0.0062, 0.5021),
                 (0.9015, 0.9592, 0.0630, 0.0592, 0.0924)),
    },
    "8-7": {
        "bks": ((-0.1409, -0.0950, 0.0409, -0.0443, 0.7705),
                (2.0923, 1.8025, 0.0550, 0.0847, 0.2563)),
        "ibks": ((-0.1660, 0.0085, 0.0064, -0.0849, 0.7009),
                 (1.9672, 1.8131, 0.0579, 0.0914, 0.2493)),
    },
}  # fmt: skip
#: Table 8-13, risk from the fitted normals
THESIS_RISK = {
    "bks": (1.8534e-6, 3.0203e-8, 1.0101e-24, 9.7684e-9, 8.0484e-7),
    "ibks": (4.0663e-7, 3.4808e-8, 4.8824e-20, 9.5568e-7, 9.3917e-8),
}
CAMPAIGNS = {
    "8-1": dict(samples=200, controllers=("lin", "bks", "ibks"), estimator="perfect"),
    "8-2": dict(samples=200, controllers=("lin", "bks", "ibks"), estimator="perfect",
                uncertainty={"mass": 1.25}),
    "8-4": dict(samples=200, controllers=("lin", "bks", "ibks"), estimator="perfect",
                uncertainty={"motor_torque_constant": 1.2}),
    "8-5": dict(samples=200, controllers=("lin", "bks", "ibks"), estimator="perfect",
                uncertainty={"motor_time_constant": 1.3}),
    "8-7": dict(samples=1000, controllers=("bks", "ibks"), estimator="ekf"),
}  # fmt: skip
SHORT = ("PHITD", "TTATD", "XTD", "YTD", "ZDTD")


def _cell(ours: float, theirs: float) -> str:
    return f"{ours:.4f} ({theirs:.4f})" if math.isfinite(ours) else f"- ({theirs:.4f})"


def markdown(results: dict[str, dict]) -> str:
    lines = ["Each cell: buoyland (thesis). Means and standard deviations over the runs that",
             "touched down; outcomes count every run.", ""]  # fmt: skip
    for table, stats in results.items():
        camp = CAMPAIGNS[table]
        unc = ", ".join(f"{k} {v}" for k, v in camp.get("uncertainty", {}).items()) or "none"
        lines += [f"### Table {table}: {camp['samples']} samples, {camp['estimator']}, "
                  f"uncertainty {unc}", "",
                  "| | | " + " | ".join(SHORT) + " | landed | outcomes |",
                  "|---|---|" + "---|" * (len(SHORT) + 2)]  # fmt: skip
        for c, st in stats.items():
            ref = THESIS[table].get(c)
            for j, label in enumerate(("mean", "std")):
                cells = [
                    _cell(st.get(k, {}).get(label, math.nan), ref[j][i]) if ref else "-"
                    for i, k in enumerate(CRITERIA)
                ]
                tail = (f"{st['success_rate'] * 100:.1f} % | {st['outcomes']}" if j == 0
                        else " | ")  # fmt: skip
                lines.append(f"| {c.upper()} | {label} | " + " | ".join(cells) + f" | {tail} |")
        if table == "8-7":
            lines += ["", "### Table 8-13: risk (fitted normal), buoyland (thesis)", "",
                      "| | " + " | ".join(SHORT) + " | radius at 1e-6 |",
                      "|---|" + "---|" * (len(SHORT) + 1)]  # fmt: skip
            for c, st in stats.items():
                cells = [
                    f"{st.get(k, {}).get('p_exceed_fit', math.nan):.2e} ({THESIS_RISK[c][i]:.2e})"
                    for i, k in enumerate(CRITERIA)
                ]
                lines.append(
                    f"| {c.upper()} | " + " | ".join(cells) + f" | {st['radius_at_1e-6_m']:.3f} m |"
                )
        lines += ["", f"Losses and the combined risk (Table {table})", "",
                  "| | lost (kinds) | loss rate 95 % interval | P_any (fitted) | "
                  "combined | combined, upper 95 % | peak tilt max (deg) |",
                  "|---|---|---|---|---|---|---|"]  # fmt: skip
        for c, st in stats.items():
            ls, us = st["loss"], st["unsafe"]
            kinds = ", ".join(f"{k} {v}" for k, v in ls["by_kind"].items() if v) or "-"
            lo, hi = ls["ci95"]
            lines.append(
                f"| {c.upper()} | {ls['count']} ({kinds}) | {lo:.1e}..{hi:.1e}"
                f" | {_p(us['fitted_exceedance_any'])} | {_p(us['combined'])} | "
                f"{_p(us['combined_upper95'])} | {st['peak_tilt_deg']['max']:.1f} |"
            )
        lines.append("")
    return "\n".join(lines)


def _p(v: float | None) -> str:
    return "-" if v is None else f"{v:.2e}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("buoyland-out/chapter8"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", nargs="*", choices=list(CAMPAIGNS), default=list(CAMPAIGNS))
    ap.add_argument("--samples-scale", type=float, default=1.0,
                    help="scale the sample counts (a quick look: 0.1)")  # fmt: skip
    args = ap.parse_args()
    results = {}
    for table in args.only:
        camp = dict(CAMPAIGNS[table])
        camp["samples"] = max(2, int(round(camp["samples"] * args.samples_scale)))
        spec = CampaignSpec(seed=8, chunk_size=50, **camp)
        out = args.out / f"table{table}"
        t0 = time.perf_counter()
        runs = run_campaign(
            spec, out, workers=args.workers, resume=(out / "campaign.json").exists()
        )
        stats = campaign_statistics(runs)
        wall = time.perf_counter() - t0
        write_report(runs, stats, out, {"table": table, "wall time (s)": f"{wall:.1f}",
                                        **{k: str(v) for k, v in camp.items()}})  # fmt: skip
        (out / "stats.json").write_text(json.dumps(stats, indent=2))
        results[table] = stats
        print(
            f"Table {table}: {spec.samples} samples x {len(spec.controllers)} in {wall:.0f} s",
            flush=True,
        )
    md = markdown(results)
    (args.out / "chapter8.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
