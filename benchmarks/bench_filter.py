"""The navigation filter's prediction, compiled for nine states or for a count read from the
parameter row: nanoseconds per prediction over a batch, one thread, and whether the two give
the same numbers (they must, to the bit). Run on demand:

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
    f, tmp = np.zeros((nav.NX_MAX, nav.NX_MAX)), np.zeros((2, nav.NX_MAX, nav.NX_MAX))
    out = {}
    for name, fn in (("count from the row", _counted), ("nine, a constant", _nine)):
        fn(x[:1].copy(), p[:1].copy(), imu, att, c, f, tmp, 1)  # compile or load
        xs, ps = x.copy(), p.copy()
        t0 = time.perf_counter()
        fn(xs, ps, imu, att, c, f, tmp, args.repeat)
        out[name] = ((time.perf_counter() - t0) / args.repeat / n * 1e9, xs, ps)
    print(f"buoyland filter benchmark: {n} vehicles x {args.repeat} predictions, one thread")
    for name, (ns, _, _) in out.items():
        print(f"  {name:<20} {ns:6.0f} ns a prediction")
    (_, xa, pa), (_, xb, pb) = out.values()
    print(f"  the same numbers to the bit: {np.array_equal(xa, xb) and np.array_equal(pa, pb)}")


if __name__ == "__main__":
    main()
