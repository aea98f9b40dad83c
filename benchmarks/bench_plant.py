"""Plant throughput alone: ``step_batch`` for the vehicles of a campaign's world, held over the
deck or away from it at the motor inputs of a hover, one thread.

The plant's cost depends on the world far more than on the controller: over a heaving deck
every RK4 stage needs the deck's surface (a sum over its heave components, and their slopes
when the deck rolls and pitches), and within the landing-gear feet's reach of the deck each
foot needs it too. Run on demand:

    python benchmarks/bench_plant.py [--n 200] [--steps 100] [--repeat 3] [--height 5]

Prints microseconds per vehicle-step (one vehicle advanced by one 10 ms control step with its
two RK4 sub-steps), the best of ``--repeat`` runs, for each world and place: over the deck at
``--height`` above the sea, away from it, and (with feet) just within their reach of the
deck's highest point, where each foot looks for the surface. Then, for Section 8-1's world,
nanoseconds per derivative three ways: ``derivative_on`` one vehicle at a time, the batch
step's ``_derivative_block`` with the vehicles innermost (blocks of 64), and that block's
library calls alone (its first loop: the sines and cosines, the power laws, the surface).
Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
from numba import njit

from buoyland.campaign import CampaignSpec
from buoyland.campaign.core import build_chunk
from buoyland.config import Config
from buoyland.plant.contact import out_of_reach
from buoyland.plant.dynamics import (
    _BLOCK_COLS,
    BLOCK,
    FLYING,
    _derivative_block,
    derivative_on,
    step_batch,
)
from buoyland.plant.environment import NO_PLANE, density_at, surface_below, wind_ned
from buoyland.plant.layout import (
    NX,
    P_CMQ,
    P_CONTACT,
    P_DECK_TOP,
    P_ETA_R3_JT,
    P_KM,
    P_R,
    P_TAU,
)
from buoyland.plant.params import steady_input


def hover_inputs(params: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """The motor inputs that hold each vehicle's rotor speed at its height (Eq. 7-111)."""
    u = np.empty((x0.shape[0], 4))
    for i, (p, x) in enumerate(zip(params, x0, strict=True)):
        d = p[P_CMQ] * density_at(-x[2], p) * np.pi * p[P_R] ** 5
        u[i] = steady_input(x[12], p[P_KM], p[P_TAU], d, p[P_ETA_R3_JT])
    return u


def per_vehicle_step(params: np.ndarray, x0: np.ndarray, steps: int, repeat: int) -> float:
    """Microseconds per vehicle-step of ``steps`` control steps from ``x0``, the best run."""
    n = x0.shape[0]
    u = hover_inputs(params, x0)
    status, ev_t, ev_x = np.zeros(n, np.int64), np.zeros(n), np.zeros((n, NX))
    work = np.zeros((n, 6, NX))
    best = float("inf")
    for _ in range(repeat):
        x = x0.copy()
        status[:] = FLYING
        t0 = time.perf_counter()
        for k in range(steps):
            step_batch(x, u, params, 100.0 + k * 0.01, 0.01, 2, status, ev_t, ev_x, work)
        best = min(best, time.perf_counter() - t0)
        if (status != FLYING).any():
            raise SystemExit("a vehicle stopped flying during the timing: raise --height")
    return best / steps / n * 1e6


@njit(cache=True)
def _one_at_a_time(x: np.ndarray, u: np.ndarray, params: np.ndarray, xd: np.ndarray,
                   reps: int) -> None:  # fmt: skip
    for _ in range(reps):
        for n in range(x.shape[0]):
            derivative_on(x[n], u[n], params[n], 100.0, xd[n], NO_PLANE)


@njit(cache=True)
def _blocks(xs: np.ndarray, us: np.ndarray, q: np.ndarray, params: np.ndarray, reps: int,
            calls_only: bool) -> None:  # fmt: skip
    """``_derivative_block`` over blocks of BLOCK vehicles (``xs``, ``us``, ``q`` each
    (blocks, rows, BLOCK)), or only the library calls of its first loop."""
    near = np.zeros(BLOCK, dtype=np.bool_)
    plane = np.zeros((3, BLOCK))
    tr = np.empty((10, BLOCK))
    xd = np.empty((16, BLOCK))
    idx = np.empty(BLOCK, dtype=np.int64)
    for _ in range(reps):
        for b in range(xs.shape[0]):
            for j in range(BLOCK):
                idx[j] = b * BLOCK + j
            if calls_only:
                x = xs[b]
                for j in range(BLOCK):
                    p = params[idx[j]]
                    tr[0, j], tr[1, j] = math.cos(x[6, j]), math.sin(x[6, j])
                    tr[2, j], tr[3, j] = math.cos(x[7, j]), math.sin(x[7, j])
                    tr[4, j], tr[5, j] = math.cos(x[8, j]), math.sin(x[8, j])
                    tr[6, j] = density_at(-x[2, j], p)
                    tr[7, j], tr[8, j] = wind_ned(-x[2, j], p)
                    tr[9, j], _ = surface_below(100.0, x[0, j], x[1, j], p)
            else:
                _derivative_block(xs[b], us[b], q[b], params, idx, BLOCK, 100.0, near, plane,
                                  tr, xd)  # fmt: skip


def derivative_split(params: np.ndarray, x0: np.ndarray, reps: int = 200) -> None:
    """Nanoseconds per derivative: one vehicle at a time, in blocks, the block's library
    calls alone (Section 8-1's world; the vehicles a multiple of BLOCK)."""
    n = (x0.shape[0] // BLOCK) * BLOCK
    if n == 0:
        return
    params, x = params[:n], x0[:n].copy()
    rng = np.random.default_rng(1)  # attitudes and rates away from the hover's zeros
    x[:, 3:12] += rng.normal(0.0, 0.2, (n, 9))
    u = hover_inputs(params, x)
    nb = n // BLOCK

    def blocked(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a.reshape(nb, BLOCK, -1).transpose(0, 2, 1))

    xs, us, q = blocked(x), blocked(u), blocked(params[:, _BLOCK_COLS])
    xd = np.zeros_like(x)
    runs = {
        "one vehicle at a time": lambda r: _one_at_a_time(x, u, params, xd, r),
        "vehicles innermost, blocks of 64": lambda r: _blocks(xs, us, q, params, r, False),
        "  of which the library calls": lambda r: _blocks(xs, us, q, params, r, True),
    }
    times = {}
    for name, run in runs.items():
        run(1)  # compile or load
        t0 = time.perf_counter()
        run(reps)
        times[name] = (time.perf_counter() - t0) / reps / n * 1e9
    print(f"derivatives, Section 8-1's world, {n} vehicles, one thread:")
    for name, ns in times.items():
        print(f"  {name:<34} {ns:7.0f} ns")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=200, help="vehicles")
    ap.add_argument("--steps", type=int, default=100, help="control steps per run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--height", type=float, default=5.0,
                    help="height above the sea over the deck and away (m)")
    args = ap.parse_args()
    import numba

    numba.set_num_threads(1)
    print(f"buoyland plant benchmark: {args.n} vehicles, {args.steps} control steps at hover "
          f"inputs, one thread; cores: {os.cpu_count()}")  # fmt: skip
    print(f"{'world':>7} {'place':>10} {'us per vehicle-step':>20}")
    for world in ("thesis", "sea"):
        spec = CampaignSpec(samples=args.n, controllers=("ibks",), estimator="perfect",
                            chunk_size=args.n, seed=1, world=world)  # fmt: skip
        loop, _ = build_chunk(spec, Config(), "ibks", list(range(args.n)))
        params, x0 = loop.params, loop.x0.copy()
        x0[:, 2] = -args.height
        per_vehicle_step(params, x0, 2, 1)  # compile or load the kernels
        places = [("over deck", 0.0, x0[:, 2].copy()), ("away", 5.0, x0[:, 2].copy())]
        if (params[:, P_CONTACT] != 0.0).all():  # the feet 5 cm within their reach
            # out_of_reach of a state at sea level is minus the reach less the deck's top
            reach = np.array([-out_of_reach(np.zeros(NX), p) - max(p[P_DECK_TOP], 0.0)
                              for p in params])  # fmt: skip
            places.append(("feet reach", 0.0, -(params[:, P_DECK_TOP] + reach - 0.05)))
        for place, north, z in places:
            x0[:, 0], x0[:, 1], x0[:, 2] = north, 0.0, z
            us = per_vehicle_step(params, x0, args.steps, args.repeat)
            print(f"{world:>7} {place:>10} {us:>20.2f}")
        if world == "thesis":
            thesis = params.copy(), x0.copy()
    derivative_split(*thesis)


if __name__ == "__main__":
    main()
