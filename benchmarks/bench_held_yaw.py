"""Controller time when a command has been held for a while: IBKS, N = 1000 vehicles, the
preliminary flight of Section 7-6 started 0.3 rad off in yaw, one numba thread. Run on demand:

    python benchmarks/bench_held_yaw.py [--n 1000] [--seconds 40]

Prints, per 5 s window, the wall and CPU time of one controller call and how many controller
states are subnormal. Before the command filters flushed states below 1e-200 to zero, the yaw
filter's states went subnormal after about 20 s and the call took six times longer (issue 13).
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from buoyland.config import Config
from buoyland.control.base import NR
from buoyland.control.registry import make_allocation, make_controller
from buoyland.plant.dynamics import ideal_imu_batch, step_batch
from buoyland.plant.layout import NX
from buoyland.plant.params import pack_plant_params
from buoyland.sim.scenarios import Preliminary


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=40.0)
    args = ap.parse_args()
    numba.set_num_threads(1)
    cfg, n, dt = Config(), args.n, 0.01
    scen = Preliminary()
    params = pack_plant_params(cfg, n)
    x = scen.initial_states(cfg, n)
    x[:, 8] = 0.3  # yaw 0.3 rad off: the yaw filter moves, then holds
    ctrl, alloc = make_controller("ibks", cfg, n), make_allocation(cfg, n, "ibks")
    ref, fm, u, imu = np.zeros((n, NR)), np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 6))
    status, et = np.zeros(n, np.int64), np.zeros(n)
    ex, work = np.zeros((n, NX)), np.zeros((n, 6, NX))
    print(f"IBKS controller, N = {n}, load average {os.getloadavg()[0]:.2f}, 1 thread")
    wall = cpu = 0.0
    window = int(round(5.0 / dt))
    for k in range(int(round(args.seconds / dt))):
        t = k * dt
        scen.references(t, x, ref)
        ideal_imu_batch(x, u, params, t, imu, work)
        w0, c0 = time.perf_counter(), time.process_time()
        ctrl.command(x, ref, dt, fm, imu, u)
        wall += time.perf_counter() - w0
        cpu += time.process_time() - c0
        alloc.motor_inputs(fm, u)
        step_batch(x, u, params, t, dt, cfg.simulation.plant_substeps, status, et, ex, work)
        if (k + 1) % window == 0:
            st = ctrl.state
            sub = int(np.count_nonzero((np.abs(st) < np.finfo(float).tiny) & (st != 0)))
            print(f"t {t + dt:5.1f} s: {wall / window * 1e6:7.1f} us wall, "
                  f"{cpu / window * 1e6:7.1f} us CPU per call; subnormal states {sub}")  # fmt: skip
            wall = cpu = 0.0


if __name__ == "__main__":
    main()
