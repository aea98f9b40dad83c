"""Campaign wall time: the estimators-in-the-loop mission campaign for one controller, over
worker counts (the issue's goal: 1000 samples in under 10 s on the 2-core machine).

Each configuration runs into a fresh temporary folder (no resume), after one warm-up chunk
that compiles or loads the numba kernels, so the figures are steady-state campaign time:

    python benchmarks/bench_campaign.py [--samples 1000] [--controller ibks]
        [--estimator ekf] [--workers 1 2] [--chunk-size 250] [--world thesis|sea]

Prints samples, workers, wall time, CPU time (this process and its finished workers),
missions per second and the simulated flight time per wall second. Not a test: nothing here
asserts a time.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from buoyland.campaign import CampaignSpec, run_campaign


def _cpu() -> float:
    """CPU seconds of this process and of its children that have ended (the workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--controller", default="ibks")
    ap.add_argument("--estimator", default="ekf", choices=["perfect", "ekf"])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--chunk-size", type=int, default=0, help="0: samples / (2 * workers)")
    ap.add_argument("--world", default="thesis", choices=["thesis", "sea"],
                    help="Section 8-1's world, or the Beaufort 4 sea (issue 14)")
    args = ap.parse_args()
    print(f"buoyland campaign benchmark: {args.samples} missions, {args.controller}, "
          f"{args.estimator}, {args.world} world; cores: {os.cpu_count()}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        warm = CampaignSpec(samples=2, controllers=(args.controller,), estimator=args.estimator,
                            chunk_size=2, world=args.world)  # fmt: skip
        run_campaign(warm, Path(tmp) / "warm")
        print(f"{'workers':>8} {'chunk':>6} {'wall (s)':>9} {'CPU (s)':>8} {'missions/s':>11} "
              f"{'flight s/s':>11}")  # fmt: skip
        for w in args.workers:
            chunk = args.chunk_size or max(1, args.samples // (2 * w))
            spec = CampaignSpec(samples=args.samples, controllers=(args.controller,),
                                estimator=args.estimator, chunk_size=chunk, seed=1,
                                world=args.world)  # fmt: skip
            t0, c0 = time.perf_counter(), _cpu()
            runs = run_campaign(spec, Path(tmp) / f"w{w}", workers=w)
            wall, cpu = time.perf_counter() - t0, _cpu() - c0
            flown = float(np.nansum(runs["touchdown_time_s"].to_numpy(zero_copy_only=False)))
            print(f"{w:>8} {chunk:>6} {wall:>9.1f} {cpu:>8.1f} {args.samples / wall:>11.1f} "
                  f"{flown / wall:>11.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
