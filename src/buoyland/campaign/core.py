"""Monte-Carlo campaigns of the autoland mission (chapter 8): sampling, chunked batched runs,
storage that survives interruption, and statistics.

* **Sampling** (Section 8-1): each sample's conditions come from its own random stream,
  ``SeedSequence([campaign seed, sample index])``: initial offset from the platform centre
  (-2.5..2.5 m), initial altitude (30..31 m), three heave components (0..1 m, 5..15 s,
  0..360 deg), wind at 100 m (0..8 m/s, 0..360 deg), MSL temperature (0..30 C). A campaign's
  results therefore do not depend on how it is split into chunks or workers.
* **Runs**: a chunk is a batch of samples flown at once by the engine, one chunk per
  controller; every controller sees the same conditions.
* **Storage**: each finished chunk is written at once to ``chunks/CONTROLLER-NNNNN.parquet``
  (to a temporary name, then renamed), so an interrupted campaign resumes without losing or
  repeating work; ``runs.parquet`` gathers them at the end. A diverged run is a recorded
  outcome, never a crashed campaign.
* **Statistics**: mean and standard deviation of PHITD, TTATD, XTD, YTD, ZDTD per controller
  (Tables 8-1..8-12), the success rate with a Wilson 95 % interval, and the probability of
  exceeding each Section 8-6 limit, empirically and from a fitted normal.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from scipy.stats import norm

from ..config import Config, Wave, from_dict, to_dict
from ..control.registry import make_allocation, make_controller
from ..plant.dynamics import STATUS_NAMES
from ..plant.layout import hover_state, pack_plant_params

__all__ = ["CampaignSpec", "sample_conditions", "run_campaign", "campaign_statistics", "CRITERIA"]

CRITERIA = ("PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m", "ZDTD_mps")
LIMITS = {"PHITD_deg": 10.0, "TTATD_deg": 10.0, "XTD_m": 0.52, "YTD_m": 0.52, "ZDTD_mps": 2.0}


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign: what to fly and how often.

    Parameters
    ----------
    samples : int
        Number of sampled conditions.
    controllers : tuple of str
        Controllers compared on the same conditions.
    estimator : str
        ``perfect`` or ``ekf``.
    seed : int
        Campaign seed.
    chunk_size : int
        Samples per chunk (one batch of the engine).
    uncertainty : dict
        Plant uncertainty multipliers.
    """

    samples: int = 200
    controllers: tuple[str, ...] = ("bks", "ibks")
    estimator: str = "perfect"
    seed: int = 0
    chunk_size: int = 25
    uncertainty: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["controllers"] = list(self.controllers)
        return d


def sample_conditions(seed: int, index: int) -> dict[str, float]:
    """The Section 8-1 conditions of sample ``index`` of a campaign with ``seed``."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    c: dict[str, float] = {
        "x0_m": float(rng.uniform(-2.5, 2.5)),
        "y0_m": float(rng.uniform(-2.5, 2.5)),
        "h0_m": float(rng.uniform(30.0, 31.0)),
        "wind_mps": float(rng.uniform(0, 8)),
        "wind_dir_deg": float(rng.uniform(0, 360)),
        "temperature_c": float(rng.uniform(0, 30)),
    }
    for k in range(3):
        c[f"wave{k}_amp_m"] = float(rng.uniform(0, 1))
        c[f"wave{k}_period_s"] = float(rng.uniform(5, 15))
        c[f"wave{k}_phase_deg"] = float(rng.uniform(0, 360))
    return c


def _sample_config(base: Config, c: dict[str, float], uncertainty: dict[str, float]) -> Config:
    env = base.environment
    waves = tuple(
        Wave(
            amplitude=c[f"wave{k}_amp_m"],
            period=c[f"wave{k}_period_s"],
            phase_deg=c[f"wave{k}_phase_deg"],
        )
        for k in range(3)
    )
    plat = dataclasses.replace(env.platform, waves=waves)
    wind = dataclasses.replace(env.wind, speed_ref=c["wind_mps"], direction_deg=c["wind_dir_deg"])
    atm = dataclasses.replace(env.atmosphere, msl_temperature_c=c["temperature_c"])
    unc = dataclasses.replace(base.uncertainty, **uncertainty)
    new_env = dataclasses.replace(env, platform=plat, wind=wind, atmosphere=atm)
    return dataclasses.replace(base, environment=new_env, uncertainty=unc)


def run_chunk(
    spec_dict: dict[str, Any],
    base_dict: dict[str, Any],
    controller: str,
    indices: list[int],
    threads: int | None = None,
) -> list[dict[str, Any]]:
    """Fly one chunk of samples with one controller; returns one row per sample."""
    if threads:
        import numba

        numba.set_num_threads(threads)
    from ..sim.api import mission_outcome, touchdown_criteria
    from ..sim.engine import run_batch
    from ..sim.mission import MODES, Mission, MissionSettings, PerfectWithSensors

    spec = CampaignSpec(**{**spec_dict, "controllers": tuple(spec_dict["controllers"])})
    base = from_dict(Config, base_dict)
    conds = [sample_conditions(spec.seed, i) for i in indices]
    cfgs = [_sample_config(base, c, spec.uncertainty) for c in conds]
    n = len(indices)
    mission = Mission(cfgs[0], MissionSettings(start=(0.0, 0.0, 30.0), anchors=((0.0, 0.0),)))
    params = np.vstack([pack_plant_params(c) for c in cfgs])
    x0 = np.vstack(
        [
            hover_state(c, cd["x0_m"], cd["y0_m"], cd["h0_m"])
            for c, cd in zip(cfgs, conds, strict=True)
        ]
    )
    seeds = np.array(
        [int(np.random.SeedSequence([spec.seed, i, 7]).generate_state(1)[0]) for i in indices]
    )
    if spec.estimator == "ekf":
        from ..estimation.navigation import Navigator

        est: Any = Navigator(base, n, seeds, x0)
    else:
        est = PerfectWithSensors(base, n, seeds)
    mission.bind(est, n)
    ctrl = make_controller(controller, base, n)
    alloc = make_allocation(base, n, controller)
    dt = 1.0 / base.simulation.control_rate_hz
    t0 = time.perf_counter()
    log = run_batch(
        params,
        x0,
        ctrl,
        alloc,
        mission,
        dt,
        base.simulation.plant_substeps,
        estimator=est,
        log_every=0,
    )
    wall = time.perf_counter() - t0
    rows = []
    for k, i in enumerate(indices):
        crit = touchdown_criteria(log, k)
        fig = {**crit, "final_mode": MODES[int(mission.mode[k])],
               "target_seen": bool(mission.ever_seen[k])}  # fmt: skip
        status = int(log.status[k])
        row: dict[str, Any] = {"sample": i, "controller": controller, "seed": spec.seed, **conds[k]}
        row["status"] = STATUS_NAMES[status]
        row["outcome"] = mission_outcome(status, fig) if crit or status not in (1, 2) else "sea"
        for key in (*CRITERIA, "touchdown_time_s"):
            row[key] = float(crit.get(key, math.nan))
        times = {m: t for t, m in mission.switches[k]}
        for m in MODES:
            row[f"t_{m}_s"] = float(times.get(m, math.nan))
        row["chunk_wall_s"] = wall
        rows.append(row)
    return rows


def _write_atomic(table: pa.Table, path: Path) -> None:
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    base: Config | None = None,
    workers: int = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> pa.Table:
    """Run (or resume) a campaign into ``out``; returns the runs table (one row per sample and
    controller, sorted). See the module docstring.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    out : str or Path
        Output folder.
    base : Config, optional
        Base parameter set.
    workers : int
        Local worker processes (1: in this process).
    resume : bool
        Keep the chunks already written (the spec must be the same).
    progress : callable, optional
        Called with (chunks done, chunks total).
    """
    base = base or Config()
    out = Path(out)
    chunks_dir = out / "chunks"
    chunks_dir.mkdir(parents=True, exist_ok=True)
    spec_path = out / "campaign.json"
    spec_json = {"spec": spec.as_dict(), "config": to_dict(base)}
    if spec_path.exists() and resume:
        if json.loads(spec_path.read_text()) != json.loads(json.dumps(spec_json)):
            raise ValueError(
                f"{spec_path}: the campaign there differs from this one; use another --out"
            )
    elif spec_path.exists() and any(chunks_dir.iterdir()):
        raise ValueError(
            f"{out}: holds a campaign already; pass --resume to complete it or use another --out"
        )
    spec_path.write_text(json.dumps(spec_json, indent=2))
    jobs = []
    for controller in spec.controllers:
        for start in range(0, spec.samples, spec.chunk_size):
            idx = list(range(start, min(start + spec.chunk_size, spec.samples)))
            path = chunks_dir / f"{controller}-{start:06d}.parquet"
            if not path.exists():
                jobs.append((controller, idx, path))
    total = len(spec.controllers) * math.ceil(spec.samples / spec.chunk_size)
    done = total - len(jobs)
    if progress:
        progress(done, total)
    sd, bd = spec.as_dict(), to_dict(base)
    if workers <= 1:
        for controller, idx, path in jobs:
            _write_atomic(pa.Table.from_pylist(run_chunk(sd, bd, controller, idx)), path)
            done += 1
            if progress:
                progress(done, total)
    else:
        import multiprocessing as mp

        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futs = {pool.submit(run_chunk, sd, bd, c, idx, 1): path for c, idx, path in jobs}
            for fut in as_completed(futs):
                _write_atomic(pa.Table.from_pylist(fut.result()), futs[fut])
                done += 1
                if progress:
                    progress(done, total)
    tables = [pq.read_table(p) for p in sorted(chunks_dir.glob("*.parquet"))]
    runs = pa.concat_tables(tables).sort_by([("controller", "ascending"), ("sample", "ascending")])
    _write_atomic(runs.drop_columns(["chunk_wall_s"]), out / "runs.parquet")
    return runs


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


def campaign_statistics(runs: pa.Table) -> dict[str, Any]:
    """Per controller: mean and std of the touchdown criteria over the landed runs, the success
    rate with its Wilson 95 % interval, and the probability of exceeding each Section 8-6 limit,
    empirically and from the fitted normal (two-sided for the angles and positions)."""
    data = runs.to_pylist()
    out: dict[str, Any] = {}
    for controller in sorted({r["controller"] for r in data}):
        rows = [r for r in data if r["controller"] == controller]
        landed = [r for r in rows if np.isfinite(r["ZDTD_mps"])]
        stats: dict[str, Any] = {"samples": len(rows), "touched_down": len(landed)}
        ok = sum(r["outcome"] == "landed" for r in rows)
        stats["success_rate"] = ok / len(rows)
        stats["success_ci95"] = _wilson(ok, len(rows))
        outcomes: dict[str, int] = {}
        for r in rows:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        stats["outcomes"] = outcomes
        for key in CRITERIA:
            x = np.array([r[key] for r in landed])
            if x.size < 2:
                continue
            mu, sd = float(x.mean()), float(x.std(ddof=1))
            lim = LIMITS[key]
            if key == "ZDTD_mps":
                p_fit = float(norm.sf(lim, mu, sd))
                p_emp = float(np.mean(x > lim))
            else:
                p_fit = float(norm.sf(lim, mu, sd) + norm.cdf(-lim, mu, sd))
                p_emp = float(np.mean(np.abs(x) > lim))
            stats[key] = {"mean": mu, "std": sd, "p_exceed_fit": p_fit, "p_exceed_empirical": p_emp}
        out[controller] = stats
    return out


def iter_table_rows(stats: dict[str, Any]) -> Iterable[str]:
    """Table 8-1-style lines: mean and std of each criterion per controller."""
    yield f"{'':8}" + "".join(f"{k:>12}" for k in CRITERIA)
    for label in ("mean", "std"):
        for c, s in stats.items():
            yield f"{c + ' ' + label:8}" + "".join(
                f"{s.get(k, {}).get(label, math.nan):12.4f}" for k in CRITERIA
            )
