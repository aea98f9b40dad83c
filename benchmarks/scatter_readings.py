"""What drives the thesis's Section 8-1 touchdown scatter (issue 14; docs/results.md, "Why our
Section 8-1 scatter is smaller").

Flies 200 perfect-state samples of Section 8-1 (seed 8, the seed of the reproduced tables)
for each reading of "perfect state knowledge" and each candidate disturbance, and prints the
mean / std of every touchdown criterion beside the thesis's Table 8-1. About 8 minutes on two
cores.

    python benchmarks/scatter_readings.py [--samples 200] [--only deck,camera]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import time

import numpy as np

from buoyland.campaign.core import run_chunk
from buoyland.campaign.definition import CampaignSpec
from buoyland.config import Config, Turbulence, to_dict

#: name: (controller, estimator, drag-area factor, turbulence intensity or None)
CASES = {
    "perfect": ("bks", "perfect", 1.0, None),
    "deck": ("bks", "deck", 1.0, None),
    "deck-lin": ("lin", "deck", 1.0, None),
    "deck-ibks": ("ibks", "deck", 1.0, None),
    "camera": ("bks", "camera", 1.0, None),
    "perfect+dryden": ("bks", "perfect", 1.0, "wind"),
    "deck+dryden": ("bks", "deck", 1.0, "wind"),
    "perfect+moderate": ("bks", "perfect", 1.0, "moderate"),
    "drag-x17": ("bks", "perfect", 17.0, None),
}
THESIS = {  # Table 8-1: mean, std of PHITD, TTATD, XTD, YTD, ZDTD
    "bks": ((-0.0296, 0.7847), (-0.0201, 0.7090), (-0.0012, 0.0457), (0.0020, 0.0502),
            (0.5063, 0.0839)),
    "lin": ((-0.0324, 0.7822), (-0.0219, 0.7087), (-0.0012, 0.0483), (0.0021, 0.0527),
            (0.5070, 0.0841)),
    "ibks": ((-0.0347, 0.8336), (-0.0213, 0.7529), (-0.0013, 0.0498), (0.0025, 0.0547),
             (0.5105, 0.0851)),
}  # fmt: skip
KEYS = ("PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m", "ZDTD_mps")


def case_config(drag: float, turbulence: str | None) -> Config:
    cfg = Config()
    veh = dataclasses.replace(cfg.vehicle, drag_area=cfg.vehicle.drag_area * drag)
    env = cfg.environment
    if turbulence:
        env = dataclasses.replace(env, turbulence=Turbulence(model="dryden", intensity=turbulence))
    return dataclasses.replace(cfg, vehicle=veh, environment=env)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--only", help="comma-separated case names (default: all)")
    args = ap.parse_args()
    names = args.only.split(",") if args.only else list(CASES)
    print(f"{'case':18} {'ctrl':5} {'outcomes':34}" + "".join(f"{k:>18}" for k in KEYS))
    for name in names:
        ctrl, est, drag, turb = CASES[name]
        spec = CampaignSpec(samples=args.samples, controllers=(ctrl,), estimator=est, seed=8,
                            chunk_size=100)  # fmt: skip
        base = to_dict(case_config(drag, turb))
        t0, c0 = time.perf_counter(), time.process_time()
        rows = []
        for start in range(0, args.samples, 100):
            idx = list(range(start, min(start + 100, args.samples)))
            rows += run_chunk(spec.as_dict(), base, ctrl, idx)
        out = dict(collections.Counter(r["outcome"] for r in rows))
        cells = []
        for k in KEYS:
            x = np.array([r[k] for r in rows])
            x = x[np.isfinite(x)]
            cells.append(f"{x.mean():8.4f}/{x.std(ddof=1):.4f}" if x.size > 1 else "-")
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(f"{name:18} {ctrl:5} {str(out):34}" + "".join(f"{c:>18}" for c in cells)
              + f"   ({wall:.0f} s wall, {cpu:.0f} s CPU)", flush=True)  # fmt: skip
    for ctrl, vals in THESIS.items():
        cells = [f"{m:8.4f}/{s:.4f}" for m, s in vals]
        print(f"{'thesis Table 8-1':18} {ctrl:5} {'200':34}" + "".join(f"{c:>18}" for c in cells))


if __name__ == "__main__":
    main()
