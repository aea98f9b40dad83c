"""Compare two campaign folders statistically (docs/design.md, "Regression without bits").

    python benchmarks/compare_campaigns.py BEFORE_DIR AFTER_DIR [--z 3.5] [--equal-rows]

Prints every compared mean, standard deviation and outcome rate with its score in standard
errors, and exits 1 when any disagrees. ``--equal-rows`` also says how many rows are equal
to the last bit (a property on one machine, not a requirement between machines).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq

from buoyland.campaign.compare import DEFAULT_Z, compare_runs, format_agreements


def _rows(folder: Path) -> list[dict]:
    path = folder / "runs.parquet"
    if not path.is_file():
        raise SystemExit(f"{folder}: no runs.parquet (a finished campaign folder is needed)")
    return pq.read_table(path).to_pylist()


def _same(r: dict, s: dict | None) -> bool:
    """Every value equal (NaN equal to NaN), the chunk's wall time apart."""
    if s is None:
        return False
    for k, v in r.items():
        w = s.get(k)
        if k == "chunk_wall_s" or v == w or (isinstance(v, float) and v != v and w != w):
            continue
        return False
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--z", type=float, default=DEFAULT_Z)
    ap.add_argument("--equal-rows", action="store_true")
    args = ap.parse_args()
    a, b = _rows(args.before), _rows(args.after)
    items = compare_runs(a, b, z=args.z)
    print(format_agreements(items))
    bad = [g for g in items if not g.ok]
    worst = max(items, key=lambda g: g.score if math.isfinite(g.score) else 1e300)
    print(f"\n{len(items)} quantities, {len(bad)} outside {args.z:g} standard errors; "
          f"largest score {worst.score:.2f} ({worst.controller} {worst.quantity} {worst.kind})")
    if args.equal_rows:
        after = {(r["controller"], r["sample"]): r for r in b}
        same = sum(1 for r in a if _same(r, after.get((r["controller"], r["sample"]))))
        print(f"rows equal to the last bit: {same} of {len(a)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
