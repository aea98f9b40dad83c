"""Convergence of the plant's integration: the same missions with 1, 2, 4 and 16 RK4 steps
per control step, each touchdown set against the 16-step one's.

    python benchmarks/substeps.py [--samples 200] [--controller ibks] [--world thesis|sea]
        [--substeps 1 2 4 16]

Every vehicle flies the same sensor noise and conditions at every step count (the noise is
keyed to the vehicle, not to the integration), so a difference in a touchdown criterion is
the integration's error, carried through the closed loop. For each step count the script
prints, per criterion, the median and 95th percentile of the absolute difference from the
finest count, beside the criterion's spread over the missions (its standard deviation), and
the missions whose outcome differs. Not a test: nothing here asserts a number.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from buoyland.campaign import CampaignSpec
from buoyland.campaign.core import DECK_CRITERIA, run_chunk
from buoyland.config import Config, to_dict, with_overrides

CRITERIA = ("ZDTD_mps", "PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m", "touchdown_time_s",
            "peak_tilt_deg")  # fmt: skip


def fly(n: int, controller: str, world: str, nsub: int) -> tuple[list[dict], float]:
    cfg = with_overrides(Config(), {"simulation.plant_substeps": nsub})
    spec = CampaignSpec(samples=n, controllers=(controller,), chunk_size=n, seed=0,
                        estimator="ekf", world=world)  # fmt: skip
    t0 = time.perf_counter()
    rows = run_chunk(spec.as_dict(), to_dict(cfg), controller, list(range(n)), 1)
    return rows, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--controller", default="ibks")
    ap.add_argument("--world", default="thesis", choices=("thesis", "sea"))
    ap.add_argument("--substeps", type=int, nargs="+", default=[1, 2, 4, 16])
    args = ap.parse_args()
    counts = sorted(args.substeps)
    runs = {}
    for nsub in counts:
        runs[nsub], wall = fly(args.samples, args.controller, args.world, nsub)
        print(f"plant_substeps {nsub:3d}: {args.samples} missions in {wall:.1f} s", flush=True)
    ref = runs[counts[-1]]
    print(f"\n{args.samples} {args.controller} missions, {args.world} world, against "
          f"{counts[-1]} RK4 steps per control step; |difference|: median / p95 (spread)")
    print("criterion".ljust(18) + "".join(f"{n:>22d}" for n in counts[:-1]))
    for c in CRITERIA + tuple(k for k in DECK_CRITERIA[:4] if k in ref[0]):
        a = np.array([r[c] for r in ref], dtype=float)
        spread = float(np.nanstd(a))
        cells = []
        for n in counts[:-1]:
            d = np.abs(np.array([r[c] for r in runs[n]], dtype=float) - a)
            cells.append(f"{np.nanmedian(d):9.2e} / {np.nanpercentile(d, 95):8.2e}")
        print(f"{c:18s}" + "".join(f"{s:>22s}" for s in cells) + f"   ({spread:.3g})")
    for n in counts[:-1]:
        diff = sum(r["outcome"] != q["outcome"] for r, q in zip(runs[n], ref, strict=True))
        print(f"outcome differs with {n} step(s): {diff} of {args.samples}")


if __name__ == "__main__":
    main()
