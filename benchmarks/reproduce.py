"""Regenerate every table of docs/results.md from scratch.

    python benchmarks/reproduce.py [--quick] [--workers 2] [--out buoyland-out/reproduce]
        [--only preliminary descent margins chapter8 sea envelope deck_attitude] [--no-write]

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
FIGURES = RESULTS.parent / "figures"
CONTROLLERS = ("lin", "bks", "ibks")
#: the envelope's controllers here: IBKS alone, for machine time (7 levels x 200 missions each
#: is about 15 minutes on the 2-core machine); `buoyland envelope` flies all three by default
ENVELOPE_CONTROLLERS = ("ibks",)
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
    """The sea world at Beaufort 4, 5 and 6 with its defaults (the sea preset): touchdown
    against the deck, estimators in the loop."""
    import pandas as pd

    from buoyland.campaign.envelope import landing_summary, wilson

    n = max(10, int(round(1000 * args.scale)))
    note = _quick_note(args)
    lines = [f"{note}{n} missions per controller and level, seed 0, estimators in the loop, "
             "no config (the sea preset). Shares with their 95 % intervals; relative sink "
             "and tilt from the deck's normal are the means over the touchdowns.", "",
             "| Beaufort | controller | lost | tipped over | bounced, slid | sink > 0.8 m/s "
             "| sink > 1.0 m/s | tilt > 10 deg | safe | sink (m/s) | tilt (deg) | mean wait (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for level in (4, 5, 6):
        camp = dict(samples=n, controllers=CONTROLLERS, estimator="ekf", world="sea",
                    sea_state=level)  # fmt: skip
        _, rows = _campaign(args, f"sea{level}", camp, seed=0)
        table = pd.DataFrame(rows)
        for c in CONTROLLERS:
            g = table[table["controller"] == c]
            m = landing_summary(g)

            def share(key: str, m: dict = m) -> str:
                lo, hi = wilson(m[key], m["missions"])
                return f"{100 * m[key] / m['missions']:.1f} % ({100 * lo:.1f}..{100 * hi:.1f})"

            wait = "-" if m["mean_wait_s"] is None else f"{m['mean_wait_s']:.1f}"
            lines.append(f"| {level} | {c.upper()} | {m['lost']} | {m['tipped_over']} | "
                         f"{m['bounced']}, {m['slid_off']} | {share('sink_over_0.8')} | "
                         f"{share('sink_over_1.0')} | {share('tilt_over_10')} | "
                         f"{share('safe')} | {m['sink_mean']:.3f} | {m['tilt_mean']:.2f} | "
                         f"{wait} |")  # fmt: skip
    return "\n".join(lines)


def envelope(args: argparse.Namespace) -> str:
    """The operability envelope: `buoyland envelope --samples 200` (Beaufort 0-6)."""
    from buoyland.campaign.envelope import (
        envelope_figure,
        envelope_table,
        operable_limit,
        run_envelope,
    )

    n = max(10, int(round(200 * args.scale)))
    out = args.out / ("quick" if args.quick else "full") / "envelope"
    t0 = time.perf_counter()
    camps = run_envelope(tuple(range(7)), ENVELOPE_CONTROLLERS, n, out, workers=args.workers,
                         resume=True)  # fmt: skip
    print(f"  envelope: 7 levels x {n} samples x {len(ENVELOPE_CONTROLLERS)} in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)  # fmt: skip
    rows = envelope_table(camps)
    if not args.quick:  # the committed chart is the full run's
        FIGURES.mkdir(exist_ok=True)
        envelope_figure(rows, FIGURES / "envelope.png")
    head = "| controller | " + " | ".join(f"B{lv}" for lv in range(7)) + " | 99 % up to |"
    lines = [f"{_quick_note(args)}{n} missions per level and controller, seed 0, estimators "
             "in the loop, the sea preset: safe landings in % (95 % interval); the last "
             "column is the highest level up to which the estimate stays at or above 99 % "
             "(its interval's lower bound: in brackets).", "", head,
             "|---|" + "---|" * 8]  # fmt: skip
    for c in ENVELOPE_CONTROLLERS:
        cells = []
        for r in (r for r in rows if r["controller"] == c):
            lo, hi = r["p_safe_ci95"]
            cells.append(f"{100 * r['p_safe']:.1f} ({100 * lo:.0f}..{100 * hi:.0f})")
        lim, low = operable_limit(rows, c), operable_limit(rows, c, key="lower")
        lines.append(f"| {c.upper()} | " + " | ".join(cells) + f" | {lim} ({low}) |")
    waits = []
    for c in ENVELOPE_CONTROLLERS:
        w = [r["mean_wait_s"] for r in rows if r["controller"] == c]
        waits.append(f"| {c.upper()} | " + " | ".join("-" if v is None else f"{v:.0f}"
                                                      for v in w) + " | |")  # fmt: skip
    lines += ["", "Mean wait for a touchdown window (s):", "", head.replace("99 % up to", ""),
              "|---|" + "---|" * 8, *waits]  # fmt: skip
    return "\n".join(lines)


def deck_attitude(args: argparse.Namespace) -> str:
    """The deck's attitude forecast against persistence, and its consistency
    (benchmarks/deck_attitude.py), on the sea it was chosen on and on one it was not: the
    sea preset's direct forecast (the angles and the heave), the angles alone, and the
    component filter."""
    from deck_attitude import evaluate

    n = max(20, int(round(200 * args.scale)))
    seas = (("JONSWAP, buoy 1.5 s / 0.15 (the settings were chosen here)", "jonswap", 1.5, 0.15),
            ("Pierson-Moskowitz, buoy 2.0 s / 0.10 (not)", "pm", 2.0, 0.10))  # fmt: skip
    forecasts = (("direct, angles and heave (the preset)", "direct", True),
                 ("direct, angles alone", "direct", False),
                 ("component filter", "components", False))  # fmt: skip
    lines = [f"{_quick_note(args)}{n} Beaufort-4 seas of the sea world, 150 s each, the "
             "default telemetry link; RMS over seas, both axes and every second from 60 s "
             "on; z^2: the squared error over the forecast's variance, averaged (1 when the "
             "spread is right); NIS and NEES of the component filter: the mean over the seas "
             "at each packet against its chi-square 95 % bounds (1 dof per axis), and the "
             "share of packets inside.", "",
             "| sea | forecast | tilt RMS (deg) | 1 s: forecast / persistence (deg) | 2 s: "
             "forecast / persistence (deg) | z^2 at 1 s, 2 s | NIS mean, inside | NEES mean, "
             "inside |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for label, spectrum, period, damping in seas:
        for name, predictor, heave in forecasts:
            r = evaluate(n, 4, 0, spectrum, period, damping, predictor=predictor,
                         with_heave=heave)  # fmt: skip
            one, two = r["leads"][1.0], r["leads"][2.0]
            nis, nees = r["consistency"]["NIS"], r["consistency"]["NEES"]
            lines.append(f"| {label} | {name} | {r['tilt_rms_deg']:.2f} | "
                         f"{one['filter_deg']:.2f} / {one['persistence_deg']:.2f} (ratio "
                         f"{one['ratio']:.2f}) | {two['filter_deg']:.2f} / "
                         f"{two['persistence_deg']:.2f} (ratio {two['ratio']:.2f}) | "
                         f"{one['normalised_error']:.2f}, {two['normalised_error']:.2f} | "
                         f"{nis['mean']:.3f}, {100 * nis['inside']:.0f} % | "
                         f"{nees['mean']:.3f}, {100 * nees['inside']:.0f} % |")  # fmt: skip
            label = ""
    return "\n".join(lines)


def _campaign(args: argparse.Namespace, name: str, camp: dict,
              seed: int = 8) -> tuple[dict, list[dict]]:  # fmt: skip
    """The statistics and the rows of one campaign (resumed when its folder exists)."""
    spec = CampaignSpec(seed=seed, chunk_size=250, **camp)
    out = args.out / ("quick" if args.quick else "full") / name
    t0 = time.perf_counter()
    runs = run_campaign(spec, out, workers=args.workers, resume=(out / "campaign.json").exists())
    stats = campaign_statistics(runs)
    print(f"  {name}: {spec.samples} samples x {len(spec.controllers)} in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)  # fmt: skip
    return stats, runs.to_pylist()


SECTIONS = {"preliminary": preliminary, "descent": descent, "margins": margins_table,
            "chapter8": chapter8, "sea": sea, "envelope": envelope,
            "deck_attitude": deck_attitude}  # fmt: skip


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
