"""The navigation filter's prediction, compiled for nine states or for a count read from the
parameter row, and the nine-state filters' predictions in blocks of vehicles as
``navigate_batch`` runs them (the covariance products with the vehicles innermost):
nanoseconds per prediction over a batch, one thread, and whether they give the same numbers
(they must, to the bit). Run on demand:

    python benchmarks/bench_filter.py [--n 1000] [--repeat 20]

``_predict9`` is what the nine-state filter runs (docs/design.md, "The filter's state count and
the plant's vehicles where the compiler can use them"); ``_predict_n`` with the count from the
row is the code it replaced, loop for loop. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from buoyland.estimation import navigation as nav


@njit(cache=True)
def _counted(x, p, imu, att, c, f, tmp, reps):
    for _ in range(reps):
        for n in range(x.shape[0]):
            nav._predict_n(x[n], p[n], imu[n], att[n], c[n], f, tmp, 0.0, nav._states(c[n]))


@njit(cache=True)
def _nine(x, p, imu, att, c, f, tmp, reps):
    for _ in range(reps):
        for n in range(x.shape[0]):
            nav._predict9(x[n], p[n], imu[n], att[n], c[n], f, tmp, 0.0)


@njit(cache=True)
def _blocked(x, p, imu, att, c, f, tmp, reps):
    b = nav.NAV_BLOCK
    phi, pb, ab = np.empty((6, 6, b)), np.empty((9, 9, b)), np.empty((9, 9, b))
    qv = np.empty((8, b))
    for _ in range(reps):
        for lo in range(0, x.shape[0], b):
            hi = min(x.shape[0], lo + b)
            for n in range(lo, hi):
                nav._predict9_into(x[n], p[n], imu[n], att[n], nav._trig(att[n]), c[n], f, 0.0,
                                   phi, pb, qv, n - lo)
            nav._predict_block(phi, pb, ab, qv, hi - lo)
            for n in range(lo, hi):
                for i in range(9):
                    for k in range(9):
                        p[n, i, k] = pb[i, k, n - lo]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="vehicles")
    ap.add_argument("--repeat", type=int, default=20, help="predictions per vehicle")
    args = ap.parse_args()
    n = args.n
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 0.1, (n, nav.NX_MAX))
    p = np.zeros((n, nav.NX_MAX, nav.NX_MAX))
    for k in range(n):
        a = rng.normal(size=(9, 9))
        p[k, :9, :9] = a @ a.T * 0.01 + np.eye(9)
    imu = rng.normal(0.0, 0.1, (n, 6))
    imu[:, 2] -= 9.8
    att = rng.normal(0.0, 0.1, (n, 3))
    c = np.zeros((n, nav.NNP))
    c[:, nav.N_DT], c[:, nav.N_G], c[:, nav.N_NS] = 0.01, 9.81, 9
    c[:, nav.N_QACC] = c[:, nav.N_QACCZ] = 1e-3
    c[:, nav.N_QB], c[:, nav.N_TCF] = 1e-6, 1.0
    c[::2, nav.N_QGYRO] = 1e-4  # half with the gyro's noise on the velocity
    f, tmp = np.zeros((nav.NX_MAX, nav.NX_MAX)), np.zeros((2, nav.NX_MAX, nav.NX_MAX))
    out = {}
    runs = (("count from the row", _counted), ("nine, a constant", _nine),
            (f"nine, {nav.NAV_BLOCK} at once", _blocked))
    for name, fn in runs:
        fn(x[:1].copy(), p[:1].copy(), imu, att, c, f, tmp, 1)  # compile or load
        best = float("inf")
        for _ in range(3):  # the fastest of three: the machine is shared
            xs, ps = x.copy(), p.copy()
            t0 = time.perf_counter()
            fn(xs, ps, imu, att, c, f, tmp, args.repeat)
            best = min(best, time.perf_counter() - t0)
        out[name] = (best / args.repeat / n * 1e9, xs, ps)
    print(f"buoyland filter benchmark: {n} vehicles x {args.repeat} predictions, one thread, "
          "the fastest of three")
    for name, (ns, _, _) in out.items():
        print(f"  {name:<20} {ns:6.0f} ns a prediction")
    (_, xa, pa), *rest = out.values()
    same = all(np.array_equal(xa, xb) and np.array_equal(pa, pb) for _, xb, pb in rest)
    print(f"  the same numbers to the bit: {same}")


if __name__ == "__main__":
    main()
