"""The "no vehicle lost" campaigns of issue 12, with the estimators in the loop (seed 8):

* 2000 samples of Section 8-1 for each of LIN, BKS and IBKS;
* 500 samples each with mass 1.25, motor torque constant 1.2 and motor time constant 1.3,
  for BKS and IBKS.

Each is a resumable campaign under ``OUT/<name>/`` (rerun to complete an interrupted one).
Prints, per campaign and controller: losses by kind with the 95 % interval of the loss rate,
the peak tilt over the campaign (largest and 99th percentile), the observed share of
missions without a safe landing and the combined risk (:func:`buoyland.campaign.core.
loss_statistics`), and the wall and CPU time. Writes ``OUT/safety.md`` with the same table.
Run on demand (about a quarter of an hour on 2 cores):

    python benchmarks/safety_campaign.py [--out buoyland-out/safety] [--workers 2]
        [--scale 1.0]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from buoyland.campaign import CampaignSpec, campaign_statistics, run_campaign

CAMPAIGNS = (
    ("nominal", 2000, ("lin", "bks", "ibks"), {}),
    ("mass-1.25", 500, ("bks", "ibks"), {"mass": 1.25}),
    ("km-1.2", 500, ("bks", "ibks"), {"motor_torque_constant": 1.2}),
    ("tau-1.3", 500, ("bks", "ibks"), {"motor_time_constant": 1.3}),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("buoyland-out/safety"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every sample count")
    ap.add_argument("--chunk-size", type=int, default=250)
    args = ap.parse_args()
    lines = [
        "| campaign | controller | samples | lost (kinds) | loss rate 95 % interval | "
        "peak tilt max / p99 (deg) | not landed safely | combined risk, upper 95 % | "
        "ZDTD mean (m/s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    print(f"safety campaigns, cores {os.cpu_count()}, load {os.getloadavg()[0]:.2f}")
    for name, samples, controllers, unc in CAMPAIGNS:
        n = max(2, int(round(samples * args.scale)))
        spec = CampaignSpec(samples=n, controllers=controllers, estimator="ekf", seed=8,
                            chunk_size=min(args.chunk_size, n), uncertainty=unc)  # fmt: skip
        w0, c0 = time.perf_counter(), time.process_time()
        runs = run_campaign(spec, args.out / name, workers=args.workers,
                            resume=(args.out / name / "campaign.json").exists())  # fmt: skip
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        stats = campaign_statistics(runs)
        print(f"{name}: {n} x {len(controllers)} in {wall:.0f} s wall ({cpu:.0f} s CPU in this "
              f"process), load {os.getloadavg()[0]:.2f}")  # fmt: skip
        for c, st in stats.items():
            ls, us, tilt = st["loss"], st["unsafe"], st["peak_tilt_deg"]
            kinds = ", ".join(f"{k} {v}" for k, v in ls["by_kind"].items() if v) or "-"
            zd = st.get("ZDTD_mps", {}).get("mean", float("nan"))
            row = (f"| {name} | {c.upper()} | {n} | {ls['count']} ({kinds}) | "
                   f"{ls['ci95'][0]:.1e}..{ls['ci95'][1]:.1e} | {tilt['max']:.1f} / "
                   f"{tilt['p99']:.1f} | {us['observed']:.2e} | {us['combined_upper95']:.2e} | "
                   f"{zd:.3f} |")  # fmt: skip
            print(row)
            lines.append(row)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "safety.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out / 'safety.md'}")


if __name__ == "__main__":
    main()
