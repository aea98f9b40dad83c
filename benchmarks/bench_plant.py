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
deck's highest point, where each foot looks for the surface. Not a test: nothing here asserts
a time.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from buoyland.campaign import CampaignSpec
from buoyland.campaign.core import build_chunk
from buoyland.config import Config
from buoyland.plant.contact import out_of_reach
from buoyland.plant.dynamics import FLYING, step_batch
from buoyland.plant.environment import density_at
from buoyland.plant.layout import (
    NX,
    P_CMQ,
    P_CONTACT,
    P_DECK_TOP,
    P_ETA_R3_JT,
    P_KM,
    P_R,
    P_TAU,
    steady_input,
)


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
        b = build_chunk(spec, Config(), "ibks", list(range(args.n)))
        params, x0 = b["params"], b["x0"].copy()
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


if __name__ == "__main__":
    main()
