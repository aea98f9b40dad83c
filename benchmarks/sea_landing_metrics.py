"""The sea-landing figures of campaign folders: relative sink, tilt from the deck, waits.

    python benchmarks/sea_landing_metrics.py CAMPAIGN_FOLDER [...]

Per controller (:func:`buoyland.campaign.envelope.landing_summary`): missions, lost, tipped
over / bounced / slid, forced, the shares over 0.8 and 1.0 m/s of relative sink and over 10
deg of tilt from the deck's normal, and the safe landings, each with its Wilson 95 %
interval; the means and the mean wait for a window.
"""

from __future__ import annotations

import sys

import pyarrow.parquet as pq

from buoyland.campaign.envelope import landing_summary, wilson


def main(folders: list[str]) -> None:
    for folder in folders:
        t = pq.read_table(f"{folder}/runs.parquet").to_pandas()
        for ctrl, g in t.groupby("controller", sort=False):
            s = landing_summary(g)
            n = s["missions"]

            def share(k: int, n: int = n) -> str:
                lo, hi = wilson(k, n)
                return f"{100 * k / n:5.1f} % ({100 * lo:.1f}..{100 * hi:.1f})"

            print(f"{folder} {ctrl}: {n} missions, lost {s['lost']}, tipped over "
                  f"{s['tipped_over']}, bounced {s['bounced']}, slid {s['slid_off']}, "
                  f"forced {s['forced']}")  # fmt: skip
            print(f"  sink > 0.8: {share(s['sink_over_0.8'])}   > 1.0: "
                  f"{share(s['sink_over_1.0'])}   tilt > 10: {share(s['tilt_over_10'])}   "
                  f"safe: {share(s['safe'])}")  # fmt: skip
            wait = "-" if s["mean_wait_s"] is None else f"{s['mean_wait_s']:.1f} s"
            print(f"  relative sink {s['sink_mean']:.3f} m/s, tilt {s['tilt_mean']:.2f} deg "
                  f"(means), mean wait {wait}")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
