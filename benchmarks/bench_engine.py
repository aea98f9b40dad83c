"""Engine throughput: N vehicles of plant + linear controller for 10 simulated seconds.

A vehicle-step is one vehicle advanced by one 10 ms control step with all its plant
sub-steps (RK4, ``simulation.plant_substeps`` of them). Run on demand:

    python benchmarks/bench_engine.py [--n 1 100 1000 10000] [--repeat 3] [--substeps 2]

Prints vehicle-steps per second for each N, and a per-stage split of one control step.
Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from buoyland.config import Config, with_overrides
from buoyland.control.allocation import NonlinearAllocation
from buoyland.control.base import NR
from buoyland.control.linear import LinearController
from buoyland.control.registry import CONTROLLERS, make_allocation, make_controller
from buoyland.plant.dynamics import step_batch
from buoyland.plant.layout import NX
from buoyland.plant.params import pack_plant_params
from buoyland.sim.engine import run_batch
from buoyland.sim.scenarios import Preliminary


def bench(
    n: int,
    cfg: Config,
    t_end: float,
    repeat: int,
    controller: str = "lin",
    estimator: str = "perfect",
) -> tuple[float, float]:
    scen = Preliminary(t_end=t_end)
    params = pack_plant_params(cfg, n)
    x0 = scen.initial_states(cfg, n)
    dt = 1.0 / cfg.simulation.control_rate_hz
    best = float("inf")
    for _ in range(repeat):
        ctrl = make_controller(controller, cfg, n)
        alloc = make_allocation(cfg, n, controller)
        est = None
        if estimator == "ekf":
            from buoyland.estimation.navigation import Navigator

            est = Navigator(cfg, n, np.arange(n), x0)
        t0 = time.perf_counter()
        log = run_batch(
            params,
            x0,
            ctrl,
            alloc,
            scen,
            dt,
            cfg.simulation.plant_substeps,
            estimator=est,
            log_every=0,
        )
        best = min(best, time.perf_counter() - t0)
    return log.steps * n / best, best


def stage_split(n: int, cfg: Config, steps: int = 300) -> dict[str, float]:
    """Microseconds per control step spent in each stage, timed inside the closed loop
    (so every vehicle is really flying)."""
    scen = Preliminary()
    params = pack_plant_params(cfg, n)
    x = scen.initial_states(cfg, n)
    ctrl = LinearController(cfg, n)
    alloc = NonlinearAllocation.from_config(cfg, n)
    ref, fm, u = np.zeros((n, NR)), np.zeros((n, 4)), np.zeros((n, 4))
    status, et = np.zeros(n, np.int64), np.zeros(n)
    ex, work = np.zeros((n, NX)), np.zeros((n, 6, NX))
    nsub = cfg.simulation.plant_substeps
    acc = dict.fromkeys(("reference", "controller", "allocation", "plant"), 0.0)
    clock = time.perf_counter
    for k in range(steps):
        t = k * 0.01
        t0 = clock()
        scen.references(t, x, ref)
        t1 = clock()
        ctrl.command(x, ref, 0.01, fm)
        t2 = clock()
        alloc.motor_inputs(fm, u)
        t3 = clock()
        step_batch(x, u, params, t, 0.01, nsub, status, et, ex, work)
        t4 = clock()
        for key, a, b in (
            ("reference", t0, t1),
            ("controller", t1, t2),
            ("allocation", t2, t3),
            ("plant", t3, t4),
        ):
            acc[key] += b - a
    assert (status == 0).all(), "a vehicle stopped flying during the timing"
    return {k: v / steps * 1e6 for k, v in acc.items()}


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, nargs="+", default=[1, 100, 1000, 10000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--substeps", type=int, default=None, help="override simulation.plant_substeps")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--controllers", nargs="+", default=["lin"], choices=list(CONTROLLERS))
    ap.add_argument("--estimator", choices=["perfect", "ekf"], default="perfect")
    args = ap.parse_args()
    cfg = Config()
    if args.substeps:
        cfg = with_overrides(cfg, {"simulation.plant_substeps": args.substeps})
    import numba

    print(
        f"buoyland engine benchmark: {args.t_end:g} s simulated, control step 10 ms, "
        f"{cfg.simulation.plant_substeps} RK4 plant steps per control step"
    )
    print(
        f"cores: {os.cpu_count()}, numba threads: {numba.get_num_threads()}, "
        f"threading layer: {numba.threading_layer() if hasattr(numba, 'threading_layer') else '?'}"
    )
    for controller in args.controllers:
        bench(4, cfg, 0.1, 1, controller, args.estimator)  # compile / load the cache
        print(f"controller {controller}, estimator {args.estimator}")
        print(f"{'N':>7} {'vehicle-steps/s':>16} {'wall (s)':>9}")
        for n in args.n:
            rate, wall = bench(n, cfg, args.t_end, args.repeat, controller, args.estimator)
            print(f"{n:>7} {rate:>16,.0f} {wall:>9.3f}")
    for n in (1, 1000):
        split = stage_split(n, cfg)
        total = sum(split.values())
        parts = ", ".join(f"{k} {v:.1f}" for k, v in split.items())
        print(f"per control step, N={n}: {total:.1f} us ({parts} us)")


if __name__ == "__main__":
    main()
