"""Monte-Carlo campaigns of the mission (chapter 8): chunked batched runs, storage, statistics.

Monte-Carlo campaigns of the autoland mission (chapter 8): sampling, chunked batched runs,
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

import contextlib
import dataclasses
import json
import math
import os
import re
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..config import Config, ConfigError, Wave, from_dict, resolve_preset, to_dict
from ..core.files import replacing, write_text_atomic
from ..estimation.navigation import GATED
from ..mission.autoland import MODES, Mission, MissionSettings
from ..mission.conditions import refuse_unused_in_mission
from ..plant.dynamics import SEA, STATUS_NAMES
from ..plant.layout import P_DECK_TILT
from ..plant.params import hover_state
from ..sim.api import mission_outcome, touchdown_criteria
from ..sim.assembly import Loop, assemble
from .definition import (
    CampaignSpec,
    Distribution,
    default_distributions,
    sea_world_config,
    sea_world_sensors,
)
from .risk import LIMITS, ONE_SIDED, exceedance, radius_at_risk

__all__ = [
    "sample_conditions",
    "build_chunk",
    "run_chunk",
    "loss_statistics",
    "campaign_lock",
    "check_conditions",
    "run_campaign",
    "campaign_statistics",
    "CRITERIA",
]

CRITERIA = ("PHITD_deg", "TTATD_deg", "XTD_m", "YTD_m", "ZDTD_mps")
#: the touchdown relative to a rolling and pitching deck (kept beside the thesis's criteria)
DECK_CRITERIA = ("PHITD_rel_deg", "TTATD_rel_deg", "ZDTD_rel_mps", "tilt_from_deck_deg",
                 "deck_roll_deg", "deck_pitch_deg")  # fmt: skip


def sample_conditions(
    seed: int, index: int, distributions: dict[str, Distribution] | None = None
) -> dict[str, float]:
    """The conditions of sample ``index`` of a campaign with ``seed``: one uniform variate per
    condition in a fixed order, through each condition's inverse CDF (Section 8-1 by default,
    :mod:`.definition`)."""
    d = distributions or default_distributions()
    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    c: dict[str, float] = {}
    for name in ("x0_m", "y0_m", "h0_m", "wind_mps", "wind_dir_deg", "temperature_c"):
        c[name] = d[name].sample(float(rng.random()))
    for k in range(3):
        for name, key in (("amp_m", "wave_amp_m"), ("period_s", "wave_period_s"),
                          ("phase_deg", "wave_phase_deg")):  # fmt: skip
            c[f"wave{k}_{name}"] = d[key].sample(float(rng.random()))
    # drawn last, so that the Section 8-1 draws above are those of earlier campaigns
    c["yaw0_deg"] = d["yaw0_deg"].sample(float(rng.random()))
    return c


def _keep_configured(base: Config, c: dict[str, float]) -> dict[str, float]:
    """The sample's conditions with those the user's config sets put back to its values (a
    draw never replaces a configured value; the runs table then shows what flew)."""
    out = dict(c)
    env = base.environment
    if any(k.startswith("environment.wind.") for k in base.given):  # one wind, as a whole
        out["wind_mps"], out["wind_dir_deg"] = env.wind.speed_ref, env.wind.direction_deg
    if base.sets("environment.atmosphere.msl_temperature_c"):
        out["temperature_c"] = env.atmosphere.msl_temperature_c
    if base.sets("environment.platform.waves"):  # the first three in the table; all fly
        waves = list(env.platform.waves) + [Wave(amplitude=0.0, period=10.0)] * 3
        for k in range(3):
            out[f"wave{k}_amp_m"] = waves[k].amplitude
            out[f"wave{k}_period_s"] = waves[k].period
            out[f"wave{k}_phase_deg"] = waves[k].phase_deg
    return out


def _sample_config(base: Config, c: dict[str, float], uncertainty: dict[str, float]) -> Config:
    env = base.environment
    waves = env.platform.waves if base.sets("environment.platform.waves") else tuple(
        Wave(
            amplitude=c[f"wave{k}_amp_m"],
            period=c[f"wave{k}_period_s"],
            phase_deg=c[f"wave{k}_phase_deg"],
        )
        for k in range(3)
    )  # fmt: skip
    plat = dataclasses.replace(env.platform, waves=waves)
    wind = dataclasses.replace(env.wind, speed_ref=c["wind_mps"], direction_deg=c["wind_dir_deg"])
    atm = dataclasses.replace(env.atmosphere, msl_temperature_c=c["temperature_c"])
    unc = dataclasses.replace(base.uncertainty, **uncertainty)
    new_env = dataclasses.replace(env, platform=plat, wind=wind, atmosphere=atm)
    return dataclasses.replace(base, environment=new_env, uncertainty=unc)


def build_chunk(
    spec: CampaignSpec, base: Config, controller: str, indices: list[int]
) -> tuple[Loop, list[dict[str, Any]]]:
    """The loop of one chunk (:func:`~..sim.assembly.assemble`) and its sampled conditions,
    one dict per sample.

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    base : Config
        Base parameter set.
    controller : str
        Controller name.
    indices : list of int
        Sample indices of the chunk.
    """
    base = resolve_preset(base, spec.world)  # the world's preset where the config names none
    dists = spec.conditions()
    conds = [_keep_configured(base, sample_conditions(spec.seed, i, dists)) for i in indices]
    cfgs = [_sample_config(base, c, spec.uncertainty) for c in conds]
    if spec.world == "sea":  # wind, turbulence, sea and camera from the Beaufort level
        base = dataclasses.replace(base, sensors=sea_world_sensors(base.sensors))
        cfgs = [sea_world_config(c, spec.seed, i) for c, i in zip(cfgs, indices, strict=True)]
        for c, cfg in zip(conds, cfgs, strict=True):
            calm = cfg.environment.sea.spectrum == "none"  # a Beaufort-0 calm: no sea
            c["sea_hs_m"] = 0.0 if calm else cfg.environment.sea.significant_height
            c["sea_tp_s"] = math.nan if calm else cfg.environment.sea.peak_period
    mission = Mission(cfgs[0], MissionSettings.from_config(cfgs[0], start=(0.0, 0.0, 30.0),
                                                           anchors=((0.0, 0.0),)))  # fmt: skip
    x0 = np.vstack(
        [
            hover_state(c, cd["x0_m"], cd["y0_m"], cd["h0_m"])
            for c, cd in zip(cfgs, conds, strict=True)
        ]
    )
    x0[:, 8] = np.radians([cd["yaw0_deg"] for cd in conds])
    seeds = np.array(
        [int(np.random.SeedSequence([spec.seed, i, 7]).generate_state(1)[0]) for i in indices]
    )
    ids = np.array(indices)
    return assemble(cfgs, base, mission, controller, spec.estimator, x0, seeds, ids), conds


def run_chunk(
    spec_dict: dict[str, Any],
    base_dict: dict[str, Any],
    controller: str,
    indices: list[int],
    threads: int | None = None,
    on_end: Callable[[int], None] | None = None,
) -> list[dict[str, Any]]:
    """Fly one chunk of samples with one controller; returns one row per sample.
    ``on_end`` is called with the number of its missions that have ended, as it grows; in
    a worker of :func:`_process_pool` it defaults to reporting to the parent's queue."""
    if on_end is None and _PROGRESS_QUEUE is not None:
        queue, key = _PROGRESS_QUEUE, (controller, indices[0])

        def on_end(n: int) -> None:
            queue.put((key, n))

    if not threads:
        return _run_chunk(spec_dict, base_dict, controller, indices, on_end)
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        return _run_chunk(spec_dict, base_dict, controller, indices, on_end)
    finally:  # a caller in this process keeps its own count
        numba.set_num_threads(before)


def _run_chunk(
    spec_dict: dict[str, Any],
    base_dict: dict[str, Any],
    controller: str,
    indices: list[int],
    on_end: Callable[[int], None] | None,
) -> list[dict[str, Any]]:
    spec = CampaignSpec.from_dict(spec_dict)
    base = from_dict(Config, base_dict)
    loop, conds = build_chunk(spec, base, controller, indices)
    mission = loop.scenario
    t0 = time.perf_counter()
    log = loop.run(log_every=0, on_end=on_end)
    wall = time.perf_counter() - t0
    gate = log.gate_counts  # at each vehicle's end, not after the batch's
    rows = []
    for k, i in enumerate(indices):
        crit = touchdown_criteria(log, k)
        fig = {**crit, "final_mode": MODES[int(mission.mode[k])],
               "target_seen": bool(mission.ever_seen[k])}  # fmt: skip
        status = int(log.status[k])
        row: dict[str, Any] = {"sample": i, "controller": controller, "seed": spec.seed, **conds[k]}
        row["status"] = STATUS_NAMES[status]
        row["landing_forced"] = bool(mission.forced[k])
        if mission.s.landing_rule == "lull":  # how the final descent was chosen
            td = float(crit.get("touchdown_time_s", math.nan))
            td = td if math.isfinite(td) else math.inf
            row["landing_window"], row["lull_probability"] = mission.window(k, td)
            hold = mission.lull_hold(k, td)
            row["lull_hold_s"] = math.nan if hold is None else float(hold)
            if mission.tilt is not None:
                row["lull_level_probability"] = float(mission.lull_level_p[k])
            if mission.tilt is not None and mission.s.deck_gate_height > 0.0:
                held = mission.gate_hold(k, td)
                row["gate_hold_s"] = math.nan if held is None else float(held)
                row["gate_forced"] = bool(mission.gate_forced[k])
                row["gate_probability"] = float(mission.gate_p[k])
        row["outcome"] = mission_outcome(status, fig) if crit or status != SEA else "sea"
        for key in (*CRITERIA, "touchdown_time_s"):
            row[key] = float(crit.get(key, math.nan))
        if loop.params[k, P_DECK_TILT] != 0.0:  # a moving deck: the criteria relative to it
            for key in DECK_CRITERIA:
                row[key] = float(crit.get(key, math.nan))
        times = {m: t for t, m in mission.switches[k]}
        for m in MODES:
            row[f"t_{m}_s"] = float(times.get(m, math.nan))
        row["peak_tilt_deg"] = float(np.degrees(log.peak_tilt[k]))  # type: ignore[index]
        row["peak_tilt_time_s"] = float(log.peak_tilt_time[k])  # type: ignore[index]
        if gate is not None:
            for j, sensor in enumerate(GATED):
                row[f"rejected_{sensor}"] = int(gate[k, j])
                row[f"recovered_{sensor}"] = int(gate[k, 3 + j])
        row["chunk_wall_s"] = wall
        rows.append(row)
    return rows


#: the Parquet metadata key holding the fingerprint of the campaign a chunk belongs to
FINGERPRINT_KEY = b"buoyland_campaign"


def _fingerprint(spec_json: dict[str, Any]) -> str:
    """The campaign's identity (spec and base config), as stored in each of its chunks."""
    import hashlib

    return hashlib.sha256(json.dumps(spec_json, sort_keys=True).encode()).hexdigest()[:32]


def _write_atomic(table: pa.Table, path: Path, fingerprint: str | None = None) -> None:
    if fingerprint is not None:
        meta = dict(table.schema.metadata or {})
        meta[FINGERPRINT_KEY] = fingerprint.encode()
        table = table.replace_schema_metadata(meta)
    with replacing(path) as tmp:
        pq.write_table(table, tmp)


def _check_chunk(path: Path, fingerprint: str, controller: str, indices: list[int]) -> None:
    """A chunk on disk must belong to this campaign (its fingerprint), be readable, and hold
    the samples its name says, by its own content: a chunk copied under another's name was
    merged as if it were that one (samples 0, 0, 1, 1)."""
    try:
        meta = pq.read_schema(path).metadata or {}
        got = meta.get(FINGERPRINT_KEY, b"").decode()
        rows = pq.read_table(path, columns=["controller", "sample"]) if got == fingerprint \
            else None
    except (OSError, pa.ArrowInvalid, KeyError) as exc:
        raise ValueError(
            f"{path}: unreadable chunk ({exc}); delete it and --resume to recompute it"
        ) from None
    if got != fingerprint:
        raise ValueError(
            f"{path}: belongs to another campaign (fingerprint {got or 'none'}, this one "
            f"{fingerprint}); delete it or use another --out"
        )
    assert rows is not None
    held = (rows.column("controller").to_pylist(), rows.column("sample").to_pylist())
    if held != ([controller] * len(indices), indices):
        first = f"{held[0][0]} {held[1][0]}..{held[1][-1]}" if held[1] else "no samples"
        raise ValueError(
            f"{path}: holds {first}, not {controller} {indices[0]}..{indices[-1]} as its name "
            "says; delete it and --resume to recompute it"
        )


@contextlib.contextmanager
def campaign_lock(out: Path) -> Iterator[None]:
    """Hold an exclusive lock on the campaign folder ``out`` (``out/.lock``) for the block; a
    second campaign into the same folder is refused with the holder's process id and host.

    Parameters
    ----------
    out : Path
        The campaign folder (created if missing).
    """
    import fcntl
    import socket

    created = [p for p in (out, *out.parents) if not p.exists()]  # deepest first
    out.mkdir(parents=True, exist_ok=True)
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.read(fd, 200).decode(errors="replace").strip() or "another process"
        os.close(fd)
        raise ValueError(
            f"{out}: a campaign is writing here already ({holder}); wait for it to finish or "
            "use another --out"
        ) from None
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}".encode())
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
        # a run that stopped before writing anything leaves no folder of its own making
        if created and {p.name for p in out.iterdir()} <= {".lock"}:
            with contextlib.suppress(OSError):
                (out / ".lock").unlink()
                for p in created:
                    p.rmdir()


@contextlib.contextmanager
def _single_threaded_blas() -> Iterator[None]:
    """Worker processes inherit one BLAS thread each: BLAS threads that spin beside numba's
    OpenMP threads slowed a chunk several-fold on two cores (measured, docs/results.md)."""
    keys = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    old = {k: os.environ.get(k) for k in keys}
    for k in keys:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


#: in a worker process: the parent's queue for mission progress (set by the initializer)
_PROGRESS_QUEUE: Any = None


def _end_with_parent(parent: int, queue: Any = None, period_s: float = 0.5) -> None:
    """Worker initializer: end this process soon after its parent ``parent`` is gone (a
    killed ``montecarlo`` must not leave workers flying orphaned chunks), and report the
    missions that end to ``queue``. A daemon thread watches the parent id, which changes
    when the parent dies and the worker is adopted; portable, and prompt because a kernel
    call returns to Python every control step."""
    import threading

    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = queue

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period_s)
        os._exit(1)

    threading.Thread(target=watch, name="buoyland-parent-watch", daemon=True).start()


def _process_pool(workers: int, queue: Any = None) -> ProcessPoolExecutor:
    """The local worker pool: spawned (not forked: numba's threads and a forked parent do not
    mix) processes that end with their parent and report finished missions to ``queue`` (a
    queue of the spawn context, handed over when each worker starts)."""
    import multiprocessing as mp

    return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                               initializer=_end_with_parent,
                               initargs=(os.getpid(), queue))  # fmt: skip


#: seconds to reach a Dask scheduler before the campaign is refused (Dask's default is 30)
SCHEDULER_TIMEOUT_S = 10


def _dask_client(scheduler: str, workers: int) -> tuple[Any, Any]:
    """A Dask client for ``scheduler``: an address (``tcp://host:8786``) or ``local`` (a local
    cluster of ``workers`` single-threaded processes, for testing). An address that does not
    answer within :data:`SCHEDULER_TIMEOUT_S` is refused with a ``ConfigError``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("--scheduler", "needs Dask: pip install 'buoyland[cluster]'") from None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                               dashboard_address=None)  # fmt: skip
        return Client(cluster), cluster
    if not isinstance(scheduler, str) or not re.fullmatch(r"(\w+://)?[\w.\-\[\]:]+:\d+", scheduler):
        raise ConfigError(
            "--scheduler", f"{scheduler!r} is not 'local' or an address like tcp://host:8786"
        )
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(
            "--scheduler", f"cannot reach {scheduler} ({exc}); nothing was written"
        ) from None


def check_conditions(spec: CampaignSpec, base: Config) -> None:
    """Draw every sample's conditions and build its parameter set before anything flies, so
    that a distribution reaching outside the physical range (a normal wind below 0 m/s, a
    start under the sea) is refused with the sample, the condition and the rule, and nothing
    is written (the draws are cheap: one uniform per condition).

    Parameters
    ----------
    spec : CampaignSpec
        The campaign.
    base : Config
        Base parameter set.

    Raises
    ------
    ConfigError
        Naming the first sample whose conditions break a rule.
    """
    refuse_unused_in_mission(base)
    dists = spec.conditions()
    fields = {"speed_ref": "wind_mps", "direction_deg": "wind_dir_deg",
              "msl_temperature_c": "temperature_c", "amplitude": "wave_amp_m",
              "period": "wave_period_s", "phase_deg": "wave_phase_deg"}  # fmt: skip
    for i in range(spec.samples):
        c = _keep_configured(base, sample_conditions(spec.seed, i, dists))
        if not c["h0_m"] > 0.0:
            raise ConfigError(
                "distributions.h0_m", f"sample {i} starts at {c['h0_m']:g} m: must be > 0"
            )
        try:
            _sample_config(base, c, spec.uncertainty)
        except ConfigError as exc:
            name = next((v for k, v in fields.items() if exc.field.endswith(k)), exc.field)
            raise ConfigError(
                f"distributions.{name}",
                f"sample {i} draws a value that breaks {exc.field}: {exc.message}",
            ) from None


def run_campaign(
    spec: CampaignSpec,
    out: str | Path,
    base: Config | None = None,
    workers: int = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
    lock: bool = True,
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
        Local worker processes (1: in this process), or the workers of a local Dask cluster.
    resume : bool
        Keep the chunks already written (the spec must be the same).
    progress : callable, optional
        Called with (missions ended, missions in all), a mission being one sample flown by
        one controller: as each mission ends with local workers or in this process, as each
        chunk comes back from a Dask cluster; the missions of chunks kept by ``resume``
        count as ended at the first call.
    scheduler : str, optional
        A Dask scheduler address, or ``local`` for a local Dask cluster; the chunks run there
        and are written here as they finish.
    lock : bool
        Hold the folder's :func:`campaign_lock` while flying (False: the caller holds it, to
        the last file it writes from the result).
    """
    spec.validate()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    base = base or Config()
    check_conditions(spec, base)
    out = Path(out)
    client = cluster = None
    if scheduler:  # reached (or refused) before anything is written
        with _single_threaded_blas():
            client, cluster = _dask_client(scheduler, workers)
    try:
        with campaign_lock(out) if lock else contextlib.nullcontext():
            return _run_campaign(spec, out, base, workers, resume, progress, client)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def stored_campaign(out: Path) -> tuple[CampaignSpec, Config] | None:
    """The campaign and config a folder's ``campaign.json`` holds (what ``--resume`` starts
    from), or None when there is none."""
    path = Path(out) / "campaign.json"
    if not path.is_file():
        return None
    try:
        stored = json.loads(path.read_text())
        spec = CampaignSpec.from_dict(stored["spec"], str(path))
        cfg = from_dict(Config, stored["config"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a campaign this version can resume ({exc})") from None
    return spec, dataclasses.replace(cfg, given=frozenset(stored.get("given", ())))


def _differences(there: Any, here: Any, at: str = "") -> list[str]:
    """Where two campaign.json documents differ: ``spec.samples 1000 there, 200 here``."""
    if isinstance(there, dict) and isinstance(here, dict):
        out = []
        for key in sorted(set(there) | set(here)):
            out += _differences(there.get(key), here.get(key), f"{at}.{key}" if at else key)
        return out
    return [] if there == here else [f"{at} {there!r} there, {here!r} here"]


def _run_campaign(
    spec: CampaignSpec,
    out: Path,
    base: Config,
    workers: int,
    resume: bool,
    progress: Callable[[int, int], None] | None,
    client: Any,
) -> pa.Table:
    chunks_dir = out / "chunks"
    spec_path = out / "campaign.json"
    spec_json = {"spec": spec.as_dict(), "config": to_dict(base)}
    if chunks_dir.is_symlink():
        raise ValueError(f"{chunks_dir}: is a link; a campaign writes its chunks only into a "
                         "folder of its own (remove the link or use another --out)")  # fmt: skip
    given = sorted(base.given)  # the keys the user set: stored beside, outside the fingerprint
    if spec_path.exists() and resume:
        there = json.loads(spec_path.read_text())
        there.setdefault("given", [])
        here = {**json.loads(json.dumps(spec_json)), "given": given}
        if there != here:
            diff = _differences(there, here)
            raise ValueError(
                f"{spec_path}: the campaign there differs from this one in "
                f"{'; '.join(diff[:4])}{' ...' if len(diff) > 4 else ''}: resume it with the "
                "options it was started with, or start this one in another --out"
            )
    elif spec_path.exists() and chunks_dir.exists() and any(chunks_dir.iterdir()):
        raise ValueError(
            f"{out}: holds a campaign already; pass --resume to complete it or use another --out"
        )
    chunks_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(spec_path, json.dumps({**spec_json, "given": given}, indent=2))
    fingerprint = _fingerprint(spec_json)
    jobs, expected = [], []
    for controller in spec.controllers:
        for start in range(0, spec.samples, spec.chunk_size):
            idx = list(range(start, min(start + spec.chunk_size, spec.samples)))
            path = chunks_dir / f"{controller}-{start:06d}.parquet"
            expected.append(path)
            if path.exists():
                _check_chunk(path, fingerprint, controller, idx)
            else:
                jobs.append((controller, idx, path))
    total = len(spec.controllers) * spec.samples
    kept = total - sum(len(idx) for _, idx, _ in jobs)
    ended: dict[tuple[str, int], int] = {}  # missions ended per running chunk

    def report() -> None:
        if progress:
            progress(kept + sum(ended.values()), total)

    def mission_ended(key: tuple[str, int], n: int) -> None:
        if n > ended.get(key, 0):
            ended[key] = n
            report()

    report()
    sd, bd = spec.as_dict(), to_dict(base)

    def finished(rows: list[dict[str, Any]], path: Path) -> None:
        _write_atomic(pa.Table.from_pylist(rows), path, fingerprint)
        ended[(rows[0]["controller"], int(rows[0]["sample"]))] = len(rows)
        report()

    if client is not None:
        from distributed import as_completed as dask_completed

        futs = {client.submit(run_chunk, sd, bd, c, idx, 1, pure=False): path
                for c, idx, path in jobs}  # fmt: skip
        for fut in dask_completed(list(futs)):
            finished(fut.result(), futs[fut])
    elif workers <= 1:
        for controller, idx, path in jobs:
            key = (controller, idx[0])
            rows = run_chunk(sd, bd, controller, idx,
                             on_end=lambda n, key=key: mission_ended(key, n))  # fmt: skip
            finished(rows, path)
    else:
        import multiprocessing as mp
        import queue as queue_mod

        q = mp.get_context("spawn").Queue()
        with _single_threaded_blas(), _process_pool(workers, q) as pool:
            futs = {pool.submit(run_chunk, sd, bd, c, idx, 1): path for c, idx, path in jobs}
            pending = set(futs)
            while pending:
                done_now, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                with contextlib.suppress(queue_mod.Empty):
                    while True:
                        mission_ended(*q.get_nowait())
                for fut in done_now:
                    finished(fut.result(), futs[fut])
    tables = [pq.read_table(p) for p in expected]  # this campaign's chunks, nothing else
    runs = pa.concat_tables(tables).sort_by([("controller", "ascending"), ("sample", "ascending")])
    _write_atomic(runs.drop_columns(["chunk_wall_s"]), out / "runs.parquet")
    return runs


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (95 % by default)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    # at k = 0 (or n) the bound is 0 (or 1) exactly; rounding left -1.4e-17 in a report
    return (max(0.0, c - h), min(1.0, c + h))


def campaign_statistics(runs: pa.Table) -> dict[str, Any]:
    """Per controller: mean and std of the touchdown criteria over the runs that touched down,
    the success rate with its Wilson 95 % interval, the probability of exceeding each Section
    8-6 limit, empirically and from the fitted normal (two-sided for the angles and positions,
    :mod:`.risk`), the landing-area radius at a risk of 1e-6 (Fig. 8-27), and what the fitted
    normals cannot see: the vehicles lost (:func:`loss_statistics`) and the combined
    probability that a mission does not end in a safe landing."""
    data = runs.to_pylist()
    out: dict[str, Any] = {}
    for controller in sorted({r["controller"] for r in data}):
        rows = [r for r in data if r["controller"] == controller]
        landed = [r for r in rows if np.isfinite(r["ZDTD_mps"])]
        stats: dict[str, Any] = {"samples": len(rows), "touched_down": len(landed)}
        ok = sum(r["outcome"] == "landed" for r in rows)
        stats["success_rate"] = ok / len(rows)
        stats["success_ci95"] = wilson(ok, len(rows))
        outcomes: dict[str, int] = {}
        for r in rows:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        stats["outcomes"] = outcomes
        for key in (*CRITERIA, *(k for k in DECK_CRITERIA if k in LIMITS and k in rows[0])):
            x = np.array([r[key] for r in landed])
            if x.size < 2:
                continue
            mu, sd = float(x.mean()), float(x.std(ddof=1))
            lim = LIMITS[key]
            p_emp = float(np.mean(x > lim) if key in ONE_SIDED else np.mean(np.abs(x) > lim))
            stats[key] = {"mean": mu, "std": sd, "p_exceed_fit": exceedance(key, mu, sd),
                          "p_exceed_empirical": p_emp}  # fmt: skip
        fits = [(stats[k]["mean"], stats[k]["std"]) for k in ("XTD_m", "YTD_m") if k in stats]
        stats["radius_at_1e-6_m"] = radius_at_risk(fits, 1e-6)
        stats.update(loss_statistics(rows, stats))
        out[controller] = stats
    return out


#: how a run that did not touch down on the deck lost the vehicle, by its plant status
LOSS_KINDS = {"flipped": "flip", "diverged": "divergence", "sea": "sea", "flying": "time-out",
              "slid off": "slid off"}  # fmt: skip


def loss_statistics(rows: list[dict[str, Any]], stats: dict[str, Any]) -> dict[str, Any]:
    """The losses of one controller's runs and the combined risk.

    * ``loss``: the runs that never touched down on the deck, by kind (flip, divergence, sea,
      time-out: still flying at the end; with landing-gear contact also slid off the deck),
      with the observed rate and its Wilson 95 % interval (0 of 2000 still leaves 1.9e-3 as
      the upper bound: the campaign size is the limit).
    * ``unsafe``: the probability that a mission does not end in a safe landing (inside the
      landing area, under the angle and sink-rate limits, not lost): ``observed`` counts every
      run whose outcome is not ``landed``; ``combined`` is ``P_loss + (1 - P_loss) P_any``
      with ``P_any = 1 - prod(1 - P_fit)`` over the Table 8-13 fitted-normal exceedances
      (treated as independent), once with the observed loss rate and once with its upper
      95 % bound (``combined_upper95``, the figure to quote).
    * ``peak_tilt_deg``: the largest tilt of any run, its 99th percentile and median.

    Parameters
    ----------
    rows : list of dict
        The runs of one controller (rows of the runs table).
    stats : dict
        That controller's statistics so far (the ``p_exceed_fit`` of each criterion).
    """
    n = len(rows)
    by_kind = {kind: 0 for kind in LOSS_KINDS.values()}
    for r in rows:
        if r["status"] in LOSS_KINDS:
            by_kind[LOSS_KINDS[r["status"]]] += 1
    lost = sum(by_kind.values())
    p_loss = lost / n if n else math.nan
    lo, hi = wilson(lost, n)
    p_fit = [stats[k]["p_exceed_fit"] for k in CRITERIA if k in stats]
    p_any = 1.0 - float(np.prod([1.0 - p for p in p_fit])) if p_fit else None
    unsafe_obs = sum(r["outcome"] != "landed" for r in rows)
    out: dict[str, Any] = {
        "loss": {"count": lost, "rate": p_loss, "ci95": (lo, hi), "by_kind": by_kind},
        "unsafe": {
            "observed": unsafe_obs / n if n else math.nan,
            "observed_ci95": wilson(unsafe_obs, n),
            # no fit without touchdowns: no combined figure (None, not a number)
            "fitted_exceedance_any": p_any,
            "combined": None if p_any is None else p_loss + (1.0 - p_loss) * p_any,
            "combined_upper95": None if p_any is None else hi + (1.0 - hi) * p_any,
        },
    }
    tilt = np.array([r.get("peak_tilt_deg", math.nan) for r in rows], dtype=float)
    tilt = tilt[np.isfinite(tilt)]
    if tilt.size:
        out["peak_tilt_deg"] = {
            "max": float(tilt.max()),
            "p99": float(np.percentile(tilt, 99)),
            "median": float(np.median(tilt)),
        }
    return out


def iter_table_rows(stats: dict[str, Any]) -> Iterable[str]:
    """Table 8-1-style lines: mean and std of each criterion per controller."""
    yield f"{'':8}" + "".join(f"{k:>12}" for k in CRITERIA)
    for label in ("mean", "std"):
        for c, s in stats.items():
            yield f"{c + ' ' + label:8}" + "".join(
                f"{s.get(k, {}).get(label, math.nan):12.4f}" for k in CRITERIA
            )
