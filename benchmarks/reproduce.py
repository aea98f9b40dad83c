"""Regenerate every table of docs/results.md from scratch.

    python benchmarks/reproduce.py [--quick] [--workers 2] [--out buoyland-out/reproduce]
        [--only preliminary descent margins chapter8 sea] [--no-write]

Each table of docs/results.md sits between ``<!-- generated: NAME -->`` and
``<!-- end generated: NAME -->``; this script replaces what is between them with what it
measures and leaves the prose around them alone. ``--quick`` flies a fifth of the samples
(the same seeds: the first samples of each full campaign), for a look in minutes; the file
then says so in each block. A change that moves physics regenerates the tables in the same
commit. Campaigns are written under ``--out`` and resume when rerun.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from reproduce_chapter8 import CAMPAIGNS, markdown  # noqa: E402

import buoyland  # noqa: E402
from buoyland.analysis import (  # noqa: E402
    CHAINS,
    axis_loop,
    margins,
    section_9_8_loop,
    velocity_loop,
)
from buoyland.campaign import CampaignSpec, campaign_statistics, run_campaign  # noqa: E402
from buoyland.config import Config  # noqa: E402

RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results.md"
CONTROLLERS = ("lin", "bks", "ibks")
SCALE_QUICK = 0.2


def preliminary(args: argparse.Namespace) -> str:
    """Section 7-6, Fig. 7-2: the preliminary scenario of each controller."""
    keys = None
    rows = []
    for c in (*CONTROLLERS, "hover"):
        fig = buoyland.simulate("preliminary", c, estimator="perfect").summary["figures"]
        num = {k: v for k, v in fig.items()
               if isinstance(v, int | float) and not isinstance(v, bool)}  # fmt: skip
        keys = keys or [k for k in ("horizontal_error_max_m", "altitude_error_max_m",
                                    "sink_rate_mean_mps", "overshoot_north_m",
                                    "overshoot_altitude_m", "max_speed_mps") if k in num]
        rows.append((c, num))
    head = "| controller | " + " | ".join(keys) + " |"
    lines = [head, "|---|" + "---|" * len(keys)]
    for c, num in rows:
        cells = " | ".join(f"{num.get(k, math.nan):.4g}" for k in keys)
        lines.append(f"| {c.upper()} | {cells} |")
    return "\n".join(lines)


def descent(args: argparse.Namespace) -> str:
    """Section 8-5-1: the steady sink rate of the descent, nominal and with mass x1.25."""
    lines = ["| controller | mass | sink rate mean (m/s) | commanded (m/s) | relative error |",
             "|---|---|---|---|---|"]  # fmt: skip
    for c in CONTROLLERS:
        for eps in (1.0, 1.25):
            r = buoyland.simulate("descent", c, estimator="perfect", uncertainty={"mass": eps})
            f = r.summary["figures"]
            lines.append(f"| {c.upper()} | x{eps:g} | {f['sink_rate_mean_mps']:.4f} | "
                         f"{f['sink_rate_commanded_mps']:.2f} | "
                         f"{f['sink_rate_error_rel']:.3f} |")  # fmt: skip
    return "\n".join(lines)


def margins_table(args: argparse.Namespace) -> str:
    """Section 9-8: the example loop (thesis: 0.338 s of delay margin) and the project's loops
    broken at the plant input, with the motor lag of Eq. 7-123."""
    cfg = Config()
    lines = ["| loop | gain margin | phase margin (deg) | crossover (rad/s) | delay margin (s) |",
             "|---|---|---|---|---|"]  # fmt: skip
    loops = [("Section 9-8 example", section_9_8_loop())]
    loops += [(f"{ch} (plant input)", axis_loop(cfg, ch, actuator=True)) for ch in CHAINS]
    loops += [(f"{ch} (velocity, {cfg.sensors.camera_delay:g} s delay)",
               velocity_loop(cfg, ch, delay=cfg.sensors.camera_delay))
              for ch in ("lateral", "longitudinal")]  # fmt: skip
    for name, loop in loops:
        m = margins(loop)
        lines.append(f"| {name} | {m.gain_margin:.3f} | {m.phase_margin_deg:.2f} | "
                     f"{m.crossover_rad_s:.3f} | {m.delay_margin_s:.4f} |")  # fmt: skip
    return "\n".join(lines)


def chapter8(args: argparse.Namespace) -> str:
    """Tables 8-1, 8-2, 8-4, 8-5, 8-7 and 8-13 beside the thesis's."""
    results, flown = {}, {}
    for table, camp in CAMPAIGNS.items():
        camp = dict(camp)
        camp["samples"] = flown[table] = max(10, int(round(camp["samples"] * args.scale)))
        results[table], _ = _campaign(args, f"table{table}", camp)
    md = markdown(results)
    for table, n in flown.items():  # the headings name the samples flown
        md = md.replace(f"Table {table}: {CAMPAIGNS[table]['samples']} samples",
                        f"Table {table}: {n} samples")
    return _quick_note(args) + md.replace("### ", "#### ")


def _quick_note(args: argparse.Namespace) -> str:
    if not args.quick:
        return ""
    return ("*Quick run (`--quick`): a fifth of the samples; the full run is "
            "`python benchmarks/reproduce.py`.*\n\n")


def sea(args: argparse.Namespace) -> str:
    """The sea world at Beaufort 4: touchdown against the deck, estimators in the loop."""
    n = max(10, int(round(1000 * args.scale)))
    camp = dict(samples=n, controllers=CONTROLLERS, estimator="ekf", world="sea", sea_state=4)
    stats, rows = _campaign(args, "sea4", camp)
    note = _quick_note(args)
    keys = ("ZDTD_rel_mps", "tilt_from_deck_deg", "XTD_m", "YTD_m", "peak_tilt_deg")
    lines = [f"{note}{n} missions per controller, seed 8, Beaufort 4, estimators in the loop. "
             "Means (standard deviations) over the runs that touched down; the peak tilt over "
             "every run.", "",
             "| controller | " + " | ".join(keys) + " | outcomes | lost |",
             "|---|" + "---|" * (len(keys) + 2)]  # fmt: skip
    for c, st in stats.items():
        mine = [r for r in rows if r["controller"] == c]
        cells = []
        for k in keys:
            v = np.array([r.get(k, math.nan) for r in mine], dtype=float)
            v = v[np.isfinite(v)]
            cells.append(f"{v.mean():.3f} ({v.std(ddof=1):.3f})" if v.size > 1 else "-")
        lines.append(f"| {c.upper()} | " + " | ".join(cells) + f" | {st['outcomes']} | "
                     f"{st['loss']['count']} |")  # fmt: skip
    return "\n".join(lines)


def _campaign(args: argparse.Namespace, name: str, camp: dict) -> tuple[dict, list[dict]]:
    """The statistics and the rows of one campaign (resumed when its folder exists)."""
    spec = CampaignSpec(seed=8, chunk_size=250, **camp)
    out = args.out / ("quick" if args.quick else "full") / name
    t0 = time.perf_counter()
    runs = run_campaign(spec, out, workers=args.workers, resume=(out / "campaign.json").exists())
    stats = campaign_statistics(runs)
    print(f"  {name}: {spec.samples} samples x {len(spec.controllers)} in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)  # fmt: skip
    return stats, runs.to_pylist()


SECTIONS = {"preliminary": preliminary, "descent": descent, "margins": margins_table,
            "chapter8": chapter8, "sea": sea}  # fmt: skip


def write_blocks(text: str, blocks: dict[str, str]) -> str:
    """``text`` with each generated block replaced."""
    for name, body in blocks.items():
        pat = re.compile(rf"(<!-- generated: {name} -->\n).*?(<!-- end generated: {name} -->)",
                         re.S)  # fmt: skip
        if not pat.search(text):
            raise SystemExit(f"docs/results.md: no block 'generated: {name}'")
        text = pat.sub(lambda m, b=body: m.group(1) + b.rstrip() + "\n" + m.group(2), text)
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a fifth of the samples")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("buoyland-out/reproduce"))
    ap.add_argument("--only", nargs="*", choices=list(SECTIONS), default=list(SECTIONS))
    ap.add_argument("--no-write", action="store_true", help="print, leave docs/results.md alone")
    args = ap.parse_args()
    args.scale = SCALE_QUICK if args.quick else 1.0
    wall, cpu = time.perf_counter(), time.process_time()
    blocks = {}
    for name in args.only:
        t0 = time.perf_counter()
        print(f"{name}...", flush=True)
        blocks[name] = SECTIONS[name](args)
        print(f"{name}: {time.perf_counter() - t0:.0f} s", flush=True)
    if args.no_write:
        print(json.dumps(blocks, indent=1))
    else:
        RESULTS.write_text(write_blocks(RESULTS.read_text(), blocks))
        print(f"wrote {RESULTS}")
    print(f"reproduce: {time.perf_counter() - wall:.0f} s wall, "
          f"{time.process_time() - cpu:.0f} s CPU in this process (workers apart)")


if __name__ == "__main__":
    main()
