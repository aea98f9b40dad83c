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
nanoseconds per RK4 step of one vehicle two ways: ``rk4_on`` one vehicle at a time and the
batch step's ``_rk4_block`` with the vehicles innermost (blocks of 64).
Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from numba import njit

from buoyland.campaign import CampaignSpec
from buoyland.campaign.core import build_chunk
from buoyland.config import Config
from buoyland.plant.contact import out_of_reach
from buoyland.plant.dynamics import (
    BLOCK,
    FLYING,
    W_ROWS,
    _load_block,
    _rk4_block,
    rk4_on,
    step_batch,
)
from buoyland.plant.environment import NO_PLANE, density_at
from buoyland.plant.layout import (
    NX,
    P_CMQ,
    P_CONTACT,
    P_DECK_TOP,
    P_ETA_R3_JT,
    P_KM,
    P_PLAT_N,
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


@njit  # not cached: a cached caller keeps the code of the kernels it was compiled with
def _one_at_a_time(x: np.ndarray, u: np.ndarray, params: np.ndarray, h: float,
                   reps: int) -> None:  # fmt: skip
    work, xn = np.zeros((5, NX)), np.zeros(NX)
    for _ in range(reps):
        for n in range(x.shape[0]):
            rk4_on(x[n], u[n], params[n], 100.0, h, work, xn, NO_PLANE, NO_PLANE, NO_PLANE)


@njit
def _blocks(ws: np.ndarray, params: np.ndarray, h: float, reps: int) -> None:
    """``_rk4_block`` over the loaded blocks ``ws`` (blocks, W_ROWS * BLOCK) of BLOCK
    vehicles each (their states stay: the step's end goes to other rows)."""
    idx = np.empty(BLOCK, dtype=np.int64)
    for _ in range(reps):
        for b in range(ws.shape[0]):
            for j in range(BLOCK):
                idx[j] = b * BLOCK + j
            _rk4_block(ws[b], params, idx, BLOCK, 100.0, h, False)


def rk4_split(params: np.ndarray, x0: np.ndarray, reps: int = 200) -> None:
    """Nanoseconds per RK4 step of one vehicle (four derivatives), away from the deck: one
    vehicle at a time (``rk4_on``) and in blocks with the vehicles innermost
    (``_rk4_block``, the batch step's path); Section 8-1's world, the vehicles a multiple of
    BLOCK."""
    n = (x0.shape[0] // BLOCK) * BLOCK
    if n == 0:
        return
    params, x = params[:n].copy(), x0[:n].copy()
    params[:, P_PLAT_N] += 1.0e3  # away from the deck: no surface below to evaluate
    rng = np.random.default_rng(1)  # attitudes and rates away from the hover's zeros
    x[:, 3:12] += rng.normal(0.0, 0.2, (n, 9))
    u = hover_inputs(params, x)
    h = 0.005
    ws = np.zeros((n // BLOCK, W_ROWS * BLOCK))
    for b in range(n // BLOCK):
        rows = np.arange(b * BLOCK, (b + 1) * BLOCK)
        _load_block(ws[b], x, u, params, rows, BLOCK)
    runs = {
        "one vehicle at a time": lambda r: _one_at_a_time(x, u, params, h, r),
        "vehicles innermost, blocks of 64": lambda r: _blocks(ws, params, h, r),
    }
    times = {}
    for name, run in runs.items():
        run(1)  # compile or load
        t0 = time.perf_counter()
        run(reps)
        times[name] = (time.perf_counter() - t0) / reps / n * 1e9
    print(f"RK4 steps, Section 8-1's world away from the deck, {n} vehicles, one thread:")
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
    rk4_split(*thesis)


if __name__ == "__main__":
    main()
