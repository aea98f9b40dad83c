"""Write the regression reference from a finished campaign folder.

    buoyland montecarlo --samples 1000 --estimator ekf --controllers lin,bks,ibks \
        --out buoyland-out/reference
    python tests/regression/make_reference.py buoyland-out/reference

The reference holds each run's outcome and touchdown criteria (six significant digits), so
``test_regression.py`` can compare a small campaign with it statistically. Regenerate it,
and say why in the commit, when a change moves physics on purpose.
"""

from __future__ import annotations

import csv
import gzip
import sys
from pathlib import Path

import pyarrow.parquet as pq

COLUMNS = ("controller", "sample", "outcome", "PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m",
           "ZDTD_mps", "touchdown_time_s", "peak_tilt_deg")  # fmt: skip
REFERENCE = Path(__file__).parent / "data" / "thesis_ekf_seed0.csv.gz"


def main(folder: str) -> None:
    rows = pq.read_table(Path(folder) / "runs.parquet").to_pylist()
    with gzip.open(REFERENCE, "wt", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in sorted(rows, key=lambda r: (r["controller"], r["sample"])):
            w.writerow([f"{r[k]:.6g}" if isinstance(r[k], float) else r[k] for k in COLUMNS])
    print(f"wrote {REFERENCE} ({len(rows)} runs)")


if __name__ == "__main__":
    main(sys.argv[1])
