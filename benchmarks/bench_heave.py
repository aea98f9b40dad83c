"""Heave estimation over a long record: the compiled record path of `buoyland heave estimate`
against feeding the single estimator one sample at a time (what the command did before), on
the same Eq. 6-52 sea at 50 Hz. Run on demand:

    python benchmarks/bench_heave.py [--rows 1000000] [--reference-rows 50000]

Prints wall and CPU time of both on the same machine in the same run, their ratio per sample,
the largest difference between them over the reference rows, and the time of the whole
command (CSV read, estimate, figures) on a file of ``--rows`` rows.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from buoyland.estimation.deck.bank import run_record
from buoyland.estimation.deck.heave import HeaveEstimator, HeaveSettings, narrow_band_sea


def _timed(fn):  # type: ignore[no-untyped-def]
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--reference-rows", type=int, default=50_000)
    args = ap.parse_args()
    dt = 0.02
    rng = np.random.default_rng(0)
    t = np.arange(args.rows) * dt
    z = narrow_band_sea(10.0, t) + 2.0 + 0.05 * rng.standard_normal(t.size)
    st = HeaveSettings()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    run_record(z[:5000], dt, st)  # compile / load the cached kernel
    n = args.reference_rows
    est = HeaveEstimator(dt, st)
    ref, w1, c1 = _timed(lambda: [est.step(v) for v in z[:n]])
    rec, w2, c2 = _timed(lambda: run_record(z[:n], dt, st))
    run = ref[rec["start"] :]
    diff = np.abs(rec["x"][:, 0] - np.array([r["z"] for r in run])).max()
    print(f"{n} rows: per-sample estimator {w1:.2f} s wall / {c1:.2f} s CPU, "
          f"compiled record {w2:.3f} s wall / {c2:.3f} s CPU: {w1 / w2:.0f}x; "
          f"largest z difference {diff:.1e} m")  # fmt: skip
    _, w3, c3 = _timed(lambda: run_record(z, dt, st))
    print(f"{args.rows} rows, compiled record: {w3:.2f} s wall / {c3:.2f} s CPU "
          f"({w3 / args.rows * 1e6:.2f} us per sample; the per-sample estimator would take "
          f"about {w1 / n * args.rows:.0f} s)")  # fmt: skip
    from click.testing import CliRunner

    from buoyland.cli import main as cli

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "record.csv"
        np.savetxt(path, np.c_[t, z], delimiter=",", header="t_s,z_m", comments="", fmt="%.6f")
        r, w4, c4 = _timed(
            lambda: CliRunner().invoke(cli, ["heave", "estimate", str(path), "--out", d])
        )
        assert r.exit_code == 0, r.output
    print(f"`buoyland heave estimate` on {args.rows} rows (read, estimate, figures): "
          f"{w4:.1f} s wall / {c4:.1f} s CPU")  # fmt: skip


if __name__ == "__main__":
    main()
