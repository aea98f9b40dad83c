"""Campaign wall time: the estimators-in-the-loop mission campaign for one controller, over
worker counts (the issue's goal: 1000 samples in under 10 s on the 2-core machine).

Each configuration runs into a fresh temporary folder (no resume), after one warm-up chunk
that compiles or loads the numba kernels, so the figures are steady-state campaign time:

    python benchmarks/bench_campaign.py [--samples 1000] [--controller ibks]
        [--estimator ekf] [--workers 1 2] [--chunk-size 250] [--world thesis|sea]
        [--config FILE]

Prints samples, workers, wall time, CPU time (this process and its finished workers),
missions per second, the simulated flight time per wall second and the vehicle-steps per
second (one vehicle flown one control step: the steps of each mission until its touchdown).
``--stages K`` first profiles one chunk of K missions on one thread (cProfile) and prints
each compiled stage's time per vehicle-step, and the Python and NumPy work between them.
``--config`` times another parameter set, for example one RK4 plant step per control step
(``[simulation] plant_substeps = 1``, docs/design.md, "What the numbers' last bits cost").
Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from buoyland.campaign import CampaignSpec, run_campaign
from buoyland.campaign.core import run_chunk
from buoyland.config import Config, ConfigError, load_config, to_dict

#: the compiled stages of a control step, by the kernel that runs them
STAGES = {
    "navigate_batch": "navigation: EKF and attitude filter",
    "step_batch": "plant: RK4 steps and touchdown",
    "measure_batch": "sensors",
    "backstepping_batch": "controller (BKS, IBKS)",
    "linear_control_batch": "controller (LIN)",
    "mission_step": "mission logic",
    "heave_frame_batch": "heave filters (at the frames)",
    "allocate_nonlinear_batch": "control allocation",
    "track_peak_tilt": "peak tilt",
    "gust_step": "turbulence (Dryden filters)",
}


def _cpu() -> float:
    """CPU seconds of this process and of its children that have ended (the workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def vehicle_steps(rows: list[dict], rate_hz: float, max_time: float) -> int:
    """Control steps flown: each mission's until its touchdown (or the time limit)."""
    ends = [r["touchdown_time_s"] if math.isfinite(r["touchdown_time_s"]) else max_time
            for r in rows]  # fmt: skip
    return int(sum(math.ceil(t * rate_hz) for t in ends))


def stage_split(k: int, controller: str, estimator: str, world: str, cfg: Config) -> None:
    """Profile one chunk of ``k`` missions on one thread; print each stage's time per
    vehicle-step (cProfile's own time of the kernel; the rest is Python and NumPy)."""
    spec = CampaignSpec(samples=k, controllers=(controller,), estimator=estimator, seed=1,
                        world=world)  # fmt: skip
    sd, bd = spec.as_dict(), to_dict(cfg)
    run_chunk(sd, bd, controller, [0, 1], threads=1)  # compiled or loaded
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    rows = run_chunk(sd, bd, controller, list(range(k)), threads=1)
    prof.disable()
    wall = time.perf_counter() - t0
    n = vehicle_steps(rows, cfg.simulation.control_rate_hz, cfg.simulation.max_time)
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    spent = {name: 0.0 for name in STAGES}
    for (_file, _line, func), (_cc, _nc, tottime, _ct, _callers) in stats.items():
        if func in spent:
            spent[func] += tottime
    print(f"stages of one chunk of {k} missions, one thread, under cProfile: {wall:.1f} s, "
          f"{n:,} vehicle-steps")  # fmt: skip
    print(f"{'stage':<40} {'s':>7} {'us/vehicle-step':>16} {'share':>6}")
    for name, label in STAGES.items():
        if spent[name] > 0.0:
            print(f"{label:<40} {spent[name]:>7.2f} {spent[name] / n * 1e6:>16.2f} "
                  f"{spent[name] / wall:>6.0%}")  # fmt: skip
    rest = wall - sum(spent.values())
    print(f"{'Python and NumPy between the kernels':<40} {rest:>7.2f} {rest / n * 1e6:>16.2f} "
          f"{rest / wall:>6.0%}")  # fmt: skip
    print(f"{'all':<40} {wall:>7.2f} {wall / n * 1e6:>16.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--controller", default="ibks")
    ap.add_argument("--estimator", default="ekf", choices=["perfect", "ekf"])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--chunk-size", type=int, default=0, help="0: samples / (2 * workers)")
    ap.add_argument("--world", default="thesis", choices=["thesis", "sea"],
                    help="Section 8-1's world, or the Beaufort 4 sea (issue 14)")
    ap.add_argument("--stages", type=int, default=0, metavar="K",
                    help="first, the time per vehicle-step of each stage of a K-mission chunk")
    ap.add_argument("--config", metavar="FILE",
                    help="TOML parameter file (as `buoyland montecarlo --config`): for example "
                         "[simulation] plant_substeps = 1")  # fmt: skip
    args = ap.parse_args()
    try:
        cfg = load_config(args.config)
    except ConfigError as exc:  # it names the file and the field
        print(f"bench_campaign: --config: {exc}", file=sys.stderr)
        sys.exit(2)
    print(f"buoyland campaign benchmark: {args.samples} missions, {args.controller}, "
          f"{args.estimator}, {args.world} world; cores: {os.cpu_count()}"
          + (f"; config {args.config}" if args.config else ""))  # fmt: skip
    if args.stages:
        stage_split(args.stages, args.controller, args.estimator, args.world, cfg)
    rate, max_time = cfg.simulation.control_rate_hz, cfg.simulation.max_time
    with tempfile.TemporaryDirectory() as tmp:
        warm = CampaignSpec(samples=2, controllers=(args.controller,), estimator=args.estimator,
                            chunk_size=2, world=args.world)  # fmt: skip
        run_campaign(warm, Path(tmp) / "warm", base=cfg)
        print(f"{'workers':>8} {'chunk':>6} {'wall (s)':>9} {'CPU (s)':>8} {'missions/s':>11} "
              f"{'flight s/s':>11} {'vehicle-steps/s':>16}")  # fmt: skip
        for w in args.workers:
            chunk = args.chunk_size or max(1, args.samples // (2 * w))
            spec = CampaignSpec(samples=args.samples, controllers=(args.controller,),
                                estimator=args.estimator, chunk_size=chunk, seed=1,
                                world=args.world)  # fmt: skip
            t0, c0 = time.perf_counter(), _cpu()
            runs = run_campaign(spec, Path(tmp) / f"w{w}", base=cfg, workers=w)
            wall, cpu = time.perf_counter() - t0, _cpu() - c0
            flown = float(np.nansum(runs["touchdown_time_s"].to_numpy(zero_copy_only=False)))
            steps = vehicle_steps(runs.to_pylist(), rate, max_time)
            print(f"{w:>8} {chunk:>6} {wall:>9.1f} {cpu:>8.1f} {args.samples / wall:>11.1f} "
                  f"{flown / wall:>11.0f} {steps / wall:>16,.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
